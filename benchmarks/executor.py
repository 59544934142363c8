"""How fast is gaitflow's executor? Side by side with PathSim and bdsim, same diagrams.

Run:  python benchmarks/executor.py [--quick] [--repeats N] [--peer-repeats N]
                                     [--peer-duration S] [--sizes 10,100,1000]
                                     [--skip pathsim,bdsim] [--user-only]
(full: 15-25 minutes on 2 busy cores; --quick: about a minute.)

What is simulated (10 s at a 1 ms step unless stated otherwise):

* ``teaching``: the closed position loop ``diagrams/teaching/second_order.yaml``
  (7 blocks). Exact answer: the unit-step response of 1/(s^2/w^2 + 2u s/w + 1).
* ``gain``: Sine(f = 0.05 Hz, amplitude 1) -> N Gain blocks -> Integrator, N = 10, 100,
  1000. The gains alternate 2.0 and 0.5 (powers of two: every product is exact in
  floating point); the integrator's output at time T is exactly
  prod(gains) * (1 - cos(2 pi f T)) / (2 pi f).
* ``gain+sat``: the same chain with every second block a Saturation at +-10 instead of a
  Gain (|signal| <= 2: no saturation is ever active, the exact answer is the same form);
  a chain of gains alone could in principle be folded into one gain, this one cannot.

Why a sine and not a constant input: gaitflow's compiler gives a stateless block whose
inputs are all constant to the *constant rate group* (Simulink's inherited sample time):
it is evaluated once, at the first step, and held. A chain fed by a Constant is folded
away entirely (the Saturations do not prevent it), so it would not measure the cost of
evaluating blocks at all. The time-varying input keeps every block of the chain in the
continuous rate: evaluated at every major step and every integrator stage, in every
framework. A last section runs the constant-input chain in gaitflow alone to show the
folding, and compares ``Result.block_evaluations`` with the evaluations really made.

Frameworks and solvers:

* gaitflow ``rk4`` and ``euler`` (fixed step, 1 ms), through ``simulate()``;
* PathSim 0.27 ``RK4`` and ``EUF`` (explicit Euler), fixed ``dt`` = 1 ms, ``run(T,
  adaptive=False)``, with a ``Scope`` on the output (it records every step, as gaitflow
  logs and bdsim records every step);
* bdsim 1.4: it has no fixed-step integrator, so ``RK45`` (scipy ``solve_ivp``) with
  ``max_step`` = 1 ms. Its ratios are taken against gaitflow ``rk4``.

Each diagram is built in each framework with that framework's own public API. The peers
are benchmark peers only; gaitflow never imports them. The teaching loop's step at
t = 0 is a ``Constant`` 1.0 in PathSim and bdsim: on [0, T] it is the same signal, and
their step sources are event-driven, which would add event handling that gaitflow's
``Step`` (a plain expression of t) does not have.

Wall time is the median of several repeats of one simulation call, on a freshly built
diagram each time: gaitflow ``simulate(diagram)`` (this includes compiling the diagram
into its schedule and generated code), PathSim ``sim.run()``, bdsim ``sim.run(bd)``
(the peers' own set-up - PathSim's graph assembly, bdsim's ``compile()`` - is outside
the timed call: gaitflow is charged for more, not less).

Block evaluations (evaluations of a block's output function; derivative calls are not
counted separately in any framework):

* gaitflow: ``Result.block_evaluations``. A short separate run per diagram recounts the
  evaluations really made, from the calls of the compiled ``major``/``deriv`` functions
  (a major call evaluates the continuous-rate blocks plus the rate groups with a hit; a
  deriv call evaluates ``minor_blocks``), and the table is only trusted if they agree.
* PathSim: every system evaluation ``Simulation._update(t)`` evaluates every block of the
  DAG once (``block.update(t)``). The timed runs count ``_update`` calls (one wrapper call
  per system evaluation, i.e. one per N block evaluations: negligible) and multiply by the
  number of model blocks (the Scope, whose ``update`` is an empty method, is the
  recorder, like gaitflow's log, and is not counted). A short separate run wraps every
  block's ``update`` and checks that the product is exact.
* bdsim: every ``BlockDiagram.evaluate`` call (6 per RK45 step from ``solve_ivp``, plus
  one per accepted step when bdsim records it) calls ``output_safe`` once per block of the
  execution plan. Counted the same way, and checked the same way by wrapping every
  block's ``output_safe``.

us/eval = wall time / block evaluations; the same from process CPU time is printed too
(other work on the machine inflates wall time, much less CPU time). Peers can be slow at N = 1000 (microseconds per
block evaluation): there they simulate a shorter duration (``--peer-duration``), which
the table states; their per-evaluation cost is unaffected, and their wall time is also
shown extrapolated linearly to the full duration (marked ``*``) for the wall-time ratio.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TEACHING = REPO / "diagrams" / "teaching" / "second_order.yaml"
STEP = 1e-3
LIMIT = 10.0          # saturation bounds +-LIMIT, never reached (|signals| <= 2)
SINE_F = 0.05         # Hz: the chains' input sin(2 pi f t), half a period in 10 s


# ---- the diagrams, framework-neutral ---------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One diagram: the teaching loop, or a chain of ``n`` blocks feeding an integrator."""

    kind: str                     # "teaching" | "gain" | "gain+sat"
    n: int = 0                    # chain length (blocks between source and integrator)
    source: str = "sine"          # the chain's input: "sine" | "const" (Constant 1.0)

    @property
    def label(self) -> str:
        return "teaching" if self.kind == "teaching" else self.kind

    def input_integral(self, t_end: float) -> float:
        """The integral of the chain's input over [0, t_end]."""
        if self.source == "const":
            return t_end
        w = 2.0 * math.pi * SINE_F
        return (1.0 - math.cos(w * t_end)) / w

    def chain(self) -> list[tuple]:
        """The chain as ("gain", k) / ("sat", lower, upper) items, source side first."""
        items, n_gain = [], 0
        for i in range(self.n):
            if self.kind == "gain+sat" and i % 2 == 1:
                items.append(("sat", -LIMIT, LIMIT))
            else:
                items.append(("gain", 2.0 if n_gain % 2 == 0 else 0.5))
                n_gain += 1
        return items

    def gain_product(self) -> float:
        return math.prod(it[1] for it in self.chain() if it[0] == "gain")

    @property
    def n_blocks(self) -> int:
        return 7 if self.kind == "teaching" else self.n + 2


