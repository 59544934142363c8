"""A creature's appearance (issue 14, "looks from the file"): validated with located errors,
defaults from the preset and never from the number of legs, written by new-creature."""
from __future__ import annotations

import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.locomotion.appearance import (
    PRESET_LOOKS,
    PRESETS,
    appearance_schema,
    parse_appearance,
    parse_color,
    resolve,
)
from gaitflow.blocks.locomotion.creature import creature_schema, creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.scaling import make_creature, template_name
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file, load_text

DOG_TEXT = shipped.path("creatures", "dog.yaml").read_text()


def dog_with(appearance_line: str, tmp_path):
    """The shipped dog's file with its appearance line replaced; (path, error)."""
    assert "appearance: {preset: dog}\n" in DOG_TEXT
    path = tmp_path / "dog.yaml"
    path.write_text(DOG_TEXT.replace("appearance: {preset: dog}\n", appearance_line))
    try:
        return path, parse_creature(load_file(path))
    except GaitflowError as exc:
        return path, exc


def test_colours_by_name_and_hex():
    assert parse_color("white") == (1.0, 1.0, 1.0)
    assert parse_color("#ff8000") == (1.0, 128 / 255, 0.0)
    assert parse_color("#F80") == parse_color("#ff8800")
    with pytest.raises(GaitflowError, match="colour"):
        parse_color("#12345")


def test_the_shipped_creatures_name_their_presets():
    looks = {name: parse_creature(load_file(shipped.path("creatures", f"{name}.yaml"))).appearance.get("preset")
             for name in shipped.names("creature")}
    assert {"dog": "dog", "hexapod": "robot", "cat": "cat", "horse": "horse"}.items() <= looks.items()


def test_defaults_come_from_the_preset_not_the_leg_count(tmp_path):
    """A four-legged creature without appearance is a robot, not a German Shepherd; a
    four-legged robot keeps the robot's colours and parts."""
    path, bare = dog_with("", tmp_path)
    assert bare.n_legs == 4 and bare.appearance == {}
    look = resolve(bare.appearance)
    assert look.preset == "robot" and look.colors == PRESET_LOOKS["robot"]["colors"]
    assert look.colors["body"] != PRESET_LOOKS["dog"]["colors"]["body"] and look.ears == "none"
    # every preset differs from every other in its colours, and each has all the parts
    colours = [tuple(sorted(PRESET_LOOKS[p]["colors"].items())) for p in PRESETS]
    assert len(set(colours)) == len(PRESETS)
    assert resolve({"preset": "cat"}).head == "round" and resolve({"preset": "horse"}).feet == "hooves"


def test_overrides_replace_the_preset_values(tmp_path):
    _, c = dog_with('appearance: {preset: insect, colors: {body: white, eyes: "#00ff00"}, tail: none,\n'
                    '             markings: [saddle, socks], muzzle: 0.3, mane: true, ears: small}\n', tmp_path)
    a = c.appearance
    assert a["preset"] == "spider" and a["colors"] == {"body": "#ffffff", "eyes": "#00ff00"}
    look = resolve(a)
    assert look.colors["body"] == (1.0, 1.0, 1.0) and look.colors["legs"] == PRESET_LOOKS["spider"]["colors"]["legs"]
    assert look.markings == ("saddle", "socks") and look.muzzle == 0.3 and look.mane and look.ears == "small"
    # the normalised section survives creature_to_dict (what a run records) unchanged
    again = parse_creature(creature_to_dict(c))
    assert again.appearance == a


@pytest.mark.parametrize("line, message, where", [
    ("appearance: {preset: lion}\n", "preset must be one of", "lion"),
    ("appearance: {preset: cat, tial: thin}\n", "unknown key 'tial'", "tial"),
    ("appearance: {preset: cat, colors: {body: blurple}}\n", "colour body", "blurple"),
    ("appearance: {preset: cat, colors: {fur: red}}\n", "unknown part 'fur'", "fur"),
    ("appearance: {preset: cat, muzzle: 2}\n", "muzzle must be a number from 0 to 1", "2}"),
    ("appearance: {preset: cat, feet: claws}\n", "feet must be one of", "claws"),
    ("appearance: {preset: cat, markings: [spots]}\n", "markings must be a list", "[spots]"),
    ("appearance: {preset: cat, mane: 3}\n", "mane must be true or false", "3}"),
    ("appearance: cat\n", "appearance must be a mapping", "cat"),
])
def test_mistakes_are_located_in_the_file(tmp_path, line, message, where):
    path, err = dog_with(line, tmp_path)
    assert isinstance(err, GaitflowError), err
    text = err.format()
    assert message in text
    n = DOG_TEXT.count("\n") - DOG_TEXT.count("appearance: {preset: dog}\n") + 1
    col = line.index(where) + 1
    assert f"{path}:{n}:{col}: error: creature: appearance:" in text, text


def test_a_misspelt_preset_gets_a_hint():
    err = pytest.raises(GaitflowError, parse_appearance, load_text("preset: horce\n", "a.yaml")).value
    assert "did you mean 'horse'" in err.format()


def test_the_schema_knows_the_presets_and_the_section():
    schema = creature_schema()
    assert schema["properties"]["appearance"] == appearance_schema()
    assert {"dog", "cat", "horse", "robot", "spider", "insect", "biped"} == set(
        appearance_schema()["properties"]["preset"]["enum"])
    jsonschema = pytest.importorskip("jsonschema")
    for name in shipped.names("creature"):
        jsonschema.validate(creature_to_dict(parse_creature(load_file(shipped.path("creatures", f"{name}.yaml")))),
                            schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"preset": "lion"}, appearance_schema())


@pytest.mark.parametrize("like, legs, preset", [("cat", 4, "cat"), ("horse", 4, "horse"), ("dog", 4, "dog"),
                                                ("spider", 8, "spider"), ("biped", 2, "biped"),
                                                ("hexapod", 6, "robot")])
def test_new_creature_writes_the_preset_of_its_body_plan(like, legs, preset):
    template = load_file(shipped.path("creatures", f"{template_name(like, legs)}.yaml"))
    data = make_creature(template, legs, 5.0, 0.4, like=like)
    assert data["appearance"] == {"preset": preset}
    assert parse_creature(data).appearance == {"preset": preset}
