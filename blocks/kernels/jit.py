"""The one home of numba set-up: compiled kernels import ``njit`` from here.

numba writes its compile cache beside the source by default, i.e. into the repo or
site-packages. Before numba is first imported this sets ``NUMBA_CACHE_DIR`` (unless the
user set it) to ``$XDG_CACHE_HOME/gaitflow/numba/<fingerprint>`` (default
``~/.cache/gaitflow/numba/...``), so a kernel compiles once, then loads from that cache.

numba checks a cached function against its own source file only, not against the
compiled functions it calls: after an edit of a callee in another file it would load the
stale caller. The fingerprint (of this folder's Python files: names, sizes, mtimes) gives
every version of the kernels a cache of its own; compiled functions that call each
other therefore live in this folder.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path


def kernels_fingerprint() -> str:
    """A short hash of the compiled kernels' sources (this folder's .py files)."""
    digest = hashlib.sha1()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        stat = path.stat()
        digest.update(f"{path.name}:{stat.st_size}:{stat.st_mtime_ns};".encode())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """Where compiled kernels are cached: $NUMBA_CACHE_DIR if the user set it, else the
    user cache dir, one subfolder per version of the kernels."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "gaitflow" / "numba" / kernels_fingerprint()


os.environ["NUMBA_CACHE_DIR"] = str(cache_dir())

import numba  # noqa: E402  (after NUMBA_CACHE_DIR is set)
from numba.core import config as _config  # noqa: E402

if _config.CACHE_DIR != os.environ["NUMBA_CACHE_DIR"]:  # numba was imported before this module
    _config.reload_config()


def njit(function=None, **options):
    """``numba.njit`` with the on-disk cache on unless told otherwise: ``@njit`` or
    ``@njit(option=...)``."""
    options.setdefault("cache", True)
    if function is None:
        return numba.njit(**options)
    return numba.njit(**options)(function)