@dataclass
class Teaching:
    """The teaching loop's gains, read from the gaitflow diagram so all frameworks agree."""

    kp: float                     # w^2
    kd: float                     # 2 u w

    @property
    def w(self) -> float:
        return math.sqrt(self.kp)

    @property
    def u(self) -> float:
        return self.kd / (2.0 * self.w)

    def exact(self, t):
        """Unit-step response of 1/(s^2/w^2 + 2u s/w + 1), underdamped (u < 1)."""
        t = np.asarray(t, dtype=float)
        u, w = self.u, self.w
        wd = w * math.sqrt(1.0 - u * u)
        return 1.0 - np.exp(-u * w * t) * (np.cos(wd * t) + u / math.sqrt(1.0 - u * u) * np.sin(wd * t))


def exact_final(case: Case, teaching: Teaching, t_end: float) -> float:
    if case.kind == "teaching":
        return float(teaching.exact(t_end))
    return case.input_integral(t_end) * case.gain_product()


# ---- what one run reports ----------------------------------------------------------------

@dataclass
class Run:
    wall_s: float
    evals: int
    cpu_s: float                     # process CPU time of the same call (less hurt by a busy machine)
    final: float
    t_end: float
    traj_err: float | None = None     # teaching loop: max |error| over the recorded trajectory


@dataclass
class Row:
    framework: str
    solver: str
    case: Case
    duration: float
    runs: list[Run] = field(default_factory=list)
    count_check: str = ""

    @property
    def wall(self) -> float:
        return statistics.median(r.wall_s for r in self.runs)

    @property
    def wall_min(self) -> float:
        return min(r.wall_s for r in self.runs)

    @property
    def evals(self) -> int:
        return self.runs[0].evals

    @property
    def us_per_eval(self) -> float:
        return self.wall / self.evals * 1e6

    @property
    def cpu_us_per_eval(self) -> float:
        return statistics.median(r.cpu_s for r in self.runs) / self.evals * 1e6

    def wall_at(self, duration: float) -> float:
        return self.wall * duration / self.duration


class Clock:
    """Wall and process-CPU time of a block of code."""

    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu
        return False


class Counter:
    """Counts calls of a wrapped callable (for instance attributes of the peers)."""

    def __init__(self, fn):
        self.fn, self.n = fn, 0

    def __call__(self, *args, **kwargs):
        self.n += 1
        return self.fn(*args, **kwargs)


# ---- gaitflow ------------------------------------------------------------------------------

def gaitflow_diagram(case: Case, duration: float):
    from gaitflow.diagrams.model.diagram import DiagramBuilder
    from gaitflow.diagrams.model.loader import load_diagram
    if case.kind == "teaching":
        return load_diagram(str(TEACHING)), "position.y"
    b = DiagramBuilder(f"chain_{case.kind}_{case.n}_{case.source}")
    if case.source == "const":
        b.add("src", "sources.Constant", k=1.0)
    else:
        b.add("src", "sources.Sine", amplitude=1.0, f=SINE_F)
    for i, item in enumerate(case.chain()):
        name = f"b{i}"
        if item[0] == "gain":
            b.add(name, "math.Gain", k=item[1])
        else:
            b.add(name, "math.Saturation", lower=item[1], upper=item[2])
    return _chain(b, [f"b{i}" for i in range(len(case.chain()))], duration), "integ.y"


