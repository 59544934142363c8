"""Compile a diagram once into lean Python functions (docs/design.md §1, §8).

The schedule (the diagram's feedthrough-topological order) is turned into the source
of two functions, then compiled:

* ``major(t, X, S, H, oh, uh, R, r)``: every output at a major step (discrete blocks
  only at their sample hits ``oh``, held in ``H`` otherwise), the discrete updates due
  ``uh``, and returns dX/dt at (t, X); when ``r >= 0`` it hands the logged signals to
  ``R`` as one tuple (``SignalLog.add``, solvers/signal_log.py), last: a step that
  raises logs nothing;
* ``deriv(t, X, S, H)``: dX/dt only, evaluating just the continuous-rate blocks that
  feed continuous state; what discrete blocks output is read, held, from ``H``.

Signals are local variables named after their block and port (``kd__y`` is output
``y`` of block ``kd``; see :func:`signal_names`), so the generated code reads like the
diagram (``gaitflow compile FILE`` prints it). A called block gets its inputs as an
instance of its ``Inputs`` namedtuple (read by port name, ``u.c_dot``), made with
``tuple.__new__`` from the tuple of signals: one C call more than a bare tuple.
Blocks that offer a source template (``emit_output``,
``emit_derivative``: gains, sums, integrators, ...) are inlined with their parameters
folded in as constants; the others are called. That is how a chain of simple blocks
costs tens of nanoseconds a block instead of a Python method call each. The text
compiled is made here from fixed templates, never from a diagram's strings.

Solvers see only ``deriv``, the state vector and the sample hits: they know nothing
about blocks. The one exception is a block's own step (``own_step``, Block.fused_step):
where the diagram's one block with state has its inputs held over the step, it may take
the whole step itself, in one compiled call, with the integrator's bits.
"""
from __future__ import annotations

import copy
import keyword
import math
import re
import zlib
from dataclasses import dataclass

import numpy as np

from gaitflow.blocks.framework.block import Block, BlockState, SampleTime
from gaitflow.blocks.framework.errors import GaitflowError, SimulationError
from gaitflow.diagrams.model.diagram import Diagram, Endpoint


class NonFinite(Exception):
    """Raised by the checked variant of ``major`` at the first NaN/inf output."""

    def __init__(self, block: str, port: str, value, time: float | None = None):
        super().__init__(block, port)
        self.block, self.port, self.value, self.time = block, port, value, time


def _finite(v) -> bool:
    """Whether v (a number or an array) holds no NaN or infinity. A small float array is
    summed as Python floats first: a finite sum means every element is finite (a NaN or
    an infinity makes the sum one); only a sum that is not (or overflowed) is looked at
    element by element. 0.8 against 4 us for a 4 x 3 array."""
    if v.__class__ is np.ndarray:
        kind = v.dtype.kind
        if kind in "biu":
            return True
        if kind == "f" and v.size <= 1024 and math.isfinite(sum(v.ravel().tolist())):
            return True
        return bool(np.isfinite(v).all())
    try:
        return math.isfinite(v)
    except TypeError:
        return bool(np.isfinite(v).all())


def _state_vector(dx, n: int) -> np.ndarray:
    """What a derivative returned, as dX/dt's float vector of n (converted, broadcast)."""
    DX = np.empty(n)
    DX[0:n] = dx
    return DX


class _Emitter:
    """What a block's source template may ask for: constants and fresh names."""

    def __init__(self, namespace: dict):
        self.ns = namespace
        self._n = 0

    def const(self, value) -> str:
        if isinstance(value, (bool, np.bool_)):
            return repr(bool(value))
        if isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(float(value)):
            return repr(float(value))
        name = f"_c{self._n}"
        self._n += 1
        self.ns[name] = value
        return name

    def tmp(self) -> str:
        self._n += 1
        return f"_t{self._n}"


@dataclass
class RateGroup:
    """Blocks that run at one rate; ``period_steps == 0`` is the constant group (the
    first step only)."""

    sample: SampleTime
    period_steps: int
    offset_steps: int
    blocks: list[str]


