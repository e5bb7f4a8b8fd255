"""Scene schema: dataclasses in SI units, loaded from TOML and validated with clear errors.

Every field has a type, and numbers have a range and strings a set of allowed values; unknown
keys are rejected. `SceneError` messages name the field (dotted path) and what is allowed.
"""
from __future__ import annotations

import ast
import copy
import dataclasses
import json
import math
import re
import reprlib
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple, get_args, get_origin, get_type_hints

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class SceneError(ValueError):
    """A scene file or override is invalid; the message names the field."""


class StringForm(NamedTuple):
    """The allowed form of a string field: a regular expression and how to say it in a message."""
    regex: re.Pattern
    description: str


# The scene name is the default output folder runs/<name>: a slug, so it can never climb out of
# runs/ ("../x"), make subfolders ("a/b"), hide (".x") or exceed file-system name limits.
SCENE_NAME = StringForm(re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}"),
                        "1 to 64 letters, digits, '_' and '-', starting with a letter or digit "
                        "(it names the output folder runs/<name>)")


def spec(default=dataclasses.MISSING, *, lo=None, hi=None, lo_open=False, choices=None, form=None,
         doc="", factory=None):
    """A schema field: default, numeric range [lo, hi] (lo exclusive if lo_open), allowed values,
    allowed string form (a StringForm)."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "form": form, "doc": doc}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(kw_only=True)
class TankSpec:
    length: float = spec(lo=0.0, lo_open=True, doc="tank length [m], walls at x = 0 and x = length")
    height: float = spec(lo=0.0, lo_open=True, doc="wall height [m] (sizes the domain; the top is open)")
    walls: list[str] = spec(factory=lambda: ["left", "right", "floor"],
                            choices=("left", "right", "floor"), doc="which walls exist")
    symmetric: int = spec(0, lo=0, hi=1, doc="1: the left wall x = 0 is a symmetry plane (half domain)")
    no_slip: bool = spec(False, doc="walls hold the water at rest for the laminar viscosity (needs fluid.viscosity > 0; "
                                    "the symmetry plane stays free-slip)")
    ghost_velocity: str = spec("mirror", choices=("mirror", "no_slip"),
                               doc="velocity of the wall ghosts in every term: 'mirror' (free slip, the paper's) or "
                                   "'no_slip' (u_g = -u, Colagrossi & Landrini 2003: the artificial viscosity brakes "
                                   "the water along the walls, as wall particles at rest do; not the symmetry plane)")


@dataclass(kw_only=True)
class FluidSpec:
    width: float = spec(lo=0.0, lo_open=True, doc="width of the water block [m] from x_start")
    depth: float = spec(lo=0.0, lo_open=True, doc="water depth [m] above the floor")
    x_start: float = spec(0.0, doc="left edge of the water block [m]")
    y_start: float = spec(0.0, lo=0.0, doc="bottom of the water block [m] (0: on the floor; above it, air fills the gap "
                                          "where air.region = 'tank')")
    velocity: list[float] = spec(factory=lambda: [0.0, 0.0], doc="the water's velocity at t = 0 [m/s] (the air starts at rest)")
    density: float = spec(1000.0, lo=0.0, lo_open=True, doc="rest density rho0 [kg/m^3]")
    sound_speed: float = spec(lo=0.0, lo_open=True, doc="numerical sound speed c0 [m/s], >= 10x the flow speed")
    gamma: float = spec(7.0, lo=1.0, doc="Tait exponent (eq. 9)")
    initial_pressure: str = spec("hydrostatic", choices=("hydrostatic", "dam_break"),
                                 doc="hydrostatic, or the Laplace solution with a free vertical face")
    jitter: float = spec(0.0, lo=0.0, hi=0.4, doc="random displacement of the lattice, fraction of dx (stress tests)")
    viscosity: float = spec(0.0, lo=0.0, hi=1.0,
                            doc="kinematic viscosity nu [m^2/s] of the laminar term (Morris et al. 1997, not in the "
                                "paper; water 1.0e-6; 0: inviscid, artificial viscosity only)")

    @property
    def top(self) -> float:
        """The height of the still water's surface [m]."""
        return self.y_start + self.depth


# numerics.profile: a named set of defaults for the fields that trade accuracy against speed. A
# field given explicitly in the scene (or by --set) overrides its profile. "paper" is the seed's
# model (Veen & Gourlay: truncated Gaussian cut at 3h, h = 1.33 dx, predictor-corrector, MLS
# every 20 steps); "fast" was chosen from the speed/error benchmark (tools/bench.py, docs/report.md).
PROFILES = {
    "paper": {"smoothing": "gaussian", "h_over_dx": 1.33, "integrator": "predictor_corrector",
              "cfl": 0.25, "reinit_every": 20},
    "fast": {"smoothing": "gaussian", "h_over_dx": 1.33, "integrator": "pec",
             "cfl": 0.3, "reinit_every": 20},
}


