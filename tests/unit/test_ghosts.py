"""Ghost particles (paper section 2.6): a fluid particle next to a wall sees a full kernel."""
import numpy as np
import pytest
import warp as wp

from warpsph.config import scene_from_dict
from warpsph.kernels.probes import shepard_pressure_kernel
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict


def _coverage(sim, points):
    m = sim.model
    st = sim.state
    sim.solver.neighbours.build(st.x, st.v, st.rho)
    pts = np.zeros((len(points), 3), dtype=np.float32)
    pts[:, :2] = points
    pa = wp.array(pts, dtype=wp.vec3)
    p = wp.zeros(len(points), dtype=float)
    cov = wp.zeros(len(points), dtype=float)
    wp.launch(shepard_pressure_kernel(m.smoothing), dim=len(points),
              inputs=[sim.solver.neighbours.cell_ordered, pa, m.h, m.radius, p, cov])
    return cov.numpy(), p.numpy()


@pytest.mark.parametrize("smoothing", ["gaussian", "wendland"])
@pytest.mark.parametrize("ghost_pressure", ["hydrostatic", "mirror"])
def test_fluid_next_to_walls_and_corners_sees_a_full_kernel(smoothing, ghost_pressure):
    scene = scene_from_dict(tank_dict(numerics__smoothing=smoothing, numerics__ghost_pressure=ghost_pressure))
    sim = Simulation(scene)
    x = sim.model.initial_x
    dx = sim.model.dx
    L = scene.tank.length
    first_row = x[:, 1] < dx
    first_col = x[:, 0] < dx
    last_col = x[:, 0] > L - dx
    deep = x[:, 1] < 0.5 * scene.fluid.depth  # away from the free surface
    groups = {
        "floor": first_row & ~first_col & ~last_col,
        "left wall": first_col & deep,
        "right wall": last_col & deep,
        "corners": first_row & (first_col | last_col),
    }
    for label, mask in groups.items():
        cov, _ = _coverage(sim, x[mask])
        assert mask.any()
        assert np.abs(cov - 1.0).max() < 0.02, (label, cov.min(), cov.max())


def test_without_ghosts_the_wall_kernel_is_truncated():
    """The same check with the floor removed shows the test is sensitive: about half a kernel."""
    scene = scene_from_dict(tank_dict(tank__walls=["left", "right"]))
    sim = Simulation(scene)
    x = sim.model.initial_x
    cov, _ = _coverage(sim, x[(x[:, 1] < sim.model.dx) & (x[:, 0] > 0.3) & (x[:, 0] < 0.7)])
    assert cov.max() < 0.75


def test_hydrostatic_ghosts_continue_the_pressure_through_the_floor():
    sim = Simulation(scene_from_dict(tank_dict()))
    st = sim.state
    sim.solver.neighbours.build(st.x, st.v, st.rho)
    n = sim.model.n_fluid
    ng = sim.solver.neighbours.n_ghost
    xg = sim.solver.nb.x.numpy()[n:n + ng]
    pg = sim.solver.nb.p.numpy()[n:n + ng]
    below = xg[:, 1] < 0
    g, H = 9.81, sim.scene.fluid.depth
    # below the floor the ghost pressure keeps rising with depth at about rho0 g
    np.testing.assert_allclose(pg[below], 1000.0 * g * (H - xg[below, 1]), rtol=0.01)
    # ghost velocities of a fluid at rest are zero; ghost count is what the geometry implies
    assert ng > 0 and np.all(sim.solver.nb.v.numpy()[n:n + ng] == 0)


