"""Tier 2: integrators on problems with exact solutions, with a work budget.

x' = -x (x = e^-t) and the harmonic oscillator x'' = -w^2 x (x = cos w t), both built
from blocks, plus the integrator classes alone on plain functions (solvers know
nothing about blocks).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.integrators import ADAPTIVE, FIXED_STEP, RK4, SOLVERS, Euler, SemiImplicitEuler
from gaitflow.solvers.simulate import simulate


def decay(duration: float = 1.0, step: float = 0.1, **settings):
    """x' = -x, x(0) = 1."""
    b = DiagramBuilder("decay")
    b.add("x", "continuous.Integrator", y_start=1.0)
    b.add("k", "math.Gain", k=-1.0)
    b.connect("x.y", "k.u")
    b.connect("k.y", "x.u")
    b.log("x.y")
    b.settings = b.settings.replace(duration=duration, step=step, **settings)
    return b.build()


def oscillator(w: float = 1.0, duration: float = 2 * math.pi, step: float = 0.01, **settings):
    """v' = -w^2 x, x' = v (x a position for semi-implicit Euler); x(0) = 1, v(0) = 0."""
    b = DiagramBuilder("oscillator")
    b.add("v", "continuous.Integrator", y_start=0.0)
    b.add("x", "continuous.Integrator", y_start=1.0, role="position")
    b.add("k", "math.Gain", k=-w * w)
    b.connect("x.y", "k.u")
    b.connect("k.y", "v.u")
    b.connect("v.y", "x.u")
    b.log("x.y")
    b.log("v.y")
    b.settings = b.settings.replace(duration=duration, step=step, **settings)
    return b.build()


def energy(r, w: float = 1.0) -> np.ndarray:
    return 0.5 * r["v.y"] ** 2 + 0.5 * w * w * r["x.y"] ** 2


# ---- the classes alone ----------------------------------------------------------------
def test_solver_registry():
    assert set(FIXED_STEP) == {"euler", "semi_implicit_euler", "rk4"}
    assert {"RK45", "DOP853"} <= set(ADAPTIVE)
    assert SOLVERS == tuple(FIXED_STEP) + ADAPTIVE
    assert [FIXED_STEP[n].order for n in ("euler", "semi_implicit_euler", "rk4")] == [1, 1, 4]


def _f_decay(calls):
    def f(t, x):
        calls.append(t)
        return -x
    return f


def test_rk4_one_step_is_the_fourth_order_taylor_polynomial():
    # on a linear problem RK4 is exactly sum_{k<=4} (-h)^k / k!
    calls, h = [], 0.3
    rk = RK4()
    x1 = rk.step(_f_decay(calls), 0.0, np.array([1.0]), h, np.array([-1.0]))
    assert x1[0] == pytest.approx(sum((-h) ** k / math.factorial(k) for k in range(5)), rel=1e-15)
    assert rk.nfev == 3 and calls == [0.15, 0.15, 0.3]   # k2, k3 at t + h/2, k4 at t + h


def test_euler_one_step():
    calls = []
    eu = Euler()
    assert eu.step(_f_decay(calls), 0.0, np.array([2.0]), 0.1, np.array([-2.0]))[0] == pytest.approx(1.8)
    assert eu.nfev == 0 and calls == []   # k1 comes from the major step


def test_semi_implicit_euler_updates_velocity_then_position():
    w2, h = 4.0, 0.1
    calls = []

    def f(t, x):   # x = [v, pos]
        calls.append(t)
        return np.array([-w2 * x[1], x[0]])

    x0 = np.array([0.5, 1.0])
    sie = SemiImplicitEuler(np.array([False, True]))
    x1 = sie.step(f, 0.0, x0, h, f(0.0, x0))
    v1 = 0.5 - h * w2 * 1.0
    np.testing.assert_allclose(x1, [v1, 1.0 + h * v1], rtol=1e-15)
    assert sie.nfev == 1
    plain = SemiImplicitEuler(np.array([False, False]))   # no positions: explicit Euler
    np.testing.assert_allclose(plain.step(f, 0.0, x0, h, f(0.0, x0)), x0 + h * f(0.0, x0))
    assert plain.nfev == 0


# ---- order of accuracy ----------------------------------------------------------------
def measured_order(solver: str, make, exact, steps=(0.1, 0.05)) -> float:
    errors = []
    for h in steps:
        r = simulate(make(h), solver=solver)
        assert r.status == "ok"
        errors.append(np.max(np.abs(r["x.y"] - exact(r.t))))
    return math.log(errors[0] / errors[1]) / math.log(steps[0] / steps[1])


def test_rk4_is_fourth_order_on_decay():
    order = measured_order("rk4", lambda h: decay(1.0, h), lambda t: np.exp(-t))
    assert 3.8 <= order <= 4.2


def test_rk4_is_fourth_order_on_the_oscillator():
    order = measured_order("rk4", lambda h: oscillator(1.0, 6.4, h), np.cos, steps=(0.2, 0.1))
    assert 3.8 <= order <= 4.2


