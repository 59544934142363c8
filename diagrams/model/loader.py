"""Diagrams from YAML: ``extends`` with modifications, subsystems, parameter expressions.

The format (every key is optional but ``blocks``)::

    name: second_order
    extends: base.yaml            # Modelica's extends: state only what differs
    params: {u: 0.707, w: 3.14}   # diagram parameters, used as ${w} in block params
    blocks:
      kp: {type: math.Gain, params: {k: "${w}**2"}}
      leg: {diagram: leg.yaml, params: {length: 0.3}}   # a subsystem
    remove: [old_block]           # in a variant: drop a block of the base
    connections: [setpoint.y -> error.u1]
    log: [position.y]
    simulation: {duration: 10.0, step: 1.0e-3, solver: rk4, seed: 0}
    live: [{kp.k: [0.0, 20.0]}]   # what the live page may change while it runs (Knob)
    ports:                        # when used as a subsystem: its external ports
      inputs: {u: [kp.u]}
      outputs: {y: position.y}

In a variant, a block named as in the base merges its params into the base's (or is
replaced whole when its ``type`` changes); a connection into an input the base
already wires replaces the base's connection.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc
from gaitflow.blocks.framework.expr import ExpressionError
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.values import plain, to_float
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.diagram import Diagram, DiagramBuilder, Endpoint, Settings, parse_endpoint
from gaitflow.diagrams.model.substitute import NAME, references, substitute
from gaitflow.diagrams.model.yamlio import MDict, MList, decode, load_mapping_file, load_text, read_bytes, regular_file

TOP_KEYS = ("name", "description", "extends", "creature", "params", "blocks", "remove", "connections", "log",
            "simulation", "ports", "metrics", "meta", "live")
BLOCK_KEYS = ("type", "diagram", "params", "doc")
SIM_KEYS = ("duration", "step", "solver", "seed", "log_every", "rtol", "atol", "diverge_limit")


def find_diagram(name: str) -> Path:
    """A path as given, or the bare name of a shipped diagram (``dog_trot``); only a
    bare name may mean a shipped file, so a mistyped path is an error."""
    name = str(name)
    if shipped.is_bare_name(name):
        found = shipped.find(name, "diagram")
        if found is not None:
            return found
        if not os.path.lexists(name):
            raise GaitflowError(f"no such diagram: {name}", Loc("<command line>"),
                                hint=did_you_mean(name, shipped.names("diagram"))
                                or "give a path to a .yaml file, or a shipped diagram's name: "
                                + ", ".join(shipped.names("diagram")))
    try:
        return regular_file(name, Loc(_shown(name)), "diagram file")
    except GaitflowError as exc:
        if "no such" not in exc.message:
            raise
        raise GaitflowError(f"no such diagram file: {_shown(name)}", Loc(_shown(name)),
                            hint="give a path to a .yaml file, or a shipped diagram's name: "
                                 + ", ".join(shipped.names("diagram"))) from None


def _shown(text: str, n: int = 200) -> str:
    return text if len(text) <= n else text[:n] + "..."


def file_reference(text, base_dir: Path, loc: Loc, key: str) -> Path:
    """The file an ``extends:``, ``creature:``, ``diagram:`` or ``base:`` names, relative to
    the naming file's folder: a regular .yaml file below the size limit, else an error at
    ``loc`` (a directory, /dev/zero, a pipe, /dev/stdin, /etc/shadow, a name too long)."""
    if not isinstance(text, str) or not text:
        raise GaitflowError(f"{key}: expected a file name", loc)
    if "\0" in text or not text.endswith((".yaml", ".yml")):
        raise GaitflowError(f"{key}: {_shown(text, 80)!r} is not a .yaml file", loc,
                            hint=f"{key}: names a .yaml file, relative to {base_dir}")
    full = Path(base_dir) / text
    try:
        regular_file(full, loc, "file")
    except GaitflowError as exc:
        if "no such" in exc.message:
            raise GaitflowError(f"{key}: no such file {_shown(text, 80)!r}", loc,
                                hint=f"paths are relative to {base_dir}") from None
        raise GaitflowError(f"{key}: {exc.message}", loc, exc.hint) from None
    return full


# ---- raw specs: reading and extends ------------------------------------------------
def read_spec(path: str | Path, _stack: tuple = ()) -> MDict:
    """The diagram's mapping with every ``extends`` merged in (locations kept)."""
    path = Path(path).resolve()
    if path in _stack:
        chain = " -> ".join(p.name for p in _stack + (path,))
        raise GaitflowError(f"extends cycle: {chain}", Loc(str(path)))
    spec = load_mapping_file(path, TOP_KEYS, "a diagram", "name:, blocks:, connections:, ...")
    return resolve_references(spec, path, _stack)


def resolve_references(spec: MDict, path: Path, _stack: tuple = ()) -> MDict:
    """The spec of the file at ``path`` with its ``creature`` resolved and its ``extends``
    merged in; ``_stack``: the files that extend it (for cycles)."""
    spec.base_dir = path.parent  # type: ignore[attr-defined]
    if "creature" in spec:   # paths are relative to the file that names them
        creature_path = file_reference(spec["creature"], path.parent, spec.loc("creature"), "creature")
        spec["creature"] = str(creature_path.resolve())
    if "extends" not in spec:
        return spec
    base_path = spec["extends"]
    found = shipped.find(base_path, "diagram") if isinstance(base_path, str) else None
    if found is not None and not (path.parent / f"{base_path}").is_file():
        full = found   # a bare name: the shipped diagram, from any folder
    else:
        full = file_reference(base_path, path.parent, spec.loc("extends"), "extends")
    if full.resolve() in _stack + (path,):   # report it where the cycle closes, with a line
        chain = " -> ".join(p.name for p in _stack + (path, full.resolve()))
        raise GaitflowError(f"extends cycle: {chain}", spec.loc("extends"))
    base = read_spec(full, _stack + (path,))
    return merge_specs(base, spec)


