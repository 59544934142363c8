"""The first run's extra start-up: a cold compile cache against a warm one (issue 16).

    python benchmarks/compile.py [--diagrams dog_trot dog_pursuit] [--repeats 3]
                                 [--duration 2] [--no-serial]

Each repeat gets a fresh, empty cache (its own XDG_CACHE_HOME) and runs, as separate
processes, ``gaitflow run NAME --duration D --no-plots``: first cold (the compiled kernels
are compiled: blocks/kernels/warm_up.py shares them with a forked child), then warm in the
same cache (every kernel loaded: once the warm-up child, which goes on after the cold run
with the optional kernels, has left its stamp; the seconds that took are printed), and,
unless ``--no-serial``, cold again in another fresh
cache with the warm-up off (``GAITFLOW_NUMBA_WARM_UP=0``: all compiled in one process, as
before). Wall time and CPU time (the process and its children, the warm-up's included) of
each, for the cold run the two CPU paths (see below), the
load average beside them; then per diagram the medians and the extra start-up (cold minus
warm), and the extra on two free cores: the longer CPU path (the process's, or its CPU
up to the fork plus the child's) less the warm run's CPU (the wall time of an idle machine). Goal: less than 5 s of extra wall time for each diagram
(exit 1 when not met). A busy machine inflates wall time: read the load beside it.
The optional kernels the child compiles after its share (``jit.optional``: the cold run
uses their plain twins) are in no CPU figure here: the child goes on after the run ends;
"the cache complete" says when it has done.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

GOAL_EXTRA_WALL = 5.0
# ``gaitflow run`` in-process (gaitflow.cli.main.main, what the command runs), then on the
# last line the CPU seconds of this process, and of this process up to the fork plus the
# warm-up child's (once stopped): the two paths to the end on two free cores.
_DRIVER = """
import json, resource, sys
from gaitflow.cli.main import main
code = main(sys.argv[1:])
from gaitflow.blocks.kernels import warm_up
warm_up.stop()
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps([usage.ru_utime + usage.ru_stime, warm_up._State.forked_at + warm_up._State.child_cpu]))
sys.exit(code)
"""


def run(diagram: str, duration: float, cache_home: str, warm_up: bool = True) -> tuple[float, float, float, float]:
    """(wall, CPU, the process's CPU, its CPU to the fork + the warm-up child's) seconds of one
    ``gaitflow run`` in a process of its own; CPU is the process's and its children's."""
    env = {k: v for k, v in os.environ.items() if "NUMBA_CACHE" not in k and k != "GAITFLOW_NUMBA_WARM_UP"}
    env.update(XDG_CACHE_HOME=cache_home, PYVISTA_OFF_SCREEN="true")
    if not warm_up:
        env["GAITFLOW_NUMBA_WARM_UP"] = "0"
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _DRIVER, "run", diagram, "--duration", str(duration),
                               "--no-plots", "--quiet", "--out", out], env=env, capture_output=True, text=True,
                              timeout=600)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{diagram}: exit {done.returncode}\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    own, child = json.loads(done.stdout.strip().splitlines()[-1])
    return wall, cpu, own, child


def _stamped(cache_home: str, limit: float = 120.0) -> float | None:
    """Seconds until the warm-up's stamp is in the cache (the child compiles the optional
    kernels, jit.optional, after the cold run has ended: the warm run and the next
    measurement start once it has), or None after ``limit``."""
    from pathlib import Path
    root = Path(cache_home) / "gaitflow" / "numba"
    start = time.perf_counter()
    while not list(root.glob("*/warm-up-done")):
        if time.perf_counter() - start > limit:
            return None
        time.sleep(0.05)
    return time.perf_counter() - start


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diagrams", nargs="+", default=["dog_trot", "dog_pursuit"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run (default 2)")
    ap.add_argument("--no-serial", action="store_true", help="leave out the cold runs without the warm-up")
    args = ap.parse_args()
    kinds = ["cold", "warm"] + ([] if args.no_serial else ["serial"])
    met = True
    print(f"{os.cpu_count()} cores; each row: wall s / CPU s, then the 1-minute load average")
    for diagram in args.diagrams:
        figures = {kind: [] for kind in kinds}
        critical = []   # the cold run's longer CPU path: its wall on two free cores
        for repeat in range(args.repeats):
            row = []
            with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as serial_cache:
                for kind in kinds:
                    wall, cpu, own, child = run(diagram, args.duration, serial_cache if kind == "serial" else cache,
                                                warm_up=kind != "serial")
                    figures[kind].append((wall, cpu))
                    row.append(f"{kind} {wall:5.2f} / {cpu:5.2f}")
                    if kind == "cold":
                        critical.append(max(own, child))
                        row[-1] += f" (process {own:.2f}, to the fork + child {child:.2f}"
                        complete = _stamped(cache)
                        row[-1] += (f"; the cache complete {complete:.1f} s after the run)" if complete is not None
                                    else "; the cache NOT complete within 120 s)")
            print(f"  {diagram} #{repeat + 1}: " + ",  ".join(row) + f"   load {os.getloadavg()[0]:.2f}")
        median = {kind: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
                  for kind, v in figures.items()}
        extra_wall = median["cold"][0] - median["warm"][0]
        extra_cpu = median["cold"][1] - median["warm"][1]
        line = (f"{diagram}: medians cold {median['cold'][0]:.2f} / {median['cold'][1]:.2f}, "
                f"warm {median['warm'][0]:.2f} / {median['warm'][1]:.2f}")
        if "serial" in median:
            line += (f", cold without the warm-up {median['serial'][0]:.2f} / {median['serial'][1]:.2f} "
                     f"(extra {median['serial'][0] - median['warm'][0]:.2f} s wall)")
        print(line)
        ok = extra_wall < GOAL_EXTRA_WALL
        met = met and ok
        print(f"  extra start-up: {extra_wall:.2f} s wall, {extra_cpu:.2f} s CPU "
              f"(goal: < {GOAL_EXTRA_WALL:g} s wall): {'met' if ok else 'NOT met'}; on two free cores "
              f"(the longer CPU path less the warm run's CPU): {statistics.median(critical) - median['warm'][1]:.2f} s")
    print(f"goal {'met' if met else 'NOT met'}; load average now {os.getloadavg()[0]:.2f}")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
