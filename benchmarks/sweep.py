"""Sweep throughput and overhead: the 8 s walking dog over speed x friction x seed.

    python benchmarks/sweep.py                        # 200 runs, dask and the process pool, 3 repeats
    python benchmarks/sweep.py --runs 1000 --repeats 1 --backend dask   # the issue's 1,000 runs for real
    python benchmarks/sweep.py --quick                # 40 runs of 2 s, 1 repeat
    python benchmarks/sweep.py --runs 40 --duration 2 --workers 1,2 --quiet-wait 30   # the 1 -> 2 worker speed-up

The sweep: diagrams/dog_walk.yaml for --duration simulated seconds (8 by default), the
command's speed (10 values) x the ground's friction (10 values) x seeds, as many seeds as
make --runs points; 2 workers on the 2-core machine (--workers 1,2: both, alternating,
and the speed-up). The figures, medians of the repeats:

- runs/s from the workers being ready to the last row, and the total of the sweep
  (start-up included); its projection to 1,000 runs (labelled as such unless --runs is
  1,000): start-up + 1,000 / (runs/s);
- CPU per run, of the whole process tree (the driver, the Dask scheduler and workers, the
  children that run the points), counted from the first row to the last (start-up out);
- of it, the simulation's (each worker's own count, time.process_time around simulate and
  the metrics, in the journal), and the overhead: the rest of each task (building the
  point's diagram, collecting the metrics, the reply) and the driver's, the scheduler's
  and the Dask workers' CPU beside the children's;
- for comparison, the plain loop's CPU per run (load the diagram, simulate with the
  whole log, summary: a script that runs the points one after the other), and its
  simulation alone, on points spread over the sweep, in this process.

The table of every repeat is checked against those points run one at a time (every
metric to the bit) and against the other repeats. The machine's load
(cores busy with others, before and during) is printed beside every figure.

Goal (issue 16): 1,000 runs in under 2 minutes on this machine, the table identical to the
one-at-a-time runs. Exit status 1 when a table differs (the time goal is printed, not
enforced: the simulation's own speed is most of it).
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from machine import background, busy_seconds, load_line, wait_quiet

from gaitflow.sweeps import load_experiment, run_sweep
from gaitflow.sweeps.backends import have_dask

ROOT = Path(__file__).resolve().parents[1]
GOAL_S = 120.0
METRICS = ["fell", "jams", "slip_fraction", "mean_speed", "speed_error_pct", "min_body_clearance_m"]


def experiment(folder: Path, runs: int, duration: float) -> Path:
    seeds = max(1, math.ceil(runs / 100))
    path = folder / "bench_sweep.yaml"
    path.write_text(textwrap.dedent(f"""
        name: bench_sweep
        base: {ROOT / 'diagrams' / 'dog_walk.yaml'}
        duration: {duration}
        set:
          friction: {{kind: uniform, mu: "${{mu}}"}}
          command.speed: [[0.0, 0.3], [1.0, "${{speed}}"]]
        axes:
          speed: {{range: [0.3, 1.5], num: {min(10, runs)}}}
          mu: {{range: [0.2, 1.0], num: {max(1, min(10, runs // 10))}}}
        seeds: {{count: {seeds}}}
        metrics: {METRICS}
        timeout_s: 300
    """).lstrip())
    return path


def one_at_a_time(runs, n: int) -> tuple[float, float, list]:
    """Simulation CPU per run, the plain loop's CPU per run (means), and the metrics, of n
    runs spread over the sweep."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    from gaitflow.sweeps.worker import lookup_metric
    sim, loop, rows = [], [], []
    for run in runs:
        t = run.task
        c0 = time.process_time()
        diagram = load_diagram(t["diagram"], t["overrides"], t["duration"])
        c1 = time.process_time()
        summary = simulate(diagram, seed=t["seed"], progress=False).summary()
        c2 = time.process_time()
        sim.append(c2 - c1)
        loop.append(c2 - c0)
        rows.append([lookup_metric(summary, t["metrics"][m])[1] for m in METRICS])
    return statistics.mean(sim), statistics.mean(loop), rows


def measure(exp, backend: str, workers: int, out: Path) -> dict:
    """One sweep: runs/s, total, start-up, CPU per run (steady state), others' load, rows."""
    import psutil
    me = psutil.Process()
    first: dict[int, float] = {}
    last: dict[int, float] = {}
    marks: list[int] = []
    runners: set[int] = set()   # the children that run the points (the rest: driver, Dask)

    def tree_cpu() -> dict[int, float]:
        out = {me.pid: sum(me.cpu_times()[:2])}
        for p in me.children(recursive=True):
            try:
                t = p.cpu_times()
                out[p.pid] = t.user + t.system
                if p.pid not in runners and "gaitflow.sweeps.child" in " ".join(p.cmdline()):
                    runners.add(p.pid)
            except psutil.Error:
                pass
        return out

    def tally(row, engine):
        now = tree_cpu()
        for pid, cpu in now.items():
            first.setdefault(pid, cpu if marks else 0.0)
            last[pid] = cpu
        if not marks:
            first.update(now)
        marks.append(1)

    busy0, wall0 = busy_seconds(), time.perf_counter()
    cpu_start = tree_cpu()
    report = run_sweep(exp, out, backend=backend, workers=workers, progress=False, on_row=tally)
    wall = time.perf_counter() - wall0
    cpu_end = tree_cpu()
    ours = sum(cpu_end.get(p, last.get(p, 0.0)) - cpu_start.get(p, 0.0) for p in set(cpu_end) | set(last))
    others = max(0.0, (busy_seconds() - busy0) - ours) / wall
    if report.counts.get("failed"):
        raise SystemExit(f"{backend}: runs failed: " + "; ".join(r["message"] for r in report.rows
                                                                 if r["status"] == "failed")[:2000])
    n = len(report.rows)
    steady = sum(last[p] - first.get(p, 0.0) for p in last) / max(n - 1, 1)
    around = sum(last[p] - first.get(p, 0.0) for p in last if p not in runners) / max(n - 1, 1)
    journal = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines() if line.strip()]
    sim = statistics.mean(r["_sim_cpu_s"] for r in journal)
    task = statistics.mean(r["_task_cpu_s"] for r in journal)
    return {"rps": n / report.compute_s, "total": report.wall_time_s, "startup": report.wall_time_s - report.compute_s,
            "cpu_per_run": steady, "sim_per_run": sim, "task_per_run": task, "around_per_run": around,
            "others": others, "n": n,
            "rows": [(r["point_id"], r["seed"], *[r[m] for m in METRICS], r["status"]) for r in report.rows]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--backend", choices=("dask", "processes", "both"), default="both")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--workers", default="2", help="worker counts, e.g. 1,2 (then the speed-up is printed)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds per run")
    ap.add_argument("--check", type=int, default=6, help="points run one at a time to compare with")
    ap.add_argument("--quick", action="store_true", help="40 runs of 2 s, 1 repeat")
    ap.add_argument("--quiet-wait", type=float, default=0.0, metavar="S",
                    help="wait up to S seconds for the other load on the machine to settle")
    args = ap.parse_args(argv)
    if args.quick:
        args.runs, args.duration, args.repeats = 40, 2.0, 1
    backends = ["dask", "processes"] if args.backend == "both" else [args.backend]
    if "dask" in backends and not have_dask():
        print("dask is not installed: measuring the process pool only", file=sys.stderr)
        backends = [b for b in backends if b != "dask"]
    counts = [int(w) for w in str(args.workers).split(",")]
    same = True
    with tempfile.TemporaryDirectory() as tmp:
        exp = load_experiment(experiment(Path(tmp), args.runs, args.duration), check=False)
        runs = exp.runs()[:args.runs]
        if len(exp.runs()) != args.runs:
            print(f"({len(exp.runs())} points in the grid; the figures are for all of them)")
        n_runs = len(exp.runs())
        print(f"{n_runs}-run sweep of dog_walk, {args.duration:g} s simulated per run, {args.workers} worker(s), "
              f"{args.repeats} repeat(s); {load_line()}")
        sample = runs[::max(1, len(runs) // args.check)][:args.check]
        sim_cpu, loop_cpu, reference = one_at_a_time(sample, args.check)
        print(f"one at a time (this process, {len(sample)} points spread over the sweep): simulation {sim_cpu:.3f} s "
              f"CPU a run, the plain loop (load + simulate + summary) {loop_cpu:.3f} s (means); {load_line()}")
        results: dict[tuple[str, int], list[dict]] = {(b, w): [] for b in backends for w in counts}
        first_rows = None
        for i in range(args.repeats):
            for backend, workers in results:   # alternating, so that other load falls on all alike
                bg = wait_quiet(args.quiet_wait) if args.quiet_wait > 0 else background(0.5)
                m = measure(exp, backend, workers, Path(tmp) / f"{backend}-{workers}-{i}")
                results[backend, workers].append(m)
                check = [list(m["rows"][r.point_id][2:-1]) for r in sample]
                if check != reference:
                    print(f"  {backend}, repeat {i + 1}: the table differs from the runs one at a time", file=sys.stderr)
                    same = False
                if first_rows is None:
                    first_rows = m["rows"]
                elif m["rows"] != first_rows:
                    print(f"  {backend}, repeat {i + 1}: the table differs from the first repeat's", file=sys.stderr)
                    same = False
                print(f"  {backend:9s} {workers} worker(s), repeat {i + 1}: {m['rps']:6.2f} runs/s, {m['n']} runs in {m['total']:6.1f} s "
                      f"(start-up {m['startup']:4.1f} s), {m['cpu_per_run']:.3f} s CPU a run: simulation "
                      f"{m['sim_per_run']:.3f} + the rest of the task {m['task_per_run'] - m['sim_per_run']:.4f} "
                      f"+ driver and scheduler {m['around_per_run']:.4f}; others' load "
                      f"{bg:.2f} cores before, {m['others']:.2f} during", flush=True)
        print("medians:")
        for (backend, workers), ms in results.items():
            rps = statistics.median(m["rps"] for m in ms)
            total = statistics.median(m["total"] for m in ms)
            startup = statistics.median(m["startup"] for m in ms)
            cpu = statistics.median(m["cpu_per_run"] for m in ms)
            sim = statistics.median(m["sim_per_run"] for m in ms)
            overhead = statistics.median(m["task_per_run"] - m["sim_per_run"] + m["around_per_run"] for m in ms)
            others = statistics.median(m["others"] for m in ms)
            projected = startup + 1000 / rps
            label = "measured" if n_runs == 1000 else f"projected from {n_runs} runs"
            print(f"  {backend:9s} {workers} worker(s): {rps:6.2f} runs/s; {n_runs} runs in {total:.1f} s; 1,000 runs: "
                  f"{total if n_runs == 1000 else projected:.0f} s ({label}; goal < {GOAL_S:.0f} s); "
                  f"CPU a run {cpu:.3f} s: simulation {sim:.3f} (the workers' own count) + overhead "
                  f"{overhead:.4f} s (the task's build and collection, the driver, the scheduler); the plain "
                  f"loop {loop_cpu:.3f} s; "
                  f"others' load during {others:.2f} cores")
        for backend in backends:
            if len(counts) > 1:
                rps = [statistics.median(m["rps"] for m in results[backend, w]) for w in counts]
                print(f"  {backend}: speed-up from {counts[0]} to {counts[-1]} workers {rps[-1] / rps[0]:.2f}x")
    print("tables identical to the runs one at a time and across repeats and backends: " + ("yes" if same else "NO"))
    print(f"after: {load_line()}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
