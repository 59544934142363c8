"""Rigid-body kernel: 6-DOF Newton-Euler dynamics of the animal's body.

Paper: Kokkevis, Metaxas & Badler (1995), Section 3 (body state s = {c, c_dot, theta, omega}, eq. 1)
and Section 4 (the body's dynamic plant: the net force F and torque T at the centre of gravity give
c_ddot and omega_dot, integrated numerically). This module is a pure numerical kernel with no
dependency on the rest of the framework; the body-plant block wraps it.

State vector ``x`` (shape (13,), float), indices in :data:`IDX_C`, :data:`IDX_Q`, :data:`IDX_V`,
:data:`IDX_W`::

    x[0:3]    c        world position of the c.o.g.                                    [m]
    x[3:7]    q        unit quaternion, body -> world, scalar first (w, x, y, z)       [-]
    x[7:10]   v        world-frame velocity of the c.o.g. (c_dot)                      [m/s]
    x[10:13]  omega_B  angular velocity of the body, expressed in the BODY frame       [rad/s]

Frames (docs/design.md §2): world x forward, y left, z up, gravity (0, 0, -9.81); the body frame sits
at the c.o.g. with the same axes when the animal stands level facing +x. ``R(q)`` maps body
coordinates to world coordinates: ``p_W = R p_B``, so ``omega_W = R omega_B``.

Equations (:func:`state_derivative`)::

    c_dot       = v
    q_dot       = 0.5 * q (x) (0, omega_B)                       (quaternion product; no Euler rates)
    v_dot       = F_W / m + g
    omega_B_dot = I_B^-1 (tau_B - omega_B x I_B omega_B),  tau_B = R^T T_W

``I_B`` is the full (symmetric, positive-definite) 3x3 inertia tensor about the c.o.g. in body axes;
off-diagonal products of inertia are allowed, and the gyroscopic term is included. The force input is
the world-frame net external force *excluding* gravity (gravity is added here from ``gravity``); the
torque input is the world-frame net torque about the c.o.g.

Orientation is exposed as roll, pitch, yaw with the Z-Y-X convention R = Rz(yaw) Ry(pitch) Rx(roll)
(:func:`rotmat_to_rpy`, :func:`rpy_to_quat`, ...). The plant integrates the quaternion, never the
Euler-angle rates, so there is no gimbal lock in the dynamics (only the roll/yaw read-out is
ill-defined at pitch = +-pi/2, where :func:`rotmat_to_rpy` sets roll to 0).

Quaternion drift: the derivative keeps |q| constant only to integration accuracy, and nothing in the
derivative or the integrator renormalises. A plant may apply :func:`normalize_quaternion_in_state`
*between* steps (after an accepted step, before the next one), never inside the derivative or between
the stages of a Runge-Kutta step. The derivative is written to be correct for a non-unit q anyway: the
rotation matrix uses the 2/|q|^2 form, so the torque transform stays a pure rotation.

Speed: the derivative is evaluated several times per step at 1 kHz. Its arithmetic has one
home, :func:`derivative_into`, written with plain indexing: on Python floats here (numpy's
per-call overhead is about 1 us per operation on 3-vectors), compiled on arrays for the body
plant (kernels.plant). :class:`RigidBodyDynamics` precomputes the inverse inertia;
:func:`state_derivative` takes the inertia per call and inverts it with scalar cofactors. Both
return a numpy array (the integrator needs one).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gaitflow.blocks.kernels.jit import jitable

__all__ = [
    "GRAVITY",
    "GIMBAL_LOCK",
    "STATE_SIZE",
    "IDX_C",
    "IDX_Q",
    "IDX_V",
    "IDX_W",
    "make_state",
    "state_derivative",
    "derivative_into",
    "RigidBodyDynamics",
    "wrench_from_feet",
    "feet_wrench_into",
    "normalize_quaternion_in_state",
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "quat_to_rotmat",
    "rotmat_floats",
    "rotmat_to_quat",
    "rotmat_to_rpy",
    "quat_to_rpy",
    "rpy_to_quat",
    "rpy_to_rotmat",
    "float_list",
    "wrap_angle",
    "omega_body_to_world",
    "omega_world_to_body",
    "euler_rates_to_omega_body",
    "omega_body_to_euler_rates",
    "euler_accel_to_omega_dot_body",
    "linear_momentum",
    "angular_momentum_world",
    "rotational_kinetic_energy",
]

GRAVITY = (0.0, 0.0, -9.81)
STATE_SIZE = 13
IDX_C = slice(0, 3)
IDX_Q = slice(3, 7)
IDX_V = slice(7, 10)
IDX_W = slice(10, 13)

_TWO_PI = 2.0 * math.pi
_PI = math.pi
#: |sin(pitch)| = |R[2, 0]| from which the pitch is +-pi/2 (gimbal lock, :func:`rotmat_to_rpy`).
GIMBAL_LOCK = 1.0 - 1e-12


# ----------------------------------------------------------------------------------------------
# small scalar helpers
# ----------------------------------------------------------------------------------------------

def float_list(v) -> list:
    """A flat list of Python floats from a numpy array, list or tuple (fast path for ndarrays)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(a) for a in v]


