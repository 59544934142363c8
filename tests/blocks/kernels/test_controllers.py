"""Tests of the ideal controllers (paper Section 4, Figure 3, eq. 3; docs/design.md §3)."""

import math

import numpy as np
import pytest

from gaitflow.blocks.kernels import controllers as ctl
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.blocks.kernels.step_response import step_response_figures

H = 1e-3
T_END = 10.0


def rk4_trace(f, x0, h, n_steps):
    """Fixed-step RK4; returns the (n_steps + 1, len(x0)) trace including the initial state."""
    x = np.array(x0, dtype=float)
    out = np.empty((n_steps + 1, len(x)))
    out[0] = x
    for i in range(n_steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i + 1] = x
    return out


def double_integral_loop(u, w, s_d=1.0):
    """Ideal controller (Fig. 3a) in closed loop with an ideal double integrator s_ddot = a."""
    def f(x):
        s, s_dot = x
        return np.array([s_dot, ctl.double_integral_accel(s_d, s, s_dot, u, w)])
    n = int(round(T_END / H))
    return np.arange(n + 1) * H, rk4_trace(f, [0.0, 0.0], H, n)[:, 0]


def single_integral_loop(u, w, v_d=1.0):
    """Ideal controller C(s) = w^2/(s + 2uw) (Fig. 3b) with an ideal integrator v_dot = a."""
    def f(x):
        v, z = x
        return np.array([ctl.single_integral_output(z), ctl.single_integral_derivative(z, v_d, v, u, w)])
    n = int(round(T_END / H))
    return np.arange(n + 1) * H, rk4_trace(f, [0.0, 0.0], H, n)[:, 0]


LOOPS = {"double-integral": double_integral_loop, "single-integral": single_integral_loop}


# ------------------------------------------------------------------------------------------------
# the two ideal controllers against eq. (3)
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("loop", LOOPS.values(), ids=LOOPS.keys())
def test_step_response_reference_numbers(loop):
    t, y = loop(0.707, 3.14)
    m = step_response_figures(t, y, target=1.0, band=0.02)
    assert m["overshoot_pct"] == pytest.approx(4.33, abs=0.1)
    assert m["peak_time_s"] == pytest.approx(1.415, abs=0.02)
    assert m["settling_time_s"] == pytest.approx(1.90, abs=0.05)
    # the same numbers without the interpolation in step_response_figures
    i = int(np.argmax(y))
    assert 100 * (y[i] - 1.0) == pytest.approx(4.33, abs=0.1)
    assert t[i] == pytest.approx(1.415, abs=0.02)
    j = np.nonzero(np.abs(y - 1.0) > 0.02)[0][-1] + 1
    assert t[j] == pytest.approx(1.90, abs=0.05)


@pytest.mark.parametrize("loop", LOOPS.values(), ids=LOOPS.keys())
@pytest.mark.parametrize("u, w", [(0.707, 3.14), (0.3, 5.0), (1.0, 2.0), (1.6, 4.0)])
def test_matches_analytic_second_order_response(loop, u, w):
    t, y = loop(u, w)
    np.testing.assert_allclose(y, ctl.closed_loop_step_response(t, u, w), rtol=0, atol=1e-6)


def test_defaults_are_the_papers():
    assert ctl.U_DEFAULT == 0.707 and ctl.W_DEFAULT == 3.14
    g = ctl.ControllerGains()
    assert g.u == (0.707,) * 6 and g.w == (3.14,) * 6
    assert ctl.double_integral_accel(1.0, 0.0, 0.0) == pytest.approx(3.14 ** 2)
    assert ctl.double_integral_accel(0.0, 0.0, 1.0) == pytest.approx(-2 * 0.707 * 3.14)
    assert ctl.single_integral_derivative(0.0, 1.0, 0.0) == pytest.approx(3.14 ** 2)
    assert ctl.single_integral_derivative(1.0, 0.0, 0.0) == pytest.approx(-2 * 0.707 * 3.14)


