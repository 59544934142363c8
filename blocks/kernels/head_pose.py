"""The head, neck and tail placed on the body (paper §8; kinematics.HeadNeckTail): the
block's output arithmetic as one plain function, its one home, and compiled (the same
floats: a few dozen products on 3-vectors, where Python's per-operation cost dominates).

Optional (:func:`.jit.optional`): a cold run uses the plain function while the warm-up
child compiles this one for the runs after it.
"""
from __future__ import annotations

import math

from numba import types

from gaitflow.blocks.kernels.jit import njit

#: Entries of ``out`` (26): angles (5), eyes (3), gaze (3), points (5 x 3: neck base, head
#: joint, nose, tail base, tail tip).
SIZE = 26


def head_pose_into(shape, R, c, look_yaw, noise, hp, t, out) -> None:
    """The block's outputs into ``out`` (:data:`SIZE`): shape is HeadNeckTail's constants
    (neck base, head joint and tail base in the body frame, the head's length and the eyes'
    distance along it, the tail's length, cos and sin of its pitch, the tail's angular
    frequency and amplitude, the head's yaw limit, the neck's and the tail's pitch); R, c
    the body; the head's yaw is look_yaw + noise within the limit, its elevation hp; the
    tail wags at time t. A point q of the body is c + R q."""
    n0, n1, n2, p0, p1, p2, b0, b1, b2 = shape[0], shape[1], shape[2], shape[3], shape[4], shape[5], \
        shape[6], shape[7], shape[8]
    head_l, eye_l, tail_l, ctp, stp = shape[9], shape[10], shape[11], shape[12], shape[13]
    w_tail, amp, lim, neck_pitch, tail_pitch = shape[14], shape[15], shape[16], shape[17], shape[18]
    r00, r01, r02 = R[0][0], R[0][1], R[0][2]
    r10, r11, r12 = R[1][0], R[1][1], R[1][2]
    r20, r21, r22 = R[2][0], R[2][1], R[2][2]
    cx, cy, cz = c[0], c[1], c[2]
    hy = look_yaw + noise
    hy = -lim if hy < -lim else (lim if hy > lim else hy)
    ty = amp * math.sin(w_tail * t)
    chp = math.cos(hp)
    g0, g1, g2 = chp * math.cos(hy), chp * math.sin(hy), math.sin(hp)       # the gaze, body frame
    t0, t1, t2 = -ctp * math.cos(ty), -ctp * math.sin(ty), stp            # the tail, body frame
    x0, x1, x2 = p0 + head_l * g0, p1 + head_l * g1, p2 + head_l * g2     # the nose
    e0, e1, e2 = p0 + eye_l * g0, p1 + eye_l * g1, p2 + eye_l * g2        # the eyes
    q0, q1, q2 = b0 + tail_l * t0, b1 + tail_l * t1, b2 + tail_l * t2     # the tail's tip
    out[0], out[1], out[2], out[3], out[4] = neck_pitch, hy, hp, ty, tail_pitch
    out[5] = cx + r00 * e0 + r01 * e1 + r02 * e2
    out[6] = cy + r10 * e0 + r11 * e1 + r12 * e2
    out[7] = cz + r20 * e0 + r21 * e1 + r22 * e2
    out[8] = r00 * g0 + r01 * g1 + r02 * g2
    out[9] = r10 * g0 + r11 * g1 + r12 * g2
    out[10] = r20 * g0 + r21 * g1 + r22 * g2
    k = 11
    for q0_, q1_, q2_ in ((n0, n1, n2), (p0, p1, p2), (x0, x1, x2), (b0, b1, b2), (q0, q1, q2)):
        out[k] = cx + r00 * q0_ + r01 * q1_ + r02 * q2_
        out[k + 1] = cy + r10 * q0_ + r11 * q1_ + r12 * q2_
        out[k + 2] = cz + r20 * q0_ + r21 * q1_ + r22 * q2_
        k += 3


#: pose(shape, R, c, look_yaw, noise, hp, t, out): head_pose_into compiled
pose = njit(head_pose_into, signature=(
    types.Array(types.float64, 1, "C", readonly=True), types.Array(types.float64, 2, "A", readonly=True),
    types.Array(types.float64, 1, "A", readonly=True), types.float64, types.float64, types.float64,
    types.float64, types.Array(types.float64, 1, "C")))
