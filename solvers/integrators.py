"""Integrators, registered by name (as scipy.integrate registers its methods).

A fixed-step integrator advances the continuous state over one step given
``f(t, x) -> dx/dt`` and the derivative ``k1`` already computed at (t, x) by the major
step; it counts its own evaluations of f in ``nfev``. The adaptive methods are
scipy's ``solve_ivp``, used for diagrams without discrete blocks.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

Deriv = Callable[[float, np.ndarray], np.ndarray]
_add, _mul = np.add, np.multiply   # called with the output as third argument: in place


class FixedStep:
    """Contract: ``step(f, t, x, h, k1) -> x_next``; ``order``; ``nfev`` counts calls of f."""

    name = ""
    order = 0
    #: calls of f a step makes (what a block's own step, Block.fused_step, counts in nfev)
    stages = 0

    def __init__(self, position_mask: np.ndarray | None = None):
        self.nfev = 0
        self.position_mask = position_mask

    def step(self, f: Deriv, t: float, x: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class Euler(FixedStep):
    """Explicit Euler: x += h f(t, x). First order."""

    name, order = "euler", 1

    def step(self, f, t, x, h, k1):
        return x + h * k1


class SemiImplicitEuler(FixedStep):
    """Symplectic (semi-implicit) Euler: velocities first with f(t, x), then positions
    with the new velocities. States are positions where the block says so
    (``Block.position_mask``); the rest are velocities. First order, but it keeps the
    energy of an oscillator bounded where explicit Euler lets it grow."""

    name, order = "semi_implicit_euler", 1

    def __init__(self, position_mask=None):
        super().__init__(position_mask)
        pos = np.zeros(0, bool) if position_mask is None else np.asarray(position_mask, bool)
        self._pos = np.flatnonzero(pos)
        self._vel = np.flatnonzero(~pos)
        self.stages = 1 if self._pos.size else 0

    def step(self, f, t, x, h, k1):
        if not self._pos.size:
            return x + h * k1
        pos, vel = self._pos, self._vel
        x_new = x.copy()
        x_new[vel] += h * k1[vel]
        k2 = f(t, x_new)
        self.nfev += 1
        x_new[pos] = x[pos] + h * k2[pos]
        return x_new


class RK4(FixedStep):
    """The classical fourth-order Runge–Kutta method.

    ``x + (h/6) (k1 + 2 (k2 + k3) + k4)``, every operation in the order written (the same
    bits), on few temporaries: each stage's state is a fresh array (a block may keep the
    one it was handed), the sums are made in place. The weights h/2, h, h/6 are arrays of
    the state's size for the step length first seen (the run's step: numpy multiplies two
    small arrays faster than an array by a Python float, 1.5 against 2.5 us for 13
    states), Python floats for any other (an event's partial step). The ufuncs are
    called with their output as an argument (7.1 against 7.5 us for the step's 12). A single state keeps
    the plain expressions (in place is slower there: 73-90 against 49-60 us a step, timeit
    on the machine at load 19)."""

    name, order, stages = "rk4", 4, 3

    def __init__(self, position_mask=None):
        super().__init__(position_mask)
        self._step: tuple | None = None   # (h, size, the weights as arrays)

    def _weights(self, h: float, n: int) -> tuple:
        if self._step is None:
            self._step = (h, n, tuple(np.full(n, w) for w in (0.5 * h, h, h / 6.0)))
        step_h, step_n, arrays = self._step
        return arrays if h == step_h and n == step_n else (0.5 * h, h, h / 6.0)

    def step(self, f, t, x, h, k1):
        h2 = 0.5 * h
        if x.size < 2:   # one state: numpy's in-place sums cost more than they save on one element
            k2 = f(t + h2, x + h2 * k1)
            k3 = f(t + h2, x + h2 * k2)
            k4 = f(t + h, x + h * k3)
            self.nfev += 3
            return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        run = self._step
        w2, w1, w6 = run[2] if run is not None and h == run[0] and x.size == run[1] else self._weights(h, x.size)
        add, t2 = _add, t + h2
        y = _mul(k1, w2)
        add(y, x, y)
        k2 = f(t2, y)
        y = _mul(k2, w2)
        add(y, x, y)
        k3 = f(t2, y)
        y = _mul(k3, w1)
        add(y, x, y)
        k4 = f(t + h, y)
        self.nfev += 3
        s = add(k2, k3)
        add(s, s, s)    # 2 (k2 + k3), exactly
        add(s, k1, s)
        add(s, k4, s)
        _mul(s, w6, s)
        add(s, x, s)
        return s


FIXED_STEP: dict[str, type[FixedStep]] = {cls.name: cls for cls in (Euler, SemiImplicitEuler, RK4)}
ADAPTIVE = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
SOLVERS = tuple(FIXED_STEP) + ADAPTIVE
