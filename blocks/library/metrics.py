"""Generic metrics of a run: figures of what it logged, into summary.json.

    metrics:
      - step_response: {signal: position.y, target: 1.0}
"""
from __future__ import annotations

from gaitflow.blocks.framework.registry import register_metric
from gaitflow.blocks.kernels.step_response import step_response_figures


@register_metric("step_response")
def step_response(result, signal: str, target: float = 1.0, start: float = 0.0, initial: float = 0.0,
                  band: float = 0.02, end: float | None = None, name: str = "step_response") -> dict:
    """Overshoot, peak, rise and settling times and steady-state error of ``signal``
    (:func:`~gaitflow.blocks.kernels.step_response.step_response_figures`); several in
    one diagram each give their own ``name``."""
    figs = step_response_figures(result.t, result[signal], float(target), float(start), float(initial),
                                 float(band), None if end is None else float(end))
    return {str(name): {"signal": signal, **figs}}


