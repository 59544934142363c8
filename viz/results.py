"""Plots of runs held in memory (a notebook's ``result.plot([...])``): several signals of
one run, one signal of several runs overlaid, and XY plots. Each returns the matplotlib
Figure, which Jupyter shows. :class:`Run` is the Result that ``gaitflow.simulate`` returns:
a :class:`~gaitflow.solvers.simulate.Result` that can draw itself."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitflow.solvers.simulate import Result
from gaitflow.viz.mpl import pyplot


class Run(Result):
    """A Result with pictures: ``run.plot([...])`` and ``run.plot_xy(x, y)``."""

    label: str | None = None

    @classmethod
    def of(cls, result: Result) -> Run:
        run = cls.__new__(cls)
        run.__dict__.update(vars(result))
        return run

    def plot(self, signals, *, others=(), **kw):
        """Signals against time (``others``: more runs overlaid): a matplotlib Figure."""
        return plot_results([self, *others] if others else self, signals, **kw)

    def plot_xy(self, x: str, y: str, *, others=(), **kw):
        """y against x (a phase portrait): a matplotlib Figure."""
        return plot_xy([self, *others] if others else self, x, y, **kw)


def _runs(results) -> list:
    return list(results) if isinstance(results, (list, tuple)) else [results]


def _label(result, many: bool, index: int) -> str:
    name = getattr(result, "label", None) or result.diagram.name
    return f"{name} #{index + 1}" if many and not getattr(result, "label", None) else name


def plot_results(results, signals: str | Sequence[str], *, separate: bool = False, ax=None,
                 title: str | None = None, figsize=(8, 4)):
    """Signals against time: every signal of every run on one axes (``separate``: one
    axes per signal). Vector signals draw one line per component (``block.port[k]``
    picks one)."""
    plt = pyplot()
    runs = _runs(results)
    names = [signals] if isinstance(signals, str) else list(signals)
    if ax is None:
        rows = len(names) if separate else 1
        fig, axes = plt.subplots(rows, 1, figsize=(figsize[0], figsize[1] * (0.6 * rows + 0.4) if separate else figsize[1]),
                                 sharex=True, squeeze=False)
        axes = list(axes[:, 0])
    else:
        fig, axes = ax.figure, [ax]
    for k, name in enumerate(names):
        target = axes[k] if separate else axes[0]
        for i, r in enumerate(runs):
            y = _signal(r, name)
            prefix = f"{_label(r, len(runs) > 1, i)}: " if len(runs) > 1 else ""
            cols = y.reshape(len(r.t), -1)
            for j in range(cols.shape[1]):
                suffix = f"[{j}]" if cols.shape[1] > 1 else ""
                target.plot(r.t, cols[:, j], lw=1.4, label=f"{prefix}{name}{suffix}")
        target.grid(alpha=0.3)
        target.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time [s]")
    if title or len(runs) == 1:
        axes[0].set_title(title or runs[0].diagram.name)
    fig.tight_layout()
    return fig


def plot_xy(results, x: str, y: str, *, ax=None, title: str | None = None, figsize=(5.5, 5)):
    """y against x (a phase portrait, a path on the ground) for one run or several."""
    plt = pyplot()
    runs = _runs(results)
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    else:
        fig = ax.figure
    for i, r in enumerate(runs):
        ax.plot(_signal(r, x).reshape(-1), _signal(r, y).reshape(-1), lw=1.4,
                label=_label(r, len(runs) > 1, i))
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(alpha=0.3)
    if len(runs) > 1:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{y} against {x}")
    fig.tight_layout()
    return fig


def _signal(result, name: str) -> np.ndarray:
    """``block.port`` or ``block.port[k]`` (one component of a vector signal)."""
    if name.endswith("]") and "[" in name:
        base, index = name[:-1].split("[", 1)
        return np.asarray(result[base]).reshape(len(result.t), -1)[:, int(index)]
    return np.asarray(result[name])
