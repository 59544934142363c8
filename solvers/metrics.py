"""Post-run metrics: figures computed from what a run logged, into summary.json.

A diagram lists them under ``metrics:``, each a registered name or ``{name: {args}}``::

    metrics:
      - step_response: {signal: position.y, target: 1.0}

Libraries register more with :func:`register_metric` (the locomotion figures do).
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from gaitflow.blocks.errors import GaitflowError

MetricFn = Callable[..., dict]
_METRICS: dict[str, MetricFn] = {}


def jsonable(value):
    """A JSON-friendly copy: Python scalars, lists and dicts; NaN and infinity become None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def register_metric(name: str):
    def deco(fn: MetricFn) -> MetricFn:
        _METRICS[name] = fn
        return fn
    return deco


def metric_names() -> list[str]:
    from gaitflow.blocks.registry import load_builtin
    load_builtin()
    import gaitflow.solvers.locomotion_metrics  # noqa: F401  (registers "locomotion")
    return sorted(_METRICS)


def _entries(diagram) -> list[tuple[str, dict]]:
    out = []
    for item in diagram.metrics:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, args), = item.items()
            out.append((str(name), dict(args or {})))
        else:
            raise GaitflowError(f"metrics: expected a name or {{name: {{args}}}}, got {item!r}")
    return out


def check_metrics(diagram) -> None:
    """Refuse unknown metric names before a run starts."""
    known = metric_names()
    for name, _ in _entries(diagram):
        if name not in known:
            import difflib
            near = difflib.get_close_matches(name, known, n=2)
            raise GaitflowError(f"unknown metric {name!r}", None,
                                hint=(f"did you mean {' or '.join(near)}? " if near else "") + f"metrics: {', '.join(known)}")


def compute_metrics(result) -> dict[str, Any]:
    check_metrics(result.diagram)
    out: dict[str, Any] = {}
    for name, args in _entries(result.diagram):
        try:
            out.update(_METRICS[name](result, **args))
        except (KeyError, ValueError, TypeError) as exc:
            out[f"{name}_error"] = str(exc)
    return out


def step_response_figures(t: np.ndarray, y: np.ndarray, target: float, start: float = 0.0,
                          initial: float = 0.0, band: float = 0.02) -> dict[str, float]:
    """Overshoot (%), peak time and settling time (band, default 2 %) of a step response.

    Peak and settling times are interpolated between samples, so they do not depend on
    the logging step to first order.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    keep = t >= start
    t, y = t[keep] - start, y[keep]
    span = target - initial
    if span == 0:
        raise ValueError("target equals the initial value")
    z = (y - initial) / span
    k = int(np.argmax(z))
    if 0 < k < len(z) - 1:   # parabola through the three samples around the peak
        y0, y1, y2 = z[k - 1], z[k], z[k + 1]
        denom = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / denom if denom != 0 else 0.0
        peak_t = t[k] + shift * (t[k + 1] - t[k])
        peak = y1 - 0.25 * (y0 - y2) * shift
    else:
        peak_t, peak = t[k], z[k]
    outside = np.flatnonzero(np.abs(z - 1.0) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == len(z) - 1:
        settle = float("nan")
    else:
        i = outside[-1]
        e0, e1 = abs(z[i] - 1.0) - band, abs(z[i + 1] - 1.0) - band
        settle = t[i] + (t[i + 1] - t[i]) * e0 / (e0 - e1) if e0 != e1 else t[i + 1]
    return {"overshoot_pct": float(100.0 * (peak - 1.0)), "peak_time_s": float(peak_t),
            "settling_time_s": float(settle), "final_value": float(y[-1])}


@register_metric("step_response")
def step_response(result, signal: str, target: float = 1.0, start: float = 0.0, initial: float = 0.0,
                  band: float = 0.02) -> dict:
    figs = step_response_figures(result.t, result[signal], float(target), float(start), float(initial), float(band))
    return {"step_response": {"signal": signal, **figs}}


@register_metric("pursuit")
def pursuit(result, ball: str = "ball", planner: str = "planner") -> dict:
    """Catches of the ball (§8): how many, and when (the times the catch count rose)."""
    catches = np.asarray(result[f"{ball}.catches"]).reshape(-1)
    rises = np.flatnonzero(np.diff(catches) > 0) + 1
    out = {"catches": int(catches[-1]) if catches.size else 0,
           "catch_times": [float(result.t[i]) for i in rises]}
    key = f"{planner}.searching"
    if key in result.signals:
        out["searching_fraction"] = float(np.mean(result.signals[key]))
    return out
