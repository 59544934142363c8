"""Experiments at scale: parameter sweeps and swap-in comparisons of one base diagram.

An *experiment file* (YAML, located errors like diagrams) names a base diagram, the
axes to sweep, named variants that swap blocks or parameters, the seeds and the
metrics to collect (:mod:`.experiment`). :func:`run_sweep` runs every point -- in
worker processes on this machine, on a Dask cluster, or in this process -- each run
in a child process that a watchdog can stop (:mod:`.worker`), and writes one table
with a row per run as runs finish (:mod:`.table`).

    from gaitflow.sweeps import load_experiment, run_sweep, read_table
    exp = load_experiment("diagrams/experiments/slip_map.yaml")
    report = run_sweep(exp, "runs/slip_map", workers=2)
    table = read_table("runs/slip_map")
"""
from __future__ import annotations

_EXPORTS = {"Experiment": "experiment", "Run": "experiment", "load_experiment": "experiment",
            "run_sweep": "run", "SweepReport": "run", "SweepTable": "table", "read_table": "table"}


def __getattr__(name: str):   # imported when used: ``gaitflow --help`` stays quick
    if name in _EXPORTS:
        import importlib
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Experiment", "Run", "load_experiment", "run_sweep", "SweepReport", "SweepTable", "read_table"]
