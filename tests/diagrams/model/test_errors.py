"""Every user error a diagram file can hold, reported as ``file:line:col: error: message``
at the place that caused it (docs/design.md §7)."""
from __future__ import annotations

import textwrap

import pytest

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.errors import DiagramError, GaitflowError
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.loader import load_diagram


class IntSource(Block):
    """Test-only: a constant integer signal."""

    outputs = (Port("y", (), "int", doc="an integer"),)
    feedthrough = False

    def output(self, t, u, x, s):
        return (3,)


class BoolSource(Block):
    """Test-only: a constant boolean signal."""

    outputs = (Port("y", (), "bool", doc="a flag"),)
    feedthrough = False

    def output(self, t, u, x, s):
        return (True,)


class IntSink(Block):
    """Test-only: takes an integer."""

    inputs = (Port("u", (), "int", doc="an integer"),)
    outputs = ()

    def output(self, t, u, x, s):
        return ()


for _name, _cls in (("test.IntSource", IntSource), ("test.BoolSource", BoolSource), ("test.IntSink", IntSink)):
    if _name not in all_blocks():
        register(_name)(_cls)


def write(tmp_path, text: str, name: str = "d.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def where(path, needle: str, nth: int = 0) -> str:
    """``path:line:col`` (1-based) of the nth occurrence of needle in the file."""
    text = path.read_text()
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    line = text.count("\n", 0, i) + 1
    col = i - (text.rfind("\n", 0, i) + 1) + 1
    return f"{path}:{line}:{col}"


def block(path, name: str) -> str:
    """``path:line:col`` of a block's key in the ``blocks:`` mapping (indented by 2)."""
    text = path.read_text()
    i = text.index(f"\n  {name}:") + 3
    return f"{path}:{text.count(chr(10), 0, i) + 1}:3"


def errors(path, **kw) -> list[GaitflowError]:
    with pytest.raises(DiagramError) as info:
        load_diagram(path, **kw)
    return info.value.errors


def only_error(path, **kw) -> GaitflowError:
    errs = errors(path, **kw)
    assert len(errs) == 1, [e.format() for e in errs]
    return errs[0]


# ---- blocks and parameters -----------------------------------------------------------
def test_unknown_block_type_with_nearest_name(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant}
          g:   {type: math.Gian, params: {k: 2}}
        connections: [src.y -> g.u]
    """)
    e = only_error(path)
    assert e.format().splitlines()[0] == f"{where(path, 'math.Gian')}: error: unknown block type 'math.Gian'"
    assert e.hint.startswith("did you mean 'math.Gain'")


def test_unknown_block_type_without_near_names(tmp_path):
    path = write(tmp_path, "blocks:\n  g: {type: zzzz.Qqqq}\n")
    e = only_error(path)
    assert str(e.loc) == where(path, "zzzz.Qqqq")
    assert "gaitflow blocks" in e.hint


def test_unknown_parameter_with_nearest_name(tmp_path):
    path = write(tmp_path, """
        blocks:
          so: {type: continuous.SecondOrder, params: {w: 1.0, yd_strat: 0.5}}
    """)
    e = errors(path)[0]
    assert e.format() == (f"{where(path, '0.5')}: error: block 'so': unknown parameter 'yd_strat'\n"
                          f"  hint: did you mean 'yd_start' or 'y_start'?")


@pytest.mark.parametrize("value, message", [
    ("abc", "block 'so': parameter 'w': expected a number, got the string 'abc'"),
    ("-2.0", "block 'so': parameter 'w': value -2.0 is below the lower bound 0.0"),
    ("true", "block 'so': parameter 'w': expected a number, got True"),
    ("[1, 2]", "block 'so': parameter 'w': expected a number, got [1, 2]"),
])
def test_bad_parameter_value(tmp_path, value, message):
    path = write(tmp_path, f"""
        blocks:
          so: {{type: continuous.SecondOrder, params: {{k: 1.0, w: {value}}}}}
          c: {{type: sources.Constant}}
        connections: [c.y -> so.u]
    """)
    e = only_error(path)
    assert e.format().splitlines()[0] == f"{where(path, value)}: error: {message}"


def test_parameter_refused_by_the_block_itself(tmp_path):
    path = write(tmp_path, """
        blocks:
          sat: {type: math.Saturation, params: {upper: 1.0, lower: 2.0}}
    """)
    e = only_error(path)
    assert e.format() == f"{block(path, 'sat')}: error: block 'sat': lower limit 2.0 is above upper limit 1.0"


def test_bad_expression_in_a_function_block(tmp_path):
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          f: {type: math.Function, params: {expr: "__import__('os').getcwd()"}}
        connections: [c.y -> f.u]
    """)
    e = only_error(path)
    assert str(e.loc) == block(path, "f")
    assert e.message.startswith("block 'f': parameter 'expr': function ")
    assert "is not allowed" in e.message


