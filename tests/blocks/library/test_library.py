"""Tier 1: each generic block alone, on fixed inputs, against values computed by hand.

A block is built from its registered type and parameters, its sizes bound as the
diagram builder would, and its methods called directly (bdsim's ``test_output``).
The second half checks that what the compiler inlines (``emit_output`` /
``emit_derivative``) computes what the method computes.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import ParamError, bind_params
from gaitflow.blocks.framework.registry import all_blocks, lookup
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.simulate import simulate


def make(type_name: str, in_shapes=(), **params):
    """A block of ``type_name`` with its sizes bound for inputs of ``in_shapes``."""
    cls = lookup(type_name)
    pset, errors = bind_params(cls.params, params)
    assert not errors, errors
    blk = cls("b", pset)
    in_shapes = [tuple(s) for s in in_shapes]
    outs = blk.output_shapes(in_shapes)
    blk.bind_shapes(in_shapes, [tuple(s) for s in outs])
    return blk


def state(blk, seed: int = 0) -> BlockState:
    d = blk.initial_discrete_state()
    return BlockState(None if d is None else copy.deepcopy(d), blk.make_cache(),
                      np.random.default_rng(seed))


def out(blk, t=0.0, u=(), x=None):
    return blk.output(t, blk.Inputs(*u), x, state(blk))


# ---- sources -------------------------------------------------------------------------
def test_constant_scalar_and_array():
    (y,) = out(make("sources.Constant", k=3.5))
    assert y == 3.5 and isinstance(y, float)
    (y,) = out(make("sources.Constant", k=[[1, 2], [3, 4]]))
    np.testing.assert_array_equal(y, [[1.0, 2.0], [3.0, 4.0]])
    assert make("sources.Constant", k=[1, 2, 3]).out_shapes == [(3,)]


@pytest.mark.parametrize("t, want", [(0.0, 1.0), (0.4999, 1.0), (0.5, 3.0), (7.0, 3.0)])
def test_step(t, want):
    blk = make("sources.Step", height=2.0, offset=1.0, start_time=0.5)
    assert out(blk, t) == (want,)


@pytest.mark.parametrize("t, want", [(0.5, 1.0), (1.0, 1.0), (2.0, 1.5), (3.0, 2.0), (5.0, 3.0), (9.0, 3.0)])
def test_ramp(t, want):
    blk = make("sources.Ramp", height=2.0, duration=4.0, offset=1.0, start_time=1.0)
    assert out(blk, t)[0] == pytest.approx(want, abs=1e-15)


def test_ramp_of_zero_duration_is_a_step():
    blk = make("sources.Ramp", height=2.0, duration=0.0, start_time=1.0)
    assert out(blk, 0.99) == (0.0,) and out(blk, 1.0) == (2.0,)


@pytest.mark.parametrize("t, want", [(0.5, 1.0), (1.0, 2.0), (2.0, 0.0), (1.5, 1.0 + 2.0 * math.cos(math.pi / 6))])
def test_sine(t, want):
    # y = 1 + 2 sin(2 pi 0.5 (t - 1) + pi/6) for t >= 1
    blk = make("sources.Sine", amplitude=2.0, f=0.5, phase=math.pi / 6, offset=1.0, start_time=1.0)
    assert out(blk, t)[0] == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("t, want", [(0.5, 1.0), (1.0, 4.0), (1.2, 4.0), (1.6, 1.0), (3.1, 4.0), (3.9, 1.0),
                                     (5.1, 1.0), (100.0, 1.0)])
def test_pulse(t, want):
    # high for the first quarter of each 2 s period, two pulses, from t = 1
    blk = make("sources.Pulse", amplitude=3.0, period=2.0, width=0.25, n_periods=2, offset=1.0, start_time=1.0)
    assert out(blk, t) == (want,)


def test_pulse_for_ever():
    blk = make("sources.Pulse", amplitude=1.0, period=1.0, width=0.5)
    assert [out(blk, t)[0] for t in (0.25, 0.75, 1000.25, 1000.75)] == [1.0, 0.0, 1.0, 0.0]


TABLE = [[0.0, 0.0, 10.0], [1.0, 2.0, 20.0], [3.0, 2.0, 0.0]]


@pytest.mark.parametrize("t, want", [(-1.0, [0, 10]), (0.5, [1, 15]), (1.0, [2, 20]), (2.0, [2, 10]),
                                     (3.0, [2, 0]), (9.0, [2, 0])])
def test_timetable_linear(t, want):
    blk = make("sources.TimeTable", table=TABLE)
    assert blk.out_shapes == [(2,)]
    np.testing.assert_allclose(out(blk, t)[0], want, atol=1e-14)


@pytest.mark.parametrize("t, want", [(-1.0, [0, 10]), (0.5, [0, 10]), (1.0, [2, 20]), (2.99, [2, 20]),
                                     (3.0, [2, 0]), (9.0, [2, 0])])
def test_timetable_hold(t, want):
    blk = make("sources.TimeTable", table=TABLE, interpolation="hold")
    np.testing.assert_array_equal(out(blk, t)[0], want)


def test_timetable_start_time_offset_and_one_column():
    blk = make("sources.TimeTable", table=[[0, 0], [2, 4]], start_time=1.0, offset=0.5)
    assert blk.out_shapes == [()]
    (y,) = out(blk, 2.0)   # tau = 1: halfway, 2, plus the offset
    assert isinstance(y, float) and y == pytest.approx(2.5)


@pytest.mark.parametrize("table, words", [([[1, 0], [0, 1]], "must not decrease"), ([1, 2, 3], "rows of")])
def test_timetable_refuses_bad_tables(table, words):
    cls = lookup("sources.TimeTable")
    pset, errors = bind_params(cls.params, {"table": table})
    assert not errors
    with pytest.raises(ParamError, match=words):
        cls("b", pset)


# ---- math ----------------------------------------------------------------------------
def test_gain_broadcasts():
    (y,) = out(make("math.Gain", [()], k=[1, 2, 3]), u=[2.0])
    np.testing.assert_array_equal(y, [2.0, 4.0, 6.0])
    blk = make("math.Gain", [(2,)], k=-2.0)
    assert blk.out_shapes == [(2,)]
    np.testing.assert_array_equal(out(blk, u=[np.array([1.0, -1.5])])[0], [-2.0, 3.0])


def test_sum_with_signs():
    blk = make("math.Sum", [(), (), ()], signs="+-+")
    assert [p.name for p in blk.input_ports] == ["u1", "u2", "u3"]
    assert out(blk, u=[1.0, 2.0, 4.0]) == (3.0,)
    assert out(make("math.Sum", [(), ()], signs="-+"), u=[1.0, 5.0]) == (4.0,)
    assert out(make("math.Sum", [()], signs="-"), u=[2.5]) == (-2.5,)
    (y,) = out(make("math.Sum", [(2,), (2,)], signs="--"), u=[np.array([1.0, 2.0]), np.array([3.0, -4.0])])
    np.testing.assert_array_equal(y, [-4.0, 2.0])


@pytest.mark.parametrize("signs", ["", "+*", "+ -"])
def test_sum_refuses_bad_signs(signs):
    cls = lookup("math.Sum")
    with pytest.raises(ParamError, match="string of \\+ and -"):
        cls("b", bind_params(cls.params, {"signs": signs})[0])


def test_product_with_division():
    assert out(make("math.Product", [(), (), ()], ops="*/*"), u=[2.0, 4.0, 3.0]) == (1.5,)
    assert out(make("math.Product", [(), ()], ops="/*"), u=[4.0, 2.0]) == (0.5,)
    (y,) = out(make("math.Product", [(2,), (2,)], ops="**"), u=[np.array([1.0, 2.0]), np.array([3.0, 4.0])])
    np.testing.assert_array_equal(y, [3.0, 8.0])


@pytest.mark.parametrize("u, want", [(2.0, 1.0), (-3.0, -0.5), (0.3, 0.3), (1.0, 1.0), (-0.5, -0.5)])
def test_saturation_scalar(u, want):
    assert out(make("math.Saturation", [()], upper=1.0, lower=-0.5), u=[u]) == (want,)


def test_saturation_vector():
    (y,) = out(make("math.Saturation", [(4,)], upper=1.0, lower=-0.5), u=[np.array([2.0, -3.0, 0.3, 1.0])])
    np.testing.assert_array_equal(y, [1.0, -0.5, 0.3, 1.0])


def test_saturation_refuses_crossed_limits():
    cls = lookup("math.Saturation")
    with pytest.raises(ParamError, match="lower limit 2.0 is above upper limit 1.0"):
        cls("b", bind_params(cls.params, {"upper": 1.0, "lower": 2.0})[0])


def test_mux_concatenates():
    blk = make("math.Mux", [(), (2,), ()], n=3)
    assert blk.out_shapes == [(4,)]
    (y,) = out(blk, u=[1.0, np.array([2.0, 3.0]), 4.0])
    np.testing.assert_array_equal(y, [1.0, 2.0, 3.0, 4.0])


def test_demux_splits():
    blk = make("math.Demux", [(3,)], sizes=[1, 2])
    assert [blk.port_shape(p) for p in blk.output_ports] == [(), (2,)]
    assert blk.port_shape(blk.input_ports[0]) == (3,)
    y1, y2 = out(blk, u=[np.array([1.0, 2.0, 3.0])])
    assert y1 == 1.0 and isinstance(y1, float)
    np.testing.assert_array_equal(y2, [2.0, 3.0])


def test_selector():
    blk = make("math.Selector", [(3,)], indices=[2, 0])
    assert blk.out_shapes == [(2,)]
    np.testing.assert_array_equal(out(blk, u=[np.array([10.0, 20.0, 30.0])])[0], [30.0, 10.0])
    (y,) = out(make("math.Selector", [(3,)], indices=[1]), u=[np.array([10.0, 20.0, 30.0])])
    assert y == 20.0 and isinstance(y, float)


def test_selector_refuses_an_index_out_of_range():
    with pytest.raises(ParamError, match=r"\[3\] out of range for an input of size 3"):
        make("math.Selector", [(3,)], indices=[3])


def test_function_of_inputs_and_time():
    blk = make("math.Function", [(), ()], expr="a*sin(t) + b**2", input_names=["a", "b"])
    assert [p.name for p in blk.input_ports] == ["a", "b"]
    assert out(blk, math.pi / 2, u=[2.0, 3.0])[0] == pytest.approx(11.0)
    vec = make("math.Function", [(3,)], expr="u * 2 + 1")
    assert vec.out_shapes == [(3,)]
    np.testing.assert_array_equal(out(vec, u=[np.array([0.0, 1.0, 2.0])])[0], [1.0, 3.0, 5.0])


def test_function_refuses_a_bad_expression_when_built():
    cls = lookup("math.Function")
    with pytest.raises(ParamError, match="parameter 'expr'.*unknown name 'v'"):
        cls("b", bind_params(cls.params, {"expr": "v + 1"})[0])


# ---- continuous ------------------------------------------------------------------------
def test_integrator():
    blk = make("continuous.Integrator", [()], k=3.0, y_start=0.25)
    x0 = blk.initial_continuous_state()
    np.testing.assert_array_equal(x0, [0.25])
    assert out(blk, u=[2.0], x=np.array([1.5])) == (1.5,)
    np.testing.assert_array_equal(blk.derivative(0.0, blk.Inputs(2.0,), x0, None), [6.0])
    np.testing.assert_array_equal(blk.position_mask(), [False])
    pos = make("continuous.Integrator", [(2,)], y_start=[1.0, 2.0], role="position")
    np.testing.assert_array_equal(pos.position_mask(), [True, True])
    np.testing.assert_array_equal(pos.derivative(0.0, pos.Inputs(np.array([3.0, 4.0]),), pos.initial_continuous_state(), None),
                                  [3.0, 4.0])
    np.testing.assert_array_equal(out(pos, u=[None], x=np.array([5.0, 6.0]))[0], [5.0, 6.0])


def test_integrator_start_value_must_fit_the_signal():
    with pytest.raises(ValueError):
        make("continuous.Integrator", [(3,)], y_start=[1.0, 2.0])


def test_first_order():
    blk = make("continuous.FirstOrder", [()], k=2.0, T=0.5, y_start=1.0)
    x0 = blk.initial_continuous_state()
    np.testing.assert_array_equal(x0, [1.0])
    # (k u - y) / T = (6 - 1) / 0.5
    np.testing.assert_allclose(blk.derivative(0.0, blk.Inputs(3.0,), x0, None), [10.0])
    assert out(blk, u=[3.0], x=np.array([0.75])) == (0.75,)


def test_second_order():
    blk = make("continuous.SecondOrder", [()], k=2.0, w=3.0, D=0.5, y_start=1.0, yd_start=2.0)
    x0 = blk.initial_continuous_state()
    np.testing.assert_array_equal(x0, [1.0, 2.0])
    # y'' = w^2 (k u - y) - 2 D w y' = 9 (3 - 1) - 2 0.5 3 2 = 12
    np.testing.assert_allclose(blk.derivative(0.0, blk.Inputs(1.5,), x0, None), [2.0, 12.0])
    assert out(blk, u=[1.5], x=x0) == (1.0,)
    assert blk.feedthrough is False


def test_state_space():
    blk = make("continuous.StateSpace", [()], A=[[0, 1], [-2, -3]], B=[[0], [1]], C=[[1, 1]], D=[[0.5]],
               x_start=[1, 2])
    x0 = blk.initial_continuous_state()
    np.testing.assert_array_equal(x0, [1.0, 2.0])
    np.testing.assert_allclose(blk.derivative(0.0, blk.Inputs(4.0,), x0, None), [2.0, -2.0 - 6.0 + 4.0])
    (y,) = out(blk, u=[4.0], x=x0)
    assert y == pytest.approx(1.0 + 2.0 + 0.5 * 4.0)
    assert blk.feedthrough is True
    strictly_proper = make("continuous.StateSpace", [()], A=[[-1]], B=[[1]], C=[[1]])
    assert strictly_proper.feedthrough is False


def test_state_space_vector_ports():
    blk = make("continuous.StateSpace", [(2,)], A=[[-1, 0], [0, -2]], B=[[1, 0], [0, 1]], C=[[1, 0], [0, 1], [1, 1]])
    assert blk.port_shape(blk.input_ports[0]) == (2,) and blk.port_shape(blk.output_ports[0]) == (3,)
    (y,) = out(blk, u=[np.zeros(2)], x=np.array([1.0, 2.0]))
    np.testing.assert_allclose(y, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(blk.derivative(0.0, blk.Inputs(np.array([5.0, 6.0]),), np.array([1.0, 2.0]), None), [4.0, 2.0])


def test_state_space_refuses_sizes_that_disagree():
    cls = lookup("continuous.StateSpace")
    with pytest.raises(ParamError, match="sizes do not agree"):
        cls("b", bind_params(cls.params, {"A": [[1, 0], [0, 1]], "B": [[1]], "C": [[1, 0]]})[0])


def _frequency_response(blk, s: complex) -> complex:
    A, B, C, D = blk.abcd
    return complex((C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D)[0, 0])


@pytest.mark.parametrize("b, a, g", [
    ([2.0], [1.0, 3.0], lambda s: 2.0 / (s + 3.0)),
    ([1.0, 2.0], [1.0, 3.0, 2.0], lambda s: 1.0 / (s + 1.0)),          # (s+2)/((s+1)(s+2))
    ([1.0, 0.0], [1.0, 1.0], lambda s: s / (s + 1.0)),                 # biproper: D = 1
    ([3.0], [1.0], lambda s: 3.0),                                     # a pure gain
])
def test_transfer_function_realises_b_over_a(b, a, g):
    blk = make("continuous.TransferFunction", [()], b=b, a=a)
    for s in (0.1, 1.0, 2.0j, -0.5 + 1.0j):
        assert _frequency_response(blk, s) == pytest.approx(g(s), abs=1e-12)
    assert blk.feedthrough is (len(b) == len(a))


def test_transfer_function_output_and_derivative():
    blk = make("continuous.TransferFunction", [()], b=[2.0], a=[1.0, 3.0])
    # one state: x' = -3 x + u, y = 2 x (up to the realisation's scaling: check y and y')
    x = np.array([0.5])
    (y,) = out(blk, u=[1.0], x=x)
    A, B, C, D = blk.abcd
    assert y == pytest.approx(float((C @ x)[0]))
    ydot = float((C @ blk.derivative(0.0, blk.Inputs(1.0,), x, None))[0])
    assert ydot == pytest.approx(-3.0 * y + 2.0 * 1.0)


@pytest.mark.parametrize("b, a, words", [([1.0, 2.0, 3.0], [1.0, 1.0], "proper"), ([1.0], [0.0, 1.0], "leading")])
def test_transfer_function_refuses(b, a, words):
    cls = lookup("continuous.TransferFunction")
    with pytest.raises(ParamError, match=words):
        cls("b", bind_params(cls.params, {"b": b, "a": a})[0])


# ---- discrete --------------------------------------------------------------------------
def test_zero_order_hold_passes_a_copy_at_its_hits():
    blk = make("discrete.ZeroOrderHold", [(2,)], period=0.02, offset=0.01)
    st = blk.sample_time()
    assert (st.period, st.offset) == (0.02, 0.01)
    u = np.array([1.0, 2.0])
    (y,) = out(blk, 0.01, u=[u])
    np.testing.assert_array_equal(y, u)
    assert y is not u   # held between hits: must not alias the input buffer
    assert out(make("discrete.ZeroOrderHold", [()]), u=[2.5]) == (2.5,)
    np.testing.assert_array_equal(out(blk, 0.0, u=[u])[0], [0.0, 0.0])   # before its first hit


def test_zero_order_hold_with_an_offset_holds_y_start_until_its_first_hit():
    b = DiagramBuilder("zoh_offset")
    b.add("clock", "sources.Ramp", height=1.0, duration=1.0)
    b.add("zoh", "discrete.ZeroOrderHold", period=0.01, offset=0.003, y_start=-1.0)
    b.connect("clock.y", "zoh.u")
    b.log("zoh.y")
    b.settings = b.settings.replace(duration=0.03, step=0.001)
    r = simulate(b.build(), progress=False)
    y, t = r.signals["zoh.y"], r.t
    expected = np.where(t < 0.003 - 1e-9, -1.0, 0.003 + 0.01 * np.floor((t - 0.003 + 1e-9) / 0.01))
    np.testing.assert_allclose(y, expected, atol=1e-12)


def test_unit_delay_state_and_update():
    blk = make("discrete.UnitDelay", [()], period=0.1, y_start=7.0)
    s = state(blk)
    assert blk.output(0.0, blk.Inputs(None,), None, s) == (7.0,)
    s.d = blk.update(0.0, blk.Inputs(3.0,), None, s)
    assert blk.output(0.1, blk.Inputs(None,), None, s) == (3.0,)
    s.d = blk.update(0.1, blk.Inputs(4.0,), None, s)
    assert blk.output(0.2, blk.Inputs(None,), None, s) == (4.0,)
    assert blk.feedthrough is False and blk.sample_time().period == 0.1
    vec = make("discrete.UnitDelay", [(2,)], y_start=1.0)
    np.testing.assert_array_equal(vec.output(0.0, vec.Inputs(None,), None, state(vec))[0], [1.0, 1.0])


@pytest.mark.parametrize("type_name, in_shapes, params", [
    ("continuous.Integrator", [()], {}),
    ("continuous.FirstOrder", [(2,)], {"T": 0.1}),
    ("continuous.SecondOrder", [()], {}),
    ("continuous.StateSpace", [()], {"A": [[-1.0]], "B": [[1.0]], "C": [[2.0]]}),
    ("continuous.TransferFunction", [()], {"b": [1.0], "a": [1.0, 2.0, 1.0]}),
    ("discrete.UnitDelay", [()], {"y_start": 4.0}),
])
def test_outputs_without_direct_feedthrough_do_not_read_the_inputs(type_name, in_shapes, params):
    """The executor passes None for inputs no output depends on directly (they may not
    be computed yet in a feedback loop): the output must come from the state alone."""
    blk = make(type_name, in_shapes, **params)
    assert all(blk.feeds_through(j) == () for j in range(len(blk.output_ports)))
    x = blk.initial_continuous_state()
    if x is not None:
        x = np.asarray(x, float) + 0.5
    (y,) = blk.output(0.0, blk.Inputs(*(None,) * len(blk.input_ports)), x, state(blk))
    assert np.all(np.isfinite(y))


def test_blocks_keep_no_state_between_calls():
    """The same inputs give the same outputs, however often and in whatever order."""
    blk = make("continuous.SecondOrder", [()], w=2.0)
    x = np.array([0.3, -0.1])
    first = blk.derivative(0.0, blk.Inputs(1.0,), x, None)
    blk.derivative(5.0, blk.Inputs(-4.0,), np.array([9.0, 9.0]), None)
    np.testing.assert_array_equal(blk.derivative(0.0, blk.Inputs(1.0,), x, None), first)
    np.testing.assert_array_equal(x, [0.3, -0.1])


# ---- inlined code == the method ------------------------------------------------------
def _signal_diagram():
    """Every block with a source template, on time-varying inputs (scalars and vectors)."""
    b = DiagramBuilder("emit")
    b.add("step", "sources.Step", height=2.0, offset=-1.0, start_time=0.0503)
    b.add("sine", "sources.Sine", amplitude=2.0, f=3.0, phase=0.3, offset=0.2, start_time=0.02)
    b.add("const", "sources.Constant", k=1.5)
    b.add("vconst", "sources.Constant", k=[1.0, -2.0, 0.5])
    b.add("gain", "math.Gain", k=-1.7)
    b.add("vgain", "math.Gain", k=[1.0, 2.0, 3.0])
    b.add("sum", "math.Sum", signs="-+-")
    b.add("prod", "math.Product", ops="/**")
    b.add("sat", "math.Saturation", upper=1.0, lower=-0.4)
    b.add("vsat", "math.Saturation", upper=1.0, lower=-0.4)
    b.add("integ", "continuous.Integrator", k=2.5, y_start=0.1)
    b.add("vinteg", "continuous.Integrator", y_start=[0.0, 1.0, 2.0])
    b.add("lag", "continuous.FirstOrder", k=3.0, T=0.05, y_start=-0.2)
    b.add("zoh", "discrete.ZeroOrderHold", period=0.01)
    for src, dst in [("sine.y", "gain.u"), ("sine.y", "vgain.u"), ("step.y", "sum.u1"), ("sine.y", "sum.u2"),
                     ("const.y", "sum.u3"), ("const.y", "prod.u1"), ("sine.y", "prod.u2"), ("step.y", "prod.u3"),
                     ("sine.y", "sat.u"), ("vgain.y", "vsat.u"), ("sum.y", "integ.u"), ("vsat.y", "vinteg.u"),
                     ("sine.y", "lag.u"), ("prod.y", "zoh.u")]:
        b.connect(src, dst)
    for p in ["step.y", "sine.y", "const.y", "vconst.y", "gain.y", "vgain.y", "sum.y", "prod.y", "sat.y",
              "vsat.y", "integ.y", "vinteg.y", "lag.y", "zoh.y"]:
        b.log(p)
    b.settings = b.settings.replace(duration=0.2, step=0.001)
    return b.build()


def test_inlined_code_matches_the_methods():
    inlined = _signal_diagram()
    system = CompiledSystem(inlined)
    templated = {n for n, blk in inlined.blocks.items() if blk.emit_output is not None}
    for i, name in enumerate(system.order):   # inlined: no call of the block's method
        called = f"_O{i}(" in system.source
        assert called == (name not in templated), name

    called = _signal_diagram()
    for blk in called.blocks.values():   # the same diagram with every template switched off
        blk.emit_output = None
        blk.emit_derivative = None
    plain = CompiledSystem(called)
    assert all(f"_O{i}(" in plain.source for i in range(len(plain.order)))

    a, b = simulate(inlined, system=system), simulate(called, system=plain)
    assert a.status == b.status == "ok"
    for key in a.signals:
        np.testing.assert_allclose(a[key], b[key], rtol=1e-13, atol=1e-13, err_msg=key)
    # the saturations really clip, the step really switches, the lag moves: a real test
    assert a["sat.y"].min() == pytest.approx(-0.4) and a["sat.y"].max() == pytest.approx(1.0)
    assert set(np.unique(a["step.y"])) == {-1.0, 1.0}


def test_inlined_outputs_match_direct_calls():
    """Each logged output equals the block's own method on the logged inputs."""
    d = _signal_diagram()
    r = simulate(d)
    sig = {k: v for k, v in r.signals.items()}
    blocks = d.blocks
    for k, t in enumerate(r.t):
        for name, ins in [("gain", ["sine.y"]), ("vgain", ["sine.y"]), ("sum", ["step.y", "sine.y", "const.y"]),
                          ("prod", ["const.y", "sine.y", "step.y"]), ("sat", ["sine.y"]), ("vsat", ["vgain.y"])]:
            u = tuple(sig[i][k] for i in ins)
            want = blocks[name].output(float(t), blocks[name].Inputs(*u), None, None)[0]
            np.testing.assert_allclose(sig[f"{name}.y"][k], want, rtol=1e-14, atol=1e-14, err_msg=f"{name} t={t}")
        for name in ("step", "sine", "const", "vconst"):
            np.testing.assert_allclose(sig[f"{name}.y"][k], blocks[name].output(float(t), (), None, None)[0],
                                       rtol=1e-14, atol=1e-14, err_msg=f"{name} t={t}")


