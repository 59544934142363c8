"""Running a compiled diagram: the step loop, multi-rate hits, logging, NaN checks.

Each major step at t_n: every output (discrete blocks at their hits, held between),
the log, the discrete updates due, then the continuous state is advanced over
[t_n, t_n + h] by the chosen integrator with the discrete outputs held (a zero-order
hold between rates). A NaN or infinity stops the run with the block, port and time.
"""
from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import ThreadpoolController

from gaitflow.blocks.framework.errors import GaitflowError, SimulationError
from gaitflow.blocks.framework.values import jsonable
from gaitflow.diagrams.model.diagram import Diagram
from gaitflow.solvers.compile import CompiledSystem, Context, NonFinite, locate_exception
from gaitflow.solvers.events import EventTracker
from gaitflow.solvers.integrators import ADAPTIVE, FIXED_STEP, SOLVERS
from gaitflow.solvers.signal_log import BATCH, SignalLog

CHECK_EVERY = 64   # major steps between full output checks for NaN/inf


@dataclass
class Result:
    """What a run produced: time and every logged signal (``block.port``) as arrays."""

    diagram: Diagram
    t: np.ndarray
    signals: dict[str, np.ndarray]
    settings: dict[str, Any]
    wall_time_s: float
    steps: int
    nfev: int
    status: str = "ok"               # ok | stopped (a block ended the run) | failed
    message: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    block_evaluations: int = 0
    events: list = field(default_factory=list)
    #: the zero-crossing events that fired, in time order (solvers.events.Crossing)
    zero_crossings: list = field(default_factory=list)

    def _repr_html_(self) -> str:   # Jupyter
        rows = "".join(f"<tr><td>{k}</td><td>{json.dumps(jsonable(v))[:200]}</td></tr>" for k, v in self.metrics.items())
        sim = float(self.t[-1]) if len(self.t) else 0.0
        return (f"<div><b>{self.diagram.name}</b>: {self.status}{' — ' + self.message if self.message else ''}, "
                f"{sim:g} s simulated in {self.wall_time_s:.3g} s, {len(self.signals)} signals logged: "
                f"{', '.join(self.signals)}<table>{rows}</table></div>")

    def crossing_times(self, block: str | None = None, event: str | None = None) -> np.ndarray:
        """The times of the zero-crossing events that fired (of one block / event)."""
        return np.array([c.t for c in self.zero_crossings
                         if (block is None or c.block == block) and (event is None or c.event == event)])

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self.signals[key]
        except KeyError:
            raise KeyError(f"{key!r} was not logged; logged: {', '.join(self.signals)}") from None

    def summary(self) -> dict[str, Any]:
        return {
            "diagram": self.diagram.name,
            "source": self.diagram.source,
            "status": self.status,
            "message": self.message,
            "settings": self.settings,
            "wall_time_s": self.wall_time_s,
            "steps": self.steps,
            "nfev": self.nfev,
            "simulated_s": float(self.t[-1]) if len(self.t) else 0.0,
            "real_time_factor": (float(self.t[-1]) / self.wall_time_s) if len(self.t) and self.wall_time_s > 0 else None,
            "signals": {k: list(v.shape) for k, v in self.signals.items()},
            "metrics": jsonable(self.metrics),
            "events": jsonable(_summarise_events(self.events)),
            "zero_crossings": {"total": len(self.zero_crossings),
                               "first": [{"t": c.t, "block": c.block, "event": c.event, "direction": c.direction}
                                         for c in self.zero_crossings[:1000]]},
        }

    def save(self, out_dir: str | Path) -> Path:
        """Write the run folder whole (solvers/output.py): signals.npz, summary.json and
        diagram.yaml into a fresh folder, swapped into place with its commit record."""
        from gaitflow.solvers.output import RunFolder
        out = Path(out_dir)
        with RunFolder(out) as tmp:
            self.write_files(tmp)
        return out

    def write_files(self, folder: Path) -> list[Path]:
        """signals.npz, summary.json and diagram.yaml into ``folder`` (a RunFolder's
        temporary folder: the commit makes them visible together)."""
        from gaitflow.diagrams.model.loader import diagram_to_yaml
        folder = Path(folder)
        arrays = {"t": self.t, **{k: v for k, v in self.signals.items()}}
        np.savez_compressed(folder / "signals.npz", **arrays)
        (folder / "diagram.yaml").write_text(diagram_to_yaml(self.diagram))
        with open(folder / "summary.json", "w") as fh:
            json.dump(self.summary(), fh, indent=2)
        return [folder / "signals.npz", folder / "summary.json", folder / "diagram.yaml"]


