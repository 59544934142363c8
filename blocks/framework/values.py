"""Plain values: the one conversion of YAML data, numpy values and results into
Python's own scalars, lists and dicts, and the one number coercion.

* :func:`plain` keeps every float as it is (NaN and infinities too): for YAML and
  for comparisons.
* :func:`jsonable` is :func:`plain` with NaN and infinities as ``None``, so that the
  result is strict JSON (``summary.json``, ``blocks --json``, sweep tables).
"""
from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def plain(value: Any, nonfinite: Any = "keep") -> Any:
    """Dicts (string keys), lists and Python scalars from YAML data, numpy arrays and
    scalars. ``nonfinite``: ``"keep"``, or the value that replaces NaN and infinities."""
    if isinstance(value, dict):
        return {str(k): plain(v, nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v, nonfinite) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), nonfinite)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if (math.isfinite(v) or nonfinite == "keep") else nonfinite
    if isinstance(value, np.generic):
        return value.item()
    return value


def jsonable(value: Any) -> Any:
    """:func:`plain`, with NaN and infinities as None (strict JSON)."""
    return plain(value, nonfinite=None)


def hashable(value: Any) -> Any:
    """A value usable as a dict key: lists and dicts as their canonical JSON text."""
    if isinstance(value, (list, dict)):
        return json.dumps(jsonable(value), sort_keys=True)
    return value


def to_float(value: Any) -> float:
    """A float from a number or a numeric string (YAML 1.1 reads ``1e-6`` as a string).

    Raises ValueError (with a message for the user) for booleans, NaN, text and other
    types; infinities pass (callers that need finite values check bounds)."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"expected a number, got {value!r}")
    if isinstance(value, str):
        text = value.strip()
        try:
            out = float(text)
        except ValueError:
            raise ValueError(f"expected a number, got the string {_short(value)!r}") from None
    elif isinstance(value, (int, float, np.integer, np.floating)):
        try:
            out = float(value)
        except OverflowError:
            raise ValueError("number too large") from None
    else:
        raise ValueError(f"expected a number, got {_short(value)}")
    if math.isnan(out):
        raise ValueError("NaN is not a valid value")
    return out


def number_or_none(value: Any) -> float | None:
    """A finite float, or None for anything else (a table cell that is not a number)."""
    if value is None or isinstance(value, str):
        return None
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return f if math.isfinite(f) else None


def _short(value: Any, limit: int = 60) -> str:
    """repr of a string shortened; repr of anything else shortened."""
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