#: The kind of value each top-level key holds (None, for "not given", is allowed too).
_MAPPING_KEYS = ("params", "blocks", "simulation", "ports", "meta")
_LIST_KEYS = ("connections", "log", "metrics", "remove", "live")
_PARAM_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def check_shapes(spec: MDict) -> None:
    """Each top-level value of a diagram (or a variant) of the kind its key needs: a
    mapping, a list or text; parameter names are identifiers (they are used as ``${name}``)."""
    for key in _MAPPING_KEYS:
        if spec.get(key) is not None and not isinstance(spec[key], dict):
            raise GaitflowError(f"{key}: expected a mapping, got {_kind(spec[key])}", spec.loc(key),
                                hint=f"write {key}: {{name: value, ...}}")
    for key in _LIST_KEYS:
        if spec.get(key) is not None and not isinstance(spec[key], list):
            raise GaitflowError(f"{key}: expected a list, got {_kind(spec[key])}", spec.loc(key),
                                hint=f"write {key}: [item, ...] or one item per line, each after '- '")
    for key in ("name", "description"):
        if key in spec and not (isinstance(spec[key], (str, int, float)) and not isinstance(spec[key], bool)):
            raise GaitflowError(f"{key}: expected text, got {_kind(spec[key])}", spec.loc(key))
    if "name" in spec and any(not ch.isprintable() for ch in str(spec["name"])):
        raise GaitflowError(f"name: {str(spec['name'])!r} has control characters", spec.loc("name"),
                            hint="a diagram's name is printable text (it names the run's folder)")
    for key in spec.get("params") or {}:
        if not isinstance(key, str) or not _PARAM_NAME.match(key):
            raise GaitflowError(f"params: bad parameter name {key!r}", spec["params"].key_loc(key),
                                hint="names are letters, digits and _, not starting with a digit (used as ${name})")
    ports = spec.get("ports") or {}
    for key in ports:
        if key not in ("inputs", "outputs"):
            raise GaitflowError(f"ports: unknown key {key!r}", ports.key_loc(key), hint="ports: {inputs: ..., outputs: ...}")
        if ports[key] is not None and not isinstance(ports[key], dict):
            raise GaitflowError(f"ports: {key}: expected a mapping of port names, got {_kind(ports[key])}",
                                ports.loc(key), hint=f"e.g. ports: {{{key}: {{u: [kp.u]}}}}")


