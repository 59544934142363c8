"""Tier 1: the kinematic legs, head, neck and tail (blocks.kinematics; paper §2, §7, §8).

The legs are checked against a forward kinematics written here from the documented
conventions (not the block's own): angles -> tip must round-trip, segment lengths must
hold, the middle joint must bend the way the creature file says, limits must hold, and
an unreachable foot must give a finite, straight, clamped leg with reach_error > 0.
The head is checked for its gaze (at a target within its limits, clamped outside),
the tail for its period, the head noise for its std, correlation and determinism.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState, SampleTime
from gaitflow.blocks.framework.params import ParamError, bind_params
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.kinematics import HeadNeckTail, LegKinematics
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.diagrams.model.yamlio import load_file
from gaitflow.solvers.simulate import simulate

CREATURES = shipped.path("creatures")


def creature(name: str) -> dict:
    return creature_to_dict(parse_creature(load_file(CREATURES / f"{name}.yaml")))


DOG, HEX = creature("dog"), creature("hexapod")


def make(cls, in_shapes, **params):
    pset, errors = bind_params(cls.params, params)
    assert not errors, errors
    blk = cls("b", pset)
    in_shapes = [tuple(s) for s in in_shapes]
    blk.bind_shapes(in_shapes, [tuple(s) for s in blk.output_shapes(in_shapes)])
    return blk


def legs_block(cr, **params) -> LegKinematics:
    return make(LegKinematics, [(len(cr["legs"]), 3), (3,), (3, 3)], creature=cr, **params)


def head_block(cr=DOG, **params) -> HeadNeckTail:
    return make(HeadNeckTail, [(3,), (3, 3), (), (3,)], creature=cr, **params)


def new_state(blk, seed=0) -> BlockState:
    d = blk.initial_discrete_state()
    return BlockState(None if d is None else copy.deepcopy(d), None,
                      np.random.default_rng(seed))


def rot(roll, pitch, yaw) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


def random_pose(rng):
    c = rng.uniform([-2, -2, 0.3], [2, 2, 0.7])
    R = rot(*rng.uniform([-0.25, -0.25, -math.pi], [0.25, 0.25, math.pi]))
    return c, R


def fk(cr: dict, joints: np.ndarray, c, R) -> np.ndarray:
    """World hip, middle joint, paw joint, tip (n, 4, 3) of the documented conventions:
    roll about body x (> 0 abducts), then the segments in the rolled x-z plane at absolute
    angles a1 = hip_pitch, a2 = a1 + ankle, a3 = a2 + paw (from straight down, > 0 forward)."""
    out = []
    for leg, (hp, hr, ank, paw) in zip(cr["legs"], joints):
        phi = hr if leg["hip"][1] >= 0 else -hr
        down = np.array([0.0, math.sin(phi), -math.cos(phi)])
        fwd = np.array([1.0, 0.0, 0.0])
        p = np.array(leg["hip"], float)
        pts = [p]
        a = 0.0
        segs = list(leg["segments"]) + [0.0] * (3 - len(leg["segments"]))
        for L, dj in zip(segs, (hp, ank, paw)):
            a += dj
            p = p + L * (math.sin(a) * fwd + math.cos(a) * down)
            pts.append(p)
        out.append([c + R @ q for q in pts])
    return np.array(out)


def limits(cr: dict) -> tuple[np.ndarray, np.ndarray]:
    lim = np.array([[leg["joint_limits"][k] for k in ("hip_pitch", "hip_roll", "knee", "paw")]
                    for leg in cr["legs"]])
    return lim[:, :, 0], lim[:, :, 1]


def feet_in_range(cr: dict, rng, c, R, down=(0.75, 0.98)) -> np.ndarray:
    """Random feet a leg reaches within its joint limits: within its fore-aft reach (and
    40 % of its length) and its lateral reach, 75-98 % of its length from the hip. (A
    folded leg reaching far forward or back meets the hip-pitch limits of ±1.3 rad.)"""
    feet = []
    for leg in cr["legs"]:
        L = sum(leg["segments"])
        side = 1.0 if leg["hip"][1] >= 0 else -1.0
        while True:
            x = rng.uniform(-1, 1) * min(leg["reach"]["forward"], 0.4 * L)
            y = side * rng.uniform(-0.3, 1.0) * leg["reach"]["lateral"]
            dist = rng.uniform(*down) * L
            if x * x + y * y < 0.8 * dist * dist:
                break
        d = np.array([x, y, -math.sqrt(dist * dist - x * x - y * y)])
        feet.append(c + R @ (np.array(leg["hip"]) + d))
    return np.array(feet)


# ---- legs: round trip, lengths, bend, limits ------------------------------------------
@pytest.mark.parametrize("name", ["dog", "hexapod"])
def test_reachable_feet_round_trip(name):
    cr = creature(name)
    blk = legs_block(cr)
    lo, hi = limits(cr)
    rng = np.random.default_rng(1)
    for _ in range(200):
        c, R = random_pose(rng)
        feet = feet_in_range(cr, rng, c, R)
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        assert joints.shape == (len(feet), 4) and points.shape == (len(feet), 4, 3) and err.shape == (len(feet),)
        np.testing.assert_allclose(fk(cr, joints, c, R)[:, 3], feet, atol=1e-9)
        np.testing.assert_allclose(points, fk(cr, joints, c, R), atol=1e-9)
        np.testing.assert_array_equal(err, 0.0)
        assert np.all(joints >= lo - 1e-12) and np.all(joints <= hi + 1e-12)


def test_two_segment_legs_recover_the_angles():
    """A 2-segment leg has one solution per bend direction: IK(FK(q)) = q."""
    cr = DOG
    blk = legs_block(cr)
    front = [i for i, leg in enumerate(cr["legs"]) if len(leg["segments"]) == 2]
    assert front == [0, 1]
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(200):
        c, R = random_pose(rng)
        q = np.zeros((4, 4))
        q[:, 0] = rng.uniform(-1.0, 1.0, 4)
        q[:, 1] = rng.uniform(-0.5, 0.5, 4)
        q[:, 2] = rng.uniform(0.2, 2.4, 4)       # bend back: ankle >= 0
        # the IK puts the foot below the hip in the leg's plane (else roll is ambiguous)
        below = np.array([sum(L * math.cos(a) for L, a in zip(leg["segments"], (q[i, 0], q[i, 0] + q[i, 2])))
                          for i, leg in enumerate(cr["legs"])])
        keep = [i for i in front if below[i] > 0.05]
        feet = fk(cr, q, c, R)[:, 3]
        joints, _, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        np.testing.assert_allclose(joints[keep], q[keep], atol=1e-9)
        assert np.all(err[keep] == 0.0)
        checked += len(keep)
    assert checked > 250


@pytest.mark.parametrize("name", ["dog", "hexapod"])
def test_segment_lengths_preserved(name):
    cr = creature(name)
    blk = legs_block(cr)
    rng = np.random.default_rng(3)
    c, R = random_pose(rng)
    for scale in (0.3, 0.8, 1.5, 4.0):          # folded, natural, stretched, far out of reach
        feet = c + (feet_in_range(cr, rng, c, R) - c) * scale
        _, points, _ = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        for i, leg in enumerate(cr["legs"]):
            segs = list(leg["segments"]) + [0.0] * (3 - len(leg["segments"]))
            np.testing.assert_allclose(np.linalg.norm(np.diff(points[i], axis=0), axis=1), segs, atol=1e-12)
            np.testing.assert_allclose(points[i, 0], c + R @ np.array(leg["hip"]), atol=1e-12)


def test_bend_direction():
    """Front legs (bend: back) put the middle joint behind the hip-tip line, hind legs
    (bend: forward) ahead of it; the ankle's sign follows."""
    blk = legs_block(DOG)
    rng = np.random.default_rng(4)
    c, R = np.array([0.0, 0.0, 0.5]), np.eye(3)
    for _ in range(100):
        feet = feet_in_range(DOG, rng, c, R)
        joints, points, _ = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        hip, knee, tip = points[:, 0], points[:, 1], points[:, 3]
        x_line = hip[:, 0] + (tip[:, 0] - hip[:, 0]) * (knee[:, 2] - hip[:, 2]) / (tip[:, 2] - hip[:, 2])
        assert np.all(knee[:2, 0] < x_line[:2] - 0.01), "front knee must point backward"
        assert np.all(knee[2:, 0] > x_line[2:] + 0.01), "hind knee must point forward"
        assert np.all(joints[:2, 2] > 0) and np.all(joints[2:, 2] < 0)
        assert np.all(joints[:2, 3] == 0.0)          # no paw joint on the front legs