def _chain(b, names: list[str], duration: float):
    """Wire src -> names... -> an integrator (logged), rk4 at STEP, and build it."""
    prev = "src.y"
    for name in names:
        b.connect(prev, f"{name}.u")
        prev = f"{name}.y"
    b.add("integ", "continuous.Integrator", y_start=0.0)
    b.connect(prev, "integ.u")
    b.log("integ.y")
    b.settings = b.settings.replace(duration=duration, step=STEP, solver="rk4")
    return b.build()


def gaitflow_run(case: Case, solver: str, duration: float, teaching: Teaching) -> Run:
    from gaitflow.solvers.simulate import simulate
    d, out = gaitflow_diagram(case, duration)
    with Clock() as clock:
        res = simulate(d, solver=solver, duration=duration, step=STEP, progress=False)
    if res.status != "ok":
        raise RuntimeError(f"gaitflow {case.label} {solver}: {res.status}: {res.message}")
    y = res[out]
    err = float(np.max(np.abs(y - teaching.exact(res.t)))) if case.kind == "teaching" else None
    return Run(clock.wall, int(res.block_evaluations), clock.cpu, float(y[-1]), float(res.t[-1]), err)


def gaitflow_recount(case: Case, solver: str, duration: float = 0.05) -> tuple[int, int, str]:
    """(evaluations really made, Result.block_evaluations, how) for a run of ``duration``.

    The compiled ``major``/``deriv`` functions are wrapped and counted. A major call
    evaluates the continuous-rate blocks and the blocks of each rate group that has a
    hit (``oh``; at the first step every group); the constant group (period 0) only at
    the first step. A ``deriv`` call evaluates ``system.minor_blocks``.
    """
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import simulate
    d, _ = gaitflow_diagram(case, duration)
    system = CompiledSystem(d, STEP)
    sizes = [0] * len(system.groups)
    for g in system.group_of:
        if g is not None:
            sizes[g] += 1
    always = sum(1 for g in system.group_of if g is None)
    made = [0, 0]                                  # block evaluations, major calls

    def counting(fn):
        def major(t, X, S, H, oh, uh, R, r):
            made[0] += always + sum(k for k, hit in zip(sizes, oh) if hit)
            made[1] += 1
            return fn(t, X, S, H, oh, uh, R, r)
        return major

    deriv = Counter(system.deriv)
    system.major, system.major_checked = counting(system.major), counting(system.major_checked)
    system.deriv = deriv
    res = simulate(d, solver=solver, duration=duration, step=STEP, progress=False, system=system)
    made_total = made[0] + deriv.n * len(system.minor_blocks)
    folded = sum(sizes)
    how = (f"{made[1]} major x {always} continuous-rate blocks"
           + (f" (+ {folded} in rate groups at their hits)" if folded else "")
           + f" + {deriv.n} deriv x {len(system.minor_blocks)} = {made_total}")
    return made_total, int(res.block_evaluations), how


def gaitflow_count_check(case: Case, solver: str) -> str:
    made, reported, how = gaitflow_recount(case, solver)
    return f"{'ok' if made == reported else 'MISMATCH'}: {how}; reported {reported}"


# ---- PathSim -------------------------------------------------------------------------------

def pathsim_build(case: Case, solver: str, teaching: Teaching):
    """(Simulation, output block, scope, model blocks): the case in PathSim's own API."""
    from pathsim import Connection, Simulation
    from pathsim.blocks import Adder, Amplifier, Clip, Constant, Integrator, Scope, SinusoidalSource
    from pathsim.solvers import EUF, RK4
    Solver = {"RK4": RK4, "Euler": EUF}[solver]
    if case.kind == "teaching":
        setpoint, error = Constant(1.0), Adder("+-")
        kp, kd, accel = Amplifier(teaching.kp), Amplifier(teaching.kd), Adder("+-")
        velocity, position = Integrator(0.0), Integrator(0.0)
        blocks = [setpoint, error, kp, kd, accel, velocity, position]
        connections = [
            Connection(setpoint, error[0]), Connection(position, error[1]),
            Connection(error, kp), Connection(kp, accel[0]),
            Connection(velocity, kd), Connection(kd, accel[1]),
            Connection(accel, velocity), Connection(velocity, position),
        ]
        out = position
    else:
        src = Constant(1.0) if case.source == "const" else SinusoidalSource(frequency=SINE_F, amplitude=1.0)
        blocks, connections, prev = [src], [], src
        for item in case.chain():
            blk = Amplifier(item[1]) if item[0] == "gain" else Clip(min_val=item[1], max_val=item[2])
            blocks.append(blk)
            connections.append(Connection(prev, blk))
            prev = blk
        out = Integrator(0.0)
        blocks.append(out)
        connections.append(Connection(prev, out))
    scope = Scope()
    connections.append(Connection(out, scope))
    sim = Simulation(blocks + [scope], connections, dt=STEP, Solver=Solver, log=False)
    return sim, out, scope, blocks


