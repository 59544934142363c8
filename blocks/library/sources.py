"""Sources: signals of time only (Modelica.Blocks.Sources)."""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register

_Y = Port("y", (), doc="the signal")
_START = Param("start_time", "float", 0.0, "time the signal starts", "s")
_OFFSET = Param("offset", "float", 0.0, "value added to the signal", "1")


@register("sources.Constant")
class Constant(Block):
    """y = k, a constant of any shape."""

    params = (Param("k", "array", 1.0, "the constant value (a number or nested lists)"),
              Param("dtype", "str", "float", "type of the signal", choices=("float", "int", "bool")))
    feedthrough = False

    def declare_ports(self):
        return (), (Port("y", None, self.p.dtype, doc="k"),)

    def output_shapes(self, in_shapes):
        return [self.p.k.shape]

    def _value(self):
        k = self.p.k
        if self.p.dtype == "bool":
            return k.astype(bool) if k.shape else bool(k)
        if self.p.dtype == "int":
            return k.astype(np.int64) if k.shape else int(k)
        return k if k.shape else float(k)

    def output(self, t, u, x, s):
        return (self._value(),)

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {e.const(self._value())}"]


@register("sources.Step")
class Step(Block):
    """y = offset for t < start_time, offset + height after."""

    uses_time = True

    params = (Param("height", "float", 1.0, "height of the step"), _OFFSET, _START)
    outputs = (_Y,)
    feedthrough = False

    def output(self, t, u, x, s):
        p = self.p
        return (p.offset + (p.height if t >= p.start_time else 0.0),)

    def emit_output(self, e, t, u, x, y):
        p = self.p
        return [f"{y[0]} = {e.const(p.offset + p.height)} if {t} >= {e.const(p.start_time)} "
                f"else {e.const(p.offset)}"]


@register("sources.Ramp")
class Ramp(Block):
    """y rises linearly by height over duration from start_time, then holds."""

    uses_time = True

    params = (Param("height", "float", 1.0, "height of the ramp"),
              Param("duration", "float", 1.0, "time to rise", "s", bounds=(0.0, None)),
              _OFFSET, _START)
    outputs = (_Y,)
    feedthrough = False

    def output(self, t, u, x, s):
        p = self.p
        if t < p.start_time:
            return (p.offset,)
        if p.duration <= 0.0 or t >= p.start_time + p.duration:
            return (p.offset + p.height,)
        return (p.offset + p.height * (t - p.start_time) / p.duration,)


@register("sources.Sine")
class Sine(Block):
    """y = offset + amplitude sin(2 pi f (t - start_time) + phase) after start_time."""

    uses_time = True

    params = (Param("amplitude", "float", 1.0, "amplitude"),
              Param("f", "float", 1.0, "frequency", "Hz", bounds=(0.0, None)),
              Param("phase", "float", 0.0, "phase", "rad"), _OFFSET, _START)
    outputs = (_Y,)
    feedthrough = False

    def output(self, t, u, x, s):
        p = self.p
        if t < p.start_time:
            return (p.offset,)
        return (p.offset + p.amplitude * math.sin(2 * math.pi * p.f * (t - p.start_time) + p.phase),)

    def emit_output(self, e, t, u, x, y):
        p = self.p
        return [f"{y[0]} = ({e.const(p.offset)} + {e.const(p.amplitude)} * _math.sin("
                f"{e.const(2 * math.pi * p.f)} * ({t} - {e.const(p.start_time)}) + {e.const(p.phase)})) "
                f"if {t} >= {e.const(p.start_time)} else {e.const(p.offset)}"]


