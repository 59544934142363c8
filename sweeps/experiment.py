"""The experiment file: a base diagram, axes, variants, seeds, metrics -> a list of runs.

The format (every key is optional but ``base`` and ``metrics``)::

    name: slip_map
    base: ../dog_walk.yaml        # relative to this file, or a shipped diagram's name
    duration: 8.0                 # simulated seconds per run (default: the diagram's)
    set:                          # changes for every run; ${axis} and ${seed} are replaced
      friction: {kind: uniform, mu: "${mu}"}
      command.speed: [[0.0, 0.3], ["${speed}", "${speed}"]]
    axes:
      mu: {range: [0.05, 1.0], num: 9, scale: log}    # or {range: [a, b], step: s}
      speed: [0.3, 1.0, 2.0, 3.0]                     # or {values: [...]}
      controller.u: {uniform: [0.3, 1.2], samples: 8} # seeded random samples
      ground:                                         # named cases, each a variant
        cases:
          rough: {base: ../dog_rough.yaml}
          ice: {set: {friction: {kind: uniform, mu: 0.1}}}
    combine: product              # or zip: the i-th value of every axis together
    variants:                     # swap-in comparisons: every point runs in each
      friction_lp: {}
      paper_lp: {set: {lp.mode: paper}}
      swapped: {blocks: {lp: {type: forces.ForceDistributor, params: {mode: paper}}}}
    seeds: [0, 1, 2]              # or {count: 3, start: 0}; default: the diagram's seed
    sample_seed: 0                # seeds the random axes
    metrics: [fell, slip_fraction, {residual: lp_residual.mean}]   # paths into summary.json
    timeout_s: 300                # per run; a run past it is stopped and recorded failed
    retries: 1                    # a run that raises, hangs or loses its worker is retried
    plots:
      - {heatmap: fell, x: speed, y: mu}
      - {line: mean_speed, x: speed, by: variant}
      - {variants: [fell, slip_fraction], by: ground}

An axis that no ``${...}`` refers to is applied as a change of the same name
(``controller.u``: a block parameter; ``w``: a diagram parameter). A variant (and an
axis case) may give ``base``, ``duration``, ``set``, and ``blocks`` / ``connections`` /
``remove``, which modify the base as a diagram's ``extends`` does (a block given with
another ``type`` replaces the base's block whole). Later contributions win: the file's
``set``, then the variant's, then the cases in axis order, then the axes applied
directly. Points are numbered variant-major, then axes (the last fastest), then seeds:
that number is the ``point_id`` of the table.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc
from gaitflow.blocks.framework.expr import ExpressionError
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.values import plain
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.substitute import NAME, references, substitute, whole_reference
from gaitflow.diagrams.model.yamlio import MDict, MList, decode, load_mapping_file, read_bytes, regular_file

TOP_KEYS = ("name", "description", "base", "duration", "set", "blocks", "connections", "remove", "axes",
            "combine", "variants", "seeds", "sample_seed", "metrics", "timeout_s", "retries", "plots")
CONTRIB_KEYS = ("description", "base", "duration", "set", "blocks", "connections", "remove")
VALUE_KINDS = ("values", "range", "cases")
RANDOM_KINDS = ("uniform", "loguniform", "normal", "integers", "choice")
AXIS_KEYS = VALUE_KINDS + RANDOM_KINDS + ("num", "step", "scale", "samples", "round", "description")
PLOT_KINDS = ("heatmap", "line", "variants")
PLOT_KEYS = PLOT_KINDS + ("x", "y", "by", "variant", "file", "title", "log")
#: What a plot's ``file:`` may end in (matplotlib writes each of them).
PLOT_FORMATS = (".png", ".pdf", ".svg")
# columns of the table that are not axes or metrics
RESERVED = ("point_id", "variant", "seed", "status", "failure", "message", "attempts", "wall_time_s",
            "worker", "run_key")
EXPERIMENTS = shipped.path("experiments")
DEFAULT_TIMEOUT_S = 600.0


def _max_runs() -> int:
    """The most runs one experiment may expand to (and values one axis or seed list may have):
    the environment variable GAITFLOW_MAX_RUNS, 100,000 by default."""
    try:
        return max(int(os.environ.get("GAITFLOW_MAX_RUNS", 100_000)), 1)
    except ValueError:
        return 100_000


def _check_count(n: int, what: str, loc: Loc | None) -> None:
    if n > _max_runs():
        raise _err(f"{what}: {n:,} is too many (the limit is {_max_runs():,})", loc,
                   hint="raise it with the environment variable GAITFLOW_MAX_RUNS")


def _err(message: str, loc: Loc | None, hint: str | None = None) -> GaitflowError:
    return GaitflowError(message, loc, hint)


# ---- pieces of an experiment -----------------------------------------------------------
@dataclass
class Contribution:
    """What a variant, an axis case or the file's top level adds to a run."""

    name: str
    loc: Loc
    base: Path | None = None
    base_text: str | None = None
    base_loc: Loc | None = None
    duration: Any = None
    duration_loc: Loc | None = None
    set: MDict = field(default_factory=MDict)
    spec: MDict = field(default_factory=MDict)   # blocks / connections / remove
    description: str = ""


