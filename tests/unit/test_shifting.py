"""Particle shifting (kernels/shifting.py): down the concentration gradient, along a free surface."""
import numpy as np
import pytest
import warp as wp

from warpsph.initial import lattice
from warpsph.kernels.shifting import shifting_kernel
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS
from sph_fixtures import neighbour_set

DX = 0.01
H = 1.33 * DX
SPEED = 2.0
DT = 1.0e-4
# size of one step's shift, eq. (1) with A = 2: A h |u| dt |grad C|, |grad C| ~ 1/dx
STEP_SCALE = 2.0 * H * SPEED * DT / DX


def _shift_state(x, v, rho=None, coefficient=2.0, name="gaussian"):
    """Position, velocity and density of each particle after the shifting kernel (same volume
    dx^2 for every particle)."""
    sm = SMOOTHING_FUNCTIONS[name]
    radius = sm.support * H
    rho = np.full(len(x), 1000.0) if rho is None else rho
    nb, grid = neighbour_set(x, v=v, rho=rho, m=rho * DX * DX, radius=radius)
    out_x = wp.array(np.asarray(x, dtype=np.float32), dtype=wp.vec2)
    out_v = wp.array(np.asarray(v, dtype=np.float32), dtype=wp.vec2)
    out_rho = wp.array(np.asarray(rho, dtype=np.float32), dtype=float)
    wp.launch(shifting_kernel(sm), dim=len(x),
              inputs=[nb, H, radius, float(sm.w(DX, H)), coefficient, DT, out_x, out_v, out_rho, 0])
    return (out_x.numpy().astype(np.float64), out_v.numpy().astype(np.float64),
            out_rho.numpy().astype(np.float64))


def _shift(x, v, **kw):
    """The displacement the shifting kernel gives each particle of x moving with velocity v."""
    return _shift_state(x, v, **kw)[0] - np.asarray(x, dtype=np.float32)


def _block(width=0.3, height=0.2):
    return lattice(0, width, 0, height, DX)


def _moving(x):
    return np.tile([SPEED, 0.0], (len(x), 1))


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_regular_lattice_is_not_shifted_inside(name):
    x = _block()
    d = _shift(x, _moving(x), name=name)
    inside = np.all((x > 0.06) & (x < [0.24, 0.14]), axis=1)
    assert np.abs(d[inside]).max() < 1e-3 * STEP_SCALE


def test_water_at_rest_is_not_shifted():
    x = _block()
    i = np.argmin(np.linalg.norm(x - [0.15, 0.1], axis=1))
    x[i] += [0.3 * DX, 0.0]
    assert np.abs(_shift(x, np.zeros_like(x))).max() == 0.0


def test_displaced_particle_moves_back_towards_its_site():
    """A particle pushed 0.3 dx off its lattice site towards a neighbour is shifted back: the
    displacement is against the offset, of the size of eq. (1) (A h |u| dt / dx, times order one)."""
    x = _block()
    i = np.argmin(np.linalg.norm(x - [0.15, 0.1], axis=1))
    site = x[i].copy()
    offset = np.array([0.3, 0.2]) * DX
    x[i] = site + offset
    d = _shift(x, _moving(x))[i]
    assert np.dot(d, offset) < 0.0
    # mostly along the offset
    assert abs(d[0] * offset[1] - d[1] * offset[0]) < 0.3 * np.linalg.norm(d) * np.linalg.norm(offset)
    assert 0.05 * STEP_SCALE < np.linalg.norm(d) < 5.0 * STEP_SCALE


def test_free_surface_particle_keeps_only_the_tangential_shift():
    """On the top row the concentration gradient points down into the water: shifting in full
    would lift the row off the water. Only the part along the surface is kept: the undisplaced
    row does not move, and a top-row particle displaced sideways comes back sideways (its normal
    estimate tilts towards the neighbour it was pushed to, hence a small vertical part)."""
    x = _block()
    top = np.isclose(x[:, 1], x[:, 1].max())
    i = np.flatnonzero(top)[np.argmin(np.abs(x[top, 0] - 0.15))]
    x[i] += [0.3 * DX, 0.0]
    d = _shift(x, _moving(x))
    assert d[i, 0] < 0.0
    assert abs(d[i, 1]) < 0.2 * abs(d[i, 0])
    # undisplaced top-row particles away from the block's ends do not move at all
    others = top & (x[:, 0] > 0.06) & (x[:, 0] < 0.24) & (np.abs(x[:, 0] - x[i, 0]) > 4 * H)
    assert np.abs(d[others]).max() < 1e-3 * STEP_SCALE


def test_second_row_under_a_gap_is_shifted_into_it():
    """The row below a gap (particles missing two rows under a full layer) moves up into it, which
    is what the shifting is for next to a spray root (README, wedge)."""
    x = _block(height=0.3)
    ys = np.unique(np.round(x[:, 1] / DX))
    gap_rows = ys[-8:-6]  # two rows removed, six full rows above them
    gap = np.isin(np.round(x[:, 1] / DX), gap_rows) & (np.abs(x[:, 0] - 0.15) < 0.05)
    x = x[~gap]
    below = np.isclose(np.round(x[:, 1] / DX), gap_rows.min() - 1) & (np.abs(x[:, 0] - 0.15) < 0.02)
    d = _shift(x, _moving(x))
    assert np.all(d[below, 1] > 0.0)


def test_density_and_velocity_follow_the_shifted_particle():
    """In linear fields rho = rho0 (1 + k y), u = (U + s y, 0) a shifted particle takes the values
    at its new position (eq. 3): the change is the gradient times the displacement."""
    x = _block()
    i = np.argmin(np.linalg.norm(x - [0.15, 0.1], axis=1))
    x[i] += np.array([0.2, 0.3]) * DX
    k, shear = 0.5, 4.0
    rho = 1000.0 * (1.0 + k * x[:, 1])
    v = np.column_stack([SPEED + shear * x[:, 1], np.zeros(len(x))])
    new_x, new_v, new_rho = _shift_state(x, v, rho=rho, coefficient=6.0)
    d = new_x[i] - x[i]
    assert np.linalg.norm(d) > 0.0
    np.testing.assert_allclose(new_rho[i] - rho[i], 1000.0 * k * d[1], rtol=0.1)
    np.testing.assert_allclose(new_v[i, 0] - v[i, 0], shear * d[1], rtol=0.1)
    assert abs(new_v[i, 1]) < 1e-3 * abs(shear * d[1])