def _kind(value) -> str:
    """What a value is, for messages: 'a mapping', 'a list', "the text 'x'", 'the number 1'."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing (null)"
    if isinstance(value, str):
        return f"the text {value!r}"
    return f"{value!r}"


def merge_specs(base: MDict, child: MDict) -> MDict:
    """The child spec laid over its base (``extends``): mappings merge key by key, blocks by
    name, connections, logs and metrics add up, ``remove`` drops blocks of the base."""
    check_shapes(base)
    check_shapes(child)
    out = MDict(base, here=child.here)
    out.key_locs, out.value_locs = dict(base.key_locs), dict(base.value_locs)
    out.base_dir = child.base_dir  # type: ignore[attr-defined]
    for key, value in child.items():
        if key == "extends":
            continue
        if key in ("params", "simulation", "meta", "ports"):
            merged = MDict(base.get(key, {}), here=child.loc(key))
            if isinstance(base.get(key), MDict):
                merged.key_locs.update(base[key].key_locs)
                merged.value_locs.update(base[key].value_locs)
            if isinstance(value, MDict):
                merged.update(value)
                merged.key_locs.update(value.key_locs)
                merged.value_locs.update(value.value_locs)
            value = merged
        elif key == "blocks":
            value = _merge_blocks(base.get("blocks", MDict()), value, child)
        elif key == "connections":
            value = _merge_connections(base.get("connections", MList()), value)
        elif key in ("log", "metrics"):
            merged = MList(here=child.loc(key))
            child_names = {_metric_name(m) for m in (value or [])} if key == "metrics" else set()
            for i, item in enumerate(base.get(key, []) or []):
                if key == "metrics" and _metric_name(item) in child_names:
                    continue   # the variant's entry replaces the base's
                merged.append(item)
                merged.item_locs.append(base[key].loc(i) if isinstance(base[key], MList) else base.here)
            for i, item in enumerate(value or []):
                if item not in merged:
                    merged.append(item)
                    merged.item_locs.append(value.loc(i))
            value = merged
        out[key] = value
        out.key_locs[key], out.value_locs[key] = child.key_loc(key), child.loc(key)
    for i, name in enumerate(child.get("remove", []) or []):
        blocks = out.get("blocks", MDict())
        if not isinstance(name, str):
            raise GaitflowError(f"remove: expected a block name, got {_kind(name)}", child["remove"].loc(i))
        if name not in blocks:
            raise GaitflowError(f"remove: the base has no block {name!r}", child["remove"].loc(i),
                                hint=did_you_mean(str(name), blocks))
        del blocks[name]
        conns = out.get("connections", MList())
        keep = MList(here=conns.here)
        for j, text in enumerate(conns):
            try:
                src, dst = _split_connection(text)
            except ValueError:
                src = dst = None
            if src is None or (src.block != name and dst.block != name):
                keep.append(text)
                keep.item_locs.append(conns.loc(j))
        out["connections"] = keep
        logs = out.get("log", MList())
        kept_logs = MList(here=getattr(logs, "here", Loc()))
        for j, text in enumerate(logs or []):
            if not (isinstance(text, str) and text.rsplit(".", 1)[0] == name):
                kept_logs.append(text)
                kept_logs.item_locs.append(logs.loc(j) if isinstance(logs, MList) else Loc())
        if "log" in out:
            out["log"] = kept_logs
    out.pop("remove", None)
    return out


def _metric_name(item) -> str:
    return next(iter(item)) if isinstance(item, dict) and item else str(item)


def _merge_blocks(base: MDict, child: MDict, child_spec: MDict) -> MDict:
    if not isinstance(child, MDict):
        raise GaitflowError("blocks: expected a mapping of block names", child_spec.loc("blocks"))
    out = MDict(base, here=child.here)
    out.key_locs, out.value_locs = dict(base.key_locs), dict(base.value_locs)
    for name, entry in child.items():
        if name in base and isinstance(entry, MDict) and isinstance(base[name], MDict) and \
                entry.get("type", base[name].get("type")) == base[name].get("type") and \
                entry.get("diagram", base[name].get("diagram")) == base[name].get("diagram"):
            merged = MDict(base[name], here=entry.here)
            merged.key_locs, merged.value_locs = dict(base[name].key_locs), dict(base[name].value_locs)
            params = MDict(base[name].get("params", {}) or {}, here=entry.loc("params") if "params" in entry else base[name].here)
            if isinstance(base[name].get("params"), MDict):
                params.key_locs.update(base[name]["params"].key_locs)
                params.value_locs.update(base[name]["params"].value_locs)
            if isinstance(entry.get("params"), MDict):
                params.update(entry["params"])
                params.key_locs.update(entry["params"].key_locs)
                params.value_locs.update(entry["params"].value_locs)
            for k, v in entry.items():
                if k != "params":
                    merged[k] = v
                    merged.key_locs[k], merged.value_locs[k] = entry.key_loc(k), entry.loc(k)
            merged["params"] = params
            entry = merged
        out[name] = entry
        out.key_locs[name], out.value_locs[name] = child.key_loc(name), child.loc(name)
    return out


def _merge_connections(base: MList, child: MList) -> MList:
    child_dsts = set()
    for text in child or []:
        try:
            child_dsts.add(_split_connection(text)[1])
        except ValueError:
            pass
    out = MList(here=getattr(child, "here", Loc()))
    for i, text in enumerate(base or []):
        try:
            if _split_connection(text)[1] in child_dsts:
                continue   # the variant rewires this input
        except ValueError:
            pass
        out.append(text)
        out.item_locs.append(base.loc(i))
    for i, text in enumerate(child or []):
        out.append(text)
        out.item_locs.append(child.loc(i))
    return out


def _split_connection(text) -> tuple[Endpoint, Endpoint]:
    if not isinstance(text, str) or "->" not in text:
        raise ValueError(f"expected 'a.y -> b.u', got {text!r}")
    src, dst = text.split("->", 1)
    return parse_endpoint(src), parse_endpoint(dst)


# ---- parameters ---------------------------------------------------------------------
def resolve_value(value: Any, env: dict[str, Any], loc: Loc) -> Any:
    """Replace ``${name}`` references by diagram parameters; evaluate expressions."""
    if isinstance(value, list):
        return [resolve_value(v, env, loc) for v in value]
    if isinstance(value, dict):
        return {k: resolve_value(v, env, loc) for k, v in value.items()}
    if not isinstance(value, str) or "${" not in value:
        return value
    values = {n: _lookup(n, env, loc) for n in references(value)}
    try:
        return substitute(value, values)
    except ExpressionError as exc:
        raise GaitflowError(f"in {value!r}: {exc}", loc) from None
    except Exception as exc:  # arithmetic on the wrong kinds of values
        raise GaitflowError(f"cannot evaluate {value!r}: {exc}", loc) from None


def _lookup(name: str, env: dict[str, Any], loc: Loc) -> Any:
    """``w`` or a dotted path into a mapping parameter: ``creature.body.mass``."""
    head, *rest = name.split(".")
    if head == "creature" and head not in env:
        raise no_creature(loc)
    if head not in env:
        raise GaitflowError(f"unknown diagram parameter ${{{name}}}", loc,
                            hint=did_you_mean(head, env) or f"diagram parameters: {', '.join(env) or 'none'}")
    value = env[head]
    for i, key in enumerate(rest):
        if not isinstance(value, dict) or key not in value:
            where = ".".join([head] + rest[:i])
            keys = ", ".join(map(str, value)) if isinstance(value, dict) else "none"
            raise GaitflowError(f"${{{name}}}: {where} has no key {key!r}", loc, hint=f"keys: {keys}")
        value = value[key]
    return value


# ---- the creature ---------------------------------------------------------------------
def no_creature(loc: Loc | None) -> GaitflowError:
    """The one message for a diagram that uses ${creature...} but names no creature."""
    return GaitflowError("this diagram has no creature", loc,
                         hint="name its file at the diagram's top (creature: creatures/dog.yaml), "
                              "or give one with --creature FILE")


def find_creature(name: str, loc: Loc) -> Path:
    """A creature file as given (relative to the cwd) or a shipped creature's bare name."""
    path = Path(name)
    if path.is_file():
        return path.resolve()
    found = shipped.find(str(name), "creature")
    if found is not None:
        return found
    raise GaitflowError(f"no such creature file: {name}", loc,
                        hint="give a path to a creature .yaml file, or a shipped creature's name: "
                             + ", ".join(shipped.names("creature")))


def _with_creature_file(spec: MDict, value) -> MDict:
    """A copy of the spec naming another creature file (--creature, --set creature=FILE)."""
    cmd = Loc("<command line>")
    if not isinstance(value, str):
        raise GaitflowError(f"--set creature: expected a creature file's name, got {value!r}", cmd)
    out = MDict(spec, here=spec.here)
    out.key_locs, out.value_locs = dict(spec.key_locs), dict(spec.value_locs)
    out.base_dir = getattr(spec, "base_dir", Path("."))  # type: ignore[attr-defined]
    out["creature"] = str(find_creature(value, cmd))
    out.key_locs["creature"] = out.value_locs["creature"] = cmd
    return out


