"""Plots of recorded signals (matplotlib, off-screen): PNG and SVG."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaitflow.viz.mpl import pyplot


def load_run(run_dir: str | Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict]:
    run_dir = Path(run_dir)
    with np.load(run_dir / "signals.npz") as data:
        arrays = {k: data[k] for k in data.files}
    summary = json.loads((run_dir / "summary.json").read_text())
    return arrays.pop("t"), arrays, summary


def plot_signals(run_dir: str | Path, out_dir: str | Path | None = None, max_signals: int = 12) -> list[Path]:
    """One panel per logged signal (vectors as several lines), written as signals.png/.svg."""
    from gaitflow.solvers.files import atomic_write
    t, signals, summary = load_run(run_dir)
    out_dir = Path(out_dir or run_dir)
    names = list(signals)[:max_signals]
    if not names or len(t) < 2:
        return []
    plt = pyplot()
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


# ---- figures of a locomotion run ---------------------------------------------------------
# Each takes a Recording and returns a matplotlib Figure, or None when the run did not log
# what the figure needs. plot_run writes them all.
def _save_figure(fig, path: Path, dpi: int = 110) -> Path:
    import io

    from gaitflow.solvers.files import atomic_write
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip("."), dpi=dpi)
    atomic_write(path, lambda fh: fh.write(buf.getvalue()), binary=True)
    return path


def _gait_marks(ax, rec) -> None:
    """Thin vertical lines where the gait switches (gait.gait crosses a half)."""
    g = rec.get("gait.gait")
    if g is None:
        return
    g = np.round(np.asarray(g, float))
    for k in np.flatnonzero(np.diff(g) != 0) + 1:
        ax.axvline(rec.t[k], color="#999999", lw=0.8, ls=":")


def fig_speed_heading(rec):
    """Speed |c_dot_xy| and heading (yaw) against the command (v_d, yaw_d)."""
    c_dot, rpy = rec.get("body.c_dot"), rec.get("body.rpy")
    if c_dot is None or rpy is None:
        return None
    plt = pyplot()
    t = rec.t
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(t, np.hypot(c_dot[:, 0], c_dot[:, 1]), lw=1.3, label="speed")
    v_d = rec.get("v_d")
    if v_d is not None:
        v_d = np.asarray(v_d, float).reshape(len(t), -1)
        a1.plot(t, np.hypot(v_d[:, 0], v_d[:, 1]) if v_d.shape[1] > 1 else np.abs(v_d[:, 0]), "--", lw=1.3,
                color="k", label="command")
    a1.set_ylabel("speed [m/s]")
    a1.legend(fontsize=8, loc="lower right")
    yaw = np.degrees(np.unwrap(rpy[:, 2]))
    a2.plot(t, yaw, lw=1.3, label="heading (yaw)")
    yaw_d = rec.get("yaw_d")
    if yaw_d is not None:
        yd = np.degrees(np.unwrap(np.asarray(yaw_d, float).reshape(len(t))))
        # the same turn count as the body's yaw, so that they overlay
        yd += 360.0 * np.round((yaw - yd) / 360.0)
        a2.plot(t, yd, "--", lw=1.3, color="k", label="command")
    a2.set_ylabel("heading [deg]")
    a2.set_xlabel("time [s]")
    a2.legend(fontsize=8, loc="lower right")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        _gait_marks(ax, rec)
    a1.set_title(f"{rec.name}: speed and heading against the command", loc="left", fontsize=10)
    fig.tight_layout()
    return fig


def fig_posture(rec):
    """Height of the c.o.g. (and above the ground), roll and pitch."""
    c, rpy = rec.get("body.c"), rec.get("body.rpy")
    if c is None or rpy is None:
        return None
    plt = pyplot()
    t = rec.t
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    ground = np.asarray(rec.terrain.height(c[:, 0], c[:, 1]), float) * np.ones(len(t))
    axes[0].plot(t, c[:, 2], lw=1.3, label="c.o.g. height")
    if np.ptp(ground) > 1e-6 or abs(ground[0]) > 1e-9:
        axes[0].plot(t, c[:, 2] - ground, lw=1.1, label="above the ground")
        axes[0].plot(t, ground, lw=1.0, color="#8c6d31", label="ground G(c)")
    axes[0].set_ylabel("height [m]")
    axes[0].legend(fontsize=8, loc="lower right")
    axes[1].plot(t, np.degrees(rpy[:, 0]), lw=1.3)
    axes[1].set_ylabel("roll [deg]")
    axes[2].plot(t, np.degrees(rpy[:, 1]), lw=1.3)
    axes[2].set_ylabel("pitch [deg]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        _gait_marks(ax, rec)
    axes[0].set_title(f"{rec.name}: posture", loc="left", fontsize=10)
    fig.tight_layout()
    return fig


def fig_leg_forces(rec):
    """Per leg: the force of the ground on the body (normal and tangential), stance shaded."""
    f = rec.get("contact.f_feet")
    if f is None:
        return None
    plt = pyplot()
    t = rec.t
    names = rec.leg_names
    n = f.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.25 * n + 1.0), sharex=True, squeeze=False)
    contact = rec.get("gait.contact")
    slip = rec.get("contact.slip")
    top = float(np.max(f[:, :, 2])) * 1.08 if np.max(f[:, :, 2]) > 0 else 1.0
    from gaitflow.viz.footfall import runs_of
    for i, ax in enumerate(axes[:, 0]):
        if contact is not None:
            for a, b in runs_of(contact[:, i]):
                ax.axvspan(t[a], t[b - 1], color="#eeeeee", lw=0)
        ax.plot(t, f[:, i, 2], lw=1.2, label="f_z")
        ax.plot(t, np.hypot(f[:, i, 0], f[:, i, 1]), lw=1.0, label="|f_xy|")
        if slip is not None and np.any(slip[:, i]):
            ks = np.flatnonzero(slip[:, i])
            ax.plot(t[ks], np.zeros(len(ks)), "|", color="#d62728", ms=6, label="slip")
        ax.set_ylim(min(-0.05 * top, float(np.min(f[:, i, 2]))), top)
        ax.set_ylabel(f"{names[i]} [N]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=3, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(f"{rec.name}: force of the ground on the body, per leg (stance shaded)", loc="left",
                         fontsize=10)
    fig.tight_layout()
    return fig


def fig_lp_residual(rec):
    """The LP's residual C (how far the delivered wrench is from the required one)."""
    r = rec.get("lp.residual")
    if r is None:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 2.8))
    ax.plot(rec.t, r, lw=1.0)
    ax.set_ylabel("residual C")
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3)
    _gait_marks(ax, rec)
    stats = (rec.metrics.get("lp_residual") or {})
    extra = f"  (mean {stats['mean']:.3g}, p95 {stats['p95']:.3g})" if "mean" in stats and "p95" in stats else ""
    ax.set_title(f"{rec.name}: LP residual{extra}", loc="left", fontsize=10)
    fig.tight_layout()
    return fig


