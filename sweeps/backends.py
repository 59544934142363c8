"""Where the runs of a sweep execute: here, in a pool of worker processes, or on Dask.

Every backend takes tasks (:meth:`submit`) and hands back ``(task, reply)`` pairs as
runs finish (:meth:`next_result`); the driver in :mod:`.run` does the retries and the
writing, the same for all.

- ``inline``: one run after another in this process; no time limit (nothing to stop a
  hung run with). The reference for tests, and for a debugger.
- ``processes``: the standard library only -- N threads, each driving its own child
  process (:class:`~.worker.Runner`). Chosen over ``concurrent.futures``' process pool
  because that pool can neither stop a hung run nor survive a worker that dies (the
  whole pool breaks); here a watchdog kills the child and starts a fresh one.
- ``dask``: a Dask distributed cluster -- a ``LocalCluster`` of worker processes
  (one thread each) on 127.0.0.1, or an existing scheduler's. Each Dask worker runs
  its tasks in a child of its own (:func:`~.worker.run_task`), so that the time limit
  holds there too; a worker that dies shows as ``KilledWorker``, reported and retried
  (every point of its batch: a large sweep sends points in batches, :meth:`DaskBackend.plan`).
"""
from __future__ import annotations

import logging
import queue
import threading
import uuid

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.sweeps.worker import Runner, execute_task, failure_reply

# For the local cluster a sweep starts: a task whose worker dies is reported at once (and
# retried by the sweep), not silently re-run by the scheduler up to three times; and the
# monitors that feed a dashboard (there is none) tick slowly. Idle, that takes a Dask
# worker from 0.04 to about 0.01 of a core, and the scheduler from 0.06 to 0.015: on a
# 2-core machine that is CPU the runs get.
LOCAL_CLUSTER_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.work-stealing": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
}


MAX_CHUNK = 16


def have_dask() -> bool:
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


class InlineBackend:
    name = "inline"
    chunk = 1

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.workers = 1
        self._todo: list[dict] = []

    def start(self) -> None:
        pass

    def submit(self, task: dict) -> None:
        self._todo.append(task)

    def next_result(self, timeout: float):
        if not self._todo:
            return None
        task = self._todo.pop(0)
        return task, execute_task(task, inline=True)

    def close(self, abort: bool = False) -> None:
        self._todo.clear()


class ProcessBackend:
    name = "processes"
    chunk = 1   # a task a pipe write away: nothing to gain from batches

    def __init__(self, workers: int, timeout: float):
        self.workers = max(1, int(workers))
        self.timeout = timeout
        self._tasks: queue.Queue = queue.Queue()
        self._results: queue.Queue = queue.Queue()
        self.runners = [Runner() for _ in range(self.workers)]
        self._threads: list[threading.Thread] = []

    def start(self) -> None:
        """Start the children side by side and wait until each has imported gaitflow."""
        errors: list[Exception] = []

        def boot(r: Runner):
            try:
                r.start()
            except Exception as exc:   # reported below, in this thread
                errors.append(exc)

        boots = [threading.Thread(target=boot, args=(r,)) for r in self.runners]
        for t in boots:
            t.start()
        for t in boots:
            t.join()
        if errors:
            self.close(abort=True)
            raise GaitflowError(f"cannot start worker processes: {errors[0]}")
        for r in self.runners:
            t = threading.Thread(target=self._loop, args=(r,), daemon=True, name=f"sweep-worker-{r.pid}")
            t.start()
            self._threads.append(t)

    def _loop(self, runner: Runner) -> None:
        while True:
            task = self._tasks.get()
            if task is None:
                return
            try:
                reply = runner.run(task, self.timeout)
            except Exception as exc:   # never lose a task: it is a failed reply
                reply = failure_reply("worker_died", f"{type(exc).__name__}: {exc}")
            self._results.put((task, reply))

    def submit(self, task: dict) -> None:
        self._tasks.put(task)

    def next_result(self, timeout: float):
        try:
            return self._results.get(timeout=timeout)
        except queue.Empty:
            return None

    def pids(self) -> list[int]:
        return [r.pid for r in self.runners if r.pid is not None]

    def close(self, abort: bool = False) -> None:
        for _ in self._threads:
            self._tasks.put(None)
        for r in self.runners:
            if abort:
                r.closed = True
                r.kill()
        for t in self._threads:
            t.join(timeout=10)
        for r in self.runners:
            r.close()


