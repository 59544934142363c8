"""The teaching loops of issue 13 side by side with PathSim: a PID loop and a bouncing ball.

Run:  python benchmarks/teaching.py [--repeats 5] [--bounces 10]
(about a minute on 2 busy cores.)

What is simulated, each at the shipped diagram's own duration and 1 ms step, RK4:

* ``pid``: ``diagrams/teaching/pid_mass_spring_damper.yaml``, a ``continuous.PID``
  C(s) = Kp + Ki/s + Kd s/(1 + s/N) on the plant P(s) = b/(m s^2 + c s + k), unit step
  set-point. Reference: python-control's ``step_response(feedback(C P, 1))`` on each
  framework's own output time grid (exact for a step: a matrix exponential per step).
  Figure: max |y - reference| over the trajectory.
* ``ball``: ``diagrams/teaching/bouncing_ball.yaml``, dropped from h0 with restitution e;
  the velocity resets to -e v when the height falls through zero. Analytic impact times:
  t1 = sqrt(2 h0/g), then flight k lasts e^k 2 sqrt(2 h0/g). Figure: max |event time -
  analytic| over the first ``--bounces`` impacts.

Every parameter is read from the gaitflow diagram, so both frameworks simulate the same
numbers. PathSim (0.27) builds each system with its public API:

* pid: ``Constant`` set-point, ``Adder("+-")``, ``PID(Kp, Ki, Kd, f_max=N)`` (its
  derivative filter s/(1 + s/f_max) is gaitflow's s/(1 + s/N)), ``TransferFunctionNumDen``,
  a ``Scope`` on the plant output; ``RK4``, ``dt`` = 1 ms, ``run(T, adaptive=False)``.
  The step at t = 0 is a Constant: on [0, T] the same signal, without an event source.
* ball: two ``Integrator`` blocks and a ``Constant(-g)``, with a ``ZeroCrossingDown``
  event on the height (gaitflow's ``reset: falling``) whose action is the one of
  PathSim's own example (examples/examples_event/example_bouncingball.py): height <- |h|,
  velocity <- -e v. ``RK4`` at a fixed 1 ms step: PathSim then records the event at the
  secant's zero within the step and applies the action to the state at the step's end
  (the event ``tolerance`` is consulted only by adaptive solvers). A third row runs the
  same ball with the adaptive ``RKDP54`` (``dt_max`` = 1 ms), where PathSim approaches the
  event by rescaling the step until |h| <= ``tolerance`` (``--tolerance``, default 1e-6,
  as in PathSim's example); it is informational, not a like-for-like ratio with RK4.

gaitflow runs through ``simulate(diagram, solver="rk4", step=1e-3)``; its ball events are
located within the step by regula falsi on the integrator's own step and the step
resumes there (``Result.crossing_times("velocity")``).

Wall time is the median of ``--repeats`` timed calls on a freshly built model each time:
gaitflow ``simulate()`` (including compiling the diagram), PathSim ``sim.run()`` (its
graph assembly is outside the timed call: gaitflow is charged for more, not less). The
frameworks' repeats are interleaved, so a change of the machine's load hurts both alike;
the load average is printed beside each row, and process CPU time beside wall time.
"""
from __future__ import annotations

import argparse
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
TEACHING = REPO / "diagrams" / "teaching"
PID_DIAGRAM = TEACHING / "pid_mass_spring_damper.yaml"
BALL_DIAGRAM = TEACHING / "bouncing_ball.yaml"
SOLVER = "rk4"


# ---- the two systems, read from the gaitflow diagrams -------------------------------------