@dataclass
class Axis:
    """A swept quantity: numbers (or any values), or named cases that each contribute."""

    name: str
    loc: Loc
    values: list
    cases: dict[str, Contribution] | None = None
    applied: bool = False            # applied directly as the change ``name: value``
    random: tuple | None = None      # (kind, spec) until sampled with the sample seed

    @property
    def is_cases(self) -> bool:
        return self.cases is not None

    @property
    def numeric(self) -> bool:
        return not self.is_cases and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.values)


@dataclass
class Run:
    """One simulation of the sweep: a point (variant, axis values) and a seed."""

    point_id: int
    variant: str
    values: dict[str, Any]
    seed: int
    key: str
    task: dict

    def label(self) -> str:
        vals = ", ".join(f"{k} = {_show(v)}" for k, v in self.values.items())
        return f"point {self.point_id} ({self.variant}{', ' + vals if vals else ''}, seed {self.seed})"


def _show(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else json.dumps(v) if isinstance(v, (list, dict)) else str(v)


@dataclass
class Experiment:
    name: str
    source: Path
    text: str
    description: str
    top: Contribution
    axes: list[Axis]
    variants: list[Contribution]
    combine: str
    seeds: list[int]
    metrics: dict[str, str]
    metric_locs: dict[str, Loc]
    timeout_s: float
    retries: int
    plots: list[dict]
    plot_locs: list[Loc]
    sample_seed: int = 0
    _runs: list[Run] | None = None

    # ---- enumeration -------------------------------------------------------------------
    def points(self) -> list[tuple[Contribution, tuple]]:
        """(variant, one value per axis) in point order, without seeds."""
        if not self.axes:
            combos: list[tuple] = [()]
        elif self.combine == "zip":
            combos = list(zip(*(a.values for a in self.axes)))
        else:
            combos = list(itertools.product(*(a.values for a in self.axes)))
        return [(v, c) for v in self.variants for c in combos]

    def runs(self) -> list[Run]:
        if self._runs is None:
            out = []
            seen: dict[str, int] = {}
            for variant, combo in self.points():
                for seed in self.seeds:
                    run = self._make_run(len(out), variant, combo, seed)
                    n = seen[run.key] = seen.get(run.key, 0) + 1
                    if n > 1:   # the same point twice (an axis value given twice): a row each
                        run.key = run.task["run_key"] = f"{run.key}-{n}"
                    out.append(run)
            self._runs = out
        return self._runs

    def contributions(self, variant: Contribution, combo: tuple) -> list[Contribution]:
        parts = [self.top, variant]
        for axis, value in zip(self.axes, combo):
            if axis.is_cases:
                parts.append(axis.cases[value])
        return parts

    def _make_run(self, point_id: int, variant: Contribution, combo: tuple, seed: int,
                  keep_locs: bool = False) -> Run:
        values = {a.name: v for a, v in zip(self.axes, combo)}
        env = {**values, "seed": seed}
        parts = self.contributions(variant, combo)
        base, duration = self.top.base, None
        overrides: dict[str, Any] = {}
        spec = MDict(here=variant.loc)
        for part in parts:
            if part.base is not None:
                base = part.base
            if part.duration is not None:
                duration = _substitute(part.duration, env, part.duration_loc, strict=True)
            for key, value in part.set.items():
                overrides[key] = _substitute(value, env, part.set.loc(key), strict=True)
            _merge_spec(spec, part.spec, env)
        for axis in self.axes:
            if axis.applied:
                overrides[axis.name] = values[axis.name]
        if duration is not None:
            duration = _positive_float(duration, "duration", parts[-1].duration_loc or self.top.loc)
        task = {
            "diagram": str(base),
            "spec": spec if keep_locs else (plain(spec) or None),
            "overrides": plain(overrides),
            "duration": duration,
            "seed": int(seed),
            "metrics": dict(self.metrics),
        }
        key = run_key({**task, "point": [variant.name, plain(values)]}, self.source.parent)
        task.update(run_key=key, point_id=point_id, attempt=1)
        return Run(point_id, variant.name, plain(values), int(seed), key, task)

    # ---- checks before anything runs --------------------------------------------------
    def check(self, build: bool = True) -> None:
        """Enumerate every run (substitutions, durations) and, with ``build``, build the
        diagram of each variant x case combination at the first axis values, and of
        each axis at its extreme values; errors point into the experiment file."""
        from gaitflow.diagrams.model.loader import load_diagram  # noqa: F401  (import cost here, not per run)
        runs = self.runs()
        if not build or not runs:
            return
        first = tuple(a.values[0] for a in self.axes)
        tried = set()
        case_axes = [i for i, a in enumerate(self.axes) if a.is_cases]
        for variant in self.variants:
            for cases in itertools.product(*(self.axes[i].values for i in case_axes)):
                combo = list(first)
                for i, c in zip(case_axes, cases):
                    combo[i] = c
                what = variant.loc if not cases else self.axes[case_axes[-1]].cases[cases[-1]].loc
                self._check_build(variant, tuple(combo), what, tried)
        for i, axis in enumerate(self.axes):
            if axis.is_cases:
                continue
            picks = [min(axis.values), max(axis.values)] if axis.numeric else axis.values[:8]
            for v in picks:
                combo = list(first)
                combo[i] = v
                if self.combine == "zip":   # the values that really go together
                    j = axis.values.index(v)
                    combo = [a.values[j] for a in self.axes]
                self._check_build(self.variants[0], tuple(combo), axis.loc, tried)

    def _check_build(self, variant: Contribution, combo: tuple, where: Loc, tried: set) -> None:
        from gaitflow.sweeps.worker import build_diagram
        run = self._make_run(0, variant, combo, self.seeds[0], keep_locs=True)
        if run.key in tried:
            return
        tried.add(run.key)
        try:
            diagram = build_diagram(run.task)
            from gaitflow.solvers.metrics import check_metrics
            check_metrics(diagram)
        except DiagramError as exc:
            raise DiagramError([self._relocate(e, run, where) for e in exc.errors]) from None
        except GaitflowError as exc:
            raise DiagramError([self._relocate(exc, run, where)]) from None

    def _relocate(self, exc: GaitflowError, run: Run, where: Loc) -> GaitflowError:
        """An error from building a point's diagram, told where the experiment caused it."""
        context = ", ".join(f"{k} = {_show(v)}" for k, v in run.values.items())
        context = f"{run.variant}" + (f", {context}" if context else "")
        key = _override_key(exc.message, run.task["overrides"])
        loc = self._override_loc(key, run) if key else None
        in_file = exc.loc is not None and exc.loc.line and exc.loc.file != str(self.source)
        hint = exc.hint
        if in_file and loc is None:
            hint = (hint + "; " if hint else "") + f"reported at {exc.loc}"
        if exc.loc is not None and exc.loc.file == str(self.source):
            return exc
        message = exc.message.replace("--set ", "set: ")
        return GaitflowError(f"in the point ({context}): {message}", loc or where, hint)

    def _override_loc(self, key: str, run: Run) -> Loc | None:
        for axis in reversed(self.axes):
            if axis.applied and axis.name == key:
                return axis.loc
        combo = tuple(run.values[a.name] for a in self.axes)
        variant = next(v for v in self.variants if v.name == run.variant)
        for part in reversed(self.contributions(variant, combo)):
            if key in part.set:
                return part.set.key_loc(key)
        return None


def _override_key(message: str, overrides: dict) -> str | None:
    """Which change a loader error is about, from its message."""
    m = re.search(r"--set ([A-Za-z0-9_.]+):", message) or re.search(r"diagram has no parameter '([^']+)'", message)
    if m and m.group(1) in overrides:
        return m.group(1)
    m = re.search(r"block '([^']+)': (?:unknown )?parameter '([^']+)'", message)
    if m and f"{m.group(1)}.{m.group(2)}" in overrides:
        return f"{m.group(1)}.{m.group(2)}"
    m = re.search(r"block '([^']+)'", message)
    if m:
        mine = [k for k in overrides if k.split(".")[0] == m.group(1) and "." in k]
        if len(mine) == 1:
            return mine[0]
    return None


def run_key(task: dict, root: Path) -> str:
    """A digest of everything that decides a run's outcome (not its metrics list), and of
    the point's name (variant, axis values), so that two variants alike stay two rows."""
    path = Path(task["diagram"])
    try:
        shown = Path(os.path.relpath(path, root)).as_posix()
    except ValueError:
        shown = path.as_posix()
    what = {"diagram": shown, "spec": plain(task["spec"]) or None, "overrides": plain(task["overrides"]),
            "duration": task["duration"], "seed": task["seed"], "point": task.get("point")}
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:16]