def _set_creature_values(data, changes: dict[str, Any]):
    """--set creature.body.mass=5: each value put into the creature file's mapping (the
    keys must exist; list items by index, creature.legs.0.reach.forward)."""
    cmd = Loc("<command line>")
    for key, value in changes.items():
        path = key.split(".")[1:]
        node = data
        for i, part in enumerate(path):
            where = ".".join(["creature"] + path[:i])
            if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                part = int(part)
            elif isinstance(node, list):
                names = [leg.get("name") for leg in node if isinstance(leg, dict)]
                if part in names:   # a leg by name: creature.legs.LF.reach
                    part = names.index(part)
                else:
                    raise GaitflowError(f"--set {key}: {where} has no item {part!r}", cmd,
                                        hint=f"items 0..{len(node) - 1}" + (f" or {', '.join(map(str, names))}"
                                                                            if any(names) else ""))
            elif not isinstance(node, dict) or (part not in node and i < len(path) - 1):
                keys = ", ".join(map(str, node)) if isinstance(node, dict) else "none"
                raise GaitflowError(f"--set {key}: {where} has no key {part!r}", cmd,
                                    hint=did_you_mean(part, node) if isinstance(node, dict) else f"keys: {keys}")
            if i == len(path) - 1:
                if hasattr(node, "value_locs"):
                    node.key_locs.setdefault(part, cmd)
                    node.value_locs[part] = cmd
                node[part] = value
                if hasattr(node, "item_locs") and isinstance(part, int):
                    node.item_locs[part] = cmd
            else:
                node = node[part]
    return data


def _creature(spec: MDict, changes: dict[str, Any] | None = None) -> dict | None:
    """The diagram's creature file, parsed and checked (blocks/locomotion/feasibility.py:
    a creature that cannot do what its file asks is refused, every error located);
    ``changes``: ``creature.<path>`` values from the command line or a sweep."""
    if "creature" not in spec:
        if changes:
            raise no_creature(Loc("<command line>"))
        return None
    import copy
    import json

    from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
    from gaitflow.blocks.locomotion.feasibility import creature_errors
    raw = read_bytes(spec["creature"], spec.loc("creature"))
    # the check is a pure function of the file's bytes and the changes, and the costliest
    # part of a load (70 ms for the dog): a sweep's runs and a load's two calls share it
    key = (str(spec["creature"]), raw, json.dumps(plain(changes or {}), sort_keys=True, default=repr))
    if key not in _CHECKED_CREATURES:
        data = load_text(decode(raw, str(spec["creature"])), str(spec["creature"]))
        if changes:
            data = _set_creature_values(data, changes)
        creature = parse_creature(data, Loc(spec["creature"], 1, 1))
        errors = creature_errors(creature, data, spec["creature"])
        if errors:
            raise DiagramError(errors)
        if len(_CHECKED_CREATURES) >= 64:
            _CHECKED_CREATURES.pop(next(iter(_CHECKED_CREATURES)))
        _CHECKED_CREATURES[key] = creature_to_dict(creature)
    return copy.deepcopy(_CHECKED_CREATURES[key])


_CHECKED_CREATURES: dict[tuple, dict] = {}   # (file, its bytes, changes) -> the checked creature


def _diagram_params(spec: MDict, overrides: dict[str, Any]) -> dict[str, Any]:
    raw = spec.get("params") or MDict()
    env: dict[str, Any] = {k: overrides[k] for k in raw if k in overrides}
    creature = _creature(spec, {k: v for k, v in overrides.items() if k.startswith("creature.")})
    if creature is not None:      # the creature file's data, as ${creature.body.mass} etc.
        env["creature"] = creature
    pending = [k for k in raw if k not in env]
    while pending:   # parameters may refer to each other in any order
        waiting = []
        for key in pending:
            refs = {r.split(".")[0] for r in references(str(raw[key]))} if "${" in str(raw[key]) else set()
            if refs & (set(pending) - {key}):
                waiting.append(key)
                continue
            loc = raw.loc(key) if isinstance(raw, MDict) else spec.loc("params")
            env[key] = resolve_value(raw[key], env, loc)
        if len(waiting) == len(pending):
            key = waiting[0]
            raise GaitflowError(f"diagram parameters refer to each other in a cycle: {', '.join(waiting)}",
                                raw.loc(key) if isinstance(raw, MDict) else spec.loc("params"))
        pending = waiting
    for key in overrides:
        if key not in env and not key.startswith("creature."):
            raise GaitflowError(f"diagram has no parameter {key!r}", spec.loc("params") if "params" in spec else spec.here,
                                hint=did_you_mean(key, env) or f"parameters: {', '.join(env) or 'none'}")
    return env


def check_metric_entries(spec: MDict) -> None:
    """Each ``metrics:`` entry a registered metric's name, or ``{name: {arg: value}}``
    with arguments the metric takes (and the ones it needs)."""
    import inspect

    from gaitflow.blocks.framework.registry import lookup_metric, metric_names
    entries = spec.get("metrics") or MList()
    for i, item in enumerate(entries):
        loc = entries.loc(i) if isinstance(entries, MList) else spec.loc("metrics")
        if isinstance(item, dict) and len(item) == 1:
            (name, args), = item.items()
            args_loc = item.loc(name) if isinstance(item, MDict) else loc
        elif isinstance(item, str):
            name, args, args_loc = item, None, loc
        else:
            raise GaitflowError(f"metrics: expected a metric's name or {{name: {{arg: value}}}}, got {_kind(item)}",
                                loc, hint="e.g. - step_response: {signal: position.y, target: 1.0}")
        known = metric_names()
        if name not in known:
            raise GaitflowError(f"metrics: unknown metric {name!r}", loc,
                                hint=((did_you_mean(str(name), known) or "") + f" metrics: {', '.join(known)}").strip())
        if args is not None and not isinstance(args, dict):
            raise GaitflowError(f"metrics: {name}: expected a mapping of arguments, got {_kind(args)}", args_loc,
                                hint=f"e.g. {name}: {{name: value}}")
        takes = list(inspect.signature(lookup_metric(name)).parameters.values())[1:]   # after the result
        if any(p.kind is p.VAR_KEYWORD for p in takes):
            continue
        names = [p.name for p in takes]
        for key in args or {}:
            if key not in names:
                raise GaitflowError(f"metrics: {name} has no argument {key!r}",
                                    args.key_loc(key) if isinstance(args, MDict) else args_loc,
                                    hint=did_you_mean(str(key), names) or f"its arguments: {', '.join(names) or 'none'}")
        missing = [p.name for p in takes if p.default is p.empty and p.name not in (args or {})]
        if missing:
            raise GaitflowError(f"metrics: {name} needs {', '.join(missing)}", args_loc,
                                hint=f"e.g. {name}: {{{missing[0]}: ...}}")


