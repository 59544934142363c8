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
    ports:                        # when used as a subsystem: its external ports
      inputs: {u: [kp.u]}
      outputs: {y: position.y}

In a variant, a block named as in the base merges its params into the base's (or is
replaced whole when its ``type`` changes); a connection into an input the base
already wires replaces the base's connection.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc
from gaitflow.blocks.framework.expr import ExpressionError, evaluate
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.values import plain
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.diagram import Diagram, DiagramBuilder, Endpoint, Settings, parse_endpoint
from gaitflow.diagrams.model.yamlio import MDict, MList, load_file, load_mapping_file, load_text, regular_file

TOP_KEYS = ("name", "description", "extends", "creature", "params", "blocks", "remove", "connections", "log",
            "simulation", "ports", "metrics", "meta")
BLOCK_KEYS = ("type", "diagram", "params", "doc")
SIM_KEYS = ("duration", "step", "solver", "seed", "log_every", "rtol", "atol")
_REF = re.compile(r"\$\{\s*([A-Za-z_][A-Za-z0-9_.]*)\s*\}")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")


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
    spec.base_dir = path.parent  # type: ignore[attr-defined]
    if "creature" in spec:   # paths are relative to the file that names them
        creature_path = file_reference(spec["creature"], path.parent, spec.loc("creature"), "creature")
        spec["creature"] = str(creature_path.resolve())
    if "extends" not in spec:
        return spec
    full = file_reference(spec["extends"], path.parent, spec.loc("extends"), "extends")
    if full.resolve() in _stack + (path,):   # report it where the cycle closes, with a line
        chain = " -> ".join(p.name for p in _stack + (path, full.resolve()))
        raise GaitflowError(f"extends cycle: {chain}", spec.loc("extends"))
    base = read_spec(full, _stack + (path,))
    return _merge(base, spec)


def _merge(base: MDict, child: MDict) -> MDict:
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
    names = _REF.findall(value)
    values = {n: _lookup(n, env, loc) for n in names}
    whole = _REF.fullmatch(value.strip())
    if whole:
        return values[whole.group(1)]
    refs = {n: f"_ref{i}" for i, n in enumerate(values)}
    text = _REF.sub(lambda m: refs[m.group(1)], value)
    try:
        return evaluate(text, {refs[n]: v for n, v in values.items()})
    except ExpressionError as exc:
        raise GaitflowError(f"in {value!r}: {exc}", loc) from None
    except Exception as exc:  # arithmetic on the wrong kinds of values
        raise GaitflowError(f"cannot evaluate {value!r}: {exc}", loc) from None


def _lookup(name: str, env: dict[str, Any], loc: Loc) -> Any:
    """``w`` or a dotted path into a mapping parameter: ``creature.body.mass``."""
    head, *rest = name.split(".")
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


def _creature(spec: MDict) -> dict | None:
    if "creature" not in spec:
        return None
    from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
    data = load_file(spec["creature"], spec.loc("creature"))
    return creature_to_dict(parse_creature(data))


def _diagram_params(spec: MDict, overrides: dict[str, Any]) -> dict[str, Any]:
    raw = spec.get("params", MDict()) or MDict()
    if not isinstance(raw, dict):
        raise GaitflowError("params: expected a mapping", spec.loc("params"))
    env: dict[str, Any] = {k: overrides[k] for k in raw if k in overrides}
    creature = _creature(spec)
    if creature is not None:      # the creature file's data, as ${creature.body.mass} etc.
        env["creature"] = creature
    pending = [k for k in raw if k not in env]
    while pending:   # parameters may refer to each other in any order
        waiting = []
        for key in pending:
            refs = {r.split(".")[0] for r in _REF.findall(str(raw[key]))} if "${" in str(raw[key]) else set()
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
        if key not in env:
            raise GaitflowError(f"diagram has no parameter {key!r}", spec.loc("params") if "params" in spec else spec.here,
                                hint=did_you_mean(key, env) or f"parameters: {', '.join(env) or 'none'}")
    return env


