"""``${name}`` references in diagram and experiment files: the one syntax and the one
substitution, shared by the diagram loader (diagram parameters, ``${creature.body.mass}``)
and the experiment file (axes and seeds).

A value that is one whole reference is the referred value itself, of its own type (a
list stays a list); text around references makes an expression, evaluated by
:mod:`gaitflow.blocks.framework.expr` with the references as its variables
(``"${w} * 2"``). Looking the names up, and what an unknown one means, is the caller's.
"""
from __future__ import annotations

import re
from typing import Any

from gaitflow.blocks.framework.expr import evaluate

#: a name a reference may hold: an identifier, or a dotted path into a mapping
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*$")
REFERENCE = re.compile(r"\$\{\s*([A-Za-z_][A-Za-z0-9_.]*)\s*\}")


def references(text: str) -> list[str]:
    """The names referred to in ``text``, in order, with repeats (``a.b`` as one name)."""
    return REFERENCE.findall(text)


def whole_reference(text: str) -> str | None:
    """The name, when ``text`` is one whole reference (``"${w}"``, spaces around allowed)."""
    whole = REFERENCE.fullmatch(text.strip())
    return whole.group(1) if whole else None


def substitute(text: str, values: dict[str, Any]) -> Any:
    """``text`` with each ``${name}`` replaced by ``values[name]`` (every name referred to
    must be there). Raises :class:`~gaitflow.blocks.framework.expr.ExpressionError` for text
    that is not an expression, and what the arithmetic raises on the wrong kinds of values."""
    whole = whole_reference(text)
    if whole:
        return values[whole]
    variables = {name: f"_ref{i}" for i, name in enumerate(dict.fromkeys(references(text)))}
    return evaluate(REFERENCE.sub(lambda m: variables[m.group(1)], text),
                    {variables[name]: values[name] for name in variables})


__all__ = ["NAME", "REFERENCE", "references", "whole_reference", "substitute"]
