"""The executor's cheap paths give what the plain ones gave: RK4's in-place sums bit for
bit, a derivative's array used as dX/dt (converted when it is not a float vector), the
Inputs of a derivative made once a step when all of them are held, the finiteness check,
an exception in a derivative located at the block, and logged vectors of every kind."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import Param
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.compile import CompiledSystem, _finite
from gaitflow.solvers.integrators import RK4
from gaitflow.solvers.simulate import simulate


def textbook_rk4(f, t, x, h, k1):
    h2 = 0.5 * h
    k2 = f(t + h2, x + h2 * k1)
    k3 = f(t + h2, x + h2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


@pytest.mark.parametrize("n", [1, 13, 40])
def test_rk4_gives_the_textbook_formula_bit_for_bit(n):
    """Random right-hand sides over 12 decades, the run's step (weights as arrays) and
    other lengths (an event's partial step: weights as floats): the same bits."""
    rng = np.random.default_rng(n)
    a = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-6, 6, size=(n, 1))

    def f(t, x):
        return a @ x + math.sin(t)

    integ = RK4()
    for h in (0.005, 0.005, 0.0013, 0.005, 1e-7):
        x = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, size=n)
        k1 = f(0.3, x)
        np.testing.assert_array_equal(integ.step(f, 0.3, x, h, k1), textbook_rk4(f, 0.3, x, h, k1))
    assert integ.nfev == 15


class Returns(Block):
    """Test-only: x' = what the parameter ``kind`` says, x(0) = (1, 2)."""

    params = (Param("kind", "str", "list", "what the derivative returns"),)
    inputs = (Port("u", ()),)
    outputs = (Port("y", (2,)),)
    kinds = {"list": lambda x: [-x[0], 1.0],
             "int": lambda x: np.array([-1, 2]),
             "scalar": lambda x: -0.5,
             "column": lambda x: -x.reshape(1, 2)}
    seen: list = []

    def initial_continuous_state(self):
        return np.array([1.0, 2.0])

    def output(self, t, u, x, s):
        return (x.copy(),)

    def derivative(self, t, u, x, s):
        Returns.seen.append((t, u))
        return Returns.kinds[self.p.kind](x)


if "test.Returns" not in all_blocks():
    register("test.Returns")(Returns)


def returns_diagram(kind: str, source: str = "discrete.ZeroOrderHold"):
    b = DiagramBuilder(f"returns_{kind}")
    b.add("c", "sources.Sine", amplitude=1.0, f=1.0)
    b.add("zoh", source, period=0.01) if source == "discrete.ZeroOrderHold" else b.add("zoh", source)
    b.add("p", "test.Returns", kind=kind)
    b.connect("c.y", "zoh.u")
    b.connect("zoh.y", "p.u")
    b.log("p.y")
    b.settings = b.settings.replace(duration=0.1, step=0.01, solver="rk4")
    return b.build()


@pytest.mark.parametrize("kind, exact", [
    ("list", lambda t: np.array([np.exp(-t), 2.0 + t])),           # x' = (-x0, 1)
    ("int", lambda t: np.array([1.0 - t, 2.0 + 2.0 * t])),          # ints become floats
    ("scalar", lambda t: np.array([1.0 - 0.5 * t, 2.0 - 0.5 * t])),  # a scalar is broadcast
    ("column", lambda t: np.array([np.exp(-t), 2.0 * np.exp(-t)])),  # a (1, 2) row is broadcast
])
def test_a_derivative_that_is_not_a_float_vector_is_converted(kind, exact):
    """The one block with state: its array is dX/dt when it is a float vector of the
    state's size; a list, ints, a scalar or a (1, n) row are converted as before."""
    r = simulate(returns_diagram(kind))
    assert r.status == "ok", r.message
    for t, y in zip(r.t, r["p.y"]):
        np.testing.assert_allclose(y, exact(t), rtol=1e-9)


@pytest.mark.parametrize("source, made_per_step", [("discrete.ZeroOrderHold", 1), ("math.Gain", 4)])
def test_held_inputs_of_a_derivative_are_made_once_a_step(source, made_per_step):
    """Inputs all held (a sampled source): the major step's derivative and the three RK4
    stages get one object, a new one at the next step. Inputs from a continuous-rate
    block (a gain of a sine) are made at every evaluation."""
    Returns.seen.clear()
    assert simulate(returns_diagram("list", source)).status == "ok"
    ids = [id(u) for t, u in Returns.seen]
    # a step's evaluations: its major step, then the three stages of the step that follows it
    counts = [len(set(ids[k:k + 4])) for k in range(0, len(ids) - 4, 4)]
    assert len(counts) == 10 and all(c == made_per_step for c in counts), counts
    assert len({ids[k] for k in range(0, len(ids), 4)}) == len(range(0, len(ids), 4))   # new at every step
    system = CompiledSystem(returns_diagram("list", source))
    assert ("_new(_In" in system.sources["deriv"]) == (made_per_step > 1)


