"""Tier 3: the teaching diagrams, whole, against analytic figures (docs/design.md §3)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate

TEACHING = shipped.path("teaching")
U, W = 0.707, 3.14


def analytic_step(t, u=U, w=W):
    """Unit step response of 1 / (s^2/w^2 + 2 u s / w + 1), underdamped."""
    wd = w * math.sqrt(1.0 - u * u)
    return 1.0 - np.exp(-u * w * t) * (np.cos(wd * t) + u / math.sqrt(1.0 - u * u) * np.sin(wd * t))


@pytest.fixture(scope="module")
def continuous():
    return simulate(load_diagram(TEACHING / "second_order.yaml"))


@pytest.fixture(scope="module")
def multirate():
    return simulate(load_diagram(TEACHING / "multirate.yaml"))


def test_second_order_reference_figures(continuous):
    assert continuous.status == "ok"
    m = continuous.metrics["step_response"]
    assert m["signal"] == "position.y"
    assert m["overshoot_pct"] == pytest.approx(4.33, abs=0.1)
    assert m["peak_time_s"] == pytest.approx(1.415, abs=0.02)
    assert m["settling_time_s"] == pytest.approx(1.90, abs=0.05)
    assert m["final_value"] == pytest.approx(1.0, abs=1e-6)


def test_second_order_matches_the_analytic_response(continuous):
    t, y = continuous.t, continuous["position.y"]
    assert t[-1] == pytest.approx(10.0) and len(t) == 10001
    np.testing.assert_allclose(y, analytic_step(t), rtol=0, atol=1e-6)
    # the velocity too: d/dt of the step response
    wd = W * math.sqrt(1 - U * U)
    ydot = W / math.sqrt(1 - U * U) * np.exp(-U * W * t) * np.sin(wd * t)
    np.testing.assert_allclose(continuous["velocity.y"], ydot, rtol=0, atol=1e-6)


def test_second_order_with_other_parameters():
    """The diagram's parameters drive the gains: w = 2, u = 0.5 gives 16.3 % overshoot."""
    r = simulate(load_diagram(TEACHING / "second_order.yaml", overrides=["w=2.0", "u=0.5"]), duration=6.0)
    np.testing.assert_allclose(r["position.y"], analytic_step(r.t, 0.5, 2.0), rtol=0, atol=1e-6)
    assert r.metrics["step_response"]["overshoot_pct"] == pytest.approx(100 * math.exp(-math.pi * 0.5 / math.sqrt(0.75)),
                                                                        abs=0.05)


def test_multirate_runs_and_differs_from_the_continuous_loop(continuous, multirate):
    assert multirate.status == "ok"
    mc, mm = continuous.metrics["step_response"], multirate.metrics["step_response"]
    # sampling the measurements at 10 Hz makes the loop less damped and earlier
    assert mm["overshoot_pct"] - mc["overshoot_pct"] > 0.03
    assert mc["peak_time_s"] - mm["peak_time_s"] > 0.1
    assert mm["final_value"] == pytest.approx(1.0, abs=1e-6)


def test_multirate_matches_the_exact_sampled_data_loop(multirate):
    """Held control over each 0.1 s period on a double integrator has an exact discrete
    form: p+ = p + T v + T^2/2 a, v+ = v + T a, a = w^2 (1 - p) - 2 u w v."""
    T, kp, kd = 0.1, W * W, 2 * U * W
    p = v = 0.0
    samples = []
    for _ in range(100):
        samples.append(p)
        a = kp * (1.0 - p) - kd * v
        p, v = p + T * v + 0.5 * T * T * a, v + T * a
    pos = multirate["position.y"]
    np.testing.assert_allclose(pos[::100][:100], samples, rtol=0, atol=1e-9)
    held = multirate["sample_position.y"]
    np.testing.assert_allclose(held[:1000], np.repeat(samples[:10], 100), rtol=0, atol=1e-9)


def test_multirate_period_is_a_parameter():
    slow = simulate(load_diagram(TEACHING / "multirate.yaml", overrides=["period=0.2"]), duration=4.0)
    fast = simulate(load_diagram(TEACHING / "multirate.yaml", overrides=["period=0.05"]), duration=4.0)
    os_slow = slow.metrics["step_response"]["overshoot_pct"]
    os_fast = fast.metrics["step_response"]["overshoot_pct"]
    assert os_slow > os_fast > 4.33   # the slower the sampling, the less damped
