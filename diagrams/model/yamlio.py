"""YAML reading that remembers where every value came from (for file:line:col errors).

Mappings load as :class:`MDict` and sequences as :class:`MList`; both keep the 1-based
line and column of each key and item. Scalars are resolved as YAML 1.2 does for
numbers, so ``1e-6`` is a float, not a string (the YAML 1.1 trap).
"""
from __future__ import annotations

import re

import yaml

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.names import did_you_mean

_FLOAT_12 = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")


class MDict(dict):
    """A dict that knows the location of each key (``key_loc``) and value (``loc``)."""

    def __init__(self, *args, here: Loc | None = None, **kw):
        super().__init__(*args, **kw)
        self.here = here or Loc()
        self.key_locs: dict = {}
        self.value_locs: dict = {}

    def key_loc(self, key) -> Loc:
        return self.key_locs.get(key, self.here)

    def loc(self, key) -> Loc:
        return self.value_locs.get(key, self.key_loc(key))


class MList(list):
    """A list that knows the location of each item."""

    def __init__(self, *args, here: Loc | None = None):
        super().__init__(*args)
        self.here = here or Loc()
        self.item_locs: list[Loc] = []

    def loc(self, index: int) -> Loc:
        return self.item_locs[index] if 0 <= index < len(self.item_locs) else self.here


def _loc(node, file: str) -> Loc:
    return Loc(file, node.start_mark.line + 1, node.start_mark.column + 1)


class _Loader(yaml.SafeLoader):
    pass


def _build(node, file: str):
    if isinstance(node, yaml.MappingNode):
        out = MDict(here=_loc(node, file))
        for key_node, value_node in node.value:
            key = _build(key_node, file)
            if not isinstance(key, (str, int, float, bool)) or key is None:
                raise GaitflowError("mapping keys must be plain scalars", _loc(key_node, file))
            if key in out:
                raise GaitflowError(f"duplicate key {key!r}", _loc(key_node, file),
                                    hint=f"first given at line {out.key_loc(key).line}")
            out[key] = _build(value_node, file)
            out.key_locs[key] = _loc(key_node, file)
            out.value_locs[key] = _loc(value_node, file)
        return out
    if isinstance(node, yaml.SequenceNode):
        out = MList(here=_loc(node, file))
        for item in node.value:
            out.append(_build(item, file))
            out.item_locs.append(_loc(item, file))
        return out
    loader = _Loader("")
    if node.tag == "tag:yaml.org,2002:str" and node.style is None and _FLOAT_12.match(node.value):
        v = node.value
        return float(v) if any(c in v for c in ".eE") else int(v)
    return loader.construct_object(node, deep=True)


def load_text(text: str, file: str = "<input>"):
    """Parse YAML text into MDict/MList/scalars; syntax errors carry their location."""
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = Loc(file, mark.line + 1, mark.column + 1) if mark else Loc(file)
        raise GaitflowError(f"YAML syntax: {exc.problem or exc.context}", loc) from None
    if node is None:
        return MDict(here=Loc(file, 1, 1))
    return _build(node, file)


def load_mapping_file(path, keys, what: str, example: str) -> MDict:
    """A YAML file that must be a mapping with only the given top-level keys
    (``what``: "a diagram", "an experiment"; ``example``: the keys to suggest)."""
    data = load_file(path)
    if not isinstance(data, MDict):
        raise GaitflowError(f"{what} file must be a mapping ({example})",
                            getattr(data, "here", Loc(str(path), 1, 1)))
    data.here = Loc(str(path), 1, 1)
    for key in data:
        if key not in keys:
            raise GaitflowError(f"unknown key {key!r} in {what}", data.key_loc(key),
                                hint=did_you_mean(str(key), keys) or f"keys: {', '.join(keys)}")
    return data


def load_file(path) -> object:
    path = str(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise GaitflowError(f"cannot read {path}: {exc.strerror}", Loc(path)) from None
    return load_text(text, path)