def test_feedforward_terms():
    # with desired rate and acceleration fed forward, a trajectory is tracked with zero error
    def f(x, t):
        s, s_dot = x
        return np.array([s_dot, ctl.double_integral_accel(math.sin(t), s, s_dot, a_d=-math.sin(t),
                                                          s_d_dot=math.cos(t))])
    x = np.array([0.0, 1.0])
    t = 0.0
    for _ in range(3000):
        k1 = f(x, t)
        k2 = f(x + 0.5 * H * k1, t + 0.5 * H)
        k3 = f(x + 0.5 * H * k2, t + 0.5 * H)
        k4 = f(x + H * k3, t + H)
        x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += H
    assert abs(x[0] - math.sin(t)) < 1e-10


def test_angle_error_is_wrapped():
    # desired just below +pi, actual just above -pi: the short way is -0.1 rad, not +6.18
    a = ctl.double_integral_accel(math.pi - 0.05, -math.pi + 0.05, 0.0, angle=True)
    assert a == pytest.approx(3.14 ** 2 * -0.1)
    a = ctl.double_integral_accel(math.pi - 0.05, -math.pi + 0.05, 0.0, angle=False)
    assert a == pytest.approx(3.14 ** 2 * (2 * math.pi - 0.1))
    # vectorised
    a = ctl.double_integral_accel(np.array([3.0, 0.1]), np.array([-3.0, 0.0]), 0.0, angle=True)
    np.testing.assert_allclose(a, 3.14 ** 2 * np.array([6.0 - 2 * math.pi, 0.1]))


def test_yaw_loop_takes_the_short_way():
    yaw_d = -3.0
    def f(x):
        s, s_dot = x
        return np.array([s_dot, ctl.double_integral_accel(yaw_d, rb.wrap_angle(float(s)), s_dot,
                                                          angle=True)])
    tr = rk4_trace(f, [3.0, 0.0], H, 8000)
    y = tr[:, 0]
    step = 2 * math.pi - 6.0                  # +0.283 rad through +pi
    np.testing.assert_allclose(y - 3.0, step * ctl.closed_loop_step_response(np.arange(8001) * H),
                               atol=1e-6)
    assert rb.wrap_angle(float(y[-1])) == pytest.approx(yaw_d, abs=1e-4)


def test_step_metrics_helper():
    t = np.arange(0, 10, 1e-4)
    m = step_response_figures(t, ctl.closed_loop_step_response(t))
    assert m["overshoot_pct"] == pytest.approx(4.325, abs=2e-3)
    assert m["peak_time_s"] == pytest.approx(math.pi / (3.14 * math.sqrt(1 - 0.707 ** 2)), abs=1e-6)
    assert m["settling_time_s"] == pytest.approx(1.899, abs=2e-3)
    assert math.isnan(step_response_figures([0, 1, 2], [0.0, 0.5, 0.7])["settling_time_s"])


# ------------------------------------------------------------------------------------------------
# body controller
# ------------------------------------------------------------------------------------------------

M = 30.0
G = 9.81
I_DIAG = np.diag([0.6, 2.4, 2.6])
_Q0 = rb.rpy_to_rotmat(0.5, -0.3, 0.8)
I_FULL = _Q0 @ np.diag([0.6, 2.4, 2.6]) @ _Q0.T


def standing(**kw):
    args = dict(v_d_xy=(0.0, 0.0), yaw_d=0.0, height_d=0.55, c=(1.0, 2.0, 0.55), c_dot=(0, 0, 0),
                rpy=(0, 0, 0), omega_B=(0, 0, 0), ground_height=0.0, mass=M, inertia_B=I_DIAG,
                z_xy=(0.0, 0.0))
    args.update(kw)
    return ctl.body_control(**args)


def test_standing_equilibrium():
    out = standing()
    np.testing.assert_allclose(out.force_W, [0.0, 0.0, M * G], atol=1e-12)
    np.testing.assert_allclose(out.torque_W, 0.0, atol=1e-12)
    np.testing.assert_allclose(out.z_dot, 0.0, atol=1e-12)
    np.testing.assert_allclose(out.accel, 0.0, atol=1e-12)
    # on raised ground, at the same height above it
    out = standing(c=(0, 0, 1.55), ground_height=1.0)
    np.testing.assert_allclose(out.force_W, [0.0, 0.0, M * G], atol=1e-12)
    # full inertia tensor, yawed body, heading frame: still equilibrium
    out = standing(inertia_B=I_FULL, rpy=(0, 0, 2.0), yaw_d=2.0, velocity_frame="heading")
    np.testing.assert_allclose(out.force_W, [0.0, 0.0, M * G], atol=1e-12)
    np.testing.assert_allclose(out.torque_W, 0.0, atol=1e-12)


