"""Sweeps: the experiment file, the table, faults and resume, and a real Dask cluster.

Runs use the teaching loop (diagrams/teaching/second_order.yaml, ~0.1 s a run) and, once,
a one-second dog; the Dask tests start a LocalCluster of worker processes on 127.0.0.1
and close it when they are done.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from gaitflow.blocks.framework.errors import DiagramError
from gaitflow.sweeps import load_experiment, read_table, run_sweep
from gaitflow.sweeps import table as table_mod
from gaitflow.sweeps.experiment import EXPERIMENTS

ROOT = Path(__file__).resolve().parents[2]
SECOND_ORDER = ROOT / "diagrams" / "teaching" / "second_order.yaml"
METRIC_COLUMNS = ["overshoot", "settle", "peak"]
DETERMINISTIC = ["point_id", "variant", "u", "w", "seed", *METRIC_COLUMNS, "status", "failure"]


def write(tmp_path: Path, text: str, name: str = "exp.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def gains(tmp_path: Path, u=(0.3, 0.5, 0.707, 1.0), w_num=5, duration=3.0, extra="", name="exp.yaml") -> Path:
    """A u x w sweep of the teaching loop."""
    return write(tmp_path, textwrap.dedent(f"""
        name: gains
        base: {SECOND_ORDER}
        duration: {duration}
        axes:
          u: {list(u)}
          w: {{range: [2.0, 5.0], num: {w_num}}}
        metrics:
          - {{overshoot: step_response.overshoot_pct}}
          - {{settle: step_response.settling_time_s}}
          - {{peak: step_response.peak_time_s}}
        timeout_s: 60
    """) + textwrap.dedent(extra), name)


def project(rows, cols=DETERMINISTIC) -> list[tuple]:
    return [tuple(r.get(c) for c in cols) for r in rows]


# ---- the experiment file ------------------------------------------------------------------
def test_points_are_numbered_variant_major_then_axes_then_seeds(tmp_path):
    path = write(tmp_path, f"""
        base: {SECOND_ORDER}
        set: {{kp.k: "${{w}}**2 * ${{gain}}"}}
        axes:
          gain: [1, 2]
          w: {{range: [1.0, 2.0], step: 0.5}}
        variants:
          plain: {{}}
          stiff: {{set: {{kd.k: 9.0}}}}
        seeds: {{count: 2, start: 5}}
        metrics: [step_response.overshoot_pct]
    """)
    exp = load_experiment(path)
    runs = exp.runs()
    assert len(runs) == 2 * 2 * 3 * 2
    assert [r.point_id for r in runs] == list(range(24))
    assert [a.values for a in exp.axes] == [[1, 2], [1.0, 1.5, 2.0]]
    # gain and w are used in an expression, so neither is applied by its own name
    assert not any(a.applied for a in exp.axes)
    r = runs[0]
    assert (r.variant, r.values, r.seed) == ("plain", {"gain": 1, "w": 1.0}, 5)
    assert runs[1].seed == 6 and runs[2].values == {"gain": 1, "w": 1.5}
    last = runs[-1]
    assert (last.variant, last.values, last.seed) == ("stiff", {"gain": 2, "w": 2.0}, 6)
    assert last.task["overrides"] == {"kp.k": 8.0, "kd.k": 9.0}
    assert len({r.key for r in runs}) == 24   # every run its own key
    assert load_experiment(path).runs()[7].key == runs[7].key   # and the same key next time


def test_ranges_zip_and_seeded_random_axes(tmp_path):
    base = f"base: {SECOND_ORDER}\nmetrics: [step_response.overshoot_pct]\n"
    exp = load_experiment(write(tmp_path, base + """
        axes:
          u: {range: [0.1, 10.0], num: 3, scale: log}
          w: {uniform: [1.0, 5.0], samples: 3}
        combine: zip
    """.replace("\n        ", "\n")))
    assert exp.axes[0].values == [0.1, 1.0, 10.0]
    w = exp.axes[1].values
    assert len(w) == 3 and all(1.0 <= v <= 5.0 for v in w) and len(set(w)) == 3
    assert [r.values for r in exp.runs()] == [{"u": u, "w": x} for u, x in zip([0.1, 1.0, 10.0], w)]
    # each random axis has its own stream: another axis beside it leaves its samples as they were
    again = load_experiment(write(tmp_path, base + """
        axes:
          u: {uniform: [0.1, 1.0], samples: 7}
          w: {uniform: [1.0, 5.0], samples: 3}
    """.replace("\n        ", "\n"), "b.yaml"))
    assert again.axes[1].values == w
    other = load_experiment(write(tmp_path, base + """
        sample_seed: 1
        axes:
          w: {uniform: [1.0, 5.0], samples: 3}
    """.replace("\n        ", "\n"), "c.yaml"))
    assert other.axes[0].values != w


def test_variants_and_cases_swap_blocks_and_bases(tmp_path):
    path = write(tmp_path, f"""
        base: {SECOND_ORDER}
        duration: 2.0
        axes:
          plant:
            cases:
              fast: {{set: {{w: 6.0}}}}
              slow: {{set: {{w: 1.0}}, duration: 4.0}}
        variants:
          ideal: {{}}
          undamped:
            blocks:
              kd: {{type: continuous.Integrator}}   # a block of another type: replaced whole
        metrics: [{{overshoot: step_response.overshoot_pct}}]
    """)
    exp = load_experiment(path)
    runs = exp.runs()
    assert [(r.variant, r.values["plant"]) for r in runs] == [("ideal", "fast"), ("ideal", "slow"),
                                                              ("undamped", "fast"), ("undamped", "slow")]
    assert runs[1].task["duration"] == 4.0 and runs[0].task["duration"] == 2.0
    assert runs[2].task["spec"]["blocks"]["kd"]["type"] == "continuous.Integrator"
    report = run_sweep(exp, tmp_path / "out", backend="inline", progress=False)
    by = {(r["variant"], r["plant"]): r for r in report.rows}
    assert all(r["status"] == "ok" for r in report.rows)
    # the integrator in place of the damping gain feeds back position, not velocity: no damping
    assert by[("undamped", "fast")]["overshoot"] > 50 > 5 > by[("ideal", "fast")]["overshoot"]


def test_a_swapped_block_may_use_the_diagrams_own_parameters(tmp_path):
    """Geometric against camera vision: ${terrain} in the swapped block is the diagram's
    parameter (left to the loader), ${seed} would be the sweep's."""
    from gaitflow.sweeps.worker import build_diagram
    path = write(tmp_path, """
        base: dog_pursuit
        variants:
          geometric: {}
          camera: {blocks: {vision: {type: vision.CameraVision, params: {terrain: "${terrain}", target_radius: 0.1}}}}
        metrics: [fell]
    """)
    exp = load_experiment(path)   # builds both
    built = [build_diagram(r.task).blocks["vision"].type_name for r in exp.runs()]
    assert built == ["vision.GeometricVision", "vision.CameraVision"]