def pathsim_run(case: Case, solver: str, duration: float, teaching: Teaching) -> Run:
    sim, out, scope, blocks = pathsim_build(case, solver, teaching)
    updates = Counter(sim._update)          # one call = one evaluation of every block
    sim._update = updates
    with Clock() as clock:
        sim.run(duration, adaptive=False)
    err = None
    if case.kind == "teaching":
        t, data = scope.read()
        err = float(np.max(np.abs(np.asarray(data[0]) - teaching.exact(t))))
    return Run(clock.wall, updates.n * len(blocks), clock.cpu, float(np.ravel(out.outputs[0])[0]),
               float(sim.time), err)


def pathsim_count_check(case: Case, solver: str, teaching: Teaching) -> str:
    sim, _, _, blocks = pathsim_build(case, solver, teaching)
    updates = Counter(sim._update)
    sim._update = updates
    per_block = []
    for blk in blocks:
        c = Counter(blk.update)
        blk.update = c
        per_block.append(c)
    sim.run(0.05, adaptive=False)
    counted = sum(c.n for c in per_block)
    ok = counted == updates.n * len(blocks)
    return f"{'ok' if ok else 'MISMATCH'}: {updates.n} _update x {len(blocks)} blocks; block.update calls {counted}"


# ---- bdsim ---------------------------------------------------------------------------------

_BDSIM = None


def bdsim_sim():
    global _BDSIM
    if _BDSIM is None:
        import bdsim
        _BDSIM = bdsim.BDSim(banner=False, toolboxes=False, sysargs=False, graphics=False,
                             animation=False, progress=False, quiet=True)
    return _BDSIM


def bdsim_build(case: Case, teaching: Teaching):
    """(BlockDiagram, output block, blocks): the case in bdsim's own API, compiled."""
    sim = bdsim_sim()
    bd = sim.blockdiagram()
    if case.kind == "teaching":
        setpoint, error = bd.CONSTANT(1.0), bd.SUM("+-")
        kp, kd, accel = bd.GAIN(teaching.kp), bd.GAIN(teaching.kd), bd.SUM("+-")
        velocity, position = bd.INTEGRATOR(x0=0.0), bd.INTEGRATOR(x0=0.0)
        bd.connect(setpoint, error[0])
        bd.connect(position, error[1])
        bd.connect(error, kp)
        bd.connect(kp, accel[0])
        bd.connect(velocity, kd)
        bd.connect(kd, accel[1])
        bd.connect(accel, velocity)
        bd.connect(velocity, position)
        out = position
    else:
        if case.source == "const":
            prev = bd.CONSTANT(1.0)
        else:
            prev = bd.WAVEFORM(wave="sine", freq=SINE_F, amplitude=1.0)
        for item in case.chain():
            blk = bd.GAIN(item[1]) if item[0] == "gain" else bd.CLIP(min=item[1], max=item[2])
            bd.connect(prev, blk)
            prev = blk
        out = bd.INTEGRATOR(x0=0.0)
        bd.connect(prev, out)
    with contextlib.redirect_stdout(io.StringIO()):    # "output 0 is not connected" notes
        bd.compile()
    return bd, out


def _bdsim_state_column(bd, out) -> int:
    k = 0
    for b in bd.blocklist:
        if b.blockclass == "continuous":
            if b is out:
                return k
            k += b.nstates
    raise LookupError("output block has no state")


def bdsim_run(case: Case, solver: str, duration: float, teaching: Teaching) -> Run:
    sim = bdsim_sim()
    bd, out = bdsim_build(case, teaching)
    per_eval = sum(len(group) for group in bd.plan)     # blocks evaluated by one evaluate()
    evaluate = Counter(bd.evaluate)
    bd.evaluate = evaluate
    with Clock() as clock:
        res = sim.run(bd, T=duration, max_step=STEP, solver=solver)
    col = _bdsim_state_column(bd, out)
    y = np.asarray(res.x)[:, col]
    t = np.asarray(res.t)
    err = float(np.max(np.abs(y - teaching.exact(t)))) if case.kind == "teaching" else None
    return Run(clock.wall, evaluate.n * per_eval, clock.cpu, float(y[-1]), float(t[-1]), err)


