"""Math: static functions of the inputs (Modelica.Blocks.Math)."""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.expr import ExpressionError, compile_expression
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register

_U = Port("u", None, doc="input")
_Y = Port("y", None, doc="output")


def _scalar_or_array(value: np.ndarray):
    return float(value) if value.shape == () else value


@register("math.Gain")
class Gain(Block):
    """y = k u, element by element (k broadcasts)."""

    params = (Param("k", "array", 1.0, "gain"),)
    inputs = (_U,)
    outputs = (_Y,)

    def output_shapes(self, in_shapes):
        return [tuple(np.broadcast_shapes(in_shapes[0], self.p.k.shape))]

    def output(self, t, u, x, s):
        return (self.p.k * u.u,)

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {e.const(_scalar_or_array(self.p.k))} * {u[0]}"]


@register("math.Sum")
class Sum(Block):
    """y = sum of s_i u_i with signs from a string such as "+-+" (inputs u1, u2, ...)."""

    params = (Param("signs", "str", "++", "one + or - per input"),)

    def __init__(self, name, p):
        if not p.signs or set(p.signs) - {"+", "-"}:
            raise ParamError(f"parameter 'signs': expected a string of + and -, got {p.signs!r}")
        super().__init__(name, p)

    def declare_ports(self):
        ins = tuple(Port(f"u{i + 1}", None, doc=f"input {i + 1} ({c})") for i, c in enumerate(self.p.signs))
        return ins, (_Y,)

    def output(self, t, u, x, s):
        y = 0.0
        for sign, v in zip(self.p.signs, u):
            y = y + v if sign == "+" else y - v
        return (y,)

    def emit_output(self, e, t, u, x, y):
        first = u[0] if self.p.signs[0] == "+" else f"-{u[0]}"
        rest = "".join(f" {c} {v}" for c, v in zip(self.p.signs[1:], u[1:]))
        return [f"{y[0]} = {first}{rest}"]


@register("math.Product")
class Product(Block):
    """y = product of the inputs u1 ... un, element by element (``/`` divides)."""

    params = (Param("ops", "str", "**", "one * or / per input"),)

    def __init__(self, name, p):
        if not p.ops or set(p.ops) - {"*", "/"}:
            raise ParamError(f"parameter 'ops': expected a string of * and /, got {p.ops!r}")
        super().__init__(name, p)

    def declare_ports(self):
        ins = tuple(Port(f"u{i + 1}", None, doc=f"input {i + 1} ({c})") for i, c in enumerate(self.p.ops))
        return ins, (_Y,)

    def output(self, t, u, x, s):
        y = 1.0
        for op, v in zip(self.p.ops, u):
            y = y * v if op == "*" else y / v
        return (y,)

    def emit_output(self, e, t, u, x, y):
        first = u[0] if self.p.ops[0] == "*" else f"1.0 / {u[0]}"
        rest = "".join(f" {c} {v}" for c, v in zip(self.p.ops[1:], u[1:]))
        return [f"{y[0]} = {first}{rest}"]


@register("math.Saturation")
class Saturation(Block):
    """y = u clipped to [lower, upper]."""

    params = (Param("upper", "float", 1.0, "upper limit"),
              Param("lower", "float", -1.0, "lower limit"))
    inputs = (_U,)
    outputs = (_Y,)

    def __init__(self, name, p):
        if p.lower > p.upper:
            raise ParamError(f"lower limit {p.lower} is above upper limit {p.upper}")
        super().__init__(name, p)

    def output(self, t, u, x, s):
        v = u.u
        if isinstance(v, np.ndarray):
            return (np.clip(v, self.p.lower, self.p.upper),)
        return (min(max(v, self.p.lower), self.p.upper),)

    def emit_output(self, e, t, u, x, y):
        lo, hi = e.const(self.p.lower), e.const(self.p.upper)
        if self.in_shapes[0] == ():
            return [f"{y[0]} = {lo} if {u[0]} < {lo} else ({hi} if {u[0]} > {hi} else {u[0]})"]
        return [f"{y[0]} = _np.clip({u[0]}, {lo}, {hi})"]


@register("math.Mux")
class Mux(Block):
    """y = [u1, u2, ...] flattened into one vector."""

    params = (Param("n", "int", 2, "number of inputs", bounds=(1, 1000)),)

    def declare_ports(self):
        return tuple(Port(f"u{i + 1}", None, doc=f"input {i + 1}") for i in range(self.p.n)), (_Y,)

    def output_shapes(self, in_shapes):
        return [(int(sum(int(np.prod(s)) for s in in_shapes)),)]

    def output(self, t, u, x, s):
        return (np.concatenate([np.ravel(v) for v in u]),)


