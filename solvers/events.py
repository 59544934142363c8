"""Zero-crossing events: located within the step, acted on, and integration resumed there.

A block declares event functions g_k(t, u, x, s) (``Block.events``) and what happens when
one crosses zero in its direction (``Block.on_event``: reset a state, switch a mode). On
the fixed-step solvers, after each step [t, t + h] the values at t + h are compared with
those at t; on a sign change the crossing time is found by the Illinois variant of regula
falsi on tau -> g(x(t + tau)), where x(t + tau) is the same integrator's step of length
tau from (t, x) — the step's own interpolant — to |delta tau| < 1e-12 s. The action runs
at t + tau*, and the rest of the step, h - tau*, is integrated from there, so that the
time grid (and the log) stays on multiples of h. The adaptive solvers use solve_ivp's own
event location, then restart after the action.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Crossings located closer than this are the same time, s.
TIME_TOL = 1e-12
#: Events in one step beyond this are taken for a chattering (Zeno) system: the run stops.
MAX_EVENTS_PER_STEP = 100


@dataclass(frozen=True)
class Crossing:
    """One event that fired: when, which block and event, and which way."""

    t: float
    block: str
    event: str
    direction: int


class EventTracker:
    """The event functions of a compiled system and their last values, for one run."""

    def __init__(self, system, ctx):
        self.system = system
        self.ctx = ctx
        self.blocks = [system.blocks[i] for i in system.event_blocks]
        self.slices = [system.state_slices[i] for i in system.event_blocks]
        self.states = [ctx.states[i] for i in system.event_blocks]
        self.log: list[Crossing] = []
        self.last = None

    def ivp_events(self) -> list:
        """One function per event for scipy's solve_ivp (terminal, with its direction)."""
        out = []
        for j, blk in enumerate(self.blocks):
            dirs = blk.event_directions or (0,) * len(blk.event_names)
            for k in range(len(blk.event_names)):
                def g(t, x, j=j, k=k):
                    return float(self.values(t, x)[j][0][k])
                g.terminal, g.direction, g.which = True, dirs[k], (j, k)
                out.append(g)
        return out

    def values(self, t: float, x: np.ndarray) -> list[tuple[tuple, tuple]]:
        return self.system.events(t, x, self.ctx.states, self.ctx.held)

    def start(self, t: float, x: np.ndarray) -> None:
        self.last = [tuple(map(float, g)) for g, _ in self.values(t, x)]

    def _fired(self, before, after) -> list[tuple[int, int, int]]:
        """(event block j, event k, direction) of each sign change between two value sets."""
        out = []
        for j, (g0, g1) in enumerate(zip(before, after)):
            dirs = self.blocks[j].event_directions or (0,) * len(g0)
            for k, (a, b) in enumerate(zip(g0, g1)):
                want = dirs[k]
                if (a < 0.0 <= b and b != a) and want >= 0:
                    out.append((j, k, 1))
                elif (a > 0.0 >= b and b != a) and want <= 0:
                    out.append((j, k, -1))
        return out

    def step(self, f, integ, t: float, x: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
        """Advance x over [t, t + h] with the integrator, stopping at each crossing to act."""
        done, remaining = 0.0, h
        x_next = integ.step(f, t, x, h, k1)
        for _ in range(MAX_EVENTS_PER_STEP):
            after = [tuple(map(float, g)) for g, _ in self.values(t + done + remaining, x_next)]
            fired = self._fired(self.last, after)
            if not fired:
                self.last = after
                return x_next
            t0 = t + done
            tau, which = self._locate(f, integ, t0, x, remaining, k1, fired)
            x_at = integ.step(f, t0, x, tau, k1) if tau > 0 else x.copy()
            x_at = self.act(t0 + tau, x_at, which)
            done += tau
            remaining = h - done
            x = x_at
            self.last = [tuple(map(float, g)) for g, _ in self.values(t + done, x)]
            if remaining <= TIME_TOL:
                return x
            k1 = f(t + done, x)
            integ.nfev += 1
            x_next = integ.step(f, t + done, x, remaining, k1)
        from gaitflow.blocks.framework.errors import SimulationError
        raise SimulationError(f"more than {MAX_EVENTS_PER_STEP} events within one step at t = {t:.9g} s "
                              f"(a chattering, Zeno-like system)", time=t)

    def _locate(self, f, integ, t0, x, h, k1, fired):
        """The earliest crossing in (0, h] among those that fired: (tau, [(j, k, dir)...])."""
        best, which = h, []
        for j, k, direction in fired:
            def g(tau, j=j, k=k):
                xt = integ.step(f, t0, x, tau, k1) if tau > 0 else x
                return float(self.values(t0 + tau, xt)[j][0][k])
            a, b = 0.0, h
            ga, gb = self.last[j][k], g(h)
            tau = _illinois(g, a, b, ga, gb)
            if tau < best - TIME_TOL:
                best, which = tau, [(j, k, direction)]
            elif abs(tau - best) <= TIME_TOL:
                which.append((j, k, direction))
        return best, which

    def act(self, t: float, x: np.ndarray, which) -> np.ndarray:
        """Run the actions of the events ``which`` ((block j, event k, direction) each) at t."""
        x = x.copy()
        values = self.values(t, x)
        for j, k, direction in which:
            blk, sl, st = self.blocks[j], self.slices[j], self.states[j]
            u = values[j][1]
            xs = None if sl is None else x[sl[0]:sl[1]]
            x_new, d_new = blk.on_event(t, u, xs, st, k, direction)
            if x_new is not None and sl is not None:
                x[sl[0]:sl[1]] = np.asarray(x_new, float).ravel()
            if d_new is not None:
                st.d = d_new
            self.log.append(Crossing(float(t), blk.name, blk.event_names[k], direction))
        return x


def _illinois(g, a: float, b: float, ga: float, gb: float) -> float:
    """The root of g in [a, b] (g(a), g(b) of opposite signs or g(b) = 0): the Illinois
    variant of regula falsi, to |b - a| < TIME_TOL; returns the end just past the crossing."""
    if gb == 0.0:
        return b
    side = 0
    for _ in range(200):
        if abs(b - a) < TIME_TOL:
            break
        c = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        gc = g(c)
        if gc == 0.0:
            return c
        if (gc > 0) == (gb > 0):
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
    return b if math.isfinite(b) else a
