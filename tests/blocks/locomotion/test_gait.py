"""The gait automaton of Figure 4 (gait.GaitController) and the motion command
(gait.MotionCommand), called step by step with exact answers.

The dog stands still (c_dot = 0), so the stride frequency is the walk's 0.5 Hz; with a
sample period of 1/256 s the phase clock advances 1/512 a step, exactly in binary, and
each leg's phase is k/512 minus its offset: every transition falls on a known step.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import DiagramError
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.gait import JAMMED, LIFT, PLACE, STANCE
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file

DOG = creature_to_dict(parse_creature(load_file(shipped.path("creatures", "dog.yaml"))))
H = 1.0 / 256                                   # s, the gait block's period here
STRIDE = 512                                    # steps: 0.5 Hz at rest
LEGS = ("LF", "RF", "LH", "RH")                 # the creature file's order
WALK_OFFSET = {"LF": 0.0, "RH": 0.25, "RF": 0.5, "LH": 0.75}   # the paper's lift order
STILL = dict(c=np.array([0.0, 0.0, 0.5]), c_dot=np.zeros(3), rpy=np.zeros(3), omega=np.zeros(3),
             v_d=np.zeros(2), slip=np.zeros(4, bool), f_cmd=np.zeros((4, 3)))


@pytest.fixture
def gait(blocks):
    def make(**params):
        blk = blocks.build("gait.GaitController", {k: v for k, v in STILL.items()},
                           creature=DOG, period=H, **params)
        return blocks.Stepper(blk)
    return make


def expected_state(psi: float) -> int:
    """Figure 4 at rest in the walk (duty 0.75): stance, then lift until the middle of the
    swing (psi 0.875), then move to the set-down point until the next stance begins."""
    return STANCE if psi < 0.75 else LIFT if psi < 0.875 else PLACE


def test_every_leg_runs_4_1_2_4_on_time_in_the_papers_order(gait):
    g = gait()
    transitions = {leg: [] for leg in LEGS}
    before = list(g.state.d["state"])
    for _ in range(2 * STRIDE):
        d = g.update(**STILL)
        k = g.k
        for i, leg in enumerate(LEGS):
            psi = (k / STRIDE - WALK_OFFSET[leg]) % 1.0
            assert d["psi"][i] == psi
            assert d["state"][i] == expected_state(psi), (leg, k)
            if d["state"][i] != before[i]:
                transitions[leg].append((k, before[i], d["state"][i]))
        assert sum(st != STANCE for st in d["state"]) <= 1     # the walk: one foot up at a time
        before = list(d["state"])
    # LF: offset 0, lifts at psi 0.75 (k = 384), reaches the middle of its swing at 448, down at 512
    assert transitions["LF"][:3] == [(384, STANCE, LIFT), (448, LIFT, PLACE), (512, PLACE, STANCE)]
    assert transitions["RF"][:3] == [(128, STANCE, LIFT), (192, LIFT, PLACE), (256, PLACE, STANCE)]
    assert transitions["LH"][:3] == [(256, STANCE, LIFT), (320, LIFT, PLACE), (384, PLACE, STANCE)]
    # RH starts lifted (its phase is 0.75 at t = 0)
    assert transitions["RH"][:3] == [(64, LIFT, PLACE), (128, PLACE, STANCE), (512, STANCE, LIFT)]
    lifts = sorted((k, leg) for leg, ts in transitions.items() for k, a, b in ts if b == LIFT)
    assert [leg for _, leg in lifts[:4]] == ["RF", "LH", "LF", "RH"]     # LF -> RH -> RF -> LH, cyclic
    assert g.events == [] and int(g.output(**STILL)[6]) == 0            # no jams


def test_outputs_follow_the_automaton(gait):
    g = gait()
    for _ in range(416):                      # LF half way between lift-off (384) and mid-swing (448)
        g.update(**STILL)
    contact, p_feet, leg_state, leg_phase, gait_index, freq, jams, v_body_d = g.output(**STILL)
    np.testing.assert_array_equal(leg_state, [LIFT, STANCE, STANCE, STANCE])
    np.testing.assert_array_equal(contact, leg_state == STANCE)
    np.testing.assert_array_equal(leg_phase, [(416 / STRIDE - WALK_OFFSET[leg]) % 1.0 for leg in LEGS])
    assert gait_index == 0.0 and freq == 0.5 and jams == 0
    # the swing foot is a quarter into its swing: lifted swing_height * (1 - cos(pi / 4)) / 2 ...
    assert p_feet[0, 2] == pytest.approx(DOG["swing_height"] * 0.5 * (1 - math.cos(math.pi / 4)), rel=1e-12)
    np.testing.assert_array_equal(p_feet[1:, 2], 0.0)   # ... the stance feet on the flat ground
    # a stance foot rests at its stance offset under its hip (at rest, no velocity correction)
    hip = np.array(DOG["legs"][1]["hip"][:2]) + np.array(DOG["legs"][1]["stance_offset"])
    np.testing.assert_allclose(p_feet[1, :2], hip, atol=1e-15)


@pytest.mark.parametrize("jump, jams", [
    ((0.35, 0.0), False),     # the feet end 0.35 m behind their hips: inside reach.backward 0.36
    ((0.37, 0.0), True),      # 0.37 m: out of range
    ((-0.37, 0.0), True),     # ahead of the hips, past reach.forward 0.36
    ((0.0, 0.15), False),     # sideways, inside reach.lateral 0.16
    ((0.0, -0.17), True),
])
def test_a_hip_leaving_its_range_jams_the_stance_legs_and_they_recover(gait, jump, jams):
    """4 -> 3 when a planted foot leaves the hip's operational range; 3 -> 4 after
    jam_recovery_time (exactly 32 steps), the foot put back under its hip."""
    g = gait(jam_recovery_time=32 * H)
    for _ in range(100):                      # LF, RF and LH stand; RH moves to its set-down point
        g.update(**STILL)
    moved = dict(STILL, c=np.array([jump[0], jump[1], 0.5]))
    d = g.update(**moved)
    if not jams:
        assert d["state"] == [STANCE, STANCE, STANCE, PLACE] and g.events == []
        return
    assert d["state"] == [JAMMED, JAMMED, JAMMED, PLACE] and d["jam_count"] == 3
    assert g.events == [{"t": 100 * H, "block": "blk", "message": "jammed: LF, RF, LH"}]
    for _ in range(31):                       # lifted, moving back toward the centre; RH sets down at 128
        d = g.update(**moved)
        assert d["state"][:3] == [JAMMED] * 3
        assert not g.output(**moved)[0][:3].any()
    assert d["state"][3] == STANCE
    d = g.update(**moved)                     # the 32nd step: safe again
    assert d["state"] == [STANCE] * 4 and d["jam_count"] == 3
    _, p_feet, *_ = g.output(**moved)
    offsets = np.array([np.array(leg["hip"][:2]) + leg["stance_offset"] for leg in DOG["legs"]])
    np.testing.assert_allclose(p_feet[:, :2], offsets + jump, atol=1e-12)
    np.testing.assert_array_equal(p_feet[:, 2], 0.0)
    # and the automaton runs on: RF, whose lift was due at 128, lifts at once
    assert g.update(**moved)["state"] == [STANCE, LIFT, STANCE, STANCE]


def test_a_jam_in_mid_stride_lifts_only_the_feet_that_were_down(gait):
    g = gait(jam_recovery_time=32 * H)
    for _ in range(416):                      # LF in the air (lift), the others down
        g.update(**STILL)
    d = g.update(**dict(STILL, c=np.array([0.0, 0.2, 0.5])))
    assert d["state"] == [LIFT, JAMMED, JAMMED, JAMMED] and d["jam_count"] == 3
    assert g.events[0]["message"] == "jammed: RF, LH, RH"


# ---- the motion command -----------------------------------------------------------------
@pytest.fixture
def command(blocks):
    def make(**params):
        return blocks.build("gait.MotionCommand", {}, **params)
    return make


def call(blk, t):
    return blk.output(t, (), None, None)


def test_motion_command_interpolates_its_tables_and_their_slopes(command):
    blk = command(speed=[[0.0, 0.0], [2.0, 1.0]], heading=[[0.0, 0.0], [1.0, 0.5], [3.0, 0.5]])
    v_d, yaw_d, speed, a_d, yaw_rate_d = call(blk, 0.5)
    v, yaw, dv, dyaw = 0.25, 0.25, 0.5, 0.5
    assert (speed, yaw_d, yaw_rate_d) == (v, yaw, dyaw)
    np.testing.assert_allclose(v_d, [v * math.cos(yaw), v * math.sin(yaw)], rtol=1e-15)
    np.testing.assert_allclose(a_d, [dv * math.cos(yaw) - v * dyaw * math.sin(yaw),
                                     dv * math.sin(yaw) + v * dyaw * math.cos(yaw)], rtol=1e-15)
    # a_d is the time derivative of v_d (central difference, inside one segment of each table)
    eps = 1e-6
    np.testing.assert_allclose(a_d, (call(blk, 0.5 + eps)[0] - call(blk, 0.5 - eps)[0]) / (2 * eps), atol=1e-8)
    # at a knot the slope is the next segment's; beyond the tables' ends values hold, slopes are 0
    assert call(blk, 1.0)[4] == 0.0 and call(blk, 1.0)[1] == 0.5
    v_d, yaw_d, speed, a_d, yaw_rate_d = call(blk, 5.0)
    assert (speed, yaw_d, yaw_rate_d) == (1.0, 0.5, 0.0)
    np.testing.assert_array_equal(a_d, [0.0, 0.0])
    assert call(blk, -1.0)[2] == 0.0


def test_motion_command_limits_the_turn_rate_of_its_feed_forward(command):
    blk = command(speed=[[0.0, 1.0]], heading=[[0.0, 0.0], [0.1, math.pi / 2]], max_turn_rate=1.5)
    v_d, yaw_d, speed, a_d, yaw_rate_d = call(blk, 0.05)
    assert yaw_d == pytest.approx(math.pi / 4, abs=1e-15) and yaw_rate_d == 1.5   # the table turns at 15.7 rad/s
    np.testing.assert_allclose(a_d, [-1.5 * math.sin(yaw_d), 1.5 * math.cos(yaw_d)], rtol=1e-14)


def test_motion_command_refuses_tables_that_go_back_in_time(command):
    with pytest.raises(DiagramError, match="times increasing"):
        command(speed=[[1.0, 0.0], [0.5, 1.0]])


# ---- balance on a line or a point of support (balance: capture) ---------------------------
BIPED = creature_to_dict(parse_creature(load_file(shipped.path("creatures", "biped.yaml"))))


@pytest.fixture
def biped(blocks):
    def make(**params):
        still = dict(STILL, c=np.array([0.0, 0.0, 1.0]), slip=np.zeros(2, bool), f_cmd=np.zeros((2, 3)))
        blk = blocks.build("gait.GaitController", still, creature=BIPED, period=H, **params)
        return blocks.Stepper(blk), still
    return make


def test_capture_placement_sets_the_swing_foot_off_the_predicted_capture_point(biped):
    """R in swing over L: the set-down point is the capture point the pendulum over L reaches
    at touchdown (xi(tau) = p + (xi - p) e^(w tau), the LIP's closed form), b_lat outward
    and b_fwd back (W / (E + 1), L / (E - 1) with E = e^(w T), T = 1 / (2 f))."""
    g, _ = biped(balance="capture", k_velocity=0.0)
    blk = g.block
    w = math.sqrt(9.81 / 1.0)
    c, v, vd = np.array([0.02, 0.01]), np.array([0.5, -0.15]), 0.6
    left = (0.0, 0.1)
    freq, duty, psi_r = 1.2, 0.6, 0.8
    tau = (1 - psi_r) / freq
    set_down = [(9.0, 9.0), (9.0, 9.0)]
    neutral = [(c[0], c[1] + 0.1), (c[0], c[1] - 0.1)]
    foot = [[*left, 0.0], [0.0, -0.1, 0.05]]
    blk._capture_set_down(set_down, neutral, [STANCE, PLACE], foot, [0.3, psi_r], duty, freq, c[0], c[1],
                          v[0], v[1], 1.0, 0.0, vd, 0.0, 0.0, 0.0)
    assert set_down[0] == (9.0, 9.0)                                  # the stance foot's is not touched
    xi_T = np.array(left) + (c + v / w - np.array(left)) * math.exp(w * tau)
    T = 1 / (2 * freq)
    E = math.exp(w * T)
    expected = xi_T + np.array([-vd * T / (E - 1), -0.2 / (E + 1)])
    assert set_down[1] == pytest.approx(tuple(expected), abs=1e-9)
    # a faster sideways fall puts the foot further out, by (1 + sinh/cosh terms) e^(w tau) / w
    set_down2 = [(9.0, 9.0), (9.0, 9.0)]
    blk._capture_set_down(set_down2, neutral, [STANCE, PLACE], foot, [0.3, psi_r], duty, freq, c[0], c[1],
                          v[0], v[1] - 0.05, 1.0, 0.0, vd, 0.0, 0.0, 0.0)
    assert set_down2[1][1] - set_down[1][1] == pytest.approx(-0.05 / w * math.exp(w * tau), abs=1e-9)


def test_the_weight_shifts_over_the_remaining_foot_before_the_lift_off(biped):
    """At rest between the feet the biped's R is due to lift at phase 0.1 of the clock, but
    the clock holds there (R stays down) while the capture point is not within
    shift_tolerance x b_lat of its target, b_lat inside the L foot; once it is, R lifts."""
    g, still = biped(balance="capture")
    blk = g.block
    for _ in range(400):
        d = g.update(**still)
    freq = d["freq"]
    assert d["phi"] == pytest.approx(0.1, abs=freq * H)            # held at R's lift-off
    assert d["state"] == [STANCE, STANCE]
    w = math.sqrt(9.81)
    b_lat = 0.2 / (math.exp(w / (2 * freq)) + 1)                   # W / (E + 1), T = 1 / (2 f)
    tx, ty, b = blk._shift_target(0.0, 0.0, [(0.0, 0.1)], [[0.0, -0.1, 0.0]], [1], freq)
    assert (tx, ty) == pytest.approx((0.0, 0.1 - b_lat)) and b == pytest.approx(b_lat)
    assert 0.0 < ty < 0.1                                           # inside, between the feet, near L
    # the body moving toward L with its capture point on the target: R lifts
    moving = dict(still, c=np.array([0.0, 0.02, 1.0]), c_dot=np.array([0.0, (ty - 0.02) * w, 0.0]))
    for _ in range(3):
        d = g.update(**moving)
    assert d["state"][1] == LIFT and d["phi"] > 0.1
    # balance off: the same standing biped lifts R on time (phase 0.1 at step 26)
    g, still = biped()
    for _ in range(50):
        d = g.update(**still)
    assert d["state"][1] != STANCE


def test_the_clock_waits_at_most_max_wait_for_the_weight_shift(biped):
    """The standing biped's R waits at its lift-off (above) with no limit; with max_wait
    0.1 s the clock holds 0.1 s there (26 steps of 1/256 s), then R lifts."""
    g, still = biped(balance="capture", max_wait=0.1)
    held = 0
    for _ in range(400):
        d = g.update(**still)
        if d["state"][1] != STANCE:
            break
        held += d["waited"] > 0.0
    assert d["state"][1] == LIFT and held == math.ceil(0.1 / H)


def test_the_speed_integral_moves_the_set_down_point_forward_over_a_point(biped):
    """Over a point the set-down point moves along the heading by the integral's share
    k_speed_integral x integral, exactly (inside the reach); the body's command drops by
    k_body_speed_integral x the integral, along the heading."""
    g, _ = biped(balance="capture", k_velocity=0.0)
    blk = g.block
    yaw = 0.3
    cyaw, syaw = math.cos(yaw), math.sin(yaw)
    args = ([(0.02, 0.1), (0.02, -0.1)], [STANCE, PLACE], [[0.0, 0.1, 0.0], [0.0, -0.1, 0.05]], [0.3, 0.8],
            0.6, 1.2, 0.02, 0.01, 0.5, -0.05, cyaw, syaw, 0.6 * cyaw, 0.6 * syaw, 0.0, 0.0)
    plain, shifted = [(9.0, 9.0)] * 2, [(9.0, 9.0)] * 2
    blk._capture_set_down(plain, *args)
    blk._capture_set_down(shifted, *args, 0.03)
    assert np.subtract(shifted[1], plain[1]) == pytest.approx((0.03 * cyaw, 0.03 * syaw), abs=1e-12)
    # the body: 2 s walking 0.1 m/s slow (within the integrating band) with k_body 1.5
    g, still = biped(balance="capture", k_body_speed_integral=1.5, k_speed_integral=0.0)
    v_d = np.array([0.5, 0.0])
    moving = dict(still, c_dot=np.array([0.4, 0.0, 0.0]), v_d=v_d)
    for _ in range(400):
        d = g.update(**moving)
    assert d["speed_int"] == pytest.approx(-0.1 * 400 * H, rel=1e-9)
    base = biped(balance="capture", k_speed_integral=0.0)[0]
    for _ in range(400):
        d0 = base.update(**moving)
    assert np.subtract(d["v_body"], d0["v_body"]) == pytest.approx((1.5 * 0.1 * 400 * H, 0.0), abs=1e-9)


def test_over_a_line_the_swing_foot_goes_raiberts_way_along_and_captures_across(blocks):
    """The three-legged dog with LF up over the line RF-H: along the heading the set-down
    point stays Raibert's, across it it is the neutral foot's lateral offset about the
    capture point the pendulum over the line's nearest point reaches at touchdown."""
    tripod = creature_to_dict(parse_creature(load_file(shipped.path("creatures", "tripod_dog.yaml"))))
    still = dict(STILL, slip=np.zeros(3, bool), f_cmd=np.zeros((3, 3)))
    blk = blocks.build("gait.GaitController", still, creature=tripod, period=H, balance="capture")
    w = math.sqrt(9.81 / 0.5)
    c, v = np.array([0.01, 0.0]), np.array([0.5, 0.12])
    foot = [[0.3, 0.12, 0.0], [0.2, -0.09, 0.0], [-0.2, 0.0, 0.0]]        # LF up; RF, H down
    raibert = (0.33, 0.07)
    set_down = [raibert, (9.0, 9.0), (9.0, 9.0)]
    neutral = [(c[0] + 0.2, c[1] + 0.09), (c[0] + 0.2, c[1] - 0.09), (c[0] - 0.2, c[1])]
    freq, psi = 1.5, [0.9, 0.3, 0.6]
    blk._capture_set_down(set_down, neutral, [PLACE, STANCE, STANCE], foot, psi, 0.8, freq, c[0], c[1],
                          v[0], v[1], 1.0, 0.0, 0.6, 0.0, 0.0, 0.0)
    # the line RF-H's point nearest the c.o.g., and the capture point over it at touchdown
    a, b = np.array([0.2, -0.09]), np.array([-0.2, 0.0])
    s_ = np.dot(c - a, b - a) / np.dot(b - a, b - a)
    p = a + s_ * (b - a)
    tau = (1 - psi[0]) / freq
    xi_T = p + (c + v / w - p) * math.exp(w * tau)
    assert set_down[0] == pytest.approx((raibert[0], xi_T[1] + 0.09), abs=1e-9)
    assert set_down[1:] == [(9.0, 9.0), (9.0, 9.0)]


# ---- standing (stand_speed) -----------------------------------------------------------------
def test_below_stand_speed_the_swing_foot_sets_down_and_the_clock_waits_with_every_foot_down(gait):
    """At rest with stand_speed 0.05 m/s: RH (lifted at the start) sets down on time at step
    128, RF, due to lift then (phase 0.75), stays down, and from then on the clock holds at
    0.25 with all four feet down; a command of 0.1 m/s starts it again where it stopped,
    RF lifting first. Without stand_speed RF lifts at 128 (the first test)."""
    g = gait(stand_speed=0.05)
    for _ in range(128):
        d = g.update(**STILL)
    assert d["state"] == [STANCE] * 4 and d["phi"] == 128 / STRIDE
    psi = list(d["psi"])
    feet = np.array(d["foot"])
    for _ in range(2000):                    # 7.8 s: the clock, the phases and the feet hold
        d = g.update(**STILL)
    assert d["state"] == [STANCE] * 4 and d["phi"] == 128 / STRIDE and list(d["psi"]) == psi
    np.testing.assert_array_equal(np.array(d["foot"]), feet)
    d = g.update(**dict(STILL, v_d=np.array([0.1, 0.0])))
    assert d["state"] == [STANCE, LIFT, STANCE, STANCE] and d["phi"] == 129 / STRIDE
    # the body's own speed along its heading above stand_speed walks too (sideways it does not)
    g = gait(stand_speed=0.05)
    for _ in range(129):
        g.update(**STILL)
    assert g.update(**dict(STILL, c_dot=np.array([0.0, 0.2, 0.0])))["state"] == [STANCE] * 4
    assert g.update(**dict(STILL, c_dot=np.array([0.06, 0.0, 0.0])))["state"][1] == LIFT


@pytest.mark.slow
def test_the_live_dog_stands_at_zero_throttle_and_walks_off_when_told():
    """dog_live (stand_speed 0.05) at zero throttle for 30 s: the body stays within a few cm
    of where it stood at 2 s (the sway toward the next support settles), no jam, every
    foot down; then a held throttle for 1 s (desired speed 0.6 m/s): it walks off and
    tracks the command. With stand_speed 0 the same 30 s step in place at 0.5 Hz: the
    body drifts metres and legs jam."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.session import Session

    def stand_30_s(**settings):
        s = Session(load_diagram("dog_live"))
        for key, value in settings.items():
            s.set(key, value)
        s.advance_to(30.0)
        return s, s.result()

    s, r = stand_30_s()
    t, c = np.asarray(r.t), np.asarray(r["body.c"])
    drift = np.hypot(*(c[t >= 2.0, :2] - c[np.searchsorted(t, 2.0), :2]).T).max()
    assert drift < 0.03
    assert np.asarray(r["gait.jams"])[-1] == 0
    assert np.all(np.asarray(r["gait.leg_state"])[t >= 2.0] == STANCE)
    s.set_input("command.throttle", 1.0)
    s.advance_to(31.0)
    s.set_input("command.throttle", 0.0)
    s.advance_to(36.0)
    r = s.result()
    t, v = np.asarray(r.t), np.asarray(r["body.c_dot"])
    late = t >= 34.0
    assert np.asarray(r["command.speed"])[late] == pytest.approx(0.6, abs=1e-9)
    assert np.hypot(v[late, 0], v[late, 1]) == pytest.approx(0.6, abs=0.03)
    assert np.asarray(r["gait.jams"])[-1] == 0 and np.any(np.asarray(r["gait.leg_state"])[late] != STANCE)
    # off, the walk steps in place: the body drifts and legs jam
    _, r = stand_30_s(**{"gait.stand_speed": 0.0})
    c = np.asarray(r["body.c"])
    assert np.hypot(*(c[-1, :2] - c[0, :2])) > 0.5 and np.asarray(r["gait.jams"])[-1] > 0


@pytest.mark.parametrize("start_gait", [0, 1])
def test_on_flat_ground_only_the_swing_legs_are_worked_out_to_the_same_automaton(blocks, start_gait):
    """On flat ground a foot that is down and stays down is done after its reach check (no
    set-down point, no terrain); on any other ground every leg's set-down point is worked
    out and the terrain asked under all of them. A ramp of angle 0 is level ground of the
    other kind: step for step the same states, feet, phases and sway, through turns, a
    change of gait, slips (feet sliding along their push) and jams."""
    level = {"kind": "ramp", "angle": 0.0, "x_start": 1.0, "x_end": 2.0}
    g_flat, g_level = (blocks.Stepper(blocks.build("gait.GaitController", dict(STILL), creature=DOG, period=H,
                                                   terrain=terrain, start_gait=start_gait, jam_recovery_time=32 * H))
                       for terrain in ({"kind": "flat"}, level))
    assert g_flat.block._flat_z == 0.0 and g_level.block._flat_z is None
    rng = np.random.default_rng(21)
    c = np.array([0.0, 0.0, 0.5])
    seen, blended = set(), [False, False]
    for k in range(800):
        speed = 0.3 + 2.0 * k / 800                                   # walk to trot (and back for start_gait 1)
        yaw = 0.4 * math.sin(k * H)
        c_dot = np.array([speed * math.cos(yaw), speed * math.sin(yaw), 0.0])
        c = c + H * c_dot
        if k in (300, 600):
            c = c + [0.0, 0.25, 0.0]                                   # a shove: the planted feet jam
        u = dict(c=c, c_dot=c_dot, rpy=np.array([0.02, -0.03, yaw]), omega=np.array([0.1, -0.2, 0.4 * math.cos(k * H)]),
                 v_d=0.9 * c_dot[:2], slip=rng.random(4) < 0.1, f_cmd=rng.normal(0.0, 50.0, (4, 3)))
        a, b = g_flat.update(**u), g_level.update(**u)
        assert a == b, k
        seen.update(a["state"])
        blended[a["beta"] % 1.0 != 0.0] = True
        for x, y in zip(g_flat.output(**u), g_level.output(**u)):
            np.testing.assert_array_equal(x, y)
    assert seen == {STANCE, LIFT, PLACE, JAMMED} and a["jam_count"] > 0 and g_flat.events == g_level.events
    assert blended[0] and blended[1]                                  # a fractional gait index on the way
