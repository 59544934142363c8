"""Tier 2: the executor. Multi-rate holds, unit delays, contexts, NaN reports, seeds."""
from __future__ import annotations

import re
import textwrap

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.framework.params import Param
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.integrators import RK4
from gaitflow.solvers.simulate import HitTable, sample_hits, simulate


class Noise(Block):
    """Test-only: a standard normal sample drawn from the block's own stream at each hit."""

    params = (Param("period", "float", 0.01, "sample period", "s"),)
    outputs = (Port("y", (), doc="the last sample"),)
    discrete_states = (State("sample", doc="the last sample"),)
    feedthrough = False

    def sample_time(self):
        return SampleTime(self.p.period)

    def initial_discrete_state(self):
        return {"sample": np.array(0.0)}

    def output(self, t, u, x, s):
        return (float(s.d["sample"]),)

    def update(self, t, u, x, s):
        return {"sample": np.array(s.rng.standard_normal())}


if "test.Noise" not in all_blocks():
    register("test.Noise")(Noise)


def write(tmp_path, text: str, name: str = "d.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def where(path, needle: str) -> str:
    """``path:line:col`` (1-based) of the first occurrence of needle in the file."""
    text = path.read_text()
    i = text.index(needle)
    line = text.count("\n", 0, i) + 1
    return f"{path}:{line}:{i - (text.rfind(chr(10), 0, i) + 1) + 1}"


# ---- multi-rate ------------------------------------------------------------------------
def zoh_diagram(period=0.01, offset=0.0):
    b = DiagramBuilder("zoh")
    b.add("sig", "sources.Sine", amplitude=1.0, f=3.0, offset=0.5)
    b.add("zoh", "discrete.ZeroOrderHold", period=period, offset=offset)
    b.add("area", "continuous.Integrator")
    b.connect("sig.y", "zoh.u")
    b.connect("zoh.y", "area.u")
    for p in ("sig.y", "zoh.y", "area.y"):
        b.log(p)
    b.settings = b.settings.replace(duration=0.5, step=0.001)
    return b.build()


def test_zero_order_hold_holds_exactly_between_hits():
    r = simulate(zoh_diagram())
    u, y = r["sig.y"], r["zoh.y"]
    n = np.arange(len(y))
    np.testing.assert_array_equal(y, u[(n // 10) * 10])          # the sample of the last hit
    changes = np.flatnonzero(np.diff(y)) + 1
    assert len(changes) > 40 and np.all(changes % 10 == 0)       # only at multiples of 10 steps


def test_zero_order_hold_with_an_offset():
    r = simulate(zoh_diagram(0.01, 0.005))
    u, y = r["sig.y"], r["zoh.y"]
    n = np.arange(5, len(y))
    np.testing.assert_array_equal(y[5:], u[5 + ((n - 5) // 10) * 10])
    assert np.all((np.flatnonzero(np.diff(y[5:])) + 6) % 10 == 5)


def test_the_continuous_plant_sees_the_held_value():
    """Between hits every integrator stage reads the held sample: the integral of a
    staircase is exact, a sum of held values times the step."""
    r = simulate(zoh_diagram())
    y, area = r["zoh.y"], r["area.y"]
    exact = np.concatenate([[0.0], np.cumsum(y[:-1]) * 0.001])
    np.testing.assert_allclose(area, exact, rtol=0, atol=1e-12)


def test_the_hit_table_gives_the_hits_of_the_rule():
    """The stepper looks the sample hits up in a table that repeats with the least common
    multiple of the periods; step by step it must give what the rule gives, offsets and
    all, also where the table is too long to keep."""
    b = DiagramBuilder("rates")
    b.add("sig", "sources.Sine", amplitude=1.0, f=3.0)
    for name, period, offset in (("a", 0.004, 0.003), ("c", 0.006, 0.0), ("d", 0.01, 0.007)):
        b.add(name, "discrete.ZeroOrderHold", period=period, offset=offset)
        b.connect("sig.y", f"{name}.u")
    b.settings = b.settings.replace(duration=0.1, step=0.001)
    system = CompiledSystem(b.build())
    for limit in (4096, 10):
        table = HitTable(system, limit)
        assert table.start == 7 and table.period == 60 and (table.table is None) == (limit == 10)
        for n in range(300):
            assert table(n) == sample_hits(system, n), n
    assert sum(HitTable(system)(n)[0] for n in range(3, 3 + 60)) == 15    # a every 4 steps


def test_unit_delay_delays_by_one_sample():
    b = DiagramBuilder("delay")
    b.add("sig", "sources.Ramp", height=1.0, duration=1.0)
    b.add("d", "discrete.UnitDelay", period=0.01, y_start=-1.0)
    b.connect("sig.y", "d.u")
    b.log("sig.y")
    b.log("d.y")
    b.settings = b.settings.replace(duration=0.3, step=0.001)
    r = simulate(b.build())
    u, y = r["sig.y"], r["d.y"]
    np.testing.assert_array_equal(y[:10], -1.0)                  # y_start before the first update
    for n in range(10, len(y)):
        k = n // 10                                              # the current sample
        assert y[n] == u[(k - 1) * 10], n                        # ... outputs the previous one


def test_unit_delay_breaks_a_feedback_loop():
    """y(k) = y(k-1) + 0.5 through Sum and UnitDelay: a counter, no algebraic loop."""
    b = DiagramBuilder("counter")
    b.add("c", "sources.Constant", k=0.5)
    b.add("s", "math.Sum", signs="++")
    b.add("d", "discrete.UnitDelay", period=0.01)
    b.connect("c.y", "s.u1")
    b.connect("d.y", "s.u2")
    b.connect("s.y", "d.u")
    b.log("d.y")
    b.settings = b.settings.replace(duration=0.1, step=0.01)
    r = simulate(b.build())
    np.testing.assert_allclose(r["d.y"], 0.5 * np.arange(11))


def test_a_period_that_is_not_a_multiple_of_the_step_is_refused(tmp_path):
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          z: {type: discrete.ZeroOrderHold, params: {period: 0.0015}}
        connections: [c.y -> z.u]
        simulation: {duration: 1.0, step: 0.001}
    """)
    d = load_diagram(path)
    with pytest.raises(GaitflowError) as info:
        CompiledSystem(d)
    assert info.value.format() == (
        f"{path}:3:3: error: block 'z': sample period 0.0015 s (offset 0 s) is not a whole number "
        f"of steps of 0.001 s\n  hint: make the period a multiple of simulation.step")


def test_an_offset_that_is_not_a_multiple_of_the_step_is_refused():
    with pytest.raises(GaitflowError, match=r"offset 0.0005 s\) is not a whole number of steps"):
        CompiledSystem(zoh_diagram(0.01, 0.0005))


def test_adaptive_solver_refuses_a_diagram_with_a_discrete_block(tmp_path):
    with pytest.raises(GaitflowError) as info:
        simulate(zoh_diagram(), solver="RK45")
    assert "solver RK45 is for continuous-only diagrams; sampled blocks: zoh" in str(info.value)
    assert "fixed-step solver" in info.value.hint
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          z: {type: discrete.ZeroOrderHold}
        connections: [c.y -> z.u]
        simulation: {duration: 1.0, solver: DOP853}
    """)
    with pytest.raises(GaitflowError) as info:
        simulate(load_diagram(path))
    assert where(path, "DOP853") == f"{path}:5:37"
    assert info.value.format() == (f"{path}:5:37: error: solver DOP853 is for continuous-only diagrams; "
                                   f"sampled blocks: z\n  hint: use a fixed-step solver (rk4, euler, semi_implicit_euler)")


def test_unknown_solver_is_refused(tmp_path):
    with pytest.raises(GaitflowError, match="unknown solver 'rk5'") as info:
        simulate(zoh_diagram(), solver="rk5")
    assert "did you mean rk4" in info.value.hint


# ---- contexts --------------------------------------------------------------------------
def busy_diagram(seed=0):
    """Continuous state, a unit delay, a hold and a random stream in one loop."""
    b = DiagramBuilder("busy")
    b.add("noise", "test.Noise", period=0.01)
    b.add("sig", "sources.Sine", f=2.0)
    b.add("s", "math.Sum", signs="++-")
    b.add("lag", "continuous.FirstOrder", T=0.05)
    b.add("d", "discrete.UnitDelay", period=0.02)
    b.add("zoh", "discrete.ZeroOrderHold", period=0.005)
    b.connect("noise.y", "s.u1")
    b.connect("sig.y", "s.u2")
    b.connect("d.y", "s.u3")
    b.connect("s.y", "lag.u")
    b.connect("lag.y", "zoh.u")
    b.connect("zoh.y", "d.u")
    for p in ("noise.y", "lag.y", "d.y", "zoh.y"):
        b.log(p)
    b.settings = b.settings.replace(duration=0.4, step=0.001, seed=seed)
    return b.build()


def test_the_same_compiled_system_runs_twice_the_same():
    d = busy_diagram()
    system = CompiledSystem(d)
    a, b = simulate(d, system=system), simulate(d, system=system)
    assert a.status == b.status == "ok"
    for key in a.signals:
        np.testing.assert_array_equal(a[key], b[key])
    assert np.std(a["noise.y"]) > 0.5 and np.ptp(a["d.y"]) > 0   # the run does something


def _advance(system, ctx, integ, n_from, n_to):
    """Step a context by hand, as the executor does: outputs at hits, held between."""
    h = system.step
    f = lambda t, x: system.deriv(t, x, ctx.states, ctx.held)  # noqa: E731
    for n in range(n_from, n_to):
        t = n * h
        uh = [n >= g.offset_steps and (n - g.offset_steps) % g.period_steps == 0 for g in system.groups]
        oh = [True] * len(uh) if n == 0 else uh
        k1 = system.major(t, ctx.x, ctx.states, ctx.held, oh, uh, [], -1)
        ctx.x = integ.step(f, t, ctx.x, h, k1)
        ctx.t = t + h


def test_two_contexts_side_by_side_are_independent():
    d = busy_diagram()
    system = CompiledSystem(d)
    a, b = system.new_context(seed=1), system.new_context(seed=2)
    ia, ib = RK4(), RK4()
    for n in range(0, 300, 7):   # interleaved, in uneven slices
        _advance(system, a, ia, n, min(n + 7, 300))
        _advance(system, b, ib, n, min(n + 7, 300))
    alone_a, alone_b = system.new_context(seed=1), system.new_context(seed=2)
    _advance(system, alone_a, RK4(), 0, 300)
    _advance(system, alone_b, RK4(), 0, 300)
    np.testing.assert_array_equal(a.x, alone_a.x)
    np.testing.assert_array_equal(b.x, alone_b.x)
    assert not np.array_equal(a.x, b.x)   # different seeds: different noise
    # and the executor's own run agrees with the hand-stepped one
    r = simulate(d, system=system, seed=1, duration=0.3)
    assert r["lag.y"][-1] == alone_a.x[0]


def test_a_snapshot_resumes_identically():
    d = busy_diagram()
    system = CompiledSystem(d)
    ctx = system.new_context(seed=3)
    _advance(system, ctx, RK4(), 0, 123)
    snap = ctx.snapshot()
    _advance(system, ctx, RK4(), 123, 300)
    _advance(system, snap, RK4(), 123, 300)
    np.testing.assert_array_equal(ctx.x, snap.x)
    for s1, s2 in zip(ctx.states, snap.states):
        if s1.d is not None:
            for key in s1.d:
                np.testing.assert_array_equal(s1.d[key], s2.d[key])


def test_contexts_start_from_the_declared_start_values():
    d = busy_diagram()
    system = CompiledSystem(d)
    ctx = system.new_context()
    _advance(system, ctx, RK4(), 0, 50)
    fresh = system.new_context()
    np.testing.assert_array_equal(fresh.x, system.x0)
    assert fresh.held == [None] * len(fresh.held)
    d_state = fresh.states[system.index["d"]].d
    np.testing.assert_array_equal(d_state["last"], 0.0)


# ---- NaN and infinity ----------------------------------------------------------------
NAN_TEXT = """
    blocks:
      r: {type: sources.Ramp, params: {height: -1.0, duration: 1.0, start_time: 0.5}}
      f: {type: math.Function, params: {expr: "sqrt(u)"}}
      i: {type: continuous.Integrator}
    connections: [r.y -> f.u, f.y -> i.u]
    log: [i.y]
    simulation: {duration: 2.0, step: 0.001}
"""


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_nan_into_a_state_names_block_port_and_time(tmp_path):
    r = simulate(load_diagram(write(tmp_path, NAN_TEXT)))
    assert r.status == "failed"
    # RK4's second stage, at t + h/2 after the ramp crosses 0, is the first NaN
    assert r.message == "block 'f', t = 0.5005 s: output 'y' became NaN or infinite (check its inputs and parameters)"
    assert len(r.t) == len(r["i.y"]) and r.t[-1] == pytest.approx(0.5)
    assert np.all(np.isfinite(r["i.y"]))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("solver", ["euler", "semi_implicit_euler"])
def test_nan_with_the_euler_methods(tmp_path, solver):
    r = simulate(load_diagram(write(tmp_path, NAN_TEXT)), solver=solver)
    assert r.status == "failed"
    assert r.message.startswith("block 'f', t = 0.501 s: output 'y' became NaN")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_nan_with_an_adaptive_solver(tmp_path):
    r = simulate(load_diagram(write(tmp_path, NAN_TEXT)), solver="RK45")
    assert r.status == "failed"
    m = re.fullmatch(r"block 'f', t = ([0-9.e-]+) s: output 'y' became NaN or infinite .*", r.message)
    assert m and 0.5 <= float(m.group(1)) <= 0.51, r.message   # it closes in on the crossing
    assert r.t[-1] <= 0.5 + 1e-9 and len(r.t) == len(r["i.y"])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_log_of_zero_in_a_logged_signal(tmp_path):
    """Outputs that feed no state are checked every few steps; the report still gives
    the time the signal first went bad, from its log."""
    path = write(tmp_path, """
        blocks:
          r: {type: sources.Ramp, params: {height: -1.0, duration: 1.0, offset: 1.0}}
          f: {type: math.Function, params: {expr: "log(u)"}}
        connections: [r.y -> f.u]
        log: [f.y]
        simulation: {duration: 3.0, step: 0.001}
    """)
    r = simulate(load_diagram(path))
    assert r.status == "failed"
    assert r.message.startswith("block 'f', t = 1 s: output 'y' became NaN or infinite")
    assert r.t[-1] < 1.2 and len(r.t) == len(r["f.y"])


def test_a_healthy_run_reports_ok(tmp_path):
    r = simulate(load_diagram(write(tmp_path, NAN_TEXT.replace("height: -1.0", "height: 1.0"))))
    assert r.status == "ok" and r.message == ""
    assert r.t[-1] == pytest.approx(2.0)


# ---- seeds -----------------------------------------------------------------------------
def test_runs_are_deterministic_per_seed():
    d = busy_diagram(seed=7)
    a, b = simulate(d), simulate(d, seed=7)
    np.testing.assert_array_equal(a["noise.y"], b["noise.y"])
    c = simulate(d, seed=8)
    assert not np.array_equal(a["noise.y"], c["noise.y"])
    samples = a["noise.y"][::10][2:]   # one new standard normal per 10 ms
    assert abs(samples.mean()) < 0.5 and 0.5 < samples.std() < 1.5


def test_each_block_has_its_own_stream_keyed_by_name():
    def noise(names, extra=False):
        b = DiagramBuilder("n")
        if extra:   # an unrelated block before them changes the order, not the streams
            b.add("aaa", "sources.Constant")
            b.log("aaa.y")
        for n in names:
            b.add(n, "test.Noise")
            b.log(f"{n}.y")
        b.settings = b.settings.replace(duration=0.2, step=0.01)
        return simulate(b.build(), seed=11)

    two = noise(["n1", "n2"])
    assert not np.array_equal(two["n1.y"], two["n2.y"])
    again = noise(["n2"], extra=True)
    np.testing.assert_array_equal(two["n2.y"], again["n2.y"])


# ---- results on disk -----------------------------------------------------------------
def test_result_save_writes_every_file(tmp_path):
    r = simulate(zoh_diagram())
    out = r.save(tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == ["diagram.yaml", "run.json", "signals.npz", "summary.json"]
    with np.load(out / "signals.npz") as data:
        np.testing.assert_array_equal(data["zoh.y"], r["zoh.y"])
        np.testing.assert_array_equal(data["t"], r.t)
    again = load_diagram(out / "diagram.yaml")   # the diagram as run, loadable
    np.testing.assert_array_equal(simulate(again)["zoh.y"], r["zoh.y"])


# ---- logging -------------------------------------------------------------------------
def test_log_every_keeps_every_nth_step():
    every = simulate(zoh_diagram())
    d = zoh_diagram()
    d.settings = d.settings.replace(log_every=10)
    sparse = simulate(d)
    np.testing.assert_allclose(sparse.t, np.arange(51) * 0.01, atol=1e-12)
    for key in every.signals:
        np.testing.assert_array_equal(sparse[key], every[key][::10])


def test_a_recorder_block_logs_its_input():
    b = DiagramBuilder("rec")
    b.add("sig", "sources.Ramp", height=2.0, duration=1.0)
    b.add("rec", "sinks.Recorder")
    b.connect("sig.y", "rec.u")
    b.settings = b.settings.replace(duration=1.0, step=0.1)
    r = simulate(b.build())
    assert set(r.signals) == {"rec.u"}
    np.testing.assert_allclose(r["rec.u"], 2.0 * r.t, atol=1e-12)
    with pytest.raises(KeyError, match="'sig.y' was not logged; logged: rec.u"):
        r["sig.y"]


def test_int_and_bool_signals_are_logged_with_their_dtype():
    b = DiagramBuilder("kinds")
    b.add("n", "sources.Constant", k=3, dtype="int")
    b.add("flag", "sources.Constant", k=[1, 0], dtype="bool")
    b.log("n.y")
    b.log("flag.y")
    b.settings = b.settings.replace(duration=0.01, step=0.01)
    r = simulate(b.build())
    assert r["n.y"].dtype == np.int64 and list(r["n.y"]) == [3, 3]
    assert r["flag.y"].dtype == bool and r["flag.y"].tolist() == [[True, False], [True, False]]