def test_paw_segment_rule():
    """paw_tilt 0: the paw segment stays vertical (the world's vertical seen in the leg's
    plane), even with the body pitched; default 0.5: it tilts half as far as the hip-foot
    line, the same way."""
    c = np.array([0.0, 0.0, 0.5])
    rng = np.random.default_rng(5)
    vertical = legs_block(DOG, paw_tilt=0.0)
    checked = 0
    for _ in range(50):
        R = rot(rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2), rng.uniform(-3, 3))
        feet = feet_in_range(DOG, rng, c, R, down=(0.75, 0.9))
        joints, points, err = vertical.output(0.0, vertical.Inputs(feet, c, R), None, new_state(vertical))
        assert np.all(err == 0.0)
        for i in (2, 3):
            if abs(joints[i, 0]) == 1.3:     # hip at its limit: the paw gives way (see _hip_at_limit)
                continue
            checked += 1
            phi = joints[i, 1] * (1 if DOG["legs"][i]["hip"][1] >= 0 else -1)
            normal = R @ np.array([0.0, math.cos(phi), math.sin(phi)])      # the leg plane's normal
            down = np.array([0.0, 0.0, -1.0]) - np.dot([0.0, 0.0, -1.0], normal) * normal
            assert angle_between(points[i, 3] - points[i, 2], down) < 1e-9
    assert checked > 70
    blk = legs_block(DOG)
    for dx in (-0.2, -0.1, 0.0, 0.1, 0.15):
        feet = DOG_FEET_BELOW + [dx, 0.0, 0.0]
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, np.eye(3)), None, new_state(blk))
        assert np.all(np.abs(joints[2:, 0]) < 1.3) and np.all(err[2:] == 0.0)
        for i in (2, 3):
            hip, paw_joint, tip = points[i, 0], points[i, 2], points[i, 3]
            line = math.atan2(tip[0] - hip[0], hip[2] - tip[2])
            seg = math.atan2(tip[0] - paw_joint[0], paw_joint[2] - tip[2])
            assert seg == pytest.approx(0.5 * line, abs=1e-9)