BAD = {   # name: (experiment text after the base line, (line, col) of the error, words)
    "unknown_key": ("metrics: [x]\naxse: {}\n", (3, 1), "unknown key 'axse'"),
    "range_without_num": ("metrics: [x]\naxes:\n  u: {range: [0.1, 1.0]}\n", (4, 14), "needs num: "),
    "unknown_name": ("metrics: [x]\nset:\n  kp.k: \"${uu}\"\naxes:\n  u: [1, 2]\n", (4, 9), "unknown name ${uu}"),
    "zip_lengths": ("metrics: [x]\naxes:\n  u: [1, 2]\n  w: [1, 2, 3]\ncombine: zip\n", (6, 10), "one length"),
    "random_without_samples": ("metrics: [x]\naxes:\n  u: {uniform: [0, 1]}\n", (4, 16), "samples"),
    "bad_block_param": ("metrics: [x]\naxes:\n  kp.kk: [1, 2]\n", (4, 3), "unknown parameter 'kk'"),
    "bad_block_name": ("metrics: [x]\nset: {kq.k: 2}\n", (3, 7), "no block named 'kq'"),
    "bad_variant_block": ("metrics: [x]\nvariants:\n  a: {}\n  b:\n    blocks:\n      kp: {type: math.Gian}\n",
                          (7, 18), "unknown block type 'math.Gian'"),
    "plot_metric": ("metrics: [x]\nplots:\n  - {heatmap: y, x: u, y: w}\n", (4, 15), "not a metric"),
    "two_bases": ("metrics: [x]\nvariants:\n  a: {base: second_order}\naxes:\n  g:\n    cases:\n"
                  "      c: {base: multirate}\n", (8, 17), "a run has one base"),
    "no_metrics": ("axes: {u: [1]}\n", (1, 1), "needs metrics"),
    "bad_seeds": ("metrics: [x]\nseeds: [1, 1]\n", (3, 8), "given twice"),
}