@dataclass(frozen=True)
class PidLoop:
    """C(s) = Kp + Ki/s + Kd s/(1 + s/N) on P(s) = num/den, unit step, ``duration`` s."""

    kp: float
    ki: float
    kd: float
    n: float
    num: tuple[float, ...]
    den: tuple[float, ...]
    duration: float
    step: float

    @classmethod
    def from_diagram(cls, d) -> PidLoop:
        pid, plant, sp = d.blocks["pid"].p, d.blocks["plant"].p, d.blocks["setpoint"].p
        # The PathSim PID has no set-point weights and no limits: refuse a diagram that uses them.
        if (pid.b, pid.c, pid.y_min, pid.y_max, pid.I_start) != (1.0, 1.0, -np.inf, np.inf, 0.0):
            raise ValueError(f"{d.source}: the PID uses weights/limits the PathSim PID has not")
        if (float(sp.height), float(sp.start_time)) != (1.0, 0.0):
            raise ValueError(f"{d.source}: the set-point is not a unit step at t = 0")
        return cls(float(pid.Kp), float(pid.Ki), float(pid.Kd), float(pid.N),
                   tuple(float(v) for v in np.ravel(plant.b)), tuple(float(v) for v in np.ravel(plant.a)),
                   float(d.settings.duration), float(d.settings.step))

    def reference(self, t) -> np.ndarray:
        """python-control's step response of feedback(C P, 1) at the times ``t``."""
        import control
        s = control.tf("s")
        c = self.kp + self.ki / s + self.kd * s / (1 + s / self.n)
        p = control.tf(list(self.num), list(self.den))
        _, y = control.step_response(control.feedback(c * p, 1), T=np.asarray(t, dtype=float))
        return np.asarray(y, dtype=float)


@dataclass(frozen=True)
class Ball:
    """A ball dropped from ``h0`` under ``g``, restitution ``e``, for ``duration`` s."""

    h0: float
    g: float
    e: float
    duration: float
    step: float

    @classmethod
    def from_diagram(cls, d) -> Ball:
        b = d.blocks
        if float(b["velocity"].p.y_start) != 0.0:
            raise ValueError(f"{d.source}: the ball is not dropped from rest")
        return cls(float(b["height"].p.y_start), -float(b["gravity"].p.k), -float(b["rebound"].p.k),
                   float(d.settings.duration), float(d.settings.step))

    def impacts(self, n: int) -> np.ndarray:
        """The first ``n`` analytic impact times: t1 = sqrt(2 h0/g), flight k lasts e^k 2 t1."""
        t1 = math.sqrt(2.0 * self.h0 / self.g)
        return t1 + np.concatenate(([0.0], np.cumsum([self.e ** k * 2.0 * t1 for k in range(1, n)])))

    def rest_time(self) -> float:
        """Where the impacts accumulate (the sum of all flights): t1 (1 + 2 e/(1 - e))."""
        return math.sqrt(2.0 * self.h0 / self.g) * (1.0 + 2.0 * self.e / (1.0 - self.e))


# ---- one timed call ---------------------------------------------------------------------

@dataclass
class Run:
    wall_s: float
    cpu_s: float
    err: float                   # pid: max |y - reference|; ball: max |event time - analytic|
    events: int = 0              # ball: events recorded over the whole duration


@dataclass
class Row:
    system: str
    framework: str
    solver: str
    runner: object
    runs: list[Run] = field(default_factory=list)
    load: float = 0.0            # 1-minute load average after the row's last run

    @property
    def wall(self) -> float:
        return statistics.median(r.wall_s for r in self.runs)

    @property
    def cpu(self) -> float:
        return statistics.median(r.cpu_s for r in self.runs)


class Clock:
    """Wall and process-CPU time of a block of code."""

    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu
        return False


# ---- gaitflow ------------------------------------------------------------------------------

def gaitflow_simulate(path: Path, duration: float, step: float):
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    d = load_diagram(str(path))
    with Clock() as clock:
        res = simulate(d, duration=duration, solver=SOLVER, step=step, progress=False)
    if res.status != "ok":
        raise RuntimeError(f"gaitflow {path.name}: {res.status}: {res.message}")
    return res, clock


def gaitflow_pid(loop: PidLoop, args) -> Run:
    res, clock = gaitflow_simulate(PID_DIAGRAM, loop.duration, loop.step)
    err = float(np.max(np.abs(res["plant.y"] - loop.reference(res.t))))
    return Run(clock.wall, clock.cpu, err)


