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
from gaitflow.solvers.integrators import FIXED_STEP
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
def _component(text: str) -> tuple[str, int | None]:
    """``"body.c[2]"`` -> ("body.c", 2); ``"body.c"`` -> ("body.c", None)."""
    if text.endswith("]") and "[" in text:
        base, index = text[:-1].split("[", 1)
        try:
            return base, int(index)
        except ValueError:
            raise GaitflowError(f"{text!r}: expected block.port[k] with a whole number k", _CMD) from None
    return text, None


def linearize(diagram: Diagram, inputs: list[str], outputs: list[str], *, at: float = 0.0,
              trim: bool = False, x0: np.ndarray | None = None, _cut: Endpoint | None = None) -> Linearization:
    """A, B, C, D of ``diagram`` from the perturbations at ``inputs`` to the signals at
    ``outputs`` (``block.port``, or ``block.port[k]`` for one component), around the state
    at time ``at`` of a run (0: the start state), a given state ``x0``, or (``trim``) the
    steady state nearest it. A loop through sampled blocks gives the discrete-time model
    at their period (x[k+1] = A x[k] + B u[k]; the state holds their float discrete state
    too), around the sample hit nearest ``at``."""
    if not outputs:
        raise GaitflowError("linearize: name at least one --output block.port", _CMD)
    picked = [_component(s) for s in outputs]
    ins = [_endpoint(diagram, s, "input") for s in inputs]
    outs = list(dict.fromkeys(_signal(diagram, *_endpoint(diagram, s, "output")) for s, _ in picked))
    lin_diagram, ext_names = _with_perturbations(diagram, ins, outs, _cut)
    system = CompiledSystem(lin_diagram)
    state_blocks = {system.blocks[i].name for i, sl in enumerate(system.state_slices) if sl is not None}
    sampled = _sampled_in_path(system, set(ext_names) | state_blocks, {e.block for e in outs} | state_blocks)
    period = 0
    if sampled:
        if trim:
            raise GaitflowError("linearize --trim: a loop through sampled blocks is linearised around the "
                                "state of a run (--at T), not trimmed", _CMD)
        period = math.lcm(*(system.groups[system.group_of[system.index[b]]].period_steps for b in sampled))
    n0 = int(round(float(at) / system.step))
    if period:
        n0 = int(round(n0 / period)) * period       # a hit of every sampled block in the loop
    ctx = system.new_context()
    integ = FIXED_STEP.get(system.diagram.settings.solver, FIXED_STEP["rk4"])(system.position_mask)
    if n0 and not period:   # the state a run reaches at step n0: the run's own step loop
        from gaitflow.solvers.simulate import Stepper
        stepper = Stepper(system, integ.name, None, log_every=n0 + 1)
        stepper.advance(n0)
        if stepper.status != "ok":
            raise GaitflowError(f"linearize --at {at:g}: the run did not reach it: {stepper.message}", _CMD)
        ctx = stepper.ctx
    elif n0:   # a sampled loop: the state just before the major step at n0 (its updates not yet made)
        _advance(system, ctx, integ, 0, n0)
    ext_index = [system.index[n] for n in ext_names]
    sizes = [int(np.prod(lin_diagram.signal_shape(Endpoint(n, "y")))) for n in ext_names]
    if period:
        lin = _discrete(system, ctx, integ, n0, period, ext_index, sizes, diagram.name)
    else:
        lin = _continuous(system, ctx, n0 * system.step, ext_index, sizes, diagram.name, trim, x0)
    lin.input_names = _names(lin_diagram, ins, sizes)
    lin.operating_point.notes += [f"sampled blocks in the loop: {', '.join(sampled)}; the model is discrete at "
                                  f"{period * system.step:g} s"] if period else []
    return _select(lin, [f"{system.log_points[[str(e) for e in outs].index(s)][0]}" + ("" if k is None else f"[{k}]")
                         for s, k in ((str(_signal(diagram, *_endpoint(diagram, s, "output"))), k)
                                      for s, k in picked)])


def _select(lin: Linearization, names: list[str]) -> Linearization:
    """Only the output rows asked for (a whole vector signal stands for all its rows)."""
    rows = []
    for name in names:
        hits = [i for i, n in enumerate(lin.output_names) if n == name or n.startswith(name + "[")]
        if not hits:
            raise GaitflowError(f"--output {name}: no such component", _CMD,
                                hint=f"outputs: {', '.join(lin.output_names)}")
        rows += [i for i in hits if i not in rows]
    if rows == list(range(lin.n_outputs)):
        return lin
    lin.C, lin.D = lin.C[rows], lin.D[rows]
    lin.output_names = [lin.output_names[i] for i in rows]
    lin.operating_point.y = lin.operating_point.y[rows]
    return lin


def _set_inputs(ctx, ext_index, sizes, u) -> None:
    k = 0
    for i, n in zip(ext_index, sizes):
        st = ctx.states[i]
        st.d["value"] = float(u[k]) if n == 1 and np.ndim(st.d["value"]) == 0 else u[k:k + n].copy()
        k += n


def _outputs(system, rows: list) -> np.ndarray:
    """The logged signals of the row a major step handed over (taken out of ``rows``), as
    one float vector."""
    parts = []
    for (_, _, shape), value in zip(system.log_points, rows.pop() if rows else ()):
        part = np.empty(shape)
        part[...] = value
        parts.append(part.reshape(-1))
    return np.concatenate(parts) if parts else np.zeros(0)