@dataclass(kw_only=True)
class NumericsSpec:
    profile: str = spec("paper", choices=tuple(PROFILES),
                        doc="defaults for smoothing, h_over_dx, integrator, cfl and reinit_every "
                            "(paper: the seed's model; fast: the benchmark's choice); explicit fields override it")
    resolution: float = spec(40.0, lo=1.0, hi=2000.0, doc="particles per metre (dx = 1/resolution)")
    smoothing: str = spec("gaussian", choices=("gaussian", "wendland"), doc="smoothing function W")
    h_over_dx: float = spec(1.33, lo=0.8, hi=3.0, doc="smoothing length h / dx")
    alpha: float = spec(0.03, lo=0.0, hi=2.0, doc="artificial viscosity alpha (eq. 12)")
    alpha_body_factor: float = spec(1.0, lo=0.0, hi=100.0,
                                    doc="alpha between the water and a body's mirror ghosts, as a multiple of alpha "
                                        "(DualSPHysics' ViscoBoundFactor; 1: the same alpha)")
    beta: float = spec(0.0, lo=0.0, hi=4.0, doc="artificial viscosity beta (eq. 12)")
    eps: float = spec(0.01, lo=0.0, lo_open=True, hi=1.0, doc="epsilon of mu_ab (eq. 13)")
    delta: float = spec(0.0, lo=0.0, hi=1.0, doc="density diffusion coefficient (delta-SPH, not in the paper; 0: off)")
    delta_form: str = spec("hydrostatic", choices=("hydrostatic", "renormalised"),
                           doc="delta-SPH's density difference: less its hydrostatic part (Fourtakas et al. 2019) or "
                               "less its linear part from renormalised gradients, over the fluid's pairs (Antuono "
                               "et al. 2010; one more neighbour pass)")
    shifting: float = spec(0.0, lo=0.0, hi=10.0,
                           doc="particle shifting coefficient A (Sun et al. 2017 / Skillen et al. 2013, not in the paper; 0: off)")
    integrator: str = spec("predictor_corrector", choices=("predictor_corrector", "verlet", "pec"),
                           doc="time integration scheme (pec: predict-evaluate-correct, one evaluation a step)")
    cfl: float = spec(0.25, lo=0.0, lo_open=True, hi=1.0, doc="CFL number of the adaptive time step")
    dt_max: float = spec(1.0e-3, lo=0.0, lo_open=True, doc="upper bound of the time step [s]")
    reinit_every: int = spec(20, lo=0, doc="steps between MLS density re-initialisations (0: off); with air, steps of the "
                                           "water's own sound speed (warpsph/phases.py: the air's shorter step "
                                           "re-initialises at the same interval in time)")
    body_contact: str = spec("reach", choices=("reach", "touch"),
                             doc="mirror bodies: reach (the paper: every fluid particle within the support radius of "
                                 "a face has a ghost) or touch (ghosts only where the water touches the face; not "
                                 "better on the slam as a whole, README: Where the water touches the body)")
    ghost_pressure: str = spec("hydrostatic", choices=("hydrostatic", "mirror"),
                               doc="ghost pressure: hydrostatic correction (default) or the paper's copy")
    verlet_euler_every: int = spec(40, lo=1, doc="Verlet: an Euler step every N steps")
    gravity: float = spec(9.81, lo=0.0, doc="gravitational acceleration [m/s^2], acting in -y")
    cpu_threads: int = spec(2, lo=1, hi=64, doc="CPU device: threads that share the neighbour pass")


@dataclass(kw_only=True)
class RunSpec:
    t_end: float = spec(lo=0.0, lo_open=True, doc="simulated time [s]")
    probe_every: int = spec(10, lo=1, doc="steps between probe samples")
    output_interval: float = spec(0.1, lo=0.0, lo_open=True, doc="simulated seconds between file flushes")
    frame_rate: float = spec(50.0, lo=0.0, doc="particle frames (HDF5, USD) per simulated second; 0: none")
    checkpoint_every: int = spec(10, lo=0, doc="frames between checkpoints for `warpsph resume` (0: none)")
    pressure_range: list[float] = spec(factory=lambda: [0.0, 0.0],
                                       doc="USD colour map range [Pa]; [0, 0]: 0 to 1.5 rho0 g depth")


@dataclass(kw_only=True)
class ProbeSpec:
    name: str = spec(doc="probe name (HDF5 dataset and CSV column)")
    kind: str = spec("pressure", choices=("pressure", "gauge", "front", "column_height"),
                     doc="pressure at a point, wave gauge height, surge front x, column height at x=0")
    x: float = spec(0.0, doc="x [m] (pressure, gauge)")
    y: float = spec(0.0, doc="y [m] (pressure)")
    diameter: float = spec(0.0, lo=0.0, doc="pressure: average over a sensor face of this diameter [m]")
    face_normal: str = spec("y", choices=("x", "y"),
                            doc="pressure with a diameter: the face spans along this axis")


@dataclass(kw_only=True)
class SensorSpec:
    name: str = spec(doc="sensor name (a probe series /probes/<name>)")
    face: int = spec(0, lo=0, doc="face index: face i runs from vertex i to vertex i+1")
    distance: float = spec(-1.0, doc="distance along the face from its first vertex [m] (required unless `at`)")
    at: list[float] = spec(factory=list, doc="[x, y] in the body frame: the sensor sits at the nearest point of the "
                                              "outline (instead of face and distance; for curved, many-faced sections)")


