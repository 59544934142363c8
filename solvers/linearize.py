"""Linearisation of a diagram between named ports, around an operating point.

An *input* ``block.port`` is a perturbation added to a signal: to an output port's signal
(everything that reads it sees the change) or to what one input port reads. An *output*
``block.port`` is a signal read (an input port stands for the signal wired into it). The
diagram is rebuilt with, at each input, a ``sources.External`` perturbation and a sum,
compiled, and its state derivative and outputs are differentiated by central differences
with a step per state, h_i = eps^(1/3) max(|x_i|, 1): exact to round-off for a linear
diagram. Then x' = A x + B u, y = C x + D u in deviations from the operating point.

A sampled block between the inputs (or the states) and the outputs (or the states) makes
a continuous model wrong: the linearisation refuses it, naming the block.

    lin = linearize(load_diagram("second_order"), ["setpoint.y"], ["position.y"])
    lin.poles()              # -2.2200 +- 2.2203j
    lin.to_control()         # a python-control StateSpace, where control is installed
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.names import did_you_mean
from gaitflow.diagrams.model.diagram import Diagram, Endpoint, builder_from, parse_endpoint
from gaitflow.solvers.compile import CompiledSystem
from gaitflow.solvers.lti import StateSpace

_CMD = Loc("<command line>")
_STEP = np.finfo(float).eps ** (1.0 / 3.0)


@dataclass
class OperatingPoint:
    """Where a model was linearised: the time, the state, and the outputs' values."""

    t: float
    x: np.ndarray
    y: np.ndarray
    trimmed: bool = False
    residual: float = 0.0            # max |x'| at the point (0 for a trim that converged)
    notes: list[str] = field(default_factory=list)


@dataclass(repr=False)
class Linearization(StateSpace):
    """A :class:`~gaitflow.solvers.lti.StateSpace` with where it came from."""

    operating_point: OperatingPoint | None = None
    diagram: str = ""

    def as_dict(self) -> dict:
        out = super().as_dict()
        op = self.operating_point
        if op is not None:
            out["operating_point"] = {"t": op.t, "x": op.x.tolist(), "y": op.y.tolist(),
                                      "trimmed": op.trimmed, "residual": op.residual, "notes": op.notes}
        out["diagram"] = self.diagram
        return out


# ---- naming the ports ----------------------------------------------------------------------
def _endpoint(diagram: Diagram, text: str, what: str) -> tuple[Endpoint, str]:
    """(endpoint, "output" | "input") of a ``block.port`` on the command line."""
    try:
        ep = parse_endpoint(text)
    except ValueError as exc:
        raise GaitflowError(f"--{what} {text!r}: {exc}", _CMD) from None
    if ep.block not in diagram.blocks:
        raise GaitflowError(f"--{what} {text}: no block named {ep.block!r}", _CMD,
                            hint=did_you_mean(ep.block, diagram.blocks))
    blk = diagram.blocks[ep.block]
    outs = [p.name for p in blk.output_ports]
    ins = [p.name for p in blk.input_ports]
    if ep.port in outs:
        return ep, "output"
    if ep.port in ins:
        return ep, "input"
    raise GaitflowError(f"--{what} {text}: block {ep.block!r} has no port {ep.port!r}", _CMD,
                        hint=did_you_mean(ep.port, outs + ins) or f"ports: {', '.join(outs + ins)}")


def _signal(diagram: Diagram, ep: Endpoint, kind: str) -> Endpoint:
    if kind == "output":
        return ep
    try:
        return diagram.source_of(ep.block, ep.port)
    except KeyError:
        raise GaitflowError(f"{ep} is not wired: it reads its default", _CMD,
                            hint="name the signal wired into an input, or an output port") from None


