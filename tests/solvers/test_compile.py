"""The compiler's generated code: signals named after block and port, inputs handed as
the block's namedtuple, declared discrete state logged, and ``gaitflow compile``."""
from __future__ import annotations

import re
import textwrap

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.errors import DiagramError
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.cli.main import main
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.diagrams.shipped import find
from gaitflow.solvers.compile import CompiledSystem, signal_names
from gaitflow.solvers.simulate import simulate


class Peek(Block):
    """Test-only: y = u1 + 10 u2, and remembers what it was handed."""

    inputs = (Port("u1", ()), Port("u2", ()), Port("bias", (), default=0.0))
    outputs = (Port("y", ()),)
    seen: list = []

    def output(self, t, u, x, s):
        Peek.seen.append(u)
        return (u.u1 + 10.0 * u.u2 + u.bias,)


if "test.Peek" not in all_blocks():
    register("test.Peek")(Peek)


def test_signals_are_named_after_block_and_port():
    system = CompiledSystem(load_diagram("second_order"))
    source = system.source
    assert "kd__y = " in source and "position__y = xs[" in source
    assert not re.search(r"\bv\d+_\d+\b", source)


def test_names_are_identifiers_and_unique():
    b = DiagramBuilder("names")
    for name in ("a.b", "a_b", "1st", "for", "x-y"):
        b.add(name, "sources.Sine")
    b.add("p", "test.Peek")
    b.connect("a.b.y", "p.u1")
    b.connect("a_b.y", "p.u2")
    d = b.build()
    system = CompiledSystem(d)
    names = signal_names(system.blocks)
    values = list(names.values())
    assert len(set(values)) == len(values)
    assert all(v.isidentifier() and "__" in v for v in values)
    by_block = {system.blocks[i].name: n for (i, j), n in names.items() if j == 0}
    assert by_block["a.b"] in ("a_b__y", "a_b__y_2") and by_block["a_b"] in ("a_b__y", "a_b__y_2")
    assert by_block["1st"] == "b_1st__y" and by_block["x-y"] == "x_y__y" and by_block["for"] == "for__y"
    assert "p__bias__default" in system.source   # the unwired optional input's default


def test_a_called_block_reads_its_inputs_by_name():
    b = DiagramBuilder("peek")
    b.add("one", "sources.Constant", k=1.0)
    b.add("two", "sources.Step", height=2.0, start_time=0.5)
    b.add("p", "test.Peek")
    b.connect("one.y", "p.u1")
    b.connect("two.y", "p.u2")
    b.log("p.y")
    b.settings = b.settings.replace(duration=1.0, step=0.1)
    Peek.seen.clear()
    r = simulate(b.build())
    np.testing.assert_allclose(r["p.y"], np.where(r.t >= 0.5 - 1e-9, 21.0, 1.0))
    u = Peek.seen[-1]
    assert u._fields == ("u1", "u2", "bias") and tuple(u) == (1.0, 2.0, 0.0)   # by name and by position


def test_a_declared_discrete_state_is_logged():
    """discrete.UnitDelay's state ``last`` is its output y (the input of the hit before):
    both logs agree, and y lags u by one sample."""
    b = DiagramBuilder("delay")
    b.add("ramp", "sources.Ramp", height=1.0, duration=1.0)
    b.add("zoh", "discrete.ZeroOrderHold", period=0.1)
    b.add("d", "discrete.UnitDelay", period=0.1, y_start=-1.0)
    b.connect("ramp.y", "zoh.u")
    b.connect("zoh.y", "d.u")
    for p in ("zoh.y", "d.y", "d.last"):
        b.log(p)
    b.settings = b.settings.replace(duration=1.0, step=0.1)
    r = simulate(b.build())
    np.testing.assert_array_equal(r["d.last"], r["d.y"])
    np.testing.assert_allclose(r["d.y"][1:], r["zoh.y"][:-1])
    assert r["d.y"][0] == -1.0


def test_logging_a_vector_state_of_the_gait_controller(tmp_path):
    """The automaton's state and feet, as logged, are what its outputs show at the same
    step: both come from the state in effect, before that step's update."""
    path = tmp_path / "d.yaml"
    path.write_text(f"extends: {find('dog_trot')}\n"
                    "log: [gait.state, gait.foot, gait.leg_state, gait.p_feet]\n")
    r = simulate(load_diagram(path, duration=0.3))
    assert r["gait.state"].shape == (len(r.t), 4) and r["gait.foot"].shape == (len(r.t), 4, 3)
    assert set(np.unique(r["gait.state"])) <= {1, 2, 3, 4} and len(np.unique(r["gait.state"])) > 1
    np.testing.assert_array_equal(r["gait.state"], r["gait.leg_state"])
    np.testing.assert_array_equal(r["gait.foot"], r["gait.p_feet"])


def test_an_unknown_log_entry_names_the_states(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text(textwrap.dedent("""
        blocks:
          s: {type: sources.Sine}
          d: {type: discrete.UnitDelay, params: {period: 0.01}}
        connections: [s.y -> d.u]
        log: [d.lst]
        """).lstrip())
    with pytest.raises(DiagramError) as info:
        load_diagram(path)
    (err,) = info.value.errors
    text = err.format()
    assert text.startswith(f"{path}:5:")
    assert "has no output or discrete state 'lst'" in text and "did you mean 'last'?" in text


def test_gaitflow_compile_prints_the_named_code(capsys):
    assert main(["compile", "diagrams/teaching/second_order.yaml"]) == 0
    out = capsys.readouterr().out
    assert "def major(t, X, S, H, oh, uh, R, r):" in out and "def deriv(t, X, S, H):" in out
    assert "kd__y = " in out and "accel__y = kp__y - kd__y" in out
    compile(out, "<listing>", "exec")   # the listing is the Python that runs
    assert main(["compile", "dog_trot"]) == 0
    out = capsys.readouterr().out
    assert "controller__F_r, controller__T_r, = _O" in out and "(body.RigidBody): _O4, _D4" in out


def test_gaitflow_compile_reports_a_bad_file(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("blocks:\n  g: {type: math.Gian}\n")
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:2:") and "did you mean 'math.Gain'" in err
