"""The block model (docs/design.md §1).

A block declares, once, its ports, parameters, state and sample time. It keeps no
simulation state: every method computes from the time, the inputs and the state it
is handed, and the executor owns all of those in a context. So one diagram runs many
times, side by side, with nothing left over from the last run.

Method contract (all optional but ``output``):

* ``output(t, u, x, s) -> tuple``: one value per output port, in declared order.
  ``u`` is the tuple of input values, ``x`` the block's continuous state (a view, or
  None), ``s`` the block's :class:`BlockState` (discrete state, cache, random stream).
* ``derivative(t, u, x, s) -> array``: dx/dt of the continuous state.
* ``update(t, u, x, s) -> dict``: the new discrete state, called at sample hits.
* ``events(t, u, x, s) -> tuple`` and ``on_event(...)``: zero-crossing functions and what
  happens when one crosses zero (``event_names``, ``event_directions``).
* ``emit_output`` / ``emit_derivative``: optional source-code templates the
  compiler inlines instead of calling the method (see solvers.compile).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from gaitflow.blocks.framework.params import Param, ParamSet

Shape = tuple[int, ...]
DTYPES = ("float", "int", "bool")


@dataclass(frozen=True)
class Port:
    """A typed port. ``shape`` entries are ints or names of int parameters; ``None``
    as the whole shape means "inherited": the size comes from what is connected."""

    name: str
    shape: tuple[int | str, ...] | None = ()
    dtype: str = "float"
    unit: str = "1"
    doc: str = ""
    #: An input with a default may be left unwired; it then reads this constant.
    default: object = None

    @property
    def optional(self) -> bool:
        return self.default is not None


@dataclass(frozen=True)
class SampleTime:
    """A discrete sample time: hits at offset + k * period (seconds)."""

    period: float
    offset: float = 0.0


class BlockState:
    """What a block may read during a run besides its inputs: its discrete state
    (``d``, a dict of arrays), a solver cache it made itself (``cache``) and its own
    seeded random stream (``rng``), and ``name``, the block's. Owned by the context, one per block per run.
    ``note(t, text)`` adds a message to the run's event log (summary.json ``events``),
    e.g. a solver that held its last good answer."""

    __slots__ = ("d", "cache", "rng", "name", "_events")

    def __init__(self, d: dict | None, cache: Any, rng: np.random.Generator,
                 name: str = "", events: list | None = None):
        self.d = d
        self.cache = cache
        self.rng = rng
        self.name = name
        self._events = events if events is not None else []

    def note(self, t: float, text: str) -> None:
        self._events.append({"t": float(t), "block": self.name, "message": text})


class Block:
    """Base class of every block. Subclasses set the class attributes and methods."""

    type_name: ClassVar[str] = ""          # dotted registry name, set by @register
    params: ClassVar[tuple[Param, ...]] = ()
    inputs: ClassVar[tuple[Port, ...]] = ()
    outputs: ClassVar[tuple[Port, ...]] = ()
    #: True: every output depends directly on every input. False: none does. A dict
    #: maps output name -> tuple of the input names it depends on directly.
    feedthrough: ClassVar[bool | dict[str, tuple[str, ...]]] = True
    #: True when the outputs depend on the time itself (sources); a block that does not
    #: may run at the rate of its inputs (see solvers.compile, inherited sample times).
    uses_time: ClassVar[bool] = False

    def __init__(self, name: str, p: ParamSet):
        self.name = name
        self.p = p
        self.input_ports, self.output_ports = self.declare_ports()
        self.in_shapes: list[Shape] | None = None
        self.out_shapes: list[Shape] | None = None

    # ---- declarations -------------------------------------------------------------
    def declare_ports(self) -> tuple[tuple[Port, ...], tuple[Port, ...]]:
        """Ports of this instance; override when they depend on parameters."""
        return type(self).inputs, type(self).outputs

    def output_shapes(self, in_shapes: list[Shape]) -> list[Shape | None]:
        """Shapes of inherited outputs from the input shapes (default: broadcast)."""
        if all(port.shape is not None for port in self.output_ports):
            return [self._fixed_shape(port) for port in self.output_ports]
        known = [s for s in in_shapes if s is not None]
        base = tuple(np.broadcast_shapes(*known)) if known else None
        return [self._fixed_shape(port) if port.shape is not None else base
                for port in self.output_ports]

    def _fixed_shape(self, port: Port) -> Shape:
        return tuple(int(self.dim(d)) if isinstance(d, str) else int(d) for d in port.shape)

    def dim(self, name: str) -> int:
        """A named size in a port shape: an int parameter unless the block says otherwise."""
        return self.p[name]

    def port_shape(self, port: Port) -> Shape | None:
        return None if port.shape is None else self._fixed_shape(port)

    def bind_shapes(self, in_shapes: list[Shape], out_shapes: list[Shape]) -> None:
        """Called once by the diagram builder when every size is known."""
        self.in_shapes = list(in_shapes)
        self.out_shapes = list(out_shapes)

    def initial_continuous_state(self) -> np.ndarray | None:
        """Start value of the continuous state (its size is the state's size)."""
        return None

    def position_mask(self) -> np.ndarray | None:
        """Which continuous states are positions (updated second by semi-implicit Euler)."""
        return None

    def initial_discrete_state(self) -> dict[str, Any] | None:
        """The discrete state before the first update: arrays, or plain Python values
        where the block's update works on floats; the executor copies it for each run."""
        return None

    def sample_time(self) -> SampleTime | None:
        """None: evaluated continuously (every integrator stage)."""
        return None

    def make_cache(self) -> Any:
        """A per-run solver cache (e.g. a persistent LP model); not simulation state."""
        return None

    def feeds_through(self, out_index: int) -> tuple[int, ...]:
        """Indices of the inputs that output ``out_index`` depends on directly."""
        ft = self.feedthrough
        if ft is True:
            return tuple(range(len(self.input_ports)))
        if ft is False:
            return ()
        names = [p.name for p in self.input_ports]
        return tuple(names.index(n) for n in ft.get(self.output_ports[out_index].name, ()))

    # ---- behaviour --------------------------------------------------------------
    def output(self, t: float, u: tuple, x, s: BlockState) -> tuple:
        raise NotImplementedError(f"{self.type_name} has no output method")

    derivative = None   # type: ignore[assignment]
    update = None       # type: ignore[assignment]
    #: Zero-crossing events: one name per value that ``events(t, u, x, s)`` returns, and
    #: the direction each one fires on (+1 rising through 0, -1 falling, 0 either).
    #: When one crosses zero the executor locates the crossing within the step and calls
    #: ``on_event(t, u, x, s, k, direction) -> (x_new or None, d_new or None)`` there:
    #: a state reset, a mode switch (see solvers.events).
    event_names: ClassVar[tuple[str, ...]] = ()
    event_directions: ClassVar[tuple[int, ...]] = ()
    events = None       # type: ignore[assignment]
    on_event = None     # type: ignore[assignment]
    emit_output = None  # type: ignore[assignment]
    emit_derivative = None  # type: ignore[assignment]

    @classmethod
    def summary(cls) -> str:
        """The first paragraph of the class's own docstring, its lines joined."""
        first = re.split(r"\n\s*\n", (cls.__doc__ or "").strip(), maxsplit=1)[0]
        return " ".join(line.strip() for line in first.splitlines())

    def __repr__(self) -> str:
        return f"<{self.type_name} {self.name!r}>"
