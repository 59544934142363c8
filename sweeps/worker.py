"""Running one point: in this process (:func:`execute_task`), or in a child process that a
watchdog stops when it overruns its time (:class:`Runner`, :func:`run_task`).

A task is a plain JSON mapping (diagram path, changes, duration, seed, metrics); its
reply is one too (status, message, failure, metrics, wall time, worker). A worker reads
each base diagram once per sweep and logs only the signals the metrics read
(:func:`simulate_for_metrics`): the metrics are the full run's, bit for bit. The child is a
long-lived ``python -m gaitflow.sweeps.child`` that imports gaitflow once and
then reads tasks from its standard input, one JSON line each, and answers on a
private copy of its standard output. A run that overruns is stopped by killing the
child (a fresh one is started for the next task); a child that dies mid-run is
reported with its exit signal and the tail of its standard error.

:func:`run_task` is what a Dask worker executes: it keeps a child per worker thread
in a small pool of the worker process, so that Dask's own worker stays responsive
(heartbeats) while a run is stopped, and so that a hung run never hangs a worker.
"""
from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Mapping
from pathlib import Path
from typing import Any

FAULTS = ("error", "timeout", "worker_died")   # failures that are retried (not a run's own outcome)
STARTUP_TIMEOUT_S = 180.0
MAX_RUNS_PER_CHILD = 500
CHILD_MODULE = "gaitflow.sweeps.child"


# ---- one run, here ------------------------------------------------------------------------
def build_diagram(task: dict):
    """The point's diagram: the base, modified by the task's spec and changes."""
    from gaitflow.blocks.framework.errors import DiagramError, GaitflowError
    from gaitflow.diagrams.model.loader import build_from_spec, find_diagram, merge_specs
    from gaitflow.diagrams.model.yamlio import MDict
    spec = task.get("spec")
    if not spec:   # as load_diagram does it
        path = str(find_diagram(task["diagram"]))
        try:
            base = _base_spec(path, task.get("sweep"))
        except GaitflowError as exc:
            raise DiagramError([exc]) from None
        return build_from_spec(base, path, task["overrides"], task["duration"])
    base = _base_spec(task["diagram"], task.get("sweep"))
    child = spec if isinstance(spec, MDict) else _to_m(spec)
    child.base_dir = base.base_dir   # subsystem paths of the base stay relative to it
    return build_from_spec(merge_specs(base, child), task["diagram"], task["overrides"], task["duration"])


_SPECS: dict[tuple[str, str], object] = {}   # (diagram file, sweep) -> its spec, parsed once per sweep


def _base_spec(path: str, sweep: str | None):
    """The base diagram's spec (``extends`` merged), read once per sweep and process: the
    runs of a sweep get copies (a file edited while another sweep runs is read afresh)."""
    import copy

    from gaitflow.diagrams.model.loader import read_spec
    key = (path, sweep or "")
    spec = _SPECS.get(key) if sweep else None
    if spec is None:
        spec = read_spec(path)
        if sweep:
            if len(_SPECS) >= 32:
                _SPECS.pop(next(iter(_SPECS)))
            _SPECS[key] = spec
    return copy.deepcopy(spec) if sweep else spec


def _to_m(value):
    from gaitflow.diagrams.model.yamlio import MDict, MList
    if isinstance(value, dict):
        out = MDict()
        for k, v in value.items():
            out[k] = _to_m(v)
        return out
    if isinstance(value, list):
        return MList([_to_m(v) for v in value])
    return value


def lookup_metric(summary: dict, path: str) -> tuple[bool, Any]:
    """``lp_residual.mean`` in summary["metrics"] (``summary.steps`` for the summary's own
    keys); lists are indexed by number. Returns (found, value)."""
    node: Any = summary
    parts = path.split(".")
    if parts[0] == "summary":
        parts = parts[1:]
    else:
        node = summary.get("metrics", {})
        if path in node:
            return True, node[path]
    for part in parts:
        if node is None:   # the metric is there, without a value (e.g. no steady window)
            return True, None
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
            node = node[int(part)]
        else:
            return False, None
    return True, node


def execute_task(task: dict, inline: bool = False) -> dict:
    """Build, simulate, collect the metrics; never raises (a failure is a reply)."""
    t0, cpu0 = time.perf_counter(), time.process_time()
    try:
        _fault(task, inline)
        from gaitflow.solvers.metrics import check_metrics
        diagram = build_diagram(task)
        check_metrics(diagram)
        c0 = time.process_time()
        result = simulate_for_metrics(diagram, task)
        sim_cpu = time.process_time() - c0
        summary = result.summary()
        metrics, missing = {}, []
        for alias, path in task["metrics"].items():
            found, value = lookup_metric(summary, path)
            metrics[alias] = value
            if not found:
                missing.append(alias)
        return {"status": result.status, "message": result.message,
                "failure": "simulation" if result.status == "failed" else "",
                "metrics": metrics, "missing": missing, "seed": summary["settings"]["seed"],
                "wall_time_s": time.perf_counter() - t0, "sim_wall_time_s": result.wall_time_s,
                "sim_cpu_s": sim_cpu, "task_cpu_s": time.process_time() - cpu0, "logged": len(result.signals),
                "available": sorted(summary.get("metrics", {})), "summary_metrics": summary.get("metrics", {})}
    except Exception as exc:   # a point's diagram that does not build, a block that raises, ...
        from gaitflow.blocks.framework.errors import GaitflowError
        if isinstance(exc, GaitflowError):
            message = exc.format().removeprefix("error: ")
        else:
            frame = traceback.extract_tb(exc.__traceback__)[-1:]
            where = f" ({Path(frame[0].filename).name}:{frame[0].lineno})" if frame else ""
            message = f"{type(exc).__name__}: {exc}{where}"
        return failure_reply("error", message, time.perf_counter() - t0)


