"""Particle shifting (kernels/shifting.py): down the concentration gradient, along a free surface."""
import numpy as np
import pytest
import warp as wp

from warpsph.initial import lattice
from warpsph.kernels.reduce import running_max
from warpsph.bodies import empty_faces
from warpsph.kernels.eos import TaitEOS
from warpsph.kernels.rates import continuity_momentum_kernel
from warpsph.kernels.shifting import apply_shift, shifting_sums
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS, exp_table
from warpsph.launches import slices
from sph_fixtures import in_cell_order, neighbour_set

DX = 0.01
H = 1.33 * DX
SPEED = 2.0
DT = 1.0e-4
# size of one step's shift, eq. (1) with A = 2: A h |u| dt |grad C|, |grad C| ~ 1/dx
STEP_SCALE = 2.0 * H * SPEED * DT / DX


def _shift_in_slices(sm, cs, n_fluid, radius, coefficient, x, v, rho, parts=3, shifting=True):
    """The solver's shifting launches over `parts` slices of the fluid: the rates pass with the
    shifting's sums (Solver.eval_rates of a step's last evaluation), then apply_shift
    (Solver.shift_particles), so that pairs across slices pass their shares through the rows,
    onto the state arrays. Returns the rates the pass gave (its rows of (drho/dt, du/dt));
    `shifting` False: the rates pass alone, as every other evaluation runs it."""
    ranges = slices(n_fluid, parts)
    rows = len(ranges)
    sums = shifting_sums(rows, n_fluid, "cpu")
    written_end = wp.zeros(rows, dtype=int)
    rate_rows = wp.zeros((rows, n_fluid), dtype=wp.vec3)
    kernel = continuity_momentum_kernel(sm, True, False, shifting=shifting)
    for k, (first, count) in enumerate(ranges):
        wp.launch(kernel, dim=count,
                  inputs=[cs, TaitEOS(), H, radius, 0.1, 0.0, 0.01, 0.0, wp.vec2(0.0, 0.0), rate_rows,
                          wp.zeros(n_fluid, dtype=float), written_end, wp.zeros((rows, 1), dtype=wp.vec2),
                          empty_faces("cpu"), wp.zeros(1, dtype=wp.vec2), wp.zeros((rows, 1), dtype=wp.vec2),
                          sums, 1.0 / float(sm.w(DX, H)), wp.array(exp_table(), dtype=float),
                          wp.zeros(1, dtype=wp.vec2), 0.1, k, first])
    if not shifting:
        return rate_rows.numpy()
    wp.launch(running_max, dim=1, inputs=[written_end])
    row_first = wp.array([first for first, _ in ranges], dtype=int)
    wp.launch(apply_shift, dim=n_fluid, inputs=[sums, row_first, written_end, cs, H, coefficient, DT, x, v, rho])
    assert not any(np.any(getattr(sums, f).numpy()) for f in ("gradient", "inward", "div_r", "grad_rho", "grad_v"))
    return rate_rows.numpy()


def _shift_state(x, v, rho=None, coefficient=2.0, name="gaussian"):
    """Position, velocity and density of each particle after the shifting kernels (same volume
    dx^2 for every particle)."""
    sm = SMOOTHING_FUNCTIONS[name]
    radius = sm.support * H
    rho = np.full(len(x), 1000.0) if rho is None else rho
    nb, grid = neighbour_set(x, v=v, rho=rho, m=rho * DX * DX, radius=radius)
    out_x = wp.array(np.asarray(x, dtype=np.float32), dtype=wp.vec2)
    out_v = wp.array(np.asarray(v, dtype=np.float32), dtype=wp.vec2)
    out_rho = wp.array(np.asarray(rho, dtype=np.float32), dtype=float)
    _shift_in_slices(sm, in_cell_order(nb, x, radius), len(x), radius, coefficient, out_x, out_v, out_rho)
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


def _reference_shift(x, v, rho, m, n_fluid, coefficient, radius, w_dx):
    """Eq. (1)-(3) in float64 over every particle within the support (fluid and ghosts) by brute
    force, with the truncated Gaussian of paper eq. 4; also each fluid particle's div r."""
    norm = 1.0 / (np.pi * (1.0 - 10.0 * np.exp(-9.0)))
    out_x, out_v, out_rho, div = x[:n_fluid].copy(), v[:n_fluid].copy(), rho[:n_fluid].copy(), np.zeros(n_fluid)
    for a in range(n_fluid):
        r = x[a] - x
        r2 = np.einsum("ij,ij->i", r, r)
        near = (r2 < radius * radius) & (np.arange(len(x)) != a)
        r, r2 = r[near], r2[near]
        q2 = r2 / H**2
        vgw = r * (m[near] / rho[near] * np.exp(-q2) * (-2.0 * norm / H**4))[:, None]
        ratio = (np.exp(-q2) - np.exp(-9.0)) * norm / H**2 / w_dx
        gradient = ((1.0 + 0.2 * ratio**4)[:, None] * vgw).sum(axis=0)
        inward = vgw.sum(axis=0)
        div[a] = -np.einsum("ij,ij->", r, vgw)
        shift = -coefficient * H * np.linalg.norm(v[a]) * DT * gradient
        if div[a] < 1.5:
            n = inward / np.linalg.norm(inward)
            shift -= np.dot(shift, n) * n
        out_x[a] += shift
        out_rho[a] += np.dot(((rho[near] - rho[a])[:, None] * vgw).sum(axis=0), shift)
        out_v[a] += np.einsum("ij,ik->jk", v[near] - v[a], vgw) @ shift
    return out_x, out_v, out_rho, div