def gaitflow_ball(ball: Ball, args) -> Run:
    res, clock = gaitflow_simulate(BALL_DIAGRAM, ball.duration, ball.step)
    times = res.crossing_times("velocity")
    return Run(clock.wall, clock.cpu, event_error(times, ball, args.bounces, "gaitflow"), len(times))


def event_error(times, ball: Ball, n: int, who: str) -> float:
    times = np.asarray(times, dtype=float)
    if len(times) < n:
        raise RuntimeError(f"{who}: only {len(times)} impacts in {ball.duration:g} s, {n} wanted")
    return float(np.max(np.abs(times[:n] - ball.impacts(n))))


# ---- PathSim -------------------------------------------------------------------------------

def pathsim_pid(loop: PidLoop, args) -> Run:
    from pathsim import Connection, Simulation
    from pathsim.blocks import PID, Adder, Constant, Scope, TransferFunctionNumDen
    from pathsim.solvers import RK4
    setpoint, error = Constant(1.0), Adder("+-")
    pid = PID(Kp=loop.kp, Ki=loop.ki, Kd=loop.kd, f_max=loop.n)
    plant, scope = TransferFunctionNumDen(Num=list(loop.num), Den=list(loop.den)), Scope()
    connections = [Connection(setpoint, error[0]), Connection(plant, error[1], scope),
                   Connection(error, pid), Connection(pid, plant)]
    sim = Simulation([setpoint, error, pid, plant, scope], connections, dt=loop.step, Solver=RK4, log=False)
    with Clock() as clock:
        sim.run(loop.duration, adaptive=False)
    t, (y,) = scope.read()
    err = float(np.max(np.abs(np.asarray(y) - loop.reference(t))))
    return Run(clock.wall, clock.cpu, err)


def pathsim_ball(ball: Ball, args, adaptive: bool = False) -> Run:
    from pathsim import Connection, Simulation
    from pathsim.blocks import Constant, Integrator
    from pathsim.events import ZeroCrossingDown
    from pathsim.solvers import RK4, RKDP54
    height, velocity, gravity = Integrator(ball.h0), Integrator(0.0), Constant(-ball.g)

    def func_evt(t):
        *_, h = height()
        return h

    def func_act(t):                       # as in PathSim's bouncing-ball example
        *_, h = height()
        *_, v = velocity()
        height.engine.set(abs(h))
        velocity.engine.set(-ball.e * v)

    impact = ZeroCrossingDown(func_evt=func_evt, func_act=func_act, tolerance=args.tolerance)
    extra = {"dt_max": ball.step} if adaptive else {}
    sim = Simulation([height, velocity, gravity], [Connection(gravity, velocity), Connection(velocity, height)],
                     [impact], dt=ball.step, Solver=RKDP54 if adaptive else RK4, log=False, **extra)
    with Clock() as clock:
        sim.run(ball.duration, adaptive=adaptive)
    times = list(impact)
    return Run(clock.wall, clock.cpu, event_error(times, ball, args.bounces, "PathSim"), len(times))


def pathsim_ball_adaptive(ball: Ball, args) -> Run:
    return pathsim_ball(ball, args, adaptive=True)


# ---- the benchmark ----------------------------------------------------------------------------

def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=5, help="timed runs per row, the median is shown (default 5)")
    p.add_argument("--bounces", type=int, default=10, help="impacts compared with the analytic times (default 10)")
    p.add_argument("--tolerance", type=float, default=1e-6,
                   help="PathSim's ZeroCrossing tolerance (used by its adaptive row; default 1e-6)")
    a = p.parse_args(argv)
    if a.repeats < 1 or a.bounces < 1:
        p.error("--repeats and --bounces must be at least 1")
    return a


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def fmt_time(s: float) -> str:
    return f"{s * 1e3:8.1f} ms"


