"""A new creature from a few numbers (``gaitflow new-creature``): a body plan scaled to a
leg length and a mass, with a Froude-scaled gait table (docs/creature-format.md, "How the
numbers must relate").

Geometric similarity from a template (the shipped dog for four legs, the hexapod for six,
the spider for eight: its sprawled four-segment legs, a biped of the same proportions for two): every length times s = L / L_template,
the inertia of the body box of the given mass. Dynamic similarity (Froude: the same
v^2 / (g L)) for the gaits: speeds times sqrt(s), stride frequencies times 1 / sqrt(s), so
the stance length duty v / f scales as L and fits the scaled reach. The reach box is then
cut to what the legs reach (feasibility.box_scale) and a gait whose stance would still be
too long steps faster, so the file passes the creature checker. The file's ``appearance``
is the body plan's preset (a cat is drawn as a cat).
"""
from __future__ import annotations

import copy
import math

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.feasibility import SET_DOWN_SHARE, box_scale

#: Body plans: the template, and the body's length, width and height per leg length.
LIKE = {
    "dog": ("quadruped", (1.27, 0.38, 0.41)),
    "cat": ("quadruped", (1.45, 0.40, 0.40)),
    "horse": ("quadruped", (1.10, 0.42, 0.50)),
    "hexapod": ("sprawled", (1.39, 0.50, 0.22)),
    "spider": ("spider", (0.88, 0.53, 0.24)),
    "biped": ("biped", (0.45, 0.60, 0.90)),
}
_DEFAULT_LIKE = {2: "biped", 4: "dog", 6: "hexapod", 8: "spider"}
#: The appearance preset each body plan is drawn with (the hexapod as the shipped one: a robot).
LOOKS = {"dog": "dog", "cat": "cat", "horse": "horse", "hexapod": "robot", "spider": "spider", "biped": "biped"}


#: The shipped creature each kind of body plan is scaled from.
TEMPLATES = {"quadruped": "dog", "sprawled": "hexapod", "spider": "spider", "biped": "dog"}


def template_name(like: str | None, legs: int) -> str:
    """The shipped creature a body plan (``--like``, default by leg count) scales from."""
    like = like or _DEFAULT_LIKE.get(legs)
    return TEMPLATES[LIKE[like][0]] if like in LIKE else "dog"


def _box_inertia(mass: float, size) -> list[float]:
    a, b, c = size
    return [mass / 12 * (b * b + c * c), mass / 12 * (a * a + c * c), mass / 12 * (a * a + b * b)]


def _sprawled_legs(template: dict, n: int, s: float, length: float) -> list[dict]:
    """n legs (even) in pairs front to back along the body, the hexapod's leg scaled."""
    proto = template["legs"][0]
    pairs = n // 2
    xs = np.linspace(0.5, -0.5, pairs) * 0.8 * length if pairs > 1 else np.zeros(1)
    legs = []
    for k, x in enumerate(xs):
        for side, tag in ((1, "L"), (-1, "R")):
            leg = copy.deepcopy(proto)
            leg["name"] = f"{tag}{k + 1}"
            leg["hip"] = [float(x), side * 0.5 * abs(proto["hip"][1]) * 2 * s, 0.0]
            leg["segments"] = [v * s for v in proto["segments"]]
            leg["reach"] = {key: v * s for key, v in proto["reach"].items()}
            leg["stance_offset"] = [float(np.sign(x)) * abs(proto["stance_offset"][0]) * s,
                                    side * abs(proto["stance_offset"][1]) * s]
            legs.append(leg)
    return legs


def _wave(names: list[str]) -> dict:
    """Phase offsets of a wave gait: back to front on the left, the right half a stride later."""
    left = [n for n in names if n.startswith("L")][::-1]
    right = [n for n in names if n.startswith("R")][::-1]
    k = len(left)
    out = {n: round(0.5 * i / k, 4) for i, n in enumerate(left)}
    out.update({n: round(0.5 + 0.5 * i / k, 4) for i, n in enumerate(right)})
    return out


