"""A run that diverges says so (issue 13): status, the block, the state and the time, and
a non-zero exit, instead of "ok" with an absurd overshoot."""
from __future__ import annotations

import math

import pytest

from gaitflow.cli.main import main
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import simulate


@pytest.mark.parametrize("solver", ["rk4", "RK45"])
def test_an_unstable_loop_is_reported_when_it_passes_the_limit(solver):
    """Negative damping u = -0.2 at w = 3.14: the envelope grows as exp(0.628 t), so the
    state passes 1e6 near t = ln(1e6)/0.628 = 22 s (the amplitude starts near 1)."""
    d = load_diagram("second_order", ["u=-0.2"])
    d.settings = d.settings.replace(diverge_limit=1e6)
    r = simulate(d, duration=60.0, solver=solver)
    assert r.status == "diverged"
    assert "beyond simulation.diverge_limit = 1e+06" in r.message and "block '" in r.message
    t_stop = float(r.t[-1])
    growth = 0.2 * 3.14
    assert math.log(1e6) / growth - 3.0 < t_stop < math.log(1e6) / growth + 3.0


def test_euler_with_too_large_a_step_is_flagged_and_the_command_exits_1(tmp_path, capsys):
    """u = 0.01, w = 100 at h = 1 ms: explicit Euler multiplies the oscillation by
    |1 + h lambda| = sqrt((1 - 0.001)^2 + 0.1^2) = 1.004 a step: past 1e10 after ~6 s."""
    rc = main(["run", "second_order", "--solver", "euler", "--set", "u=0.01", "--set", "w=100", "--duration", "20",
               "--out", str(tmp_path / "r"), "--no-plots", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "diverges" in err and "t = " in err


def test_a_stable_run_is_not_flagged():
    r = simulate(load_diagram("second_order"))
    assert r.status == "ok"
