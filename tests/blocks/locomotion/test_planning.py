"""planning.Pursuit, the motion driving system of §8, step by step with exact answers.

The sample period is 1/256 s and the limits are powers of two, so the speed and heading
ramps are exact in binary: after k steps at the acceleration limit the speed is
k * max_accel * h, not approximately so.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

H = 1.0 / 256
PARAMS = dict(period=H, gain=0.5, max_speed=2.0, max_accel=0.5, max_decel=1.0, max_turn_rate=1.0,
              memory=64 * H, search_speed=0.25, search_turn_rate=2.0)


@pytest.fixture
def pursuit(blocks):
    def make(**changes):
        blk = blocks.build("planning.Pursuit", dict(visible=np.array(True), estimate=np.zeros(3),
                                                    c=np.zeros(3), rpy=np.zeros(3)), **{**PARAMS, **changes})
        return blocks.Stepper(blk)
    return make


def seen(x, y, yaw=0.0):
    return dict(visible=True, estimate=np.array([x, y, 0.1]), c=np.zeros(3), rpy=np.array([0.0, 0.0, yaw]))


def test_before_the_first_step_it_holds_the_dogs_heading(pursuit):
    v_d, yaw_d, speed, a_d, rate, look, look_at, searching = pursuit().output(**seen(4.0, 0.0, yaw=0.3))
    assert (yaw_d, speed, rate) == (0.3, 0.0, 0.0)
    np.testing.assert_array_equal(v_d, [0.0, 0.0])


def test_a_target_ahead_speeds_up_at_the_limit_to_gain_times_distance_capped(pursuit):
    g = pursuit()
    target = seen(6.0, 0.0)                   # want min(0.5 * 6, 2.0) = 2.0 m/s
    for k in range(1, 11):
        g.update(**target)
        v_d, yaw_d, speed, a_d, rate, look, look_at, searching = g.output(**target)
        assert speed == k * 0.5 * H and yaw_d == 0.0 and rate == 0.0
        np.testing.assert_array_equal(v_d, [speed, 0.0])
        np.testing.assert_array_equal(a_d, [0.5, 0.0])
        assert look and not searching
        np.testing.assert_array_equal(look_at, target["estimate"])
    for _ in range(2000):                     # 2.0 m/s is reached after 4 s (1024 steps)
        g.update(**target)
    v_d, yaw_d, speed, a_d, *_ = g.output(**target)
    assert speed == 2.0
    np.testing.assert_array_equal(a_d, [0.0, 0.0])
    near = seen(1.0, 0.0)                     # closer: want 0.5 m/s, slowing at max_decel
    g.update(**near)
    assert g.output(**near)[2] == 2.0 - 1.0 * H


@pytest.mark.parametrize("y, side", [(4.0, 1.0), (-4.0, -1.0)])
def test_it_turns_toward_the_target_at_the_rate_limit_and_slows_to_turn(pursuit, y, side):
    g = pursuit()
    target = seen(0.0, y)                     # 90 degrees to the side
    for k in range(1, 6):
        g.update(**target)
        v_d, yaw_d, speed, a_d, rate, *_ = g.output(**target)
        assert rate == side * 1.0 and yaw_d == side * k * H
    # facing 90 degrees away, the speed wanted is gain * distance * 0.2 (the floor of cos)
    for _ in range(2000):
        g.update(**dict(target, rpy=np.zeros(3)))
    assert g.output(**target)[2] == pytest.approx(min(0.5 * 4.0, 2.0) * 0.2, abs=1e-12)
    assert g.state.d["search_dir"] == side


def test_a_target_straight_behind_is_turned_to_on_the_left(pursuit):
    """Bearing pi: the one angle wrap says (-pi, pi], so the turn is +pi (the block's own
    wrap said -pi before, and turned right)."""
    g = pursuit()
    g.update(**seen(-4.0, 0.0))
    assert g.output(**seen(-4.0, 0.0))[1] == H and g.state.d["search_dir"] == 1.0


def test_a_lost_target_is_chased_for_memory_seconds_then_searched_for(pursuit):
    g = pursuit()
    for _ in range(10):
        g.update(**seen(3.0, -1.0))           # last seen on the right
    lost = dict(seen(9.0, 9.0), visible=False)   # what the sensor holds while it sees nothing
    for k in range(64):                       # unseen for up to memory = 64 steps: still chased
        g.update(**lost)
        out = g.output(**lost)
        assert out[5] and not out[7], k
        np.testing.assert_array_equal(out[6], [3.0, -1.0, 0.1])   # toward where it was last seen
    g.update(**lost)                          # the 65th step: searching
    v_d, yaw_d, speed, a_d, rate, look, look_at, searching = g.output(**lost)
    assert searching and not look and rate == -2.0
    for _ in range(3000):
        g.update(**lost)
    assert g.output(**lost)[2] == pytest.approx(0.25, abs=1e-12)       # walks at search_speed
    g.update(**seen(3.0, -1.0))               # seen again: chasing at once
    assert not g.output(**seen(3.0, -1.0))[7]


def test_the_heading_command_turns_the_short_way_across_pi(pursuit):
    """From a bearing of 3.1 rad to -3.1 rad is 0.083 rad to the left, through pi: yaw_d
    goes there and comes out wrapped, at -3.1."""
    g = pursuit(max_turn_rate=64.0)           # fast enough to reach any bearing in a few steps

    def at(bearing):
        return seen(4.0 * math.cos(bearing), 4.0 * math.sin(bearing))

    for _ in range(20):
        g.update(**at(3.1))
    assert g.output(**at(3.1))[1] == pytest.approx(3.1, abs=1e-12)
    g.update(**at(-3.1))
    v_d, yaw_d, speed, a_d, rate, *_ = g.output(**at(-3.1))
    assert yaw_d == pytest.approx(-3.1, abs=1e-12)
    assert rate == pytest.approx((2 * math.pi - 6.2) / H, rel=1e-9)     # turning left, not 6.2 rad right
