"""The stepping session (solvers/session.py): slices give what one run gives, changes act
from just after the time they are made (checked against answers worked by hand), a
change that cannot be taken while running is refused, and a saved session replays to
the same arrays."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError
from gaitflow.diagrams.model.loader import load_diagram, load_diagram_text
from gaitflow.solvers.session import Session, read_inputs, replay
from gaitflow.solvers.simulate import simulate

RAMP = """
name: ramp
blocks:
  ext:   {type: sources.External, params: {value: 1.0}}
  gain:  {type: math.Gain, params: {k: 2.0}}
  x:     {type: continuous.Integrator}
  one:   {type: sources.Constant, params: {k: 1.0}}
  z:     {type: continuous.Integrator}
  spare: {type: sources.Constant, params: {k: 0.0}}
  noise: {type: sources.WhiteNoise, params: {period: 0.01}}
connections: [ext.y -> gain.u, gain.y -> x.u, one.y -> z.u]
log: [x.y, z.y, gain.y, noise.y, spare.y]
simulation: {duration: 1.0, step: 0.01, solver: rk4, seed: 3}
"""


def ramp():
    return load_diagram_text(RAMP)


def test_slices_record_what_one_run_records():
    d = load_diagram("second_order")
    r = simulate(d, duration=2.0, progress=False)
    s = Session(d)
    for dt in (0.0005, 0.3, 0.2, 0.0, 1.0, 0.4995):   # off-grid slices round down to whole steps
        s.step(dt)
    s.advance_to(2.0)
    q = s.result()
    assert s.t == pytest.approx(2.0) and q.steps == r.steps and q.nfev == r.nfev
    np.testing.assert_array_equal(q.t, r.t)
    for key in r.signals:
        np.testing.assert_array_equal(q[key], r[key])
    assert q.metrics == r.metrics


def test_events_in_slices_are_the_events_of_a_run():
    d = load_diagram("bouncing_ball")
    r = simulate(d, duration=2.0, progress=False)
    s = Session(d)
    while s.t < 2.0 - 1e-9:
        s.advance_to(min(s.t + 0.037, 2.0))
    q = s.result()
    np.testing.assert_array_equal(q.crossing_times(), r.crossing_times())
    np.testing.assert_array_equal(q["height.y"], r["height.y"])


def test_a_folded_gain_changed_mid_run_acts_from_then():
    """x' = k: x(1) = 2 * 0.5 + 5 * 0.5 when k goes from 2 to 5 at t = 0.5 (rk4 is exact
    for a piecewise constant derivative). The gain is a template: 2.0 is in the code."""
    s = Session(ramp())
    assert "2.0" in s.system.sources["deriv"]
    s.advance_to(0.5)
    s.set("gain.k", 5.0)
    assert "5.0" in s.system.sources["deriv"] and "2.0" not in s.system.sources["deriv"]
    s.advance_to(1.0)
    q = s.result()
    assert q["x.y"][-1] == pytest.approx(2 * 0.5 + 5 * 0.5, abs=1e-12)
    assert q["x.y"][50] == pytest.approx(1.0, abs=1e-12)
    # the output at t = 0.5 was computed before the change, the next ones after it
    assert q["gain.y"][50] == 2.0 and q["gain.y"][51] == 5.0
    np.testing.assert_array_equal(q["live.gain.k"][:51], 2.0)
    np.testing.assert_array_equal(q["live.gain.k"][51:], 5.0)


def test_a_constant_changed_mid_run_is_evaluated_again():
    """sources.Constant is evaluated once and held (the constant group): a change must
    evaluate it again. z(1) = 1 * 0.25 + 3 * 0.75."""
    s = Session(ramp())
    s.advance_to(0.25)
    s.set("one.k", 3.0)
    s.advance_to(1.0)
    assert s.result()["z.y"][-1] == pytest.approx(0.25 + 3 * 0.75, abs=1e-12)


def test_an_external_input_acts_from_the_next_step():
    s = Session(ramp())
    s.advance_to(0.4)
    s.set_input("ext", 2.0)
    s.advance_to(0.9)
    s.set_input("ext", -1.0)
    s.advance_to(1.0)
    # x' = 2 ext: 2 * (1 * 0.4 + 2 * 0.5 - 1 * 0.1)
    assert s.result()["x.y"][-1] == pytest.approx(2 * (0.4 + 2.0 * 0.5 - 1.0 * 0.1), abs=1e-12)
    assert [e["step"] for e in s.inputs] == [40, 90]


def test_a_change_keeps_the_random_streams():
    """The noise after an unrelated change is the noise of a run without it."""
    plain = simulate(ramp(), progress=False)
    s = Session(ramp())
    s.advance_to(0.3)
    s.set("gain.k", 7.0)
    s.advance_to(1.0)
    np.testing.assert_array_equal(s.result()["noise.y"], plain["noise.y"])


def test_changes_that_cannot_be_taken_are_refused_with_the_block_and_parameter():
    s = Session(ramp())
    s.advance_to(0.1)
    with pytest.raises(GaitflowError, match=r"block 'spare': spare.k cannot be changed while the diagram runs: "
                                            r"the change alters the shape of an output of block 'spare'"):
        s.set("spare.k", [1.0, 2.0])
    with pytest.raises(GaitflowError, match="sample rates"):
        s.set("noise.period", 0.02)
    with pytest.raises(DiagramError, match="power"):
        s.set("noise.power", -1.0)       # out of the parameter's bounds
    with pytest.raises(GaitflowError, match="no parameter 'kk'") as info:
        s.set("gain.kk", 1.0)
    assert "did you mean 'k'" in info.value.hint
    with pytest.raises(GaitflowError, match="not an input set from outside") as info:
        s.set_input("exy", 1.0)
    assert "ext" in info.value.hint
    with pytest.raises(GaitflowError, match="cannot go back"):
        s.advance_to(0.05)
    # what was refused changed nothing and is not in the log
    assert s.inputs == [] and s.value("gain.k") == 2.0
    s.advance_to(1.0)
    np.testing.assert_array_equal(s.result()["x.y"], simulate(ramp(), progress=False)["x.y"])


def test_a_held_throttle_ramps_the_speed_and_a_held_steer_turns_left():
    """gait.UserCommand: throttle 1 for 1 s raises the desired speed by key_accel (0.6 m/s),
    the command follows it one step behind (max_accel 0.8 > 0.6); steer 1 for 0.5 s turns
    the desired heading by key_turn_rate * 0.5 = 0.4 rad, to the left (+)."""
    d = load_diagram_text("""
