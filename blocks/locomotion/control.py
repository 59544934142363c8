"""The dynamic controller of the paper (Section 4, Figure 3, eq. 2–3; docs/design.md §3).

Three blocks: the two ideal controllers alone (for teaching and for the step-response
checks against their ideal plants), and the body controller that holds all six and
turns the desired motion into the required force F^r and torque T^r.
"""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels import body_control, jit
from gaitflow.blocks.kernels.controllers import BodyControlLaw, ControllerGains, law_on_floats
from gaitflow.blocks.kernels.rigid_body import float_list, wrap_angle

_U = Param("u", "float", 0.707, "damping ratio of the closed loop (eq. 3)", bounds=(0.0, None))
_W = Param("w", "float", 3.14, "undamped natural frequency of the closed loop (eq. 3)", "rad/s", bounds=(1e-9, None))


@register("control.DoubleIntegralController")
class DoubleIntegralController(Block):
    """Ideal controller of a double-integral plant (Figure 3a): a = w^2 (s_d - s) - 2 u w s_dot.

    For angles (``angle: true``) the error s_d - s is wrapped to (-pi, pi]. The output is in
    the units of s per s^2.
    """

    params = (_U, _W, Param("angle", "bool", False, "wrap the error to (-pi, pi] (yaw)"))
    inputs = (Port("s_d", (), doc="desired value"), Port("s", (), doc="measured value"),
              Port("s_dot", (), doc="measured rate"))
    outputs = (Port("a", (), doc="required acceleration"),)

    def output(self, t, u, x, s):
        p = self.p
        err = u.s_d - u.s
        if p.angle:
            err = wrap_angle(err)
        return (p.w * p.w * err - 2.0 * p.u * p.w * u.s_dot,)

    def emit_output(self, e, t, u, x, y):
        if self.p.angle:
            return None
        p = self.p
        return [f"{y[0]} = {e.const(p.w * p.w)} * ({u[0]} - {u[1]}) - {e.const(2.0 * p.u * p.w)} * {u[2]}"]


@register("control.SingleIntegralController")
class SingleIntegralController(Block):
    """Ideal controller of a single-integral plant (Figure 3b; docs/design.md §3):
    C(s) = w^2 / (s + 2 u w), i.e. z_dot = -2 u w z + w^2 (v_d - v), a = z.

    Against an ideal integrator v_dot = a this gives exactly eq. 3.
    """

    params = (_U, _W, Param("z_start", "float", 0.0, "start value of the controller state"))
    inputs = (Port("v_d", (), doc="desired velocity", unit="m/s"), Port("v", (), doc="measured velocity", unit="m/s"))
    outputs = (Port("a", (), doc="required acceleration", unit="m/s^2"),)
    feedthrough = False

    def initial_continuous_state(self):
        return np.array([self.p.z_start])

    def output(self, t, u, x, s):
        return (float(x[0]),)

    def derivative(self, t, u, x, s):
        p = self.p
        return np.array([-2.0 * p.u * p.w * x[0] + p.w * p.w * (u.v_d - u.v)])

    def emit_output(self, e, t, u, x, y):
        return [f"{y[0]} = {x}"]

    def emit_derivative(self, e, t, u, x, dx):
        p = self.p
        return [f"{dx} = {e.const(-2.0 * p.u * p.w)} * {x} + {e.const(p.w * p.w)} * ({u[0]} - {u[1]})"]


def _gain_param(name: str, default: float, doc: str, unit: str) -> Param:
    return Param(name, "array", default, doc + " (one value, or six for vx, vy, height, roll, pitch, yaw)", unit)


