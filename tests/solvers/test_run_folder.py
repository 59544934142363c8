"""A run folder is whole or absent (issue 12, item 5): ``gaitflow run`` killed at random
moments of its write phase leaves the previous complete run, the new complete run, or no
folder -- never a mix -- and the next run leaves no temporary file behind."""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from gaitflow.solvers.output import RunFolder, check_committed, clean_stale

DIAGRAM = """\
name: kill
params: {{k: {k}}}
blocks:
  c: {{type: sources.Constant, params: {{k: "${{k}}"}}}}
  i: {{type: continuous.Integrator}}
connections: [c.y -> i.u]
log: [i.y]
simulation: {{duration: {duration}, step: 0.001}}
"""


def _run(folder: Path, out: Path, k: float, duration: float | None = None) -> subprocess.Popen:
    """A run that says in each of its files which one it is: the slope k of i.y, in the
    signals and the diagram, and a duration of 4 + k/10 s in the summary."""
    path = folder / f"kill_{k:g}.yaml"
    path.write_text(DIAGRAM.format(k=k, duration=duration or 4.0 + k / 10))
    return subprocess.Popen([sys.executable, "-m", "gaitflow", "run", str(path), "--out", str(out), "--quiet"],
                            cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _which_run(out: Path) -> float | None:
    """The k of the complete run in ``out`` (None: no folder); fails on a mix."""
    if not out.exists():
        return None
    files = check_committed(out)
    assert set(files) >= {"signals.npz", "summary.json", "diagram.yaml", "signals.png", "signals.svg"}
    with np.load(out / "signals.npz") as data:
        y, t = data["i.y"], data["t"]
    k = round(float(y[-1] / t[-1]), 6)
    summary = json.loads((out / "summary.json").read_text())
    recorded = yaml.safe_load((out / "diagram.yaml").read_text())
    assert float(recorded["params"]["k"]) == k, "signals and diagram.yaml of two runs"
    assert np.isclose(summary["simulated_s"], 4.0 + k / 10) or k == 5.0, "signals and summary.json of two runs"
    return k


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def test_a_killed_run_leaves_the_old_run_the_new_run_or_nothing(tmp_path):
    out = tmp_path / "runs" / "kill"
    first = _run(tmp_path, out, 1.0)
    assert first.wait(timeout=300) == 0, first.stderr.read()
    assert _which_run(out) == 1.0
    # how long a whole run takes, to spread the kills over its end (the write phase)
    t0 = time.perf_counter()
    p = _run(tmp_path, out, 2.0)
    assert p.wait(timeout=300) == 0
    whole = time.perf_counter() - t0
    assert _which_run(out) == 2.0
    rng = random.Random(12)
    seen = {"previous": 0, "new": 0, "none": 0}
    previous = 2.0
    for i in range(24):
        k = 3.0 if i % 2 == 0 else 1.0
        p = _run(tmp_path, out, k)
        time.sleep(whole * rng.uniform(0.3, 1.05))
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        found = _which_run(out)
        assert found in (previous, k, None), (i, found, previous, k)
        seen["none" if found is None else "new" if found == k else "previous"] += 1
        previous = found
    assert seen["previous"] and seen["new"], seen   # kills before and after the commit
    # the next run starts by deleting what the killed ones left, and leaves nothing itself
    p = _run(tmp_path, out, 5.0, duration=0.1)
    assert p.wait(timeout=300) == 0, p.stderr.read()
    assert _which_run(out) == 5.0
    assert _leftovers(out.parent) == []
    print("kills found:", seen)


def test_an_interrupted_write_leaves_the_previous_folder_and_no_temporary_one(tmp_path):
    out = tmp_path / "run"
    with RunFolder(out) as tmp:
        (tmp / "signals.npz").write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with RunFolder(out) as tmp:
            (tmp / "signals.npz").write_bytes(b"new, half")
            raise KeyboardInterrupt
    assert (out / "signals.npz").read_bytes() == b"old" and check_committed(out) == {"signals.npz": 3}
    assert _leftovers(tmp_path) == []


def test_sigterm_removes_the_temporary_folder(tmp_path):
    out = tmp_path / "runs" / "kill"
    p = _run(tmp_path, out, 1.0, duration=3000.0)   # 3 million steps: still running at 2 s
    time.sleep(2.0)
    p.send_signal(signal.SIGTERM)
    rc, err = p.wait(timeout=120), p.stderr.read()
    assert rc == 130 and "Traceback" not in err, (rc, err)
    assert not out.parent.exists() or _leftovers(out.parent) == []


def test_clean_stale_keeps_what_a_live_writer_is_writing(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".run.tmp-{dead.pid}-abc123").mkdir()
    (tmp_path / f".run.old-{dead.pid}-abc123").mkdir()
    (tmp_path / f".results.csv.{dead.pid}.abcd1234.tmp").write_text("x")
    (tmp_path / f".run.tmp-{os.getpid()}-live12").mkdir()
    (tmp_path / ".mine").write_text("a user's hidden file")
    clean_stale(tmp_path)
    assert _leftovers(tmp_path) == [".mine", f".run.tmp-{os.getpid()}-live12"]
