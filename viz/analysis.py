"""Pictures of a linearised diagram (matplotlib): Bode with its margins written on it,
Nyquist, pole-zero map, root locus over a gain, and the step response with its figures.

Every function takes a :class:`~gaitflow.solvers.lti.StateSpace` (or, for the root locus,
the poles already computed), draws one figure and returns it; :func:`save` writes PNG
and SVG atomically.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gaitflow.blocks.kernels.step_response import step_response_figures
from gaitflow.solvers.files import atomic_write
from gaitflow.solvers.lti import Margins, StateSpace, frequency_grid, margins, unwrapped_phase_deg
from gaitflow.viz.mpl import pyplot


def _title(system: StateSpace, what: str) -> str:
    io = f"{', '.join(system.input_names)} -> {', '.join(system.output_names)}"
    return f"{what}: {io}" + (f" (discrete, T = {system.dt:g} s)" if system.is_discrete else "")


def bode(system: StateSpace, omega=None, loop_margins: Margins | None = None):
    """Magnitude (dB) and phase (deg) against frequency (rad/s); with the margins of the
    SISO loop marked and written in the title block."""
    plt = pyplot()
    w = frequency_grid(system) if omega is None else np.asarray(omega, float)
    H = system.frequency_response(w)[:, 0, 0]
    mag_db = 20 * np.log10(np.maximum(np.abs(H), 1e-300))
    phase = unwrapped_phase_deg(H)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    ax_m.semilogx(w, mag_db, color="tab:blue")
    ax_p.semilogx(w, phase, color="tab:blue")
    ax_m.axhline(0, color="0.6", lw=0.8)
    ax_m.set_ylabel("magnitude [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [rad/s]")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    m = loop_margins
    if m is None and system.n_inputs == 1 and system.n_outputs == 1:
        m = margins(system)
    lines = []
    if m is not None:
        if math.isfinite(m.gain_crossover):
            ax_m.axvline(m.gain_crossover, color="tab:green", ls="--", lw=0.8)
            ax_p.axvline(m.gain_crossover, color="tab:green", ls="--", lw=0.8)
            p_at = np.interp(m.gain_crossover, w, phase)
            ax_p.annotate("", (m.gain_crossover, p_at), (m.gain_crossover, p_at - m.phase_margin),
                          arrowprops={"arrowstyle": "<->", "color": "tab:green"})
            lines.append(f"PM = {m.phase_margin:.2f} deg at {m.gain_crossover:.4g} rad/s")
        else:
            lines.append("PM = inf (|L| never crosses 0 dB)")
        if math.isfinite(m.phase_crossover):
            ax_m.axvline(m.phase_crossover, color="tab:red", ls="--", lw=0.8)
            ax_p.axvline(m.phase_crossover, color="tab:red", ls="--", lw=0.8)
            lines.append(f"GM = {m.gain_margin_db:.2f} dB at {m.phase_crossover:.4g} rad/s")
        else:
            lines.append("GM = inf (phase never crosses -180 deg)")
        ax_m.text(0.02, 0.04, "\n".join(lines), transform=ax_m.transAxes, fontsize=9,
                  bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})
    ax_m.set_title(_title(system, "Bode"))
    fig.tight_layout()
    return fig


def nyquist(system: StateSpace, omega=None):
    """The Nyquist curve L(j w) for w from -inf to inf, with the critical point -1."""
    plt = pyplot()
    w = frequency_grid(system) if omega is None else np.asarray(omega, float)
    H = system.frequency_response(w)[:, 0, 0]
    fig, ax = plt.subplots(figsize=(6, 6))
    keep = np.abs(H) < 1e3 * max(1.0, np.median(np.abs(H)))
    ax.plot(H.real[keep], H.imag[keep], color="tab:blue", label="w > 0")
    ax.plot(H.real[keep], -H.imag[keep], color="tab:blue", ls="--", alpha=0.6, label="w < 0")
    ax.plot([-1], [0], "r+", ms=14, mew=2, label="-1")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    ax.set_xlabel("Re L(jw)")
    ax.set_ylabel("Im L(jw)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(system, "Nyquist"))
    fig.tight_layout()
    return fig


def pole_zero(system: StateSpace):
    """Poles (x) and zeros (o) in the complex plane (the unit circle for a discrete model)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    p = system.poles()
    ax.plot(p.real, p.imag, "x", color="tab:red", ms=10, mew=2, label="poles")
    if system.n_inputs == system.n_outputs:
        z = system.zeros()
        if z.size:
            ax.plot(z.real, z.imag, "o", mfc="none", color="tab:blue", ms=9, mew=1.5, label="zeros")
    if system.is_discrete:
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8)
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    for q in (p if len(p) <= 12 else []):   # many poles: the marks alone
        ax.annotate(f"{q.real:.3g}{q.imag:+.3g}j", (q.real, q.imag), fontsize=7,
                    textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("real")
    ax.set_ylabel("imaginary")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(system, "Poles and zeros"))
    fig.tight_layout()
    return fig