def main(argv=None) -> int:
    args = parse_args(argv)
    import control
    import pathsim

    from gaitflow.diagrams.model.loader import load_diagram
    loop = PidLoop.from_diagram(load_diagram(str(PID_DIAGRAM)))
    ball = Ball.from_diagram(load_diagram(str(BALL_DIAGRAM)))

    print(f"gaitflow teaching benchmark  (python {platform.python_version()}, numpy {np.__version__}, "
          f"pathsim {pathsim.__version__}, control {control.__version__}; {os.cpu_count()} CPUs, "
          f"load average {load()})")
    print(f"pid:  Kp {loop.kp:g}, Ki {loop.ki:g}, Kd {loop.kd:g}, N {loop.n:g} on {list(loop.num)}/{list(loop.den)}, "
          f"unit step, {loop.duration:g} s at {loop.step:g} s")
    print(f"ball: h0 {ball.h0:g} m, g {ball.g:g}, e {ball.e:g}, {ball.duration:g} s at {ball.step:g} s; "
          f"first {args.bounces} impacts (analytic t{args.bounces} = {ball.impacts(args.bounces)[-1]:.6f} s); "
          f"PathSim event tolerance {args.tolerance:g}")
    print(f"median of {args.repeats} runs, the frameworks' runs interleaved")
    sys.stdout.flush()

    systems = {
        "pid": (loop, [Row("pid", "gaitflow", "rk4", gaitflow_pid), Row("pid", "pathsim", "RK4", pathsim_pid)]),
        "ball": (ball, [Row("ball", "gaitflow", "rk4", gaitflow_ball), Row("ball", "pathsim", "RK4", pathsim_ball),
                        Row("ball", "pathsim", "RKDP54", pathsim_ball_adaptive)]),
    }
    for model, rows in systems.values():
        for _ in range(args.repeats):
            for row in rows:
                row.runs.append(row.runner(model, args))
                row.load = os.getloadavg()[0]
    print_table([row for _, rows in systems.values() for row in rows], args, ball)
    print(f"\nload average at the end: {load()} ({os.cpu_count()} CPUs)")
    return 0


def print_table(rows: list[Row], args, ball: Ball) -> None:
    print()
    head = (f"{'system':6s} {'framework':9s} {'solver':7s} {'wall (median)':>13s} {'(min)':>11s} {'cpu':>11s} "
            f"{'x gaitflow':>10s} {'x cpu':>6s} {'max |error|':>11s}  {'of':28s} {'events':>6s} {'load 1m':>7s}")
    print(head)
    print("-" * len(head))
    last = None
    for row in rows:
        if last is not None and row.system != last:
            print()
        last = row.system
        ref = next(r for r in rows if r.system == row.system and r.framework == "gaitflow")
        ratio = "" if row is ref else f"{row.wall / ref.wall:9.2f}x"
        ratio_cpu = "" if row is ref else f"{row.cpu / ref.cpu:5.2f}x"
        err = max(r.err for r in row.runs)
        what = "y vs control.step_response" if row.system == "pid" else f"first {args.bounces} impact times"
        events = str(row.runs[0].events) if row.system == "ball" else ""
        print(f"{row.system:6s} {row.framework:9s} {row.solver:7s} {fmt_time(row.wall):>13s} "
              f"{fmt_time(min(r.wall_s for r in row.runs)):>11s} {fmt_time(row.cpu):>11s} {ratio:>10s} "
              f"{ratio_cpu:>6s} {err:11.2e}  {what:28s} {events:>6s} {row.load:7.2f}")
    print("\nx gaitflow: the row's median wall time / gaitflow's (x cpu: the same from process CPU time).")
    print("gaitflow's time includes compiling the diagram; PathSim's excludes building its Simulation.")
    print("max |error|: the largest over the runs. events: impacts recorded over the whole duration (the ball")
    print(f"comes to rest at t = {ball.rest_time():.4f} s; what each framework does after that differs).")
    print("pathsim RKDP54: adaptive, dt_max = step, event located to |h| <= tolerance; for reference only.")


if __name__ == "__main__":
    sys.exit(main())
