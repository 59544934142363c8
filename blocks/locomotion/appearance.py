"""How a creature looks (pictures only; docs/creature-format.md, ``appearance``).

An optional ``appearance:`` section of a creature file::

    appearance:
      preset: cat                   # dog, cat, horse, robot, spider (alias insect), biped
      colors: {body: "#d88c38", belly: cream, markings: "#9a5218"}   # names or hex
      markings: [stripes]           # saddle, stripes, socks (or none)
      head: round                   # snout, round, long, plain
      ears: pointed                 # pointed, small, none
      muzzle: 0.2                   # the muzzle's share of the head length, 0 to 1
      mane: false
      feet: paws                    # paws, hooves, pads, tips
      tail: thin                    # bushy, thin, long, none

Every key but ``preset`` overrides the preset's value; the defaults come from the preset,
never from the number of legs. A file without ``appearance`` is drawn as a ``robot``.
:func:`parse_appearance` validates the section (file:line:col errors), :func:`resolve`
fills it in from its preset for the drawing (viz/creature_model.py).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.blocks.framework.names import did_you_mean

PRESETS = ("dog", "cat", "horse", "robot", "spider", "biped")
ALIASES = {"insect": "spider"}
#: The preset of a creature file without ``appearance``.
DEFAULT_PRESET = "robot"
#: What each body part may be: the body's build, the head, ears, feet and tail shapes.
BUILDS = ("quadruped", "box", "abdomen", "upright")
HEADS = ("snout", "round", "long", "plain")
EARS = ("pointed", "small", "none")
FEET = ("paws", "hooves", "pads", "tips")
TAILS = ("bushy", "thin", "long", "none")
MARKINGS = ("saddle", "stripes", "socks")
#: The colours a file may set; ``joints`` are the balls at the leg joints, ``nose`` the tip of the muzzle.
PARTS = ("body", "belly", "markings", "legs", "feet", "head", "muzzle", "nose", "ears", "mane", "tail", "eyes",
         "joints")
KEYS = ("preset", "colors", "build", "markings", "head", "ears", "muzzle", "mane", "feet", "tail")

#: Named colours (RGB 0-1): the basic web colours and a few coats.
COLOR_NAMES = {
    "black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0), "grey": (0.5, 0.5, 0.5), "gray": (0.5, 0.5, 0.5),
    "darkgrey": (0.33, 0.33, 0.33), "darkgray": (0.33, 0.33, 0.33), "lightgrey": (0.83, 0.83, 0.83),
    "lightgray": (0.83, 0.83, 0.83), "silver": (0.75, 0.75, 0.75), "red": (0.85, 0.1, 0.1),
    "green": (0.2, 0.6, 0.2), "blue": (0.15, 0.3, 0.8), "yellow": (0.95, 0.85, 0.2), "orange": (0.95, 0.55, 0.15),
    "pink": (0.9, 0.6, 0.65), "purple": (0.5, 0.25, 0.6), "brown": (0.45, 0.28, 0.15), "tan": (0.82, 0.7, 0.55),
    "cream": (0.96, 0.9, 0.78), "beige": (0.9, 0.85, 0.75), "gold": (0.85, 0.65, 0.2), "ginger": (0.85, 0.5, 0.2),
    "chestnut": (0.55, 0.25, 0.12), "bay": (0.48, 0.26, 0.13), "sorrel": (0.7, 0.35, 0.15),
    "chocolate": (0.35, 0.2, 0.12), "charcoal": (0.2, 0.2, 0.22), "ivory": (1.0, 1.0, 0.94),
}

_HEX = re.compile(r"^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


@dataclass(frozen=True)
class Look:
    """A creature's appearance with every value filled in (colours RGB 0-1)."""

    preset: str
    colors: dict
    build: str
    markings: tuple[str, ...]
    head: str
    ears: str
    muzzle: float
    mane: bool
    feet: str
    tail: str


def _dog_colors():
    coat, saddle = (0.78, 0.55, 0.30), (0.20, 0.16, 0.13)
    return {"body": coat, "belly": coat, "markings": saddle, "legs": (0.74, 0.52, 0.29), "feet": (0.35, 0.25, 0.18),
            "head": coat, "muzzle": saddle, "nose": (0.12, 0.10, 0.09), "ears": saddle, "mane": saddle,
            "tail": (0.45, 0.33, 0.22), "eyes": (0.05, 0.05, 0.05), "joints": (0.70, 0.49, 0.27)}


def _robot_colors():
    steel, dark = (0.55, 0.60, 0.68), (0.30, 0.34, 0.42)
    return {"body": steel, "belly": steel, "markings": dark, "legs": (0.62, 0.66, 0.72), "feet": (0.20, 0.22, 0.26),
            "head": steel, "muzzle": dark, "nose": (0.18, 0.20, 0.24), "ears": dark, "mane": dark, "tail": dark,
            "eyes": (0.9, 0.75, 0.1), "joints": dark}


