"""A safe evaluator for numpy expressions, never ``eval``.

The text is parsed with :mod:`ast`; only arithmetic, comparisons, conditional
expressions, indexing, literals, the names given and a fixed set of numpy functions
are accepted. The tree is turned into nested closures once, so evaluating it again is
cheap (the Function block calls it every step).
"""
from __future__ import annotations

import ast
import operator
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

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
           ast.Pow: operator.pow, ast.MatMult: operator.matmul}
_UNOPS = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Not: operator.not_}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
           ast.Eq: operator.eq, ast.NotEq: operator.ne}


class ExpressionError(ValueError):
    """An expression that is not allowed or does not parse; col is 0-based in the text."""

    def __init__(self, message: str, col: int = 0):
        super().__init__(message)
        self.col = col


def compile_expression(text: str, names: tuple[str, ...]) -> Callable[[dict], Any]:
    """Return ``f(env) -> value`` for an expression over ``names`` (looked up in env)."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse expression {text!r}: {exc.msg}",
                              max((exc.offset or 1) - 1, 0)) from None
    return _build(tree.body, frozenset(names))


def evaluate(text: str, env: dict[str, Any]) -> Any:
    """Evaluate once (used for parameter expressions such as ``${w}**2``)."""
    return compile_expression(text, tuple(env))(env)


def free_names(text: str) -> set[str]:
    tree = ast.parse(text.strip(), mode="eval")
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
        return lambda env: op(a(env), b(env))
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
        return lambda env: np.where(c(env), a(env), b(env))
    if isinstance(node, (ast.Tuple, ast.List)):
        parts = [_build(v, names) for v in node.elts]
        return lambda env: np.array([p(env) for p in parts])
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
        fn, args = FUNCTIONS[node.func.id], [_build(a, names) for a in node.args]
        return lambda env: fn(*[a(env) for a in args])
    raise ExpressionError(f"{type(node).__name__} is not allowed in an expression", col)


def _build_index(node: ast.AST, names: frozenset) -> Callable[[dict], Any]:
    if isinstance(node, ast.Slice):
        parts = [None if v is None else _build(v, names) for v in (node.lower, node.upper, node.step)]
        return lambda env: slice(*[None if p is None else int(p(env)) for p in parts])
    if isinstance(node, ast.Tuple):
        parts = [_build_index(v, names) for v in node.elts]
        return lambda env: tuple(p(env) for p in parts)
    inner = _build(node, names)
    return lambda env: int(inner(env))