@register("control.BodyController")
class BodyController(Block):
    """The six decoupled ideal controllers of §4 and the required wrench of eq. 2.

    v_x, v_y: single-integral controllers (state z, world axes); height above the
    ground under the c.o.g., roll, pitch, yaw: double-integral controllers (yaw error
    wrapped). F^r = m (a - g) (gravity compensated: F_z^r = m (a_z + 9.81));
    T^r = R (I alpha + omega x I omega), world axes about the c.o.g.

    The optional inputs roll_d, pitch_d, a_d and yaw_rate_d are feed-forwards: with them
    a slope is followed, and a speed ramp and a steady turn are tracked without lag.
    """

    params = (Param("mass", "float", 30.0, "body mass", "kg", bounds=(1e-9, None)),
              Param("inertia", "array", [[0.38, 0, 0], [0, 1.83, 0], [0, 0, 1.76]], "body-frame inertia tensor", "kg m^2", shape=(3, 3)),
              _gain_param("u", 0.707, "damping ratio", "1"),
              _gain_param("w", 3.14, "natural frequency", "rad/s"),
              Param("velocity_frame", "str", "world", "frame of v_d: world, or heading (x along the body's heading)",
                    choices=("world", "heading")),
              Param("compensate_gyroscopic", "bool", True, "add omega x I omega to T^r (False: the paper's T = I alpha)"),
              Param("period", "float", 0.0, "sample period (0: continuous; > 0: sampled, z by forward Euler)", "s",
                    bounds=(0.0, None)))
    inputs = (Port("v_d", (2,), unit="m/s", doc="desired horizontal velocity"),
              Port("yaw_d", (), unit="rad", doc="desired heading"),
              Port("height_d", (), unit="m", doc="desired height of the c.o.g. above the ground"),
              Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("c_dot", (3,), unit="m/s", doc="c.o.g. velocity, world"),
              Port("rpy", (3,), unit="rad", doc="roll, pitch, yaw"),
              Port("omega", (3,), unit="rad/s", doc="angular velocity, body frame"),
              Port("ground_height", (), unit="m", doc="ground elevation under the c.o.g."),
              Port("roll_d", (), unit="rad", doc="desired roll", default=0.0),
              Port("pitch_d", (), unit="rad", doc="desired pitch (e.g. the slope)", default=0.0),
              Port("a_d", (2,), unit="m/s^2", doc="desired horizontal acceleration (feed-forward)",
                   default=(0.0, 0.0)),
              Port("yaw_rate_d", (), unit="rad/s", doc="desired turn rate (feed-forward)", default=0.0))
    outputs = (Port("F_r", (3,), unit="N", doc="required force, world"),
               Port("T_r", (3,), unit="N m", doc="required torque about the c.o.g., world"))
    feedthrough = True

    def __init__(self, name, p):
        try:
            gains = ControllerGains.make(_as_gain(p.u), _as_gain(p.w))
            self._kernel = BodyControlLaw(p.mass, p.inertia, gains, velocity_frame=p.velocity_frame,
                                                 compensate_gyroscopic=p.compensate_gyroscopic)
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        # the law compiled (its entry point: the arguments are floats and the law's own
        # constants), else the plain-Python law (a cold cache: the same floats)
        self._law = jit.entry_or(body_control.law, law_on_floats)
        self._law_constants = self._kernel.constants if self._law is law_on_floats else self._kernel.constants_array
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period) if self.p.period > 0 else None

    def initial_continuous_state(self):
        return None if self.p.period > 0 else np.zeros(2)

    def declare_states(self):
        if self.p.period <= 0:
            return ()
        return (State("z", (2,), unit="m/s^2", doc="the velocity controllers' state (x, y), forward Euler"),)

    def initial_discrete_state(self):
        return {"z": (0.0, 0.0)} if self.p.period > 0 else None     # floats: no arrays of two made and read back

    def make_cache(self):
        """The Inputs and z the output last saw, and the z rate it worked out with them: the
        update of the same step (the same objects) takes it rather than working it out again."""
        return [None, None, None]

    def output(self, t, u, x, s):
        try:        # the inputs as Python floats: numpy arrays (the executor's), else sequences
            (vdx, vdy), cz, (vx, vy, vz) = u.v_d.tolist(), u.c.item(2), u.c_dot.tolist()
            (r, p, y), (w0, w1, w2) = u.rpy.tolist(), u.omega.tolist()
        except AttributeError:
            (vdx, vdy), (_, _, cz), (vx, vy, vz) = float_list(u.v_d), float_list(u.c), float_list(u.c_dot)
            (r, p, y), (w0, w1, w2) = float_list(u.rpy), float_list(u.omega)
        z = s.d["z"] if x is None else x
        zx, zy = z.tolist() if z.__class__ is np.ndarray else z
        law = self._kernel
        fx, fy, fz, T0, T1, T2, zdx, zdy = self._law(
            self._law_constants, *law.flags(), vdx, vdy, u.yaw_d, u.height_d, cz, vx, vy, vz, r, p, y, w0, w1, w2,
            u.ground_height, zx, zy, u.roll_d, u.pitch_d, 0.0, 0.0, 0.0, u.yaw_rate_d, 0.0, 0.0, 0.0)[:8]
        cache = s.cache
        if cache is not None:
            cache[0], cache[1], cache[2] = u, z, (zdx, zdy)
        a_d = u.a_d
        a_x, a_y = a_d.tolist() if a_d.__class__ is np.ndarray else float_list(a_d)
        m = law.mass
        return np.array((fx + m * a_x, fy + m * a_y, fz)), np.array((T0, T1, T2))

    def _z_dot(self, u, z):
        (vdx, vdy), (vx, vy, _) = float_list(u.v_d), float_list(u.c_dot)
        zx, zy = z.tolist() if z.__class__ is np.ndarray else z
        law = self._kernel
        yaw = float(u.rpy[2]) if law.velocity_frame == "heading" else 0.0
        return zx, zy, law.z_rate(vdx, vdy, vx, vy, yaw, zx, zy)

    def derivative(self, t, u, x, s):
        return np.array(self._z_dot(u, x)[2])

    def update(self, t, u, x, s):
        z, cache = s.d["z"], s.cache
        if cache is not None and cache[0] is u and cache[1] is z:    # the output's, on these inputs
            (zx, zy), (dx, dy) = z.tolist() if z.__class__ is np.ndarray else z, cache[2]
        else:
            zx, zy, (dx, dy) = self._z_dot(u, z)
        h = self.p.period
        return {"z": (zx + h * dx, zy + h * dy)}


def _as_gain(value: np.ndarray):
    if value.shape == ():
        return float(value)
    if value.shape != (6,):
        raise ValueError(f"expected one gain or six, got shape {value.shape}")
    return tuple(float(v) for v in value)


__all__ = ["DoubleIntegralController", "SingleIntegralController", "BodyController"]
