"""The live: section (loader.Knob): paths checked against the built diagram with located
errors, defaults for the locomotion blocks, knobs inside mapping and list parameters."""
from __future__ import annotations

import pytest

from gaitflow.blocks.framework.errors import DiagramError
from gaitflow.diagrams.model.loader import diagram_to_yaml, knob_value, load_diagram, load_diagram_text, with_knob

BASE = """
name: k
blocks:
  src: {type: sources.Constant, params: {k: 1.0}}
  kp:  {type: math.Gain, params: {k: 2.0}}
connections: [src.y -> kp.u]
log: [kp.y]
"""


def test_a_range_and_choices_are_read_and_written_back():
    d = load_diagram_text(BASE + "live:\n  - kp.k: [0.0, 10.0]\n  - src.k: [1.0, 2.0, 3.0]\n")
    assert [(k.path, k.low, k.high, k.choices) for k in d.live] == [("kp.k", 0.0, 10.0, ()),
                                                                  ("src.k", None, None, (1.0, 2.0, 3.0))]
    assert "live:" in diagram_to_yaml(d)
    again = load_diagram_text(diagram_to_yaml(d))
    assert again.live == d.live


@pytest.mark.parametrize("entry,line,message", [
    ("  - kq.k: [0.0, 1.0]", 9, "no block named 'kq'"),
    ("  - kp.kk: [0.0, 1.0]", 9, "has no parameter 'kk'"),
    ("  - kp.k: [3.0, 10.0]", 9, "outside"),
    ("  - kp.k: [1.0, 1.0]", 9, "empty"),
    ("  - kp.k: 3", 9, "expected \\[low, high\\]"),
    ("  - kp.k: [5.0, 6.0, 7.0]", 9, "not among the choices"),
])
def test_bad_knobs_are_located_errors(entry, line, message):
    with pytest.raises(DiagramError, match=message) as info:
        load_diagram_text(BASE + "live:\n" + entry + "\n")
    assert info.value.loc.line == line


def test_the_locomotion_defaults_and_knobs_inside_parameters():
    d = load_diagram("dog_walk")
    paths = [k.path for k in d.live]
    for path in ("controller.u", "controller.w", "lp.mode", "lp.weights.3", "terrain.friction.mu",
                 "gait.creature.gaits.walk.speed.1", "gait.creature.gaits.trot.speed.0"):
        assert path in paths
    assert knob_value(d, "terrain.friction.mu") == 0.8
    assert knob_value(d, "lp.weights.3") == 5.0
    change = with_knob(d, "lp.weights.3", 2.0)
    assert change == {"lp.weights": [1.0, 1.0, 1.0, 2.0, 5.0, 5.0]}
    assert with_knob(d, "terrain.friction.mu", 0.2) == {"terrain.friction": {"kind": "uniform", "mu": 0.2}}
    assert [k.path for k in load_diagram("dog_live").live][:2] == ["controller.u", "controller.w"]
