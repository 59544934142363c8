"""Diagrams from YAML: extends with modifications, subsystems, parameters and overrides,
the round trip back to YAML, and the Python builder's equivalence."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.loader import diagram_to_dict, diagram_to_yaml, load_diagram, load_diagram_text
from gaitflow.diagrams.model.yamlio import load_text
from gaitflow.solvers.simulate import simulate

TEACHING = shipped.path("teaching")


def write(tmp_path, text: str, name: str = "d.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def params_of(diagram) -> dict:
    return {n: {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v) for k, v in b.p.items()}
            for n, b in diagram.blocks.items()}


def shape_of(diagram) -> tuple:
    """Everything that defines a diagram: block types and parameters, wiring, log, settings."""
    return ({n: b.type_name for n, b in diagram.blocks.items()}, params_of(diagram),
            sorted(str(c) for c in diagram.connections), [str(e) for e in diagram.log], diagram.settings)


def assert_same_run(a, b, **kw):
    ra, rb = simulate(a, **kw), simulate(b, **kw)
    assert ra.status == rb.status == "ok"
    assert set(ra.signals) == set(rb.signals)
    np.testing.assert_array_equal(ra.t, rb.t)
    for key in ra.signals:
        np.testing.assert_allclose(ra[key], rb[key], rtol=1e-13, atol=1e-13, err_msg=key)
    return ra


BASE = """
    name: base
    params: {gain: 2.0}
    blocks:
      src: {type: sources.Step, params: {height: 1.0, start_time: 0.1}}
      amp: {type: math.Gain, params: {k: "${gain}"}}
      lag: {type: continuous.FirstOrder, params: {T: 0.5, k: 1.0}}
      out: {type: math.Gain, params: {k: 1.0}}
    connections:
      - src.y -> amp.u
      - amp.y -> lag.u
      - lag.y -> out.u
    log: [lag.y]
    simulation: {duration: 1.0, step: 0.01}
"""


# ---- extends -------------------------------------------------------------------------
def test_extends_merges_parameters(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    path = write(tmp_path, """
        extends: base.yaml
        blocks:
          lag: {params: {T: 0.25}}
        simulation: {duration: 2.0}
    """)
    d = load_diagram(path)
    assert d.blocks["lag"].p.T == 0.25 and d.blocks["lag"].p.k == 1.0   # k kept from the base
    assert d.blocks["src"].p.start_time == 0.1
    assert d.settings.duration == 2.0 and d.settings.step == 0.01          # settings merge too
    assert sorted(str(c) for c in d.connections) == ["amp.y -> lag.u", "lag.y -> out.u", "src.y -> amp.u"]


def test_extends_swaps_a_type(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    path = write(tmp_path, """
        extends: base.yaml
        blocks:
          lag: {type: continuous.Integrator, params: {k: 3.0}}
    """)
    d = load_diagram(path)
    assert d.blocks["lag"].type_name == "continuous.Integrator"
    assert "T" not in d.blocks["lag"].p   # a new type: the base's parameters are dropped
    assert d.blocks["lag"].p.k == 3.0


def test_extends_rewires_a_connection(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    path = write(tmp_path, """
        extends: base.yaml
        blocks:
          bias: {type: sources.Constant, params: {k: 0.5}}
        connections:
          - bias.y -> lag.u
        log: [bias.y]
    """)
    d = load_diagram(path)
    assert d.source_of("lag", "u").block == "bias"          # replaced, not wired twice
    assert "amp.y -> lag.u" not in [str(c) for c in d.connections]
    assert "amp.u" not in [f"{c.dst}" for c in d.connections if c.src.block == "bias"]
    assert [str(e) for e in d.log] == ["lag.y", "bias.y"]      # logs add up
    assert d.params == {"gain": 2.0}


def test_extends_removes_a_block_and_its_connections(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    path = write(tmp_path, """
        extends: base.yaml
        remove: [out]
    """)
    d = load_diagram(path)
    assert "out" not in d.blocks
    assert all("out" not in (c.src.block, c.dst.block) for c in d.connections)


def test_extends_changes_a_diagram_parameter(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    path = write(tmp_path, "extends: base.yaml\nparams: {gain: 5.0}\n")
    d = load_diagram(path)
    assert d.blocks["amp"].p.k == 5.0


def test_extends_chains_and_simulates_as_the_written_out_diagram(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    write(tmp_path, "extends: base.yaml\nblocks:\n  lag: {params: {T: 0.2}}\n", "mid.yaml")
    chained = write(tmp_path, "extends: mid.yaml\nparams: {gain: 3.0}\n", "top.yaml")
    flat = write(tmp_path, BASE.replace("T: 0.5", "T: 0.2").replace("gain: 2.0", "gain: 3.0"), "flat.yaml")
    a, b = load_diagram(chained), load_diagram(flat)
    assert shape_of(a) == shape_of(b)
    assert_same_run(a, b)


def test_the_teaching_variant_extends_its_base():
    base, multi = load_diagram(TEACHING / "second_order.yaml"), load_diagram(TEACHING / "multirate.yaml")
    assert set(multi.blocks) == set(base.blocks) | {"sample_position", "sample_velocity"}
    assert multi.source_of("error", "u2").block == "sample_position"
    assert multi.source_of("kd", "u").block == "sample_velocity"
    assert multi.blocks["sample_position"].p.period == 0.1


# ---- subsystems ------------------------------------------------------------------------
PD = """
    name: pd
    params: {kp: 4.0, kd: 2.0}
    blocks:
      e: {type: math.Sum, params: {signs: "+-"}}
      p: {type: math.Gain, params: {k: "${kp}"}}
      d: {type: math.Gain, params: {k: "${kd}"}}
      a: {type: math.Sum, params: {signs: "+-"}}
    connections:
      - e.y -> p.u
      - p.y -> a.u1
      - d.y -> a.u2
    ports:
      inputs: {ref: e.u1, pos: e.u2, vel: d.u}
      outputs: {acc: a.y}