def bdsim_count_check(case: Case, solver: str, teaching: Teaching) -> str:
    sim = bdsim_sim()
    bd, _ = bdsim_build(case, teaching)
    per_eval = sum(len(group) for group in bd.plan)
    evaluate = Counter(bd.evaluate)
    bd.evaluate = evaluate
    per_block = []
    for b in bd.blocklist:
        c = Counter(b.output_safe)
        b.output_safe = c
        per_block.append(c)
    sim.run(bd, T=0.05, max_step=STEP, solver=solver)
    counted = sum(c.n for c in per_block)
    ok = counted == evaluate.n * per_eval
    return f"{'ok' if ok else 'MISMATCH'}: {evaluate.n} evaluate x {per_eval} blocks; output_safe calls {counted}"


# ---- a chain of user-defined blocks (plain Python, no template) ------------------------------

_USER_GAIN = None


def user_gain_type():
    """A block as a user writes one: a Block subclass with an ``output`` method and no
    source template (so the compiler calls it), registered under ``bench.UserGain``."""
    global _USER_GAIN
    if _USER_GAIN is None:
        from gaitflow.blocks.framework.block import Block, Port
        from gaitflow.blocks.framework.params import Param
        from gaitflow.blocks.framework.registry import register

        @register("bench.UserGain")
        class UserGain(Block):
            """y = k u, written in plain Python."""

            params = (Param("k", "float", 1.0, "gain"),)
            inputs = (Port("u", (), doc="input"),)
            outputs = (Port("y", (), doc="output"),)

            def __init__(self, name, p):
                super().__init__(name, p)
                self.k = float(p.k)

            def output(self, t, u, x, s):
                return (self.k * u.u,)

        _USER_GAIN = UserGain
    return _USER_GAIN


def user_chain_diagram(n: int, duration: float):
    """Sine -> n bench.UserGain blocks (gains 2, 0.5, ...) -> Integrator."""
    from gaitflow.diagrams.model.diagram import DiagramBuilder
    user_gain_type()
    b = DiagramBuilder(f"user_chain_{n}")
    b.add("src", "sources.Sine", amplitude=1.0, f=SINE_F)
    for i in range(n):
        b.add(f"b{i}", "bench.UserGain", k=2.0 if i % 2 == 0 else 0.5)
    return _chain(b, [f"b{i}" for i in range(n)], duration)


def user_body_cost(n: int, repeats: int = 7, rounds: int = 2000) -> float:
    """CPU seconds of one call of a chain block's ``output`` made directly (the body),
    its inputs prebuilt, less the cost of the bare loop around the calls."""
    from gaitflow.solvers.compile import CompiledSystem
    system = CompiledSystem(user_chain_diagram(n, 1.0), STEP)
    ctx = system.new_context(0)
    calls = [(blk.output, blk.Inputs(0.5), st) for blk, st in zip(system.blocks, ctx.states)
             if blk.type_name == "bench.UserGain"]

    def timed(body: bool) -> float:
        best = math.inf
        for _ in range(repeats):
            t0 = time.process_time()
            if body:
                for _ in range(rounds):
                    for out, u, st in calls:
                        out(0.0, u, None, st)
            else:
                for _ in range(rounds):
                    for _out, _u, _st in calls:
                        pass
            best = min(best, time.process_time() - t0)
        return best

    return (timed(True) - timed(False)) / (rounds * len(calls))


def print_user_chain(args) -> bool:
    """The user-block chain: gaitflow's cost per evaluation of a plain-Python block beyond
    the block's own body, against PathSim's chain of built-in Amplifiers (same run)."""
    from gaitflow.solvers.simulate import simulate
    n = 100
    print(f"\nUser-defined blocks: Sine -> {n} bench.UserGain (a Block subclass with a plain Python output, no "
          f"template: called, not inlined) -> Integrator, rk4, {args.duration:g} s; PathSim: the same chain of its "
          f"built-in Amplifier, RK4, {args.peer_duration_small:g} s. CPU time, median of the repeats, interleaved:")
    case = Case("gain", n)
    gf_cpu, gf_evals, ps_cpu, ps_evals, body = [], 0, [], 0, []
    exact = case.input_integral(args.duration) * math.prod(2.0 if i % 2 == 0 else 0.5 for i in range(n))
    final = None
    for _ in range(args.repeats):
        d = user_chain_diagram(n, args.duration)
        with Clock() as clock:
            res = simulate(d, solver="rk4", duration=args.duration, step=STEP, progress=False)
        gf_cpu.append(clock.cpu)
        gf_evals, final = int(res.block_evaluations), float(res["integ.y"][-1])
        body.append(user_body_cost(n))
        if "pathsim" not in args.skip and len(ps_cpu) < args.peer_repeats:
            run = pathsim_run(case, "RK4", args.peer_duration_small, None)
            ps_cpu.append(run.cpu_s)
            ps_evals = run.evals
    system_evals = gf_evals
    per_eval = statistics.median(gf_cpu) / system_evals * 1e6
    body_us = statistics.median(body) * 1e6
    # the chain's user blocks are n of the n + 2 blocks; the Sine and the Integrator are inlined
    # (tens of ns): their share is charged to the user blocks, which only overstates the overhead
    overhead = per_eval * (n + 2) / n - body_us
    print(f"  gaitflow rk4: {per_eval:.4f} us per block evaluation ({system_evals} evaluations), of which the "
          f"block's body (its output called directly) {body_us:.4f} us")
    print(f"  => executor overhead per user-block evaluation: {overhead:.4f} us  (goal: at most 1 us)   "
          f"|final err| {abs(final - exact):.1e}")
    if ps_cpu:
        ps = statistics.median(ps_cpu) / ps_evals * 1e6
        print(f"  PathSim RK4 (built-in Amplifier): {ps:.4f} us per block evaluation: {ps / per_eval:.1f}x gaitflow's "
              f"user-block evaluation (body included)")
    return overhead <= 1.0


