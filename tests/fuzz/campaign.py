"""The fuzz campaign (issue 12 item 8): N mutants of the shipped files, each checked in a
forked child with a time limit and a memory limit, and the figures of the promise.

    .venv/bin/python tests/fuzz/campaign.py [-n 10000] [--seed 0] [--timeout 5] [--wall-factor 4] [--memory-mb 3000]
                                           [--run-sample 0.05] [--show 3] [--keep DIR]

Prints: inputs, clean errors with a location, errors without one, accepted, tracebacks
(with their distinct places), timeouts (CPU seconds of a child; a child waiting without
working is stopped at --wall-factor x the limit of wall time), the slowest input, peak RSS
of a child. ``--run-sample`` is the share
of accepted diagrams that then ``run --duration 0.05`` (the "validate => runs" promise).
Exit 1 when the promise is broken anywhere.
"""
from __future__ import annotations

import argparse
import collections
import contextlib
import importlib.util
import io
import os
import random
import resource
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

_spec = importlib.util.spec_from_file_location("fuzz_mutate", Path(__file__).with_name("mutate.py"))
mutate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutate)


def _child(args: list[str], memory_mb: int, out_path: Path) -> None:
    """In the forked child: limit memory, run the command, write what stderr got; never returns."""
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
    err = io.StringIO()
    code, place = 0, ""
    try:
        from gaitflow.cli.main import main
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                code = main(args)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 2
    except BaseException as exc:   # what the command let through: the promise is broken
        frames = traceback.extract_tb(exc.__traceback__)
        ours = [f for f in frames if "/site-packages/" not in f.filename and "/lib/python" not in f.filename]
        f = (ours or frames)[-1]
        place = f"{type(exc).__name__} at {Path(f.filename).name}:{f.lineno} ({f.name})"
        err.write("Traceback (most recent call last):\n" + "".join(traceback.format_exception(exc))[-4000:])
        code = 3
    out_path.write_text(f"{code}\n{place}\n{err.getvalue()}")
    os._exit(0)


_TICKS = os.sysconf("SC_CLK_TCK")