DOG_FEET_BELOW = np.array([[0.24, 0.09, 0.0], [0.24, -0.09, 0.0], [-0.36, 0.09, 0.0], [-0.36, -0.09, 0.0]])


@pytest.mark.parametrize("name", ["dog", "hexapod"])
def test_joint_limits_hold_for_any_foot(name):
    cr = creature(name)
    blk = legs_block(cr)
    lo, hi = limits(cr)
    n = len(cr["legs"])
    rng = np.random.default_rng(6)
    for _ in range(300):
        c, R = random_pose(rng)
        feet = c + rng.normal(0.0, 0.6, (n, 3))
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        assert np.isfinite(joints).all() and np.isfinite(points).all() and np.isfinite(err).all()
        assert np.all(joints >= lo - 1e-12) and np.all(joints <= hi + 1e-12)
        # whatever was reached, reach_error is the distance to it
        np.testing.assert_allclose(err, np.linalg.norm(points[:, 3] - feet, axis=1), atol=1e-9)


def test_hip_pitch_limit_clamps():
    """A front foot far back and high needs hip_pitch below its limit (-1.7): the hip stops
    at it, the lower segment aims at the foot, and the miss is reported. A hind foot far
    forward needs hip_pitch > 1.3: the hip stops at 1.3 and the lower two segments still
    reach it (the paw joint gives way)."""
    blk = legs_block(DOG)
    c, R = np.array([0.0, 0.0, 0.5]), np.eye(3)
    hips = np.array([leg["hip"] for leg in DOG["legs"]]) + c
    feet = hips + np.array([[-0.35, 0.0, -0.2]] * 2 + [[0.52, 0.0, -0.05]] * 2)
    joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
    lo, hi = limits(DOG)
    np.testing.assert_allclose(joints[:, 0], [lo[0, 0], lo[1, 0], hi[2, 0], hi[3, 0]])
    assert np.all(err[:2] > 0.03)
    np.testing.assert_array_equal(err[2:], 0.0)
    # the front leg's lower segment points from its knee at the foot
    np.testing.assert_allclose(angle_between(points[0, 3] - points[0, 1], feet[0] - points[0, 1]), 0.0, atol=1e-9)
    assert np.all(joints >= lo) and np.all(joints <= hi)


def test_unreachable_feet_stretch_the_leg():
    blk = legs_block(DOG)
    c, R = np.array([0.0, 0.0, 0.5]), np.eye(3)
    hips = np.array([leg["hip"] for leg in DOG["legs"]]) + c
    lengths = np.array([sum(leg["segments"]) for leg in DOG["legs"]])
    # straight below, 1 m down: the leg hangs straight, short by 1 m - its length
    joints, points, err = blk.output(0.0, blk.Inputs(hips - [0, 0, 1.0], c, R), None, new_state(blk))
    np.testing.assert_allclose(err, 1.0 - lengths, atol=1e-12)
    np.testing.assert_allclose(joints, 0.0, atol=1e-12)
    np.testing.assert_allclose(points[:, 3], hips - np.c_[np.zeros((4, 2)), lengths], atol=1e-12)
    # far forward and down, in the leg's reach cone: stretched straight toward the foot
    target = hips + [0.5, 0.0, -0.7]
    joints, points, err = blk.output(0.0, blk.Inputs(target, c, R), None, new_state(blk))
    direction = (target - hips) / np.linalg.norm(target - hips, axis=1)[:, None]
    np.testing.assert_allclose(points[:, 3], hips + lengths[:, None] * direction, atol=1e-9)
    np.testing.assert_allclose(err, np.linalg.norm(target - hips, axis=1) - lengths, atol=1e-9)
    # degenerate: the foot at the hip, or above it
    for feet in (hips, hips + [0.0, 0.0, 0.3], hips + [0.0, 0.4, 0.0]):
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        assert np.isfinite(joints).all() and np.isfinite(points).all()
        assert np.all(err > 0)


def test_leg_block_declarations():
    blk = legs_block(HEX)
    assert blk.out_shapes == [(6, 4), (6, 4, 3), (6,)]
    assert blk.sample_time() is None
    assert legs_block(DOG, period=0.01).sample_time() == SampleTime(0.01)
    with pytest.raises(ParamError, match="p_feet"):
        make(LegKinematics, [(4, 3), (3,), (3, 3)], creature=HEX)
    bad = dict(DOG, legs=[dict(DOG["legs"][0], segments=[0.3])])
    pset, errors = bind_params(LegKinematics.params, {"creature": bad})
    assert not errors
    with pytest.raises(ParamError, match="segments"):
        LegKinematics("b", pset)


