"""The fused continuity + momentum pass (paper eq. 8, 11-13)."""
import numpy as np
import pytest
import warp as wp

from warpsph.bodies import empty_faces
from warpsph.initial import lattice, tait_b
from warpsph.kernels.eos import TaitEOS, tait_pressure  # noqa: F401
from warpsph.kernels.rates import continuity_momentum_kernel
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS
from sph_fixtures import neighbour_set


def _eos(c0=20.0):
    e = TaitEOS()
    e.rho0, e.gamma, e.c0, e.b = 1000.0, 7.0, c0, tait_b(1000.0, c0, 7.0)
    return e


def _rates(sm, x, v, rho, m, p, h, viscosity=True, gravity=(0.0, 0.0), alpha=0.1, beta=0.2, delta=0.0):
    radius = sm.support * h
    nb, grid = neighbour_set(x, v=v, rho=rho, m=m, p=p, radius=radius, eos=_eos())
    n = len(x)
    drho = wp.zeros(n, dtype=float)
    acc = wp.zeros(n, dtype=wp.vec2)
    mu = wp.zeros(n, dtype=float)
    bf = wp.zeros((1, 1), dtype=wp.vec2)
    wp.launch(continuity_momentum_kernel(sm, viscosity, False, diffusion=delta > 0), dim=n,
              inputs=[nb, _eos(), h, radius, alpha, beta, 0.01, delta, wp.vec2(*gravity), drho, acc, mu, bf,
                      empty_faces("cpu"), wp.zeros(1, dtype=wp.vec2), wp.zeros((1, 1), dtype=wp.vec2), 0, 0])
    return drho.numpy().astype(np.float64), acc.numpy().astype(np.float64)


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_pair_forces_conserve_momentum(name):
    """sum_a m_a du_a/dt = 0 without gravity and walls: every pair term is antisymmetric."""
    sm = SMOOTHING_FUNCTIONS[name]
    rng = np.random.default_rng(1)
    dx = 0.02
    x = lattice(0, 0.4, 0, 0.3, dx) + rng.uniform(-0.3, 0.3, (300, 2)) * dx
    n = len(x)
    v = rng.normal(0, 0.5, (n, 2))
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, n))
    p = rng.uniform(0, 2000, n)
    m = rho * dx * dx
    _, acc = _rates(sm, x, v, rho, m, p, 1.33 * dx)
    total = (m[:, None] * acc).sum(axis=0)
    scale = (m[:, None] * np.abs(acc)).sum(axis=0)
    assert np.all(np.abs(total) < 1e-5 * scale), (total, scale)


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_uniform_state_has_no_rates_inside(name):
    """Uniform pressure, density and velocity: zero-sum of kernel gradients gives zero rates inside."""
    sm = SMOOTHING_FUNCTIONS[name]
    dx = 0.01
    h = 1.33 * dx
    x = lattice(0, 0.3, 0, 0.3, dx)
    n = len(x)
    rho = np.full(n, 1000.0)
    p = np.full(n, 500.0)
    v = np.tile([0.3, -0.2], (n, 1))
    drho, acc = _rates(sm, x, v, rho, rho * dx * dx, p, h, gravity=(0.0, -9.81))
    inside = np.all((x > 0.3 * 0.3) & (x < 0.3 * 0.7), axis=1)
    # a pressure gradient acceleration scale: P / (rho dx)
    assert np.abs(acc[inside] - [0.0, -9.81]).max() < 1e-3 * 500.0 / (1000.0 * dx)
    assert np.abs(drho[inside]).max() < 1e-6 * 1000.0 * 0.3 / dx


def test_continuity_matches_divergence_of_linear_field():
    """drho/dt = -rho div(u): for u = (k x, 0) inside a lattice, drho/dt = -rho k."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx, k = 0.01, 2.0
    x = lattice(0, 0.3, 0, 0.3, dx)
    n = len(x)
    v = np.column_stack([k * x[:, 0], np.zeros(n)])
    rho = np.full(n, 1000.0)
    drho, _ = _rates(sm, x, v, rho, rho * dx * dx, np.zeros(n), 1.33 * dx, viscosity=False)
    inside = np.all((x > 0.1) & (x < 0.2), axis=1)
    np.testing.assert_allclose(drho[inside], -1000.0 * k, rtol=5e-3)


def test_pressure_gradient_drives_hydrostatic_balance():
    """A linear pressure field P = rho g (H - y) gives -grad(P)/rho = (0, g) inside: with gravity the
    acceleration vanishes (what holds a still tank up)."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx, g = 0.01, 9.81
    x = lattice(0, 0.3, 0, 0.3, dx)
    n = len(x)
    rho = np.full(n, 1000.0)
    p = 1000.0 * g * (0.3 - x[:, 1])
    _, acc = _rates(sm, x, np.zeros((n, 2)), rho, rho * dx * dx, p, 1.33 * dx, gravity=(0.0, -g))
    inside = np.all((x > 0.1) & (x < 0.2), axis=1)
    assert np.abs(acc[inside]).max() < 0.01 * g


def test_density_diffusion_leaves_hydrostatic_density_alone_and_smooths_a_layer():
    """delta-SPH with the hydrostatic correction: zero for the hydrostatic density field
    rho = rho0 (1 + g (H - y)/c0^2) inside, and it pulls an over-dense layer back."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx, g, c0 = 0.01, 9.81, 20.0
    x = lattice(0, 0.3, 0, 0.3, dx)
    n = len(x)
    rho = 1000.0 * (1 + g * (0.3 - x[:, 1]) / c0**2)
    inside = np.all((x > 0.1) & (x < 0.2), axis=1)
    d0, _ = _rates(sm, x, np.zeros((n, 2)), rho, rho * dx * dx, np.zeros(n), 1.33 * dx, viscosity=False,
                   gravity=(0.0, -g))
    d1, _ = _rates(sm, x, np.zeros((n, 2)), rho, rho * dx * dx, np.zeros(n), 1.33 * dx, viscosity=False,
                   gravity=(0.0, -g), delta=0.1)
    # (the field is linear in y, so the hydrostatic correction cancels it to round-off)
    assert np.abs(d1[inside] - d0[inside]).max() < 1e-3 * 1000.0 * c0 / (1.33 * dx) * 1e-4
    layer = np.abs(x[:, 1] - 0.155) < 0.5 * dx
    bumped = rho + np.where(layer, 10.0, 0.0)
    d2, _ = _rates(sm, x, np.zeros((n, 2)), bumped, rho * dx * dx, np.zeros(n), 1.33 * dx, viscosity=False,
                   gravity=(0.0, -g), delta=0.1)
    assert np.all(d2[layer & inside] < 0) and np.all(d2[inside & ~layer & (np.abs(x[:, 1] - 0.155) < 1.5 * dx)] > 0)
