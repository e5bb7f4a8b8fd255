"""The fused continuity + momentum pass (paper eq. 8, 11-13)."""
import numpy as np
import pytest
import warp as wp

from warpsph.bodies import empty_faces
from warpsph.initial import lattice, tait_b
from warpsph.kernels.diffusion import renormalised_density_gradient_kernel
from warpsph.kernels.eos import TaitEOS, tait_pressure  # noqa: F401
from warpsph.kernels.rates import continuity_momentum_kernel, sum_rate_rows
from warpsph.kernels.shifting import shifting_sums
from warpsph.kernels.reduce import running_max
from warpsph.kernels.smoothing import SMOOTHING_FUNCTIONS, exp_table
from sph_fixtures import in_cell_order, neighbour_set


def _eos(c0=20.0):
    e = TaitEOS()
    e.rho0, e.gamma, e.c0, e.b = 1000.0, 7.0, c0, tait_b(1000.0, c0, 7.0)
    return e


def _density_gradients(sm, cs, n, h, table, gravity, eos):
    """kernels/diffusion.py's <grad rho>^L of the n fluid particles of the set `cs`, in cell order,
    the hydrostatic gradient rho0 g / c0^2 of `eos` where M_a is near singular."""
    gradient = wp.zeros(n, dtype=wp.vec2)
    hydrostatic = wp.vec2(*(eos.rho0 / eos.c0**2 * np.asarray(gravity)))
    wp.launch(renormalised_density_gradient_kernel(sm), dim=n,
              inputs=[cs, h, sm.support * h, table, hydrostatic, gradient, 0])
    return gradient


def _rates(sm, x, v, rho, m, p, h, viscosity=True, gravity=(0.0, 0.0), alpha=0.1, beta=0.2, delta=0.0,
           slices=1, with_signal=False, cells_margin=1, with_dt=False, time_step=True, renormalised=False):
    """The kernel as the solver runs it: on the set in cell order (`cells_margin`: spare cells
    of the grid around the points; negative: points beyond it), `slices` launches over
    contiguous ranges, each adding to its own row, then the rows summed. `with_signal`: also each
    particle's largest c + |mu_ab| over the pairs it evaluated; `with_dt`: that, the time-step
    limit taken with the sum, and the sound speeds, all in the state's order. `time_step` False:
    the pass and the sum specialised without the limit (the predictor-corrector's corrector).
    `renormalised`: delta-SPH's renormalised form, its gradients taken first (kernels/diffusion.py)."""
    radius = sm.support * h
    nb, grid = neighbour_set(x, v=v, rho=rho, m=m, p=p, radius=radius)
    n = len(x)
    cs = in_cell_order(nb, x, radius, _eos(), cells_margin)
    rate_rows = wp.zeros((slices, n), dtype=wp.vec3)
    drho = wp.zeros(n, dtype=float)
    acc = wp.zeros(n, dtype=wp.vec2)
    signal = wp.zeros(n, dtype=float)
    bf = wp.zeros((slices, 1), dtype=wp.vec2)
    kernel = continuity_momentum_kernel(sm, viscosity, False, diffusion=delta > 0, time_step=time_step,
                                        renormalised=renormalised)
    table = wp.array(exp_table(), dtype=float)
    gradient = _density_gradients(sm, cs, n, h, table, gravity, _eos()) if renormalised else wp.zeros(1, dtype=wp.vec2)
    edges = np.linspace(0, n, slices + 1).astype(int)
    row_first = wp.array(edges[:-1], dtype=int)
    written_end = wp.zeros(slices, dtype=int)
    for slot, (first, last) in enumerate(zip(edges[:-1], edges[1:])):
        wp.launch(kernel, dim=int(last - first),
                  inputs=[cs, _eos(), h, radius, alpha, beta, 0.01, delta, wp.vec2(*gravity), rate_rows, signal, written_end, bf,
                          empty_faces("cpu"), wp.zeros(1, dtype=wp.vec2), wp.zeros((slices, 1), dtype=wp.vec2),
                          shifting_sums(slices, 1, "cpu"), 0.0, table, gradient, alpha, slot, int(first)])
    wp.launch(running_max, dim=1, inputs=[written_end])
    dt_min = wp.full(1, 1.0e30, dtype=float)
    wp.launch(sum_rate_rows, dim=n, inputs=[rate_rows, row_first, written_end, cs.index, wp.vec2(*gravity), signal, h,
                                            drho, acc, dt_min, int(time_step)])
    assert not rate_rows.numpy().any()  # read rows are left cleared for the next pass
    out = drho.numpy().astype(np.float64), acc.numpy().astype(np.float64)
    order = cs.index.numpy()[:n]
    signal_of = np.empty(n)
    signal_of[order] = signal.numpy()[:n]
    if with_dt:
        c = np.empty(n)
        c[order] = cs.state.numpy()["c"][:n]
        return (*out, signal_of, c, float(dt_min.numpy()[0]))
    return (*out, signal_of) if with_signal else out


