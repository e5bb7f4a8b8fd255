"""The CLI as a user runs it: `warpsph scene tank` at a coarse resolution writes the output contract."""
import csv
import json
import os
import subprocess
import sys

import h5py
import numpy as np
from typer.testing import CliRunner

from warpsph.cli import app


def test_scene_tank_through_the_console_script(tmp_path):
    out = tmp_path / "tank"
    cmd = [sys.executable, "-m", "warpsph", "scene", "tank", "--resolution", "10", "--t-end", "0.05",
           "--out", str(out), "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr
    assert "particle-steps/s" in proc.stderr

    with h5py.File(out / "run.h5", "r") as f:
        attrs = dict(f.attrs)
        for key in ("scene", "version", "particle_count", "steps", "wall_time_s", "compile_time_s"):
            assert key in attrs
        scene = json.loads(attrs["scene"])
        assert scene["name"] == "tank" and scene["numerics"]["resolution"] == 10.0
        assert attrs["particle_count"] == 24 * 10 and attrs["steps"] > 0
        assert attrs["status"] == "completed"
        t = f["probes/time"][()]
        assert t[0] == 0.0 and t[-1] >= 0.05 - 1e-3
        assert f["probes/time"].attrs["units"] == "s"
        names = [p["name"] for p in scene["probes"]]
        for name in names:
            series = f["probes"][name][()]
            assert series.shape == t.shape and f["probes"][name].attrs["units"] == "Pa"
        p_c50 = f["probes/p_c50"][()]
    # the pressure at half depth is close to rho g H/2 at t = 0 (coarse: within 3 %)
    assert abs(p_c50[0] / (1000 * 9.81 * 0.5) - 1) < 0.03

    with open(out / "probes.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time", *names]
    np.testing.assert_allclose([float(r[0]) for r in rows[1:]], t, rtol=1e-6)


def test_list_and_bad_input_give_clear_errors(tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["list"])
    assert res.exit_code == 0 and "tank" in res.output
    res = runner.invoke(app, ["scene", "nosuch"])
    assert res.exit_code == 2 and "no scene named 'nosuch'" in res.output and "tank" in res.output
    res = runner.invoke(app, ["scene", "tank", "--set", "numerics.smoothing=cubic", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "numerics.smoothing" in res.output and "gaussian, wendland" in res.output
    res = runner.invoke(app, ["scene", "tank", "--device", "tpu", "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "--device 'tpu'" in res.output and "cpu" in res.output
    assert "Traceback" not in res.output


def test_refuses_to_overwrite(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    res = CliRunner().invoke(app, ["scene", "tank", "-r", "10", "--t-end", "0.01", "--out", str(out), "-q"])
    assert res.exit_code == 2 and "--overwrite" in res.output
    assert (out / "keep.txt").exists()