def _cpu_seconds(pid: int) -> float:
    """User + system time of a running child so far (/proc/<pid>/stat, fields 14 and 15)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / _TICKS


def run_one(args: list[str], timeout: float, memory_mb: int, tmp: Path,
            wall_factor: float = 4.0) -> tuple[str, int, str, str, float, float]:
    """(outcome, exit code, stderr, place, peak RSS MB, CPU s) of one command in a forked
    child. The time limit is on the child's CPU time (the machine is shared, so its wall
    time says more about the other processes than about the input); a child that waits
    without working (a pipe, a lock) is stopped at ``wall_factor`` x the limit of wall time."""
    out_path = tmp / f"out{os.getpid()}_{time.monotonic_ns()}"
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        try:
            _child(args, memory_mb, out_path)
        finally:
            os._exit(99)
    deadline = time.monotonic() + wall_factor * timeout
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        waited, worked = time.monotonic() > deadline, _cpu_seconds(pid) > timeout
        if waited or worked:
            os.kill(pid, signal.SIGKILL)
            _, status, usage = os.wait4(pid, 0)
            return "timeout" if worked else "hang", -9, "", "", usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime
        time.sleep(0.005)
    rss, cpu = usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime
    if cpu > timeout:
        return "timeout", status, "", "", rss, cpu
    if not out_path.exists():
        return "crash", status, "", f"child died (status {status})", rss, cpu
    code_s, place, err = out_path.read_text().split("\n", 2)
    out_path.unlink()
    code = int(code_s)
    found = mutate.problems(code, err)
    if place or "traceback" in found:
        return "traceback", code, err, place or "traceback in stderr", rss, cpu
    if any(p.startswith("exit") for p in found):
        return "bad exit", code, err, found[0], rss, cpu
    if found:
        return "unlocated", code, err, found[0], rss, cpu
    return ("accepted" if code == 0 else "located"), code, err, "", rss, cpu


def _warm(ws: Path, tmp: Path) -> None:
    """Check each shipped file once in the parent, so that every child starts with the
    modules imported (a fork shares them) and pays only for its own input."""
    from gaitflow.cli.main import main as cli
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        for kind, path in mutate.originals(ws):
            if kind == "diagram":
                cli(["validate", str(path)])
            elif kind == "experiment":
                cli(["sweep", str(path), "--dry-run", "--quiet", "--out", str(tmp / "warm")])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=10_000, help="inputs (default 10,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=5.0, help="CPU seconds per input")
    ap.add_argument("--wall-factor", type=float, default=4.0,
                    help="wall-clock limit per input, as a multiple of --timeout (a child that waits)")
    ap.add_argument("--memory-mb", type=int, default=3000, help="RLIMIT_AS of a child")
    ap.add_argument("--run-sample", type=float, default=0.05, help="share of accepted diagrams also run")
    ap.add_argument("--show", type=int, default=3, help="examples to print per broken place")
    ap.add_argument("--keep", type=Path, help="folder to copy each input that breaks the promise into")
    opts = ap.parse_args()
    rng = random.Random(opts.seed)
    counts: collections.Counter = collections.Counter()
    places: dict[str, list] = collections.defaultdict(list)
    peak, slowest, ran, t0 = 0.0, 0.0, 0, time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="gaitflow-fuzz-") as tmp_s:
        tmp = Path(tmp_s)
        ws = mutate.workspace(tmp)
        _warm(ws, tmp)
        for i in range(opts.n):
            args, path, data = mutate.mutant(rng, ws, i % 4)
            outcome, code, err, place, rss, cpu = run_one(args, opts.timeout, opts.memory_mb, tmp, opts.wall_factor)
            peak, slowest = max(peak, rss), max(slowest, cpu)
            counts[outcome] += 1
            if place or outcome in ("timeout", "hang"):
                places[place or outcome].append((args, data[:300], err[-600:]))
                if opts.keep:
                    opts.keep.mkdir(parents=True, exist_ok=True)
                    (opts.keep / f"{i}_{outcome.replace(' ', '_')}_{path.parent.name}_{path.name}").write_bytes(data)
            if outcome == "accepted" and args[0] == "validate" and rng.random() < opts.run_sample:
                ran += 1
                run_args = ["run", args[1], "--duration", "0.05", "--no-plots", "--quiet", "--out", str(tmp / "run")]
                r_outcome, r_code, r_err, r_place, r_rss, r_cpu = run_one(run_args, 4 * opts.timeout, opts.memory_mb,
                                                                          tmp, opts.wall_factor)
                peak = max(peak, r_rss)
                if r_outcome not in ("accepted",) and r_code != 1:
                    counts["validated, then run broke"] += 1
                    places[f"run: {r_place or r_outcome}"].append((run_args, data[:300], r_err[-600:]))
            if (i + 1) % 500 == 0:
                print(f"... {i + 1} inputs, {time.perf_counter() - t0:.0f} s: {dict(counts)}", file=sys.stderr)
    broken = {k: v for k, v in places.items() if k}
    print(f"inputs:                       {opts.n}  (seed {opts.seed}, {time.perf_counter() - t0:.0f} s)")
    print(f"clean errors with location:   {counts['located']}")
    print(f"errors without location:      {counts['unlocated']}")
    print(f"accepted:                     {counts['accepted']}  ({ran} of them also run 0.05 s)")
    print(f"tracebacks:                   {counts['traceback'] + counts['crash']}")
    print(f"other exits (not 0 or 2):     {counts['bad exit']}")
    print(f"{f'timeouts (> {opts.timeout:g} s CPU):':<30}{counts['timeout']}")
    print(f"{f'hangs (> {opts.wall_factor * opts.timeout:g} s wall):':<30}{counts['hang']}")
    print(f"slowest input:                {slowest:.2f} s CPU")
    print(f"validated, then run broke:    {counts['validated, then run broke']}")
    print(f"peak RSS of a child:          {peak:.0f} MB")
    for place, cases in sorted(broken.items(), key=lambda kv: -len(kv[1])):
        print(f"\n{len(cases)} x {place}")
        for args, data, err in cases[:opts.show]:
            print(f"   {' '.join(args[:2])}\n   input: {data[:200]!r}\n   stderr: {err[-300:]!r}")
    bad = counts["traceback"] + counts["crash"] + counts["unlocated"] + counts["timeout"] + counts["hang"] \
        + counts["bad exit"] \
        + counts["validated, then run broke"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