@pytest.mark.parametrize("name", BAD)
def test_a_bad_experiment_is_reported_where_it_is_wrong(tmp_path, name):
    body, (line, col), words = BAD[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"base: {SECOND_ORDER}\n{body}")
    with pytest.raises(DiagramError) as info:
        load_experiment(path)
    text = info.value.format()
    assert text.startswith(f"{path}:{line}:{col}: error: "), text
    assert words in text


@pytest.mark.slow
def test_the_shipped_experiments_are_valid():
    sizes = {}
    for path in sorted(EXPERIMENTS.glob("*.yaml")):
        exp = load_experiment(path)   # builds each variant and the axes' extremes
        sizes[path.stem] = len(exp.runs())
        assert exp.plots, path
    assert {"slip_map", "lp_modes", "controller_gains"} <= set(sizes)
    slip = load_experiment("slip_map")
    mu, speed = (a.values for a in slip.axes)
    assert (mu[0], mu[-1], speed[0], speed[-1]) == (0.05, 1.0, 0.3, 3.0)
    assert slip.runs()[0].task["overrides"]["terrain"]["angle_deg"] == 10.0
    lp = load_experiment("lp_modes")
    assert [v.name for v in lp.variants] == ["friction", "paper"] and lp.axes[0].values == ["rough", "icy"]


