"""robot_models: URDF and MJCF read into one tree at the default pose, and a model file
treated as untrusted input (located errors, no DOCTYPE or entities, capped sizes)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.locomotion.robot_models import parse_xml, read_model, rpy_matrix

MODELS = Path(__file__).with_name("models")


def test_rpy_is_fixed_axis_roll_then_pitch_then_yaw():
    r, p, y = 0.3, -0.5, 1.1
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    assert np.allclose(rpy_matrix((r, p, y)), rz @ ry @ rx)


def test_urdf_tree_at_the_zero_pose():
    m = read_model(MODELS / "box_dog.urdf")
    assert m.kind == "URDF" and m.name == "box_dog"
    by = {b.name: b for b in m.bodies}
    assert by["trunk"].parent == m.bodies.index(by["base_link"]) and by["trunk"].joints == []   # fixed
    assert np.allclose(by["trunk"].com, [0.02, 0, 0.71]) and by["trunk"].mass == 10
    shin = by["front_left_shin"]
    assert np.allclose(shin.origin, [0.25, 0.1, 0.4]) and np.allclose(shin.joints, [[0.25, 0.1, 0.4]])
    assert np.allclose(shin.com, [0.275, 0.1, 0.25])
    assert np.allclose(by["front_left_foot"].origin, [0.3, 0.1, 0.1]) and by["front_left_foot"].joints == []
    assert by["front_left_foot"].loc.line > 1


def test_urdf_joint_rotation_turns_the_child_and_its_inertia(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text('<robot name="r"><link name="a"/><link name="b"><inertial><origin xyz="1 0 0"/>'
                    '<mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>'
                    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                    '<origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/></joint></robot>')
    b = read_model(path).bodies[1]
    assert np.allclose(b.com, [0, 1, 1]) and np.allclose(np.diag(b.inertia), [2, 1, 3])


def test_mjcf_compiled_by_mujoco_with_geom_masses():
    pytest.importorskip("mujoco")
    m = read_model(MODELS / "box_dog.xml")
    by = {b.name: b for b in m.bodies}
    trunk = by["trunk"]
    assert trunk.mass == pytest.approx(12.0)         # 0.6 x 0.2 x 0.1 m at 1000 kg/m^3
    assert np.allclose(np.diag(trunk.inertia), [12 / 12 * (0.2**2 + 0.1**2), 12 / 12 * (0.6**2 + 0.1**2),
                                                12 / 12 * (0.6**2 + 0.2**2)])
    assert np.allclose(trunk.com, [0.02, 0, 0.71]) and trunk.joints == []     # a free joint is no leg joint
    assert len(by["front_left_thigh"].joints) == 2 and np.allclose(by["front_left_thigh"].joints, [0.3, 0.1, 0.7])
    line = next(i for i, s in enumerate((MODELS / "box_dog.xml").read_text().splitlines(), 1)
                if 'name="front_left_shin"' in s)
    assert by["front_left_shin"].loc.line == line


@pytest.mark.parametrize("text, where, what", [
    ("<robot><link name='a'>", (1, 23), "not well-formed XML"),
    ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n <!ENTITY lol2 "&lol;&lol;&lol;&lol;">\n]>\n'
     "<robot>&lol2;</robot>", (2, None), "DOCTYPE is not allowed"),
    ("<robot>" + "<a>" * 300 + "</a>" * 300 + "</robot>", (1, None), "nested more than 200 deep"),
    ("<scene/>", (1, 1), "neither a URDF"),
])
def test_untrusted_xml_is_refused_where_it_goes_wrong(tmp_path, text, where, what):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(GaitflowError) as e:
        read_model(path)
    loc = e.value.loc
    assert what in e.value.message and loc.file == str(path) and loc.line == where[0]
    assert where[1] is None or loc.col == where[1]


def test_a_file_over_the_size_cap_is_refused_before_parsing():
    with pytest.raises(GaitflowError, match="more than the"):
        parse_xml(b"<robot>" + b" " * 20_000_001 + b"</robot>", "big.urdf")


def test_a_joint_naming_a_missing_link_is_located(tmp_path):
    path = tmp_path / "j.urdf"
    path.write_text('<robot name="r">\n<link name="a"/>\n<joint name="j" type="fixed">\n  <parent link="a"/>'
                    '\n  <child link="nope"/>\n</joint></robot>')
    with pytest.raises(GaitflowError, match="must name a link") as e:
        read_model(path)
    assert (e.value.loc.line, e.value.loc.col) == (5, 3)


def test_mjcf_that_mujoco_refuses_is_located(tmp_path):
    pytest.importorskip("mujoco")
    path = tmp_path / "bad.xml"
    path.write_text('<mujoco>\n  <worldbody>\n    <body name="a" bogus="1"/>\n  </worldbody>\n</mujoco>\n')
    with pytest.raises(GaitflowError, match="MuJoCo cannot compile") as e:
        read_model(path)
    assert e.value.loc.line == 3


def test_a_long_urdf_chain_is_read_without_recursion(tmp_path):
    n = 3000
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 -0.001"/></joint>' for i in range(n - 1))
    path = tmp_path / "chain.urdf"
    path.write_text(f'<robot name="chain">{links}{joints}</robot>')
    m = read_model(path)
    assert len(m.bodies) == n and m.bodies[-1].parent == n - 2
    assert m.bodies[-1].origin[2] == pytest.approx(-0.001 * (n - 1))


def test_mjcf_without_mujoco_says_how_to_install_it(monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "mujoco", None)     # import mujoco raises ImportError
    with pytest.raises(GaitflowError, match="needs the mujoco package") as e:
        read_model(MODELS / "box_dog.xml")
    assert "gaitflow[import]" in e.value.hint and e.value.loc.line == 3


def test_a_nan_in_mjcf_is_a_located_error_and_no_log_file(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "nan.xml"
    path.write_text((MODELS / "box_dog.xml").read_text().replace('mass="0.5"', 'mass="nan"', 1))
    with pytest.raises(GaitflowError, match="'front_left_shin': MuJoCo computed a mass") as e:
        read_model(path)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and "NaN" in e.value.hint
    line = next(i for i, s in enumerate(path.read_text().splitlines(), 1) if 'name="front_left_shin"' in s)
    assert e.value.loc.line == line
