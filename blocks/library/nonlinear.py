"""Nonlinear: discontinuous static maps and the blocks with memory that shape a signal
(Modelica.Blocks.Nonlinear, Simulink's Discontinuities): dead zone, quantiser, rate
limiter, relay with hysteresis, transport delay.

The rate limiter, the relay and the delay act at sample hits (``period``): their
behaviour is then exact at those times and the same on every solver.
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register

_U = Port("u", (), doc="input")
_PERIOD = Param("period", "float", 0.001, "sample period", "s", bounds=(1e-9, None))
_OFFSET = Param("offset", "float", 0.0, "time of the first sample", "s", bounds=(0.0, None))


class _Sampled(Block):
    def sample_time(self):
        return SampleTime(self.p.period, self.p.offset)


@register("nonlinear.DeadZone")
class DeadZone(Block):
    """y = 0 for lower <= u <= upper, u - upper above, u - lower below."""

    params = (Param("lower", "float", -1.0, "start of the dead band"),
              Param("upper", "float", 1.0, "end of the dead band"))
    inputs = (_U,)
    outputs = (Port("y", (), doc="u outside the dead band, shifted to meet 0"),)

    def __init__(self, name, p):
        if p.lower > p.upper:
            raise ParamError(f"lower ({p.lower:g}) is above upper ({p.upper:g})")
        super().__init__(name, p)

    def output(self, t, u, x, s):
        v = u[0]
        return (v - self.p.upper if v > self.p.upper else v - self.p.lower if v < self.p.lower else 0.0,)


@register("nonlinear.Quantizer")
class Quantizer(Block):
    """y = q round(u / q): u on a grid of step q (halves away from zero)."""

    params = (Param("q", "float", 1.0, "quantisation step", bounds=(1e-300, None)),)
    inputs = (_U,)
    outputs = (Port("y", (), doc="u rounded to a multiple of q"),)

    def output(self, t, u, x, s):
        q = self.p.q
        r = u[0] / q
        return (q * math.copysign(math.floor(abs(r) + 0.5), r),)


@register("nonlinear.RateLimiter")
class RateLimiter(_Sampled):
    """y[k] = y[k-1] + clip(u[k] - y[k-1], -falling T, rising T): the output follows u at
    most at the given rates; y = y_start before the first hit."""

    params = (Param("rising", "float", 1.0, "largest rate of increase", "1/s", bounds=(0.0, None)),
              Param("falling", "float", 1.0, "largest rate of decrease (a positive number)", "1/s",
                    bounds=(0.0, None)),
              Param("y_start", "float", 0.0, "output before the first hit"), _PERIOD, _OFFSET)
    inputs = (_U,)
    outputs = (Port("y", (), doc="u with its rate limited"),)
    discrete_states = (State("last", (), doc="the output at the previous hit"),)

    def initial_discrete_state(self):
        return {"last": float(self.p.y_start)}

    def _next(self, u, d):
        p = self.p
        step = u[0] - d["last"]
        return d["last"] + min(max(step, -p.falling * p.period), p.rising * p.period)

    def output(self, t, u, x, s):
        return (self._next(u, s.d),)

    def update(self, t, u, x, s):
        return {"last": self._next(u, s.d)}


@register("nonlinear.Relay")
class Relay(_Sampled):
    """Relay with hysteresis: y = on_value once u >= u_on, off_value once u <= u_off, and
    unchanged in between (u_off < u_on). With ``period`` > 0 it is checked at each hit;
    with ``period: 0`` it switches at the exact crossing times (zero-crossing events: a
    thermostat)."""

    params = (Param("u_on", "float", 1.0, "switch on at or above"),
              Param("u_off", "float", -1.0, "switch off at or below"),
              Param("on_value", "float", 1.0, "output when on"),
              Param("off_value", "float", 0.0, "output when off"),
              Param("start_on", "bool", False, "the state at the start"),
              Param("period", "float", 0.001, "sample period; 0: switch by zero-crossing events", "s",
                    bounds=(0.0, None)), _OFFSET)
    inputs = (_U,)
    outputs = (Port("y", (), doc="on_value or off_value"),)
    discrete_states = (State("on", (), "bool", doc="the relay is on"),)

    def __init__(self, name, p):
        if not p.u_off < p.u_on:
            raise ParamError(f"u_off ({p.u_off:g}) must be below u_on ({p.u_on:g})")
        super().__init__(name, p)
        if p.period == 0:
            self.event_names, self.event_directions = ("on", "off"), (1, -1)
            self.update = None
            self.feedthrough = False

    def sample_time(self):
        return None if self.p.period == 0 else super().sample_time()

    def initial_discrete_state(self):
        on = bool(self.p.start_on)
        return {"on": on}

    def _on(self, u, d):
        return True if u[0] >= self.p.u_on else False if u[0] <= self.p.u_off else d["on"]

    def output(self, t, u, x, s):
        on = s.d["on"] if self.p.period == 0 else self._on(u, s.d)
        return (self.p.on_value if on else self.p.off_value,)

    def update(self, t, u, x, s):
        return {"on": self._on(u, s.d)}

    def events(self, t, u, x, s):
        return (u[0] - self.p.u_on, u[0] - self.p.u_off)

    def on_event(self, t, u, x, s, k, direction):
        return None, {"on": k == 0}


@register("nonlinear.TransportDelay")
class TransportDelay(_Sampled):
    """y(t) = u(t - delay), sampled at ``period`` and linearly interpolated between the
    samples held (exact when the delay is a whole number of periods); y = y_start until
    the delay has passed. The buffer holds ceil(delay / period) + 1 samples."""

    params = (Param("delay", "float", 0.1, "the delay", "s", bounds=(0.0, None)),
              Param("y_start", "float", 0.0, "output until t >= delay"), _PERIOD, _OFFSET)
    inputs = (_U,)
    outputs = (Port("y", (), doc="u delayed"),)
    discrete_states = (State("buf", None, doc="the last n + 1 samples of u, a ring"),
                       State("k", (), "int", doc="hits so far"))

    MAX_SAMPLES = 10_000_000

    def __init__(self, name, p):
        n = math.ceil(p.delay / p.period - 1e-9)
        if n + 1 > self.MAX_SAMPLES:
            raise ParamError(f"delay / period = {n} samples: more than {self.MAX_SAMPLES:,} to hold",
                             hint="use a longer period")
        self._n = n
        self._frac = n - p.delay / p.period       # weight of the newer sample
        super().__init__(name, p)

    @property
    def feedthrough(self):
        return self._n == 0 or (self._n == 1 and self._frac > 0)

    def initial_discrete_state(self):
        return {"buf": np.full(self._n + 1, float(self.p.y_start)), "k": 0}

    def output(self, t, u, x, s):
        if self._n == 0:
            return (float(u[0]),)
        buf, k = s.d["buf"], s.d["k"]       # slot j % (n + 1) holds u[j] for j = k - n ... k - 1
        older = float(buf[(k + 1) % len(buf)])                             # u[k - n]
        if not self._frac:
            return (older,)
        newer = float(buf[(k + 2) % len(buf)]) if self._n > 1 else float(u[0])   # u[k - n + 1]
        return (older + self._frac * (newer - older),)

    def update(self, t, u, x, s):
        buf, k = s.d["buf"], s.d["k"]
        buf[k % len(buf)] = float(u[0])              # u[k] over u[k - n - 1], no longer needed
        return {"buf": buf, "k": k + 1}
