"""A block that steps its own continuous state (Block.fused_step): the Stepper takes its
step instead of the integrator's exactly where that is all of the step, once a step,
with the integrator's bits and evaluation count; everywhere else the integrator steps."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port, SampleTime
from gaitflow.blocks.framework.params import Param
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.session import Session
from gaitflow.solvers.simulate import Stepper, simulate

STEPS: list[float] = []   # the times the test block's own step was called at


class Stairs(Block):
    """Test-only: sampled every 0.03 s, outputs (n, -n / 2, 1) at its n-th hit."""

    outputs = (Port("y", (3,)),)
    uses_time = True

    def sample_time(self):
        return SampleTime(0.03)

    def output(self, t, u, x, s):
        n = round(t / 0.03)
        return (np.array([n, -0.5 * n, 1.0]),)


class Leak(Block):
    """Test-only: x' = u - rate x (3 states); its own RK4 step is RK4.step's operations
    written out (the same bits), recording when it is called."""

    params = (Param("rate", "float", 2.0, "leak rate", "1/s"),)
    inputs = (Port("u", (3,)),)
    outputs = (Port("y", (3,)),)
    feedthrough = False

    def initial_continuous_state(self):
        return np.array([1.0, 0.0, -1.0])

    def output(self, t, u, x, s):
        return (x.copy(),)

    def derivative(self, t, u, x, s):
        return u.u - self.p.rate * x

    def fused_step(self, solver):
        if solver != "rk4":
            return None
        rate = self.p.rate

        def step(t, x, h, k1, u, s):
            STEPS.append(t)
            h2 = 0.5 * h
            k2 = u.u - rate * (k1 * h2 + x)
            k3 = u.u - rate * (k2 * h2 + x)
            k4 = u.u - rate * (k3 * h + x)
            total = k2 + k3
            return ((total + total + k1 + k4) * (h / 6.0)) + x
        return step


class PlainLeak(Leak):
    """Test-only: Leak without a step of its own (the integrator steps it)."""

    def fused_step(self, solver):
        return None


for _name, _cls in (("test.Stairs", Stairs), ("test.Leak", Leak), ("test.PlainLeak", PlainLeak)):
    if _name not in all_blocks():
        register(_name)(_cls)


def leak_diagram(leak: str = "test.Leak", extra: str | None = None, solver: str = "rk4"):
    """stairs (sampled) -> leak; ``extra``: another block that keeps the leak's own step out."""
    b = DiagramBuilder("own_step")
    b.add("stairs", "test.Stairs")
    b.add("leak", leak)
    b.log("leak.y")
    if extra == "continuous source":   # a continuous-rate block between: deriv evaluates it too
        b.add("wave", "sources.Sine")
        b.add("mix", "math.Sum", signs="++")
        b.connect("stairs.y", "mix.u1")
        b.connect("wave.y", "mix.u2")
        b.connect("mix.y", "leak.u")
    else:
        b.connect("stairs.y", "leak.u")
    if extra == "second state":
        b.add("one", "sources.Constant", k=1.0)
        b.add("clock", "continuous.Integrator")
        b.connect("one.y", "clock.u")
        b.log("clock.y")
    if extra == "events":
        b.add("wave", "sources.Sine")
        b.add("relay", "nonlinear.Relay", u_on=0.5, u_off=-0.5, period=0.0)
        b.connect("wave.y", "relay.u")
        b.log("relay.y")
    b.settings = b.settings.replace(duration=0.6, step=0.01, solver=solver)
    return b.build()


def _same_run(a, b):
    assert a.status == b.status == "ok", (a.message, b.message)
    assert set(a.signals) == set(b.signals)
    for key in a.signals:
        assert a[key].tobytes() == b[key].tobytes(), key
    assert (a.steps, a.nfev, a.block_evaluations) == (b.steps, b.nfev, b.block_evaluations)


def test_a_block_that_steps_itself_is_stepped_once_a_step_with_the_integrators_bits():
    STEPS.clear()
    own = simulate(leak_diagram())
    assert STEPS == [n * 0.01 for n in range(60)]          # every step, by the block, at t_n
    plain = simulate(leak_diagram("test.PlainLeak"))
    _same_run(own, plain)
    assert own.nfev == 1 + 60 * 4                            # k1 at 61 major steps, 3 stages each of 60
    # and the step is right: between hits x' = u - 2 x with u held; x(0.03) from x(0) exactly
    x0, u = np.array([1.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])
    exact = u / 2 + (x0 - u / 2) * np.exp(-2 * 0.03)
    np.testing.assert_allclose(own["leak.y"][3], exact, rtol=0, atol=1e-9)


@pytest.mark.parametrize("extra", ["continuous source", "second state", "events"])
def test_the_own_step_is_not_taken_where_it_is_not_all_of_the_step(extra):
    system = CompiledSystem(leak_diagram(extra=extra))
    assert system.blocks[system.index["leak"]].fused_step("rk4") is not None   # offered, not taken
    assert system.own_step("rk4") is None
    STEPS.clear()
    stepper = Stepper(system, "rk4", None, 1)
    stepper.advance(30)
    assert stepper.own is None and STEPS == [] and stepper.status == "ok", stepper.message
    # (the events' root finding evaluates more within the steps where the relay switches)
    assert stepper.integ.nfev == 30 * 3 if extra != "events" else stepper.integ.nfev > 30 * 3


def test_the_block_chooses_its_solvers():
    system = CompiledSystem(leak_diagram(solver="euler"))
    assert system.own_step("euler") is None and system.own_step("rk4") is not None


def test_a_session_changed_mid_run_takes_the_new_blocks_own_step():
    """In slices, with the rate changed between them: what the integrator's session gives
    (the new block's step acts from just after the change)."""
    runs = {}
    for leak in ("test.Leak", "test.PlainLeak"):
        STEPS.clear()
        s = Session(leak_diagram(leak))
        s.advance_to(0.17)
        s.set("leak.rate", 5.0)
        s.advance_to(0.6)
        runs[leak] = s.result()
        assert s.stepper.integ.nfev == 60 * 3
        assert len(STEPS) == (60 if leak == "test.Leak" else 0)
    _same_run(runs["test.Leak"], runs["test.PlainLeak"])
    slow = simulate(leak_diagram())["leak.y"]
    assert runs["test.Leak"]["leak.y"][:18].tobytes() == slow[:18].tobytes()
    assert not np.array_equal(runs["test.Leak"]["leak.y"][18:], slow[18:])
