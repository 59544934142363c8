"""Discrete: blocks that act at sample hits (Modelica.Blocks.Discrete).

The executor holds a discrete block's outputs between its hits (zero-order hold),
so a block sampled at 200 Hz feeds a 1 kHz plant with held values.
"""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register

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
