"""Plots of a sweep's table: a metric over one axis, a heat map over two, variants side by side.

They read the table a sweep wrote (``results.parquet`` / ``results.csv`` and
``sweep.json``), never the runs. Each figure pools what it does not show: the seeds,
and any axis that is neither plotted nor grouped by (its spread shows as a band or an
error bar). A boolean metric (``fell``) is shown as the fraction of runs where it held.
Runs that failed are left out of the figures and counted in the titles.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.values import hashable as _key
from gaitflow.sweeps.table import SweepTable, read_table
from gaitflow.viz.mpl import pyplot


def _save(fig, out: str | Path, dpi: int = 110) -> Path:
    from gaitflow.solvers.files import atomic_write
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format=out.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    pyplot().close(fig)
    atomic_write(out, lambda fh: fh.write(buf.getvalue()), binary=True)
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _is_bool(table: SweepTable, metric: str) -> bool:
    kind = table.manifest.get("column_kinds", {}).get(metric)
    if kind:
        return kind == "bool"
    vals = [v for v in table.column(metric) if v is not None]
    return bool(vals) and all(isinstance(v, bool) for v in vals)


def _label(table: SweepTable, metric: str) -> str:
    path = table.manifest.get("metrics", {}).get(metric, metric)
    name = metric if path == metric else f"{metric} ({path})"
    return f"{name}: fraction of runs" if _is_bool(table, metric) else name


def _failed_note(stats) -> str:
    failed = sum(s.n_failed for s in stats)
    return f"  [{failed} failed run{'s' if failed != 1 else ''} left out]" if failed else ""


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values) and bool(values)


def plot_heatmap(table: SweepTable, metric: str, x: str, y: str, out: str | Path, variant: str | None = None,
                 title: str | None = None) -> Path:
    """The metric's mean over a grid of two axes; one panel per variant."""
    plt = pyplot()
    variants = [variant] if variant else table.values("variant")
    xs, ys = table.values(x), table.values(y)
    boolean = _is_bool(table, metric)
    stats = table.aggregate(metric, ["variant", x, y])
    grids = []
    for v in variants:
        grid = np.full((len(ys), len(xs)), np.nan)
        failed = np.zeros((len(ys), len(xs)), int)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                s = stats.get((v, _key(xv), _key(yv)))
                if s is not None:
                    grid[i, j] = s.mean
                    failed[i, j] = s.n_failed
        grids.append((v, grid, failed))
    finite = np.concatenate([g[np.isfinite(g)] for _, g, _ in grids]) if grids else np.array([])
    vmin, vmax = (0.0, 1.0) if boolean else ((float(finite.min()), float(finite.max())) if finite.size else (0, 1))
    if vmin == vmax:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    cmap = plt.get_cmap("Reds" if boolean else "viridis").with_extremes(bad="#d9d9d9")
    n = len(grids)
    w = max(3.2, 0.55 * len(xs) + 1.6)
    h = max(2.6, 0.42 * len(ys) + 1.3)
    fig, axes = plt.subplots(1, n, figsize=(w * n + 1.2, h), squeeze=False, sharey=True)
    image = None
    annotate = len(xs) <= 16 and len(ys) <= 16
    for ax, (v, grid, failed) in zip(axes[0], grids):
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax,
                          interpolation="nearest")
        ax.set_xticks(range(len(xs)), [_fmt(t) for t in xs], rotation=45 if len(xs) > 6 else 0, fontsize=8)
        ax.set_yticks(range(len(ys)), [_fmt(t) for t in ys], fontsize=8)
        ax.set_xlabel(x)
        if ax is axes[0][0]:
            ax.set_ylabel(y)
        if n > 1:
            ax.set_title(v, fontsize=10)
        if annotate:
            for i in range(len(ys)):
                for j in range(len(xs)):
                    val = grid[i, j]
                    if np.isfinite(val):
                        frac = (val - vmin) / (vmax - vmin)
                        ax.text(j, i, f"{val:.2g}", ha="center", va="center", fontsize=6.5,
                                color="white" if frac > 0.6 else "black")
                    elif failed[i, j]:
                        ax.text(j, i, "x", ha="center", va="center", fontsize=8, color="#555555")
    cbar = fig.colorbar(image, ax=axes[0].tolist(), shrink=0.9, pad=0.02)
    cbar.set_label(_label(table, metric), fontsize=8)
    name = table.manifest.get("experiment", "sweep")
    fig.suptitle(title or f"{name}: {metric} over {x} and {y}" + _failed_note(stats.values()), fontsize=10)
    return _save(fig, out)


def plot_line(table: SweepTable, metric: str, x: str, out: str | Path, by: str | None = None,
              title: str | None = None) -> Path:
    """The metric's mean over one axis, one line per value of ``by`` (default: the
    variants), with the spread (min to max) over what is pooled as a band."""
    plt = pyplot()
    if by is None and len(table.values("variant")) > 1:
        by = "variant"
    groups = table.values(by) if by else [None]
    xs = table.values(x)
    numeric = _numeric(xs)
    stats = table.aggregate(metric, ([by] if by else []) + [x])
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    pos = np.asarray(xs, float) if numeric else np.arange(len(xs))
    for g in groups:
        key = (lambda xv: (_key(g), _key(xv))) if by else (lambda xv: (_key(xv),))
        s = [stats.get(key(xv)) for xv in xs]
        mean = np.array([t.mean if t else np.nan for t in s])
        lo = np.array([t.min if t else np.nan for t in s])
        hi = np.array([t.max if t else np.nan for t in s])
        line, = ax.plot(pos, mean, marker="o", ms=3.5, lw=1.6, label=f"{by} = {_fmt(g)}" if by else None)
        if np.any(np.isfinite(hi - lo) & (hi > lo)):
            ax.fill_between(pos, lo, hi, color=line.get_color(), alpha=0.18, lw=0)
    if not numeric:
        ax.set_xticks(pos, [_fmt(v) for v in xs])
    ax.set_xlabel(x)
    ax.set_ylabel(_label(table, metric), fontsize=9)
    ax.grid(alpha=0.3)
    if by:
        ax.legend(fontsize=8, title=None, frameon=False)
    name = table.manifest.get("experiment", "sweep")
    ax.set_title(title or f"{name}: {metric} over {x}" + _failed_note(stats.values()), fontsize=10)
    return _save(fig, out)