def make_creature(template, legs: int, mass: float, leg_length: float, like: str | None = None,
                  name: str | None = None) -> dict:
    """The mapping of a creature file (see the module docstring), scaled from ``template``
    (the mapping of the creature :func:`template_name` names)."""
    cmd = Loc("<command line>")
    like = like or _DEFAULT_LIKE.get(legs)
    if like not in LIKE:
        raise GaitflowError(f"new-creature: no body plan {like!r} for {legs} legs", cmd,
                            hint=f"--like one of {', '.join(LIKE)} (or 2, 4, 6 or 8 legs for a default)")
    kind, (lx, wy, hz) = LIKE[like]
    wanted = {"quadruped": (4,), "sprawled": (6, 8), "spider": (8,), "biped": (2,)}[kind]
    if legs not in wanted:
        raise GaitflowError(f"new-creature: --like {like} has {' or '.join(map(str, wanted))} legs, not {legs}",
                            cmd, hint="give --legs to match, or another --like")
    if not (mass > 0 and math.isfinite(mass) and leg_length > 0 and math.isfinite(leg_length)):
        raise GaitflowError("new-creature: --mass and --leg-length must be positive numbers", cmd)
    template = creature_to_dict(parse_creature(template))
    s = leg_length / template["leg_length"]
    size = [lx * leg_length, wy * leg_length, hz * leg_length]
    out = {"name": name or f"{like}_{legs}_legs", "description": f"gaitflow new-creature --legs {legs} "
           f"--mass {mass:g} --leg-length {leg_length:g} --like {like}"}
    if kind in ("quadruped", "spider"):      # the template's own legs, scaled (the spider's: bend outward)
        new_legs = copy.deepcopy(template["legs"])
        sx = lx / LIKE[TEMPLATES[kind]][1][0]
        for leg in new_legs:
            leg["hip"] = [leg["hip"][0] * s * sx, leg["hip"][1] * s, leg["hip"][2] * s]
            leg["segments"] = [v * s for v in leg["segments"]]
            leg["reach"] = {k: v * s for k, v in leg["reach"].items()}
            leg["stance_offset"] = [v * s for v in leg["stance_offset"]]
        height = template["body"]["height"] * s
        gaits = copy.deepcopy(template["gaits"])
    elif kind == "biped":
        proto = template["legs"][2]   # a three-segment hind leg
        new_legs = []
        for side, tag in ((1, "L"), (-1, "R")):
            leg = copy.deepcopy(proto)
            leg.update(name=tag, hip=[0.0, side * 0.25 * size[1], -0.3 * size[2]],
                       segments=[v * s for v in proto["segments"]],
                       reach={k: v * s for k, v in proto["reach"].items()}, stance_offset=[0.0, 0.0])
            new_legs.append(leg)
        height = 0.3 * size[2] + template["body"]["height"] * s + template["legs"][2]["hip"][2] * s
        walk = template["gaits"]["walk"]
        gaits = {"walk": {"duty": 0.6, "phase": {"L": 0.0, "R": 0.5}, "speed": [0.0, walk["speed"][1]],
                          "frequency": list(walk["frequency"])}}
    else:
        new_legs = _sprawled_legs(template, legs, s, size[0])
        height = template["body"]["height"] * s
        names = [leg["name"] for leg in new_legs]
        wave, tripod = template["gaits"]["wave"], template["gaits"]["tripod"]
        alternate = {n: (0.0 if (int(n[1:]) + (n[0] == "R")) % 2 else 0.5) for n in names}
        gaits = {"wave": dict(wave, duty=round(1 - 1 / legs, 4), phase=_wave(names)),
                 "alternating": dict(tripod, phase=alternate)}
    root = math.sqrt(s)
    for g in gaits.values():      # Froude: v' = v sqrt(s), f' = f / sqrt(s), so b' = b / s
        g["speed"] = [v * root for v in g["speed"]]
        g["frequency"] = [g["frequency"][0] / root, g["frequency"][1] / s]
    out["body"] = {"mass": float(mass), "inertia": _box_inertia(mass, size), "size": size, "height": height}
    out["legs"] = new_legs
    out["head"] = {k: ([x * s for x in v] if isinstance(v, list) else v * s if "length" in k else v)
                   for k, v in template["head"].items()}
    out["tail"] = {k: ([x * s for x in v] if isinstance(v, list) else v * s if k == "length" else v)
                   for k, v in template["tail"].items()}
    out["gaits"] = gaits
    out["swing_height"] = template["swing_height"] * s
    out["appearance"] = {"preset": LOOKS[like]}
    return fitted(out)


def fitted(data: dict) -> dict:
    """A creature mapping fitted to its legs (reach boxes cut, gaits stepping fast enough)
    and rounded: what new-creature and import-creature write."""
    _fit(data)
    return _rounded(data)


def _fit(data: dict) -> None:
    """Cut each reach box to what its leg reaches, then make every gait step fast enough
    that its longest stance fits (a 5 % margin on both)."""
    creature = parse_creature(data)
    scale = box_scale(creature)
    for leg, k in zip(data["legs"], scale):
        if k < 1.0:
            leg["reach"] = {key: 0.95 * k * v for key, v in leg["reach"].items()}
    creature = parse_creature(data)
    limit = 0.95 * min(SET_DOWN_SHARE * leg.reach[0] + leg.reach[1] for leg in creature.legs)
    for g in data["gaits"].values():
        a, b = g["frequency"]
        v = g["speed"][1]
        need = g["duty"] * v / limit
        if a + b * v < need:
            g["frequency"] = [a * need / (a + b * v), b * need / (a + b * v)]


def _rounded(value):
    """Numbers to 4 significant digits (a readable file; still passes the checker)."""
    if isinstance(value, float):
        return float(f"{value:.4g}")
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items() if k not in ("leg_length", "max_foot_force")}
    return value
