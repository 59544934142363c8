"""Robot and animal models from URDF and MJCF files, read into one kinematic tree at the
model's default pose (``gaitflow import-creature``, docs/creature-format.md "Import a
creature").

A model file is untrusted input. It is first scanned with the standard library's expat
parser (which keeps every element's line and column): a DOCTYPE or an entity
declaration is refused (no entity bombs, no external entities), and so are files over
MAX_BYTES, nesting deeper than MAX_DEPTH and more than MAX_ELEMENTS elements. URDF is then
read from that scan (links' ``<inertial>``, joints' parent, child, origin xyz/rpy, type);
MJCF is compiled by MuJoCo (the ``mujoco`` package, the ``import`` extra), which resolves
includes, defaults and the masses and inertias of geoms (``inertiafromgeom``), and read
from ``mjModel``/``mjData`` after a forward pass at ``qpos0``.
"""
from __future__ import annotations

import math
import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc

MAX_BYTES = 20_000_000
MAX_DEPTH = 200
MAX_ELEMENTS = 500_000
#: URDF joint types that move (a ``fixed`` joint welds its child to its parent)
MOVING_URDF_JOINTS = ("revolute", "continuous", "prismatic", "floating", "planar")


@dataclass
class Element:
    """One XML element, with where it starts in the file."""

    tag: str
    attrib: dict
    loc: Loc
    children: list = field(default_factory=list)

    def find(self, tag: str):
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list:
        return [c for c in self.children if c.tag == tag]

    def iter(self, tag: str):
        if self.tag == tag:
            yield self
        for c in self.children:
            yield from c.iter(tag)


@dataclass
class ModelBody:
    """A rigid body of the model at its default pose, in the world frame."""

    name: str
    parent: int                 # index of the parent body, -1 for a root
    mass: float
    com: np.ndarray             # (3,) centre of mass
    inertia: np.ndarray         # (3, 3) about the centre of mass, world axes
    origin: np.ndarray          # (3,) the body frame's origin
    rotation: np.ndarray        # (3, 3) world from body
    joints: list                # world positions of the moving joints that connect it to its parent
    loc: Loc


@dataclass
class RobotModel:
    """A model's bodies (parents before children), the file and its format."""

    file: str
    kind: str                   # "URDF" or "MJCF"
    name: str
    bodies: list
    loc: Loc
    warnings: list = field(default_factory=list)   # what MuJoCo's compiler warned of

    def children(self) -> list[list[int]]:
        out = [[] for _ in self.bodies]
        for i, b in enumerate(self.bodies):
            if b.parent >= 0:
                out[b.parent].append(i)
        return out


def _fail(message: str, loc: Loc, hint: str | None = None):
    raise GaitflowError(f"import: {message}", loc, hint)


def parse_xml(text: bytes | str, file: str) -> Element:
    """The element tree of a model file, each element located; refuses DOCTYPE and
    entities, and caps the size, the depth and the number of elements."""
    data = text.encode() if isinstance(text, str) else text
    where = Loc(file, 1, 1)
    if len(data) > MAX_BYTES:
        _fail(f"the file has {len(data)} bytes, more than the {MAX_BYTES} a model may have", where)
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    count = [0]

    def here() -> Loc:
        return Loc(file, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)

    def start(tag, attrib):
        count[0] += 1
        if count[0] > MAX_ELEMENTS:
            _fail(f"more than {MAX_ELEMENTS} elements", here())
        if len(stack) >= MAX_DEPTH:
            _fail(f"elements nested more than {MAX_DEPTH} deep", here())
        el = Element(tag, dict(attrib), here())
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def end(tag):
        stack.pop()

    def doctype(*args):
        _fail("a DOCTYPE is not allowed in a model file (entities could expand without bound)", here(),
              hint="remove the <!DOCTYPE ...> declaration; URDF and MJCF need none")

    def entity(*args):
        _fail("an entity declaration is not allowed in a model file", here())

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.ExternalEntityRefHandler = lambda *args: _fail("external entities are not allowed", here())
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        _fail(f"not well-formed XML: {xml.parsers.expat.ErrorString(exc.code)}",
              Loc(file, exc.lineno, exc.offset + 1), hint="a URDF (<robot>) or MJCF (<mujoco>) file")
    if not roots:
        _fail("the file holds no XML element", where)
    return roots[0]


def read_model(path: str | Path) -> RobotModel:
    """The model in a URDF (``<robot>``) or MJCF (``<mujoco>``) file."""
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            _fail(f"the file has {size} bytes, more than the {MAX_BYTES} a model may have", Loc(file))
        data = path.read_bytes()
    except OSError as exc:
        raise GaitflowError(f"import: cannot read the model file: {exc.strerror or exc}", Loc(file)) from None
    root = parse_xml(data, file)
    if root.tag == "robot":
        return read_urdf(root, file)
    if root.tag == "mujoco":
        return read_mjcf(path, root)
    _fail(f"<{root.tag}> is neither a URDF <robot> nor an MJCF <mujoco> model", root.loc,
          hint="gaitflow import-creature reads URDF and MJCF files")


# ---------------------------------------------------------------- URDF

def _floats(el: Element | None, key: str, n: int, default) -> np.ndarray:
    if el is None or key not in el.attrib:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in el.attrib[key].split()]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) and abs(v) <= 1e6 for v in values):
        _fail(f"<{el.tag} {key}=...> must be {n} finite numbers, got {el.attrib[key]!r}", el.loc)
    return np.array(values)


def rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(el: Element) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin")
    return _floats(o, "xyz", 3, [0, 0, 0]), rpy_matrix(_floats(o, "rpy", 3, [0, 0, 0]))


def _name(el: Element, what: str) -> str:
    name = el.attrib.get("name")
    if not name:
        _fail(f"a {what} needs a name", el.loc)
    return name