def _disordered_fluid(seed: int, width: float, height: float, dx: float):
    """A jittered lattice with random velocities and densities (1 %), and their Tait pressures
    (eq. 9: the solver derives the sound speed from the pair): x, v, rho, p, m."""
    rng = np.random.default_rng(seed)
    x = lattice(0, width, 0, height, dx)
    x = x + rng.uniform(-0.3, 0.3, x.shape) * dx
    n = len(x)
    v = rng.normal(0, 0.5, (n, 2))
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, n))
    e = _eos()
    p = e.b * ((rho / e.rho0) ** e.gamma - 1.0)
    return x, v, rho, p, rho * dx * dx


def _direct_rates(sm_w_grad, x, v, rho, m, p, h, alpha, beta, delta, c_of_rho, gravity, eps=0.01):
    """Eq. 8, 11-13 (and the delta-SPH term) summed over every ordered pair (a, b) in float64:
    the reference the one-evaluation-per-pair kernel must reproduce."""
    e = _eos()
    d = x[:, None, :] - x[None, :, :]
    r2 = (d ** 2).sum(-1)
    r = np.sqrt(r2)
    inside = (r < 3.0 * h) & (r > 0)
    grad = d * np.where(inside, sm_w_grad(r, h) / np.where(r > 0, r, 1), 0.0)[..., None]
    u = v[:, None, :] - v[None, :, :]
    ug = (u * grad).sum(-1)
    drho = (m[None, :] * ug).sum(1)
    ur = (u * d).sum(-1)
    mu = h * ur / (r2 + eps * h * h)
    c = c_of_rho(rho)
    pi = np.where(ur < 0, (-alpha * 0.5 * (c[:, None] + c[None, :]) * mu + beta * mu ** 2)
                  / (0.5 * (rho[:, None] + rho[None, :])), 0.0)
    coef = p[:, None] / rho[:, None] ** 2 + p[None, :] / rho[None, :] ** 2 + pi
    acc = -(m[None, :, None] * coef[..., None] * grad).sum(1) + np.asarray(gravity)
    if delta > 0:
        psi = (rho[:, None] - rho[None, :]) - e.rho0 / e.c0 ** 2 * (d @ np.asarray(gravity))
        drho += 2 * delta * h * e.c0 * ((m / rho)[None, :] * psi * (d * grad).sum(-1) / (r2 + eps * h * h)).sum(1)
    return drho, acc, np.where(inside, np.abs(mu), 0.0)


def _gaussian_dw(r, hh):  # dW/dr of paper eq. 4
    return -2 * (r / hh) * np.exp(-(r / hh) ** 2) / (np.pi * hh ** 3 * (1 - 10 * np.exp(-9.0)))


def _c_of_rho(rr):  # the Tait sound speed, c0 (rho / rho0)^((gamma - 1) / 2)
    e = _eos()
    return e.c0 * (rr / e.rho0) ** ((e.gamma - 1) / 2)


@pytest.mark.parametrize("slices, delta, cells_margin", [(1, 0.0, 1), (3, 0.0, 1), (1, 0.1, 1), (3, 0.1, 1),
                                                         (3, 0.0, -4), (11, 0.0, 1)])