"""

TOP = """
    name: top
    blocks:
      ref: {type: sources.Step}
      ctl: {diagram: pd.yaml, params: {kp: 9.0}}
      vel: {type: continuous.Integrator}
      pos: {type: continuous.Integrator, params: {role: position}}
    connections:
      - ref.y -> ctl.ref
      - pos.y -> ctl.pos
      - vel.y -> ctl.vel
      - ctl.acc -> vel.u
      - vel.y -> pos.u
    log: [pos.y, ctl.acc]
    simulation: {duration: 3.0, step: 0.01}
"""

HAND_FLAT = """
    name: top
    blocks:
      ref: {type: sources.Step}
      ctl.e: {type: math.Sum, params: {signs: "+-"}}
      ctl.p: {type: math.Gain, params: {k: 9.0}}
      ctl.d: {type: math.Gain, params: {k: 2.0}}
      ctl.a: {type: math.Sum, params: {signs: "+-"}}
      vel: {type: continuous.Integrator}
      pos: {type: continuous.Integrator, params: {role: position}}
    connections:
      - ctl.e.y -> ctl.p.u
      - ctl.p.y -> ctl.a.u1
      - ctl.d.y -> ctl.a.u2
      - ref.y -> ctl.e.u1
      - pos.y -> ctl.e.u2
      - vel.y -> ctl.d.u
      - ctl.a.y -> vel.u
      - vel.y -> pos.u
    log: [pos.y, ctl.a.y]
    simulation: {duration: 3.0, step: 0.01}
"""


def test_subsystem_flattens_to_the_hand_flattened_diagram(tmp_path):
    write(tmp_path, PD, "pd.yaml")
    sub = load_diagram(write(tmp_path, TOP, "top.yaml"))
    flat = load_diagram(write(tmp_path, HAND_FLAT, "flat.yaml"))
    assert set(sub.blocks) == {"ref", "ctl.e", "ctl.p", "ctl.d", "ctl.a", "vel", "pos"}
    assert shape_of(sub) == shape_of(flat)
    r = assert_same_run(sub, flat)
    # and it is the closed loop it should be: kp = 9, kd = 2 -> w = 3, u = 1/3
    w, u = 3.0, 1.0 / 3.0
    wd = w * math.sqrt(1 - u * u)
    exact = 1 - np.exp(-u * w * r.t) * (np.cos(wd * r.t) + u / math.sqrt(1 - u * u) * np.sin(wd * r.t))
    np.testing.assert_allclose(r["pos.y"], exact, atol=1e-6)


def test_subsystem_input_may_feed_several_blocks(tmp_path):
    write(tmp_path, """
        blocks:
          a: {type: math.Gain, params: {k: 2.0}}
          b: {type: math.Gain, params: {k: 3.0}}
          s: {type: math.Sum}
        connections: [a.y -> s.u1, b.y -> s.u2]
        ports:
          inputs: {u: [a.u, b.u]}
          outputs: {y: s.y}
    """, "fan.yaml")
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant, params: {k: 1.5}}
          f: {diagram: fan.yaml}
          inner: {diagram: fan.yaml}
        connections: [c.y -> f.u, f.y -> inner.u]
        log: [inner.y]
        simulation: {duration: 0.01, step: 0.01}
    """)
    d = load_diagram(path)
    assert d.source_of("f.a", "u").block == "c" and d.source_of("f.b", "u").block == "c"
    assert [str(e) for e in d.log] == ["inner.s.y"]   # logged under the flattened name
    r = simulate(d)
    assert r["inner.s.y"][-1] == pytest.approx(1.5 * 5 * 5)


