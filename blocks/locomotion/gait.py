"""The gait controller of the paper (§7, Figure 4; docs/design.md §5) and the motion command.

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
from bisect import bisect_right

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels import gait_step as _step
from gaitflow.blocks.kernels.balance import (
    capture_offsets,
    lip_frequency,
    lip_predict,
    nearest_support_point,
    normal_toward,
)
from gaitflow.blocks.kernels.rigid_body import wrap_angle
from gaitflow.blocks.kernels.terrain import Flat
from gaitflow.blocks.locomotion.creature import Creature, parse_creature
from gaitflow.blocks.locomotion.ground import TERRAIN, make_terrain

STANCE, LIFT, PLACE, JAMMED = 4, 1, 2, 3
#: The forward speed error is integrated only within this share of the command (not the start).
INTEGRATE_BAND = 0.5
_CREATURE = Param("creature", "any", doc="the creature (the mapping of a creature file; use ${creature})")


def creature_param(p) -> Creature:
    try:
        return parse_creature(p.creature)
    except GaitflowError as exc:
        raise ParamError(exc.message, exc.hint) from None


def _wrap_phase(d):
    return (d + 0.5) % 1.0 - 0.5


def compiled_step():
    """kernels.gait_step.gait_step compiled when this process may have it without
    compiling it (:func:`.jit.optional`; asked per run: a long-lived process takes it up
    once the warm-up has cached it), else None (a cold cache, or no numba JIT): the
    plain-Python update runs then, with the same floats. Compiling is off once it is had:
    numba would compile a call of other argument types or layouts than the declared
    rather than convert them (such a call raises TypeError instead)."""
    kernel = _step.gait_step
    if not getattr(kernel, "signatures", None):
        from gaitflow.blocks.kernels import jit
        kernel = jit.optional(kernel)
    if kernel is not None:
        kernel.disable_compile()
    return kernel


#: Rows of outputs the compiled step writes, allocated at a time (one row a step)
POOL_ROWS = 256


class _Memo:
    """A run's solver cache of the gait controller, not state: what the discrete states
    (dicts, never changed in place: a state copied or set from outside is another dict)
    were made from.

    For the output: the arrays of the automaton states and of v_body last output, with
    the lists they were made from (``states``: the automaton states' arrays by their
    tuple, made once: a stride goes through a few); ``out``, the whole output of the
    state ``d_out``, which the compiled step made.

    For the compiled step: its buffer ``buf`` (kernels.gait_step.layout, made anew every
    POOL_ROWS steps: a row of outputs a step, ``row`` the next), whose two halves of the
    swing state (``work``) each hold a state (``held``: the dict; ``arrays``: its
    leg_state, contact, beta, jam count and v_body as output), ``side`` the one the last
    step wrote; the arrays of the rows (``feet_rows``, ``psi_rows``, ``v_rows``);
    ``kernel``, the step. ``python``: the plain-Python update for the run (no
    compiled step, or inputs it does not take)."""

    __slots__ = ("state", "leg_state", "contact", "states", "v", "v_body", "out", "d_out",
                 "buf", "work", "held", "arrays", "side", "feet_rows", "psi_rows", "v_rows", "kernel", "row",
                 "python")

    def __init__(self, kernel):
        self.state = self.leg_state = self.contact = self.v = self.v_body = self.out = self.d_out = None
        self.states = {}
        self.buf = self.work = self.feet_rows = self.psi_rows = self.v_rows = None
        self.held, self.arrays, self.side = [None, None], [None, None], 0
        self.kernel, self.row, self.python = kernel, POOL_ROWS, kernel is None

    def __deepcopy__(self, memo):
        """A copy starts empty (its arrays are views of its buffer: a cache is made anew)."""
        return _Memo(self.kernel)


_ALL_CHANGED = (_step.STATE_CHANGED | _step.START_CHANGED | _step.MID_CHANGED | _step.JAM_CHANGED | _step.V_CHANGED
                | _step.GAIT_CHANGED)


@register("gait.GaitController")
class GaitController(Block):
    """Per-leg automaton of Figure 4 with a phase clock, gait choice by speed with
    hysteresis and blending, Raibert set-down points and jam detection (§7).

    ``leg_state`` uses Figure 4's numbers (4 stance, 1 lift, 2 place, 3 jammed); ``gait``
    is 0 in the creature file's first gait, 1 in the next, fractional while blending. A
    stance foot that slips (the optional ``slip`` and ``f_cmd``, from ground.Contact and
    the force distributor) slides along its push.

    In a static gait (duty > 0.5) the body sways sideways toward the centroid of the feet
    that will carry it when the next leg lifts, so the c.o.g. stays over the support
    triangle (§7's static stability) even when the weight is not centred between the
    feet (a dog carries about 60 % on its fore legs).

    ``balance: capture`` (off by default; docs/creature-format.md, "Line and point
    support") is for creatures whose support is a line or a point (a biped, a
    three-legged dog), where the force distributor (§5) cannot make the moment about the
    support and the c.o.g. moves as a linear inverted pendulum, w = sqrt(g / body.height)
    (kernels.balance): a swing foot over a point is set down off the capture point
    xi = c + c_dot / w predicted at touchdown (b_fwd back, b_lat outward: the periodic
    gait's offsets; ``k_capture`` scales xi - c), over a line at Raibert's point along the
    heading and the capture point plus its neutral offset across it; before a lift-off
    the body is asked to bring the capture point over the support left (weight shift,
    ``weight_shift``) and the phase clock waits until it is (``shift_tolerance``), at most
    ``max_wait`` at one lift-off (the stance feet would run out of reach behind). The
    forward speed error's integral (over the steps near the command, not the start's
    deficit) makes it a PI speed control: over a point the set-down point moves forward by
    ``k_speed_integral`` x it (a longer step brakes a pendulum that walks fast: the biped's
    speed does not hang on ``k_capture``), and the body's commanded velocity drops by
    ``k_body_speed_integral`` x it (the three-legged dog, whose lines of support slow it).

    ``stand_speed`` (off by default): while both the command and the body's speed along its
    heading (not its sway) are below it, no stance foot lifts, the swing feet go on to
    their set-down points, and once every foot is down the phase clock waits: the animal
    stands (a walk at zero speed would step in place, its long stances carrying the body
    out of the hips' reach). When either is faster the clock goes on from where it
    stopped: the leg that was due lifts first.

    On flat ground with balance off the step is compiled (kernels.gait_step, once its
    kernel is in the compile cache), to the same floats as the plain-Python update.
    """

    params = (_CREATURE, TERRAIN,
              Param("period", "float", 0.005, "sample period", "s", bounds=(1e-6, None)),
              Param("blend_time", "float", 1.0, "time to blend from one gait to the next", "s", bounds=(1e-6, None)),
              Param("k_velocity", "float", 0.08, "set-down correction per velocity error (Raibert)", "s", bounds=(0.0, None)),
              Param("jam_recovery_time", "float", 0.15, "time a jammed leg is lifted to recover", "s", bounds=(1e-3, None)),
              Param("slide_speed", "float", 0.6, "speed of a slipping stance foot along its push", "m/s", bounds=(0.0, None)),
              Param("start_gait", "int", 0, "index of the gait to start in", bounds=(0, None)),
              Param("k_sway", "float", 2.0, "lateral sway toward the next support triangle, per second "
                    "(static gaits, duty > 0.5; 0: none)", "1/s", bounds=(0.0, None)),
              Param("balance", "str", "off", "off (the paper's placement), or capture: balance on a line or a "
                    "point of support by capture-point foot placement and weight shift (bipeds, three legs)",
                    choices=("off", "capture")),
              Param("k_capture", "float", 1.0, "balance: capture: share of the capture-point placement "
                    "(1: the LIP's own)", bounds=(0.0, None)),
              Param("shift_tolerance", "float", 1.0, "balance: capture: a lift-off waits until the capture "
                    "point is within this share of b_lat (at least 5 mm) of its target across the support", bounds=(0.0, None)),
              Param("k_speed_integral", "float", 0.4, "balance: capture: over a point of support, the set-down "
                    "point moves forward by this x the integral of the forward speed error (how far the body "
                    "is ahead of its commanded path: a step too long brakes it; 0: none)", bounds=(0.0, None)),
              Param("k_body_speed_integral", "float", 0.0, "balance: capture: the body's commanded velocity "
                    "along the heading less this x the integral of the forward speed error (0: none)", "1/s",
                    bounds=(0.0, None)),
              Param("max_wait", "float", 0.0, "balance: capture: longest the clock waits at one lift-off "
                    "(0: no limit)", "s", bounds=(0.0, None)),
              Param("weight_shift", "float", 1.0, "balance: capture: lateral velocity asked of the body toward "
                    "the next support before a lift-off, per LIP frequency w and metre off it (0: none)",
                    bounds=(0.0, None)),
              Param("stand_speed", "float", 0.0, "stand while both the command and the body's speed along its "
                    "heading are below this: feet that are down stay down, swing feet set down, then the phase "
                    "clock waits (0: never; at zero speed the gait steps in place)", "m/s", bounds=(0.0, None)))
    discrete_states = (State("phi", doc="phase clock, 0..1"),
                       State("beta", doc="gait index, fractional while blending"),
                       State("target", doc="gait index being blended to"),
                       State("state", ("n_legs",), "int", doc="automaton state of each leg (Figure 4)"),
                       State("foot", ("n_legs", 3), unit="m", doc="foot positions, world"),
                       State("start", ("n_legs", 3), unit="m", doc="where each foot left the ground"),
                       State("mid", ("n_legs", 3), unit="m", doc="centre of each swing"),
                       State("jam_left", ("n_legs",), unit="s", doc="time a jammed leg still recovers"),
                       State("jam_count", doc="jams so far"),
                       State("freq", unit="Hz", doc="stride frequency"),
                       State("psi", ("n_legs",), doc="phase of each leg in its stride"),
                       State("v_body", (2,), unit="m/s", doc="desired body velocity (v_d plus sway)"),
                       State("waited", unit="s", doc="balance: capture: how long the clock has waited"),
                       State("speed_int", unit="m", doc="balance: capture: integral of the forward speed "
                             "error (bounded)"))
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
        self._reach_list = [leg.reach for leg in c.legs]
        self._n = c.n_legs
        self._offsets_list = self._offsets_B.tolist()
        self._phases = [list(map(float, g.phase)) for g in c.gaits]
        self._duties = [float(g.duty) for g in c.gaits]
        self._omega = lip_frequency(c.height)
        if p.start_gait >= len(c.gaits):
            raise ParamError(f"start_gait {p.start_gait}: the creature has {len(c.gaits)} gaits")
        # per leg: the set-down point's bounds (90 % of the reach, _clamp) and the operational
        # range (forward, backward as a negative number, sideways)
        self._leg_geometry = [(-0.9 * r[1], 0.9 * r[0], -0.9 * r[2], 0.9 * r[2], r[0], -r[1], r[2])
                              for r in self._reach_list]
        self._bands = [tuple(g.speed) for g in c.gaits]
        self._frequencies = [tuple(g.frequency) for g in c.gaits]
        self._blend_step = p.period / p.blend_time
        #: at a whole gait index (no blend): its duty factor and phase offsets, its frequency's a, b
        self._in_gait = {float(i): (duty, phases) for i, (duty, phases) in enumerate(zip(self._duties, self._phases))}
        self._frequency_in_gait = {float(i): ab for i, ab in enumerate(self._frequencies)}
        #: per gait, the speeds (lo, hi) between which _next_gait keeps it (the first is not left
        #: downward, the last not upward)
        last = len(self._bands) - 1
        self._keep_gait = [(band[0] if i > 0 else -math.inf, band[1] if i < last else math.inf)
                           for i, band in enumerate(self._bands)]
        self._stands = p.stand_speed > 0.0
        self._capture = p.balance == "capture"
        self._flat_z = float(self._terrain.z0) if type(self._terrain) is Flat else None
        #: flat ground and balance off: the compiled step (kernels.gait_step), and its constants
        self._compiles = self._flat_z is not None and not self._capture
        par = [p.period, self._blend_step, p.k_velocity, p.slide_speed, p.stand_speed, p.k_sway,
               p.jam_recovery_time, c.swing_height, self._flat_z or 0.0]
        rows = [par] + [[ox, oy, *geometry] for (ox, oy), geometry in zip(self._offsets_list, self._leg_geometry)]
        rows += [[duty, *keep, *band, *ab, *phases] for duty, keep, band, ab, phases in
                 zip(self._duties, self._keep_gait, self._bands, self._frequencies, self._phases)]
        #: the step's buffer up to its swing state: its first row and the constants
        self._header, width = _step.layout(c.n_legs, len(c.gaits), POOL_ROWS)
        self._prefix = np.zeros((self._header[_step.AT_WORK], width))
        for i, row in enumerate([self._header] + rows):
            self._prefix[i, :len(row)] = row
        super().__init__(name, p)

    def dim(self, name):
        return self.creature.n_legs if name == "n_legs" else super().dim(name)

    def sample_time(self):
        return SampleTime(self.p.period)

    # ---- gait table ---------------------------------------------------------------
    def _blend(self, beta: float) -> tuple[float, list[float]]:
        """Duty factor and phase offsets (one per leg) at a (fractional) gait index beta."""
        got = self._in_gait.get(beta)
        if got is not None:             # in one gait, not blending (the list is not changed)
            return got
        i = min(int(math.floor(beta)), len(self._duties) - 1)
        j = min(i + 1, len(self._duties) - 1)
        a = beta - i
        if a == 0.0:
            return self._duties[i], self._phases[i]
        duty = (1 - a) * self._duties[i] + a * self._duties[j]
        offsets = [(pi + a * _wrap_phase(pj - pi)) % 1.0 for pi, pj in zip(self._phases[i], self._phases[j])]
        return duty, offsets

    def _frequency(self, beta: float, speed: float) -> float:
        """The stride frequency a + b speed of the gait (Gait.stride_frequency), blended."""
        got = self._frequency_in_gait.get(beta)
        if got is not None:             # in one gait, not blending
            return got[0] + got[1] * speed
        table = self._frequencies
        i = min(int(math.floor(beta)), len(table) - 1)
        j = min(i + 1, len(table) - 1)
        a = beta - i
        fa, fb = table[i]
        if a == 0.0:
            return fa + fb * speed
        ga, gb = table[j]
        return (1 - a) * (fa + fb * speed) + a * (ga + gb * speed)

    def _next_gait(self, target: int, speed: float, speed_cmd: float) -> int:
        """Up a gait when the body is faster than this gait's band; down when both the body
        and the command are slower than it (the bands overlap: that is the hysteresis)."""
        bands = self._bands
        if target + 1 < len(bands) and speed > bands[target][1]:
            return target + 1
        if target > 0 and max(speed, speed_cmd) < bands[target][0]:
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
        """The clock, the gait blend and every leg's automaton, as plain Python values
        (lists per leg): the update works on floats, and numpy arrays of four would
        only be converted back and forth."""
        c = self.creature
        beta = float(self.p.start_gait)
        duty, offsets = self._blend(beta)
        psi = [(-o) % 1.0 for o in offsets]
        feet = self._ground(self._neutral_W(np.array([0.0, 0.0, c.height]), 0.0)).tolist()
        return {"phi": 0.0, "beta": beta, "target": beta,
                "state": [STANCE if q < duty else LIFT for q in psi], "foot": feet,
                "start": [list(q) for q in feet], "mid": [list(q) for q in feet],
                "jam_left": [0.0] * c.n_legs, "jam_count": 0.0, "freq": 0.0, "psi": psi, "v_body": [0.0, 0.0],
                "speed_int": 0.0, "waited": 0.0}

    def make_cache(self):
        return _Memo(compiled_step() if self._compiles else None)

    def output(self, t, u, x, s):
        """The compiled step's output for the state it made; else the state's arrays,
        the automaton states' and v_body's (read-only: kept) made anew only when they
        changed (at a few steps of a stride). The feet and phases are writable, as a new
        array's (their readers' kernels are compiled for those)."""
        d, m = s.d, s.cache
        if d is m.d_out:
            return m.out
        state, v = d["state"], d["v_body"]
        if type(state) is list and m.state == state:
            leg_state, contact = m.leg_state, m.contact
        else:
            leg_state, contact = self._state_arrays(state, m)
        if type(v) is list and m.v == v:
            v_body = m.v_body
        else:
            v_body = np.array(v, dtype=float)
            v_body.setflags(write=False)
            if type(v) is list:                 # (not one set from outside: linearize)
                m.v, m.v_body = v, v_body
        feet, psi = np.array(d["foot"], dtype=float), np.array(d["psi"], dtype=float)
        return contact, feet, leg_state, psi, d["beta"], d["freq"], int(d["jam_count"]), v_body

    @staticmethod
    def _state_arrays(state, m):
        """leg_state and contact of the automaton states (kept in m for a list: a stride
        goes through a few combinations, whose arrays are made once)."""
        key = tuple(state) if type(state) is list else None     # (not one set from outside)
        arrays = m.states.get(key)
        if arrays is None:
            leg_state = np.array(state, dtype=np.int64)
            contact = leg_state == STANCE
            leg_state.setflags(write=False)     # kept: a reader must not change them
            contact.setflags(write=False)
            arrays = leg_state, contact
            if key is not None:
                m.states[key] = arrays
        if key is not None:
            m.state, (m.leg_state, m.contact) = state, arrays
        return arrays

    def update(self, t, u, x, s):
        """One step of the phase clock and of every leg's automaton: compiled
        (kernels.gait_step) on flat ground with balance off, from the memo's swing state
        (read anew from a state no step made: the first, a copy, one set from outside),
        the new state's lists and the outputs made from what it wrote. Else (or when the
        kernel is not compiled yet, or the inputs are of types it does not take)
        :meth:`_update_python`."""
        d, m = s.d, s.cache
        if m.python:
            return self._update_python(t, u, x, s)
        side = m.side
        changed = 0
        if d is not m.held[side]:
            side = 1 - side             # a step again from the state before (a replay)?
            if d is not m.held[side]:
                if not self._load(d, m, side):
                    return self._update_python(t, u, x, s)
                changed = _ALL_CHANGED
            m.buf[0, _step.SIDE] = side
        row = m.row
        if row == POOL_ROWS:
            self._new_buffer(m, side)
            row = 0
        try:
            phi, freq, flags = m.kernel(*u, m.buf)   # (the inputs in order)
        except TypeError:                   # inputs of types the kernel does not take
            m.python = True
            return self._update_python(t, u, x, s)
        except BaseException:
            m.held[1 - side] = None         # half written
            raise
        if flags < 0:                       # of sizes it does not take
            m.python = True
            return self._update_python(t, u, x, s)
        m.row, m.side = row + 1, 1 - side
        feet, psi = m.feet_rows[row], m.psi_rows[row]
        new = d.copy()      # (the entries not changed: a step's state is never changed in place)
        new["phi"], new["freq"], new["foot"], new["psi"] = phi, freq, feet.tolist(), psi.tolist()
        arrays = m.arrays[side]
        flags |= changed
        if flags == _step.V_CHANGED:        # (the sway of a static gait: at every step)
            v_body = m.v_rows[row]
            new["v_body"], arrays = v_body.tolist(), (*arrays[:4], v_body)
        elif flags:
            arrays = self._changed(t, s, m, m.work[1 - side], flags, new, arrays, row, changed)
        m.arrays[1 - side] = arrays
        leg_state, contact, beta, jam_count, v_body = arrays
        m.out = (contact, feet, leg_state, psi, beta, freq, jam_count, v_body)
        m.held[1 - side] = m.d_out = new
        return new

    def _changed(self, t, s, m, work, flags, new, arrays, row, loaded) -> tuple:
        """The entries of the new state ``new`` that the compiled step changed, from its
        swing state ``work`` and its ``flags`` (all, and ``waited``, for a state
        ``loaded``); the jams' message. Returns the output's arrays of the automaton
        states, beta, the jam count and v_body (``arrays`` those of the old state)."""
        leg_state, contact, beta, jam_count, v_body = arrays
        n = self._n
        if flags & _step.V_CHANGED:
            v_body = m.v_rows[row]
            new["v_body"] = v_body.tolist()
        if flags & _step.GAIT_CHANGED:
            beta, target, jams = work[n, _step.BETA:_step.JAM_COUNT + 1].tolist()
            new["beta"], new["target"], new["jam_count"], jam_count = beta, target, jams, int(jams)
        if loaded:
            new["waited"] = 0.0
        if flags & _step.STATE_CHANGED:
            new["state"] = [int(q) if q.is_integer() else q for q in work[:n, _step.STATE].tolist()]
            leg_state, contact = self._state_arrays(new["state"], m)
        if flags & _step.START_CHANGED:
            new["start"] = work[:n, _step.START:_step.START + 3].tolist()
        if flags & _step.MID_CHANGED:
            new["mid"] = work[:n, _step.MID:_step.MID + 3].tolist()
        if flags & _step.JAM_CHANGED:
            new["jam_left"] = work[:n, _step.JAM_LEFT].tolist()
        jammed = flags >> _step.JAMMED_LEGS
        if jammed:
            s.note(t, "jammed: " + ", ".join(name for i, name in enumerate(self.creature.leg_names) if jammed >> i & 1))
        return leg_state, contact, beta, jam_count, v_body

    def _load(self, d, m, side) -> bool:
        """Half ``side`` of the compiled step's swing state from the discrete state d;
        False when it cannot be made (the plain-Python update then)."""
        if m.buf is None:
            self._new_buffer(m, side)
        work, n = m.work[side], self._n
        try:
            work[:n, _step.START:_step.START + 3] = d["start"]
            work[:n, _step.MID:_step.MID + 3] = d["mid"]
            work[:n, _step.JAM_LEFT] = d["jam_left"]
            work[:n, _step.STATE] = d["state"]
            work[:n, _step.FOOT:_step.FOOT + 3] = d["foot"]
            work[n, :len(_step.CLOCK)] = d["phi"], d["beta"], d["target"], d["jam_count"], np.nan, np.nan
        except (TypeError, ValueError):
            m.held[side] = None
            return False
        m.held[side] = d
        m.arrays[side] = None, None, None, None, None
        return True

    def _new_buffer(self, m, side) -> None:
        """The compiled step's buffer anew (the swing state carried over, its half
        ``side`` to step from), its POOL_ROWS rows of outputs to write, one a step, and
        their arrays (views: each row stays as it was written; the feet and phases
        writable, as the plain-Python output's, v_body read-only)."""
        n, (at_work, at_out, end) = self._n, self._header[_step.AT_WORK:_step.END + 1]
        buf = np.empty((end, self._prefix.shape[1]))
        buf[:at_work] = self._prefix
        buf[0, _step.SIDE] = side
        if m.buf is not None:
            buf[at_work:at_out] = m.buf[at_work:at_out]
        m.buf, m.work, m.row = buf, buf[at_work:at_out].reshape(2, n + 1, -1), 0
        rows = buf[at_out:]
        m.feet_rows = list(rows[:, :3 * n].reshape(POOL_ROWS, n, 3))
        m.psi_rows = list(rows[:, 3 * n:4 * n])
        m.v_rows = rows[:, 4 * n:4 * n + 2].view()
        m.v_rows.setflags(write=False)

    def _update_python(self, t, u, x, s):
        """One step of the phase clock and of every leg's automaton (plain floats per leg:
        with four to six legs that is several times faster than numpy on tiny arrays;
        per-leg constants precomputed, entries of the lists replaced, never changed). A
        foot that is down and stays down is done after its reach check: the set-down point
        and the swing are worked out for the other legs only (on uneven ground the set-down
        point of every leg: the terrain is asked under all of them at once)."""
        p, d = self.p, s.d
        h = p.period
        cx, cy, _ = u.c.tolist()
        vx, vy, _ = u.c_dot.tolist()
        v_d = u.v_d
        vdx, vdy = v_d.tolist() if v_d.__class__ is np.ndarray else (float(v_d[0]), float(v_d[1]))
        roll, pitch, yaw = u.rpy.tolist()
        w0, w1, w2 = u.omega.tolist()
        speed = math.hypot(vx, vy)
        speed_cmd = math.hypot(vdx, vdy)
        target = int(d["target"])
        lo, hi = self._keep_gait[target]
        if speed > hi or speed < lo:        # out of the gait's band: maybe another gait
            target = self._next_gait(target, speed, speed_cmd)
        beta = d["beta"]
        step = self._blend_step
        beta = float(min(beta + step, target) if target > beta else max(beta - step, target))   # (a float index)
        in_gait = self._in_gait.get(beta)
        duty, offsets = self._blend(beta) if in_gait is None else in_gait
        # world yaw rate: third row of R (Z-Y-X) times omega_B
        wz = -math.sin(pitch) * w0 + math.cos(pitch) * (math.sin(roll) * w1 + math.cos(roll) * w2)
        # the stride frequency follows the fastest hip's speed |v + wz x a| (a turn on the spot
        # steps as a walk at that speed would: the stance stays within the reach)
        cyaw, syaw = math.cos(yaw), math.sin(yaw)
        hip2 = speed * speed
        arms = []      # per leg: the hip's offset turned with the heading, the hip's velocity (for the set-down point)
        for ox, oy in self._offsets_list:
            ax, ay = cyaw * ox - syaw * oy, syaw * ox + cyaw * oy
            hx, hy = vx - wz * ay, vy + wz * ax
            arms.append((ax, ay, hx, hy))
            s2 = hx * hx + hy * hy
            hip2 = s2 if s2 > hip2 else hip2       # max(hip2, s2)
        freq = self._frequency(beta, math.sqrt(hip2))
        phi = (d["phi"] + freq * h) % 1.0
        capture = self._capture
        waiting = (capture and (p.max_wait <= 0.0 or d["waited"] < p.max_wait)
                   and self._lift_waits(d, phi, offsets, duty, freq, cx, cy, vx, vy, yaw))
        t_stance = duty / freq
        # standing: the command and the body's speed along its heading (not its sway) slow
        stand = self._stands and abs(cyaw * vx + syaw * vy) < p.stand_speed and speed_cmd < p.stand_speed
        if waiting or (stand and all(st == STANCE for st in d["state"])):
            phi = d["phi"]          # weight shift first, or standing: the clock waits at the lift-off
        kv = p.k_velocity
        ex, ey = kv * (vx - vdx), kv * (vy - vdy)
        n = len(self._leg_geometry)
        slip = u.slip
        if slip.__class__ is np.ndarray and slip.shape == (n,):
            slip_l = slip.tolist()
        else:
            slip_l = np.broadcast_to(np.asarray(slip, bool), (n,)).tolist()
        push = (-np.asarray(u.f_cmd, float)).reshape(-1, 3)[:, :2].tolist() if True in slip_l else None

        state = list(d["state"])
        foot = list(d["foot"])     # entries are replaced, never changed in place
        start, mid = d["start"], d["mid"]     # copied when an entry changes (at a few steps of a stride)
        new_start = new_mid = False
        jams = d["jam_count"]
        jammed_now = []
        psi = [(phi - o) % 1.0 for o in offsets]
        flat = self._flat_z
        # per leg: the foot's rest under the hip; then the feet that stay down are done, and
        # every other leg (``active``) keeps its rest and gets its set-down point
        neutral, set_down, active = [None] * n, [None] * n, []
        queries = []   # feet to ground (uneven ground): (leg, x, y, None, 0) on it, (leg, x, y, base, lift) in the air
        half_stance = 0.5 * t_stance
        for i, ((ax, ay, hx, hy), (fwd_lo, fwd_hi, lat_lo, lat_hi, reach_fwd, back, reach_lat)) in \
                enumerate(zip(arms, self._leg_geometry)):
            nx, ny = cx + ax, cy + ay
            q = psi[i]
            in_stance = q < duty
            st = state[i]
            if st == STANCE:
                f = foot[i]
                slid = push is not None and slip_l[i]
                if slid:                                # a slipping foot slides along its push
                    px, py = push[i]
                    norm = math.hypot(px, py)
                    slid = norm > 1e-9
                    if slid:
                        step_len = p.slide_speed * h / norm
                        foot[i] = f = [f[0] + px * step_len, f[1] + py * step_len, f[2]]
                fx, fy = f[0] - nx, f[1] - ny
                fwd, lat = cyaw * fx + syaw * fy, -syaw * fx + cyaw * fy
                if fwd > reach_fwd or fwd < back or abs(lat) > reach_lat:
                    state[i] = st = JAMMED             # 4 -> 3: out of the operational range
                    if not new_start:
                        start, new_start = list(start), True
                    start[i] = f
                    jams += 1
                    jammed_now.append(i)
                elif not in_stance and not stand:
                    state[i] = st = LIFT               # 4 -> 1: the duty interval is over
                    if not new_start:
                        start, new_start = list(start), True
                    start[i] = f
                if slid:                                # re-grounded where it slid to
                    if flat is None:
                        queries.append((i, f[0], f[1], None, 0.0))
                    else:
                        foot[i] = [f[0], f[1], flat]
            if st != STANCE or not in_stance:
                active.append(i)
            elif flat is not None:                      # stays down: nothing more to do
                continue
            neutral[i] = (nx, ny)
            # feet go half a stance ahead of where the hip will be at touchdown (Raibert),
            # inside 90 % of the reach (_clamp)
            tt = (0.0 if in_stance else (1.0 - q) / freq) + half_stance
            dx = nx + hx * tt + ex - nx
            dy = ny + hy * tt + ey - ny
            fwd, lat = cyaw * dx + syaw * dy, -syaw * dx + cyaw * dy
            # min(max(v, lo), hi), without the calls
            fwd = fwd_lo if fwd_lo > fwd else fwd
            fwd = fwd_hi if fwd_hi < fwd else fwd
            lat = lat_lo if lat_lo > lat else lat
            lat = lat_hi if lat_hi < lat else lat
            set_down[i] = (nx + cyaw * fwd - syaw * lat, ny + syaw * fwd + cyaw * lat)
        speed_int = d["speed_int"]
        if capture:
            # bounded so that its share of the placement stays within a quarter of the forward reach
            bound = 0.25 * min(r[0] for r in self._reach_list) / max(p.k_speed_integral, 1e-9)
            err = cyaw * (vx - vdx) + syaw * (vy - vdy)   # integrated near the command only: not
            if abs(err) < INTEGRATE_BAND * speed_cmd:      # the start's deficit (no overshoot)
                speed_int = min(max(speed_int + err * h, -bound), bound)
            # (the states before this step's changes: only the legs that were swinging move)
            self._capture_set_down(set_down, neutral, d["state"], d["foot"], psi, duty, freq, cx, cy, vx, vy,
                                   cyaw, syaw, vdx, vdy, ex, ey, p.k_speed_integral * speed_int)
        # ground under the points feet may go to
        if flat is None:
            zs = self._terrain.heights_at([q[0] for q in set_down + neutral], [q[1] for q in set_down + neutral])
            z_set, z_neutral = zs[:n], zs[n:]
        else:
            z_set = z_neutral = [flat] * n

        denom = max(1.0 - duty, 1e-6)
        lift = self.creature.swing_height
        jam_left, jam_old, recovery = [0.0] * n, d["jam_left"], p.jam_recovery_time
        for i in active:
            st = state[i]
            q = psi[i]
            in_stance = q < duty
            prog = (q - duty) / denom
            prog = 0.0 if 0.0 > prog else 1.0 if 1.0 < prog else prog     # min(max(prog, 0), 1)
            if st == LIFT and prog >= 0.5:          # 1 -> 2: the centre of the swing
                state[i] = st = PLACE
                nx, ny = neutral[i]
                if not new_mid:
                    mid, new_mid = list(mid), True
                mid[i] = [nx, ny, z_neutral[i]]
            if (st == LIFT or st == PLACE) and in_stance:   # 2 -> 4: set the foot down
                state[i] = st = STANCE
                foot[i] = [set_down[i][0], set_down[i][1], z_set[i]]
            if st == JAMMED:
                left = recovery if i in jammed_now else jam_old[i] - h   # time it still recovers
                if left <= 0.0:                         # 3 -> 4: safe again, near the centre
                    state[i] = st = STANCE
                    nx, ny = neutral[i]
                    foot[i] = [nx, ny, z_neutral[i]]
                else:
                    jam_left[i] = max(left, 0.0)
            if st == STANCE:
                continue
            # in the air: between two ground points, lifted swing_height x shape; the blend
            # between them is smoothstep(r) = 3 r^2 - 2 r^3, r clamped to [0, 1]
            if st == LIFT:
                a_pt, (bx, by), bz = start[i], neutral[i], z_neutral[i]
                r, shape = 2.0 * prog, 0.5 * (1.0 - math.cos(math.pi * prog))
            elif st == PLACE:
                a_pt, (bx, by), bz = mid[i], set_down[i], z_set[i]
                r = 2.0 * prog - 1.0
                shape = 0.5 * (1.0 + math.cos(math.pi * r))
            else:                                   # jammed (or a state set from outside that is none of the four)
                if st != JAMMED:
                    left = jam_old[i] - h
                a_pt, (bx, by), bz = start[i], neutral[i], z_neutral[i]
                r = min(max(1.0 - left / recovery, 0.0), 1.0)
                shape = math.sin(math.pi * r)
            r = 0.0 if 0.0 > r else 1.0 if 1.0 < r else r      # min(max(r, 0), 1)
            blend = r * r * (3.0 - 2.0 * r)
            ax, ay, az = a_pt
            fx, fy, base = ax + (bx - ax) * blend, ay + (by - ay) * blend, az + (bz - az) * blend
            if flat is None:
                queries.append((i, fx, fy, base, lift * shape))
            else:
                foot[i] = [fx, fy, (base if base > flat else flat) + lift * shape]   # max(flat, base)
        if queries:
            ground = self._terrain.heights_at([q[1] for q in queries], [q[2] for q in queries])
            for (i, fx, fy, base, up), g in zip(queries, ground):
                foot[i] = [fx, fy, g] if base is None else [fx, fy, max(g, base) + up]
        if jammed_now:
            s.note(t, "jammed: " + ", ".join(self.creature.leg_names[i] for i in jammed_now))
        if capture or (duty > 0.5 and p.k_sway > 0.0):   # else the sway is none (a trot balances dynamically)
            v_body = self._sway(cx, cy, cyaw, syaw, state, psi, duty, foot, set_down, vdx, vdy, vx, vy, freq)
        else:
            v_body = [vdx, vdy]
        if capture and p.k_body_speed_integral > 0.0:   # the PI's integral on the body
            v_body = [v_body[0] - p.k_body_speed_integral * speed_int * cyaw,
                      v_body[1] - p.k_body_speed_integral * speed_int * syaw]
        return {"phi": phi, "beta": beta, "target": float(target), "state": state, "foot": foot,
                "start": start, "mid": mid, "jam_left": jam_left,
                "jam_count": jams, "freq": freq, "psi": psi, "v_body": v_body,
                "speed_int": speed_int, "waited": d["waited"] + h if waiting else 0.0}

    def _lift_waits(self, d, phi, offsets, duty, freq, cx, cy, vx, vy, yaw) -> bool:
        """``balance: capture``: a stance foot due to lift waits (the phase clock holds)
        while the capture point is still on the lifting feet's side of its weight-shift
        target over the support left without them (:meth:`_shift_target`), across that
        support (a line's normal; across the heading for one foot), by more than
        ``shift_tolerance`` x b_lat (at least 5 mm): the weight shifts before the lift-off.
        Over a polygon of three or more feet that holds the capture point, no wait; nor
        when a due foot is beyond 80 % of its backward reach (it would jam)."""
        state, foot, n = d["state"], d["foot"], len(d["state"])
        due = [i for i in range(n) if state[i] == STANCE and (phi - offsets[i]) % 1.0 >= duty]
        rest = [(foot[j][0], foot[j][1]) for j in range(n) if state[j] == STANCE and j not in due]
        if not due or not rest:
            return False
        cyaw, syaw = math.cos(yaw), math.sin(yaw)
        for i in due:                # a foot about to leave its reach behind lifts regardless
            ox, oy = self._offsets_list[i]
            fwd = cyaw * (foot[i][0] - cx) + syaw * (foot[i][1] - cy) - ox
            if fwd < -0.8 * self._reach_list[i][1]:
                return False
        w = self._omega
        gx, gy = cx + vx / w, cy + vy / w
        if len(rest) >= 3 and nearest_support_point(gx, gy, rest) == (gx, gy):
            return False
        lifting = [foot[i] for i in due]
        tx, ty, b_lat = self._shift_target(gx, gy, rest, lifting, due, freq)
        mx = sum(q[0] for q in lifting) / len(lifting)
        my = sum(q[1] for q in lifting) / len(lifting)
        ux, uy = normal_toward(rest, (mx, my), (-math.sin(yaw), math.cos(yaw)))
        return (gx - tx) * ux + (gy - ty) * uy > max(self.p.shift_tolerance * b_lat, 0.005)

    def _shift_target(self, x, y, rest, lifting, due, freq):
        """Where the capture point should be before the legs ``due`` lift (``lifting``
        their feet), over the support ``rest`` left: its point nearest (x, y), moved b_lat
        (kernels.balance.capture_offsets) toward the lifting feet: the periodic LIP gait's
        capture point at a lift-off. Returns (x, y, b_lat)."""
        qx, qy = nearest_support_point(x, y, rest)
        if len(rest) >= 2:                     # a line carries the body: the capture point on it
            return qx, qy, 0.0
        n = len(self._offsets_list)
        width = max(2.0 * abs(self._offsets_list[i][1]) for i in due)
        _, b_lat = capture_offsets(self._omega, 1.0 / (freq * n), 0.0, width)
        lx = sum(q[0] for q in lifting) / len(lifting) - qx
        ly = sum(q[1] for q in lifting) / len(lifting) - qy
        norm = math.hypot(lx, ly)
        if norm > 1e-9:
            qx, qy = qx + b_lat * lx / norm, qy + b_lat * ly / norm
        return qx, qy, b_lat

    def _capture_set_down(self, set_down, neutral, state, foot, psi, duty, freq, cx, cy, vx, vy,
                          cyaw, syaw, vdx, vdy, ex, ey, e_int=0.0):
        """``balance: capture``: each swing foot's set-down point from the capture point
        xi = c + c_dot / w that the linear inverted pendulum over the support now (the
        stance feet's hull point nearest the c.o.g.) reaches at touchdown. Over one foot:
        b_fwd behind it and b_lat outward (kernels.balance.capture_offsets, steps evenly
        spread over the stride) plus the velocity correction, kept inside 90 % of the reach
        about the neutral foot at touchdown; over a line: Raibert's point along the heading,
        the capture point plus the neutral lateral offset across it."""
        w, n = self._omega, len(state)
        stance = [(foot[j][0], foot[j][1]) for j in range(n) if state[j] == STANCE]
        px, py = nearest_support_point(cx, cy, stance)
        step_time = 1.0 / (freq * n)
        b_fwd, _ = capture_offsets(w, step_time, (cyaw * vdx + syaw * vdy) * step_time, 0.0)
        k = self.p.k_capture
        e_fwd = cyaw * ex + syaw * ey            # the Raibert correction along the heading only:
        e_pt = e_fwd + e_int                     # over a point with the speed error's integral
        ex, ey = cyaw * e_fwd, syaw * e_fwd      # across it the capture point already has it
        for i in range(n):
            if state[i] not in (LIFT, PLACE):
                continue
            tau = (1.0 - psi[i]) / freq if psi[i] >= duty else 0.0
            if (px, py) == (cx, cy):            # inside a polygon: the body is held, no pendulum
                tx, tvx, ty, tvy = cx + vx * tau, vx, cy + vy * tau, vy
            else:
                tx, tvx = lip_predict(cx, vx, px, w, tau)
                ty, tvy = lip_predict(cy, vy, py, w, tau)
            ox, oy = self._offsets_list[i]
            if len(stance) >= 2:
                # over a line: Raibert's point along the heading, and across it the neutral
                # foot about the capture point (the lateral velocity captured)
                rx, ry = set_down[i]
                along = cyaw * rx + syaw * ry
                across = -syaw * (tx + k * tvx / w) + cyaw * (ty + k * tvy / w) + oy
                nx, ny = neutral[i]
                set_down[i] = self._clamp(cyaw * along - syaw * across - nx, syaw * along + cyaw * across - ny,
                                          nx, ny, cyaw, syaw, i, 0.9)
                continue
            # over a point: the feet take turns, b_fwd back and b_lat outward of the capture
            # point at touchdown, plus the Raibert correction
            _, b_lat = capture_offsets(w, step_time, 0.0, 2.0 * abs(oy))
            lat = math.copysign(b_lat, oy) if oy else 0.0
            gx = tx + k * tvx / w - cyaw * b_fwd - syaw * lat + cyaw * e_pt
            gy = ty + k * tvy / w - syaw * b_fwd + cyaw * lat + syaw * e_pt
            nx, ny = tx + cyaw * ox - syaw * oy, ty + syaw * ox + cyaw * oy   # the neutral foot then
            set_down[i] = self._clamp(gx - nx, gy - ny, nx, ny, cyaw, syaw, i, 0.9)

    def _clamp(self, dx, dy, nx, ny, cyaw, syaw, i, share):
        """A point nx + dx, ny + dy kept inside share of leg i's operational range."""
        reach = self._reach_list[i]
        fwd, lat = cyaw * dx + syaw * dy, -syaw * dx + cyaw * dy
        fwd = min(max(fwd, -share * reach[1]), share * reach[0])
        lat = min(max(lat, -share * reach[2]), share * reach[2])
        return (nx + cyaw * fwd - syaw * lat, ny + syaw * fwd + cyaw * lat)

    def _sway(self, cx, cy, cyaw, syaw, state, psi, duty, foot, set_down, vdx, vdy, vx=0.0, vy=0.0, freq=1.0):
        """v_d plus a lateral velocity toward the centroid of the next support (all feet
        but the next to lift, swing feet at their set-down points), scaled from 1 at duty
        >= 0.75 to 0 at duty 0.5 (a trot balances dynamically). With ``balance: capture``
        instead the weight shift: w x weight_shift x the c.o.g.'s distance, across the next
        support, from the capture point's target over it (:meth:`_shift_target`), so the
        capture point reaches the target; its lateral part."""
        capture = self._capture
        weight = self._omega * self.p.weight_shift if capture else \
            min(max((duty - 0.5) / 0.25, 0.0), 1.0) * self.p.k_sway
        if weight == 0.0:           # a trot balances dynamically
            return [vdx, vdy]
        next_lift, latest = -1, None    # the stance foot latest in its stride (the first of equals)
        for i, st in enumerate(state):
            if st == STANCE and (latest is None or psi[i] > latest):
                next_lift, latest = i, psi[i]
        if next_lift < 0:
            return [vdx, vdy]
        if capture:      # weight shift: the capture point to its target before the lift-off
            pts = [(foot[i][0], foot[i][1]) if state[i] == STANCE else set_down[i]
                   for i in range(len(state)) if i != next_lift]
            qx, qy, _ = self._shift_target(cx + vx / self._omega, cy + vy / self._omega, pts,
                                           [foot[next_lift]], [next_lift], freq)
            ux, uy = normal_toward(pts, foot[next_lift], (-syaw, cyaw))
            across = (qx - cx) * ux + (qy - cy) * uy          # across the support only: along
            ox, oy = across * ux, across * uy                 # it the body keeps v_d
        else:            # sway: toward the next support's centroid (swing feet at their set-down points)
            sx = sy = 0.0       # (summed left to right, as kernels.gait_step does)
            for i, st in enumerate(state):
                if i != next_lift:
                    q = foot[i] if st == STANCE else set_down[i]
                    sx += q[0]
                    sy += q[1]
            ox = sx / (len(state) - 1) - cx
            oy = sy / (len(state) - 1) - cy
        lateral = weight * (-syaw * ox + cyaw * oy)
        return [vdx - syaw * lateral, vdy + cyaw * lateral]


@register("gait.MotionCommand")
class MotionCommand(Block):
    """The desired motion (§3: "the desired values for the body's velocity and the heading"):
    speed and heading as tables of time, linearly interpolated, and the acceleration they
    imply (a feed-forward: with it the velocity loop tracks a speed ramp without lag).

    Both feed-forwards (``a_d``, ``yaw_rate_d``) use the turn rate limited to
    ``max_turn_rate``.
    """

    params = (Param("speed", "array", [[0.0, 0.6]], "rows of [time, speed]", "s, m/s"),
              Param("heading", "array", [[0.0, 0.0]], "rows of [time, heading]", "s, rad"),
              Param("max_turn_rate", "float", 1.5, "turn rate used in the feed-forward at most", "rad/s",
                    bounds=(0.0, None)),
              Param("period", "float", 0.0, "sample period (0: every step)", "s", bounds=(0.0, None)))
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
        self._speed_table = (p.speed[:, 0].tolist(), p.speed[:, 1].tolist())
        self._heading_table = (p.heading[:, 0].tolist(), p.heading[:, 1].tolist())
        self._max_rate = float(p.max_turn_rate)
        # beyond the end of both tables the command is constant: made once (read-only)
        self._t_const = max(self._speed_table[0][-1], self._heading_table[0][-1])
        self._const = self._command(self._t_const)
        for value in self._const:
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period) if self.p.period > 0 else None

    def output(self, t, u, x, s):
        return self._const if t >= self._t_const else self._command(t)

    def _command(self, t):
        v, dv = _interp_and_slope(*self._speed_table, t)
        yaw, dyaw = _interp_and_slope(*self._heading_table, t)
        dyaw = max(-self._max_rate, min(self._max_rate, dyaw))
        cy, sy = math.cos(yaw), math.sin(yaw)
        a = np.array([dv * cy - v * dyaw * sy, dv * sy + v * dyaw * cy])
        return np.array([v * cy, v * sy]), yaw, v, a, dyaw


