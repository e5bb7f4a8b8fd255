"""Checkpoints and `warpsph resume`: an interrupted and resumed run equals an uninterrupted one."""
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


@pytest.mark.parametrize("name,sets,exact", [
    ("tank", ["numerics.resolution=20", "run.t_end=0.3", "run.frame_rate=50", "run.checkpoint_every=3",
              "run.output_interval=0.05"], True),
    ("wedge15", ["numerics.resolution=30", "parameters.after_impact=0.02", "run.checkpoint_every=10"], False),
])
def test_resumed_run_matches_uninterrupted(tmp_path, monkeypatch, name, sets, exact):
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
    tol = dict(rtol=0, atol=0) if exact else dict(rtol=1e-4, atol=1e-3)  # float32 round-off (threaded atomics)
    for k in a_probes:
        np.testing.assert_allclose(b_probes[k], a_probes[k], **tol)
    for k in a_bodies:
        np.testing.assert_allclose(b_bodies[k], a_bodies[k], **tol)
    for k in a_frames:
        np.testing.assert_allclose(b_frames[k], a_frames[k], **({} if exact else dict(rtol=1e-4, atol=1e-5)))
    csv_rows = (tmp_path / "cut" / "probes.csv").read_text().splitlines()
    assert len(csv_rows) - 1 == a_probes["time"].size
    usd = tmp_path / "cut" / "run.usdc"
    stage = Usd.Stage.Open(str(usd))
    pts = UsdGeom.Points(stage.GetPrimAtPath("/World/Fluid"))
    assert len(pts.GetPointsAttr().GetTimeSamples()) == len(a_frames)


def test_resume_without_checkpoint_is_a_clear_error(tmp_path):
    scene = load_scene_file(scene_path("tank"), ["numerics.resolution=10", "run.t_end=0.02", "run.checkpoint_every=0"])
    runner.run(scene, tmp_path / "r", progress=False, usd=False)
    res = CliRunner().invoke(app, ["resume", str(tmp_path / "r")])
    assert res.exit_code == 2 and "no checkpoint.h5" in res.output
