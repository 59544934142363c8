"""The creature checker (blocks/locomotion/feasibility.py; issue 14): standing height,
workspace, stance length, support, force limit and speed bands, each error located in
the creature file with a hint; every shipped creature passes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.locomotion.creature import parse_creature
from gaitflow.blocks.locomotion.feasibility import (
    SET_DOWN_SHARE,
    box_scale,
    check_creature,
    creature_errors,
    max_band_speed,
    reach_errors,
    stance_length,
    standing_range,
    support,
)
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file, load_text

DOG_TEXT = shipped.path("creatures", "dog.yaml").read_text()


def variant(tmp_path, old: str, new: str, count: int = -1):
    """The dog's file with old replaced by new; (creature, located data, path)."""
    assert old in DOG_TEXT, old
    path = tmp_path / "dog.yaml"
    path.write_text(DOG_TEXT.replace(old, new, count))
    data = load_file(path)
    return parse_creature(data), data, path


def line_of(path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


@pytest.mark.parametrize("name", shipped.names("creature"))
def test_every_shipped_creature_passes(name):
    creature = parse_creature(load_file(shipped.find(name, "creature")))
    assert [f for f in check_creature(creature) if f.severity == "error"] == []


def test_a_floating_creature_is_refused_at_body_height(tmp_path):
    creature, data, path = variant(tmp_path, "height: 0.50", "height: 0.80")
    errors = creature_errors(creature, data, str(path))
    assert errors and all("cannot reach the ground" in e.message and "float" in e.message for e in errors)
    e = errors[0]
    assert e.loc.line == line_of(path, "height: 0.80")
    # the hint gives the heights this leg stands at: its top is the leg's length above the hip's drop
    top = float(e.hint.split(" and ")[1].split(" m")[0])
    assert top == pytest.approx(0.63 + 0.05, abs=0.015)
    assert "segments" in e.hint


def test_a_crouch_beyond_the_knee_limit_is_refused(tmp_path):
    creature, data, path = variant(tmp_path, "height: 0.50", "height: 0.12")
    errors = creature_errors(creature, data, str(path))
    assert any("crouch beyond its joint limits" in e.message for e in errors)
    assert any("knee" in (e.hint or "") for e in errors)


def test_a_foot_out_of_reach_is_refused_at_the_legs_reach(tmp_path):
    creature, data, path = variant(tmp_path, "reach: {forward: 0.36, backward: 0.36, lateral: 0.16}",
                                   "reach: {forward: 0.60, backward: 0.36, lateral: 0.16}", 1)
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 1 and errors[0].message.startswith("creature: leg LF:")
    assert "out of reach" in errors[0].message and errors[0].loc.line == line_of(path, "forward: 0.60")
    assert errors[0].hint.startswith("reach: {forward: ")


def test_the_workspace_is_the_legs_annulus():
    """An independent reference: a two-segment leg whose joints allow it to straighten
    reaches, at standing height h, exactly sqrt(L^2 - h^2) ahead of its hip and no more."""
    dog = parse_creature(load_file(shipped.find("dog", "creature")))
    leg = dog.legs[0]
    h = dog.height + leg.hip_B[2]
    x = math.sqrt(leg.length ** 2 - h ** 2)
    d = np.zeros((2, dog.n_legs, 3))
    d[:, :, 2] = -h
    d[0, 0, 0], d[1, 0, 0] = x - 1e-4, x + 2e-3
    err = reach_errors(dog, d)[:, 0]
    assert err[0] < 1e-6 and err[1] == pytest.approx(math.hypot(x + 2e-3, h) - leg.length, abs=1e-6)


def test_a_stance_too_long_for_the_reach_is_refused_with_the_speed_that_fits(tmp_path):
    creature, data, path = variant(tmp_path, "speed: [1.05, 4.0], frequency: [1.3, 0.45]",
                                   "speed: [1.05, 6.0], frequency: [1.3, 0.45]")
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 1 and "gait trot: at 6 m/s" in errors[0].message
    assert errors[0].loc.line == line_of(path, "speed: [1.05, 6.0]")
    trot = creature.gait("trot")
    limit = SET_DOWN_SHARE * 0.36 + 0.36
    assert stance_length(trot, 6.0) == pytest.approx(0.5 * 6.0 / (1.3 + 0.45 * 6.0))
    v = max_band_speed(trot, limit)     # the hint's speed: the stance there is exactly the limit
    assert stance_length(trot, v) == pytest.approx(limit, rel=1e-12)
    assert f"end the band at {v:.3g} m/s" in errors[0].hint


def test_too_low_a_force_limit_is_refused(tmp_path):
    creature, data, path = variant(tmp_path, "swing_height: 0.08", "swing_height: 0.08\nmax_foot_force: 120.0")
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 1 and "trot: with 2 feet down each must carry 147.2 N" in errors[0].message
    assert errors[0].loc.line == line_of(path, "max_foot_force")
    assert "at least 220.7 N" in errors[0].hint


def test_a_gap_between_speed_bands_is_refused(tmp_path):
    creature, data, path = variant(tmp_path, "speed: [1.05, 4.0]", "speed: [1.5, 4.0]")
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 1 and "gap from 1.25 to 1.5 m/s" in errors[0].message
    assert "at or below 1.25" in errors[0].hint


def test_support_of_the_shipped_gaits():
    dog = parse_creature(load_file(shipped.find("dog", "creature")))
    hexapod = parse_creature(load_file(shipped.find("hexapod", "creature")))
    walk, trot = support(dog, dog.gait("walk")), support(dog, dog.gait("trot"))
    assert walk.static and walk.min_feet == 3
    assert not trot.static and set(trot.carriers) == {("LF", "RH"), ("RF", "LH")}
    tripod = support(hexapod, hexapod.gait("tripod"))
    assert tripod.static and tripod.min_feet == tripod.max_feet == 3
    assert "statically stable, 3 feet down" in tripod.describe()


def test_the_support_check_is_exact_at_the_events_and_bounds_a_dense_sampling():
    """The dog's walk sways most at the limit of a stance, just before a lift-off: the
    event-based check finds that supremum, which a dense sampling of the phase clock
    (independent: every phase, the chord of x = 0 through the hull of the feet down)
    approaches from below."""
    dog = parse_creature(load_file(shipped.find("dog", "creature")))
    gait = dog.gait("walk")
    exact = support(dog, gait)
    S = exact.stance_length
    neutral = dog.hips_B[:, :2] + np.array([leg.stance_offset for leg in dog.legs])
    phases = np.arange(20000) / 20000
    psi = (phases[:, None] - np.asarray(gait.phase)) % 1.0
    x = neutral[None, :, 0] + S * (0.5 - psi / gait.duty)
    y = np.broadcast_to(neutral[None, :, 1], x.shape)
    down = psi < gait.duty
    lo, hi = np.full(len(phases), np.inf), np.full(len(phases), -np.inf)
    for i in range(4):
        for j in range(4):
            ok = down[:, i] & down[:, j] & (x[:, i] <= 0.0) & (x[:, j] > 0.0)
            yc = y[:, i] + (y[:, j] - y[:, i]) * -x[:, i] / np.where(ok, x[:, j] - x[:, i], 1.0)
            lo, hi = np.where(ok, np.minimum(lo, yc), lo), np.where(ok, np.maximum(hi, yc), hi)
    assert np.all(np.isfinite(lo))                            # the line meets the hull at every phase
    sampled = np.max(np.maximum(np.maximum(lo, -hi), 0.0))
    assert exact.static and down.sum(axis=1).min() == exact.min_feet == 3
    assert sampled <= exact.sway < sampled + 5e-5
    assert exact.sway > 1e-3                                  # 400 samples saw only a third of it


def test_line_and_point_support_is_dynamic_with_its_carriers_and_the_balance_hint():
    """The biped and the three-legged dog are not refused: their walks are reported dynamic,
    carried by lines of two feet and (the biped) single feet, and the hint names the gait
    controller's balance option, not phases that cannot help."""
    biped = parse_creature(load_file(shipped.find("biped", "creature")))
    tripod = parse_creature(load_file(shipped.find("tripod_dog", "creature")))
    b, t = support(biped, biped.gait("walk")), support(tripod, tripod.gait("walk"))
    assert not b.static and set(b.carriers) == {("L", "R"), ("L",), ("R",)} and b.min_feet == 1
    assert not t.static and {("LF", "H"), ("RF", "H"), ("LF", "RF")} <= set(t.carriers) and t.min_feet == 2
    for creature in (biped, tripod):
        found = check_creature(creature)
        assert [f.severity for f in found] == ["warning"]
        assert "dynamic, carried by" in found[0].message and "balance: capture" in found[0].hint
    dog = parse_creature(load_file(shipped.find("dog", "creature")))
    assert all("balance" not in (f.hint or "") for f in check_creature(dog))


def test_errors_are_located_in_text_too():
    data = load_text(DOG_TEXT.replace("height: 0.50", "height: 2.0"), "cat.yaml")
    errors = creature_errors(parse_creature(data), data, "cat.yaml")
    assert str(errors[0].loc).startswith("cat.yaml:")


# ---- the spider: sprawled (bend: outward), four-segment legs --------------------------------
SPIDER_TEXT = shipped.path("creatures", "spider.yaml").read_text()


def spider_variant(tmp_path, old: str, new: str):
    assert old in SPIDER_TEXT, old
    path = tmp_path / "spider.yaml"
    path.write_text(SPIDER_TEXT.replace(old, new))
    data = load_file(path)
    return parse_creature(data), data, path


def test_the_spider_passes_and_stands_lower_than_its_legs():
    """The shipped spider has no error; its sprawled legs (0.34 m) stand it at 0.10 m, its
    feet 0.20 m out: reached, and the highest it could stand is the straightened leg's
    sqrt(L^2 - r^2) (an independent reference: the leg's length and its foot's sprawl)."""
    spider = parse_creature(load_file(shipped.find("spider", "creature")))
    assert check_creature(spider) == [] or all(f.severity == "warning" for f in check_creature(spider))
    assert all(leg.sprawled and len(leg.segments) == 4 for leg in spider.legs)
    top = standing_range(spider)[:, 1]
    for leg, hi in zip(spider.legs, top):
        r = float(np.hypot(*leg.stance_offset))
        assert r > 0.5 * leg.length                       # sprawled: the feet far outside the hips
        expected = math.sqrt(leg.length ** 2 - r ** 2) - leg.hip_B[2]
        assert expected - 0.004 <= hi <= expected         # the height grid's step is 3.3 mm
    assert np.all(box_scale(spider) == 1.0)


def test_a_spider_standing_too_high_for_its_sprawl_is_refused(tmp_path):
    creature, data, path = spider_variant(tmp_path, "height: 0.10", "height: 0.30")
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 8 and all("cannot reach the ground" in e.message for e in errors)
    e = errors[2]                                          # L2: foot (0.03, 0.20) out, leg 0.34 m
    assert "sqrt(L^2 - r^2) = 0.273 m" in e.message and e.loc.line == line_of(path, "height: 0.30")
    assert "stance_offset" in e.hint and float(e.hint.split(" and ")[1].split(" m")[0]) == pytest.approx(0.273, abs=0.004)


def test_a_spider_whose_knees_cannot_fold_is_refused(tmp_path):
    creature, data, path = spider_variant(tmp_path, "knee: [-2.8, 0.0], ankle: [-2.8, 0.0]",
                                          "knee: [-0.3, 0.0], ankle: [-0.3, 0.0]")
    errors = creature_errors(creature, data, str(path))
    assert errors and all("crouch beyond its joint limits" in e.message for e in errors)
    assert "knee and ankle" in errors[0].hint


def test_a_spider_reach_box_wider_than_its_sprawl_is_refused(tmp_path):
    creature, data, path = spider_variant(tmp_path, "lateral: 0.04", "lateral: 0.16")
    errors = creature_errors(creature, data, str(path))
    assert len(errors) == 8 and all("of its reach box" in e.message for e in errors)
    # the box the hint gives for L1 (the smallest: the front and rear legs reach least) fits all
    assert errors[0].hint.startswith("reach: {forward: 0.049, backward: 0.049, lateral: 0.112}")
    fits = parse_creature(load_text(SPIDER_TEXT.replace("{forward: 0.07, backward: 0.07, lateral: 0.04}",
                                                        errors[0].hint.split("reach: ")[1].split(" fits")[0])))
    assert not [e for e in creature_errors(fits) if "reach box" in e.message]   # (its stances then are too long)
