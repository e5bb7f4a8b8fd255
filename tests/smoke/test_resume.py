"""Checkpoints and `warpsph resume`: an interrupted, or killed, and resumed run equals an
uninterrupted one, series by series by name."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest
from pxr import Usd, UsdGeom
from typer.testing import CliRunner

from warpsph import runner
from warpsph.cli import app
from warpsph.config import load_scene_file
from warpsph.scenes import scene_path
from warpsph.simulation import Simulation


def _interrupting(after_steps):
    original = Simulation.advance

    def advance(self):
        if self.state.step >= after_steps:
            raise KeyboardInterrupt
        return original(self)

    return advance


def _series(path):
    with h5py.File(path, "r") as f:
        probes = {k: f["probes"][k][()] for k in f["probes"]}
        bodies = {f"{b}/{k}": f["body"][b][k][()] for b in f.get("body", {}) for k in ("time", "position", "force")}
        frames = {k: f["frames"][k]["position"][()] for k in f["frames"]}
        status = f.attrs["status"]
    return probes, bodies, frames, status


@pytest.mark.parametrize("name,sets", [
    ("tank", ["numerics.resolution=20", "run.t_end=0.3", "run.frame_rate=50", "run.checkpoint_every=3",
              "run.output_interval=0.05"]),
    # exact with two threads: each thread sums the body force of its own slice in a fixed order
    ("wedge15", ["numerics.resolution=30", "parameters.after_impact=0.02", "run.checkpoint_every=10"]),
    # pec carries the last evaluation's rates from step to step: the checkpoint must too
    ("wedge15", ["numerics.resolution=30", "parameters.after_impact=0.02", "run.checkpoint_every=10",
                 "numerics.integrator=pec"]),
    # body_contact "touch": the wall bins' contact weights carry from build to build
    # (the cut 13 ms after impact, the checkpoint a frame before it)
    ("wedge15", ["numerics.resolution=40", "parameters.gap=0.005", "parameters.after_impact=0.02",
                 "run.checkpoint_every=1", "numerics.body_contact=touch"]),
    # two levels: each level's state, the refined box and the buffers' rates carry over
    # (the fine level steps twice per sample: the cut at 0.7 of the samples' steps comes at 0.35 of the run)
    ("wedge15", ["numerics.resolution=30", "parameters.after_impact=0.02", "run.checkpoint_every=4",
                 "refinement.box=[0, 0.32, -0.08, 0.12]", "refinement.follows=wedge"]),
    # boundary particles (a concave body) extrapolate their pressure with the body's last acceleration
    ("wedge25_sideplates", ["numerics.resolution=30", "parameters.after_impact=0.02", "run.checkpoint_every=10"]),
    # air: the phases are the model's (rebuilt from the scene), the air's state is the particles'
    ("bagnold", ["numerics.resolution=100", "run.t_end=0.006", "run.frame_rate=2000", "run.checkpoint_every=3",
                 "run.output_interval=0.001"]),
    # probe names out of alphabetical order: a resume once wrote each series under another's name
    ("dambreak", ["numerics.resolution=16", "run.t_end=0.6", "run.frame_rate=20", "run.checkpoint_every=3",
                  "run.output_interval=0.05"]),
])
def test_resumed_run_matches_uninterrupted(tmp_path, monkeypatch, name, sets):
    """Bit for bit: a resume restores everything a step depends on."""
    scene = load_scene_file(scene_path(name), sets)
    runner.run(scene, tmp_path / "full", progress=False)
    steps = _series(tmp_path / "full" / "run.h5")[0]["time"].size
    with monkeypatch.context() as m:
        m.setattr(Simulation, "advance", _interrupting(int(0.7 * steps * scene.run.probe_every)))
        with pytest.raises(runner.RunStopped, match="warpsph resume"):
            runner.run(scene, tmp_path / "cut", progress=False)
    assert _series(tmp_path / "cut" / "run.h5")[3] == "interrupted"
    res = CliRunner().invoke(app, ["resume", str(tmp_path / "cut"), "--quiet"])
    assert res.exit_code == 0, res.output
    a_probes, a_bodies, a_frames, _ = _series(tmp_path / "full" / "run.h5")
    b_probes, b_bodies, b_frames, status = _series(tmp_path / "cut" / "run.h5")
    assert status == "completed"
    assert a_probes.keys() == b_probes.keys() and a_frames.keys() == b_frames.keys()
    for series, expected in ((b_probes, a_probes), (b_bodies, a_bodies), (b_frames, a_frames)):
        for k in expected:
            np.testing.assert_array_equal(series[k], expected[k])
    csv_rows = (tmp_path / "cut" / "probes.csv").read_text().splitlines()
    assert len(csv_rows) - 1 == a_probes["time"].size
    usd = tmp_path / "cut" / "run.usdc"
    stage = Usd.Stage.Open(str(usd))
    pts = UsdGeom.Points(stage.GetPrimAtPath("/World/Fluid"))
    assert len(pts.GetPointsAttr().GetTimeSamples()) == len(a_frames)
    if scene.air.enabled:  # the air's own prim, and each frame's phases
        air = UsdGeom.Points(stage.GetPrimAtPath("/World/Air"))
        assert len(air.GetPointsAttr().GetTimeSamples()) == len(a_frames)
        with h5py.File(tmp_path / "cut" / "frames" / "000000.h5", "r") as f:
            assert sorted(set(f["phase"][()].tolist())) == [0, 1]


def test_resume_without_checkpoint_is_a_clear_error(tmp_path):
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=0.02", "run.checkpoint_every=0"])
    runner.run(scene, tmp_path / "r", progress=False, usd=False)
    res = CliRunner().invoke(app, ["resume", str(tmp_path / "r")])
    assert res.exit_code == 2 and "no checkpoint.h5" in res.output


TANK = ["numerics.resolution=20", "run.t_end=0.4", "run.frame_rate=50", "run.checkpoint_every=2",
        "run.output_interval=0.02"]


def _warpsph(*args, cwd):
    """The installed command, run from a folder away from the checkout (so that `python -m` cannot
    import the source tree instead)."""
    return [sys.executable, "-m", "warpsph", *args], dict(cwd=cwd, stdout=subprocess.PIPE,
                                                         stderr=subprocess.PIPE, text=True)


def _samples(path):
    try:
        with h5py.File(path, "r") as f:
            return f["probes/time"].size
    except (OSError, KeyError):
        return 0


@pytest.mark.parametrize("kill_at,usd_torn", [(0.3, False), (0.7, True)])
def test_killed_run_keeps_its_files_and_resumes_to_the_uninterrupted_series(tmp_path, kill_at, usd_torn):
    """SIGKILL cannot be handled: what is on disk when it lands must be a valid run. run.usdc is
    saved in place, so a kill inside its save could tear it (usd_torn): resume rebuilds it."""
    scene = load_scene_file(scene_path("tank"), TANK)
    runner.run(scene, tmp_path / "full", progress=False)
    full = _series(tmp_path / "full" / "run.h5")
    kill_after_samples = int(kill_at * full[0]["time"].size)
    cut = tmp_path / "cut"
    sets = [a for s in TANK for a in ("--set", s)]
    cmd, kw = _warpsph("scene", "tank", *sets, "--out", str(cut), "--quiet", "--no-plots", cwd=tmp_path)
    proc = subprocess.Popen(cmd, **kw)
    deadline = time.time() + 240
    while _samples(cut / "run.h5") < kill_after_samples and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    probes, _, frames, status = _series(cut / "run.h5")  # opens: the kill left a complete file
    assert status == "running"
    n = probes["time"].size
    assert kill_after_samples <= n < full[0]["time"].size
    for name, values in probes.items():  # every sample up to the last flush, as in the full run
        np.testing.assert_array_equal(values, full[0][name][:n])
    for k, position in frames.items():
        np.testing.assert_array_equal(position, full[2][k])
    if usd_torn:
        os.truncate(cut / "run.usdc", (cut / "run.usdc").stat().st_size // 2)
    cmd, kw = _warpsph("resume", str(cut), "--quiet", cwd=tmp_path)
    done = subprocess.run(cmd, **kw, timeout=300)
    assert done.returncode == 0, done.stderr
    probes, _, frames, status = _series(cut / "run.h5")
    assert status == "completed" and probes.keys() == full[0].keys() and frames.keys() == full[2].keys()
    for name in probes:
        np.testing.assert_array_equal(probes[name], full[0][name])
    for k in frames:
        np.testing.assert_array_equal(frames[k], full[2][k])
    stages = [Usd.Stage.Open(str(d / "run.usdc")) for d in (tmp_path / "full", cut)]
    points = [UsdGeom.Points(stage.GetPrimAtPath("/World/Fluid")).GetPointsAttr() for stage in stages]
    assert points[1].GetTimeSamples() == points[0].GetTimeSamples() == list(range(len(frames)))
    for code in points[0].GetTimeSamples():
        np.testing.assert_array_equal(np.array(points[1].Get(code)), np.array(points[0].Get(code)))


KILLED_MID_FLUSH = textwrap.dedent("""
    import os, signal, sys
    import numpy as np
    from warpsph.io.hdf5 import RunFile

    h5 = RunFile(sys.argv[1], '{"bodies": []}', 10, ["b", "a"], {"a": "Pa", "b": "m"})
    h5.append_probes([0.0, 0.1], [[1.0, 2.0], [3.0, 4.0]])
    h5.flush()
    h5.append_probes([0.2], [[5.0, 6.0]])
    write = h5._write

    def write_then_die(tmp, *contents):
        write(tmp, *contents)
        with open(tmp, "r+b") as handle:  # the new file half on disk, as a kill mid-write leaves it
            handle.truncate(os.path.getsize(tmp) // 2)
        os.kill(os.getpid(), signal.SIGKILL)

    h5._write = write_then_die
    h5.flush()
""")


def test_a_kill_in_the_middle_of_a_flush_leaves_the_previous_complete_file(tmp_path):
    path = tmp_path / "run.h5"
    done = subprocess.run([sys.executable, "-c", KILLED_MID_FLUSH, str(path)], cwd=tmp_path, timeout=120)
    assert done.returncode == -signal.SIGKILL
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["probes/time"][()], [0.0, 0.1])
        np.testing.assert_array_equal(f["probes/b"][()], [1.0, 3.0])
        np.testing.assert_array_equal(f["probes/a"][()], [2.0, 4.0])
        assert f.attrs["status"] == "running"


def test_resume_of_a_checkpoint_without_pec_rates_is_a_clear_error(tmp_path, monkeypatch):
    """A pec checkpoint from before the time-step limit was carried with the rates cannot be
    continued exactly: resume says so (exit 2) instead of stepping with a zero time step."""
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=0.05", "run.checkpoint_every=1",
                                                 "run.output_interval=0.01", "run.frame_rate=100",
                                                 "numerics.integrator=pec"])
    with monkeypatch.context() as m:
        m.setattr(Simulation, "advance", _interrupting(30))
        with pytest.raises(runner.RunStopped):
            runner.run(scene, tmp_path / "r", progress=False, usd=False)
    with h5py.File(tmp_path / "r" / "checkpoint.h5", "a") as f:
        del f["rate_dt_min"]
    res = CliRunner().invoke(app, ["resume", str(tmp_path / "r")])
    assert res.exit_code == 2 and "rate_dt_min" in res.output and "older warpsph" in res.output