# ---- from spec to builder -----------------------------------------------------------
def _add_to_builder(spec: MDict, builder: DiagramBuilder, prefix: str, param_overrides: dict,
                    stack: tuple) -> tuple[dict, dict]:
    """Add a spec's blocks and connections under ``prefix``; return its external ports."""
    env = _diagram_params(spec, param_overrides)
    blocks = spec.get("blocks", MDict())
    if not isinstance(blocks, MDict):
        raise GaitflowError("blocks: expected a mapping of block names to {type:, params:}", spec.loc("blocks"))
    subsystems: dict[str, tuple[dict, dict]] = {}
    for name, entry in blocks.items():
        loc = blocks.key_loc(name)
        if not isinstance(name, str) or not _NAME.match(name):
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
            subsystems[name] = _add_to_builder(sub_spec, builder, f"{prefix}{name}.", values,
                                               stack + (sub_path.resolve(),))
            continue
        if "type" not in entry:
            builder.errors.append(GaitflowError(f"block {name!r}: no type", loc,
                                                hint="give type: (e.g. math.Gain) or diagram: (a subsystem file)"))
            continue
        type_name = entry["type"]
        builder.add(prefix + name, str(type_name), loc=loc, type_loc=entry.loc("type"), param_locs=ploc, **values)

    conns = spec.get("connections", MList()) or MList()
    if not isinstance(conns, list):
        builder.errors.append(GaitflowError("connections: expected a list of 'a.y -> b.u'", spec.loc("connections")))
        conns = MList()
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
    for name, targets in (ports.get("inputs", {}) or {}).items():
        targets = targets if isinstance(targets, list) else [targets]
        ext_in[name] = [e for t in targets for e in
                        _map_endpoint(parse_endpoint(t), subsystems, "inputs", prefix, ports.loc("inputs"), builder)]
    for name, source in (ports.get("outputs", {}) or {}).items():
        mapped = _map_endpoint(parse_endpoint(source), subsystems, "outputs", prefix, ports.loc("outputs"), builder)
        if mapped:
            ext_out[name] = mapped[0]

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


def _settings(spec: MDict) -> Settings:
    sim = spec.get("simulation", MDict()) or MDict()
    if not isinstance(sim, MDict):
        raise GaitflowError("simulation: expected a mapping", spec.loc("simulation"))
    values = {}
    kinds = {"duration": float, "step": float, "solver": str, "seed": int, "log_every": int,
             "rtol": float, "atol": float}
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
                if isinstance(value, bool) or float(value) != int(float(value)):
                    raise ValueError
                values[key] = int(float(value))
            else:
                if isinstance(value, bool):
                    raise ValueError
                values[key] = float(value)
        except (TypeError, ValueError):
            raise GaitflowError(f"simulation: {key} must be a {kind.__name__}, got {value!r}", sim.loc(key)) from None
    s = Settings(**values)
    if s.duration <= 0:
        raise GaitflowError("simulation: duration must be positive", sim.loc("duration"))
    if s.step <= 0:
        raise GaitflowError("simulation: step must be positive", sim.loc("step"))
    if s.log_every < 1:
        raise GaitflowError("simulation: log_every must be at least 1", sim.loc("log_every"))
    return s


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"kp.k=2.5"`` -> ("kp.k", 2.5); the value is read as YAML (numbers, lists, ...)."""
    if "=" not in text:
        raise GaitflowError(f"--set {text!r}: expected name=value", Loc("<command line>"),
                            hint="e.g. --set kp.k=2.5 or --set w=3.0")
    key, raw = text.split("=", 1)
    value = load_text(raw or "''", "<command line>")
    return key.strip(), plain(value)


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
    spec = load_text(text, file)
    if not isinstance(spec, MDict):
        raise DiagramError([GaitflowError("a diagram must be a mapping", Loc(file, 1, 1))])
    spec.base_dir = Path(base_dir)  # type: ignore[attr-defined]
    return build_from_spec(spec, file, **kw)


def build_from_spec(spec: MDict, source: str, overrides=None, duration: float | None = None) -> Diagram:
    if isinstance(overrides, (list, tuple)):
        overrides = dict(parse_assignment(o) for o in overrides)
    overrides = dict(overrides or {})
    diagram_overrides = {k: v for k, v in overrides.items() if "." not in k}
    block_overrides = {k: v for k, v in overrides.items() if "." in k}
    try:
        builder = DiagramBuilder(str(spec.get("name", Path(source).stem)), source)
        builder.settings = _settings(spec)
        sim = spec.get("simulation")
        if isinstance(sim, MDict):
            builder.locs.update({f"simulation.{k}": sim.loc(k) for k in sim})
        if duration is not None:
            builder.settings = builder.settings.replace(duration=float(duration))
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
    return builder.build()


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
    out["simulation"] = {"duration": s.duration, "step": s.step, "solver": s.solver, "seed": s.seed,
                         "log_every": s.log_every, "rtol": s.rtol, "atol": s.atol}
    return out


def diagram_to_yaml(diagram: Diagram) -> str:
    return yaml.safe_dump(diagram_to_dict(diagram), sort_keys=False, default_flow_style=None, width=100)

