"""The sweep driver: every run of an experiment, through a backend, into one table.

Faults (a run that raises, overruns its time limit, or loses its worker) are written
as failed rows with their message and retried ``retries`` times (once by default);
the other runs go on. A run's own outcome -- ok, stopped (a block ended it: the dog
fell), failed (NaN) -- is data and is not retried. Rows are written as runs finish;
``resume`` skips the runs already recorded in the output folder.
"""
from __future__ import annotations

import sys
import time
import uuid
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.solvers.output import clean_stale, sigterm_as_interrupt
from gaitflow.sweeps.backends import make_backend
from gaitflow.sweeps.experiment import Experiment, Run, load_experiment
from gaitflow.sweeps.table import ResultStore, count_status
from gaitflow.sweeps.worker import FAULTS, lookup_metric


@dataclass
class SweepReport:
    out_dir: Path
    table_path: Path
    rows: list[dict]
    executed: int                 # runs done now (attempts, retries included)
    skipped: int                  # runs found done in the folder (--resume)
    backend: str
    workers: int
    wall_time_s: float
    compute_s: float = 0.0        # from the workers being ready to the last row (no start-up)
    interrupted: bool = False
    warnings: list[str] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        return count_status(self.rows)


def columns(exp: Experiment) -> list[str]:
    return (["point_id", "variant"] + [a.name for a in exp.axes] + ["seed"] + list(exp.metrics)
            + ["status", "failure", "message", "attempts", "wall_time_s", "worker", "run_key"])