# ---- ${name} substitution -----------------------------------------------------------------
def _substitute(value, env: dict, loc: Loc | None, strict: bool):
    """Replace ``${axis}`` / ``${seed}`` by the point's values; a whole ``${x}`` keeps its
    type, text around references is an expression. Unknown names are errors when
    ``strict`` (changes are not resolved by the loader), else left for the loader
    (the diagram's own ``${param}`` in a variant's block params)."""
    if isinstance(value, dict):
        out = MDict(here=getattr(value, "here", loc))
        for k, v in value.items():
            out[k] = _substitute(v, env, value.loc(k) if isinstance(value, MDict) else loc, strict)
        if isinstance(value, MDict):
            out.key_locs, out.value_locs = dict(value.key_locs), dict(value.value_locs)
        return out
    if isinstance(value, list):
        out = MList([_substitute(v, env, value.loc(i) if isinstance(value, MList) else loc, strict)
                     for i, v in enumerate(value)], here=getattr(value, "here", loc))
        out.item_locs = list(getattr(value, "item_locs", []))
        return out
    if not isinstance(value, str) or "${" not in value:
        return value
    names = references(value)
    known = [n for n in names if n in env]
    unknown = [n for n in names if n not in env]
    if unknown and (strict or known):
        raise _err(f"unknown name ${{{unknown[0]}}} in {value!r}", loc,
                   hint=did_you_mean(unknown[0], env) or f"names here: {', '.join(env)} (the axes and seed)")
    if not known:
        return value
    whole = whole_reference(value)
    if whole:
        return env[whole]
    try:
        out = substitute(value, env)
    except ExpressionError as exc:
        raise _err(f"in {value!r}: {exc}", loc) from None
    except Exception as exc:
        raise _err(f"cannot evaluate {value!r}: {exc}", loc) from None
    return plain(out)


