"""Seeing and chasing (issue 5, §8): the vision sensors, the pursuit planner and the ball."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.locomotion.vision import CameraVision, GeometricVision
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate

DIAGRAMS = shipped.ROOT


@pytest.fixture(scope="module")
def chase():
    return simulate(load_diagram(DIAGRAMS / "dog_pursuit.yaml"), progress=False)


def _sensor(cls, **params):
    pset, errors = bind_params(cls.params, {"target_radius": 0.1, **params})
    assert not errors
    return cls("vision", pset)


def test_the_dog_starts_at_rest_walks_then_trots_and_catches_the_ball_five_times(chase):
    r, m = chase, chase.metrics
    assert r.status == "ok" and not m["fell"]
    assert np.hypot(*r["body.c_dot"][0, :2]) == 0.0 and r["planner.speed"][0] == 0.0
    assert m["catches"] >= 5
    assert len(m["catch_times"]) == m["catches"] and all(0 < t < 60 for t in m["catch_times"])
    first_catch = m["catch_times"][0]
    gaits = [(s["t"], s["gait"]) for s in m["gait_switches"]]
    assert gaits[0][1] == "walk"
    assert any(g == "trot" and t < first_catch for t, g in gaits), "trots while closing in on the ball"


def test_the_head_looks_toward_the_ball(chase):
    r = chase
    seen = r["vision.visible"] & (r["vision.distance"] > 1.5)
    assert seen.mean() > 0.5
    # bearing from the gaze to the ball stays small while the dog chases
    assert np.median(np.abs(np.degrees(r["vision.bearing"][seen]))) < 10.0


def test_camera_bearing_agrees_with_geometry_on_recorded_poses(chase):
    r = chase
    camera, geometric = _sensor(CameraVision), _sensor(GeometricVision)
    state = BlockState(None, camera.make_cache(), np.random.default_rng(0))
    compared = 0
    for i in range(0, len(r.t), 40):
        head, gaze, ball = r["head.head_position"][i], r["head.gaze"][i], r["ball.position"][i]
        geo = geometric.measure(r.t[i], head, gaze, ball, None)
        cam = camera.measure(r.t[i], head, gaze, ball, state)
        if geo is None or geo[2] <= 1.0:
            continue
        if geo[2] < 8.0:
            assert cam is not None, f"camera misses a ball {geo[2]:.1f} m away in view at t = {r.t[i]:.2f}"
        if cam is not None:
            assert abs(math.degrees(cam[0] - geo[0])) < 3.0
            assert cam[2] == pytest.approx(geo[2], rel=0.3)
            compared += 1
    assert compared >= 50


def test_with_the_camera_sensor_the_dog_still_catches_the_ball():
    r = simulate(load_diagram(DIAGRAMS / "dog_pursuit_camera.yaml"), progress=False)
    assert r.status == "ok"
    assert r.metrics["catches"] >= 3


def test_a_ball_behind_a_hill_is_not_visible_and_the_dog_searches():
    hill = {"kind": "bump", "height": 1.5, "width": 3.0, "center_x": 3.5}
    d = load_diagram(DIAGRAMS / "dog_pursuit.yaml", duration=4.0,
                     overrides={"terrain": hill, "ball.start": [7.0, 0.0]})
    r = simulate(d, progress=False)
    assert r.status == "ok"
    # in front of the dog, inside range and field of view: only the hill hides it
    assert not r["vision.visible"].any()
    assert r["planner.searching"][r.t > 1.5].all()
    turned = np.degrees(abs(r["body.rpy"][-1, 2] - r["body.rpy"][0, 2]))
    assert turned > 30.0, "the dog turns to look for the ball"
    # the same ball with no hill is seen at once
    d_flat = load_diagram(DIAGRAMS / "dog_pursuit.yaml", duration=0.5, overrides={"ball.start": [7.0, 0.0]})
    assert simulate(d_flat, progress=False)["vision.visible"][-1]


def test_geometric_vision_field_of_view_range_and_latency():
    sensor = _sensor(GeometricVision, range=10.0, latency=0.066, period=0.033)
    head, gaze = np.array([0.0, 0.0, 0.6]), np.array([1.0, 0.0, 0.0])
    assert sensor.measure(0, head, gaze, np.array([5.0, 0.5, 0.1]), None) is not None
    assert sensor.measure(0, head, gaze, np.array([-5.0, 0.5, 0.1]), None) is None   # behind
    assert sensor.measure(0, head, gaze, np.array([12.0, 0.0, 0.1]), None) is None   # out of range
    bearing, _, distance = sensor.measure(0, head, gaze, np.array([4.0, 4.0, 0.6]), None)
    assert bearing == pytest.approx(math.pi / 4) and distance == pytest.approx(math.sqrt(32))
    # two samples of latency: a change shows up on the third update
    s = BlockState(sensor.initial_discrete_state(), None, np.random.default_rng(0))
    seen = []
    for k, target in enumerate([[-5, 0, 0.1], [-5, 0, 0.1], [5, 0, 0.1], [5, 0, 0.1], [5, 0, 0.1]]):
        s.d = sensor.update(k * 0.033, sensor.Inputs(head, gaze, np.array(target, float)), None, s)
        seen.append(sensor.output(k * 0.033, sensor.Inputs(None, None, None), None, s)[0])
    assert seen == [False, False, False, False, True]


def test_vision_noise_is_seeded():
    sensor = _sensor(GeometricVision, bearing_noise=0.02, distance_noise=0.05, latency=0.0)
    head, gaze, ball = np.array([0.0, 0.0, 0.6]), np.array([1.0, 0.0, 0.0]), np.array([5.0, 0.0, 0.1])

    def draws(seed):
        s = BlockState(sensor.initial_discrete_state(), None, np.random.default_rng(seed))
        out = []
        for k in range(50):
            s.d = sensor.update(k * 0.033, sensor.Inputs(head, gaze, ball), None, s)
            out.append(sensor.output(0, sensor.Inputs(*(None,) * 3), None, s)[1])
        return np.array(out)

    a, b, c = draws(1), draws(1), draws(2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.std(a) == pytest.approx(0.02, rel=0.35)


def test_a_ball_put_anywhere_by_the_user_the_dog_stays_up_and_turns_to_face_it():
    """The live lab's click (dog_live_pursuit, Session.set_input): eight puts, 12 s apart, on
    both sides and behind, near and far. The dog searches walking a circle (0.6 m/s, 0.8
    rad/s) and its stride frequency follows the fastest hip's speed, so its stances stay
    within reach while it turns: no fall, each new place faced (within 0.35 rad) within 11 s.
    (With the stride frequency of the body's speed and a search turning on the spot, at 0.3
    m/s and 1.2 rad/s, a quarter of such puts made the dog fall.)"""
    from gaitflow.solvers.session import Session
    s = Session(load_diagram(DIAGRAMS / "dog_live_pursuit.yaml"))
    puts = [(2.5, 3.0), (-2.0, 5.0), (1.2, 2.0), (-3.0, 4.0), (0.8, 6.0), (-1.2, 2.5), (2.0, 1.6), (-2.6, 5.0)]
    for i, (angle, distance) in enumerate(puts):
        s.advance_to(4.0 + 12.0 * i)
        assert s.status == "ok", s.message
        _, sig = s.window(0.01)
        c, yaw = sig["body.c"][-1], sig["body.rpy"][-1, 2]
        place = (c[0] + distance * math.cos(yaw + angle), c[1] + distance * math.sin(yaw + angle))
        s.set_input("ball", [round(place[0], 4), round(place[1], 4)])
        s.step(11.0)
        assert s.status == "ok", f"put {i} ({angle} rad, {distance} m): {s.message}"
        _, sig = s.window(11.0)
        c, yaw = sig["body.c"], sig["body.rpy"][:, 2]
        off = np.abs(np.remainder(np.arctan2(place[1] - c[:, 1], place[0] - c[:, 0]) - yaw + math.pi, 2 * math.pi) - math.pi)
        assert off.min() < 0.35, f"put {i} ({angle} rad, {distance} m): faced it at best {off.min():.2f} rad off"


def test_a_user_at_the_keys_for_a_minute_the_dog_stays_up():
    """The live lab's keys (dog_live, gait.UserCommand): 40 random chords of throttle and
    steer, each held 0.5-2 s, three users. The command's turn rate is bounded by the
    lateral acceleration at its speed (max_lateral_accel), so a trot at 2.5 m/s turns no
    tighter than 0.4 rad/s: no fall. (Turning at the key's 0.8 rad/s at any speed, every
    one of these three users made the dog fall, rolled outward in a fast turn.)"""
    from gaitflow.solvers.session import Session
    diagram = load_diagram(DIAGRAMS / "dog_live.yaml")
    rng = np.random.default_rng(0)
    for user in range(3):
        s = Session(diagram)
        for _ in range(40):
            s.set_input("command.throttle", float(rng.choice([-1.0, 0.0, 1.0], p=[0.2, 0.4, 0.4])))
            s.set_input("command.steer", float(rng.choice([-1.0, 0.0, 1.0])))
            s.step(float(rng.uniform(0.5, 2.0)))
            assert s.status == "ok", f"user {user} at {s.t:.1f} s: {s.message}"
        _, sig = s.window(60.0)
        speed, rate = sig["command.speed"], sig["command.yaw_rate_d"]
        assert speed.max() > 2.0 and np.abs(rate).max() > 0.7        # they ran fast and turned hard
        assert np.max(speed * np.abs(rate)) <= 1.0 + 1e-9             # but not both at once