def test_each_pair_once_equals_the_sum_over_every_pair(slices, delta, cells_margin):
    """The kernel evaluates a fluid pair once (by its lower position in cell order) and gives b
    its share; the result must be the plain double sum of eq. 8 and 11-13 over every ordered
    pair, to float32 round-off, also when the fluid is split into slices whose pairs cross
    (rows; with 11 slices of 13-14 particles a slice's neighbours reach past the next slice). Catches a wrong sign or mass in b's share of any term (continuity, pressure,
    artificial viscosity, the density diffusion), a lost or doubled pair, and a cell run that
    misses a cell: the last case has a grid 4 cells smaller than the fluid on every side, whose
    particles beyond it count in its border cells."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx = 0.02
    x, v, rho, p, m = _disordered_fluid(7, 0.3, 0.2, dx)
    h, g = 1.33 * dx, (0.0, -9.81)
    drho, acc, signal = _rates(sm, x, v, rho, m, p, h, gravity=g, delta=delta, slices=slices, with_signal=True,
                               cells_margin=cells_margin)
    ref_drho, ref_acc, mu_abs = _direct_rates(_gaussian_dw, x, v, rho, m, p, h, 0.1, 0.2, delta, _c_of_rho, g)
    np.testing.assert_allclose(drho, ref_drho, rtol=0, atol=2e-5 * np.abs(ref_drho).max())
    np.testing.assert_allclose(acc, ref_acc, rtol=0, atol=2e-5 * np.abs(ref_acc).max())
    # the time step's signal speed: the pass evaluating (a, b) takes max(c_a, c_b) + |mu_ab| for
    # both, so each particle's value lies between its own c_a and the largest over its pairs, and
    # the largest of all is that of every ordered pair, max_a (c_a + max_b |mu_ab|)
    c = _c_of_rho(rho)
    pair_signal = np.maximum(c[:, None], c[None, :]) + mu_abs
    assert np.all(signal >= c * (1 - 1e-6)) and np.all(signal <= pair_signal.max(1) * (1 + 1e-6))
    assert signal.max() == pytest.approx((c + mu_abs.max(1)).max(), rel=1e-6)
    assert signal.max() > 1.05 * c.max()  # the flow's mu matters here


@pytest.mark.parametrize("name", ["gaussian", "wendland"])
def test_pair_forces_conserve_momentum(name):
    """sum_a m_a du_a/dt = 0 without gravity and walls: every pair term is antisymmetric."""
    sm = SMOOTHING_FUNCTIONS[name]
    dx = 0.02
    x, v, rho, p, m = _disordered_fluid(1, 0.4, 0.3, dx)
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


DX_LATTICE = 0.01


def _renormalised_gradients(sm, x, rho, h, gravity=(0.0, -9.81), c0=20.0):
    """kernels/diffusion.py's <grad rho>^L of each point (all fluid, V = m / rho = dx^2), in the
    state's order."""
    radius = sm.support * h
    n = len(x)
    nb, grid = neighbour_set(x, rho=rho, m=rho * DX_LATTICE**2, radius=radius)
    cs = in_cell_order(nb, x, radius, _eos(c0))
    gradient = _density_gradients(sm, cs, n, h, wp.array(exp_table(), dtype=float), gravity, _eos(c0))
    out = np.empty((n, 2))
    out[cs.index.numpy()[:n]] = gradient.numpy()
    return out


