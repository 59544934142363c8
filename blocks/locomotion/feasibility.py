"""Can the creature do what its file asks? The creature checker (docs/creature-format.md,
"How the numbers must relate").

Pure functions over a parsed :class:`Creature`; each finding is an error or a warning with
the path of the key it is about (``("legs", 0, "reach")``), which :func:`located` turns into
a ``file:line:col`` through the located YAML mapping. The checks:

- **standing** (§2, Figure 1): at ``body.height`` each hip stands ``height + hip z`` above
  level ground; the neutral foot (``stance_offset`` under the hip) must be reached by the
  leg within its joint limits: no floating (hips higher than the leg reaches: a sprawled
  leg, its foot r out, at most sqrt(L^2 - r^2)), no crouch beyond the joint limits;
- **workspace**: every corner and edge of the leg's ``reach`` box about the neutral foot,
  at standing height, must be reached (the gait controller, §7, sets feet down inside 90 %
  of it and jams a stance foot that leaves it). Reached means the legs' inverse kinematics
  (``kinematics.LegKinematics``, the block that draws them) puts the tip within 1 mm;
- **stance length**: a stance lasts duty / f(v) at stride frequency f(v) = a + b v, so the
  hip passes over a stance foot by S(v) = duty v / f(v); S grows with v, and at the top of
  the gait's band it must fit the foot's travel from its set-down point (at most 0.9 x
  forward ahead) to its jam limit (backward behind): S <= 0.9 forward + backward;
- **support** (§7: static stability): over one stride of each gait, which feet are down
  (a foot is down while its phase is below the duty factor) and where (the neutral feet,
  moved back along the stance at mid-band speed). A gait with at least three feet down at
  every phase whose polygon a lateral sway of the body can put the c.o.g. over is
  statically stable; otherwise it is dynamic and carried by the feet down (a line of two,
  one foot, or none: a flight phase);
- **force**: ``max_foot_force`` times the fewest feet down in a gait must carry the weight
  m g (eq. 7's force limit);
- **speed bands**: a gap between one gait's band and the next's would switch back and
  forth at a speed inside it; touching bands leave no hysteresis (a warning).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.kernels.rigid_body import GRAVITY as GRAVITY_VECTOR
from gaitflow.blocks.kernels.support import point_in_support
from gaitflow.blocks.locomotion.creature import DEFAULT_FORCE_PER_KG, Creature, Gait, creature_to_dict

#: A foot counts as reached when the leg's tip is this close to it, m.
REACH_TOL = 1e-3
#: Share of the forward reach a set-down point may use (gait.GaitController._clamp).
SET_DOWN_SHARE = 0.9


@dataclass(frozen=True)
class Finding:
    """One result of the checker: ``severity`` "error" or "warning", the message, the path
    of the key in the creature file it is about, and a hint."""

    severity: str
    message: str
    path: tuple = ()
    hint: str | None = None


@dataclass
class GaitSupport:
    """What carries a gait over one stride: the fewest and most feet down, whether it is
    statically stable, the largest lateral sway that takes, and the sets of feet that carry
    a dynamic gait's phases (leg names, in the order they occur)."""

    gait: str
    min_feet: int
    max_feet: int
    static: bool
    sway: float = 0.0
    carriers: list = field(default_factory=list)
    stance_length: float = 0.0

    def describe(self) -> str:
        if self.static:
            feet = f"{self.min_feet}" if self.min_feet == self.max_feet else f"{self.min_feet}-{self.max_feet}"
            return (f"{self.gait}: statically stable, {feet} feet down"
                    + (f", the c.o.g. sways up to {100 * self.sway:.1f} cm" if self.sway >= 5e-4 else ""))
        sets = ", then ".join("+".join(s) if s else "none (flight)" for s in self.carriers[:4])
        return f"{self.gait}: dynamic, carried by {sets}"


# ---- reach: the legs' own inverse kinematics ---------------------------------------------
@lru_cache(maxsize=32)
def _legs_block(key: str, creature_yaml: str):
    import yaml

    from gaitflow.blocks.framework.params import bind_params
    from gaitflow.blocks.locomotion.kinematics import LegKinematics
    pset, errors = bind_params(LegKinematics.params, {"creature": yaml.safe_load(creature_yaml)})
    if errors:
        raise GaitflowError(f"creature: {errors[0]}")
    return LegKinematics(key, pset)


