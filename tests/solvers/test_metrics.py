"""Post-run metrics: the step-response figures against analytic ones."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.kernels.step_response import step_response_figures
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.metrics import check_metrics, metric_names
from gaitflow.solvers.simulate import simulate


def response(t, u, w):
    wd = w * math.sqrt(1 - u * u)
    return 1 - np.exp(-u * w * t) * (np.cos(wd * t) + u / math.sqrt(1 - u * u) * np.sin(wd * t))


@pytest.mark.parametrize("dt", [1e-3, 2e-2])
def test_step_response_figures_of_a_second_order_response(dt):
    u, w = 0.5, 2.0
    t = np.arange(0, 12.0 + dt / 2, dt)
    figs = step_response_figures(t, response(t, u, w), 1.0)
    assert figs["overshoot_pct"] == pytest.approx(100 * math.exp(-math.pi * u / math.sqrt(1 - u * u)), abs=0.02)
    # peak and settling times are interpolated: close even on a coarse log
    assert figs["peak_time_s"] == pytest.approx(math.pi / (w * math.sqrt(1 - u * u)), abs=dt / 10 + 1e-4)
    # 2 % settling: the last time |y - 1| = 0.02, found here by bisection on the analytic curve
    fine = np.arange(0, 12.0, 1e-5)
    outside = np.flatnonzero(np.abs(response(fine, u, w) - 1) > 0.02)
    assert figs["settling_time_s"] == pytest.approx(fine[outside[-1]], abs=max(dt * dt, 1e-4))
    assert figs["final_value"] == pytest.approx(1.0, abs=1e-5)


def test_step_response_with_start_initial_value_and_no_overshoot():
    t = np.linspace(0, 10, 1001)
    y = np.where(t < 1.0, 2.0, 2.0 + 3.0 * (1 - np.exp(-(t - 1.0))))
    figs = step_response_figures(t, y, target=5.0, start=1.0, initial=2.0)
    assert figs["overshoot_pct"] == pytest.approx(-100 * math.exp(-9.0), abs=1e-4)   # never reaches 1
    assert figs["settling_time_s"] == pytest.approx(-math.log(0.02), abs=2e-3)   # e^-t = 2 %
    with pytest.raises(ValueError, match="target equals the initial value"):
        step_response_figures(t, y, target=2.0, initial=2.0)


def test_a_response_that_never_settles_has_no_settling_time():
    t = np.linspace(0, 10, 101)
    figs = step_response_figures(t, 1 + 0.5 * np.sin(t), 1.0)
    assert math.isnan(figs["settling_time_s"])


def test_unknown_metric_is_refused_before_a_run():
    b = DiagramBuilder("m")
    b.add("c", "sources.Constant")
    b.log("c.y")
    b.metrics = ["step_responce"]
    d = b.build()
    assert "step_response" in metric_names()
    with pytest.raises(GaitflowError, match="unknown metric 'step_responce'") as info:
        check_metrics(d)
    assert "did you mean 'step_response'?" in info.value.hint


def test_a_metric_on_a_signal_not_logged_is_reported_not_raised():
    b = DiagramBuilder("m")
    b.add("c", "sources.Constant")
    b.log("c.y")
    b.metrics = [{"step_response": {"signal": "nope.y"}}]
    b.settings = b.settings.replace(duration=0.1, step=0.01)
    r = simulate(b.build())
    assert r.status == "ok" and "'nope.y' was not logged" in r.metrics["step_response_error"]
