"""The loader checks a creature file once per content and changes, not at every load."""
from __future__ import annotations

from gaitflow.blocks.locomotion import feasibility
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model import loader
from gaitflow.diagrams.model.loader import load_diagram

DOG = shipped.ROOT / "creatures" / "dog.yaml"


def test_a_creature_is_checked_once_per_content_and_changes(tmp_path, monkeypatch):
    monkeypatch.setattr(loader, "_CHECKED_CREATURES", {})
    calls = []
    real = feasibility.creature_errors
    monkeypatch.setattr(feasibility, "creature_errors", lambda *a, **k: calls.append(1) or real(*a, **k))
    creature = tmp_path / "dog.yaml"
    creature.write_text(DOG.read_text())
    diagram = tmp_path / "walk.yaml"
    diagram.write_text(f"extends: {shipped.ROOT / 'dog_walk.yaml'}\ncreature: dog.yaml\n")

    first = load_diagram(diagram)
    assert load_diagram(diagram).blocks["controller"].p.mass == first.blocks["controller"].p.mass == 30.0
    assert len(calls) == 1   # two loads, each reading the creature twice: one check
    load_diagram(diagram, {"creature.body.mass": 32.0})
    assert len(calls) == 2   # other changes: checked again
    creature.write_text(DOG.read_text().replace("mass: 30.0", "mass: 31.0", 1))
    assert load_diagram(diagram).blocks["controller"].p.mass == 31.0
    assert len(calls) == 3   # the file changed: read and checked afresh
    # each load has its own copy: changing one changes no other
    first.params["creature"]["body"]["mass"] = -1.0
    assert load_diagram(diagram).params["creature"]["body"]["mass"] == 31.0