# ---- logging only what the metrics read ----------------------------------------------------
_READS: dict[str, frozenset | None] = {}   # diagram structure -> the logged signals its metrics read


class _Reads(Mapping):
    """A run's signals that note which names the metrics ask for (``in``, ``[]``, ``get``);
    asking for all of them (iterating, ``len``) notes every one."""

    def __init__(self, signals: dict, names: list[str]):
        self.signals, self.names, self.read = signals, names, set()

    def __getitem__(self, key):
        self.read.add(key)
        return self.signals[key]

    def __contains__(self, key):
        self.read.add(key)
        return key in self.signals

    def __iter__(self):
        self.read.update(self.names)
        return iter(self.signals)

    def __len__(self):
        self.read.update(self.names)
        return len(self.signals)


def simulate_for_metrics(diagram, task: dict):
    """Run a point logging only the signals the diagram's metrics read, and compute them.

    The first run of a diagram's structure in this process logs everything and notes what
    its metrics read; later runs log only that. A later run whose metrics ask for a signal
    left out (a branch the first run did not take) is run again with everything logged,
    and what is noted grows: the metrics are always those of the full run (the log does
    not change the simulation), bit for bit."""
    from gaitflow.solvers.metrics import compute_metrics
    from gaitflow.solvers.simulate import simulate
    seed = task["seed"]
    reduce = task.get("log_metrics_only", True) and not any(
        str(p).startswith("summary.signals") for p in task["metrics"].values())
    full = list(diagram.log)
    names = [str(ep) for ep in full]
    key = json.dumps([task["diagram"], task.get("spec"), names, plain_metrics(diagram)], sort_keys=True, default=str)
    reads = _READS.get(key) if reduce else None
    if reads is not None:
        diagram.log = [ep for ep in full if str(ep) in reads]
    wanted, diagram.metrics = diagram.metrics, []
    try:
        result = simulate(diagram, seed=seed, progress=False)
    finally:
        diagram.metrics, diagram.log = wanted, full
    probe = _Reads(result.signals, names)
    result.signals = probe
    try:
        result.metrics = compute_metrics(result)
    finally:
        result.signals = probe.signals
    noted = frozenset(n for n in names if n in probe.read)
    if reads is not None and not noted <= reads:   # asked for a signal left out: again, whole
        _READS[key] = reads | noted
        return simulate_for_metrics(diagram, {**task, "log_metrics_only": False})
    if reduce:
        _READS[key] = noted | (reads or frozenset())
    return result


def plain_metrics(diagram) -> list:
    from gaitflow.blocks.framework.values import plain
    return plain(list(diagram.metrics))


def failure_reply(failure: str, message: str, wall: float | None = None) -> dict:
    return {"status": "failed", "failure": failure, "message": message, "metrics": {}, "missing": [],
            "wall_time_s": wall}


def _fault(task: dict, inline: bool) -> None:
    """Injected faults, for the tests of fault handling: raise, hang, die, sleep:S.
    A fault applies to the first attempt only, unless it ends with '!'."""
    fault = task.get("fault")
    if not fault:
        return
    always = fault.endswith("!")
    fault = fault.rstrip("!")
    if task.get("attempt", 1) > 1 and not always:
        return
    if fault == "raise":
        raise RuntimeError("injected fault")
    if fault == "die":
        if inline:
            raise RuntimeError("injected fault: the worker would have died")
        os.kill(os.getpid(), signal.SIGKILL)
    if fault == "hang":
        while True:
            time.sleep(0.05)
    if fault.startswith("sleep:"):
        time.sleep(float(fault.split(":", 1)[1]))


