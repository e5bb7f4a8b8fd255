"""Scene schema: bad input gives a clear error naming the field and the allowed values."""
import pytest

from warpsph.config import SceneError, load_scene_file, read_scene_data, scene_from_dict
from warpsph.scenes import scene_names, scene_path
from sph_fixtures import tank_dict


def test_named_scenes_load():
    assert "tank" in scene_names()
    for name in scene_names():
        scene = load_scene_file(scene_path(name))
        assert scene.name == name


@pytest.mark.parametrize("override,fragment", [
    ("numerics.smoothing='cubic'", "'numerics.smoothing': 'cubic' is not allowed; choose one of: gaussian, wendland"),
    ("numerics.integrator='euler'", "choose one of: predictor_corrector, verlet, pec"),
    ("numerics.cfl=2.0", "'numerics.cfl': 2.0 is out of range"),
    ("numerics.resolution=-5", "'numerics.resolution'"),
    ("fluid.sound_speed=0", "'fluid.sound_speed': 0.0 is out of range; allowed: > 0.0"),
    ("fluid.depth='deep'", "'fluid.depth': unknown name 'deep'"),
    ("fluid.depth=[1, 2]", "'fluid.depth': expected a number"),
    ("fluid.depth='open(1)'", "only numbers, parameters"),
    ("fluid.colour=3", "'fluid.colour': unknown key"),
    ("fluid.depth=0.7", "'fluid.depth': 0.7 m exceeds tank.height"),
    ("tank.walls=['left','roof']", "'tank.walls[1]': 'roof' is not allowed"),
    ("tank.ghost_velocity='sticky'", "'tank.ghost_velocity': 'sticky' is not allowed; choose one of: mirror, no_slip"),
    ("run.probe_every=1.5", "'run.probe_every': expected an integer"),
    ("air.region='sky'", "'air.region': 'sky' is not allowed; choose one of: none, layer, tank"),
    ("air.region='layer'", "'air.thickness': a layer of air needs its height above the water"),
    ("air.thickness=0.1", "'air.thickness': the scene has no air"),
    ("air.sound_speed=0", "'air.sound_speed': 0.0 is out of range; allowed: > 0.0"),
    ("air.gamma=0.5", "'air.gamma': 0.5 is out of range"),
    ("fluid.y_start=0.1", "'fluid.y_start': water above the floor needs air under it"),
    ("fluid.velocity=[1]", "'fluid.velocity': [1.0] must be [vx, vy]"),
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


def test_missing_section_names_its_required_fields():
    d = tank_dict()
    del d["tank"]
    with pytest.raises(SceneError, match="'tank.length': missing"):
        scene_from_dict(d)


def test_odd_unknown_keys_are_quoted():
    with pytest.raises(SceneError, match="scene field 'scene': unknown key ''; allowed keys in 'scene'"):
        scene_from_dict({**tank_dict(), "": 1})
    d = tank_dict()
    d["fluid"]["a b"] = 1
    with pytest.raises(SceneError, match="scene field 'fluid': unknown key 'a b'"):
        scene_from_dict(d)
    with pytest.raises(SceneError, match="scene field 'fluid.colour': unknown key 'colour'"):
        scene_from_dict(tank_dict(fluid__colour=1))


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


# --- scene names: the default output folder is runs/<name> ----------------------------------

@pytest.mark.parametrize("name", ["../escape", "a/b", "", ".hidden", "x" * 200, "-dash", "a b", "ta\nnk",
                                  "C:\\x", "tank/../..", "é"], ids=lambda name: repr(name)[:24])
def test_scene_name_must_be_a_slug(name):
    d = tank_dict()
    d["name"] = name
    with pytest.raises(SceneError, match=r"scene field 'name': .* is not allowed; use 1 to 64 letters"):
        scene_from_dict(d)


@pytest.mark.parametrize("name", ["tank", "A", "dam-break_2", "0run", "x" * 64], ids=lambda name: name[:24])
def test_scene_name_slugs_pass(name):
    d = tank_dict()
    d["name"] = name
    assert scene_from_dict(d).name == name


# --- expressions: every failure is a SceneError that names the field ------------------------

@pytest.mark.parametrize("override,fragment", [
    ("parameters.H=sqrt(1,2)", "'parameters.H': 'sqrt(1,2)': sqrt() takes 1 argument, got 2"),
    ("run.t_end=min()", "'run.t_end': 'min()': min() takes 1 or more arguments, got 0"),
    ("run.t_end='log(1, 2, 3)'", "log() takes 1 to 2 arguments, got 3"),
    ("fluid.depth='(-8)**0.5'", "'fluid.depth': '(-8)**0.5' cannot be evaluated: a negative number to a "
                                "fractional power is not a real number"),
    ("run.t_end='10**10**10'", "'run.t_end': '10**10**10': a result is too large (overflow)"),
    ("run.t_end='1/(1e308*10)'", "'run.t_end': '1/(1e308*10)': a result is too large (overflow)"),
    ("run.t_end='1e999 - 1e999'", "'run.t_end': '1e999 - 1e999': a result is too large"),
    ("run.t_end='exp(1000)'", "'run.t_end': 'exp(1000)': a result is too large"),
    ("run.t_end='1' * 0", "'run.t_end'"),
    ("run.t_end='" + "-" * 300 + "1'", "'run.t_end': '-----"),
    ("run.t_end='" + "1" * 100_000 + "'", "an expression may have at most 500 characters, this one has 100000"),
    ('run.t_end="1\\u0000"', "'run.t_end': '1\\x00' is not a number or an arithmetic expression"),
], ids=lambda v: v[:40] if isinstance(v, str) else None)
def test_bad_expressions_name_the_field(override, fragment):
    with pytest.raises(SceneError) as err:
        scene_from_dict(tank_dict(), [override])
    assert fragment in str(err.value)
    assert len(str(err.value)) < 400  # a huge expression is shortened in the message


def test_min_max_take_one_or_more_arguments():
    d = tank_dict()
    d["run"]["t_end"] = "max(0.2) + min(0.3, 0.1, 0.2) - max(0.05, 0.1)"
    assert abs(scene_from_dict(d).run.t_end - 0.2) < 1e-15


def _tank_file_with(tmp_path, t_end_text: str):
    path = tmp_path / "tank.toml"
    path.write_text(scene_path("tank").read_text().replace("t_end = 3.83", f"t_end = {t_end_text}"))
    return path


@pytest.mark.parametrize("t_end_text,fragment", [
    ('"1' + "+1" * 100_000 + '"', "an expression may have at most 500 characters"),
    ('"' + "(" * 150 + "1" + ")" * 150 + '"', None),  # deep parentheses in range: a number
    ('"' + "-" * 150 + "1" + '"', "nested more than 100 levels deep"),
    ('"' + "1+(" * 110 + "1" + ")" * 110 + '"', "nested more than 100 levels deep"),
    ('"' + "(" * 201 + "1" + ")" * 201 + '"', "is not a number or an arithmetic expression"),
], ids=["100k_plus_ones", "150_parentheses", "150_minus", "110_nested_sums", "201_parentheses"])
def test_deep_or_long_expressions_in_a_file(tmp_path, t_end_text, fragment):
    path = _tank_file_with(tmp_path, t_end_text)
    if fragment is None:
        assert load_scene_file(path).run.t_end == 1.0
        return
    with pytest.raises(SceneError, match=r"scene field 'run\.t_end'") as err:
        load_scene_file(path)
    assert fragment in str(err.value)


@pytest.mark.parametrize("content,fragment", [
    ("v = " + "[" * 2000 + "]" * 2000, "nested too deeply"),
    ("name = 'tank'\n[run]\nt_end = " + "1" * 5000, "not valid TOML"),
    (b"name = '\xff'", "not UTF-8 text"),
], ids=["deep_arrays", "5000_digits", "latin1"])
def test_unreadable_files(tmp_path, content, fragment):
    path = tmp_path / "bad.toml"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(SceneError, match=fragment):
        load_scene_file(path)


def test_integers_beyond_the_float_range():
    d = tank_dict()
    d["fluid"]["depth"] = 10 ** 400
    with pytest.raises(SceneError, match="'fluid.depth': must be finite, got 1000"):
        scene_from_dict(d)


def test_ragged_polygon_vertices():
    d = tank_dict()
    d["bodies"] = [{"name": "b", "shape": "polygon", "vertices": [[0.1, 0.55], [0.2], [0.15, 0.59]]}]
    with pytest.raises(SceneError, match=r"'bodies\[0\]\.vertices\[1\]': expected \[x, y\], got \[0\.2\]"):
        scene_from_dict(d)


# --- --set KEY=VALUE: any key or value is a SceneError, never a traceback --------------------

@pytest.mark.parametrize("overrides,fragment", [
    (["a..b=1"], "KEY must be names or list indices joined by dots"),
    (["=1"], "KEY must be names or list indices joined by dots"),
    (["fluid.=1"], "KEY must be names or list indices joined by dots"),
    (["probes.99.x=1"], "no item '99' in 'probes'; use an index 0..7 or a name"),
    (["probes.\u00b2.x=1"], "no item '\u00b2' in 'probes'"),
    (["bodies.0.x=1"], "'bodies' is an empty list"),
    (["fluid=3", "fluid.depth=1"], "--set fluid.depth: 'fluid' is not a table"),
    (["run.t_end.x=1"], "--set run.t_end.x: 'run.t_end' is not a table"),
    (["tank.walls.0.x=1"], "'tank.walls.0' is not a table"),
    (["tank.walls.0=1"], "address a field of a list item"),
    (["run.t_end=" + "1" * 5000], "'run.t_end'"),
    (["run.pressure_range=" + "[" * 2000 + "]" * 2000], "'run.pressure_range': expected a list"),
    (["run.t_end=1\nname = 'x'"], "'run.t_end'"),
], ids=lambda v: repr(v)[:40] if isinstance(v, list) else None)
def test_bad_overrides_are_scene_errors(overrides, fragment):
    data = read_scene_data(scene_path("tank"))
    data["bodies"] = []
    with pytest.raises(SceneError) as err:
        scene_from_dict(data, overrides)
    assert fragment in str(err.value)


# --- the CLI: a clear `error:` line naming the field, exit 2, before any run starts ----------

@pytest.mark.parametrize("args,field", [
    (["--set", "parameters.H=sqrt(1,2)", "--t-end", "0.01"], "parameters.H"),
    (["--set", "fluid.depth=sqrt(1,2)", "--t-end", "0.01"], "fluid.depth"),
    (["--set", "run.t_end=min()"], "run.t_end"),
    (["--set", "name=../escape", "--t-end", "0.01"], "name"),
])
def test_cli_reports_bad_overrides(args, field, tmp_path):
    from typer.testing import CliRunner

    from warpsph.cli import app

    # --out and no extra files: should the check ever regress, the run stays small and in tmp_path
    safe = ["--out", str(tmp_path / "out"), "--no-usd", "--no-plots"]
    result = CliRunner().invoke(app, ["scene", "tank", *args, *safe])
    assert result.exit_code == 2, (result.output, result.exception)
    assert f"error: scene field '{field}'" in result.output
    assert "Traceback" not in result.output


# numerics.profile -------------------------------------------------------------------------------
PROFILE_FIELDS = ("smoothing", "h_over_dx", "integrator", "cfl", "reinit_every")


def test_profile_supplies_the_fields_a_scene_leaves_out():
    from warpsph.config import PROFILES

    for name, fields in PROFILES.items():
        scene = scene_from_dict(tank_dict(), [f"numerics.profile='{name}'"])
        assert {k: getattr(scene.numerics, k) for k in PROFILE_FIELDS} == fields
    paper = scene_from_dict(tank_dict(), ["numerics.profile='paper'"]).numerics
    assert (paper.smoothing, paper.h_over_dx, paper.integrator, paper.reinit_every) == \
        ("gaussian", 1.33, "predictor_corrector", 20)  # the seed's model, whatever the schema defaults become


def test_explicit_fields_override_the_profile():
    scene = scene_from_dict(tank_dict(), ["numerics.profile='fast'", "numerics.cfl=0.2", "numerics.smoothing='gaussian'"])
    assert (scene.numerics.cfl, scene.numerics.smoothing) == (0.2, "gaussian")
    d = tank_dict()
    d["numerics"].update(profile="fast", integrator="verlet")
    assert scene_from_dict(d).numerics.integrator == "verlet"


@pytest.mark.parametrize("value,fragment", [
    ("'quick'", "'numerics.profile': 'quick' is not allowed; choose one of: paper, fast"),
    ("3", "'numerics.profile': expected a string"),
])
def test_bad_profile_names_the_field(value, fragment):
    with pytest.raises(SceneError) as err:
        scene_from_dict(tank_dict(), [f"numerics.profile={value}"])
    assert fragment in str(err.value)


def test_named_scenes_leave_the_profile_fields_to_the_profile():
    """Otherwise `--set numerics.profile=paper` would not give the paper's model."""
    for name in scene_names():
        numerics = read_scene_data(scene_path(name)).get("numerics", {})
        assert "profile" in numerics, name
        assert not set(PROFILE_FIELDS) & set(numerics), (name, set(PROFILE_FIELDS) & set(numerics))


@pytest.mark.parametrize("sets,fragment", [
    (["refinement.box=[0, 0.3, 0.9]"], "'refinement.box': [0.0, 0.3, 0.9] must be [x0, x1, y0, y1]"),
    (["refinement.box=[0.3, 0.0, 0.9, 1.1]"], "with x0 < x1 and y0 < y1"),
    (["refinement.follows=wedge"], "'refinement.box': missing"),
    (["refinement.box=[0, 0.3, -0.1, 0.1]", "refinement.follows=hull"], "'refinement.follows': 'hull' is not a body; allowed: wedge"),
    (["refinement.box=[0, 0.3, -0.1, 0.1]", "refinement.follows=wedge", "refinement.velocity=[1, 0]"],
     "'refinement.velocity': a box that follows a body moves with it"),
    (["refinement.box=[0, 0.3, -0.1, 0.1]", "refinement.time_step=sub"],
     "'refinement.time_step': 'sub' is not allowed; choose one of: per_level, global"),
    (["refinement.box=[0, 0.3, 0.9, 1.1]"], "the moving bodies ['wedge'] would move in each level on their own"),
])
def test_refinement_errors_name_the_field(sets, fragment):
    with pytest.raises(SceneError) as err:
        load_scene_file(scene_path("wedge15"), sets)
    assert fragment in str(err.value)


@pytest.mark.parametrize("overrides,fragment", [
    (["air.region='layer'", "air.thickness=5.0"], "'air.thickness': the layer's top"),
    (["air.region='layer'", "air.thickness=0.1", "air.density=2000"], "'air.density': 2000.0 kg/m^3 is not lighter"),
    (["air.region='tank'", "numerics.shifting=1"], "'numerics.shifting': not coupled to a second phase"),
    (["air.region='tank'", "numerics.delta=0.1"], "'numerics.delta': not coupled to a second phase"),
    (["air.region='layer'", "air.thickness=0.05", "fluid.y_start=0.05"], "'air.region': a layer lies on the water"),
])
def test_bad_air_names_the_field(overrides, fragment):
    with pytest.raises(SceneError) as err:
        scene_from_dict(tank_dict(), overrides)
    assert fragment in str(err.value)


@pytest.mark.parametrize("overrides,fragment", [
    (["numerics.delta_form=renormalised"], "'numerics.delta_form': 'renormalised' shapes the density diffusion"),
    (["numerics.delta_form=laplacian", "numerics.delta=0.1"],
     "'numerics.delta_form': 'laplacian' is not allowed; choose one of: hydrostatic, renormalised"),
    (["numerics.alpha=0", "numerics.alpha_body_factor=10"], "'numerics.alpha_body_factor': a multiple of numerics.alpha"),
])
def test_diffusion_and_body_viscosity_errors_name_the_field(overrides, fragment):
    with pytest.raises(SceneError) as err:
        scene_from_dict(tank_dict(), overrides)
    assert fragment in str(err.value)
