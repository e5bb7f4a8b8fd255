"""Output files: USD stage against the HDF5 frames, --no-usd, interrupted runs, inspect/plot/snapshot."""
import json
import signal
import subprocess
import sys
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
from warpsph.solver import Solver

WEDGE = ["scene", "wedge15", "--resolution", "30", "--set", "parameters.after_impact=0.02", "--quiet"]


def test_usd_stage_matches_hdf5_frames_and_body_state(tmp_path):
    out = tmp_path / "w"
    res = CliRunner().invoke(app, [*WEDGE, "--out", str(out)])
    assert res.exit_code == 0, res.output
    stage = Usd.Stage.Open(str(out / "run.usdc"))
    with h5py.File(out / "run.h5", "r") as f:
        keys = sorted(f["frames"])
        frames = {k: (f["frames"][k]["position"][()], f["frames"][k]["pressure"][()], f["frames"][k].attrs["time"])
                  for k in keys}
        body_t = f["body/wedge/time"][()]
        body_y = f["body/wedge/position"][:, 1]
    assert stage.GetTimeCodesPerSecond() == 400.0 and stage.GetFramesPerSecond() == 400.0
    assert stage.GetStartTimeCode() == 0 and stage.GetEndTimeCode() == len(keys) - 1
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetDefaultPrim().GetPath() == "/World"
    pts = UsdGeom.Points(stage.GetPrimAtPath("/World/Fluid"))
    assert len(pts.GetPointsAttr().GetTimeSamples()) == len(keys)
    assert not pts.GetWidthsAttr().GetTimeSamples()
    pressure = UsdGeom.PrimvarsAPI(pts).GetPrimvar("pressure")
    xform = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Bodies/wedge"))
    for k in (keys[0], keys[len(keys) // 2], keys[-1]):
        x, p, t = frames[k]
        code = int(k)
        np.testing.assert_allclose(np.array(pts.GetPointsAttr().Get(code))[:, :2], x, rtol=0, atol=1e-6)
        np.testing.assert_allclose(np.array(pressure.Get(code)), p, rtol=1e-6, atol=1e-3)
        # the body transform follows the body state recorded at the same time
        y_usd = xform.ComputeLocalToWorldTransform(code).ExtractTranslation()[1]
        assert abs(y_usd - np.interp(t, body_t, body_y)) < 1e-4
    assert frames[keys[-1]][2] > frames[keys[0]][2]


def test_no_usd_writes_no_usd(tmp_path):
    out = tmp_path / "n"
    res = CliRunner().invoke(app, [*WEDGE, "--out", str(out), "--no-usd"])
    assert res.exit_code == 0, res.output
    assert not (out / "run.usdc").exists()
    with h5py.File(out / "run.h5", "r") as f:
        assert len(f["frames"]) > 0


def test_interrupted_run_keeps_valid_files(tmp_path):
    out = tmp_path / "int"
    cmd = [sys.executable, "-m", "warpsph", "scene", "tank", "--resolution", "20", "--t-end", "30",
           "--set", "run.output_interval=0.02", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.time() + 240
    seen = 0  # the samples probes.csv had (a header line, then one line each) when the signal went
    while time.time() < deadline and seen <= 20:  # wait until it has flushed some samples
        time.sleep(1.0)
        if (out / "probes.csv").exists():
            seen = len((out / "probes.csv").read_text().splitlines()) - 1
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "interrupted" in err and "run.h5" in err
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "interrupted"
        t = f["probes/time"][()]
        assert t.size >= seen > 20 and np.all(np.diff(t) > 0)
        assert f["probes/p_c50"].shape == t.shape
        assert len(f["frames"]) >= 1
    stage = Usd.Stage.Open(str(out / "run.usdc"))
    assert stage.GetPrimAtPath("/World/Fluid").IsValid()
    rows = (out / "probes.csv").read_text().splitlines()
    assert len(rows) - 1 == t.size


def test_overwrite_removes_exactly_the_files_of_the_earlier_run(tmp_path):
    """A stale checkpoint, run.usdc, frame or plot left by --overwrite would be combined with the
    new run (by resume and the USD writer); a user's own files in the folder must survive."""
    out = tmp_path / "o"
    cli = CliRunner()
    first = ["scene", "tank", "--resolution", "10", "--t-end", "0.2", "--set", "run.checkpoint_every=1",
             "--out", str(out), "--quiet"]
    assert cli.invoke(app, first).exit_code == 0
    assert {"checkpoint.h5", "run.usdc", "probe_p_c50.png"} <= {p.name for p in out.iterdir()}
    (out / "notes.txt").write_text("mine")
    (out / "my_figure.png").write_bytes(b"mine")
    (out / "frames").mkdir(exist_ok=True)
    (out / "frames" / "README").write_text("mine too")
    second = ["scene", "tank", "--resolution", "10", "--t-end", "0.1", "--set", "run.checkpoint_every=0",
              "--set", "run.frame_rate=0", "--no-usd", "--no-plots", "--out", str(out), "--quiet"]
    assert cli.invoke(app, second).exit_code == 2  # without --overwrite: refused, nothing touched
    assert (out / "checkpoint.h5").exists()
    res = cli.invoke(app, [*second, "--overwrite"])
    assert res.exit_code == 0, res.output
    left = {p.relative_to(out).as_posix() for p in out.rglob("*")}
    assert left == {"run.h5", "probes.csv", "scene.json", "notes.txt", "my_figure.png", "frames", "frames/README"}
    with h5py.File(out / "run.h5", "r") as f:
        assert "frames" not in f and json.loads(f.attrs["scene"])["run"]["t_end"] == 0.1


def test_inspect_plot_snapshot(tmp_path):
    out = tmp_path / "w"
    runner = CliRunner()
    assert runner.invoke(app, [*WEDGE, "--out", str(out), "--no-usd"]).exit_code == 0
    res = runner.invoke(app, ["inspect", str(out)])
    assert res.exit_code == 0 and "wedge15" in res.output and "P2" in res.output
    assert runner.invoke(app, ["plot", str(out)]).exit_code == 0
    assert (out / "probe_P2.png").stat().st_size > 1000 and (out / "body_wedge.png").exists()
    res = runner.invoke(app, ["snapshot", str(out), "--time", "0.05", "--out", str(out / "s.png")])
    assert res.exit_code == 0 and (out / "s.png").stat().st_size > 1000
    res = runner.invoke(app, ["inspect", str(tmp_path)])
    assert res.exit_code == 2 and "no run.h5" in res.output


def test_a_collapsing_time_step_stops_the_run_and_keeps_its_files(tmp_path, monkeypatch):
    """Exploding rates give a non-finite or negative dt long before an output time; the run must
    stop there with a clear message (it used to loop forever with the clock running backwards)."""
    original = Solver.time_step
    calls = {"n": 0}

    def time_step(self):
        calls["n"] += 1
        return original(self) if calls["n"] < 40 else -float("inf")

    monkeypatch.setattr(Solver, "time_step", time_step)
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=1.0"])
    out = tmp_path / "blow"
    with pytest.raises(runner.RunStopped, match=r"blew up: the time step became -inf.*run\.h5"):
        runner.run(scene, out, progress=False)
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "failed"
        assert f["probes/time"].size > 0 and np.all(np.isfinite(f["probes/time"][()]))


def test_a_frame_that_cannot_be_written_stops_the_run_and_keeps_its_files(tmp_path, monkeypatch):
    """Frames are written by a thread of their own while the run steps on; a full disk there
    must still stop the run with the write's error, keep every probe sample in run.h5 and link
    only the frames before the failed one: the main thread hears of the error a few frames
    later (the slow write below makes sure it does), and frames written after a gap would be
    taken for the missing one by a reader or a resume that counts frames."""
    import time

    from warpsph.io.hdf5 import RunFile

    original = RunFile.add_frame

    def add_frame(self, k, *args, **kwargs):
        if k == 3:
            time.sleep(0.5)
            raise OSError(28, "No space left on device")
        return original(self, k, *args, **kwargs)

    monkeypatch.setattr(RunFile, "add_frame", add_frame)
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=1.0", "run.frame_rate=20"])
    out = tmp_path / "full"
    with pytest.raises(runner.RunStopped, match=r"writing the output failed: .*No space left.*run\.h5") as stop:
        runner.run(scene, out, progress=False)
    result = stop.value.result
    assert result.status == "failed"
    with h5py.File(out / "run.h5", "r") as f:
        assert f.attrs["status"] == "failed"
        assert sorted(f["frames"]) == ["000000", "000001", "000002"]
        assert sorted(p.name for p in (out / "frames").iterdir()) == ["000000.h5", "000001.h5", "000002.h5"]
        t = f["probes/time"][()]
        # frame 3 was due at 0.15 s; the run stopped when the error reached it, its samples up to there kept
        assert t.size == f.attrs["steps"] // scene.run.probe_every + 1
        assert 0.15 < t[-1] <= result.sim_time < scene.run.t_end
    assert len((out / "probes.csv").read_text().splitlines()) - 1 == t.size


def test_the_writer_drops_what_follows_a_failed_write_unless_it_is_kept():
    """BackgroundWriter: after a failed job, later jobs are skipped (a frame after a missing one)
    unless handed over with keep_after_error (run.h5's flush); the error reaches wait()."""
    import threading

    written, handed_over = [], threading.Event()

    def first_frame():  # holds the writer until every job is handed over, so no submit() sees the error
        handed_over.wait(10.0)
        written.append("frame 0")

    def fail():
        raise OSError(28, "No space left on device")

    writer = runner.BackgroundWriter()
    writer.submit(first_frame)
    writer.submit(fail)
    writer.submit(written.append, "frame 2")
    writer.submit(written.append, "flush", keep_after_error=True)
    handed_over.set()
    with pytest.raises(OSError, match="No space left"):
        writer.close()
    assert written == ["frame 0", "flush"]


def test_a_write_that_fails_after_the_last_step_still_fails_the_run(tmp_path, monkeypatch):
    """The writer's errors also surface when the loop has ended: a flush of run.h5 that fails
    at the end must not leave a run reported as completed."""
    import threading

    from warpsph.io.hdf5 import RunFile

    original, calls = RunFile.write, {"n": 0}

    def write(self, snapshot):
        # the writer thread's last flush of a 0.1 s run fails; run.h5 is still closed on the main thread
        if threading.current_thread().name.startswith("warpsph-writer") and snapshot["attrs"].get("sim_time_s", 0.0) >= 0.1:
            calls["n"] += 1
            raise OSError(28, "No space left on device")
        return original(self, snapshot)

    monkeypatch.setattr(RunFile, "write", write)
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=0.1", "run.frame_rate=0",
                                                 "run.output_interval=0.2"])
    with pytest.raises(runner.RunStopped, match=r"writing the output failed: .*No space left"):
        runner.run(scene, tmp_path / "late", progress=False)
    assert calls["n"] >= 1
    with h5py.File(tmp_path / "late" / "run.h5", "r") as f:  # closed on the main thread, as before
        assert f.attrs["status"] == "failed" and f["probes/time"].size > 1