def _refs(value) -> set[str]:
    if isinstance(value, dict):
        return set().union(*(_refs(v) for v in value.values())) if value else set()
    if isinstance(value, list):
        return set().union(*(_refs(v) for v in value)) if value else set()
    if isinstance(value, str):
        return set(references(value))
    return set()


def _merge_spec(into: MDict, part: MDict, env: dict) -> None:
    """Blocks of later contributions replace earlier ones of the same name; connections
    and removals add up."""
    for key, value in part.items():
        value = _substitute(value, env, part.loc(key), strict=False)
        if key == "blocks":
            blocks = into.setdefault("blocks", MDict(here=part.loc(key)))
            for name, entry in value.items():
                blocks[name] = entry
                blocks.key_locs[name], blocks.value_locs[name] = value.key_loc(name), value.loc(name)
        else:
            items = into.setdefault(key, MList(here=part.loc(key)))
            for i, item in enumerate(value):
                items.append(item)
                items.item_locs.append(value.loc(i))
        into.key_locs.setdefault(key, part.key_loc(key))
        into.value_locs.setdefault(key, part.loc(key))


# ---- reading the file --------------------------------------------------------------------
def find_experiment(name: str | Path) -> Path:
    """A path as given, or the bare name of a shipped experiment (``slip_map``)."""
    name = str(name)
    if shipped.is_bare_name(name):
        found = shipped.find(name, "experiment")
        if found is not None:
            return found
    try:
        return regular_file(name, Loc(name[:200]), "experiment file")
    except GaitflowError as exc:
        if "no such" not in exc.message:
            raise
        raise _err(f"no such experiment file: {name[:200]}", Loc(name[:200]),
                   hint="give a path to a .yaml file, or a shipped experiment's name: "
                        + ", ".join(shipped.names("experiment"))) from None


def load_experiment(path: str | Path, check: bool = True) -> Experiment:
    """Read and validate an experiment file; errors raise DiagramError (file:line:col).

    With ``check`` the diagrams of its variants and axis extremes are built once."""
    path = find_experiment(path).resolve()
    try:
        exp = _parse(path)
        exp.runs()
    except DiagramError:
        raise
    except GaitflowError as exc:
        raise DiagramError([exc]) from None
    if check:
        exp.check(build=True)
    return exp


def _parse(path: Path) -> Experiment:
    data = load_mapping_file(path, TOP_KEYS, "an experiment", "base:, axes:, metrics:, ...")
    text = decode(read_bytes(path), str(path))
    if "base" not in data:
        raise _err("an experiment needs a base diagram (base: file.yaml)", data.here,
                   hint="paths are relative to the experiment file, or name a shipped diagram")
    if "metrics" not in data:
        raise _err("an experiment needs metrics: the summary.json figures to collect", data.here,
                   hint="e.g. metrics: [fell, slip_fraction, lp_residual.mean]")
    root = path.parent
    top = _contribution("(experiment)", data, root, data.here, top=True)
    axes = _axes(data, root)
    variants = _variants(data, root)
    sample_seed = _int(data.get("sample_seed", 0), "sample_seed", data.loc("sample_seed"))
    _sample_random_axes(data, axes, sample_seed)
    combine = data.get("combine", "product")
    if combine not in ("product", "zip"):
        raise _err(f"combine: expected product or zip, got {combine!r}", data.loc("combine"))
    if combine == "zip" and axes:
        lengths = {a.name: len(a.values) for a in axes}
        if len(set(lengths.values())) > 1:
            raise _err("combine: zip needs axes of one length; got " +
                       ", ".join(f"{k}: {n}" for k, n in lengths.items()), data.loc("combine"))
    _check_bases(top, variants, axes)
    seeds = _seeds(data, top)
    n_points = len(axes[0].values) if axes and combine == "zip" else math.prod(len(a.values) for a in axes)
    _check_count(n_points * len(variants) * len(seeds), "runs (variants x axis points x seeds)", data.here)
    referenced = _refs(data.get("set", {})) | _refs(data.get("duration")) | _refs(top.spec)
    for c in variants + [c for a in axes if a.is_cases for c in a.cases.values()]:
        referenced |= _refs(c.set) | _refs(c.spec) | _refs(c.duration)
    for axis in axes:
        axis.applied = not axis.is_cases and axis.name not in referenced
    metrics, metric_locs = _metrics(data, axes)
    timeout = _positive_float(data.get("timeout_s", DEFAULT_TIMEOUT_S), "timeout_s", data.loc("timeout_s"))
    retries = _int(data.get("retries", 1), "retries", data.loc("retries"))
    if retries < 0:
        raise _err("retries: must be 0 or more", data.loc("retries"))
    name = data.get("name", path.stem)
    if not isinstance(name, str):
        raise _err("name: expected text", data.loc("name"))
    exp = Experiment(name=name, source=path, text=text, description=str(data.get("description", "") or ""),
                     top=top, axes=axes, variants=variants, combine=combine, seeds=seeds, metrics=metrics,
                     metric_locs=metric_locs, timeout_s=timeout, retries=retries, plots=[], plot_locs=[],
                     sample_seed=sample_seed)
    exp.plots, exp.plot_locs = _plots(data, exp)
    return exp