# ---- the benchmark ----------------------------------------------------------------------------

FRAMEWORKS = {
    # framework: [(solver, gaitflow solver it is compared with)]
    "gaitflow": [("rk4", "rk4"), ("euler", "euler")],
    "pathsim": [("RK4", "rk4"), ("Euler", "euler")],
    "bdsim": [("RK45", "rk4")],
}
RUNNERS = {"gaitflow": gaitflow_run, "pathsim": pathsim_run, "bdsim": bdsim_run}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="short peer runs and fewer repeats: about a minute in all")
    p.add_argument("--repeats", type=int, default=None,
                   help="timed repeats per gaitflow configuration (default 7, quick 3)")
    p.add_argument("--peer-repeats", type=int, default=None,
                   help="timed repeats per PathSim/bdsim configuration (default 3, quick 1)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    p.add_argument("--peer-duration", type=float, default=None,
                   help="simulated seconds for PathSim/bdsim at N >= --large-n (default 1, quick 0.1)")
    p.add_argument("--peer-duration-small", type=float, default=None,
                   help="simulated seconds for PathSim/bdsim below --large-n (default --duration, quick 1)")
    p.add_argument("--large-n", type=int, default=1000, help="chain length from which --peer-duration applies")
    p.add_argument("--sizes", default="10,100,1000", help="chain lengths N (default 10,100,1000)")
    p.add_argument("--skip", default="", help="comma-separated frameworks to leave out: pathsim, bdsim")
    p.add_argument("--user-only", action="store_true",
                   help="only the chain of user-defined blocks against PathSim (about a minute)")
    a = p.parse_args(argv)
    a.repeats = a.repeats or (3 if a.quick else 7)
    a.peer_repeats = a.peer_repeats or (1 if a.quick else 3)
    if a.peer_duration is None:
        a.peer_duration = 0.1 if a.quick else 1.0
    if a.peer_duration_small is None:
        a.peer_duration_small = 1.0 if a.quick else a.duration
    a.sizes = [int(s) for s in a.sizes.split(",") if s]
    a.skip = {s.strip() for s in a.skip.split(",") if s.strip()}
    if not a.skip <= {"pathsim", "bdsim"}:
        p.error("--skip takes pathsim and/or bdsim (gaitflow is the reference)")
    return a


def duration_for(framework: str, case: Case, args) -> float:
    if framework == "gaitflow":
        return args.duration
    if case.kind != "teaching" and case.n >= args.large_n:
        return args.peer_duration
    return args.peer_duration_small


def fmt_time(s: float) -> str:
    return f"{s * 1e3:9.1f} ms" if s < 10 else f"{s:9.2f} s "


