"""Small recorded runs for the viz tests: a few seconds each, simulated once per session."""
from __future__ import annotations

import os

import pytest

os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

#: name: (diagram, duration [s], diagram parameter overrides)
RUNS = {
    "dog_trot": ("dog_trot", 2.0, {}),
    # the bump moved close to the start, so that a short run climbs it
    "dog_bump": ("dog_bump", 3.0, {"terrain": {"kind": "bump", "height": 0.12, "width": 1.2, "center_x": 1.2}}),
    "dog_pursuit": ("dog_pursuit", 2.5, {}),
    "hexapod_tripod": ("hexapod_tripod", 2.0, {}),
    "spider_walk": ("spider_walk", 1.5, {}),
}


@pytest.fixture(scope="session")
def run_dirs(tmp_path_factory):
    """{name: folder} of saved runs (signals.npz, summary.json, diagram.yaml)."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    root = tmp_path_factory.mktemp("runs")
    out = {}
    for name, (diagram, duration, overrides) in RUNS.items():
        result = simulate(load_diagram(diagram, overrides, duration), progress=False)
        assert result.status == "ok", result.message
        out[name] = result.save(root / name)
    return out