class DaskBackend:
    name = "dask"

    def __init__(self, workers: int | None, timeout: float, scheduler: str | None = None):
        self.timeout = timeout
        self.scheduler = scheduler
        self.n_workers = workers
        self.cluster = None
        self.client = None
        self.workers = 1
        self.chunk = 1
        self._done: queue.Queue = queue.Queue()
        self._tasks: dict[str, list[dict]] = {}
        self._futures: dict[str, object] = {}
        self._pending: list[dict] = []
        self._replies: list[tuple[dict, dict]] = []

    def plan(self, runs: int) -> None:
        """Batch the runs: a Dask task costs the scheduler and the worker some 15 ms of CPU,
        so each task runs up to MAX_CHUNK points, keeping at least 8 tasks per worker so
        the last of them do not leave a worker idle (a small sweep: a point per task)."""
        self.chunk = max(1, min(MAX_CHUNK, runs // (8 * self.workers)))

    def start(self) -> None:
        import dask
        from distributed import Client, LocalCluster

        from gaitflow.sweeps.worker import warm_up
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="30s")
            except (OSError, TimeoutError) as exc:
                raise GaitflowError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}",
                                    Loc("<command line>"), hint="start one: dask scheduler; dask worker ADDRESS "
                                    "--nthreads 1") from None
        else:
            try:
                with dask.config.set(LOCAL_CLUSTER_CONFIG):
                    self.cluster = LocalCluster(n_workers=self.n_workers, threads_per_worker=1, processes=True,
                                                host="127.0.0.1", dashboard_address=None,
                                                silence_logs=logging.ERROR)
            except RuntimeError as exc:   # most often: a script without the __main__ guard
                raise GaitflowError(f"cannot start Dask's local cluster: {exc}", Loc("<command line>"),
                                    hint="a script that runs a sweep must do so under "
                                         "'if __name__ == \"__main__\":' (its workers are new processes "
                                         "that import it); or use backend='processes'") from None
            self.client = Client(self.cluster)
        try:
            self.client.wait_for_workers(1, timeout=120)
        except (TimeoutError, OSError) as exc:
            raise GaitflowError(f"the Dask cluster has no workers: {exc}", Loc("<command line>")) from None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.client.run(warm_up)   # every worker has its child ready before the clock starts

    def submit(self, task: dict) -> None:
        self._pending.append(task)
        if len(self._pending) >= self.chunk:
            self._flush()

    def _flush(self) -> None:
        from gaitflow.sweeps.worker import run_tasks
        tasks, self._pending = self._pending, []
        if not tasks:
            return
        first = tasks[0]
        more = f"+{len(tasks) - 1}" if len(tasks) > 1 else ""
        key = f"gaitflow-run-{first['point_id']}{more}-{first['run_key']}-a{first['attempt']}-{uuid.uuid4().hex[:8]}"
        self._tasks[key] = tasks
        fut = self.client.submit(run_tasks, tasks, self.timeout, key=key, pure=False, retries=0)
        self._futures[key] = fut
        fut.add_done_callback(self._done.put)

    def next_result(self, timeout: float):
        self._flush()   # a last, short batch
        if self._replies:
            return self._replies.pop(0)
        try:
            fut = self._done.get(timeout=timeout)
        except queue.Empty:
            return None
        tasks = self._tasks.pop(fut.key)
        self._futures.pop(fut.key, None)
        if fut.status == "finished":
            replies = fut.result()
        else:
            try:
                exc = fut.exception(timeout=10)
            except Exception as e:   # cancelled, lost
                exc = e
            name = type(exc).__name__
            failure = "worker_died" if name in ("KilledWorker", "CancelledError", "FutureCancelledError") else "error"
            reply = failure_reply(failure, f"{name}: {exc}" if name != "KilledWorker" else
                                  f"the worker died while running it ({exc})")
            replies = [dict(reply) for _ in tasks]
        fut.release()
        self._replies.extend(zip(tasks, replies))
        return self._replies.pop(0)

    def processing(self) -> dict[str, list[str]]:
        """Dask worker address -> keys of the tasks it is running (for tests and progress)."""
        return {w: list(keys) for w, keys in self.client.processing().items()}

    def close(self, abort: bool = False) -> None:
        self._pending.clear()
        if self.client is not None:
            try:
                if abort and self._futures:
                    self.client.cancel(list(self._futures.values()), force=True)
            except Exception:
                pass
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None


def make_backend(kind: str, workers: int | None, timeout: float, scheduler: str | None):
    if scheduler:
        if kind not in ("auto", "dask"):
            raise GaitflowError(f"--scheduler runs on Dask; --backend {kind} does not go with it", Loc("<command line>"))
        if not have_dask():
            raise GaitflowError("--scheduler needs Dask: pip install 'dask[distributed]' (or gaitflow[sweep])",
                                Loc("<command line>"))
        return DaskBackend(None, timeout, scheduler)
    if kind == "auto":
        kind = "dask" if have_dask() else "processes"
    if workers is not None and workers < 1:
        raise GaitflowError(f"--workers: at least 1, got {workers}", Loc("<command line>"))
    import os
    n = workers or os.cpu_count() or 1
    if kind == "dask":
        if not have_dask():
            raise GaitflowError("the dask backend needs Dask: pip install 'dask[distributed]'",
                                Loc("<command line>"), hint="or --backend processes (the standard library)")
        return DaskBackend(n, timeout)
    if kind == "processes":
        return ProcessBackend(n, timeout)
    if kind == "inline":
        return InlineBackend(timeout)
    raise GaitflowError(f"unknown backend {kind!r}", Loc("<command line>"), hint="auto, dask, processes or inline")
