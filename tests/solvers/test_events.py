"""Zero-crossing events against analytic event times (issue 13): the bouncing ball and the
thermostat, on the fixed-step and the adaptive solvers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate

G, H0, E = 9.81, 1.0, 0.8


def bounce_times(n: int) -> np.ndarray:
    """First impact at sqrt(2 h0/g); flight k after it lasts e^k 2 sqrt(2 h0/g)."""
    t0 = math.sqrt(2 * H0 / G)
    return np.array([t0 + sum(E ** k * 2 * t0 for k in range(1, i + 1)) for i in range(n)])


@pytest.mark.parametrize("solver,step", [("rk4", 1e-3), ("rk4", 1e-2), ("RK45", 1e-3)])
def test_bouncing_ball_hits_at_the_analytic_times(solver, step):
    r = simulate(load_diagram("bouncing_ball"), duration=3.4, solver=solver, step=step)
    assert r.status == "ok", r.message
    t = r.crossing_times("velocity", "reset")
    exact = bounce_times(8)
    assert len(t) == len(exact[exact < 3.4])
    # RK4 and RK45 integrate the parabola of a flight exactly: only the root finding's error
    np.testing.assert_allclose(t, exact[:len(t)], atol=1e-6)
    assert all(c.direction == -1 for c in r.zero_crossings)


def test_ten_bounces_to_a_microsecond_with_rk4_at_1ms():
    r = simulate(load_diagram("bouncing_ball"), duration=3.9, solver="rk4", step=1e-3)
    t = r.crossing_times("velocity")
    assert len(t) >= 10
    np.testing.assert_allclose(t[:10], bounce_times(10), atol=1e-6)
    # between bounces the ball flies freely: the height never goes (visibly) below ground
    assert r["height.y"].min() > -1e-9
    # the rebound: the velocity after each impact is -e times the velocity before it
    v_before = -G * bounce_times(1)[0]
    k = int(np.searchsorted(r.t, t[0]))
    assert r["velocity.y"][k] == pytest.approx(-E * v_before - G * (r.t[k] - t[0]), abs=1e-9)


def test_thermostat_switches_at_the_analytic_times():
    """tau T' = T_out - T + K heater: heating toward T_out + K, cooling toward T_out, the
    relay flipping at T_set -+ band; every switching time from the exponentials."""
    r = simulate(load_diagram("thermostat"))
    assert r.status == "ok", r.message
    tau, T_out, K, T_set, band, T0 = 20.0, 10.0, 15.0, 20.0, 0.5, 15.0
    hot, lo, hi = T_out + K, T_set - band, T_set + band
    first = tau * math.log((hot - T0) / (hot - hi))
    cool = tau * math.log((hi - T_out) / (lo - T_out))
    heat = tau * math.log((hot - lo) / (hot - hi))
    t = r.crossing_times("relay")
    exact = [first]
    while len(exact) < len(t):
        exact.append(exact[-1] + (cool if len(exact) % 2 else heat))
    assert len(t) > 8
    np.testing.assert_allclose(t, exact, atol=1e-6)
    assert [c.event for c in r.zero_crossings[:4]] == ["off", "on", "off", "on"]
    r45 = simulate(load_diagram("thermostat"), solver="RK45")   # to its rtol of 1e-6 on the exponentials
    np.testing.assert_allclose(r45.crossing_times("relay")[:6], exact[:6], rtol=1e-5)


def test_summary_lists_the_crossings(tmp_path):
    r = simulate(load_diagram("bouncing_ball"), duration=1.0)
    s = r.summary()
    assert s["zero_crossings"]["total"] == 1
    assert s["zero_crossings"]["first"][0]["block"] == "velocity"
    assert s["zero_crossings"]["first"][0]["t"] == pytest.approx(bounce_times(1)[0], abs=1e-9)
