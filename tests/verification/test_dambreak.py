"""Dam break at coarse resolution: initial pressure, monotonic front, validate command."""
import json

import numpy as np
from typer.testing import CliRunner

from warpsph.cli import app
from warpsph.config import load_scene_file
from warpsph.initial import initial_fluid
from warpsph.scenes import scene_path
from warpsph.theory.dambreak import dam_break_initial_pressure


def test_initial_pressure_is_free_on_the_faces_and_near_hydrostatic_at_the_back_wall():
    scene = load_scene_file(scene_path("dambreak"), ["numerics.resolution=40"])
    dx = 1.0 / scene.numerics.resolution
    x, p, rho, m = initial_fluid(scene, dx)
    H, L, rho0, g = scene.fluid.depth, scene.fluid.width, 1000.0, 9.81
    top = x[:, 1] > H - dx
    face = x[:, 0] > L - dx
    # the outermost particles sit dx/2 inside the free faces: P there is O(rho g dx/2), not rho g H
    assert p[top].max() < rho0 * g * dx
    # (largest at the foot of the face, where the pressure gradient is steepest: 0.036 rho g H here)
    assert p[face].max() < 0.05 * rho0 * g * H
    # at the back wall the Laplace solution is the hydrostatic pressure less the lowest mode
    wall = x[:, 0] < dx
    np.testing.assert_allclose(p[wall], dam_break_initial_pressure(x[wall, 0], x[wall, 1], L, H, rho0, g))
    hydro = rho0 * g * (H - x[wall, 1])
    assert np.all(p[wall] <= hydro + 1e-9) and np.all(p[wall] > 0.9 * hydro - 0.01 * rho0 * g * H)
    # masses follow the initial density (m = rho dx^2): the first re-initialisation keeps the field
    np.testing.assert_allclose(m, rho * dx * dx)


def test_validate_writes_metrics_and_names_missing_reference(tmp_path, monkeypatch):
    out = tmp_path / "dbs"
    runner = CliRunner()
    res = runner.invoke(app, ["validate", "dambreak_square", "--set", "numerics.resolution=10/a", "--t-end", "0.263",
                                   "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["front"]["primary"]["rms_rel_Z_shifted"] >= 0 and "run" in metrics
    assert (out / "martin_moyce.png").stat().st_size > 1000
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.setenv("WARPSPH_REFERENCE", str(empty))
    res = runner.invoke(app, ["validate", "dambreak_square", "--out", str(out)])
    assert res.exit_code == 2 and "reference data missing" in res.output and "mm1952" in res.output
    assert "Traceback" not in res.output


def test_validate_a_run_too_short_for_the_reference_is_a_clear_error(tmp_path):
    out = tmp_path / "short"
    res = CliRunner().invoke(app, ["validate", "dambreak_square", "--set", "numerics.resolution=10/a",
                                   "--t-end", "0.03", "--out", str(out), "-q", "--no-plots"])
    assert res.exit_code == 2, res.output
    assert "cannot score the run" in res.output and "mm1952" in res.output and "Traceback" not in res.output
    assert (out / "run.h5").exists()


def test_validate_dambreak_reports_both_sensor_placements(tmp_path):
    """A coarse MARIN run past the first impact: both sensor faces are reported, only the nominal
    one is scored (`pass`), and the top-edge face (lower on the wall) sees the water first."""
    out = tmp_path / "db"
    res = CliRunner().invoke(app, ["validate", "dambreak", "-r", "10", "--t-end", "1.0", "--out", str(out),
                                   "-q", "--no-plots"])
    assert res.exit_code == 0, res.output
    assert "sensor top at 0.16 m" in res.output
    metrics = json.loads((out / "metrics.json").read_text())
    nominal, top = metrics["simulated"], metrics["sensor_top_at_016"]["simulated"]
    assert top["first_impact_tstar"] is not None and nominal["first_impact_tstar"] is not None
    assert top["first_impact_tstar"] <= nominal["first_impact_tstar"]
    assert set(metrics["sensor_top_at_016"]["plateau_mean_Pstar"]) == {"buchner2002", "zhou1999"}


def test_no_slip_ghosts_keep_pysph_s_dam_break_stable_through_the_far_wall_impact(tmp_path):
    """PySPH's dam break (tools/bench_peer.py: a 1 x 2 m column in a 4 m tank, alpha 0.1) at dx
    0.06 m over no-slip ghosts, to 1 s: the surge runs along the floor that brakes it and hits the
    far wall at about 0.65 s. With pec (the fast profile) the run neither blows up nor lets its
    time step collapse: measured, the step stays above 0.43 of the first (3 157 steps); with
    Verlet, which the scene schema refuses with no-slip ghosts since, it fell to 0.024 of it after
    0.86 s and the run blew up. The bound, a quarter, catches such a collapse."""
    from warpsph.config import scene_from_dict
    from warpsph.io.hdf5 import read_probes
    from warpsph.runner import run

    scene = scene_from_dict({
        "name": "pysph_dam_break_2d",
        "tank": {"length": 4.0, "height": 4.0, "walls": ["left", "right", "floor"], "ghost_velocity": "no_slip"},
        "fluid": {"width": 1.0, "depth": 2.0, "sound_speed": 10 * np.sqrt(2 * 9.81 * 2.0), "initial_pressure": "dam_break"},
        "numerics": {"resolution": 1 / 0.06, "alpha": 0.1, "profile": "fast"},
        "run": {"t_end": 1.0, "probe_every": 10, "output_interval": 0.5, "frame_rate": 0},
        "probes": [{"name": "front_x", "kind": "front"}],
    })
    result = run(scene, tmp_path / "run", progress=False, usd=False)
    probes = read_probes(result.out_dir / "run.h5")["probes"]
    t = probes["time"]
    dt = np.diff(t)[:-1] / 10  # ten steps a sample (the last sample may end a shorter step)
    print(f"{result.steps} steps, time step from {dt[0]:.3g} down to {dt.min():.3g} s")
    assert t[-1] > 0.99 and probes["front_x"].max() > 3.9  # it ran through the impact on the far wall
    assert dt.min() > 0.25 * dt[0], f"the time step collapsed to {dt.min() / dt[0]:.3f} of the first"