def test_missing_required_parameter(tmp_path):
    path = write(tmp_path, """
        blocks:
          tf: {type: continuous.TransferFunction, params: {b: [1.0]}}
    """)
    e = only_error(path)
    assert e.format() == (f"{block(path, 'tf')}: error: block 'tf': missing required parameter 'a' "
                          f"(denominator coefficients)")


def test_unknown_key_in_a_block(tmp_path):
    path = write(tmp_path, "blocks:\n  g: {type: math.Gain, parms: {k: 1}}\n")
    e = only_error(path)
    assert e.format().startswith(f"{where(path, 'parms')}: error: block 'g': unknown key 'parms'\n"
                                 f"  hint: did you mean 'params'")


# ---- connections -----------------------------------------------------------------------
def test_unknown_input_port(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant}
          so:  {type: continuous.SecondOrder}
        connections:
          - src.y -> so.uu
    """)
    e = only_error(path)
    assert e.format() == (f"{where(path, 'src.y -> so.uu')}: error: connection src.y -> so.uu: block 'so' "
                          f"(continuous.SecondOrder) has no input 'uu'\n  hint: did you mean 'u'?")


def test_unknown_output_port_and_wrong_direction(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant}
          g:   {type: math.Gain}
          h:   {type: math.Gain}
        connections:
          - src.yy -> g.u
          - g.u -> h.u
    """)
    e1, e2 = errors(path)
    assert e1.format() == (f"{where(path, 'src.yy')}: error: connection src.yy -> g.u: block 'src' "
                           f"(sources.Constant) has no output 'yy'\n  hint: did you mean 'y'?")
    assert str(e2.loc) == where(path, "g.u -> h.u")
    assert e2.hint == "g.u is an input; connections go output -> input"


def test_connection_to_an_unknown_block(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant}
          gain: {type: math.Gain}
        connections: [src.y -> gian.u, src.y -> gain.u]
    """)
    e = only_error(path)
    assert e.format() == (f"{where(path, 'src.y -> gian.u')}: error: connection src.y -> gian.u: "
                          f"no block named 'gian'\n  hint: did you mean 'gain'?")


def test_malformed_connection(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant}
        connections: [src.y => g.u]
    """)
    e = errors(path)[0]
    assert str(e.loc) == where(path, "src.y => g.u")
    assert e.hint == "write connections as 'a.y -> b.u'"


def test_size_mismatch(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Constant, params: {k: [1, 2]}}
          so:  {type: continuous.SecondOrder}
        connections:
          - src.y -> so.u
    """)
    e = only_error(path)
    assert e.format() == (f"{where(path, 'src.y -> so.u')}: error: connection src.y -> so.u: size mismatch, "
                          f"src.y has shape (2,) but so.u takes ()")


def test_size_mismatch_between_inherited_sizes(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: sources.Constant, params: {k: [1, 2]}}
          b: {type: sources.Constant, params: {k: [1, 2, 3]}}
          s: {type: math.Sum}
        connections: [a.y -> s.u1, b.y -> s.u2]
    """)
    e = only_error(path)
    assert str(e.loc) == block(path, "s")
    assert e.message.startswith("block 's': ") and "broadcast" in e.message