def test_set_reaches_into_a_subsystem(tmp_path):
    write(tmp_path, PD, "pd.yaml")
    d = load_diagram(write(tmp_path, TOP, "top.yaml"), overrides=["ctl.d.k=7.5"])
    assert d.blocks["ctl.d"].p.k == 7.5 and d.blocks["ctl.p"].p.k == 9.0


# ---- parameters and overrides -------------------------------------------------------
def test_overrides_of_blocks_and_diagram_parameters():
    d = load_diagram(TEACHING / "second_order.yaml", overrides=["kp.k=2", "w=3"])
    assert d.blocks["kp"].p.k == 2.0                                  # the block's own value wins
    assert d.blocks["kd"].p.k == pytest.approx(2 * 0.707 * 3)         # w = 3 reaches the expression
    assert d.params == {"u": 0.707, "w": 3}
    plain = load_diagram(TEACHING / "second_order.yaml")
    assert plain.blocks["kp"].p.k == pytest.approx(3.14 ** 2)
    assert plain.blocks["kd"].p.k == pytest.approx(2 * 0.707 * 3.14)


def test_overrides_as_a_mapping_and_yaml_values():
    d = load_diagram(TEACHING / "second_order.yaml", overrides={"setpoint.height": 2.5, "u": 1.0})
    assert d.blocks["setpoint"].p.height == 2.5
    assert d.blocks["kd"].p.k == pytest.approx(2 * 3.14)
    d = load_diagram(TEACHING / "second_order.yaml", overrides=["setpoint.height=1e-3"])
    assert d.blocks["setpoint"].p.height == 1e-3


def test_parameters_may_refer_to_each_other(tmp_path):
    path = write(tmp_path, """
        params: {w2: "${w}**2", w: 3.0, half: "${w2} / 2"}
        blocks:
          g: {type: math.Gain, params: {k: "${half} + 1"}}
          c: {type: sources.Constant, params: {k: "${w}"}}
        connections: [c.y -> g.u]
    """)
    d = load_diagram(path)
    assert d.params["w2"] == 9.0 and d.blocks["g"].p.k == 5.5 and d.blocks["c"].p.k == 3.0


def test_a_whole_reference_keeps_its_kind(tmp_path):
    path = write(tmp_path, """
        params: {table: [[0, 0], [1, 2]], mode: hold}
        blocks:
          tt: {type: sources.TimeTable, params: {table: "${table}", interpolation: "${mode}"}}
    """)
    d = load_diagram(path)
    np.testing.assert_array_equal(d.blocks["tt"].p.table, [[0, 0], [1, 2]])
    assert d.blocks["tt"].p.interpolation == "hold"


def test_yaml_12_numbers_in_a_diagram(tmp_path):
    path = write(tmp_path, """
        blocks:
          lag: {type: continuous.FirstOrder, params: {T: 2e-2, k: '1e1'}}
          c: {type: sources.Constant}
        connections: [c.y -> lag.u]
        simulation: {duration: 1e-1, step: 1e-3}
    """)
    d = load_diagram(path)
    assert d.blocks["lag"].p.T == 0.02 and d.blocks["lag"].p.k == 10.0
    assert d.settings.duration == 0.1 and d.settings.step == 0.001


def test_locations_are_remembered():
    data = load_text("a:\n  b: [1, 2]\n  c: {d: 3}\n", "f.yaml")
    assert str(data.key_loc("a")) == "f.yaml:1:1"
    assert str(data["a"].loc("b")) == "f.yaml:2:6"
    assert str(data["a"]["b"].loc(1)) == "f.yaml:2:10"
    assert str(data["a"]["c"].loc("d")) == "f.yaml:3:10"


# ---- round trip ----------------------------------------------------------------------
def _round_trip(d, tmp_path):
    text = diagram_to_yaml(d)
    again = load_diagram(write(tmp_path, text, "again.yaml"))
    return text, again