def test_legs_in_a_diagram():
    """Wired from constants it runs at the constants' rate and gives what output gives."""
    c, R = np.array([0.1, -0.2, 0.5]), rot(0.05, -0.1, 0.7)
    feet = feet_in_range(DOG, np.random.default_rng(7), c, R)
    b = DiagramBuilder("legs")
    b.add("feet", "sources.Constant", k=feet.tolist())
    b.add("c", "sources.Constant", k=c.tolist())
    b.add("R", "sources.Constant", k=R.tolist())
    b.add("legs", "gait.LegKinematics", creature=DOG)
    for src, dst in (("feet.y", "legs.p_feet"), ("c.y", "legs.c"), ("R.y", "legs.R")):
        b.connect(src, dst)
    for point in ("legs.joints", "legs.points", "legs.reach_error"):
        b.log(point)
    b.settings = b.settings.replace(duration=0.01, step=0.001)
    r = simulate(b.build())
    assert r.status == "ok", r.message
    assert r["legs.joints"].shape[1:] == (4, 4)
    np.testing.assert_allclose(fk(DOG, r["legs.joints"][-1], c, R)[:, 3], feet, atol=1e-9)
    np.testing.assert_array_equal(r["legs.reach_error"], 0.0)


# ---- sprawled legs (bend: outward | inward), four segments ----------------------------
SPIDER = creature("spider")


def fk_sprawled(cr: dict, joints: np.ndarray, c, R) -> np.ndarray:
    """World hip and segment ends (n, S + 1, 3) of the documented sprawled-leg conventions:
    hip_yaw psi (column 1) about body z turns the leg's vertical plane, whose outward axis
    is u = (sin psi, +-cos psi, 0); segment k lies at the absolute angle hip_pitch + the
    joints above it (columns 2...), from straight down (-z) toward u."""
    width = joints.shape[1]
    out = []
    for leg, q in zip(cr["legs"], joints):
        side = 1.0 if leg["hip"][1] >= 0 else -1.0
        u, down = np.array([math.sin(q[1]), side * math.cos(q[1]), 0.0]), np.array([0.0, 0.0, -1.0])
        p = np.array(leg["hip"], float)
        pts, a = [p], 0.0
        for L, dj in zip(leg["segments"], (q[0], *q[2:])):
            a += dj
            p = p + L * (math.sin(a) * u + math.cos(a) * down)
            pts.append(p)
        pts += [p] * (width - len(pts))
        out.append([c + R @ x for x in pts])
    return np.array(out)


def spider_with(segments=None, bend="outward") -> dict:
    """The shipped spider with other segments (same length) or another bend; an inward leg
    gets the knee and ankle limits mirrored and its hip free to point the coxa down."""
    cr = copy.deepcopy(SPIDER)
    for leg in cr["legs"]:
        if segments is not None:
            leg["segments"] = list(segments)
        leg["bend"] = bend
        if bend == "inward":
            for k in ("knee", "ankle"):
                leg["joint_limits"][k] = [0.0, 2.8]
            leg["joint_limits"]["hip_pitch"] = [-1.5, 3.0]
    return cr


def spider_feet(cr: dict, rng, c, R, dz=0.02) -> np.ndarray:
    """Random feet inside each leg's reach box about its neutral foot, up to dz above or
    below the standing height (the checker says the box is reached)."""
    feet = []
    for leg in cr["legs"]:
        r = leg["reach"]
        d = np.array([*leg["stance_offset"], -(cr["body"]["height"] + leg["hip"][2])])
        d += [rng.uniform(-r["backward"], r["forward"]), rng.uniform(-1, 1) * r["lateral"], rng.uniform(-dz, dz)]
        feet.append(c + R @ (np.array(leg["hip"]) + d))
    return np.array(feet)


@pytest.mark.parametrize("segments", [(0.04, 0.12, 0.13, 0.05), (0.16, 0.13, 0.05), (0.20, 0.14)])
def test_sprawled_legs_round_trip(segments):
    """Any foot in the reach box is reached exactly (reach_error 0) with the body tilted and
    turned: forward kinematics of the angles reproduces the foot and the points, the joints
    stay within their limits, and a 4-segment leg's two middle joints share the bend."""
    cr = spider_with(segments)
    blk = legs_block(cr)
    lo, hi = limits_of(cr)
    rng = np.random.default_rng(11)
    arcs = 0
    for _ in range(150):
        c = np.array([*rng.uniform(-2, 2, 2), cr["body"]["height"]])
        R = rot(*rng.uniform([-0.1, -0.1, -math.pi], [0.1, 0.1, math.pi]))
        feet = spider_feet(cr, rng, c, R)
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        width = max(3, len(segments)) + 1
        assert joints.shape == (8, width) and points.shape == (8, width, 3)
        np.testing.assert_array_equal(err, 0.0)
        np.testing.assert_allclose(fk_sprawled(cr, joints, c, R)[:, -1], feet, atol=1e-9)
        np.testing.assert_allclose(points, fk_sprawled(cr, joints, c, R), atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(np.diff(points, axis=1), axis=2)[:, :len(segments)],
                                   np.tile(segments, (8, 1)), atol=1e-12)
        assert np.all(joints >= lo[:, :width] - 1e-12) and np.all(joints <= hi[:, :width] + 1e-12)
        if len(segments) == 4:                  # the arc, unless the hip is at its limit (step 5)
            arc = (joints[:, 0] > lo[:, 0]) & (joints[:, 0] < hi[:, 0])
            np.testing.assert_allclose(joints[arc, 2], joints[arc, 3], atol=1e-12)
            arcs += arc.sum()
    assert len(segments) < 4 or arcs > 1000


