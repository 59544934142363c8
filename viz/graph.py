"""A picture of a block diagram, laid out left to right like the paper's Figure 2.

    from gaitflow.diagrams.model.loader import load_diagram
    draw_diagram(DiagramGraph.from_diagram(load_diagram("dog_walk")), "dog_walk.svg")

Blocks are boxes with their name, type and port names (inputs on the left edge, outputs
on the right); connections are arrows from an output port to an input port; the blocks
of a subsystem (named ``sub.inner`` once flattened) sit in a shaded group labelled with
the subsystem's name.

Layout (a small Sugiyama layering, no graphviz needed):

1. Direction. A connection out of an output that feeds through (depends directly on the
   block's inputs) always points right; together these form no loop (the diagram builder
   refuses algebraic loops). A connection out of a state or sampled output points right
   too unless that would close a loop: then it is a feedback arrow, drawn returning
   underneath. Outputs of sampled blocks are placed before those of integrating blocks,
   so the loops close through the integrated state (the ``s`` going back from the body
   to the controllers in Figure 2).
2. Columns: the longest path from the blocks that nothing feeds.
3. Order within a column: a few sweeps of the barycentre heuristic, which keeps arrows short
   and crossings few; a subsystem's blocks are kept together.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import numpy as np


@dataclass
class BlockBox:
    name: str
    type_name: str
    inputs: list[str]
    outputs: list[str]
    feeds_through: list[bool]          # per output: depends directly on an input
    integrates: bool = False           # has a continuous state (an integrator, the body)

    @property
    def group(self) -> str:
        return self.name.rsplit(".", 1)[0] if "." in self.name else ""


@dataclass
class DiagramGraph:
    """What the picture needs of a diagram: boxes and port-to-port connections."""

    name: str
    blocks: dict[str, BlockBox]
    connections: list[tuple[str, str, str, str]]        # (src block, out port, dst block, in port)
    # filled by layout()
    column: dict[str, int] = field(default_factory=dict)
    row: dict[str, float] = field(default_factory=dict)
    feedback: set = field(default_factory=set)          # indices into connections

    @classmethod
    def from_diagram(cls, diagram) -> DiagramGraph:
        """From a built gaitflow.diagrams Diagram (load_diagram)."""
        boxes = {}
        for name, blk in diagram.blocks.items():
            outs = [p.name for p in blk.output_ports]
            try:
                integrates = blk.initial_continuous_state() is not None
            except Exception:          # a block that needs its shapes bound first: no matter here
                integrates = False
            boxes[name] = BlockBox(name, blk.type_name, [p.name for p in blk.input_ports], outs,
                                   [bool(blk.feeds_through(i)) for i in range(len(outs))], integrates)
        conns = [(c.src.block, c.src.port, c.dst.block, c.dst.port) for c in diagram.connections]
        return cls(diagram.name, boxes, conns)

    # ---- layout -------------------------------------------------------------------------
    def layout(self, sweeps: int = 6) -> DiagramGraph:
        names = list(self.blocks)
        dag = nx.DiGraph()
        dag.add_nodes_from(names)
        optional = []
        for i, (sb, sp, db, _dp) in enumerate(self.connections):
            if sb == db:
                self.feedback.add(i)
                continue
            box = self.blocks[sb]
            ft = box.feeds_through[box.outputs.index(sp)] if sp in box.outputs else True
            if ft:
                dag.add_edge(sb, db)
            else:
                optional.append(i)
        # sampled outputs before integrated ones: the loop is closed by the state (s in Figure 2)
        optional.sort(key=lambda i: (self.blocks[self.connections[i][0]].integrates, i))
        for i in optional:
            sb, _, db, _ = self.connections[i]
            if dag.has_edge(sb, db):
                continue
            if nx.has_path(dag, db, sb):
                self.feedback.add(i)
            else:
                dag.add_edge(sb, db)
        # a feedthrough edge can still be "backward" only when the builder let a loop
        # through; draw such edges as feedback rather than fail
        while not nx.is_directed_acyclic_graph(dag):
            u, v = nx.find_cycle(dag)[-1][:2]
            dag.remove_edge(u, v)
            self.feedback.update(i for i, c in enumerate(self.connections) if (c[0], c[2]) == (u, v))
        col = {}
        for n in nx.topological_sort(dag):
            preds = list(dag.predecessors(n))
            col[n] = 1 + max(col[p] for p in preds) if preds else 0
        # pull sinks with no successors next to their sources, not to the far left
        for n in reversed(list(nx.topological_sort(dag))):
            succ = list(dag.successors(n))
            if succ and not list(dag.predecessors(n)):
                col[n] = min(col[s] for s in succ) - 1
        self.column = col
        columns: dict[int, list[str]] = {}
        for n in names:                       # first guess: file order
            columns.setdefault(col[n], []).append(n)
        neighbours = nx.Graph(dag.to_undirected())
        for i in self.feedback:
            sb, _, db, _ = self.connections[i]
            if sb != db:
                neighbours.add_edge(sb, db)
        pos = {n: float(k) for c in columns.values() for k, n in enumerate(c)}
        keys = sorted(columns)
        for sweep in range(sweeps):
            order = keys if sweep % 2 == 0 else keys[::-1]
            for c in order:
                members = columns[c]

                def bary(n):
                    nb = [pos[m] for m in neighbours.neighbors(n) if col[m] != c]
                    return float(np.mean(nb)) if nb else pos[n]
                snapshot = list(members)          # (list.sort empties the list while it sorts)
                keys_now = {n: (self._group_key(n, snapshot, bary), bary(n)) for n in snapshot}
                members.sort(key=keys_now.__getitem__)
                for k, n in enumerate(members):
                    pos[n] = float(k) - 0.5 * (len(members) - 1)
        self.columns = columns
        return self

    def _group_key(self, n, members, bary) -> float:
        """Keep a subsystem's blocks together: they sort by their group's mean barycentre."""
        g = self.blocks[n].group
        if not g:
            return bary(n)
        same = [m for m in members if self.blocks[m].group == g]
        return float(np.mean([bary(m) for m in same]))


# ---- drawing --------------------------------------------------------------------------------
BOX_W, PORT_H, HEAD_H, COL_GAP, ROW_GAP = 2.5, 0.26, 0.52, 1.7, 0.45
COLORS = {"box": "#f7f3e8", "edge": "#8a7a5a", "head": "#e8dfc6", "wire": "#3b6ea5", "back": "#b0413e",
          "group": "#e9f0f8", "group_edge": "#9db4cf"}


def _box_height(box: BlockBox) -> float:
    return HEAD_H + PORT_H * max(len(box.inputs), len(box.outputs), 1) + 0.12


def draw_diagram(graph: DiagramGraph, path: str | Path | None = None, title: str | None = None):
    """Draw the diagram; write it to ``path`` (.svg, .png or .pdf) when given. Returns the Figure."""
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, PathPatch
    from matplotlib.path import Path as MPath

    from gaitflow.viz.mpl import pyplot
    plt = pyplot()
    if not graph.column:
        graph.layout()
    # geometry: x by column, y stacked within a column (top to bottom)
    xy: dict[str, tuple[float, float, float]] = {}           # name -> (x_left, y_top, height)
    cols = sorted(graph.columns)
    heights = {c: sum(_box_height(graph.blocks[n]) for n in graph.columns[c])
               + ROW_GAP * (len(graph.columns[c]) - 1) for c in cols}
    total_h = max(heights.values()) if heights else 1.0
    c0 = cols[0] if cols else 0
    for c in cols:
        y = 0.5 * (total_h + heights[c])
        x = (c - c0) * (BOX_W + COL_GAP)
        prev_group = None
        for n in graph.columns[c]:
            h = _box_height(graph.blocks[n])
            g = graph.blocks[n].group
            if prev_group is not None and g != prev_group and (g or prev_group):
                y -= 0.25          # room for a group's frame
            xy[n] = (x, y, h)
            y -= h + ROW_GAP
            prev_group = g
    width = (len(cols) - 1) * (BOX_W + COL_GAP) + BOX_W if cols else BOX_W
    bottom = min((v[1] - v[2] for v in xy.values()), default=0.0)
    top = max((v[1] for v in xy.values()), default=1.0)
    n_back = len(graph.feedback)
    # one lane under the diagram per output that feeds back (its arrows share it)
    lanes: dict[tuple[str, str], int] = {}
    for i in sorted(graph.feedback):
        sb, sp = graph.connections[i][:2]
        lanes.setdefault((sb, sp), len(lanes) + 1)
    back_room = 0.35 + 0.12 * len(lanes)
    fig_w = max(6.0, 0.72 * width + 1.0)
    fig_h = max(3.0, 0.72 * (top - bottom + back_room) + 1.0)
    fig, ax = plt.subplots(figsize=(fig_w, fig_h))
    ax.set_xlim(-0.8, width + 0.8)
    ax.set_ylim(bottom - back_room - 0.4, top + 0.7)
    ax.set_aspect("equal")
    ax.axis("off")

    # groups (subsystems): a shaded frame around their blocks
    groups: dict[str, list[str]] = {}
    for n, b in graph.blocks.items():
        if b.group:
            groups.setdefault(b.group, []).append(n)
    for g, members in groups.items():
        x0 = min(xy[m][0] for m in members) - 0.18
        x1 = max(xy[m][0] for m in members) + BOX_W + 0.18
        y1 = max(xy[m][1] for m in members) + 0.36
        y0 = min(xy[m][1] - xy[m][2] for m in members) - 0.14
        ax.add_patch(FancyBboxPatch((x0, y0), x1 - x0, y1 - y0, boxstyle="round,pad=0.02,rounding_size=0.15",
                                    fc=COLORS["group"], ec=COLORS["group_edge"], lw=1.0, zorder=0))
        ax.text(x0 + 0.1, y1 - 0.05, g, fontsize=7.5, color="#4a6a90", va="top", style="italic", zorder=1)

    def port_y(n, side, port):
        x, y, h = xy[n]
        b = graph.blocks[n]
        ports = b.inputs if side == "in" else b.outputs
        k = ports.index(port) if port in ports else 0
        return y - HEAD_H - PORT_H * (k + 0.5)

    # boxes
    for n, b in graph.blocks.items():
        x, y, h = xy[n]
        ax.add_patch(FancyBboxPatch((x, y - h), BOX_W, h, boxstyle="round,pad=0.0,rounding_size=0.08",
                                    fc=COLORS["box"], ec=COLORS["edge"], lw=1.1, zorder=2))
        ax.add_patch(FancyBboxPatch((x, y - HEAD_H + 0.02), BOX_W, HEAD_H - 0.02,
                                    boxstyle="round,pad=0.0,rounding_size=0.08", fc=COLORS["head"], ec="none",
                                    zorder=2.1))
        short = n.rsplit(".", 1)[-1]
        ax.text(x + 0.5 * BOX_W, y - 0.17, short, ha="center", va="center", fontsize=8.5, weight="bold", zorder=3)
        ax.text(x + 0.5 * BOX_W, y - 0.39, b.type_name, ha="center", va="center", fontsize=6.2, color="#555555",
                zorder=3)
        for p in b.inputs:
            ax.text(x + 0.07, port_y(n, "in", p), p, ha="left", va="center", fontsize=6.3, zorder=3)
        for p in b.outputs:
            ax.text(x + BOX_W - 0.07, port_y(n, "out", p), p, ha="right", va="center", fontsize=6.3, zorder=3)

    # connections
    for i, (sb, sp, db, dp) in enumerate(graph.connections):
        x1 = xy[sb][0] + BOX_W
        y1 = port_y(sb, "out", sp)
        x2 = xy[db][0]
        y2 = port_y(db, "in", dp)
        if i in graph.feedback or x2 <= x1:
            # out to the right, down under the diagram, back left, up into the input
            yb = bottom - 0.25 - 0.12 * lanes.get((sb, sp), 1)
            verts = [(x1, y1), (x1 + 0.35, y1), (x1 + 0.35, yb), (x1 + 0.2, yb), (x2 - 0.2, yb),
                     (x2 - 0.35, yb), (x2 - 0.35, y2), (x2, y2)]
            codes = [MPath.MOVETO, MPath.CURVE4, MPath.CURVE4, MPath.CURVE4, MPath.LINETO, MPath.CURVE4,
                     MPath.CURVE4, MPath.CURVE4]
            color, style = COLORS["back"], "-"
        else:
            dx = 0.45 * (x2 - x1)
            verts = [(x1, y1), (x1 + dx, y1), (x2 - dx, y2), (x2, y2)]
            codes = [MPath.MOVETO, MPath.CURVE4, MPath.CURVE4, MPath.CURVE4]
            color, style = COLORS["wire"], "-"
        ax.add_patch(PathPatch(MPath(verts, codes), fc="none", ec=color, lw=0.8, alpha=0.75, ls=style, zorder=1.5))
        ax.add_patch(FancyArrowPatch((x2 - 0.12, y2), (x2, y2), arrowstyle="-|>", mutation_scale=7, color=color,
                                     lw=0.8, zorder=1.6))
    ax.set_title(title or f"{graph.name}: {len(graph.blocks)} blocks, {len(graph.connections)} connections"
                 + (f" ({n_back} feedback, red)" if n_back else ""), fontsize=10, loc="left")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def save_figure(fig, path: str | Path, dpi: int = 150) -> Path:
    from gaitflow.solvers.files import atomic_write
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "svg", dpi=dpi)
    atomic_write(path, lambda fh: fh.write(buf.getvalue()), binary=True)
    return path


def write_graph(diagram, out_dir: str | Path, formats=("svg", "png"), stem: str = "diagram") -> list[Path]:
    """Lay out and draw a built Diagram to ``out_dir/<stem>.<fmt>`` for each format."""
    from gaitflow.viz.mpl import pyplot
    fig = draw_diagram(DiagramGraph.from_diagram(diagram).layout())
    out = [save_figure(fig, Path(out_dir) / f"{stem}.{fmt}") for fmt in formats]
    pyplot().close(fig)
    return out