@dataclass(kw_only=True)
class BodySpec:
    name: str = spec(doc="body name (/body/<name> in run.h5)")
    shape: str = spec("wedge", choices=("wedge", "polygon", "catamaran"),
                      doc="wedge from beam and deadrise, polygon from vertices, catamaran from its demihulls, wet deck and centre bow")
    beam: float = spec(0.5, lo=0.0, lo_open=True, doc="wedge: beam (chine to chine); catamaran: overall beam [m]")
    deadrise: float = spec(15.0, lo=0.0, lo_open=True, hi=89.0, doc="wedge, V demihulls: deadrise angle [deg]")
    side_height: float = spec(0.15, lo=0.0, doc="wedge: vertical sides above the chines; catamaran: the hull above its wet deck [m]")
    demihull_beam: float = spec(0.12, lo=0.0, lo_open=True, doc="catamaran: beam of each demihull [m]")
    demihull_shape: str = spec("v", choices=("v", "round"), doc="catamaran: V demihulls (deadrise) or round bilges (a half circle)")
    deck_height: float = spec(0.12, lo=0.0, lo_open=True, doc="catamaran: wet deck above the keels [m]")
    bow_radius: float = spec(0.05, lo=0.0, lo_open=True, doc="catamaran: radius of the rounded centre bow [m]")
    bow_depth: float = spec(0.06, lo=0.0, doc="catamaran: how far the centre bow reaches below the wet deck [m] (0: none)")
    plate_depth: float = spec(0.0, lo=0.0, doc="wedge: side plates reaching this far below the chines [m] (0: none)")
    plate_thickness: float = spec(0.02, lo=0.0, lo_open=True, doc="wedge: thickness of the side plates, outboard of the chines [m]")
    vertices: list[list[float]] = spec(factory=list, doc="polygon: [[x, y], ...] in the body frame [m], counter-clockwise, any simple polygon")
    vertices_file: str = spec("", doc="polygon: a CSV file of x, y rows [m] instead of vertices (relative to the scene file)")
    boundary: str = spec("auto", choices=("auto", "mirror", "particles"),
                         doc="mirror ghosts about the faces (convex bodies), fixed boundary particles with extrapolated "
                             "pressure (Adami et al. 2012; any polygon), or auto: mirror if convex, else particles")
    position: list[float] = spec(factory=lambda: [0.0, 0.0], doc="world position of the body frame origin at t = 0 [m] (wedge: the apex)")
    motion: str = spec("free_drop", choices=("fixed", "prescribed", "free_drop"),
                       doc="fixed, prescribed (constant velocity) or free_drop (vertical, under gravity and the fluid force)")
    velocity: list[float] = spec(factory=lambda: [0.0, 0.0], doc="initial (free_drop) or constant (prescribed) velocity [m/s]")
    mass: float = spec(1.0, lo=0.0, lo_open=True, doc="mass per unit length of the whole body [kg/m] (free_drop)")
    carve: bool = spec(False, doc="remove the water inside the body at t = 0 (else overlap is an error)")
    face_samples: float = spec(1.0, lo=0.1, hi=10.0, doc="pressure samples along each face per dx (pressure integral, face profile)")
    sensors: list[SensorSpec] = spec(factory=list, doc="pressure sensors on the faces, moving with the body")


@dataclass(kw_only=True)
class RefinementSpec:
    box: list[float] = spec(factory=list, doc="[x0, x1, y0, y1] of the refined box [m] at t = 0, in the tank, or relative to "
                                              "the followed body's origin; its water runs at twice numerics.resolution "
                                              "(warpsph/levels.py); [] = no refinement")
    follows: str = spec("", doc="the name of a body the box moves with (the fine level then runs the body); '' = none")
    velocity: list[float] = spec(factory=lambda: [0.0, 0.0], doc="the box's velocity [m/s] when it follows no body")
    time_step: str = spec("per_level", choices=("per_level", "global"),
                          doc="per_level: the fine level takes two steps per coarse step; global: both at the fine dt")

    @property
    def enabled(self) -> bool:
        return bool(self.box)


@dataclass(kw_only=True)
class AirSpec:
    region: str = spec("none", choices=("none", "layer", "tank"),
                       doc="where air particles are at t = 0 (warpsph/phases.py): none (one phase, the scenes pay nothing "
                           "for air), a layer from the floor to the water's top + thickness around the water and the bodies, "
                           "or the whole tank up to tank.height; the air's top is free, at the background pressure")
    thickness: float = spec(0.0, lo=0.0, doc="layer: the air's height above the water surface [m]")
    density: float = spec(1.2, lo=0.0, lo_open=True, doc="the air's rest density [kg/m^3] (1.2 at 20 C)")
    sound_speed: float = spec(343.8, lo=0.0, lo_open=True,
                              doc="the air's sound speed [m/s]: 343.8 is the physical one (sqrt(gamma p0 / rho) at "
                                  "p0 = 101325 Pa), which a cushion needs; the isentrope's background pressure is "
                                  "rho c^2 / gamma, so a smaller artificial one makes the air softer by its square")
    gamma: float = spec(1.4, lo=1.0, doc="the air's isentropic exponent: p = p0 ((rho/rho0)^gamma - 1) above p0")

    @property
    def enabled(self) -> bool:
        return self.region != "none"

    @property
    def background_pressure(self) -> float:
        """p0 of the isentrope, rho0 c^2 / gamma [Pa] (101 kPa for the physical sound speed)."""
        return self.density * self.sound_speed ** 2 / self.gamma


def has_air(scene: dict) -> bool:
    """Whether a stored scene (a run's resolved scene, as a dict: Scene.to_dict) has air."""
    return scene.get("air", {}).get("region", "none") != "none"


