"""The one home of numba set-up: compiled kernels import ``njit`` from here.

numba writes its compile cache beside the source by default, i.e. into the repo or
site-packages. Before numba is first imported this sets ``NUMBA_CACHE_DIR`` (unless the
user set it) to ``$XDG_CACHE_HOME/gaitflow/numba`` (default ``~/.cache/gaitflow/numba``),
so a kernel compiles once per machine and Python version, then loads from that cache.
"""
from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """Where compiled kernels are cached: $NUMBA_CACHE_DIR, else the user cache dir."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "gaitflow" / "numba"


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
