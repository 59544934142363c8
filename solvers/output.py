"""Where output goes, and how a run folder is written whole or not at all (docs/design.md §7).

A diagram or experiment file is untrusted: it never chooses a path. Output goes to the
folder given on the command line (``--out``), else to ``runs/<safe name>`` where the
name is the file's ``name:`` reduced to one plain path component (:func:`safe_name`).

A run folder is committed as a whole: everything is written into a fresh hidden sibling
(``.NAME.tmp-PID-XXXX``), the commit record ``run.json`` (the files and their sizes) last;
then the old folder is renamed aside, the new one renamed in, and the old one deleted.
A kill leaves the previous folder, the new one, or none, plus hidden siblings that the
next writer in that parent folder deletes (:func:`clean_stale`). Readers refuse a folder
without a commit record that matches its files (:func:`check_committed`).
"""
from __future__ import annotations

import errno
import json
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError, Loc

RUNS = Path("runs")
COMMIT = "run.json"
MAX_NAME = 100
#: what a run writes; an existing folder holding anything else is not replaced
RUN_FILES = {COMMIT, "signals.npz", "summary.json", "diagram.yaml", "inputs.jsonl", "signals.png", "signals.svg", "plots",
             "video.mp4", "video.gif", "filmstrip.png", "diagram.svg", "diagram.png", "diagram.pdf"}
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_STALE = re.compile(r"^\.(?P<name>.+)\.(?:tmp|old)-(?P<pid>\d+)-[A-Za-z0-9_]+$")
_TMP_FILE = re.compile(r"^\..+\.(?P<pid>\d+)\.[a-z0-9_]{8}\.tmp(\.[A-Za-z0-9]+)?$")   # solvers.files
CMD = Loc("<command line>")


def safe_name(name: object, default: str = "unnamed") -> str:
    """One path component made of letters, digits, ``._-`` (others become ``_``), not
    hidden, not ``.`` or ``..``, at most MAX_NAME characters: ``../../x`` -> ``x``,
    ``/abs/dir`` -> ``abs_dir``, ``''`` -> ``unnamed``."""
    text = _UNSAFE.sub("_", str(name if name is not None else "")).lstrip("._-")
    text = text[:MAX_NAME].rstrip(".")
    return text or default


def output_dir(out: str | None, name: object, *under: str, run: bool = False) -> Path:
    """The folder a command writes: ``--out`` as given, else ``runs/<under...>/<safe_name(name)>``;
    checked before any work (:func:`check_out`; ``run``: a folder a run may replace)."""
    path = check_out(out) if out is not None else check_out(str(RUNS.joinpath(*under, safe_name(name))))
    if run and path.exists() and not _is_replaceable(path):
        raise GaitflowError(f"{'--out ' if out is not None else ''}{path}: a folder that is not a run folder; "
                            "it is left as it is", CMD,
                            hint="give a new or empty folder, or one an earlier run wrote: --out DIR")
    return path


def check_out(out: str, option: str = "--out") -> Path:
    """An ``--out`` folder that can be written: absent (its parent then must be a
    writable folder) or a folder; else a ``<command line>`` error."""
    if "\0" in out or not out.strip():
        raise GaitflowError(f"{option}: not a folder name: {out!r}", CMD)
    path = Path(out)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:   # a symlink loop, a path under a file, a name too long
        raise GaitflowError(f"{option} {out}: {exc.strerror}", CMD, hint="give a folder to write to") from None
    if st is not None and not path.is_dir():
        raise GaitflowError(f"{option} {out}: exists and is not a folder", CMD, hint="give a folder to write to")
    if path.is_symlink() and not path.exists():
        raise GaitflowError(f"{option} {out}: a dangling symbolic link", CMD)
    parent = path.parent if st is None else path
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise GaitflowError(f"{option} {out}: {parent} is not a folder", CMD)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise GaitflowError(f"{option} {out}: {parent} is not writable", CMD, hint="give a folder you may write to")
    return path


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's live process
        return True
    return True


def clean_stale(parent: Path) -> list[Path]:
    """Delete the hidden temporary folders and files that a killed writer left in
    ``parent`` (their writer's process id is no longer running); returns them."""
    removed = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        m = _STALE.match(entry.name) or _TMP_FILE.match(entry.name)
        if m is None or _pid_alive(int(m["pid"])):
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            pass
    return removed


def _is_replaceable(path: Path) -> bool:
    """An existing folder a new run may replace: a run folder, or empty."""
    try:
        names = {e.name for e in os.scandir(path)}
    except OSError:
        return False
    return names <= RUN_FILES


def write_error(path: Path, exc: OSError) -> GaitflowError:
    return GaitflowError(f"cannot write {path}: {exc.strerror or exc}", CMD,
                         hint="free some space or give another folder: --out DIR"
                         if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "give another folder: --out DIR")