@dataclass(kw_only=True)
class Scene:
    name: str = spec(form=SCENE_NAME, doc="scene name (a slug; the default output is runs/<name>)")
    description: str = spec("", doc="one line shown by `warpsph list`")
    parameters: dict = spec(factory=dict, doc="named numbers that numeric fields may use in expressions")
    tank: TankSpec = spec(factory=TankSpec)
    fluid: FluidSpec = spec(factory=FluidSpec)
    numerics: NumericsSpec = spec(factory=NumericsSpec)
    run: RunSpec = spec(factory=RunSpec)
    probes: list[ProbeSpec] = spec(factory=list)
    bodies: list[BodySpec] = spec(factory=list)
    refinement: RefinementSpec = spec(factory=RefinementSpec)
    air: AirSpec = spec(factory=AirSpec)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)


# ---------------------------------------------------------------------------------------------
# Generic dataclass-from-dict with validation
# ---------------------------------------------------------------------------------------------

def _type_name(tp) -> str:
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(tp, str(tp))


_SHORT_REPR = reprlib.Repr()
_SHORT_REPR.maxstring = _SHORT_REPR.maxother = _SHORT_REPR.maxlong = 80
_SHORT_REPR.maxlevel = 3


def _show(value) -> str:
    """A value for a message: bounded in length and nesting, so a 100 000-character string or a
    deeply nested list neither floods the terminal nor overflows the stack of repr()."""
    try:
        return _SHORT_REPR.repr(value)
    except ValueError:  # repr() of an int with more than sys.get_int_max_str_digits() digits
        return f"a {type(value).__name__} too large to show"


def _check_scalar(value, tp, where: str, meta: dict):
    value = _check_type(value, tp, where)
    _check_range(value, where, meta)
    _check_allowed(value, where, meta)
    return value


def _check_type(value, tp, where: str):
    if tp is float:
        return _finite_float(value, where)
    if tp is int and isinstance(value, float) and value.is_integer():
        return int(value)
    matches = {int: isinstance(value, int) and not isinstance(value, bool),
               str: isinstance(value, str), bool: isinstance(value, bool)}.get(tp, True)
    if not matches:
        raise SceneError(f"scene field '{where}': expected {_type_name(tp)}, got {_show(value)}")
    return value


def _finite_float(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"scene field '{where}': expected a number, got {_show(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range (tomllib does not bound integers)
        number = math.inf
    if not math.isfinite(number):
        raise SceneError(f"scene field '{where}': must be finite, got {_show(value)}")
    return number


def _check_range(value, where: str, meta: dict):
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value < lo or (meta.get("lo_open") and value == lo)):
        op = ">" if meta.get("lo_open") else ">="
        rng = f"{op} {lo}" + (f" and <= {hi}" if hi is not None else "")
        raise SceneError(f"scene field '{where}': {_show(value)} is out of range; allowed: {rng}")
    if hi is not None and value > hi:
        raise SceneError(f"scene field '{where}': {_show(value)} is out of range; allowed: <= {hi}")


def _check_allowed(value, where: str, meta: dict):
    choices, form = meta.get("choices"), meta.get("form")
    if choices is not None and value not in choices:
        raise SceneError(f"scene field '{where}': {_show(value)} is not allowed; choose one of: "
                         + ", ".join(choices))
    if form is not None and not form.regex.fullmatch(value):
        raise SceneError(f"scene field '{where}': {_show(value)} is not allowed; use {form.description}")


def _build(cls, data, where: str, params: dict):
    if not isinstance(data, dict):
        raise SceneError(f"scene field '{where or 'scene'}': expected a table, got {_show(data)}")
    hints = get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names, key=str)
    if unknown:
        raise _unknown_key(where, unknown[0], names)
    kwargs = {}
    for f in dataclasses.fields(cls):
        path = _join(where, f.name)
        if dataclasses.is_dataclass(hints[f.name]) and f.name not in data:
            # a missing section is an empty table: its defaults apply and its required fields are
            # reported by name (the default factory, e.g. TankSpec(), would raise a TypeError)
            kwargs[f.name] = _build(hints[f.name], {}, path, params)
        elif f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise SceneError(f"scene field '{path}': missing (required): {f.metadata.get('doc', '')}")
        else:
            kwargs[f.name] = _convert(hints[f.name], data[f.name], path, f.metadata, params)
    return cls(**kwargs)


def _unknown_key(where: str, key, names) -> SceneError:
    table = where or "scene"
    # a key that is not a plain name ('', 'a b', 'x.y') is quoted after its table, not joined to it
    field = _join(where, key) if isinstance(key, str) and key.isidentifier() else table
    return SceneError(f"scene field '{field}': unknown key {_show(key)}; allowed keys in '{table}': "
                      + ", ".join(sorted(names)))


def _convert(tp, value, path, meta, params):
    if tp is dict:
        return _parameters(value, path)
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, path, params)
    if get_origin(tp) is list:
        (item_tp,) = get_args(tp)
        if not isinstance(value, list):
            raise SceneError(f"scene field '{path}': expected a list, got {_show(value)}")
        return [_convert(item_tp, v, f"{path}[{i}]", meta, params) for i, v in enumerate(value)]
    return _check_scalar(_maybe_expression(value, tp, path, params), tp, path, meta)


# ---------------------------------------------------------------------------------------------
# Parameters and expressions: `[parameters] H = 0.6` and `depth = "H"`, `length = "5.366 * H"`
# ---------------------------------------------------------------------------------------------

