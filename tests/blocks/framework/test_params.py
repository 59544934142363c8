"""Tier 1: typed parameters (and the YAML 1.1 trap, docs/diagram-format.md)."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.blocks.framework.params import Param, ParamError, ParamSet, bind_params
from gaitflow.blocks.framework.registry import lookup
from gaitflow.diagrams.model.yamlio import load_text


@pytest.mark.parametrize("text, want", [("1e-6", 1e-6), ("2.0e4", 2.0e4), (" 3 ", 3.0), ("-1.5E-3", -1.5e-3),
                                        ("inf", float("inf"))])
def test_float_strings_from_yaml_11_are_coerced(text, want):
    out = Param("x").coerce(text)
    assert out == want and type(out) is float


def test_the_yaml_reader_gives_yaml_12_numbers():
    # PyYAML alone reads 1e-6 as a string; our reader must not
    data = load_text("a: 1e-6\nb: 2.0e4\nc: 3\nd: '1e-6'\ne: 1.5\n")
    assert data["a"] == 1e-6 and type(data["a"]) is float
    assert data["b"] == 2.0e4 and type(data["b"]) is float
    assert data["c"] == 3 and type(data["c"]) is int
    assert data["d"] == "1e-6"   # quoted: a string, which the parameter then coerces
    assert Param("x").coerce(data["d"]) == 1e-6


def test_a_non_number_string_is_refused_with_a_clear_message():
    with pytest.raises(ParamError) as info:
        Param("x").coerce("abc")
    assert str(info.value) == "expected a number, got the string 'abc'"
    assert "without quotes" in info.value.hint


@pytest.mark.parametrize("kind", ["float", "int", "array"])
@pytest.mark.parametrize("value", [True, False, np.bool_(True)])
def test_bools_are_not_numbers(kind, value):
    with pytest.raises(ParamError, match="expected a number"):
        Param("x", kind).coerce(value if kind != "array" else [1.0, value])


def test_nan_is_refused():
    with pytest.raises(ParamError, match="NaN"):
        Param("x").coerce("nan")
    with pytest.raises(ParamError, match="NaN"):
        Param("x", "array").coerce([1.0, float("nan")])


def test_int():
    assert Param("n", "int").coerce("3") == 3 and type(Param("n", "int").coerce(3.0)) is int
    with pytest.raises(ParamError, match="expected an integer, got 2.5"):
        Param("n", "int").coerce(2.5)


def test_bounds():
    p = Param("T", bounds=(0.0, 10.0))
    assert p.coerce(0.0) == 0.0 and p.coerce(10) == 10.0
    with pytest.raises(ParamError, match="below the lower bound 0.0"):
        p.coerce(-1e-9)
    with pytest.raises(ParamError, match="above the upper bound 10.0"):
        p.coerce("1e2")
    arr = Param("v", "array", bounds=(None, 1.0))
    arr.coerce([0.5, 1.0])
    with pytest.raises(ParamError, match="above the upper bound"):
        arr.coerce([0.5, 1.5])   # element by element


def test_bool_and_strings():
    assert Param("b", "bool").coerce(True) is True
    with pytest.raises(ParamError, match="expected true or false"):
        Param("b", "bool").coerce("true")
    with pytest.raises(ParamError, match="expected true or false"):
        Param("b", "bool").coerce(1)
    with pytest.raises(ParamError, match="expected a string"):
        Param("s", "str").coerce(3)
    assert Param("l", "strs").coerce(["a", "b"]) == ("a", "b")
    with pytest.raises(ParamError, match="list of strings"):
        Param("l", "strs").coerce(["a", 1])


def test_choices_hint_the_nearest():
    p = Param("mode", "str", "linear", choices=("linear", "hold"))
    assert p.coerce("hold") == "hold"
    with pytest.raises(ParamError) as info:
        p.coerce("lineer")
    assert "'lineer' is not one of 'linear', 'hold'" in str(info.value)
    assert info.value.hint == "did you mean 'linear'?"


def test_arrays_are_float_read_only_and_shaped():
    p = Param("A", "array")
    a = p.coerce([[1, "2e0"], [3, 4]])
    assert a.dtype == float and a.shape == (2, 2) and a[0, 1] == 2.0
    with pytest.raises(ValueError):
        a[0, 0] = 5.0   # frozen: a block cannot change its parameters
    with pytest.raises(ParamError, match="rectangular"):
        p.coerce([[1, 2], [3]])
    with pytest.raises(ParamError, match=r"expected shape \(3,\), got \(2,\)"):
        Param("v", "array", shape=(3,)).coerce([1, 2])
    with pytest.raises(ParamError, match="expected a number"):
        p.coerce([1, "x"])


def test_unknown_kind_is_a_programming_error():
    with pytest.raises(TypeError, match="unknown kind"):
        Param("x", "complex")


# ---- a block's parameter set ---------------------------------------------------------
FIRST_ORDER = lookup("continuous.FirstOrder").params


def test_defaults_fill_in_and_values_coerce():
    pset, errors = bind_params(FIRST_ORDER, {"T": "2.5e-1"})
    assert errors == []
    assert pset.T == 0.25 and pset["k"] == 1.0
    np.testing.assert_array_equal(pset.y_start, 0.0)
    assert set(pset) == {"k", "T", "y_start"} and len(pset) == 3


def test_unknown_key_with_nearest_name():
    _, errors = bind_params(FIRST_ORDER, {"TT": 1.0})
    assert [k for k, _ in errors] == ["TT"]
    assert str(errors[0][1]) == "unknown parameter 'TT'"
    assert errors[0][1].hint == "did you mean 'T'?"


def test_unknown_key_without_a_near_name_lists_the_parameters():
    _, errors = bind_params(FIRST_ORDER, {"zzzz": 1.0})
    assert errors[0][1].hint == "parameters: k, T, y_start"


def test_required_missing():
    _, errors = bind_params(lookup("continuous.StateSpace").params, {"A": [[0.0]]})
    assert [k for k, _ in errors] == ["B", "C"]
    assert str(errors[0][1]) == "missing required parameter 'B' (input matrix (n x m))"


def test_bad_value_names_the_parameter():
    _, errors = bind_params(FIRST_ORDER, {"T": -1.0, "k": "abc"})
    msgs = dict((k, str(e)) for k, e in errors)
    assert msgs == {"T": "parameter 'T': value -1.0 is below the lower bound 1e-12",
                    "k": "parameter 'k': expected a number, got the string 'abc'"}


def test_parameter_sets_are_read_only():
    pset, _ = bind_params(FIRST_ORDER, {})
    with pytest.raises(AttributeError, match="read-only"):
        pset.T = 3.0
    with pytest.raises(AttributeError):
        pset.nope
    with pytest.raises(KeyError):
        pset["nope"]
    assert isinstance(pset, ParamSet)


def test_json_schema_of_a_parameter():
    s = Param("T", "float", 1.0, "time constant", "s", bounds=(0.0, None)).json_schema()
    number = s["anyOf"][0]
    assert number == {"type": "number", "minimum": 0.0}
    assert s["description"] == "time constant [s]" and s["default"] == 1.0
    assert "default" not in Param("A", "array").json_schema()   # required


def test_param_set_attributes_items_copies_and_read_only():
    import copy
    import pickle
    p = ParamSet({"period": 0.005, "keys": 2, "gain": [1.0, 2.0]})
    assert p.period == 0.005 and p["keys"] == 2 and list(p.keys()) == ["period", "keys", "gain"]
    for twin in (copy.copy(p), copy.deepcopy(p), pickle.loads(pickle.dumps(p))):
        assert dict(twin) == dict(p) and twin.period == 0.005
    with pytest.raises(AttributeError):
        p.period = 1.0
    with pytest.raises(AttributeError):
        p.missing