def _advance(system: CompiledSystem, ctx, integ, n0: int, n1: int) -> None:
    """Steps n0 .. n1 - 1 of a fixed-step run from a context that stands just before the
    major step at n0 (outputs, updates at their hits, the state advanced), ending just
    before the major step at n1: the one-period map of a sampled loop, whose state is
    taken before each hit's updates (solvers.simulate.Stepper stops after them)."""
    from gaitflow.solvers.simulate import sample_hits
    h = system.step
    every = [True] * len(system.groups)
    x = ctx.x

    def f(tt, xx):
        return system.deriv(tt, xx, ctx.states, ctx.held)

    for n in range(n0, n1):
        t = n * h
        uh = sample_hits(system, n)
        k1 = system.major(t, x, ctx.states, ctx.held, every if n == 0 else uh, uh, [], -1)
        x = integ.step(f, t, x, h, k1)
    ctx.x, ctx.t = x, n1 * h


def _continuous(system, ctx, t, ext_index, sizes, name, trim, x0) -> Linearization:
    every = [True] * len(system.groups)
    never = [False] * len(system.groups)
    rec: list = []   # the rows major hands over

    def evaluate(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _set_inputs(ctx, ext_index, sizes, u)
        dx = system.major(t, np.array(x, float), ctx.states, ctx.held, every, never, rec.append, 0)
        return np.array(dx, float), _outputs(system, rec)

    x = np.array(ctx.x if x0 is None else x0, float)
    u0 = np.zeros(sum(sizes))
    notes = []
    if trim and system.n_x:
        from scipy.optimize import least_squares
        sol = least_squares(lambda z: evaluate(z, u0)[0], x, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        x = sol.x
        if not sol.success:
            notes.append(f"trim did not converge: {sol.message}")
    dx0, y0 = evaluate(x, u0)
    A, B, C, D = _jacobians(lambda z, u: evaluate(z, u), x, u0, len(y0))
    evaluate(x, u0)   # leave the context at the operating point
    op = OperatingPoint(t, x, y0, trimmed=trim, residual=float(np.max(np.abs(dx0))) if system.n_x else 0.0,
                        notes=notes)
    return Linearization(A, B, C, D, None, state_names(system), [], _out_names(system),
                         operating_point=op, diagram=name)


def _jacobians(fn, z, u0, n_y):
    """Central differences of fn(z, u) -> (z' or dz/dt, y) in z and u."""
    n_z, n_u = len(z), len(u0)
    A, C = np.zeros((n_z, n_z)), np.zeros((n_y, n_z))
    for i in range(n_z):
        h = _STEP * max(abs(z[i]), 1.0)
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        fp, yp = fn(zp, u0)
        fm, ym = fn(zm, u0)
        A[:, i], C[:, i] = (fp - fm) / (2 * h), (yp - ym) / (2 * h)
    B, D = np.zeros((n_z, n_u)), np.zeros((n_y, n_u))
    for j in range(n_u):
        up, um = u0.copy(), u0.copy()
        up[j] += _STEP
        um[j] -= _STEP
        fp, yp = fn(z, up)
        fm, ym = fn(z, um)
        B[:, j], D[:, j] = (fp - fm) / (2 * _STEP), (yp - ym) / (2 * _STEP)
    return A, B, C, D


def _discrete_slots(system: CompiledSystem) -> list[tuple[int, str, tuple]]:
    """(block index, state key, shape) of every declared float discrete state of a
    sampled block: the discrete part of a sampled loop's state vector."""
    out = []
    for i, blk in enumerate(system.blocks):
        g = system.group_of[i]
        if g is None or not math.isfinite(system.groups[g].sample.period):
            continue
        for st in blk.state_decls:
            if st.dtype == "float":
                out.append((i, st.name, tuple(blk.state_shapes.get(st.name, ()))))
    return out


def _discrete(system, base, integ, n0, period, ext_index, sizes, name) -> Linearization:
    """x[k+1] = F(x[k], u[k]) over one sample period from the hit n0, differentiated."""
    slots = _discrete_slots(system)
    every = [True] * len(system.groups)
    rec: list = []   # the rows major hands over

    def pack(ctx) -> np.ndarray:
        parts = [np.asarray(ctx.x, float)]
        parts += [np.asarray(ctx.states[i].d[key], float).reshape(-1) for i, key, _ in slots]
        return np.concatenate(parts) if parts else np.zeros(0)

    def unpack(ctx, z) -> None:
        ctx.x = np.array(z[:system.n_x], float)
        k = system.n_x
        for i, key, shape in slots:
            n = int(np.prod(shape))
            v = z[k:k + n]
            old = ctx.states[i].d[key]
            ctx.states[i].d[key] = float(v[0]) if np.ndim(old) == 0 else np.array(v, float).reshape(np.shape(old))
            k += n

    def step(z, u):
        ctx = base.snapshot()
        unpack(ctx, z)
        _set_inputs(ctx, ext_index, sizes, u)
        from gaitflow.solvers.simulate import sample_hits
        oh = every if n0 == 0 else sample_hits(system, n0)
        system.major(n0 * system.step, ctx.x, ctx.states, ctx.held, oh, [False] * len(system.groups), rec.append, 0)
        y = _outputs(system, rec)
        _advance(system, ctx, integ, n0, n0 + period)
        return pack(ctx), y

    z0 = pack(base)
    u0 = np.zeros(sum(sizes))
    z1, y0 = step(z0, u0)
    A, B, C, D = _jacobians(step, z0, u0, len(y0))
    names = state_names(system)
    for i, key, shape in slots:
        n = int(np.prod(shape))
        blk = system.blocks[i].name
        names += [f"{blk}.{key}"] if n == 1 else [f"{blk}.{key}[{k}]" for k in range(n)]
    op = OperatingPoint(n0 * system.step, z0, y0, residual=float(np.max(np.abs(z1 - z0))) if len(z0) else 0.0)
    return Linearization(A, B, C, D, period * system.step, names, [], _out_names(system),
                         operating_point=op, diagram=name)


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
