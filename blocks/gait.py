"""The gait controller of the paper (§7, Figure 4; DESIGN.md §5) and the motion command.

Every leg runs the automaton of Figure 4:

    4 stance (pushing) --duty over--> 1 lift, toward the centre of swing
    1 --centre reached--> 2 move to the set-down point --duty begins--> 4
    4 --hip leaves its operational range--> 3 jammed: lifted, back toward the centre
    3 --safe again--> 4

A phase clock runs at the stride frequency, which grows with speed (so does the stride
length); each leg's phase is the clock minus its offset from the gait table. The gait
(walk, trot, ... from the creature file) is chosen by speed with hysteresis, and the
duty factor and phase offsets are blended from one gait to the next over
``blend_time`` so the change is smooth. The set-down point comes from the body's linear
and angular velocity (Raibert's placement: half a stance ahead of the hip's position at
touchdown, plus a correction for velocity error), so turning places feet sideways.
Nothing here knows how many legs there are.
"""
from __future__ import annotations

import math

import numpy as np

from .core import Block, Port, SampleTime
from .creature import Creature, parse_creature
from .errors import GaitflowError
from .ground import TERRAIN, make_terrain
from .params import Param, ParamError
from .physics.rigid_body import rpy_to_rotmat
from .registry import register

STANCE, LIFT, PLACE, JAMMED = 4, 1, 2, 3
_CREATURE = Param("creature", "any", doc="the creature (the mapping of a creature file; use ${creature})")


def creature_param(p) -> Creature:
    try:
        return parse_creature(p.creature)
    except GaitflowError as exc:
        raise ParamError(exc.message, exc.hint) from None


