"""The block model (docs/design.md §1).

A block declares, once, its ports, parameters, state and sample time. It keeps no
simulation state: every method computes from the time, the inputs and the state it
is handed, and the executor owns all of those in a context. So one diagram runs many
times, side by side, with nothing left over from the last run.

Method contract (all optional but ``output``):

* ``output(t, u, x, s) -> tuple``: one value per output port, in declared order.
  ``u`` holds the input values, read by port name (``u.c_dot``) or by position
  (``u[4]``): it is an instance of the block's :attr:`Block.Inputs`, a namedtuple
  whose fields are the input ports. ``x`` is the block's continuous state (a view, or
  None), ``s`` the block's :class:`BlockState` (discrete state, cache, random stream).
* ``derivative(t, u, x, s) -> array``: dx/dt of the continuous state.
* ``update(t, u, x, s) -> dict``: the new discrete state, called at sample hits; its
  keys and shapes are the declared :attr:`Block.discrete_states`.
* ``events(t, u, x, s) -> tuple`` and ``on_event(...)``: zero-crossing functions and what
  happens when one crosses zero (``event_names``, ``event_directions``).
* ``emit_output`` / ``emit_derivative``: optional source-code templates the
  compiler inlines instead of calling the method (see solvers.compile).
* ``fused_step(solver)``: a compiled step of the block's own continuous state, which the
  executor takes instead of the integrator's stages where it gives the same bits.

Values are never changed in place. A block must not mutate an input it is handed,
nor an output after it has returned it: the executor hands the *same object* to every
reader, and holds a sampled block's outputs between its hits, so a reader sees one
object, unchanged, until its source's next hit. Caches rely on it: the rigid body
remembers its feet's wrench for the force and position arrays last given
(``is``, not ``==``), and the force distributor skips re-reading ``mu`` and ``normal``
when it is handed the same read-only arrays again. A block that must change an array
it got copies it first; a block that returns an array it keeps (a cache) returns it
read-only (``setflags(write=False)``), which makes a violation fail loudly.
"""
from __future__ import annotations

import re
from collections import namedtuple
from dataclasses import dataclass
from functools import cache
from typing import Any, ClassVar

import numpy as np

from gaitflow.blocks.framework.params import Param, ParamError, ParamSet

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
class State:
    """A declared discrete state variable: a key of the dict that
    ``initial_discrete_state`` and ``update`` return. ``shape`` entries are ints or
    names of int parameters, as a port's; ``None`` as the whole shape means it is sized
    by the block's signals (taken from the initial value). A diagram may log it as
    ``block.name`` (the value in effect at each logged step, before that step's update)."""

    name: str
    shape: tuple[int | str, ...] | None = ()
    dtype: str = "float"
    unit: str = "1"
    doc: str = ""


_DTYPE_KINDS = {"float": "f", "int": "iu", "bool": "b"}


