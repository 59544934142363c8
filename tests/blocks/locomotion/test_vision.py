"""The camera sensor's fast path against a full-frame reference on fixed scenes.

The reference is the detector as it was before the fast path: the whole image rendered
with pyvista (the full terrain mesh with its checker shading, 8x multisampling), read
back whole, the red pixels' centroid and count. The fast path must see the ball in the
same frames, with bearing and elevation within one pixel's angle and the blob's radius
within a pixel; and both must agree with the geometry.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.locomotion.vision import CameraVision, GeometricVision, terrain_mesh

pytestmark = pytest.mark.viz
pv = pytest.importorskip("pyvista")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

HILL = {"kind": "bump", "height": 1.5, "width": 3.0, "center_x": 3.5}
HEAD = np.array([0.0, 0.0, 0.6])
AHEAD = np.array([1.0, 0.0, -0.05]) / math.hypot(1.0, 0.05)
# (terrain, gaze, ball): ahead, off to the left and up, far, near, at the edge of the image,
# behind, beside the frame, behind a hill and above it
SCENES = [
    ({"kind": "flat"}, AHEAD, [4.0, 0.0, 0.1]),
    ({"kind": "flat"}, AHEAD, [5.0, 2.0, 0.9]),
    ({"kind": "flat"}, AHEAD, [9.0, -2.0, 0.1]),
    ({"kind": "flat"}, AHEAD, [1.3, 0.2, 0.3]),
    ({"kind": "flat"}, np.array([1.0, 0.0, 0.0]), [3.0, 2.95, 0.6]),
    ({"kind": "flat"}, AHEAD, [-4.0, 0.0, 0.1]),
    ({"kind": "flat"}, AHEAD, [0.5, 4.0, 0.1]),
    (HILL, AHEAD, [7.0, 0.0, 0.1]),
    (HILL, AHEAD, [7.0, 0.0, 3.0]),
]


def sensor(cls, terrain):
    pset, errors = bind_params(cls.params, {"target_radius": 0.1, "terrain": terrain})
    assert not errors
    return cls("vision", pset)


def reference(block: CameraVision, head, gaze, target):
    """The full-frame detector: bearing, elevation, blob radius in pixels (or None)."""
    p = block.p
    x0, x1, y0, y1 = p.extent
    n = int((x1 - x0) / p.terrain_resolution) + 1
    xs, ys = np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n), indexing="ij")
    ground = pv.StructuredGrid(xs, ys, block._terrain.height(xs, ys))
    ground.point_data["shade"] = 0.35 + 0.15 * ((np.floor(xs) + np.floor(ys)) % 2).ravel(order="F")
    plotter = pv.Plotter(off_screen=True, window_size=(p.width, p.height))
    plotter.ren_win.SetMultiSamples(8)
    plotter.set_background((0.62, 0.75, 0.9))
    plotter.add_mesh(ground, scalars="shade", cmap="Greens", clim=(0, 1), lighting=False, show_scalar_bar=False)
    ball = plotter.add_mesh(pv.Sphere(radius=p.target_radius, theta_resolution=24, phi_resolution=24),
                            color=(1.0, 0.0, 0.0), lighting=False)
    ball.position = tuple(target)
    cam = plotter.camera
    cam.view_angle = math.degrees(p.fov_vertical)
    cam.position, cam.focal_point, cam.up = tuple(head), tuple(head + gaze), (0.0, 0.0, 1.0)
    cam.clipping_range = (0.05, 200.0)
    plotter.render()
    img = plotter.screenshot(return_img=True).astype(np.int16)
    plotter.close()
    r, g, b = img[:, :, 0], img[:, :, 1], img[:, :, 2]
    red = (r > 110) & (r > 2 * g) & (r > 2 * b)
    if red.sum() < p.min_pixels:
        return None
    rows, cols = np.nonzero(red)
    fwd = gaze / np.linalg.norm(gaze)
    left = np.cross((0.0, 0.0, 1.0), fwd)
    left /= np.linalg.norm(left)
    up = np.cross(fwd, left)
    ray = block._f * fwd + (p.width / 2 - cols.mean() - 0.5) * left + (p.height / 2 - rows.mean() - 0.5) * up
    bearing, elevation, _ = block.geometry(np.zeros(3), fwd, ray)
    return bearing, elevation, math.sqrt(red.sum() / math.pi)


def blob_radius(block, distance):
    return block._f * math.tan(math.asin(block.p.target_radius / distance))


@pytest.mark.parametrize("terrain, gaze, target", SCENES)
def test_the_fast_camera_sees_what_the_full_frame_detector_saw(terrain, gaze, target):
    camera, geometric = sensor(CameraVision, terrain), sensor(GeometricVision, terrain)
    target = np.array(target, float)
    state = BlockState(None, camera.make_cache(), np.random.default_rng(0))
    fast = camera.measure(0.0, HEAD, gaze, target, state)
    ref = reference(camera, HEAD, gaze, target)
    truth = geometric.measure(0.0, HEAD, gaze, target, None)
    assert (fast is None) == (ref is None) == (truth is None)
    if fast is None:
        return
    pixel = camera.p.fov / camera.p.width   # one pixel's angle
    assert abs(fast[0] - ref[0]) < pixel and abs(fast[1] - ref[1]) < pixel
    assert abs(blob_radius(camera, fast[2]) - ref[2]) < 1.0
    assert abs(fast[0] - truth[0]) < 2 * pixel and abs(fast[1] - truth[1]) < 2 * pixel


def test_the_scene_is_reused_across_frames_and_a_ball_out_of_view_renders_nothing():
    camera = sensor(CameraVision, {"kind": "flat"})
    state = BlockState(None, camera.make_cache(), np.random.default_rng(0))
    scene = state.cache
    renders = []
    scene.window.AddObserver("StartEvent", lambda *_: renders.append(1))
    for x in (3.0, 4.0, 5.0):
        assert camera.measure(0.0, HEAD, AHEAD, np.array([x, 0.0, 0.1]), state) is not None
    assert camera.measure(0.0, HEAD, AHEAD, np.array([-3.0, 0.0, 0.1]), state) is None
    assert state.cache is scene and len(renders) == 3


def test_a_planar_terrain_is_drawn_as_one_quad_with_its_own_heights():
    flat = sensor(CameraVision, {"kind": "flat"})
    mesh = terrain_mesh(flat._terrain, flat.p.extent, flat.p.terrain_resolution)
    assert mesh.GetNumberOfPolys() == 2
    hill = sensor(CameraVision, HILL)
    mesh = terrain_mesh(hill._terrain, hill.p.extent, hill.p.terrain_resolution)
    n = int(40 / 0.25) + 1
    assert mesh.GetNumberOfPolys() == 2 * (n - 1) ** 2
    pts = np.array([mesh.GetPoint(i) for i in range(0, mesh.GetNumberOfPoints(), 997)])
    np.testing.assert_allclose(pts[:, 2], hill._terrain.height(pts[:, 0], pts[:, 1]))
