"""The locomotion metric on synthetic runs with known answers (gait tables of the dog)."""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from gaitflow.blocks.locomotion import metrics as lm
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file
from gaitflow.solvers.metrics import compute_metrics

DOG = creature_to_dict(parse_creature(load_file(shipped.path("creatures", "dog.yaml"))))
LEGS = ["LF", "RF", "LH", "RH"]          # the dog's leg order
DT = 0.01                                # log step, s
STEPS = 100                              # samples per stride at 1 Hz
WALK = {"LF": 0.0, "RH": 0.25, "RF": 0.5, "LH": 0.75}
TROT = {"LF": 0.0, "RH": 0.0, "RF": 0.5, "LH": 0.5}
# feet in a rectangle around the c.o.g. (LF, RF, LH, RH), relative to c, m
CORNERS = np.array([[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]])


class FakeResult:
    def __init__(self, t, signals, status="ok", message="", creature=DOG, gait_block="gait", metrics=()):
        self.t = np.asarray(t, float)
        self.signals = dict(signals)
        self.status = status
        self.message = message
        blocks = {gait_block: SimpleNamespace(p=SimpleNamespace(creature=creature))}
        self.diagram = SimpleNamespace(blocks=blocks, metrics=list(metrics))

    def __getitem__(self, key):
        return self.signals[key]


def contact_pattern(n, offsets, duty, shift=None):
    """(n, 4) bool: each leg lifts at its offset (fraction of a 1 Hz stride) and swings 1 - duty.

    Integer sample arithmetic, so the pattern is exact: shift adds whole samples per leg.
    """
    i = np.arange(n)[:, None]
    off = np.array([round(offsets[leg] * STEPS) + (shift or {}).get(leg, 0) for leg in LEGS])[None, :]
    return ((i - off) % STEPS) >= round((1 - duty) * STEPS)


def walk_run(seconds=12.0, c_offset=(0.0, 0.0), offsets=WALK, duty=0.75, gait_index=0.0, **kw):
    n = int(round(seconds / DT)) + 1
    t = np.arange(n) * DT
    contact = contact_pattern(n, offsets, duty, kw.pop("shift", None))
    c = np.zeros((n, 3))
    c[:, 0] = 0.5 * t                        # walking forward at 0.5 m/s
    c[:, 2] = 0.5
    feet = np.zeros((n, 4, 3))
    feet[:, :, :2] = c[:, None, :2] - np.asarray(c_offset)[None, None, :] + CORNERS[None]
    signals = {
        "gait.contact": contact,
        "gait.leg_state": np.where(contact, 4, 1),
        "gait.gait": np.full(n, float(gait_index)),
        "gait.jams": np.zeros(n, int),
        "gait.p_feet": feet,
        "body.c": c,
        "body.c_dot": np.tile([0.5, 0.0, 0.0], (n, 1)),
        "body.rpy": np.zeros((n, 3)),
        "command.v_d": np.tile([0.5, 0.0], (n, 1)),
        "command.yaw_d": np.zeros(n),
        "clearance.clearance": np.full(n, 0.2),
        "contact.slip": np.zeros((n, 4), bool),
        "lp.residual": np.zeros(n),
        "legs.reach_error": np.zeros((n, 4)),
    }
    return t, signals


def run(t, signals, **kw):
    metric_args = kw.pop("args", {})
    return lm.locomotion(FakeResult(t, signals, **kw), **metric_args)


def assert_json_clean(out):
    json.dumps(out, allow_nan=False)      # raises on NaN/inf and on numpy types

    def walk(v):
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
        else:
            assert v is None or type(v) in (bool, int, float, str), type(v)
    walk(out)


# ---- walk --------------------------------------------------------------------------------
def test_walk_duty_order_frequency_feet():
    out = run(*walk_run())
    assert out["duty_factor"] == pytest.approx({leg: 0.75 for leg in LEGS}, abs=1e-9)
    assert out["lift_order"] == ["LF", "RH", "RF", "LH"]
    assert out["stride_frequency_hz"] == pytest.approx(1.0, abs=1e-9)
    assert out["min_feet_down"] == 3
    assert out["diagonal_lift_lag"] is None        # the walk has no legs sharing a phase
    assert out["fell"] is False
    assert out["jams"] == 0 and out["jams_recovered"] is True
    assert out["slip_fraction"] == 0.0
    assert out["gait_switches"] == [{"t": 0.0, "gait": "walk"}]
    assert out["speed_error_max_pct"] is None
    assert out["locomotion_notes"] == []
    assert_json_clean(out)


