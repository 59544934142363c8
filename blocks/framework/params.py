"""Typed block parameters: one declaration that is the defaults, the checks and the schema.

PyYAML reads YAML 1.1, where ``1e-6`` is a string; :func:`Param.coerce` turns such
strings into numbers or refuses them, so no block ever sees a number as text.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.values import jsonable, to_float

KINDS = ("float", "int", "bool", "str", "array", "strs", "any")
_REQUIRED = object()


class ParamError(ValueError):
    """A parameter value that does not fit its declaration."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.hint = hint


@dataclass(frozen=True)
class Param:
    """One parameter: kind, default, bounds, unit and a one-line description.

    kind is one of ``float``, ``int``, ``bool``, ``str``, ``array`` (numbers, a scalar
    or nested lists, returned as a read-only float ndarray), ``strs`` (a list of
    strings) and ``any`` (plain YAML data, for tables). ``shape`` fixes an array's
    shape; ``choices`` restricts a string; ``bounds`` = (low, high), None for no bound,
    and a bounded number is finite; ``check`` is called with the coerced value
    and raises ParamError for one the block cannot use (e.g. a terrain's mapping).
    """

    name: str
    kind: str = "float"
    default: Any = _REQUIRED
    doc: str = ""
    unit: str = "1"
    bounds: tuple[float | None, float | None] | None = None
    choices: tuple[str, ...] | None = None
    shape: tuple[int, ...] | None = None
    check: Callable[[Any], Any] | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise TypeError(f"parameter {self.name}: unknown kind {self.kind!r}")

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED

    def coerce(self, value: Any) -> Any:
        """Return value converted to this parameter's kind, or raise ParamError."""
        kind = self.kind
        if kind == "float":
            out = _to_float(value)
        elif kind == "int":
            out = _to_int(value)
        elif kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise ParamError(f"expected true or false, got {value!r}")
            return bool(value)
        elif kind == "str":
            if not isinstance(value, str):
                raise ParamError(f"expected a string, got {value!r}")
            if self.choices is not None and value not in self.choices:
                raise ParamError(f"{value!r} is not one of {', '.join(map(repr, self.choices))}",
                                 hint=did_you_mean(value, self.choices))
            out = value
        elif kind == "strs":
            if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
                raise ParamError(f"expected a list of strings, got {value!r}")
            out = tuple(value)
        elif kind == "array":
            out = _to_array(value)
            if self.shape is not None and out.shape != tuple(self.shape):
                raise ParamError(f"expected shape {tuple(self.shape)}, got {out.shape}")
        else:
            out = value
        self._check_bounds(out)
        if self.check is not None:
            self.check(out)
        return out

    def _check_bounds(self, value) -> None:
        if self.bounds is None or self.kind not in ("float", "int", "array"):
            return
        lo, hi = self.bounds
        arr = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(arr)):   # a bounded number is finite (a period, a gain, a size)
            raise ParamError(f"value {value!r} is not finite",
                             hint=f"give a finite number (bounds: {'-inf' if lo is None else lo} .. "
                                  f"{'inf' if hi is None else hi})")
        if lo is not None and np.any(arr < lo):
            raise ParamError(f"value {value!r} is below the lower bound {lo}")
        if hi is not None and np.any(arr > hi):
            raise ParamError(f"value {value!r} is above the upper bound {hi}")

    def json_schema(self) -> dict:
        """JSON Schema of this parameter (numbers may also be written as expressions)."""
        expr = {"type": "string", "pattern": r".*\$\{.*\}.*"}
        if self.kind == "float":
            base: dict = {"type": "number"}
        elif self.kind == "int":
            base = {"type": "integer"}
        elif self.kind == "bool":
            base = {"type": "boolean"}
        elif self.kind == "str":
            base = {"type": "string"}
            if self.choices:
                base["enum"] = list(self.choices)
        elif self.kind == "strs":
            base = {"type": "array", "items": {"type": "string"}}
        elif self.kind == "array":
            base = {"anyOf": [{"type": "number"}, {"type": "array"}]}
        else:
            base = {}
        if self.bounds is not None and self.kind in ("float", "int"):
            lo, hi = self.bounds
            if lo is not None:
                base["minimum"] = lo
            if hi is not None:
                base["maximum"] = hi
        schema = {"anyOf": [base, expr]} if base else {}
        schema["description"] = f"{self.doc} [{self.unit}]".strip()
        if not self.required:
            schema["default"] = jsonable(self.default)
        return schema


def _to_float(value: Any) -> float:
    try:
        return to_float(value)
    except ValueError as exc:
        hint = "write numbers without quotes, e.g. 1.0e-6" if isinstance(value, str) else None
        raise ParamError(str(exc), hint=hint) from None


def _to_int(value: Any) -> int:
    f = _to_float(value)
    if not math.isfinite(f) or not f.is_integer():
        raise ParamError(f"expected an integer, got {value!r}")
    return int(f)


def _to_array(value: Any) -> np.ndarray:
    if isinstance(value, np.ndarray):
        out = value.astype(float, copy=True)
    else:
        def conv(v):
            if isinstance(v, (list, tuple)):
                return [conv(i) for i in v]
            return _to_float(v)
        try:
            out = np.array(conv(value), dtype=float)
        except ValueError as exc:  # ragged lists
            raise ParamError(f"expected a rectangular array of numbers: {exc}") from None
    if np.isnan(out).any():
        raise ParamError("NaN is not a valid parameter value")
    out.setflags(write=False)
    return out


class ParamSet(Mapping):
    """A block's parameter values: read-only, by name or attribute (``p.k``)."""

    __slots__ = ("_values", "__dict__")

    def __init__(self, values: dict[str, Any]):
        object.__setattr__(self, "_values", dict(values))
        # Plain instance attributes as well, so that ``p.k`` in a block's step is an
        # ordinary lookup (not a failed one, then __getattr__); names the class itself
        # has (keys, items, get, ...) stay reachable by name only, as before.
        cls = type(self)
        self.__dict__.update({k: v for k, v in self._values.items() if not hasattr(cls, k)})

    def __getattr__(self, name: str) -> Any:
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        raise AttributeError("parameters are read-only once a block is built")

    def __reduce__(self):  # copy, deepcopy and pickle rebuild it from its values
        return (type(self), (self._values,))

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"ParamSet({self._values!r})"


def bind_params(declared: tuple[Param, ...], given: Mapping[str, Any]) -> tuple[ParamSet, list[tuple[str, ParamError]]]:
    """Coerce given values against the declarations; return the set and the errors by key.

    Unknown keys and missing required parameters are errors, as in strict loading.
    """
    errors: list[tuple[str, ParamError]] = []
    by_name = {p.name: p for p in declared}
    values: dict[str, Any] = {}
    for key, raw in given.items():
        if key not in by_name:
            errors.append((key, ParamError(f"unknown parameter {key!r}",
                                           hint=did_you_mean(key, by_name) or
                                           f"parameters: {', '.join(by_name) or 'none'}")))
            continue
        try:
            values[key] = by_name[key].coerce(raw)
        except ParamError as exc:
            errors.append((key, ParamError(f"parameter {key!r}: {exc}", exc.hint)))
    for p in declared:
        if p.name in values or any(k == p.name for k, _ in errors):
            continue
        if p.required:
            errors.append((p.name, ParamError(f"missing required parameter {p.name!r} ({p.doc})")))
        else:
            values[p.name] = p.coerce(p.default) if p.kind in ("array", "strs") else p.default
    return ParamSet(values), errors