def _summarise_events(events: list, keep: int = 50) -> dict:
    """The first messages in full, and a count per block and message."""
    counts: dict[str, int] = {}
    for e in events:
        key = f"{e['block']}: {e['message']}"
        counts[key] = counts.get(key, 0) + 1
    return {"total": len(events), "first": events[:keep], "counts": counts}


def simulate(diagram: Diagram, *, duration: float | None = None, solver: str | None = None,
             step: float | None = None, seed: int | None = None, progress: bool | None = None,
             system: CompiledSystem | None = None) -> Result:
    """Compile (unless given) and run a diagram; returns a :class:`Result`."""
    s = diagram.settings
    duration = float(duration if duration is not None else s.duration)
    solver = solver or s.solver
    step = float(step if step is not None else s.step)
    seed = s.seed if seed is None else int(seed)
    check_solver(diagram, solver)
    system = system if system is not None else CompiledSystem(diagram, step)
    check_solver(diagram, solver, system)
    settings = {"duration": duration, "step": step, "solver": solver, "seed": seed, "log_every": s.log_every}
    wall0 = _time.perf_counter()
    with one_blas_thread():
        if solver in ADAPTIVE:
            result = _run_adaptive(system, duration, solver, seed, settings)
        else:
            result = _run_fixed(system, duration, solver, seed, settings, progress)
    result.wall_time_s = _time.perf_counter() - wall0
    from gaitflow.solvers.metrics import compute_metrics
    result.metrics = compute_metrics(result)
    return result


def one_blas_thread():
    """A context in which BLAS and LAPACK run on one thread (restored after).

    A block diagram's matrices are tiny (the force distributor's 30 x 30 basis at most):
    handing such a call to OpenBLAS's thread pool costs more than the work (dgesv on
    30 x 30: 12.6 us with two threads, 6.2 us with one, on the 2-core machine), and the
    pool's spinning threads take the other core from a parallel sweep's worker.

    The libraries are looked up once (a ThreadpoolController; threadpool_limits would
    scan them at every call, a millisecond: a stepping session calls this per slice)."""
    global _POOLS
    if _POOLS is None:
        _POOLS = ThreadpoolController()
    return _POOLS.limit(limits=1, user_api="blas")


_POOLS = None


def check_solver(diagram: Diagram, solver: str | None = None, system: CompiledSystem | None = None) -> None:
    """Refuse an unknown solver, or (given the compiled system) an adaptive solver for a
    diagram with sampled blocks, before a run starts; ``gaitflow validate`` calls it too."""
    solver = solver or diagram.settings.solver
    # point at simulation.solver in the file when that is where the name came from
    loc = getattr(diagram, "locs", {}).get("simulation.solver") if solver == diagram.settings.solver else None
    if solver not in SOLVERS:
        import difflib
        near = difflib.get_close_matches(solver, SOLVERS, n=2)
        raise GaitflowError(f"unknown solver {solver!r}", loc,
                            hint=(f"did you mean {' or '.join(near)}? " if near else "") + f"solvers: {', '.join(SOLVERS)}")
    if solver in ADAPTIVE and system is not None and _sampled(system):
        names = ", ".join(b for g in _sampled(system) for b in g.blocks)
        raise GaitflowError(f"solver {solver} is for continuous-only diagrams; sampled blocks: {names}", loc,
                            hint="use a fixed-step solver (rk4, euler, semi_implicit_euler)")


def _sampled(system: CompiledSystem) -> list:
    """Rate groups with hits during the run (not the constant group, evaluated once)."""
    return [g for g in system.groups if math.isfinite(g.sample.period)]


def sample_hits(system: CompiledSystem, n: int) -> list[bool]:
    """Which rate groups have a sample hit at step n (the constant group: never)."""
    return [g.period_steps > 0 and n >= g.offset_steps and (n - g.offset_steps) % g.period_steps == 0
            for g in system.groups]