def read_urdf(robot: Element, file: str) -> RobotModel:
    """A URDF's links at the zero joint pose (every joint at its origin)."""
    links = {}
    for el in robot.findall("link"):
        name = _name(el, "<link>")
        if name in links:
            _fail(f"two links named {name!r}", el.loc)
        links[name] = el
    if not links:
        _fail("the URDF has no <link>", robot.loc)
    parent_of: dict[str, tuple[str, Element]] = {}
    for j in robot.findall("joint"):
        _name(j, "<joint>")
        ends = []
        for end in ("parent", "child"):
            e = j.find(end)
            if e is None or e.attrib.get("link") not in links:
                _fail(f"joint {j.attrib['name']!r}: <{end} link=...> must name a link of the model",
                      (e or j).loc, hint=f"links: {', '.join(list(links)[:8])}")
            ends.append(e.attrib["link"])
        if ends[1] in parent_of:
            _fail(f"link {ends[1]!r} is the child of two joints", j.loc)
        parent_of[ends[1]] = (ends[0], j)
    roots = [n for n in links if n not in parent_of]
    if not roots:
        _fail("the joints form a loop: no link is the root", robot.loc)
    bodies: list[ModelBody] = []
    index: dict[str, int] = {}
    children: dict[str, list[str]] = {n: [] for n in links}
    for child, (parent, _j) in parent_of.items():
        children[parent].append(child)

    def add(name: str, parent: int, origin, rotation, joints):
        el = links[name]
        inertial = el.find("inertial")
        mass, com, inertia = 0.0, origin.copy(), np.zeros((3, 3))
        if inertial is not None:
            m = inertial.find("mass")
            mass = float(_floats(m, "value", 1, [0.0])[0])
            if mass < 0:
                _fail(f"link {name!r}: a negative mass", m.loc)
            xyz, rot = _origin(inertial)
            com = origin + rotation @ xyz
            i = inertial.find("inertia")
            v = {k: float(_floats(i, k, 1, [0.0])[0]) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            local = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                              [v["ixz"], v["iyz"], v["izz"]]])
            r = rotation @ rot
            inertia = r @ local @ r.T
        index[name] = len(bodies)
        bodies.append(ModelBody(name, parent, mass, com, inertia, origin, rotation, joints, el.loc))
        for child in reversed(children[name]):
            j = parent_of[child][1]
            xyz, rot = _origin(j)
            o = origin + rotation @ xyz
            moving = j.attrib.get("type", "fixed") in MOVING_URDF_JOINTS
            todo.append((child, index[name], o, rotation @ rot, [o] if moving else []))

    todo = [(root, -1, np.zeros(3), np.eye(3), []) for root in reversed(roots)]
    while todo:                   # depth first, parents before children (no recursion: chains may be long)
        add(*todo.pop())
    if len(bodies) != len(links):
        _fail("the joints form a loop", robot.loc)
    return RobotModel(file, "URDF", robot.attrib.get("name", Path(file).stem), bodies, robot.loc)


# ---------------------------------------------------------------- MJCF

def _mjcf_body_locs(root: Element) -> tuple[dict[str, Loc], list[Loc]]:
    """Where each <body> is, by name and in file order (MuJoCo numbers bodies in that order)."""
    world = root.find("worldbody")
    bodies = list(world.iter("body")) if world is not None else []
    bodies = [b for b in bodies if b is not world]
    return {b.attrib["name"]: b.loc for b in bodies if "name" in b.attrib}, [b.loc for b in bodies]


def read_mjcf(path: Path, root: Element) -> RobotModel:
    """An MJCF model compiled by MuJoCo, at ``qpos0`` after a forward pass."""
    file = str(path)
    try:
        import mujoco
    except ImportError:
        _fail("reading MJCF needs the mujoco package", root.loc,
              hint="pip install 'gaitflow[import]' (mujoco and dm_control), or give a URDF file")
    warnings: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: warnings.append(" ".join(str(text).split())))   # not MUJOCO_LOG.TXT
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:   # MuJoCo's compiler: ValueError with "line N" when it knows it
        text = str(exc).strip()
        m = re.search(r"line (\d+)", text)
        loc = Loc(file, int(m.group(1)), 1) if m else root.loc
        _fail("MuJoCo cannot compile the model: " + " ".join(text.split()), loc)
    finally:
        mujoco.set_mju_user_warning(previous)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    by_name, in_order = _mjcf_body_locs(root)
    bodies = []
    for b in range(1, model.nbody):   # 0 is the world
        name = model.body(b).name
        loc = by_name.get(name) or (in_order[b - 1] if len(in_order) == model.nbody - 1 else root.loc)
        joints = []
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE:
                joints.append(np.array(data.xanchor[j]))
        rot_i = data.ximat[b].reshape(3, 3)
        inertia = rot_i @ np.diag(model.body_inertia[b]) @ rot_i.T
        parent = int(model.body_parentid[b]) - 1
        numbers = [model.body_mass[b], model.body_inertia[b], data.xipos[b], data.xpos[b], *joints]
        if not all(np.all(np.isfinite(v)) for v in numbers):
            _fail(f"body {name!r}: MuJoCo computed a mass, inertia or position that is not finite", loc,
                  hint="; ".join(warnings) or "a NaN or an infinity among the model's numbers")
        bodies.append(ModelBody(name or f"body{b}", parent, float(model.body_mass[b]), np.array(data.xipos[b]),
                                inertia, np.array(data.xpos[b]), data.xmat[b].reshape(3, 3).copy(), joints, loc))
    if not bodies:
        _fail("the MJCF model has no body in its <worldbody>", root.loc)
    return RobotModel(file, "MJCF", root.attrib.get("model", path.stem), bodies, root.loc, warnings)