def test_lift_order_starts_at_first_leg_and_follows_the_table():
    other = {"LF": 0.0, "RF": 0.25, "RH": 0.5, "LH": 0.75}   # a different sequence must show
    out = run(*walk_run(offsets=other))
    assert out["lift_order"] == ["LF", "RF", "RH", "LH"]
    # the window starts mid-stride (RF lifts first in it): the order still starts at LF
    out = run(*walk_run(), args={"settle": 2.3})
    assert out["lift_order"] == ["LF", "RH", "RF", "LH"]


def test_duty_factor_measures_whole_strides_in_the_window():
    out = run(*walk_run(duty=0.6), args={"window": [2.05, 7.7]})
    assert out["duty_factor"] == pytest.approx({leg: 0.6 for leg in LEGS}, abs=1e-9)
    assert out["min_feet_down"] == 2


def test_static_stability_with_feet_in_a_rectangle():
    # c centred: a three-foot triangle has c on its hypotenuse; on the edge counts as inside
    out = run(*walk_run())
    assert out["static_stability_fraction"] == pytest.approx(1.0)
    # c 5 cm forward: inside while a hind foot swings, outside while a front foot swings
    # (a window of whole strides: 1000 samples)
    whole = {"window": [2.0, 11.995]}
    out = run(*walk_run(c_offset=(0.05, 0.0)), args=whole)
    assert out["static_stability_fraction"] == pytest.approx(0.5, abs=1e-9)
    # c 5 cm to the left: the remaining triangle's diagonal runs through the centre, so c is
    # outside whenever a left foot is lifted
    out = run(*walk_run(c_offset=(0.0, 0.05)), args=whole)
    assert out["static_stability_fraction"] == pytest.approx(0.5, abs=1e-9)
    # c outside the rectangle altogether
    out = run(*walk_run(c_offset=(0.5, 0.0)))
    assert out["static_stability_fraction"] == 0.0


def test_static_stability_counts_two_feet_as_outside_and_is_per_gait():
    t, s = walk_run(offsets=TROT, duty=0.5)
    out = run(t, s)                              # gait index 0 (walk) with two feet down
    assert out["static_stability_fraction"] == 0.0
    out = run(*walk_run(gait_index=1.0))         # three feet down, in the gait named trot
    assert out["static_stability"] == {"trot": pytest.approx(1.0)}
    assert out["static_stability_fraction"] == pytest.approx(1.0)   # the gait used most


# ---- trot --------------------------------------------------------------------------------
def test_trot_duty_and_diagonal_lag():
    out = run(*walk_run(offsets=TROT, duty=0.5, gait_index=1.0))
    assert out["duty_factor"] == pytest.approx({leg: 0.5 for leg in LEGS}, abs=1e-9)
    assert out["diagonal_lift_lag"] == pytest.approx(0.0, abs=1e-9)
    assert out["min_feet_down"] == 2
    assert out["stride_frequency_hz"] == pytest.approx(1.0)
    assert out["static_stability"] == {"trot": 0.0}
    assert out["gait_switches"] == [{"t": 0.0, "gait": "trot"}]
    assert_json_clean(out)


def test_diagonal_lag_sees_a_late_partner():
    # RH lifts 8 samples (0.08 of a 1 s stride) after LF; RF and LH stay together. The figure
    # is the median over all pairs' lift-offs: ten of each pair in [2, 11.9] s -> halfway
    out = run(*walk_run(offsets=TROT, duty=0.5, gait_index=1.0, shift={"RH": 8}),
              args={"window": [2.0, 11.9]})
    assert out["diagonal_lift_lag"] == pytest.approx(0.04, abs=1e-9)
    out = run(*walk_run(offsets=TROT, duty=0.5, gait_index=1.0, shift={"RH": 8, "LH": 8}))
    assert out["diagonal_lift_lag"] == pytest.approx(0.08, abs=1e-9)


