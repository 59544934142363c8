"""What a diagram is: block instances and port-to-port connections, checked when built.

:class:`DiagramBuilder` is the one way to make a :class:`Diagram`, from Python or (through
:mod:`gaitflow.diagrams.model.loader`) from YAML. ``build()`` refuses what cannot run, with
every problem reported at the place that caused it:

* an unknown block type (with the nearest registered names), port or parameter;
* a size or dtype mismatch across a connection; an input wired twice or left unwired;
* an algebraic loop, the cycle named block by block (networkx ``find_cycle``).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from gaitflow.blocks.framework.block import Block
from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.blocks.framework.params import ParamError, bind_params
from gaitflow.blocks.framework.registry import lookup, nearest_names


@dataclass(frozen=True)
class Endpoint:
    block: str
    port: str

    def __str__(self) -> str:
        return f"{self.block}.{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    """``"a.y"`` -> Endpoint("a", "y"); the port is after the last dot (subsystem blocks
    are named ``sub.inner``)."""
    text = str(text).strip()
    if "." not in text:
        raise ValueError(f"expected block.port, got {text!r}")
    block, port = text.rsplit(".", 1)
    if not block or not port:
        raise ValueError(f"expected block.port, got {text!r}")
    return Endpoint(block, port)


@dataclass(frozen=True)
class Connection:
    src: Endpoint
    dst: Endpoint
    loc: Loc = Loc()

    def __str__(self) -> str:
        return f"{self.src} -> {self.dst}"


@dataclass(frozen=True)
class Settings:
    """Simulation settings of a diagram (all SI)."""

    duration: float = 10.0
    step: float = 1e-3
    solver: str = "rk4"
    seed: int = 0
    log_every: int = 1
    rtol: float = 1e-6
    atol: float = 1e-9
    #: a continuous state larger than this in magnitude stops the run as diverged (inf: never)
    diverge_limit: float = 1e10

    def replace(self, **changes) -> Settings:
        from dataclasses import replace
        return replace(self, **changes)


@dataclass
class BlockSpec:
    """How a block was asked for: type, raw parameters and where each was written."""

    name: str
    type_name: str
    params: dict[str, Any]
    loc: Loc = Loc()
    type_loc: Loc = Loc()
    param_locs: dict[str, Loc] = field(default_factory=dict)


@dataclass
class Diagram:
    """A built, checked diagram: ready to compile (see gaitflow.solvers)."""

    name: str
    blocks: dict[str, Block]
    connections: list[Connection]
    log: list[Endpoint]
    settings: Settings
    specs: dict[str, BlockSpec]
    order: list[str]                     # evaluation order (feedthrough-topological)
    params: dict[str, Any] = field(default_factory=dict)
    metrics: list[str] = field(default_factory=list)
    source: str = "<python>"
    meta: dict[str, Any] = field(default_factory=dict)
    #: where settings were written, e.g. locs["simulation.solver"] (for error messages)
    locs: dict[str, Loc] = field(default_factory=dict)
    #: what the live page may change while it runs (``live:``; diagrams.model.loader.Knob)
    live: list = field(default_factory=list)

    def source_of(self, block: str, port: str) -> Endpoint:
        """The output wired into input ``block.port``."""
        for c in self.connections:
            if c.dst.block == block and c.dst.port == port:
                return c.src
        raise KeyError(f"{block}.{port}")

    def signal_shape(self, ep: Endpoint) -> tuple:
        blk = self.blocks[ep.block]
        names = [p.name for p in blk.output_ports]
        return blk.out_shapes[names.index(ep.port)]


class DiagramBuilder:
    """Collects blocks and connections, then ``build()`` checks and returns a Diagram.

    >>> b = DiagramBuilder("loop")
    >>> b.add("k", "math.Gain", k=2.0)
    """

    def __init__(self, name: str = "diagram", source: str = "<python>"):
        self.name = name
        self.source = source
        self.specs: dict[str, BlockSpec] = {}
        self.connections: list[Connection] = []
        self.log_points: list[tuple[Endpoint, Loc]] = []
        self.settings = Settings()
        self.params: dict[str, Any] = {}
        self.metrics: list[str] = []
        self.live: list = []   # the live knobs (loader.Knob), copied into the Diagram
        self.meta: dict[str, Any] = {}
        self.locs: dict[str, Loc] = {}
        self.errors: list[GaitflowError] = []

    # ---- collecting -------------------------------------------------------------
    def add(self, name: str, type_name: str, *, loc: Loc | None = None, type_loc: Loc | None = None,
            param_locs: dict[str, Loc] | None = None, **params) -> None:
        loc = loc or Loc(self.source)
        if name in self.specs:
            self.errors.append(GaitflowError(f"block {name!r} is defined twice", loc))
            return
        self.specs[name] = BlockSpec(name, type_name, dict(params), loc, type_loc or loc, param_locs or {})

    def connect(self, src: str | Endpoint, dst: str | Endpoint, loc: Loc | None = None) -> None:
        loc = loc or Loc(self.source)
        try:
            src = src if isinstance(src, Endpoint) else parse_endpoint(src)
            dst = dst if isinstance(dst, Endpoint) else parse_endpoint(dst)
        except ValueError as exc:
            self.errors.append(GaitflowError(str(exc), loc, hint="write connections as 'a.y -> b.u'"))
            return
        self.connections.append(Connection(src, dst, loc))

    def log(self, point: str | Endpoint, loc: Loc | None = None) -> None:
        loc = loc or Loc(self.source)
        try:
            ep = point if isinstance(point, Endpoint) else parse_endpoint(point)
        except ValueError as exc:
            self.errors.append(GaitflowError(str(exc), loc, hint="log entries are block.port"))
            return
        self.log_points.append((ep, loc))

    # ---- building ---------------------------------------------------------------
    def build(self) -> Diagram:
        errors = list(self.errors)
        blocks = self._instantiate(errors)
        wired = self._check_connections(blocks, errors)
        if not errors:
            self._check_unwired(blocks, wired, errors)
        order: list[str] = []
        if not errors:   # before sizes: a loop of inherited sizes is an algebraic loop first
            order = self._schedule(blocks, errors)
        if not errors:
            self._resolve_shapes(blocks, wired, errors)
        log = self._check_log(blocks, errors)
        if errors:
            errors.sort(key=lambda e: (str(e.loc.file) if e.loc else "", e.loc.line if e.loc else 0,
                                       e.loc.col if e.loc else 0))
            raise DiagramError(errors)
        return Diagram(self.name, blocks, list(self.connections), log, self.settings, dict(self.specs),
                       order, dict(self.params), list(self.metrics), self.source, dict(self.meta),
                       dict(self.locs), list(self.live))

    def _instantiate(self, errors) -> dict[str, Block]:
        blocks: dict[str, Block] = {}
        for name, spec in self.specs.items():
            try:
                cls = lookup(spec.type_name)
            except KeyError:
                near = nearest_names(spec.type_name)
                errors.append(GaitflowError(
                    f"unknown block type {spec.type_name!r}", spec.type_loc,
                    hint=(f"did you mean {' or '.join(map(repr, near))}?" if near
                          else "run 'gaitflow blocks' to list the block types")))
                continue
            pset, perrs = bind_params(cls.params, spec.params)
            for key, exc in perrs:
                errors.append(GaitflowError(f"block {name!r}: {exc}", spec.param_locs.get(key, spec.loc), exc.hint))
            if perrs:
                continue
            try:
                blocks[name] = cls(name, pset)
            except ParamError as exc:
                errors.append(GaitflowError(f"block {name!r}: {exc}", spec.loc, exc.hint))
        return blocks

    def _check_connections(self, blocks, errors) -> dict[Endpoint, Connection]:
        wired: dict[Endpoint, Connection] = {}
        for c in self.connections:
            ok = True
            for ep, side in ((c.src, "output"), (c.dst, "input")):
                if ep.block not in blocks:
                    if ep.block in self.specs:   # failed to build: already reported
                        ok = False
                        continue
                    hint = did_you_mean(ep.block, blocks)
                    errors.append(GaitflowError(f"connection {c}: no block named {ep.block!r}", c.loc, hint))
                    ok = False
                    continue
                blk = blocks[ep.block]
                ports = blk.output_ports if side == "output" else blk.input_ports
                names = [p.name for p in ports]
                if ep.port not in names:
                    other = blk.input_ports if side == "output" else blk.output_ports
                    hint = did_you_mean(ep.port, names)
                    if ep.port in [p.name for p in other]:
                        hint = f"{ep} is an {('input' if side == 'output' else 'output')}; connections go output -> input"
                    errors.append(GaitflowError(
                        f"connection {c}: block {ep.block!r} ({blk.type_name}) has no {side} {ep.port!r}",
                        c.loc, hint or f"its {side}s: {', '.join(names) or 'none'}"))
                    ok = False
            if not ok:
                continue
            if c.dst in wired:
                first = wired[c.dst]
                errors.append(GaitflowError(f"input {c.dst} is wired twice ({first.src} and {c.src})", c.loc,
                                            hint=f"first connected at {first.loc}"))
                continue
            src_port = _port(blocks[c.src.block].output_ports, c.src.port)
            dst_port = _port(blocks[c.dst.block].input_ports, c.dst.port)
            if src_port.dtype != dst_port.dtype and not (src_port.dtype in ("int", "bool") and dst_port.dtype == "float"):
                errors.append(GaitflowError(f"connection {c}: dtype mismatch, {c.src} is {src_port.dtype} "
                                            f"but {c.dst} takes {dst_port.dtype}", c.loc))
                continue
            wired[c.dst] = c
        return wired

    def _check_unwired(self, blocks, wired, errors) -> None:
        for name, blk in blocks.items():
            for port in blk.input_ports:
                if Endpoint(name, port.name) not in wired and not port.optional:
                    errors.append(GaitflowError(
                        f"input {name}.{port.name} of block {name!r} ({blk.type_name}) is not connected",
                        self.specs[name].loc, hint=f"add a connection 'some_block.y -> {name}.{port.name}'"))

    def _resolve_shapes(self, blocks, wired, errors) -> None:
        out_shapes: dict[str, list] = {}
        for name, blk in blocks.items():
            out_shapes[name] = [blk.port_shape(p) for p in blk.output_ports]

        for name, blk in blocks.items():   # optional inputs left unwired read their defaults
            if not self._fit_defaults(name, blk, wired, errors):
                return

        def in_shapes(name):
            blk = blocks[name]
            shapes = []
            for port in blk.input_ports:
                c = wired.get(Endpoint(name, port.name))
                if c is None:   # optional input left unwired: its default, fitted to the port
                    shapes.append(np.shape(port.default))
                    continue
                src_blk = blocks[c.src.block]
                idx = [p.name for p in src_blk.output_ports].index(c.src.port)
                shapes.append(out_shapes[c.src.block][idx])
            return shapes

        pending = {n for n, shapes in out_shapes.items() if any(s is None for s in shapes)}
        while pending:
            progress = False
            for name in sorted(pending):
                blk = blocks[name]
                shapes = in_shapes(name)
                if any(s is None for s in shapes) and blk.feedthrough is not False:
                    continue
                try:
                    outs = blk.output_shapes(shapes)
                except (ValueError, ParamError) as exc:
                    errors.append(GaitflowError(f"block {name!r}: {exc}", self.specs[name].loc))
                    return
                if all(s is not None for s in outs):
                    out_shapes[name] = [tuple(s) for s in outs]
                    pending.discard(name)
                    progress = True
            if not progress:
                for name in sorted(pending):
                    errors.append(GaitflowError(f"cannot infer the size of the outputs of block {name!r}",
                                                self.specs[name].loc,
                                                hint="a feedback loop of inherited sizes: give a size "
                                                     "(e.g. y_start of an integrator) somewhere in the loop"))
                return
        for name, blk in blocks.items():
            shapes = in_shapes(name)
            for port, shape in zip(blk.input_ports, shapes):
                want = blk.port_shape(port)
                c = wired.get(Endpoint(name, port.name))
                if c is not None and want is not None and tuple(want) != tuple(shape):
                    errors.append(GaitflowError(f"connection {c}: size mismatch, {c.src} has shape "
                                                f"{tuple(shape)} but {c.dst} takes {tuple(want)}", c.loc))
            try:
                final = blk.output_shapes(shapes)
                final = [tuple(s) for s in final]
                if final != out_shapes[name]:
                    raise ValueError(f"inputs of shapes {shapes} give outputs {final}, "
                                     f"but the loop needs {out_shapes[name]}")
                blk.bind_shapes(shapes, out_shapes[name])
            except (ValueError, ParamError) as exc:
                errors.append(GaitflowError(f"block {name!r}: {exc}", self.specs[name].loc))

    def _fit_defaults(self, name, blk, wired, errors) -> bool:
        """An unwired optional input whose port has a declared shape gets its default in
        that shape (a scalar default broadcast, e.g. 0.0 to (n_legs, 3)); a default that
        does not broadcast to it is an error here, not a reshape error in the run."""
        ports = list(blk.input_ports)
        for k, port in enumerate(ports):
            want = blk.port_shape(port)
            if Endpoint(name, port.name) in wired or not port.optional or want is None:
                continue
            if np.shape(port.default) == tuple(want):
                continue
            try:
                value = np.broadcast_to(np.asarray(port.default), want)
            except ValueError:
                errors.append(GaitflowError(
                    f"input {name}.{port.name} of block {name!r} ({blk.type_name}) is not connected, and its "
                    f"default {port.default!r} (shape {np.shape(port.default)}) does not fit the shape "
                    f"{tuple(want)} the block needs", self.specs[name].loc,
                    hint=f"add a connection 'some_block.y -> {name}.{port.name}'"))
                return False
            ports[k] = replace(port, default=_frozen(value.tolist()))
        blk.input_ports = tuple(ports)
        return True

    def _schedule(self, blocks, errors) -> list[str]:
        """Block-level feedthrough graph -> evaluation order; a cycle is an algebraic loop."""
        edge_conn: dict[tuple[str, str], Connection] = {}
        for c in self.connections:
            blk = blocks[c.dst.block]
            k = [p.name for p in blk.input_ports].index(c.dst.port)
            if any(k in blk.feeds_through(j) for j in range(len(blk.output_ports))):
                edge_conn.setdefault((c.src.block, c.dst.block), c)
        order = lexicographic_topological_order(list(blocks), list(edge_conn))
        if order is not None:
            return order
        import networkx as nx  # only for the error: importing it costs validate ~0.3 s CPU
        g = nx.DiGraph()
        g.add_nodes_from(blocks)
        g.add_edges_from(edge_conn)
        cycle = nx.find_cycle(g)
        path = " -> ".join(str(edge_conn[e]) for e in cycle)
        first = edge_conn[cycle[0]]
        errors.append(GaitflowError(
            f"algebraic loop: {' -> '.join(a for a, _ in cycle)} -> {cycle[0][0]} ({path})", first.loc,
            hint="every feedback loop needs a block without direct feedthrough "
                 "(an integrator, a unit delay, a plant with state)"))
        return []

    def _check_log(self, blocks, errors) -> list[Endpoint]:
        out = []
        for ep, loc in self.log_points:
            if ep.block not in blocks:
                if ep.block not in self.specs:
                    errors.append(GaitflowError(f"log: no block named {ep.block!r}", loc, did_you_mean(ep.block, blocks)))
                continue
            names = [p.name for p in blocks[ep.block].output_ports]
            states = [st.name for st in blocks[ep.block].state_decls]   # a declared discrete state logs too
            if ep.port not in names + states:
                errors.append(GaitflowError(f"log: block {ep.block!r} has no output {'or discrete state ' * bool(states)}"
                                            f"{ep.port!r}", loc, did_you_mean(ep.port, names + states)
                                            or f"its outputs: {', '.join(names)}"
                                            + (f"; its discrete states: {', '.join(states)}" if states else "")))
                continue
            if ep not in out:
                out.append(ep)
        return out


def _frozen(value):
    """Nested lists as nested tuples (a port stays hashable)."""
    return tuple(_frozen(v) for v in value) if isinstance(value, list) else value


def _port(ports, name):
    for p in ports:
        if p.name == name:
            return p
    raise KeyError(name)


def builder_from(diagram: Diagram, changes: dict[str, Any] | None = None) -> DiagramBuilder:
    """A builder holding the blocks, connections, log and settings of a built diagram,
    with parameter ``changes`` (``{"block.param": value}``) applied: to derive a variant
    (a linearisation's perturbed copy, a root locus over a gain, a live parameter change)."""
    b = DiagramBuilder(diagram.name, diagram.source)
    b.settings, b.params, b.meta, b.metrics = diagram.settings, dict(diagram.params), dict(diagram.meta), list(diagram.metrics)
    b.locs, b.live = dict(diagram.locs), list(diagram.live)
    per_block: dict[str, dict[str, Any]] = {}
    for key, value in (changes or {}).items():
        block, param = key.rsplit(".", 1)
        if block not in diagram.blocks:
            raise GaitflowError(f"no block named {block!r}", Loc("<command line>"), hint=did_you_mean(block, diagram.blocks))
        per_block.setdefault(block, {})[param] = value
    for name, spec in diagram.specs.items():
        params = {**dict(diagram.blocks[name].p.items()), **per_block.get(name, {})}
        b.add(name, diagram.blocks[name].type_name, loc=spec.loc, type_loc=spec.type_loc,
              param_locs=dict(spec.param_locs), **params)
    for c in diagram.connections:
        b.connect(c.src, c.dst, loc=c.loc)
    for ep in diagram.log:
        b.log(ep)
    return b


def lexicographic_topological_order(nodes: list, edges: list) -> list | None:
    """Kahn's topological order of the graph, taking among the nodes ready the one first
    in ``nodes`` (networkx's lexicographical_topological_sort keyed by that rank); None
    when the edges have a cycle."""
    rank = {n: i for i, n in enumerate(nodes)}
    succ: dict = {n: [] for n in nodes}
    indegree = dict.fromkeys(nodes, 0)
    for a, b in edges:
        succ[a].append(b)
        indegree[b] += 1
    ready = [rank[n] for n in nodes if indegree[n] == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        n = nodes[heapq.heappop(ready)]
        order.append(n)
        for m in succ[n]:
            indegree[m] -= 1
            if indegree[m] == 0:
                heapq.heappush(ready, rank[m])
    return order if len(order) == len(nodes) else None
