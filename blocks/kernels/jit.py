"""The one home of numba set-up: compiled kernels import ``njit`` from here.

numba writes its compile cache beside the source by default, i.e. into the repo or
site-packages. Before numba is first imported this sets ``NUMBA_CACHE_DIR`` to
``<root>/<fingerprint>``, where root is ``$XDG_CACHE_HOME/gaitflow/numba`` (default
``~/.cache/gaitflow/numba``), or the user's own ``NUMBA_CACHE_DIR`` if they set one, so a
kernel compiles once, then loads from that cache.

numba checks a cached function against its own source file only (its size and mtime),
not against the compiled functions it calls: after an edit of a callee in another file
it would load the stale caller. The fingerprint (a hash of the contents of this
folder's Python files) gives every version of the kernels a cache of its own; compiled
functions that call each other therefore live in this folder. A child process inherits
``NUMBA_CACHE_DIR`` as set here (e.g. another checkout's interpreter run by a
benchmark's ``--versus``): a value this module set (``GAITFLOW_NUMBA_CACHE_DIR``
says so) is not taken for the user's; the child keeps the root and uses its own
fingerprint.

Kernels are :class:`Kernel` dispatchers: numba's, with the hook of :mod:`.warm_up` (a
cold cache's first compile is shared with a forked child) before each compile. A kernel
that only speeds a block up, beside a plain-Python twin that gives the same floats, is had
through :func:`optional`: it never adds to a cold run's compile.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

# What this module set, for a child process to recognise: the cache dir and its root
_SET_DIR, _SET_ROOT = "GAITFLOW_NUMBA_CACHE_DIR", "GAITFLOW_NUMBA_CACHE_ROOT"


def kernels_fingerprint(folder: Path = Path(__file__).parent) -> str:
    """A short hash of the compiled kernels' sources (the folder's .py files, by content)."""
    digest = hashlib.sha1()
    for path in sorted(folder.glob("*.py")):
        digest.update(f"{path.name}\0".encode())
        digest.update(hashlib.sha1(path.read_bytes()).digest())
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """The folder that holds one cache per version of the kernels: the user's
    $NUMBA_CACHE_DIR if they set it, else the user cache dir (a NUMBA_CACHE_DIR
    inherited from this module in a parent process stands for the parent's root)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given and given == os.environ.get(_SET_DIR) and os.environ.get(_SET_ROOT):
        return Path(os.environ[_SET_ROOT])
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "gaitflow" / "numba"


def cache_dir() -> Path:
    """Where this version of the compiled kernels is cached."""
    return cache_root() / kernels_fingerprint()


os.environ[_SET_ROOT] = str(cache_root())
os.environ["NUMBA_CACHE_DIR"] = os.environ[_SET_DIR] = str(cache_dir())

from numba.core import config as _config  # noqa: E402  (numba after NUMBA_CACHE_DIR is set)
from numba.core import typeinfer as _typeinfer  # noqa: E402
from numba.core.registry import CPUDispatcher as _CPUDispatcher  # noqa: E402
from numba.extending import register_jitable as jitable  # noqa: E402,F401  (a plain function kernels may call)

if _config.CACHE_DIR != os.environ["NUMBA_CACHE_DIR"]:  # numba was imported before this module
    _config.reload_config()

from gaitflow.blocks.kernels import warm_up  # noqa: E402  (reads NUMBA_CACHE_DIR)


class Kernel(_CPUDispatcher):
    """numba's CPU dispatcher, with the warm-up process's hook (:mod:`.warm_up`) before
    each compile (a compile is asked for only when no overload matches: never in a call
    that finds one), and an optional declared signature the warm-up compiles."""

    declared = None   # the argument types the warm-up compiles this kernel for

    def compile(self, sig):
        warm_up.before_compile(self)
        return super().compile(sig)

    def compile_declared(self):
        """Compile (or load from the cache) the declared signature."""
        return self.compile(self.declared)


def njit(function=None, *, signature=None, **options):
    """``numba.njit`` with the on-disk cache on and no C callback wrapper (nothing here
    takes kernels as first-class functions; it costs compile time), unless told
    otherwise: ``@njit`` or ``@njit(option=...)``. A kernel only other kernels call
    should pass ``no_cpython_wrapper=True``: its Python entry would be compiled for
    nothing. ``signature_or_function=sig`` compiles for that signature now and for no
    other; ``signature=`` (a tuple of argument types) only declares the one its callers
    use, for the warm-up to compile ahead of them (a test checks that they agree)."""
    signatures = options.pop("signature_or_function", None)
    cache = options.pop("cache", True)
    options.setdefault("no_cfunc_wrapper", True)
    options.setdefault("nopython", True)
    options.setdefault("boundscheck", None)

    def make(py_func):
        if _config.DISABLE_JIT:        # NUMBA_DISABLE_JIT=1: plain Python, as numba.njit does
            return py_func
        kernel = Kernel(py_func=py_func, locals={}, targetoptions=options)
        if cache:
            kernel.enable_caching()
        kernel.declared = signature
        if signatures is not None:     # as numba.njit(sig): compiled now, for it alone
            with _typeinfer.register_dispatcher(kernel):
                kernel.compile(signatures)
            kernel.disable_compile()
        return kernel

    return make if function is None else make(function)


def optional(kernel: Kernel):
    """``kernel`` compiled for its declared signature, when that costs this process no
    compile it would not have made anyway, else None (the caller runs its plain-Python
    twin, which gives the same floats). None while the warm-up child (cold cache, listed
    in warm_up.OPTIONAL) may still be compiling it: the next run loads it. Otherwise it
    is loaded from the cache, or compiled here (the warm-up off or impossible: every kernel
    is compiled in this process then). None too with NUMBA_DISABLE_JIT (no kernels)."""
    if _config.DISABLE_JIT:
        return None
    name = warm_up.optional_name(kernel)
    if name is None:
        raise ValueError(f"{kernel.py_func.__name__}: an optional kernel must be listed in warm_up.OPTIONAL")
    warm_up.before_compile(kernel)      # the process's first compile decides on a warm-up
    if warm_up.compiling(name):
        return None
    kernel.compile_declared()
    return kernel


def entry_or(kernel: Kernel, twin):
    """:func:`optional` ``kernel`` at its compiled entry point (:func:`entry`), or ``twin``
    (its plain-Python twin, or None) when this process may not have it: for a block whose
    calls pass the kernel's declared types."""
    compiled = optional(kernel)
    return twin if compiled is None else entry(compiled)


def entry(kernel: Kernel):
    """The compiled entry point of ``kernel``'s one overload (compiled or loaded already):
    a call without numba's type dispatch, which costs 0.1-0.2 us an argument (2 us on the
    force distributor's 14). The entry does not check its arguments' types: only for a
    caller that passes arrays it made itself, of the declared types. The kernel itself
    when it has no single overload (or with NUMBA_DISABLE_JIT)."""
    overloads = getattr(kernel, "overloads", None)
    if not overloads or len(overloads) != 1:
        return kernel
    return next(iter(overloads.values())).entry_point