# ---- running: inline, the process pool, faults, resume --------------------------------------
@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The 20-point gains sweep run in this process: the table every backend must give."""
    tmp = tmp_path_factory.mktemp("reference")
    exp = load_experiment(gains(tmp))
    return run_sweep(exp, tmp / "out", backend="inline", progress=False)


@pytest.mark.slow
def test_the_table_has_a_row_per_run_sorted_and_typed(reference, tmp_path):
    assert reference.counts == {"ok": 20} and reference.executed == 20
    table = read_table(reference.out_dir)
    assert table.path.name == "results.parquet"
    assert table.columns == ["point_id", "variant", "u", "w", "seed", *METRIC_COLUMNS, "status", "failure",
                             "message", "attempts", "wall_time_s", "worker", "run_key"]
    assert [r["point_id"] for r in table.rows] == list(range(20))
    row = table.rows[2 * 5 + 2]   # u = 0.707, w = 3.5: the design point's 4.33 % overshoot
    assert (row["u"], row["w"]) == (0.707, 3.5)
    assert row["overshoot"] == pytest.approx(4.33, abs=0.02)
    assert isinstance(row["seed"], int) and isinstance(row["wall_time_s"], float) and row["attempts"] == 1
    manifest = json.loads((reference.out_dir / "sweep.json").read_text())
    assert manifest["status"] == "complete" and manifest["rows"] == 20
    assert [a["name"] for a in manifest["axes"]] == ["u", "w"]
    # same seeds, same metrics: run to run
    again = run_sweep(load_experiment(gains(tmp_path)), tmp_path / "again", backend="inline", progress=False)
    assert project(again.rows) == project(table.rows)


@pytest.mark.slow
def test_csv_where_there_is_no_pyarrow(reference, tmp_path, monkeypatch):
    full = {(r["u"], r["w"]): r for r in read_table(reference.out_dir).rows}
    monkeypatch.setattr(table_mod, "have_pyarrow", lambda: False)
    exp = load_experiment(gains(tmp_path, u=(0.5, 0.707), w_num=2))
    report = run_sweep(exp, tmp_path / "csv", backend="inline", progress=False)
    assert report.table_path.name == "results.csv"
    table = read_table(tmp_path / "csv")
    for row in table.rows:   # types and values come back from the CSV as they went in
        ref = full[(row["u"], row["w"])]
        assert project([row], DETERMINISTIC[2:]) == project([ref], DETERMINISTIC[2:])
        assert isinstance(row["attempts"], int) and row["message"] == ""


@pytest.mark.slow
def test_process_pool_gives_the_same_table_and_survives_faults(reference, tmp_path):
    """A run that raises, one that hangs past its time limit, one whose worker dies:
    each is written as failed, retried once, and the rest go on. One more dies on
    every attempt and stays failed."""
    exp = load_experiment(gains(tmp_path))
    hung_pids = []

    def watch(row, backend):
        if row["point_id"] == 5 and row["failure"] == "timeout":
            hung_pids.append(int(row["worker"].rsplit(":", 1)[1]))

    report = run_sweep(exp, tmp_path / "out", backend="processes", workers=2, timeout=2.0, progress=False, inject_faults={2: "raise", 5: "hang", 7: "die", 9: "die!"}, on_row=watch)
    rows = {r["point_id"]: r for r in report.rows}
    assert sorted(rows) == list(range(20))
    assert report.executed == 20 + 4
    for pid, words in [(2, "RuntimeError: injected fault"), (5, "timed out after 2 s"), (7, "died (killed by SIGKILL)")]:
        assert rows[pid]["status"] == "ok" and rows[pid]["attempts"] == 2, rows[pid]
        assert words in rows[pid]["message"]
    assert rows[9]["status"] == "failed" and rows[9]["failure"] == "worker_died" and rows[9]["attempts"] == 2
    assert rows[9]["overshoot"] is None
    # the hung run was really stopped: its process is gone
    assert hung_pids and not _alive(hung_pids[0])
    # the journal has every attempt; the table the last one of each run
    journal = [json.loads(line) for line in (tmp_path / "out" / "runs.jsonl").read_text().splitlines()]
    assert len(journal) == 24
    ok = [r for r in report.rows if r["point_id"] != 9]
    assert project(ok) == project([r for r in reference.rows if r["point_id"] != 9])


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:   # a zombie is not running
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.slow
def test_an_interrupted_sweep_keeps_its_rows_and_resume_skips_them(reference, tmp_path):
    path = gains(tmp_path)
    out = tmp_path / "out"

    def stop_after_three(row, backend):
        if row["point_id"] == 2:
            raise KeyboardInterrupt

    first = run_sweep(load_experiment(path), out, backend="inline", progress=False,
                      on_row=stop_after_three)
    assert first.interrupted and len(first.rows) == 3
    assert len(read_table(out)) == 3 and json.loads((out / "sweep.json").read_text())["status"] == "interrupted"
    with open(out / "runs.jsonl", "a") as fh:   # a line cut short by a kill
        fh.write('{"point_id": 3, "run_k')
    with pytest.raises(Exception, match="already holds sweep results"):
        run_sweep(load_experiment(path), out, backend="inline", progress=False)
    # the experiment gains a metric: recorded runs get it from the journal, without running again
    path.write_text(path.read_text().replace("metrics:\n", "metrics:\n  - {final: step_response.final_value}\n"))
    second = run_sweep(load_experiment(path), out, backend="inline", resume=True, progress=False)
    assert (second.skipped, second.executed) == (3, 17)
    table = read_table(out)
    assert project(table.rows) == project(reference.rows)
    assert all(0.8 < r["final"] < 1.1 for r in table.rows)   # the first three too: from the journal
    third = run_sweep(load_experiment(path), out, backend="inline", resume=True, progress=False)
    assert (third.skipped, third.executed) == (20, 0)


@pytest.mark.slow
def test_a_dog_sweep_collects_locomotion_metrics(tmp_path):
    path = write(tmp_path, f"""
        base: {ROOT / 'diagrams' / 'dog_walk.yaml'}
        duration: 2.5   # the locomotion figures start at 2 s
        variants:
          friction_lp: {{}}
          paper_lp: {{blocks: {{lp: {{type: forces.ForceDistributor, params: {{mode: paper, period: 0.005}}}}}}}}
        metrics: [fell, jams, min_feet_down, {{residual: lp_residual.mean}}, {{no_such: lp_residual.median}}]
    """)
    report = run_sweep(load_experiment(path), tmp_path / "out", backend="inline", progress=False)
    assert [r["variant"] for r in report.rows] == ["friction_lp", "paper_lp"]
    friction, paper = report.rows
    assert friction["status"] == "ok" and friction["fell"] is False and isinstance(friction["min_feet_down"], int)
    # the paper's program lets the dog fall within seconds (README, "The force distributor");
    # a fall stops the run, and its figures are still collected
    assert (paper["status"], paper["fell"]) in {("ok", False), ("stopped", True)}
    assert friction["residual"] > 0 and friction["no_such"] is None and paper["no_such"] is None
    assert any("no_such" in w and "exp.yaml:6:" in w for w in report.warnings), report.warnings


# ---- a real Dask cluster ------------------------------------------------------------------------
try:
    import distributed
except ImportError:   # pragma: no cover - the test extra installs it
    distributed = None
needs_dask = pytest.mark.skipif(distributed is None, reason="needs dask[distributed] (pip install -e '.[test]')")


@pytest.fixture
def cluster(request):
    """A LocalCluster of two one-thread worker processes on loopback, closed after the test;
    ``allowed_failures`` is the scheduler's (0: a task whose worker dies is reported at once)."""
    import logging

    import dask
    allowed = getattr(request, "param", 3)
    with dask.config.set({"distributed.scheduler.allowed-failures": allowed}):
        c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                     dashboard_address=None, silence_logs=logging.CRITICAL)
    client = distributed.Client(c)
    try:
        yield c, client
    finally:
        client.close()
        c.close()