def _first_creature_reference(blocks) -> Loc | None:
    """Where the first block parameter that reads ${creature...} is written, or None."""
    def reads(value) -> bool:
        if isinstance(value, str):
            return "${" in value and any(r.split(".")[0] == "creature" for r in references(value))
        if isinstance(value, dict):
            return any(reads(v) for v in value.values())
        if isinstance(value, list):
            return any(reads(v) for v in value)
        return False

    for entry in blocks.values():
        params = entry.get("params") if isinstance(entry, dict) else None
        if isinstance(params, dict):
            for key, value in params.items():
                if reads(value):
                    return params.loc(key) if isinstance(params, MDict) else None
    return None


# ---- from spec to builder -----------------------------------------------------------
def _add_to_builder(spec: MDict, builder: DiagramBuilder, prefix: str, param_overrides: dict,
                    stack: tuple) -> tuple[dict, dict]:
    """Add a spec's blocks and connections under ``prefix``; return its external ports."""
    env = _diagram_params(spec, param_overrides)
    blocks = spec.get("blocks") or MDict()
    if "creature" not in env:   # one message, not one per block that reads the creature
        first = _first_creature_reference(blocks)
        if first is not None:
            raise no_creature(first)
    subsystems: dict[str, tuple[dict, dict]] = {}
    for name, entry in blocks.items():
        loc = blocks.key_loc(name)
        if not isinstance(name, str) or not NAME.match(name):
            builder.errors.append(GaitflowError(f"bad block name {name!r}", loc,
                                                hint="names are letters, digits and _"))
            continue
        if not isinstance(entry, MDict):
            builder.errors.append(GaitflowError(f"block {name!r}: expected a mapping with type: and params:", loc))
            continue
        bad = [k for k in entry if k not in BLOCK_KEYS]
        if bad:
            builder.errors.append(GaitflowError(f"block {name!r}: unknown key {bad[0]!r}", entry.key_loc(bad[0]),
                                                hint=did_you_mean(str(bad[0]), BLOCK_KEYS) or f"keys: {', '.join(BLOCK_KEYS)}"))
            continue
        params = entry.get("params", MDict()) or MDict()
        if not isinstance(params, dict):
            builder.errors.append(GaitflowError(f"block {name!r}: params must be a mapping", entry.loc("params")))
            continue
        ploc = {k: (params.loc(k) if isinstance(params, MDict) else entry.loc("params")) for k in params}
        try:
            values = {k: resolve_value(v, env, ploc[k]) for k, v in params.items()}
        except GaitflowError as exc:
            builder.errors.append(exc)
            continue
        if "diagram" in entry:
            try:
                sub_path = file_reference(entry["diagram"], Path(getattr(spec, "base_dir", Path("."))),
                                          entry.loc("diagram"), f"block {name!r}: diagram")
            except GaitflowError as exc:
                if "no such file" in exc.message:
                    exc = GaitflowError(f"block {name!r}: no such diagram {entry['diagram']!r}", entry.loc("diagram"))
                builder.errors.append(exc)
                continue
            if sub_path.resolve() in stack:
                builder.errors.append(GaitflowError(f"subsystem cycle through {sub_path.name}", entry.loc("diagram")))
                continue
            sub_spec = read_spec(sub_path)
            check_shapes(sub_spec)
            subsystems[name] = _add_to_builder(sub_spec, builder, f"{prefix}{name}.", values,
                                               stack + (sub_path.resolve(),))
            continue
        if "type" not in entry:
            builder.errors.append(GaitflowError(f"block {name!r}: no type", loc,
                                                hint="give type: (e.g. math.Gain) or diagram: (a subsystem file)"))
            continue
        type_name = entry["type"]
        builder.add(prefix + name, str(type_name), loc=loc, type_loc=entry.loc("type"), param_locs=ploc, **values)

    conns = spec.get("connections") or MList()
    for i, text in enumerate(conns):
        loc = conns.loc(i) if isinstance(conns, MList) else spec.loc("connections")
        try:
            src, dst = _split_connection(text)
        except ValueError as exc:
            builder.errors.append(GaitflowError(str(exc), loc, hint="write connections as 'a.y -> b.u'"))
            continue
        srcs = _map_endpoint(src, subsystems, "outputs", prefix, loc, builder)
        dsts = _map_endpoint(dst, subsystems, "inputs", prefix, loc, builder)
        for s in srcs:
            for d in dsts:
                builder.connect(s, d, loc)

    ports = spec.get("ports", MDict()) or MDict()
    ext_in: dict[str, list[Endpoint]] = {}
    ext_out: dict[str, Endpoint] = {}
    try:
        for name, targets in (ports.get("inputs", {}) or {}).items():
            targets = targets if isinstance(targets, list) else [targets]
            ext_in[name] = [e for t in targets for e in
                            _map_endpoint(parse_endpoint(t), subsystems, "inputs", prefix, ports.loc("inputs"), builder)]
        for name, source in (ports.get("outputs", {}) or {}).items():
            mapped = _map_endpoint(parse_endpoint(source), subsystems, "outputs", prefix, ports.loc("outputs"), builder)
            if mapped:
                ext_out[name] = mapped[0]
    except ValueError as exc:
        builder.errors.append(GaitflowError(f"ports: {exc}", ports.here, hint="ports name block.port endpoints"))

    for i, text in enumerate(spec.get("log", []) or []):
        loc = spec["log"].loc(i) if isinstance(spec["log"], MList) else spec.loc("log")
        try:
            ep = parse_endpoint(text)
        except ValueError as exc:
            builder.errors.append(GaitflowError(str(exc), loc, hint="log entries are block.port"))
            continue
        for m in _map_endpoint(ep, subsystems, "outputs", prefix, loc, builder):
            builder.log(m, loc)
    return ext_in, ext_out