def test_the_kernel_sums_eq_1_to_3_over_the_fluid_and_the_ghosts():
    """The shifting kernel against a float64 brute-force sum of eq. (1)-(3) over a jittered block
    with a free surface, random velocities and densities, and a layer of ghosts under its floor
    (the set in cell order holds them after the fluid, as the solver's does), in five slices whose
    pairs across slices pass their shares through the rows. Catches a neighbour run left out (the
    ghosts', or a row), a share with a wrong sign, with the other particle's volume (the masses
    differ) or left out, a result written to the wrong particle (cell order against state order)
    and the free-surface rule applied to the wrong side of its threshold."""
    rng = np.random.default_rng(7)
    fluid = _block(width=0.2, height=0.12) + [0.0, 0.5 * DX]
    fluid = fluid + rng.uniform(-0.2, 0.2, fluid.shape) * DX
    ghosts = fluid[fluid[:, 1] < 4 * DX] * [1.0, -1.0]  # mirrored about the floor y = 0
    x = np.vstack([fluid, ghosts])
    n_fluid, n = len(fluid), len(x)
    v = rng.normal(0.0, 1.0, (n, 2))
    rho = 1000.0 * (1.0 + rng.uniform(-0.01, 0.01, n))
    m = 1000.0 * DX * DX * (1.0 + rng.uniform(-0.3, 0.3, n))  # volumes apart: a share with the wrong one shows
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    radius, w_dx, coefficient = sm.support * H, float(sm.w(DX, H)), 6.0
    nb, grid = neighbour_set(x, v=v, rho=rho, m=m, radius=radius)
    cs = in_cell_order(nb, x, radius, n_fluid=n_fluid)
    state = [wp.array(np.asarray(a[:n_fluid], dtype=np.float32), dtype=t) for a, t in
             ((x, wp.vec2), (v, wp.vec2), (rho, float))]
    _shift_in_slices(sm, cs, n_fluid, radius, coefficient, *state, parts=5)
    got_x, got_v, got_rho = (a.numpy().astype(np.float64) for a in state)
    want_x, want_v, want_rho, div = _reference_shift(x.astype(np.float32).astype(np.float64), v, rho, m, n_fluid,
                                                     coefficient, radius, w_dx)
    clear = np.abs(div - 1.5) > 0.02  # float32 may fall on either side of the threshold within that
    assert clear.sum() > 0.95 * n_fluid and (div[clear] < 1.5).sum() > 20  # both branches are tested
    shift = np.linalg.norm(want_x - x[:n_fluid], axis=1)
    assert shift[clear].min() > 0.0
    scale = shift.max()
    np.testing.assert_allclose(got_x[clear] - x[:n_fluid][clear].astype(np.float32), want_x[clear] - x[:n_fluid][clear],
                               atol=1e-3 * scale)
    np.testing.assert_allclose(got_rho[clear], want_rho[clear], rtol=0, atol=1e-3 * np.abs(want_rho - rho[:n_fluid]).max() + 1e-3)
    np.testing.assert_allclose(got_v[clear], want_v[clear], rtol=0, atol=1e-3 * np.abs(want_v - v[:n_fluid]).max() + 1e-6)


def test_the_shifting_s_sums_leave_the_rates_of_their_pass_alone():
    """The sums are taken in the rates pass of a step's last evaluation: that pass must give the
    rates of the pass without them to the bit (a term of the shifting added to a rate, or a
    shared variable overwritten, would show here), over a moving, jittered block with ghosts."""
    rng = np.random.default_rng(3)
    fluid = _block(width=0.15, height=0.1) + [0.0, 0.5 * DX]
    fluid = fluid + rng.uniform(-0.2, 0.2, fluid.shape) * DX
    x = np.vstack([fluid, fluid[fluid[:, 1] < 4 * DX] * [1.0, -1.0]])
    n_fluid, n = len(fluid), len(x)
    v = rng.normal(0.0, 1.0, (n, 2))
    rho = 1000.0 * (1.0 + rng.uniform(-0.01, 0.01, n))
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    radius = sm.support * H
    nb, grid = neighbour_set(x, v=v, rho=rho, m=np.full(n, 1000.0 * DX * DX), radius=radius)
    cs = in_cell_order(nb, x, radius, n_fluid=n_fluid)
    state = [wp.array(np.asarray(a[:n_fluid], dtype=np.float32), dtype=t) for a, t in ((x, wp.vec2), (v, wp.vec2), (rho, float))]
    fused = _shift_in_slices(sm, cs, n_fluid, radius, 6.0, *state, parts=4)
    alone = _shift_in_slices(sm, cs, n_fluid, radius, 6.0, *state, parts=4, shifting=False)
    assert np.abs(alone[..., 0]).max() > 0.0 and np.abs(alone[..., 1:]).max() > 0.0  # drho/dt, du/dt
    np.testing.assert_array_equal(fused, alone)
