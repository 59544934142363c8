"""The body's dynamic plant (paper §3–4): a rigid body moved by the ground's forces.

State (13): c (3, world c.o.g.), q (4, unit quaternion body -> world, w first),
v (3, world velocity), omega (3, body frame). Newton–Euler with the full inertia
tensor and the gyroscopic term; the orientation is a quaternion, so there is no
gimbal lock (docs/design.md §2).
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels.rigid_body import (
    RigidBodyDynamics,
    rotmat_floats,
    rotmat_to_rpy,
    rpy_to_quat,
    wrench_from_feet,
)

_ZERO3 = (0.0, 0.0, 0.0)
#: No bounds but finite (a bounded parameter is finite): a start state or inertia of inf
#: would reach math.cos or the integrator.
_FINITE = (None, None)
_ORIGIN = np.zeros(3)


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
            self._kernel = RigidBodyDynamics(p.mass, p.inertia, p.gravity)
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
        _, _, _, qw, qx, qy, qz = x[0:7].tolist()
        rot = rotmat_floats(qw, qx, qy, qz)
        r00, _, _, r10, _, _, r20, r21, r22 = rot
        R = np.array(rot).reshape(3, 3)
        if abs(r20) < 1.0 - 1e-12:
            rpy = np.array((math.atan2(r21, r22), math.asin(-r20), math.atan2(r10, r00)))
        else:
            rpy = np.array(rotmat_to_rpy(R))   # gimbal lock: the kernel's convention
        return x[0:3], x[7:10], rpy, x[10:13], R

    def make_cache(self):
        return _WrenchMemo()

    def derivative(self, t, u, x, s):
        F, M, F_total, t_ext = s.cache.wrench(u.f_feet, u.p_feet, u.f_ext, u.t_ext)
        xs = x.tolist()
        c0, c1, c2 = xs[0], xs[1], xs[2]
        T = (M[0] - (c1 * F[2] - c2 * F[1]) + t_ext[0], M[1] - (c2 * F[0] - c0 * F[2]) + t_ext[1],
             M[2] - (c0 * F[1] - c1 * F[0]) + t_ext[2])
        return np.array(self._kernel.derivative_of_floats(xs, F_total, T))


class _WrenchMemo:
    """The feet's F = sum f_l and M = sum p_l x f_l (about the world origin), F plus the
    external force, and the external torque, as floats, remembered for the arrays last
    given: between force-distributor samples they are held, so the torque about the moving
    c.o.g. is T = M - c x F + t_ext, cheap per stage. A memo of a pure function, not
    simulation state."""

    __slots__ = ("inputs", "value")

    def __init__(self):
        self.inputs = (None,) * 4

    def wrench(self, f, p, f_ext, t_ext):
        last = self.inputs
        if f is not last[0] or p is not last[1] or f_ext is not last[2] or t_ext is not last[3]:
            F, M = wrench_from_feet(f, p, _ORIGIN)
            F, M = F.tolist(), M.tolist()
            fe, te = np.asarray(f_ext, dtype=float).tolist(), np.asarray(t_ext, dtype=float).tolist()
            self.value = (F, M, (F[0] + fe[0], F[1] + fe[1], F[2] + fe[2]), te)
            self.inputs = (f, p, f_ext, t_ext)
        return self.value