# ---- documentation ---------------------------------------------------------------------
def _instances(cls):
    """The class's ports, plus those of an instance with default parameters when it has
    no required parameter (ports that depend on parameters, as math.Sum's)."""
    ports = list(cls.inputs) + list(cls.outputs)
    if not any(p.required for p in cls.params):
        pset, errors = bind_params(cls.params, {})
        try:
            blk = None if errors else cls("doc", pset)
        except (ParamError, ValueError):   # defaults that need other values: static ports only
            blk = None
        if blk is not None:
            ports += list(blk.input_ports) + list(blk.output_ports)
    return ports


def _every_block_type() -> list[str]:
    """Every block that any module of gaitflow.blocks registers (test-only blocks aside)."""
    import importlib
    import pkgutil

    import gaitflow.blocks as package
    for info in pkgutil.walk_packages(package.__path__, "gaitflow.blocks."):
        importlib.import_module(info.name)
    return sorted(n for n in all_blocks() if not n.startswith("test."))


@pytest.mark.parametrize("type_name", _every_block_type())
def test_every_block_is_documented(type_name):
    cls = all_blocks()[type_name]
    doc = cls.__doc__   # not inherited: a class without its own docstring has None
    assert doc and doc.strip(), f"{type_name} has no docstring (gaitflow blocks reads it)"
    first_paragraph = doc.strip().split("\n\n")[0]   # the summary is whole, never cut mid-sentence
    assert cls.summary() == " ".join(line.strip() for line in first_paragraph.splitlines())
    assert cls.summary().endswith((".", ")", ":")), f"{type_name}: summary {cls.summary()!r} ends mid-sentence"
    for port in _instances(cls):
        assert port.doc.strip(), f"{type_name}: port {port.name!r} has no doc"
        assert isinstance(port.unit, str) and port.unit.strip(), f"{type_name}: port {port.name!r} has no unit"
    for p in cls.params:
        assert p.doc.strip(), f"{type_name}: parameter {p.name!r} has no doc"
        assert isinstance(p.unit, str) and p.unit.strip(), f"{type_name}: parameter {p.name!r} has no unit"