def main(argv=None) -> int:
    args = parse_args(argv)
    from gaitflow.diagrams.model.loader import load_diagram
    d = load_diagram(str(TEACHING))
    teaching = Teaching(float(d.blocks["kp"].p.k), float(d.blocks["kd"].p.k))
    _check_exact(teaching)

    frameworks = [f for f in FRAMEWORKS if f not in args.skip]
    cases = [Case("teaching")] + [Case(kind, n) for kind in ("gain", "gain+sat") for n in args.sizes]
    versions = {"gaitflow": "editable"}
    for name in frameworks[1:]:
        mod = __import__(name)
        versions[name] = getattr(mod, "__version__", "?")
    print(f"gaitflow executor benchmark  (python {platform.python_version()}, numpy {np.__version__}, "
          + ", ".join(f"{k} {v}" for k, v in versions.items() if k != "gaitflow")
          + f"; {os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())})")
    print(f"step {STEP:g} s; gaitflow simulates {args.duration:g} s, median of {args.repeats}; peers median of "
          f"{args.peer_repeats}, simulating {args.peer_duration_small:g} s (N < {args.large_n}) and "
          f"{args.peer_duration:g} s (N >= {args.large_n})")
    print(f"teaching loop: u = {teaching.u:.4g}, w = {teaching.w:.4g} (kp = {teaching.kp:.6g}, kd = {teaching.kd:.6g})")
    sys.stdout.flush()
    if args.user_only:
        met = print_user_chain(args)
        print(f"\nload average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
        return 0 if met else 1

    rows: list[Row] = []
    checks: list[str] = []
    for case in cases:
        for fw in frameworks:
            for solver, _ in FRAMEWORKS[fw]:
                dur = duration_for(fw, case, args)
                row = Row(fw, solver, case, dur)
                if fw == "gaitflow":
                    row.count_check = gaitflow_count_check(case, solver)
                elif fw == "pathsim":
                    row.count_check = pathsim_count_check(case, solver, teaching)
                else:
                    row.count_check = bdsim_count_check(case, solver, teaching)
                if not row.count_check.startswith("ok"):
                    checks.append(f"{fw} {solver} {case.label} N={case.n}: {row.count_check}")
                n_rep = args.repeats if fw == "gaitflow" else args.peer_repeats
                for _ in range(n_rep):
                    row.runs.append(RUNNERS[fw](case, solver, dur, teaching))
                rows.append(row)
                print(f"  {fw:8s} {solver:5s} {case.label:8s} N={case.n:<5d} {fmt_time(row.wall)}  "
                      f"{row.us_per_eval:8.4f} us/eval (cpu {row.cpu_us_per_eval:.4f})   [count {row.count_check}]", flush=True)

    print_table(rows, args, teaching)
    print_growth(rows, args)
    goal = print_goal(rows, args)
    print_folding(args)
    user_met = print_user_chain(args)
    print(f"\nload average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
    if checks:
        print("\nCOUNT CHECK FAILURES:\n  " + "\n  ".join(checks))
    return 0 if goal is not False and user_met and not checks else 1


def _check_exact(teaching: Teaching) -> None:
    """Our closed-form step response against scipy.signal's, once."""
    from scipy import signal
    t = np.linspace(0.0, 10.0, 2001)
    sys_ = signal.lti([1.0], [1.0 / teaching.w ** 2, 2.0 * teaching.u / teaching.w, 1.0])
    _, y = signal.step(sys_, T=t)
    gap = float(np.max(np.abs(y - teaching.exact(t))))
    if gap > 1e-6:
        raise AssertionError(f"closed-form step response differs from scipy.signal.step by {gap:g}")


def reference(rows: list[Row], row: Row) -> Row | None:
    ref_solver = dict(FRAMEWORKS[row.framework])[row.solver]
    for r in rows:
        if r.framework == "gaitflow" and r.solver == ref_solver and r.case == row.case:
            return r
    return None


def print_table(rows: list[Row], args, teaching: Teaching) -> None:
    print()
    head = (f"{'framework':9s} {'solver':6s} {'diagram':8s} {'N':>5s} {'blocks':>6s} {'sim s':>6s} "
            f"{'wall (median)':>13s} {'(min)':>12s} {'wall @T':>12s} {'block evals':>12s} {'us/eval':>8s} "
            f"{'x gf/eval':>9s} {'x gf wall':>9s} {'cpu us/ev':>9s} {'x gf cpu':>8s} "
            f"{'final':>14s} {'|final err|':>11s} {'max|err|':>9s}")
    print(head)
    print("-" * len(head))
    last = None
    for row in rows:
        if last is not None and row.case != last:
            print()
        last = row.case
        ref = reference(rows, row)
        r0 = row.runs[0]
        exact = exact_final(row.case, teaching, r0.t_end)
        err = abs(statistics.median(r.final for r in row.runs) - exact)
        at_t = row.wall_at(args.duration)
        mark = "*" if row.duration != args.duration else " "
        if row.framework == "gaitflow" or ref is None:
            ratio_e, ratio_w, ratio_c = "", "", ""
        else:
            ratio_e = f"{row.us_per_eval / ref.us_per_eval:8.1f}x"
            ratio_w = f"{at_t / ref.wall:8.1f}x"
            ratio_c = f"{row.cpu_us_per_eval / ref.cpu_us_per_eval:7.1f}x"
        traj = f"{r0.traj_err:9.2e}" if r0.traj_err is not None else f"{'':9s}"
        print(f"{row.framework:9s} {row.solver:6s} {row.case.label:8s} {row.case.n or '':>5} {row.case.n_blocks:6d} "
              f"{row.duration:6g} {fmt_time(row.wall):>13s} {fmt_time(row.wall_min):>12s} {fmt_time(at_t):>11s}{mark} {row.evals:12d} "
              f"{row.us_per_eval:8.4f} {ratio_e:>9s} {ratio_w:>9s} {row.cpu_us_per_eval:9.4f} {ratio_c:>8s} "
              f"{r0.final:14.10g} {err:11.2e} {traj}")
    print("\nx gf/eval: the row's us per block evaluation / gaitflow's (rk4 for RK4 and RK45, euler for Euler).")
    print("x gf wall: the row's wall time at the full duration / gaitflow's; * = extrapolated linearly from")
    print("           the shorter simulated duration.  final / |final err|: value at the end time (teaching:")
    print("           step response; chains: prod(gains) x the integral of the input); max|err|: over the")
    print("           recorded trajectory (teaching loop).")
    print("cpu us/ev, x gf cpu: the same from process CPU time (less distorted when other work shares the cores).")
    print("gaitflow's wall time includes compiling the diagram; the peers' excludes their set-up.")



def print_growth(rows: list[Row], args) -> None:
    print("\nHow the cost grows with N (us per block evaluation; flat or falling = cost no worse than linear in N):")
    for fw in FRAMEWORKS:
        for solver, _ in FRAMEWORKS[fw]:
            for kind in ("gain", "gain+sat"):
                sel = [r for r in rows if r.framework == fw and r.solver == solver and r.case.kind == kind]
                if not sel:
                    continue
                parts = "  ".join(f"N={r.case.n}: {r.us_per_eval:.4f}" for r in sel)
                grow = sel[-1].us_per_eval / sel[0].us_per_eval
                wall = "  ".join(f"{r.wall_at(args.duration) * 1e3:.0f}" for r in sel)
                verdict = ""
                if fw == "gaitflow":
                    verdict = "  ok (no worse than linear)" if grow <= 1.10 else "  GROWS FASTER THAN LINEAR"
                print(f"  {fw:8s} {solver:5s} {kind:8s}  {parts}   N={sel[-1].case.n}/N={sel[0].case.n}: "
                      f"{grow:.2f}x   (wall ms: {wall}){verdict}")


def print_folding(args) -> None:
    """The brief's constant-input chain, in gaitflow only: folded into the constant group."""
    from gaitflow.solvers.simulate import simulate
    print("\nConstant input (Constant(1) -> gain+sat chain -> Integrator), gaitflow only: the chain is in the")
    print("constant rate group, evaluated once and held; compare Result.block_evaluations with the evaluations made:")
    for n in args.sizes:
        case = Case("gain+sat", n, source="const")
        for solver in ("rk4", "euler"):
            made, reported, how = gaitflow_recount(case, solver, args.duration)
            walls = []
            for _ in range(args.repeats):
                d, out = gaitflow_diagram(case, args.duration)
                with Clock() as clock:
                    res = simulate(d, solver=solver, duration=args.duration, step=STEP, progress=False)
                walls.append(clock.wall)
            wall = statistics.median(walls)
            err = abs(float(res[out][-1]) - exact_final(case, None, float(res.t[-1])))
            print(f"  {solver:5s} N={n:<5d} wall {fmt_time(wall)}  reported {reported:9d} block evals "
                  f"({wall / reported * 1e6:.4f} us each), made {made:7d} ({wall / made * 1e6:.3f} us each); "
                  f"reported/made {reported / made:.1f}x  |final err| {err:.1e}")


def print_goal(rows: list[Row], args) -> bool | None:
    n = 100 if 100 in args.sizes else None
    sel = [r for r in rows if r.framework == "pathsim" and r.case.n == n]
    if n is None or not sel:
        return None
    print(f"\nGoal: gaitflow at least 5x faster per block evaluation than PathSim at N = {n}")
    met = True
    for r in sel:
        ref = reference(rows, r)
        ratio = r.us_per_eval / ref.us_per_eval
        ok = ratio >= 5.0
        met &= ok
        print(f"  {r.case.label:8s} PathSim {r.solver:5s} {r.us_per_eval:.3f} us vs gaitflow {ref.solver:5s} "
              f"{ref.us_per_eval:.4f} us: {ratio:.1f}x  {'met' if ok else 'NOT met'}"
              f"   (CPU time: {r.cpu_us_per_eval / ref.cpu_us_per_eval:.1f}x)")
    for r in (r for r in rows if r.framework == "bdsim" and r.case.n == n):
        ref = reference(rows, r)
        print(f"  {r.case.label:8s} bdsim   {r.solver:5s} {r.us_per_eval:.3f} us vs gaitflow {ref.solver:5s} "
              f"{ref.us_per_eval:.4f} us: {r.us_per_eval / ref.us_per_eval:.1f}x  (for reference)"
              f"   (CPU time: {r.cpu_us_per_eval / ref.cpu_us_per_eval:.1f}x)")
    print(f"  => goal {'MET' if met else 'NOT MET'}  (the issue's reference: PathSim ~2.2 us, bdsim ~3.6 us at N = 100)")
    return met


if __name__ == "__main__":
    sys.exit(main())
