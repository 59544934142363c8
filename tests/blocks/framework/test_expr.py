"""Tier 1: the safe expression evaluator (math.Function, ${...} parameter expressions)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.expr import ExpressionError, compile_expression, evaluate, free_names


@pytest.mark.parametrize("text, env, want", [
    ("1 + 2 * 3 - 4 / 8", {}, 6.5),
    ("2 ** 10 // 3 % 7", {}, (2 ** 10 // 3) % 7),
    ("-x + +x", {"x": 3.0}, 0.0),
    ("sin(x)**2 + cos(x)**2", {"x": 0.37}, 1.0),
    ("sqrt(16) + exp(0) + log(e) + log10(100)", {}, 8.0),
    ("arctan2(1, 1) * 4", {}, math.pi),
    ("abs(-2) + sign(-3) + floor(2.7) + ceil(2.1)", {}, 2.0 - 1.0 + 2.0 + 3.0),
    ("minimum(a, b) + maximum(a, b)", {"a": 1.0, "b": 5.0}, 6.0),
    ("clip(x, -1, 1)", {"x": 7.0}, 1.0),
    ("hypot(3, 4) + norm(v)", {"v": np.array([6.0, 8.0])}, 15.0),
    ("sum(v) + mean(v) + min(v) + max(v)", {"v": np.array([1.0, 2.0, 3.0])}, 6.0 + 2.0 + 1.0 + 3.0),
    ("dot(v, v)", {"v": np.array([1.0, 2.0])}, 5.0),
    ("v[1] + v[-1]", {"v": np.array([1.0, 2.0, 4.0])}, 6.0),
    ("sum(v[1:])", {"v": np.array([1.0, 2.0, 4.0])}, 6.0),
    ("m[1, 0]", {"m": np.array([[1.0, 2.0], [3.0, 4.0]])}, 3.0),
    ("1 if x > 0 else 2", {"x": -1.0}, 2.0),
    ("(x > 0) and (x < 2)", {"x": 1.0}, True),
    ("not (x == 1)", {"x": 1.0}, False),
    ("pi if inf > 1e308 else 0", {}, math.pi),
    ("deg2rad(180)", {}, math.pi),
])
def test_allowed_expressions(text, env, want):
    got = evaluate(text, env)
    if isinstance(want, bool):
        assert bool(got) is want
    else:
        assert float(got) == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_vectors_and_where():
    fn = compile_expression("where(u > 0, u, 0) + [1, 2, 3]", ("u",))
    np.testing.assert_array_equal(fn({"u": np.array([-1.0, 2.0, -3.0])}), [1.0, 4.0, 3.0])
    np.testing.assert_array_equal(evaluate("cross(a, b)", {"a": np.array([1.0, 0, 0]), "b": np.array([0, 1.0, 0])}),
                                  [0.0, 0.0, 1.0])


def test_compiled_once_evaluated_many_times():
    fn = compile_expression("k * u + t", ("u", "t", "k"))
    assert [fn({"u": u, "t": 1.0, "k": 2.0}) for u in (0.0, 1.0, 2.0)] == [1.0, 3.0, 5.0]


@pytest.mark.parametrize("text, words", [
    ("__import__('os')", "function '__import__' is not allowed"),
    ("__import__('os').system('true')", "is not allowed"),
    ("u.__class__", "Attribute is not allowed"),
    ("u.__class__.__bases__[0].__subclasses__()", "not allowed"),
    ("np.sin(u)", "function 'np.sin' is not allowed"),
    ("lambda: 1", "Lambda is not allowed"),
    ("(lambda x: x)(1)", "is not allowed"),
    ("[i for i in u]", "ListComp is not allowed"),
    ("{i for i in u}", "SetComp is not allowed"),
    ("{i: i for i in u}", "DictComp is not allowed"),
    ("sum(i for i in u)", "GeneratorExp is not allowed"),
    ("foo + 1", "unknown name 'foo' (known: u)"),
    ("eval('1')", "function 'eval' is not allowed"),
    ("open('/etc/passwd')", "function 'open' is not allowed"),
    ("exec('x = 1')", "function 'exec' is not allowed"),
    ("getattr(u, 'real')", "function 'getattr' is not allowed"),
    ("'abc'", "only numbers are allowed as literals"),
    ("b'x'", "only numbers are allowed as literals"),
    ("clip(u, a_min=0)", "keyword arguments are not allowed"),
    ("(x := 1)", "NamedExpr is not allowed"),
    ("{'a': 1}", "Dict is not allowed"),
    ("0 < u < 1", "Compare is not allowed"),
    ("f'{u}'", "JoinedStr is not allowed"),
    ("1 +", "cannot parse expression"),
])
def test_refused_expressions(text, words):
    with pytest.raises(ExpressionError) as info:
        compile_expression(text, ("u",))
    assert words in str(info.value)


def test_never_uses_eval(monkeypatch):
    """The evaluator walks the tree itself: with eval and exec gone it still works."""
    import builtins

    def refuse(*args, **kw):
        raise AssertionError("eval/exec called")

    monkeypatch.setattr(builtins, "eval", refuse)
    monkeypatch.setattr(builtins, "exec", refuse)
    assert compile_expression("sqrt(u) * 2 + t", ("u", "t"))({"u": 9.0, "t": 1.0}) == 7.0


def test_error_column_points_at_the_offending_name():
    with pytest.raises(ExpressionError) as info:
        compile_expression("1 + foo", ("u",))
    assert info.value.col == 4


def test_free_names():
    assert free_names("sin(a) + b * pi + t") == {"a", "b", "t"}


# ---- bounded work for untrusted expressions (issue 12) ---------------------------------
@pytest.mark.parametrize("text, words", [
    ("9**9**9", "too large an integer"),
    ("10**10**10", "too large an integer"),
    ("(10**1000)*(10**1000)*(10**1000)", "too large"),
    ("ones(2*10**8)", "GAITFLOW_MAX_ARRAY_SIZE"),
    ("zeros([1000, 1000, 1000])", "too large"),
    ("ones(10**6) + ones([10**6, 1])", "too large"),
    ("ones([10**6, 1]) @ ones([1, 10**6])", "too large"),
    ("array([10**30, 1])", "at most 64 bits"),
    ("+".join(["x"] * 2000), "nested too deeply"),
    ("-" * 3000 + "x", "nested too deeply"),
    ("(" * 500 + "x" + ")" * 500, "nested"),
    ("x" + " " * 20000, "too long"),
])
def test_work_is_bounded(text, words):
    import time
    t0 = time.process_time()
    with pytest.raises(ExpressionError, match=words):
        compile_expression(text, ("x",))({"x": 1})
    assert time.process_time() - t0 < 2.0


def test_the_bounds_leave_ordinary_expressions_alone():
    assert evaluate("2**64 + 10**300 // 10**299", {}) == 2**64 + 10
    assert evaluate("2.0**1000", {}) == 2.0**1000
    assert evaluate("sum(ones(1000) * zeros(1000))", {}) == 0.0
    assert evaluate("dot(ones(10**5), ones(10**5))", {}) == 10**5
    assert evaluate("+".join(["x"] * 90), {"x": 1}) == 90


def test_the_array_limit_is_a_setting(monkeypatch):
    from gaitflow.blocks.framework import expr
    monkeypatch.setitem(expr.LIMITS, "array_size", 10)
    assert evaluate("sum(ones(10))", {}) == 10
    with pytest.raises(ExpressionError, match="11 elements"):
        evaluate("ones(11)", {})


def test_a_deep_function_block_is_a_located_error():
    from gaitflow.blocks.framework.errors import GaitflowError
    from gaitflow.diagrams.model.loader import load_diagram_text
    expr = "+".join(["u"] * 2000)
    text = f"blocks:\n  c: {{type: sources.Constant, params: {{k: 1.0}}}}\n" \
           f"  f: {{type: math.Function, params: {{expr: '{expr}'}}}}\nconnections: [c.y -> f.u]\n"
    with pytest.raises(GaitflowError) as info:
        load_diagram_text(text, "d.yaml")
    assert "nested too deeply" in info.value.format() and info.value.loc.line == 3
