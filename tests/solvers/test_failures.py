"""Failures are located exactly (issue 12, item 6): the first step of a NaN, logged or not;
an adaptive solver that gives up names the state that blew up and is a run failure; long
quoted values in messages are shortened."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gaitflow.blocks.framework.errors import GaitflowError, Loc, shorten
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import CHECK_EVERY, simulate


def write(tmp_path, text: str):
    path = tmp_path / "d.yaml"
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("t_bad", [0.011, 0.064, 0.3, 0.129])
def test_an_unlogged_nan_is_reported_at_its_first_step(tmp_path, t_bad):
    """log(t_bad - t) is -inf at t = t_bad exactly; the output feeds no state and is not
    logged, so only the every-CHECK_EVERY-steps check sees it (up to 63 steps late)."""
    path = write(tmp_path, f"""
        blocks:
          r: {{type: sources.Ramp, params: {{height: -1.0, duration: 1.0, offset: {t_bad}}}}}
          f: {{type: math.Function, params: {{expr: "log(u)"}}}}
          c: {{type: sources.Constant, params: {{k: 1.0}}}}
          i: {{type: continuous.Integrator}}
        connections: [r.y -> f.u, c.y -> i.u]
        log: [i.y]
        simulation: {{duration: 1.0, step: 0.001}}
    """)
    r = simulate(load_diagram(path))
    assert CHECK_EVERY > 1 and r.status == "failed"
    assert r.message == (f"block 'f', t = {t_bad:g} s: output 'y' became NaN or infinite "
                         "(check its inputs and parameters)")


BLOW_UP = """
    name: blowup
    blocks:
      i: {type: continuous.Integrator, params: {y_start: 1.0}}
      sq: {type: math.Function, params: {expr: "u**2"}}
    connections: [i.y -> sq.u, sq.y -> i.u]
    log: [i.y]
    simulation: {duration: 2.0, step: 0.01, solver: RK45}
"""


def test_an_adaptive_solver_that_gives_up_names_the_state_and_keeps_the_run(tmp_path):
    """x' = x^2, x(0) = 1: x = 1/(1 - t) blows up at t = 1."""
    r = simulate(load_diagram(write(tmp_path, BLOW_UP)))
    assert r.status == "failed"
    assert r.message.startswith("block 'i', t = 1 s: RK45 failed: ") and "state 0 of 'i' reached" in r.message
    assert 0.98 <= r.t[-1] <= 1.0 and len(r["i.y"]) == len(r.t)
    k = r.t < 0.95   # what was computed is kept, and it is right
    np.testing.assert_allclose(r["i.y"][k], 1.0 / (1.0 - r.t[k]), rtol=1e-3)


def test_the_blow_up_is_a_run_failure_with_its_files(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "gaitflow", "run", str(write(tmp_path, BLOW_UP)), "--out", str(out),
                        "--no-plots"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "error: block 'i', t = 1 s: RK45 failed" in p.stderr
    with np.load(out / "signals.npz") as data:
        assert 0.98 <= data["t"][-1] <= 1.0


def test_long_quoted_values_are_shortened_in_messages():
    expr = "1+" * 50_000 + "1"
    e = GaitflowError(f"cannot evaluate {expr!r}", Loc("d.yaml", 3, 7), hint=f"in {expr!r}")
    text = e.format()
    assert len(text) < 700 and f"... ({len(expr)} chars)" in text
    assert text.startswith("d.yaml:3:7: error: cannot evaluate '1+1+")
    assert shorten("unknown metric 'speed'") == "unknown metric 'speed'"   # short values stay whole
    assert len(shorten("x" * 100_000)) < 2100                              # and so does an unquoted flood


def test_an_unknown_metric_names_the_file(tmp_path):
    from gaitflow.solvers.metrics import check_metrics
    path = write(tmp_path, """
        blocks:
          c: {type: sources.Constant, params: {k: 1.0}}
        log: [c.y]
        metrics: [speeed]
    """)
    with pytest.raises(GaitflowError) as err:
        check_metrics(load_diagram(path))
    assert err.value.format().startswith(f"{path}") and "unknown metric 'speeed'" in err.value.format()
