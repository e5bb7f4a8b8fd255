"""Short runs with bodies: buoyancy, force cross-check, moving sensors, half vs full domain."""
import numpy as np
import pytest

from warpsph.config import load_scene_file, scene_from_dict
from warpsph.scenes import scene_path
from warpsph.simulation import Simulation
from sph_fixtures import tank_dict


BOX = [[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]]
# the box with a 0.1 m x 0.1 m arch cut into its bottom: two concave corners, water inside the arch
ARCH = [[-0.15, -0.15], [-0.05, -0.15], [-0.05, -0.05], [0.05, -0.05], [0.05, -0.15], [0.15, -0.15],
        [0.15, 0.15], [-0.15, 0.15]]


def _body_in_water(vertices=BOX, boundary="auto", res=40.0):
    d = tank_dict(numerics__resolution=res)
    d["tank"]["length"] = 1.2
    d["fluid"].update(width=1.2, depth=0.5)
    d["bodies"] = [{"name": "box", "shape": "polygon", "vertices": vertices, "position": [0.6, 0.5],
                    "motion": "fixed", "carve": True, "boundary": boundary}]
    return Simulation(scene_from_dict(d))


def _hydrostatic_lift(sim) -> float:
    """The vertical force of the model's own hydrostat (the Tait law's P(depth), initial.py) on
    the body's faces: -sum P n_y ds, the buoyancy of a body held in still water."""
    from warpsph.bodies import faces_of
    from warpsph.initial import eos_hydrostatic_pressure

    m = sim.model
    f = m.scene.fluid
    p0, t, n, length = faces_of(m.bodies.vertices[0] + m.bodies.position0[0])
    s = (np.arange(200) + 0.5) / 200
    lift = 0.0
    for a, tf, nf, lf in zip(p0, t, n, length):
        depth = np.maximum(f.depth - (a[1] + s * lf * tf[1]), 0.0)
        p = eos_hydrostatic_pressure(depth, f.density, f.sound_speed, f.gamma, m.scene.numerics.gravity)
        lift -= float(np.mean(p)) * lf * nf[1]
    return lift


@pytest.mark.parametrize("vertices,boundary", [(BOX, "mirror"), (BOX, "particles"), (ARCH, "particles")],
                         ids=["box-mirror", "box-particles", "arch-particles"])
def test_fixed_body_feels_its_buoyancy_and_pressure_integral_agrees(vertices, boundary):
    """A body held half in still water: the momentum-exchange force is the buoyancy of the Tait
    hydrostat within 2 % (a sign error in the gravity term of the boundary particles' pressure
    extrapolation is off by 9 %; mirror ghosts left on a particles body double the force),
    and the integral of the face pressure agrees with it (steady case) within 3 %. The arch's
    concave corners are where mirror ghosts cannot be used."""
    sim = _body_in_water(vertices, boundary)
    forces, fp = [], []
    while sim.state.time < 0.8:
        sim.advance()
        if sim.state.step % 10 == 0 and sim.state.time > 0.3:
            sim.sample_probes()
            forces.append(sim.probes.bodies.last["force"][0].copy())
            fp.append(sim.probes.bodies.last["force_pressure"][0].copy())
    buoyancy = _hydrostatic_lift(sim)
    f = np.mean(forces, axis=0)
    p = np.mean(fp, axis=0)
    assert abs(f[1] / buoyancy - 1) < 0.02, (f, buoyancy)
    assert abs(f[0]) < 0.01 * buoyancy
    assert abs(p[1] / f[1] - 1) < 0.03, (p, f)
    health = sim.check_health()
    assert health["wall_reflections"] == 0
    if boundary == "particles":
        assert health["body_reflections"] == 0


