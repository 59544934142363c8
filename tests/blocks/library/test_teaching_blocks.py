"""The blocks a first control course needs, each against an exact answer: PID (continuous
and sampled), discrete state space, transfer function and integrator, dead zone,
quantiser, switch, rate limiter, relay, transport delay, white noise."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import dlsim, lfilter

from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.simulate import simulate


def run(blocks: dict, connections: list[str], log: list[str], duration: float, step: float = 1e-3, **kw):
    b = DiagramBuilder("t")
    for name, (type_name, params) in blocks.items():
        b.add(name, type_name, **params)
    for c in connections:
        src, dst = (s.strip() for s in c.split("->"))
        b.connect(src, dst)
    for ep in log:
        b.log(ep)
    r = simulate(b.build(), duration=duration, step=step, **kw)
    assert r.status == "ok", r.message
    return r


# ---- continuous PID ------------------------------------------------------------------------
def test_pid_terms_with_set_point_weights():
    """Constant r and m, no derivative change: y = Kp (b r - m) + I_start."""
    r = run({"r": ("sources.Constant", {"k": 2.0}), "m": ("sources.Constant", {"k": 0.5}),
             "pid": ("continuous.PID", {"Kp": 3.0, "b": 0.5, "Kd": 0.7, "c": 0.0, "I_start": 0.25})},
            ["r.y -> pid.u_s", "m.y -> pid.u_m"], ["pid.y"], 0.01)
    # derivative filter state starts at 0: D = Kd N (c r - m - z) decays from Kd N (-0.5)
    y0 = 3.0 * (0.5 * 2.0 - 0.5) + 0.25 + 0.7 * 100.0 * (0.0 - 0.5)
    assert r["pid.y"][0] == pytest.approx(y0, abs=1e-12)


def test_pid_loop_on_a_mass_spring_damper_matches_the_closed_loop_transfer_function():
    """PID with filtered derivative on 1/(m s^2 + c s + k): the closed loop's unit step,
    by RK4 at 1 ms, against the exact response of C P / (1 + C P)."""
    control = pytest.importorskip("control")
    Kp, Ki, Kd, N, m, c, k = 8.0, 4.0, 1.5, 50.0, 1.0, 0.5, 2.0
    r = run({"r": ("sources.Step", {"height": 1.0}),
             "pid": ("continuous.PID", {"Kp": Kp, "Ki": Ki, "Kd": Kd, "N": N}),
             "plant": ("continuous.TransferFunction", {"b": [1.0], "a": [m, c, k]})},
            ["r.y -> pid.u_s", "plant.y -> pid.u_m", "pid.y -> plant.u"], ["plant.y"], 10.0)
    s = control.tf("s")
    L = (Kp + Ki / s + Kd * s / (1 + s / N)) / (m * s**2 + c * s + k)
    exact = control.step_response(control.feedback(L, 1), r.t).outputs
    np.testing.assert_allclose(r["plant.y"], exact, atol=1e-6)


@pytest.mark.parametrize("scheme", ["back_calculation", "clamping", "none"])
def test_pid_anti_windup_schemes_against_their_exact_integral(scheme):
    """A PI held at its limit (Kp e > y_max throughout, so y = y_max), open loop, e = 1:
    back-calculation gives I' = Ki e + (y_max - Kp e - I)/Tt, so I = I_inf (1 - exp(-t/Tt))
    with I_inf = Tt Ki e + y_max - Kp e; clamping holds I = 0; none winds up, I = Ki e t."""
    Kp, Ki, Tt, ymax, e = 2.0, 5.0, 0.3, 1.0, 1.0
    pid = {"Kp": Kp, "Ki": Ki, "Tt": Tt, "y_max": ymax, "anti_windup": scheme}
    r = run({"r": ("sources.Constant", {"k": e}), "m": ("sources.Constant", {"k": 0.0}),
             "pid": ("continuous.PID", pid)},
            ["r.y -> pid.u_s", "m.y -> pid.u_m"], ["pid.y", "pid.i_term"], 1.0)
    t, I = r.t, r["pid.i_term"]
    if scheme == "back_calculation":
        I_inf = Tt * Ki * e + ymax - Kp * e
        np.testing.assert_allclose(I, I_inf * (1 - np.exp(-t / Tt)), atol=1e-9)
    elif scheme == "clamping":
        np.testing.assert_array_equal(I, 0.0)
    else:
        np.testing.assert_allclose(I, Ki * e * t, atol=1e-9)
    assert np.all(r["pid.y"] == ymax)


def test_pid_manual_mode_is_bumpless():
    """While manual, y = track and the integral follows it; back in automatic at t = 1 s
    the output continues from track (no jump)."""
    track = 0.8
    r = run({"r": ("sources.Constant", {"k": 0.2}), "m": ("sources.Constant", {"k": 0.0}),
             "manual": ("sources.Step", {"height": -1.0, "offset": 1.0, "start_time": 1.0}),
             "tr": ("sources.Constant", {"k": track}),
             "pid": ("continuous.PID", {"Kp": 1.0, "Ki": 0.5, "Tt": 0.05})},
            ["r.y -> pid.u_s", "m.y -> pid.u_m", "tr.y -> pid.track", "manual.y -> pid.manual"],
            ["pid.y"], 1.5)
    y = r["pid.y"]
    before = y[(r.t > 0.9) & (r.t < 1.0)]
    assert np.all(before == track)
    k = int(np.searchsorted(r.t, 1.0))
    assert abs(y[k] - track) < 2e-3          # the integral had tracked: no bump
    assert abs(y[k + 1] - y[k]) < 1e-3


# ---- sampled blocks ---------------------------------------------------------------------------
def test_discrete_pid_equals_its_z_transfer_function():
    T, Kp, Ki, Kd, N = 0.01, 2.0, 3.0, 0.4, 20.0
    r = run({"e": ("sources.Sine", {"amplitude": 1.0, "f": 0.7}), "zero": ("sources.Constant", {"k": 0.0}),
             "pid": ("discrete.PID", {"Kp": Kp, "Ki": Ki, "Kd": Kd, "N": N, "period": T})},
            ["e.y -> pid.u_s", "zero.y -> pid.u_m"], ["pid.y", "e.y"], 2.0, step=T)
    e = r["e.y"]
    # y = [Kp + Ki T z^-1/(1 - z^-1) + Kd N (1 - z^-1)/((1 + N T) - z^-1)] e
    y = Kp * e + lfilter([0.0, Ki * T], [1.0, -1.0], e) + lfilter([Kd * N, -Kd * N], [1 + N * T, -1.0], e)
    np.testing.assert_allclose(r["pid.y"], y, atol=1e-12)


def test_discrete_state_space_and_transfer_function_against_dlsim():
    T = 0.05
    A, B, C, D = [[0.9, 0.1], [-0.2, 0.8]], [[0.0], [1.0]], [[1.0, 0.5]], [[0.2]]
    r = run({"u": ("sources.Sine", {"amplitude": 1.0, "f": 0.5}),
             "ss": ("discrete.StateSpace", {"A": A, "B": B, "C": C, "D": D, "period": T}),
             "tf": ("discrete.TransferFunction", {"b": [0.5, 0.1], "a": [1.0, -1.2, 0.5], "period": T})},
            ["u.y -> ss.u", "u.y -> tf.u"], ["ss.y", "tf.y", "u.y"], 3.0, step=T)
    _, y_ss, _ = dlsim((np.array(A), np.array(B), np.array(C), np.array(D), T), r["u.y"])
    np.testing.assert_allclose(r["ss.y"], y_ss[:, 0], atol=1e-12)
    np.testing.assert_allclose(r["tf.y"], lfilter([0.0, 0.5, 0.1], [1.0, -1.2, 0.5], r["u.y"]), atol=1e-12)


@pytest.mark.parametrize("method,expected", [
    ("forward", lambda u, kT: np.concatenate([[0.0], np.cumsum(u)[:-1]]) * kT),
    ("backward", lambda u, kT: np.cumsum(u) * kT),
    ("trapezoidal", lambda u, kT: (np.cumsum(u) - 0.5 * u) * kT),
])
def test_discrete_integrator_rules(method, expected):
    T = 0.1
    r = run({"u": ("sources.Ramp", {"height": 2.0, "duration": 2.0}),
             "i": ("discrete.Integrator", {"k": 2.0, "method": method, "period": T})},
            ["u.y -> i.u"], ["i.y", "u.y"], 2.0, step=T)
    np.testing.assert_allclose(r["i.y"], expected(r["u.y"], 2.0 * T), atol=1e-12)


def test_rate_limiter_turns_a_step_into_ramps():
    T = 0.01
    r = run({"u": ("sources.Step", {"height": 1.0, "start_time": 0.1}),
             "back": ("sources.Step", {"height": -3.0, "start_time": 1.0}),
             "s": ("math.Sum", {"signs": "++"}),
             "rl": ("nonlinear.RateLimiter", {"rising": 2.0, "falling": 5.0, "period": T})},
            ["u.y -> s.u1", "back.y -> s.u2", "s.y -> rl.u"], ["rl.y"], 2.0, step=T)
    t, y = r.t, r["rl.y"]
    up = (t >= 0.1) & (t <= 0.6 - 1e-9)
    np.testing.assert_allclose(y[up], 2.0 * (t[up] - 0.1 + T), atol=1e-9)   # rises at 2 /s, reaches 1 at 0.59
    assert y[np.searchsorted(t, 0.9)] == pytest.approx(1.0)
    down = (t >= 1.0) & (t < 1.39)
    np.testing.assert_allclose(y[down], 1.0 - 5.0 * (t[down] - 1.0 + T), atol=1e-9)
    assert y[-1] == pytest.approx(-2.0)


def test_relay_hysteresis():
    r = run({"u": ("sources.TimeTable", {"table": [[0.0, 0.0], [1.0, 2.0], [2.0, -2.0], [3.0, 0.0]]}),
             "relay": ("nonlinear.Relay", {"u_on": 1.0, "u_off": -1.0, "on_value": 5.0, "off_value": -5.0,
                                           "period": 0.01})},
            ["u.y -> relay.u"], ["relay.y", "u.y"], 3.0, step=0.01)
    u, y = r["u.y"], r["relay.y"]
    state, expected = False, []
    for v in u:
        state = True if v >= 1.0 else False if v <= -1.0 else state
        expected.append(5.0 if state else -5.0)
    np.testing.assert_array_equal(y, expected)
    assert {5.0, -5.0} == set(y)


@pytest.mark.parametrize("delay", [0.25, 0.2537])
def test_transport_delay(delay):
    T = 0.01
    r = run({"u": ("sources.Sine", {"amplitude": 1.0, "f": 0.8}),
             "d": ("nonlinear.TransportDelay", {"delay": delay, "y_start": 0.0, "period": T})},
            ["u.y -> d.u"], ["d.y", "u.y"], 2.0, step=T)
    t, y = r.t, r["d.y"]
    assert np.all(y[t < delay - 1e-9] == 0.0)
    late = t >= delay + T
    # the samples of sin(2 pi f t) interpolated linearly at t - delay
    exact = np.interp(t[late] - delay, t, np.sin(2 * np.pi * 0.8 * t))
    np.testing.assert_allclose(y[late], exact, atol=1e-12)


def test_dead_zone_quantizer_and_switch():
    r = run({"u": ("sources.Ramp", {"height": 6.0, "duration": 6.0, "offset": -3.0}),
             "dz": ("nonlinear.DeadZone", {"lower": -1.0, "upper": 0.5}),
             "q": ("nonlinear.Quantizer", {"q": 0.75}),
             "a": ("sources.Constant", {"k": 10.0}), "b": ("sources.Constant", {"k": -10.0}),
             "sw": ("math.Switch", {"threshold": 1.0})},
            ["u.y -> dz.u", "u.y -> q.u", "a.y -> sw.u1", "u.y -> sw.u2", "b.y -> sw.u3"],
            ["dz.y", "q.y", "sw.y", "u.y"], 6.0, step=0.01)
    u = r["u.y"]
    np.testing.assert_allclose(r["dz.y"], np.where(u > 0.5, u - 0.5, np.where(u < -1.0, u + 1.0, 0.0)), atol=1e-12)
    np.testing.assert_allclose(r["q.y"], 0.75 * np.sign(u) * np.floor(np.abs(u) / 0.75 + 0.5), atol=1e-12)
    np.testing.assert_array_equal(r["sw.y"], np.where(u >= 1.0, 10.0, -10.0))


def test_white_noise_power_mean_and_seed():
    P, T = 0.02, 0.001
    blocks = {"n": ("sources.WhiteNoise", {"power": P, "mean": 0.5, "period": T})}
    r = run(blocks, [], ["n.y"], 20.0, step=T)
    y = r["n.y"]
    n = len(y)
    var = P / T
    assert abs(y.mean() - 0.5) < 5 * math.sqrt(var / n)
    assert y.var() == pytest.approx(var, rel=5 * math.sqrt(2 / n))
    assert abs(np.corrcoef(y[:-1], y[1:])[0, 1]) < 5 / math.sqrt(n)     # white: no lag-1 correlation
    again = run(blocks, [], ["n.y"], 20.0, step=T)["n.y"]
    np.testing.assert_array_equal(y, again)
    other = run(blocks, [], ["n.y"], 20.0, step=T, seed=1)["n.y"]
    assert not np.array_equal(y, other)
