"""`warpsph strips`: strip theory over sections, locally and on a Dask LocalCluster, with reruns
that skip what is complete and resume what was interrupted."""
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from warpsph import runner
from warpsph.cli import app
from warpsph.config import SceneError, load_scene_file
from warpsph.scenes import scene_path
from warpsph.simulation import Simulation
from warpsph.strips import load_strips, run_section, run_strips, section_dirs

COARSE = '["numerics.resolution=30", "parameters.after_impact=0.01", "run.frame_rate=0", "numerics.cpu_threads=1"]'


def _strips_file(tmp_path, sections, base="wedge15", common=COARSE):
    text = f'name = "hull"\nbase = "{base}"\nset = {common}\n'
    for s in sections:
        text += "\n[[sections]]\n" + "".join(f"{k} = {v}\n" for k, v in s.items())
    path = tmp_path / "hull.toml"
    path.write_text(text)
    return path


IDENTICAL = [{"name": f'"s{i}"', "x": 0.2 * i, "width": 0.2, "velocity": 1.5} for i in range(3)]


def test_n_identical_sections_give_n_times_one_sections_force(tmp_path):
    """Three identical strips of 0.2 m: F(t) = 0.6 m x the force per metre of one run of the base
    scene made by hand with the same settings; the centre of pressure is their mean x."""
    plan = load_strips(str(_strips_file(tmp_path, IDENTICAL)))
    result = run_strips(plan, tmp_path / "out", jobs=1)
    single = load_scene_file(scene_path("wedge15"), [*json.loads(COARSE), "parameters.V=1.5"])
    runner.run(single, tmp_path / "single", progress=False, usd=False)
    from warpsph.io.hdf5 import read_probes

    body = read_probes(tmp_path / "single" / "run.h5")["bodies"]["wedge"]
    assert np.array_equal(result.time, body["time"])
    np.testing.assert_allclose(result.total_force, 0.6 * body["force"][:, 1], rtol=1e-12, atol=1e-9)
    loaded = result.total_force > 1.0
    np.testing.assert_allclose(result.centre_of_pressure[loaded], 0.2, rtol=1e-9)
    assert result.status == {"s0": "ran", "s1": "ran", "s2": "ran"}


def test_dask_local_cluster_gives_the_local_result(tmp_path):
    pytest.importorskip("distributed")
    sections = [{"name": '"a"', "x": 0.1, "width": 0.2, "velocity": 1.5},
                {"name": '"b"', "x": 0.3, "width": 0.1, "velocity": 1.3, "body": "{ deadrise = 25.0 }"},
                {"name": '"c"', "x": 0.45, "width": 0.2, "velocity": 1.2, "body": "{ deadrise = 20.0 }"}]
    plan = load_strips(str(_strips_file(tmp_path, sections)))
    local = run_strips(plan, tmp_path / "local", jobs=2)
    dask = run_strips(plan, tmp_path / "dask", local_cluster=2)
    assert np.array_equal(local.time, dask.time)
    assert np.array_equal(local.section_force, dask.section_force)
    assert np.array_equal(local.total_force, dask.total_force)
    # the second section really is another hull: its force differs from the first's
    assert not np.allclose(local.section_force[:, 0], local.section_force[:, 1])


def test_rerun_skips_complete_sections_and_resumes_an_interrupted_one(tmp_path, monkeypatch):
    sections = IDENTICAL[:2]
    path = _strips_file(tmp_path, sections, common=COARSE.replace('"run.frame_rate=0"', '"run.frame_rate=400", "run.checkpoint_every=2"'))
    plan = load_strips(str(path))
    out = tmp_path / "out"
    first = run_strips(plan, out, jobs=1)
    # interrupt section s1 on a second pass of its own (in this process), as Ctrl-C would
    s1 = section_dirs(plan, out)[1]
    original = Simulation.advance

    def advance(self):
        if self.state.time >= 0.03:  # after a few checkpoints, before the end (0.043 s)
            raise KeyboardInterrupt
        return original(self)

    with monkeypatch.context() as m:
        m.setattr(Simulation, "advance", advance)
        with pytest.raises(runner.RunStopped):
            run_section(plan.scene_of(plan.sections[1]).to_json(), str(s1), rerun=True)
    again = run_strips(plan, out, jobs=1)
    assert again.status == {"s0": "skipped", "s1": "resumed"}
    assert np.array_equal(again.total_force, first.total_force)