def manifest(exp: Experiment, backend: str, workers: int) -> dict:
    return {
        "experiment": exp.name, "source": str(exp.source), "description": exp.description,
        "columns": columns(exp),
        "axes": [{"name": a.name, "kind": "cases" if a.is_cases else "values", "values": a.values} for a in exp.axes],
        "variants": [v.name for v in exp.variants],
        "metrics": dict(exp.metrics), "seeds": exp.seeds, "combine": exp.combine,
        "runs_total": len(exp.runs()), "plots": exp.plots, "timeout_s": exp.timeout_s, "retries": exp.retries,
        "backend": backend, "workers": workers,
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


def make_row(run: Run, reply: dict, attempt: int, previous: str = "") -> dict:
    row = {"point_id": run.point_id, "variant": run.variant, **run.values,
           "seed": reply.get("seed", run.seed) if reply.get("seed") is not None else run.seed}
    metrics = reply.get("metrics") or {}
    row.update({alias: metrics.get(alias) for alias in run.task["metrics"]})
    message = reply.get("message") or ""
    if previous:
        message = f"attempt {attempt - 1}: {previous}" + (f"; attempt {attempt}: {message}" if message else "")
    row.update(status=reply.get("status", "failed"), failure=reply.get("failure", ""), message=message,
               attempts=attempt, wall_time_s=reply.get("wall_time_s"), worker=reply.get("worker", ""),
               run_key=run.key)
    if reply.get("summary_metrics") is not None:
        row["_metrics"] = reply["summary_metrics"]
    for key in ("sim_cpu_s", "task_cpu_s"):   # the journal's, for the overhead of a sweep beyond its runs
        if reply.get(key) is not None:
            row[f"_{key}"] = reply[key]
    return row


def _refill(row: dict, run: Run, exp: Experiment) -> dict:
    """A recorded row, renumbered for this experiment, with metrics added since filled in
    from the journal's copy of the run's summary metrics."""
    row = dict(row)
    row.update(point_id=run.point_id, variant=run.variant, **run.values)
    for alias, path in exp.metrics.items():
        if alias not in row and isinstance(row.get("_metrics"), dict):
            row[alias] = lookup_metric({"metrics": row["_metrics"]}, path)[1]
    return row


def _is_final(row: dict, max_attempts: int) -> bool:
    return row.get("failure") not in FAULTS or int(row.get("attempts") or 1) >= max_attempts


def run_sweep(experiment: Experiment | str | Path, out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, backend: str = "auto", resume: bool = False,
              rerun_failed: bool = False, timeout: float | None = None, fmt: str = "auto",
              progress: bool | None = None, on_row: Callable[[dict, object], None] | None = None,
              inject_faults: dict[int, str] | None = None) -> SweepReport:
    """Run every point of an experiment; returns the rows (sorted by point_id).

    ``on_row(row, backend)`` is called after each finished attempt (tests use it to
    kill a worker mid-sweep); ``inject_faults`` maps point ids to ``raise``, ``hang``,
    ``die`` or ``sleep:S`` (first attempt only; ``!`` appended: every attempt)."""
    exp = experiment if isinstance(experiment, Experiment) else load_experiment(experiment)
    timeout = float(timeout if timeout is not None else exp.timeout_s)
    if timeout <= 0:
        raise GaitflowError(f"--timeout must be positive, got {timeout:g}", Loc("<command line>"))
    out = Path(out_dir)
    clean_stale(out)   # temporary files of a sweep that was killed (the journal has its rows)
    max_attempts = 1 + exp.retries
    runs = exp.runs()
    engine = make_backend(backend, workers, timeout, scheduler)
    store = ResultStore(out, columns(exp), fmt, manifest(exp, engine.name, 0), resume)
    warnings: list[str] = []
    todo: deque = deque()
    by_key = {r.key: r for r in runs}
    skipped = 0
    sweep = uuid.uuid4().hex   # the workers read each base diagram once per sweep
    for run in runs:
        old = store.recorded.get(run.key)
        if old is not None and _is_final(old, max_attempts) and not (rerun_failed and old.get("status") == "failed"):
            store.keep(_refill(old, run, exp))
            skipped += 1
            continue
        task = {**run.task, "sweep": sweep}
        if old is not None and old.get("failure") in FAULTS and not rerun_failed:
            task["attempt"] = int(old.get("attempts") or 1) + 1   # an interrupted retry goes on
            task["previous"] = old.get("message", "")
        if inject_faults and run.point_id in inject_faults:
            task["fault"] = inject_faults[run.point_id]
        todo.append(task)
    stale = [k for k in store.recorded if k not in by_key]
    if stale:
        warnings.append(f"{len(stale)} recorded run(s) in {out} are not runs of this experiment (was it changed?); "
                        "they are left out of the table (runs.jsonl still has them)")
    t0 = time.perf_counter()
    executed = 0
    interrupted = False
    status = "error"
    bar = None
    compute_s = 0.0
    restore = sigterm_as_interrupt()   # a batch system ending the job: the table is written, the workers stopped
    try:
        if todo:
            engine.start()
        store.open()
        if not (out / "experiment.yaml").exists() or not resume:
            from gaitflow.solvers.files import atomic_write
            atomic_write(out / "experiment.yaml", lambda fh: fh.write(exp.text))
        store.manifest["workers"] = engine.workers
        store.write(status="running")
        bar = _bar(len(runs), skipped, progress)
        t_ready = time.perf_counter()
        if hasattr(engine, "plan"):
            engine.plan(len(todo))
        window = max(2, 2 * engine.workers) * engine.chunk
        in_flight = 0
        missing_warned = False
        while todo or in_flight:
            while todo and in_flight + min(engine.chunk, len(todo)) <= window:   # whole batches
                for _ in range(min(engine.chunk, len(todo))):
                    engine.submit(todo.popleft())
                    in_flight += 1
            got = engine.next_result(timeout=0.25)
            if got is None:
                continue
            task, reply = got
            in_flight -= 1
            executed += 1
            run = by_key[task["run_key"]]
            row = make_row(run, reply, task["attempt"], task.get("previous", ""))
            retry = reply.get("failure") in FAULTS and task["attempt"] < max_attempts
            store.add(row)
            if retry:
                todo.appendleft({**task, "attempt": task["attempt"] + 1, "previous": row["message"]})
            elif bar is not None:
                bar.update(1)
            if reply.get("missing") and not missing_warned and reply.get("status") != "failed":
                missing_warned = True
                for alias in reply["missing"]:
                    loc = exp.metric_locs.get(alias)
                    have = ", ".join(reply.get("available", [])[:12])
                    warnings.append(f"{loc}: warning: metric {alias!r} ({exp.metrics[alias]}) is not in the "
                                    f"run's summary (its metrics: {have})")
            if on_row is not None:
                on_row(row, engine)
        status = "complete"
        compute_s = time.perf_counter() - t_ready
    except KeyboardInterrupt:
        interrupted, status = True, "interrupted"
    finally:
        restore()
        if bar is not None:
            bar.close()
        engine.close(abort=status != "complete")
        if store.is_open:
            store.close(status=status, finished=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                        wall_time_s=time.perf_counter() - t0)
    rows = store.sorted_rows()
    report = SweepReport(out, store.table_path, rows, executed, skipped, engine.name, engine.workers,
                         time.perf_counter() - t0, compute_s, interrupted, warnings)
    return report


def _bar(total: int, done: int, enabled: bool | None):
    if enabled is False:
        return None
    try:
        from tqdm import tqdm
    except ImportError:   # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, initial=done, unit="run", leave=False, file=sys.stderr,
                disable=None if enabled is None else not enabled)


__all__ = ["run_sweep", "SweepReport", "columns", "make_row"]