def test_yaw_error_torque():
    out = standing(yaw_d=0.1)
    np.testing.assert_allclose(out.torque_W, [0.0, 0.0, I_DIAG[2, 2] * 3.14 ** 2 * 0.1], atol=1e-12)
    np.testing.assert_allclose(out.force_W, [0.0, 0.0, M * G], atol=1e-12)
    # per-axis gains: only the yaw w matters here
    out = standing(yaw_d=0.1, w={"yaw": 2.0, "roll": 7.0})
    assert out.torque_W[2] == pytest.approx(I_DIAG[2, 2] * 4.0 * 0.1)
    # wrapped: desired -pi + 0.05 from yaw pi - 0.05 is +0.1
    out = standing(yaw_d=-math.pi + 0.05, rpy=(0, 0, math.pi - 0.05))
    assert out.torque_W[2] == pytest.approx(I_DIAG[2, 2] * 3.14 ** 2 * 0.1)


def test_height_roll_pitch_and_velocity_channels():
    out = standing(height_d=0.65)
    assert out.force_W[2] == pytest.approx(M * (3.14 ** 2 * 0.1 + G))
    out = standing(c_dot=(0, 0, 0.2))
    assert out.force_W[2] == pytest.approx(M * (-2 * 0.707 * 3.14 * 0.2 + G))
    out = standing(c_dot=(0, 0, 0.2), ground_rate=0.2)   # following rising ground: no damping force
    assert out.force_W[2] == pytest.approx(M * G)
    out = standing(roll_d=0.05, pitch_d=-0.02)
    np.testing.assert_allclose(out.torque_W, [0.6 * 3.14 ** 2 * 0.05, 2.4 * 3.14 ** 2 * -0.02, 0.0],
                               atol=1e-12)
    # velocity: the force comes from the controller state z, z_dot from the velocity error
    out = standing(v_d_xy=(1.0, 0.0), z_xy=(0.5, -0.2))
    np.testing.assert_allclose(out.force_W, [M * 0.5, M * -0.2, M * G], atol=1e-12)
    np.testing.assert_allclose(out.z_dot, [-2 * 0.707 * 3.14 * 0.5 + 3.14 ** 2, 2 * 0.707 * 3.14 * 0.2])
    # heading frame: facing +y, "forward" is world +y
    out = standing(v_d_xy=(1.0, 0.0), rpy=(0, 0, math.pi / 2), yaw_d=math.pi / 2, velocity_frame="heading")
    np.testing.assert_allclose(out.z_dot, [0.0, 3.14 ** 2], atol=1e-12)
    out = standing(v_d_xy=(1.0, 0.0), rpy=(0, 0, math.pi / 2), yaw_d=math.pi / 2)
    np.testing.assert_allclose(out.z_dot, [3.14 ** 2, 0.0], atol=1e-12)


def test_torque_uses_world_inertia_on_tilted_body():
    """T_W = R I_B R^T alpha_W at zero angular velocity (full inertia tensor, tilted body)."""
    rpy = (0.2, -0.15, 1.0)
    out = standing(inertia_B=I_FULL, rpy=rpy, roll_d=0.3, pitch_d=0.1, yaw_d=0.7)
    R = rb.rpy_to_rotmat(*rpy)
    alpha_W = R @ out.omega_dot_B
    np.testing.assert_allclose(out.torque_W, R @ I_FULL @ R.T @ alpha_W, rtol=1e-12, atol=1e-12)
    # at zero rates omega_dot_B = E_B theta_ddot
    np.testing.assert_allclose(out.omega_dot_B,
                               rb.euler_accel_to_omega_dot_body(rpy, (0, 0, 0), out.accel[3:]), atol=1e-12)


