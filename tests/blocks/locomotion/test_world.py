"""world.Ball, the red ball of §8: at rest it stays, on a slope it rolls down at
(5/7) g tan(angle) (a solid sphere rolling without slipping), rolling friction stops it
after v0^2 / (2 mu_r g), a dog within catch_radius catches it once per cooldown and
kicks it, seeded, roll_distance away; the arena's walls bounce it back."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.locomotion.world import G

H = 1.0 / 128
FAR = np.array([-10.0, -10.0, 0.5])          # a dog nowhere near the ball


@pytest.fixture
def ball(blocks):
    def make(seed=0, **params):
        blk = blocks.build("world.Ball", {"dog": np.zeros(3)}, period=H, **params)
        return blocks.Stepper(blk, seed)
    return make


def test_at_rest_on_flat_ground_it_stays_on_the_ground(ball):
    b = ball(start=[1.0, 2.0], radius=0.06)
    for _ in range(50):
        b.update(dog=FAR)
    p, v, catches = b.output(dog=FAR)
    np.testing.assert_array_equal(p, [1.0, 2.0, 0.06])
    np.testing.assert_array_equal(v, 0.0)
    assert catches == 0 and b.events == []


def test_on_a_slope_it_rolls_down_at_five_sevenths_g_tan_angle(ball):
    angle = 0.2
    b = ball(start=[3.0, 0.0], rolling_friction=0.0,
             terrain={"kind": "ramp", "angle": angle, "x_start": -5.0, "x_end": 5.0})
    a = -5.0 / 7.0 * G * math.tan(angle)
    for k in range(1, 41):
        b.update(dog=FAR)
        p, v, _ = b.output(dog=FAR)
        assert v[0] == pytest.approx(a * k * H, rel=1e-12)
        assert v[2] == pytest.approx(math.tan(angle) * v[0], rel=1e-12)   # along the surface
    # semi-implicit Euler: x_k = x_0 + a h^2 k (k + 1) / 2
    assert p[0] == pytest.approx(3.0 + a * H * H * 40 * 41 / 2, rel=1e-12)
    assert p[2] == pytest.approx((p[0] + 5.0) * math.tan(angle) + 0.06, rel=1e-12)


def test_a_catch_kicks_it_seeded_away_from_the_dog_and_friction_stops_it_there(ball):
    mu = 0.08
    b = ball(seed=3, start=[1.0, 0.0], rolling_friction=mu, roll_distance=[4.0, 6.0])
    dog = np.array([0.7, 0.0, 0.5])           # 0.3 m from the ball: inside catch_radius 0.6
    b.update(dog=dog)
    p0, v, catches = b.output(dog=dog)
    assert catches == 1 and b.events == [{"t": 0.0, "block": "blk", "message": "caught the ball (1)"}]
    speed = math.hypot(v[0], v[1])
    heading = math.atan2(v[1], v[0])
    assert abs(heading) <= math.pi / 3        # away from the dog (it stands at -x), give or take 60 deg
    distance = speed ** 2 / (2 * mu * G)      # v0 = sqrt(2 mu g d) and, after the first step's friction,
    assert 4.0 - 0.05 < distance < 6.0        # the distance left is still about d
    for _ in range(2000):
        b.update(dog=FAR)
    p1, v1, catches = b.output(dog=FAR)
    np.testing.assert_array_equal(v1, 0.0)    # stopped
    travelled = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    assert travelled == pytest.approx(distance, abs=speed * H)      # within one step's travel
    assert math.atan2(p1[1] - p0[1], p1[0] - p0[0]) == pytest.approx(heading, abs=1e-12)
    # the same seed kicks the same way; another seed another way
    again = ball(seed=3, start=[1.0, 0.0], roll_distance=[4.0, 6.0])
    other = ball(seed=4, start=[1.0, 0.0], roll_distance=[4.0, 6.0])
    again.update(dog=dog)
    other.update(dog=dog)
    np.testing.assert_array_equal(again.output(dog=dog)[1], v)
    assert not np.array_equal(other.output(dog=dog)[1], v)


def test_a_dog_that_stays_catches_once_per_cooldown(ball):
    b = ball(start=[0.0, 0.0], roll_distance=[0.0, 0.0], cooldown=64 * H)   # a kick of 0 m: it stays
    dog = np.array([0.1, 0.0, 0.5])
    counts = []
    for _ in range(200):
        b.update(dog=dog)
        counts.append(b.output(dog=dog)[2])
    steps = [k + 1 for k in range(200) if counts[k] != (counts[k - 1] if k else 0)]
    assert steps == [1, 65, 129, 193]         # one catch, then one every 64 steps
    assert [e["message"] for e in b.events] == [f"caught the ball ({n})" for n in range(1, 5)]


def test_the_arena_walls_bounce_it_back_at_half_speed(ball):
    b = ball(start=[0.0, 0.0], rolling_friction=0.0, arena=[-1.0, 1.0, -5.0, 5.0], roll_distance=[0.0, 0.0])
    b.state.d["v"] = np.array([3.0, 0.0, 0.0])        # rolling toward the wall at x = 1
    for _ in range(43):                               # 3 m/s * h = 0.0234 m a step: past x = 1 at step 43
        b.update(dog=FAR)
    p, v, _ = b.output(dog=FAR)
    assert p[0] == 1.0 and v[0] == -1.5


def test_put_somewhere_it_is_there_at_rest_inside_the_arena_then_rolls_on_from_there(ball):
    """``place`` (set from outside: a click in the live page) puts the ball down at rest
    on the ground there, once (a place that does not change moves nothing), clipped to
    the arena; on a slope it then rolls from that point."""
    b = ball(start=[0.0, 0.0], rolling_friction=0.0, radius=0.1, arena=[-4.0, 4.0, -4.0, 4.0],
             terrain={"kind": "ramp", "angle": 0.1, "x_start": -10.0, "x_end": 10.0})
    for _ in range(20):
        b.update(dog=FAR)
    assert b.output(dog=FAR)[1][0] < 0.0                # rolling down the ramp
    b.state.d["place"] = np.array([2.5, -1.0])
    b.update(dog=FAR)
    p, v, _ = b.output(dog=FAR)
    a = -5.0 / 7.0 * G * math.tan(0.1)
    # one step from rest at (2.5, -1): v = a h, p = place + v h, on the ground + radius
    assert v[0] == pytest.approx(a * H, rel=1e-12) and v[1] == 0.0
    assert p[0] == pytest.approx(2.5 + a * H * H, rel=1e-12) and p[1] == -1.0
    assert p[2] == pytest.approx(math.tan(0.1) * (p[0] + 10.0) + 0.1, abs=1e-12)   # the ramp rises from x = -10
    assert [e["message"] for e in b.events] == ["the ball put at (2.50, -1.00)"]
    b.update(dog=FAR)                                   # the same place: not put again
    assert b.output(dog=FAR)[1][0] == pytest.approx(2 * a * H, rel=1e-12) and len(b.events) == 1
    b.state.d["place"] = np.array([9.0, 9.0])          # outside the arena: at its corner
    b.update(dog=FAR)
    p, _, _ = b.output(dog=FAR)
    assert p[0] == pytest.approx(4.0 + a * H * H, abs=1e-12) and p[1] == 4.0