LEG_STATES = {4: ("stance", "#2b2b2b"), 1: ("lift", "#4c9be8"), 2: ("place", "#a6d96a"), 3: ("jammed", "#d62728")}


def fig_leg_states(rec):
    """The leg automaton (Figure 4) over time: one band per leg, coloured by state."""
    s = rec.get("gait.leg_state")
    if s is None:
        return None
    plt = pyplot()
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    t = rec.t
    names = rec.leg_names
    n = s.shape[1]
    cmap = ListedColormap([LEG_STATES[k][1] for k in (1, 2, 3, 4)])
    fig, ax = plt.subplots(figsize=(8, 0.42 * n + 1.4))
    ax.imshow(np.asarray(s, float).T, aspect="auto", interpolation="nearest", cmap=cmap, vmin=0.5, vmax=4.5,
              extent=(t[0], t[-1], n - 0.5, -0.5))
    ax.set_yticks(range(n))
    ax.set_yticklabels(names[:n])
    ax.set_xlabel("time [s]")
    ax.legend(handles=[Patch(color=LEG_STATES[k][1], label=f"{k} {LEG_STATES[k][0]}") for k in (4, 1, 2, 3)],
              ncol=4, fontsize=8, loc="lower right", bbox_to_anchor=(1.0, 1.0), frameon=False, borderaxespad=0.1)
    ax.set_title(f"{rec.name}: leg states", loc="left", fontsize=10)
    fig.tight_layout()
    return fig


