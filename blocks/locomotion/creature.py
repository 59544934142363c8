"""Creatures are data (docs/creature-format.md): body, legs and gaits from a YAML file.

A creature file::

    name: german_shepherd
    body:
      mass: 30.0                          # kg
      inertia: [0.38, 1.83, 1.76]         # principal moments, or a 3x3 tensor, kg m^2
      size: [0.80, 0.24, 0.24]            # body box length, width, height, m
      height: 0.50                        # standing height of the c.o.g., m
    legs:                                 # in the order every per-leg signal uses
      - name: LF
        hip: [0.24, 0.09, -0.05]          # hip in the body frame (at the c.o.g.), m
        segments: [0.26, 0.26]            # upper to lower; 2 for a front leg, 3 for a hind leg (up to 4)
        bend: back                        # which way the middle joint points: back, forward, outward, inward
        joint_limits: {hip_pitch: [-1.2, 1.0], hip_roll: [-0.5, 0.5], knee: [0.0, 2.6], paw: [-1.5, 1.5]}
        reach: {forward: 0.30, backward: 0.30, lateral: 0.14}   # operational range of the foot, m
        stance_offset: [0.0, 0.02]        # neutral foot (x, y) relative to the hip, m
    head: {neck_base: [0.36, 0.0, 0.10], neck_length: 0.22, head_length: 0.24}
    tail: {base: [-0.42, 0.0, 0.06], length: 0.40}
    gaits:                                # duty factor, phase offset per leg, speed band
      walk: {duty: 0.75, phase: {LF: 0.0, RH: 0.25, RF: 0.5, LH: 0.75}, speed: [0.0, 1.25],
             frequency: [0.75, 0.45]}     # stride frequency = a + b * speed, Hz
      trot: {duty: 0.5, phase: {LF: 0.0, RH: 0.0, RF: 0.5, LH: 0.5}, speed: [1.05, 4.0],
             frequency: [1.45, 0.40]}
    swing_height: 0.08                    # foot lift, m
    max_foot_force: 600.0                 # force limit per foot (eq. 7), N; default 20 N/kg x mass
    appearance: {preset: dog}             # pictures only (blocks/locomotion/appearance.py)

Gaits are listed slow to fast; the controller moves up a gait above the lower gait's
band end and down below the faster gait's band start (the overlap is the hysteresis).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.values import plain
from gaitflow.blocks.locomotion.appearance import appearance_schema, parse_appearance

BODY_KEYS = ("mass", "inertia", "size", "height")
LEG_KEYS = ("name", "hip", "segments", "bend", "joint_limits", "reach", "stance_offset")
GAIT_KEYS = ("duty", "phase", "speed", "frequency")
TOP_KEYS = ("name", "description", "body", "legs", "head", "tail", "gaits", "swing_height", "max_foot_force",
            "leg_length", "appearance")
JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle", "paw")
#: Which way a leg's middle joint points. back and forward: in the leg's fore-aft plane
#: (rolled sideways by hip_roll), a mammal's legs; outward and inward: in the vertical plane
#: through the hip and the foot (turned by hip_yaw), a spider's or an insect's sprawled legs
#: (outward: the knee up and away from the body; docs/creature-format.md).
BENDS = ("back", "forward", "outward", "inward")
SPRAWLED_BENDS = ("outward", "inward")
#: The fewest and most segments a leg may have.
SEGMENTS = (2, 4)
#: max_foot_force when a creature file leaves it out: 20 N per kg of body, about two body
#: weights per foot (the dog's 600 N at 30 kg).
DEFAULT_FORCE_PER_KG = 20.0
#: Longest leg segment, m (the leg kinematics squares the lengths; a creature is not a mountain).
MAX_SEGMENT = 1000.0


@dataclass(frozen=True)
class Leg:
    name: str
    hip_B: np.ndarray           # (3,)
    segments: tuple[float, ...]
    bend: str                   # one of BENDS
    joint_limits: dict[str, tuple[float, float]]
    reach: tuple[float, float, float]   # forward, backward, lateral
    stance_offset: np.ndarray   # (2,)

    @property
    def length(self) -> float:
        return float(sum(self.segments))

    @property
    def sprawled(self) -> bool:
        """An outward or inward leg: its plane is the vertical one through hip and foot."""
        return self.bend in SPRAWLED_BENDS


@dataclass(frozen=True)
class Gait:
    name: str
    duty: float
    phase: np.ndarray           # (n_legs,) in leg order
    speed: tuple[float, float]
    frequency: tuple[float, float]

    def stride_frequency(self, speed: float) -> float:
        a, b = self.frequency
        return a + b * speed


@dataclass(frozen=True)
class Creature:
    name: str
    mass: float
    inertia: np.ndarray         # (3, 3)
    size: np.ndarray            # (3,)
    height: float
    legs: tuple[Leg, ...]
    gaits: tuple[Gait, ...]
    swing_height: float
    head: dict[str, Any]
    tail: dict[str, Any]
    max_foot_force: float = 0.0
    appearance: dict = field(default_factory=dict)   # how it is drawn (appearance.parse_appearance)

    @property
    def leg_length(self) -> float:
        """The mean length of the legs (hip to tip, straightened), m: the length Froude
        scaling uses (v / sqrt(g L), f sqrt(L / g))."""
        return round(float(np.mean([leg.length for leg in self.legs])), 9)   # 0.63, not 0.6300000000000001

    @property
    def n_legs(self) -> int:
        return len(self.legs)

    @property
    def leg_names(self) -> tuple[str, ...]:
        return tuple(leg.name for leg in self.legs)

    @property
    def hips_B(self) -> np.ndarray:
        return np.array([leg.hip_B for leg in self.legs])

    def gait(self, name: str) -> Gait:
        for g in self.gaits:
            if g.name == name:
                return g
        raise KeyError(name)


def _loc(node, key=None) -> Loc | None:
    if node is None:
        return None
    if key is not None and hasattr(node, "loc"):
        return node.loc(key)
    return getattr(node, "here", None)


def _fail(message: str, node=None, key=None, hint: str | None = None):
    raise GaitflowError(f"creature: {message}", _loc(node, key), hint)


#: The largest magnitude of any number in a creature file (lengths in m, masses in kg, ...):
#: far beyond any animal, and small enough that the geometry's squares stay finite.
MAX_NUMBER = 1e6


def _is_number(v) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            and abs(v) <= MAX_NUMBER)


def _number(node, key, positive=False, what=None, default=None) -> float:
    value = node.get(key, default)
    if not _is_number(value):
        _fail(f"{what or key} must be a finite number of magnitude at most {MAX_NUMBER:g}, got {value!r}", node, key)
    if positive and not value > 0:
        _fail(f"{what or key} must be positive, got {value!r}", node, key)
    return float(value)


def _vector(node, key, size, what=None) -> np.ndarray:
    value = node[key]
    if not isinstance(value, list) or len(value) != size or not all(_is_number(v) for v in value):
        _fail(f"{what or key} must be a list of {size} finite numbers (magnitude at most {MAX_NUMBER:g}), "
              f"got {value!r}", node, key)
    return np.array(value, dtype=float)


def _keys(node, allowed, required, what, parent=None, key=None):
    """node is a mapping with only the allowed keys and all the required ones; a
    node that is not a mapping is reported where its parent holds it."""
    if not isinstance(node, dict):
        _fail(f"{what} must be a mapping, got {node!r}", *((parent, key) if parent is not None else (node,)))
    for k in node:
        if k not in allowed:
            import difflib
            near = difflib.get_close_matches(str(k), allowed, n=1)
            _fail(f"unknown key {k!r} in {what}", node, k,
                  hint=f"did you mean {near[0]!r}?" if near else f"keys: {', '.join(allowed)}")
    for k in required:
        if k not in node:
            _fail(f"{what} needs {k!r}", node)


def _inertia(body) -> np.ndarray:
    raw = body["inertia"]
    if isinstance(raw, list) and len(raw) == 3 and all(isinstance(r, list) for r in raw):
        if not all(len(r) == 3 and all(_is_number(v) for v in r) for r in raw):
            _fail(f"inertia must be a 3x3 tensor of finite numbers, got {raw!r}", body, "inertia")
        inertia = np.array(raw, dtype=float)
        if not np.allclose(inertia, inertia.T):
            _fail("inertia must be a symmetric 3x3 tensor", body, "inertia")
    else:
        inertia = np.diag(_vector(body, "inertia", 3, "inertia (principal moments)"))
    if np.any(np.linalg.eigvalsh(inertia) <= 0):
        _fail("inertia must be positive definite", body, "inertia")
    return inertia


def parse_creature(data, where: Loc | None = None) -> Creature:
    """Validate a creature mapping (from YAML, ideally with locations) into a Creature;
    every error is a GaitflowError at the value (``where``: the file, when the data
    itself is not a mapping)."""
    if isinstance(data, Creature):
        return data
    if not isinstance(data, dict):
        raise GaitflowError(f"creature: a creature must be a mapping (name:, body:, legs:, gaits:), got {data!r}",
                            getattr(data, "here", where))
    _keys(data, TOP_KEYS, ("name", "body", "legs", "gaits"), "the creature")
    if not isinstance(data["name"], str):
        _fail(f"name must be text, got {data['name']!r}", data, "name")
    body = data["body"]
    _keys(body, BODY_KEYS, BODY_KEYS, "body", data, "body")
    mass = _number(body, "mass", positive=True)
    inertia = _inertia(body)
    size = _vector(body, "size", 3)
    height = _number(body, "height", positive=True)

    legs_node = data["legs"]
    if not isinstance(legs_node, list) or not legs_node:
        _fail("legs must be a non-empty list", data, "legs")
    legs = []
    for i, leg in enumerate(legs_node):
        _keys(leg, LEG_KEYS, ("name", "hip", "segments", "reach"), f"leg {i + 1}", legs_node, i)
        name = leg["name"]
        if not isinstance(name, str) or name in [l.name for l in legs]:
            _fail(f"leg names must be distinct strings, got {name!r}", leg, "name")
        segs = leg["segments"]
        if (not isinstance(segs, list) or not SEGMENTS[0] <= len(segs) <= SEGMENTS[1]
                or not all(_is_number(s) and 0 < s <= MAX_SEGMENT for s in segs)):
            _fail(f"leg {name}: segments must be 2, 3 or 4 positive lengths (at most {MAX_SEGMENT:g} m), "
                  f"got {segs!r}", leg, "segments")
        bend = leg.get("bend", "back")
        if bend not in BENDS:
            _fail(f"leg {name}: bend must be one of {', '.join(BENDS)}, got {bend!r}", leg, "bend",
                  hint="back or forward: a mammal's leg; outward: a spider's or an insect's sprawled leg")
        limits = {}
        jl = leg.get("joint_limits") or {}
        _keys(jl, JOINTS, (), f"leg {name} joint_limits", leg, "joint_limits")
        for joint in JOINTS:
            lo_hi = jl.get(joint, [-np.pi, np.pi])
            if not (isinstance(lo_hi, list) and len(lo_hi) == 2 and all(_is_number(v) for v in lo_hi)
                    and lo_hi[0] <= lo_hi[1]):
                _fail(f"leg {name}: joint limit {joint} must be [low, high] (finite, rad), got {lo_hi!r}", jl, joint)
            limits[joint] = (float(lo_hi[0]), float(lo_hi[1]))
        reach = leg["reach"]
        _keys(reach, ("forward", "backward", "lateral"), ("forward", "backward", "lateral"), f"leg {name} reach",
              leg, "reach")
        reach_t = tuple(_number(reach, k, positive=True) for k in ("forward", "backward", "lateral"))
        offset = _vector(leg, "stance_offset", 2) if "stance_offset" in leg else np.zeros(2)
        legs.append(Leg(name, _vector(leg, "hip", 3), tuple(float(s) for s in segs), bend, limits,
                        reach_t, offset))
    names = [l.name for l in legs]

    gaits_node = data["gaits"]
    if not isinstance(gaits_node, dict) or not gaits_node:
        _fail("gaits must be a mapping of gait names", data, "gaits")
    gaits = []
    for gname, g in gaits_node.items():
        _keys(g, GAIT_KEYS, GAIT_KEYS, f"gait {gname}", gaits_node, gname)
        duty = _number(g, "duty", positive=True)
        if not 0 < duty < 1:
            _fail(f"gait {gname}: duty must be between 0 and 1, got {duty}", g, "duty")
        phase_node = g["phase"]
        if not isinstance(phase_node, dict) or set(phase_node) != set(names):
            _fail(f"gait {gname}: phase needs one offset per leg ({', '.join(names)}), got {phase_node!r}",
                  g, "phase", hint=f"e.g. phase: {{{', '.join(f'{n}: 0.0' for n in names)}}}")
        for n in names:
            if not _is_number(phase_node[n]):
                _fail(f"gait {gname}: the phase of {n} must be a finite number, got {phase_node[n]!r}", phase_node, n)
        phase = np.array([float(phase_node[n]) % 1.0 for n in names])
        speed = _vector(g, "speed", 2)
        if speed[0] > speed[1]:
            _fail(f"gait {gname}: speed band must be [low, high]", g, "speed")
        freq = _vector(g, "frequency", 2)
        if freq[0] <= 0 or freq[0] + freq[1] * speed[1] <= 0:
            _fail(f"gait {gname}: stride frequency a + b*speed must stay positive", g, "frequency")
        gaits.append(Gait(str(gname), duty, phase, (float(speed[0]), float(speed[1])),
                          (float(freq[0]), float(freq[1]))))
    swing = _number(data, "swing_height", default=0.08)
    if swing < 0:
        _fail(f"swing_height must not be negative, got {swing}", data, "swing_height")
    force = _number(data, "max_foot_force", positive=True, default=DEFAULT_FORCE_PER_KG * mass)
    if "leg_length" in data:   # derived (creature_to_dict writes it for ${creature.leg_length})
        mean = float(np.mean([leg.length for leg in legs]))
        if not _is_number(data["leg_length"]) or abs(data["leg_length"] - mean) > 1e-8 * max(mean, 1.0):
            _fail(f"leg_length is the mean of the legs' lengths ({mean:g} m), got {data['leg_length']!r}",
                  data, "leg_length", hint="leave it out: it follows from the segments")
    for part in ("head", "tail"):
        if data.get(part) is not None and not isinstance(data[part], dict):
            _fail(f"{part} must be a mapping, got {data[part]!r}", data, part)
    look = parse_appearance(data.get("appearance"), data)
    return Creature(data["name"], mass, inertia, size, height, tuple(legs), tuple(gaits), swing,
                    plain(data.get("head", {}) or {}), plain(data.get("tail", {}) or {}), force, look)


def creature_to_dict(c: Creature) -> dict:
    """The plain mapping of a creature (for diagram.yaml and viz)."""
    return {
        "name": c.name,
        "body": {"mass": c.mass, "inertia": c.inertia.tolist(), "size": c.size.tolist(), "height": c.height},
        "legs": [{"name": l.name, "hip": l.hip_B.tolist(), "segments": list(l.segments), "bend": l.bend,
                  "joint_limits": {k: list(v) for k, v in l.joint_limits.items()},
                  "reach": dict(zip(("forward", "backward", "lateral"), l.reach)),
                  "stance_offset": l.stance_offset.tolist()} for l in c.legs],
        "head": c.head, "tail": c.tail,
        "gaits": {g.name: {"duty": g.duty, "phase": dict(zip(c.leg_names, g.phase.tolist())),
                           "speed": list(g.speed), "frequency": list(g.frequency)} for g in c.gaits},
        "swing_height": c.swing_height,
        "max_foot_force": c.max_foot_force,
        "leg_length": c.leg_length,
        **({"appearance": c.appearance} if c.appearance else {}),
    }


def creature_schema() -> dict:
    """A JSON Schema of the creature file (docs/creature-format.md), for editors; the
    parser and the checker (blocks/locomotion/feasibility.py) say more than it can."""
    num = {"type": "number"}
    pos = {"type": "number", "exclusiveMinimum": 0}
    vec3 = {"type": "array", "items": num, "minItems": 3, "maxItems": 3}
    pair = {"type": "array", "items": num, "minItems": 2, "maxItems": 2}
    tensor = {"type": "array", "items": vec3, "minItems": 3, "maxItems": 3}
    leg = {"type": "object", "additionalProperties": False, "required": ["name", "hip", "segments", "reach"],
           "properties": {
               "name": {"type": "string"}, "hip": vec3,
               "segments": {"type": "array", "items": pos, "minItems": SEGMENTS[0], "maxItems": SEGMENTS[1]},
               "bend": {"enum": list(BENDS)},
               "joint_limits": {"type": "object", "additionalProperties": False,
                                "properties": {j: pair for j in JOINTS}},
               "reach": {"type": "object", "additionalProperties": False,
                         "required": ["forward", "backward", "lateral"],
                         "properties": {k: pos for k in ("forward", "backward", "lateral")}},
               "stance_offset": pair}}
    gait = {"type": "object", "additionalProperties": False, "required": list(GAIT_KEYS),
            "properties": {"duty": {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1},
                           "phase": {"type": "object", "additionalProperties": num},
                           "speed": pair, "frequency": pair}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "gaitflow creature",
        "type": "object", "additionalProperties": False, "required": ["name", "body", "legs", "gaits"],
        "properties": {
            "name": {"type": "string"}, "description": {"type": "string"},
            "body": {"type": "object", "additionalProperties": False, "required": list(BODY_KEYS),
                     "properties": {"mass": pos, "inertia": {"anyOf": [vec3, tensor]}, "size": vec3,
                                    "height": pos}},
            "legs": {"type": "array", "items": leg, "minItems": 1},
            "head": {"type": "object"}, "tail": {"type": "object"},
            "gaits": {"type": "object", "additionalProperties": gait, "minProperties": 1},
            "swing_height": {"type": "number", "minimum": 0},
            "max_foot_force": pos,
            "leg_length": pos,
            "appearance": appearance_schema(),
        },
    }