@dataclass
class Context:
    """Everything that changes during a run, owned by the executor, never by blocks."""

    t: float
    x: np.ndarray                 # all continuous states, one vector
    states: list[BlockState]      # per block (schedule order): discrete state, cache, rng
    held: list                    # outputs of discrete blocks between their hits
    events: list                  # messages blocks noted during the run

    def snapshot(self) -> Context:
        """An independent copy: a run resumed from it draws the same random numbers
        (each stream is copied, not shared); solver caches are shared (not state)."""
        import copy
        events = list(self.events)
        return Context(self.t, self.x.copy(),
                       [BlockState(copy.deepcopy(s.d), s.cache, copy.deepcopy(s.rng), s.name, events)
                        for s in self.states],
                       list(self.held), events)


class CompiledSystem:
    """A diagram compiled for a fixed step (rates as whole numbers of steps)."""

    def __init__(self, diagram: Diagram, step: float | None = None):
        self.diagram = diagram
        self.step = float(step if step is not None else diagram.settings.step)
        self.order: list[str] = list(diagram.order)
        self.blocks: list[Block] = [diagram.blocks[n] for n in self.order]
        self.index = {n: i for i, n in enumerate(self.order)}
        self._layout_states()
        self._group_rates()
        self._wire()
        self._generate()

    # ---- layout -----------------------------------------------------------------
    def _layout_states(self) -> None:
        starts, slices, masks, offset = [], [], [], 0
        for blk in self.blocks:
            x0 = blk.initial_continuous_state()
            if x0 is None:
                slices.append(None)
                continue
            if blk.sample_time() is not None:
                raise GaitflowError(f"block {blk.name!r}: a sampled block cannot have continuous state",
                                    self.diagram.specs[blk.name].loc)
            x0 = np.asarray(x0, dtype=float).ravel()
            slices.append((offset, offset + x0.size))
            starts.append(x0)
            mask = blk.position_mask()
            masks.append(np.zeros(x0.size, bool) if mask is None else np.asarray(mask, bool))
            offset += x0.size
        self.n_x = offset
        self.x0 = np.concatenate(starts) if starts else np.zeros(0)
        self.position_mask = np.concatenate(masks) if masks else np.zeros(0, bool)
        self.state_slices = slices

    def _group_rates(self) -> None:
        groups: dict[tuple, RateGroup] = {}
        self.group_of: list[int | None] = []
        h = self.step
        for blk in self.blocks:
            st = blk.sample_time()
            if st is None:
                self.group_of.append(None)
                continue
            per, off = st.period / h, st.offset / h
            if abs(per - round(per)) > 1e-6 * max(per, 1) or round(per) < 1 or abs(off - round(off)) > 1e-6 * max(off, 1):
                raise GaitflowError(
                    f"block {blk.name!r}: sample period {st.period:g} s (offset {st.offset:g} s) is not a "
                    f"whole number of steps of {h:g} s", self.diagram.specs[blk.name].loc,
                    hint="make the period a multiple of simulation.step")
            key = (int(round(per)), int(round(off)))
            if key not in groups:
                groups[key] = RateGroup(st, key[0], key[1], [])
            groups[key].blocks.append(blk.name)
            self.group_of.append(list(groups).index(key))
        self.groups = list(groups.values())

    def _inherit_rates(self) -> None:
        """Simulink's inherited sample time. A block without state that does not read the
        time only changes when its inputs do: if they all come from one rate (or from
        constants) it runs at that rate's hits and is held between; a block with no
        such inputs at all is a constant, evaluated once at the start. Results are the
        same as evaluating it at every integrator stage, without the cost."""
        const = None
        for i, blk in enumerate(self.blocks):        # schedule order: sources come first
            if (self.group_of[i] is not None or self.state_slices[i] is not None or blk.uses_time
                    or blk.update is not None or not blk.output_ports):
                continue
            rates = {self.group_of[self.index[s.block]] for s in self.sources_of[i]}
            if None in rates:
                continue
            rates.discard(const)
            if len(rates) > 1:
                continue
            if not rates:
                if const is None:
                    const = len(self.groups)
                    self.groups.append(RateGroup(SampleTime(math.inf), 0, 0, []))
                rates = {const}
            g = rates.pop()
            self.group_of[i] = g
            self.groups[g].blocks.append(blk.name)

    def _wire(self) -> None:
        d = self.diagram
        signal = signal_names(self.blocks)
        self.var = {}
        for i, blk in enumerate(self.blocks):
            for j, port in enumerate(blk.output_ports):
                self.var[Endpoint(blk.name, port.name)] = signal[(i, j)]
        self.inputs_of: list[list[str]] = []
        self.sources_of: list[list[Endpoint]] = []
        by_dst = {c.dst: c.src for c in d.connections}
        self.defaults: dict[str, object] = {}
        for i, blk in enumerate(self.blocks):
            srcs, names = [], []
            for port in blk.input_ports:
                src = by_dst.get(Endpoint(blk.name, port.name))
                if src is None:   # an optional input left unwired reads its default
                    name = signal[(i, port.name)]
                    value = np.asarray(port.default)
                    self.defaults[name] = float(value) if value.shape == () and port.dtype == "float" else value
                    names.append(name)
                else:
                    srcs.append(src)
                    names.append(self.var[src])
            self.sources_of.append(srcs)
            self.inputs_of.append(names)
        self._inherit_rates()
        # a sampled block's outputs between its hits: one slot of H, what its output returned
        self.held_slot: dict[int, int] = {}
        for i, blk in enumerate(self.blocks):
            if self.group_of[i] is not None and blk.output_ports:
                self.held_slot[i] = len(self.held_slot)
        # what is logged: (name, endpoint, shape); an endpoint names an output or a
        # declared discrete state; log_exprs holds its expression in the generated code
        self.log_points: list[tuple[str, Endpoint, tuple]] = []
        self.log_dtypes = []
        self.log_exprs: list[str] = []
        dtypes = {"float": float, "int": np.int64, "bool": bool}
        logged = [(str(ep), ep) for ep in d.log] + [   # a Recorder logs its input as name.u
            (f"{blk.name}.u", self.sources_of[i][0]) for i, blk in enumerate(self.blocks)
            if getattr(blk, "records", False) and self.sources_of[i]]
        for name, ep in logged:
            blk = d.blocks[ep.block]
            port = [p for p in blk.output_ports if p.name == ep.port]
            if port:
                shape, dtype, expr = d.signal_shape(ep), port[0].dtype, self.var[ep]
            else:   # a declared discrete state, as it is before this step's update
                state = [st for st in blk.state_decls if st.name == ep.port][0]
                shape, dtype = blk.state_shapes[state.name], state.dtype
                expr = f"S[{self.index[blk.name]}].d[{state.name!r}]"
            self.log_points.append((name, ep, shape))
            self.log_dtypes.append(dtypes[dtype])
            self.log_exprs.append(expr)
        # continuous-rate blocks needed by the state derivatives
        self.minor_blocks = sorted(self._continuous_sources([i for i, sl in enumerate(self.state_slices)
                                                             if sl is not None]))

    def _continuous_sources(self, starts: list[int]) -> set[int]:
        """The blocks ``starts`` and every continuous-rate block they read from, through
        continuous-rate blocks (a sampled block's outputs are held: the walk stops there)."""
        needed, stack = set(), list(starts)
        while stack:
            i = stack.pop()
            if i in needed:
                continue
            needed.add(i)
            for src in self.sources_of[i]:
                k = self.index[src.block]
                if self.group_of[k] is None:
                    stack.append(k)
        return needed

    # ---- code generation --------------------------------------------------------
    def _state_expr(self, i: int) -> str | None:
        sl = self.state_slices[i]
        if sl is None:
            return None
        a, b = sl
        if b - a == 1 and self.blocks[i].out_shapes and all(s == () for s in self.blocks[i].out_shapes):
            return f"xs[{a}]"
        return f"X[{a}:{b}]"

    def _state_arg(self, i: int) -> str:
        """The continuous state a called block is handed: its slice of X, or X itself when
        the block owns all of it (no slice to make)."""
        sl = self.state_slices[i]
        if sl is None:
            return "None"
        return "X" if sl == (0, self.n_x) else f"X[{sl[0]}:{sl[1]}]"

    def _held_loads(self, i: int, used: list[str] | None = None) -> str:
        """The statement that reads sampled block i's held outputs (those ``used``) from H."""
        outs, k = self._outs(i), self.held_slot[i]
        if used is None or len(used) == len(outs):
            return f"{', '.join(outs)}, = H[{k}]"
        return "; ".join(f"{v} = H[{k}][{outs.index(v)}]" for v in used)

    def _outs(self, i: int) -> list[str]:
        blk = self.blocks[i]
        return [self.var[Endpoint(blk.name, port.name)] for port in blk.output_ports]

    def _emit_outputs(self, i: int, e: _Emitter, name_inputs: bool = False) -> list[str]:
        """Block i's outputs. ``name_inputs``: a called block that reads all its inputs gets
        them as ``_u{i}``, for its update to reuse (one Inputs made a step, not two)."""
        blk = self.blocks[i]
        ys = self._outs(i)
        direct = {k for j in range(len(blk.output_ports)) for k in blk.feeds_through(j)}
        # inputs no output depends on directly may not be computed yet: pass None
        us = [v if k in direct else "None" for k, v in enumerate(self.inputs_of[i])]
        if blk.emit_output is not None:
            xe = self._state_expr(i)
            lines = blk.emit_output(e, "t", us, xe, ys)
            if lines is not None:
                return list(lines)
        xe = self._state_arg(i)
        pre = []
        if all(v == "None" for v in us):   # nothing read yet: one shared instance, made once
            e.ns[f"_Nothing{i}"] = blk.Inputs(*[None] * len(us))
            call = f"_O{i}(t, _Nothing{i}, {xe}, S[{i}])"
        elif name_inputs and "None" not in us:
            pre = [f"_u{i} = {_inputs(i, us)}"]
            call = f"_O{i}(t, _u{i}, {xe}, S[{i}])"
        else:
            call = f"_O{i}(t, {_inputs(i, us)}, {xe}, S[{i}])"
        if not ys:
            return pre + [call]
        return pre + [f"{', '.join(ys)}, = {call}"]

    def _stage_slot(self, i: int) -> int | None:
        """Where in H the Inputs of block i's derivative are kept between the stages of a
        step: when every input is held (sampled or constant sources, defaults), the major
        step makes them once and every stage reuses them."""
        if any(self.group_of[self.index[src.block]] is None for src in self.sources_of[i]):
            return None
        return self.stage_slots.setdefault(i, len(self.held_slot) + len(self.stage_slots))

    def _emit_derivative(self, i: int, e: _Emitter, stage: bool) -> tuple[list[str], bool]:
        """Block i's part of dX/dt (``stage``: in ``deriv``, else in a major step), and
        whether it is all of DX (the one block with state, called: its array is DX)."""
        blk = self.blocks[i]
        a, b = self.state_slices[i]
        us = self.inputs_of[i]
        if blk.emit_derivative is not None:
            target = f"DX[{a}]" if self._state_expr(i).startswith("xs") else f"DX[{a}:{b}]"
            lines = blk.emit_derivative(e, "t", us, self._state_expr(i), target)
            if lines is not None:
                return list(lines), False
        slot, pre, u = self._stage_slot(i), [], _inputs(i, us)
        if slot is not None and stage:
            u = f"H[{slot}]"
        elif slot is not None:
            pre, u = [f"H[{slot}] = _d{i} = {u}"], f"_d{i}"
        call = f"_D{i}(t, {u}, {self._state_arg(i)}, S[{i}])"
        if sum(sl is not None for sl in self.state_slices) > 1:
            return pre + [f"DX[{a}:{b}] = {call}"], False
        # the block's own array is DX when it is one (the integrator changes no k in place)
        return pre + [f"DX = {call}",
                      f"if DX.__class__ is not _nd or DX.dtype is not _f8 or DX.shape != ({b},): "
                      f"DX = _state_vector(DX, {b})"], True

    def _generate(self) -> None:
        ns = {"_np": np, "_math": math, "_fin": _finite, "_NonFinite": NonFinite, "_new": tuple.__new__,
              "_nd": np.ndarray, "_f8": np.dtype(float), "_state_vector": _state_vector, "_copy": copy.copy, **self.defaults}
        self.stage_slots: dict[int, int] = {}   # block -> slot in H of its derivative's Inputs
        e = _Emitter(ns)
        for i, blk in enumerate(self.blocks):
            ns[f"_In{i}"] = blk.Inputs
            ns[f"_O{i}"] = blk.output
            if blk.derivative is not None:
                ns[f"_D{i}"] = blk.derivative
            if blk.events is not None:
                ns[f"_E{i}"] = blk.events
            if blk.update is not None:
                ns[f"_U{i}"] = blk.update
        self.line_block: dict[tuple[str, int], str] = {}
        sources = {}
        for variant, checked in (("major", False), ("major_checked", True)):
            sources[variant] = "\n".join(_without_unread_scalars(self._major_source(e, variant, checked))) + "\n"
        sources["deriv"] = "\n".join(_without_unread_scalars(self._deriv_source(e))) + "\n"
        self.sources = sources   # the generated text of each function, by name
        self.event_blocks = [i for i, blk in enumerate(self.blocks) if blk.events is not None and blk.event_names]
        if self.event_blocks:
            sources["events"] = "\n".join(_without_unread_scalars(self._events_source(e))) + "\n"
        self.source = "\n\n".join(sources.values())
        self.namespace = ns
        for name, text in sources.items():
            filename = f"<gaitflow {self.diagram.name}:{name}>"
            exec(compile(text, filename, "exec"), ns)  # our own templates, see module docstring
        self.major = ns["major"]
        self.major_checked = ns["major_checked"]
        self.deriv = ns["deriv"]
        self.events = ns.get("events")   # (t, X, S, H) -> [(g values, inputs) per event block]

    def _track(self, variant: str, lines: list[str], body: list[str], block: str, indent: str = "    ") -> None:
        for text in body:
            lines.append(indent + text)
            self.line_block[(variant, len(lines))] = block

    def _major_source(self, e: _Emitter, variant: str, checked: bool) -> list[str]:
        lines = [f"def {variant}(t, X, S, H, oh, uh, R, r):"]
        lines.append("    xs = X.tolist()")
        named = set()   # blocks whose outputs were given their inputs as _u{i}
        for i, blk in enumerate(self.blocks):
            g = self.group_of[i]
            outs = self._outs(i)
            body = self._emit_outputs(i, e, name_inputs=g is not None and blk.update is not None)
            if body and body[0].startswith(f"_u{i} = "):
                named.add(i)
            hold = []
            if g is not None and outs:   # held: a called block's answer as it is, else its outputs' tuple
                call = f"{', '.join(outs)}, = _O{i}("
                if body[-1].startswith(call):
                    body[-1] = f"H[{self.held_slot[i]}] = {body[-1]}"
                else:
                    hold = [f"H[{self.held_slot[i]}] = ({', '.join(outs)},)"]
            if checked:
                body += [f"if not _fin({v}): raise _NonFinite({blk.name!r}, {p.name!r}, {v})"
                         for v, p in zip(outs, blk.output_ports)]
            if g is None:
                self._track(variant, lines, body, blk.name)
                continue
            self._track(variant, lines, [f"if oh[{g}]:"], blk.name)
            self._track(variant, lines, body + hold or ["pass"], blk.name, "        ")
            if outs:
                self._track(variant, lines, ["else:", f"    {self._held_loads(i)}"], blk.name)
        # a logged discrete state as it is before this step's updates (a copy: the value
        # is the block's own, not an output); the row is handed over at the end
        logged = list(self.log_exprs)
        for k, expr in enumerate(logged):
            if expr.startswith("S["):
                lines.append(f"    _s{k} = _copy({expr}) if r >= 0 else None")
                logged[k] = f"_s{k}"
        for i, blk in enumerate(self.blocks):
            g = self.group_of[i]
            if blk.update is not None and g is not None:
                u = _inputs(i, self.inputs_of[i])
                if i in named:   # the same signals as its outputs read, when they ran at this step
                    u = f"_u{i} if oh[{g}] else {u}"
                self._track(variant, lines, [f"if uh[{g}]:", f"    S[{i}].d = _U{i}(t, {u}, None, S[{i}])"],
                            blk.name)
        self._deriv_lines(e, variant, checked, lines)
        if self.log_points:   # the row, once dX/dt is known to be finite where checked
            lines.append(f"    if r >= 0: R(({', '.join(logged)},))")
        lines.append("    return DX")
        return lines

    def _deriv_lines(self, e: _Emitter, variant: str, checked: bool, lines: list[str]) -> None:
        """dX/dt into ``DX``, appended to ``lines`` (of a major step, or of ``deriv``:
        ``variant``)."""
        start = len(lines)
        lines.append("    # DX: dX/dt")
        whole = False
        for i, sl in enumerate(self.state_slices):
            if sl is not None:
                body, whole = self._emit_derivative(i, e, stage=variant == "deriv")
                if checked:
                    body.append(f"if not _fin(DX[{sl[0]}:{sl[1]}]): raise _NonFinite({self.blocks[i].name!r}, "
                                f"'derivative', DX[{sl[0]}:{sl[1]}])")
                self._track(variant, lines, body, self.blocks[i].name)
        if not whole:
            lines[start] = f"    DX = _np.empty({self.n_x})"

    def _deriv_source(self, e: _Emitter) -> list[str]:
        """``deriv``: the held outputs the stages read, then the continuous-rate blocks
        that feed state, then dX/dt. The body is made first: what it reads of H is known
        then, and loaded above it (error locations are shifted by those lines)."""
        variant = "deriv"
        body = ["def deriv(t, X, S, H):", "    xs = X.tolist()"]
        feeding = {self.index[s.block] for k in self.minor_blocks for s in self.sources_of[k]}
        for i in self.minor_blocks:
            if self.state_slices[i] is not None and i not in feeding:
                continue   # a state nobody reads during the stages: no need for its outputs
            self._track(variant, body, self._emit_outputs(i, e), self.blocks[i].name)
        self._deriv_lines(e, variant, False, body)
        body.append("    return DX")
        text = "\n".join(body)
        loads = []
        for i in sorted(feeding):
            if self.group_of[i] is not None:   # discrete blocks: their held outputs, read by the stages
                outs = [v for v in self._outs(i) if re.search(rf"\b{v}\b", text)]
                if outs:
                    loads.append("    " + self._held_loads(i, outs))
        if loads:   # the lines below them move down
            moved = {key: block for key, block in self.line_block.items() if key[0] == variant}
            for key in moved:
                del self.line_block[key]
            self.line_block.update({(name, k + len(loads)): block for (name, k), block in moved.items()})
        return body[:2] + loads + body[2:]

    def _events_source(self, e: _Emitter) -> list[str]:
        """``events(t, X, S, H)``: the zero-crossing values of every event block and the
        inputs they were computed from, evaluating the continuous-rate blocks they need
        (discrete outputs are held)."""
        variant = "events"
        lines = ["def events(t, X, S, H):", "    xs = X.tolist()"]
        needed = self._continuous_sources(self.event_blocks)
        needed |= {self.index[s.block] for i in needed for s in self.sources_of[i]
                   if self.group_of[self.index[s.block]] is not None}   # sampled sources: their held outputs
        for i in sorted(needed):
            if self.group_of[i] is not None:
                if self._outs(i):
                    lines.append("    " + self._held_loads(i))
            else:
                self._track(variant, lines, self._emit_outputs(i, e), self.blocks[i].name)
        items = []
        for k, i in enumerate(self.event_blocks):
            xe = self._state_arg(i)
            lines.append(f"    _u{k} = {_inputs(i, self.inputs_of[i])}")
            items.append(f"(_E{i}(t, _u{k}, {xe}, S[{i}]), _u{k})")
        lines.append(f"    return [{', '.join(items)}]")
        return lines

    def own_step(self, solver: str):
        """``step(t, X, h, k1, S, H) -> X_next``: the diagram's one block with continuous
        state stepping itself (Block.fused_step), where that is all of ``solver``'s step:
        the block owns all of X, its derivative is called on inputs held over the step (a
        stage slot of H), ``deriv`` evaluates it alone, and no block has zero-crossing
        events. None otherwise: the integrator steps ``deriv``."""
        owners = [i for i, sl in enumerate(self.state_slices) if sl is not None]
        if len(owners) != 1 or self.event_blocks:
            return None
        i = owners[0]
        if self.state_slices[i] != (0, self.n_x) or i not in self.stage_slots or self.minor_blocks != [i]:
            return None
        step = self.blocks[i].fused_step(solver)
        if step is None:
            return None
        slot = self.stage_slots[i]
        return lambda t, X, h, k1, S, H: step(t, X, h, k1, H[slot], S[i])

    # ---- contexts -----------------------------------------------------------------
    def new_context(self, seed: int | None = None) -> Context:
        seed = self.diagram.settings.seed if seed is None else int(seed)
        states, events = [], []
        for blk in self.blocks:
            rng = np.random.default_rng([seed, zlib.crc32(blk.name.encode())])
            d = blk.initial_discrete_state()
            states.append(BlockState(None if d is None else copy.deepcopy(d),
                                     blk.make_cache(), rng, blk.name, events))
        return Context(0.0, self.x0.copy(), states, [None] * (len(self.held_slot) + len(self.stage_slots)), events)

    def block_at(self, filename: str, lineno: int) -> str | None:
        """Which block a line of the generated code belongs to (for error messages)."""
        for variant in ("major", "major_checked", "deriv", "events"):
            if filename == f"<gaitflow {self.diagram.name}:{variant}>":
                return self.line_block.get((variant, lineno))
        return None

    def state_owner(self, k: int) -> str:
        for i, sl in enumerate(self.state_slices):
            if sl is not None and sl[0] <= k < sl[1]:
                return self.blocks[i].name
        return "?"


