"""The creature on the command line (issue 14): validate a creature file, its schema,
extends by a shipped name from any folder, --creature FILE, --set creature=FILE and
--set creature.body.mass, and one message for a diagram with no creature."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from gaitflow.blocks.framework.errors import DiagramError
from gaitflow.cli.main import main
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.diagrams.model.yamlio import load_file

DOG = shipped.path("creatures", "dog.yaml")


def _schema_errors():
    spec = importlib.util.spec_from_file_location("cli_schema", Path(__file__).with_name("test_cli.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.schema_errors


def test_validate_recognises_a_creature_file(capsys):
    assert main(["validate", str(DOG)]) == 0
    out = capsys.readouterr().out
    assert "ok, a creature (4 legs, 30 kg" in out
    assert "walk: statically stable, 3 feet down" in out and "trot: dynamic, carried by LF+RH, then RF+LH" in out
    assert main(["validate", "hexapod"]) == 0     # a shipped creature's bare name
    assert "tripod: statically stable" in capsys.readouterr().out


def test_validate_a_creature_that_floats_exits_2_located(tmp_path, capsys):
    path = tmp_path / "cat.yaml"
    path.write_text(DOG.read_text().replace("height: 0.50", "height: 0.90"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    line = next(i for i, s in enumerate(path.read_text().splitlines(), 1) if "height: 0.90" in s)
    assert err.startswith(f"{path}:{line}:") and "cannot reach the ground" in err and "hint:" in err


def test_schema_of_the_creature_format_accepts_the_shipped_creatures(capsys):
    assert main(["schema", "--creature"]) == 0
    schema = json.loads(capsys.readouterr().out)
    check = _schema_errors()
    for name in shipped.names("creature"):
        assert check(json.loads(json.dumps(load_file(shipped.find(name, "creature")))), schema) == [], name
    bad = json.loads(json.dumps(load_file(DOG)))
    bad["body"]["mas"] = 3.0
    assert check(bad, schema)
    # the spider's sprawled 4-segment legs are in the format; a fifth segment or another bend is not
    assert "spider" in shipped.names("creature")
    wrong = json.loads(json.dumps(load_file(shipped.find("spider", "creature"))))
    wrong["legs"][0]["bend"] = "sideways"
    assert check(wrong, schema)
    leg = schema["properties"]["legs"]["items"]["properties"]
    assert (leg["segments"]["minItems"], leg["segments"]["maxItems"]) == (2, 4)   # (maxItems: not in check)


def test_extends_a_shipped_diagram_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.yaml").write_text("extends: dog_walk\nname: mine\n")
    d = load_diagram(tmp_path / "mine.yaml")
    assert d.name == "mine" and d.blocks["gait"].creature.name == "german_shepherd"
    assert main(["validate", "mine.yaml"]) == 0


def test_creature_option_replaces_the_creature(tmp_path, capsys):
    d = load_diagram("dog_walk", ["creature=" + str(shipped.find("hexapod", "creature"))])
    assert d.blocks["gait"].creature.n_legs == 6
    assert d.blocks["controller"].p.mass == 6.0        # ${creature.body.mass} follows
    assert main(["validate", "dog_walk", "--creature", "hexapod"]) == 0
    capsys.readouterr()
    assert main(["validate", "dog_walk", "--creature", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("<command line>: error: no such creature file:") and "hexapod" in err


def test_set_a_creature_value(capsys):
    d = load_diagram("dog_walk", ["creature.body.mass=5"])
    assert d.blocks["controller"].p.mass == 5.0 and d.blocks["body"].p.mass == 5.0
    d = load_diagram("dog_walk", {"creature.legs.LF.reach.forward": 0.34})   # a sweep axis: a dict
    assert d.blocks["gait"].creature.legs[0].reach[0] == 0.34
    with pytest.raises(DiagramError, match="creature has no key 'bod'") as exc:
        load_diagram("dog_walk", ["creature.bod.mass=5"])
    assert exc.value.hint == "did you mean 'body'?"
    with pytest.raises(DiagramError, match="more than max_foot_force"):   # the checker runs on the result
        load_diagram("dog_walk", ["creature.max_foot_force=100"])


def test_a_diagram_without_a_creature_gives_one_message(tmp_path, capsys):
    text = "".join(line for line in shipped.find("dog_walk").read_text().splitlines(True)
                   if not line.startswith("creature:"))
    path = tmp_path / "base.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and err[0].endswith("error: this diagram has no creature") and "--creature" in err[1]
    with pytest.raises(DiagramError, match="this diagram has no creature"):
        load_diagram(shipped.find("second_order"), ["creature.body.mass=5"])


@pytest.mark.parametrize("legs,mass,length,like", [(4, 4.0, 0.3, "cat"), (4, 500.0, 1.5, "horse"),
                                                   (6, 3.0, 0.25, "hexapod"), (8, 20.0, 0.4, "spider"),
                                                   (8, 0.5, 0.1, "spider"), (2, 60.0, 0.9, "biped"),
                                                   (4, 30.0, 0.63, "dog")])
def test_new_creature_writes_a_file_the_checker_passes(tmp_path, capsys, legs, mass, length, like):
    out = tmp_path / "new.yaml"
    assert main(["new-creature", "--legs", str(legs), "--mass", str(mass), "--leg-length", str(length),
                 "--like", like, "--out", str(out)]) == 0
    assert main(["validate", str(out)]) == 0
    from gaitflow.blocks.locomotion.creature import parse_creature
    creature = parse_creature(load_file(out))
    assert creature.n_legs == legs and creature.mass == mass
    assert creature.leg_length == pytest.approx(length, rel=1e-3)
    if like == "spider":     # the shipped spider's plan: sprawled legs of four segments
        assert all(leg.bend == "outward" and len(leg.segments) == 4 for leg in creature.legs)


def test_new_creature_gaits_are_froude_scaled():
    """Same Froude number v^2 / (g L): a dog-plan creature of four times the leg length
    has twice the speeds and half the stride frequencies (where the reach needs no cut)."""
    from gaitflow.cli.creature import scaled_creature
    small, big = scaled_creature(4, 30.0, 0.63, "dog"), scaled_creature(4, 30.0, 2.52, "dog")
    for name in ("walk", "trot"):
        a, b = small["gaits"][name], big["gaits"][name]
        assert b["speed"] == pytest.approx([2 * v for v in a["speed"]], rel=2e-3)
        fa = a["frequency"][0] + a["frequency"][1] * a["speed"][1]
        fb = b["frequency"][0] + b["frequency"][1] * b["speed"][1]
        assert fb == pytest.approx(fa / 2, rel=2e-3)


def test_new_creature_refuses_a_plan_of_another_leg_count(capsys):
    assert main(["new-creature", "--legs", "3", "--mass", "20", "--leg-length", "0.5", "--like", "dog"]) == 2
    assert "--like dog has 4 legs, not 3" in capsys.readouterr().err


@pytest.mark.slow
def test_a_new_creature_walks_on_the_shipped_base_unchanged():
    """Sizes from the creature: the 500 kg horse from new-creature walks dog_walk with no
    block parameter changed (force limit, timings and speed scale with it)."""
    import yaml

    from gaitflow.cli.creature import scaled_creature
    from gaitflow.solvers.simulate import simulate
    horse = scaled_creature(4, 500.0, 1.5, "horse")
    path = Path(__import__("tempfile").mkdtemp()) / "horse.yaml"
    path.write_text(yaml.safe_dump(horse))
    d = load_diagram("dog_walk", [f"creature={path}"], duration=8.0)
    assert d.blocks["lp"].p.f_max == pytest.approx(20.0 * 500.0)
    r = simulate(d, progress=False)
    m = r.metrics
    assert r.status == "ok" and not m["fell"]
    assert m["forward_speed"] == pytest.approx(0.6 * (1.5 / 0.63) ** 0.5, rel=0.05)
    assert m["reach_error_m"]["max"] < 0.01
