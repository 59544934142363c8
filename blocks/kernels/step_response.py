"""The figures of a step response: overshoot, peak, rise and settling times, steady-state
error. One home for them: the ``step_response`` metric, the controller tests and the
lessons all use :func:`step_response_figures`.

Times are interpolated between samples (the peak by a parabola through the three samples
around the maximum, crossings linearly), so they do not depend on the logging step to
first order. Units: per cent and seconds from the step's start. A figure that cannot be
had (the response never settles, never rises to 90 %) is NaN, which summary.json writes
as null.
"""
from __future__ import annotations

import math

import numpy as np


def _crossing(t: np.ndarray, z: np.ndarray, level: float) -> float:
    """The first time z reaches level (linear interpolation), or NaN."""
    above = np.flatnonzero(z >= level)
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    z0, z1 = z[k - 1], z[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (level - z0) / (z1 - z0))


def step_response_figures(t, y, target: float = 1.0, start: float = 0.0, initial: float = 0.0,
                          band: float = 0.02, end: float | None = None) -> dict[str, float]:
    """Figures of the response y(t) to a step from ``initial`` to ``target`` at ``start``,
    over ``start <= t <= end``.

    ``overshoot_pct``: 100 (peak - 1) of the normalised response z = (y - initial) /
    (target - initial); ``peak_time_s``; ``rise_time_s``: from 10 % to 90 %;
    ``settling_time_s``: the last time |z - 1| leaves ``band``; ``steady_state_error``:
    target - y at the end of the window; ``final_value``: y there.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    keep = (t >= start) & (t <= (math.inf if end is None else end))
    t, y = t[keep] - start, y[keep]
    if t.size < 2:
        raise ValueError("fewer than two samples in the step's window")
    span = target - initial
    if span == 0:
        raise ValueError("target equals the initial value")
    z = (y - initial) / span
    k = int(np.argmax(z))
    peak_t, peak = float(t[k]), float(z[k])
    if 0 < k < len(z) - 1:
        z0, z1, z2 = z[k - 1], z[k], z[k + 1]
        denom = z0 - 2 * z1 + z2
        if denom < 0:
            shift = 0.5 * (z0 - z2) / denom
            peak_t = float(t[k] + shift * (t[k + 1] - t[k]))
            peak = float(z1 - 0.25 * (z0 - z2) * shift)
    outside = np.flatnonzero(np.abs(z - 1.0) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == len(z) - 1:
        settle = math.nan
    else:
        i = int(outside[-1])
        e0, e1 = abs(z[i] - 1.0) - band, abs(z[i + 1] - 1.0) - band
        settle = float(t[i] + (t[i + 1] - t[i]) * e0 / (e0 - e1)) if e0 != e1 else float(t[i + 1])
    rise = _crossing(t, z, 0.9) - _crossing(t, z, 0.1)
    return {"overshoot_pct": 100.0 * (peak - 1.0), "peak_time_s": peak_t, "rise_time_s": float(rise),
            "settling_time_s": settle, "steady_state_error": float(target - y[-1]), "final_value": float(y[-1])}