def _mat9(m) -> list:
    """Row-major 9 floats from a 3x3 array-like."""
    try:
        m = m.tolist()
    except AttributeError:
        pass
    if len(m) == 9:
        return [float(a) for a in m]
    (a, b, c), (d, e, f), (g, h, i) = m
    return [float(a), float(b), float(c), float(d), float(e), float(f), float(g), float(h), float(i)]


def _inv9(m: Sequence[float]) -> list:
    """Inverse of a row-major 3x3 given as 9 floats (cofactors; no checks in the hot path)."""
    a, b, c, d, e, f, g, h, i = m
    A = e * i - f * h
    B = f * g - d * i
    C = d * h - e * g
    det = a * A + b * B + c * C
    r = 1.0 / det
    return [A * r, (c * h - b * i) * r, (b * f - c * e) * r,
            B * r, (a * i - c * g) * r, (c * d - a * f) * r,
            C * r, (b * g - a * h) * r, (a * e - b * d) * r]


def _check_inertia(inertia_B) -> np.ndarray:
    I = np.asarray(inertia_B, dtype=float)
    if I.shape != (3, 3):
        raise ValueError(f"inertia tensor must have shape (3, 3), got {I.shape}")
    if not np.allclose(I, I.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(I).max()))):
        raise ValueError("inertia tensor must be symmetric")
    eig = np.linalg.eigvalsh(I)
    if eig.min() <= 0.0:
        raise ValueError(f"inertia tensor must be positive definite (eigenvalues {eig})")
    # principal moments must satisfy the triangle inequality for a physical body
    e0, e1, e2 = np.sort(eig)
    if e0 + e1 < e2 * (1.0 - 1e-9):
        raise ValueError(f"inertia tensor violates the triangle inequality (principal moments {eig})")
    return I


# ----------------------------------------------------------------------------------------------
# the derivative
# ----------------------------------------------------------------------------------------------