class RunFolder:
    """A run folder written whole: ``with RunFolder(out) as tmp: write files into tmp``.

    On a normal exit the commit record is written and the folder swapped into place; on
    any exception (KeyboardInterrupt too) the temporary folder is deleted. An OSError
    (a full disk, a read-only folder) becomes a GaitflowError naming the path."""

    def __init__(self, final: str | Path, keep: bool = False):
        self.final = Path(final)
        self.keep = keep   # start from the folder's files (hard links): pictures added to a run
        self.tmp: Path | None = None

    def __enter__(self) -> Path:
        parent = self.final.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            clean_stale(parent)
            if self.final.exists() and not (self.final.is_dir() and _is_replaceable(self.final)):
                raise GaitflowError(f"{self.final}: exists and is not a run folder; it is left as it is", CMD,
                                    hint="give a new or empty folder, or one an earlier run wrote: --out DIR")
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.tmp-{os.getpid()}-", dir=parent))
            if self.keep and self.final.is_dir():
                shutil.copytree(self.final, self.tmp, dirs_exist_ok=True, symlinks=True, copy_function=_link,
                                ignore=lambda d, names: [COMMIT] if Path(d) == self.final else [])
        except OSError as exc:
            if self.tmp is not None:
                shutil.rmtree(self.tmp, ignore_errors=True)
            raise write_error(parent, exc) from None
        os.chmod(self.tmp, 0o777 & ~_umask())
        return self.tmp

    def __exit__(self, kind, exc, tb) -> bool:
        if kind is None:
            try:
                self._commit()
                return False
            except OSError as err:
                shutil.rmtree(self.tmp, ignore_errors=True)
                raise write_error(self.final, err) from None
            except BaseException:
                shutil.rmtree(self.tmp, ignore_errors=True)
                raise
        shutil.rmtree(self.tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise write_error(Path(getattr(exc, "filename", None) or self.final), exc) from None
        return False

    def _commit(self) -> None:
        files = {}
        for p in sorted(self.tmp.rglob("*")):
            if p.is_file():
                files[p.relative_to(self.tmp).as_posix()] = p.stat().st_size
        with open(self.tmp / COMMIT, "w") as fh:
            json.dump({"format": 1, "files": files}, fh, indent=2)
            fh.flush()
            os.fsync(fh.fileno())
        old = None
        if self.final.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.final.name}.old-{os.getpid()}-", dir=self.final.parent))
            os.replace(self.final, old / "run")
        os.replace(self.tmp, self.final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _link(src: str, dst: str) -> None:
    """Files of a committed folder are never changed in place, only replaced: a hard link
    is a faithful copy (a copy where links are not possible)."""
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def check_committed(run_dir: Path) -> dict:
    """The commit record of a run folder; a GaitflowError when it is missing (a folder a
    killed or older run left) or a file it lists is missing."""
    record = run_dir / COMMIT
    try:
        data = json.loads(record.read_text())
        files = dict(data["files"])
    except FileNotFoundError:
        raise GaitflowError(f"{run_dir}: not a complete run folder (no {COMMIT})",
                            hint="run the diagram again: gaitflow run FILE --out DIR") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise GaitflowError(f"{record}: unreadable commit record: {exc}") from None
    missing = [name for name in files if not (run_dir / name).is_file()]
    if missing:   # sizes may differ: a recorded diagram.yaml may be edited by hand
        raise GaitflowError(f"{run_dir}: {missing[0]} is missing (the commit record {COMMIT} lists it)",
                            hint="the folder was changed after the run; run the diagram again")
    return files


_INTERRUPTS: list[int] = []


def note_interrupts() -> None:
    """Ctrl-C raises KeyboardInterrupt as always, and is remembered: an interrupt that
    lands inside an extension module's import surfaces as an ImportError instead, and
    :func:`was_interrupted` tells the two apart. One that lands in a callback Python
    cannot raise from (a weakref's, as the import system's module locks use) would be
    printed with a traceback and dropped: it is delivered again, just after it."""
    def handler(signum, frame):
        _INTERRUPTS.append(signum)
        raise KeyboardInterrupt
    try:
        signal.signal(signal.SIGINT, handler)
    except ValueError:   # pragma: no cover - not the main interpreter
        return
    if getattr(sys.unraisablehook, "redelivers_interrupts", False):
        return
    previous = sys.unraisablehook

    def unraisable(info):
        if isinstance(info.exc_value, KeyboardInterrupt):   # again in 1 ms, out of the callback
            threading.Timer(0.001, os.kill, (os.getpid(), signal.SIGINT)).start()
        else:
            previous(info)
    unraisable.redelivers_interrupts = True
    sys.unraisablehook = unraisable


def was_interrupted() -> bool:
    return bool(_INTERRUPTS)


def sigterm_as_interrupt():
    """From here on a SIGTERM (a batch system ending the job, ``kill``) raises
    KeyboardInterrupt as Ctrl-C does, so that temporary files and folders are deleted on
    the way out; returns the function that restores the previous handler."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:   # pragma: no cover - not the main interpreter
        return lambda: None
    return lambda: signal.signal(signal.SIGTERM, old)


__all__ = ["safe_name", "output_dir", "check_out", "clean_stale", "RunFolder", "check_committed",
           "sigterm_as_interrupt", "RUNS", "COMMIT"]
