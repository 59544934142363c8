"""The diagram picture, the plots module's old entry point, the player, and the command line."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.viz.graph import DiagramGraph, write_graph

PD = """
params: {kp: 4.0, kd: 2.0}
blocks:
  e: {type: math.Sum, params: {signs: "+-"}}
  p: {type: math.Gain, params: {k: "${kp}"}}
  d: {type: math.Gain, params: {k: "${kd}"}}
  a: {type: math.Sum, params: {signs: "+-"}}
connections: [e.y -> p.u, p.y -> a.u1, d.y -> a.u2]
ports:
  inputs: {ref: e.u1, pos: e.u2, vel: d.u}
  outputs: {acc: a.y}
"""

TOP = """
name: top
blocks:
  ref: {type: sources.Step}
  ctl: {diagram: pd.yaml, params: {kp: 9.0}}
  vel: {type: continuous.Integrator}
  pos: {type: continuous.Integrator, params: {role: position}}
connections: [ref.y -> ctl.ref, pos.y -> ctl.pos, vel.y -> ctl.vel, ctl.acc -> vel.u, vel.y -> pos.u]
simulation: {duration: 1.0, step: 0.01}
"""


def gaitflow(*args, cwd=None, timeout=180):
    return subprocess.run([sys.executable, "-m", "gaitflow", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def test_layout_is_left_to_right_with_feedback_through_the_state():
    g = DiagramGraph.from_diagram(load_diagram("dog_walk")).layout()
    col = g.column
    # Figure 2's forward path: command -> controller -> LP -> ground reaction -> body
    assert col["command"] < col["controller"] < col["lp"] < col["contact"] < col["body"]
    # every feedthrough connection points right; the loops close through the body's state
    for i, (sb, sp, db, _dp) in enumerate(g.connections):
        box = g.blocks[sb]
        if box.feeds_through[box.outputs.index(sp)]:
            assert i not in g.feedback and col[sb] < col[db], (sb, db)
    assert any(g.connections[i][0] == "body" for i in g.feedback)


def test_subsystem_is_grouped_and_ports_are_named(tmp_path):
    (tmp_path / "pd.yaml").write_text(PD)
    (tmp_path / "top.yaml").write_text(TOP)
    diagram = load_diagram(tmp_path / "top.yaml")
    g = DiagramGraph.from_diagram(diagram).layout()
    assert {b.group for b in g.blocks.values()} == {"", "ctl"}
    written = write_graph(diagram, tmp_path / "out", formats=("svg", "png"))
    svg = (tmp_path / "out" / "diagram.svg").read_text()
    for word in ("ctl", "Integrator", "u1", "u2", "ref"):
        assert word in svg
    with Image.open(tmp_path / "out" / "diagram.png") as img:
        assert img.size[0] > img.size[1]               # laid out left to right
    assert len(written) == 2


def test_graph_command(tmp_path):
    r = gaitflow("graph", "dog_pursuit", "--out", tmp_path, "--format", "svg")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "diagram.svg").exists() and not (tmp_path / "diagram.png").exists()
    r = gaitflow("graph", tmp_path / "missing.yaml")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "error" in r.stderr


def test_plot_signals_still_works(run_dirs, tmp_path):
    from gaitflow.viz.plots import plot_signals
    written = plot_signals(run_dirs["dog_trot"], tmp_path)
    assert [p.name for p in written] == ["signals.png", "signals.svg"]


def test_footfall_runs():
    from gaitflow.viz.footfall import runs_of
    assert runs_of(np.array([0, 1, 1, 0, 1], bool)) == [(1, 3), (4, 5)]
    assert runs_of(np.zeros(3, bool)) == []


def test_player_off_screen(run_dirs):
    from gaitflow.blocks.framework.errors import GaitflowError
    from gaitflow.viz.interactive import Player
    from gaitflow.viz.recording import load_recording
    player = Player(load_recording(run_dirs["dog_trot"]), size=(96, 72), fps=10, off_screen=True)
    player.seek(1.0)
    player.step()
    assert player.time == 1.0                          # paused: no motion
    player.toggle()
    player.step()
    assert player.playing and player.time == pytest.approx(1.1)
    player.seek(99.0)
    assert player.time == player.t1
    with pytest.raises(GaitflowError):
        player.show()                                  # no display here
    player.scene.close()


def test_render_command(run_dirs, tmp_path):
    out = tmp_path / "pics"
    r = gaitflow("render", run_dirs["dog_pursuit"], "--out", out, "--plots", "footfall,pursuit",
                 "--plot-format", "png", "--filmstrip", "--filmstrip-frames", "3", "--filmstrip-size", "100x80")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["footfall.png", "pursuit.png"]
    assert (out / "filmstrip.png").exists() and not (out / "video.mp4").exists()
    for bad in (["--plots", "nope"], ["--size", "big"], ["--overlays", "stars"]):
        r = gaitflow("render", run_dirs["dog_trot"], "--out", tmp_path / "bad", *bad)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    r = gaitflow("render", tmp_path)
    assert r.returncode == 2 and "not a run folder" in r.stderr


def test_run_with_video_and_plots(tmp_path):
    r = gaitflow("run", "dog_trot", "--duration", "1.0", "--out", tmp_path / "trot", "--video", "--plots",
                 "--plot-format", "png", "--size", "96x72", "--fps", "10", "--filmstrip-frames", "2",
                 "--filmstrip-size", "96x72", "--quiet")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in (tmp_path / "trot").iterdir()}
    assert {"signals.npz", "signals.png", "video.mp4", "filmstrip.png", "plots"} <= names
    assert (tmp_path / "trot" / "plots" / "footfall.png").exists()


def test_the_filmstrip_takes_view_and_overlays(tmp_path, monkeypatch):
    """--view and --overlays reach the filmstrip (before: its own defaults, whatever was asked)."""
    import gaitflow.viz.video as video
    from gaitflow.cli.main import main
    seen = {}
    real = video.write_filmstrip

    def spy(rec, path, **kw):
        seen.update(kw)
        return real(rec, path, **kw)

    monkeypatch.setattr(video, "write_filmstrip", spy)
    run = tmp_path / "run"
    assert main(["run", "dog_trot", "--duration", "1.5", "--out", str(run), "--no-plots", "--quiet"]) == 0
    assert main(["render", str(run), "--filmstrip", "--view", "front", "--overlays", "forces",
                 "--filmstrip-frames", "2", "--filmstrip-size", "160x120"]) == 0
    assert seen["view"] == "front" and seen["overlays"] == ("forces",)
    seen.clear()
    assert main(["render", str(run), "--filmstrip", "--filmstrip-frames", "2", "--filmstrip-size", "160x120"]) == 0
    assert "view" not in seen and "overlays" not in seen        # the filmstrip's own defaults: side, support + forces
