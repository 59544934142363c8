"""``${...}`` references (diagrams/model/substitute.py), shared by diagrams and experiments."""
import pytest

from gaitflow.blocks.framework.expr import ExpressionError
from gaitflow.diagrams.model.substitute import NAME, references, substitute, whole_reference


def test_references_in_order_with_dotted_paths():
    assert references("${a} + ${ creature.body.mass } * ${a}") == ["a", "creature.body.mass", "a"]
    assert references("no refs, $ {x}, ${1x}") == []
    assert whole_reference(" ${ w } ") == "w" and whole_reference("${w} + 1") is None


def test_a_whole_reference_keeps_its_type_and_text_around_it_is_an_expression():
    gains = [1.0, 2.0]
    assert substitute("${g}", {"g": gains}) is gains
    assert substitute("${w} * 2 + ${w}", {"w": 1.5}) == 4.5
    assert substitute("${creature.body.mass} / 2", {"creature.body.mass": 30.0}) == 15.0
    with pytest.raises(ExpressionError):
        substitute("${w} +", {"w": 1.0})


def test_the_loader_and_the_experiment_file_share_it():
    from gaitflow.diagrams.model import loader
    from gaitflow.sweeps import experiment
    for mod in (loader, experiment):
        assert mod.substitute is substitute and mod.NAME is NAME and not hasattr(mod, "_REF")


def test_names():
    assert NAME.match("creature.body") and NAME.match("_x1") and not NAME.match("1x") and not NAME.match("a-b")