@register("math.Demux")
class Demux(Block):
    """Splits a vector u into outputs y1, y2, ... of the given sizes (1 gives a scalar)."""

    params = (Param("sizes", "array", [1, 1], "size of each output"),)
    inputs = (Port("u", None, doc="vector input"),)

    def __init__(self, name, p):
        sizes = p.sizes.ravel()
        if sizes.size == 0 or np.any(sizes < 1) or np.any(sizes != np.round(sizes)):
            raise ParamError("parameter 'sizes': expected positive whole numbers")
        super().__init__(name, p)

    def declare_ports(self):
        sizes = [int(n) for n in self.p.sizes.ravel()]
        outs = tuple(Port(f"y{i + 1}", () if n == 1 else (n,), doc=f"part {i + 1}")
                     for i, n in enumerate(sizes))
        return (Port("u", (sum(sizes),), doc="vector input"),), outs

    def output(self, t, u, x, s):
        v, out, i = np.ravel(u.u), [], 0
        for n in self.p.sizes.ravel().astype(int):
            out.append(float(v[i]) if n == 1 else v[i:i + n].copy())
            i += n
        return tuple(out)


@register("math.Selector")
class Selector(Block):
    """y = u[indices] (0-based); one index gives a scalar."""

    params = (Param("indices", "array", [0], "indices of u to pass (0-based)"),)
    inputs = (Port("u", None, doc="vector input"),)
    outputs = (_Y,)

    def output_shapes(self, in_shapes):
        n = self.p.indices.size
        return [() if n == 1 else (n,)]

    def bind_shapes(self, in_shapes, out_shapes):
        size = int(np.prod(in_shapes[0]))
        idx = self.p.indices.ravel()
        if np.any(idx < 0) or np.any(idx >= size) or np.any(idx != np.round(idx)):
            raise ParamError(f"parameter 'indices': {idx.astype(int).tolist()} out of range for an input of size {size}")
        super().bind_shapes(in_shapes, out_shapes)

    def output(self, t, u, x, s):
        idx = self.p.indices.ravel().astype(int)
        v = np.ravel(u.u)
        return (float(v[idx[0]]) if idx.size == 1 else v[idx],)


@register("math.Function")
class Function(Block):
    """y = f(u, t): a numpy expression over the named inputs and t, through a safe
    evaluator (only arithmetic and whitelisted numpy functions; never eval)."""

    uses_time = True

    params = (Param("expr", "str", doc="expression, e.g. 'sin(u) + 2*t'"),
              Param("input_names", "strs", ("u",), "names of the inputs"))
    outputs = (_Y,)

    def __init__(self, name, p):
        try:
            self._fn = compile_expression(p.expr, tuple(p.input_names) + ("t",))
        except ExpressionError as exc:
            raise ParamError(f"parameter 'expr': {exc}") from None
        super().__init__(name, p)

    def declare_ports(self):
        return tuple(Port(n, None, doc=f"input {n}") for n in self.p.input_names), (_Y,)

    def output_shapes(self, in_shapes):
        env = {n: (0.5 if s == () else np.full(s, 0.5)) for n, s in zip(self.p.input_names, in_shapes)}
        env["t"] = 0.0
        try:
            return [np.shape(self._fn(env))]
        except Exception as exc:
            raise ParamError(f"parameter 'expr': cannot evaluate on inputs of shapes {in_shapes}: {exc}") from None

    def output(self, t, u, x, s):
        env = dict(zip(self.p.input_names, u))
        env["t"] = t
        y = self._fn(env)
        return (float(y) if np.ndim(y) == 0 else np.asarray(y, dtype=float),)


@register("math.Switch")
class Switch(Block):
    """y = u1 where the control input u2 passes the threshold, else u3 (Simulink's Switch):
    ``criterion`` is u2 >= threshold, u2 > threshold or u2 != 0."""

    params = (Param("threshold", "float", 0.0, "the level u2 is compared with"),
              Param("criterion", "str", ">=", "when u1 passes", choices=(">=", ">", "!=0")))
    inputs = (Port("u1", None, doc="passed when the criterion holds"),
              Port("u2", (), doc="the control input"),
              Port("u3", None, doc="passed otherwise"))
    outputs = (_Y,)

    def output_shapes(self, in_shapes):
        return [tuple(np.broadcast_shapes(in_shapes[0], in_shapes[2]))]

    def output(self, t, u, x, s):
        c, k = self.p.criterion, self.p.threshold
        passed = u[1] >= k if c == ">=" else u[1] > k if c == ">" else u[1] != 0
        return (u[0] if passed else u[2],)
