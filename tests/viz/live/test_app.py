"""The live lab without a browser (viz/live/app.py): a click on the 3D view puts the
pursuit's ball on the ground point seen at that pixel. The check is independent of the
picking: a known ground point is projected into the image with the frame's camera
(Scene.project, the forward map), the click lands on that pixel, and the ball must land
on the point, on flat ground and on a bump, at any size the page shows the view."""
from __future__ import annotations

import numpy as np
import pytest

from gaitflow.blocks.locomotion.ground import make_terrain
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.viz.live.app import LiveLab, frame_after

BUMP = {"kind": "bump", "height": 0.3, "width": 2.0, "center_x": 2.5}
SIZE = (480, 320)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    lab = LiveLab(load_diagram("dog_live_pursuit", {"terrain": BUMP}), tmp_path_factory.mktemp("live") / "s", size=SIZE)
    lab.session.advance_to(0.3)
    lab.frame_scene()
    yield lab
    lab.scene.close()


def test_a_click_puts_the_ball_on_the_ground_point_seen_at_that_pixel(lab):
    ground = make_terrain(BUMP)
    c = lab.session.window(0.01)[1]["body.c"][-1]
    # on the bump's crest, on its flank, and on the flat beside it (all in view, ahead-left)
    for dx, dy in ((2.5, 0.0), (2.0, 0.6), (3.0, -1.5), (1.2, 1.0)):
        x, y = c[0] + dx, c[1] + dy
        target = np.array([x, y, float(ground.height(x, y))])
        (u, v), = lab.scene.project([target])
        assert 0 <= u < SIZE[0] and 0 <= v < SIZE[1], "the test point is not in view"
        point = lab.click(u, v, *SIZE)
        np.testing.assert_allclose(point, target, atol=2e-3)        # the bisection's tolerance, 0.1 mm on the ray
        # the page shows the view at half size: the same pixel, in its CSS pixels
        half = lab.click((u + 0.5) / 2 - 0.5, (v + 0.5) / 2 - 0.5, SIZE[0] / 2, SIZE[1] / 2)
        np.testing.assert_allclose(half, point, atol=1e-6)
    assert [e["value"] for e in lab.session.inputs if e.get("input") == "ball"][-1] == \
        pytest.approx(list(target[:2]), abs=2e-3)
    lab.session.step(0.05)
    ball = lab.session.window(0.01)[1]["ball.position"][-1]
    assert ball[:2] == pytest.approx(target[:2], abs=2e-3)       # put there, at rest on the ground
    assert ball[2] == pytest.approx(target[2] + 0.1, abs=2e-3)   # its centre one radius up


def test_a_click_on_the_sky_puts_nothing_anywhere(lab):
    before = len(lab.session.inputs)
    cam = lab.scene.plotter.camera
    focal = cam.focal_point
    try:
        cam.focal_point = np.array(cam.position) + [1.0, 0.0, 0.3]        # looking up: sky everywhere
        assert lab.click(SIZE[0] / 2, SIZE[1] / 2, *SIZE) is None
    finally:
        cam.focal_point = focal
    assert len(lab.session.inputs) == before


def test_the_clicks_are_in_inputs_jsonl_and_replay_to_the_same_arrays(lab, tmp_path):
    from gaitflow.solvers.session import read_inputs, replay
    lab.session.step(0.1)
    out = lab.session.save(tmp_path / "run")
    entries = read_inputs(out / "inputs.jsonl")
    assert sum(e.get("input") == "ball" for e in entries) >= 8       # every click of the first test
    saved = np.load(out / "signals.npz")
    again = replay(load_diagram(out / "diagram.yaml"), entries).result()
    for key in ("ball.position", "body.c", "body.rpy", "contact.f_feet", "planner.v_d"):
        np.testing.assert_array_equal(again[key], saved[key])


def test_the_frame_route_takes_only_a_whole_frame_number():
    assert frame_after({}) == 0
    assert frame_after({"after": "17"}) == 17
    for bad in ("abc", "1.5", "", "9" * 5000):   # the last: more digits than int() takes
        assert frame_after({"after": bad}) is None