class HitTable:
    """:func:`sample_hits` looked up instead of computed: past the last group's offset the
    pattern repeats with the least common multiple of the periods (kept when it is at most
    ``limit`` steps; computed step by step otherwise). The lists are shared: read them only."""

    def __init__(self, system: CompiledSystem, limit: int = 4096):
        self.system = system
        periods = [g.period_steps for g in system.groups if g.period_steps > 0]
        self.start = max((g.offset_steps for g in system.groups), default=0)
        self.period = math.lcm(*periods) if periods else 1
        self.table = ([sample_hits(system, self.start + k) for k in range(self.period)]
                      if self.period <= limit else None)

    def __call__(self, n: int) -> list[bool]:
        if self.table is None or n < self.start:
            return sample_hits(self.system, n)
        return self.table[(n - self.start) % self.period]


def _progress_bar(total_steps: int, enabled: bool | None):
    if enabled is False:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total_steps, unit="step", delay=1.5, leave=False, mininterval=0.5,
                disable=None if enabled is None else not enabled)


def _run_fixed(system: CompiledSystem, duration: float, solver: str, seed: int, settings, progress) -> Result:
    h = system.step
    n_steps = int(round(duration / h))
    if n_steps < 1:
        raise GaitflowError(f"duration {duration:g} s is shorter than one step of {h:g} s")
    stepper = Stepper(system, solver, seed, settings["log_every"], n_steps // settings["log_every"] + 1)
    bar = _progress_bar(n_steps, progress)
    try:
        if bar is None:
            stepper.advance(n_steps)
        else:
            while stepper.n < n_steps and stepper.status == "ok":
                before = stepper.n
                stepper.advance(min(before + 1000, n_steps))
                bar.update(stepper.n - before)
    finally:
        if bar is not None:
            bar.close()
    return stepper.result(settings)


class Stepper:
    """The fixed-step loop, holding its place between calls: a run advances it once to
    the end, a stepping session (solvers/session.py) in slices, with changes between.

    Each major step t_n: every output (discrete blocks at their hits, held between), the
    log row (every ``log_every`` steps), the discrete updates due; then the continuous
    state over [t_n, t_n + h] (zero-crossing events located within the step), by the
    integrator or, where that is all of the step, by the one block with state itself
    (``own``: CompiledSystem.own_step, the same bits). Between
    calls the major step at ``t = n h`` is done and its dX/dt kept (``k1``), so a
    :meth:`result` at any time holds the row at t. A NaN, a block that stops the run or
    an exception in a block ends it: ``status`` and ``message`` say which, where and when.
    """

    def __init__(self, system: CompiledSystem, solver: str, seed: int | None, log_every: int, rows: int = 1024,
                 check_every: int = CHECK_EVERY, first_nonfinite=None):
        self.system, self.solver, self.log_every, self.check_every = system, solver, int(log_every), check_every
        self.seed = system.diagram.settings.seed if seed is None else int(seed)
        self.integ = FIXED_STEP[solver](system.position_mask)
        self.own = system.own_step(solver)   # the block's own step instead of the integrator's, or None
        self.hits = HitTable(system)
        self.ctx = system.new_context(self.seed)
        self.events = EventTracker(system, self.ctx) if system.event_blocks else None
        self.log = SignalLog(system, rows)
        self.rows, self.n, self.k1 = 0, 0, None
        self.status, self.message = "ok", ""
        self.nonfinite: NonFinite | None = None   # what ended the run, when a NaN did
        #: n -> the NonFinite of the first step at which an output went non-finite (a replay
        #: with every step checked); by default from the start in a fresh context
        self.first_nonfinite = first_nonfinite or (lambda n: _first_nonfinite(system, solver, self.seed, n))

    @property
    def t(self) -> float:
        return self.n * self.system.step

    def advance(self, n_end: int) -> None:
        """Step on to step ``n_end`` (the major step there done), or until the run ends."""
        if self.status != "ok":
            return
        system, ctx, integ, events, h = self.system, self.ctx, self.integ, self.events, self.system.step
        own, owned = self.own, 0   # the steps own made: integ.stages calls of f each
        log_every, check_every, log = self.log_every, self.check_every, self.log
        add, pending = log.add, log.pending
        deriv, S, H = system.deriv, ctx.states, ctx.held
        f = lambda t, x: deriv(t, x, S, H)  # noqa: E731
        major, major_checked, step = system.major, system.major_checked, integ.step
        table, start, period = self.hits.table, self.hits.start, self.hits.period
        n, rows, k1, x = self.n, self.rows, self.k1, ctx.x
        limit, isfinite = system.diagram.settings.diverge_limit, math.isfinite
        try:
            if k1 is None:   # the first step, t = 0: every group's outputs
                k1 = major_checked(0.0, x, S, H, [True] * len(system.groups), sample_hits(system, 0), add, 0)
                rows = 1
                if events is not None:
                    events.start(0.0, x)
            t = n * h
            while n < n_end:
                if own is not None:
                    x_next = own(t, x, h, k1, S, H)
                    owned += 1
                elif events is None:
                    x_next = step(f, t, x, h, k1)
                else:
                    x_next = events.step(f, integ, t, x, h, k1)
                if not isfinite(sum(x_next.tolist())):
                    _diagnose(system, ctx, integ, t, x, h, k1, x_next)
                x = x_next
                n += 1
                t = n * h
                ctx.x, ctx.t = x, t
                uh = table[(n - start) % period] if table is not None and n >= start else sample_hits(system, n)
                r = -1 if n % log_every else rows
                if n % check_every:
                    k1 = major(t, x, S, H, uh, uh, add, r)
                else:
                    if x.size and float(np.max(np.abs(x))) > limit:
                        raise Diverged(system, x, limit, t)
                    k1 = major_checked(t, x, S, H, uh, uh, add, r)
                if r >= 0:
                    rows += 1
                    if len(pending) >= BATCH:
                        log.flush()
        except Diverged as exc:
            self.status, self.message = "diverged", str(exc)
        except NonFinite as exc:
            if exc.time is None and check_every == 1:
                exc.time = n * h
            if exc.time is None:   # an output checked every CHECK_EVERY steps: find its first bad step
                exc = self.first_nonfinite(n) or exc
            self.status, self.message = "failed", _nan_message(exc, exc.time if exc.time is not None else n * h)
            self.nonfinite = exc
        except SimulationError as exc:
            self.status, self.message = "stopped", exc.format().removeprefix("error: ")
        except GaitflowError:
            raise
        except Exception as exc:
            block = locate_exception(system, exc)
            if block is None:
                raise
            self.status = "failed"
            self.message = f"block '{block}', t = {n * h:.6g} s: {type(exc).__name__}: {exc}"
        finally:
            self.n, self.rows, self.k1 = n, rows, k1
            integ.nfev += integ.stages * owned

    def rebind(self, system: CompiledSystem) -> None:
        """Go on with ``system`` (the same diagram with other parameters, laid out alike)
        from where this one is: the context kept (continuous and discrete state, held
        outputs, random streams; each block's solver cache made afresh by its new block).
        A change at t acts from just after t (the outputs and updates at t are done):
        see :meth:`refresh`."""
        ctx = self.ctx
        for st, blk in zip(ctx.states, system.blocks):
            st.cache = blk.make_cache()
        if self.events is not None:
            tracker = EventTracker(system, ctx)
            tracker.log, tracker.last = self.events.log, self.events.last
            self.events = tracker
        self.system = system
        self.own = system.own_step(self.solver)
        self.hits = HitTable(system)
        self.refresh()

    def refresh(self) -> None:
        """After a change between steps (rebind, a value set from outside): the constant
        group evaluated again and dX/dt at t taken anew (the first stage of the next step
        sees the change too); the sampled blocks' outputs stay held until their next hit."""
        system, ctx = self.system, self.ctx
        if self.k1 is not None and self.status == "ok":
            const = [g.period_steps == 0 for g in system.groups]
            self.k1 = system.major_checked(ctx.t, ctx.x, ctx.states, ctx.held, const,
                                           [False] * len(system.groups), [], -1)

    def result(self, settings: dict, copy: bool = False) -> Result:
        """What was recorded so far (``copy``: arrays the stepper will not write into)."""
        system, rows = self.system, self.rows
        t_log = np.arange(rows) * (system.step * self.log_every)
        signals = self.log.signals(rows, copy=copy)
        evals = _block_evaluations(system, self.n + 1, self.integ.nfev)
        return Result(system.diagram, t_log, signals, settings, 0.0, self.n, self.n + 1 + self.integ.nfev,
                      self.status, self.message, block_evaluations=evals,
                      events=list(self.ctx.events) if copy else self.ctx.events,
                      zero_crossings=[] if self.events is None else list(self.events.log))


class Diverged(Exception):
    """A continuous state passed the diagram's ``simulation.diverge_limit``: the run grows
    without bound (an unstable loop, or a step too large for the solver)."""

    def __init__(self, system: CompiledSystem, x: np.ndarray, limit: float, t: float):
        k = int(np.argmax(np.abs(x)))
        owner = system.state_owner(k)
        a = next(sl[0] for blk, sl in zip(system.blocks, system.state_slices) if blk.name == owner and sl)
        super().__init__(f"block '{owner}', t = {t:.6g} s: state {k - a} reached {x[k]:.3g}, beyond "
                         f"simulation.diverge_limit = {limit:g}: the run diverges (an unstable loop, or a "
                         f"step too large for the solver)")
        self.block, self.time = owner, t


def _diagnose(system, ctx, integ, t, x, h, k1, x_next):
    """The state went non-finite over [t, t+h]: raise NonFinite naming the block, port and
    time of the first non-finite output or derivative, found by redoing the step with
    every stage checked (the output at a stage, e.g. t + h/2, may be the culprit)."""
    none = [False] * len(system.groups)

    def checked(tt, xx):
        try:
            return system.major_checked(tt, xx, ctx.states, ctx.held, none, none, [], -1)
        except NonFinite as exc:
            exc.time = tt
            raise

    checked(t, x)
    nfev = integ.nfev
    try:
        integ.step(checked, t, x, h, k1)
    finally:
        integ.nfev = nfev
    bad = int(np.flatnonzero(~np.isfinite(x_next))[0])
    raise NonFinite(system.state_owner(bad), "state", None)


def _first_nonfinite(system: CompiledSystem, solver: str, seed: int, n_found: int) -> NonFinite | None:
    """Outputs that feed no state are checked every CHECK_EVERY steps (a check costs);
    when one is found non-finite at step ``n_found``, the run is replayed from the start
    in a fresh context (same seed, so the same values) with every step checked, logged
    or not, up to that step: the NonFinite of the first step where it appears."""
    h = system.step
    integ = FIXED_STEP[solver](system.position_mask)
    ctx = system.new_context(seed)
    f = lambda t, x: system.deriv(t, x, ctx.states, ctx.held)  # noqa: E731
    every_group = [True] * len(system.groups)
    x = ctx.x
    for n in range(n_found + 1):
        t = n * h
        uh = sample_hits(system, n)
        try:
            k1 = system.major_checked(t, x, ctx.states, ctx.held, every_group if n == 0 else uh, uh, [], -1)
        except NonFinite as exc:
            exc.time = t
            return exc
        x = integ.step(f, t, x, h, k1)
        ctx.x, ctx.t = x, t + h
    return None


def _nan_message(exc: NonFinite, t: float) -> str:
    what = "a state" if exc.port in ("state", "derivative") else f"output '{exc.port}'"
    return (f"block '{exc.block}', t = {t:.6g} s: {what} became NaN or infinite "
            f"(check its inputs and parameters)")


def _blow_up_message(system: CompiledSystem, solver: str, why: str, t: float, x: np.ndarray) -> str:
    """An adaptive solver that gave up (its step shrank to nothing): the largest state
    where it last evaluated, named by block and index within the block's states."""
    k = int(np.argmax(np.abs(np.nan_to_num(np.asarray(x, float), nan=np.inf))))
    block = system.state_owner(k)
    start = next((sl[0] for sl in system.state_slices if sl is not None and sl[0] <= k < sl[1]), k)
    return (f"block '{block}', t = {t:.6g} s: {solver} failed: {why} "
            f"(state {k - start} of '{block}' reached {float(x[k]):.3g}; it grows without bound?)")


def _block_evaluations(system: CompiledSystem, majors: int, minor_calls: int) -> int:
    """Block output evaluations made: continuous-rate blocks at every major step, sampled
    ones at their hits (and at the first step), the constant group once, plus the blocks
    of every integrator stage."""
    sampled = 0
    for g in system.groups:
        last = majors - 1
        if g.period_steps == 0:
            hits = 1
        else:
            hits = (last - g.offset_steps) // g.period_steps + 1 if last >= g.offset_steps else 0
            hits += 1 if g.offset_steps > 0 else 0          # the first step evaluates every group
        sampled += hits * len(g.blocks)
    continuous = len(system.blocks) - sum(len(g.blocks) for g in system.groups)
    return majors * continuous + sampled + minor_calls * len(system.minor_blocks)


def _run_adaptive(system: CompiledSystem, duration: float, solver: str, seed: int, settings) -> Result:
    from scipy.integrate import solve_ivp
    if _sampled(system):
        names = ", ".join(b for g in _sampled(system) for b in g.blocks)
        raise GaitflowError(f"solver {solver} is for continuous-only diagrams; sampled blocks: {names}",
                            hint="use a fixed-step solver (rk4, euler, semi_implicit_euler)")
    ctx = system.new_context(seed)
    held = [False] * len(system.groups)   # only the constant group: evaluated once, then held
    system.major(0.0, ctx.x, ctx.states, ctx.held, [True] * len(system.groups), held, [], -1)
    h = system.step * settings["log_every"]
    t_eval = np.arange(int(round(duration / h)) + 1) * h
    t_eval = t_eval[t_eval <= duration + 1e-12]
    counter = [0]
    first_bad: list[NonFinite] = []   # the earliest non-finite output or derivative the solver met
    last = [0.0, ctx.x]               # where the solver last evaluated: what blew up, if it fails

    def f(t, x):
        counter[0] += 1
        last[:] = [t, x]
        dx = system.deriv(t, x, ctx.states, ctx.held)
        # the solver may first probe far past the trouble, then close in on it: keep the earliest
        if not math.isfinite(dx.sum()) and (not first_bad or t < first_bad[0].time):
            try:
                system.major_checked(t, x, ctx.states, ctx.held, held, held, [], -1)
            except NonFinite as exc:
                exc.time = t
                first_bad[:] = [exc]
        return dx

    status, message = "ok", ""
    tracker = EventTracker(system, ctx) if system.event_blocks else None
    if system.n_x:
        rtol, atol = system.diagram.settings.rtol, system.diagram.settings.atol
        t0, x0, t_end = 0.0, ctx.x, float(t_eval[-1])
        ts, ys = [], []
        ivp_events = tracker.ivp_events() if tracker is not None else None
        for _ in range(1_000_000):
            pending = t_eval[(t_eval >= t0) & (t_eval <= t_end)]
            if ts:
                pending = pending[pending > ts[-1][-1]] if len(ts[-1]) else pending
            sol = solve_ivp(f, (t0, t_end), x0, method=solver, t_eval=pending, rtol=rtol, atol=atol,
                            events=ivp_events)
            ts.append(sol.t)
            ys.append(sol.y.T)
            if not sol.success:   # a run failure, with what was computed up to it
                status = "failed"
                message = (_nan_message(first_bad[0], first_bad[0].time) if first_bad
                           else _blow_up_message(system, solver, sol.message, *last))
                break
            if sol.status != 1:      # reached t_end
                break
            # the earliest event that fired: act there, then restart
            k = min((i for i, te in enumerate(sol.t_events) if len(te)), key=lambda i: sol.t_events[i][0])
            t0 = float(sol.t_events[k][0])
            j, e = ivp_events[k].which
            crossing = tracker.values(t0, sol.y_events[k][0])[j][0][e]
            direction = ivp_events[k].direction or (1 if crossing >= 0 else -1)
            x0 = tracker.act(t0, np.array(sol.y_events[k][0], float), [(j, e, int(direction))])
        reached = np.concatenate(ts) if ts else np.zeros(0)
        xs = np.concatenate(ys) if ys else np.zeros((0, system.n_x))
        t_eval = t_eval[:len(reached)]   # the points reached
    else:
        xs = np.zeros((len(t_eval), 0))
    limit = system.diagram.settings.diverge_limit
    big = np.flatnonzero(np.abs(xs).max(axis=1) > limit) if xs.size else np.zeros(0, int)
    if big.size and status == "ok":   # the first point past the limit: the run ends there
        status, message = "diverged", str(Diverged(system, xs[big[0]], limit, float(t_eval[big[0]])))
        t_eval, xs = t_eval[:big[0] + 1], xs[:big[0] + 1]
    log = SignalLog(system, len(t_eval))
    rows = len(t_eval)
    try:
        for r, (t, x) in enumerate(zip(t_eval, xs)):
            system.major_checked(float(t), x, ctx.states, ctx.held, held, held, log.add, r)
    except NonFinite as exc:
        if status == "ok":
            status, message = "failed", _nan_message(exc, float(t))
        rows = r   # the rows filled before the NaN
    t_eval = t_eval[:rows]
    signals = log.signals(rows)
    return Result(system.diagram, t_eval, signals, settings, 0.0, max(len(t_eval) - 1, 0), counter[0] + len(t_eval),
                  status, message, block_evaluations=len(t_eval) * len(system.blocks) + counter[0] * len(system.minor_blocks),
                  events=ctx.events, zero_crossings=[] if tracker is None else tracker.log)


__all__ = ["simulate", "Result", "Context", "Stepper"]