class _Function(NamedTuple):
    apply: Callable[..., float]
    min_args: int = 1
    max_args: int | None = 1  # None: any number

    def accepts(self, count: int) -> bool:
        return self.min_args <= count and (self.max_args is None or count <= self.max_args)

    def arity(self) -> str:
        if self.max_args is None:
            return f"{self.min_args} or more arguments"
        if self.max_args == self.min_args:
            return f"{self.min_args} argument" + ("s" if self.min_args != 1 else "")
        return f"{self.min_args} to {self.max_args} arguments"


# The argument counts are checked before a call: sqrt(1, 2) or min() would otherwise be a TypeError
# from inside math. min and max take their arguments as a tuple, so min(x) is x.
_FUNCTIONS = {"sqrt": _Function(math.sqrt), "sin": _Function(math.sin), "cos": _Function(math.cos),
              "tan": _Function(math.tan), "exp": _Function(math.exp),
              "log": _Function(math.log, 1, 2),  # log(x) or log(x, base)
              "radians": _Function(math.radians), "degrees": _Function(math.degrees),
              "min": _Function(lambda *xs: min(xs), 1, None), "max": _Function(lambda *xs: max(xs), 1, None)}
_CONSTANTS = {"pi": math.pi}


def _power(base: float, exponent: float) -> float:
    # The operands are floats (constants and parameters are converted), so 10**10**10 is one float
    # pow that overflows at once instead of building a ten-billion-digit integer.
    if base < 0 and not exponent.is_integer():
        raise ValueError("a negative number to a fractional power is not a real number")
    return base ** exponent


_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: _power}

# Bounds checked before evaluating: the parser and the evaluator recurse, so a field of 100 000
# "+1" would raise RecursionError; scene expressions are a line long and a few levels deep.
MAX_EXPRESSION_CHARS = 500
MAX_EXPRESSION_DEPTH = 100


def _parameters(value, path) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"scene field '{path}': expected a table of named numbers")
    out = {}
    for name, v in value.items():
        if not name.isidentifier() or name in _FUNCTIONS or name in _CONSTANTS:
            raise SceneError(f"scene field '{path}.{name}': not a usable parameter name")
        if isinstance(v, str):
            v = evaluate_expression(v, out, f"{path}.{name}")
        out[name] = _check_scalar(v, float, f"{path}.{name}", {})
    return out


def _maybe_expression(value, tp, path, params):
    if tp in (float, int) and isinstance(value, str):
        result = evaluate_expression(value, params, path)
        return int(round(result)) if tp is int and float(result).is_integer() else result
    return value


def evaluate_expression(text: str, params: dict, path: str) -> float:
    """Arithmetic on numbers, parameters, pi and a few math functions; nothing else is evaluated."""
    expression = _Expression(text, params, path)
    tree = expression.parse()
    try:
        return expression.value(tree)
    except SceneError:
        raise
    except OverflowError:
        raise expression.error("a result is too large (overflow)") from None
    except (ArithmeticError, ValueError) as exc:  # math domain errors, division by zero
        raise SceneError(f"scene field '{path}': {_show(text)} cannot be evaluated: {exc}") from None


