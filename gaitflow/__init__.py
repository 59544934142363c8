"""gaitflow: block diagrams for legged locomotion (Kokkevis, Metaxas & Badler 1995).

The Python API, a line each (for scripts and notebooks)::

    import gaitflow as gf
    d = gf.load("second_order", w=4.0)              # a file or a shipped name; parameters by name
    r = gf.simulate(d, duration=5.0)                # a Result: r["position.y"], r.t, r.metrics
    r.plot(["position.y", "setpoint.y"])            # a figure; r.plot_xy("position.y", "velocity.y")
    lin = gf.linearize(d, ["setpoint.y"], ["position.y"])   # A, B, C, D, poles(), to_control()
    gf.margins(gf.loop_transfer(gf.load("pid_mass_spring_damper"), "pid.u_m"))

Names are imported when first used, so ``gaitflow --help`` stays quick.
"""
from __future__ import annotations

__version__ = "0.1.0"

_EXPORTS = {
    "Result": "gaitflow.solvers.simulate", "Run": "gaitflow.viz.results",
    "linearize": "gaitflow.solvers.linearize", "loop_transfer": "gaitflow.solvers.linearize",
    "root_locus": "gaitflow.solvers.linearize",
    "StateSpace": "gaitflow.solvers.lti", "margins": "gaitflow.solvers.lti", "as_block": "gaitflow.solvers.lti",
    "DiagramBuilder": "gaitflow.diagrams.model.diagram",
    "load_diagram": "gaitflow.diagrams.model.loader", "load_diagram_text": "gaitflow.diagrams.model.loader",
}


def load(file: str, *overrides: str, duration: float | None = None, **params):
    """A diagram from a file or a shipped name, with parameters changed: ``w=4.0`` (a diagram
    parameter) or ``"kp.k=2"`` (``block.param=value`` strings)."""
    from gaitflow.diagrams.model.loader import load_diagram
    changes = list(overrides) + [f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in params.items()]
    return load_diagram(file, changes, duration)


def simulate(diagram, **kw):
    """Run a diagram (``gaitflow.solvers.simulate.simulate``); the Result it gives can
    draw itself: ``.plot([...])``, ``.plot_xy(x, y)``."""
    from gaitflow.solvers.simulate import simulate as run
    from gaitflow.viz.results import Run
    return Run.of(run(diagram, **kw))


def __getattr__(name: str):
    if name in _EXPORTS:
        import importlib
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'gaitflow' has no attribute {name!r}")


__all__ = ["load", "simulate", *_EXPORTS]