# ---- gait switches -----------------------------------------------------------------------
def test_gait_switch_walk_to_trot_at_5s():
    t, s = walk_run()
    s["gait.gait"] = np.where(t >= 5.0 - 1e-9, 1.0, 0.0)
    out = run(t, s)
    assert out["gait_switches"] == [{"t": 0.0, "gait": "walk"}, {"t": 5.0, "t_mid": 5.0, "gait": "trot"}]
    # a continuous blend starts at 4.5, crosses 0.5 at t = 5; back from 8.5, crossing at 9
    s["gait.gait"] = np.interp(t, [4.5, 5.5, 8.5, 9.5], [0.0, 1.0, 1.0, 0.0])
    out = run(t, s)
    sw = out["gait_switches"]
    assert [x["gait"] for x in sw] == ["walk", "trot", "walk"]
    assert sw[1]["t"] == pytest.approx(4.5, abs=DT + 1e-9)
    assert sw[1]["t_mid"] == pytest.approx(5.0, abs=DT + 1e-9)
    assert sw[2]["t"] == pytest.approx(8.5, abs=DT + 1e-9)
    assert sw[2]["t_mid"] == pytest.approx(9.0, abs=DT + 1e-9)
    # halfway through a blend counts as the new gait (round half up, not numpy's half to even)
    s["gait.gait"] = np.where(t >= 5.0 - 1e-9, 0.5, 0.0)
    assert run(t, s)["gait_switches"] == [{"t": 0.0, "gait": "walk"}, {"t": 5.0, "t_mid": 5.0, "gait": "trot"}]
    assert_json_clean(out)


def test_speed_error_around_a_switch():
    t, s = walk_run()
    s["gait.gait"] = np.where(t >= 5.0 - 1e-9, 1.0, 0.0)
    s["command.v_d"] = np.tile([1.0, 0.0], (len(t), 1))
    speed = np.ones_like(t)
    speed[np.abs(t - 5.5) < 1e-6] = 0.8        # 20 % during the switch window [4, 7]
    speed[np.abs(t - 8.0) < 1e-6] = 0.5        # 50 % outside it: not counted
    s["body.c_dot"] = np.stack([speed, np.zeros_like(t), np.zeros_like(t)], axis=1)
    out = run(t, s)
    assert out["speed_error_max_pct"] == pytest.approx(20.0, abs=1e-9)
    # a slow command is left out
    s["command.v_d"] = np.tile([0.2, 0.0], (len(t), 1))
    s["body.c_dot"] = np.tile([0.2, 0.0, 0.0], (len(t), 1))
    s["body.c_dot"][np.abs(t - 5.5) < 1e-6, 0] = 0.1
    assert run(t, s)["speed_error_max_pct"] is None


# ---- speed, heading ------------------------------------------------------------------------
def test_speeds_and_heading_error():
    t, s = walk_run()
    n = len(t)
    s["body.c_dot"] = np.tile([0.6, 0.8, 0.3], (n, 1))      # |xy| = 1.0 (z ignored)
    s["command.v_d"] = np.tile([1.2, 0.0], (n, 1))
    yaw_d = np.zeros(n)
    yaw = np.where(np.arange(n) % 2 == 0, 0.1, -0.1)
    s["command.yaw_d"] = yaw_d
    s["body.rpy"] = np.stack([np.zeros(n), np.zeros(n), yaw], axis=1)
    out = run(t, s)
    assert out["mean_speed"] == pytest.approx(1.0)
    assert out["commanded_speed"] == pytest.approx(1.2)
    # along the heading (yaw +-0.1 by turns: the sideways parts cancel), not the path speed
    assert out["forward_speed"] == pytest.approx(0.6 * math.cos(0.1), rel=1e-3)
    assert out["speed_error_pct"] == pytest.approx(100 * (1.2 - 0.6 * math.cos(0.1)) / 1.2, rel=1e-3)
    assert out["heading_error_rms_deg"] == pytest.approx(math.degrees(0.1))
    # across the +-pi seam the error is the short way round
    s["command.yaw_d"] = np.full(n, -math.pi + 0.05)
    s["body.rpy"][:, 2] = math.pi - 0.05
    assert run(t, s)["heading_error_rms_deg"] == pytest.approx(math.degrees(0.1))


def test_window_limits_the_means():
    t, s = walk_run()
    n = len(t)
    s["body.c_dot"] = np.tile([1.0, 0.0, 0.0], (n, 1))
    s["body.c_dot"][t > 6.0 + 1e-9, 0] = 3.0
    out = run(t, s, args={"window": [3.0, 6.0]})
    assert out["mean_speed"] == pytest.approx(1.0)
    assert out["locomotion_window"] == [3.0, 6.0]
    out = run(t, s, args={"settle": 6.5})
    assert out["mean_speed"] == pytest.approx(3.0)