def limits_of(cr: dict) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits in the columns of ``joints``: hip_pitch, hip_yaw, then the knee down."""
    rows = []
    for leg in cr["legs"]:
        names = {2: ["knee"], 3: ["knee", "paw"], 4: ["knee", "ankle", "paw"]}[len(leg["segments"])]
        row = [leg["joint_limits"][k] for k in ["hip_pitch", "hip_yaw", *names]]
        rows.append(row + [[0.0, 0.0]] * (max(5, len(row)) - len(row)))
    lim = np.array(rows)
    return lim[:, :, 0], lim[:, :, 1]


def test_four_segment_leg_recovers_the_angles_of_its_rule():
    """IK(FK(q)) = q for every q of the documented rule: knee = ankle = theta (the arc) and
    the tarsus vertical (paw = -(hip_pitch + 2 theta), body level). The arc's distance
    |L1 + L2 e^(i theta) + L3 e^(2 i theta)| has a unique theta on its branch."""
    blk = legs_block(SPIDER)
    lo, hi = limits_of(SPIDER)
    rng = np.random.default_rng(12)
    c, R = np.array([0.3, -0.2, 0.1]), np.eye(3)
    checked = 0
    for _ in range(200):
        q = np.zeros((8, 5))
        q[:, 0] = rng.uniform(1.6, 3.1, 8)
        q[:, 1] = rng.uniform(-1.0, 1.0, 8)
        q[:, 2] = q[:, 3] = rng.uniform(-2.0, -0.2, 8)
        q[:, 4] = -(q[:, 0] + 2 * q[:, 2])
        pts = fk_sprawled(SPIDER, q, c, R)
        outward = np.array([np.dot(p[-1] - p[0], [math.sin(a), (1 if leg["hip"][1] >= 0 else -1) * math.cos(a), 0])
                            for p, a, leg in zip(pts, q[:, 1], SPIDER["legs"])])
        keep = outward > 0.02                       # the foot away from the midline: psi is its angle
        keep &= np.all((q >= lo) & (q <= hi), axis=1)   # and q within the limits
        joints, _, err = blk.output(0.0, blk.Inputs(pts[:, -1], c, R), None, new_state(blk))
        np.testing.assert_allclose(joints[keep], q[keep], atol=1e-9)
        assert np.all(err[keep] == 0.0)
        checked += keep.sum()
    assert checked > 1000


def test_an_out_of_reach_sprawled_foot_stretches_the_leg_toward_it():
    """A foot 0.5 m from the hip (the leg is 0.34 m): the leg lies straight along the
    hip-foot line and reach_error is the distance beyond reach, 0.5 - 0.34."""
    blk = legs_block(SPIDER)
    c, R = np.array([0.0, 0.0, 0.1]), np.eye(3)
    hips = np.array([leg["hip"] for leg in SPIDER["legs"]]) + c
    beta, psi, D = 1.1, 0.4, 0.5
    side = np.sign(hips[:, 1] - c[1])
    u = np.column_stack([np.full(8, math.sin(psi)), side * math.cos(psi), np.zeros(8)])
    direction = math.sin(beta) * u + math.cos(beta) * np.array([0.0, 0.0, -1.0])
    joints, points, err = blk.output(0.0, blk.Inputs(hips + D * direction, c, R), None, new_state(blk))
    np.testing.assert_allclose(err, D - 0.34, atol=1e-12)
    np.testing.assert_allclose(joints, np.tile([beta, psi, 0.0, 0.0, 0.0], (8, 1)), atol=1e-9)
    along = np.array([0.0, 0.04, 0.16, 0.29, 0.34])
    np.testing.assert_allclose(points, hips[:, None] + along[None, :, None] * direction[:, None], atol=1e-9)


@pytest.mark.parametrize("bend", ["outward", "inward"])
def test_an_outward_knee_is_above_and_outside_the_hip_foot_line(bend):
    """In the leg's vertical plane, the knee and the ankle (the arc's joints) of an outward leg
    lie above the hip-foot line and farther from the body's midline than the line at their
    height (a spider's knee: up and out); an inward leg's lie below and inside it. At the
    neutral stance the outward ankle (the femur-tibia joint, the leg's highest) stands above
    the hip."""
    cr = spider_with(bend=bend)
    blk = legs_block(cr)
    rng = np.random.default_rng(13)
    c, R = np.array([0.0, 0.0, cr["body"]["height"]]), np.eye(3)
    sign = 1.0 if bend == "outward" else -1.0
    for trial in range(60):
        feet = spider_feet(cr, rng, c, R) if trial else c + np.array(
            [np.array(leg["hip"]) + [*leg["stance_offset"], -cr["body"]["height"]] for leg in cr["legs"]])
        _, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        assert np.all(err == 0.0)
        hip, foot = points[:, 0], points[:, -1]

        def lateral(p):                                  # distance from the midline (body level)
            return np.abs(p[:, 1] - c[1])
        for k in (1, 2):
            joint = points[:, k]
            s = (joint[:, 2] - hip[:, 2]) / (foot[:, 2] - hip[:, 2])        # the line at the joint's height
            line_lateral = lateral(hip) + s * (lateral(foot) - lateral(hip))
            t = (lateral(joint) - lateral(hip)) / (lateral(foot) - lateral(hip))  # ... at its lateral place
            line_z = hip[:, 2] + t * (foot[:, 2] - hip[:, 2])
            assert np.all(sign * (lateral(joint) - line_lateral) > 1e-3)
            assert np.all(sign * (joint[:, 2] - line_z) > 1e-3)
        if trial == 0 and bend == "outward":
            assert np.all(points[:, 2, 2] > hip[:, 2] + 0.03)


def test_a_four_segment_mammal_leg_reaches_its_feet_in_its_rolled_plane():
    """bend: forward with four segments (the dog's hind legs split into [0.20, 0.15, 0.15,
    0.13]): feet in range are reached exactly, the segments in the hip_roll-tilted plane
    of the documented conventions, the arc's knee = ankle pointing forward."""
    cr = copy.deepcopy(DOG)
    for leg in cr["legs"][2:]:
        leg["segments"] = [0.20, 0.15, 0.15, 0.13]
        leg["joint_limits"]["ankle"] = [-2.6, 0.0]
    blk = legs_block(cr)
    rng = np.random.default_rng(14)
    arcs = 0
    for _ in range(100):
        c, R = random_pose(rng)
        feet = feet_in_range(cr, rng, c, R, down=(0.75, 0.95))
        joints, points, err = blk.output(0.0, blk.Inputs(feet, c, R), None, new_state(blk))
        assert joints.shape == (4, 5)
        np.testing.assert_array_equal(err, 0.0)
        for i, leg in enumerate(cr["legs"]):
            q = joints[i]
            phi = q[1] if leg["hip"][1] >= 0 else -q[1]
            down, fwd = np.array([0.0, math.sin(phi), -math.cos(phi)]), np.array([1.0, 0.0, 0.0])
            p, a = np.array(leg["hip"], float), 0.0
            for L, dj in zip(leg["segments"], (q[0], *q[2:])):
                a += dj
                p = p + L * (math.sin(a) * fwd + math.cos(a) * down)
            np.testing.assert_allclose(c + R @ p, feet[i], atol=1e-9)
        hind = np.abs(joints[2:, 0]) < 1.3                  # the hip within its limits: the arc
        assert np.all(joints[2:, 2][hind] < 0)
        np.testing.assert_allclose(joints[2:, 2][hind], joints[2:, 3][hind], atol=1e-12)
        arcs += hind.sum()
    assert arcs > 150


def test_spider_leg_block_declarations():
    blk = legs_block(SPIDER)
    assert blk.n_segments == 4 and blk.out_shapes == [(8, 5), (8, 5, 3), (8,)]
    assert legs_block(DOG).out_shapes == [(4, 4), (4, 4, 3), (4,)]


# ---- head, neck, tail --------------------------------------------------------------------
def step(blk, s, t, u):
    """One sample hit as the executor runs it: outputs, then the update."""
    y = blk.output(t, blk.Inputs(*u), None, s)
    s.d = blk.update(t, blk.Inputs(*u), None, s)
    return y


def angle_between(a, b) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(np.dot(a, b)))


