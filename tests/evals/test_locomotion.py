"""Whole locomotion diagrams against the gait figures of §7 and docs/design.md §5 (issue 4)."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate

ROOT = Path(__file__).resolve().parents[2]
DIAGRAMS = ROOT / "diagrams"
_RUNS: dict = {}


def run(name: str, duration: float | None = None):
    key = (name, duration)
    if key not in _RUNS:
        _RUNS[key] = simulate(load_diagram(DIAGRAMS / f"{name}.yaml", duration=duration), progress=False)
    return _RUNS[key]


def wrap_deg(a):
    return np.degrees((a + np.pi) % (2 * np.pi) - np.pi)


def test_walk_duty_lift_order_three_feet_and_static_stability():
    r = run("dog_walk")
    m = r.metrics
    assert r.status == "ok" and not m["fell"]
    for leg, duty in m["duty_factor"].items():
        assert duty == pytest.approx(0.75, abs=0.05), leg
    assert m["lift_order"] == ["LF", "RH", "RF", "LH"]
    assert m["min_feet_down"] >= 3
    assert m["static_stability_fraction"] >= 0.95
    assert m["jams"] == 0


def test_walk_and_trot_keep_speed_and_heading():
    for name, speed in (("dog_walk", 0.6), ("dog_trot", 2.0)):
        m = run(name).metrics
        assert m["commanded_speed"] == pytest.approx(speed, rel=1e-6)
        assert m["mean_speed"] == pytest.approx(speed, rel=0.10), name
        assert m["heading_error_rms_deg"] < 5.0, name


def test_trot_duty_and_diagonal_pairs_lift_together():
    r = run("dog_trot")
    m = r.metrics
    for leg, duty in m["duty_factor"].items():
        assert duty == pytest.approx(0.5, abs=0.05), leg
    assert m["diagonal_lift_lag"] <= 0.05
    # the pairs really are the diagonals: LF with RH, RF with LH
    contact = r["gait.contact"][r.t > 2.0]
    assert np.mean(contact[:, 0] == contact[:, 3]) > 0.95
    assert np.mean(contact[:, 1] == contact[:, 2]) > 0.95
    assert np.mean(contact[:, 0] == contact[:, 1]) < 0.1


def test_walk_to_trot_and_back_inside_the_speed_band_without_falling():
    r = run("dog_walk_trot")
    m = r.metrics
    assert not m["fell"]
    names = [s["gait"] for s in m["gait_switches"]]
    assert names == ["walk", "trot", "walk"]
    speed = np.hypot(r["body.c_dot"][:, 0], r["body.c_dot"][:, 1])
    for switch in m["gait_switches"][1:]:
        i = np.searchsorted(r.t, switch["t"])
        assert 1.0 <= speed[i] <= 1.3, switch
    assert m["speed_error_max_pct"] < 15.0


def test_a_90_degree_heading_change_completes_within_3_s():
    r = run("dog_turn", duration=12.0)
    err = np.abs(wrap_deg(r["body.rpy"][:, 2] - r["command.yaw_d"]))
    step = 8.0  # the heading command jumps by 90 degrees here
    assert err[np.searchsorted(r.t, step + 0.1)] > 30.0     # the step really happened
    after = r.t >= step + 3.0
    assert err[after].max() < 0.02 * 90.0
    assert not r.metrics["fell"]


@pytest.mark.parametrize("name", ["dog_ramp", "dog_bump", "dog_rough", "dog_ice"])
def test_no_fall_on_uneven_and_slippery_ground(name):
    r = run(name)
    assert r.status == "ok", r.message
    assert not r.metrics["fell"]
    assert r.metrics["min_body_clearance_m"] > 0.1
    assert r.t[-1] == pytest.approx(20.0)


def test_the_ramp_is_climbed_and_descended_with_the_posture_following_the_slope():
    r = run("dog_ramp")
    z, x = r["body.c"][:, 2], r["body.c"][:, 0]
    pitch = np.degrees(r["body.rpy"][:, 1])
    climbing = (x > 2.6) & (x < 4.0)
    assert climbing.any() and np.median(pitch[climbing]) == pytest.approx(-15.0, abs=3.0)
    assert z.max() > 0.5 + 0.5   # up on the plateau (2.5 m of 15 degrees: 0.67 m)


def test_on_ice_legs_jam_and_every_jam_recovers():
    r = run("dog_ice")
    m = r.metrics
    assert m["jams"] > 0
    assert m["jams_recovered"]
    assert m["slip_fraction"] > 0.01
    jam_times = [e["t"] for e in r.events if e["message"].startswith("jammed")]
    x_at = np.interp(jam_times, r.t, r["body.c"][:, 0])
    assert np.all((x_at > 9.0) & (x_at < 17.5)), "legs jam on the ice patch (x from 10 to 16 m), not elsewhere"
    state = r["gait.leg_state"]
    jammed = state == 3
    assert jammed.any() and not jammed[-1].any()


def test_hexapod_walks_with_its_tripod_gait():
    r = run("hexapod_tripod")
    m = r.metrics
    assert r.status == "ok" and not m["fell"]
    for leg, duty in m["duty_factor"].items():
        assert duty == pytest.approx(0.5, abs=0.05), leg
    assert m["min_feet_down"] >= 3
    assert m["diagonal_lift_lag"] <= 0.05
    assert m["mean_speed"] == pytest.approx(0.3, rel=0.10)


def test_no_block_knows_how_many_legs_there_are():
    """The hexapod is a creature file and a diagram, not code: no leg names or counts."""
    pattern = re.compile(r"hexapod|\bsix\b|\bLF\b|\bRH\b|n_legs\s*==\s*\d|range\(\s*[46]\s*\)")
    for path in [ROOT / "blocks" / "locomotion" / "gait.py", ROOT / "blocks" / "locomotion" / "forces.py", ROOT / "blocks" / "locomotion" / "ground.py",
                 ROOT / "blocks" / "locomotion" / "body.py", ROOT / "blocks" / "locomotion" / "kinematics.py"]:
        if path.exists():
            code = "\n".join(line for line in path.read_text().splitlines() if not line.lstrip().startswith("#"))
            doc_free = re.sub(r'"""(.|\n)*?"""', "", code)
            assert not pattern.search(doc_free), f"{path.name} mentions a leg count or a leg name"


@pytest.mark.parametrize("name", ["dog_trot", "dog_walk"])
def test_the_default_step_is_converged(name):
    """The locomotion diagrams integrate the body with rk4 at the 5 ms control period
    (the forces are held over each period). A step four times smaller must give the same
    motion: the default step is not what the results depend on."""
    diagram = load_diagram(name)
    coarse = simulate(diagram, duration=3.0, progress=False)
    fine = simulate(diagram, duration=3.0, step=diagram.settings.step / 4, progress=False)
    assert coarse.status == fine.status == "ok"
    for signal, tolerance in (("body.c", 1e-6), ("body.rpy", 1e-6), ("body.c_dot", 1e-5)):
        a, b = coarse.signals[signal], fine.signals[signal][::4]
        assert len(a) == len(b)
        assert np.abs(a - b).max() < tolerance, signal