# ---- falls, jams, slip, LP ---------------------------------------------------------------
def test_fell_by_status_and_by_clearance():
    t, s = walk_run()
    assert run(t, s)["fell"] is False
    out = run(t, s, status="stopped", message="block 'clearance', t = 4.2 s: the body fell (clearance < 0.02 m)")
    assert out["fell"] is True
    assert run(t, s, status="stopped", message="reached the target")["fell"] is False
    assert run(t, s, status="failed", message="the body fell")["fell"] is False
    s["clearance.clearance"] = np.linspace(0.2, -0.05, len(t))
    out = run(t, s)
    assert out["fell"] is True
    assert out["min_body_clearance_m"] == pytest.approx(-0.05)


def test_min_clearance_is_over_the_whole_run():
    t, s = walk_run()
    s["clearance.clearance"] = np.where(np.abs(t - 0.5) < 1e-6, 0.03, 0.2)   # before settle
    assert run(t, s)["min_body_clearance_m"] == pytest.approx(0.03)


def test_jams_counted_and_recovered():
    t, s = walk_run()
    state = s["gait.leg_state"].copy()
    state[(t >= 3.0) & (t < 3.2), 1] = 3              # RF jams and recovers
    state[(t >= 6.0) & (t < 6.1), 2] = 3              # LH jams and recovers
    s["gait.leg_state"] = state
    s["gait.jams"] = (t >= 3.0).astype(int) + (t >= 6.0).astype(int)
    out = run(t, s)
    assert out["jams"] == 2 and out["jams_recovered"] is True
    state[t >= 11.0, 3] = 3                            # RH still jammed at the end
    s["gait.jams"] = s["gait.jams"] + (t >= 11.0)
    out = run(t, s)
    assert out["jams"] == 3 and out["jams_recovered"] is False
    assert isinstance(out["jams"], int)


def test_slip_fraction_over_stance_samples():
    t, s = walk_run()
    slip = np.zeros_like(s["gait.contact"])
    lf = s["gait.contact"][:, 0]
    # LF slips on every other stance sample; swing samples flagged too must not count
    slip[:, 0] = lf & (np.arange(len(t)) % 2 == 0)
    slip[~s["gait.contact"][:, 1], 1] = True
    s["contact.slip"] = slip
    out = run(t, s)
    steady = t >= 2.0
    stance = s["gait.contact"][steady]
    expect = (slip[steady] & stance).sum() / stance.sum()
    assert out["slip_fraction"] == pytest.approx(expect)
    assert out["slip_fraction"] == pytest.approx(0.125, abs=0.002)   # 1/2 of one leg in four


def test_lp_residual_figures():
    t, s = walk_run()
    r = np.zeros_like(t)
    steady = t >= 2.0 - 1e-9
    r[steady] = np.linspace(0.0, 10.0, steady.sum())
    r[~steady] = 100.0                                # transient, left out
    r[-1] = np.nan                                    # a failed solve, left out
    s["lp.residual"] = r
    out = run(t, s)
    finite = r[steady & np.isfinite(r)]
    assert out["lp_residual"]["mean"] == pytest.approx(finite.mean())
    assert out["lp_residual"]["p95"] == pytest.approx(np.percentile(finite, 95))
    assert out["lp_residual"]["max"] == pytest.approx(finite.max())
    assert_json_clean(out)


# ---- robustness ---------------------------------------------------------------------------
def test_missing_signals_give_nulls_and_notes():
    t, s = walk_run()
    out = run(t, {"gait.contact": s["gait.contact"]})
    assert out["duty_factor"] == pytest.approx({leg: 0.75 for leg in LEGS})
    for key in ("mean_speed", "commanded_speed", "speed_error_pct", "heading_error_rms_deg",
                "min_body_clearance_m", "jams", "jams_recovered", "slip_fraction", "gait_switches",
                "static_stability_fraction", "lp_residual", "speed_error_max_pct"):
        assert out[key] is None, key
    assert out["fell"] is False
    assert any("body.c_dot not logged" in note for note in out["locomotion_notes"])
    assert any("lp.residual not logged" in note for note in out["locomotion_notes"])
    assert_json_clean(out)