name: user
blocks:
  command: {type: gait.UserCommand, params: {period: 0.01}}
log: [command.speed, command.yaw_d, command.a_d, command.yaw_rate_d, command.desired_speed]
simulation: {duration: 3.0, step: 0.01, solver: rk4}
""")
    s = Session(d)
    s.set_input("command.throttle", 1.0)
    s.advance_to(1.0)
    s.set_input("command.throttle", 0.0)
    s.set_input("command.steer", 1.0)
    s.advance_to(1.5)
    s.set_input("command.steer", 0.0)
    s.advance_to(3.0)
    q = s.result()
    # a discrete state is logged as it is before the update at that time: after 100 updates at row 101
    assert q["command.desired_speed"][100] == pytest.approx(0.594, abs=1e-9)
    assert q["command.desired_speed"][101] == pytest.approx(0.6, abs=1e-9)
    speed = q["command.speed"]
    assert np.all(np.diff(speed[:101]) >= 0) and speed[101] == pytest.approx(0.6, abs=1e-9)
    assert speed[-1] == pytest.approx(0.6, abs=1e-9)
    assert q["command.yaw_d"][-1] == pytest.approx(0.8 * 0.5, abs=1e-9)
    assert q["command.yaw_rate_d"][120] == pytest.approx(0.8, abs=1e-9)
    # the feed-forward is the acceleration the command moves with, along the heading
    assert q["command.a_d"][50] == pytest.approx([0.6, 0.0], abs=1e-9)


def test_a_saved_session_replays_to_the_same_arrays(tmp_path):
    s = Session(ramp())
    s.advance_to(0.2)
    s.set_input("ext", 1.5)
    s.set("gain.k", -1.0)
    s.advance_to(0.55)
    s.set("noise.power", 4.0)
    s.advance_to(0.8)
    out = s.save(tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == ["diagram.yaml", "inputs.jsonl", "run.json", "signals.npz",
                                                     "summary.json"]
    lines = [json.loads(line) for line in (out / "inputs.jsonl").read_text().splitlines()]
    assert lines[-1] == {"step": 80, "t": pytest.approx(0.8), "end": True}
    again = replay(load_diagram(out / "diagram.yaml"), read_inputs(out / "inputs.jsonl"))
    saved = np.load(out / "signals.npz")
    got = again.result()
    assert set(saved.files) == {"t", *got.signals}
    for key in got.signals:
        np.testing.assert_array_equal(got[key], saved[key])
    assert got["live.noise.power"][56] == 4.0 and got["live.noise.power"][55] == 1.0


def test_a_session_needs_a_fixed_step_solver():
    d = load_diagram("second_order")
    with pytest.raises(GaitflowError, match="fixed-step solver"):
        Session(d, solver="RK45")


def test_bad_inputs_files_are_located_errors(tmp_path):
    p = tmp_path / "inputs.jsonl"
    p.write_text('{"step": 3, "t": 0.03, "input": "ext", "value": 1}\n{"step": 2, "end": true}\n')
    with pytest.raises(GaitflowError) as info:
        read_inputs(p)
    assert info.value.loc.line == 2
    p.write_text('{"step": 3, "input": "nope", "value": 1}\n')
    with pytest.raises(GaitflowError, match="not an input") as info:
        replay(ramp(), read_inputs(p))
    assert info.value.loc.line == 1


@pytest.mark.slow
def test_the_dog_steered_in_a_session_walks_and_turns_left_and_replays(tmp_path):
    """dog_live: throttle for 2 s then steer left for 1 s; the body's speed rises, its yaw
    turns left; gaitflow run --replay reproduces the trajectory exactly."""
    s = Session(load_diagram("dog_live"))
    s.advance_to(0.5)
    s.set_input("command.throttle", 1.0)
    s.advance_to(2.5)
    s.set_input("command.throttle", 0.0)
    s.set_input("command.steer", 1.0)
    s.set("controller.w", 4.0)
    s.advance_to(3.5)
    s.set_input("command.steer", 0.0)
    s.advance_to(5.0)
    assert s.status == "ok", s.message
    q = s.result()
    speed = np.hypot(*q["body.c_dot"][:, :2].T)
    assert q["command.speed"][-1] == pytest.approx(1.2, abs=1e-6)
    assert speed[-100:].mean() > 0.8 and speed[:100].mean() < 0.1
    assert q["body.rpy"][-1, 2] > 0.4
    out = s.save(tmp_path / "live")
    rerun = tmp_path / "rerun"
    proc = subprocess.run([sys.executable, "-m", "gaitflow", "run", str(out / "diagram.yaml"), "--replay",
                           str(out / "inputs.jsonl"), "--out", str(rerun)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    a, b = np.load(out / "signals.npz"), np.load(rerun / "signals.npz")
    for key in ("body.c", "body.rpy", "contact.f_feet", "gait.leg_state", "command.speed"):
        np.testing.assert_array_equal(a[key], b[key])
    assert math.isclose(float(a["t"][-1]), 5.0)
