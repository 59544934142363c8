"""creature_import: a hand-written quadruped (tests/blocks/locomotion/models) measured into
a creature: hips, segments, bend, mass and the inertia about the c.o.g. against answers
worked out here point by point (parallel axis theorem), and the located errors."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.locomotion.creature import parse_creature
from gaitflow.blocks.locomotion.creature_import import STAND_SHARE, find_legs, import_creature, reduce_segments
from gaitflow.blocks.locomotion.feasibility import check_creature
from gaitflow.blocks.locomotion.robot_models import read_model
from gaitflow.blocks.locomotion.scaling import template_name
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file

MODELS = Path(__file__).with_name("models")
#: box_dog's legs: name, hip (x, y) in the model, the knee's x offset (front: behind)
LEGS = [("LF", 0.3, 0.1, -0.05), ("RF", 0.3, -0.1, -0.05), ("LH", -0.3, 0.1, 0.05), ("RH", -0.3, -0.1, 0.05)]


def template(legs: int) -> dict:
    return load_file(shipped.find(template_name(None, legs), "creature"))


def box_dog_answers(trunk_mass, trunk_inertia):
    """(mass, c.o.g., inertia about it) of box_dog summed by hand: the trunk at (0.02, 0,
    0.71), per leg a 1 kg thigh, a 0.5 kg shin and a 0.1 kg foot at their centres."""
    parts = [(trunk_mass, np.array([0.02, 0, 0.71]), np.diag(trunk_inertia))]
    for _, x, y, k in LEGS:
        parts += [(1.0, np.array([x + k / 2, y, 0.55]), np.diag([0.01, 0.01, 0.001])),
                  (0.5, np.array([x + k / 2, y, 0.25]), np.diag([0.004, 0.004, 0.0005])),
                  (0.1, np.array([x, y, 0.1]), np.diag([1e-5] * 3))]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        dx, dy, dz = c - com
        inertia += i + m * np.array([[dy**2 + dz**2, -dx * dy, -dx * dz], [-dx * dy, dx**2 + dz**2, -dy * dz],
                                     [-dx * dz, -dy * dz, dx**2 + dy**2]])
    return mass, com, inertia


@pytest.mark.parametrize("file, trunk", [
    ("box_dog.urdf", (10.0, [0.1, 0.4, 0.45])),
    ("box_dog.xml", (12.0, [12 / 12 * (0.2**2 + 0.1**2), 12 / 12 * (0.6**2 + 0.1**2), 12 / 12 * (0.6**2 + 0.2**2)])),
])
def test_box_dog_measured(file, trunk):
    if file.endswith(".xml"):
        pytest.importorskip("mujoco")
    model = read_model(MODELS / file)
    mass, com, inertia = box_dog_answers(*trunk)
    _, _, m, i, legs = find_legs(model)
    assert m == pytest.approx(mass) and np.allclose(i, inertia, atol=1e-9)
    assert [l.name for l in legs] == ["LF", "RF", "LH", "RH"]
    side = np.hypot(0.05, 0.3)
    for leg, (name, x, y, k) in zip(legs, LEGS):
        assert leg.name == name and leg.bodies[0].endswith("thigh" if file.endswith(".xml") else "hip")
        assert np.allclose(leg.points[0], np.array([x, y, 0.7]) - com)          # roll and pitch merged
        assert np.allclose(leg.segments, [side, side]) and leg.bend == ("back" if k < 0 else "forward")
    data, report = import_creature(model, template)
    c = parse_creature(data)
    assert c.mass == pytest.approx(mass, rel=1e-6) and np.allclose(c.inertia, inertia, rtol=1e-5, atol=1e-9)
    L = 2 * side     # the pose stands the legs straight (0.6 m of 0.608 m): lowered to STAND_SHARE of L
    assert report["pose_height"] == pytest.approx(0.6 + com[2] - 0.7) and report["lowered_from"] is not None
    assert c.height + c.legs[0].hip_B[2] == pytest.approx(STAND_SHARE * L, abs=1e-3)
    assert np.allclose([leg.stance_offset for leg in c.legs], 0, atol=1e-4)    # feet under the hips
    assert [f for f in check_creature(c) if f.severity == "error"] == []
    assert set(data["gaits"]) == {"walk", "trot"}


def test_standing_height_given():
    data, report = import_creature(read_model(MODELS / "box_dog.urdf"), template, height=0.45)
    assert data["body"]["height"] == 0.45 and report["lowered_from"] is None


def test_reduce_segments_makes_the_shortest_segments_joints_rigid():
    pts = np.array([[0, 0, 0], [0, 0, -0.3], [0, 0, -0.35], [0, 0, -0.6], [0.02, 0, -0.7]])
    out = reduce_segments(pts, 3)     # the 5 cm segment joins its shorter neighbour
    assert np.allclose(out, pts[[0, 1, 3, 4]])
    assert len(reduce_segments(pts, 2)) == 3


def _urdf(tmp_path, text: str) -> Path:
    path = tmp_path / "m.urdf"
    path.write_text(text)
    return path


def test_a_model_with_no_legs_is_a_located_error(tmp_path):
    path = _urdf(tmp_path, '<robot name="brick">\n  <link name="brick">\n    <inertial><mass value="3"/>'
                 '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>\n  </link>\n</robot>')
    with pytest.raises(GaitflowError, match="no legs found") as e:
        import_creature(read_model(path), template)
    assert (e.value.loc.file, e.value.loc.line) == (str(path), 2) and e.value.hint


def test_a_model_without_masses_is_a_located_error(tmp_path):
    text = (MODELS / "box_dog.urdf").read_text()

    path = _urdf(tmp_path, re.sub(r'<mass value="[^"]*"/>', '<mass value="0"/>', text))
    with pytest.raises(GaitflowError, match="no mass") as e:
        import_creature(read_model(path), template)
    assert e.value.loc.line > 1 and "inertial" in e.value.hint


def test_a_leg_of_one_segment_is_a_located_error(tmp_path):
    text = (MODELS / "box_dog.urdf").read_text().replace(
        '<joint name="front_left_knee" type="revolute">', '<joint name="front_left_knee" type="fixed">')
    path = _urdf(tmp_path, text)
    with pytest.raises(GaitflowError, match="leg LF .* has 1 segment") as e:
        import_creature(read_model(path), template)
    line = next(i for i, s in enumerate(text.splitlines(), 1) if 'link name="front_left_hip"' in s)
    assert e.value.loc.line == line and "knee" in e.value.hint


def test_too_many_segments_asks_for_segments(tmp_path):
    text = (MODELS / "box_dog.urdf").read_text()
    text = text.replace('<joint name="back_left_ankle" type="fixed"><parent link="back_left_shin"/>'
                        '<child link="back_left_foot"/><origin xyz="-0.05 0 -0.3"/>',
                        '<joint name="back_left_ankle" type="revolute"><parent link="back_left_shin"/>'
                        '<child link="back_left_mid"/><origin xyz="-0.05 0 -0.15"/></joint>\n'
                        '  <link name="back_left_mid"/>\n'
                        '  <joint name="back_left_mid2" type="revolute"><parent link="back_left_mid"/>'
                        '<child link="back_left_mid2"/><origin xyz="0 0 -0.08"/></joint>\n'
                        '  <link name="back_left_mid2"/>\n'
                        '  <joint name="back_left_toe" type="revolute"><parent link="back_left_mid2"/>'
                        '<child link="back_left_foot"/><origin xyz="0 0 -0.1"/></joint>\n'
                        '  <joint name="back_left_tip" type="revolute"><parent link="back_left_foot"/>'
                        '<child link="back_left_tip"/><origin xyz="0 0 -0.05"/>')
    text = text.replace("</robot>", '  <link name="back_left_tip"/>\n</robot>')
    path = _urdf(tmp_path, text)
    with pytest.raises(GaitflowError, match="leg LH .* has 5 segments") as e:
        import_creature(read_model(path), template)
    assert "--segments 4" in e.value.hint
    data, _ = import_creature(read_model(path), template, segments=3)
    assert len(data["legs"][2]["segments"]) == 3 and len(data["legs"][0]["segments"]) == 2


def test_feet_not_in_left_right_pairs_is_a_located_error(tmp_path):
    text = (MODELS / "box_dog.urdf").read_text().replace('<origin xyz="-0.3 -0.1 0"/>', '<origin xyz="-0.3 0.3 0"/>')
    path = _urdf(tmp_path, text)
    with pytest.raises(GaitflowError, match="not in pairs") as e:
        import_creature(read_model(path), template)
    assert e.value.loc.line > 1 and "x forward" in e.value.hint


def test_stance_offset_is_the_pose_foot_or_under_the_hip(tmp_path):
    # the front left foot 4 cm ahead of its hip and 3 cm out: the shin's end moved
    text = (MODELS / "box_dog.urdf").read_text().replace(
        '<child link="front_left_foot"/><origin xyz="0.05 0 -0.3"/>',
        '<child link="front_left_foot"/><origin xyz="0.09 0.03 -0.3"/>')
    path = _urdf(tmp_path, text)
    data, _ = import_creature(read_model(path), template, height=0.45)
    assert np.allclose(data["legs"][0]["stance_offset"], [0.04, 0.03], atol=1e-4)
    assert np.allclose(data["legs"][1]["stance_offset"], [0.0, 0.0], atol=1e-4)
    data, _ = import_creature(read_model(path), template, height=0.45, feet="under-hips")
    assert np.allclose(data["legs"][0]["stance_offset"], [0.0, 0.03], atol=1e-4)
