"""The ``locomotion`` metric: gait and body figures of a walking run (paper §7, docs/design.md §5-5a).

Reads only what the run logged, by block name (every name is an argument)::

    metrics:
      - locomotion: {settle: 2.0}          # or {window: [4.0, 12.0], gait: gait_controller}

Signals read (a figure whose signals were not logged comes out null, with a note in
``locomotion_notes``):

============================  ==============================================================
``{gait}.contact``            (n_legs,) bool, foot on the ground
``{gait}.leg_state``          (n_legs,) int: 4 stance, 1 lift toward centre, 2 to set-down, 3 jammed
``{gait}.gait``               continuous gait index (0 = the creature's first gait, 1 = second ...)
``{gait}.jams``               cumulative count of jams
``{gait}.p_feet``             (n_legs, 3) world foot positions, m
``{body}.c``, ``.c_dot``      c.o.g. position (m) and velocity (m/s), world
``{body}.rpy``                roll, pitch, yaw, rad
``{command}.v_d``             desired world horizontal velocity (2,), m/s
``{command}.yaw_d``           desired heading, rad
``{clearance}.clearance``     body's lowest point above the ground, m
``{contact}.slip``            (n_legs,) bool, a stance foot sliding
``{lp}.residual``             the force distributor's residual C
``{legs}.reach_error``        (n_legs,) distance from each leg's tip to its foot, m
============================  ==============================================================

Leg and gait names come from the gait block's ``creature`` parameter. Figures are taken over
the steady window ``t >= settle`` (or ``window: [t0, t1]``) unless said otherwise:

- ``duty_factor``: per leg, contact time / time over the complete strides (lift-off to next
  lift-off of that leg) inside the window.
- ``lift_order``: legs in the order they lift over one stride that starts at a lift-off of the
  creature's first leg (the most frequent such order in the window).
- ``stride_frequency_hz``: median over legs of 1 / (median interval between its lift-offs).
- ``mean_speed`` (path speed), ``forward_speed``, ``commanded_speed``, ``speed_error_pct``:
  mean |c_dot_xy|; the mean velocity along the heading (yaw), the integral of
  c_dot . (cos yaw, sin yaw) over the window divided by its length, so a gait's sway is not
  speed (at a fixed heading: the displacement over the time); mean |v_d|; and
  |forward_speed - commanded_speed| / commanded_speed * 100.
- ``heading_error_rms_deg``: RMS of wrap(yaw - yaw_d), degrees.
- ``min_body_clearance_m`` (whole run) and ``fell`` (stopped with "fell" in the message, or a
  clearance below zero).
- ``jams`` (the final count) and ``jams_recovered`` (no leg is still jammed at the end).
- ``slip_fraction``: share of stance leg-samples (in contact) with slip.
- ``gait_switches`` (whole run): the starting gait and each change of round(gait index), at the
  time the blend toward the new gait started (``t``; ``t_mid`` where it passed half way).
- ``static_stability``: per gait in use in the window, the share of its samples whose c
  projects inside the convex hull of the feet in contact (fewer than 3 feet: outside; on an
  edge, within 1e-9 m: inside); ``static_stability_fraction``: that of "walk", else of the
  gait used most.
- ``reach_error_m`` (whole run, ``{legs}.reach_error``): max, 99th percentile and the share
  of leg samples more than 1 cm from their foot.
- ``no_foot_down_s`` (whole run): time with no foot in contact.
- ``fall``: null, or why the run fell (:func:`fall_diagnosis`): the cause that came first
  in the 2 s before the fall and its time, with every cause seen.
- ``min_feet_down``: fewest feet in contact.
- ``diagonal_lift_lag``: median |lift-off time difference| of legs that share a phase offset in
  the gait in use, as a fraction of that stride; null when the gaits used have no such pairs.
- ``lp_residual``: mean, 95th percentile and max of the residual (finite samples).
- ``speed_error_max_pct``: max of |speed - |v_d|| / |v_d| * 100 from 1 s before to 2 s after
  each gait switch, over samples with |v_d| > 0.3 m/s; null without a switch.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from gaitflow.blocks.framework.registry import register_metric
from gaitflow.blocks.framework.values import jsonable
from gaitflow.blocks.kernels.rigid_body import GRAVITY, wrap_angle
from gaitflow.blocks.kernels.support import support_mask

#: Switch window for speed_error_max_pct, s before and after the switch.
SWITCH_BEFORE, SWITCH_AFTER = 1.0, 2.0
#: Commanded speeds at or below this are left out of speed_error_max_pct, m/s.
MIN_COMMAND_SPEED = 0.3
#: A foot counts as out of reach above this reach error, m.
REACH_LIMIT = 0.01
#: The fall diagnosis looks this far back from the fall, s.
FALL_LOOKBACK = 2.0
#: The c.o.g. counts as outside the support this far (x leg length) from the feet's hull.
SUPPORT_MARGIN = 0.05


# ---- helpers -------------------------------------------------------------------------------
def _round_index(g: np.ndarray, n_gaits: int) -> np.ndarray:
    """round(gait index) with halves rounded up (numpy's rint rounds half to even), clipped."""
    g = np.where(np.isfinite(g), g, 0.0)
    return np.clip(np.floor(g + 0.5), 0, max(n_gaits - 1, 0)).astype(int)


def _creature(result, gait: str, notes: list[str]):
    """The gait block's creature, or None (with a note)."""
    from gaitflow.blocks.locomotion.creature import parse_creature
    try:
        spec = result.diagram.blocks[gait].p.creature
    except (AttributeError, KeyError, TypeError):
        notes.append(f"no creature parameter on block {gait!r}; leg and gait names are indices")
        return None
    if isinstance(spec, str):     # a file name: the gait block itself takes only the mapping
        notes.append(f"the creature parameter of block {gait!r} is not a mapping; leg and gait names are indices")
        return None
    return parse_creature(spec)


def _lift_offs(contact: np.ndarray) -> list[np.ndarray]:
    """Per leg, sample indices k with contact[k-1] True and contact[k] False."""
    down = contact[:-1] & ~contact[1:]
    return [np.flatnonzero(down[:, leg]) + 1 for leg in range(contact.shape[1])]


def _most_common(values: np.ndarray) -> int:
    """The most frequent of the integers ``values``; of equally frequent ones the first
    to occur (Counter.most_common's choice)."""
    kinds, first, counts = np.unique(values, return_index=True, return_counts=True)
    tied = np.flatnonzero(counts == counts.max())
    return int(kinds[tied[np.argmin(first[tied])]])


# ---- the metric ----------------------------------------------------------------------------
@register_metric("locomotion")
def locomotion(result, gait: str = "gait", body: str = "body", command: str = "command",
               clearance: str = "clearance", contact: str = "contact", lp: str = "lp", legs: str = "legs",
               settle: float = 2.0, window=None) -> dict:
    notes: list[str] = []
    t = np.asarray(result.t, float).reshape(-1)
    n = len(t)
    signals = result.signals
    kinematics = legs   # the block's name (``legs`` below is the leg names)

    def get(name: str, what: str):
        if name in signals:
            arr = np.asarray(signals[name])
            return arr.reshape(n, -1) if arr.ndim == 1 else arr
        notes.append(f"{name} not logged: no {what}")
        return None

    if window is None:
        t0, t1 = float(settle), math.inf
    else:
        if not isinstance(window, (list, tuple)) or len(window) != 2:
            raise ValueError(f"locomotion: window must be [t0, t1], got {window!r}")
        t0, t1 = float(window[0]), float(window[1])
    steady = (t >= t0) & (t <= t1)
    if n and not steady.any():
        notes.append(f"no samples in the steady window [{t0:g}, {t1:g}] s")

    creature = _creature(result, gait, notes)
    out: dict[str, Any] = {}

    contact_a = get(f"{gait}.contact", "duty factor, lift order, stride frequency, stability, lag")
    n_legs = (creature.n_legs if creature is not None
              else contact_a.shape[1] if contact_a is not None else 0)
    legs = list(creature.leg_names) if creature is not None else [f"leg{i}" for i in range(n_legs)]
    gait_names = [g.name for g in creature.gaits] if creature is not None else []
    n_gaits = max(len(gait_names), 1)

    def gait_name(i: int) -> str:
        return gait_names[i] if i < len(gait_names) else str(i)

    gait_a = get(f"{gait}.gait", "gait switches")
    gait_raw = gait_a[:, 0].astype(float) if gait_a is not None else None
    gait_idx = _round_index(gait_a[:, 0].astype(float), n_gaits) if gait_a is not None else None

    # -- stepping pattern --------------------------------------------------------------------
    out.update(duty_factor=None, lift_order=None, stride_frequency_hz=None, min_feet_down=None,
               diagonal_lift_lag=None)
    lifts_w: list[np.ndarray] = []
    if contact_a is not None:
        c_on = np.asarray(contact_a, float).reshape(n, -1) > 0.5
        lifts = _lift_offs(c_on) if n > 1 else [np.zeros(0, int)] * c_on.shape[1]
        lifts_w = [k[steady[k]] for k in lifts]
        dt = np.diff(t)

        duty = {}
        for leg, k in enumerate(lifts_w):
            stance = total = 0.0
            for a, b in zip(k[:-1], k[1:]):
                stance += float(np.sum(dt[a:b] * c_on[a:b, leg]))
                total += float(t[b] - t[a])
            duty[legs[leg]] = stance / total if total > 0 else None
        if all(v is None for v in duty.values()):
            notes.append("no complete stride in the steady window: no duty factor")
        out["duty_factor"] = duty

        events = sorted((int(k), leg) for leg, ks in enumerate(lifts_w) for k in ks)
        if events:
            starts = [i for i, (_, leg) in enumerate(events) if leg == 0] or [0]
            orders = []
            for j, s in enumerate(starts):
                end = starts[j + 1] if j + 1 < len(starts) else len(events)
                if j + 1 == len(starts) and len(starts) > 1:
                    break                    # the last, incomplete stride is used only if alone
                seen: list[int] = []
                for _, leg in events[s:end]:
                    if leg not in seen:
                        seen.append(leg)
                orders.append(tuple(seen))
            best = Counter(orders).most_common(1)[0][0]
            out["lift_order"] = [legs[i] for i in best]
        else:
            notes.append("no lift-off in the steady window: no lift order")

        freqs = [1.0 / float(np.median(np.diff(t[k]))) for k in lifts_w if len(k) >= 2]
        out["stride_frequency_hz"] = float(np.median(freqs)) if freqs else None

        if steady.any():
            out["min_feet_down"] = int(c_on[steady].sum(axis=1).min())

        # diagonal lag: legs sharing a phase offset in the gait in use at the lift-off
        if creature is not None:
            if gait_idx is None:
                notes.append(f"{gait}.gait not logged: diagonal lag uses the first gait")
            lags = []
            for a in range(n_legs):
                ka = lifts_w[a]
                if len(ka) < 2:
                    continue
                for b in range(a + 1, n_legs):
                    kb = lifts_w[b]
                    if len(kb) == 0:
                        continue
                    for j, k in enumerate(ka):
                        g = creature.gaits[gait_idx[k] if gait_idx is not None else 0]
                        d = abs(g.phase[a] - g.phase[b]) % 1.0
                        if min(d, 1.0 - d) > 1e-9:
                            continue
                        period = t[ka[j + 1]] - t[k] if j + 1 < len(ka) else t[k] - t[ka[j - 1]]
                        nearest = kb[np.argmin(np.abs(t[kb] - t[k]))]
                        if period > 0:
                            lags.append(abs(t[nearest] - t[k]) / period)
            out["diagonal_lift_lag"] = float(np.median(lags)) if lags else None

    # -- static stability in every gait ----------------------------------------------------------
    out["static_stability_fraction"] = out["static_stability"] = None
    c_a = get(f"{body}.c", "static stability")
    feet_a = get(f"{gait}.p_feet", "static stability")
    if contact_a is not None and c_a is not None and feet_a is not None:
        if gait_idx is None:
            notes.append(f"{gait}.gait not logged: static stability counts every steady sample as one gait")
        in_gait = gait_idx if gait_idx is not None else np.zeros(n, int)
        feet = np.asarray(feet_a, float).reshape(n, -1, 3)
        by_gait = {}
        for g in np.unique(in_gait[steady]):
            idx = np.flatnonzero(steady & (in_gait == g))
            by_gait[gait_name(int(g))] = float(np.mean(support_mask(c_a[idx, :2], feet[idx, :, :2], c_on[idx])))
        if by_gait:
            out["static_stability"] = by_gait
            main = "walk" if "walk" in by_gait else gait_name(_most_common(in_gait[steady]))
            out["static_stability_fraction"] = by_gait[main]
        else:
            notes.append("no samples in the steady window: no static stability")

    # -- speed and heading --------------------------------------------------------------------
    out.update(mean_speed=None, forward_speed=None, commanded_speed=None, speed_error_pct=None,
               heading_error_rms_deg=None)
    cdot_a = get(f"{body}.c_dot", "speed")
    vd_a = get(f"{command}.v_d", "commanded speed")
    rpy_all = signals.get(f"{body}.rpy")
    speed = np.hypot(cdot_a[:, 0], cdot_a[:, 1]) if cdot_a is not None else None
    v_cmd = np.hypot(vd_a[:, 0], vd_a[:, 1]) if vd_a is not None else None
    if steady.any():
        if speed is not None:
            out["mean_speed"] = float(np.mean(speed[steady]))
            if rpy_all is not None:   # along the heading: sway and side-steps are not speed
                yaw = np.asarray(rpy_all, float).reshape(n, 3)[:, 2]
                along = cdot_a[:, 0] * np.cos(yaw) + cdot_a[:, 1] * np.sin(yaw)
                idx = np.flatnonzero(steady)
                span = float(t[idx[-1]] - t[idx[0]])
                a = along[idx]
                out["forward_speed"] = (float(np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t[idx])) / span)
                                        if span > 0 else float(a[0]))
        if v_cmd is not None:
            out["commanded_speed"] = float(np.mean(v_cmd[steady]))
        if speed is not None and v_cmd is not None:
            cmd = out["commanded_speed"]
            moved = out["forward_speed"] if out["forward_speed"] is not None else out["mean_speed"]
            if cmd > 1e-9:
                out["speed_error_pct"] = abs(moved - cmd) / cmd * 100.0
            else:
                notes.append("commanded speed is zero: no speed error")
        rpy_a = get(f"{body}.rpy", "heading error")
        yaw_d_a = get(f"{command}.yaw_d", "heading error")
        if rpy_a is not None and yaw_d_a is not None:
            err = wrap_angle(rpy_a[steady, 2] - yaw_d_a[steady, 0])
            out["heading_error_rms_deg"] = float(np.degrees(np.sqrt(np.mean(err ** 2))))

    # -- falls and clearance (whole run) -------------------------------------------------------
    out["min_body_clearance_m"] = None
    clear_a = get(f"{clearance}.clearance", "body clearance")
    if clear_a is not None and n:
        finite = clear_a[:, 0][np.isfinite(clear_a[:, 0])]
        out["min_body_clearance_m"] = float(finite.min()) if finite.size else None
    fell = result.status == "stopped" and "fell" in str(result.message).lower()
    if out["min_body_clearance_m"] is not None and out["min_body_clearance_m"] < 0:
        fell = True
    out["fell"] = bool(fell)

    # -- jams ------------------------------------------------------------------------------------
    out.update(jams=None, jams_recovered=None)
    jams_a = get(f"{gait}.jams", "jam count")
    if jams_a is not None and n:
        out["jams"] = int(round(float(jams_a[-1, 0])))
    state_a = get(f"{gait}.leg_state", "jam recovery")
    if state_a is not None and n:
        state = np.rint(np.asarray(state_a, float)).astype(int)
        out["jams_recovered"] = bool(not np.any(state[-1] == 3))

    # -- slip --------------------------------------------------------------------------------------
    out["slip_fraction"] = None
    slip_a = get(f"{contact}.slip", "slip fraction")
    if slip_a is not None and steady.any():
        slip = np.asarray(slip_a, float) > 0.5
        if contact_a is not None:
            stance = c_on
        elif state_a is not None:
            stance = state == 4
        else:
            stance = None
            notes.append("neither contact nor leg_state logged: no slip fraction")
        if stance is not None:
            stance_w = stance[steady]
            total = int(stance_w.sum())
            out["slip_fraction"] = float((slip[steady] & stance_w).sum() / total) if total else None

    # -- gait switches (whole run) ------------------------------------------------------------------
    out.update(gait_switches=None, speed_error_max_pct=None)
    if gait_idx is not None and n:
        switches = [{"t": float(t[0]), "gait": gait_name(int(gait_idx[0]))}]
        for k in np.flatnonzero(np.diff(gait_idx)) + 1:
            # the switch starts where the blend leaves the previous gait
            start = k
            while start > 0 and gait_raw[start - 1] != float(gait_idx[k - 1]) and \
                    abs(gait_raw[start - 1] - gait_idx[k - 1]) < 1.0:
                start -= 1
            switches.append({"t": float(t[start]), "t_mid": float(t[k]), "gait": gait_name(int(gait_idx[k]))})
        out["gait_switches"] = switches
        if len(switches) > 1 and speed is not None and v_cmd is not None:
            worst = None
            for sw in switches[1:]:
                near = (t >= sw["t"] - SWITCH_BEFORE) & (t <= sw["t"] + SWITCH_AFTER) & (v_cmd > MIN_COMMAND_SPEED)
                if near.any():
                    e = float(np.max(np.abs(speed[near] - v_cmd[near]) / v_cmd[near]) * 100.0)
                    worst = e if worst is None else max(worst, e)
            out["speed_error_max_pct"] = worst

    # -- force distribution -----------------------------------------------------------------------
    out["lp_residual"] = None
    res_a = get(f"{lp}.residual", "LP residual")
    if res_a is not None:
        r = res_a[steady, 0].astype(float)
        r = r[np.isfinite(r)]
        if r.size:
            out["lp_residual"] = {"mean": float(r.mean()), "p95": float(np.percentile(r, 95)),
                                  "max": float(r.max())}

    # -- reach, flight, and why a fall happened -----------------------------------------------------
    out["reach_error_m"] = None
    reach_a = signals.get(f"{kinematics}.reach_error")
    if reach_a is not None and n:
        e = np.asarray(reach_a, float).reshape(n, -1)
        out["reach_error_m"] = {"max": float(np.max(e)), "p99": float(np.percentile(e, 99)),
                                "over_1cm_fraction": float(np.mean(e > REACH_LIMIT))}
    else:
        notes.append(f"{kinematics}.reach_error not logged: no reach error")
    out["no_foot_down_s"] = None
    if contact_a is not None and n > 1:
        airborne = ~c_on.any(axis=1)
        out["no_foot_down_s"] = float(np.sum(np.diff(t)[airborne[:-1]]))
    out["fall"] = fall_diagnosis(result, out["fell"], gait, body, contact, lp, kinematics, clearance, creature) \
        if out["fell"] else None

    out["locomotion_window"] = [t0, t1 if math.isfinite(t1) else (float(t[-1]) if n else None)]
    out["locomotion_notes"] = notes
    return jsonable(out)