def derivative_into(x, wrench, k, out) -> None:
    """The rigid body's x_dot into ``out`` (13): the one home of the Newton-Euler arithmetic.

    x: the state (13); wrench: 12 numbers, world axes: the feet's force F and moment M about
    the world origin (:func:`feet_wrench_into` at c = 0), an external force f_e at the c.o.g.
    and an external torque t_e: the body feels F + f_e (gravity added here) and the torque
    T = M - c x F + t_e about its c.o.g. (so a force and a torque about the c.o.g. are f_e
    and t_e with F = M = 0); k: :attr:`RigidBodyDynamics.constants` (1/m, I and I^-1
    row-major, g). Plain indexing only, so it runs on lists in Python and compiled on arrays
    (kernels.plant).
    """
    c0, c1, c2 = x[0], x[1], x[2]
    qw, qx, qy, qz = x[3], x[4], x[5], x[6]
    wx, wy, wz = x[10], x[11], x[12]
    F0, F1, F2 = wrench[0], wrench[1], wrench[2]
    t0 = wrench[3] - (c1 * F2 - c2 * F1) + wrench[9]
    t1 = wrench[4] - (c2 * F0 - c0 * F2) + wrench[10]
    t2 = wrench[5] - (c0 * F1 - c1 * F0) + wrench[11]
    # R(q), valid for non-unit q (s = 2/|q|^2)
    s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    xx = qx * qx * s
    yy = qy * qy * s
    zz = qz * qz * s
    xy = qx * qy * s
    xz = qx * qz * s
    yz = qy * qz * s
    wxs = qw * qx * s
    wys = qw * qy * s
    wzs = qw * qz * s
    # tau_B = R^T t_W   (columns of R dotted with t)
    b0 = (1.0 - yy - zz) * t0 + (xy + wzs) * t1 + (xz - wys) * t2
    b1 = (xy - wzs) * t0 + (1.0 - xx - zz) * t1 + (yz + wxs) * t2
    b2 = (xz + wys) * t0 + (yz - wxs) * t1 + (1.0 - xx - yy) * t2
    # L_B = I omega_B
    L0 = k[1] * wx + k[2] * wy + k[3] * wz
    L1 = k[4] * wx + k[5] * wy + k[6] * wz
    L2 = k[7] * wx + k[8] * wy + k[9] * wz
    # rhs = tau_B - omega x L
    r0 = b0 - (wy * L2 - wz * L1)
    r1 = b1 - (wz * L0 - wx * L2)
    r2 = b2 - (wx * L1 - wy * L0)
    inv_m = k[0]
    out[0] = x[7]
    out[1] = x[8]
    out[2] = x[9]
    out[3] = -0.5 * (qx * wx + qy * wy + qz * wz)
    out[4] = 0.5 * (qw * wx + qy * wz - qz * wy)
    out[5] = 0.5 * (qw * wy + qz * wx - qx * wz)
    out[6] = 0.5 * (qw * wz + qx * wy - qy * wx)
    out[7] = (F0 + wrench[6]) * inv_m + k[19]
    out[8] = (F1 + wrench[7]) * inv_m + k[20]
    out[9] = (F2 + wrench[8]) * inv_m + k[21]
    out[10] = k[10] * r0 + k[11] * r1 + k[12] * r2
    out[11] = k[13] * r0 + k[14] * r1 + k[15] * r2
    out[12] = k[16] * r0 + k[17] * r1 + k[18] * r2


def _constants(mass: float, I9: list, gravity) -> list:
    """1/m, I (9), I^-1 (9), g (3): the constants of :func:`derivative_into`."""
    return [1.0 / float(mass), *I9, *_inv9(I9), *float_list(gravity)]


def _derivative(x, force_W, torque_W_about_cog, k: list, out) -> np.ndarray:
    """:func:`derivative_into` for a force and a torque about the c.o.g. (in ``out`` if given)."""
    d = [0.0] * STATE_SIZE
    derivative_into(float_list(x), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *float_list(force_W),
                                    *float_list(torque_W_about_cog)], k, d)
    if out is None:
        return np.array(d)
    out[:] = d
    return out


def state_derivative(x, force_W, torque_W_about_cog, mass, inertia_B, gravity=GRAVITY,
                     out: np.ndarray | None = None) -> np.ndarray:
    """x_dot (13,) of the rigid body (Newton-Euler; see the module docstring for layout and frames).

    Parameters
    ----------
    x : (13,) state [c_W, q (w,x,y,z body->world), v_W, omega_B].
    force_W : (3,) net external force on the body in world axes, gravity excluded [N].
    torque_W_about_cog : (3,) net external torque about the c.o.g. in world axes [N m].
    mass : body mass [kg].
    inertia_B : (3, 3) full inertia tensor about the c.o.g. in body axes [kg m^2] (not validated here;
        use :class:`RigidBodyDynamics` for validation and a precomputed inverse).
    gravity : (3,) gravitational acceleration in world axes [m/s^2], default (0, 0, -9.81).
    out : optional (13,) float array to write into (avoids an allocation).
    """
    return _derivative(x, force_W, torque_W_about_cog, _constants(mass, _mat9(inertia_B), gravity), out)