def _legs(creature: Creature):
    import yaml
    return _legs_block(creature.name, yaml.safe_dump(creature_to_dict(creature)))


def reach_errors(creature: Creature, d_hip: np.ndarray) -> np.ndarray:
    """How far each leg's tip misses points given from its hip, body level: d_hip (m, n, 3)
    -> (m, n) m (0 when reached)."""
    legs = _legs(creature)
    hips = creature.hips_B
    eye, origin = np.eye(3), np.zeros(3)
    return np.array([legs.solve(hips + d, origin, eye)[2] for d in np.asarray(d_hip, float)])


def hip_heights(creature: Creature) -> np.ndarray:
    """Each hip's height above level ground when the body stands level at body.height."""
    return creature.height + creature.hips_B[:, 2]


def neutral_feet(creature: Creature, height: float | None = None) -> np.ndarray:
    """The neutral foot of each leg from its hip (n, 3) with the body at ``height``."""
    h = (creature.height if height is None else height) + creature.hips_B[:, 2]
    off = np.array([leg.stance_offset for leg in creature.legs])
    return np.column_stack([off, -h])


def _box(creature: Creature, scale: np.ndarray | float = 1.0) -> np.ndarray:
    """Corners and edge midpoints of each leg's reach box about its neutral foot, at
    standing height: (8, n, 3), from the hip."""
    reach = np.array([leg.reach for leg in creature.legs]) * np.reshape(scale, (-1, 1))
    fwd, back, lat = reach[:, 0], reach[:, 1], reach[:, 2]
    base = neutral_feet(creature)
    out = []
    for sx, sy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
        dx = np.where(sx > 0, fwd, -back) * abs(sx)
        out.append(base + np.column_stack([dx, sy * lat, np.zeros_like(dx)]))
    return np.array(out)


def standing_range(creature: Creature) -> np.ndarray:
    """Per leg, the lowest and highest body height at which it reaches its neutral foot (n, 2);
    NaN where no height works."""
    heights = np.linspace(0.02, 1.2, 120) * max(leg.length for leg in creature.legs) - creature.hips_B[:, 2].min()
    heights = heights[heights > 0]
    ok = reach_errors(creature, np.array([neutral_feet(creature, h) for h in heights])) < REACH_TOL
    out = np.full((creature.n_legs, 2), np.nan)
    for i in range(creature.n_legs):
        hs = heights[ok[:, i]]
        if hs.size:
            out[i] = hs.min(), hs.max()
    return out


def box_scale(creature: Creature) -> np.ndarray:
    """Per leg, the largest share (<= 1) of its reach box the leg reaches at standing height
    (bisection on the box's corners and edges)."""
    n = creature.n_legs
    lo, hi = np.zeros(n), np.ones(n)
    if np.all(reach_errors(creature, _box(creature, hi)).max(axis=0) < REACH_TOL):
        return hi
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        ok = reach_errors(creature, _box(creature, mid)).max(axis=0) < REACH_TOL
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    full = reach_errors(creature, _box(creature, 1.0)).max(axis=0) < REACH_TOL
    return np.where(full, 1.0, lo)


# ---- gaits ---------------------------------------------------------------------------------
def stance_length(gait: Gait, speed: float) -> float:
    """How far the hip passes over a stance foot at ``speed``: duty x speed / f(speed), m."""
    return gait.duty * speed / gait.stride_frequency(speed)


def max_band_speed(gait: Gait, length: float) -> float:
    """The speed at which the stance length reaches ``length`` (inf if it never does):
    duty v / (a + b v) = L  ->  v = L a / (duty - L b)."""
    a, b = gait.frequency
    return math.inf if gait.duty <= length * b else length * a / (gait.duty - length * b)