@pytest.mark.parametrize("name", ["second_order.yaml", "multirate.yaml"])
def test_round_trip_of_the_teaching_diagrams(tmp_path, name):
    d = load_diagram(TEACHING / name)
    text, again = _round_trip(d, tmp_path)
    assert shape_of(again) == shape_of(d)
    assert again.params == d.params and again.metrics == d.metrics and again.name == d.name
    assert_same_run(d, again, duration=2.0)
    assert diagram_to_yaml(again) == text   # a fixed point


def test_round_trip_of_a_flattened_subsystem(tmp_path):
    write(tmp_path, PD, "pd.yaml")
    d = load_diagram(write(tmp_path, TOP, "top.yaml"))
    _, again = _round_trip(d, tmp_path)
    assert shape_of(again) == shape_of(d)
    assert_same_run(d, again)


def test_round_trip_of_arrays_strings_and_infinities(tmp_path):
    path = write(tmp_path, """
        blocks:
          tt:  {type: sources.TimeTable, params: {table: [[0, 1, 2], [1, 3, 4]], interpolation: hold}}
          ss:  {type: continuous.StateSpace, params: {A: [[-1, 0], [0, -2]], B: [[1, 0], [0, 1]], C: [[1, 1]]}}
          f:   {type: math.Function, params: {expr: "a * b", input_names: [a, b]}}
          sel: {type: math.Selector, params: {indices: [1]}}
          sat: {type: math.Saturation, params: {upper: .inf, lower: -1.0}}
          m:   {type: math.Mux, params: {n: 2}}
        connections: [tt.y -> ss.u, ss.y -> f.a, tt.y -> sel.u, sel.y -> f.b, f.y -> sat.u,
                      sat.y -> m.u1, ss.y -> m.u2]
        log: [m.y]
        simulation: {duration: 0.5, step: 0.01}
    """)
    d = load_diagram(path)
    text, again = _round_trip(d, tmp_path)
    assert shape_of(again) == shape_of(d)
    assert again.blocks["sat"].p.upper == math.inf
    assert again.blocks["f"].p.input_names == ("a", "b")
    assert_same_run(d, again)


def test_diagram_to_dict_is_plain_data():
    d = diagram_to_dict(load_diagram(TEACHING / "second_order.yaml"))
    assert d["blocks"]["kp"] == {"type": "math.Gain", "params": {"k": pytest.approx(3.14 ** 2)}}
    assert "setpoint.y -> error.u1" in d["connections"]
    assert d["simulation"]["solver"] == "rk4"


# ---- the Python route ----------------------------------------------------------------
def second_order_by_hand(u=0.707, w=3.14):
    b = DiagramBuilder("second_order")
    b.add("setpoint", "sources.Step", height=1.0, start_time=0.0)
    b.add("error", "math.Sum", signs="+-")
    b.add("kp", "math.Gain", k=w ** 2)
    b.add("kd", "math.Gain", k=2 * u * w)
    b.add("accel", "math.Sum", signs="+-")
    b.add("velocity", "continuous.Integrator", y_start=0.0)
    b.add("position", "continuous.Integrator", y_start=0.0, role="position")
    for c in ["setpoint.y -> error.u1", "position.y -> error.u2", "error.y -> kp.u", "kp.y -> accel.u1",
              "velocity.y -> kd.u", "kd.y -> accel.u2", "accel.y -> velocity.u", "velocity.y -> position.u"]:
        src, dst = c.split(" -> ")
        b.connect(src, dst)
    for p in ["position.y", "setpoint.y", "velocity.y"]:
        b.log(p)
    b.metrics = [{"step_response": {"signal": "position.y", "target": 1.0}}]
    b.settings = b.settings.replace(duration=10.0, step=1e-3, solver="rk4", seed=0)
    return b.build()


def test_builder_and_yaml_build_the_same_diagram():
    by_hand, from_yaml = second_order_by_hand(), load_diagram(TEACHING / "second_order.yaml")
    types, params, conns, log, settings = shape_of(by_hand)
    ytypes, yparams, yconns, ylog, ysettings = shape_of(from_yaml)
    assert types == ytypes and conns == yconns and log == ylog and settings == ysettings
    assert params.keys() == yparams.keys()
    for name in params:
        for key in params[name]:
            assert params[name][key] == pytest.approx(yparams[name][key]), (name, key)
    assert by_hand.order == from_yaml.order
    r = assert_same_run(by_hand, from_yaml, duration=3.0)
    assert r.metrics == simulate(from_yaml, duration=3.0).metrics


def test_load_diagram_text_needs_no_file():
    d = load_diagram_text(textwrap.dedent(HAND_FLAT), "inline.yaml")
    assert d.source == "inline.yaml" and len(d.blocks) == 7
