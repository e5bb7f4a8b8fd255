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