def test_renormalised_density_gradient_is_exact_for_a_linear_field_where_the_support_is_cut():
    """<grad rho>^L (kernels/diffusion.py, eq. 1) of a linear density field is the field's gradient
    at every particle of a square patch, its edges and corners included, where the plain SPH
    gradient reads about half of it (a missing or transposed L_a fails here). A particle with one
    neighbour (M_a of rank one) falls back to the hydrostatic gradient rho0 g / c0^2."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx = DX_LATTICE
    x = lattice(0, 0.2, 0, 0.2, dx)
    x = x + np.random.default_rng(3).uniform(-0.1, 0.1, x.shape) * dx
    slope = np.array([40.0, -25.0])  # kg/m^4: not the hydrostatic direction
    gradient = _renormalised_gradients(sm, x, 1000.0 + x @ slope, 1.33 * dx)
    assert np.abs(gradient - slope).max() < 2e-3 * np.linalg.norm(slope)
    pair = np.array([[0.0, 0.0], [dx, 0.0]])
    lone = _renormalised_gradients(sm, pair, 1000.0 + pair @ slope, 1.33 * dx, gravity=(0.0, -9.81), c0=20.0)
    np.testing.assert_allclose(lone, [[0.0, -1000.0 * 9.81 / 400.0]] * 2, rtol=1e-5)


def test_renormalised_density_diffusion_leaves_any_linear_density_alone_at_a_free_surface():
    """delta-SPH's renormalised form (numerics.delta_form, eq. 2 of kernels/diffusion.py) adds
    nothing for a linear density field whatever its direction, at the patch's edges too, where the
    hydrostatic form, which removes only the hydrostatic part, moves mass across the cut support:
    the error that drains a slam's spray root. Both still pull a dense layer back."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx = DX_LATTICE
    x = lattice(0, 0.2, 0, 0.2, dx)
    n = len(x)
    h = 1.33 * dx
    rho = 1000.0 + x @ np.array([40.0, -25.0])
    m = rho * dx * dx
    zero = np.zeros((n, 2))
    d0, _ = _rates(sm, x, zero, rho, m, np.zeros(n), h, viscosity=False, gravity=(0.0, -9.81))
    d_hydro, _ = _rates(sm, x, zero, rho, m, np.zeros(n), h, viscosity=False, gravity=(0.0, -9.81), delta=0.1)
    d_renorm, _ = _rates(sm, x, zero, rho, m, np.zeros(n), h, viscosity=False, gravity=(0.0, -9.81), delta=0.1,
                         renormalised=True)
    edge = np.any((x < 1.5 * dx) | (x > 0.2 - 1.5 * dx), axis=1)
    spurious = np.abs(d_hydro - d0)[edge].max()
    assert spurious > 1.0  # kg/m^3/s: the hydrostatic form's flux across the cut
    assert np.abs(d_renorm - d0).max() < 1e-3 * spurious
    layer = np.abs(x[:, 1] - 0.105) < 0.5 * dx
    inside = np.all((x > 0.05) & (x < 0.15), axis=1)
    bumped = rho + np.where(layer, 10.0, 0.0)
    d_bump, _ = _rates(sm, x, zero, bumped, m, np.zeros(n), h, viscosity=False, gravity=(0.0, -9.81), delta=0.1,
                       renormalised=True)
    near = inside & ~layer & (np.abs(x[:, 1] - 0.105) < 1.5 * dx)
    assert np.all((d_bump - d0)[layer & inside] < 0) and np.all((d_bump - d0)[near] > 0)