# ---- the rebuilt diagram ---------------------------------------------------------------------
def _with_perturbations(diagram: Diagram, inputs: list[tuple[Endpoint, str]], outputs: list[Endpoint],
                        cut: Endpoint | None = None) -> tuple[Diagram, list[str]]:
    """The same diagram with a perturbation source summed into each input, logging the
    outputs; with ``cut`` (an input port), the connection into it is opened and the
    perturbation alone drives it."""
    b = builder_from(diagram)
    b.connections, b.log_points = [], []
    rewire: dict[tuple, Endpoint] = {}     # (src, dst or None) -> new source
    ext_names = []
    for k, (ep, kind) in enumerate(inputs):
        sig = _signal(diagram, ep, kind)
        shape = diagram.signal_shape(sig)
        ext = f"__du{k}"
        b.add(ext, "sources.External", value=np.zeros(shape).tolist() if shape else 0.0)
        ext_names.append(ext)
        if cut is not None and ep == cut:
            rewire[(sig, ep)] = Endpoint(ext, "y")
            continue
        add = f"__plus{k}"
        b.add(add, "math.Sum", signs="++")
        b.connect(sig, Endpoint(add, "u1"))
        b.connect(Endpoint(ext, "y"), Endpoint(add, "u2"))
        rewire[(sig, None if kind == "output" else ep)] = Endpoint(add, "y")
    for c in diagram.connections:
        src = rewire.get((c.src, c.dst), rewire.get((c.src, None), c.src))
        b.connect(src, c.dst, loc=c.loc)
    for ep in outputs:
        b.log(ep)
    return b.build(), ext_names


def _sampled_in_path(system: CompiledSystem, starts: set[str], ends: set[str]) -> list[str]:
    g = nx.DiGraph()
    g.add_nodes_from(system.order)
    g.add_edges_from((c.src.block, c.dst.block) for c in system.diagram.connections)
    fwd = set(starts).union(*(nx.descendants(g, s) for s in starts)) if starts else set()
    back = set(ends).union(*(nx.ancestors(g, e) for e in ends)) if ends else set()
    out = []
    for i, blk in enumerate(system.blocks):
        grp = system.group_of[i]
        if grp is not None and math.isfinite(system.groups[grp].sample.period) and blk.name in fwd & back:
            out.append(blk.name)
    return out


