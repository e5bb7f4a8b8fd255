"""MLS density re-initialisation (paper eq. 14) reproduces linear fields; Shepard in spray."""
import numpy as np
import pytest
import warp as wp

from warpsph.initial import lattice
from warpsph.kernels.mls import mls_density_kernel
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS
from sph_fixtures import in_cell_order, neighbour_set


def _mls(x, rho, m, h, name="gaussian"):
    sm = SMOOTHING_FUNCTIONS[name]
    radius = sm.support * h
    nb, grid = neighbour_set(x, rho=rho, m=m, radius=radius)
    out = wp.zeros(len(x), dtype=float)
    shep = wp.zeros(len(x), dtype=int)
    wp.launch(mls_density_kernel(sm), dim=len(x), inputs=[in_cell_order(nb, x, radius), h, radius, out, shep, 0])
    return out.numpy().astype(np.float64), shep.numpy()


def test_mls_reproduces_linear_density_on_perturbed_lattice():
    rng = np.random.default_rng(3)
    dx = 0.01
    x = lattice(0, 0.3, 0, 0.3, dx) + rng.uniform(-0.2, 0.2, (900, 2)) * dx
    rho = 1000.0 * (1.0 + 0.02 * x[:, 0] / 0.3 - 0.03 * x[:, 1] / 0.3)
    vol = np.full(len(x), dx * dx)
    rho_mls, shep = _mls(x, rho, rho * vol, 1.33 * dx)
    # everywhere the moment matrix is regular, including the edges of the block (free surfaces)
    regular = shep == 0
    assert regular.mean() > 0.95
    np.testing.assert_allclose(rho_mls[regular], rho[regular], rtol=2e-5)
    # a plain kernel sum would miss a free surface by ~half; MLS does not
    edge = regular & (x[:, 1] > 0.3 - dx)
    assert edge.any()


def test_mls_falls_back_to_shepard_for_an_isolated_pair():
    x = np.array([[0.0, 0.0], [0.005, 0.0], [1.0, 1.0]])
    rho = np.array([1000.0, 1010.0, 1000.0])
    rho_out, shep = _mls(x, rho, rho * 1e-4, 0.0133)
    assert shep.tolist() == [1, 1, 1]
    assert np.all(np.isfinite(rho_out))
    assert rho_out[2] == pytest.approx(1000.0, rel=1e-6)  # alone: Shepard gives back its own density
