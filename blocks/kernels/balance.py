"""Balance on a line or a point of support (docs/creature-format.md, "Line and point
support"): the linear inverted pendulum and capture-point foot placement.

With two feet down the force distributor (§5) cannot make the moment about the line
through them (every foot force has no arm about it, so that moment is fixed by the total
force), and with one foot down no moment about the foot at all: the c.o.g. then moves as
a linear inverted pendulum (LIP) of height h over the point of support nearest to it,

    c_ddot = w^2 (c - p),   w = sqrt(g / h),

and the body is balanced by where the feet go (Raibert's foot placement, in the
capture-point form of Pratt et al. 2006 and Englsberger et al. 2011). The capture point
xi = c + c_dot / w is where a foot would bring the body to rest; a periodic gait places
each foot a fixed offset from the capture point predicted at touchdown: for steps of
length L and duration T (E = e^(w T)), b_fwd = L / (E - 1) behind it (the next step
carries the body on at the same speed) and, for feet a width W apart, b_lat = W / (E + 1)
outward (the c.o.g. sways between them and comes back). Pure functions of floats.
"""
from __future__ import annotations

import math

__all__ = ["lip_frequency", "lip_predict", "nearest_support_point", "capture_offsets", "normal_toward"]


def lip_frequency(height: float, g: float = 9.81) -> float:
    """w = sqrt(g / h) of the linear inverted pendulum, 1/s."""
    return math.sqrt(g / max(height, 1e-6))


def lip_predict(c: float, v: float, p: float, w: float, tau: float) -> tuple[float, float]:
    """Position and velocity of one horizontal axis of the LIP after tau seconds over the
    pivot p: c(tau) = p + (c - p) cosh(w tau) + v / w sinh(w tau)."""
    ch, sh = math.cosh(w * tau), math.sinh(w * tau)
    return p + (c - p) * ch + v / w * sh, (c - p) * w * sh + v * ch


def nearest_support_point(x: float, y: float, feet: list) -> tuple[float, float]:
    """The point of the support (the convex hull of the feet down, (x, y) pairs) nearest
    to (x, y): (x, y) itself inside a polygon of three or more feet, the nearest point of
    the segment for two, the foot for one; (x, y) with no foot down (a flight: no pivot)."""
    if not feet:
        return x, y
    if len(feet) >= 3 and _inside(x, y, feet):
        return x, y
    if len(feet) == 1:
        return feet[0][0], feet[0][1]
    best, best_d = None, math.inf
    for i in range(len(feet)):
        for j in range(i + 1, len(feet)):
            q = _on_segment(x, y, feet[i], feet[j])
            d = (q[0] - x) ** 2 + (q[1] - y) ** 2
            if d < best_d:
                best, best_d = q, d
    return best


def capture_offsets(w: float, step_time: float, step_length: float, width: float) -> tuple[float, float]:
    """(b_fwd, b_lat): how far behind and how far outward of the capture point at
    touchdown a periodic LIP gait sets a foot down, for steps of length step_length (m)
    and duration step_time (s) with the feet width (m) apart (module docstring)."""
    e = math.exp(w * max(step_time, 1e-6))
    return step_length / (e - 1.0), width / (e + 1.0)


def normal_toward(feet: list, toward: tuple, across: tuple) -> tuple[float, float]:
    """The unit vector across the support ``feet`` that points to the side of ``toward``:
    the normal of the line through its two feet farthest apart; for one foot, +-``across``
    (a unit vector, e.g. across the heading)."""
    best, a, b = -1.0, None, None
    for i in range(len(feet)):
        for j in range(i + 1, len(feet)):
            d = (feet[j][0] - feet[i][0]) ** 2 + (feet[j][1] - feet[i][1]) ** 2
            if d > best:
                best, a, b = d, feet[i], feet[j]
    if best > 1e-12:
        nx, ny = -(b[1] - a[1]), b[0] - a[0]
        norm = math.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        ref = feet[0]
    else:
        nx, ny = across
        ref = feet[0]
    side = (toward[0] - ref[0]) * nx + (toward[1] - ref[1]) * ny
    return (nx, ny) if side >= 0.0 else (-nx, -ny)


def _on_segment(x, y, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    s = 0.0 if n2 < 1e-18 else min(max(((x - a[0]) * dx + (y - a[1]) * dy) / n2, 0.0), 1.0)
    return a[0] + s * dx, a[1] + s * dy


def _inside(x, y, feet) -> bool:
    """(x, y) in the convex hull of the points: inside some triangle of three of them."""
    n = len(feet)
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                a, b, c = feet[i], feet[j], feet[k]
                d1 = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
                d2 = (c[0] - b[0]) * (y - b[1]) - (c[1] - b[1]) * (x - b[0])
                d3 = (a[0] - c[0]) * (y - c[1]) - (a[1] - c[1]) * (x - c[0])
                area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
                if abs(area) > 1e-12 and ((d1 >= 0 and d2 >= 0 and d3 >= 0) or (d1 <= 0 and d2 <= 0 and d3 <= 0)):
                    return True
    return False
