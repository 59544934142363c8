"""Discrete: blocks that act at sample hits (Modelica.Blocks.Discrete).

The executor holds a discrete block's outputs between its hits (zero-order hold),
so a block sampled at 200 Hz feeds a 1 kHz plant with held values.
"""
from __future__ import annotations

import numpy as np

from ..core import Block, Port, SampleTime
from ..params import Param
from ..registry import register

_PERIOD = Param("period", "float", 0.01, "sample period", "s", bounds=(1e-9, None))
_OFFSET = Param("offset", "float", 0.0, "time of the first sample", "s", bounds=(0.0, None))


@register("discrete.ZeroOrderHold")
class ZeroOrderHold(Block):
    """y = u sampled at each hit and held until the next."""

    params = (_PERIOD, _OFFSET)
    inputs = (Port("u", None, doc="input"),)
    outputs = (Port("y", None, doc="held sample of u"),)

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)

    def output(self, t, u, x, s):
        v = u[0]
        return (v.copy() if isinstance(v, np.ndarray) else v,)

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {u[0]}"]


@register("discrete.UnitDelay")
class UnitDelay(Block):
    """y(k) = u(k-1): the input of the previous hit, y_start before the first."""

    params = (_PERIOD, _OFFSET, Param("y_start", "array", 0.0, "output before the first update"))
    inputs = (Port("u", None, doc="input"),)
    outputs = (Port("y", None, doc="u delayed by one sample"),)
    feedthrough = False

    def output_shapes(self, in_shapes):
        known = [s for s in in_shapes if s is not None] + [self.p.y_start.shape]
        return [tuple(np.broadcast_shapes(*known))]

    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)

    def initial_discrete_state(self):
        return {"y": np.broadcast_to(self.p.y_start, self.out_shapes[0]).astype(float).copy()}

    def output(self, t, u, x, s):
        y = s.d["y"]
        return (float(y) if y.shape == () else y.copy(),)

    def update(self, t, u, x, s):
        return {"y": np.array(u[0], dtype=float)}
