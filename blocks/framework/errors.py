"""User-facing errors: every one carries where in a file it came from (docs/design.md §7).

Printed as ``file:line:col: error: message`` with an optional ``hint:`` line, the
form compilers use, so editors can jump to the cause.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

#: quoted values longer than this are shown shortened (a 100 kB expression is not echoed whole)
QUOTE_LIMIT = 200
LINE_LIMIT = 2000
_N = "{" + str(QUOTE_LIMIT + 1) + ",}"
_QUOTED = re.compile(r"'(?:[^'\\\n]|\\.)" + _N + "'" + "|" + r'"(?:[^"\\\n]|\\.)' + _N + '"')


def shorten(text: str, limit: int = QUOTE_LIMIT) -> str:
    """``text`` with every quoted value over ``limit`` characters cut to its start, an
    ellipsis and its length, and any line over LINE_LIMIT characters cut the same way."""
    def cut(m: re.Match) -> str:
        q, body = m.group(0)[0], m.group(0)[1:-1]
        return f"{q}{body[:limit]}{q}... ({len(body)} chars)"
    text = _QUOTED.sub(cut, str(text))
    return "\n".join(line if len(line) <= LINE_LIMIT else f"{line[:LINE_LIMIT]}... ({len(line)} chars)"
                     for line in text.split("\n"))


@dataclass(frozen=True)
class Loc:
    """A position in a source file; line and col are 1-based."""

    file: str = "<input>"
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line:
            return f"{self.file}:{self.line}:{self.col}"
        return self.file


class GaitflowError(Exception):
    """An error the user can fix: bad input, bad wiring, a run that went wrong."""

    def __init__(self, message: str, loc: Loc | None = None, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.loc = loc
        self.hint = hint

    def format(self) -> str:
        where = f"{self.loc}: " if self.loc is not None else ""
        text = f"{where}error: {shorten(self.message)}"
        if self.hint:
            text += f"\n  hint: {shorten(self.hint)}"
        return text

    def __str__(self) -> str:
        return self.format()


class DiagramError(GaitflowError):
    """One or more problems found when a diagram was loaded or built."""

    def __init__(self, errors: list[GaitflowError]):
        self.errors = list(errors)
        first = self.errors[0]
        super().__init__(first.message, first.loc, first.hint)

    def format(self) -> str:
        return "\n".join(e.format() for e in self.errors)


class SimulationError(GaitflowError):
    """A run that cannot go on: a NaN, a fall, a solver failure. Names block and time."""

    def __init__(self, message: str, block: str | None = None, time: float | None = None,
                 hint: str | None = None):
        where = []
        if block is not None:
            where.append(f"block '{block}'")
        if time is not None:
            where.append(f"t = {time:.6g} s")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message, None, hint)
        self.block = block
        self.time = time
