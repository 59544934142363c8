"""Files written whole or not at all: a run's signals, summary and diagram, a sweep's
table, figures and videos go to a temporary file beside their target and are renamed
over it when complete, so a reader (or a resumed sweep) never sees half a file."""
from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """The path of a new temporary file beside ``path``, with its suffix (a writer that
    picks the format by the suffix, such as ffmpeg, still can); renamed over ``path`` when
    the block ends, deleted if it raises."""
    path = Path(path)
    # the writer's pid in the name: solvers.output.clean_stale deletes it after a kill
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(tmp)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)   # as an ordinary new file (mkstemp makes it private)
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write(path: str | Path, write: Callable, binary: bool = False) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it over ``path``."""
    with atomic_path(path) as tmp, open(tmp, "wb" if binary else "w") as fh:
        write(fh)


__all__ = ["atomic_path", "atomic_write"]
