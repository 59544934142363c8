"""Real-time factor of the dog diagrams, and where the time goes, block by block.

    python benchmarks/dog.py [--diagram dog_trot] [--duration 10] [--repeats 3]

The real-time factor (simulated seconds per wall second) is the median of several
runs at the diagram's own rates, on one core. The share per block comes from a
separate run in which every called block method is wrapped in a timer (inlined
blocks cost too little to time); the rest is the executor: the generated step code,
the integrator and logging. Goal (issue 4): dog_trot at least 20x real time.
"""
from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.simulate import simulate


def real_time_factor(diagram, duration: float, repeats: int) -> tuple[float, list[float]]:
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = simulate(diagram, duration=duration, progress=False)
        walls.append(time.perf_counter() - t0)
        assert r.status == "ok", r.message
    return duration / statistics.median(walls), walls


def block_shares(diagram, duration: float) -> tuple[dict[str, float], float]:
    system = CompiledSystem(diagram)
    spent: dict[str, float] = defaultdict(float)
    ns = system.namespace
    for i, blk in enumerate(system.blocks):
        for prefix in ("_O", "_D", "_U"):
            key = f"{prefix}{i}"
            if key in ns:
                ns[key] = _timed(ns[key], blk.name, spent)
    t0 = time.perf_counter()
    simulate(diagram, duration=duration, progress=False, system=system)
    total = time.perf_counter() - t0
    return dict(spent), total


def _timed(fn, name, spent):
    clock = time.perf_counter

    def wrapper(*args):
        t0 = clock()
        try:
            return fn(*args)
        finally:
            spent[name] += clock() - t0
    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diagram", default="dog_trot")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    diagram = load_diagram(args.diagram)
    rtf, walls = real_time_factor(diagram, args.duration, args.repeats)
    print(f"{args.diagram}: {args.duration:g} s simulated, wall {', '.join(f'{w:.2f}' for w in walls)} s")
    print(f"real-time factor (median of {args.repeats}): {rtf:.1f}x   (goal: 20x)")
    spent, total = block_shares(diagram, args.duration)
    print(f"\nshare of time per block (instrumented run, {total:.2f} s):")
    for name, sec in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {name:14s} {100 * sec / total:5.1f} %   {1e6 * sec / (args.duration * 1000):7.1f} us per simulated ms")
    rest = total - sum(spent.values())
    print(f"  {'(executor)':14s} {100 * rest / total:5.1f} %   {1e6 * rest / (args.duration * 1000):7.1f} us per simulated ms")


if __name__ == "__main__":
    main()