class RigidBodyDynamics:
    """A rigid body with fixed mass and body-frame inertia (validated once, inverse precomputed).

    ``derivative(x, force_W, torque_W)`` is :func:`state_derivative` for this body, faster because
    nothing is converted or inverted per call.
    """

    __slots__ = ("mass", "inertia_B", "gravity", "constants", "_k")

    def __init__(self, mass: float, inertia_B, gravity=GRAVITY):
        mass = float(mass)
        if not (mass > 0.0 and math.isfinite(mass)):
            raise ValueError(f"mass must be positive and finite, got {mass}")
        I = _check_inertia(inertia_B)
        self.mass = mass
        self.inertia_B = I.copy()
        self.gravity = np.asarray(gravity, dtype=float).reshape(3).copy()
        self._k = [1.0 / mass, *I.reshape(9).tolist(), *np.linalg.inv(I).reshape(9).tolist(), *self.gravity.tolist()]
        #: 1/m, I (9), I^-1 (9), g (3), read-only: the constants of :func:`derivative_into`.
        self.constants = np.array(self._k)
        self.constants.setflags(write=False)

    def derivative(self, x, force_W, torque_W_about_cog, out: np.ndarray | None = None) -> np.ndarray:
        """x_dot (13,) for state x under the world force (no gravity) and world torque about the c.o.g."""
        return _derivative(x, force_W, torque_W_about_cog, self._k, out)

    def derivative_list(self, x, force_W, torque_W_about_cog) -> list:
        """The derivative as a list of 13 floats (for callers that assemble their own arrays)."""
        return _derivative(x, force_W, torque_W_about_cog, self._k, None).tolist()


def make_state(c=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0),
               omega_B=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Assemble a (13,) state [c_W, q, v_W, omega_B] (q is normalised here, once)."""
    x = np.empty(STATE_SIZE)
    x[IDX_C] = c
    x[IDX_Q] = quat_normalize(q)
    x[IDX_V] = v
    x[IDX_W] = omega_B
    return x


def normalize_quaternion_in_state(x, inplace: bool = False) -> np.ndarray:
    """Return x with its quaternion x[3:7] scaled to unit norm (copy unless ``inplace``).

    Drift correction is allowed only between integration steps (after an accepted step, before the
    next one), e.g. by the body plant's post-step hook; never inside the derivative or between the
    stages of one Runge-Kutta step. The sign of q is left as is (q and -q are the same rotation).
    """
    y = x if inplace else np.array(x, dtype=float)
    qw, qx, qy, qz = y[3:7].tolist()
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if n == 0.0 or not math.isfinite(n):
        raise ValueError(f"cannot normalise quaternion {y[3:7]}")
    y[3:7] = (qw / n, qx / n, qy / n, qz / n)
    return y


# ----------------------------------------------------------------------------------------------
# wrench from leg forces
# ----------------------------------------------------------------------------------------------

def wrench_from_feet(f_feet_W, p_feet_W, c_W):
    """Net force and torque about the c.o.g. from per-leg contact forces (docs/design.md §2).

    f_feet_W : (n, 3) f_l, the force the ground exerts on the body through leg l, world axes [N].
    p_feet_W : (n, 3) world positions of the leg tips [m].
    c_W : (3,) world position of the c.o.g. [m].

    Returns ``(F_W, T_W)``, each (3,): F = sum_l f_l and T = sum_l d_l x f_l with d_l = p_l - c
    (the lever arm runs from the c.o.g. to the tip of leg l; the paper prints F_l x d_l, the same
    torque with the opposite sign convention). Gravity is not included (the plant adds it).
    """
    fs = np.asarray(f_feet_W, dtype=float).reshape(-1, 3).tolist()
    ps = np.asarray(p_feet_W, dtype=float).reshape(-1, 3).tolist()
    out = [0.0] * 6
    if not feet_wrench_into(fs, ps, float_list(c_W), out):
        raise ValueError(f"{len(fs)} forces but {len(ps)} foot positions")
    return np.array(out[0:3]), np.array(out[3:6])


def feet_wrench_into(f, p, c, out) -> bool:
    """:func:`wrench_from_feet` into ``out``: F into out[0:3], T about c into out[3:6]; False
    (nothing written) unless f and p have as many rows. The one home of the sum; plain
    indexing only, so it runs on lists in Python and compiled on arrays (kernels.plant)."""
    n = len(f)
    if len(p) != n:
        return False
    cx, cy, cz = c[0], c[1], c[2]
    F0 = F1 = F2 = T0 = T1 = T2 = 0.0
    for k in range(n):
        f0, f1, f2 = f[k][0], f[k][1], f[k][2]
        d0 = p[k][0] - cx
        d1 = p[k][1] - cy
        d2 = p[k][2] - cz
        F0 += f0
        F1 += f1
        F2 += f2
        T0 += d1 * f2 - d2 * f1
        T1 += d2 * f0 - d0 * f2
        T2 += d0 * f1 - d1 * f0
    out[0], out[1], out[2], out[3], out[4], out[5] = F0, F1, F2, T0, T1, T2
    return True


# ----------------------------------------------------------------------------------------------
# quaternions and rotations
# ----------------------------------------------------------------------------------------------

def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product p (x) q of scalar-first quaternions; R(p (x) q) = R(p) R(q)."""
    pw, px, py, pz = float_list(p)
    qw, qx, qy, qz = float_list(q)
    return np.array((
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    ))


