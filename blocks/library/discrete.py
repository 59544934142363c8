"""Discrete: blocks that act at sample hits (Modelica.Blocks.Discrete).

The executor holds a discrete block's outputs between its hits (zero-order hold),
so a block sampled at 200 Hz feeds a 1 kHz plant with held values.
"""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.library.continuous import PID_PARAMS, LinearSystem, pid_integral_rate

_PERIOD = Param("period", "float", 0.01, "sample period", "s", bounds=(1e-9, None))
_OFFSET = Param("offset", "float", 0.0, "time of the first sample", "s", bounds=(0.0, None))


@register("discrete.ZeroOrderHold")
class ZeroOrderHold(Block):
    """y = u sampled at each hit and held until the next; y_start before the first hit
    (t < offset).

    The executor evaluates a sampled block's output at its hits and once at t = 0, to
    initialise what it holds; with an offset, that t = 0 evaluation is before the first
    hit and gives y_start (the test is t < offset / 2: the first hit, t = offset up to
    rounding, is never mistaken for it)."""

    params = (_PERIOD, _OFFSET, Param("y_start", "array", 0.0, "output before the first hit (t < offset)"))
    inputs = (Port("u", None, doc="input"),)
    outputs = (Port("y", None, doc="held sample of u"),)

    def output_shapes(self, in_shapes):
        shape = in_shapes[0]
        if shape is not None:
            try:
                np.broadcast_to(self.p.y_start, shape)
            except ValueError:
                raise ParamError(f"y_start of shape {self.p.y_start.shape} does not fit an input of shape "
                                 f"{shape}", hint="give one value, or one of the input's shape") from None
        return [shape]

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)

    def _start(self):
        shape = self.in_shapes[0]
        return float(self.p.y_start) if shape == () else np.broadcast_to(self.p.y_start, shape).copy()

    def output(self, t, u, x, s):
        if t < 0.5 * self.p.offset:
            return (self._start(),)
        v = u.u
        return (v.copy() if isinstance(v, np.ndarray) else v,)

    def emit_output(self, e, t, u, x, y):
        if self.p.offset == 0.0:
            return [f"{y[0]} = {u[0]}"]
        return [f"{y[0]} = {u[0]} if {t} >= {e.const(0.5 * self.p.offset)} else {e.const(self._start())}"]


@register("discrete.UnitDelay")
class UnitDelay(Block):
    """y(k) = u(k-1): the input of the previous hit, y_start before the first."""

    params = (_PERIOD, _OFFSET, Param("y_start", "array", 0.0, "output before the first update"))
    inputs = (Port("u", None, doc="input"),)
    outputs = (Port("y", None, doc="u delayed by one sample"),)
    discrete_states = (State("last", None, doc="the input at the previous hit (y_start before the first)"),)
    feedthrough = False

    def output_shapes(self, in_shapes):
        known = [s for s in in_shapes if s is not None] + [self.p.y_start.shape]
        return [tuple(np.broadcast_shapes(*known))]

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)

    def initial_discrete_state(self):
        return {"last": np.broadcast_to(self.p.y_start, self.out_shapes[0]).astype(float).copy()}

    def output(self, t, u, x, s):
        y = s.d["last"]
        return (float(y) if y.shape == () else y.copy(),)

    def update(self, t, u, x, s):
        return {"last": np.array(u.u, dtype=float)}


class _Sampled(Block):
    """A block that acts at its sample hits (period, offset)."""

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)


@register("discrete.StateSpace")
class StateSpace(LinearSystem, _Sampled):
    """x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k], at each hit (u and y vectors, or
    scalars for one column/row)."""

    params = (Param("A", "array", doc="state matrix (n x n)"),
              Param("B", "array", doc="input matrix (n x m)"),
              Param("C", "array", doc="output matrix (p x n)"),
              Param("D", "array", 0.0, "feedthrough matrix (p x m), 0 for none"),
              Param("x_start", "array", 0.0, "start state"), _PERIOD, _OFFSET)
    discrete_states = (State("x", None, doc="the state vector x[k]"),)

    def __init__(self, name, p):
        self.set_matrices(p.A, p.B, p.C, p.D)
        Block.__init__(self, name, p)

    def initial_discrete_state(self):
        return {"x": self.start_state()}

    def output(self, t, u, x, s):
        return (self.y(s.d["x"], u[0]),)

    def update(self, t, u, x, s):
        A, B, C, D = self.abcd
        return {"x": A @ s.d["x"] + B @ np.atleast_1d(u[0])}