#: The presets: every key of a Look. The dog is the German Shepherd of the shipped
#: pictures (tan, a black saddle and snout), the robot the grey walker they draw the hexapod as.
PRESET_LOOKS = {
    "dog": dict(colors=_dog_colors(), build="quadruped", markings=("saddle",), head="snout", ears="pointed",
                muzzle=0.5, mane=False, feet="paws", tail="bushy"),
    # an orange tabby: cream belly, muzzle and paws, darker bands across the back, green eyes
    "cat": dict(colors={"body": (0.86, 0.52, 0.20), "belly": (0.97, 0.88, 0.72), "markings": (0.55, 0.27, 0.07),
                        "legs": (0.86, 0.53, 0.22), "feet": (0.97, 0.88, 0.74), "head": (0.88, 0.54, 0.21),
                        "muzzle": (0.97, 0.90, 0.78), "nose": (0.86, 0.45, 0.48), "ears": (0.80, 0.46, 0.17),
                        "mane": (0.55, 0.27, 0.07), "tail": (0.84, 0.50, 0.19), "eyes": (0.50, 0.70, 0.12),
                        "joints": (0.86, 0.53, 0.22)},
                build="quadruped", markings=("stripes",), head="round", ears="pointed", muzzle=0.2, mane=False,
                feet="paws", tail="thin"),
    # a bay: brown coat, black mane, tail and lower legs ("points"), dark hooves
    "horse": dict(colors={"body": (0.50, 0.27, 0.13), "belly": (0.46, 0.25, 0.12), "markings": (0.09, 0.07, 0.06),
                          "legs": (0.48, 0.26, 0.13), "feet": (0.20, 0.17, 0.15), "head": (0.50, 0.27, 0.13),
                          "muzzle": (0.25, 0.15, 0.10), "nose": (0.12, 0.09, 0.07), "ears": (0.45, 0.24, 0.12),
                          "mane": (0.08, 0.06, 0.05), "tail": (0.08, 0.06, 0.05), "eyes": (0.04, 0.03, 0.03),
                          "joints": (0.48, 0.26, 0.13)},
                  build="quadruped", markings=("socks",), head="long", ears="small", muzzle=0.55, mane=True,
                  feet="hooves", tail="long"),
    "robot": dict(colors=_robot_colors(), build="box", markings=(), head="plain", ears="none", muzzle=0.0,
                  mane=False, feet="pads", tail="none"),
    # a dark spider: round abdomen with a lighter pattern, small head, thin dark legs
    "spider": dict(colors={"body": (0.17, 0.13, 0.11), "belly": (0.22, 0.17, 0.13), "markings": (0.55, 0.40, 0.22),
                           "legs": (0.14, 0.11, 0.09), "feet": (0.08, 0.06, 0.05), "head": (0.20, 0.15, 0.12),
                           "muzzle": (0.12, 0.09, 0.07), "nose": (0.10, 0.08, 0.06), "ears": (0.12, 0.09, 0.07),
                           "mane": (0.12, 0.09, 0.07), "tail": (0.12, 0.09, 0.07), "eyes": (0.75, 0.10, 0.08),
                           "joints": (0.22, 0.17, 0.13)},
                   build="abdomen", markings=("stripes",), head="round", ears="none", muzzle=0.0, mane=False,
                   feet="tips", tail="none"),
    # an upright walker: a blue trunk, skin-coloured head, dark trousers and shoes
    "biped": dict(colors={"body": (0.26, 0.42, 0.68), "belly": (0.26, 0.42, 0.68), "markings": (0.18, 0.30, 0.52),
                          "legs": (0.24, 0.26, 0.32), "feet": (0.12, 0.11, 0.10), "head": (0.92, 0.76, 0.62),
                          "muzzle": (0.92, 0.76, 0.62), "nose": (0.85, 0.65, 0.52), "ears": (0.90, 0.72, 0.58),
                          "mane": (0.25, 0.17, 0.10), "tail": (0.25, 0.17, 0.10), "eyes": (0.08, 0.08, 0.10),
                          "joints": (0.24, 0.26, 0.32)},
                  build="upright", markings=(), head="round", ears="small", muzzle=0.0, mane=True, feet="pads",
                  tail="none"),
}


def _fail(message: str, node, key=None, hint: str | None = None, at_key: bool = False):
    """A located error: at the value of ``key`` in ``node`` (at the key itself with ``at_key``)."""
    if key is not None and at_key and hasattr(node, "key_loc"):
        loc = node.key_loc(key)
    else:
        loc = node.loc(key) if key is not None and hasattr(node, "loc") else getattr(node, "here", None)
    raise GaitflowError(f"creature: appearance: {message}", loc, hint)