def test_head_looks_at_a_target_within_its_limits():
    blk = head_block(head_noise=0.0, look_time=0.0)
    rng = np.random.default_rng(9)
    for _ in range(100):
        c, R = random_pose(rng)
        # a target 1-4 m away, up to 1.0 rad to either side and 0.4 rad up or down
        yaw, elev, dist = rng.uniform(-1.0, 1.0), rng.uniform(-0.4, 0.4), rng.uniform(1.0, 4.0)
        s = new_state(blk)
        head0 = blk.output(0.0, blk.Inputs(c, R, False, np.zeros(3)), None, s)[1]
        target = head0 + R @ (dist * np.array([math.cos(elev) * math.cos(yaw), math.cos(elev) * math.sin(yaw),
                                               math.sin(elev)]))
        u = (c, R, True, target)
        step(blk, s, 0.0, u)
        angles, head, gaze, points = blk.output(0.02, blk.Inputs(*u), None, s)
        assert np.linalg.norm(gaze) == pytest.approx(1.0)
        assert math.degrees(angle_between(gaze, target - head)) < 0.01
        assert abs(angles[1]) < 1.2 and abs(angles[2]) < 0.6


def test_head_is_clamped_outside_its_limits():
    blk = head_block(head_noise=0.0, look_time=0.0)
    c, R = np.array([1.0, 2.0, 0.5]), rot(0.0, 0.0, 0.4)
    for target_B, want in (([-3.0, 1.0, 0.0], (1.2, None)), ([-3.0, -1.0, 0.0], (-1.2, None)),
                           ([1.0, 0.0, 5.0], (0.0, 0.6)), ([1.0, 0.0, -5.0], (0.0, -0.6))):
        s = new_state(blk)
        u = (c, R, True, c + R @ np.array(target_B))
        step(blk, s, 0.0, u)
        angles, _, gaze, _ = blk.output(0.02, blk.Inputs(*u), None, s)
        yaw, pitch = want
        assert angles[1] == pytest.approx(yaw, abs=1e-12)
        if pitch is not None:
            assert angles[2] == pytest.approx(pitch, abs=1e-12)
            gaze_B = R.T @ gaze
            assert math.asin(gaze_B[2]) == pytest.approx(pitch)


