"""A stepping session: a compiled diagram advanced in slices of time, with parameters and
inputs changed between the slices, and recorded as it goes (the live lab, a notebook).

    s = Session(load_diagram("dog_live"))
    s.set_input("command.throttle", 1.0)     # a held key: the desired speed ramps
    s.advance_to(2.0)
    s.set("controller.w", 4.0)               # a parameter, from just after t = 2 s
    s.step(1.0)
    s.save("runs/live")                      # a run folder plus inputs.jsonl

The step loop is the one a run uses (solvers.simulate.Stepper), so a session advanced
to T without changes records what ``simulate(duration=T)`` does. A change made at t acts
from just after t: the outputs and updates at t are already done. A parameter change
rebuilds the diagram with it (diagram.builder_from) and compiles again (a template may
have folded the old value in as a constant), then goes on in the same context: the
continuous and discrete state, held outputs and random streams. A change that would lay
the run out differently (a size, a rate, a state) is refused, naming the block and
parameter. Every change is kept with its step and time; ``inputs.jsonl`` holds them,
and :func:`replay` applies them at the same steps, which reproduces the run exactly.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.values import jsonable, to_float
from gaitflow.diagrams.model.diagram import Diagram, builder_from
from gaitflow.diagrams.model.loader import knob_value, with_knob
from gaitflow.solvers.compile import CompiledSystem, Context
from gaitflow.solvers.integrators import FIXED_STEP
from gaitflow.solvers.simulate import CHECK_EVERY, Result, Stepper, check_solver, one_blas_thread

INPUTS = "inputs.jsonl"
HERE = Loc("<session>")


class Session:
    """A diagram compiled once and advanced in slices (see the module docstring).

    ``t`` is the simulated time reached (the major step there is done: its outputs are
    in the log); ``context`` the run's state there (solvers.compile.Context: ``x``, the
    blocks' ``states``, the ``held`` outputs). :meth:`advance_to` and :attr:`context` are
    what a linearisation about the state at time T needs."""

    def __init__(self, diagram: Diagram, *, seed: int | None = None, solver: str | None = None,
                 check_every: int = CHECK_EVERY):
        self.diagram = self.start_diagram = diagram
        self.solver = solver or diagram.settings.solver
        check_solver(diagram, self.solver)
        if self.solver not in FIXED_STEP:
            raise GaitflowError(f"a stepping session needs a fixed-step solver, not {self.solver}",
                                diagram.locs.get("simulation.solver"), hint=f"solvers: {', '.join(FIXED_STEP)}")
        system = CompiledSystem(diagram)
        check_solver(diagram, self.solver, system)
        self.seed = diagram.settings.seed if seed is None else int(seed)
        self.check_every = check_every
        self.inputs: list[dict] = []       # every set / set_input, with its step and time
        self.wall_time_s = 0.0
        self.stepper = Stepper(system, self.solver, self.seed, diagram.settings.log_every,
                               check_every=check_every, first_nonfinite=self._first_nonfinite)
        self._advance(0)                   # the outputs at t = 0

    # ---- where the run is -------------------------------------------------------
    @property
    def t(self) -> float:
        """The simulated time reached, s."""
        return self.stepper.t

    @property
    def n(self) -> int:
        """The steps taken."""
        return self.stepper.n

    @property
    def h(self) -> float:
        return self.stepper.system.step

    @property
    def context(self) -> Context:
        """The run's state at :attr:`t` (live: a snapshot() to keep it)."""
        return self.stepper.ctx

    @property
    def system(self) -> CompiledSystem:
        return self.stepper.system

    @property
    def status(self) -> str:
        """ok, stopped (a block ended the run) or failed; then ``message`` says why."""
        return self.stepper.status

    @property
    def message(self) -> str:
        return self.stepper.message

    # ---- advancing ------------------------------------------------------------------
    def step(self, dt: float | None = None) -> float:
        """Advance by ``dt`` seconds (one step when None); returns the time reached."""
        if dt is None:
            return self._advance(self.n + 1)
        return self.advance_to(self.t + float(dt))

    def advance_to(self, t: float) -> float:
        """Advance to the last step at or before ``t`` (or until the run ends); returns
        the time reached. Going back is refused: start a new session."""
        n_end = int(math.floor(float(t) / self.h + 1e-9))
        if n_end < self.n:
            raise GaitflowError(f"the session is at t = {self.t:g} s; it cannot go back to {t:g} s", HERE,
                                hint="start a new Session (or replay its inputs up to that time)")
        return self._advance(n_end)

    def _advance(self, n_end: int) -> float:
        wall = time.perf_counter()
        with one_blas_thread():
            self.stepper.advance(n_end)
        self.wall_time_s += time.perf_counter() - wall
        return self.t

    # ---- changes --------------------------------------------------------------------
    def set(self, path: str, value: Any) -> None:
        """Change a parameter from now on: ``block.param`` or a number inside one
        (``terrain.friction.mu``, ``lp.weights.3``; loader.split_knob). Refused with
        a GaitflowError when the value is not one the block takes, or when the change
        cannot be taken while the diagram runs (it changes a size, a rate or a state)."""
        self._check_running()
        changes = with_knob(self.diagram, path, jsonable(value))
        block = next(iter(changes)).rsplit(".", 1)[0]
        diagram = builder_from(self.diagram, changes).build()
        diagram.live = self.diagram.live
        system = CompiledSystem(diagram, self.h)
        why = _layout_change(self.stepper.system, system, self.context)
        if why:
            raise GaitflowError(f"block {block!r}: {path} cannot be changed while the diagram runs: "
                                f"the change alters {why}", HERE,
                                hint="change it in the diagram file (or with --set) and start again")
        self.stepper.rebind(system)
        self.diagram = diagram
        self.inputs.append({"step": self.n, "t": self.t, "set": path, "value": jsonable(value)})

    def set_input(self, name: str, value: Any) -> None:
        """Set a value from outside: ``block`` (its one external input: sources.External's
        value) or ``block.key`` (gait.UserCommand's desired_speed, desired_heading,
        throttle, steer), from the next step on."""
        self._check_running()
        i, key = self._external(name)
        d = self.context.states[i].d
        old = np.asarray(d[key])
        new = np.asarray(value, dtype=float)
        if new.shape != old.shape:
            try:
                new = np.broadcast_to(new, old.shape).copy()
            except ValueError:
                raise GaitflowError(f"{name}: expected a value of shape {old.shape}, got {new.shape}", HERE) from None
        if not np.all(np.isfinite(new)):
            raise GaitflowError(f"{name}: the value must be finite, got {value!r}", HERE)
        d[key] = float(new) if isinstance(d[key], float) else new
        self.stepper.refresh()
        self.inputs.append({"step": self.n, "t": self.t, "input": name, "value": jsonable(new)})

    def external_inputs(self) -> list[str]:
        """The names set_input takes."""
        out = []
        for blk in self.system.blocks:
            keys = blk.external_inputs
            out += [blk.name] if len(keys) == 1 else [f"{blk.name}.{k}" for k in keys]
        return out

    def value(self, path: str) -> Any:
        """A parameter's value now (a knob's path)."""
        return knob_value(self.diagram, path)

    def _external(self, name: str) -> tuple[int, str]:
        index = self.system.index
        if name in index and len(self.system.blocks[index[name]].external_inputs) == 1:
            return index[name], self.system.blocks[index[name]].external_inputs[0]
        block, _, key = name.rpartition(".")
        if block in index and key in self.system.blocks[index[block]].external_inputs:
            return index[block], key
        from gaitflow.blocks.framework.names import did_you_mean
        names = self.external_inputs()
        raise GaitflowError(f"{name!r} is not an input set from outside", HERE,
                            hint=did_you_mean(name, names) or (f"inputs: {', '.join(names)}" if names else
                                                               "the diagram has none (sources.External, gait.UserCommand)"))

    def _check_running(self) -> None:
        if self.status != "ok":
            raise GaitflowError(f"the run has ended ({self.status}: {self.message})", HERE,
                                hint="start a new Session")

    # ---- what was recorded ----------------------------------------------------------
    def window(self, seconds: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The last ``seconds`` of the log (time, and each logged signal), copied: cheap
        enough for a live view every frame (no metrics, no parameter tracks)."""
        st = self.stepper
        dt = self.h * st.log_every
        rows = st.rows
        first = max(0, rows - int(seconds / dt) - 1)
        t = np.arange(first, rows) * dt
        return t, st.log.signals(rows, first, copy=True)

    def result(self) -> Result:
        """The run so far as a Result (arrays copied: the session goes on), its metrics
        computed; the numeric parameters changed are signals too (``live.<path>``, the
        value in effect at each logged time)."""
        from gaitflow.solvers.metrics import compute_metrics
        s = self.diagram.settings
        settings = {"duration": self.t, "step": self.h, "solver": self.solver, "seed": self.seed,
                    "log_every": s.log_every}
        result = self.stepper.result(settings, copy=True)
        result.diagram = self.diagram
        result.wall_time_s = self.wall_time_s
        result.signals.update(self._parameter_tracks(result.t))
        result.metrics = compute_metrics(result)
        return result

    def _parameter_tracks(self, t_log: np.ndarray) -> dict[str, np.ndarray]:
        steps = np.arange(len(t_log)) * self.diagram.settings.log_every
        tracks: dict[str, np.ndarray] = {}
        for path in dict.fromkeys(e["set"] for e in self.inputs if "set" in e):
            try:
                first = to_float(knob_value(self.start_diagram, path))
            except (ValueError, TypeError, GaitflowError):
                continue   # a choice or a table: in inputs.jsonl only
            track = np.full(len(t_log), first)
            for e in self.inputs:
                if e.get("set") == path:
                    track[steps > e["step"]] = float(e["value"])   # from just after its step
            tracks[f"live.{path}"] = track
        return tracks

    def save(self, out_dir: str | Path) -> Path:
        """Write the run so far as an ordinary run folder (Result.save: signals.npz,
        summary.json, diagram.yaml) plus ``inputs.jsonl``: every change, one JSON object
        a line with its step and time, and last the step reached ({"end": ...})."""
        from gaitflow.solvers.output import RunFolder
        out = Path(out_dir)
        result = self.result()
        result.diagram = self.start_diagram   # diagram.yaml: what the changes start from
        with RunFolder(out) as tmp:
            result.write_files(tmp)
            with open(tmp / INPUTS, "w") as fh:
                for entry in self.inputs:
                    fh.write(json.dumps(entry) + "\n")
                fh.write(json.dumps({"step": self.n, "t": self.t, "end": True}) + "\n")
        return out

    def _first_nonfinite(self, n_found: int):
        """The first step at which an output went non-finite: the session replayed from
        the start with every step checked, its inputs applied at their steps."""
        again = Session(self.start_diagram, seed=self.seed, solver=self.solver, check_every=1)
        for entry in self.inputs:
            if entry["step"] > n_found:
                break
            again._advance(entry["step"])
            apply(again, entry)
        again._advance(n_found)
        return again.stepper.nonfinite


def _layout_change(old: CompiledSystem, new: CompiledSystem, ctx: Context) -> str | None:
    """What a recompiled system lays out differently from the running one, or None."""
    if new.order != old.order:
        return "the order the blocks are evaluated in"
    for a, b in zip(old.blocks, new.blocks):
        if a.out_shapes != b.out_shapes:
            return f"the shape of an output of block {a.name!r}"
    if new.state_slices != old.state_slices or not np.array_equal(new.position_mask, old.position_mask):
        return "the continuous state"
    if [(g.period_steps, g.offset_steps, g.blocks) for g in new.groups] != \
            [(g.period_steps, g.offset_steps, g.blocks) for g in old.groups]:
        return "the sample rates"
    if [(n, s) for n, _, s in new.log_points] != [(n, s) for n, _, s in old.log_points] or new.log_dtypes != old.log_dtypes:
        return "a logged signal's shape"
    for blk, st in zip(new.blocks, ctx.states):
        d = blk.initial_discrete_state()
        if (d is None) != (st.d is None) or (d is not None and (
                set(d) != set(st.d) or any(np.shape(d[k]) != np.shape(st.d[k]) for k in d))):
            return f"the discrete state of block {blk.name!r}"
    return None


def apply(session: Session, entry: dict) -> None:
    """One line of inputs.jsonl applied to a session at its own step."""
    if "set" in entry:
        session.set(entry["set"], entry["value"])
    elif "input" in entry:
        session.set_input(entry["input"], entry["value"])


def read_inputs(path: str | Path) -> list[dict]:
    """The entries of an inputs.jsonl, each checked (a step, and one of set/input/end);
    a bad line is a located error."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise GaitflowError(f"cannot read {path}: {exc.strerror or exc}", Loc("<command line>")) from None
    out, last = [], 0
    for k, line in enumerate(lines, 1):
        if not line.strip():
            continue
        loc = Loc(str(path), k, 1)
        try:
            entry = json.loads(line)
        except json.JSONDecodeError as exc:
            raise GaitflowError(f"not JSON: {exc.msg}", Loc(str(path), k, exc.colno)) from None
        if not isinstance(entry, dict) or not isinstance(entry.get("step"), int) or isinstance(entry.get("step"), bool) \
                or entry["step"] < last or not (("set" in entry or "input" in entry) and "value" in entry or "end" in entry):
            raise GaitflowError("expected {\"step\": N, \"t\": T, \"set\"|\"input\": NAME, \"value\": V} "
                                "or {\"step\": N, \"end\": true}, steps not decreasing", loc)
        entry["loc"] = loc
        last = entry["step"]
        out.append(entry)
    return out


def replay(diagram: Diagram, entries: list[dict], *, until: float | None = None, seed: int | None = None,
           solver: str | None = None) -> Session:
    """A new session with ``entries`` (read_inputs) applied at their steps, run to the
    ``end`` entry's step (or to ``until`` s, or the diagram's duration): the same
    trajectory as the session that wrote them."""
    session = Session(diagram, seed=seed, solver=solver)
    end = next((e["step"] for e in entries if "end" in e), None)
    for entry in entries:
        if "end" in entry:
            continue
        if session.status != "ok":
            break
        session._advance(entry["step"])
        try:
            apply(session, entry)
        except GaitflowError as exc:
            raise GaitflowError(exc.message, entry.get("loc"), exc.hint) from None
    if until is not None:
        session.advance_to(until)
    elif end is not None:
        session._advance(end)
    else:
        session.advance_to(diagram.settings.duration)
    return session


__all__ = ["Session", "replay", "read_inputs", "apply", "INPUTS"]
