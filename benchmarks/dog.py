"""Real-time factor of a dog diagram against MuJoCo's dogs (dm_control), and where the time goes.

    python benchmarks/dog.py [--diagram dog_trot] [--duration 10] [--repeats 5]
                             [--action zero|random] [--no-peers] [--profile]
                             [--versus OTHER_PYTHON] [--calls] [--executor]

The real-time factor is simulated seconds per second of process CPU time (a busy machine
inflates wall time much more than CPU time), the median of ``--repeats`` runs. Each repeat
runs, one after the other (interleaved, so a change of load hits them alike):

* gaitflow: ``simulate(diagram)`` of the diagram at its own rates (the compile excluded: on a
  cold cache the warm-up's child first compiles every kernel, the optional ones too);
* when dm_control is installed (a benchmark peer only, never a dependency: ``pip install
  dm_control``): ``suite.load("dog", "walk")`` (MuJoCo, a 38-actuator musculoskeletal dog)
  and ``suite.load("quadruped", "walk")``, ``env.step`` with a zero (or seeded random)
  action for the same simulated time (the environment's own control and physics steps; the
  load and reset excluded);
* with ``--versus PYTHON``: the same gaitflow run by another interpreter (another checkout's
  venv, e.g. the main branch), in a child process: the before/after of a change, side by side.

Printed: every run, the medians, the ratios to gaitflow, and the load average beside them.
Goals (issue 16): dog_trot at 60x real time or more on one core and at least 3x dm_control's
dog/walk.

``--profile``: one more run with every called block method (``output``, ``derivative``,
``update``) wrapped in a timer: microseconds per simulated millisecond per block, as in issue
16. The timer's own cost, measured on a wrapped empty function, is taken off every call. The
total is the same run without timers (the empty-function figure misses a few us per
simulated ms of the timers' cost on the dog), and what it holds beyond the blocks is the
executor's (the generated step code, the integrator, the log, the calls into the blocks, the
post-run metrics), ``(executor)``, with the executor alone (``--executor``) beside it.

``--calls``: only the CPU cost of one call of each block method, replayed on the arguments it
had at one step (the best of several timings: a busy machine disturbs it little); with
``--versus``, beside the other checkout's.

``--executor``: only the executor's own CPU cost per major step (the generated step code, the
integrator, the log, the loop): the run is replayed with every block method returning, call
by call, what it returned in a real run (the same calls in the same order: the executor does
the same work), and the cost of those stand-ins, measured alone, is taken off; the best of
``--repeats``; with ``--versus``, beside the other checkout's.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections import defaultdict

GOAL_RTF, GOAL_PEER = 60.0, 3.0


def gaitflow_cpu(diagram_name: str, duration: float) -> float:
    """CPU seconds of one ``simulate`` of the diagram (loaded and compiled before)."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import simulate
    diagram = load_diagram(diagram_name)
    system = CompiledSystem(diagram)
    t0 = time.process_time()
    res = simulate(diagram, duration=duration, progress=False, system=system)
    cpu = time.process_time() - t0
    if res.status != "ok":
        raise RuntimeError(f"{diagram_name}: {res.status}: {res.message}")
    return cpu


def dm_control_cpu(domain: str, duration: float, action: str, seed: int = 0) -> tuple[float, float]:
    """(CPU seconds, simulated seconds) of ``env.step`` over ``duration`` for a dm_control
    suite task ``domain``/walk with a zero or seeded uniform random action."""
    import numpy as np
    from dm_control import suite
    env = suite.load(domain, "walk", task_kwargs={"random": seed})
    env.reset()
    spec = env.action_spec()
    n = int(round(duration / env.control_timestep()))
    rng = np.random.default_rng(seed)
    actions = ([np.zeros(spec.shape)] * n if action == "zero"
               else list(rng.uniform(spec.minimum, spec.maximum, size=(n,) + spec.shape)))
    t0 = time.process_time()
    for a in actions:
        env.step(a)
    return time.process_time() - t0, n * env.control_timestep()


def have_dm_control() -> bool:
    try:
        import dm_control.suite  # noqa: F401
    except Exception:
        return False
    return True