def _contribution(name: str, entry, root: Path, loc: Loc, top: bool = False) -> Contribution:
    c = Contribution(name=name, loc=loc)
    if entry is None:
        return c
    if not isinstance(entry, MDict):
        raise _err(f"{name}: expected a mapping (base:, set:, blocks:, ...)", loc)
    if not top:
        for key in entry:
            if key not in CONTRIB_KEYS:
                raise _err(f"{name}: unknown key {key!r}", entry.key_loc(key),
                           hint=did_you_mean(str(key), CONTRIB_KEYS) or f"keys: {', '.join(CONTRIB_KEYS)}")
    if "base" in entry:
        c.base_text, c.base_loc = entry["base"], entry.loc("base")
        c.base = _find_base(entry["base"], root, entry.loc("base"))
    if "duration" in entry:
        c.duration, c.duration_loc = entry["duration"], entry.loc("duration")
        if not (isinstance(c.duration, str) and "${" in c.duration):
            c.duration = _positive_float(c.duration, "duration", c.duration_loc)
    if "set" in entry and entry["set"] is not None:
        if not isinstance(entry["set"], MDict):
            raise _err("set: expected a mapping of block.param or diagram_param to values", entry.loc("set"))
        for key in entry["set"]:
            if not isinstance(key, str) or not NAME.match(key):
                raise _err(f"set: bad name {key!r}", entry["set"].key_loc(key),
                           hint="block.param or diagram_param")
        c.set = entry["set"]
    spec = MDict(here=loc)
    for key in ("blocks", "connections", "remove"):
        if key not in entry or entry[key] is None:
            continue
        value = entry[key]
        if key == "blocks" and not isinstance(value, MDict):
            raise _err("blocks: expected a mapping of block names to {type:, params:}", entry.loc(key))
        if key != "blocks" and not isinstance(value, MList):
            raise _err(f"{key}: expected a list", entry.loc(key))
        spec[key] = value
        spec.key_locs[key], spec.value_locs[key] = entry.key_loc(key), entry.loc(key)
    c.spec = spec
    c.description = str(entry.get("description", "") or "")
    return c


def _find_base(text, root: Path, loc: Loc) -> Path:
    """A path relative to the experiment file (a regular .yaml file), or the bare name of
    a shipped diagram; a mistyped path is an error, never a shipped file of its stem."""
    from gaitflow.diagrams.model.loader import file_reference
    if isinstance(text, str) and shipped.is_bare_name(text):
        found = shipped.find(text, "diagram")
        if found is None:
            raise _err(f"base: no shipped diagram {text!r}", loc,
                       hint=did_you_mean(text, shipped.names("diagram"))
                       or f"paths are relative to {root}, or name a shipped diagram (dog_walk)")
        return found.resolve()
    return file_reference(text, root, loc, "base").resolve()


def _axes(data: MDict, root: Path) -> list[Axis]:
    raw = data.get("axes", MDict()) or MDict()
    if not isinstance(raw, MDict):
        raise _err("axes: expected a mapping of axis names to values", data.loc("axes"))
    out = []
    for name, spec in raw.items():
        loc = raw.key_loc(name)
        if not isinstance(name, str) or not NAME.match(name):
            raise _err(f"bad axis name {name!r}", loc, hint="letters, digits, _ and . (block.param)")
        if name in RESERVED:
            raise _err(f"axis name {name!r} is a column of the table", loc,
                       hint=f"reserved: {', '.join(RESERVED)}")
        out.append(_axis(name, spec, raw.loc(name), loc, root))
    return out