def test_dtype_mismatch(tmp_path):
    path = write(tmp_path, """
        blocks:
          c:    {type: sources.Constant}
          flag: {type: test.BoolSource}
          n:    {type: test.IntSource}
          a:    {type: test.IntSink}
          b:    {type: test.IntSink}
          g:    {type: math.Gain}
          k:    {type: test.IntSink}
        connections:
          - c.y -> a.u
          - flag.y -> b.u
          - n.y -> g.u
          - n.y -> k.u
    """)
    e1, e2 = errors(path)
    assert e1.format() == (f"{where(path, 'c.y -> a.u')}: error: connection c.y -> a.u: dtype mismatch, "
                           f"c.y is float but a.u takes int")
    assert e2.format() == (f"{where(path, 'flag.y -> b.u')}: error: connection flag.y -> b.u: dtype mismatch, "
                           f"flag.y is bool but b.u takes int")
    # int into float (g) and int into int (k) are fine: no error for them


def test_input_wired_twice(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: sources.Constant}
          b: {type: sources.Step}
          g: {type: math.Gain}
        connections:
          - a.y -> g.u
          - b.y -> g.u
    """)
    e = only_error(path)
    assert e.format() == (f"{where(path, 'b.y -> g.u')}: error: input g.u is wired twice (a.y and b.y)\n"
                          f"  hint: first connected at {where(path, 'a.y -> g.u')}")


def test_input_left_unwired(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: sources.Constant}
          s: {type: math.Sum, params: {signs: "+-"}}
        connections:
          - a.y -> s.u1
    """)
    e = only_error(path)
    assert e.format() == (f"{block(path, 's')}: error: input s.u2 of block 's' (math.Sum) is not connected\n"
                          f"  hint: add a connection 'some_block.y -> s.u2'")


def test_algebraic_loop_is_named_block_by_block(tmp_path):
    path = write(tmp_path, """
        blocks:
          ref: {type: sources.Step}
          err: {type: math.Sum, params: {signs: "+-"}}
          kp:  {type: math.Gain, params: {k: 2.0}}
          lim: {type: math.Saturation}
        connections:
          - ref.y -> err.u1
          - err.y -> kp.u
          - kp.y -> lim.u
          - lim.y -> err.u2
    """)
    e = only_error(path)
    assert e.format().splitlines()[0] == (
        f"{where(path, 'err.y -> kp.u')}: error: algebraic loop: err -> kp -> lim -> err "
        f"(err.y -> kp.u -> kp.y -> lim.u -> lim.y -> err.u2)")
    assert "without direct feedthrough" in e.hint


def test_a_loop_through_an_integrator_is_no_algebraic_loop(tmp_path):
    path = write(tmp_path, """
        blocks:
          err: {type: math.Sum, params: {signs: "+-"}}
          ref: {type: sources.Step}
          x:   {type: continuous.Integrator}
        connections: [ref.y -> err.u1, x.y -> err.u2, err.y -> x.u]
    """)
    d = load_diagram(path)
    assert d.order.index("x") < d.order.index("err")


def test_loop_of_inherited_sizes_is_reported_as_the_algebraic_loop(tmp_path):
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          s: {type: math.Sum, params: {signs: "+-"}}
          g: {type: math.Gain}
        connections: [c.y -> s.u1, s.y -> g.u, g.y -> s.u2]
    """)
    e = only_error(path)
    assert e.message.startswith("algebraic loop: ")


def test_bad_log_entry(tmp_path):
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
        log: [c.yy, d.y]
    """)
    e1, e2 = errors(path)
    assert e1.format() == f"{where(path, 'c.yy')}: error: log: block 'c' has no output 'yy'\n  hint: did you mean 'y'?"
    assert e2.format().startswith(f"{where(path, 'd.y')}: error: log: no block named 'd'")


