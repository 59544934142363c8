"""gaitflow linearize and gaitflow analyze (issue 13): what they print and write."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gaitflow.cli.main import main


def test_linearize_prints_and_writes_the_model(tmp_path, capsys):
    rc = main(["linearize", "second_order", "--input", "setpoint.y", "--output", "position.y", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    assert "A =" in out and "velocity" in out and "poles:" in out
    model = json.loads((tmp_path / "linearization.json").read_text())
    assert model["states"] == ["velocity", "position"]
    poles = sorted(complex(*p).imag for p in model["poles"])
    assert poles[1] == pytest.approx(3.14 * math.sqrt(1 - 0.707 ** 2), abs=1e-6)
    with np.load(tmp_path / "linearization.npz") as npz:
        np.testing.assert_allclose(npz["A"], model["A"])


def test_linearize_at_a_time_of_a_sampled_loop_gives_a_discrete_model(tmp_path, capsys):
    rc = main(["linearize", "multirate", "--input", "setpoint.y", "--output", "position.y", "--at", "1.0",
               "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    model = json.loads((tmp_path / "linearization.json").read_text())
    assert model["dt"] and model["operating_point"]["t"] == pytest.approx(1.0, abs=model["dt"])


def test_analyze_writes_margins_and_pictures(tmp_path, capsys):
    control = pytest.importorskip("control")
    rc = main(["analyze", "pid_mass_spring_damper", "--loop", "pid.u_m", "--input", "setpoint.y",
               "--output", "plant.y", "--gain", "pid.Kp", "--range", "1:20", "--points", "12", "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    summary = json.loads((tmp_path / "analysis.json").read_text())
    s = control.tf("s")
    _, pm, _, wgc = control.margin((8 + 4 / s + 1.5 * s / (1 + s / 50)) / (s**2 + 0.5 * s + 2))
    assert summary["loop"]["phase_margin_deg"] == pytest.approx(pm, abs=1e-3)
    assert summary["loop"]["gain_crossover_rad_s"] == pytest.approx(wgc, abs=1e-3)
    assert summary["step_response"]["overshoot_pct"] > 0
    for name in ("bode", "nyquist", "pzmap", "rlocus", "step"):
        assert (tmp_path / f"{name}.png").stat().st_size > 5000 and (tmp_path / f"{name}.svg").exists()


@pytest.mark.parametrize("argv, words", [
    (["analyze", "second_order", "--plots", "bode"], "give --loop"),
    (["analyze", "second_order", "--loop", "kp.u", "--gain", "kp.k"], "--gain needs --range"),
    (["analyze", "second_order", "--loop", "kp.u", "--plots", "bodee"], "unknown plot 'bodee'"),
    (["linearize", "second_order", "--output", "position.y"], "at least one --input"),
    (["linearize", "second_order", "--input", "setpoint.y", "--output", "nope.y"], "no block named 'nope'"),
])
def test_bad_requests_are_command_line_errors(argv, words, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("<command line>: error: ") and words in err, err
