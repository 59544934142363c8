"""A safe evaluator for numpy expressions, never ``eval``.

The text is parsed with :mod:`ast`; only arithmetic, comparisons, conditional
expressions, indexing, literals, the names given and a fixed set of numpy functions
are accepted. The tree is turned into nested closures once, so evaluating it again is
cheap (the Function block calls it every step).

Expressions come from untrusted files (docs/threat-model.md), so the work one may ask
for is bounded (:data:`LIMITS`): the text's length, the tree's depth, the size of
integers (``9**9**9`` is refused before it is computed) and of arrays (``ones(10**9)``
is refused before it is allocated). Each is an :class:`ExpressionError`.
"""
from __future__ import annotations

import ast
import math
import operator
import os
from collections.abc import Callable
from typing import Any

import numpy as np

FUNCTIONS: dict[str, Any] = {
    name: getattr(np, name) for name in (
        "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
        "exp", "log", "log10", "sqrt", "abs", "sign", "floor", "ceil", "minimum", "maximum",
        "clip", "where", "hypot", "sum", "dot", "cross", "array", "zeros", "ones", "mod",
        "deg2rad", "rad2deg", "square", "mean", "min", "max",
    )
}
FUNCTIONS["norm"] = np.linalg.norm
CONSTANTS = {"pi": np.pi, "e": np.e, "inf": np.inf}



def _limit(env: str, default: int) -> int:
    try:
        return max(int(os.environ.get(env, default)), 1)
    except ValueError:
        return default


#: Bounds on one expression; the array size is the one a model may need to raise
#: (environment variable GAITFLOW_MAX_ARRAY_SIZE, elements of one array).
LIMITS = {
    "text": 10_000,                                            # characters of the expression
    "depth": 100,                                              # operators inside each other
    "int_bits": 4_000,                                         # bits of an integer (about 1,200 digits)
    "array_size": _limit("GAITFLOW_MAX_ARRAY_SIZE", 10**6),    # elements of an array
}


def _size(shape) -> int:
    return math.prod(int(n) for n in shape)


def _check_array_size(n: int) -> None:
    if n > LIMITS["array_size"]:
        raise ExpressionError(f"an array of {n:,} elements is too large (the limit is {LIMITS['array_size']:,}; "
                              "raise it with the environment variable GAITFLOW_MAX_ARRAY_SIZE)")


