"""Live strip charts as SVG text (cheap enough to redraw 5+ times a second on the server):
speed against command, leg forces, the footfall strip, the LP residual."""
from __future__ import annotations

import numpy as np

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _polyline(t, y, t0, t1, lo, hi, w, h, color) -> str:
    if len(t) < 2:
        return ""
    span = max(hi - lo, 1e-9)
    xs = (t - t0) / max(t1 - t0, 1e-9) * w
    ys = h - (np.clip(y, lo, hi) - lo) / span * h
    step = max(1, len(t) // 300)   # at most ~300 points a line
    # (Python floats: formatting numpy's scalars costs three times more)
    pts = " ".join(f"{x:.1f},{v:.1f}" for x, v in zip(xs[::step].tolist(), ys[::step].tolist()))
    return f'<polyline fill="none" stroke="{color}" stroke-width="1.5" points="{pts}"/>'


def panel(title: str, t: np.ndarray, lines: list[tuple[str, np.ndarray]], w: int = 300, h: int = 90,
          lo: float | None = None, hi: float | None = None) -> str:
    """One chart: ``lines`` of (label, values over t), on a shared scale."""
    t0, t1 = (float(t[0]), float(t[-1])) if len(t) else (0.0, 1.0)
    ys = [np.asarray(y, float) for _, y in lines if len(y)]
    finite = np.concatenate([y[np.isfinite(y)] for y in ys]) if ys else np.zeros(1)
    lo = float(finite.min()) if lo is None and finite.size else (lo or 0.0)
    hi = float(finite.max()) if hi is None and finite.size else (hi or 1.0)
    if hi - lo < 1e-6:
        lo, hi = lo - 0.5, hi + 0.5
    body = "".join(_polyline(t, np.asarray(y, float), t0, t1, lo, hi, w, h, COLORS[k % len(COLORS)])
                   for k, (_, y) in enumerate(lines))
    legend = " ".join(f'<tspan fill="{COLORS[k % len(COLORS)]}">{label}</tspan>' for k, (label, _) in enumerate(lines))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h + 18}" style="background:#fff">'
            f'<text x="2" y="12" font-size="11">{title} [{lo:.3g}, {hi:.3g}] {legend}</text>'
            f'<g transform="translate(0,16)">{body}</g></svg>')


def footfall(t: np.ndarray, contact: np.ndarray | None, names: list[str], w: int = 300, h: int = 60) -> str:
    """The footfall strip: one row per leg, dark while the foot is down."""
    if contact is None or len(t) < 2:
        return panel("footfalls", t, [], w, h)
    c = np.asarray(contact, bool)
    n = c.shape[1]
    row = h / n
    t0, t1 = float(t[0]), float(t[-1])
    rects = []
    for leg in range(n):
        on = c[:, leg]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            x0 = (t[a] - t0) / max(t1 - t0, 1e-9) * w
            x1 = (t[min(b, len(t) - 1)] - t0) / max(t1 - t0, 1e-9) * w
            rects.append(f'<rect x="{x0:.1f}" y="{leg * row + 1:.1f}" width="{max(x1 - x0, 0.5):.1f}" '
                         f'height="{row - 2:.1f}" fill="#333"/>')
    labels = "".join(f'<text x="{w + 2}" y="{(k + 0.75) * row + 16:.1f}" font-size="10">{name}</text>'
                     for k, name in enumerate(names))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w + 24}" height="{h + 18}" style="background:#fff">'
            f'<text x="2" y="12" font-size="11">footfalls (dark: stance)</text>'
            f'<g transform="translate(0,16)">{"".join(rects)}</g>{labels}</svg>')
