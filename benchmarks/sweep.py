"""Sweep throughput: runs per second of a 40-point sweep with 1 and 2 workers.

    python benchmarks/sweep.py                    # Dask's local cluster and the process pool, 3 repeats
    python benchmarks/sweep.py --backend dask --repeats 5
    python benchmarks/sweep.py --quick            # 1 repeat, shorter runs

The sweep: the dog of diagrams/dog_walk.yaml, friction (8 values) x speed (5 values),
each run --duration simulated seconds (default 2 s, about half a second of wall time
a run here). Workers are started and warm (gaitflow imported in each) before the clock
starts, so ``runs/s`` is the sweep's throughput, not the cluster's start-up, which is
printed beside it. The 1- and 2-worker measurements alternate (1, 2, 1, 2, ...) so that
other load on the machine falls on both alike; the figures are medians. The tables of
all repeats are checked to be the same (same seeds, same metrics).

Goal from the issue: the speed-up from 1 to 2 workers at least 1.7x on this 2-core
machine. Exit status 1 when it is not met (or the tables differ).

The machine is shared: before each measurement the script samples how busy the cores
are with nothing of its own running ("background", in cores, from /proc/stat) and
waits (up to --quiet-wait seconds) for it to fall under 0.3 cores. With one core taken
by others, two workers cannot be twice as fast as one; the background is printed
beside every figure so that a low speed-up can be told from a busy machine.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from machine import background, busy_seconds, wait_quiet

from gaitflow.sweeps import load_experiment, run_sweep
from gaitflow.sweeps.backends import have_dask

ROOT = Path(__file__).resolve().parents[1]
GOAL = 1.7
POINTS = 40


def experiment(folder: Path, duration: float) -> Path:
    path = folder / "bench_sweep.yaml"
    path.write_text(textwrap.dedent(f"""
        name: bench_sweep
        base: {ROOT / 'diagrams' / 'dog_walk.yaml'}
        duration: {duration}
        set:
          friction: {{kind: uniform, mu: "${{mu}}"}}
          command.speed: [[0.0, "${{speed}}"]]
        axes:
          mu: {{range: [0.2, 1.0], num: 8}}
          speed: [0.4, 0.6, 0.8, 1.0, 1.2]
        metrics: [fell, jams, min_body_clearance_m]
        timeout_s: 120
    """).lstrip())
    return path


def measure(path: Path, backend: str, workers: int, out: Path) -> tuple[float, float, list, float]:
    """Throughput (runs/s), start-up (s), the table, and the cores others used meanwhile
    (the machine's busy time less this process tree's, over the wall time)."""
    import psutil
    exp = load_experiment(path, check=False)
    assert len(exp.runs()) == POINTS
    me = psutil.Process()
    ours: dict[int, float] = {}

    def tally(row, engine):
        for p in me.children(recursive=True):
            try:
                t = p.cpu_times()
                ours[p.pid] = t.user + t.system
            except psutil.Error:
                pass

    t_self0, busy0, wall0 = sum(me.cpu_times()[:2]), busy_seconds(), time.perf_counter()
    report = run_sweep(exp, out, backend=backend, workers=workers, progress=False, on_row=tally)
    others = (busy_seconds() - busy0) - (sum(me.cpu_times()[:2]) - t_self0) - sum(ours.values())
    others_cores = max(0.0, others) / (time.perf_counter() - wall0)
    if report.counts.get("failed"):
        raise SystemExit(f"{backend}, {workers} workers: runs failed: "
                         + "; ".join(r["message"] for r in report.rows if r["status"] == "failed"))
    rows = [(r["point_id"], r["seed"], r["fell"], r["jams"], r["min_body_clearance_m"], r["status"])
            for r in report.rows]
    return POINTS / report.compute_s, report.wall_time_s - report.compute_s, rows, others_cores


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--backend", choices=("dask", "processes", "both"), default="both")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run")
    ap.add_argument("--quick", action="store_true", help="1 repeat, 0.5 s runs")
    ap.add_argument("--quiet-wait", type=float, default=30.0, metavar="S",
                    help="wait up to S seconds for the other load on the machine to settle (0: do not)")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeats, args.duration = 1, 0.5
    backends = ["dask", "processes"] if args.backend == "both" else [args.backend]
    if "dask" in backends and not have_dask():
        print("dask is not installed: measuring the process pool only", file=sys.stderr)
        backends = [b for b in backends if b != "dask"]
    print(f"{POINTS}-point sweep of dog_walk, {args.duration:g} s simulated per run, {args.repeats} repeat(s), "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    ok = same = True
    reference = None
    backgrounds: list[float] = []
    durings: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        path = experiment(Path(tmp), args.duration)
        for backend in backends:
            rps = {1: [], 2: []}
            startup = {1: [], 2: []}
            for i in range(args.repeats):
                for workers in (1, 2):
                    bg = wait_quiet(args.quiet_wait) if args.quiet_wait > 0 else background()
                    backgrounds.append(bg)
                    r, s, rows, during = measure(path, backend, workers, Path(tmp) / f"{backend}-{workers}-{i}")
                    durings.append(during)
                    rps[workers].append(r)
                    startup[workers].append(s)
                    if reference is None:
                        reference = rows
                    elif rows != reference:
                        print(f"  the table of {backend}, {workers} worker(s), repeat {i + 1} differs", file=sys.stderr)
                        same = False
                    print(f"  {backend:9s} {workers} worker(s), repeat {i + 1}: {r:6.2f} runs/s "
                          f"(start-up {s:4.1f} s; others' load {bg:.2f} cores before, {during:.2f} during)",
                          flush=True)
            m1, m2 = statistics.median(rps[1]), statistics.median(rps[2])
            speedup = m2 / m1
            met = speedup >= GOAL
            ok &= met
            print(f"{backend}: 1 worker {m1:.2f} runs/s, 2 workers {m2:.2f} runs/s (medians; min {min(rps[1]):.2f} / "
                  f"{min(rps[2]):.2f}); speed-up {speedup:.2f}x (goal >= {GOAL}x: {'met' if met else 'NOT met'}); "
                  f"start-up {statistics.median(startup[1]):.1f} s / {statistics.median(startup[2]):.1f} s")
    print("identical tables across backends, worker counts and repeats: " + ("yes" if same else "NO"))
    bg = statistics.median(durings) if durings else float("nan")
    print(f"others' load during the measurements: median {bg:.2f} cores, max {max(durings or [0]):.2f}"
          + ("  (a busy machine: read the speed-ups with care)" if bg > 0.3 else ""))
    return 0 if ok and same else 1


if __name__ == "__main__":
    raise SystemExit(main())