@needs_dask
@pytest.mark.slow
def test_a_sweep_on_a_dask_cluster_gives_the_in_process_table(reference, tmp_path, cluster):
    c, client = cluster
    assert c.scheduler_address.startswith("tcp://127.0.0.1:")
    report = run_sweep(load_experiment(gains(tmp_path)), tmp_path / "out", scheduler=c.scheduler_address,
                       progress=False)
    assert report.backend == "dask" and report.workers == 2 and report.counts == {"ok": 20}
    assert project(read_table(tmp_path / "out").rows) == project(reference.rows)
    workers = {r["worker"].rsplit("/", 1)[0] for r in report.rows}
    assert workers <= set(client.scheduler_info()["workers"]) and len(workers) == 2


@needs_dask
@pytest.mark.slow
def test_a_large_sweep_goes_to_dask_in_batches_and_a_batch_that_fails_is_run_again(tmp_path, cluster):
    """80 points on 2 workers: 5 points a Dask task. Point 7 raises on its first attempt and
    point 12 kills its worker: each retried alone, the table the in-process one."""
    c, client = cluster
    exp = load_experiment(gains(tmp_path, u=(0.3, 0.5, 0.707, 1.0), w_num=20, duration=1.0))
    keys: list[str] = []
    reference = run_sweep(exp, tmp_path / "inline", backend="inline", progress=False)

    def watch(row, engine):
        keys.extend(k for k in engine._tasks if k not in keys)

    report = run_sweep(exp, tmp_path / "out", scheduler=c.scheduler_address, progress=False, on_row=watch,
                       inject_faults={7: "raise", 12: "die"})
    assert report.counts == {"ok": 80}
    rows = {r["point_id"]: r for r in report.rows}
    assert rows[7]["attempts"] == 2 and "injected fault" in rows[7]["message"]
    assert rows[12]["attempts"] == 2 and "died" in rows[12]["message"]
    assert project(report.rows, DETERMINISTIC[:-2]) == project(reference.rows, DETERMINISTIC[:-2])
    batched = [k for k in keys if re.match(r"gaitflow-run-\d+\+4-", k)]
    assert len(batched) >= 10, keys   # most tasks hold 5 points