def other_cpu(python: str, diagram_name: str, duration: float) -> float:
    """:func:`gaitflow_cpu` run by another interpreter (another checkout's venv)."""
    out = subprocess.run([python, __file__, "--child", "--diagram", diagram_name, "--duration", str(duration)],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["cpu"]


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


# ---- the per-block profile ---------------------------------------------------------------------

def block_profile(diagram_name: str, duration: float) -> tuple[dict[str, float], float]:
    """(CPU seconds per block, the run's CPU seconds less the timers' own cost)."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import simulate
    diagram = load_diagram(diagram_name)
    system = CompiledSystem(diagram)
    spent: dict[str, float] = defaultdict(float)
    calls: dict[str, int] = defaultdict(int)
    ns = system.namespace
    for i, blk in enumerate(system.blocks):
        for prefix in ("_O", "_D", "_U"):
            key = f"{prefix}{i}"
            if key in ns:
                ns[key] = _timed(ns[key], blk.name, spent, calls)
    t0 = time.process_time()
    simulate(diagram, duration=duration, progress=False, system=system)
    total = time.process_time() - t0
    inner, outer = _timer_cost()
    n = sum(calls.values())
    return {k: v - calls[k] * inner for k, v in spent.items()}, total - n * (outer - inner)


def _timed(fn, name, spent, calls):
    clock = time.thread_time     # CPU time: wall time counts the other processes' turns too

    def wrapper(*args):
        calls[name] += 1
        t0 = clock()
        try:
            return fn(*args)
        finally:
            spent[name] += clock() - t0
    return wrapper


def _timer_cost(n: int = 100_000) -> tuple[float, float]:
    """The timer's own cost per call, seconds, measured on a wrapped empty function: what it
    adds to the time it records (``inner``), and to the run (``outer``)."""
    def empty(*args):
        return None
    best = (float("inf"), float("inf"))
    for _ in range(3):
        spent: dict[str, float] = defaultdict(float)
        wrapped = _timed(empty, "x", spent, defaultdict(int))
        t0 = time.process_time()
        for _ in range(n):
            wrapped(0.0, None, None, None)
        t1 = time.process_time()
        for _ in range(n):
            empty(0.0, None, None, None)
        outer = (t1 - t0) - (time.process_time() - t1)
        best = min(best, (spent["x"] / n, outer / n), key=lambda p: p[1])
    return best


def print_profile(diagram_name: str, duration: float) -> None:
    """The blocks' times from one instrumented run; the total from the same run without
    timers (best of 3), so that ``(executor)``, the total less the blocks, holds none of
    the timers' cost; beside it the executor alone, replayed (``--executor``)."""
    spent, instrumented = block_profile(diagram_name, duration)
    plain = min(gaitflow_cpu(diagram_name, duration) for _ in range(3))
    alone = executor_cost(diagram_name, duration, 3)
    per_ms = 1e6 / (duration * 1000)
    rest = plain - sum(spent.values())
    print("\nwhere the time goes (CPU us per simulated ms; the blocks timed in one instrumented run, the timers' "
          "own cost taken off; the total: the run without timers):")
    for name, sec in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {name:14s} {sec * per_ms:7.2f}   {100 * sec / plain:5.1f} %")
    print(f"  {'(executor)':14s} {rest * per_ms:7.2f}   {100 * rest / plain:5.1f} %   (the total less the blocks)")
    print(f"  {'total':14s} {plain * per_ms:7.2f}   ({duration / plain:.1f}x real time)")
    print(f"of (executor): the executor alone, replayed (--executor), {alone['executor'] / alone['step_ms']:.2f}; the "
          f"calls into the blocks {alone['stand_ins'] / alone['step_ms']:.2f}; the rest (the post-run metrics, ...) "
          f"{rest * per_ms - (alone['executor'] + alone['stand_ins']) / alone['step_ms']:.2f}. The instrumented run "
          f"took {instrumented * per_ms:.2f}: its timers cost {(instrumented - plain) * per_ms:.2f} more than the "
          f"empty-function figure taken off.")


def call_costs(diagram_name: str, at_step: int = 400, repeats: int = 7, number: int = 2000) -> dict[str, float]:
    """CPU microseconds of one call of each called block method (``body._D``: derivative,
    ``_O`` output, ``_U`` update), replayed on the arguments it was given at step ``at_step``
    of a run (an update on a copy of its state), the best of ``repeats``: a figure per block
    that a busy machine disturbs far less than a whole run."""
    import copy
    import timeit

    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import Stepper
    system = CompiledSystem(load_diagram(diagram_name))
    stepper = Stepper(system, system.diagram.settings.solver, None, 1, at_step + 2)
    stepper.advance(at_step - 1)
    ns, seen = system.namespace, {}
    methods = {f"{prefix}{i}": (blk.name, prefix) for i, blk in enumerate(system.blocks) for prefix in ("_O", "_D", "_U")
               if f"{prefix}{i}" in ns}
    originals = {key: ns[key] for key in methods}

    def capture(key, fn):
        def wrapper(*args):
            seen.setdefault(key, args)
            return fn(*args)
        return wrapper
    for key in methods:
        ns[key] = capture(key, originals[key])
    stepper.advance(at_step + 1)
    costs = {}
    for key, (name, prefix) in methods.items():
        if key not in seen:
            continue
        args = seen[key]
        if prefix == "_U":
            args = args[:3] + (copy.deepcopy(args[3]),)
        best = min(timeit.repeat(lambda: originals[key](*args), number=number, repeat=repeats, timer=time.process_time))
        costs[f"{name}.{ {'_O': 'output', '_D': 'derivative', '_U': 'update'}[prefix] }"] = 1e6 * best / number
    return costs


def print_call_costs(diagram_name: str, versus: str | None) -> None:
    ours = call_costs(diagram_name)
    theirs = {}
    if versus:
        out = subprocess.run([versus, __file__, "--child", "--calls", "--diagram", diagram_name],
                             check=True, capture_output=True, text=True)
        theirs = json.loads(out.stdout.strip().splitlines()[-1])["calls"]
    print(f"\nCPU us per call, replayed on one step's arguments (best of 7; load {load()})"
          + (": this checkout, --versus, the speed-up" if versus else ":"))
    for name, us in sorted(ours.items(), key=lambda kv: -kv[1]):
        other = f"   {theirs[name]:8.2f}   {theirs[name] / us:5.2f}x" if name in theirs else ""
        print(f"  {name:24s} {us:8.2f}{other}")


def executor_cost(diagram_name: str, duration: float, repeats: int = 5) -> dict[str, float]:
    """CPU us per major step of the executor alone (see ``--executor``), and of the stand-ins."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import Stepper
    system = CompiledSystem(load_diagram(diagram_name))
    ns, solver = system.namespace, system.diagram.settings.solver
    steps = int(round(duration / system.step))
    keys = [k for k in list(ns) if k[:2] in ("_O", "_D", "_U") and k[2:].isdigit()]
    answers: dict[str, list] = {k: [] for k in keys}

    def recording(fn, out):
        def wrapper(*args):
            value = fn(*args)
            out.append(value)
            return value
        return wrapper

    def replaying(answer):
        return lambda *args: answer()

    def run():
        stepper = Stepper(system, solver, None, system.diagram.settings.log_every, steps + 1)
        t0 = time.process_time()
        stepper.advance(steps)
        stepper.result({})
        cpu = time.process_time() - t0
        if stepper.status != "ok":
            raise RuntimeError(f"{diagram_name}: {stepper.status}: {stepper.message}")
        return cpu, stepper.ctx.x

    originals = {k: ns[k] for k in keys}
    for k in keys:
        ns[k] = recording(originals[k], answers[k])
    _, x_end = run()
    best = float("inf")
    for _ in range(repeats):
        for k in keys:
            ns[k] = replaying(iter(answers[k]).__next__)
        cpu, x = run()
        if not (x == x_end).all():   # the replay did other work than the run: its figure would mean nothing
            raise RuntimeError(f"{diagram_name}: the replayed run ends elsewhere than the run it replays")
        best = min(best, cpu)
    calls = sum(len(v) for v in answers.values())
    stand_in = replaying(iter(range(calls)).__next__)
    t0 = time.process_time()
    for _ in range(calls):
        stand_in(0.0, None, None, None)
    stubs = time.process_time() - t0
    for k in keys:
        ns[k] = originals[k]
    return {"executor": 1e6 * (best - stubs) / steps, "stand_ins": 1e6 * stubs / steps, "calls": calls / steps,
            "step_ms": 1e3 * system.step}


def print_executor_cost(diagram_name: str, duration: float, repeats: int, versus: str | None, rounds: int = 3) -> None:
    """With ``versus``: ``rounds`` rounds, this checkout then the other, each the best of
    ``repeats``; the best of each over the rounds (a change of load hits both)."""
    ours = theirs = None
    for _ in range(rounds if versus else 1):
        mine = executor_cost(diagram_name, duration, repeats)
        ours = mine if ours is None or mine["executor"] < ours["executor"] else ours
        if versus:
            out = subprocess.run([versus, __file__, "--child", "--executor", "--diagram", diagram_name, "--duration",
                                  str(duration), "--repeats", str(repeats)], check=True, capture_output=True, text=True)
            other = json.loads(out.stdout.strip().splitlines()[-1])["executor"]
            theirs = other if theirs is None or other["executor"] < theirs["executor"] else theirs
    line = f"  this checkout  {ours['executor']:7.2f}"
    if versus:
        line += f"   --versus {theirs['executor']:7.2f}   speed-up {theirs['executor'] / ours['executor']:.2f}x"
    print(f"the executor's own CPU us per major step, {diagram_name} replayed ({ours['calls']:.1f} block calls a step "
          f"answered by stand-ins costing {ours['stand_ins']:.2f} us, taken off; best of {repeats}"
          f"{f' in each of {rounds} rounds' if versus else ''}; load {load()}):")
    print(line)
    print(f"  per simulated ms (this checkout): {ours['executor'] / ours['step_ms']:.2f} us")


# ---- the benchmark ----------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diagram", default="dog_trot")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run (default 10)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--action", choices=("zero", "random"), default="zero", help="dm_control's action")
    ap.add_argument("--no-peers", action="store_true", help="leave dm_control out")
    ap.add_argument("--profile", action="store_true", help="then the time per block of one instrumented run")
    ap.add_argument("--versus", metavar="PYTHON", help="also run gaitflow with this interpreter (another checkout)")
    ap.add_argument("--calls", action="store_true",
                    help="only the CPU cost of one call of each block method, replayed (with --versus: both)")
    ap.add_argument("--executor", action="store_true",
                    help="only the executor's own CPU cost per step, the blocks replayed (with --versus: both)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    from gaitflow.blocks.kernels import plant, warm_up  # noqa: F401  (a cold cache: the warm-up starts)
    warm_up.finish()    # every kernel compiled: the figures are the kernels', not their plain twins'
    if args.child and args.executor:
        print(json.dumps({"executor": executor_cost(args.diagram, args.duration, args.repeats)}))
        return 0
    if args.executor:
        print_executor_cost(args.diagram, args.duration, args.repeats, args.versus)
        return 0
    if args.child:
        if not args.calls:
            gaitflow_cpu(args.diagram, min(args.duration, 0.5))    # warm, as the parent is
        print(json.dumps({"calls": call_costs(args.diagram)} if args.calls
                         else {"cpu": gaitflow_cpu(args.diagram, args.duration)}))
        return 0
    if args.calls:
        print_call_costs(args.diagram, args.versus)
        return 0

    gaitflow_cpu(args.diagram, min(args.duration, 0.5))            # imports and first-call costs
    peers = [] if args.no_peers or not have_dm_control() else ["dog", "quadruped"]
    if not args.no_peers and not peers:
        print("dm_control is not installed: no peers (pip install dm_control)")
    names = [args.diagram] + ([f"{args.diagram} ({args.versus})"] if args.versus else []) \
        + [f"dm_control {p}/walk" for p in peers]
    rtf: dict[str, list[float]] = {n: [] for n in names}
    print(f"{args.duration:g} s simulated per run, {args.repeats} repeats, interleaved; real-time factor = "
          f"simulated s / CPU s (dm_control: {args.action} action)")
    for k in range(args.repeats):
        rtf[args.diagram].append(args.duration / gaitflow_cpu(args.diagram, args.duration))
        if args.versus:
            rtf[names[1]].append(args.duration / other_cpu(args.versus, args.diagram, args.duration))
        for p in peers:
            cpu, sim = dm_control_cpu(p, args.duration, args.action)
            rtf[f"dm_control {p}/walk"].append(sim / cpu)
        print(f"  run {k + 1}: " + "   ".join(f"{n} {v[-1]:.1f}x" for n, v in rtf.items()) + f"   (load {load()})",
              flush=True)
    med = {n: statistics.median(v) for n, v in rtf.items()}
    best = {n: max(v) for n, v in rtf.items()}
    ours = med[args.diagram]
    print(f"\nmedians, and the best run (the least disturbed by the load; load average now {load()}, "
          f"{os.cpu_count()} CPUs):")
    for n in names:
        ratio = "" if n == args.diagram else (f"   gaitflow / it: {ours / med[n]:.2f}x "
                                              f"(best runs: {best[args.diagram] / best[n]:.2f}x)")
        print(f"  {n:34s} {med[n]:7.1f}x real time (best {best[n]:.1f}x){ratio}")
    ok = True
    if args.diagram == "dog_trot":
        ok = ours >= GOAL_RTF
        print(f"goal: {args.diagram} at {GOAL_RTF:g}x real time or more: {'met' if ok else 'NOT met'} ({ours:.1f}x)")
        if "dm_control dog/walk" in med:
            ratio = ours / med["dm_control dog/walk"]
            ok &= ratio >= GOAL_PEER
            print(f"goal: at least {GOAL_PEER:g}x dm_control's dog/walk: {'met' if ratio >= GOAL_PEER else 'NOT met'} "
                  f"({ratio:.2f}x)")
    if args.profile:
        print_profile(args.diagram, args.duration)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