def support(creature: Creature, gait: Gait) -> GaitSupport:
    """The support of a gait over one stride (see the module docstring), exactly: the set
    of feet down changes only at the touch-downs (phase offsets) and lift-offs (+ duty), and
    between two such events every stance foot moves back at the same rate S / duty, so the
    support polygon only translates along x. The line x = 0 then meets it over an interval
    of phases (its ends move linearly), and the c.o.g.'s lateral distance to the polygon's
    chord on that line is convex in the phase: both are checked at the two ends of each
    interval between events (the right end as the limit from inside, the lifting foot still
    down), which bounds every phase in it."""
    v = 0.5 * (gait.speed[0] + gait.speed[1])
    S = stance_length(gait, v)
    neutral = creature.hips_B[:, :2] + np.array([leg.stance_offset for leg in creature.legs])
    names = creature.leg_names
    phase = np.asarray(gait.phase, float)
    events = np.unique(np.concatenate([[0.0, 1.0], phase % 1.0, (phase + gait.duty) % 1.0]))
    counts, carriers, sway, static = [], [], 0.0, True
    for a, b in zip(events[:-1], events[1:]):
        if b - a < 1e-12:
            continue
        psi_mid = (0.5 * (a + b) - phase) % 1.0
        down = psi_mid < gait.duty
        counts.append(int(down.sum()))
        names_down = tuple(n for n, d in zip(names, down) if d)
        if not carriers or carriers[-1] != names_down:
            carriers.append(names_down)
        if not static:
            continue
        if down.sum() < 3:
            static = False
            continue
        for psi in (psi_mid[down] - (0.5 * (b - a)), psi_mid[down] + 0.5 * (b - a)):
            feet = neutral[down] + np.column_stack([S * (0.5 - psi / gait.duty), np.zeros(len(psi))])
            ys = _lateral_interval(feet)
            if ys is None:
                static = False
                break
            if not ys[0] <= 0.0 <= ys[1]:
                sway = max(sway, min(abs(ys[0]), abs(ys[1])))
    if static and sway > 0 and gait.duty <= 0.5:
        static = False   # the controller sways only in gaits with duty > 0.5
    dynamic_sets = [] if static else list(dict.fromkeys(carriers))
    return GaitSupport(gait.name, min(counts), max(counts), static, sway if static else 0.0, dynamic_sets, S)


def _lateral_interval(feet: np.ndarray):
    """Where on the line x = 0 (through the c.o.g., along y) the convex hull of the feet
    lies: (y_min, y_max), or None when the line misses it or the hull has no area."""
    if len(feet) < 3:
        return None
    ys = []
    for i in range(len(feet)):
        for j in range(i + 1, len(feet)):
            (x0, y0), (x1, y1) = feet[i], feet[j]
            if (x0 <= 0.0 <= x1) or (x1 <= 0.0 <= x0):
                if x0 == x1:
                    ys += [y0, y1]
                else:
                    ys.append(y0 + (y1 - y0) * (0.0 - x0) / (x1 - x0))
    if not ys:
        return None
    lo, hi = min(ys), max(ys)
    if not point_in_support([0.0, 0.5 * (lo + hi)], feet):
        return None
    return lo, hi


# ---- the checker ---------------------------------------------------------------------------
def check_creature(creature: Creature) -> list[Finding]:
    """Every finding about a creature (errors first); empty when it can do what it asks."""
    found: list[Finding] = []
    found += check_standing(creature)
    if not any(f.severity == "error" for f in found):
        found += check_workspace(creature)
    found += check_stance_lengths(creature)
    found += check_support_and_force(creature)
    found += check_speed_bands(creature)
    return sorted(found, key=lambda f: f.severity != "error")


