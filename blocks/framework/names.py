"""Names a user may mistype: the one "did you mean" of the project."""
from __future__ import annotations

import difflib
from collections.abc import Iterable


def nearest(word: str, options: Iterable[str], n: int = 3, cutoff: float = 0.5) -> list[str]:
    """The options closest to word (difflib), best first; matched also on the last
    dotted part (``Gain`` finds ``math.Gain``)."""
    options = [str(o) for o in options]
    close = difflib.get_close_matches(str(word), options, n=n, cutoff=cutoff)
    if not close:
        tail = str(word).rsplit(".", 1)[-1].lower()
        close = [o for o in options if o.rsplit(".", 1)[-1].lower() == tail][:n]
    return close


def did_you_mean(word: str, options: Iterable[str], n: int = 3) -> str | None:
    """``"did you mean 'a' or 'b'?"``, or None when nothing is close."""
    close = nearest(word, options, n=n)
    return f"did you mean {' or '.join(map(repr, close))}?" if close else None
