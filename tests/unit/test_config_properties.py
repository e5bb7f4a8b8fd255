"""Property tests of the scene loader: whatever a TOML table, a --set pair or an expression holds,
loading either succeeds or raises a SceneError that names a field, never another exception.

The examples are derandomized and few (100 a test), so the file runs in seconds.
"""
import copy
import dataclasses
import math
import re
from typing import get_args, get_origin, get_type_hints

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from warpsph.config import Scene, SceneError, evaluate_expression, read_scene_data, scene_from_dict
from warpsph.scenes import scene_path
from sph_fixtures import tank_dict

# derandomize: the same examples on every run and machine; database=None: nothing replayed from
# (or saved to) .hypothesis/; one bug reported: shrinking one is quicker than shrinking several
PROPERTY = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                    report_multiple_bugs=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _schema_classes(cls=Scene):
    """Scene and every dataclass nested in it (directly or as list items)."""
    yield cls
    for tp in get_type_hints(cls).values():
        inner = get_args(tp)[0] if get_origin(tp) is list else tp
        if dataclasses.is_dataclass(inner):
            yield from _schema_classes(inner)


FIELD_NAMES = sorted({f.name for cls in _schema_classes() for f in dataclasses.fields(cls)})
FUNCTIONS = ["sqrt", "sin", "cos", "tan", "exp", "log", "radians", "degrees", "min", "max"]
NAMED_FIELD = re.compile(r"scene field '([^']+)'")
# any code point but surrogates; named explicitly because st.text()'s default (codec utf-8) spends
# seconds building its character table on a fresh checkout
CHARACTERS = st.characters()


def _named_field(message: str) -> str | None:
    match = NAMED_FIELD.match(message)
    return match.group(1) if match else None


# ---------------------------------------------------------------------------------------------
# Expressions: a small grammar of numbers, names, operators (allowed or not), calls of any arity,
# parentheses, and long or deep repetitions
# ---------------------------------------------------------------------------------------------

_numbers = st.one_of(
    st.integers(0, 10**6).map(str),
    st.floats(min_value=0.0, allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(["0", "1", "2", "0.5", "1e308", "1e-320", "1e999", "9" * 400, "0x10", "1_0", "1j", "''"]),
)
_names = st.sampled_from(["H", "pi", "x", "True", "None", "nan", "sqrt", "__import__"])
_BINARY_OPS = ["+", "-", "*", "/", "**", "%", "//", "<", "and", "@", ","]


def _repeated(expr: str, count: int, form: str) -> str:
    return {"parens": "(" * count + expr + ")" * count, "minus": "-" * count + expr,
            "sum": expr + "+1" * count, "power": expr + "**10" * count}[form]


def _compound(inner, repeat_counts):
    return st.one_of(
        st.builds(lambda a, op, b: f"{a} {op} {b}", inner, st.sampled_from(_BINARY_OPS), inner),
        st.builds(lambda op, a: op + a, st.sampled_from(["-", "+", "~", "not "]), inner),
        st.builds(lambda f, args: f"{f}({', '.join(args)})",
                  st.sampled_from(FUNCTIONS + ["abs", "open"]), st.lists(inner, max_size=3)),
        st.builds(lambda f, a: f"{f}(x={a})", st.sampled_from(FUNCTIONS), inner),
        inner.map(lambda a: f"({a})"),
        # counts from a list, not st.integers: hypothesis favours small integers, and the bounds on
        # size and depth are only reached by long runs
        st.builds(_repeated, inner, st.sampled_from(repeat_counts),
                  st.sampled_from(["parens", "minus", "sum", "power"])),
    )


def _expressions(repeat_counts):
    return st.recursive(st.one_of(_numbers, _names), lambda inner: _compound(inner, repeat_counts),
                        max_leaves=12)


expressions = _expressions([2, 60, 150])  # around the depth bound of 100
huge_expressions = _expressions([600, 3000, 20_000])  # past the recursion limit and the size bound


def _assert_evaluates_or_names_the_field(text: str):
    try:
        value = evaluate_expression(text, {"H": 0.5}, "fluid.depth")
    except SceneError as exc:
        assert str(exc).startswith("scene field 'fluid.depth': "), str(exc)
    else:
        assert math.isfinite(value)
    _assert_loads_or_names_a_field({**tank_dict(), "parameters": {"H": 0.5, "P": text}})


@PROPERTY
@given(expressions)
def test_random_expressions_evaluate_or_name_the_field(text):
    _assert_evaluates_or_names_the_field(text)


# Without shrinking: on a failure hypothesis would spend its full five minutes shrinking a
# 20 000-character expression; the example is reported as generated.
@settings(PROPERTY, max_examples=50, phases=[Phase.explicit, Phase.reuse, Phase.generate])
@given(huge_expressions)
def test_huge_expressions_evaluate_or_name_the_field(text):
    _assert_evaluates_or_names_the_field(text)


# ---------------------------------------------------------------------------------------------
# Random TOML tables: nested tables and arrays of random scalars and strings, free-form or
# shaped like the scene schema (its keys, random values)
# ---------------------------------------------------------------------------------------------

# strings: random text, words the schema allows, and a few expressions (the grammar above is
# exercised on its own; drawn here inside random tables it would make generating them slow)
_strings = st.one_of(st.text(CHARACTERS, max_size=12),
                     st.sampled_from(["tank", "../escape", "a/b", ".hidden", "left", "gaussian", "pressure",
                                      "H", "2 * H", "sqrt(1, 2)", "min()", "(-8)**0.5", "10**10**10", "1e308*10",
                                      "1" + "+1" * 3000, "(" * 300 + ")" * 300, "1/0", "open('x')"]))
scalars = st.one_of(st.booleans(), st.integers(-2**70, 2**70), st.just(10**400), st.floats(), _strings,
                    st.dates())
keys = st.one_of(st.sampled_from(FIELD_NAMES), st.text(CHARACTERS, max_size=8))
toml_values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=4),
                           max_leaves=6)