def quat_conjugate(q) -> np.ndarray:
    """(w, -x, -y, -z): the inverse rotation of a unit quaternion."""
    qw, qx, qy, qz = float_list(q)
    return np.array((qw, -qx, -qy, -qz))


def quat_normalize(q) -> np.ndarray:
    """q / |q| (raises ValueError for a zero or non-finite quaternion)."""
    qw, qx, qy, qz = float_list(q)
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if n == 0.0 or not math.isfinite(n):
        raise ValueError(f"cannot normalise quaternion {q}")
    return np.array((qw / n, qx / n, qy / n, qz / n))


def quat_to_rotmat(q) -> np.ndarray:
    """3x3 rotation matrix R (body -> world) of quaternion q (w, x, y, z).

    Uses the 2/|q|^2 form, so a slightly non-unit q still gives an orthogonal matrix.
    """
    return np.array(rotmat_floats(*float_list(q))).reshape(3, 3)


def rotmat_floats(qw: float, qx: float, qy: float, qz: float) -> tuple:
    """The nine entries of :func:`quat_to_rotmat`, row by row, as Python floats."""
    s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    xx, yy, zz = qx * qx * s, qy * qy * s, qz * qz * s
    xy, xz, yz = qx * qy * s, qx * qz * s, qy * qz * s
    wx, wy, wz = qw * qx * s, qw * qy * s, qw * qz * s
    return (1.0 - yy - zz, xy - wz, xz + wy,
            xy + wz, 1.0 - xx - zz, yz - wx,
            xz - wy, yz + wx, 1.0 - xx - yy)