def check_standing(creature: Creature) -> list[Finding]:
    out = []
    heights = hip_heights(creature)
    err = reach_errors(creature, neutral_feet(creature)[None])[0]
    dist = np.linalg.norm(neutral_feet(creature), axis=1)
    span = None
    for i, leg in enumerate(creature.legs):
        if heights[i] <= 0:
            out.append(Finding("error", f"leg {leg.name}: its hip is {heights[i]:.3f} m above the ground at "
                               f"body.height {creature.height:g} (hip z {leg.hip_B[2]:g}): at or below it",
                               ("body", "height"), "raise body.height or the hip"))
            continue
        if err[i] < REACH_TOL:
            continue
        span = standing_range(creature) if span is None else span
        lo, hi = span[i]
        fit = (f"this leg stands with body.height between {lo:.3f} and {hi:.3f} m" if np.isfinite(lo)
               else "this leg reaches no foot under its hip at any height")
        out_r = float(np.hypot(*leg.stance_offset))
        if dist[i] > leg.length:
            sprawl = ""
            if out_r > 0.1 * leg.length:   # a sprawled leg stands lower than its length
                top = math.sqrt(max(leg.length ** 2 - out_r ** 2, 0.0))
                sprawl = (f"; with its foot {out_r:.3f} m out from the hip the straightened leg stands its hip at "
                          f"most sqrt(L^2 - r^2) = {top:.3f} m high")
            out.append(Finding(
                "error", f"leg {leg.name} cannot reach the ground: standing at body.height {creature.height:g} "
                f"its hip is {heights[i]:.3f} m high and its neutral foot {dist[i]:.3f} m away, but the leg is "
                f"{leg.length:.3f} m long (the body would float{sprawl})", ("body", "height"),
                f"{fit}; or make its segments longer (they sum to {leg.length:.3f} m)"
                + ("; or bring its stance_offset in" if sprawl else "")))
        else:
            joints = {2: "knee (middle joint)", 3: "knee and paw", 4: "knee and ankle"}[len(leg.segments)]
            out.append(Finding(
                "error", f"leg {leg.name} cannot stand at body.height {creature.height:g}: its neutral foot "
                f"{dist[i]:.3f} m from the hip needs a crouch beyond its joint limits", ("legs", i, "joint_limits"),
                f"{fit}; or widen the {joints} limits"))
    return out


def check_workspace(creature: Creature) -> list[Finding]:
    out = []
    scale = box_scale(creature)
    box = _box(creature)
    for i, leg in enumerate(creature.legs):
        if scale[i] >= 1.0:
            continue
        need = float(np.linalg.norm(box[:, i], axis=1).max())
        fits = ", ".join(f"{k}: {math.floor(1000 * scale[i] * r) / 1000:g}"
                         for k, r in zip(("forward", "backward", "lateral"), leg.reach))
        out.append(Finding(
            "error", f"leg {leg.name}: at standing height its leg reaches only {100 * scale[i]:.0f} % of its reach "
            f"box (forward {leg.reach[0]:g}, backward {leg.reach[1]:g}, lateral {leg.reach[2]:g} m about the "
            "neutral foot): stance feet there are out of reach", ("legs", i, "reach"),
            f"reach: {{{fits}}} fits this leg; or segments summing to at least {need:.3f} m "
            f"(now {leg.length:.3f}) with joint limits that allow it"))
    return out


def check_stance_lengths(creature: Creature) -> list[Finding]:
    out = []
    for g in creature.gaits:
        limits = [SET_DOWN_SHARE * leg.reach[0] + leg.reach[1] for leg in creature.legs]
        i = int(np.argmin(limits))
        lim, leg = limits[i], creature.legs[i]
        v = g.speed[1]
        S = stance_length(g, v)
        if S <= lim * (1 + 1e-9):
            continue
        vmax = max_band_speed(g, lim)
        a, b = g.frequency
        f_need = g.duty * v / lim
        out.append(Finding(
            "error", f"gait {g.name}: at {v:g} m/s (its band's top) a stance is {S:.3f} m long "
            f"(duty {g.duty:g} x {v:g} m/s / {g.stride_frequency(v):.3g} Hz), more than leg {leg.name}'s reach "
            f"allows: {SET_DOWN_SHARE:g} x forward {leg.reach[0]:g} + backward {leg.reach[1]:g} = {lim:.3f} m",
            ("gaits", g.name, "speed"),
            f"end the band at {vmax:.3g} m/s, or raise the stride frequency to at least {f_need:.3g} Hz there "
            f"(frequency: [a, b] with a + b x {v:g} >= {f_need:.3g}; now [{a:g}, {b:g}]), or lengthen the reach"))
    return out