@register("discrete.TransferFunction")
class TransferFunction(StateSpace):
    """y/u = b(z)/a(z), coefficients in descending powers of z (scalar in, scalar out),
    realised in controllable canonical form."""

    params = (Param("b", "array", doc="numerator coefficients"),
              Param("a", "array", doc="denominator coefficients"),
              Param("x_start", "array", 0.0, "start state"), _PERIOD, _OFFSET)

    def __init__(self, name, p):
        self.set_transfer_function(p.b, p.a)
        Block.__init__(self, name, p)


@register("discrete.Integrator")
class Integrator(_Sampled):
    """y[k] = y[k-1] + k T u by the forward (u[k-1]), backward (u[k]) or trapezoidal
    ((u[k] + u[k-1]) / 2) rule, y = y_start at the first hit (forward)."""

    params = (Param("k", "float", 1.0, "gain"),
              Param("method", "str", "forward", "integration rule", choices=("forward", "backward", "trapezoidal")),
              Param("y_start", "float", 0.0, "output at the first hit before any input is integrated"),
              _PERIOD, _OFFSET)
    inputs = (Port("u", (), doc="input"),)
    outputs = (Port("y", (), doc="the integral"),)
    discrete_states = (State("s", (), doc="y[k] less its direct share w u[k] of the current input"),)

    @property
    def feedthrough(self):
        return self.p.method != "forward"

    def _weight(self):
        kt = self.p.k * self.p.period
        return {"forward": 0.0, "backward": kt, "trapezoidal": 0.5 * kt}[self.p.method]

    def initial_discrete_state(self):
        # the state s with y[k] = s[k] + w u[k]; the rules differ in w (see update)
        return {"s": float(self.p.y_start)}

    def output(self, t, u, x, s):
        w = self._weight()
        return (s.d["s"] + (w * u[0] if w else 0.0),)

    def update(self, t, u, x, s):
        # forward: s += kT u; backward: s = y = s + kT u; trapezoidal: s = y + kT/2 u
        return {"s": s.d["s"] + self.p.k * self.p.period * u[0]}


@register("discrete.PID")
class PID(_Sampled):
    """Sampled PID at ``period`` T: v = Kp (b r - m) + I + D, with the integral by forward
    Euler, I[k+1] = I[k] + Ki T e[k] (+ T (y - v)/Tt with back-calculation), and the
    filtered derivative Kd s/(1 + s/N) by the backward difference,
    D[k] = (D[k-1] + Kd N (d[k] - d[k-1])) / (1 + N T), d = c r - m; y limited to
    [y_min, y_max]."""

    params = PID_PARAMS + (Param("I_start", "float", 0.0, "integral term at the first hit"), _PERIOD, _OFFSET)
    inputs = (Port("u_s", (), doc="set-point r"), Port("u_m", (), doc="measurement m"))
    outputs = (Port("y", (), doc="control output, limited to [y_min, y_max]"),)
    discrete_states = (State("I", (), doc="the integral term"), State("D", (), doc="the filtered derivative term"),
                       State("d", (), doc="c r - m at the previous hit"),
                       State("started", (), "bool", doc="false before the first hit (no derivative kick)"))

    def initial_discrete_state(self):
        return {"I": float(self.p.I_start), "D": 0.0, "d": 0.0, "started": False}

    def _terms(self, u, d):
        p = self.p
        r, m = float(u[0]), float(u[1])
        dk = p.c * r - m
        prev = d["d"] if d["started"] else dk            # no derivative kick at the first hit
        D = (d["D"] + p.Kd * p.N * (dk - prev)) / (1.0 + p.N * p.period)
        v = p.Kp * (p.b * r - m) + d["I"] + D
        return r - m, dk, D, v, min(max(v, p.y_min), p.y_max)

    def output(self, t, u, x, s):
        return (self._terms(u, s.d)[4],)

    def update(self, t, u, x, s):
        p = self.p
        e, dk, D, v, y = self._terms(u, s.d)
        di = pid_integral_rate(p, e, v, y)
        return {"I": s.d["I"] + p.period * di, "D": D, "d": dk, "started": True}