class _Expression:
    """The expression of one field; every error it raises names that field."""

    def __init__(self, text: str, params: dict, path: str):
        self.text, self.params, self.path = text, params, path

    def error(self, problem: str) -> SceneError:
        return SceneError(f"scene field '{self.path}': {_show(self.text)}: {problem}")

    def parse(self) -> ast.Expression:
        if len(self.text) > MAX_EXPRESSION_CHARS:
            raise self.error(f"an expression may have at most {MAX_EXPRESSION_CHARS} characters, "
                             f"this one has {len(self.text)}")
        try:
            tree = ast.parse(self.text, mode="eval")
        except (SyntaxError, ValueError):  # ValueError: a null byte, before Python 3.11.4
            raise SceneError(f"scene field '{self.path}': {_show(self.text)} is not a number or an "
                             f"arithmetic expression") from None
        if _depth(tree) > MAX_EXPRESSION_DEPTH:
            raise self.error(f"nested more than {MAX_EXPRESSION_DEPTH} levels deep")
        return tree

    def value(self, node) -> float:
        result = self._evaluate(node)
        if not math.isfinite(result):  # 1e308 * 10 is inf without an exception
            raise self.error("a result is too large (overflow)")
        return result

    def _evaluate(self, node) -> float:
        if isinstance(node, ast.Expression):
            return self.value(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](self.value(node.left), self.value(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = self.value(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS
                and not node.keywords):
            return self._call(node.func.id, node.args)
        raise self.error(f"only numbers, parameters, + - * / **, pi and {', '.join(sorted(_FUNCTIONS))} "
                         f"are allowed")

    def _name(self, name: str) -> float:
        if name in self.params:
            return float(self.params[name])
        if name in _CONSTANTS:
            return _CONSTANTS[name]
        raise SceneError(f"scene field '{self.path}': unknown name {name!r} in {_show(self.text)}; parameters: "
                         + (", ".join(sorted(self.params)) or "(none defined in [parameters])"))

    def _call(self, name: str, args: list) -> float:
        function = _FUNCTIONS[name]
        if not function.accepts(len(args)):
            raise self.error(f"{name}() takes {function.arity()}, got {len(args)}")
        return float(function.apply(*[self.value(a) for a in args]))


def _depth(tree: ast.AST) -> int:
    """Nesting depth of a syntax tree, found without recursion (it guards the recursion after)."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _join(where, name):
    return f"{where}.{name}" if where else name


# ---------------------------------------------------------------------------------------------
# Overrides (--set key=value)
# ---------------------------------------------------------------------------------------------

def parse_value(text: str):
    """A --set value is read as a TOML value (number, bool, string, list); bare words are strings."""
    # not TOML (TOMLDecodeError is a ValueError, and so is an integer of over 4300 digits), or
    # nested deeper than tomllib's recursion reaches: the text itself
    try:
        table = tomllib.loads(f"v = {text}")
    except (ValueError, RecursionError):
        return text
    # "1\nname = 'x'" is TOML of two keys: the value is the whole text, so it is not a number
    return table["v"] if len(table) == 1 else text


def apply_override(data: dict, assignment: str) -> None:
    """Apply `a.b.c=value` to the raw scene dict. List items are addressed by index or by name
    (`probes.p_c025.x=1.0`)."""
    key, parts, text = _split_assignment(assignment)
    node = data
    for i, part in enumerate(parts[:-1]):
        where = ".".join(parts[: i + 1])
        node = _list_item(node, part, where) if isinstance(node, list) else node.setdefault(part, {})
        if not isinstance(node, (dict, list)):
            raise SceneError(f"--set {key}: '{where}' is not a table")
    if isinstance(node, list):
        raise SceneError(f"--set {key}: address a field of a list item, e.g. probes.0.x")
    node[parts[-1]] = parse_value(text.strip())


def _split_assignment(assignment: str) -> tuple[str, list[str], str]:
    """KEY=VALUE into the key, its dotted parts (none empty) and the value text."""
    if "=" not in assignment:
        raise SceneError(f"--set {_show(assignment)}: expected KEY=VALUE, e.g. fluid.depth=0.6")
    key, text = assignment.split("=", 1)
    parts = [part.strip() for part in key.split(".")]
    if not all(parts):
        raise SceneError(f"--set {_show(assignment)}: KEY must be names or list indices joined by dots, "
                         f"e.g. fluid.depth or probes.0.x")
    return ".".join(parts), parts, text


def _list_item(items: list, part: str, where: str):
    parent = where.rsplit(".", 1)[0]
    if not items:
        raise SceneError(f"--set: '{parent}' is an empty list; set it whole, e.g. {parent}=[...]")
    # isdecimal, not isdigit: int() rejects digits such as '²' that isdigit accepts
    if part.isdecimal() and int(part) < len(items):
        return items[int(part)]
    for item in items:
        if isinstance(item, dict) and item.get("name") == part:
            return item
    names = [_show(it.get("name")) for it in items if isinstance(it, dict)]
    raise SceneError(f"--set: no item {_show(part)} in '{parent}'; use an index "
                     f"0..{len(items) - 1} or a name: " + ", ".join(names))


# ---------------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------------

def scene_from_dict(data: dict, overrides: list[str] | tuple = (), base_dir: str | Path = ".") -> Scene:
    """The validated scene of a raw table; `base_dir` is where relative file names in it (a body's
    vertices_file) are looked up, the scene file's folder."""
    data = copy.deepcopy(data)
    for assignment in overrides:
        apply_override(data, assignment)
    params = _parameters(data.get("parameters", {}), "parameters")
    _apply_profile(data)
    _read_vertex_files(data, Path(base_dir))
    scene = _build(Scene, data, "", params)
    validate_scene(scene)
    return scene


def _apply_profile(data: dict) -> None:
    """Fill the numerics fields the scene leaves out from its profile (a bad profile name is left
    for the schema to report with the allowed values)."""
    numerics = data.get("numerics", {})
    if not isinstance(numerics, dict):
        return
    name = numerics.get("profile", "paper")
    if isinstance(name, str) and name in PROFILES:
        data["numerics"] = {**PROFILES[name], **numerics}


def _read_vertex_files(data: dict, base_dir: Path) -> None:
    """A body's vertices_file becomes its vertices (the run's scene.json then holds the polygon
    itself, so a resumed run does not depend on the file)."""
    bodies = data.get("bodies", [])
    if not isinstance(bodies, list):
        return
    for i, body in enumerate(bodies):
        if not isinstance(body, dict) or not body.get("vertices_file"):
            continue
        where = f"bodies[{i}].vertices_file"
        if not isinstance(body["vertices_file"], str):
            raise SceneError(f"scene field '{where}': expected a file name, got {_show(body['vertices_file'])}")
        if body.get("vertices"):
            raise SceneError(f"scene field '{where}': give either vertices or vertices_file, not both")
        path = (base_dir / body["vertices_file"]).resolve()
        body["vertices"] = _read_vertex_csv(path, where)
        body["vertices_file"] = str(path)


def _read_vertex_csv(path: Path, where: str) -> list:
    """Rows of x, y [m]; a first row that is not two numbers is a header; # starts a comment."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"scene field '{where}': cannot read '{path}': {exc.strerror}") from None
    except UnicodeDecodeError:
        raise SceneError(f"scene field '{where}': '{path}' is not UTF-8 text") from None
    rows = []
    for line_number, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows:
                continue  # a header
            raise SceneError(f"scene field '{where}': '{path}' line {line_number}: expected two numbers x, y, "
                             f"got {_show(line)}") from None
        if len(values) != 2 or not all(math.isfinite(c) for c in values):
            raise SceneError(f"scene field '{where}': '{path}' line {line_number}: expected two finite numbers "
                             f"x, y, got {_show(line)}")
        rows.append(values)
    if not rows:
        raise SceneError(f"scene field '{where}': '{path}' holds no x, y rows")
    return rows


def read_scene_data(path: str | Path) -> dict:
    """The raw table of a scene file (before parameters and validation), for tools that edit it."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"scene file '{path}' does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))  # TOML is UTF-8 by its specification
    except OSError as exc:
        raise SceneError(f"scene file '{path}': cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise SceneError(f"scene file '{path}': not UTF-8 text (TOML files are UTF-8)") from None
    except ValueError as exc:  # TOMLDecodeError, or an integer of over 4300 digits
        raise SceneError(f"scene file '{path}': not valid TOML: {exc}") from None
    except RecursionError:  # tomllib recurses into nested arrays and inline tables
        raise SceneError(f"scene file '{path}': arrays or tables are nested too deeply") from None


def load_scene_file(path: str | Path, overrides: list[str] | tuple = ()) -> Scene:
    return scene_from_dict(read_scene_data(path), overrides, base_dir=Path(path).parent)


def validate_scene(scene: Scene) -> None:
    """Cross-field checks that a single field's range cannot express."""
    t, f = scene.tank, scene.fluid
    if len(set(t.walls)) != len(t.walls):
        raise SceneError(f"scene field 'tank.walls': duplicate entries in {t.walls}")
    if f.x_start < 0 or f.x_start + f.width > t.length + 1e-9:
        raise SceneError(f"scene field 'fluid.width': the water block [{f.x_start}, "
                         f"{f.x_start + f.width}] m must lie inside the tank [0, {t.length}] m")
    if f.top > t.height + 1e-9:
        above = f" from fluid.y_start {f.y_start} m" if f.y_start > 0.0 else ""
        raise SceneError(f"scene field 'fluid.depth': {f.depth} m{above} exceeds tank.height {t.height} m")
    if len(f.velocity) != 2:
        raise SceneError(f"scene field 'fluid.velocity': {_show(f.velocity)} must be [vx, vy]")
    if f.y_start > 0.0 and not scene.air.enabled:
        raise SceneError("scene field 'fluid.y_start': water above the floor needs air under it; "
                         "set air.region = 'tank' or fluid.y_start = 0")
    if f.y_start > 0.0 and f.initial_pressure == "dam_break":
        raise SceneError("scene field 'fluid.initial_pressure': 'dam_break' is for a column on the floor; "
                         "allowed with fluid.y_start > 0: 'hydrostatic'")
    dx = 1.0 / scene.numerics.resolution
    if f.depth < 4 * dx or f.width < 4 * dx:
        raise SceneError(f"scene field 'numerics.resolution': {scene.numerics.resolution} /m gives "
                         f"fewer than 4 particles across the water block; raise it")
    r = scene.run
    if len(r.pressure_range) != 2 or (r.pressure_range != [0.0, 0.0] and r.pressure_range[1] <= r.pressure_range[0]):
        raise SceneError(f"scene field 'run.pressure_range': {r.pressure_range} must be [low, high] with high > low")
    names = [p.name for p in scene.probes] + [s.name for b in scene.bodies for s in b.sensors]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SceneError(f"scene field 'probes': duplicate probe names {sorted(dup)}")
    for i, p in enumerate(scene.probes):
        if not p.name or not p.name.replace("_", "").isalnum():
            raise SceneError(f"scene field 'probes[{i}].name': {_show(p.name)} must be letters, digits "
                             f"and underscores (it names an HDF5 dataset and a CSV column)")
        if p.kind in ("pressure", "gauge") and not (0.0 <= p.x <= t.length):
            raise SceneError(f"scene field 'probes[{i}].x': {p.x} m is outside the tank [0, {t.length}]")
        if p.kind == "pressure" and not (0.0 <= p.y <= t.height):
            raise SceneError(f"scene field 'probes[{i}].y': {p.y} m is outside the tank [0, {t.height}]")
    for i, s in enumerate(sensor for b in scene.bodies for sensor in b.sensors):
        if not s.name or not s.name.replace("_", "").isalnum():
            raise SceneError(f"scene field 'bodies.sensors[{i}].name': {_show(s.name)} must be letters, digits and underscores")
    body_names = [b.name for b in scene.bodies]
    if len(set(body_names)) != len(body_names):
        raise SceneError(f"scene field 'bodies': duplicate body names {body_names}")
    if t.symmetric and "left" not in t.walls:
        raise SceneError("scene field 'tank.symmetric': the symmetry plane is the left wall; add 'left' to tank.walls")
    if t.ghost_velocity == "no_slip" and scene.numerics.integrator == "verlet":
        # the walls then brake each particle through its own velocity (du/dt = -k u), and Verlet's centred
        # velocity step v(n+1) = v(n-1) + 2 dt a(n) amplifies a damping term: measured, the run blows up
        raise SceneError("scene field 'tank.ghost_velocity': 'no_slip' with numerics.integrator = 'verlet' is unstable "
                         "(PySPH's dam break: the time step collapses and the run blows up, docs/report.md); "
                         "allowed with verlet: 'mirror'; or choose the integrator 'pec' or 'predictor_corrector'")
    if t.no_slip and t.ghost_velocity == "no_slip":
        raise SceneError("scene field 'tank.no_slip': with tank.ghost_velocity = 'no_slip' every term, the laminar "
                         "viscosity included, already sees the walls at rest; set tank.no_slip = false")
    if t.no_slip and scene.fluid.viscosity <= 0.0:
        raise SceneError("scene field 'tank.no_slip': a no-slip wall acts through the laminar viscosity; "
                         "set fluid.viscosity > 0 (water: 1.0e-6 m^2/s) or tank.no_slip = false")
    if scene.fluid.viscosity > 0.0 and scene.bodies:
        raise SceneError("scene field 'fluid.viscosity': the laminar viscosity is not coupled to bodies; "
                         "allowed with bodies: 0 (artificial viscosity only)")
    num = scene.numerics
    if num.delta_form != "hydrostatic" and num.delta <= 0.0:
        raise SceneError(f"scene field 'numerics.delta_form': {_show(num.delta_form)} shapes the density diffusion, "
                         f"which is off (numerics.delta = 0); set numerics.delta > 0 (e.g. 0.1) or leave delta_form out")
    if num.alpha_body_factor != 1.0 and num.alpha <= 0.0:
        raise SceneError("scene field 'numerics.alpha_body_factor': a multiple of numerics.alpha, which is 0; "
                         "set numerics.alpha > 0 or leave alpha_body_factor out")
    _check_refinement(scene)
    _check_air(scene)
    _check_vertex_pairs(scene.bodies)
    # geometry checks of bodies (closed convex polygon, inside the tank, no overlap) live with the geometry
    from .bodies import validate_bodies

    validate_bodies(scene)


def _check_refinement(scene: Scene) -> None:
    r = scene.refinement
    if not r.enabled:
        if r.follows or r.velocity != [0.0, 0.0]:
            raise SceneError("scene field 'refinement.box': missing; give [x0, x1, y0, y1] [m] to refine, "
                             "or leave refinement.follows and refinement.velocity out")
        return
    if len(r.box) != 4 or not (r.box[1] > r.box[0] and r.box[3] > r.box[2]):
        raise SceneError(f"scene field 'refinement.box': {_show(r.box)} must be [x0, x1, y0, y1] with x0 < x1 and y0 < y1")
    if len(r.velocity) != 2:
        raise SceneError(f"scene field 'refinement.velocity': {_show(r.velocity)} must be [vx, vy]")
    names = [b.name for b in scene.bodies]
    if r.follows and r.follows not in names:
        raise SceneError(f"scene field 'refinement.follows': {_show(r.follows)} is not a body; allowed: "
                         + (", ".join(names) if names else "'' (the scene has no bodies)"))
    if r.follows and r.velocity != [0.0, 0.0]:
        raise SceneError("scene field 'refinement.velocity': a box that follows a body moves with it; "
                         "leave velocity out or set refinement.follows = ''")
    others = [b.name for b in scene.bodies if b.name != r.follows and b.motion != "fixed"]
    if others:
        raise SceneError(f"scene field 'refinement.follows': the moving bodies {others} would move in each level "
                         f"on their own; allowed: a refined scene's moving body is the one it follows")


def _check_air(scene: Scene) -> None:
    a, num = scene.air, scene.numerics
    if not a.enabled:
        if a.thickness > 0.0:
            raise SceneError("scene field 'air.thickness': the scene has no air; set air.region = 'layer' "
                             "or leave air.thickness out")
        return
    if a.region == "layer" and a.thickness <= 0.0:
        raise SceneError("scene field 'air.thickness': a layer of air needs its height above the water [m] > 0")
    if a.region == "layer" and scene.fluid.top + a.thickness > scene.tank.height + 1e-9:
        raise SceneError(f"scene field 'air.thickness': the layer's top {scene.fluid.top + a.thickness} m is above "
                         f"tank.height {scene.tank.height} m; allowed: <= {scene.tank.height - scene.fluid.top:g}")
    if a.region == "layer" and scene.fluid.y_start > 0.0:
        raise SceneError("scene field 'air.region': a layer lies on the water; under water above the floor the "
                         "air fills the tank: allowed with fluid.y_start > 0: 'tank'")
    if a.density >= scene.fluid.density:
        raise SceneError(f"scene field 'air.density': {a.density} kg/m^3 is not lighter than the water "
                         f"({scene.fluid.density}); allowed: < fluid.density")
    # each of these acts across the interface as if both phases were one fluid
    for name, value in (("delta", num.delta), ("shifting", num.shifting)):
        if value > 0.0:
            raise SceneError(f"scene field 'numerics.{name}': not coupled to a second phase; allowed with air: 0")
    if scene.fluid.viscosity > 0.0:
        raise SceneError("scene field 'fluid.viscosity': the laminar viscosity is not coupled to a second phase; "
                         "allowed with air: 0")
    if scene.refinement.enabled:
        raise SceneError("scene field 'air.region': air and refinement regions do not run together yet; "
                         "allowed with refinement.box: 'none'")


def _check_vertex_pairs(bodies: list[BodySpec]) -> None:
    # the schema says list[list[float]]; a ragged list such as [[0, 0], [1]] would make numpy fail
    # in the geometry checks
    for i, body in enumerate(bodies):
        for j, vertex in enumerate(body.vertices):
            if len(vertex) != 2:
                raise SceneError(f"scene field 'bodies[{i}].vertices[{j}]': expected [x, y], got {_show(vertex)}")
