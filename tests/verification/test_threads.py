"""The CPU thread count changes nothing, to the bit: the fluid is cut into a fixed number of
slices (solver.SUM_SLICES) whatever the thread count, and every sum a particle adds to another's
(the rates of a fluid pair's second particle, the body force, the face-bin wall pressure) goes
into its slice's row, reduced after the launch in row order.

Warp's CPU atomic_add is a plain read-modify-write, atomic within a launch but not across the
Python threads that run slices of the fluid at once: a shared row would lose updates whenever
two slices add to the same particle or body at the same time, and the result would depend on
timing. The synthetic kernel below, all contention, loses 30-50 % of them through a shared row."""
import numpy as np
import warp as wp

from sph_fixtures import tank_dict
from warpsph import runner
from warpsph.config import load_scene_file, scene_from_dict
from warpsph.io.hdf5 import read_probes
from warpsph.kernels import reduce
from warpsph.scenes import scene_path
from warpsph.simulation import Simulation

# Shallow water under a constant-speed wedge: the fluid is ordered row by row from the floor, so
# with 2 or 3 threads the slice boundaries lie among the particles that touch the wedge.
SHALLOW_WEDGE = ["numerics.resolution=60", "parameters.depth=0.1", "parameters.after_impact=0.03",
                 "tank.length=0.6", "fluid.width=0.6",
                 "run.frame_rate=0"]


def _body_series(tmp_path, threads):
    scene = load_scene_file(scene_path("wedge15_cv"), [*SHALLOW_WEDGE, f"numerics.cpu_threads={threads}"])
    out = tmp_path / f"t{threads}"
    runner.run(scene, out, progress=False, usd=False)
    return read_probes(out / "run.h5")["bodies"]["wedge"]


@wp.kernel
def _add_ones(rows: wp.array2d(dtype=wp.vec2), column: wp.array(dtype=int), slot: int, first: int):
    i = wp.tid()
    for k in range(20000):  # back-to-back read-modify-writes of one sum: the worst contention
        wp.atomic_add(rows, slot, column[(i + k) % 7], wp.vec2(1.0, 1.0))  # (an index the compiler cannot fold)


def test_sliced_sums_are_exact_under_contention():
    """The mechanism the rates kernel relies on: a row per slice, summed after the launch. A
    shared row loses a large part of these updates when the two slices overlap in time."""
    sim = _immersed_block(2)
    solver = sim.solver
    rows = wp.zeros((len(solver.slices), 1), dtype=wp.vec2, device="cpu")
    total = wp.zeros(1, dtype=wp.vec2, device="cpu")
    column = wp.zeros(7, dtype=int, device="cpu")
    for _ in range(5):
        rows.zero_()
        solver._launch_sliced(_add_ones, [rows, column], slot=True)
        wp.launch(reduce.sum_rows, dim=1, inputs=[rows, total], device="cpu")
        assert total.numpy()[0, 0] == 20000.0 * solver.n_fluid  # exact in float32 (< 2^24)


def _immersed_block(threads):
    """A fixed square body in the middle of a small tank: nearly every particle lies within the
    kernel support of a face, so the threads add to the same body-force sum all the time."""
    d = tank_dict(tank__length=0.3, tank__height=0.3, fluid__width=0.3, fluid__depth=0.3,
                  numerics__resolution=60.0, numerics__cpu_threads=threads)
    d["bodies"] = [{"name": "block", "shape": "polygon", "motion": "fixed", "carve": True,
                    "vertices": [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]],
                    "position": [0.15, 0.15]}]
    return Simulation(scene_from_dict(d), "cpu")


def test_sums_over_threads_lose_no_update_under_contention():
    one, many = _immersed_block(1), _immersed_block(2)
    assert many.solver.team is not None and len(many.solver.slices) > 1
    st = many.state
    rng = np.random.default_rng(3)
    rho = st.rho.numpy() * (1.0 + 0.01 * rng.standard_normal(st.rho.shape)).astype(np.float32)
    for sim in (one, many):  # a pressure field with structure, so every face bin gets a force
        sim.state.rho.assign(rho)
    one.solver.eval_rates(one.state.x, one.state.v, one.state.rho, one.state.body)
    force, wall = one.solver.body_force.numpy().copy(), one.solver.wall_force.numpy().copy()
    assert np.abs(force).max() > 1.0 and np.count_nonzero(np.abs(wall).sum(axis=1)) > 20
    for _ in range(30):  # lost updates need two threads in the same read-modify-write: repeat
        many.solver.eval_rates(st.x, st.v, st.rho, st.body)
        np.testing.assert_array_equal(many.solver.body_force.numpy(), force)
        np.testing.assert_array_equal(many.solver.wall_force.numpy(), wall)


def test_body_force_and_wall_pressure_do_not_depend_on_the_thread_count(tmp_path):
    one, many = _body_series(tmp_path, 1), _body_series(tmp_path, 2)
    np.testing.assert_array_equal(many["time"], one["time"])  # prescribed motion: the same steps
    force = one["force"][:, 1]
    assert force.max() > 50.0  # N/m: the wedge is wet, the comparison means something
    np.testing.assert_array_equal(many["force"], one["force"])
    np.testing.assert_array_equal(many["wall_pressure"], one["wall_pressure"])


def _shifted_state(threads: int):
    scene = load_scene_file(scene_path("dambreak_square"), ["numerics.resolution=20/a", "numerics.shifting=6",
                                                              f"numerics.cpu_threads={threads}"])
    sim = Simulation(scene)
    for _ in range(150):  # the column falls and spreads: the shift moves particles across slices
        sim.advance()
    return sim, [a.numpy().copy() for a in (sim.state.x, sim.state.v, sim.state.rho)]


def test_the_particle_shifting_does_not_depend_on_the_thread_count():
    """The shifting's sums are taken in the rates pass, a pair's share for its second particle
    in the row of the slice: with one or two threads the shifted state is the same to the bit
    (a row shared by the threads would lose shares and differ)."""
    one, state_one = _shifted_state(1)
    many, state_many = _shifted_state(2)
    assert one.solver.has_shifting and many.solver.team is not None
    assert np.abs(state_one[0] - one.model.initial_x).max() > 0.1 * one.model.dx  # the column has moved
    for a, b in zip(state_one, state_many):
        np.testing.assert_array_equal(a, b)