# ---- one run, in a child process -------------------------------------------------------------
def _signal_name(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


class Runner:
    """A child process that runs tasks one at a time, stopped when a task overruns."""

    def __init__(self, startup_timeout: float = STARTUP_TIMEOUT_S, max_runs: int = MAX_RUNS_PER_CHILD):
        self.startup_timeout = startup_timeout
        self.max_runs = max_runs
        self.proc: subprocess.Popen | None = None
        self.runs = 0
        self.closed = False
        self._stderr = None
        self._buf = b""
        self._host = socket.gethostname()

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def start(self) -> None:
        """Start the child and wait until it has imported gaitflow (not counted in any
        run's time)."""
        if self.proc is not None and self.proc.poll() is None:
            return
        self._stderr = tempfile.TemporaryFile()
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        # its own session: a Ctrl-C at the terminal goes to the sweep, which stops the children
        self.proc = subprocess.Popen([sys.executable, "-m", CHILD_MODULE], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self._stderr, bufsize=0, env=env,
                                     start_new_session=True)
        self.runs, self._buf = 0, b""
        line = self._read_line(time.monotonic() + self.startup_timeout)
        if not isinstance(line, dict) or "ready" not in line:
            tail = self._tail()
            self.kill()
            raise RuntimeError(f"the worker process did not start ({line!r}){': ' + tail if tail else ''}")

    def run(self, task: dict, timeout: float) -> dict:
        t0 = time.perf_counter()
        if self.closed:
            return failure_reply("worker_died", "the sweep was stopped", 0.0)
        try:
            self.start()
        except (OSError, RuntimeError) as exc:
            return failure_reply("worker_died", str(exc), time.perf_counter() - t0)
        data = (json.dumps(task) + "\n").encode()
        try:
            self.proc.stdin.write(data)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):   # died while idle: not this task's fault, start again
            self.kill()
            try:
                self.start()
                self.proc.stdin.write(data)
                self.proc.stdin.flush()
            except (OSError, RuntimeError) as exc:
                return failure_reply("worker_died", f"cannot start a worker process: {exc}", time.perf_counter() - t0)
        pid = self.proc.pid
        t_sent = time.perf_counter()
        reply = self._read_line(time.monotonic() + timeout)
        if reply == "timeout":
            self.kill()
            return {**failure_reply("timeout", f"timed out after {timeout:g} s (the run was stopped)",
                                    time.perf_counter() - t_sent), "worker": f"{self._host}:{pid}"}
        if not isinstance(reply, dict):
            code = self._wait()
            tail = self._tail()
            self.kill()
            if self.closed:
                return failure_reply("worker_died", "the sweep was stopped", time.perf_counter() - t_sent)
            msg = f"the worker process died ({_signal_name(code)})" if code is not None else "the worker process died"
            return {**failure_reply("worker_died", msg + (f": {tail}" if tail else ""), time.perf_counter() - t_sent),
                    "worker": f"{self._host}:{pid}"}
        reply["worker"] = f"{self._host}:{pid}"
        self.runs += 1
        if self.runs >= self.max_runs:   # a fresh interpreter now and then: nothing accumulates
            self.close()
            self.closed = False
        return reply

    def _read_line(self, deadline: float):
        """The next JSON line from the child; "timeout" past the deadline; None at EOF."""
        fd = self.proc.stdout.fileno()
        while b"\n" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                return "timeout"
            ready, _, _ = select.select([fd], [], [], min(left, 1.0))
            if not ready:
                continue
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return None
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        try:
            return json.loads(line)
        except ValueError:
            return None

    def _wait(self) -> int | None:
        try:
            return self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            return None

    def _tail(self, n: int = 400) -> str:
        if self._stderr is None:
            return ""
        try:
            self._stderr.seek(0, os.SEEK_END)
            size = self._stderr.tell()
            self._stderr.seek(max(0, size - n))
            text = self._stderr.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""
        lines = [ln for ln in text.strip().splitlines() if ln.strip()]
        return " | ".join(lines[-3:])

    def kill(self) -> None:
        proc, self.proc = self.proc, None
        if proc is not None:
            try:
                proc.kill()
            except OSError:
                pass
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
            for stream in (proc.stdin, proc.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def close(self) -> None:
        """Let the child finish (end of its input), then make sure it is gone."""
        self.closed = True
        proc = self.proc
        if proc is not None and proc.poll() is None:
            try:
                proc.stdin.close()
                proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()


# ---- what a Dask worker runs ----------------------------------------------------------------
_FREE: list[Runner] = []
_ALL: list[Runner] = []
_LOCK = threading.Lock()


def _acquire() -> Runner:
    with _LOCK:
        if _FREE:
            return _FREE.pop()
        runner = Runner()
        if not _ALL:
            import atexit
            atexit.register(_close_all)
        _ALL.append(runner)
        return runner


def _release(runner: Runner) -> None:
    with _LOCK:
        _FREE.append(runner)


def _close_all() -> None:
    for runner in list(_ALL):
        runner.close()


def run_task(task: dict, timeout: float) -> dict:
    """Run a task in a child of this (Dask worker) process; the reply names the worker."""
    runner = _acquire()
    try:
        reply = runner.run(task, timeout)
    finally:
        _release(runner)
    try:
        from distributed import get_worker
        reply["worker"] = f"{get_worker().address}/{reply.get('worker', '')}"
    except (ImportError, ValueError):
        pass
    return reply


def run_tasks(tasks: list[dict], timeout: float) -> list[dict]:
    """A batch of tasks, one after another, each with its own time limit (a Dask task)."""
    return [run_task(task, timeout) for task in tasks]


def warm_up() -> int:
    """Start one child in this process (so the first task does not pay for the import)."""
    runner = _acquire()
    try:
        runner.start()
        return runner.pid
    finally:
        _release(runner)
