"""Where output goes (issue 12, item 3): a diagram or experiment never chooses a path; a
bad ``--out`` or a failing disk is a clean error; Ctrl-C at start-up is no traceback."""
from __future__ import annotations

import errno
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from gaitflow.cli import main
from gaitflow.solvers.output import COMMIT, output_dir, safe_name

ROOT = Path(__file__).resolve().parents[2]
TINY = """\
name: {name}
blocks:
  c: {{type: sources.Constant, params: {{k: 1.0}}}}
  i: {{type: continuous.Integrator}}
connections: [c.y -> i.u]
log: [i.y]
simulation: {{duration: 0.1, step: 0.01}}
"""


def tiny(folder: Path, name: str) -> Path:
    path = folder / "tiny.yaml"
    path.write_text(TINY.format(name=name))
    return path


@pytest.mark.parametrize("name, folder", [("'/abs/dir'", "abs_dir"), ("'../../x'", "x"), ("''", "unnamed"),
                                          ("'.'", "unnamed"), ("'..'", "unnamed"), ("'a/../../b'", "a_.._.._b")])
def test_a_diagram_name_is_a_folder_under_runs(tmp_path, monkeypatch, name, folder):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    assert main(["run", str(tiny(tmp_path, name)), "--no-plots", "--quiet"]) == 0
    made = [p for p in tmp_path.rglob(COMMIT)]
    assert made == [work / "runs" / folder / COMMIT]   # nothing outside runs/, nothing in runs/ itself
    assert not (Path("/abs/dir") / COMMIT).exists()


def test_safe_name_is_one_plain_component():
    for text in ["/etc", "../..", "", ".", "a\0b", "x" * 1000, "..hidden", "plots/../../evil.png", None]:
        s = safe_name(text)
        assert s and s not in (".", "..") and "/" not in s and "\0" not in s and not s.startswith(".")
        assert len(s) <= 100
    assert safe_name("heat map.png") == "heat_map.png"
    assert output_dir(None, "../../up", "sweeps") == Path("runs/sweeps/up")


def test_an_experiment_plot_file_stays_in_plots(tmp_path):
    from gaitflow.sweeps.table import ResultStore
    from gaitflow.viz.sweep_plots import plot_experiment
    out = tmp_path / "sweep" / "s"
    cols = ["point_id", "variant", "a", "seed", "m", "status", "failure", "message", "attempts", "wall_time_s",
            "worker", "run_key"]
    plots = [{"kind": "line", "metrics": ["m"], "x": "a", "file": "../../../escaped.png"}]
    store = ResultStore(out, cols, "csv", {"experiment": "s", "axes": [{"name": "a", "kind": "values", "values": [0.0, 1.0, 2.0]}], "metrics": {"m": "m"},
                                           "variants": ["base"], "plots": plots, "columns": cols}, False)
    store.open()
    for i in range(3):
        store.add({"point_id": i, "variant": "base", "a": float(i), "seed": 0, "m": i * 2.0, "status": "ok",
                   "failure": "", "message": "", "attempts": 1, "wall_time_s": 0.1, "worker": "w", "run_key": str(i)})
    store.close(status="complete")
    written = plot_experiment(out)
    assert written == [out / "plots" / "escaped.png"] and written[0].is_file()
    assert not list(tmp_path.rglob("escaped.png"))[1:]


@pytest.fixture
def diagram(tmp_path):
    return tiny(tmp_path, "t")


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("kind", ["file", "dev_null", "loop", "under_file", "nul"])
def test_a_bad_out_is_a_command_line_error(tmp_path, diagram, capsys, kind):
    (tmp_path / "afile").write_text("mine")
    os.symlink(tmp_path / "loop", tmp_path / "loop")
    out = {"file": tmp_path / "afile", "dev_null": "/dev/null", "loop": tmp_path / "loop",
           "under_file": tmp_path / "afile" / "sub", "nul": "a\0b"}[kind]
    assert main(["run", str(diagram), "--out", str(out)]) == 2
    assert _err(capsys).startswith("<command line>: error: --out")
    assert (tmp_path / "afile").read_text() == "mine"


def test_a_folder_that_is_not_a_run_folder_is_not_replaced(tmp_path, diagram, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    assert main(["run", str(diagram), "--out", str(mine)]) == 2
    assert "not a run folder" in _err(capsys)
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_a_read_only_folder_is_a_command_line_error(tmp_path, diagram, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["run", str(diagram), "--out", str(ro / "run")]) == 2
        assert "not writable" in _err(capsys)
    finally:
        ro.chmod(0o700)


def test_a_full_disk_is_a_clean_error_and_leaves_nothing(tmp_path, diagram, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", str(diagram), "--out", str(out), "--no-plots", "--quiet"]) == 0
    before = (out / "signals.npz").read_bytes()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez_compressed", full)
    assert main(["run", str(diagram), "--out", str(out), "--no-plots", "--quiet", "--set", "c.k=2"]) == 2
    err = _err(capsys)
    assert err.startswith("<command line>: error: cannot write") and "No space left on device" in err
    assert (out / "signals.npz").read_bytes() == before                # the previous run, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "tiny.yaml"]   # no temporary folder


def test_render_refuses_a_folder_without_its_commit_record(tmp_path, diagram, capsys):
    out = tmp_path / "run"
    assert main(["run", str(diagram), "--out", str(out), "--no-plots", "--quiet"]) == 0
    (out / COMMIT).unlink()
    assert main(["render", str(out), "--plots"]) == 2
    assert "not a complete run folder" in _err(capsys)


PROJECT_FRAME = re.compile(r'File "' + re.escape(str(ROOT)) + r'/(gaitflow|blocks|diagrams|solvers|sweeps|viz)/')


def test_ctrl_c_during_start_up_gives_no_traceback_from_the_project(tmp_path):
    """SIGINT at 30 moments of the first 0.15 s: Python's own start-up (site, finding the
    package) is before any project code; from the project's first line on, no traceback."""
    seen = []
    for i in range(30):
        p = subprocess.Popen([sys.executable, "-m", "gaitflow", "validate", "second_order"], cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(0.15 * i / 30)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        if PROJECT_FRAME.search(err):
            seen.append(err)
    assert not seen, seen[0]


def test_an_interrupt_in_a_callback_python_cannot_raise_from_is_delivered_again():
    """Ctrl-C landing in a weakref's callback (the import system's module locks have one)
    is printed by Python as 'Exception ignored' and dropped: note_interrupts delivers it
    again just after, so the run still stops, without a traceback (the start-up test above
    met this once, in a full run)."""
    code = textwrap.dedent("""
        import time, weakref
        from gaitflow.solvers.output import note_interrupts
        note_interrupts()
        class A: pass
        a = A()
        def cb(ref):
            raise KeyboardInterrupt
        ref = weakref.ref(a, cb)
        try:
            del a
            time.sleep(20)
            print("not interrupted")
        except KeyboardInterrupt:
            print("interrupted")
    """)
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "interrupted" and time.monotonic() - t0 < 10
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr, done.stderr
