"""What validates also runs (issue 12, item 4): ``gaitflow validate`` makes every check
``gaitflow run`` makes before its first step, so a diagram it passes runs, and one that
would stop at start-up is refused by validate with the same located error."""
from __future__ import annotations

import re

import pytest

from gaitflow.cli.main import main
from gaitflow.diagrams import shipped

LOCATED = re.compile(r"^[^\n]+:\d+:\d+: error: [^:\d]+")
SECOND_ORDER = shipped.find("second_order", "diagram").read_text()
DOG_WALK = shipped.find("dog_walk", "diagram")


def validate_then_run(path, capsys, tmp_path) -> tuple[int, int, str]:
    code_validate = main(["validate", str(path)])
    out = capsys.readouterr()
    code_run = main(["run", str(path), "--duration", "0.05", "--no-plots", "--quiet", "--out", str(tmp_path / "run")])
    run_out = capsys.readouterr()
    return code_validate, code_run, out.out + out.err + run_out.err


@pytest.mark.parametrize("name", shipped.names("diagram"))
def test_every_shipped_diagram_validates_and_runs(name, capsys, tmp_path):
    code_validate, code_run, text = validate_then_run(shipped.find(name, "diagram"), capsys, tmp_path)
    assert (code_validate, code_run) == (0, 0), text
    assert (tmp_path / "run" / "summary.json").exists()


MUTATIONS = {   # each validates; before issue 12 some stopped in the run
    "adaptive_tolerances": ("solver: rk4", "solver: RK45, rtol: 1.0e-8, atol: 1.0e-10"),
    "log_every": ("seed: 0", "seed: 7, log_every: 10"),
    "no_metrics": ("metrics:\n  - step_response: {signal: position.y, target: 1.0}\n", ""),
    "large_seed": ("seed: 0", "seed: 9223372036854775807"),
}


@pytest.mark.parametrize("name", MUTATIONS)
def test_mutated_diagrams_that_validate_run(name, capsys, tmp_path):
    old, new = MUTATIONS[name]
    assert old in SECOND_ORDER
    path = tmp_path / "d.yaml"
    path.write_text(SECOND_ORDER.replace(old, new))
    assert validate_then_run(path, capsys, tmp_path)[:2] == (0, 0)


def test_dog_walk_without_an_optional_wire_validates_and_runs(capsys, tmp_path):
    path = DOG_WALK.parent / "_test_no_fcmd.yaml"   # beside the original: its creature path is relative
    path.write_text(DOG_WALK.read_text().replace("  - lp.f_cmd -> gait.f_cmd\n", ""))
    try:
        assert validate_then_run(path, capsys, tmp_path)[:2] == (0, 0)
    finally:
        path.unlink()


REFUSED = {   # each used to validate and then crash or hang in the run; now validate refuses it
    "rtol_zero": ("solver: rk4", "solver: RK45, rtol: 0"),
    "negative_seed": ("seed: 0", "seed: -1"),
    "nan_step": ("step: 1.0e-3", "step: .nan"),
    "tiny_step": ("step: 1.0e-3", "step: 1.0e-30"),
    "metric_argument": ("target: 1.0}", "target: 1.0, tagret: 2}"),
    "unknown_metric": ("step_response: {", "step_responce: {"),
    "adaptive_with_sampled_block": ("  kp:       {type: math.Gain, params: {k: \"${w}**2\"}}",
                                    "  kp:       {type: discrete.ZeroOrderHold, params: {period: 0.01}}"),
}


@pytest.mark.parametrize("name", REFUSED)
def test_what_run_would_refuse_validate_refuses_with_the_same_error(name, capsys, tmp_path):
    old, new = REFUSED[name]
    assert old in SECOND_ORDER
    text = SECOND_ORDER.replace(old, new)
    if name == "adaptive_with_sampled_block":
        text = text.replace("solver: rk4", "solver: RK45")
    path = tmp_path / "d.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    validate_err = capsys.readouterr().err
    assert LOCATED.match(validate_err) and "Traceback" not in validate_err
    assert main(["run", str(path), "--duration", "0.05", "--no-plots", "--quiet", "--out", str(tmp_path / "r")]) == 2
    run_err = capsys.readouterr().err   # the same place (the run's --duration may change the figures)
    assert LOCATED.match(run_err).group(0) == LOCATED.match(validate_err).group(0)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("assignment", ["u=\x00", "u=!custom 1", "u=!!python/object:os.system", "=1", "kp.=2"])
def test_set_values_that_cannot_be_read_are_command_line_errors(assignment, capsys):
    """Before: a traceback (ReaderError, ConstructorError) for the first three."""
    assert main(["validate", str(shipped.find("second_order", "diagram")), "--set", assignment]) == 2
    err = capsys.readouterr().err
    assert re.match(r"<command line>(:\d+:\d+)?: error: ", err) and "Traceback" not in err