def test_sensors_move_with_the_body():
    d = tank_dict(numerics__resolution=20.0)
    d["tank"]["height"] = 1.0
    d["bodies"] = [{"name": "w", "shape": "wedge", "beam": 0.3, "deadrise": 20.0, "side_height": 0.1,
                    "position": [0.5, 0.62], "motion": "prescribed", "velocity": [0.0, -1.0],
                    "sensors": [{"name": "S1", "face": 0, "distance": 0.05}]}]
    sim = Simulation(scene_from_dict(d))
    mon = sim.probes.bodies
    local = mon.sensor_local[0]
    expected_local = 0.05 * np.array([np.cos(np.radians(20)), np.sin(np.radians(20))])
    np.testing.assert_allclose(local, expected_local, atol=1e-12)
    samples = []
    while sim.state.time < 0.2:
        sim.advance()
        if sim.state.step % 5 == 0:
            value = sim.sample_probes()[0]
            samples.append((sim.state.time, mon.last["position"][0].copy(), value))
    t0, pos0, p0 = samples[0]
    t1, pos1, _ = samples[-1]
    # the body (and with it the sensor) moved down at 1 m/s
    assert pos1[1] - pos0[1] == pytest.approx(-(t1 - t0), rel=1e-3)
    assert p0 == 0.0  # in the air before contact (what it reads once wet: test_physics_regression)


@pytest.mark.parametrize("name", ["wedge15"])
def test_half_and_full_domain_agree_on_the_slamming_force(name):
    """Symmetry plane: the half domain reproduces the full tank's force on the wedge (coarse)."""
    peaks = {}
    for half in (1, 0):
        scene = load_scene_file(scene_path(name), ["numerics.resolution=40", f"parameters.half={half}",
                                                   "parameters.after_impact=0.02"])
        sim = Simulation(scene)
        forces = []
        while sim.state.time < scene.run.t_end:
            sim.advance()
            if sim.state.step % 2 == 0:
                sim.sample_probes()
                rec = sim.probes.bodies.last
                forces.append((sim.state.time, rec["force"][0, 1], rec["force"][0, 0]))
        f = np.array(forces)
        window = f[:, 0] > scene.run.t_end - 0.02
        peaks[half] = (f[window, 1].mean(), np.abs(f[window, 2]).max())
    assert peaks[1][0] > 500.0
    assert abs(peaks[0][0] / peaks[1][0] - 1) < 0.05, peaks
    assert peaks[0][1] < 0.05 * peaks[0][0]  # the full domain is symmetric too: no side force


def test_reusing_the_probe_neighbour_set_changes_nothing():
    """A probe sample builds the neighbour set from the state; the next step's first evaluation
    keeps it instead of rebuilding it. The run must be bit-identical to one that rebuilds."""
    # c0 = 60 m/s (half the scene's) doubles the step, so 150 steps reach the water
    scene = load_scene_file(scene_path("wedge15"), ["numerics.resolution=40", "numerics.cpu_threads=1",
                                                    "parameters.gap=0.02", "fluid.sound_speed=60",
                                                    "numerics.profile=paper"])  # predictor-corrector
    reusing, rebuilding = Simulation(scene), Simulation(scene)
    steps = 150  # the apex is 8 mm (a third of dx) into the water by then
    for _ in range(steps):
        reusing.advance()
        rebuilding.advance()
        a = reusing.sample_probes()  # marks the set for reuse
        b = rebuilding.probes.sample(rebuilding.solver, rebuilding.state)  # does not
        assert np.array_equal(a, b)
    assert reusing.probes.builds_neighbours
    assert rebuilding.solver.neighbours.builds - reusing.solver.neighbours.builds == steps - 1
    assert reusing.state.body.pos.numpy()[0][1] < scene.fluid.depth - 0.005  # in the water
    assert np.array_equal(reusing.state.x.numpy(), rebuilding.state.x.numpy())
    assert np.array_equal(reusing.state.body.vel.numpy(), rebuilding.state.body.vel.numpy())


