"""Compiled kernels of the body plant (§4) and the ground's reaction (§6, eq. 9): the
per-step arithmetic of body.RigidBody and ground.Contact, where numpy's and Python's
per-call costs on 3-vectors would dominate.

Each is the plain-Python function that is the formula's one home, compiled
(:func:`rigid_body.derivative_into`, :func:`rigid_body.feet_wrench_into`,
:func:`terrain.ground_reaction_into`, :func:`rigid_body.rotmat_floats`), so the compiled answers are the same floats. The signatures are explicit (read-only inputs of any layout,
contiguous outputs the caller allocates): each kernel compiles once, whatever arrays a
diagram wires in, and arguments of other types raise TypeError.
"""
from __future__ import annotations

import math

from numba import types

from gaitflow.blocks.kernels import rigid_body, terrain
from gaitflow.blocks.kernels.jit import njit

_IN1 = types.Array(types.float64, 1, "A", readonly=True)
_IN2 = types.Array(types.float64, 2, "A", readonly=True)
_FLAGS = types.Array(types.boolean, 1, "A", readonly=True)
_OUT1 = types.Array(types.float64, 1, "C")
_OUT2 = types.Array(types.float64, 2, "C")

#: body_derivative(x, wrench, constants, out): the rigid body's x_dot (13) into out.
body_derivative = njit(rigid_body.derivative_into, signature_or_function=types.void(_IN1, _IN1, _IN1, _OUT1))

#: feet_wrench(f, p, c, out) -> bool: the feet's force and torque about c into out[0:6].
feet_wrench = njit(rigid_body.feet_wrench_into, signature_or_function=types.boolean(_IN2, _IN2, _IN1, _OUT1))

#: ground_reaction_into(f_cmd, normal, mu, down, f_out, slip_out) -> bool: eq. 9 for the legs down.
ground_reaction_into = njit(terrain.ground_reaction_into, signature_or_function=types.boolean(
    _IN2, _IN2, _IN1, _FLAGS, _OUT2, types.Array(types.boolean, 1, "C")))

_rotmat = njit(rigid_body.rotmat_floats)


@njit(signature_or_function=types.boolean(_IN1, _OUT2))
def body_readout(x, out):
    """The body plant's outputs from its state x into out (7, 3): c, c_dot, (roll, pitch,
    yaw) (Z-Y-X), omega, then R (body -> world) of the quaternion x[3:7] in rows 4-6. False
    at gimbal lock (|pitch| = pi/2: row 2 not written; the caller takes
    rigid_body.rotmat_to_rpy's convention)."""
    out[0, 0], out[0, 1], out[0, 2] = x[0], x[1], x[2]
    out[1, 0], out[1, 1], out[1, 2] = x[7], x[8], x[9]
    out[3, 0], out[3, 1], out[3, 2] = x[10], x[11], x[12]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rotmat(x[3], x[4], x[5], x[6])
    out[4, 0], out[4, 1], out[4, 2] = r00, r01, r02
    out[5, 0], out[5, 1], out[5, 2] = r10, r11, r12
    out[6, 0], out[6, 1], out[6, 2] = r20, r21, r22
    if abs(r20) >= rigid_body.GIMBAL_LOCK:
        return False
    out[2, 0], out[2, 1], out[2, 2] = math.atan2(r21, r22), math.asin(-r20), math.atan2(r10, r00)
    return True