def _hull_distance(point: np.ndarray, feet: np.ndarray) -> float:
    """Distance (m) from a 2-D point to the convex hull of the feet (0 inside; inf with
    none): outside it, the nearest point is on an edge, a segment between two feet."""
    if len(feet) == 0:
        return math.inf
    if len(feet) >= 3 and support_mask(point[None], feet[None], np.ones((1, len(feet)), bool))[0]:
        return 0.0
    best = float(np.min(np.hypot(*(feet - point).T)))
    for i in range(len(feet)):
        for j in range(i + 1, len(feet)):
            a, b = feet[i], feet[j]
            ab = b - a
            q = a + np.clip(np.dot(point - a, ab) / max(float(np.dot(ab, ab)), 1e-18), 0.0, 1.0) * ab
            best = min(best, float(np.hypot(*(point - q))))
    return best


def fall_diagnosis(result, fell: bool, gait="gait", body="body", contact="contact", lp="lp", legs="legs",
                   clearance="clearance", creature=None) -> dict | None:
    """Why a run fell: the first, in the FALL_LOOKBACK seconds before the fall, of the force
    limit saturated (a foot's commanded force at the LP's f_max, eq. 7), the c.o.g. outside
    the support (farther than SUPPORT_MARGIN x leg length from the feet's hull), a foot out
    of reach (reach error over 1 cm), slip, or the LP residual above half the weight; each
    with the time it first happened (``causes``), and the fall's time."""
    if not fell:
        return None
    t = np.asarray(result.t, float).reshape(-1)
    n = len(t)
    sig = result.signals

    def arr(name):
        return np.asarray(sig[name], float).reshape(n, -1) if name in sig else None

    clear = arr(f"{clearance}.clearance")
    below = np.flatnonzero(clear[:, 0] < 0) if clear is not None else np.zeros(0, int)
    t_fall = float(t[below[0]]) if below.size else float(t[-1])
    near = (t >= t_fall - FALL_LOOKBACK) & (t <= t_fall)
    causes: dict[str, float] = {}

    def first(name, mask):
        k = np.flatnonzero(mask & near)
        if k.size:
            causes[name] = float(t[k[0]])

    blocks = getattr(result.diagram, "blocks", {})
    f_max = getattr(getattr(blocks.get(lp), "p", None), "f_max", None)
    f_feet = arr(f"{contact}.f_feet")
    if f_max is not None and f_feet is not None:
        first("force limit saturated", np.any(np.abs(f_feet) >= f_max * (1 - 1e-6), axis=1))
    contact_a, c, feet = arr(f"{gait}.contact"), arr(f"{body}.c"), arr(f"{gait}.p_feet")
    if contact_a is not None and c is not None and feet is not None:
        down = contact_a > 0.5
        feet = feet.reshape(n, -1, 3)[:, :, :2]
        length = creature.leg_length if creature is not None else 1.0
        out = np.zeros(n, bool)
        for k in np.flatnonzero(near):
            out[k] = _hull_distance(c[k, :2], feet[k][down[k]]) > SUPPORT_MARGIN * length
        first("c.o.g. outside the support", out)
    reach = arr(f"{legs}.reach_error")
    if reach is not None:
        first("a foot out of reach", np.any(reach > REACH_LIMIT, axis=1))
    slip = arr(f"{contact}.slip")
    if slip is not None:
        first("slip", np.any(slip > 0.5, axis=1))
    residual = arr(f"{lp}.residual")
    if residual is not None and creature is not None:
        first("LP residual", residual[:, 0] > -0.5 * creature.mass * GRAVITY[2])
    cause = min(causes, key=causes.get) if causes else "unknown"
    return {"t": t_fall, "cause": cause, "t_cause": causes.get(cause), "causes": causes}


@register_metric("pursuit")
def pursuit(result, ball: str = "ball", planner: str = "planner") -> dict:
    """Catches of the ball (§8): how many, and when (the times the catch count rose)."""
    catches = np.asarray(result[f"{ball}.catches"]).reshape(-1)
    rises = np.flatnonzero(np.diff(catches) > 0) + 1
    out = {"catches": int(catches[-1]) if catches.size else 0,
           "catch_times": [float(result.t[i]) for i in rises]}
    key = f"{planner}.searching"
    if key in result.signals:
        out["searching_fraction"] = float(np.mean(result.signals[key]))
    return out
