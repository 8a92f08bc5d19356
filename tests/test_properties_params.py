"""Property tests of parameter sets: any field mutation of a preset, given as a dict
(``Plant.from_dict``) or as a TOML file (``Plant.from_toml``), gives a ``ParameterError`` naming
the field (and the bound it broke), or a plant that simulates 50 ms to completion or to
``SimulationDiverged``; never another exception.

Mutations: a value of any type (NaN, ±inf, 0, ±1e308, subnormals, ints beyond the float range,
negative numbers, strings, bools, null, lists, tables), a number scaled to an extreme, a key
deleted, an unknown key added, a list entry dropped. Presets come from ``frogtongue.PRESETS``
and fields from each preset's own dict, so new presets and sections are covered as they are
added. Budgets: the hypothesis profiles of ``tests/conftest.py``.
"""

from __future__ import annotations

import copy
import math
import os
import tempfile

from hypothesis import given, strategies as st

import frogtongue
from frogtongue import ParameterError, Plant, SimulationDiverged

PRESETS = tuple(frogtongue.PRESETS)
DICTS = {name: Plant.preset(name).to_dict() for name in PRESETS}
TOMLS = {name: Plant.preset(name).to_toml() for name in PRESETS}

NUMBERS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, -5e-324, 1e-300, -1.0,
                     10**400, -(10**400), 0, 1, -1]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
)
VALUES = st.one_of(NUMBERS, st.text(max_size=6), st.booleans(), st.none(), st.lists(st.floats(-2, 2), max_size=3),
                   st.dictionaries(st.text(max_size=4), st.integers(0, 3), max_size=2))
FACTORS = st.sampled_from([-1.0, 0.0, 1e-300, 1e-12, 1e-6, 1e6, 1e12, 1e300])
TOML_LITERALS = st.sampled_from(["nan", "-nan", "inf", "-inf", "1e400", "1e308", "-1e308", "5e-324", "0", "-0.0", "-1",
                                 "1e-300", "1e300", '"text"', "true", "[]", "{}", "[1.0, nan]",
                                 "9223372036854775807"])


def leaves(tree, path=()):
    """Every path to a leaf (and to every dict and list) of a nested dict/list."""
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.append(path + (k,))
            out += leaves(v, path + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out.append(path + (i,))
            out += leaves(v, path + (i,))
    return out


def field_name(path) -> str:
    s = ""
    for p in path:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


@st.composite
def dict_mutation(draw):
    name = draw(st.sampled_from(PRESETS))
    d = copy.deepcopy(DICTS[name])
    paths = leaves(d)
    path = draw(st.sampled_from(paths))
    parent = d
    for p in path[:-1]:
        parent = parent[p]
    key = path[-1]
    kind = draw(st.sampled_from(["value", "scale", "delete", "extra"]))
    value = None
    if kind == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
        value = parent[key] * draw(FACTORS)
        parent[key] = value
    elif kind == "delete":
        del parent[key]
    elif kind == "extra" and isinstance(parent, dict):
        parent[f"{key}_extra"] = draw(VALUES)
    else:
        kind = "value"
        value = draw(VALUES)
        parent[key] = value
    return name, d, kind, path, value


def check_parameter_error(e: ParameterError) -> None:
    msg = str(e)
    assert e.field, msg
    assert msg.startswith(e.field), msg
    assert "line 1 column" not in msg and "np.float64" not in msg, msg


def simulates_50_ms(plant: Plant) -> None:
    try:
        r = plant.simulate(0.05)
    except SimulationDiverged as exc:
        assert math.isfinite(exc.time_s) or math.isnan(exc.time_s)
        return
    assert len(r.time_s) > 1


def non_finite(v) -> bool:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return not math.isfinite(float(v))
    except OverflowError:
        return True


@given(dict_mutation())
def test_any_field_mutation_of_a_parameter_dict_names_the_field_or_simulates(case):
    name, d, kind, path, value = case
    try:
        plant = Plant.from_dict(d)
    except ParameterError as e:
        check_parameter_error(e)
        if kind in ("value", "scale") and non_finite(value):
            assert "must be finite" in str(e), str(e)
            assert e.field == field_name(path), (e.field, field_name(path))
        return
    simulates_50_ms(plant)


@given(st.sampled_from(PRESETS), st.data())
def test_any_line_mutation_of_a_parameter_toml_file_names_the_field_or_simulates(name, data):
    lines = TOMLS[name].split("\n")
    assignments = [i for i, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith("#")]
    i = data.draw(st.sampled_from(assignments))
    key = lines[i].split("=", 1)[0].strip()
    kind = data.draw(st.sampled_from(["value", "delete", "extra"]))
    literal = data.draw(TOML_LITERALS)
    if kind == "value":
        lines[i] = f"{key} = {literal}"
    elif kind == "delete":
        del lines[i]
    else:
        lines.insert(i, f"{key}_extra = {literal}")
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
        fh.write("\n".join(lines))
    try:
        plant = Plant.from_toml(fh.name)
    except ParameterError as e:
        msg = str(e)
        assert e.field and msg.startswith(e.field), msg
        if kind == "value" and literal in ("nan", "-nan", "inf", "-inf"):
            # a number field says "must be finite"; a string or table field says what it expected
            assert any(w in msg for w in ("must be finite", "expected", "invalid type", "wanted")), msg
        return
    finally:
        os.unlink(fh.name)
    simulates_50_ms(plant)


def test_nan_in_a_parameter_dict_says_must_be_finite_and_names_the_field():
    d = copy.deepcopy(DICTS[PRESETS[0]])
    d["segment"][1]["mass_kg"] = float("nan")
    try:
        Plant.from_dict(d)
    except ParameterError as e:
        assert str(e) == "segment[1].mass_kg = nan: must be finite"
        assert e.field == "segment[1].mass_kg"
    else:
        raise AssertionError("a NaN mass was accepted")


def test_infinity_in_a_parameter_toml_file_says_must_be_finite_and_names_the_field():
    text = TOMLS[PRESETS[0]]
    first = text.index("\nmass_kg = ") + 1
    end = text.index("\n", first)
    try:
        Plant.from_toml_str(text[:first] + "mass_kg = inf" + text[end:])
    except ParameterError as e:
        assert e.field == "segment[0].mass_kg" and "must be finite" in str(e), str(e)
    else:
        raise AssertionError("an infinite mass was accepted")


def test_a_wrong_type_in_a_parameter_dict_names_the_field_without_json_positions():
    d = copy.deepcopy(DICTS[PRESETS[0]])
    d["segment"][0]["length_m"] = "long"
    try:
        Plant.from_dict(d)
    except ParameterError as e:
        assert e.field == "segment[0].length_m"
        assert str(e) == 'segment[0].length_m: invalid type: string "long", expected f64', str(e)
    else:
        raise AssertionError("a string length was accepted")
