"""A creature from a robot or animal model (``gaitflow import-creature``; the model read by
robot_models.py; docs/creature-format.md "Import a creature").

The trunk is the heaviest body; the feet are the leaf bodies that reach lowest at the
default pose. A leg is the chain of bodies from the trunk to one foot that holds no other
foot: its hip is the first moving joint of that chain, its segments the distances between
successive joints (joints closer than MERGE_SHARE of the leg merged, e.g. a hip's roll and
pitch), down to the foot body's origin; its bend is the side the middle joint lies on. The
body frame is at the c.o.g. of all bodies, with the trunk's axes; the inertia is about it
(parallel axis theorem over every body). The gait table is new-creature's
(scaling.make_creature) for the imported leg length, a starting point to fill in.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.locomotion.creature import creature_schema, parse_creature
from gaitflow.blocks.locomotion.feasibility import check_standing
from gaitflow.blocks.locomotion.robot_models import RobotModel
from gaitflow.blocks.locomotion.scaling import fitted, make_creature

#: Leaves this share of the trunk's height above the lowest leaf, or less, are feet.
FOOT_SHARE = 0.25
#: Joints closer than this share of their chain's length are one joint (hip roll + pitch).
MERGE_SHARE = 0.02
#: A body is set lower when a leg would stand straighter than this share of its length
#: (a straight leg reaches nothing), to STAND_SHARE of it.
STRAIGHT_SHARE = 0.9
STAND_SHARE = 0.8
#: The middle joint's range, rad, on the side the leg bends (the shipped dog's); the other
#: joints are left free (their limits are for the user to fill in).
KNEE_LIMIT = 2.6
_SEGMENTS = creature_schema()["properties"]["legs"]["items"]["properties"]["segments"]
MIN_SEGMENTS, MAX_SEGMENTS = _SEGMENTS["minItems"], _SEGMENTS["maxItems"]


@dataclass
class ImportedLeg:
    name: str                   # the short name (LF, RF, ...)
    bodies: list                # the model's body names, hip to foot
    points: np.ndarray          # (k, 3) joints then the foot, body frame
    foot_B: np.ndarray          # (3,) the foot at the default pose, body frame

    @property
    def segments(self) -> list[float]:
        return [float(v) for v in np.linalg.norm(np.diff(self.points, axis=0), axis=1)]

    @property
    def bend(self) -> str:
        """The side the middle joint lies on, off the hip-foot line (straight: a hind leg's
        stifle forward when behind the c.o.g., a front leg's elbow back)."""
        hip, knee, foot = self.points[0], self.points[1], self.points[-1]
        d = (foot - hip) / max(np.linalg.norm(foot - hip), 1e-12)
        off = (knee - hip) - np.dot(knee - hip, d) * d
        if abs(off[0]) < 1e-3 * sum(self.segments):
            return "forward" if hip[0] < 0 else "back"
        return "forward" if off[0] > 0 else "back"


def _fail(model: RobotModel, message: str, loc=None, hint: str | None = None):
    raise GaitflowError(f"import: {message}", loc or model.loc, hint)


def total_mass(model: RobotModel, members) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, c.o.g. and inertia about the c.o.g. (world axes) of the bodies ``members``:
    the parallel axis theorem, I = sum R I_i R^T + m_i (|r_i|^2 1 - r_i r_i^T)."""
    bodies = [model.bodies[i] for i in members]
    mass = sum(b.mass for b in bodies)
    com = sum(b.mass * b.com for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for b in bodies:
        r = b.com - com
        inertia += b.inertia + b.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return mass, com, inertia


def _subtree(children, i) -> list[int]:
    out, todo = [], [i]
    while todo:
        k = todo.pop()
        out.append(k)
        todo += children[k]
    return out


def _merge(points: list, tol: float) -> list:
    out = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - out[-1]) > tol:
            out.append(p)
    if len(out) > 1 and np.linalg.norm(points[-1] - out[-1]) > 0:
        out[-1] = points[-1]          # the foot itself ends the leg
    return out


def reduce_segments(points: np.ndarray, n: int) -> np.ndarray:
    """Fewer segments: the joint at the shorter end of the shortest segment becomes rigid,
    until there are at most n (the new segment is the straight line between the joints left)."""
    pts = list(points)
    while len(pts) - 1 > n:
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        k = int(np.argmin(seg))           # segment k joins pts[k] and pts[k + 1]
        if k == 0:
            drop = 1
        elif k == len(seg) - 1:
            drop = k
        else:
            drop = k if seg[k - 1] < seg[k + 1] else k + 1
        pts.pop(drop)
    return np.array(pts)


def _short_names(feet_B: np.ndarray) -> list[str]:
    """new-creature's names: LF RF LH RH for four legs, L R for two, L1.. R1.. front to back."""
    n = len(feet_B)
    left = sorted((i for i in range(n) if feet_B[i][1] >= 0), key=lambda i: -feet_B[i][0])
    right = sorted((i for i in range(n) if feet_B[i][1] < 0), key=lambda i: -feet_B[i][0])
    names = [""] * n
    if n == 4 and len(left) == 2:
        for tag, side in (("L", left), ("R", right)):
            names[side[0]], names[side[1]] = tag + "F", tag + "H"
    elif n == 2 and len(left) == 1:
        names[left[0]], names[right[0]] = "L", "R"
    else:
        for tag, side in (("L", left), ("R", right)):
            for k, i in enumerate(side):
                names[i] = f"{tag}{k + 1}"
    return names


def find_legs(model: RobotModel, segments: int | None = None):
    """The trunk's index, the creature's body indices, the mass properties and the legs."""
    children = model.children()
    roots = [i for i, b in enumerate(model.bodies) if b.parent < 0]
    root = max(roots, key=lambda r: sum(model.bodies[i].mass for i in _subtree(children, r)))
    members = _subtree(children, root)
    massless = [model.bodies[i] for i in members if model.bodies[i].mass <= 0]
    if sum(model.bodies[i].mass for i in members) <= 0:
        _fail(model, f"the model's bodies have no mass ({len(members)} bodies)",
              massless[0].loc if massless else None,
              hint="give the links <inertial><mass value=.../></inertial> (URDF) or the bodies masses (MJCF)")
    trunk = max(members, key=lambda i: model.bodies[i].mass)
    # the tree rooted at the trunk (its ancestors become its children)
    adj = {i: set() for i in members}
    for i in members:
        p = model.bodies[i].parent
        if p >= 0:
            adj[i].add(p)
            adj[p].add(i)
    up = {trunk: -1}
    order = [trunk]
    for i in order:
        for k in adj[i]:
            if k not in up:
                up[k] = i
                order.append(k)
    kids = {i: [k for k in adj[i] if up.get(k) == i] for i in members}
    ancestors, k = set(), model.bodies[trunk].parent
    while k >= 0:                 # a URDF's massless base_link above the trunk is no foot
        ancestors.add(k)
        k = model.bodies[k].parent
    leaves = [i for i in members if not kids[i] and i != trunk and i not in ancestors]
    z_trunk = model.bodies[trunk].com[2]
    low = min((model.bodies[i].origin[2] for i in leaves), default=z_trunk)
    cut = low + FOOT_SHARE * (z_trunk - low)
    feet = [i for i in leaves if model.bodies[i].origin[2] <= cut and z_trunk - low > 1e-6]
    if len(feet) < 2:
        _fail(model, f"no legs found: {len(feet)} leaf bodies reach below the trunk "
              f"({model.bodies[trunk].name!r}, the heaviest body, its c.o.g. at z = {z_trunk:.3g} m)",
              model.bodies[trunk].loc,
              hint="a legged model: chains of bodies from the trunk down to feet (leaf bodies, lowest at the "
                   "default pose)")
    below = {i: set() for i in members}     # the feet in each body's subtree (trunk-rooted)
    for f in feet:
        k = f
        while k != -1:
            below[k].add(f)
            k = up[k]
    mass, com, inertia_w = total_mass(model, members)
    R = model.bodies[trunk].rotation
    legs = []
    for f in feet:
        chain = [f]
        while up[chain[-1]] != trunk and below[up[chain[-1]]] == {f}:
            chain.append(up[chain[-1]])
        chain.reverse()
        points = []
        for a, b in zip([up[chain[0]], *chain[:-1]], chain):
            edge = b if model.bodies[b].parent == a else a     # the child end holds the joints
            points += list(model.bodies[edge].joints)
        points.append(model.bodies[f].origin)
        if len(points) < 2:
            _fail(model, f"the leg to {model.bodies[f].name!r} has no moving joint", model.bodies[chain[0]].loc)
        length = sum(np.linalg.norm(np.diff(points, axis=0), axis=1))
        points = _merge(points, MERGE_SHARE * length)
        pts_B = (np.array(points) - com) @ R
        if segments is not None:
            pts_B = reduce_segments(pts_B, segments)
        legs.append((chain, pts_B))
    feet_B = np.array([pts[-1] for _, pts in legs])
    names = _short_names(feet_B)
    out = []
    for (chain, pts), name in sorted(zip(legs, names), key=lambda t: _order(t[1])):
        n = len(pts) - 1
        where = model.bodies[chain[0]].loc
        bodies = [model.bodies[i].name for i in chain]
        if n < MIN_SEGMENTS:
            _fail(model, f"leg {name} ({bodies[0]} to {bodies[-1]}) has {n} segment: a leg needs "
                  f"{MIN_SEGMENTS} to {MAX_SEGMENTS}", where,
                  hint="give the leg a knee: a moving joint between the hip and the foot")
        if n > MAX_SEGMENTS:
            lengths = ", ".join(f"{v:.3g}" for v in np.linalg.norm(np.diff(pts, axis=0), axis=1))
            _fail(model, f"leg {name} ({' -> '.join(bodies)}) has {n} segments ({lengths} m); the creature "
                  f"format allows at most {MAX_SEGMENTS}", where,
                  hint=f"--segments {MAX_SEGMENTS} makes the joints at the shortest segments rigid")
        out.append(ImportedLeg(name, bodies, pts, pts[-1]))
    return trunk, members, mass, R.T @ inertia_w @ R, out


def _order(name: str):
    """LF RF LH RH; L R; L1 R1 L2 R2 ...: the order new-creature writes the legs in."""
    table = {"LF": 0, "RF": 1, "LH": 2, "RH": 3, "L": 0, "R": 1}
    return (table[name], 0) if name in table else (int(name[1:]), name[0] == "R")


def import_creature(model: RobotModel, template: Callable[[int], dict], height: float | None = None,
                    segments: int | None = None, feet: str = "pose", name: str | None = None) -> tuple[dict, dict]:
    """The creature file's mapping from ``model``, and a report of what was measured
    (``template(n)``: the shipped creature new-creature scales for n legs; ``feet``:
    the neutral feet where the default pose has them, ``pose``, or ``under-hips``: under
    the hips fore and aft, the pose's lateral spread kept)."""
    trunk, members, mass, inertia, legs = find_legs(model, segments)
    n = len(legs)
    if n not in (2, 4, 6, 8):
        _fail(model, f"{n} legs found ({', '.join(l.bodies[-1] for l in legs)}): the gait tables new-creature "
              "writes are for 2, 4, 6 or 8 legs", model.bodies[trunk].loc,
              hint="remove the extra leaf bodies that reach the ground, or add the missing leg")
    leg_length = float(np.mean([sum(l.segments) for l in legs]))
    pose_height = float(-np.mean([l.foot_B[2] for l in legs]))
    hips = np.array([l.points[0] for l in legs])
    lowered = None
    if height is None:
        height = pose_height
        straight = max((height + l.points[0][2]) / sum(l.segments) for l in legs)
        if straight > STRAIGHT_SHARE:
            lowered = height
            height -= (straight - STAND_SHARE) * min(sum(l.segments) for l in legs)
    like = {2: "biped", 4: "dog", 6: "hexapod", 8: "spider"}[n]
    data = make_creature(template(n), n, mass, leg_length, like, name or model.name)
    data["description"] = f"imported from {model.kind} {model.file} by gaitflow import-creature"
    span = hips.max(axis=0) - hips.min(axis=0)
    size = [float(span[0] + 0.3 * leg_length), float(span[1] + 0.1 * leg_length), float(0.4 * leg_length)]
    data["body"] = {"mass": mass, "inertia": inertia.tolist(), "size": size, "height": float(height)}
    by_name = {leg["name"]: leg for leg in data["legs"]}
    if sorted(by_name) != sorted(l.name for l in legs):
        _fail(model, f"the {n} feet are not in pairs, left and right (y > 0 and y < 0 in the trunk's axes): "
              + ", ".join(f"{l.bodies[-1]} at y = {l.foot_B[1]:.3g} m" for l in legs), model.bodies[trunk].loc,
              hint="the trunk's axes are the body's: x forward, y to the left, z up")
    new_legs = []
    for l in legs:
        leg = by_name[l.name]
        offset = l.foot_B[:2] - l.points[0][:2]
        if feet == "under-hips":
            offset[0] = 0.0
        new_legs.append({
            "name": l.name, "hip": l.points[0].tolist(), "segments": l.segments, "bend": l.bend,
            "joint_limits": {"knee": [0.0, KNEE_LIMIT] if l.bend == "back" else [-KNEE_LIMIT, 0.0]},
            "reach": {k: v / sum(leg["segments"]) * sum(l.segments) for k, v in leg["reach"].items()},
            "stance_offset": offset.tolist()})
    data["legs"] = new_legs
    for part in ("head", "tail"):
        data.pop(part, None)
    try:
        creature = parse_creature(data)
    except GaitflowError as exc:   # e.g. an inertia that is not positive definite (point masses on a line)
        _fail(model, f"the measured creature is not valid: {exc.message}", model.bodies[trunk].loc, exc.hint)
    problems = [f for f in check_standing(creature) if f.severity == "error"]
    if problems:
        _fail(model, f"the imported legs cannot stand: {problems[0].message}", model.bodies[trunk].loc,
              hint=(problems[0].hint + "; " if problems[0].hint else "")
              + "give --standing-height H" + (", or --feet under-hips" if feet == "pose" else ""))
    data = fitted(data)
    data["body"]["mass"] = float(f"{mass:.6g}")
    scale = float(np.abs(inertia).max())   # 6 digits; round-off (1e-19 of 0.7) is 0
    data["body"]["inertia"] = [[float(f"{v:.6g}") if abs(v) > 1e-9 * scale else 0.0 for v in row]
                               for row in inertia]
    report = {"model": model.name, "kind": model.kind, "bodies": len(members), "trunk": model.bodies[trunk].name,
              "mass": mass, "leg_length": leg_length, "pose_height": pose_height, "lowered_from": lowered,
              "legs": {l.name: l.bodies for l in legs}}
    return data, report