def test_pec_probes_keep_the_set_of_its_mid_point_evaluation():
    """pec evaluates only the mid-point y* of a step; its probes sample y* (at t + dt/2) from the
    set that evaluation built: one build a step (plus two per MLS re-initialisation), and the same
    values as a sample that rebuilds the set of y*."""
    scene = load_scene_file(scene_path("wedge15"), ["numerics.resolution=40", "numerics.cpu_threads=1",
                                                    "parameters.gap=0.02", "fluid.sound_speed=60",
                                                    "numerics.profile=fast", "run.probe_every=1"])
    assert scene.numerics.integrator == "pec"
    keeping, rebuilding = Simulation(scene), Simulation(scene)
    steps = 150
    for _ in range(steps):
        t0 = keeping.state.time
        keeping.advance()
        rebuilding.advance()
        a = keeping.sample_probes()
        mid, t_mid, _unchanged = rebuilding.integrator.probe_state(rebuilding.state)
        b = rebuilding.probes.sample(rebuilding.solver, mid, unchanged=False)
        assert np.array_equal(a, b)
        assert t0 < keeping.probe_time == t_mid < keeping.state.time
        assert keeping.probe_time == pytest.approx(0.5 * (t0 + keeping.state.time), rel=1e-12)
    # the first step's y^0, then y* each step; an MLS re-initialisation builds the state's set,
    # so the sample after it builds y*'s again
    reinits = steps // scene.numerics.reinit_every
    assert keeping.solver.neighbours.builds == 1 + steps + 2 * reinits
    assert rebuilding.solver.neighbours.builds == keeping.solver.neighbours.builds + steps - reinits
    assert np.array_equal(keeping.state.x.numpy(), rebuilding.state.x.numpy())


def _validated_section(name, tmp_path, after_impact):
    """The named section at 50 /m, run and scored as `warpsph validate` does (with its plain
    counterpart run beside it)."""
    from warpsph.runner import run
    from warpsph.validate import validate_run

    scene = load_scene_file(scene_path(name), ["numerics.resolution=50", f"parameters.after_impact={after_impact}",
                                               "run.frame_rate=100"])
    run(scene, tmp_path / "run", progress=False, usd=False)
    return validate_run(name, tmp_path / "run", plots=False)[0]


def test_side_plate_wedge_is_the_plain_wedge_until_the_plates_wet(tmp_path):
    """wedge25_sideplates at 50 /m to 30 ms after impact, validated as `warpsph validate` does:
    until its plates carry load its force is the plain wedge's run with the same settings within
    2 % (a plate's boundary particles pushing through the air gap, or the concave corner's
    particles reaching the wedge's water, would show), the plates then wet and carry load (the
    section's force exceeds the plain wedge's), and no water ends inside the body."""
    metrics = _validated_section("wedge25_sideplates", tmp_path, after_impact=0.03)
    # at 50 /m the kernel radius (0.08 m) reaches across most of the plates' 0.06 m clearance, so
    # they take load early (13 ms after impact; 40 /m: 7 ms)
    assert metrics["t_wet_after_impact"] is not None and metrics["t_wet_after_impact"] > 0.01
    assert metrics["force_deviation_before_wetting"] <= 0.02
    assert metrics["particles_inside_body_at_end"] == 0
    section = metrics["peak_deceleration_section"]  # after the plates wet
    plain = metrics["peak_deceleration_plain_wedge"]
    assert section > 1.2 * plain, (section, plain)
    assert metrics["pass"]


def test_catamaran_is_its_demihulls_until_the_tunnel_water_meets_the_bow(tmp_path):
    """catamaran at 50 /m to 60 ms after impact, validated as `warpsph validate` does: until the
    water rising in the tunnel loads the centre bow or the wet deck, its force is that of the
    demihulls alone (the same hull without the bow, its deck raised) within 2 %; the wet-deck
    slam then decelerates it harder than anything before; no water ends inside the body."""
    metrics = _validated_section("catamaran", tmp_path, after_impact=0.06)
    # at 50 /m the kernel radius (0.08 m) exceeds the bow's 0.06 m clearance above the keels: the
    # bow takes load 8 ms after impact, long before the water reaches it (at 100 /m: later)
    assert metrics["t_wet_after_impact"] is not None and metrics["t_wet_after_impact"] > 0.005
    assert metrics["force_deviation_before_wetting"] <= 0.02
    assert metrics["particles_inside_body_at_end"] == 0
    assert metrics["peak_deceleration_section"] > 2.0 * metrics["peak_deceleration_demihulls_alone"]
    assert metrics["sensors"]["D1"]["peak_kPa"] > metrics["sensors"]["H1"]["peak_kPa"]
    assert metrics["pass"]