@needs_dask
@pytest.mark.parametrize("cluster", [0], indirect=True)
@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_no_point(reference, tmp_path, cluster):
    """Point 4 hangs on its first attempt; the worker running it is killed (SIGKILL)
    while the sweep goes on. The scheduler reports the task lost, the sweep writes it
    failed and runs it again, and every point has its row."""
    c, client = cluster
    killed: list[str] = []

    def killer():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for addr, keys in client.processing().items():
                if any(str(k).startswith("gaitflow-run-4-") for k in keys):
                    pid = client.run(os.getpid, workers=[addr])[addr]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(addr)
                    return
            time.sleep(0.05)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    report = run_sweep(load_experiment(gains(tmp_path)), tmp_path / "out", scheduler=c.scheduler_address,
                       timeout=60, progress=False, inject_faults={4: "hang"})
    thread.join(5)
    assert killed, "the worker running point 4 was not found"
    rows = {r["point_id"]: r for r in report.rows}
    assert sorted(rows) == list(range(20))
    assert all(r["status"] == "ok" for r in report.rows), [r["message"] for r in report.rows if r["status"] != "ok"]
    assert rows[4]["attempts"] == 2 and "worker died" in rows[4]["message"]
    assert project(report.rows) == project(reference.rows)


# ---- the command line and the plots ----------------------------------------------------------
def gaitflow(*args, timeout=240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gaitflow", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


LOCATED = re.compile(r"^(?P<file>[^:\n]+):(?P<line>\d+):(?P<col>\d+): error: ")


@pytest.mark.slow
def test_command_line_sweep_and_plots(tmp_path):
    path = gains(tmp_path, u=(0.5, 0.707), w_num=3, extra="""
        plots:
          - {heatmap: overshoot, x: w, y: u, file: heat.png}
    """)
    out = tmp_path / "out"
    done = gaitflow("sweep", path, "--out", out, "--workers", "2", "--quiet")
    assert done.returncode == 0, done.stderr
    assert (out / "results.parquet").exists() and (out / "plots" / "heat.png").stat().st_size > 5000
    assert len(read_table(out)) == 6
    again = gaitflow("sweep", path, "--out", out)
    assert again.returncode == 2 and "--resume" in again.stderr and "Traceback" not in again.stderr
    resumed = gaitflow("sweep", path, "--out", out, "--resume", "--backend", "inline")
    assert resumed.returncode == 0 and "0 run now, 6 found done" in resumed.stdout
    line = gaitflow("sweep-plot", out, "--line", "settle", "--x", "w", "--by", "u", "--out", tmp_path / "l.png")
    assert line.returncode == 0 and (tmp_path / "l.png").stat().st_size > 5000
    bad_axis = gaitflow("sweep-plot", out, "--heatmap", "settle", "--x", "w", "--y", "nope")
    assert bad_axis.returncode == 2 and "not an axis" in bad_axis.stderr and "Traceback" not in bad_axis.stderr
    dry = gaitflow("sweep", "slip_map", "--dry-run")
    assert dry.returncode == 0 and "90 runs" in dry.stdout
    path.write_text(path.read_text().replace("num: 3", "num: three"))
    bad = gaitflow("sweep", path, "--out", tmp_path / "bad")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    m = LOCATED.match(bad.stderr)
    assert m and m["file"] == str(path) and int(m["line"]) == 6, bad.stderr


@pytest.mark.slow
def test_plots_pool_seeds_and_count_booleans_as_fractions(tmp_path):
    from gaitflow.sweeps.table import SweepTable
    from gaitflow.viz.sweep_plots import plot_heatmap, plot_line, plot_variants
    rows, pid = [], 0
    for variant in ("a", "b"):
        for mu in (0.1, 0.5):
            for speed in (1.0, 2.0, 3.0):
                for seed in range(4):
                    fell = (seed < 3) if (mu == 0.1 and speed == 3.0) else False
                    status = "failed" if (variant == "b" and seed == 0) else "ok"
                    rows.append({"point_id": pid, "variant": variant, "mu": mu, "speed": speed, "seed": seed,
                                 "fell": fell, "slip": mu * speed + seed, "status": status})
                    pid += 1
    manifest = {"experiment": "t", "axes": [{"name": "mu", "values": [0.1, 0.5]},
                                            {"name": "speed", "values": [1.0, 2.0, 3.0]}],
                "variants": ["a", "b"], "metrics": {"fell": "fell", "slip": "slip"},
                "column_kinds": {"fell": "bool", "slip": "float"}}
    table = SweepTable(rows, manifest)
    stats = table.aggregate("fell", ["variant", "mu", "speed"])
    assert stats[("a", 0.1, 3.0)].mean == 0.75 and stats[("a", 0.1, 1.0)].mean == 0.0
    assert stats[("b", 0.1, 3.0)].n == 3 and stats[("b", 0.1, 3.0)].n_failed == 1
    assert stats[("b", 0.1, 3.0)].mean == pytest.approx(2 / 3)
    slip = table.aggregate("slip", ["speed"])[(2.0,)]
    assert (slip.min, slip.max) == (pytest.approx(0.2), pytest.approx(4.0))
    for path in (plot_heatmap(table, "fell", "speed", "mu", tmp_path / "h.png"),
                 plot_line(table, "slip", "speed", tmp_path / "l.png", by="mu"),
                 plot_variants(table, ["fell", "slip"], tmp_path / "v.png", by="mu")):
        assert path.stat().st_size > 5000


# ---- the table is the one-at-a-time runs', bit for bit ---------------------------------------------
def one_at_a_time(task: dict) -> dict:
    """A point as ``gaitflow run`` would run it: load, simulate with the whole log, summary."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    from gaitflow.sweeps.worker import lookup_metric
    summary = simulate(load_diagram(task["diagram"], task["overrides"], task["duration"]), seed=task["seed"],
                       progress=False).summary()
    return {alias: lookup_metric(summary, path)[1] for alias, path in task["metrics"].items()}


@pytest.mark.slow
def test_a_dog_sweep_table_equals_the_runs_one_at_a_time(tmp_path):
    path = write(tmp_path, f"""
        base: {ROOT / 'diagrams' / 'dog_walk.yaml'}
        duration: 2.5
        set:
          friction: {{kind: uniform, mu: "${{mu}}"}}
          command.speed: [[0.0, "${{speed}}"]]
        axes:
          mu: [0.1, 0.8]
          speed: [0.5, 1.1]
        metrics: [fell, jams, slip_fraction, mean_speed, min_body_clearance_m, heading_error_rms_deg,
                  {{residual: lp_residual.mean}}, {{duty: duty_factor.fl}}, {{lift: lift_order}}]
    """)
    exp = load_experiment(path)
    report = run_sweep(exp, tmp_path / "out", backend="processes", workers=2, progress=False)
    assert report.counts == {"ok": 4}
    for run, row in zip(exp.runs(), report.rows):
        expected = one_at_a_time(run.task)
        assert {k: row[k] for k in expected} == expected   # floats compared exactly
    # the points differ, by more than round-off: at mu 0.1 the friction cones bind (at 0.3 they did not)
    speeds = sorted(r["mean_speed"] for r in report.rows)
    assert min(b - a for a, b in zip(speeds, speeds[1:])) > 1e-5


def test_a_run_logs_only_what_its_metrics_read_and_its_metrics_are_the_whole_runs(monkeypatch):
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    from gaitflow.sweeps import worker
    monkeypatch.setattr(worker, "_READS", {})
    task = {"diagram": str(SECOND_ORDER), "spec": None, "overrides": {"u": 0.4}, "duration": 3.0, "seed": 0,
            "metrics": {"overshoot": "step_response.overshoot_pct"}, "sweep": "t"}
    whole = simulate(load_diagram(SECOND_ORDER, {"u": 0.4}, 3.0), seed=0, progress=False)
    first = worker.simulate_for_metrics(worker.build_diagram(task), task)
    assert set(first.signals) == set(whole.signals) and first.metrics == whole.metrics
    (reads,) = worker._READS.values()
    assert reads and reads < set(whole.signals)   # a signal the step-response metric does not read
    second = worker.simulate_for_metrics(worker.build_diagram(task), task)
    assert set(second.signals) == reads and second.metrics == whole.metrics
    # a run whose metrics ask for a signal the first did not read is run again, whole
    key = next(iter(worker._READS))
    worker._READS[key] = frozenset(list(reads)[:-1])
    third = worker.simulate_for_metrics(worker.build_diagram(task), task)
    assert set(third.signals) == set(whole.signals) and third.metrics == whole.metrics
    assert worker._READS[key] >= reads