def fig_pursuit(rec):
    """From above: the paths of dog and ball, the catches marked."""
    c, ball = rec.get("body.c"), rec.get("ball.position")
    if c is None or ball is None:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 6.0))
    ax.plot(c[:, 0], c[:, 1], lw=1.6, color="#8c5a2b", label="dog (c.o.g.)")
    ax.plot(ball[:, 0], ball[:, 1], lw=1.2, color="#d62728", ls="--", label="ball")
    ax.plot(c[0, 0], c[0, 1], "o", color="#8c5a2b", ms=7)
    ax.plot(ball[0, 0], ball[0, 1], "o", color="#d62728", ms=7)
    catches = rec.get("ball.catches")
    if catches is not None:
        ks = np.flatnonzero(np.diff(np.asarray(catches).astype(int)) > 0) + 1
        for j, k in enumerate(ks):
            ax.plot(ball[k, 0], ball[k, 1], "*", color="#ffbf00", mec="k", ms=14,
                    label="catch" if j == 0 else None, zorder=5)
            ax.annotate(f"{rec.t[k]:.1f} s", (ball[k, 0], ball[k, 1]), textcoords="offset points", xytext=(6, 6),
                        fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    n = 0 if catches is None else int(np.max(catches))
    ax.set_title(f"{rec.name}: from above, {n} catch{'es' if n != 1 else ''}", loc="left", fontsize=10)
    fig.tight_layout()
    return fig


def _fig_footfall(rec):
    if rec.get("gait.contact") is None:
        return None
    from gaitflow.viz.footfall import plot_footfall
    return plot_footfall(rec)


#: name: figure function; plot_run writes ``<name>.png`` / ``.svg`` for each that applies.
FIGURES = {
    "speed_heading": fig_speed_heading,
    "posture": fig_posture,
    "leg_forces": fig_leg_forces,
    "footfall": _fig_footfall,
    "lp_residual": fig_lp_residual,
    "leg_states": fig_leg_states,
    "pursuit": fig_pursuit,
}


def plot_run(run, out_dir: str | Path | None = None, which=None, formats=("png", "svg"),
             dpi: int = 110) -> list[Path]:
    """Write every figure of FIGURES the run has signals for (or those named in ``which``)
    to ``out_dir`` (default: ``<run>/plots``); returns the paths written."""
    from gaitflow.blocks.framework.errors import GaitflowError
    from gaitflow.viz.recording import Recording, load_recording
    rec = run if isinstance(run, Recording) else load_recording(run)
    names = list(FIGURES) if which in (None, "all") else list(which)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise GaitflowError(f"unknown plot {unknown[0]!r}", hint=f"plots: {', '.join(FIGURES)}")
    bad = [f for f in formats if f not in ("png", "svg", "pdf")]
    if bad:
        raise GaitflowError(f"unknown plot format {bad[0]!r}", hint="png, svg or pdf")
    out = Path(out_dir) if out_dir is not None else rec.path / "plots"
    out.mkdir(parents=True, exist_ok=True)
    plt = pyplot()
    written = []
    for name in names:
        fig = FIGURES[name](rec)
        if fig is None:
            continue
        for ext in formats:
            written.append(_save_figure(fig, out / f"{name}.{ext}", dpi=dpi))
        plt.close(fig)
    return written