@cache
def input_tuple(type_name: str, names: tuple[str, ...]) -> type:
    """The namedtuple class of a block's inputs, one field per input port (a name that
    is not a valid field name, e.g. a keyword, is reachable by position only)."""
    cls_name = "".join(part[:1].upper() + part[1:] for part in type_name.replace(".", "_").split("_")) or "Block"
    return namedtuple(f"{cls_name}Inputs", names, rename=True)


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
    #: The keys of the discrete state (``initial_discrete_state``, ``update``).
    discrete_states: ClassVar[tuple[State, ...]] = ()
    #: The discrete states that may be set from outside while it runs (a stepping
    #: session's ``set_input``: sources.External's value, a user's command).
    external_inputs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, p: ParamSet):
        self.name = name
        self.p = p
        self.input_ports, self.output_ports = self.declare_ports()
        self.state_decls: tuple[State, ...] = tuple(self.declare_states())
        self._check_names()
        self.in_shapes: list[Shape] | None = None
        self.out_shapes: list[Shape] | None = None
        self.state_shapes: dict[str, Shape] = {}

    @property
    def Inputs(self) -> type:
        """The namedtuple class the executor hands the inputs in, one field per input
        port (shared by every block of one type and ports; a property, so a block still
        pickles by value)."""
        return input_tuple(self.type_name or type(self).__name__, tuple(p.name for p in self.input_ports))

    # ---- declarations -------------------------------------------------------------
    def declare_ports(self) -> tuple[tuple[Port, ...], tuple[Port, ...]]:
        """Ports of this instance; override when they depend on parameters."""
        return type(self).inputs, type(self).outputs

    def declare_states(self) -> tuple[State, ...]:
        """Discrete states of this instance; override when they depend on parameters."""
        return type(self).discrete_states

    def _check_names(self) -> None:
        ports = {port.name for port in self.input_ports + self.output_ports}
        seen: set[str] = set()
        for st in self.state_decls:
            if st.name in ports:
                raise ParamError(f"{self.type_name}: discrete state {st.name!r} has the name of a port",
                                 "ports and discrete states must have different names")
            if st.name in seen:
                raise ParamError(f"{self.type_name}: discrete state {st.name!r} is declared twice")
            seen.add(st.name)

    def output_shapes(self, in_shapes: list[Shape]) -> list[Shape | None]:
        """Shapes of inherited outputs from the input shapes (default: broadcast)."""
        if all(port.shape is not None for port in self.output_ports):
            return [self._fixed_shape(port) for port in self.output_ports]
        known = [s for s in in_shapes if s is not None]
        base = tuple(np.broadcast_shapes(*known)) if known else None
        return [self._fixed_shape(port) if port.shape is not None else base
                for port in self.output_ports]

    def _fixed_shape(self, port: Port | State) -> Shape:
        return tuple(int(self.dim(d)) if isinstance(d, str) else int(d) for d in port.shape)

    def dim(self, name: str) -> int:
        """A named size in a port shape: an int parameter unless the block says otherwise."""
        return self.p[name]

    def port_shape(self, port: Port) -> Shape | None:
        return None if port.shape is None else self._fixed_shape(port)

    def bind_shapes(self, in_shapes: list[Shape], out_shapes: list[Shape]) -> None:
        """Called once by the diagram builder when every size is known; checks the
        initial discrete state against the declared one."""
        self.in_shapes = list(in_shapes)
        self.out_shapes = list(out_shapes)
        self.state_shapes = self.check_discrete_state(self.initial_discrete_state())

    def check_discrete_state(self, d: dict | None) -> dict[str, Shape]:
        """The shape of each declared state in ``d``; a ParamError unless ``d`` has
        exactly the declared keys, each of its declared shape and dtype."""
        decls = self.state_decls
        if d is None:
            if decls:
                raise ParamError(f"{self.type_name} declares discrete state {', '.join(st.name for st in decls)} "
                                 f"but its initial_discrete_state is None")
            return {}
        if not isinstance(d, dict):
            raise ParamError(f"{self.type_name}: initial_discrete_state must return a dict, got {type(d).__name__}")
        declared = [st.name for st in decls]
        missing = [n for n in declared if n not in d]
        extra = [str(k) for k in d if k not in declared]
        if missing or extra:
            raise ParamError(f"{self.type_name}: initial discrete state does not match the declaration"
                             + (f"; missing {', '.join(missing)}" if missing else "")
                             + (f"; undeclared {', '.join(extra)}" if extra else ""),
                             f"declared: {', '.join(declared) or 'none'} (Block.discrete_states)")
        shapes = {}
        for st in decls:
            value = np.asarray(d[st.name])
            want = tuple(value.shape) if st.shape is None else self._fixed_shape(st)
            if tuple(value.shape) != want:
                raise ParamError(f"{self.type_name}: discrete state {st.name!r} has shape {tuple(value.shape)}, "
                                 f"declared {want}")
            if value.dtype.kind not in _DTYPE_KINDS[st.dtype]:
                raise ParamError(f"{self.type_name}: discrete state {st.name!r} is {value.dtype}, "
                                 f"declared {st.dtype}")
            shapes[st.name] = want
        return shapes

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

    def fused_step(self, solver: str):
        """A fixed step of this block's continuous state made by the block itself, or None
        (the default: the integrator steps the diagram's ``deriv``). ``step(t, x, h, k1, u,
        s) -> x_next``, a fresh array: x advanced over [t, t + h] exactly as the fixed-step
        integrator named ``solver`` (solvers/integrators.py) advances it with this block's
        ``derivative`` as f and its inputs ``u`` held over the step, to the last bit; ``k1``
        is dx/dt at (t, x), from the major step. One compiled call instead of a derivative
        call per stage and the integrator's array arithmetic (body.RigidBody: RK4).
        The executor takes it only where it is all of the step: this is the diagram's one
        block with continuous state, every input of its derivative is held over the step
        (from sampled or constant blocks, or a default), and no block has zero-crossing
        events (solvers.compile.CompiledSystem.own_step)."""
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