def _axis(name: str, spec, vloc: Loc, loc: Loc, root: Path) -> Axis:
    if isinstance(spec, MList):
        values = [plain(v) for v in spec]
        if not values:
            raise _err(f"axis {name!r}: no values", vloc)
        return Axis(name, loc, values)
    if not isinstance(spec, MDict):
        raise _err(f"axis {name!r}: expected a list of values or a mapping (values:, range:, cases:, uniform:, ...)",
                   vloc)
    for key in spec:
        if key not in AXIS_KEYS:
            raise _err(f"axis {name!r}: unknown key {key!r}", spec.key_loc(key),
                       hint=did_you_mean(str(key), AXIS_KEYS) or f"keys: {', '.join(AXIS_KEYS)}")
    kinds = [k for k in VALUE_KINDS + RANDOM_KINDS if k in spec]
    if len(kinds) != 1:
        raise _err(f"axis {name!r}: give exactly one of {', '.join(VALUE_KINDS + RANDOM_KINDS)}"
                   + (f" (got {', '.join(kinds)})" if kinds else ""), vloc)
    kind = kinds[0]
    kloc = spec.loc(kind)
    if kind == "values":
        if not isinstance(spec["values"], MList) or not spec["values"]:
            raise _err(f"axis {name!r}: values: expected a non-empty list", kloc)
        return Axis(name, loc, [plain(v) for v in spec["values"]])
    if kind == "cases":
        cases = spec["cases"]
        if not isinstance(cases, MDict) or not cases:
            raise _err(f"axis {name!r}: cases: expected a mapping of case names to changes", kloc)
        contribs = {str(k): _contribution(f"case {k!r} of axis {name!r}", v, root, cases.key_loc(k))
                    for k, v in cases.items()}
        return Axis(name, loc, list(contribs), cases=contribs)
    if kind == "range":
        return Axis(name, loc, _range(name, spec, kloc))
    return Axis(name, loc, [], random=(kind, spec))   # sampled once the sample seed is known


def _range(name: str, spec: MDict, loc: Loc) -> list:
    r = spec["range"]
    if not isinstance(r, MList) or len(r) != 2:
        raise _err(f"axis {name!r}: range: expected [low, high]", loc)
    lo, hi = (_float(v, f"axis {name!r}: range", r.loc(i)) for i, v in enumerate(r))
    scale = spec.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise _err(f"axis {name!r}: scale: expected linear or log, got {scale!r}", spec.loc("scale"))
    if scale == "log" and (lo <= 0 or hi <= 0):
        raise _err(f"axis {name!r}: a log range needs positive ends", loc)
    if ("num" in spec) == ("step" in spec):
        raise _err(f"axis {name!r}: a range needs num: (how many values) or step: (the spacing), not both",
                   loc)
    if "num" in spec:
        num = _int(spec["num"], "num", spec.loc("num"))
        if num < 1:
            raise _err(f"axis {name!r}: num must be at least 1", spec.loc("num"))
        _check_count(num, f"axis {name!r}: num", spec.loc("num"))
        values = np.geomspace(lo, hi, num) if scale == "log" else np.linspace(lo, hi, num)
    else:
        if scale == "log":
            raise _err(f"axis {name!r}: a log range takes num:, not step:", spec.loc("step"))
        step = _float(spec["step"], "step", spec.loc("step"))
        if step <= 0 or hi < lo:
            raise _err(f"axis {name!r}: step must be positive and range [low, high] increasing", spec.loc("step"))
        span = (hi - lo) / step
        if not math.isfinite(span):
            raise _err(f"axis {name!r}: step: too small for the range", spec.loc("step"))
        n = int(math.floor(span + 1e-9)) + 1
        _check_count(n, f"axis {name!r}: values of the range", spec.loc("step"))
        values = lo + step * np.arange(n)
    digits = _int(spec.get("round", 12), "round", spec.loc("round"))
    return [round(float(v), digits) for v in values]


def _sample_random_axes(data: MDict, axes: list[Axis], sample_seed: int) -> None:
    """Each random axis has its own stream, seeded by the sample seed and its name, so
    that adding an axis leaves the others' samples as they were."""
    for axis in axes:
        if axis.random is None:
            continue
        kind, spec = axis.random
        axis.random = None
        loc = spec.loc(kind)
        if "samples" not in spec:
            raise _err(f"axis {axis.name!r}: {kind}: needs samples: (how many values to draw)", loc)
        n = _int(spec["samples"], "samples", spec.loc("samples"))
        if n < 1:
            raise _err(f"axis {axis.name!r}: samples must be at least 1", spec.loc("samples"))
        _check_count(n, f"axis {axis.name!r}: samples", spec.loc("samples"))
        rng = np.random.default_rng([sample_seed, zlib.crc32(axis.name.encode())])
        arg = spec[kind]
        if kind == "choice":
            if not isinstance(arg, MList) or not arg:
                raise _err(f"axis {axis.name!r}: choice: expected a list of values", loc)
            axis.values = [plain(arg[int(i)]) for i in rng.integers(0, len(arg), n)]
            continue
        if not isinstance(arg, MList) or len(arg) != 2:
            raise _err(f"axis {axis.name!r}: {kind}: expected [a, b]", loc)
        a, b = (_float(v, f"axis {axis.name!r}: {kind}", arg.loc(i)) for i, v in enumerate(arg))
        if kind == "uniform":
            vals = rng.uniform(a, b, n)
        elif kind == "loguniform":
            if a <= 0 or b <= 0:
                raise _err(f"axis {axis.name!r}: loguniform needs positive bounds", loc)
            vals = np.exp(rng.uniform(math.log(a), math.log(b), n))
        elif kind == "normal":
            if b < 0:
                raise _err(f"axis {axis.name!r}: normal: [mean, std] with std >= 0", loc)
            vals = rng.normal(a, b, n)
        else:   # integers, both ends included
            if int(a) != a or int(b) != b or b < a:
                raise _err(f"axis {axis.name!r}: integers: expected [low, high] whole numbers", loc)
            axis.values = [int(v) for v in rng.integers(int(a), int(b) + 1, n)]
            continue
        digits = _int(spec.get("round", 12), "round", spec.loc("round"))
        axis.values = [round(float(v), digits) for v in vals]


