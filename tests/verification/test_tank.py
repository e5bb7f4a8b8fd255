"""Short still-tank runs: the water stays at the EOS hydrostatic pressure and inside the tank."""
import numpy as np
import pytest

from warpsph.config import scene_from_dict
from warpsph.initial import eos_hydrostatic_pressure
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict


def _run_tank(t_end, **over):
    d = tank_dict(**over)
    d["probes"] = [{"name": "p_mid", "x": 0.5, "y": 0.25}, {"name": "p_low", "x": 0.5, "y": 0.05},
                   {"name": "p_wall", "x": 0.05, "y": 0.1}]
    scene = scene_from_dict(d)
    sim = Simulation(scene)
    samples = []
    while sim.state.time < t_end:
        sim.advance()
        if sim.state.step % 5 == 0:
            values = sim.sample_probes()
            samples.append([sim.probe_time, *values])
    return sim, np.array(samples)


@pytest.mark.parametrize("integrator", ["predictor_corrector", "verlet", "pec"])
def test_still_tank_holds_hydrostatic_pressure(integrator):
    sim, s = _run_tank(0.6, numerics__integrator=integrator)
    H = sim.scene.fluid.depth
    depth = np.array([H - 0.25, H - 0.05, H - 0.1])
    ref = eos_hydrostatic_pressure(depth, 1000.0, sim.scene.fluid.sound_speed, 7.0, 9.81)
    late = s[:, 0] > 0.4
    mean = s[late, 1:].mean(axis=0)
    # coarse (20 /m, 10 particles over the depth): within 1 % of the EOS hydrostatic pressure
    np.testing.assert_allclose(mean, ref, rtol=0.01)
    assert sim.check_health()["outside"] == 0
    v = np.linalg.norm(sim.state.v.numpy(), axis=1)
    assert v.max() < 0.05 * np.sqrt(9.81 * H)


def test_shifting_leaves_a_still_tank_still():
    """Particle shifting scales with the local speed, so a tank at rest keeps its lattice and its
    hydrostatic pressure (the top row is a free surface: shifted only along it)."""
    sim, s = _run_tank(0.6, numerics__shifting=6.0)
    H = sim.scene.fluid.depth
    ref = eos_hydrostatic_pressure(np.array([H - 0.25, H - 0.05, H - 0.1]), 1000.0,
                                   sim.scene.fluid.sound_speed, 7.0, 9.81)
    np.testing.assert_allclose(s[s[:, 0] > 0.4, 1:].mean(axis=0), ref, rtol=0.01)
    moved = np.linalg.norm(sim.state.x.numpy() - sim.model.initial_x, axis=1)
    assert moved.max() < 0.05 * sim.model.dx


def test_paper_ghosts_let_the_bottom_layer_sag():
    """The paper's ghost variant (P_g = P_a) is kept as an option so the difference shows: its
    mirror pressure lacks the hydrostatic increase below the floor, so the bottom layer sinks
    towards the floor, while the hydrostatic ghosts hold it at dx/2."""
    sim_h, _ = _run_tank(1.0)
    sim_m, s_m = _run_tank(1.0, numerics__ghost_pressure="mirror")
    dx = sim_h.model.dx
    assert np.isfinite(s_m).all()
    assert sim_h.state.x.numpy()[:, 1].min() > 0.4 * dx
    assert sim_m.state.x.numpy()[:, 1].min() < 0.25 * dx


def test_two_cpu_threads_give_identical_results():
    """The neighbour passes split over two threads change nothing: the fluid's slices and the
    rows of their sums do not depend on the thread count (solver.SUM_SLICES)."""
    runs = []
    for threads in (1, 2):
        sim, s = _run_tank(0.1, numerics__cpu_threads=threads)
        runs.append((sim.state.x.numpy().copy(), sim.state.rho.numpy().copy(), s))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_array_equal(runs[0][2], runs[1][2])
