"""Scene schema: bad input gives a clear error naming the field and the allowed values."""
import pytest

from warpsph.config import SceneError, load_scene_file, scene_from_dict
from warpsph.scenes import scene_names, scene_path
from sph_fixtures import tank_dict


def test_named_scenes_load():
    assert "tank" in scene_names()
    for name in scene_names():
        scene = load_scene_file(scene_path(name))
        assert scene.name == name


@pytest.mark.parametrize("override,fragment", [
    ("numerics.smoothing='cubic'", "'numerics.smoothing': 'cubic' is not allowed; choose one of: gaussian, wendland"),
    ("numerics.integrator='euler'", "choose one of: predictor_corrector, verlet"),
    ("numerics.cfl=2.0", "'numerics.cfl': 2.0 is out of range"),
    ("numerics.resolution=-5", "'numerics.resolution'"),
    ("fluid.sound_speed=0", "'fluid.sound_speed': 0.0 is out of range; allowed: > 0.0"),
    ("fluid.depth='deep'", "'fluid.depth': unknown name 'deep'"),
    ("fluid.depth=[1, 2]", "'fluid.depth': expected a number"),
    ("fluid.depth='open(1)'", "only numbers, parameters"),
    ("fluid.colour=3", "'fluid.colour': unknown key"),
    ("fluid.depth=0.7", "'fluid.depth': 0.7 m exceeds tank.height"),
    ("tank.walls=['left','roof']", "'tank.walls[1]': 'roof' is not allowed"),
    ("run.probe_every=1.5", "'run.probe_every': expected an integer"),
])
def test_bad_values_name_the_field(override, fragment):
    with pytest.raises(SceneError) as err:
        scene_from_dict(tank_dict(), [override])
    assert fragment in str(err.value)


def test_missing_required_field():
    d = tank_dict()
    del d["fluid"]["sound_speed"]
    with pytest.raises(SceneError, match="'fluid.sound_speed': missing"):
        scene_from_dict(d)


def test_override_sets_nested_and_list_fields():
    d = tank_dict()
    d["probes"] = [{"name": "a", "x": 0.5, "y": 0.1}]
    s = scene_from_dict(d, ["fluid.depth=0.4", "probes.a.y=0.2", "probes.0.x=0.25", "numerics.smoothing=wendland"])
    assert s.fluid.depth == 0.4 and s.probes[0].y == 0.2 and s.probes[0].x == 0.25
    assert s.numerics.smoothing == "wendland"
    with pytest.raises(SceneError, match="no item 'b'"):
        scene_from_dict(d, ["probes.b.y=0.2"])
    with pytest.raises(SceneError, match="expected KEY=VALUE"):
        scene_from_dict(d, ["fluid.depth"])


def test_bad_file(tmp_path):
    with pytest.raises(SceneError, match="does not exist"):
        load_scene_file(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene_file(bad)


def test_parameters_and_expressions():
    d = tank_dict()
    d["parameters"] = {"H": 0.4, "c": "10 * sqrt(9.81 * H)"}
    d["fluid"]["depth"] = "H"
    d["fluid"]["sound_speed"] = "c"
    s = scene_from_dict(d)
    assert s.fluid.depth == 0.4 and abs(s.fluid.sound_speed - 10 * (9.81 * 0.4) ** 0.5) < 1e-12
    # a parameter override re-derives everything that uses it
    s = scene_from_dict(d, ["parameters.H=0.3"])
    assert s.fluid.depth == 0.3 and abs(s.fluid.sound_speed - 10 * (9.81 * 0.3) ** 0.5) < 1e-12
    assert s.to_dict()["fluid"]["depth"] == 0.3  # the resolved scene holds numbers


def test_dambreak_scales_with_H():
    s = load_scene_file(scene_path("dambreak"), ["parameters.H=0.6"])
    assert abs(s.tank.length - 3.2196) < 1e-9 and s.fluid.width == 1.2
    wall = {p.name: p for p in s.probes}["p_wall_016"]
    assert abs(wall.y - 0.16) < 1e-3 and wall.x == s.tank.length
    # the top-edge placement (Greco 2001, Adami et al. 2012): the 0.09 m face spans 0.07-0.16 m
    top = {p.name: p for p in s.probes}["p_wall_016_top"]
    assert abs(top.y + 0.5 * top.diameter - 0.16) < 1e-3 and abs(top.diameter - 0.09) < 1e-9