def _bounded(value):
    """Refuse an integer past the bit limit and object arrays (unbounded integers in numpy)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > LIMITS["int_bits"]:
        raise ExpressionError(f"an integer of {value.bit_length():,} bits is too large "
                              f"(the limit is {LIMITS['int_bits']:,} bits)")
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise ExpressionError("array elements must be numbers of at most 64 bits")
        _check_array_size(value.size)
    return value


def _broadcast(*args) -> None:
    """Refuse an elementwise operation whose result would be too large, before it runs."""
    shapes = [np.shape(a) for a in args if isinstance(a, np.ndarray) and a.ndim]
    if len(shapes) > 1:
        try:
            shape = np.broadcast_shapes(*shapes)
        except ValueError:
            return   # shapes that do not broadcast: numpy's own error says so
        _check_array_size(_size(shape))


def _pow(a, b):
    if isinstance(a, int) and isinstance(b, int) and b > 0 and abs(a) > 1 and \
            b * math.log2(abs(a)) > LIMITS["int_bits"]:
        raise ExpressionError(f"{_short(a)}**{_short(b)} is too large an integer "
                              f"(the limit is {LIMITS['int_bits']:,} bits; write {_short(a)}.0 for a float)")
    _broadcast(a, b)
    return operator.pow(a, b)


def _short(n: int) -> str:
    text = str(n) if abs(n) < 10**30 else f"(an integer of {n.bit_length()} bits)"
    return text


def _elementwise(op):
    def run(a, b):
        _broadcast(a, b)
        return op(a, b)
    return run


def _product(op):
    """dot, @: the result has the rows of one operand and the columns of the other."""
    def run(a, b, *rest):
        if np.ndim(a) == 0 or np.ndim(b) == 0:
            _check_array_size(max(int(np.size(a)), int(np.size(b))))
        else:
            rows = int(np.size(a)) // max(np.shape(a)[-1], 1)
            cols = int(np.size(b)) // max(np.shape(b)[-2], 1) if np.ndim(b) >= 2 else 1
            _check_array_size(rows * cols)
        return op(a, b, *rest)
    return run


def _sized(fn):
    """zeros, ones: the shape asked for is checked before anything is allocated."""
    def run(shape, *rest):
        try:
            dims = [int(n) for n in np.ravel(shape)]
        except (TypeError, ValueError, OverflowError):
            return fn(shape, *rest)
        if any(n < 0 for n in dims):
            raise ExpressionError(f"{fn.__name__}: negative dimensions {dims}")
        _check_array_size(_size(dims))
        return fn(shape, *rest)
    return run


_BINOPS = {ast.Add: _elementwise(operator.add), ast.Sub: _elementwise(operator.sub),
           ast.Mult: _elementwise(operator.mul), ast.Div: _elementwise(operator.truediv),
           ast.FloorDiv: _elementwise(operator.floordiv), ast.Mod: _elementwise(operator.mod),
           ast.Pow: _pow, ast.MatMult: _product(operator.matmul)}
_UNOPS = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Not: operator.not_}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
           ast.Eq: operator.eq, ast.NotEq: operator.ne}


class ExpressionError(ValueError):
    """An expression that is not allowed or does not parse; col is 0-based in the text."""

    def __init__(self, message: str, col: int = 0):
        super().__init__(message)
        self.col = col


def _parse(text: str) -> ast.Expression:
    """The tree of an expression within the text and depth limits."""
    if not isinstance(text, str):
        raise ExpressionError(f"an expression is text, not {type(text).__name__}")
    if len(text) > LIMITS["text"]:
        raise ExpressionError(f"an expression of {len(text):,} characters is too long "
                              f"(the limit is {LIMITS['text']:,})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse expression {text[:80]!r}{'...' if len(text) > 80 else ''}: "
                              f"{exc.msg}", max((exc.offset or 1) - 1, 0)) from None
    except (RecursionError, MemoryError, ValueError):   # ValueError: a NUL in the text
        raise ExpressionError("cannot parse expression: nested too deeply or not text") from None
    todo = [(tree.body, 1)]
    while todo:   # without recursion: the depth is what is being checked
        node, depth = todo.pop()
        if depth > LIMITS["depth"]:
            raise ExpressionError(f"expression nested too deeply (more than {LIMITS['depth']} levels)",
                                  getattr(node, "col_offset", 0))
        todo.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return tree


def compile_expression(text: str, names: tuple[str, ...]) -> Callable[[dict], Any]:
    """Return ``f(env) -> value`` for an expression over ``names`` (looked up in env)."""
    return _build(_parse(text).body, frozenset(names))


def evaluate(text: str, env: dict[str, Any]) -> Any:
    """Evaluate once (used for parameter expressions such as ``${w}**2``)."""
    return compile_expression(text, tuple(env))(env)


def free_names(text: str) -> set[str]:
    tree = _parse(text)
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} - set(FUNCTIONS) - set(CONSTANTS)


def _build(node: ast.AST, names: frozenset) -> Callable[[dict], Any]:
    col = getattr(node, "col_offset", 0)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, (int, float, complex, bool)) and not isinstance(node.value, complex):
            value = node.value
            return lambda env: value
        raise ExpressionError(f"only numbers are allowed as literals, not {node.value!r}", col)
    if isinstance(node, ast.Name):
        key = node.id
        if key in names:
            return lambda env: env[key]
        if key in CONSTANTS:
            value = CONSTANTS[key]
            return lambda env: value
        raise ExpressionError(f"unknown name {key!r} (known: {', '.join(sorted(names)) or 'none'})", col)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        op, a, b = _BINOPS[type(node.op)], _build(node.left, names), _build(node.right, names)
        return lambda env: _bounded(op(a(env), b(env)))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
        op, a = _UNOPS[type(node.op)], _build(node.operand, names)
        return lambda env: op(a(env))
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMPOPS:
        op, a, b = _CMPOPS[type(node.ops[0])], _build(node.left, names), _build(node.comparators[0], names)
        return lambda env: op(a(env), b(env))
    if isinstance(node, ast.BoolOp):
        parts = [_build(v, names) for v in node.values]
        if isinstance(node.op, ast.And):
            return lambda env: np.logical_and.reduce([p(env) for p in parts])
        return lambda env: np.logical_or.reduce([p(env) for p in parts])
    if isinstance(node, ast.IfExp):
        c, a, b = _build(node.test, names), _build(node.body, names), _build(node.orelse, names)
        return lambda env: _bounded(_where(c(env), a(env), b(env)))
    if isinstance(node, (ast.Tuple, ast.List)):
        parts = [_build(v, names) for v in node.elts]
        return lambda env: _bounded(_array([p(env) for p in parts]))
    if isinstance(node, ast.Subscript):
        base, index = _build(node.value, names), _build_index(node.slice, names)
        return lambda env: base(env)[index(env)]
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            fname = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ExpressionError(f"function {fname!r} is not allowed "
                                  f"(allowed: {', '.join(sorted(FUNCTIONS))})", col)
        if node.keywords:
            raise ExpressionError("keyword arguments are not allowed", col)
        fn, args = _checked(node.func.id), [_build(a, names) for a in node.args]
        return lambda env: _bounded(fn(*[a(env) for a in args]))
    raise ExpressionError(f"{type(node).__name__} is not allowed in an expression", col)


def _where(c, a, b):
    _broadcast(c, a, b)
    return np.where(c, a, b)


def _array(parts: list):
    _check_array_size(sum(int(np.size(p)) for p in parts))
    return np.array(parts)


def _checked(name: str) -> Callable:
    """A whitelisted function with its result's size checked before it runs."""
    fn = FUNCTIONS[name]
    if name in ("zeros", "ones"):
        return _sized(fn)
    if name == "dot":
        return _product(fn)

    def run(*args):
        _broadcast(*args)
        return fn(*args)
    return run


def _build_index(node: ast.AST, names: frozenset) -> Callable[[dict], Any]:
    if isinstance(node, ast.Slice):
        parts = [None if v is None else _build(v, names) for v in (node.lower, node.upper, node.step)]
        return lambda env: slice(*[None if p is None else int(p(env)) for p in parts])
    if isinstance(node, ast.Tuple):
        parts = [_build_index(v, names) for v in node.elts]
        return lambda env: tuple(p(env) for p in parts)
    inner = _build(node, names)
    return lambda env: int(inner(env))
