"""Values of the wrong shape or out of bounds in a diagram file (issue 12, items 1 and 4):
each is a ``file:line:col`` error at the value, never a traceback, a hang or a run that
validates and then crashes."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.errors import DiagramError, GaitflowError
from gaitflow.blocks.framework.registry import register
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import (
    MAX_STEPS,
    load_diagram,
    load_diagram_text,
    parse_assignment,
)

SECOND_ORDER = shipped.find("second_order", "diagram").read_text()


def write(tmp_path, text: str, name: str = "d.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def first_error(path, **kw) -> GaitflowError:
    with pytest.raises(DiagramError) as info:
        load_diagram(path, **kw)
    return info.value.errors[0]


def variant(tmp_path, old: str, new: str):
    """second_order.yaml with one piece of text replaced."""
    assert old in SECOND_ORDER
    return write(tmp_path, SECOND_ORDER.replace(old, new, 1))


def at(path, needle: str) -> str:
    """``file:line:col`` of the first occurrence of needle in the file, or of the ``|`` in it
    (``"rtol: |0"``: the 0 after ``rtol: ``)."""
    text = path.read_text()
    i = text.index(needle.replace("|", "")) + max(needle.find("|"), 0)
    line = text.count("\n", 0, i) + 1
    return f"{path}:{line}:{i - (text.rfind(chr(10), 0, i) + 1) + 1}"


# ---- item 1: values of the wrong shape ----------------------------------------------------
@pytest.mark.parametrize("old, new, needle, message", [
    ("log: [position.y, setpoint.y, velocity.y]", "log: 1", "1\nmetrics", "log: expected a list, got 1"),
    ("params: {u: 0.707, w: 3.14}", "params: {1: 2, u: 0.707, w: 3.14}", "1: 2",
     "params: bad parameter name 1"),
    ("params: {u: 0.707, w: 3.14}", "params: [u, w]", "[u, w]", "params: expected a mapping, got a list"),
    ("name: second_order", 'name: "\\0"', '"\\0"', "name: '\\x00' has control characters"),
    ("name: second_order", "name: [a]", "[a]", "name: expected text, got a list"),
    ("simulation: {duration: 10.0, step: 1.0e-3, solver: rk4, seed: 0}", "simulation: fast", "fast",
     "simulation: expected a mapping, got the text 'fast'"),
])
def test_top_level_value_of_the_wrong_kind(tmp_path, old, new, needle, message):
    path = variant(tmp_path, old, new)
    e = first_error(path)
    assert e.message == message
    assert str(e.loc) == at(path, needle)


@pytest.mark.parametrize("child, needle, message", [
    ("connections: x\n", "connections: |x", "connections: expected a list, got the text 'x'"),
    ("log: 1\n", "log: |1", "log: expected a list, got 1"),
    ("metrics: x\n", "metrics: |x", "metrics: expected a list, got the text 'x'"),
    ("remove: x\n", "remove: |x", "remove: expected a list, got the text 'x'"),
    ("remove: [{a: 1}]\n", "{a: 1}", "remove: expected a block name, got a mapping"),
    ("params: 3\n", "params: |3", "params: expected a mapping, got 3"),
])
def test_a_variant_with_a_value_of_the_wrong_kind(tmp_path, child, needle, message):
    write(tmp_path, SECOND_ORDER, "base.yaml")
    path = write(tmp_path, "extends: base.yaml\n" + child)
    e = first_error(path)
    assert e.message == message
    assert str(e.loc) == at(path, needle)


def test_a_base_with_a_value_of_the_wrong_kind_is_reported_in_the_base(tmp_path):
    base = write(tmp_path, SECOND_ORDER.replace("log: [position.y, setpoint.y, velocity.y]", "log: 1"), "base.yaml")
    path = write(tmp_path, "extends: base.yaml\nlog: [kp.y]\n")
    e = first_error(path)
    assert (e.message, str(e.loc)) == ("log: expected a list, got 1", at(base, "1\nmetrics"))


STEP = "step_response: {signal: position.y, target: 1.0}"


@pytest.mark.parametrize("new, needle, message", [
    ("step_response: abc", "abc", "metrics: step_response: expected a mapping of arguments, got the text 'abc'"),
    ("step_response: [1, 2]", "[1, 2]", "metrics: step_response: expected a mapping of arguments, got a list"),
    ("step_response: {signal: position.y, tagret: 1.0}", "tagret",
     "metrics: step_response has no argument 'tagret'"),
    ("step_response: {target: 1.0}", "{target", "metrics: step_response needs signal"),
    ("step_respons: {signal: position.y}", "step_respons", "metrics: unknown metric 'step_respons'"),
    ("{a: 1, b: 2}", "{a: 1", "metrics: expected a metric's name or {name: {arg: value}}, got a mapping"),
])
def test_metric_entries(tmp_path, new, needle, message):
    path = variant(tmp_path, STEP, new)
    e = first_error(path)
    assert e.message == message
    assert str(e.loc) == at(path, needle)


def test_metric_hints():
    with pytest.raises(DiagramError) as info:
        load_diagram_text(SECOND_ORDER.replace(STEP, "step_response: {signal: position.y, tagret: 1.0}"))
    assert info.value.errors[0].hint.startswith("did you mean 'target'")
    with pytest.raises(DiagramError) as info:
        load_diagram_text(SECOND_ORDER.replace(STEP, "step_respons: {signal: position.y}"))
    assert info.value.errors[0].hint.startswith("did you mean 'step_response'?")


def test_ports_of_the_wrong_kind(tmp_path):
    path = write(tmp_path, """
        blocks:
          k: {type: math.Gain}
        ports: {inputs: x}
    """)
    e = first_error(path)
    assert e.message == "ports: inputs: expected a mapping of port names, got the text 'x'"
    path = write(tmp_path, """
        blocks:
          k: {type: math.Gain}
        ports: {inputs: {u: nodot}}
    """)
    assert first_error(path).message == "ports: expected block.port, got 'nodot'"


# ---- item 1: infinities reaching int(), --set ---------------------------------------------
@pytest.mark.parametrize("setting, message", [
    ("seed: 1e400", "simulation: seed must be an integer, got inf"),
    ("log_every: .inf", "simulation: log_every must be an integer, got inf"),
    ("seed: .nan", "simulation: seed must be an integer, got nan"),
    ("seed: 1" + "0" * 400, "simulation: seed must be an integer, got 1" + "0" * 400),   # float() overflows
])
def test_non_finite_integers(tmp_path, setting, message):
    path = variant(tmp_path, "seed: 0", setting)
    e = first_error(path)
    assert e.message == message
    assert str(e.loc) == at(path, setting.split(": ")[1])


@pytest.mark.parametrize("assignment, message", [
    ("u=\x00", "--set u: the value '\\x00' has control characters"),
    ("u=!custom 1", "--set u: cannot read the value '!custom 1': "),
    ("u=!!python/name:os.system", "--set u: cannot read the value '!!python/name:os.system': "),
    ("=1", "--set '=1': '' is not a parameter name"),
    ("kp.=1", "--set 'kp.=1': 'kp.' is not a parameter name"),
    ("k\x00=1", "--set 'k\\x00=1': 'k\\x00' is not a parameter name"),
])
def test_set_values_that_cannot_be_read(assignment, message):
    with pytest.raises(GaitflowError) as info:
        parse_assignment(assignment)
    assert info.value.message.startswith(message)
    assert str(info.value.loc) == "<command line>"


def test_set_values_that_can():
    assert parse_assignment("kp.k=2.5") == ("kp.k", 2.5)
    assert parse_assignment("terrain={kind: ramp, angle: 0.1}") == ("terrain", {"kind": "ramp", "angle": 0.1})
    assert parse_assignment("name=a b") == ("name", "a b")


# ---- item 4: settings that validate also run ----------------------------------------------
@pytest.mark.parametrize("old, new, needle, message", [
    ("duration: 10.0", "duration: .nan", "duration: |.nan",
     "simulation: duration must be a positive finite number of seconds, got nan"),
    ("duration: 10.0", "duration: .inf", "duration: |.inf",
     "simulation: duration must be a positive finite number of seconds, got inf"),
    ("duration: 10.0", "duration: 1e300", "step: |1.0e-3",
     f"simulation: step 0.001 s gives 1e+303 steps over 1e+300 s, more than the limit of {MAX_STEPS:.0e}"),
    ("step: 1.0e-3", "step: .nan", "step: |.nan", "simulation: step must be a positive finite number of seconds, got nan"),
    ("step: 1.0e-3", "step: 1e-30", "step: |1e-30",
     f"simulation: step 1e-30 s gives 1e+31 steps over 10 s, more than the limit of {MAX_STEPS:.0e}"),
    ("step: 1.0e-3", "step: 20.0", "duration: |10.0", "simulation: duration 10 s is shorter than one step of 20 s"),
    ("seed: 0", "seed: -1", "seed: |-1", "simulation: seed must be between 0 and 2**63 - 1, got -1"),
    ("solver: rk4", "solver: RK45, rtol: 0", "rtol: |0", "simulation: rtol must be between 1e-12 and 1, got 0.0"),
    ("solver: rk4", "solver: RK45, rtol: -1.0e-6", "rtol: |-1", "simulation: rtol must be between 1e-12 and 1, got -1e-06"),
    ("solver: rk4", "solver: RK45, rtol: .nan", "rtol: |.nan", "simulation: rtol must be between 1e-12 and 1, got nan"),
    ("solver: rk4", "solver: RK45, rtol: .inf", "rtol: |.inf", "simulation: rtol must be between 1e-12 and 1, got inf"),
    ("solver: rk4", "solver: RK45, atol: 0", "atol: |0", "simulation: atol must be between 1e-15 and 1e+06, got 0.0"),
    ("solver: rk4", "solver: RK45, atol: -1", "atol: |-1", "simulation: atol must be between 1e-15 and 1e+06, got -1.0"),
    ("solver: rk4", "solver: RK45, atol: .nan", "atol: |.nan", "simulation: atol must be between 1e-15 and 1e+06, got nan"),
    ("solver: rk4", "solver: RK45, atol: .inf", "atol: |.inf", "simulation: atol must be between 1e-15 and 1e+06, got inf"),
])
def test_settings_out_of_bounds(tmp_path, old, new, needle, message):
    path = variant(tmp_path, old, new)
    e = first_error(path)
    assert e.message == message
    assert str(e.loc) == at(path, needle)


def test_a_step_over_the_limit_says_what_step_would_do(tmp_path):
    e = first_error(variant(tmp_path, "step: 1.0e-3", "step: 1e-30"))
    assert e.hint == f"make the step at least {10.0 / MAX_STEPS:.3g} s or the duration shorter"


def test_duration_from_the_command_line_is_checked_too(tmp_path):
    path = write(tmp_path, SECOND_ORDER)
    for bad in (float("nan"), float("inf"), -1.0):
        e = first_error(path, duration=bad)
        assert str(e.loc) == "<command line>"
        assert e.message.startswith("simulation: duration must be a positive finite number")
    assert load_diagram(path, duration=0.5).settings.duration == 0.5


@pytest.mark.parametrize("text", ["", "# only a comment\n", "\n\n", "name: x\n", "blocks: {}\n"])
def test_a_diagram_without_blocks_is_refused(tmp_path, text):
    path = write(tmp_path, text)
    e = first_error(path)
    assert e.message.startswith("the diagram has no blocks")
    assert str(e.loc) == f"{path}:1:1"


# ---- load_diagram_text resolves references as a file does ------------------------------------
def test_text_extends_relative_to_the_cwd(tmp_path, monkeypatch):
    write(tmp_path, SECOND_ORDER, "base.yaml")
    monkeypatch.chdir(tmp_path)
    d = load_diagram_text("extends: base.yaml\nparams: {w: 2.0}\n")
    assert len(d.blocks) == 7
    assert d.blocks["kp"].p.k == pytest.approx(4.0)
    assert d.name == "second_order"


def test_text_extends_relative_to_a_given_folder(tmp_path):
    write(tmp_path, SECOND_ORDER, "base.yaml")
    d = load_diagram_text("extends: base.yaml\nsimulation: {duration: 2.0}\n", base_dir=tmp_path)
    assert (len(d.blocks), len(d.connections), d.settings.duration) == (7, 8, 2.0)


def test_text_with_a_creature_and_a_missing_base(tmp_path):
    shipped_dir = shipped.find("dog_walk", "diagram").parent
    d = load_diagram_text("extends: dog_walk.yaml\nsimulation: {duration: 1.0}\n", base_dir=shipped_dir)
    assert d.params["creature"]["name"]
    with pytest.raises(DiagramError) as info:
        load_diagram_text("extends: nothere.yaml\n", file="t.yaml", base_dir=tmp_path)
    assert info.value.errors[0].format().startswith("t.yaml:1:10: error: extends: no such file 'nothere.yaml'")


def test_text_with_an_unknown_top_level_key():
    with pytest.raises(DiagramError) as info:
        load_diagram_text("blocks: {k: {type: math.Gain}}\nconections: []\n")
    assert info.value.errors[0].format().startswith("<input>:2:1: error: unknown key 'conections' in a diagram")


# ---- creature files: every shape error at its value -----------------------------------------
DOG_WALK = shipped.find("dog_walk", "diagram")


def creature_variant(tmp_path, old: str, new: str):
    """dog_walk.yaml on a copy of the shipped dog with one piece of text replaced."""
    dog = (DOG_WALK.parent / "creatures" / "dog.yaml").read_text()
    assert old in dog
    (tmp_path / "creatures").mkdir(exist_ok=True)
    path = tmp_path / "creatures" / "dog.yaml"
    path.write_text(dog.replace(old, new, 1))
    write(tmp_path, DOG_WALK.read_text(), "dog_walk.yaml")
    return path


@pytest.mark.parametrize("old, new, needle, message", [
    ("phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}", "phase: [0, 0.25, 0.5, 0.75]", "phase: |[0",
     "gait walk: phase needs one offset per leg (LF, RF, LH, RH), got [0, 0.25, 0.5, 0.75]"),
    ("phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}", "phase: {LF: a, RH: 0.25, RF: 0.5, LH: 0.75}", "LF: |a",
     "gait walk: the phase of LF must be a finite number, got 'a'"),
    ("phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}", "phase: {LF: .nan, RH: 0.25, RF: 0.5, LH: 0.75}", "LF: |.nan",
     "gait walk: the phase of LF must be a finite number, got nan"),
    ("joint_limits: {hip_pitch: [-1.7, 1.3], hip_roll: [-0.6, 0.6], knee: [0.0, 2.6], paw: [-1.5, 1.5]}",
     "joint_limits: [1, 2]", "joint_limits: |[1, 2]", "leg LF joint_limits must be a mapping, got [1, 2]"),
    ("knee: [0.0, 2.6]", "knee: {a: 1}", "knee: |{a: 1}",
     "leg LF: joint limit knee must be [low, high] (finite, rad), got {'a': 1}"),
    ("knee: [0.0, 2.6]", "knee: [a, b]", "knee: |[a, b]",
     "leg LF: joint limit knee must be [low, high] (finite, rad), got ['a', 'b']"),
    ("swing_height: 0.08", "swing_height: [1, 2]", "swing_height: |[1", "swing_height must be a finite number of magnitude at most 1e+06, got [1, 2]"),
    ("swing_height: 0.08", "swing_height: {a: 1}", "swing_height: |{a", "swing_height must be a finite number of magnitude at most 1e+06, got {'a': 1}"),
    ("swing_height: 0.08", "swing_height: -0.1", "swing_height: |-0.1", "swing_height must not be negative, got -0.1"),
    ("inertia: [0.38", "inertia: [.inf", "inertia: |[.inf",
     "inertia (principal moments) must be a list of 3 finite numbers (magnitude at most 1e+06), got [inf, 1.83, 1.76]"),
    ("inertia: [0.38, 1.83, 1.76]", "inertia: [[1, 0, 0], [0, .inf, 0], [0, 0, 1]]", "inertia: |[[",
     "inertia must be a 3x3 tensor of finite numbers, got [[1, 0, 0], [0, inf, 0], [0, 0, 1]]"),
    ("inertia: [0.38, 1.83, 1.76]", "inertia: [[1, 0, 0], [0, a, 0], [0, 0, 1]]", "inertia: |[[",
     "inertia must be a 3x3 tensor of finite numbers, got [[1, 0, 0], [0, 'a', 0], [0, 0, 1]]"),
    ("mass: 30.0", "mass: .inf", "mass: |.inf", "mass must be a finite number of magnitude at most 1e+06, got inf"),
    ("mass: 30.0", "mass: 1e300", "mass: |1e300", "mass must be a finite number of magnitude at most 1e+06, got 1e+300"),
    ("segments: [0.31, 0.32]", "segments: [0.31, x]", "segments: |[0.31, x]",
     "leg LF: segments must be 2, 3 or 4 positive lengths (at most 1000 m), got [0.31, 'x']"),
    ("segments: [0.31, 0.32]", "segments: [1e200, 0.32]", "segments: |[1e200",   # was an OverflowError
     "leg LF: segments must be 2, 3 or 4 positive lengths (at most 1000 m), got [1e+200, 0.32]"),
    ("segments: [0.31, 0.32]", "segments: [0.1, 0.1, 0.1, 0.1, 0.23]", "segments: |[0.1",
     "leg LF: segments must be 2, 3 or 4 positive lengths (at most 1000 m), got [0.1, 0.1, 0.1, 0.1, 0.23]"),
    ("bend: back", "bend: sideways", "bend: |sideways",
     "leg LF: bend must be one of back, forward, outward, inward, got 'sideways'"),
    ("tail: {base: [-0.42, 0.0, 0.06], length: 0.40, pitch: -0.6}", "tail: x", "tail: |x",
     "tail must be a mapping, got 'x'"),
])
def test_creature_values(tmp_path, old, new, needle, message):
    creature = creature_variant(tmp_path, old, new)
    e = first_error(tmp_path / "dog_walk.yaml")
    assert e.message == "creature: " + message
    assert str(e.loc) == at(creature, needle)


def test_creature_parts_that_are_not_mappings(tmp_path):
    dog = (DOG_WALK.parent / "creatures" / "dog.yaml").read_text()
    body_start = dog.index("body:")
    body_end = dog.index("\nlegs:")
    creature = creature_variant(tmp_path, dog[body_start:body_end], "body: heavy")
    e = first_error(tmp_path / "dog_walk.yaml")
    assert (e.message, str(e.loc)) == ("creature: body must be a mapping, got 'heavy'", at(creature, "body: |heavy"))
    creature.write_text("- just a list\n")
    e = first_error(tmp_path / "dog_walk.yaml")
    assert (e.message.split(",")[0], str(e.loc)) == ("creature: a creature must be a mapping (name:", f"{creature}:1:1")
    creature.write_text("just text\n")
    e = first_error(tmp_path / "dog_walk.yaml")
    assert str(e.loc) == f"{creature}:1:1"


# ---- terrain, friction and sample periods: located parameter errors --------------------------
@pytest.mark.parametrize("old, new, message", [
    ("terrain: {kind: flat}", "terrain: flat",
     "parameter 'terrain': terrain: expected a mapping with a kind (flat, ramp, ramp_up_down, bump, sinusoidal, "
     "rough, grid), got 'flat'"),
    ("terrain: {kind: flat}", "terrain: null", "parameter 'terrain': terrain: expected a mapping with a kind"),
    ("terrain: {kind: flat}", "terrain: {kind: [flat]}", "parameter 'terrain': terrain: unknown kind ['flat']"),
    ("friction: {kind: uniform, mu: 0.8}", "friction: ice",
     "parameter 'friction': friction: expected a mapping with a kind (uniform, patch), got 'ice'"),
    ("friction: {kind: uniform, mu: 0.8}", "friction: ~", "parameter 'friction': friction: expected a mapping"),
    ("friction: {kind: uniform, mu: 0.8}", "friction: {kind: uniform, mu: .nan}",
     "parameter 'friction': friction uniform: mu must be finite, got nan"),
    ("terrain: {kind: flat}", "terrain: {kind: rough, std: 0.03, correlation_length: 0.3, seed: 1, resolution: .inf}",
     "parameter 'terrain': terrain rough: resolution must be finite, got inf"),
    ("terrain: {kind: flat}", "terrain: {kind: rough, std: 0.03, correlation_length: 0.3, seed: .inf}",
     "parameter 'terrain': terrain rough: seed must be finite, got inf"),
    ("terrain: {kind: flat}", "terrain: {kind: rough, std: 0.03, correlation_length: 0.3, seed: -1}",
     "parameter 'terrain': terrain rough: seed must be a non-negative integer, got -1"),
    ("terrain: {kind: flat}", "terrain: {kind: rough, std: 0.03, correlation_length: 0.3, seed: 1, resolution: 1e-5}",
     "parameter 'terrain': terrain rough: extent default at resolution 1e-05 m is 2.2e+12 grid points, "
     "more than the limit of 4e+06"),
    ("terrain: {kind: flat}", "terrain: {kind: ramp, angle: 0.1, x_start: .nan}",
     "parameter 'terrain': terrain ramp: x_start must be finite, got nan"),
])
def test_terrain_and_friction_values(tmp_path, old, new, message):
    text = DOG_WALK.read_text()
    assert old in text
    path = write(tmp_path, text.replace(old, new, 1).replace("creatures/dog.yaml", str(DOG_WALK.parent / "creatures/dog.yaml")))
    e = first_error(path)
    assert e.message.split(": ", 1)[1].startswith(message)


def test_an_infinite_patch_edge_is_allowed(tmp_path):
    text = DOG_WALK.read_text().replace("friction: {kind: uniform, mu: 0.8}",
                                        "friction: {kind: patch, mu_inside: 0.1, mu_outside: 0.8, x_min: 3, x_max: .inf}")
    path = write(tmp_path, text.replace("creatures/dog.yaml", str(DOG_WALK.parent / "creatures/dog.yaml")))
    assert load_diagram(path).blocks["terrain"].p.friction["x_max"] == float("inf")


def test_an_infinite_sample_period_is_refused(tmp_path):
    path = write(tmp_path, """
        blocks:
          src: {type: sources.Step}
          zoh: {type: discrete.ZeroOrderHold, params: {period: .inf}}
        connections: [src.y -> zoh.u]
    """)
    e = first_error(path)
    assert e.message == "block 'zoh': parameter 'period': value inf is not finite"
    assert str(e.loc) == at(path, "period: |.inf")


# ---- the default of an optional input fits the port's shape ----------------------------------
class _Needs23(Block):
    """Test-only: an optional (2, 3) input; the output is its column sums (a reshape
    error in the run if the block got a scalar)."""

    inputs = (Port("f", (2, 3), default=0.5),)
    outputs = (Port("y", (3,)),)

    def output(self, t, u, x, s):
        return (u[0].reshape(2, 3).sum(axis=0),)


class _BadDefault(Block):
    """Test-only: an optional (2,) input whose default has three entries."""

    inputs = (Port("f", (2,), default=(1.0, 2.0, 3.0)),)
    outputs = (Port("y", (2,)),)

    def output(self, t, u, x, s):
        return (u[0],)


register("test.Needs23")(_Needs23)
register("test.BadDefault")(_BadDefault)


def test_a_scalar_default_is_broadcast_to_the_port():
    from gaitflow.solvers.simulate import simulate
    d = load_diagram_text("blocks: {n: {type: test.Needs23}}\nlog: [n.y]\n"
                          "simulation: {duration: 0.01, step: 0.005}\n")
    assert np.shape(d.blocks["n"].input_ports[0].default) == (2, 3)
    result = simulate(d, progress=False)
    assert result.status == "ok"
    assert result["n.y"][-1].tolist() == [1.0, 1.0, 1.0]


def test_a_default_that_does_not_fit_is_refused_when_built():
    with pytest.raises(DiagramError) as info:
        load_diagram_text("blocks:\n  b: {type: test.BadDefault}\n")
    e = info.value.errors[0]
    assert e.message == ("input b.f of block 'b' (test.BadDefault) is not connected, and its default "
                         "(1.0, 2.0, 3.0) (shape (3,)) does not fit the shape (2,) the block needs")
    assert str(e.loc) == "<input>:2:3"


def test_dog_walk_without_the_lp_force_into_the_gait_runs(tmp_path):
    """Before: validated, then stopped at 0.525 s with a reshape error inside gait."""
    from gaitflow.solvers.simulate import simulate
    text = DOG_WALK.read_text().replace("  - lp.f_cmd -> gait.f_cmd\n", "")
    d = load_diagram_text(text, file="dog_walk.yaml", base_dir=DOG_WALK.parent)
    assert np.shape(d.blocks["gait"].input_ports[-1].default) == (4, 3)
    result = simulate(d, duration=0.6, progress=False)
    assert (result.status, result.message) == ("ok", "")