def test_head_without_look_faces_forward_and_turns_smoothly():
    c, R = np.array([0.0, 0.0, 0.5]), rot(0.1, -0.05, 1.0)
    blk = head_block(head_noise=0.0, look_time=0.1, period=0.02)
    s = new_state(blk)
    angles, _, gaze, _ = step(blk, s, 0.0, (c, R, False, np.zeros(3)))
    np.testing.assert_allclose(gaze, R[:, 0], atol=1e-12)
    assert angles[0] == pytest.approx(DOG["head"]["neck_pitch"]) and angles[1] == 0 and angles[2] == 0
    joint = blk.output(0.0, blk.Inputs(c, R, False, np.zeros(3)), None, s)[3][1]
    target = joint + R @ np.array([1.0, 1.0, 0.0])              # 45 degrees to the left of the head joint
    step(blk, s, 0.0, (c, R, True, target))
    first = blk.output(0.02, blk.Inputs(c, R, True, target), None, s)[0][1]
    assert first == pytest.approx(math.atan2(1.0, 1.0) * (1 - math.exp(-0.2)), rel=0.05)
    for k in range(60):
        step(blk, s, 0.02 * k, (c, R, True, target))
    assert blk.output(1.2, blk.Inputs(c, R, True, target), None, s)[0][1] == pytest.approx(math.pi / 4, abs=0.03)


def test_head_geometry():
    blk = head_block(head_noise=0.0, eye_fraction=0.4)
    c, R = np.array([0.3, 0.1, 0.5]), rot(0.0, 0.2, -0.5)
    _, head, gaze, points = blk.output(0.1, blk.Inputs(c, R, False, np.zeros(3)), None, new_state(blk))
    h, t = DOG["head"], DOG["tail"]
    np.testing.assert_allclose(points[0], c + R @ np.array(h["neck_base"]))
    assert np.linalg.norm(points[1] - points[0]) == pytest.approx(h["neck_length"])
    assert np.linalg.norm(points[2] - points[1]) == pytest.approx(h["head_length"])
    np.testing.assert_allclose(head, points[1] + 0.4 * h["head_length"] * gaze)
    neck_B = R.T @ (points[1] - points[0])
    assert math.atan2(neck_B[2], neck_B[0]) == pytest.approx(h["neck_pitch"])     # up and forward
    np.testing.assert_allclose(points[3], c + R @ np.array(t["base"]))
    tail_B = R.T @ (points[4] - points[3])
    assert np.linalg.norm(tail_B) == pytest.approx(t["length"])
    assert tail_B[0] < 0 and math.asin(tail_B[2] / t["length"]) == pytest.approx(t["pitch"])


def test_tail_wags_at_its_frequency():
    f, A, dt = 1.5, 0.35, 0.02
    blk = head_block(tail_frequency=f, tail_amplitude=A, period=dt)
    s = new_state(blk)
    c, R = np.array([0.0, 0.0, 0.5]), np.eye(3)
    t = np.arange(0, 4.0, dt)
    tail = np.array([step(blk, s, tk, (c, R, False, np.zeros(3)))[0][3] for tk in t])
    np.testing.assert_allclose(tail, A * np.sin(2 * np.pi * f * t), atol=1e-12)
    spectrum = np.abs(np.fft.rfft(tail))
    freqs = np.fft.rfftfreq(len(t), dt)
    assert freqs[np.argmax(spectrum)] == pytest.approx(f, abs=0.25)
    ups = np.flatnonzero((tail[:-1] < 0) & (tail[1:] >= 0))      # one upward zero crossing a period
    assert np.mean(np.diff(t[ups])) == pytest.approx(1 / f, abs=dt)


def test_head_noise_statistics_and_determinism():
    sigma, tau, dt = 0.06, 0.8, 0.02

    def run(seed, n=40000):
        blk = head_block(head_noise=sigma, head_noise_time=tau, period=dt, look_time=0.0, head_yaw_limit=3.0)
        s = new_state(blk, seed)
        u = (np.array([0.0, 0.0, 0.5]), np.eye(3), False, np.zeros(3))
        return np.array([step(blk, s, k * dt, u)[0][1] for k in range(n)])

    yaw = run(11)
    assert np.std(yaw[200:]) == pytest.approx(sigma, rel=0.12)
    assert abs(np.mean(yaw)) < 0.2 * sigma
    lag = int(round(tau / dt))
    y = yaw[200:] - yaw[200:].mean()
    rho = float(np.dot(y[:-lag], y[lag:]) / np.dot(y, y))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.1)            # correlation time tau
    np.testing.assert_array_equal(run(11, 500), yaw[:500])
    assert not np.array_equal(run(12, 500), yaw[:500])