def test_the_finiteness_check():
    """NaN and infinity anywhere, in numbers and arrays of every kind; finite values whose
    sum overflows are finite."""
    assert _finite(1.0) and _finite(3) and _finite(np.float32(2.0)) and _finite(True)
    assert not _finite(math.nan) and not _finite(-math.inf)
    big = np.full((4, 3), 1e308)
    assert _finite(big) and _finite(np.zeros((2, 2, 3))) and _finite(np.arange(5)) and _finite(np.ones(3, bool))
    for shape in [(), (1,), (4, 3), (2000,)]:
        for bad in (math.nan, math.inf, -math.inf):
            a = np.ones(shape)
            a.flat[-1] = bad
            assert not _finite(a), (shape, bad)
            assert not _finite(a.astype(np.float32)), (shape, bad)
    assert _finite([1.0, 2.0]) and not _finite([1.0, math.nan])


class Raises(Block):
    """Test-only: x' = -x, which raises from t = 0.05 on."""

    inputs = ()
    outputs = (Port("y", ()),)

    def initial_continuous_state(self):
        return np.array([1.0])

    def output(self, t, u, x, s):
        return (float(x[0]),)

    def derivative(self, t, u, x, s):
        if t >= 0.05:
            raise ZeroDivisionError("no")
        return -x


if "test.Raises" not in all_blocks():
    register("test.Raises")(Raises)


def test_an_exception_in_a_derivative_names_the_block():
    b = DiagramBuilder("raises")
    b.add("c", "sources.Constant", k=1.0)
    b.add("p", "test.Raises")
    b.log("p.y")
    b.settings = b.settings.replace(duration=0.1, step=0.01, solver="rk4")
    r = simulate(b.build())
    assert r.status == "failed"
    assert r.message.startswith("block 'p', t = 0.0") and "ZeroDivisionError: no" in r.message


class Emits(Block):
    """Test-only: a 3-vector output of a different kind at every step (uses the time)."""

    inputs = ()
    outputs = (Port("y", (3,)), Port("k", (2,), "int"))
    uses_time = True
    kinds = [lambda n: np.array([n, 1.0, 2.0]),             # a float vector: the fast path
             lambda n: [n, 1.0, 2.0],                        # a list
             lambda n: np.array([n, 1, 2]),                  # ints
             lambda n: np.array([[n, 1.0, 2.0]]),            # a (1, 3) row: broadcast
             lambda n: np.float32(n),                        # a scalar: broadcast
             lambda n: np.array([n, 1.0, 2.0], np.float32),  # another dtype
             lambda n: np.array([[n, 9.0], [1.0, 9.0], [2.0, 9.0]])[:, 0]]   # a strided view

    def output(self, t, u, x, s):
        n = int(round(t / 0.01))
        return Emits.kinds[n % len(Emits.kinds)](float(n)), np.array([n, 2 * n])


if "test.Emits" not in all_blocks():
    register("test.Emits")(Emits)


def test_a_logged_vector_is_what_a_row_write_gives_whatever_its_kind():
    """A logged vector is what numpy's row write makes of it: float vectors, lists, ints,
    rows and scalars to broadcast, other dtypes, strided views."""
    b = DiagramBuilder("emits")
    b.add("e", "test.Emits")
    b.log("e.y")
    b.log("e.k")
    b.settings = b.settings.replace(duration=0.5, step=0.01, solver="rk4")
    r = simulate(b.build())
    assert r.status == "ok", r.message
    n = np.arange(51)
    expected = np.column_stack([n, np.ones(51), 2.0 * np.ones(51)])
    expected[4::7] = n[4::7, None]     # the scalar, broadcast
    np.testing.assert_array_equal(r["e.y"], expected)
    np.testing.assert_array_equal(r["e.k"], np.column_stack([n, 2 * n]))
    assert r["e.k"].dtype == np.int64


def test_a_logged_vector_of_the_wrong_length_is_an_error():
    """As numpy's row write: a length-2 array into a 3-vector's row raises."""
    b = DiagramBuilder("short")
    b.add("e", "test.Emits")
    b.log("e.y")
    b.settings = b.settings.replace(duration=0.1, step=0.01, solver="rk4")
    d = b.build()
    kinds = Emits.kinds
    Emits.kinds = [lambda n: np.array([n, 1.0])]
    try:
        with pytest.raises(ValueError, match="could not broadcast"):
            simulate(d)
    finally:
        Emits.kinds = kinds