def signal_names(blocks: list[Block]) -> dict[tuple[int, int | str], str]:
    """Names of the generated code's signals: ``(i, j)`` -> output j of block i,
    ``block__port``; ``(i, port name)`` -> the default an unwired optional input of
    block i reads, ``block__port__default``. Characters that cannot be in an identifier
    become ``_`` (a subsystem's ``walk.ctl`` gives ``walk_ctl__y``); a name taken already
    gets ``_2``, ``_3``, ... Every name holds ``__``, which the compiler's own names
    (``_np``, ``_O3``, ``t``, ``X``, ...) do not, so none shadows them."""
    taken: set[str] = set()

    def unique(text: str) -> str:
        name = re.sub(r"\W", "_", text, flags=re.ASCII)
        if name[0].isdigit():
            name = "b_" + name
        base, k = name, 2
        while name in taken or keyword.iskeyword(name) or (name.startswith("__") and name.endswith("__")):
            name, k = f"{base}_{k}", k + 1
        taken.add(name)
        return name

    names: dict[tuple[int, int | str], str] = {}
    for i, blk in enumerate(blocks):
        for j, port in enumerate(blk.output_ports):
            names[(i, j)] = unique(f"{blk.name}__{port.name}")
    for i, blk in enumerate(blocks):
        for port in blk.input_ports:
            if port.optional:
                names[(i, port.name)] = unique(f"{blk.name}__{port.name}__default")
    return names


def _inputs(i: int, us: list[str]) -> str:
    """Source of block i's inputs: its Inputs namedtuple made from the signals' tuple."""
    return f"_new(_In{i}, ({', '.join(us)}{',' if len(us) == 1 else ''}))"


def locate_exception(system: CompiledSystem, exc: BaseException) -> str | None:
    """The block whose code raised exc, from the traceback's frames in generated code."""
    tb, found = exc.__traceback__, None
    while tb is not None:
        name = system.block_at(tb.tb_frame.f_code.co_filename, tb.tb_lineno)
        if name is not None:
            found = name
        tb = tb.tb_next
    return found


def _without_unread_scalars(lines: list[str]) -> list[str]:
    """Drop the ``xs = X.tolist()`` of a generated function whose body reads no scalar
    state (a comment keeps the line numbers that errors are located by)."""
    if lines[1].strip() == "xs = X.tolist()" and not any("xs[" in line for line in lines[2:]):
        lines[1] = "    # no scalar state is read"
    return lines


__all__ = ["CompiledSystem", "Context", "NonFinite", "locate_exception", "SimulationError"]