def _variants(data: MDict, root: Path) -> list[Contribution]:
    raw = data.get("variants")
    if raw is None:
        return [Contribution(name="base", loc=data.here)]
    if not isinstance(raw, MDict) or not raw:
        raise _err("variants: expected a mapping of variant names to changes ({} for the base as is)",
                   data.loc("variants"))
    return [_contribution(str(k), v, root, raw.key_loc(k)) for k, v in raw.items()]


def _check_bases(top: Contribution, variants: list[Contribution], axes: list[Axis]) -> None:
    """Two contributions to one run may not both change the base diagram."""
    groups = [[v for v in variants if v.base is not None]]
    groups += [[c for c in a.cases.values() if c.base is not None] for a in axes if a.is_cases]
    groups = [g for g in groups if g]
    if len(groups) > 1:
        other = groups[0][0]
        raise _err(f"{groups[1][0].name} changes base:, and so does {other.name}: a run has one base",
                   groups[1][0].base_loc, hint="give base: in one place (the variants, or one axis's cases)")


def _seeds(data: MDict, top: Contribution) -> list[int]:
    raw = data.get("seeds")
    loc = data.loc("seeds")
    if raw is None:
        from gaitflow.diagrams.model.loader import read_spec
        try:
            sim = read_spec(top.base).get("simulation") or {}
        except GaitflowError:
            sim = {}
        seed = sim.get("seed", 0)
        return [_seed(seed, "the base diagram's seed", sim.loc("seed") if isinstance(sim, MDict) else loc)]
    if isinstance(raw, MList):
        _check_count(len(raw), "seeds", loc)
        seeds = [_seed(s, "seeds", raw.loc(i)) for i, s in enumerate(raw)]
    elif isinstance(raw, MDict):
        bad = [k for k in raw if k not in ("count", "start")]
        if bad:
            raise _err(f"seeds: unknown key {bad[0]!r}", raw.key_loc(bad[0]), hint="seeds: {count: N, start: S}")
        if "count" not in raw:
            raise _err("seeds: needs count:", loc, hint="seeds: {count: N, start: S} or a list")
        n = _int(raw["count"], "count", raw.loc("count"))
        _check_count(n, "seeds: count", raw.loc("count"))
        start = _seed(raw.get("start", 0), "seeds: start", raw.loc("start"))
        if n > 0:
            _seed(start + n - 1, "seeds: the last seed (start + count - 1)", raw.loc("count"))
        seeds = list(range(start, start + n))
    else:
        raise _err("seeds: expected a list of seeds or {count: N, start: S}", loc)
    if not seeds:
        raise _err("seeds: no seeds", loc)
    if len(set(seeds)) != len(seeds):
        raise _err("seeds: a seed is given twice", loc)
    return seeds


def _metrics(data: MDict, axes: list[Axis]) -> tuple[dict[str, str], dict[str, Loc]]:
    raw = data["metrics"]
    items: list[tuple[str, Any, Loc]] = []
    if isinstance(raw, MList):
        for i, item in enumerate(raw):
            if isinstance(item, str):
                items.append((item, item, raw.loc(i)))
            elif isinstance(item, MDict) and len(item) == 1:
                (alias, path), = item.items()
                items.append((str(alias), path, item.key_loc(alias)))
            else:
                raise _err("metrics: each entry is a path (lp_residual.mean) or {column: path}", raw.loc(i))
    elif isinstance(raw, MDict):
        items = [(str(k), v, raw.key_loc(k)) for k, v in raw.items()]
    else:
        raise _err("metrics: expected a list of summary.json metric paths", data.loc("metrics"))
    if not items:
        raise _err("metrics: give at least one", data.loc("metrics"))
    out: dict[str, str] = {}
    locs: dict[str, Loc] = {}
    axis_names = {a.name for a in axes}
    for alias, path, loc in items:
        if not isinstance(path, str) or not path or not NAME.match(alias):
            raise _err(f"metrics: bad entry {alias!r}: {path!r}", loc, hint="a dotted path into summary.json metrics")
        if alias in RESERVED or alias in axis_names or alias in out:
            raise _err(f"metrics: column {alias!r} is taken" + (" (a column of the table)" if alias in RESERVED else
                                                               " (an axis)" if alias in axis_names else ""), loc,
                       hint="name it: {other_name: " + path + "}")
        out[alias], locs[alias] = path, loc
    return out, locs


