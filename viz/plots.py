"""Plots of recorded signals (matplotlib, off-screen): PNG and SVG."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def load_run(run_dir: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict]:
    run_dir = Path(run_dir)
    with np.load(run_dir / "signals.npz") as data:
        arrays = {k: data[k] for k in data.files}
    summary = json.loads((run_dir / "summary.json").read_text())
    return arrays.pop("t"), arrays, summary


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_signals(run_dir: str | Path, out_dir: str | Path | None = None, max_signals: int = 12) -> list[Path]:
    """One panel per logged signal (vectors as several lines), written as signals.png/.svg."""
    from gaitflow.solvers.simulate import atomic_write
    t, signals, summary = load_run(run_dir)
    out_dir = Path(out_dir or run_dir)
    names = list(signals)[:max_signals]
    if not names or len(t) < 2:
        return []
    plt = _pyplot()
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.9 * len(names) + 0.6), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        y = signals[name].reshape(len(t), -1)
        for j in range(min(y.shape[1], 8)):
            ax.plot(t, y[:, j], lw=1.4, label=f"[{j}]" if y.shape[1] > 1 else None)
        ax.set_ylabel(name, fontsize=8)
        ax.grid(alpha=0.3)
        if y.shape[1] > 1:
            ax.legend(fontsize=7, ncol=min(y.shape[1], 8), loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{summary['diagram']}  ({summary['settings']['solver']}, h = {summary['settings']['step']:g} s)",
                 fontsize=10)
    fig.tight_layout()
    written = []
    for ext in ("png", "svg"):
        path = out_dir / f"signals.{ext}"
        atomic_write(path, lambda fh, ext=ext: fig.savefig(fh, format=ext, dpi=110), binary=True)
        written.append(path)
    plt.close(fig)
    return written