def check_support_and_force(creature: Creature) -> list[Finding]:
    out = []
    weight = creature.mass * -GRAVITY_VECTOR[2]
    for g in creature.gaits:
        s = support(creature, g)
        if s.min_feet == 0:
            out.append(Finding("warning", f"gait {g.name} has a flight phase (no foot down): "
                               "the force distributor cannot hold the body then", ("gaits", g.name, "duty"),
                               "a duty factor and phases that keep a foot down at every phase"))
            continue
        need = weight / s.min_feet
        if creature.max_foot_force < need:
            out.append(Finding(
                "error", f"gait {g.name}: with {s.min_feet} feet down each must carry {need:.4g} N of the "
                f"weight ({creature.mass:g} kg x g), more than max_foot_force {creature.max_foot_force:.4g} N",
                ("max_foot_force",),
                f"max_foot_force at least {1.5 * need:.4g} N (1.5 x the share: the trot's peaks), "
                f"or leave it out (default {DEFAULT_FORCE_PER_KG:g} N/kg x mass = "
                f"{DEFAULT_FORCE_PER_KG * creature.mass:.4g} N)"))
        if g.duty > 0.5 and not s.static:
            # with fewer than four legs one foot up leaves a line or a point: no phases help
            hint = ("a line or a point of support: walk it with gait.GaitController's balance: capture "
                    "(docs/creature-format.md, \"Line and point support\")" if creature.n_legs < 4 else
                    "phase offsets that keep three feet down around the c.o.g. (e.g. the walk's "
                    "lift order LF, RH, RF, LH)")
            out.append(Finding("warning", f"gait {g.name} (duty {g.duty:g} > 0.5) is not statically stable: "
                               f"{s.describe()}", ("gaits", g.name, "phase"), hint))
    return out


def check_speed_bands(creature: Creature) -> list[Finding]:
    out = []
    for a, b in zip(creature.gaits[:-1], creature.gaits[1:]):
        if b.speed[0] < a.speed[0]:
            out.append(Finding("warning", f"gaits {a.name} and {b.name}: {b.name}'s band starts below "
                               f"{a.name}'s; gaits are listed slow to fast", ("gaits", b.name, "speed")))
        if a.speed[1] < b.speed[0]:
            out.append(Finding(
                "error", f"gaits {a.name} {list(a.speed)} and {b.name} {list(b.speed)} leave a gap from "
                f"{a.speed[1]:g} to {b.speed[0]:g} m/s: there the controller would switch back and forth",
                ("gaits", b.name, "speed"),
                f"start {b.name}'s band at or below {a.speed[1]:g} m/s (an overlap is the hysteresis)"))
        elif a.speed[1] == b.speed[0]:
            out.append(Finding("warning", f"gaits {a.name} and {b.name} meet at {a.speed[1]:g} m/s with no "
                               "overlap: no hysteresis between them", ("gaits", b.name, "speed"),
                               f"start {b.name}'s band a little below {a.speed[1]:g} m/s"))
    return out


# ---- located reports ---------------------------------------------------------------------------
def located(finding: Finding, data, file: str | None = None) -> Loc | None:
    """Where in the (located) creature mapping a finding's key is; the file otherwise."""
    node, loc = data, getattr(data, "here", None)
    for key in finding.path:
        if isinstance(node, dict) and key in node:
            loc = node.loc(key) if hasattr(node, "loc") else loc
            node = node[key]
        elif isinstance(node, list) and isinstance(key, int) and 0 <= key < len(node):
            loc = node.loc(key) if hasattr(node, "loc") else loc
            node = node[key]
        else:
            break
    if loc is None or not getattr(loc, "line", 0):
        return loc if loc is not None else (Loc(file) if file else None)
    return loc


def creature_errors(creature: Creature, data=None, file: str | None = None) -> list[GaitflowError]:
    """The checker's errors as located GaitflowErrors (warnings left out)."""
    return [GaitflowError(f"creature: {f.message}", located(f, data, file), f.hint)
            for f in check_creature(creature) if f.severity == "error"]


def format_finding(finding: Finding, data=None, file: str | None = None) -> str:
    """``file:line:col: error|warning: creature: message`` and the hint line."""
    loc = located(finding, data, file)
    text = f"{loc}: " if loc is not None else ""
    text += f"{finding.severity}: creature: {finding.message}"
    return text + (f"\n  hint: {finding.hint}" if finding.hint else "")


__all__ = ["Finding", "GaitSupport", "check_creature", "creature_errors", "format_finding", "located",
           "reach_errors", "support", "stance_length", "max_band_speed", "standing_range", "box_scale"]