def plot_variants(table: SweepTable, metrics: list[str], out: str | Path, by: str | None = None,
                  title: str | None = None, log: bool | list[str] = False) -> Path:
    """Variants side by side: one panel per metric, a bar per variant (mean, with the
    standard deviation over the pooled runs, and its value on top), in groups by ``by``
    (an axis). ``log``: True, or the metrics whose panel has a logarithmic scale."""
    plt = pyplot()
    variants = table.values("variant")
    groups = table.values(by) if by else [None]
    n = len(metrics)
    fig, axes = plt.subplots(1, n, figsize=(max(3.0, 1.0 + 0.55 * len(variants) * len(groups)) * n, 3.6),
                             squeeze=False)
    width = 0.8 / max(1, len(variants))
    colors = plt.get_cmap("tab10").colors
    notes = []
    for ax, metric in zip(axes[0], metrics):
        stats = table.aggregate(metric, ["variant"] + ([by] if by else []))
        for k, v in enumerate(variants):
            means, errs = [], []
            for g in groups:
                s = stats.get((_key(v), _key(g)) if by else (_key(v),))
                means.append(s.mean if s else np.nan)
                errs.append(s.std if s and s.n > 1 else 0.0)
            pos = np.arange(len(groups)) + (k - (len(variants) - 1) / 2) * width
            logged = log is True or (isinstance(log, list) and metric in log)
            heights = np.nan_to_num(means, nan=0.0)
            ax.bar(pos, heights, width * 0.92, yerr=errs, capsize=2.5,
                   color=colors[k % len(colors)], label=v, error_kw={"lw": 0.8})
            for p, m in zip(pos, means):
                text = f"{m:.2g}" if math.isfinite(m) else "n/a"
                ax.annotate(text, (p, m if math.isfinite(m) and (m > 0 or not logged) else 0),
                            xytext=(0, 2), textcoords="offset points", ha="center", va="bottom", fontsize=7)
        if log is True or (isinstance(log, list) and metric in log):
            ax.set_yscale("symlog", linthresh=_linthresh(table, metric))
        ax.margins(y=0.12)
        ax.set_xticks(range(len(groups)), [_fmt(g) for g in groups] if by else [""])
        if by:
            ax.set_xlabel(by)
        ax.set_title(_label(table, metric), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
        notes.append(_failed_note(stats.values()))
    handles, labels = axes[0][0].get_legend_handles_labels()
    name = table.manifest.get("experiment", "sweep")
    fig.suptitle(title or f"{name}: variants" + next((s for s in notes if s), ""), fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.legend(handles, labels, loc="upper right", ncol=len(labels), fontsize=8, frameon=False)
    return _save(fig, out)


def _linthresh(table: SweepTable, metric: str) -> float:
    """Where a symmetric-log axis turns linear: below the smallest positive value."""
    vals = [abs(v) for v in table.column(metric) if isinstance(v, (int, float)) and not isinstance(v, bool) and v]
    return 10 ** math.floor(math.log10(min(vals))) if vals else 1.0


def plot(table: SweepTable, spec: dict, out: str | Path) -> Path:
    """One figure from a plot spec: {kind: heatmap|line|variants, metrics: [...], x, y, by, ...}."""
    kind, metrics = spec["kind"], list(spec["metrics"])
    for name in [spec.get("x"), spec.get("y"), spec.get("by")]:
        if name and name not in table.columns and table.rows and name not in table.rows[0]:
            from gaitflow.blocks.framework.errors import GaitflowError
            raise GaitflowError(f"the table has no column {name!r}", hint=f"columns: {', '.join(table.columns)}")
    for m in metrics:
        if table.rows and m not in table.rows[0]:
            from gaitflow.blocks.framework.errors import GaitflowError
            raise GaitflowError(f"the table has no metric {m!r}", hint=f"metrics: {', '.join(table.metrics)}")
    if kind == "heatmap":
        return plot_heatmap(table, metrics[0], spec["x"], spec["y"], out, spec.get("variant"), spec.get("title"))
    if kind == "line":
        return plot_line(table, metrics[0], spec["x"], out, spec.get("by"), spec.get("title"))
    if kind == "variants":
        return plot_variants(table, metrics, out, spec.get("by"), spec.get("title"), spec.get("log", False))
    raise ValueError(f"unknown plot kind {kind!r}")


def plot_experiment(out_dir: str | Path, specs: list[dict] | None = None) -> list[Path]:
    """The plots an experiment asks for (its ``plots:``), into ``out_dir/plots/``."""
    out_dir = Path(out_dir)
    table = read_table(out_dir)
    specs = specs if specs is not None else table.manifest.get("plots", [])
    from gaitflow.solvers.output import safe_name
    # a file name from the experiment file: one plain name inside plots/, never a path
    return [plot(table, spec, out_dir / "plots" / safe_name(spec["file"], "plot.png")) for spec in specs]