def scene_shaped(cls=Scene):
    """Tables with some of cls's keys, each a random value or, for a nested table, a table shaped
    like it (and now and then an unknown key)."""
    hints = get_type_hints(cls)

    def value_for(tp):
        inner = get_args(tp)[0] if get_origin(tp) is list else tp
        if not dataclasses.is_dataclass(inner):
            return toml_values
        shaped = scene_shaped(inner)
        return (st.lists(shaped, max_size=2) if inner is not tp else shaped) | toml_values

    fields = st.fixed_dictionaries({}, optional={name: value_for(tp) for name, tp in hints.items()})
    return st.builds(lambda table, extra: {**extra, **table}, fields, st.dictionaries(keys, toml_values, max_size=1))


def _assert_loads_or_names_a_field(data: dict, overrides=()):
    try:
        scene_from_dict(data, overrides)
    except SceneError as exc:
        field = _named_field(str(exc))
        assert field or (overrides and str(exc).startswith("--set")), str(exc)
        if field and not overrides:
            head = re.split(r"[.\[ ]", field)[0]
            assert head in set(data) | set(FIELD_NAMES) | {"scene"}, str(exc)


@PROPERTY
@given(st.one_of(st.dictionaries(keys, toml_values, max_size=6), scene_shaped()))
def test_random_tables_load_or_name_a_field(table):
    _assert_loads_or_names_a_field(table)


# ---------------------------------------------------------------------------------------------
# Mutations of valid scenes: random keys removed, renamed, replaced or retyped
# ---------------------------------------------------------------------------------------------

def _bases() -> dict:
    bases = {"tank_dict": tank_dict()}
    for name in ("tank", "dambreak", "wedge15"):
        bases[name] = read_scene_data(scene_path(name))
    bases["wedge15"]["numerics"]["resolution"] = 20.0  # the body checks build the water lattice
    return bases


BASES = _bases()
# moderate numbers: a valid mutation of the wedge scene builds its water lattice, which a
# resolution or tank size of 1e300 would make enormous (that is the run's job to refuse, not this test's)
_moderate = st.one_of(st.floats(-500, 500), st.integers(-1000, 1000),
                      st.sampled_from([math.nan, math.inf, -math.inf, 1e308, 5e-324, -0.0, 2**63, 10**400]))
mutation_values = st.recursive(st.one_of(st.booleans(), _moderate, _strings),
                               lambda inner: st.lists(inner, max_size=3) | st.dictionaries(keys, inner, max_size=3),
                               max_leaves=6)


def _slots(node):
    """Every (container, key) pair of a nested table, depth first."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in list(items):
        yield node, key
        yield from _slots(child)


def _retyped(value) -> list:
    return [str(value), [value], {"value": value}, True, 1, 1.0, "1"]


def _mutate(data: dict, draw) -> None:
    slots = list(_slots(data))
    if not slots:
        return
    container, key = draw(st.sampled_from(slots))
    how = draw(st.sampled_from(["remove", "rename", "replace", "retype"]))
    if how == "remove":
        del container[key]
    elif how == "rename" and isinstance(container, dict):
        container[draw(keys)] = container.pop(key)
    elif how == "retype":
        container[key] = draw(st.sampled_from(_retyped(container[key])))
    else:
        container[key] = draw(mutation_values)


@PROPERTY
@given(st.sampled_from(sorted(BASES)), st.data())
def test_mutated_scenes_load_or_name_a_field(base, data):
    scene = copy.deepcopy(BASES[base])
    for _ in range(data.draw(st.integers(1, 3))):
        _mutate(scene, data.draw)
    _assert_loads_or_names_a_field(scene)


# ---------------------------------------------------------------------------------------------
# --set KEY=VALUE: random keys (real names, indices, odd text) and values (TOML, expressions, junk)
# ---------------------------------------------------------------------------------------------

_key_parts = st.one_of(
    st.sampled_from(["fluid", "depth", "tank", "walls", "probes", "p_c25", "0", "7", "99", "\u00b2", "name",
                     "run", "t_end", "parameters", "H", "bodies", "x", "", " "]),
    st.text(CHARACTERS, max_size=6))
_set_keys = st.lists(_key_parts, min_size=1, max_size=4).map(".".join)
_set_values = st.one_of(st.text(CHARACTERS, max_size=12), expressions,
                        st.sampled_from(["1", "0.5", "true", "[1, 2]", "{a = 1}", "'s'", "[[[", "1" * 5000,
                                         "[" * 600 + "]" * 600, "1\nv = 2", "1\n[x]", "", "nan", "inf"]))
assignments = st.one_of(st.builds(lambda k, v: f"{k}={v}", _set_keys, _set_values), st.text(CHARACTERS, max_size=16))


@PROPERTY
@given(st.lists(assignments, min_size=1, max_size=3))
def test_random_overrides_load_or_name_a_field(overrides):
    _assert_loads_or_names_a_field(BASES["tank"], overrides)