def _map_endpoint(ep: Endpoint, subsystems: dict, side: str, prefix: str, loc: Loc,
                  builder: DiagramBuilder) -> list[Endpoint]:
    if ep.block in subsystems:
        ext_in, ext_out = subsystems[ep.block]
        table = ext_in if side == "inputs" else ext_out
        if ep.port not in table:
            builder.errors.append(GaitflowError(
                f"subsystem {ep.block!r} has no external {side[:-1]} {ep.port!r}", loc,
                hint=did_you_mean(ep.port, table) or f"its {side}: {', '.join(table) or 'none'} (declare them under ports:)"))
            return []
        found = table[ep.port]
        return list(found) if isinstance(found, list) else [found]
    return [Endpoint(prefix + ep.block, ep.port)]


#: Bounds of the simulation settings: what passes them runs in bounded time and memory.
MAX_STEPS = 10**8          # duration / step
MAX_SEED = 2**63 - 1       # seeds are non-negative (numpy) and fit a table's int64 column
RTOL_RANGE = (1e-12, 1.0)  # below 1e-12 an adaptive solver crawls (scipy floors rtol at 2.2e-14)
ATOL_RANGE = (1e-15, 1e6)


def _settings(spec: MDict) -> Settings:
    """The ``simulation:`` mapping, each value of the right kind (checked with
    :func:`check_settings` once a ``--duration`` is applied)."""
    sim = spec.get("simulation", MDict()) or MDict()
    values = {}
    kinds = {"duration": float, "step": float, "solver": str, "seed": int, "log_every": int,
             "rtol": float, "atol": float, "diverge_limit": float}
    for key, value in sim.items():
        if key not in SIM_KEYS:
            raise GaitflowError(f"simulation: unknown setting {key!r}", sim.key_loc(key),
                                hint=did_you_mean(str(key), SIM_KEYS) or f"settings: {', '.join(SIM_KEYS)}")
        kind = kinds[key]
        try:
            if kind is str:
                if not isinstance(value, str):
                    raise ValueError
                values[key] = value
            elif kind is int:
                if isinstance(value, bool) or not float(value).is_integer():   # inf, NaN: not integers
                    raise ValueError
                values[key] = value if isinstance(value, int) else int(float(value))
            else:
                if isinstance(value, bool):
                    raise ValueError
                values[key] = float(value)
        except (TypeError, ValueError, OverflowError):
            raise GaitflowError(f"simulation: {key} must be a{'n' if kind is int else ''} "
                                f"{'integer' if kind is int else kind.__name__}, got {value!r}", sim.loc(key)) from None
    return Settings(**values)


def check_settings(s: Settings, locs: dict[str, Loc]) -> None:
    """Refuse settings a run cannot finish with: not finite, out of bounds, more than
    :data:`MAX_STEPS` steps, shorter than one step. ``locs``: ``simulation.<key>`` ->
    where each was written."""
    def fail(key, message, hint=None):
        raise GaitflowError(f"simulation: {key} {message}", locs.get(f"simulation.{key}"), hint)

    if not (math.isfinite(s.duration) and s.duration > 0):
        fail("duration", f"must be a positive finite number of seconds, got {s.duration!r}")
    if not (math.isfinite(s.step) and s.step > 0):
        fail("step", f"must be a positive finite number of seconds, got {s.step!r}")
    steps = s.duration / s.step
    if steps > MAX_STEPS:
        fail("step", f"{s.step:g} s gives {steps:.3g} steps over {s.duration:g} s, more than the "
                     f"limit of {MAX_STEPS:.0e}", hint=f"make the step at least {s.duration / MAX_STEPS:.3g} s "
                                                      "or the duration shorter")
    if round(steps) < 1:
        fail("duration", f"{s.duration:g} s is shorter than one step of {s.step:g} s")
    if not 0 <= s.seed <= MAX_SEED:
        fail("seed", f"must be between 0 and 2**63 - 1, got {s.seed}")
    if s.log_every < 1:
        fail("log_every", f"must be at least 1, got {s.log_every}")
    if not s.diverge_limit > 0:   # NaN fails too
        fail("diverge_limit", f"must be a positive number (.inf: never stop), got {s.diverge_limit!r}")
    for key, (lo, hi) in (("rtol", RTOL_RANGE), ("atol", ATOL_RANGE)):
        value = getattr(s, key)
        if not lo <= value <= hi:   # NaN fails too
            fail(key, f"must be between {lo:g} and {hi:g}, got {value!r}")


