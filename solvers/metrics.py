"""Post-run metrics: figures computed from what a run logged, into summary.json.

A diagram lists them under ``metrics:``, each a registered name or ``{name: {args}}``::

    metrics:
      - step_response: {signal: position.y, target: 1.0}

Metrics register by name like blocks (``gaitflow.blocks.framework.registry.register_metric``):
the generic ones in ``blocks/library/metrics.py``, the gait figures in
``blocks/locomotion/metrics.py``. This module checks and computes them after a run.
"""
from __future__ import annotations

from typing import Any

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.registry import lookup_metric, metric_names


def _entries(diagram) -> list[tuple[str, dict]]:
    out = []
    for item in diagram.metrics:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, args), = item.items()
            out.append((str(name), dict(args or {})))
        else:
            raise GaitflowError(f"metrics: expected a name or {{name: {{args}}}}, got {item!r}", _where(diagram))
    return out


def _where(diagram) -> Loc:
    """The metrics: entry in the file when the loader recorded it, else the diagram's file."""
    locs = getattr(diagram, "locs", None) or {}
    return locs.get("metrics") or Loc(str(diagram.source) if getattr(diagram, "source", None)
                                      else f"<diagram {diagram.name}>")


def check_metrics(diagram) -> None:
    """Refuse unknown metric names before a run starts."""
    known = metric_names()
    for name, _ in _entries(diagram):
        if name not in known:
            raise GaitflowError(f"unknown metric {name!r}", _where(diagram),
                                hint=((did_you_mean(name, known) or "") + f" metrics: {', '.join(known)}").strip())


def compute_metrics(result) -> dict[str, Any]:
    check_metrics(result.diagram)
    out: dict[str, Any] = {}
    for name, args in _entries(result.diagram):
        try:
            out.update(lookup_metric(name)(result, **args))
        except (KeyError, ValueError, TypeError) as exc:
            out[f"{name}_error"] = str(exc)
    return out

__all__ = ["check_metrics", "compute_metrics", "metric_names"]