def test_no_nan_in_a_short_or_empty_window():
    t, s = walk_run(seconds=1.0)                       # ends before settle
    out = run(t, s)
    assert out["mean_speed"] is None and out["min_feet_down"] is None
    assert out["stride_frequency_hz"] is None
    assert out["min_body_clearance_m"] == pytest.approx(0.2)
    assert out["locomotion_notes"]
    assert_json_clean(out)
    s["command.v_d"] = np.zeros((len(t), 2))           # zero command: no division
    out = run(t, s, args={"settle": 0.0})
    assert out["speed_error_pct"] is None
    assert_json_clean(out)


def test_other_block_names():
    t, s = walk_run()
    renamed = {k.replace("gait.", "gc.").replace("body.", "dog.", 1): v for k, v in s.items()}
    out = run(t, renamed, gait_block="gc", args={"gait": "gc", "body": "dog"})
    assert out["lift_order"] == ["LF", "RH", "RF", "LH"]
    assert out["mean_speed"] == pytest.approx(0.5)


def test_registered_and_merged_by_compute_metrics():
    t, s = walk_run()
    result = FakeResult(t, s, metrics=[{"locomotion": {"settle": 2.0}}])
    out = compute_metrics(result)
    assert "locomotion_error" not in out
    assert out["duty_factor"]["LF"] == pytest.approx(0.75)
    assert_json_clean(out)


# ---- forward speed, reach, flight, fall diagnosis (issue 14) --------------------------------
def test_forward_speed_of_a_swaying_gait_is_its_displacement_over_time():
    """A body that sways sideways (0.05 m/s amplitude at 0.83 Hz) while it moves 0.1 m/s
    forward: the path speed is more than 0.1, the forward speed is the forward displacement
    over the time, and the speed error is measured on it."""
    t, s = walk_run()
    n = len(t)
    vy = 0.05 * np.sin(2 * np.pi * 0.83 * t)
    s["body.c_dot"] = np.column_stack([np.full(n, 0.1), vy, np.zeros(n)])
    s["body.c"] = np.column_stack([0.1 * t, 0.05 / (2 * np.pi * 0.83) * (1 - np.cos(2 * np.pi * 0.83 * t)),
                                   np.full(n, 0.5)])
    s["command.v_d"] = np.tile([0.1, 0.0], (n, 1))
    out = run(t, s)
    steady = t >= 2.0
    x = s["body.c"][steady, 0]
    displacement = (x[-1] - x[0]) / (t[steady][-1] - t[steady][0])
    assert out["forward_speed"] == pytest.approx(displacement, rel=1e-9)
    assert out["mean_speed"] > 0.1 * 1.05          # the sway counted as path speed
    assert out["speed_error_pct"] == pytest.approx(0.0, abs=1e-9)


def test_reach_error_and_time_with_no_foot_down():
    t, s = walk_run()
    n = len(t)
    s["legs.reach_error"][100:110, 2] = 0.03        # 10 samples of one leg 3 cm out
    s["gait.contact"][500:520] = False              # 0.2 s with every foot up
    out = run(t, s)
    assert out["reach_error_m"]["max"] == pytest.approx(0.03)
    assert out["reach_error_m"]["over_1cm_fraction"] == pytest.approx(10 / (4 * n))
    assert out["no_foot_down_s"] == pytest.approx(20 * DT)


def test_a_fall_is_diagnosed_by_what_came_first():
    t, s = walk_run()
    s["clearance.clearance"][t >= 9.0] = -0.01      # the body touches the ground at 9 s
    s["contact.slip"][(t >= 7.5), 1] = True         # a front foot slips from 7.5 s
    s["legs.reach_error"][(t >= 8.0), 0] = 0.05     # and a foot is out of reach from 8 s
    out = run(t, s)
    assert out["fell"] is True
    fall = out["fall"]
    assert fall["t"] == pytest.approx(9.0) and fall["cause"] == "slip" and fall["t_cause"] == pytest.approx(7.5)
    assert fall["causes"]["a foot out of reach"] == pytest.approx(8.0)
    s["contact.slip"][:] = False                    # without the slip, the reach came first
    assert run(t, s)["fall"]["cause"] == "a foot out of reach"
    assert run(*walk_run())["fall"] is None
