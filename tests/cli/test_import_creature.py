"""gaitflow import-creature (issue 14): a creature file from URDF and MJCF that the checker
passes and that stands; the real models dm_control ships (its dog and quadruped, the
``import`` extra, in the test extra too); untrusted model files exit 2 with a located error."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from gaitflow.cli.main import main
from gaitflow.diagrams.model.yamlio import load_file

MODELS = Path(__file__).resolve().parents[1] / "blocks" / "locomotion" / "models"


def _suite(name: str) -> Path:
    spec = importlib.util.find_spec("dm_control")     # its files, without importing it
    if spec is None:
        pytest.importorskip("dm_control")
    return Path(spec.submodule_search_locations[0]) / "suite" / name


def test_import_a_urdf_writes_a_creature_that_validates(tmp_path, capsys):
    out = tmp_path / "box_dog.yaml"
    assert main(["import-creature", str(MODELS / "box_dog.urdf"), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    text = out.read_text()
    assert text.startswith("# Imported from the URDF model 'box_dog'") and "TO FILL IN: gaits" in text
    assert "LF: front_left_hip -> front_left_thigh -> front_left_shin -> front_left_foot" in text
    assert main(["validate", str(out)]) == 0
    assert "ok, a creature (4 legs, 16.4 kg" in capsys.readouterr().out


@pytest.mark.parametrize("text, what, line", [
    ("<robot name='r'>\n  <link name='a'>\n</robot>\n", "not well-formed XML", 3),
    ('<?xml version="1.0"?>\n<!DOCTYPE r [\n<!ENTITY a "aaaaaaaaaa">\n<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">\n'
     '<!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;">\n]>\n<robot name="&c;"/>\n', "DOCTYPE is not allowed", 2),
    ('<robot name="brick">\n  <link name="brick"><inertial><mass value="3"/></inertial></link>\n</robot>\n',
     "no legs found", 2),
])
def test_untrusted_model_files_exit_2_located(tmp_path, capsys, text, what, line):
    path = tmp_path / "m.urdf"
    path.write_text(text)
    assert main(["import-creature", str(path), "-o", str(tmp_path / "out.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}:") and what in err and "Traceback" not in err
    assert not (tmp_path / "out.yaml").exists()


def test_options_are_checked(capsys):
    assert main(["import-creature", str(MODELS / "box_dog.urdf"), "--standing-height", "-1"]) == 2
    assert "--standing-height" in capsys.readouterr().err
    assert main(["import-creature", str(MODELS / "nope.urdf")]) == 2
    assert "cannot read the model file" in capsys.readouterr().err


DM_CONTROL = [("quadruped.xml", []), ("dog.xml", ["--segments", "3"])]


def _imported(tmp_path, name, args) -> Path:
    out = tmp_path / "imported.yaml"
    assert main(["import-creature", str(_suite(name)), "-o", str(out), *args]) == 0
    return out


@pytest.mark.parametrize("name, args", DM_CONTROL)
def test_dm_control_models_import_with_their_mass(tmp_path, capsys, name, args):
    mujoco = pytest.importorskip("mujoco")
    out = _imported(tmp_path, name, args)
    assert main(["validate", str(out)]) == 0
    data = load_file(out)
    model = mujoco.MjModel.from_xml_path(str(_suite(name)))
    assert len(data["legs"]) == 4 and [leg["name"] for leg in data["legs"]] == ["LF", "RF", "LH", "RH"]
    torso = model.body("torso").id        # the creature's bodies, not the free ball beside it
    assert data["body"]["mass"] == pytest.approx(model.body_subtreemass[torso], rel=1e-5)
    assert data["body"]["mass"] < sum(model.body_mass)


@pytest.mark.slow
@pytest.mark.parametrize("name, args", DM_CONTROL)
def test_dm_control_models_stand_and_walk_2_s(tmp_path, capsys, name, args):
    pytest.importorskip("mujoco")
    out = _imported(tmp_path, name, args)
    run = tmp_path / "run"
    assert main(["run", "dog_walk", "--creature", str(out), "--duration", "2", "--out", str(run),
                 "--no-plots", "--quiet"]) == 0
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["metrics"]["fell"] is False
    assert summary["metrics"]["fall"] is None


def test_dm_control_dog_needs_fewer_segments(capsys):
    pytest.importorskip("mujoco")
    assert main(["import-creature", str(_suite("dog.xml"))]) == 2
    err = capsys.readouterr().err
    assert "has 6 segments" in err and "hint: --segments 4" in err and ".xml:" in err
