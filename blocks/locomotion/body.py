"""The body's dynamic plant (paper §3–4): a rigid body moved by the ground's forces.

State (13): c (3, world c.o.g.), q (4, unit quaternion body -> world, w first),
v (3, world velocity), omega (3, body frame). Newton–Euler with the full inertia
tensor and the gyroscopic term; the orientation is a quaternion, so there is no
gimbal lock (docs/design.md §2).
"""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels.fused_step import body_rk4
from gaitflow.blocks.kernels.jit import entry_or
from gaitflow.blocks.kernels.plant import body_derivative, body_readout, feet_wrench
from gaitflow.blocks.kernels.rigid_body import RigidBodyDynamics, rotmat_to_rpy, rpy_to_quat

_ZERO3 = (0.0, 0.0, 0.0)
#: No bounds but finite (a bounded parameter is finite): a start state or inertia of inf
#: would reach math.cos or the integrator.
_FINITE = (None, None)
_ORIGIN = np.zeros(3)
_ORIGIN.setflags(write=False)


@register("body.RigidBody")
class RigidBody(Block):
    """6-DOF rigid body (§4): m c_ddot = sum f_l + f_ext + m g,
    I omega_dot = tau - omega x I omega, with tau = sum d_l x f_l + t_ext, d_l = p_l - c.
    """

    params = (Param("mass", "float", 30.0, "body mass", "kg", bounds=(1e-9, None)),
              Param("inertia", "array", [[0.38, 0, 0], [0, 1.83, 0], [0, 0, 1.76]], "body-frame inertia tensor",
                    "kg m^2", shape=(3, 3), bounds=_FINITE),
              Param("c_start", "array", [0.0, 0.0, 0.55], "start position of the c.o.g.", "m", shape=(3,),
                    bounds=_FINITE),
              Param("rpy_start", "array", [0.0, 0.0, 0.0], "start roll, pitch, yaw", "rad", shape=(3,), bounds=_FINITE),
              Param("v_start", "array", [0.0, 0.0, 0.0], "start velocity, world", "m/s", shape=(3,), bounds=_FINITE),
              Param("omega_start", "array", [0.0, 0.0, 0.0], "start angular velocity, body frame", "rad/s", shape=(3,),
                    bounds=_FINITE),
              Param("gravity", "array", [0.0, 0.0, -9.81], "gravity, world", "m/s^2", shape=(3,), bounds=_FINITE))
    inputs = (Port("f_feet", None, unit="N", doc="force of the ground on the body through each leg, world (n, 3)"),
              Port("p_feet", None, unit="m", doc="where each leg touches, world (n, 3)"),
              Port("f_ext", (3,), unit="N", doc="external force at the c.o.g., world", default=_ZERO3),
              Port("t_ext", (3,), unit="N m", doc="external torque, world", default=_ZERO3))
    outputs = (Port("c", (3,), unit="m", doc="c.o.g. position, world"),
               Port("c_dot", (3,), unit="m/s", doc="c.o.g. velocity, world"),
               Port("rpy", (3,), unit="rad", doc="roll, pitch, yaw (Z-Y-X)"),
               Port("omega", (3,), unit="rad/s", doc="angular velocity, body frame"),
               Port("R", (3, 3), doc="rotation body -> world"))
    feedthrough = False

    def __init__(self, name, p):
        try:
            self._constants = RigidBodyDynamics(p.mass, p.inertia, p.gravity).constants
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        super().__init__(name, p)

    def output_shapes(self, in_shapes):
        return [(3,), (3,), (3,), (3,), (3, 3)]

    def bind_shapes(self, in_shapes, out_shapes):
        f, pf = in_shapes[0], in_shapes[1]
        if len(f) != 2 or f[1] != 3 or f != pf:
            raise ParamError(f"f_feet and p_feet must both have shape (n_legs, 3), got {f} and {pf}")
        super().bind_shapes(in_shapes, out_shapes)

    def initial_continuous_state(self):
        p = self.p
        return np.concatenate([p.c_start, rpy_to_quat(*p.rpy_start), p.v_start, p.omega_start])

    def position_mask(self):
        return np.arange(13) < 7        # c and q are positions; v and omega velocities

    def output(self, t, u, x, s):
        out = np.empty((7, 3))          # c, c_dot, (roll, pitch, yaw), omega, R
        if not body_readout(x, out):
            out[2] = rotmat_to_rpy(out[4:7])   # gimbal lock: the kernel's convention
        return out[0], out[1], out[2], out[3], out[4:7]

    def make_cache(self):
        return _WrenchMemo()

    def derivative(self, t, u, x, s):
        dx = np.empty(13)
        body_derivative(x, s.cache.wrench(u), self._constants, dx)
        return dx

    def fused_step(self, solver):
        """RK4 (integrators.RK4) of the 13 states with the wrench held over the step:
        kernels.fused_step.body_rk4, once it is compiled (None before: the integrator's step,
        the same bits)."""
        kernel = _rk4_kernel() if solver == "rk4" else None
        if kernel is None:
            return None
        constants, empty = self._constants, np.empty

        def step(t, x, h, k1, u, s):
            out = empty(13)
            kernel(x, s.cache.wrench(u), constants, h, k1, out)
            return out
        return step


def _rk4_kernel():
    """kernels.fused_step.body_rk4 when this process may have it without compiling it
    (jit.optional; asked per compiled system: a long-lived process takes it up once the
    warm-up has cached it, the same bits), as its entry point (no type dispatch: 0.6
    against 0.9 us a call): it is handed the executor's state and dX/dt at it (float
    vectors of 13, the executor's and this block's own) and this block's wrench and
    constants."""
    return entry_or(body_rk4, None)


class _WrenchMemo:
    """The wrench of kernels.plant.body_derivative: the feet's F = sum f_l and M = sum p_l x f_l
    (about the world origin), the external force and torque, remembered for the arrays last
    given: between force-distributor samples they are held, so the torque about the moving
    c.o.g., T = M - c x F + t_ext, is cheap per stage. A memo of a pure function, not
    simulation state: it trusts the executor's contract that a held input is the same,
    unmutated object until its source's next hit."""

    __slots__ = ("last",)

    def __init__(self):
        self.last = (None,) * 5

    def wrench(self, u) -> np.ndarray:
        """The wrench of the body's inputs u, remembered while they are the same arrays."""
        last = self.last
        if u.f_feet is not last[0] or u.p_feet is not last[1] or u.f_ext is not last[2] or u.t_ext is not last[3]:
            last = self.remember(u.f_feet, u.p_feet, u.f_ext, u.t_ext)
        return last[4]

    def remember(self, f, p, f_ext, t_ext) -> tuple:
        """(f, p, f_ext, t_ext, wrench), remembered (one assignment: never half of it)."""
        wrench = np.empty(12)
        try:
            summed = feet_wrench(f, p, _ORIGIN, wrench)
        except TypeError:       # other dtypes than float
            summed = feet_wrench(np.asarray(f, dtype=float), np.asarray(p, dtype=float), _ORIGIN, wrench)
        if not summed:
            raise ValueError(f"body: {len(f)} feet's forces but {len(p)} positions")
        wrench[6:9] = f_ext
        wrench[9:12] = t_ext
        self.last = (f, p, f_ext, t_ext, wrench)
        return self.last
