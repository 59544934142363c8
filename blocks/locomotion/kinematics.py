"""The kinematic parts of the animal (paper §2, §7, §8): legs, head, neck and tail.

The body is the only dynamic part. A leg's joint angles are set kinematically from
where its foot is (§7: "the gait controller is responsible for kinematically setting
the angles of its ankle and paw joints so that their motion looks as natural as
possible"), and the head, neck and tail move kinematically too (§8: "a periodic
kinematic motion of the animal's tail and a random lateral motion of the head";
"a motion of the head so that the dog is always looking in the direction of the ball").

Leg model (§2, Figure 1). Each leg hangs from its hip (``hip`` of the creature file, in
the body frame). The hip has two rotations: first ``hip_roll`` about the body x axis,
which tilts the leg's plane sideways, then ``hip_pitch`` about the leg plane's lateral
axis. The leg's segments (2 for a front leg, 3 for a hind leg) all lie in that plane,
joined by the middle joint (``ankle``; the creature file calls its limits ``knee``) and,
on 3-segment legs, the ``paw`` joint. Sign conventions, all in radians:

* ``hip_roll`` > 0 abducts: it moves the foot away from the body's midline (to +y for a
  left leg, hip y >= 0; to -y for a right leg). So one pair of limits fits both sides.
* ``hip_pitch``, ``ankle``, ``paw``: every pitch-plane joint turns the same way, so the
  absolute angle of segment k (from the leg plane's "straight down", positive when the
  segment points forward, +x) is the sum of the joint angles up to it:
  ``a1 = hip_pitch``, ``a2 = a1 + ankle``, ``a3 = a2 + paw``. ``hip_pitch`` > 0 swings
  the leg forward; 0 is the leg hanging straight down in its plane. ``ankle`` > 0 turns
  the lower segment forward relative to the upper one, i.e. the joint points backward:
  a leg with ``bend: back`` (the dog's front legs) has ankle >= 0, a leg with
  ``bend: forward`` (the hind legs' stifle) ankle <= 0 — the creature file's knee limits
  ([0, 2.6] and [-2.6, 0] for the dog) say the same.

Leg plane frame (body coordinates), for phi = hip_roll (left leg) or -hip_roll (right):
down axis w = (0, sin phi, -cos phi); a segment at absolute angle a points along
sin(a) e_x + cos(a) w.

Sprawled legs (``bend: outward`` or ``inward``: a spider's, an insect's). The first hip
rotation is ``hip_yaw`` psi about the body z axis (> 0 swings the foot forward), which
turns the leg's plane: the vertical plane through the hip holding the body z axis and
the outward axis u = (sin psi, +-cos psi, 0) (+ for a left leg, away from the midline).
In it, a segment at absolute angle a points along sin(a) u - cos(a) e_z: 0 straight down,
pi/2 straight out, more than pi/2 up and out; ``hip_pitch`` is the first segment's angle,
each joint below adds to it as above. An outward leg's knee points up and away from the
body (its knee angle <= 0), an inward leg's down and in (>= 0). Any leg has 2 to 4
segments (4: a robot spider's coxa, femur, tibia, tarsus); the joints below the hip are
``knee``, ``ankle`` (4 segments only) and ``paw`` (above the last segment).
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels import head_pose, jit
from gaitflow.blocks.kernels.head_pose import SIZE
from gaitflow.blocks.kernels.leg_kinematics import N_CONSTANTS, solve_legs
from gaitflow.blocks.locomotion.creature import Creature, parse_creature

_F8 = np.dtype(float)

_CREATURE = Param("creature", "any", doc="the creature: the plain mapping of a creature file (see blocks.creature)")


def load_creature(value) -> Creature:
    """parse_creature for a block parameter: its errors become ParamErrors."""
    try:
        return parse_creature(value)
    except GaitflowError as exc:
        raise ParamError(f"parameter 'creature': {exc.message}", exc.hint) from None
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        raise ParamError(f"parameter 'creature': {exc}") from None


@register("kinematics.LegKinematics", aliases=("gait.LegKinematics",))
class LegKinematics(Block):
    """Inverse kinematics of every leg (§2, §7): joint angles and joint positions.

    The angles put each leg's tip on its foot point, within the joint limits.

    Per leg, in the body frame with d = R^T (p_foot - c) - hip:

    1. the leg's plane. ``bend: back|forward``: hip_roll from the foot's sideways angle,
       phi = atan2(d_y, -d_z) (clamped): the plane through the body x axis with the foot
       below the hip, in-plane axes e_x and w. ``bend: outward|inward`` (sprawled legs):
       hip_yaw from the foot's forward angle, psi = atan2(d_x, |d_y|) (> 0 forward,
       clamped): the plane through the body z axis and the foot, in-plane axes
       u = (sin psi, +-cos psi, 0) (away from the midline) and -e_z;
    2. the foot in the leg plane: X along the first axis, Z along the second (down); its
       distance D and angle beta = atan2(X, Z) from straight down;
    3. 3- and 4-segment legs: the last segment's angle follows the rule
       ``a_last = a_down + paw_tilt (beta - a_down)``, a_down being the world's vertical
       seen in the leg plane: paw_tilt = 0 keeps it vertical, 1 lines it up with the
       hip-foot line; 0.5 (default) tilts it half as far as the leg swings, the way a
       dog's hind metatarsus leans back at push-off and forward at set-down. A sprawled
       leg's last segment (a spider's tarsus) stays vertical (tilt 0: its swing is the
       hip's yaw, not a pitch). When that would leave the last joint out of reach of the
       upper segments, a_last turns toward beta just enough to reach it (so every foot a
       straightened leg reaches is reached);
    4. the upper segments from the hip to that joint (the tip itself on 2-segment legs),
       the bend on the side ``bend`` says: two segments by the law of cosines; three (a
       4-segment leg) as an arc whose two middle joints share the bend equally,
       knee = ankle = theta, where cos theta is the root of the quadratic
       |L1 + L2 e^(i theta) + L3 e^(2 i theta)|^2 = DP^2 (exact);
    5. a hip_pitch out of its limits stays at the limit, and the segments below the hip
       reach for the foot on their own (a 3-segment leg often still gets there: the paw
       joint gives way; a 2-segment leg aims its lower segment at the foot; a 4-segment
       leg's second and third segments reach the tarsus joint by the law of cosines);
    6. every angle is clamped to its joint limits, and forward kinematics of the clamped
       angles gives ``points``. A foot out of reach gets the leg stretched straight toward
       it (then clamped), and ``reach_error`` = |tip - p_foot| (0 within 1e-9 m): whatever
       the cause (too far, too close, a joint limit), it says how far the tip missed.

    Angle conventions: see the module docstring (hip_roll > 0 abducts; hip_pitch > 0
    swings the leg forward, or on a sprawled leg outward and up from straight down;
    knee > 0 means the joint points backward, or inward and down). ``joints`` per leg:
    hip_pitch, hip_roll (hip_yaw on a sprawled leg), then the joints from the knee down
    (knee, paw on 3 segments; knee, ankle, paw on 4), 0 where a leg has fewer. ``points``
    per leg: the hip and the end of each segment, padded with the tip (on a 2-segment leg
    of a creature with at most 3 segments: hip, knee, tip, tip).
    """

    params = (_CREATURE,
              Param("paw_tilt", "float", 0.5, "fraction of the leg's swing angle the paw segment tilts by "
                    "(0: paw segment vertical, 1: along the hip-foot line)", "1", bounds=(0.0, 1.0)),
              Param("period", "float", 0.0, "sample period (0: no rate of its own, it runs at the rate of its "
                    "inputs; > 0: sampled)", "s", bounds=(0.0, None)))
    inputs = (Port("p_feet", None, unit="m", doc="foot (leg tip) positions, world (n, 3)"),
              Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("R", (3, 3), doc="rotation body -> world"))
    outputs = (Port("joints", None, unit="rad", doc="hip_pitch, hip_roll (or hip_yaw), knee, [ankle,] paw per leg "
                    "(n, S + 1), S the most segments of a leg, at least 3"),
               Port("points", None, unit="m", doc="hip, then each segment's end, per leg, world (n, S + 1, 3)"),
               Port("reach_error", None, unit="m", doc="distance from the reached tip to the foot (n)"))

    def __init__(self, name, p):
        self.creature = load_creature(p.creature)
        legs = self.creature.legs
        n = len(legs)
        self.n = n
        #: S: the most segments of a leg (at least 3, the dog's (n, 4) joints and points)
        self.n_segments = max(3, *(len(leg.segments) for leg in legs))
        self._leg_constants = np.array([self._constants(leg, float(p.paw_tilt)) for leg in legs])
        super().__init__(name, p)

    @staticmethod
    def _constants(leg, tilt: float) -> list:
        """Per leg, the row of floats the solver reads (columns: leg_kinematics.HIP ...): hip
        (3), side, bend sign, segment count, sprawled (1/0), the last segment's tilt - 1,
        the lengths (L1, L2, L3 as the upper chain and Ll the last segment: 0 on a
        2-segment leg), the joint limits lo, hi (hip_pitch, hip_roll or hip_yaw, then the
        joints from the knee down, (0, 0) where there is none), the constants of the upper
        chain's reach (DP^2 between ``near`` + Ll^2 and ``far`` + Ll^2), on a 4-segment
        leg the arc's A, B, C and c_min (0 otherwise), and the segments' lengths from the hip
        down (4, padded with 0)."""
        segs = [float(v) for v in leg.segments]
        nseg = len(segs)
        sprawled = leg.sprawled
        Ll = segs[-1] if nseg >= 3 else 0.0
        upper = segs[:-1] if nseg >= 3 else segs
        L1, L2 = upper[0], upper[1]
        L3 = upper[2] if len(upper) == 3 else 0.0
        names = ["hip_pitch", "hip_yaw" if sprawled else "hip_roll", "knee", "ankle", "paw"]
        names = names[:2] + {2: ["knee", None, None], 3: ["knee", "paw", None], 4: ["knee", "ankle", "paw"]}[nseg]
        limits = [tuple(float(v) for v in leg.joint_limits[k]) if k else (0.0, 0.0) for k in names]
        if nseg == 4:       # the arc: f^2(c) = A c^2 + B c + C, c = cos theta; its least value on [-1, 1]
            A, B, C = 4.0 * L1 * L3, 2.0 * L2 * (L1 + L3), L1 ** 2 + L2 ** 2 + L3 ** 2 - 2.0 * L1 * L3
            c_min = max(-1.0, -B / (2.0 * A))
            far, near = (L1 + L2 + L3) ** 2 - Ll ** 2, A * c_min ** 2 + B * c_min + C - Ll ** 2
            arc = [A, B, C, c_min]
        else:
            far, near, arc = (L1 + L2) ** 2 - Ll ** 2, (L1 - L2) ** 2 - Ll ** 2, [0.0] * 4
        bend = 1.0 if leg.bend in ("back", "inward") else -1.0
        row = [*(float(v) for v in leg.hip_B), 1.0 if leg.hip_B[1] >= 0.0 else -1.0, bend, float(nseg),
               1.0 if sprawled else 0.0, -1.0 if sprawled else tilt - 1.0, L1, L2, L3, Ll,
               *(lo for lo, _ in limits), *(hi for _, hi in limits),
               far, near, 2.0 * (Ll if nseg >= 3 else 1.0), L1 ** 2 - L2 ** 2, L2 ** 2 - L1 ** 2,
               2.0 * L1, 2.0 * L2, *arc, *(segs if nseg == 4 else segs + [0.0] * (4 - nseg))]
        assert len(row) == N_CONSTANTS
        return row

    def output_shapes(self, in_shapes):
        n, m = self.n, self.n_segments + 1
        shape = in_shapes[0] if in_shapes else None
        if shape is not None and tuple(shape) != (n, 3):
            raise ParamError(f"p_feet must have shape ({n}, 3) for the {n} legs of {self.creature.name}, "
                             f"got {tuple(shape)}")
        return [(n, m), (n, m, 3), (n,)]

    def bind_shapes(self, in_shapes, out_shapes):
        self.output_shapes(in_shapes)
        super().bind_shapes(in_shapes, out_shapes)

    def sample_time(self):
        return SampleTime(self.p.period) if self.p.period > 0 else None

    def output(self, t, u, x, s):
        return self.solve(u.p_feet, u.c, u.R)

    def solve(self, p_W: np.ndarray, c: np.ndarray, R: np.ndarray):
        """joints (n, S + 1), points (n, S + 1, 3), reach_error (n) for feet p_W (see the class),
        by the compiled solver (blocks/kernels/leg_kinematics.py)."""
        n, width = self.n, self.n_segments + 1
        p_W, c, R = _c_floats(p_W), _c_floats(c), _c_floats(R)
        if p_W.shape != (n, 3) or c.shape != (3,) or R.shape != (3, 3):   # (the kernel reads unchecked)
            raise ValueError(f"expected feet ({n}, 3), c (3,) and R (3, 3), got {p_W.shape}, {c.shape}, {R.shape}")
        joints, points, errors = np.empty((n, width)), np.empty((n, width, 3)), np.empty(n)
        solve_legs(self._leg_constants, p_W, c, R, joints, points, errors)
        return joints, points, errors


def _c_floats(a) -> np.ndarray:
    """a as a C-ordered float64 array (itself when it is one): the one layout the compiled
    solver is compiled for."""
    return np.ascontiguousarray(a, dtype=np.float64)


# ---- head, neck and tail ---------------------------------------------------------------
def _geometry(creature: Creature) -> dict:
    """Neck, head and tail geometry from creature.head and creature.tail (defaults where
    a key is missing; keys this block does not use are left for others, e.g. viz)."""
    head, tail = creature.head or {}, creature.tail or {}
    if not isinstance(head, dict) or not isinstance(tail, dict):
        raise ParamError("parameter 'creature': head and tail must be mappings")
    sx, _, sz = creature.size

    def num(node, key, default, what, positive=False):
        v = node.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v < 0):
            raise ParamError(f"parameter 'creature': {what}.{key} must be a{' non-negative' if positive else ''} "
                             f"number, got {v!r}")
        return float(v)

    def vec(node, key, default, what):
        v = node.get(key, default)
        if (not isinstance(v, (list, tuple)) or len(v) != 3
                or not all(isinstance(e, (int, float)) and not isinstance(e, bool) for e in v)):
            raise ParamError(f"parameter 'creature': {what}.{key} must be a list of 3 numbers, got {v!r}")
        return np.array(v, float)

    return {
        "neck_base": vec(head, "neck_base", [0.5 * sx, 0.0, 0.25 * sz], "head"),
        "neck_length": num(head, "neck_length", 0.0, "head", positive=True),
        "head_length": num(head, "head_length", 0.25 * sx, "head", positive=True),
        "neck_pitch": num(head, "neck_pitch", 0.0, "head"),
        "tail_base": vec(tail, "base", [-0.5 * sx, 0.0, 0.25 * sz], "tail"),
        "tail_length": num(tail, "length", 0.0, "tail", positive=True),
        "tail_pitch": num(tail, "pitch", 0.0, "tail"),
    }


@register("kinematics.HeadNeckTail", aliases=("gait.HeadNeckTail",))
class HeadNeckTail(Block):
    """Kinematic neck, head and tail (§2, §8): tail wag, random head motion, looking at a target.

    The tail wags, the head wanders a little at random and, when asked, looks at a target.

    Geometry (creature.head, creature.tail, body frame): the neck starts at ``neck_base``
    and rises at the elevation ``neck_pitch`` for ``neck_length``; there the head joint
    (2 DOF) points the head, ``head_length`` long, along

        g_B = (cos hp cos hy, cos hp sin hy, sin hp)

    (hy = head_yaw, about the body z axis, > 0 to the left; hp = head_pitch, the
    elevation above the body's x-y plane, > 0 up; the neck joint's own angle is
    hp - neck_pitch). The eyes sit ``eye_fraction`` of the way along the head. The tail
    leaves ``base`` backward at the elevation ``pitch`` and yaws about body z:
    t_B = (-cos tp cos ty, -cos tp sin ty, sin tp). Pitches here are elevations (> 0 up),
    as in the creature file, not the body's rpy pitch (> 0 nose down).

    Motion, at each sample hit k (period dt):

    * tail: tail_yaw = tail_amplitude sin(2 pi tail_frequency t), tail_pitch = tail.pitch;
    * head noise: an Ornstein-Uhlenbeck yaw n, exactly discretised,
      n' = a n + head_noise sqrt(1 - a^2) xi, a = exp(-dt / head_noise_time), xi ~ N(0, 1)
      from the block's random stream (stationary std = head_noise);
    * look: with look true, the yaw and elevation of (target - head joint) seen in the
      body frame, clamped to +-head_yaw_limit, +-head_pitch_limit; with look false,
      (0, 0). The head's look angles approach these with the time constant look_time
      (0: at once);
    * head_yaw = clip(look_yaw + n, +-head_yaw_limit), head_pitch = look_pitch.

    The look angles and the noise are discrete state advanced in update() from the inputs
    at hit k and shown from hit k + 1: ``look`` and ``target`` do not feed through (a
    vision sensor may read the gaze and drive the target with no algebraic loop), while
    ``head_position``, ``gaze`` and ``points`` are placed on the body as it is now (they
    feed through from c and R).
    """

    params = (_CREATURE,
              Param("period", "float", 0.02, "sample period", "s", bounds=(1e-9, None)),
              Param("tail_frequency", "float", 1.5, "tail wag frequency", "Hz", bounds=(0.0, None)),
              Param("tail_amplitude", "float", 0.35, "tail wag amplitude (yaw)", "rad", bounds=(0.0, None)),
              Param("head_noise", "float", 0.06, "std of the random lateral (yaw) head motion", "rad",
                    bounds=(0.0, None)),
              Param("head_noise_time", "float", 0.8, "correlation time of the head's random motion", "s",
                    bounds=(1e-9, None)),
              Param("look_time", "float", 0.1, "time constant of the head turning to its look angles (0: at once)",
                    "s", bounds=(0.0, None)),
              Param("head_yaw_limit", "float", 1.2, "largest head yaw relative to the body", "rad",
                    bounds=(0.0, math.pi)),
              Param("head_pitch_limit", "float", 0.6, "largest head elevation (up or down) relative to the body",
                    "rad", bounds=(0.0, 0.5 * math.pi)),
              Param("eye_fraction", "float", 0.4, "where the eyes are along the head, from the head joint", "1",
                    bounds=(0.0, 1.0)))
    inputs = (Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("R", (3, 3), doc="rotation body -> world"),
              Port("look", (), "bool", doc="look at the target", default=False),
              Port("target", (3,), unit="m", doc="point to look at, world", default=(0.0, 0.0, 0.0)))
    outputs = (Port("angles", (5,), unit="rad", doc="neck_pitch, head_yaw, head_pitch, tail_yaw, tail_pitch"),
               Port("head_position", (3,), unit="m", doc="the eyes, world"),
               Port("gaze", (3,), doc="unit vector the head looks along, world"),
               Port("points", (5, 3), unit="m", doc="neck base, head joint, nose, tail base, tail tip, world"))
    discrete_states = (State("noise", unit="rad", doc="the head's random yaw (Ornstein-Uhlenbeck)"),
                       State("look_angles", (2,), unit="rad", doc="yaw and elevation the head is turned to"))
    feedthrough = {"angles": (), "head_position": ("c", "R"), "gaze": ("c", "R"), "points": ("c", "R")}
    uses_time = True

    def __init__(self, name, p):
        self.creature = load_creature(p.creature)
        geo = _geometry(self.creature)
        self._geo = geo
        npitch = geo["neck_pitch"]
        self._pivot = geo["neck_base"] + geo["neck_length"] * np.array([math.cos(npitch), 0.0, math.sin(npitch)])
        tp, head_l = geo["tail_pitch"], geo["head_length"]
        #: what output() reads, from the parameters: the neck base, head joint and tail base
        #: (body frame), the head's length and the eyes' distance along it, the tail's length,
        #: cos and sin of its pitch, the tail's angular frequency and amplitude, the head's yaw limit,
        #: the neck's and the tail's pitch
        self._shape = (*geo["neck_base"].tolist(), *self._pivot.tolist(), *geo["tail_base"].tolist(),
                       head_l, p.eye_fraction * head_l, geo["tail_length"], math.cos(tp), math.sin(tp),
                       2.0 * math.pi * p.tail_frequency, p.tail_amplitude, p.head_yaw_limit,
                       geo["neck_pitch"], geo["tail_pitch"])
        self._a_noise = math.exp(-p.period / p.head_noise_time)
        self._s_noise = p.head_noise * math.sqrt(max(0.0, 1.0 - self._a_noise ** 2))
        self._b_look = 1.0 if p.look_time == 0 else 1.0 - math.exp(-p.period / p.look_time)
        self._pose = jit.entry_or(head_pose.pose, head_pose.head_pose_into)   # (output checks the arrays)
        if self._pose is not head_pose.head_pose_into:
            self._shape = np.array(self._shape)
            self._shape.setflags(write=False)
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period)

    def initial_discrete_state(self):
        """Plain floats (a tuple of two for the look angles): the update and the output work
        on floats, and numpy arrays of one or two would only be converted back and forth."""
        return {"noise": 0.0, "look_angles": (0.0, 0.0)}

    def look_angles(self, c, R, target) -> tuple[float, float]:
        """Yaw and elevation of target seen from the head joint, body frame, clamped."""
        d0, d1, d2 = ((np.asarray(target, float) - c - R @ self._pivot) @ R).tolist()
        yaw = math.atan2(d1, d0)
        pitch = math.atan2(d2, math.hypot(d0, d1))
        p = self.p
        return (min(max(yaw, -p.head_yaw_limit), p.head_yaw_limit),
                min(max(pitch, -p.head_pitch_limit), p.head_pitch_limit))

    def update(self, t, u, x, s):
        d = s.d
        noise = self._a_noise * float(d["noise"]) + self._s_noise * s.rng.standard_normal()
        w0, w1 = self.look_angles(np.asarray(u.c, float), np.asarray(u.R, float), u.target) if u.look else (0.0, 0.0)
        (p0, p1), b = d["look_angles"], self._b_look
        return {"noise": noise, "look_angles": (p0 + b * (w0 - p0), p1 + b * (w1 - p1))}

    def output(self, t, u, x, s):
        """Angles, eyes, gaze and points (kernels.head_pose, compiled or plain): the four
        outputs are views of one array (one made a call, not four)."""
        R, c = u.R, u.c
        if R.__class__ is not np.ndarray or R.dtype is not _F8 or c.__class__ is not np.ndarray or c.dtype is not _F8:
            R, c = np.asarray(R, float), np.asarray(c, float)
        if R.shape != (3, 3) or c.shape != (3,):     # (the compiled pose reads them unchecked)
            raise ValueError(f"expected c (3,) and R (3, 3), got {c.shape} and {R.shape}")
        d = s.d
        look0, hp = d["look_angles"]
        out = np.empty(SIZE)
        self._pose(self._shape, R, c, float(look0), float(d["noise"]), float(hp), float(t), out)
        return out[:5], out[5:8], out[8:11], out[11:].reshape(5, 3)     # angles, eyes, gaze, points


__all__ = ["LegKinematics", "HeadNeckTail", "load_creature"]