@pytest.mark.parametrize("solver", ["euler", "semi_implicit_euler"])
def test_euler_methods_are_first_order(solver):
    order = measured_order(solver, lambda h: decay(1.0, h), lambda t: np.exp(-t), steps=(0.02, 0.01))
    assert 0.9 <= order <= 1.1


def test_rk4_accuracy_on_decay():
    r = simulate(decay(1.0, 0.1), solver="rk4")
    # global error of RK4 on x' = -x at h = 0.1: about 3.3e-7 (and far above round-off)
    err = abs(r["x.y"][-1] - math.exp(-1.0))
    assert 1e-7 < err < 5e-7


# ---- energy --------------------------------------------------------------------------
def test_semi_implicit_euler_keeps_oscillator_energy_bounded():
    periods, h = 50, 0.05
    r = simulate(oscillator(1.0, periods * 2 * math.pi, h), solver="semi_implicit_euler")
    e = energy(r)
    assert np.max(np.abs(e / e[0] - 1.0)) < 0.03   # O(h) wobble, no drift
    per = int(round(2 * math.pi / h))
    assert abs(e[-per:].mean() - e[:per].mean()) < 1e-3 * e[0]


def test_explicit_euler_lets_oscillator_energy_grow():
    periods, h = 50, 0.05
    r = simulate(oscillator(1.0, periods * 2 * math.pi, h), solver="euler")
    e = energy(r)
    # each step multiplies the energy by exactly 1 + h^2 w^2
    assert e[-1] / e[0] == pytest.approx((1 + h * h) ** r.steps, rel=1e-9)
    assert e[-1] / e[0] > 10.0
    assert np.all(np.diff(e) > 0)


# ---- work budgets --------------------------------------------------------------------
@pytest.mark.parametrize("solver, per_step", [("rk4", 4), ("euler", 1), ("semi_implicit_euler", 2)])
def test_fixed_step_evaluation_counts(solver, per_step):
    r = simulate(oscillator(1.0, 1.0, 0.01), solver=solver)
    assert r.steps == 100
    # per step: 1 evaluation in the major step + the stages; plus the major step at the end
    assert r.nfev == per_step * r.steps + 1


def test_semi_implicit_euler_without_positions_costs_as_euler():
    r = simulate(decay(1.0, 0.01), solver="semi_implicit_euler")
    assert r.nfev == r.steps + 1


@pytest.mark.parametrize("solver, budget_decay, budget_osc", [("RK45", 200, 500), ("DOP853", 150, 300)])
def test_adaptive_solvers_reach_rtol_within_a_budget(solver, budget_decay, budget_osc):
    r = simulate(decay(5.0, 0.01), solver=solver)
    assert r.status == "ok" and r.t[-1] == pytest.approx(5.0)
    assert np.max(np.abs(r["x.y"] - np.exp(-r.t))) < 1e-5          # default rtol 1e-6
    assert r.nfev - len(r.t) <= budget_decay                         # solver's own evaluations
    r = simulate(oscillator(1.0, 10.0, 0.01), solver=solver)
    assert np.max(np.abs(r["x.y"] - np.cos(r.t))) < 1e-5
    assert r.nfev - len(r.t) <= budget_osc


@pytest.mark.parametrize("solver", ["RK45", "DOP853"])
def test_adaptive_solvers_follow_the_tolerance(solver):
    loose = simulate(oscillator(1.0, 10.0, 0.01, rtol=1e-4, atol=1e-7), solver=solver)
    tight = simulate(oscillator(1.0, 10.0, 0.01, rtol=1e-10, atol=1e-13), solver=solver)
    err_loose = np.max(np.abs(loose["x.y"] - np.cos(loose.t)))
    err_tight = np.max(np.abs(tight["x.y"] - np.cos(tight.t)))
    assert err_tight < 1e-8
    assert err_tight < err_loose / 100
    assert tight.nfev > loose.nfev   # accuracy costs work


@pytest.mark.parametrize("solver", ["RK45", "DOP853", "rk4"])
def test_constant_sources_are_fine_for_every_solver(solver):
    """x' = 2 - x, x(0) = 0: x = 2 (1 - e^-t). A constant is not a sampled block."""
    b = DiagramBuilder("forced")
    b.add("c", "sources.Constant", k=2.0)
    b.add("s", "math.Sum", signs="+-")
    b.add("x", "continuous.Integrator")
    b.connect("c.y", "s.u1")
    b.connect("x.y", "s.u2")
    b.connect("s.y", "x.u")
    b.log("x.y")
    b.settings = b.settings.replace(duration=3.0, step=0.01)
    r = simulate(b.build(), solver=solver)
    assert r.status == "ok"
    np.testing.assert_allclose(r["x.y"], 2.0 * (1.0 - np.exp(-r.t)), atol=1e-5)