@register("gait.UserCommand")
class UserCommand(Block):
    """The user's command (§3: "a simulated visual system or the user determined the
    values for the desired velocity and heading"), in place of gait.MotionCommand or
    planning.Pursuit, with their outputs. The desired speed and heading (``desired_speed``, ``desired_heading``) are set
    from outside while the diagram runs (a stepping session's ``set_input``, the live
    page); so are ``throttle`` and ``steer`` (-1, 0 or 1: a held key), which move them
    at ``key_accel`` and ``key_turn_rate``. The command follows the desired values with
    limited acceleration and turn rate (at most ``max_lateral_accel`` / speed), and its
    feed-forwards (``a_d``, ``yaw_rate_d``) are the rates it moves at."""

    params = (Param("speed", "float", 0.0, "desired speed at the start", "m/s", bounds=(0.0, None)),
              Param("heading", "float", 0.0, "desired heading at the start", "rad"),
              Param("max_speed", "float", 2.5, "largest desired speed", "m/s", bounds=(0.0, None)),
              Param("max_accel", "float", 0.8, "largest speed-up of the command", "m/s^2", bounds=(1e-6, None)),
              Param("max_decel", "float", 1.2, "largest slow-down of the command", "m/s^2", bounds=(1e-6, None)),
              Param("max_turn_rate", "float", 1.0, "largest turn rate of the command", "rad/s", bounds=(1e-6, None)),
              Param("key_accel", "float", 0.6, "rate a held throttle moves the desired speed", "m/s^2",
                    bounds=(0.0, None)),
              Param("key_turn_rate", "float", 0.8, "rate a held steer turns the desired heading", "rad/s",
                    bounds=(0.0, None)),
              Param("max_lateral_accel", "float", 1.0, "largest speed x turn rate: a faster turn tips the body "
                    "outward", "m/s^2", bounds=(1e-6, None)),
              Param("period", "float", 0.005, "sample period", "s", bounds=(1e-6, None)))
    outputs = MotionCommand.outputs
    discrete_states = (State("desired_speed", unit="m/s", doc="desired speed (set from outside)"),
                       State("desired_heading", unit="rad", doc="desired heading (set from outside)"),
                       State("throttle", doc="-1, 0 or 1: moves the desired speed (set from outside)"),
                       State("steer", doc="-1, 0 or 1: turns the desired heading, +1 left (set from outside)"),
                       State("speed_cmd", unit="m/s", doc="commanded speed"),
                       State("heading_cmd", unit="rad", doc="commanded heading"),
                       State("rate", unit="rad/s", doc="commanded turn rate"),
                       State("accel", unit="m/s^2", doc="commanded acceleration"))
    external_inputs = ("desired_speed", "desired_heading", "throttle", "steer")
    feedthrough = False

    def sample_time(self):
        return SampleTime(self.p.period)

    def initial_discrete_state(self):
        p = self.p
        speed, heading = float(p.speed), float(p.heading)
        return {"desired_speed": speed, "desired_heading": heading, "throttle": 0.0, "steer": 0.0,
                "speed_cmd": speed, "heading_cmd": heading, "rate": 0.0, "accel": 0.0}

    def output(self, t, u, x, s):
        d = s.d
        speed, yaw, rate, accel = d["speed_cmd"], d["heading_cmd"], d["rate"], d["accel"]
        cy, sy = math.cos(yaw), math.sin(yaw)
        a_d = np.array([accel * cy - speed * rate * sy, accel * sy + speed * rate * cy])
        return np.array([speed * cy, speed * sy]), yaw, speed, a_d, rate

    def update(self, t, u, x, s):
        p, d, h = self.p, s.d, self.p.period
        throttle = max(-1.0, min(1.0, float(d["throttle"])))
        steer = max(-1.0, min(1.0, float(d["steer"])))
        want = max(0.0, min(p.max_speed, float(d["desired_speed"]) + throttle * p.key_accel * h))
        speed, yaw = float(d["speed_cmd"]), float(d["heading_cmd"])
        accel = max(-p.max_decel, min(p.max_accel, (want - speed) / h))
        speed = max(speed + accel * h, 0.0)
        # the turn rate is bounded by the lateral acceleration at the commanded speed (the
        # centripetal force at the feet, below the c.o.g., rolls a fast trot over in a tight turn)
        max_rate = min(p.max_turn_rate, p.max_lateral_accel / max(speed, 1e-9))
        heading = float(d["desired_heading"]) + steer * min(p.key_turn_rate, max_rate) * h
        rate = max(-max_rate, min(max_rate, wrap_angle(heading - yaw) / h))
        return {"desired_speed": want, "desired_heading": heading, "throttle": throttle, "steer": steer,
                "speed_cmd": speed, "heading_cmd": yaw + rate * h, "rate": rate, "accel": accel}


def _interp_and_slope(times: list, values: list, t: float) -> tuple[float, float]:
    """The linear interpolation of a [time, value] table at t (held beyond its ends, as
    numpy.interp) and its slope (0 outside the table)."""
    i = bisect_right(times, t)
    if i == 0:
        return values[0], 0.0
    if i >= len(times):
        return values[-1], 0.0
    dt = times[i] - times[i - 1]
    slope = (values[i] - values[i - 1]) / dt if dt > 0 else 0.0
    return values[i - 1] + slope * (t - times[i - 1]), slope