def test_several_errors_are_reported_together_in_file_order(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: math.Gian}
          b: {type: math.Gain, params: {kk: 1}}
          c: {type: sources.Constant, params: {k: abc}}
    """)
    errs = errors(path)
    assert [e.loc.line for e in errs] == [2, 3, 4]
    with pytest.raises(DiagramError) as info:
        load_diagram(path)
    lines = info.value.format().splitlines()
    assert [ln.split(": error: ")[0] for ln in lines if ": error: " in ln] == [str(e.loc) for e in errs]


# ---- the file ------------------------------------------------------------------------
def test_unknown_diagram_parameter(tmp_path):
    path = write(tmp_path, """
        params: {w: 2.0}
        blocks:
          g: {type: math.Gain, params: {k: "${x} * 2"}}
    """)
    e = only_error(path)
    loc = where(path, '"${x}')   # the value, from its opening quote
    assert e.format() == (f"{loc}: error: unknown diagram parameter ${{x}}\n"
                          f"  hint: diagram parameters: w")


def test_unknown_diagram_parameter_with_nearest_name(tmp_path):
    path = write(tmp_path, """
        params: {omega: 2.0}
        blocks:
          g: {type: math.Gain, params: {k: "${omgea}"}}
    """)
    e = only_error(path)
    assert e.hint == "did you mean 'omega'?"


def test_yaml_syntax_error(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: math.Gain
          b: 2
    """)
    e = only_error(path)
    assert e.format() == f"{path}:3:4: error: YAML syntax: expected ',' or '}}', but got ':'"


def test_duplicate_key(tmp_path):
    path = write(tmp_path, """
        blocks:
          a: {type: math.Gain}
          a: {type: math.Gain}
    """)
    e = only_error(path)
    assert e.format() == f"{where(path, 'a:', 1)}: error: duplicate key 'a'\n  hint: first given at line 2"


def test_duplicate_key_inside_a_flow_mapping(tmp_path):
    path = write(tmp_path, "blocks:\n  g: {type: math.Gain, params: {k: 1, k: 2}}\n")
    e = only_error(path)
    assert str(e.loc) == where(path, "k: 2")


def test_extends_cycle(tmp_path):
    a = write(tmp_path, "extends: b.yaml\nblocks: {}\n", "a.yaml")
    b = write(tmp_path, "extends: a.yaml\nblocks: {}\n", "b.yaml")
    e = only_error(a)
    assert e.format() == f"{where(b, 'a.yaml')}: error: extends cycle: a.yaml -> b.yaml -> a.yaml"


def test_extends_itself(tmp_path):
    a = write(tmp_path, "extends: a.yaml\nblocks: {}\n", "a.yaml")
    assert only_error(a).format() == f"{a}:1:10: error: extends cycle: a.yaml -> a.yaml"


def test_extends_missing_file(tmp_path):
    path = write(tmp_path, "name: v\nextends: nope.yaml\nblocks: {}\n")
    e = only_error(path)
    assert e.format() == (f"{path}:2:10: error: extends: no such file 'nope.yaml'\n"
                          f"  hint: paths are relative to {tmp_path}")


def test_unknown_simulation_setting(tmp_path):
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
        simulation: {duration: 1.0, stepp: 0.1}
    """)
    e = only_error(path)
    assert e.format() == f"{where(path, 'stepp')}: error: simulation: unknown setting 'stepp'\n  hint: did you mean 'step'?"


@pytest.mark.parametrize("setting, message", [
    ("duration: abc", "simulation: duration must be a float, got 'abc'"),
    ("duration: -1.0", "simulation: duration must be a positive finite number of seconds, got -1.0"),
    ("seed: 1.5", "simulation: seed must be an integer, got 1.5"),
    ("step: true", "simulation: step must be a float, got True"),
])
def test_bad_simulation_value(tmp_path, setting, message):
    path = write(tmp_path, f"blocks:\n  c: {{type: sources.Constant}}\nsimulation: {{{setting}}}\n")
    e = only_error(path)
    value = setting.split(": ")[1]
    assert e.format() == f"{path}:3:{14 + len(setting) - len(value)}: error: {message}"


def test_unknown_top_level_key(tmp_path):
    path = write(tmp_path, "blocks: {}\nsimulaton: {duration: 1.0}\n")
    e = only_error(path)
    assert e.format().splitlines()[0] == f"{path}:2:1: error: unknown key 'simulaton' in a diagram"
    assert e.hint.startswith("did you mean 'simulation'")


def test_remove_of_an_unknown_block(tmp_path):
    write(tmp_path, "blocks:\n  c: {type: sources.Constant}\n", "base.yaml")
    path = write(tmp_path, "extends: base.yaml\nremove: [cc]\n")
    e = only_error(path)
    assert e.format() == f"{path}:2:10: error: remove: the base has no block 'cc'\n  hint: did you mean 'c'?"


def test_subsystem_without_the_port(tmp_path):
    write(tmp_path, """
        blocks:
          g: {type: math.Gain}
        ports:
          inputs: {u: g.u}
          outputs: {y: g.y}
    """, "sub.yaml")
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          s: {diagram: sub.yaml}
        connections: [c.y -> s.in]
    """)
    e = only_error(path)
    assert e.format() == (f"{where(path, 'c.y -> s.in')}: error: subsystem 's' has no external input 'in'\n"
                          f"  hint: its inputs: u (declare them under ports:)")