def test_a_failed_section_is_reported_and_the_others_kept(tmp_path):
    """A section whose folder holds a run of another scene (its strips entry was edited) fails
    alone, named in the error; the other section completes; --rerun replaces the stale one."""
    out = tmp_path / "out"
    plan = load_strips(str(_strips_file(tmp_path, IDENTICAL[:2])))
    run_strips(plan, out, jobs=1)
    changed = [IDENTICAL[0], {**IDENTICAL[1], "velocity": 1.2}]
    plan = load_strips(str(_strips_file(tmp_path, changed)))
    seen = {}
    with pytest.raises(RuntimeError, match=r"1 of 2 sections failed \(s1: .*holds a run of another scene.*--rerun"):
        run_strips(plan, out, jobs=1, on_done=lambda name, r: seen.update({name: r}))
    assert seen["s0"]["status"] == "skipped"
    assert run_strips(plan, out, jobs=1, rerun=True).status == {"s0": "ran", "s1": "ran"}


@pytest.mark.parametrize("sections,fragment", [
    ([{"name": '"a"', "x": 0.1, "width": 0.0, "velocity": 1.5}], "'sections[0].width': 0.0 is out of range"),
    ([{"name": '"a"', "x": 0.1, "width": 0.2}], "'sections[0].velocity': expected a finite number"),
    ([{"name": '"a b"', "x": 0.1, "width": 0.2, "velocity": 1.5}], "'sections[0].name'"),
    ([{"name": '"a"', "x": 0.1, "width": 0.2, "velocity": 1.5, "speed": 2}], "'sections[0].speed': unknown key"),
    ([{"name": '"a"', "x": 0.1, "width": 0.2, "velocity": 1.5, "body": '{ deadrise = 95.0 }'}],
     "strips section 'a': scene field 'bodies[0].deadrise'"),
    ([{"name": '"a"', "x": 0.1, "width": 0.2, "velocity": 1.5},
      {"name": '"a"', "x": 0.3, "width": 0.2, "velocity": 1.5}], "duplicate section name 'a'"),
])
def test_bad_strips_files_name_the_field(tmp_path, sections, fragment):
    with pytest.raises(SceneError, match=None) as err:
        load_strips(str(_strips_file(tmp_path, sections)))
    assert fragment in str(err.value)


def test_a_base_without_an_impact_speed_is_refused(tmp_path):
    with pytest.raises(SceneError, match="no body to cut into sections"):
        load_strips(str(_strips_file(tmp_path, IDENTICAL[:1], base="tank")))


def test_cli_runs_a_strips_file_and_writes_its_outputs(tmp_path):
    path = _strips_file(tmp_path, IDENTICAL[:1])
    result = CliRunner().invoke(app, ["strips", str(path), "--out", str(tmp_path / "out"), "--jobs", "1"])
    assert result.exit_code == 0, result.output
    for name in ("strips.h5", "strips.csv", "strips.png"):
        assert (tmp_path / "out" / name).is_file()
    table = np.genfromtxt(tmp_path / "out" / "strips.csv", delimiter=",", names=True)
    assert table["total_force_N"].max() > 0
    bad = CliRunner().invoke(app, ["strips", "no_such_hull"])
    assert bad.exit_code == 2 and "does not exist" in bad.output and "bow3" in bad.output


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    import warpsph.strips as strips

    monkeypatch.setattr(strips, "SCHEDULER_TIMEOUT_S", 1)
    plan = load_strips(str(_strips_file(tmp_path, IDENTICAL[:1])))
    with pytest.raises(RuntimeError, match="cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'.*no section was run"):
        run_strips(plan, tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out" / "sections").exists()