def _smooth(s):
    """0 -> 1 with zero slope at both ends (a cycloid-like swing profile)."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def _wrap_phase(d):
    return (d + 0.5) % 1.0 - 0.5


@register("gait.GaitController")
class GaitController(Block):
    """Per-leg automaton of Figure 4 with a phase clock, gait choice by speed with
    hysteresis and blending, Raibert set-down points and jam detection (§7).

    Ports: c (3) [m], c_dot (3) [m/s], rpy (3) [rad], omega (3, body) [rad/s],
    v_d (2) [m/s] desired velocity, optional slip (n, bool) and f_cmd (n, 3) [N] (a
    slipping stance foot slides along its push) -> contact (n, bool), p_feet (n, 3) [m],
    leg_state (n, int: 4 stance, 1 lift, 2 place, 3 jammed), leg_phase (n), gait
    (continuous gait index: 0 first gait of the creature file, 1 the next, blends between),
    stride_frequency [Hz], jams (count), v_body_d (2) [m/s].

    In a static gait (duty > 0.5) the body sways sideways toward the centroid of the feet
    that will carry it when the next leg lifts, so the c.o.g. stays over the support
    triangle (§7's static stability) even when the weight is not centred between the
    feet (a dog carries about 60 % on its fore legs).
    """

    params = (_CREATURE, TERRAIN,
              Param("period", "float", 0.005, "sample period", "s", bounds=(1e-6, None)),
              Param("blend_time", "float", 1.0, "time to blend from one gait to the next", "s", bounds=(1e-6, None)),
              Param("k_velocity", "float", 0.08, "set-down correction per velocity error (Raibert)", "s", bounds=(0.0, None)),
              Param("jam_recovery_time", "float", 0.15, "time a jammed leg is lifted to recover", "s", bounds=(1e-3, None)),
              Param("slide_speed", "float", 0.6, "speed of a slipping stance foot along its push", "m/s", bounds=(0.0, None)),
              Param("start_gait", "int", 0, "index of the gait to start in", bounds=(0, None)),
              Param("k_sway", "float", 2.0, "lateral sway toward the next support triangle, per second "
                    "(static gaits, duty > 0.5; 0: none)", "1/s", bounds=(0.0, None)))
    inputs = (Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("c_dot", (3,), unit="m/s", doc="c.o.g. velocity, world"),
              Port("rpy", (3,), unit="rad", doc="roll, pitch, yaw"),
              Port("omega", (3,), unit="rad/s", doc="angular velocity, body frame"),
              Port("v_d", (2,), unit="m/s", doc="desired horizontal velocity, world"),
              Port("slip", ("n_legs",), "bool", doc="legs whose ground force was clipped", default=False),
              Port("f_cmd", ("n_legs", 3), unit="N", doc="forces asked of the ground", default=0.0))
    outputs = (Port("contact", ("n_legs",), "bool", doc="legs in stance"),
               Port("p_feet", ("n_legs", 3), unit="m", doc="foot positions, world"),
               Port("leg_state", ("n_legs",), "int", doc="automaton state of each leg (Figure 4)"),
               Port("leg_phase", ("n_legs",), doc="phase of each leg in its stride, 0..1"),
               Port("gait", (), doc="gait index (0: first gait of the creature), fractional while blending"),
               Port("stride_frequency", (), unit="Hz", doc="stride frequency"),
               Port("jams", (), "int", doc="jams so far"),
               Port("v_body_d", (2,), unit="m/s", doc="desired body velocity: v_d plus the sway that keeps "
                    "the c.o.g. over the next support triangle"))
    feedthrough = False

    def __init__(self, name, p):
        self.creature = creature_param(p)
        self._terrain = make_terrain(dict(p.terrain))
        c = self.creature
        self._hips_B = c.hips_B
        self._offsets_B = np.array([[leg.hip_B[0] + leg.stance_offset[0], leg.hip_B[1] + leg.stance_offset[1]]
                                    for leg in c.legs])
        self._reach = np.array([leg.reach for leg in c.legs])
        self._phases = np.array([g.phase for g in c.gaits])
        self._duties = np.array([g.duty for g in c.gaits])
        if p.start_gait >= len(c.gaits):
            raise ParamError(f"start_gait {p.start_gait}: the creature has {len(c.gaits)} gaits")
        super().__init__(name, p)

    def dim(self, name):
        return self.creature.n_legs if name == "n_legs" else super().dim(name)

    def sample_time(self):
        return SampleTime(self.p.period)

    # ---- gait table ---------------------------------------------------------------
    def _blend(self, beta: float) -> tuple[float, np.ndarray]:
        """Duty factor and phase offsets at a (fractional) gait index beta."""
        i = min(int(math.floor(beta)), len(self._duties) - 1)
        j = min(i + 1, len(self._duties) - 1)
        a = beta - i
        duty = (1 - a) * self._duties[i] + a * self._duties[j]
        offsets = (self._phases[i] + a * _wrap_phase(self._phases[j] - self._phases[i])) % 1.0
        return duty, offsets

    def _frequency(self, beta: float, speed: float) -> float:
        c = self.creature
        i = min(int(math.floor(beta)), len(c.gaits) - 1)
        j = min(i + 1, len(c.gaits) - 1)
        a = beta - i
        return (1 - a) * c.gaits[i].stride_frequency(speed) + a * c.gaits[j].stride_frequency(speed)

    def _next_gait(self, target: int, speed: float, speed_cmd: float) -> int:
        """Up a gait when the body is faster than this gait's band; down when both the body
        and the command are slower than it (the bands overlap: that is the hysteresis)."""
        gaits = self.creature.gaits
        if target + 1 < len(gaits) and speed > gaits[target].speed[1]:
            return target + 1
        if target > 0 and max(speed, speed_cmd) < gaits[target].speed[0]:
            return target - 1
        return target

    # ---- geometry -----------------------------------------------------------------
    def _neutral_W(self, c, yaw):
        """Where each foot rests under its hip (stance offset), turned with the heading."""
        cy, sy = math.cos(yaw), math.sin(yaw)
        ox, oy = self._offsets_B[:, 0], self._offsets_B[:, 1]
        return np.column_stack([c[0] + cy * ox - sy * oy, c[1] + sy * ox + cy * oy])

    def _ground(self, xy):
        return np.column_stack([xy, self._terrain.height(xy[:, 0], xy[:, 1])])

    # ---- state --------------------------------------------------------------------
    def initial_discrete_state(self):
        c = self.creature
        beta = float(self.p.start_gait)
        duty, offsets = self._blend(beta)
        psi = (-offsets) % 1.0
        feet = self._ground(self._neutral_W(np.array([0.0, 0.0, c.height]), 0.0))
        state = np.where(psi < duty, STANCE, LIFT).astype(float)
        return {"phi": np.array(0.0), "beta": np.array(beta), "target": np.array(beta),
                "state": state, "foot": feet, "start": feet.copy(), "mid": feet.copy(),
                "jam_left": np.zeros(c.n_legs), "jams": np.array(0.0), "freq": np.array(0.0),
                "psi": psi, "v_body": np.zeros(2)}

    def output(self, t, u, x, s):
        d = s.d
        state = d["state"].astype(np.int64)
        return (state == STANCE, d["foot"], state, d["psi"], float(d["beta"]), float(d["freq"]), int(d["jams"]),
                d["v_body"])

    def update(self, t, u, x, s):
        c, c_dot, rpy, omega_B, v_d, slip, f_cmd = u
        p, d = self.p, s.d
        h = p.period
        speed = math.hypot(c_dot[0], c_dot[1])
        target = self._next_gait(int(d["target"]), speed, math.hypot(v_d[0], v_d[1]))
        beta = float(d["beta"])
        step = h / p.blend_time
        beta = min(beta + step, target) if target > beta else max(beta - step, target)
        duty, offsets = self._blend(beta)
        freq = self._frequency(beta, speed)
        phi = (float(d["phi"]) + freq * h) % 1.0
        psi = (phi - offsets) % 1.0
        in_stance = psi < duty

        yaw = rpy[2]
        R = rpy_to_rotmat(*rpy)
        omega_W = R @ omega_B
        neutral = self._neutral_W(c, yaw)
        # hip velocity (linear + angular): feet go where the hips will be
        arms = (self._offsets_B @ R[:2, :2].T)
        v_hip = c_dot[:2] + omega_W[2] * np.column_stack([-arms[:, 1], arms[:, 0]])
        t_touch = np.where(in_stance, 0.0, (1.0 - psi) / freq)
        t_stance = duty / freq
        set_down = neutral + v_hip * (t_touch + 0.5 * t_stance)[:, None] + p.k_velocity * (c_dot[:2] - v_d)
        set_down = self._clamp_to_reach(set_down, neutral, yaw)

        state = d["state"].astype(np.int64).copy()
        foot, start, mid = d["foot"].copy(), d["start"].copy(), d["mid"].copy()
        jam_left = d["jam_left"] - h
        jams = float(d["jams"])

        stance = state == STANCE
        # a slipping stance foot slides along the direction the leg pushes the ground (-f)
        sliding = stance & np.asarray(slip, bool)
        if sliding.any():
            push = -np.asarray(f_cmd, float)[:, :2]
            norm = np.linalg.norm(push, axis=1)
            move = np.where((norm > 1e-9)[:, None], push / np.maximum(norm, 1e-9)[:, None], 0.0) * p.slide_speed * h
            foot[sliding, :2] += move[sliding]
            foot[sliding] = self._ground(foot[sliding, :2])

        # 4 -> 3: the hip has left the operational range of the foot
        rel = self._in_heading(foot[:, :2] - neutral, yaw)
        out_of_range = (rel[:, 0] > self._reach[:, 0]) | (rel[:, 0] < -self._reach[:, 1]) | \
                       (np.abs(rel[:, 1]) > self._reach[:, 2])
        jam = stance & out_of_range
        if jam.any():
            state[jam] = JAMMED
            start[jam] = foot[jam]
            jam_left[jam] = p.jam_recovery_time
            jams += int(jam.sum())
            s.note(t, "jammed: " + ", ".join(self.creature.leg_names[i] for i in np.flatnonzero(jam)))
        # 4 -> 1: the duty interval is over
        lift = (state == STANCE) & ~in_stance
        state[lift] = LIFT
        start[lift] = foot[lift]
        # swing progress 0..1 over the transfer phase
        prog = np.clip((psi - duty) / max(1.0 - duty, 1e-6), 0.0, 1.0)
        # 1 -> 2: the foot reached the centre of its swing
        centre = (state == LIFT) & (prog >= 0.5)
        state[centre] = PLACE
        mid[centre] = self._ground(neutral[centre])
        # 2 (or 1) -> 4: the duty interval begins: set the foot down
        land = ((state == LIFT) | (state == PLACE)) & in_stance
        state[land] = STANCE
        foot[land] = self._ground(set_down[land])
        # 3 -> 4: recovered at a safe place near the centre of motion
        recovered = (state == JAMMED) & (jam_left <= 0.0)
        state[recovered] = STANCE
        foot[recovered] = self._ground(neutral[recovered])

        # swing feet follow a smooth lift-and-place path
        lifting = state == LIFT
        if lifting.any():
            a = _smooth(2.0 * prog[lifting])[:, None]
            foot[lifting] = self._swing_point(start[lifting], self._ground(neutral[lifting]), a,
                                              0.5 * (1 - np.cos(np.pi * prog[lifting])))
        placing = state == PLACE
        if placing.any():
            a = _smooth(2.0 * prog[placing] - 1.0)[:, None]
            foot[placing] = self._swing_point(mid[placing], self._ground(set_down[placing]), a,
                                              0.5 * (1 + np.cos(np.pi * (2 * prog[placing] - 1))))
        jammed = state == JAMMED
        if jammed.any():
            q = np.clip(1.0 - jam_left[jammed] / p.jam_recovery_time, 0.0, 1.0)
            foot[jammed] = self._swing_point(start[jammed], self._ground(neutral[jammed]), _smooth(q)[:, None],
                                             np.sin(np.pi * q))
        v_body = np.asarray(v_d, float) + self._sway(c, yaw, state, psi, duty, foot, set_down)
        return {"phi": np.array(phi), "beta": np.array(beta), "target": np.array(float(target)),
                "state": state.astype(float), "foot": foot, "start": start, "mid": mid,
                "jam_left": np.maximum(jam_left, 0.0) * jammed, "jams": np.array(jams),
                "freq": np.array(freq), "psi": psi, "v_body": v_body}

    def _sway(self, c, yaw, state, psi, duty, foot, set_down):
        """Lateral velocity toward the centroid of the next support (all feet but the next
        to lift, swing feet at their set-down points), scaled from 1 at duty >= 0.75 to 0
        at duty 0.5 (a trot balances dynamically)."""
        weight = min(max((duty - 0.5) / 0.25, 0.0), 1.0) * self.p.k_sway
        if weight == 0.0:
            return np.zeros(2)
        stance = state == STANCE
        if not stance.any():
            return np.zeros(2)
        next_lift = int(np.argmax(np.where(stance, psi, -1.0)))
        support = np.where(stance[:, None], foot[:, :2], set_down)
        keep = np.ones(len(psi), bool)
        keep[next_lift] = False
        offset = support[keep].mean(axis=0) - c[:2]
        side = np.array([-math.sin(yaw), math.cos(yaw)])
        return weight * (offset @ side) * side

    def _swing_point(self, a_pt, b_pt, blend, lift_shape):
        """Between two ground points, lifted by swing_height * lift_shape above the ground."""
        xy = a_pt[:, :2] + (b_pt[:, :2] - a_pt[:, :2]) * blend
        ground = self._terrain.height(xy[:, 0], xy[:, 1])
        base = np.maximum(ground, a_pt[:, 2] + (b_pt[:, 2] - a_pt[:, 2]) * blend[:, 0])
        return np.column_stack([xy, base + self.creature.swing_height * lift_shape])

    @staticmethod
    def _in_heading(vec_xy, yaw):
        cy, sy = math.cos(yaw), math.sin(yaw)
        return np.column_stack([cy * vec_xy[:, 0] + sy * vec_xy[:, 1], -sy * vec_xy[:, 0] + cy * vec_xy[:, 1]])

    def _clamp_to_reach(self, target, neutral, yaw):
        """Keep set-down points inside 90 % of each leg's operational range."""
        rel = self._in_heading(target - neutral, yaw)
        rel[:, 0] = np.clip(rel[:, 0], -0.9 * self._reach[:, 1], 0.9 * self._reach[:, 0])
        rel[:, 1] = np.clip(rel[:, 1], -0.9 * self._reach[:, 2], 0.9 * self._reach[:, 2])
        cy, sy = math.cos(yaw), math.sin(yaw)
        return neutral + np.column_stack([cy * rel[:, 0] - sy * rel[:, 1], sy * rel[:, 0] + cy * rel[:, 1]])


@register("gait.MotionCommand")
class MotionCommand(Block):
    """The desired motion (§3: "the desired values for the body's velocity and the heading"):
    speed and heading as tables of time, linearly interpolated, and the acceleration they
    imply (a feed-forward: with it the velocity loop tracks a speed ramp without lag).

    Ports: -> v_d (2) [m/s] desired velocity, world; yaw_d [rad]; speed [m/s];
    a_d (2) [m/s^2] desired acceleration; yaw_rate_d [rad/s] desired turn rate (both
    feed-forwards use the turn rate limited to max_turn_rate).
    """

    params = (Param("speed", "array", [[0.0, 0.6]], "rows of [time, speed]", "s, m/s"),
              Param("heading", "array", [[0.0, 0.0]], "rows of [time, heading]", "s, rad"),
              Param("max_turn_rate", "float", 1.5, "turn rate used in the feed-forward at most", "rad/s",
                    bounds=(0.0, None)))
    outputs = (Port("v_d", (2,), unit="m/s", doc="desired horizontal velocity, world"),
               Port("yaw_d", (), unit="rad", doc="desired heading"),
               Port("speed", (), unit="m/s", doc="desired speed"),
               Port("a_d", (2,), unit="m/s^2", doc="desired acceleration, world"),
               Port("yaw_rate_d", (), unit="rad/s", doc="desired turn rate"))
    feedthrough = False
    uses_time = True

    def __init__(self, name, p):
        for key in ("speed", "heading"):
            table = getattr(p, key)
            if table.ndim != 2 or table.shape[1] != 2 or np.any(np.diff(table[:, 0]) < 0):
                raise ParamError(f"parameter {key!r}: expected rows of [time, value] with times increasing")
        super().__init__(name, p)

    def output(self, t, u, x, s):
        sp, hd = self.p.speed, self.p.heading
        v = float(np.interp(t, sp[:, 0], sp[:, 1]))
        yaw = float(np.interp(t, hd[:, 0], hd[:, 1]))
        dv, dyaw = _slope(sp, t), _slope(hd, t)
        dyaw = max(-self.p.max_turn_rate, min(self.p.max_turn_rate, dyaw))
        cy, sy = math.cos(yaw), math.sin(yaw)
        a = np.array([dv * cy - v * dyaw * sy, dv * sy + v * dyaw * cy])
        return np.array([v * cy, v * sy]), yaw, v, a, dyaw


def _slope(table: np.ndarray, t: float) -> float:
    """d/dt of the linear interpolation of a [time, value] table at t (0 outside it)."""
    times = table[:, 0]
    i = int(np.searchsorted(times, t, side="right"))
    if i == 0 or i >= len(times):
        return 0.0
    dt = times[i] - times[i - 1]
    return float((table[i, 1] - table[i - 1, 1]) / dt) if dt > 0 else 0.0