def _plots(data: MDict, exp: Experiment) -> tuple[list[dict], list[Loc]]:
    raw = data.get("plots")
    if raw is None:
        return [], []
    if not isinstance(raw, MList):
        raise _err("plots: expected a list of {heatmap: metric, x: axis, y: axis} and the like", data.loc("plots"))
    axes = [a.name for a in exp.axes] + ["variant", "seed"]
    out, locs = [], []
    for i, entry in enumerate(raw):
        if not isinstance(entry, MDict):
            raise _err("plots: expected {heatmap: ...}, {line: ...} or {variants: [...]}", raw.loc(i))
        for key in entry:
            if key not in PLOT_KEYS:
                raise _err(f"plots: unknown key {key!r}", entry.key_loc(key),
                           hint=did_you_mean(str(key), PLOT_KEYS) or f"keys: {', '.join(PLOT_KEYS)}")
        kinds = [k for k in PLOT_KINDS if k in entry]
        if len(kinds) != 1:
            raise _err(f"plots: give one of {', '.join(PLOT_KINDS)}", raw.loc(i))
        kind = kinds[0]
        spec = plain(entry)
        metrics = spec.pop(kind)
        metrics = metrics if isinstance(metrics, list) else [metrics]
        for m in metrics:
            if not isinstance(m, str) or m not in exp.metrics:
                raise _err(f"plots: {m!r} is not a metric of this experiment", entry.loc(kind),
                           hint=did_you_mean(str(m), exp.metrics) or f"metrics: {', '.join(exp.metrics)}")
        need = {"heatmap": ("x", "y"), "line": ("x",), "variants": ()}[kind]
        for key in need:
            if key not in spec:
                raise _err(f"plots: a {kind} needs {key}: (an axis)", raw.loc(i))
        for key in ("x", "y", "by"):
            if key in spec and spec[key] not in axes:
                raise _err(f"plots: {key}: {spec[key]!r} is not an axis", entry.loc(key),
                           hint=did_you_mean(str(spec[key]), axes) or f"axes: {', '.join(axes)}")
        if "log" in spec and not (isinstance(spec["log"], bool) or
                                  (isinstance(spec["log"], list) and all(m in metrics for m in spec["log"]))):
            raise _err("plots: log: true, or a list of the plot's metrics", entry.loc("log"))
        if "variant" in spec and spec["variant"] not in [v.name for v in exp.variants]:
            raise _err(f"plots: no variant {spec['variant']!r}", entry.loc("variant"))
        if "file" in spec and not (isinstance(spec["file"], str) and Path(spec["file"]).suffix.lower() in PLOT_FORMATS):
            raise _err(f"plots: file: {spec['file']!r} is not a {', '.join(PLOT_FORMATS)} file", entry.loc("file"),
                       hint="e.g. file: " + _plot_file({"kind": kind, "metrics": metrics, **spec}, len(out)))
        spec = {"kind": kind, "metrics": metrics, **spec}
        spec.setdefault("file", _plot_file(spec, len(out)))
        out.append(spec)
        locs.append(raw.loc(i))
    return out, locs


def _plot_file(spec: dict, i: int) -> str:
    parts = [spec["kind"], *spec["metrics"][:2]]
    parts += [spec[k] for k in ("x", "y", "by") if k in spec]
    return "_".join(str(p).replace(".", "-") for p in parts) + ".png"


# ---- typed scalars -------------------------------------------------------------------------
def _float(value, what: str, loc: Loc) -> float:
    if isinstance(value, bool):
        raise _err(f"{what}: expected a number, got {value!r}", loc)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _err(f"{what}: expected a number, got {value!r}", loc) from None
    if not math.isfinite(v):
        raise _err(f"{what}: expected a finite number, got {value!r}", loc)
    return v


def _positive_float(value, what: str, loc: Loc) -> float:
    v = _float(value, what, loc)
    if v <= 0:
        raise _err(f"{what}: must be positive, got {value!r}", loc)
    return v


def _seed(value, what: str, loc: Loc) -> int:
    """A run's seed: a whole number from 0 to the diagram's limit (numpy takes no negative seed)."""
    from gaitflow.diagrams.model.loader import MAX_SEED
    v = value if isinstance(value, int) and not isinstance(value, bool) else _int(value, what, loc)
    if not 0 <= v <= MAX_SEED:
        raise _err(f"{what}: a seed is between 0 and 2**63 - 1, got {v}", loc)
    return v


def _int(value, what: str, loc: Loc) -> int:
    if isinstance(value, bool):
        raise _err(f"{what}: expected a whole number, got {value!r}", loc)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _err(f"{what}: expected a whole number, got {value!r}", loc) from None
    if not math.isfinite(v) or v != int(v):
        raise _err(f"{what}: expected a whole number, got {value!r}", loc)
    return int(v)