def test_the_interior_box_skips_only_particles_that_no_wall_concerns():
    """The wall passes skip the particles inside Walls' interior box. With the box emptied they
    must emit the same ghosts and apply the same safeguard, for a cloud that reaches into every
    wall's band and its corners and beyond the walls; a box one support radius too large (which
    would skip particles that have an image) is caught. A sloped wall leaves the box empty."""
    from dataclasses import replace

    from warpsph.neighbours import interior_box

    sim = Simulation(scene_from_dict(tank_dict()))
    m, st, pipe = sim.model, sim.state, sim.solver.neighbours
    rng = np.random.default_rng(3)
    n, L, r = m.n_fluid, sim.scene.tank.length, m.radius
    cloud = np.column_stack([rng.uniform(-0.3 * r, L + 0.3 * r, n), rng.uniform(-0.3 * r, 0.5, n)])
    cloud[:8] = [[r, 0.2], [L - r, 0.2], [0.3, r], [r, r], [L - r, r], [0.0, 0.2], [L, 0.3], [0.5, 0.0]]  # the edges
    st.x.assign(cloud.astype(np.float32))
    st.v.assign(rng.normal(size=(n, 2)).astype(np.float32))

    def ghosts_and_safeguard(walls):
        pipe.walls = sim.solver.walls = walls
        pipe.build(st.x, st.v, st.rho)
        k = slice(n, n + pipe.n_ghost)
        ghosts = np.column_stack([pipe.nb.x.numpy()[k, :2], pipe.nb.v.numpy()[k], pipe.nb.p.numpy()[k]])
        x, v = wp.clone(st.x), wp.clone(st.v)
        sim.solver.wall_reflections.zero_()
        sim.solver.enforce_impermeability(x, v)
        order = np.lexsort(ghosts.T[::-1])
        return ghosts[order], x.numpy(), v.numpy(), int(sim.solver.wall_reflections.numpy()[0])

    walls = sim.solver.walls
    empty = replace(walls, interior_lo=wp.vec2(1e30, 1e30), interior_hi=wp.vec2(-1e30, -1e30))
    with_box, without = ghosts_and_safeguard(walls), ghosts_and_safeguard(empty)
    assert with_box[3] > 0 and len(with_box[0]) > 0  # the cloud does cross the walls
    for a, b in zip(with_box, without):
        np.testing.assert_array_equal(a, b)
    too_large = replace(walls, interior_lo=walls.interior_lo - wp.vec2(r, r), interior_hi=walls.interior_hi + wp.vec2(r, r))
    assert len(ghosts_and_safeguard(too_large)[0]) < len(without[0])

    lo, hi = interior_box([[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [-0.6, 0.8]], 0.05)
    assert lo[0] > hi[0] and lo[1] > hi[1]


@pytest.mark.parametrize("symmetric", [0, 1])
def test_no_slip_ghosts_carry_the_velocity_that_vanishes_on_the_wall(symmetric):
    """tank.ghost_velocity = 'no_slip' (Colagrossi & Landrini 2003): behind a wall a ghost carries
    -u, behind two (a corner) +u; a symmetry plane keeps the mirror. The default 'mirror' flips
    only the normal component. A stream (U, V) fills the tank, so each ghost's parent velocity is
    known without knowing its parent. Catches the flag ignored, a lost sign or a corner composed
    wrongly, and a no-slip symmetry plane."""
    U, V = 0.7, -0.3
    seen = {}
    for ghost_velocity in ("mirror", "no_slip"):
        sim = Simulation(scene_from_dict(tank_dict(tank__ghost_velocity=ghost_velocity, tank__symmetric=symmetric)))
        st, pipe = sim.state, sim.solver.neighbours
        st.v.fill_(wp.vec2(U, V))
        pipe.build(st.x, st.v, st.rho)
        k = slice(sim.model.n_fluid, sim.model.n_fluid + pipe.n_ghost)
        xg, vg = pipe.nb.x.numpy()[k, :2], pipe.nb.v.numpy()[k]
        L = sim.scene.tank.length
        behind_left, behind_right, below = xg[:, 0] < 0.0, xg[:, 0] > L, xg[:, 1] < 0.0
        seen[ghost_velocity] = {
            "left": vg[behind_left & ~below], "right": vg[behind_right & ~below], "floor": vg[below & ~behind_left & ~behind_right],
            "left corner": vg[below & behind_left], "right corner": vg[below & behind_right]}
        assert all(len(v) for v in seen[ghost_velocity].values()), {w: len(v) for w, v in seen[ghost_velocity].items()}
    mirror = {"left": (-U, V), "right": (-U, V), "floor": (U, -V), "left corner": (-U, -V), "right corner": (-U, -V)}
    held = {"left": (-U, -V), "right": (-U, -V), "floor": (-U, -V), "left corner": (U, V), "right corner": (U, V)}
    if symmetric:  # the left wall is a symmetry plane: a mirror, also in the corner it makes with the floor
        held.update({"left": (-U, V), "left corner": (U, -V)})
    for ghost_velocity, expected in (("mirror", mirror), ("no_slip", held)):
        for wall, v in seen[ghost_velocity].items():
            np.testing.assert_allclose(v, np.broadcast_to(expected[wall], v.shape), atol=1e-6,
                                       err_msg=f"{ghost_velocity} ghosts behind the {wall}")


def test_no_slip_ghosts_brake_a_stream_along_the_floor_through_the_artificial_viscosity():
    """Without gravity, a uniform stream along the floor is an exact steady state over mirror
    (free-slip) ghosts: every pair's relative velocity vanishes. Over no-slip ghosts the artificial
    viscosity (eq. 12, no laminar term) brakes the rows within a support radius of the floor, the
    first row most, and leaves the rows beyond it untouched. Catches no-slip velocities that reach
    the continuity or pressure of the bulk, or a braking that pushes the water on."""
    U = 0.5
    accel = {}
    for ghost_velocity in ("mirror", "no_slip"):
        scene = scene_from_dict(tank_dict(tank__ghost_velocity=ghost_velocity, numerics__gravity=0.0,
                                          numerics__alpha=0.1, fluid__initial_pressure="hydrostatic"))
        sim = Simulation(scene)
        st = sim.state
        x = st.x.numpy()
        st.v.fill_(wp.vec2(U, 0.0))
        sim.solver.eval_rates(st.x, st.v, st.rho)
        accel[ghost_velocity] = sim.solver.accel.numpy()
    dx, radius = sim.model.dx, sim.model.radius
    middle = (x[:, 0] > 0.3) & (x[:, 0] < 0.7) & (x[:, 1] < 0.5 * scene.fluid.depth)
    np.testing.assert_array_equal(accel["mirror"][middle], 0.0)
    first_row = middle & (x[:, 1] < dx)
    second_row = middle & (x[:, 1] > dx) & (x[:, 1] < 2 * dx)
    beyond = middle & (x[:, 1] > radius)
    a_first, a_second = accel["no_slip"][first_row, 0].mean(), accel["no_slip"][second_row, 0].mean()
    assert a_first < a_second < 0.0, (a_first, a_second)
    np.testing.assert_array_equal(accel["no_slip"][beyond], 0.0)