def parse_color(value, node=None, key=None) -> tuple[float, float, float]:
    """A colour name (``COLOR_NAMES``) or hex (``#rgb``, ``#rrggbb``) as RGB 0-1."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in COLOR_NAMES:
            return COLOR_NAMES[text]
        m = _HEX.match(text)
        if m:
            h = m.group(1)
            if len(h) == 3:
                h = "".join(ch * 2 for ch in h)
            return tuple(int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4))
    hint = (did_you_mean(value, COLOR_NAMES) if isinstance(value, str) else None) or \
        f"a name ({', '.join(sorted(COLOR_NAMES))}) or hex like \"#c08040\" (quoted: # starts a YAML comment)"
    _fail(f"colour {key} must be a colour name or #rrggbb, got {value!r}", node, key, hint)


def _choice(node, key, options):
    value = node[key]
    if value is False and "none" in options:       # YAML reads `none` as text but `no`/`false` as False
        return "none"
    if value not in options:
        _fail(f"{key} must be one of {', '.join(options)}, got {value!r}", node, key,
              did_you_mean(str(value), options))
    return value


def preset_name(value, node=None, key=None) -> str:
    name = ALIASES.get(value, value) if isinstance(value, str) else value
    if name not in PRESETS:
        options = (*PRESETS, *ALIASES)
        _fail(f"preset must be one of {', '.join(options)}, got {value!r}", node, key,
              did_you_mean(str(value), options))
    return name


def parse_appearance(node, parent=None, key="appearance") -> dict:
    """The validated ``appearance`` mapping, normalised (the preset's canonical name,
    colours as ``#rrggbb``, markings as a list); {} for None."""
    if node is None:
        return {}
    if not isinstance(node, dict):
        _fail(f"appearance must be a mapping (preset:, colors:, ...), got {node!r}", parent, key)
    for k in node:
        if k not in KEYS:
            _fail(f"unknown key {k!r}", node, k, did_you_mean(str(k), KEYS) or f"keys: {', '.join(KEYS)}", at_key=True)
    out: dict = {}
    if "preset" in node:
        out["preset"] = preset_name(node["preset"], node, "preset")
    if "colors" in node:
        colors = node["colors"]
        if not isinstance(colors, dict):
            _fail(f"colors must be a mapping of part: colour, got {colors!r}", node, "colors")
        out["colors"] = {}
        for part, value in colors.items():
            if part not in PARTS:
                _fail(f"unknown part {part!r} in colors", colors, part,
                      did_you_mean(str(part), PARTS) or f"parts: {', '.join(PARTS)}", at_key=True)
            rgb = parse_color(value, colors, part)
            out["colors"][part] = "#" + "".join(f"{round(255 * v):02x}" for v in rgb)
    for k, options in (("build", BUILDS), ("head", HEADS), ("ears", EARS), ("feet", FEET), ("tail", TAILS)):
        if k in node:
            out[k] = _choice(node, k, options)
    if "markings" in node:
        marks = node["markings"]
        marks = [] if marks in (None, "none", False) else [marks] if isinstance(marks, str) else marks
        if not isinstance(marks, list) or any(m not in MARKINGS for m in marks):
            _fail(f"markings must be a list of {', '.join(MARKINGS)} (or none), got {node['markings']!r}",
                  node, "markings")
        out["markings"] = list(dict.fromkeys(marks))
    if "muzzle" in node:
        m = node["muzzle"]
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not 0.0 <= m <= 1.0:
            _fail(f"muzzle must be a number from 0 to 1 (its share of the head length), got {m!r}", node, "muzzle")
        out["muzzle"] = float(m)
    if "mane" in node:
        if not isinstance(node["mane"], bool):
            _fail(f"mane must be true or false, got {node['mane']!r}", node, "mane")
        out["mane"] = node["mane"]
    return out


def resolve(appearance: dict | None) -> Look:
    """The Look of a parsed ``appearance`` mapping: its preset's values, overridden by the file's."""
    a = appearance or {}
    base = PRESET_LOOKS[a.get("preset", DEFAULT_PRESET)]
    colors = dict(base["colors"])
    colors.update({part: parse_color(v) for part, v in (a.get("colors") or {}).items()})
    fields = {k: a.get(k, base[k]) for k in ("build", "head", "ears", "muzzle", "mane", "feet", "tail")}
    return Look(a.get("preset", DEFAULT_PRESET), colors, markings=tuple(a.get("markings", base["markings"])),
                **fields)


def appearance_schema() -> dict:
    """The JSON Schema of the ``appearance`` section (for creature_schema)."""
    enum = lambda options: {"enum": list(options)}    # noqa: E731
    return {"type": "object", "additionalProperties": False, "properties": {
        "preset": enum((*PRESETS, *ALIASES)),
        "colors": {"type": "object", "additionalProperties": False,
                   "properties": {p: {"type": "string"} for p in PARTS}},
        "build": enum(BUILDS), "head": enum(HEADS), "ears": enum(EARS), "feet": enum(FEET), "tail": enum(TAILS),
        "markings": {"anyOf": [{"type": "array", "items": enum(MARKINGS), "uniqueItems": True},
                               enum((*MARKINGS, "none"))]},
        "muzzle": {"type": "number", "minimum": 0, "maximum": 1},
        "mane": {"type": "boolean"}}}

