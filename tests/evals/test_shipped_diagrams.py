"""Smoke test: every diagram shipped under diagrams/ validates, compiles and runs a little.

Found by walking the folder, so a diagram added later is tested without a change here.
diagrams/creatures/ and diagrams/experiments/ hold other kinds of files and are skipped;
a file is a diagram when its top level has a ``blocks:`` key. A subsystem file (one
that declares external inputs under ``ports:``) cannot run alone: it is read and
checked, and runs through the diagrams that use it.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import load_diagram, read_spec
from gaitflow.diagrams.model.yamlio import MDict, load_file
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.metrics import check_metrics
from gaitflow.solvers.simulate import check_solver, simulate

DIAGRAMS = shipped.ROOT
SKIP = ("creatures", "experiments")
SMOKE_DURATION = 0.5   # seconds of simulated time


def shipped() -> list[Path]:
    out = []
    for path in sorted(DIAGRAMS.rglob("*.yaml")):
        rel = path.relative_to(DIAGRAMS)
        if rel.parts[0] in SKIP:
            continue
        data = load_file(path)
        if isinstance(data, MDict) and "blocks" in data:
            out.append(path)
    return out


def _is_subsystem(path: Path) -> bool:
    ports = read_spec(path).get("ports") or {}
    return bool(ports.get("inputs"))


SHIPPED = shipped()


def test_the_teaching_diagrams_are_found():
    names = {p.relative_to(DIAGRAMS).as_posix() for p in SHIPPED}
    assert {"teaching/second_order.yaml", "teaching/multirate.yaml"} <= names
    assert not any(n.split("/")[0] in SKIP for n in names)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.relative_to(DIAGRAMS).as_posix() for p in SHIPPED])
def test_shipped_diagram_runs(path):
    if _is_subsystem(path):
        spec = read_spec(path)
        assert spec["blocks"], f"{path}: a subsystem without blocks"
        return
    diagram = load_diagram(path)
    check_metrics(diagram)
    system = CompiledSystem(diagram)
    check_solver(diagram, None, system)
    duration = min(diagram.settings.duration, SMOKE_DURATION)
    result = simulate(diagram, duration=duration, system=system, progress=False)
    assert result.status == "ok", result.message
    assert result.t[-1] == pytest.approx(duration, abs=diagram.settings.step * diagram.settings.log_every)
    for name, values in result.signals.items():
        assert len(values) == len(result.t), name
