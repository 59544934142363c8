"""What a run recorded, read back for pictures: signals, summary and the flattened diagram.

A run folder (written whole by ``Result.save``, solvers/output.py) holds ``run.json`` (its commit record), ``signals.npz`` (``t`` and one array per
logged ``block.port``, time first), ``summary.json`` and ``diagram.yaml``. This module
reads the three files and nothing else; it never imports the executor. The creature
and the ground come from the parameters the diagram recorded (the ``creature`` of the
``gait`` block, the ``terrain`` and ``friction`` of the ``terrain`` block) and are
rebuilt with the same functions the blocks use (``gaitflow.blocks`` is below viz).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gaitflow.blocks.framework.errors import GaitflowError

#: Where a signal may be found, first match wins: a pursuit's planner replaces the
#: motion command; other diagrams may name their blocks differently.
ALIASES = {
    "v_d": ("command.v_d", "planner.v_d"),
    "yaw_d": ("command.yaw_d", "planner.yaw_d"),
    "speed_d": ("command.speed", "planner.speed"),
}


@dataclass
class Recording:
    """One saved run: ``t`` (k,), ``signals`` {"block.port": (k, ...)}, ``summary``, ``diagram``."""

    path: Path
    t: np.ndarray
    signals: dict[str, np.ndarray]
    summary: dict
    diagram: dict = field(default_factory=dict)

    # ---- signals ----------------------------------------------------------------
    def has(self, name: str) -> bool:
        return name in self.signals

    def get(self, name: str, default=None):
        """A signal by ``block.port`` or by an alias of ALIASES (None when not logged)."""
        if name in self.signals:
            return self.signals[name]
        for alt in ALIASES.get(name, ()):
            if alt in self.signals:
                return self.signals[alt]
        return default

    def require(self, *names: str) -> None:
        missing = [n for n in names if self.get(n) is None]
        if missing:
            raise GaitflowError(f"{self.path}: the run did not log {', '.join(missing)}",
                                hint="add them to the diagram's log: list and run it again")

    def at(self, name: str, time: float):
        """The sample of a signal at or just before ``time`` (zero-order hold)."""
        return self.get(name)[self.index(time)]

    def index(self, time: float) -> int:
        return int(np.clip(np.searchsorted(self.t, time, side="right") - 1, 0, len(self.t) - 1))

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def name(self) -> str:
        return str(self.summary.get("diagram") or self.diagram.get("name") or self.path.name)

    # ---- the diagram's parameters -----------------------------------------------------
    def blocks_of_type(self, type_name: str) -> list[str]:
        """Blocks of a type, by its registered name or a former one (an older run's file)."""
        from gaitflow.blocks.framework.registry import ALIASES, load_builtin
        load_builtin()
        want = ALIASES.get(type_name, type_name)
        return [n for n, b in (self.diagram.get("blocks") or {}).items()
                if ALIASES.get(b.get("type"), b.get("type")) == want]

    def block_params(self, name: str) -> dict:
        return dict(((self.diagram.get("blocks") or {}).get(name) or {}).get("params") or {})

    def _param_of_type(self, type_name: str, param: str, default=None):
        for name in self.blocks_of_type(type_name):
            p = self.block_params(name)
            if param in p:
                return p[param]
        return default

    @cached_property
    def creature(self):
        """The animal (blocks.creature.Creature), or None for a diagram without one."""
        from gaitflow.blocks.locomotion.creature import parse_creature
        data = (self._param_of_type("gait.GaitController", "creature")
                or self._param_of_type("kinematics.LegKinematics", "creature")
                or (self.diagram.get("params") or {}).get("creature"))
        return parse_creature(data) if data else None

    @cached_property
    def creature_dict(self) -> dict:
        data = (self._param_of_type("gait.GaitController", "creature")
                or self._param_of_type("kinematics.LegKinematics", "creature")
                or (self.diagram.get("params") or {}).get("creature"))
        return dict(data or {})

    @cached_property
    def terrain_spec(self) -> dict:
        return dict(self._param_of_type("ground.Terrain", "terrain")
                    or (self.diagram.get("params") or {}).get("terrain") or {"kind": "flat"})

    @cached_property
    def friction_spec(self) -> dict:
        return dict(self._param_of_type("ground.Terrain", "friction")
                    or (self.diagram.get("params") or {}).get("friction") or {"kind": "uniform", "mu": 0.8})

    @cached_property
    def terrain(self):
        from gaitflow.blocks.locomotion.ground import make_terrain
        return make_terrain(dict(self.terrain_spec))

    @cached_property
    def friction(self):
        from gaitflow.blocks.locomotion.ground import make_friction
        return make_friction(dict(self.friction_spec))

    @cached_property
    def ball_radius(self) -> float:
        return float(self._param_of_type("world.Ball", "radius", 0.06))

    @cached_property
    def leg_names(self) -> tuple[str, ...]:
        if self.creature is not None:
            return self.creature.leg_names
        contact = self.get("gait.contact")
        n = contact.shape[1] if contact is not None and contact.ndim == 2 else 0
        return tuple(f"leg{i + 1}" for i in range(n))

    @property
    def metrics(self) -> dict:
        return dict(self.summary.get("metrics") or {})


def load_recording(run_dir: str | Path, committed: bool = True) -> Recording:
    """Read a run folder; a missing or unreadable file is a GaitflowError naming it.

    A folder without the commit record of solvers/output.py (what a killed run leaves)
    is refused; ``committed=False`` is for the folder a run is still writing."""
    from gaitflow.solvers.output import check_committed
    run_dir = Path(run_dir)
    sig = run_dir / "signals.npz"
    if not run_dir.is_dir() or not sig.exists():
        raise GaitflowError(f"{run_dir}: no signals.npz here", hint="give the folder a run wrote (gaitflow run ... --out DIR)")
    if committed:
        check_committed(run_dir)
    try:
        with np.load(sig) as data:
            arrays = {k: data[k] for k in data.files}
    except Exception as exc:   # a truncated or foreign file
        raise GaitflowError(f"{sig}: cannot read: {exc}") from None
    if "t" not in arrays:
        raise GaitflowError(f"{sig}: no time array 't'")
    summary: dict[str, Any] = {}
    diagram: dict[str, Any] = {}
    try:
        if (run_dir / "summary.json").exists():
            summary = json.loads((run_dir / "summary.json").read_text())
        if (run_dir / "diagram.yaml").exists():
            diagram = yaml.safe_load((run_dir / "diagram.yaml").read_text()) or {}
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise GaitflowError(f"{run_dir}: cannot read: {exc}") from None
    if not isinstance(summary, dict) or not isinstance(diagram, dict):
        raise GaitflowError(f"{run_dir}: summary.json or diagram.yaml is not a mapping")
    return Recording(run_dir, arrays.pop("t"), arrays, summary, diagram)