def test_head_in_a_diagram_is_deterministic_per_seed():
    b = DiagramBuilder("head")
    b.add("c", "sources.Constant", k=[0.0, 0.0, 0.5])
    b.add("R", "sources.Constant", k=np.eye(3).tolist())
    b.add("look", "sources.Constant", k=1, dtype="bool")
    b.add("target", "sources.Constant", k=[2.0, 1.0, 0.3])
    b.add("head", "gait.HeadNeckTail", creature=DOG)
    for src, dst in (("c.y", "head.c"), ("R.y", "head.R"), ("look.y", "head.look"), ("target.y", "head.target")):
        b.connect(src, dst)
    b.log("head.angles")
    b.log("head.gaze")
    b.settings = b.settings.replace(duration=2.0, step=0.01)
    d = b.build()
    r1, r2, r3 = simulate(d, seed=1), simulate(d, seed=1), simulate(d, seed=2)
    assert r1.status == "ok", r1.message
    np.testing.assert_array_equal(r1["head.angles"], r2["head.angles"])
    assert not np.array_equal(r1["head.angles"], r3["head.angles"])
    # after the turn (look_time 0.1 s) the gaze points roughly at the target, give or take the noise
    eyes_to_target = np.array([2.0, 1.0, 0.3]) - np.array([0.0, 0.0, 0.5])
    assert math.degrees(angle_between(r1["head.gaze"][-1], eyes_to_target)) < 25


def test_head_block_declarations():
    blk = head_block()
    assert blk.sample_time() == SampleTime(0.02)
    assert blk.feeds_through(0) == ()                     # angles: from the state only
    assert set(blk.feeds_through(2)) == {0, 1}            # gaze: c and R
    assert blk.out_shapes == [(5,), (3,), (3,), (5, 3)]
    # a creature without head or tail data still works (defaults from the body size)
    plain = dict(HEX, head={}, tail={})
    angles, head, gaze, points = head_block(plain).output(0.0, head_block(plain).Inputs(np.zeros(3), np.eye(3), False, np.zeros(3)),
                                                          None, new_state(head_block(plain)))
    assert np.isfinite(points).all()
    with pytest.raises(ParamError, match="neck_length"):
        head_block(dict(DOG, head={"neck_length": "long"}))


def test_head_points_eyes_and_gaze_are_its_angles_placed_on_the_body():
    """Every output from the documented geometry, by numpy here: g_B and t_B from the
    angles it reports, the points c + R q."""
    blk = head_block(head_noise=0.05, eye_fraction=0.3)
    h, tl = DOG["head"], DOG["tail"]
    rng = np.random.default_rng(4)
    s = new_state(blk, 3)
    for k in range(50):
        c, R = random_pose(rng)
        target = c + rng.uniform(-3, 3, 3)
        angles, eyes, gaze, points = step(blk, s, 0.01 * k, (c, R, bool(k % 2), target))
        neck_pitch, hy, hp, ty, tp = angles
        assert neck_pitch == h["neck_pitch"] and tp == tl["pitch"]
        g_B = np.array([math.cos(hp) * math.cos(hy), math.cos(hp) * math.sin(hy), math.sin(hp)])
        t_B = np.array([-math.cos(tp) * math.cos(ty), -math.cos(tp) * math.sin(ty), math.sin(tp)])
        pivot = np.array(h["neck_base"]) + h["neck_length"] * np.array([math.cos(neck_pitch), 0.0, math.sin(neck_pitch)])
        want = [h["neck_base"], pivot, pivot + h["head_length"] * g_B, tl["base"], np.array(tl["base"]) + tl["length"] * t_B]
        np.testing.assert_allclose(points, [c + R @ np.asarray(q, float) for q in want], rtol=0, atol=1e-12)
        np.testing.assert_allclose(eyes, c + R @ (pivot + 0.3 * h["head_length"] * g_B), rtol=0, atol=1e-12)
        np.testing.assert_allclose(gaze, R @ g_B, rtol=0, atol=1e-15)


def test_the_solvers_hypot_is_pythons_to_the_last_bit():
    """The compiled leg solver's hypot is CPython's math.hypot (not the C library's, which
    differs in the last bit now and then): the same joints as the plain-Python solver had."""
    from gaitflow.blocks.kernels.leg_kinematics import py_hypot
    rng = np.random.default_rng(8)
    xs = (rng.normal(size=20000) * 10.0 ** rng.uniform(-6, 6, 20000)).tolist()
    ys = (rng.normal(size=20000) * 10.0 ** rng.uniform(-3, 3, 20000)).tolist()
    special = [(0.0, 0.0), (-0.0, 2.0), (3.0, 4.0), (1e-310, 3e-310), (1e300, 1e300), (math.inf, 1.0),
               (1.0, -math.inf), (math.nan, 1.0), (math.inf, math.nan)]
    for x, y in list(zip(xs, ys)) + special:
        want, got = math.hypot(x, y), py_hypot(x, y)
        assert got == want or (math.isnan(want) and math.isnan(got)), (x, y, want, got)


def test_solve_refuses_arrays_of_other_shapes():
    """The compiled solver reads its arrays unchecked: solve checks their shapes first."""
    blk = legs_block(DOG)
    feet, c, R = np.zeros((4, 3)), np.array([0.0, 0.0, 0.5]), np.eye(3)
    assert blk.solve(feet, c, R)[0].shape == (4, 4)
    for args in ((np.zeros((6, 3)), c, R), (feet, c[:2], R), (feet, c, np.eye(2)), (feet.T, c, R)):
        with pytest.raises(ValueError, match="expected feet"):
            blk.solve(*args)