def test_gyroscopic_compensation_flag():
    w = np.array([0.3, -0.8, 1.1])
    a = standing(inertia_B=I_FULL, omega_B=w, compensate_gyroscopic=True)
    b = standing(inertia_B=I_FULL, omega_B=w, compensate_gyroscopic=False)
    np.testing.assert_allclose(a.torque_W - b.torque_W, np.cross(w, I_FULL @ w), atol=1e-12)  # level body


def test_gain_validation():
    with pytest.raises(ValueError):
        ctl.ControllerGains.make(u=-1.0)
    with pytest.raises(ValueError):
        ctl.ControllerGains.make(w=(1, 2, 3))
    with pytest.raises(ValueError):
        ctl.ControllerGains.make(w={"heigth": 2.0})
    g = ctl.ControllerGains.make(u={"yaw": 1.0}, w=(1, 2, 3, 4, 5, 6))
    assert g.u == (0.707,) * 5 + (1.0,) and g.w == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    with pytest.raises(ValueError):
        ctl.BodyControlLaw(M, I_DIAG, velocity_frame="body")


# ------------------------------------------------------------------------------------------------
# body controller + rigid-body plant: every controlled variable follows eq. (3)
# ------------------------------------------------------------------------------------------------

def _closed_loop(compensate_gyroscopic, t_end=5.0):
    """Required wrench applied directly to the rigid body (an ideal force distributor)."""
    body = rb.RigidBodyDynamics(M, I_FULL)
    c = ctl.BodyControlLaw(M, I_FULL, compensate_gyroscopic=compensate_gyroscopic)
    start = dict(rpy=(0.05, -0.1, 3.0), c=(0.0, 0.0, 0.5))
    target = dict(roll=0.15, pitch=0.2, yaw=-2.9, height=0.6, vx=1.0, vy=-0.5)

    def f(s):
        x = s[:13]
        out = c.compute(v_d_xy=(target["vx"], target["vy"]), yaw_d=target["yaw"],
                        height_d=target["height"], c=x[0:3], c_dot=x[7:10], rpy=rb.quat_to_rpy(x[3:7]),
                        omega_B=x[10:13], ground_height=0.0, z_xy=s[13:15],
                        roll_d=target["roll"], pitch_d=target["pitch"])
        return np.concatenate([body.derivative(x, out.force_W, out.torque_W), out.z_dot])

    x0 = np.concatenate([rb.make_state(c=start["c"], q=rb.rpy_to_quat(*start["rpy"])), [0.0, 0.0]])
    n = int(round(t_end / H))
    tr = rk4_trace(f, x0, H, n)
    t = np.arange(n + 1) * H
    step = ctl.closed_loop_step_response(t)
    rpy = np.array([rb.quat_to_rpy(q) for q in tr[:, 3:7]])
    yaw_unwrapped = 3.0 + np.concatenate([[0.0], np.cumsum(rb.wrap_angle(np.diff(rpy[:, 2])))])
    errors = {
        "roll": rpy[:, 0] - (0.05 + (0.15 - 0.05) * step),
        "pitch": rpy[:, 1] - (-0.1 + (0.2 + 0.1) * step),
        "yaw": yaw_unwrapped - (3.0 + rb.wrap_angle(-2.9 - 3.0) * step),
        "height": tr[:, 2] - (0.5 + 0.1 * step),
        "vx": tr[:, 7] - 1.0 * step,
        "vy": tr[:, 8] - -0.5 * step,
    }
    return {k: float(np.abs(v).max()) for k, v in errors.items()}


def test_closed_loop_with_rigid_body_is_ideal():
    """With gyroscopic compensation and the exact Euler-rate map, all six variables of a tumbling-
    capable asymmetric body (full inertia tensor) follow the second-order response exactly."""
    errors = _closed_loop(compensate_gyroscopic=True)
    for k, e in errors.items():
        assert e < 1e-6, (k, e)


def test_closed_loop_without_gyroscopic_compensation_deviates():
    """The paper's T = I alpha (no omega x I omega) couples the attitude axes: measurably non-ideal."""
    errors = _closed_loop(compensate_gyroscopic=False)
    assert max(errors["roll"], errors["pitch"], errors["yaw"]) > 1e-4
    assert errors["height"] < 1e-6 and errors["vx"] < 1e-6