def test_every_block_module_is_loaded_by_the_registry():
    """A module that registers blocks but that the registry does not load is a block no
    diagram can name (bdsim's trap: a module silently missed for years)."""
    import json
    import subprocess
    import sys
    code = ("import json; from gaitflow.blocks.framework.registry import all_blocks; "
            "print(json.dumps(sorted(all_blocks())))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    fresh = set(json.loads(run.stdout))
    missing = {n: all_blocks()[n].__module__ for n in _every_block_type() if n not in fresh}
    assert not missing, f"blocks registered by modules that registry.load_builtin does not import: {missing}"


def test_the_generic_library_is_registered():
    names = set(all_blocks())
    want = {"sources.Constant", "sources.Step", "sources.Ramp", "sources.Sine", "sources.Pulse",
            "sources.TimeTable", "math.Gain", "math.Sum", "math.Product", "math.Saturation", "math.Mux",
            "math.Demux", "math.Selector", "math.Function", "continuous.Integrator", "continuous.FirstOrder",
            "continuous.SecondOrder", "continuous.StateSpace", "continuous.TransferFunction",
            "discrete.ZeroOrderHold", "discrete.UnitDelay", "sinks.Recorder"}
    assert want <= names, want - names
    for name in want:
        assert all_blocks()[name].type_name == name


@pytest.mark.parametrize("terrain, friction", [
    ({"kind": "flat", "z0": 0.2}, {"kind": "uniform", "mu": 0.6}),
    ({"kind": "flat"}, {"kind": "patch", "mu_inside": 0.1, "mu_outside": 0.8, "x_min": 0.0, "x_max": 1.0}),
    ({"kind": "bump", "height": 0.12, "width": 0.6, "center_x": 0.5}, {"kind": "uniform", "mu": 0.6})])
def test_terrain_block_gives_the_ground_under_each_foot(terrain, friction):
    """Flat ground and uniform friction are computed once per run; the answers must be
    the same as the terrain's own, foot by foot, wherever the feet go."""
    from gaitflow.blocks.locomotion.ground import make_friction, make_terrain
    blk = make("ground.Terrain", [(4, 3)], terrain=terrain, friction=friction)
    s = state(blk)
    ground, mu_field = make_terrain(terrain), make_friction(friction)
    for feet in ([[0.3, 0.1, 0.0], [0.3, -0.1, 0.0], [-0.3, 0.1, 0.0], [-0.3, -0.1, 0.0]],
                 [[1.5, 0.1, 0.1], [0.5, -0.1, 0.0], [0.45, 0.2, 0.0], [-2.0, 0.0, 0.3]]):
        feet = np.array(feet)
        height, normal, mu = blk.output(0.0, blk.Inputs(feet,), None, s)
        np.testing.assert_allclose(height, ground.height(feet[:, 0], feet[:, 1]))
        np.testing.assert_allclose(normal, ground.normal(feet[:, 0], feet[:, 1]))
        np.testing.assert_allclose(mu, mu_field.mu(feet[:, 0], feet[:, 1]))
        assert height.shape == (4,) and normal.shape == (4, 3) and mu.shape == (4,)


@pytest.mark.parametrize("terrain", [{"kind": "flat", "z0": 0.1},
                                     {"kind": "ramp", "angle_deg": 15.0, "x_start": 0.0, "x_end": 10.0},
                                     {"kind": "bump", "height": 0.12, "width": 0.6, "center_x": 0.5}])
def test_body_clearance_is_the_lowest_corner_above_the_ground(terrain):
    from gaitflow.blocks.kernels.rigid_body import quat_to_rotmat, rpy_to_quat
    from gaitflow.blocks.locomotion.ground import make_terrain
    half = np.array([0.4, 0.12, 0.12])
    blk = make("ground.BodyClearance", [(3,), (3, 3)], terrain=terrain, body_half_size=half.tolist(),
               stop_on_fall=False)
    ground = make_terrain(terrain)
    rng = np.random.default_rng(4)
    for _ in range(20):
        c = np.array([rng.uniform(-1.0, 3.0), rng.uniform(-0.5, 0.5), rng.uniform(0.3, 0.9)])
        R = quat_to_rotmat(rpy_to_quat(*rng.normal(0.0, 0.2, 3)))
        below, clearance, pitch = blk.output(0.0, blk.Inputs(c, R), None, state(blk))
        corners = c + np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half @ R.T
        assert clearance == pytest.approx(np.min(corners[:, 2] - ground.height(corners[:, 0], corners[:, 1])),
                                          abs=1e-12)
        assert below == pytest.approx(float(ground.height(c[0], c[1])), abs=1e-12)
        heading = R[:2, 0] / np.hypot(*R[:2, 0])
        rise = ground.height(*(c[:2] + half[0] * heading)) - ground.height(*(c[:2] - half[0] * heading))
        assert pitch == pytest.approx(-math.atan2(rise, 2 * half[0]), abs=1e-12)