def rotmat_to_quat(R) -> np.ndarray:
    """Unit quaternion (w >= 0) of a rotation matrix (Shepperd's method, robust for all angles)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = ((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = ((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = ((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)
    q = quat_normalize(q)
    return -q if q[0] < 0.0 else q


def rotmat_to_rpy(R) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll) (Z-Y-X).

    roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2]. At gimbal lock (|pitch| = pi/2) only roll +- yaw
    is defined; roll is then set to 0 and the rotation is put in yaw.
    """
    (r00, r01, _r02), (r10, r11, _r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    sp = -r20
    if sp >= GIMBAL_LOCK or sp <= -GIMBAL_LOCK:
        pitch = math.copysign(_PI / 2.0, sp)
        roll = 0.0
        yaw = math.atan2(-r01, r11)
    else:
        pitch = math.asin(sp)
        roll = math.atan2(r21, r22)
        yaw = math.atan2(r10, r00)
    return wrap_angle(roll), pitch, wrap_angle(yaw)


def quat_to_rpy(q) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of quaternion q (Z-Y-X; see :func:`rotmat_to_rpy`)."""
    return rotmat_to_rpy(quat_to_rotmat(q))


def rpy_to_quat(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Unit quaternion of R = Rz(yaw) Ry(pitch) Rx(roll), i.e. q = q_z(yaw) (x) q_y(pitch) (x) q_x(roll)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array((
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    ))


def rpy_to_rotmat(roll, pitch, yaw) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): (3, 3) for three angles, (..., 3, 3) for arrays of
    angles of one shape (a recorded ``rpy`` of shape (k, 3) is ``rpy_to_rotmat(*rpy.T)``)."""
    r, p, y = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (roll, pitch, yaw)))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    R = np.empty(r.shape + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


@jitable
def wrap_float(a: float) -> float:
    """:func:`wrap_angle` of a float outside (-pi, pi] (also in compiled kernels)."""
    r = _PI - ((_PI - a) % _TWO_PI)
    return r + _TWO_PI if r <= -_PI else r


def wrap_angle(a):
    """Wrap an angle (a number or an array) to (-pi, pi]: pi -> pi, -pi -> pi, 3 pi -> pi.
    The one angle wrap of the package: errors of heading and attitude, bearings, yaw commands."""
    if isinstance(a, (float, int, np.number)):
        a = float(a)
        if -_PI < a <= _PI:
            return a                 # exact for angles already in range (no rounding of small ones)
        return wrap_float(a)
    a = np.asarray(a, dtype=float)
    r = _PI - np.mod(_PI - a, _TWO_PI)
    r = np.where(r <= -_PI, r + _TWO_PI, r)
    return np.where((a > -_PI) & (a <= _PI), a, r)


def omega_body_to_world(q, omega_B) -> np.ndarray:
    """omega_W = R(q) omega_B."""
    return quat_to_rotmat(q) @ np.asarray(omega_B, dtype=float)


def omega_world_to_body(q, omega_W) -> np.ndarray:
    """omega_B = R(q)^T omega_W."""
    return quat_to_rotmat(q).T @ np.asarray(omega_W, dtype=float)


# ----------------------------------------------------------------------------------------------
# Euler (roll-pitch-yaw) rates <-> angular velocity, Z-Y-X
# ----------------------------------------------------------------------------------------------
#
# omega_B = E_B(roll, pitch) [roll_dot, pitch_dot, yaw_dot]^T with
#     E_B = [[1,  0,        -sin p       ],
#            [0,  cos r,     sin r cos p ],
#            [0, -sin r,     cos r cos p ]]
# (singular at cos p = 0). These are kinematic maps for the controller; the plant never integrates
# Euler rates.

def euler_rates_to_omega_body(rpy, rpy_dot) -> np.ndarray:
    """omega_B from (roll, pitch, yaw) and their time derivatives (Z-Y-X)."""
    r, p, _y = float_list(rpy)
    rd, pd, yd = float_list(rpy_dot)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    return np.array((rd - sp * yd, cr * pd + sr * cp * yd, -sr * pd + cr * cp * yd))


def omega_body_to_euler_rates(rpy, omega_B) -> np.ndarray:
    """(roll_dot, pitch_dot, yaw_dot) from the body angular velocity; singular at pitch = +-pi/2."""
    r, p, _y = float_list(rpy)
    w0, w1, w2 = float_list(omega_B)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    yd = (sr * w1 + cr * w2) / cp
    return np.array((w0 + sp * yd, cr * w1 - sr * w2, yd))


def euler_accel_to_omega_dot_body(rpy, rpy_dot, rpy_ddot) -> np.ndarray:
    """omega_B_dot = E_B theta_ddot + E_B_dot theta_dot (exact, not small-angle)."""
    r, p, _y = float_list(rpy)
    rd, pd, yd = float_list(rpy_dot)
    rdd, pdd, ydd = float_list(rpy_ddot)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    return np.array((
        rdd - sp * ydd - cp * pd * yd,
        cr * pdd + sr * cp * ydd - sr * rd * pd + (cr * cp * rd - sr * sp * pd) * yd,
        -sr * pdd + cr * cp * ydd - cr * rd * pd - (sr * cp * rd + cr * sp * pd) * yd,
    ))


# ----------------------------------------------------------------------------------------------
# invariants (for tests and diagnostics)
# ----------------------------------------------------------------------------------------------

def linear_momentum(x, mass) -> np.ndarray:
    """m v (world) [kg m/s]."""
    return float(mass) * np.asarray(x[IDX_V], dtype=float)


def angular_momentum_world(x, inertia_B) -> np.ndarray:
    """Angular momentum about the c.o.g. in world axes, R I_B omega_B [kg m^2/s]."""
    return quat_to_rotmat(x[IDX_Q]) @ (np.asarray(inertia_B, dtype=float) @ np.asarray(x[IDX_W]))


def rotational_kinetic_energy(x, inertia_B) -> float:
    """0.5 omega_B^T I_B omega_B [J]."""
    w = np.asarray(x[IDX_W], dtype=float)
    return 0.5 * float(w @ np.asarray(inertia_B, dtype=float) @ w)