@register("sources.Pulse")
class Pulse(Block):
    """A periodic pulse: offset + amplitude for the first width share of each period."""

    uses_time = True

    params = (Param("amplitude", "float", 1.0, "amplitude"),
              Param("period", "float", 1.0, "period", "s", bounds=(1e-12, None)),
              Param("width", "float", 0.5, "share of the period the pulse is high", "1", bounds=(0.0, 1.0)),
              Param("n_periods", "int", -1, "number of pulses (-1: for ever)"),
              _OFFSET, _START)
    outputs = (_Y,)
    feedthrough = False

    def output(self, t, u, x, s):
        p = self.p
        if t < p.start_time:
            return (p.offset,)
        k, frac = divmod((t - p.start_time) / p.period, 1.0)
        if p.n_periods >= 0 and k >= p.n_periods:
            return (p.offset,)
        return (p.offset + (p.amplitude if frac < p.width else 0.0),)


@register("sources.TimeTable")
class TimeTable(Block):
    """y(t) from a table of rows [t, y1, y2, ...], linear or held between rows."""

    uses_time = True

    params = (Param("table", "array", doc="rows of [time, value, ...], times increasing"),
              Param("interpolation", "str", "linear", "linear or hold", choices=("linear", "hold")),
              _OFFSET, _START)
    outputs = (Port("y", None, doc="interpolated columns (scalar for one column)"),)
    feedthrough = False

    def __init__(self, name, p):
        table = p.table
        if table.ndim != 2 or table.shape[1] < 2 or table.shape[0] < 1:
            raise ParamError("parameter 'table': expected rows of [time, value, ...]")
        if np.any(np.diff(table[:, 0]) < 0):
            raise ParamError("parameter 'table': times must not decrease")
        super().__init__(name, p)

    def output_shapes(self, in_shapes):
        n = self.p.table.shape[1] - 1
        return [() if n == 1 else (n,)]

    def output(self, t, u, x, s):
        p = self.p
        times, values = p.table[:, 0], p.table[:, 1:]
        tau = t - p.start_time
        if p.interpolation == "hold":
            i = max(int(np.searchsorted(times, tau, side="right")) - 1, 0)
            row = values[i]
        else:
            row = np.array([np.interp(tau, times, values[:, j]) for j in range(values.shape[1])])
        y = row + p.offset
        return (float(y[0]) if y.size == 1 else y,)


@register("sources.External")
class External(Block):
    """y = a value set from outside the diagram while it runs: by a stepping session
    (``session.set_input``), a linearisation's input perturbation or a user's command.

    The value is part of the run's state (``d["value"]``), not of the block, so a
    snapshot or a second run starts again from ``value``."""

    uses_time = True          # changes without inputs: never folded into a constant
    params = (Param("value", "array", 0.0, "the value until it is set from outside (its shape is the signal's)"),)
    discrete_states = (State("value", None, doc="the value in effect"),)
    external_inputs = ("value",)
    feedthrough = False

    def declare_ports(self):
        return (), (Port("y", None, doc="the value set from outside"),)

    def output_shapes(self, in_shapes):
        return [self.p.value.shape]

    def initial_discrete_state(self):
        v = self.p.value
        return {"value": float(v) if v.shape == () else np.array(v)}

    def output(self, t, u, x, s):
        return (s.d["value"],)


@register("sources.WhiteNoise")
class WhiteNoise(Block):
    """Band-limited white noise (Simulink's): at each hit a normal sample of variance
    power / period plus ``mean``, held in between, from the block's own seeded stream, so
    that its power spectral density is ``power`` up to the Nyquist frequency 1/(2 period)."""

    params = (Param("power", "float", 1.0, "noise power (two-sided PSD height)", "1/Hz", bounds=(0.0, None)),
              Param("mean", "float", 0.0, "mean value"),
              Param("period", "float", 0.01, "sample period (the correlation time)", "s", bounds=(1e-9, None)))
    outputs = (_Y,)
    feedthrough = False
    uses_time = True

    def sample_time(self):
        return SampleTime(self.p.period, 0.0)

    def output(self, t, u, x, s):
        return (self.p.mean + math.sqrt(self.p.power / self.p.period) * float(s.rng.standard_normal()),)
