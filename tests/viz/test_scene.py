"""The 3D scene: the drawn animal agrees with what the run recorded, overlays, camera."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.blocks.kernels.rigid_body import rpy_to_rotmat
from gaitflow.viz.creature_model import AnimalGeometry, segment_matrix
from gaitflow.viz.recording import load_recording
from gaitflow.viz.scene import OVERLAYS, Scene, Track, convex_hull_2d, friction_color, smooth_zero_phase


def test_rotation_convention_matches_the_recorded_hips(run_dirs):
    """R = Rz(yaw) Ry(pitch) Rx(roll): the hips it places are where legs.points has them."""
    rec = load_recording(run_dirs["dog_pursuit"])           # turns, so yaw, pitch and roll all vary
    R = rpy_to_rotmat(*rec.get("body.rpy").T)
    hips = np.einsum("kij,lj->kli", R, rec.creature.hips_B) + rec.get("body.c")[:, None, :]
    # legs.points is sampled slower than the log and held: compare where it was computed
    raw = rec.get("legs.points")
    fresh = np.r_[True, np.any(raw[1:] != raw[:-1], axis=(1, 2, 3))]
    err = np.linalg.norm(hips - raw[:, :, 0], axis=-1).max(axis=1)
    assert fresh.sum() > 50 and np.all(err[fresh] < 1e-6)
    assert np.abs(rec.get("body.rpy")[:, 2]).max() > 0.2
    # and the track the scene draws keeps the hips on the body between those samples
    drawn = Track(rec).legs[:, :, 0]
    k = slice(np.flatnonzero(fresh)[0], np.flatnonzero(fresh)[-1])
    assert np.linalg.norm(drawn[k] - hips[k], axis=-1).max() < 2e-3


def test_segment_matrix_maps_the_unit_segment():
    a, b = np.array([1.0, 2.0, 0.5]), np.array([1.3, 1.6, 0.1])
    m, length = segment_matrix(a, b, 0.05)
    assert np.isclose(length, np.linalg.norm(b - a))
    assert np.allclose(m[:3, :3] @ [0, 0, 1] + m[:3, 3], b)
    assert np.allclose(m[:3, :3] @ [0, 0, 0] + m[:3, 3], a)
    assert np.isclose(np.linalg.norm(m[:3, :3] @ [1, 0, 0]), 0.05)


def test_geometry_from_the_creature_files(run_dirs):
    dog = AnimalGeometry(load_recording(run_dirs["dog_trot"]).creature_dict)
    hexa = AnimalGeometry(load_recording(run_dirs["hexapod_tripod"]).creature_dict)
    assert dog.n_legs == 4 and dog.ears and dog.tail_length > 0
    assert hexa.n_legs == 6 and not hexa.ears and hexa.tail_length == 0
    # front legs two segments, hind legs three (Figure 1); the thigh is the thickest
    assert [len(r) for r in dog.seg_radius] == [2, 2, 3, 3]
    assert all(r[0] >= r[-1] for r in dog.seg_radius)
    body = dog.body_mesh()
    lo, hi = np.array(body.bounds[0::2]), np.array(body.bounds[1::2])
    assert np.all(hi - lo < 1.2 * dog.creature.size + 0.1)
    assert hi[0] - lo[0] > 0.9 * dog.L


def test_the_spider_is_drawn_with_its_four_segments_where_the_run_put_them(run_dirs):
    """legs.points of a 4-segment creature is (n, 5, 3): each leg's four segments are drawn
    between consecutive recorded points (the unit segment's ends land on them), a ball on
    each of its five joints, the knees up and out of the hips."""
    rec = load_recording(run_dirs["spider_walk"])
    assert rec.get("legs.points").shape[1:] == (8, 5, 3)
    with Scene(rec, size=(120, 90), overlays=()) as scene:
        scene.frame(1.0)
        pose = scene.track.pose(1.0)
        actors = scene.animal
        assert [len(s) for s in actors.leg_segments] == [4] * 8 and [len(j) for j in actors.leg_joints] == [5] * 8
        for i in range(8):
            pts = pose.legs[i]
            for k in range(4):
                m = np.asarray(actors.leg_segments[i][k].user_matrix)
                np.testing.assert_allclose(m[:3, 3], pts[k], atol=1e-9)
                np.testing.assert_allclose(m[:3, :3] @ [0, 0, 1] + m[:3, 3], pts[k + 1], atol=1e-9)
            for k in range(5):
                np.testing.assert_allclose(np.asarray(actors.leg_joints[i][k].user_matrix)[:3, 3], pts[k], atol=1e-9)
            assert pts[2, 2] > pts[0, 2] + 0.03                         # the knee above the hip


def test_hull():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], float)
    hull = convex_hull_2d(pts)
    assert sorted(hull.tolist()) == [0, 1, 2, 3]


def test_smoothing_has_no_lag():
    t = np.linspace(0, 10, 2001)
    y = np.sin(t)
    s = smooth_zero_phase(t, y, 0.2)
    assert np.argmax(s[:800]) == pytest.approx(np.argmax(y[:800]), abs=3)


def test_friction_colours_show_a_slippery_patch():
    ice, grass = friction_color(np.array([0.05, 0.8]))
    assert ice[2] > grass[2] + 0.3 and grass[1] > grass[2]


def test_footprints_and_overlays(run_dirs):
    rec = load_recording(run_dirs["dog_trot"])
    track = Track(rec)
    times, pos, legs = track.footprints
    assert len(times) > 8 and set(legs.tolist()) == {0, 1, 2, 3}
    assert np.all(np.diff(times) >= 0) and np.allclose(pos[:, 2], 0.0, atol=0.02)
    with Scene(rec, size=(120, 90), overlays=OVERLAYS) as scene:
        full = scene.frame(1.5)
        assert scene._force_actors and any(a.visibility for a in scene._force_actors)
        assert scene._prints_shown > 0
    with Scene(rec, size=(120, 90), overlays=()) as bare:
        plain = bare.frame(1.5)
    assert np.mean(np.abs(full.astype(int) - plain.astype(int))) > 0.2
    with pytest.raises(ValueError):
        Scene(rec, size=(64, 48), overlays=("nope",))


def test_friction_patch_is_visible_in_the_terrain(run_dirs, tmp_path):
    """A recording whose terrain block has an icy patch gets a pale-blue stretch of ground."""
    import shutil

    import yaml
    src = run_dirs["dog_trot"]
    dst = tmp_path / "ice"
    shutil.copytree(src, dst)
    d = yaml.safe_load((dst / "diagram.yaml").read_text())
    d["blocks"]["terrain"]["params"]["friction"] = {"kind": "patch", "mu_inside": 0.05, "mu_outside": 0.8,
                                                    "x_min": 2.0, "x_max": 4.0}
    (dst / "diagram.yaml").write_text(yaml.safe_dump(d))
    rec = load_recording(dst)
    with Scene(rec, size=(96, 72)) as scene:
        img = scene.texture_image.astype(int)
        lo = scene.terrain_mesh.bounds[0]
        x_span = scene.terrain_mesh.bounds[1] - lo
        col = int((3.0 - lo) / x_span * img.shape[1])
        out = int((0.5 - lo) / x_span * img.shape[1])
        assert img[:, col, 2].mean() > img[:, out, 2].mean() + 60       # blue where it is slippery
