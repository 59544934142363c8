"""The footfall diagram (Hildebrand's gait diagram): one bar per leg over time, dark while
the foot is on the ground (stance), light while it swings; a jammed leg (state 3 of the
paper's Figure 4) is marked red. Read from gait.contact and gait.leg_state.
"""
from __future__ import annotations

import numpy as np

from gaitflow.viz.recording import Recording

STANCE, SWING, JAMMED = "#2b2b2b", "#e4e4e4", "#d62728"


def runs_of(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(start, stop), ...] index ranges where a boolean series is true (stop exclusive)."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(edges[0::2], edges[1::2]))


def draw_footfall(ax, rec: Recording, start: float | None = None, end: float | None = None) -> None:
    """Draw the footfall diagram of a run on a matplotlib axes."""
    rec.require("gait.contact")
    t = rec.t
    contact = rec.get("gait.contact").astype(bool)
    state = rec.get("gait.leg_state")
    names = rec.leg_names
    lo = t[0] if start is None else start
    hi = t[-1] if end is None else end
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    n = contact.shape[1]
    for i in range(n):
        y = n - 1 - i                     # first leg on top
        ax.broken_barh([(lo, hi - lo)], (y - 0.36, 0.72), facecolors=SWING, edgecolors="none")
        bars = [(t[a], (t[b - 1] - t[a]) + dt) for a, b in runs_of(contact[:, i])]
        ax.broken_barh(bars, (y - 0.36, 0.72), facecolors=STANCE, edgecolors="none")
        if state is not None:
            jams = [(t[a], (t[b - 1] - t[a]) + dt) for a, b in runs_of(state[:, i] == 3)]
            if jams:
                ax.broken_barh(jams, (y - 0.36, 0.72), facecolors=JAMMED, edgecolors="none")
    ax.set_yticks(range(n))
    ax.set_yticklabels(list(reversed(names[:n])))
    ax.set_ylim(-0.6, n - 0.05)               # a band above the bars for the gait names
    ax.set_xlim(lo, hi)
    ax.set_xlabel("time [s]")
    gait = rec.get("gait.gait")
    if gait is not None and rec.creature is not None:
        gaits = [g.name for g in rec.creature.gaits]
        g = np.asarray(gait, float)
        # where the gait changes, a thin line and the new gait's name above the bars
        marks = [0] + list(np.flatnonzero(np.abs(np.diff(np.round(g))) > 0) + 1)
        for k in marks:
            if not lo <= t[k] <= hi:
                continue
            if k:
                ax.axvline(t[k], color="#1f77b4", lw=1.0, ls="--")
            gi = int(np.clip(round(g[k]), 0, len(gaits) - 1))
            ax.text(t[k], n - 0.6, " " + gaits[gi], color="#1f77b4", fontsize=8, va="bottom", ha="left")


def plot_footfall(rec: Recording, start: float | None = None, end: float | None = None, figsize=None):
    """A figure with the footfall diagram (returns the matplotlib Figure)."""
    from gaitflow.viz.mpl import pyplot
    plt = pyplot()
    n = len(rec.leg_names)
    fig, ax = plt.subplots(figsize=figsize or (8.0, 0.42 * n + 1.2))
    draw_footfall(ax, rec, start, end)
    from matplotlib.patches import Patch
    handles = [Patch(color=STANCE, label="stance"), Patch(color=SWING, label="swing")]
    state = rec.get("gait.leg_state")
    if state is not None and np.any(state == 3):
        handles.append(Patch(color=JAMMED, label="jammed"))
    ax.legend(handles=handles, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize=8, frameon=False,
              borderaxespad=0.1)
    ax.set_title(f"{rec.name}: footfalls", loc="left", fontsize=10)
    fig.tight_layout()
    return fig
