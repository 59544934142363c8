"""The first run's compile on two cores (issue 16): on a cold cache, a forked child
compiles part of the kernels into the on-disk cache while this process compiles the rest;
this process then loads the child's from the cache instead of compiling them.

The trigger is the process's first compile of a kernel (:class:`.jit.Kernel` calls
:func:`before_compile`), normally the body plant's at its import. If the cache is cold
(no stamp of a finished warm-up in it), writable, the process has one thread, and
``GAITFLOW_NUMBA_WARM_UP`` is not ``0``, numba's typing and target contexts are set up
(both processes need them), the process forks, and each side compiles its share: :data:`CHILD` in the child, which says
on a pipe when each item is in the cache and leaves the stamp when all are (the optional
kernels too, below); :data:`PARENT`
here, then whatever the run asks for. When this process needs a kernel of the child's
share, it waits for the child's word (at most :data:`TIMEOUT` seconds), then numba loads
it from the cache. A child that fails, dies or is late is stopped and its share compiled
here: the results are the same, only slower. The child writes nothing but numba's cache,
its lock and the stamp, and is stopped if this process exits before its share is done.

The shares are measured (benchmarks/compile.py prints both CPU paths): this process
compiles PARENT (0.8 s CPU on a quiet machine), the plant (1.4, at its import) and the legs
(2.3), and runs the diagram; the child, which starts ~1.1 s later (the imports and numba's
set-up come first), compiles _pivot (1.0), then the force distributor's step with its
other helpers (3.5), which reaches invert after ~1 s. Each path is ~6 s of CPU with dog_trot
(measured side by side against other splits: py_hypot or certified in the child end ~0.3-0.6 s
later). An item is a kernel with a declared signature, compiled for it, or a plain function, called.

Kernels a block can do without (:func:`.jit.optional`: its plain-Python twin gives the
same floats) are :data:`OPTIONAL`: the child compiles them after its share, and this
process never waits for them: a cold run uses the twins, the runs after it the kernels.
Once its share is announced the child no longer ends with this process: it finishes the
optional kernels (its standard streams closed, within its alarm) and leaves the stamp, so
that even runs shorter than the compile leave a warm cache behind; one child at a time
(the cache's lock): another process's child that finds it taken ends after its share.
"""
from __future__ import annotations

import atexit
import importlib
import os
import select
import signal
import threading
import time
from pathlib import Path

_MODULE = "gaitflow.blocks.kernels."
#: This process's share beside what the run compiles: (module, kernel), compiled first.
PARENT = ((_MODULE + "basis_reuse", "invert"), (_MODULE + "basis_reuse", "certified"))
#: The child's share, in order: its kernels are loaded here, never compiled (unless it fails).
CHILD = ((_MODULE + "basis_reuse", "_pivot"), (_MODULE + "force_distributor", "friction_step"))
#: Kernels with a plain-Python twin (jit.optional), compiled by the child after CHILD; never waited for.
OPTIONAL: tuple = ((_MODULE + "body_control", "law"), (_MODULE + "head_pose", "pose"),
                  (_MODULE + "fused_step", "body_rk4"), (_MODULE + "gait_step", "gait_step"))
#: Seconds this process waits for the child's next item before compiling it itself.
TIMEOUT = 120.0
STAMP = "warm-up-done"
LOCK = "warm-up-lock"
ENABLE = "GAITFLOW_NUMBA_WARM_UP"


class _State:
    decided = False          # the first compile has been seen (a warm-up started or not)
    in_child = False
    pid = 0                  # the child's, while it may still be running
    pipe = -1                # read end of the child's pipe
    ready: set = set()       # names the child has announced
    waiting: frozenset = frozenset()   # names of the child's share not yet announced
    optional: frozenset = frozenset()  # names of OPTIONAL, while the child may still compile them
    buffer = b""
    child_cpu = 0.0          # CPU seconds of the child: its share's (announced), or all of it once reaped
    forked_at = 0.0          # this process's CPU seconds when it forked


def _cache_dir() -> Path:
    return Path(os.environ["NUMBA_CACHE_DIR"])


def cold() -> bool:
    """Whether a warm-up would help: no finished warm-up in a cache this process can write."""
    folder = _cache_dir()
    if (folder / STAMP).exists():
        return False
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _resolve(item):
    module, name = item
    return getattr(importlib.import_module(module), name)


def _compile(item) -> None:
    target = _resolve(item)
    if getattr(target, "declared", None) is not None:
        target.compile_declared()
    else:
        target()


def before_compile(kernel) -> None:
    """Called by every :class:`.jit.Kernel` before it compiles (or loads) an overload."""
    if not _State.decided:
        from numba.core.compiler_lock import global_compiler_lock
        if global_compiler_lock.is_locked():   # inside another compile: decide at the top
            return
        _State.decided = True
        # (a fork copies only this thread: one that holds a lock would leave it held)
        if (os.environ.get(ENABLE, "1") != "0" and hasattr(os, "fork") and threading.active_count() == 1
                and cold()):
            _start()
    if _State.pid and kernel.py_func.__name__ in _State.waiting:
        _wait_for(kernel.py_func.__name__)


def _forget() -> None:
    """In any process forked from this one: the warm-up child is not its child."""
    _State.pid, _State.waiting, _State.optional = 0, frozenset(), frozenset()


def optional_name(kernel) -> str | None:
    """The name ``kernel`` has in :data:`OPTIONAL` (the one the child announces), or None
    when it is not listed there."""
    import sys
    for module, name in OPTIONAL:
        if getattr(sys.modules.get(module), name, None) is kernel:
            return name
    return None