def test_subsystem_file_missing(tmp_path):
    path = write(tmp_path, "blocks:\n  s: {diagram: nope.yaml}\n")
    e = only_error(path)
    assert e.format() == f"{where(path, 'nope.yaml')}: error: block 's': no such diagram 'nope.yaml'"


def test_override_of_an_unknown_parameter(tmp_path):
    path = write(tmp_path, "params: {w: 1.0}\nblocks:\n  g: {type: math.Gain, params: {k: '${w}'}}\n"
                           "  c: {type: sources.Constant}\nconnections: [c.y -> g.u]\n")
    e = only_error(path, overrides=["ww=2"])
    assert e.message == "diagram has no parameter 'ww'" and e.hint == "did you mean 'w'?"
    e = only_error(path, overrides=["gg.k=2"])
    assert e.format() == "<command line>: error: --set gg.k: no block named 'gg'\n  hint: did you mean 'g'?"
    e = only_error(path, overrides=["g.kk=2"])
    assert e.format() == "<command line>: error: block 'g': unknown parameter 'kk'\n  hint: did you mean 'k'?"


def test_missing_file():
    with pytest.raises(GaitflowError, match="no such diagram file: /nonexistent/x.yaml"):
        load_diagram("/nonexistent/x.yaml")


def test_python_builder_errors_name_the_ports():
    b = DiagramBuilder("py")
    b.add("c", "sources.Constant", k=[1.0, 2.0])
    b.add("so", "continuous.SecondOrder")
    b.add("c", "sources.Step")
    b.connect("c.y", "so.u")
    b.connect("c", "so.u")
    with pytest.raises(DiagramError) as info:
        b.build()
    msgs = [e.message for e in info.value.errors]
    assert "block 'c' is defined twice" in msgs
    assert "expected block.port, got 'c'" in msgs
    assert len(msgs) == 2   # the later checks wait until these are fixed


def test_python_builder_size_mismatch():
    b = DiagramBuilder("py")
    b.add("c", "sources.Constant", k=[1.0, 2.0])
    b.add("so", "continuous.SecondOrder")
    b.connect("c.y", "so.u")
    with pytest.raises(DiagramError) as info:
        b.build()
    assert info.value.format() == ("<python>: error: connection c.y -> so.u: size mismatch, "
                                   "c.y has shape (2,) but so.u takes ()")


def test_an_error_inside_a_subsystem_points_into_its_file(tmp_path):
    sub = write(tmp_path, """
        blocks:
          g: {type: math.Gain}
          h: {type: math.Gian}
        connections: [g.y -> h.u]
        ports:
          inputs: {u: g.u}
          outputs: {y: h.y}
    """, "sub.yaml")
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant}
          s: {diagram: sub.yaml}
        connections: [c.y -> s.u]
    """)
    e = only_error(path)
    assert e.format().splitlines()[0] == f"{where(sub, 'math.Gian')}: error: unknown block type 'math.Gian'"