def test_time_step_limit_taken_with_the_rates():
    """sum_rate_rows takes min_a of sqrt(h / |f_a|) and h / (c_a + max_b |mu_ab|) (Monaghan & Kos
    1999) over the completed rates, c_a = c0 (rho_a / rho0)^3 for gamma = 7 (eq. 9). Catches a
    limit taken before the rows are summed (a slice's share missing), one read at the wrong
    position (cell order against the state's), and a lost criterion: the state is built so that
    the acoustic criterion decides for some particles and the force criterion is checked on its
    own."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    dx = 0.02
    x, v, rho, p, m = _disordered_fluid(11, 0.3, 0.2, dx)
    h = 1.33 * dx
    drho, acc, _signal, c, dt = _rates(sm, x, v, rho, m, p, h, gravity=(0.0, -9.81), slices=3, with_dt=True)
    e = _eos()
    np.testing.assert_allclose(c, e.c0 * (rho / e.rho0) ** 3, rtol=1e-5)
    mu = _direct_rates(_gaussian_dw, x, v, rho, m, p, h, 0.1, 0.2, 0.0, _c_of_rho, (0.0, -9.81))[2].max(1)
    force = np.sqrt(h / np.linalg.norm(acc, axis=1))
    acoustic = h / (c + mu)
    assert dt == pytest.approx(min(force.min(), acoustic.min()), rel=1e-5)
    assert acoustic.min() < force.min()
    # at rest under a strong body force the force criterion decides (f > c^2 / h)
    drho2, acc2, _signal2, c2, dt2 = _rates(sm, x, 0 * v, rho, m, p, h, gravity=(0.0, -2.0e5), slices=3,
                                            with_dt=True)
    force2 = np.sqrt(h / np.linalg.norm(acc2, axis=1))
    assert force2.min() < (h / c2).min()
    assert dt2 == pytest.approx(force2.min(), rel=1e-5)


def test_time_step_limit_sees_the_pairs_with_ghosts():
    """Water falling uniformly onto the floor: its pairs among themselves have no relative
    velocity, only those with its mirror ghosts below the floor do (u_ab = 2 V), so the acoustic
    limit h / (c_a + max_b |mu_ab|) is set by the ghosts. The solver's dt_min against that limit
    (and the force limit) computed from the set in cell order by every fluid-ghost pair. Catches
    a time step that ignores the ghosts' mu (the rates pass takes a ghost pair's limit for its
    fluid particle alone)."""
    from warpsph.config import scene_from_dict
    from warpsph.simulation import Simulation
    from sph_fixtures import tank_dict

    scene = scene_from_dict(tank_dict(numerics__gravity=0.0, fluid__initial_pressure="hydrostatic"))
    sim = Simulation(scene)
    st, s, m = sim.state, sim.solver, sim.model
    st.v.fill_(wp.vec2(0.0, -2.0))
    s.eval_rates(st.x, st.v, st.rho)
    cs, n = s.neighbours.cell_ordered, s.n_fluid
    total = s.neighbours.total
    motion, state = cs.motion.numpy()[:total], cs.state.numpy()[:total]
    x, v, c = (a.astype(np.float64) for a in (motion["x"], motion["v"], state["c"]))
    d = x[:n, None, :] - x[None, :, :]
    r2 = (d ** 2).sum(-1)
    u = v[:n, None, :] - v[None, :, :]
    mu = np.abs(m.h * (u * d).sum(-1) / (r2 + scene.numerics.eps * m.h ** 2))
    mu = np.where((r2 < m.radius ** 2) & (r2 > 0), mu, 0.0)
    assert mu[:, :n].max() < 1e-6 * mu[:, n:].max()  # only the ghosts move relative to the water
    acoustic = m.h / (c[:n] + mu.max(1))
    force = np.sqrt(m.h / np.maximum(np.linalg.norm(s.accel.numpy().astype(np.float64), axis=1), 1e-12))
    assert acoustic.min() < 0.95 * m.h / c[:n].max() and acoustic.min() < force.min()
    assert float(s.dt_min.numpy()[0]) == pytest.approx(min(acoustic.min(), force.min()), rel=1e-5)


def test_the_pass_without_the_time_step_gives_the_same_rates_to_the_bit():
    """The rates pass and the sum specialised without the time step's limit (the
    predictor-corrector's corrector) give the same drho/dt and du/dt to the bit, and leave the
    signal speeds and dt_min alone (catches a rate computed inside the limit's branches)."""
    sm = SMOOTHING_FUNCTIONS["gaussian"]
    x, v, rho, p, m = _disordered_fluid(3, 0.2, 0.15, 0.01)
    h = 1.33 * 0.01
    drho, acc, signal, _c, dt = _rates(sm, x, v, rho, m, p, h, delta=0.1, slices=3, with_dt=True)
    drho_no, acc_no, signal_no, _c, dt_no = _rates(sm, x, v, rho, m, p, h, delta=0.1, slices=3, with_dt=True,
                                                   time_step=False)
    np.testing.assert_array_equal(drho_no, drho)
    np.testing.assert_array_equal(acc_no, acc)
    assert np.all(signal > 0.0) and 0.0 < dt < 1.0e30
    assert not signal_no.any() and dt_no == np.float32(1.0e30)