def finish() -> None:
    """Wait until the warm-up child has compiled everything, the optional kernels too (at
    most :data:`TIMEOUT` seconds an item): a benchmark measures the kernels, not their
    twins. Nothing to wait for without a warm-up."""
    for name in sorted(_State.waiting | _State.optional):
        if _State.pid:
            _wait_for(name)


def compiling(name: str) -> bool:
    """Whether the warm-up child may still be compiling the optional kernel ``name`` (this
    process should not compile it too, nor wait: :func:`.jit.optional`)."""
    if not _State.pid or name not in _State.optional:
        return False
    if name not in _State.ready:
        _read_ready()
    return name not in _State.ready


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget)


def _start() -> None:
    from numba.core.registry import cpu_target
    cpu_target.typing_context.refresh()    # set up once, before the fork: both need them
    cpu_target.target_context.refresh()
    read, write = os.pipe()
    parent = os.getpid()
    _State.forked_at = time.process_time()
    pid = os.fork()
    if pid == 0:
        _child(read, write, parent)   # never returns
    os.close(write)
    _State.pid, _State.pipe = pid, read
    _State.waiting = frozenset(name for _, name in CHILD)
    _State.optional = frozenset(name for _, name in OPTIONAL)
    atexit.register(stop)
    for item in PARENT:
        _compile(item)


def _child(read: int, write: int, parent: int) -> None:
    """The forked child: compile CHILD, announce each item, leave the stamp, exit."""
    code = 1
    try:
        _State.in_child = True
        os.close(read)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        items = CHILD + OPTIONAL
        signal.alarm(int(TIMEOUT * len(items)) + 1)   # never outlives a stuck compile
        _end_with_parent(True)
        if os.getppid() != parent:     # the parent ended before that
            return
        for i, item in enumerate(items):
            if i == len(CHILD):            # the share is announced: the optional kernels go on
                if not _lock():            # after the parent, for the runs after it, unless
                    break                  # another process's warm-up compiles them now
                _detach()
            _compile(item)
            if i == len(items) - 1:        # the stamp before the last word: all is cached
                (_cache_dir() / STAMP).touch()
            words = f"{item[1]}\n" + (f"cpu {time.process_time()}\n" if i == len(CHILD) - 1 else "")
            try:
                os.write(write, words.encode())
            except OSError:                # the parent has ended (its end of the pipe closed)
                pass
        code = 0
    finally:
        os._exit(code)


def _lock() -> bool:
    """Take the cache's warm-up lock (held until this process ends), or False when another
    process holds it: one child at a time compiles the optional kernels (a test suite's
    many short cold runs would each start one)."""
    import fcntl
    fd = os.open(_cache_dir() / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    return True


def _end_with_parent(on: bool) -> None:
    """Linux: the child gets SIGTERM when the parent ends, even one killed outright
    (PR_SET_PDEATHSIG), or no longer."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM) if on else 0)
    except (OSError, AttributeError):
        pass


def _detach() -> None:
    """The child from now on outlives the parent: it no longer ends with it, and its
    standard streams are /dev/null (a caller that reads the parent's output is not kept
    waiting for them), its interrupts ignored (a Ctrl-C to the parent's group)."""
    signal.signal(signal.SIGPIPE, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(null, fd)
    os.close(null)
    _end_with_parent(False)


def _wait_for(name: str) -> None:
    """Read the child's announcements until ``name`` is among them; on the child's end
    or a timeout, stop it (this process then compiles what is missing)."""
    deadline = time.monotonic() + TIMEOUT
    while name not in _State.ready:
        left = deadline - time.monotonic()
        if left <= 0 or not select.select([_State.pipe], [], [], left)[0]:
            stop()
            return
        chunk = os.read(_State.pipe, 4096)
        if not chunk:            # the child has ended
            stop()
            return
        deadline = time.monotonic() + TIMEOUT      # it is making progress
        *lines, _State.buffer = (_State.buffer + chunk).split(b"\n")
        _announced(lines)


def stop() -> None:
    """Stop the child if it still runs (not once it has announced all: it is ending)
    and forget it (idempotent)."""
    pid, _State.pid = _State.pid, 0
    if not pid:
        return
    ended = _read_ready()
    if not _State.waiting <= _State.ready:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    elif not ended and not _State.optional <= _State.ready:   # it goes on with the optional kernels alone
        _State.waiting = _State.optional = frozenset()
        os.close(_State.pipe)
        _State.pipe = -1
        return
    try:
        usage = os.wait4(pid, 0)[2]
        _State.child_cpu = usage.ru_utime + usage.ru_stime
    except ChildProcessError:
        pass
    os.close(_State.pipe)
    _State.pipe = -1
    _State.waiting = _State.optional = frozenset()


def _announced(lines) -> None:
    """The child's words: the names of the items it has cached, and ``cpu <seconds>``, its
    CPU time at the end of its share."""
    for line in lines:
        word = line.decode()
        if word.startswith("cpu "):
            _State.child_cpu = float(word[4:])
        else:
            _State.ready.add(word)


def _read_ready() -> bool:
    """Take in what the child has announced so far, without waiting; whether it has ended."""
    while select.select([_State.pipe], [], [], 0)[0]:
        chunk = os.read(_State.pipe, 4096)
        if not chunk:
            return True
        *lines, _State.buffer = (_State.buffer + chunk).split(b"\n")
        _announced(lines)
    return False