def root_locus(gains: np.ndarray, poles: np.ndarray, gain_name: str, title: str = "Root locus"):
    """Closed-loop poles (one row per gain) traced as the gain runs over its range, the
    start marked x and the end marked o, coloured by gain."""
    plt = pyplot()
    gains = np.asarray(gains, float)
    poles = np.asarray(poles, complex)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    sc = None
    for j in range(poles.shape[1]):
        ax.plot(poles[:, j].real, poles[:, j].imag, color="0.75", lw=0.8, zorder=1)
        sc = ax.scatter(poles[:, j].real, poles[:, j].imag, c=gains, s=6, cmap="viridis", zorder=2)
    ax.plot(poles[0].real, poles[0].imag, "x", color="k", ms=9, mew=2, label=f"{gain_name} = {gains[0]:g}")
    ax.plot(poles[-1].real, poles[-1].imag, "o", mfc="none", color="k", ms=8, label=f"{gain_name} = {gains[-1]:g}")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.axvline(0, color="0.7", lw=0.8)
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=gain_name)
    ax.set_xlabel("real")
    ax.set_ylabel("imaginary")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def step(system: StateSpace, t_end: float | None = None, input: int = 0):
    """The step response of the first output, with overshoot, rise, peak and settling
    times written on it; returns (figure, figures dict)."""
    plt = pyplot()
    if t_end is None:   # eight time constants of the slowest decaying pole
        rates = [d["wn"] * d["zeta"] for d in system.damping() if d["wn"] * d["zeta"] > 1e-9]
        t_end = 8.0 / min(rates) if rates else 10.0
    t = np.linspace(0.0, t_end, 2001)
    y = system.step_response(t, input)[:, 0]
    final = float(system.dcgain()[0, input])
    figs = step_response_figures(t, y, target=final) if math.isfinite(final) and final != 0 else {}
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, y, color="tab:blue")
    if figs:
        ax.axhline(final, color="0.6", lw=0.8, ls="--")
        ax.text(0.98, 0.04, "\n".join([f"overshoot {figs['overshoot_pct']:.2f} %",
                                        f"rise (10-90 %) {figs['rise_time_s']:.3g} s",
                                        f"peak {figs['peak_time_s']:.3g} s",
                                        f"settling (2 %) {figs['settling_time_s']:.3g} s"]),
                transform=ax.transAxes, ha="right", fontsize=9,
                bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})
    ax.set_xlabel("time [s]")
    ax.set_ylabel(system.output_names[0])
    ax.grid(True, alpha=0.3)
    ax.set_title(_title(system, "Step response"))
    fig.tight_layout()
    return fig, figs


def save(fig, path_stem: Path, formats=("png", "svg")) -> list[Path]:
    """Write the figure as path_stem.png and .svg (each atomically); close it."""
    plt = pyplot()
    out = []
    for fmt in formats:
        path = Path(f"{path_stem}.{fmt}")
        atomic_write(path, lambda fh, fmt=fmt: fig.savefig(fh, format=fmt, dpi=120), binary=True)
        out.append(path)
    plt.close(fig)
    return out
