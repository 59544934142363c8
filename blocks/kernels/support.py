"""Static stability (paper §7: the walk's leg order "ensures that the center of mass is
always within the triangle formed by the tips of the legs on the ground"): whether the
c.o.g. projected on the ground lies in the convex hull of the feet that are down. The one
test of it, used by the gait figures (``static_stability_fraction``) and by the video's
c.o.g. marker, so the two agree.
"""
from __future__ import annotations

from itertools import combinations

import numpy as np

#: Tolerance for "on the edge of the support polygon counts as inside", m.
EDGE_TOL = 1e-9


def support_mask(point, feet, down, tol: float = EDGE_TOL) -> np.ndarray:
    """Per sample, True if the 2-D point lies in the convex hull of the feet that are down.

    point (m, 2), feet (m, n, 2), down (m, n) bool. In 2-D a point is in the hull of a set
    exactly when it is in a triangle of three of its points (Caratheodory), so the test runs
    over the leg triples, vectorised over samples; triangles without area are skipped, so
    fewer than 3 feet down or all feet in a line is outside. A point within ``tol`` (m) of
    an edge counts as inside.
    """
    point = np.asarray(point, float).reshape(-1, 2)
    feet = np.asarray(feet, float).reshape(len(point), -1, 2)
    down = np.asarray(down, bool).reshape(feet.shape[:2])
    inside = np.zeros(len(point), bool)
    for i, j, k in combinations(range(feet.shape[1]), 3):
        a, b, c = feet[:, i], feet[:, j], feet[:, k]
        twice_area = _cross(b - a, c - a)
        ok = down[:, i] & down[:, j] & down[:, k] & (np.abs(twice_area) > 1e-12)
        ok &= np.all(np.isfinite(point), axis=1) & np.isfinite(twice_area)
        if not ok.any():
            continue
        sign = np.where(twice_area >= 0, 1.0, -1.0)   # make every triangle counter-clockwise
        for v0, v1 in ((a, b), (b, c), (c, a)):
            edge = v1 - v0
            length = np.hypot(edge[:, 0], edge[:, 1])
            with np.errstate(invalid="ignore", divide="ignore"):
                dist = sign * _cross(edge, point - v0) / length
            ok &= dist >= -tol
        inside |= ok
    return inside


def point_in_support(point, feet, tol: float = EDGE_TOL) -> bool:
    """True if the 2-D point lies in the convex hull of the feet (n, 2), all down
    (see :func:`support_mask`)."""
    feet = np.asarray(feet, float).reshape(1, -1, 2)
    return bool(support_mask(np.asarray(point, float).reshape(1, 2), feet,
                             np.ones(feet.shape[:2], bool), tol)[0])


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


__all__ = ["EDGE_TOL", "support_mask", "point_in_support"]