# ---- the Jacobians ---------------------------------------------------------------------------
def linearize(diagram: Diagram, inputs: list[str], outputs: list[str], *, at: float = 0.0,
              trim: bool = False, x0: np.ndarray | None = None, _cut: Endpoint | None = None) -> Linearization:
    """A, B, C, D of ``diagram`` from the perturbations at ``inputs`` to the signals at
    ``outputs``, around the state at time ``at`` of a run (0: the start state), a given
    state ``x0``, or (``trim``) the steady state nearest it."""
    if not outputs:
        raise GaitflowError("linearize: name at least one --output block.port", _CMD)
    ins = [_endpoint(diagram, s, "input") for s in inputs]
    outs = [_signal(diagram, *_endpoint(diagram, s, "output")) for s in outputs]
    lin_diagram, ext_names = _with_perturbations(diagram, ins, outs, _cut)
    system = CompiledSystem(lin_diagram)
    state_blocks = {system.blocks[i].name for i, sl in enumerate(system.state_slices) if sl is not None}
    sampled = _sampled_in_path(system, set(ext_names) | state_blocks, {e.block for e in outs} | state_blocks)
    if sampled:
        raise GaitflowError(
            f"linearize: sampled block{'s' if len(sampled) > 1 else ''} {', '.join(map(repr, sampled))} "
            f"between the inputs and the outputs: a continuous model of a sampled loop would be wrong", _CMD,
            hint="linearise the continuous part of the loop, or make the blocks continuous")
    if at:
        from gaitflow.solvers.simulate import run_to
        ctx = run_to(system, float(at))
    else:
        ctx = system.new_context()
    t = float(ctx.t)
    ext_index = [system.index[n] for n in ext_names]
    sizes = [int(np.prod(lin_diagram.signal_shape(Endpoint(n, "y")))) for n in ext_names]
    every = [True] * len(system.groups)
    never = [False] * len(system.groups)
    rec = [np.zeros((1,) + shape, dtype=float) for (_, _, shape) in system.log_points]

    def evaluate(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = 0
        for i, n in zip(ext_index, sizes):
            st = ctx.states[i]
            st.d["value"] = float(u[k]) if n == 1 and np.ndim(st.d["value"]) == 0 else u[k:k + n].copy()
            k += n
        dx = system.major(t, np.array(x, float), ctx.states, ctx.held, every, never, rec, 0)
        y = np.concatenate([np.asarray(r[0], float).reshape(-1) for r in rec]) if rec else np.zeros(0)
        return np.array(dx, float), y

    x = np.array(ctx.x if x0 is None else x0, float)
    n_u = sum(sizes)
    u0 = np.zeros(n_u)
    notes = []
    if trim and system.n_x:
        from scipy.optimize import least_squares
        sol = least_squares(lambda z: evaluate(z, u0)[0], x, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        x = sol.x
        if not sol.success:
            notes.append(f"trim did not converge: {sol.message}")
    dx0, y0 = evaluate(x, u0)
    n_x, n_y = system.n_x, len(y0)
    A, C = np.zeros((n_x, n_x)), np.zeros((n_y, n_x))
    for i in range(n_x):
        h = _STEP * max(abs(x[i]), 1.0)
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        fp, yp = evaluate(xp, u0)
        fm, ym = evaluate(xm, u0)
        A[:, i], C[:, i] = (fp - fm) / (2 * h), (yp - ym) / (2 * h)
    B, D = np.zeros((n_x, n_u)), np.zeros((n_y, n_u))
    for j in range(n_u):
        up, um = u0.copy(), u0.copy()
        up[j] += _STEP
        um[j] -= _STEP
        fp, yp = evaluate(x, up)
        fm, ym = evaluate(x, um)
        B[:, j], D[:, j] = (fp - fm) / (2 * _STEP), (yp - ym) / (2 * _STEP)
    evaluate(x, u0)   # leave the context at the operating point
    op = OperatingPoint(t, x, y0, trimmed=trim, residual=float(np.max(np.abs(dx0))) if n_x else 0.0, notes=notes)
    return Linearization(A, B, C, D, None, state_names(system), _names(lin_diagram, ins, sizes),
                         _out_names(system), operating_point=op, diagram=diagram.name)


def loop_transfer(diagram: Diagram, point: str, **kw) -> Linearization:
    """The loop transfer function L at an input port ``point`` (``block.port``): the loop is
    opened there, and L = -(transfer from the port to the signal that was wired into it),
    so that the closed loop is 1 + L = 0 (for a unity negative-feedback loop L = C P).
    Margins, Bode and Nyquist plots are of L."""
    ep, kind = _endpoint(diagram, point, "loop")
    if kind != "input":
        raise GaitflowError(f"--loop {point}: name an input port (the loop is opened at it)", _CMD)
    src = _signal(diagram, ep, kind)
    lin = linearize(diagram, [point], [str(src)], _cut=ep, **kw)
    lin.C, lin.D = -lin.C, -lin.D
    lin.output_names = [f"-{src}"]
    return lin


def state_names(system: CompiledSystem) -> list[str]:
    """``block`` for a one-element state, else ``block[k]`` (or the block's own names)."""
    names = []
    for blk, sl in zip(system.blocks, system.state_slices):
        if sl is None:
            continue
        n = sl[1] - sl[0]
        own = getattr(blk, "state_names", None)
        own = list(own()) if callable(own) else None
        if own and len(own) == n:
            names += [f"{blk.name}.{s}" for s in own]
        else:
            names += [blk.name] if n == 1 else [f"{blk.name}[{k}]" for k in range(n)]
    return names


def _names(diagram, ins, sizes) -> list[str]:
    out = []
    for (ep, _), n in zip(ins, sizes):
        out += [str(ep)] if n == 1 else [f"{ep}[{k}]" for k in range(n)]
    return out


def _out_names(system) -> list[str]:
    out = []
    for name, _, shape in system.log_points:
        n = int(np.prod(shape))
        out += [name] if n == 1 else [f"{name}[{k}]" for k in range(n)]
    return out


def root_locus(diagram: Diagram, inputs: list[str], outputs: list[str], gain: str,
               values: np.ndarray, **kw) -> tuple[np.ndarray, np.ndarray]:
    """The poles of the linearised diagram as the parameter ``gain`` (``block.param``)
    takes each of ``values``: (values, poles (len(values), n_states)), each row's poles
    matched to the previous row's so that branches can be drawn."""
    try:
        block, param = gain.rsplit(".", 1)
    except ValueError:
        raise GaitflowError(f"--gain {gain!r}: expected block.param", _CMD) from None
    if block not in diagram.blocks:
        raise GaitflowError(f"--gain {gain}: no block named {block!r}", _CMD, hint=did_you_mean(block, diagram.blocks))
    rows = []
    for v in values:
        d = builder_from(diagram, {gain: float(v)}).build()
        p = linearize(d, inputs, outputs, **kw).poles()
        if rows:
            p = _match(rows[-1], p)
        rows.append(p)
    return np.asarray(values, float), np.array(rows)


def _match(prev: np.ndarray, new: np.ndarray) -> np.ndarray:
    """new reordered so that each pole follows the nearest pole of prev (greedy)."""
    out = np.empty_like(new)
    free = list(range(len(new)))
    for i, p in enumerate(prev):
        j = min(free, key=lambda k: abs(new[k] - p))
        out[i] = new[j]
        free.remove(j)
    return out
