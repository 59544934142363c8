"""The diagrams, creatures and experiments shipped with gaitflow: the one place that
knows where they are.

A *bare name* (``dog_trot``, ``second_order``, ``dog``, ``slip_map``) means a shipped
file; anything with a folder or a ``.yaml`` suffix in it is a path, taken as given
(a mistyped path is an error, never a shipped file of the same stem).
"""
from __future__ import annotations

import re
from importlib.resources import files
from pathlib import Path

#: The folder that holds the shipped files (the ``gaitflow.diagrams`` package).
ROOT = Path(str(files("gaitflow.diagrams")))
#: Where each kind of file lives under ROOT; diagrams are at the top and in teaching/.
FOLDERS = {"diagram": (".", "teaching"), "creature": ("creatures",), "experiment": ("experiments",)}
_BARE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]{0,99}$")   # short: a name, not a path


def is_bare_name(name: str) -> bool:
    """True for a name such as ``dog_trot``: no folder, no suffix."""
    return bool(_BARE.match(str(name)))


def find(name: str, kind: str = "diagram") -> Path | None:
    """The shipped file of a bare name, or None (also for anything that is not bare)."""
    if not is_bare_name(name):
        return None
    for folder in FOLDERS[kind]:
        candidate = ROOT / folder / f"{name}.yaml"
        if candidate.is_file():
            return candidate
    return None


def names(kind: str = "diagram") -> list[str]:
    """Every shipped name of one kind, sorted."""
    return sorted(p.stem for folder in FOLDERS[kind] for p in (ROOT / folder).glob("*.yaml"))


def path(*parts: str) -> Path:
    """A file or folder under ROOT (``path("creatures", "dog.yaml")``)."""
    return ROOT.joinpath(*parts)
