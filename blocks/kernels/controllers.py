"""Ideal controllers of the dynamic controller (paper Section 4, Figure 3, eq. 3; docs/design.md §3).

Every controlled variable is given the closed loop of eq. (3)::

    s_i(s) / s_i^d(s) = 1 / (s^2/w^2 + 2 u s / w + 1),      u = 0.707, w = 3.14 rad/s by default.

* Double-integral plant (position-like variables: roll, pitch, yaw, height; Figure 3a):
  :func:`double_integral_accel` returns ``a = w^2 (s^d - s) - 2 u w s_dot`` (+ optional desired-rate
  and desired-acceleration feed-forward, both zero by default, which leaves eq. 3 exact). For angles the
  error ``s^d - s`` is wrapped to (-pi, pi].
* Single-integral plant (horizontal velocities v_x, v_y; Figure 3b): ``C(s) = w^2 / (s + 2 u w)``,
  a controller state z with ``z_dot = -2 u w z + w^2 (v^d - v)`` (:func:`single_integral_derivative`)
  and output ``a = z`` (:func:`single_integral_output`). Against an ideal integrator v_dot = a this is
  exactly eq. 3.
* :class:`BodyControlLaw` / :func:`body_control` combine the six sub-controllers and convert the
  accelerations into the required force and torque (eq. 2) for the force distributor:
  ``F^r = m (a - g_vec)`` (so F_z^r = m (a_z + 9.81), gravity compensation) and
  ``T^r = R (I_B alpha_B + omega_B x I_B omega_B)`` in WORLD axes about the c.o.g. (the frame that
  :func:`gaitflow.blocks.kernels.rigid_body.state_derivative` takes its torque in, and the frame of
  the force distributor's T = sum d_l x f_l).

Reference numbers for a unit step with u = 0.707, w = 3.14 (from eq. 3): overshoot 4.33 %, peak at
1.415 s, 2 % settling at 1.90 s (:func:`closed_loop_step_response`; the figures: :mod:`.step_response`).

Everything here is a pure function of its arguments; controller state (the two z's) lives with the
caller (the executor's context), and its derivative is returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gaitflow.blocks.kernels.jit import jitable
from gaitflow.blocks.kernels.rigid_body import GRAVITY, float_list, wrap_angle, wrap_float

_PI = math.pi

__all__ = [
    "U_DEFAULT",
    "W_DEFAULT",
    "AXES",
    "double_integral_accel",
    "single_integral_derivative",
    "single_integral_output",
    "closed_loop_step_response",
    "ControllerGains",
    "BodyControlOutput",
    "BodyControlLaw",
    "body_control",
]

U_DEFAULT = 0.707
W_DEFAULT = 3.14

#: Axis order of per-axis gains and of :attr:`BodyControlOutput.accel`.
AXES = ("vx", "vy", "height", "roll", "pitch", "yaw")

_COS_MIN = 1e-6  # guard for the Euler-rate map at pitch = +-pi/2 (a dog never gets there)


# ----------------------------------------------------------------------------------------------
# the two ideal controllers
# ----------------------------------------------------------------------------------------------

def double_integral_accel(s_d, s, s_dot, u=U_DEFAULT, w=W_DEFAULT, a_d=0.0, s_d_dot=0.0,
                          angle: bool = False):
    """Ideal controller for a double-integral plant (Figure 3a).

    ``a = w^2 e - 2 u w (s_dot - s_d_dot) + a_d`` with ``e = s^d - s`` (wrapped to (-pi, pi] when
    ``angle``, e.g. for yaw). With the default ``s_d_dot = a_d = 0`` the loop s_ddot = a is exactly
    eq. (3). Works elementwise on floats or numpy arrays. Units: those of s per s^2.
    """
    e = s_d - s
    if angle:
        e = wrap_angle(e)
    return w * w * e - 2.0 * u * w * (s_dot - s_d_dot) + a_d


def single_integral_derivative(z, v_d, v, u=U_DEFAULT, w=W_DEFAULT):
    """State derivative of C(s) = w^2 / (s + 2 u w) (Figure 3b): z_dot = -2 u w z + w^2 (v^d - v)."""
    return -2.0 * u * w * z + w * w * (v_d - v)


def single_integral_output(z):
    """Output (the commanded acceleration) of the single-integral controller: a = z."""
    return z


# ----------------------------------------------------------------------------------------------
# reference response of eq. (3)
# ----------------------------------------------------------------------------------------------

def closed_loop_step_response(t, u=U_DEFAULT, w=W_DEFAULT):
    """Analytic unit-step response of 1 / (s^2/w^2 + 2 u s/w + 1), for any u > 0 (t >= 0)."""
    t = np.asarray(t, dtype=float)
    if abs(u - 1.0) < 1e-9:
        return 1.0 - np.exp(-w * t) * (1.0 + w * t)
    if u < 1.0:
        r = math.sqrt(1.0 - u * u)
        wd = w * r
        return 1.0 - np.exp(-u * w * t) * (np.cos(wd * t) + (u / r) * np.sin(wd * t))
    r = math.sqrt(u * u - 1.0)
    p1, p2 = -w * (u - r), -w * (u + r)
    return 1.0 + (p2 * np.exp(p1 * t) - p1 * np.exp(p2 * t)) / (p1 - p2)


# ----------------------------------------------------------------------------------------------
# body controller
# ----------------------------------------------------------------------------------------------

def _per_axis(value, name: str) -> tuple:
    if isinstance(value, Mapping):
        unknown = set(value) - set(AXES)
        if unknown:
            raise ValueError(f"unknown controller axis {sorted(unknown)} in {name}; axes are {AXES}")
        default = W_DEFAULT if name == "w" else U_DEFAULT
        out = tuple(float(value.get(a, default)) for a in AXES)
    elif isinstance(value, (int, float)):
        out = (float(value),) * 6
    else:
        out = tuple(float(v) for v in value)
        if len(out) != 6:
            raise ValueError(f"{name} needs 6 per-axis values {AXES}, got {len(out)}")
    for a, v in zip(AXES, out):
        if not (v > 0.0 and math.isfinite(v)):
            raise ValueError(f"{name}[{a}] must be positive and finite, got {v}")
    return out


@dataclass(frozen=True)
class ControllerGains:
    """Damping ratio u and natural frequency w [rad/s] per axis, in the order of :data:`AXES`
    (vx, vy, height, roll, pitch, yaw). Build with :meth:`make` from a float (all axes), a 6-sequence,
    or a mapping axis -> value (missing axes take the defaults 0.707 / 3.14)."""

    u: tuple = (U_DEFAULT,) * 6
    w: tuple = (W_DEFAULT,) * 6

    @classmethod
    def make(cls, u=U_DEFAULT, w=W_DEFAULT) -> ControllerGains:
        return cls(_per_axis(u, "u"), _per_axis(w, "w"))


@dataclass(frozen=True)
class BodyControlOutput:
    """Result of one evaluation of the body controller.

    force_W : (3,) required force F^r on the body, world axes, gravity compensation included [N].
    torque_W : (3,) required torque T^r about the c.o.g., world axes [N m].
    z_dot : (2,) derivative of the single-integral controller states (z_x, z_y) [m/s^3].
    accel : (6,) commanded accelerations in :data:`AXES` order: a_x, a_y, a_z [m/s^2] (kinematic,
        without gravity), roll_ddot, pitch_ddot, yaw_ddot [rad/s^2].
    omega_dot_B : (3,) required angular acceleration in body axes [rad/s^2].
    """

    force_W: np.ndarray
    torque_W: np.ndarray
    z_dot: np.ndarray
    accel: np.ndarray
    omega_dot_B: np.ndarray


class BodyControlLaw:
    """The six decoupled ideal controllers of Section 4 and the conversion to F^r, T^r (eq. 2).

    Controlled variables (paper Section 4): the horizontal velocities v_x, v_y (single-integral
    controllers, states z_x, z_y in world axes), the height of the c.o.g. above the ground under it
    (double-integral), and roll, pitch, yaw (double-integral; errors wrapped to (-pi, pi]).

    Frames and conventions:

    * Desired horizontal velocity: ``velocity_frame="world"`` (default) takes (v_x^d, v_y^d) in world
      axes; ``"heading"`` takes them in the heading frame (x along the body's current heading, i.e.
      rotated by the measured yaw about world z, y to its left) and rotates them to world axes. The
      controller states z and the force are always in world axes.
    * Body state inputs: c, c_dot in world axes; rpy (Z-Y-X); omega_B in BODY axes (the rigid-body
      plant's state).
    * Attitude: the double-integral controllers give Euler accelerations theta_ddot; these are mapped
      exactly (not small-angle) to the body angular acceleration with the Euler-rate matrix,
      ``omega_B = E_B(theta) theta_dot`` => ``alpha_B = E_B theta_ddot + E_B_dot theta_dot``, where
      theta_dot is computed from omega_B with E_B^-1 (singular at pitch = +-pi/2; cos(pitch) is
      clamped to 1e-6 in magnitude there).
    * Torque: ``T^r_W = R (I_B alpha_B + omega_B x I_B omega_B)``, world axes about the c.o.g. The
      gyroscopic term is compensated by default (``compensate_gyroscopic=True``), which makes every
      attitude angle follow eq. (3) exactly when the required wrench is applied to the rigid body; with
      ``False`` the torque is the paper's T^r = I alpha (eq. 2), i.e. R I_B R^T alpha_W.
    * Force: ``F^r = m (a - gravity)``; with gravity (0, 0, -9.81), F_z^r = m (a_z + 9.81).
    * Height: s = c_z - ground_height, s_dot = c_z_dot - ground_rate (ground_rate = d/dt of the ground
      height under the moving body, 0 by default).
    """

    def __init__(self, mass: float, inertia_B, gains: ControllerGains | None = None,
                 gravity=GRAVITY, velocity_frame: str = "world", compensate_gyroscopic: bool = True):
        mass = float(mass)
        if not (mass > 0.0 and math.isfinite(mass)):
            raise ValueError(f"mass must be positive and finite, got {mass}")
        I = np.asarray(inertia_B, dtype=float)
        if I.shape != (3, 3):
            raise ValueError(f"inertia tensor must have shape (3, 3), got {I.shape}")
        if velocity_frame not in ("world", "heading"):
            raise ValueError(f"velocity_frame must be 'world' or 'heading', got {velocity_frame!r}")
        self.mass = mass
        self.inertia_B = I.copy()
        self.gains = gains if gains is not None else ControllerGains()
        self.gravity = np.asarray(gravity, dtype=float).reshape(3).copy()
        self.velocity_frame = velocity_frame
        self.compensate_gyroscopic = bool(compensate_gyroscopic)
        self._I = I.reshape(9).tolist()
        self._diagonal = not np.any(I - np.diag(np.diag(I)))
        self._g = self.gravity.tolist()
        gu, gw = self.gains.u, self.gains.w
        # z_dot = -2 u w z + w^2 (v^d - v) and a = w^2 e - 2 u w s_dot per axis, the products as
        # the expressions round them ((-2.0 * u) * w, w * w, (2.0 * u) * w)
        kz = (-2.0 * gu[0] * gw[0], gw[0] * gw[0], -2.0 * gu[1] * gw[1], gw[1] * gw[1])
        kd = tuple(v for k in (2, 3, 4, 5) for v in (gw[k] * gw[k], 2.0 * gu[k] * gw[k]))
        #: the constants of :func:`law_on_floats` (a tuple here, an array for the compiled law)
        self.constants = (*kz, *kd, *self._I, mass, *self._g)
        self.constants_array = np.array(self.constants)
        self.constants_array.setflags(write=False)

    def velocity_integrator_rate(self, v_d_xy, c_dot, yaw, z_xy):
        """dz/dt of the two single-integral controllers (eq. 1's C(s) = w^2 / (s + 2 u w)
        on v_x, v_y, world axes): the ``z_dot`` of :meth:`compute`, without the rest."""
        vdx, vdy = float_list(v_d_xy)
        vx, vy = float(c_dot[0]), float(c_dot[1])
        return self.z_rate(vdx, vdy, vx, vy, float(yaw), float(z_xy[0]), float(z_xy[1]))

    def z_rate(self, vdx, vdy, vx, vy, yaw, zx, zy):
        """:meth:`velocity_integrator_rate` on floats (yaw is read in the heading frame only)."""
        return z_rate_on_floats(self.constants, self.velocity_frame == "heading", vdx, vdy, vx, vy, yaw, zx, zy)

    def compute(self, **inputs) -> BodyControlOutput:
        """Required force and torque for the current body state, and the intermediate
        quantities, as arrays (the inputs are those of :meth:`evaluate`)."""
        force, torque, z_dot, accel, omega_dot = self.evaluate(**inputs)
        return BodyControlOutput(force_W=np.array(force), torque_W=np.array(torque), z_dot=np.array(z_dot),
                                 accel=np.array(accel), omega_dot_B=np.array(omega_dot))

    def wrench(self, **inputs) -> tuple[tuple, tuple]:
        """(F^r, T^r) as tuples of floats: :meth:`compute`'s force_W and torque_W without
        the arrays."""
        return self.evaluate(**inputs)[:2]

    def evaluate(self, *, v_d_xy, yaw_d, height_d, c, c_dot, rpy, omega_B, ground_height, z_xy,
                 roll_d: float = 0.0, pitch_d: float = 0.0, ground_rate: float = 0.0,
                 rpy_rate_d=None, rpy_acc_d=None):
        """Required force and torque for the current body state, as tuples of floats:
        (force_W, torque_W, z_dot, accel, omega_dot_B) of :class:`BodyControlOutput`.

        v_d_xy : (2,) desired horizontal velocity [m/s] (frame: ``velocity_frame``).
        yaw_d : desired heading [rad]; roll_d, pitch_d : desired roll and pitch [rad] (0 = level; pass
            the terrain pitch to follow a slope).
        height_d : desired height of the c.o.g. above the ground under it [m].
        c, c_dot : (3,) world position and velocity of the c.o.g.; rpy : (3,) roll, pitch, yaw;
        omega_B : (3,) body-frame angular velocity; ground_height : ground elevation under the c.o.g.
        z_xy : (2,) the single-integral controller states (world axes).
        rpy_rate_d, rpy_acc_d : optional (3,) desired Euler rates / accelerations (feed-forward; None =
            0, which keeps eq. 3 exact for a step).
        """
        vdx, vdy = float_list(v_d_xy)
        vx, vy, vz = float_list(c_dot)
        zx, zy = float_list(z_xy)
        fr, fp, fy = (0.0, 0.0, 0.0) if rpy_rate_d is None else float_list(rpy_rate_d)
        ar, ap, ay = (0.0, 0.0, 0.0) if rpy_acc_d is None else float_list(rpy_acc_d)
        return self.on_floats(vdx, vdy, float(yaw_d), float(height_d), float(c[2]), vx, vy, vz, *float_list(rpy),
                              *float_list(omega_B), float(ground_height), zx, zy, float(roll_d), float(pitch_d),
                              float(ground_rate), fr, fp, fy, ar, ap, ay)

    def on_floats(self, vdx, vdy, yaw_d, height_d, cz, vx, vy, vz, r, p, y, w0, w1, w2, ground_height, zx, zy,
                  roll_d, pitch_d, ground_rate, fr, fp, fy, ar, ap, ay_):
        """:meth:`evaluate` on its inputs as Python floats, one argument each (the block's
        path: no conversions), in the order of evaluate's arguments; rpy_rate_d is (fr, fp,
        fy), rpy_acc_d (ar, ap, ay_)."""
        v = law_on_floats(self.constants, *self.flags(), vdx, vdy, yaw_d, height_d, cz, vx, vy, vz, r, p, y,
                          w0, w1, w2, ground_height, zx, zy, roll_d, pitch_d, ground_rate, fr, fp, fy, ar, ap, ay_)
        return v[0:3], v[3:6], v[6:8], v[8:14], v[14:17]

    def flags(self) -> tuple[bool, bool, bool]:
        """The switches of :func:`law_on_floats`: velocities in the heading frame, a
        diagonal inertia, the gyroscopic term compensated."""
        return self.velocity_frame == "heading", self._diagonal, self.compensate_gyroscopic


@jitable
def z_rate_on_floats(k, heading, vdx, vdy, vx, vy, yaw, zx, zy):
    """dz/dt of the two velocity controllers (eq. 1's C(s) = w^2 / (s + 2 u w)); k:
    :attr:`BodyControlLaw.constants` (its first four: -2 u w and w^2 per axis); yaw is
    read in the heading frame only."""
    if heading:
        cy, sy = math.cos(yaw), math.sin(yaw)
        vdx, vdy = cy * vdx - sy * vdy, sy * vdx + cy * vdy
    return k[0] * zx + k[1] * (vdx - vx), k[2] * zy + k[3] * (vdy - vy)


@jitable
def law_on_floats(k, heading, diagonal, gyroscopic, vdx, vdy, yaw_d, height_d, cz, vx, vy, vz, r, p, y, w0, w1,
                  w2, ground_height, zx, zy, roll_d, pitch_d, ground_rate, fr, fp, fy, ar, ap, ay_):
    """The body control law of :class:`BodyControlLaw` on floats, its one home (plain Python
    here, compiled in kernels.body_control: the same floats): force_W (3), torque_W (3),
    z_dot (2), accel (6), omega_dot_B (3) in one tuple of 17. k:
    :attr:`BodyControlLaw.constants`; the switches: :meth:`BodyControlLaw.flags`."""
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)

    # --- horizontal velocities: single-integral controllers (world axes)
    zdx, zdy = z_rate_on_floats(k, heading, vdx, vdy, vx, vy, y, zx, zy)
    ax, ay = zx, zy

    # --- height, roll, pitch, yaw: double-integral controllers, a = w^2 e - 2 u w s_dot (gains
    # precomputed as (w * w, 2 u w): the same rounding as w * w * e - 2.0 * u * w * s_dot)
    kh, dh, k3, d3, k4, d4, k5, d5 = k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11]
    az = kh * (height_d - (cz - ground_height)) - dh * (vz - ground_rate)

    # --- attitude: Euler rates from omega_B, then double-integral controllers
    cpg = cp if abs(cp) >= _COS_MIN else math.copysign(_COS_MIN, cp if cp != 0.0 else 1.0)
    yd = (sr * w1 + cr * w2) / cpg
    pd = cr * w1 - sr * w2
    rd = w0 + sp * yd
    er, ep, ey = roll_d - r, pitch_d - p, yaw_d - y
    if not (-_PI < er <= _PI):
        er = wrap_float(er)
    if not (-_PI < ep <= _PI):
        ep = wrap_float(ep)
    if not (-_PI < ey <= _PI):
        ey = wrap_float(ey)
    rdd = k3 * er - d3 * (rd - fr) + ar
    pdd = k4 * ep - d4 * (pd - fp) + ap
    ydd = k5 * ey - d5 * (yd - fy) + ay_

    # --- alpha_B = E_B theta_ddot + E_B_dot theta_dot
    a0 = rdd - sp * ydd - cp * pd * yd
    a1 = cr * pdd + sr * cp * ydd - sr * rd * pd + (cr * cp * rd - sr * sp * pd) * yd
    a2 = -sr * pdd + cr * cp * ydd - cr * rd * pd - (sr * cp * rd + cr * sp * pd) * yd

    # --- tau_B = I_B alpha_B (+ omega x I_B omega), T_W = R tau_B
    I00, I01, I02, I10, I11, I12 = k[12], k[13], k[14], k[15], k[16], k[17]
    I20, I21, I22 = k[18], k[19], k[20]
    if diagonal:      # the products with the zeros left out (the same sums: x + 0.0 = x)
        t0, t1, t2 = I00 * a0, I11 * a1, I22 * a2
        if gyroscopic:
            L0, L1, L2 = I00 * w0, I11 * w1, I22 * w2
            t0 += w1 * L2 - w2 * L1
            t1 += w2 * L0 - w0 * L2
            t2 += w0 * L1 - w1 * L0
    else:
        t0 = I00 * a0 + I01 * a1 + I02 * a2
        t1 = I10 * a0 + I11 * a1 + I12 * a2
        t2 = I20 * a0 + I21 * a1 + I22 * a2
        if gyroscopic:
            L0 = I00 * w0 + I01 * w1 + I02 * w2
            L1 = I10 * w0 + I11 * w1 + I12 * w2
            L2 = I20 * w0 + I21 * w1 + I22 * w2
            t0 += w1 * L2 - w2 * L1
            t1 += w2 * L0 - w0 * L2
            t2 += w0 * L1 - w1 * L0
    # R = Rz(y) Ry(p) Rx(r)
    T0 = cy * cp * t0 + (cy * sp * sr - sy * cr) * t1 + (cy * sp * cr + sy * sr) * t2
    T1 = sy * cp * t0 + (sy * sp * sr + cy * cr) * t1 + (sy * sp * cr - cy * sr) * t2
    T2 = -sp * t0 + cp * sr * t1 + cp * cr * t2

    m, g0, g1, g2 = k[21], k[22], k[23], k[24]
    return (m * (ax - g0), m * (ay - g1), m * (az - g2), T0, T1, T2, zdx, zdy,
            ax, ay, az, rdd, pdd, ydd, a0, a1, a2)


def body_control(*, v_d_xy, yaw_d, height_d, c, c_dot, rpy, omega_B, ground_height, mass,
                 inertia_B, z_xy=(0.0, 0.0), roll_d: float = 0.0, pitch_d: float = 0.0,
                 u=U_DEFAULT, w=W_DEFAULT, gravity=GRAVITY, velocity_frame: str = "world",
                 compensate_gyroscopic: bool = True, ground_rate: float = 0.0,
                 rpy_rate_d=None, rpy_acc_d=None) -> BodyControlOutput:
    """One-shot functional form of :class:`BodyControlLaw` (builds the controller each call; a block
    should build a :class:`BodyControlLaw` once). ``u`` and ``w`` are a float, a 6-sequence in
    :data:`AXES` order, or a mapping axis -> value."""
    ctl = BodyControlLaw(mass, inertia_B, ControllerGains.make(u, w), gravity=gravity,
                         velocity_frame=velocity_frame, compensate_gyroscopic=compensate_gyroscopic)
    return ctl.compute(v_d_xy=v_d_xy, yaw_d=yaw_d, height_d=height_d, c=c, c_dot=c_dot, rpy=rpy,
                       omega_B=omega_B, ground_height=ground_height, z_xy=z_xy, roll_d=roll_d,
                       pitch_d=pitch_d, ground_rate=ground_rate, rpy_rate_d=rpy_rate_d,
                       rpy_acc_d=rpy_acc_d)