_SET_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"kp.k=2.5"`` -> ("kp.k", 2.5); the value is read as YAML (numbers, lists, ...)."""
    cmd = Loc("<command line>")
    if "=" not in text:
        raise GaitflowError(f"--set {text!r}: expected name=value", cmd,
                            hint="e.g. --set kp.k=2.5 or --set w=3.0")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not _SET_KEY.match(key):
        raise GaitflowError(f"--set {text!r}: {key!r} is not a parameter name", cmd,
                            hint="block.param (e.g. kp.k) or a diagram parameter (e.g. w)")
    if not all(ch.isprintable() or ch == " " for ch in raw):
        raise GaitflowError(f"--set {key}: the value {raw!r} has control characters", cmd,
                            hint="give a number, text, or a YAML list or mapping")
    try:
        value = load_text(raw or "''", "<command line>")
    except GaitflowError as exc:   # the reader's own refusals: tags, !!float abc, ...
        raise GaitflowError(f"--set {key}: cannot read the value {raw!r}: {exc.message}", cmd,
                            hint=exc.hint or "give a number, text, or a YAML list or mapping (no tags)") from None
    except (yaml.YAMLError, ValueError, TypeError, RecursionError) as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise GaitflowError(f"--set {key}: cannot read the value {raw!r}: {problem}", cmd,
                            hint="give a number, text, or a YAML list or mapping (no tags)") from None
    return key, plain(value)


def load_diagram(path: str | Path, overrides: list[str] | dict[str, Any] | None = None,
                 duration: float | None = None) -> Diagram:
    """Read, merge, resolve and build a diagram file; errors raise DiagramError."""
    path = find_diagram(str(path))
    try:
        spec = read_spec(path)
    except GaitflowError as exc:
        raise DiagramError([exc]) from None
    return build_from_spec(spec, str(path), overrides, duration)


def load_diagram_text(text: str, file: str = "<input>", base_dir: str | Path = ".", **kw) -> Diagram:
    """A diagram from YAML text, as if it were the file ``base_dir / file``: its
    ``extends``, ``creature`` and subsystems are relative to ``base_dir`` (default: the cwd)."""
    try:
        spec = load_text(text, file)
        if not isinstance(spec, MDict):
            raise GaitflowError("a diagram must be a mapping", Loc(file, 1, 1))
        for key in spec:
            if key not in TOP_KEYS:
                raise GaitflowError(f"unknown key {key!r} in a diagram", spec.key_loc(key),
                                    hint=did_you_mean(str(key), TOP_KEYS) or f"keys: {', '.join(TOP_KEYS)}")
        spec = resolve_references(spec, Path(base_dir).resolve() / Path(file).name)
    except GaitflowError as exc:
        raise DiagramError([exc]) from None
    return build_from_spec(spec, file, **kw)


def build_from_spec(spec: MDict, source: str, overrides=None, duration: float | None = None) -> Diagram:
    if isinstance(overrides, (list, tuple)):
        overrides = dict(parse_assignment(o) for o in overrides)
    overrides = dict(overrides or {})
    creature_file = overrides.pop("creature", None)
    diagram_overrides = {k: v for k, v in overrides.items() if "." not in k or k.startswith("creature.")}
    block_overrides = {k: v for k, v in overrides.items() if "." in k and not k.startswith("creature.")}
    try:
        if creature_file is not None:
            spec = _with_creature_file(spec, creature_file)
        check_shapes(spec)
        if not spec.get("blocks"):
            raise GaitflowError("the diagram has no blocks" + (" (the file is empty)" if not spec else ""),
                                spec.here if spec.here.line else Loc(source, 1, 1),
                                hint="a diagram lists its blocks under blocks:, e.g. "
                                     "blocks: {k: {type: math.Gain, params: {k: 2.0}}}")
        check_metric_entries(spec)
        builder = DiagramBuilder(str(spec.get("name", Path(source).stem)), source)
        builder.settings = _settings(spec)
        sim = spec.get("simulation")
        if isinstance(sim, MDict):
            builder.locs.update({f"simulation.{k}": sim.loc(k) for k in sim})
        if duration is not None:
            builder.settings = builder.settings.replace(duration=float(duration))
            builder.locs["simulation.duration"] = Loc("<command line>")
        check_settings(builder.settings, builder.locs)
        builder.params = _diagram_params(spec, diagram_overrides)
        builder.meta = dict(spec.get("meta", {}) or {})
        builder.metrics = [plain(m) for m in (spec.get("metrics", []) or [])]
        _add_to_builder(spec, builder, "", diagram_overrides, (Path(source).resolve(),))
    except GaitflowError as exc:
        raise DiagramError([exc]) from None
    cmd = Loc("<command line>")
    for key, value in block_overrides.items():
        block, param = key.rsplit(".", 1)
        if block not in builder.specs:
            builder.errors.append(GaitflowError(f"--set {key}: no block named {block!r}", cmd,
                                                hint=did_you_mean(block, builder.specs)))
            continue
        builder.specs[block].params[param] = value
        builder.specs[block].param_locs[param] = cmd
    diagram = builder.build()
    try:
        diagram.live = live_knobs(spec, diagram)
    except GaitflowError as exc:
        raise DiagramError([exc]) from None
    return diagram


# ---- live: what the live page may change while the diagram runs --------------------
@dataclass(frozen=True)
class Knob:
    """One thing ``gaitflow live`` may change while the diagram runs: a block's
    parameter, or a number inside one (``lp.weights.3``, ``terrain.friction.mu``,
    ``gait.creature.gaits.walk.speed.1``), between ``low`` and ``high``, or one of
    ``choices``. Written in a diagram as ``live: [{controller.w: [0.5, 12.0]},
    {lp.mode: [friction, paper]}]`` (two numbers: a range; anything else: the choices)."""

    path: str
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    loc: Loc | None = field(default=None, compare=False)

    def to_yaml(self) -> dict:
        return {self.path: list(self.choices) if self.choices else [self.low, self.high]}


def split_knob(diagram: Diagram, path: str, loc: Loc | None = None) -> tuple[str, str, list]:
    """``block.param.key...`` -> (block, param, keys): the block is the longest dotted
    prefix that names one (a subsystem's blocks have dots: ``walk.ctl.k``), keys index
    into the parameter's value (numbers index lists)."""
    parts = str(path).split(".")
    for cut in range(len(parts) - 1, 0, -1):
        block = ".".join(parts[:cut])
        if block in diagram.blocks:
            param, keys = parts[cut], [int(k) if k.isdigit() else k for k in parts[cut + 1:]]
            names = [name for name, _ in diagram.blocks[block].p.items()]
            if param not in names:
                raise GaitflowError(f"{path}: block {block!r} has no parameter {param!r}", loc,
                                    hint=did_you_mean(param, names) or f"its parameters: {', '.join(names)}")
            return block, param, keys
    raise GaitflowError(f"{path}: no block named {parts[0]!r}", loc,
                        hint=did_you_mean(parts[0], diagram.blocks) or "write block.param (block.param.key in a mapping)")


def knob_value(diagram: Diagram, path: str, loc: Loc | None = None) -> Any:
    """The value now at a knob's path (plain data)."""
    block, param, keys = split_knob(diagram, path, loc)
    value = plain(diagram.blocks[block].p[param])
    for k in keys:
        try:
            value = value[k]
        except (KeyError, IndexError, TypeError):
            raise GaitflowError(f"{path}: the parameter's value has no {k!r}", loc) from None
    return value


def with_knob(diagram: Diagram, path: str, new: Any) -> dict[str, Any]:
    """The parameter change ``{"block.param": value}`` that puts ``new`` at ``path``
    (the rest of a mapping or list parameter kept), for diagram.builder_from."""
    block, param, keys = split_knob(diagram, path)
    knob_value(diagram, path)   # the path exists
    whole = plain(diagram.blocks[block].p[param])
    if not keys:
        return {f"{block}.{param}": new}
    inner = whole
    for k in keys[:-1]:
        inner = inner[k]
    inner[keys[-1]] = new
    return {f"{block}.{param}": whole}


def live_knobs(spec: MDict, diagram: Diagram) -> list[Knob]:
    """The diagram's ``live:`` section, each knob checked against the built diagram
    (the path exists and holds a number for a range, or one of the choices); without
    one, the defaults for the blocks it has (:func:`default_knobs`)."""
    if "live" not in spec:
        return default_knobs(diagram)
    entries, out = spec.get("live") or [], []
    for i, item in enumerate(entries):
        loc = entries.loc(i) if isinstance(entries, MList) else spec.loc("live")
        if not (isinstance(item, dict) and len(item) == 1):
            raise GaitflowError(f"live: expected one 'block.param: [low, high]' (or a list of choices), got {_kind(item)}",
                                loc, hint="e.g. live: [{controller.w: [0.5, 12.0]}, {lp.mode: [friction, paper]}]")
        path, bounds = next(iter(item.items()))
        if not isinstance(bounds, list) or not bounds:
            raise GaitflowError(f"live: {path}: expected [low, high] or a list of choices, got {_kind(bounds)}", loc)
        now = knob_value(diagram, str(path), loc)
        numbers = [b for b in bounds if isinstance(b, (int, float)) and not isinstance(b, bool)]
        if len(bounds) == 2 and len(numbers) == 2:
            low, high = float(bounds[0]), float(bounds[1])
            try:
                value = to_float(now)
            except ValueError:
                raise GaitflowError(f"live: {path}: a range for a value that is not a number ({_kind(now)})", loc,
                                    hint="give the choices instead: [a, b, ...]") from None
            if not low < high:
                raise GaitflowError(f"live: {path}: the range [{low:g}, {high:g}] is empty", loc, hint="write [low, high]")
            if not low <= value <= high:
                raise GaitflowError(f"live: {path}: its value {value:g} is outside [{low:g}, {high:g}]", loc)
            out.append(Knob(str(path), low, high, loc=loc))
        else:
            if now not in bounds:
                raise GaitflowError(f"live: {path}: its value {now!r} is not among the choices {bounds!r}", loc)
            out.append(Knob(str(path), choices=tuple(plain(bounds)), loc=loc))
    return out


def default_knobs(diagram: Diagram) -> list[Knob]:
    """The knobs of a locomotion diagram without a ``live:`` section: the body
    controller's damping u and frequency w (§4), the force LP's weights c^1..c^6 and
    mode (eq. 6), the ground's friction mu (§6) and the speed at which the gait
    changes from the creature's first gait to its second (§7)."""
    out: list[Knob] = []
    for name, blk in diagram.blocks.items():
        kind = blk.type_name
        if kind == "control.BodyController":
            out += [Knob(f"{name}.u", 0.1, 2.0), Knob(f"{name}.w", 0.5, 12.0)]
        elif kind == "forces.ForceDistributor":
            out += [Knob(f"{name}.weights.{k}", 0.0, 20.0) for k in range(6)]
            out.append(Knob(f"{name}.mode", choices=("friction", "paper")))
        elif kind == "ground.Terrain" and isinstance(blk.p["friction"], dict) and "mu" in blk.p["friction"]:
            out.append(Knob(f"{name}.friction.mu", 0.05, 1.5))
        elif kind == "gait.GaitController":
            gaits = list(plain(blk.p["creature"]).get("gaits") or {})
            if len(gaits) >= 2:
                out += [Knob(f"{name}.creature.gaits.{gaits[0]}.speed.1", 0.2, 3.0),
                        Knob(f"{name}.creature.gaits.{gaits[1]}.speed.0", 0.2, 3.0)]
    return [k for k in out if _in_range(diagram, k)]


def _in_range(diagram: Diagram, knob: Knob) -> bool:
    try:
        value = knob_value(diagram, knob.path)
        return knob.choices and value in knob.choices or (not knob.choices and knob.low <= to_float(value) <= knob.high)
    except (GaitflowError, ValueError, TypeError):
        return False


# ---- back to YAML -------------------------------------------------------------------
def diagram_to_dict(diagram: Diagram) -> dict:
    """A plain mapping that loads back into the same diagram (subsystems flattened)."""
    blocks = {}
    for name in diagram.specs:
        blk = diagram.blocks[name]
        blocks[name] = {"type": blk.type_name, "params": {k: plain(v) for k, v in blk.p.items()}}
    s = diagram.settings
    out = {"name": diagram.name}
    if diagram.params:
        out["params"] = {k: plain(v) for k, v in diagram.params.items()}
    out["blocks"] = blocks
    out["connections"] = [str(c) for c in diagram.connections]
    out["log"] = [str(e) for e in diagram.log]
    if diagram.metrics:
        out["metrics"] = list(diagram.metrics)
    if diagram.meta:
        out["meta"] = plain(diagram.meta)
    if diagram.live:
        out["live"] = [k.to_yaml() for k in diagram.live]
    out["simulation"] = {"duration": s.duration, "step": s.step, "solver": s.solver, "seed": s.seed,
                         "log_every": s.log_every, "rtol": s.rtol, "atol": s.atol, "diverge_limit": s.diverge_limit}
    return out


def diagram_to_yaml(diagram: Diagram) -> str:
    return yaml.safe_dump(diagram_to_dict(diagram), sort_keys=False, default_flow_style=None, width=100)

