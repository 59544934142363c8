"""The linear inverted pendulum and capture-point placement (kernels.balance), against
closed forms and a numerical integration."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitflow.blocks.kernels.balance import (
    capture_offsets,
    lip_frequency,
    lip_predict,
    nearest_support_point,
    normal_toward,
)


def test_lip_prediction_is_the_pendulums_motion():
    w = lip_frequency(0.8)
    assert w == pytest.approx(math.sqrt(9.81 / 0.8))
    sol = solve_ivp(lambda t, s: [s[1], w * w * (s[0] - 0.1)], (0.0, 0.7), [0.03, -0.2], rtol=1e-11, atol=1e-12)
    x, v = lip_predict(0.03, -0.2, 0.1, w, 0.7)
    assert (x, v) == pytest.approx((sol.y[0, -1], sol.y[1, -1]), abs=1e-8)


def test_the_capture_point_diverges_from_the_pivot_at_w_and_stands_still_on_it():
    w, p = 3.0, 0.05
    c, v = 0.0, 0.4
    x, u = lip_predict(c, v, p, w, 0.5)
    assert x + u / w - p == pytest.approx((c + v / w - p) * math.exp(w * 0.5))
    # a foot set on the capture point brings the body to rest over it
    xi = c + v / w
    x, u = lip_predict(c, v, xi, w, 5.0)
    assert x == pytest.approx(xi, abs=1e-6) and u == pytest.approx(0.0, abs=1e-5)


def test_the_periodic_gaits_offsets_repeat_step_after_step():
    """Steps of length L, time T, feet W apart, each set b_fwd behind and b_lat outward of
    the capture point at touchdown: the capture point's offset from the foot at each
    touchdown is the same, step after step, and the body advances L per step."""
    w, T, L, W = 3.2, 0.4, 0.3, 0.2
    b_fwd, b_lat = capture_offsets(w, T, L, W)
    assert b_fwd == pytest.approx(L / (math.exp(w * T) - 1)) and b_lat == pytest.approx(W / (math.exp(w * T) + 1))
    # start on the periodic orbit: capture point b_fwd ahead and b_lat inward of the left foot
    foot = np.array([0.0, W / 2])
    xi = foot + np.array([b_fwd, -b_lat])
    side = 1.0
    for _ in range(6):
        xi = foot + (xi - foot) * math.exp(w * T)            # one step's single support
        side = -side
        new = xi + np.array([-b_fwd, side * b_lat])          # the next foot, outward on its side
        assert new[0] - foot[0] == pytest.approx(L) and new[1] == pytest.approx(side * W / 2)
        foot = new


def test_the_nearest_support_point_of_a_point_a_line_and_a_polygon():
    assert nearest_support_point(0.3, 0.2, [(0.0, 0.1)]) == (0.0, 0.1)
    assert nearest_support_point(0.0, 0.0, [(-0.2, 0.1), (0.2, 0.1)]) == pytest.approx((0.0, 0.1))
    assert nearest_support_point(0.5, 0.0, [(-0.2, 0.1), (0.2, 0.1)]) == pytest.approx((0.2, 0.1))
    tri = [(0.2, 0.1), (0.2, -0.1), (-0.2, 0.0)]
    assert nearest_support_point(0.0, 0.0, tri) == (0.0, 0.0)                 # inside: itself
    assert nearest_support_point(0.4, 0.0, tri) == pytest.approx((0.2, 0.0))  # outside: the edge
    assert nearest_support_point(1.0, 2.0, []) == (1.0, 2.0)                  # flight: no pivot


def test_the_normal_across_a_support_points_to_the_given_side():
    line = [(0.2, 0.09), (-0.2, 0.0), (0.0, 0.045)]
    nx, ny = normal_toward(line, (0.2, -0.09), (0.0, 1.0))
    assert math.hypot(nx, ny) == pytest.approx(1.0)
    assert nx * 0.4 + ny * 0.09 == pytest.approx(0.0, abs=1e-12)       # across the line
    assert (0.2 - 0.2) * nx + (-0.09 - 0.09) * ny > 0                     # toward the point
    assert normal_toward([(0.0, 0.1)], (0.0, -0.1), (0.0, 1.0)) == (0.0, -1.0)   # one foot: +-across
