"""Simulated vision (§3, §8: "with simulated visual sensors, we compute the position of the
ball"). Two sensors with the same ports, so one swaps for the other in a diagram:

* ``vision.GeometricVision``: from the head's pose and the target's position, what the
  dog would see: field of view, range, the line of sight blocked by the terrain.
* ``vision.CameraVision``: renders the dog's-eye view with pyvista off-screen, finds the
  red ball by colour and estimates bearing and distance from the blob.

Both sample at ``period`` (e.g. 30 Hz) and report ``latency`` late (a FIFO of samples in
the discrete state).
"""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels.rigid_body import wrap_angle
from gaitflow.blocks.locomotion.ground import TERRAIN, make_terrain

_FIELDS = 7   # visible, bearing, elevation, distance, estimate x, y, z


class _VisionBase(Block):
    """Shared sampling, latency FIFO and outputs of the two sensors."""

    base_params = (TERRAIN,
                   Param("fov", "float", 1.6, "horizontal field of view", "rad", bounds=(0.01, 2 * math.pi)),
                   Param("fov_vertical", "float", 1.2, "vertical field of view", "rad", bounds=(0.01, math.pi)),
                   Param("range", "float", 30.0, "how far the dog can see", "m", bounds=(0.0, None)),
                   Param("period", "float", 0.035, "sample period (about 30 Hz; a whole number of 5 ms steps)", "s", bounds=(1e-4, None)),
                   Param("latency", "float", 0.1, "how late a sample is reported (whole samples)", "s",
                         bounds=(0.0, None)),
                   Param("bearing_noise", "float", 0.0, "std of the bearing and elevation noise", "rad",
                         bounds=(0.0, None)),
                   Param("distance_noise", "float", 0.0, "std of the relative distance noise", bounds=(0.0, None)))
    inputs = (Port("head_position", (3,), unit="m", doc="where the eyes are, world"),
              Port("gaze", (3,), doc="unit vector the head looks along, world"),
              Port("target", (3,), unit="m", doc="the ball's centre, world"))
    outputs = (Port("visible", (), "bool", doc="the target is seen"),
               Port("bearing", (), unit="rad", doc="azimuth of the target from the gaze, positive left"),
               Port("elevation", (), unit="rad", doc="elevation of the target above the gaze"),
               Port("distance", (), unit="m", doc="distance from the head to the target"),
               Port("estimate", (3,), unit="m", doc="estimated position of the target, world"))
    feedthrough = False

    def __init__(self, name, p):
        self._terrain = make_terrain(dict(p.terrain))
        self._delay = int(round(p.latency / p.period))
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period)

    def declare_states(self):
        return (State("fifo", (self._delay + 1, _FIELDS),
                      doc="samples not yet reported, oldest first: visible, bearing, elevation, distance, estimate"),)

    def initial_discrete_state(self):
        return {"fifo": np.zeros((self._delay + 1, _FIELDS))}

    def output(self, t, u, x, s):
        v = s.d["fifo"][0]
        return bool(v[0] > 0.5), float(v[1]), float(v[2]), float(v[3]), v[4:7].copy()

    def update(self, t, u, x, s):
        head, gaze, target = u.head_position, u.gaze, u.target
        seen = self.measure(t, head, gaze, target, s)
        row = np.zeros(_FIELDS)
        if seen is not None:
            bearing, elevation, distance = seen
            p = self.p
            if p.bearing_noise > 0:
                bearing += s.rng.normal(0.0, p.bearing_noise)
                elevation += s.rng.normal(0.0, p.bearing_noise)
            if p.distance_noise > 0:
                distance *= max(1.0 + s.rng.normal(0.0, p.distance_noise), 0.05)
            gaze_az = math.atan2(gaze[1], gaze[0])
            gaze_el = math.atan2(gaze[2], math.hypot(gaze[0], gaze[1]))
            az, el = gaze_az + bearing, gaze_el + elevation
            est = head + distance * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
            row[:] = (1.0, bearing, elevation, distance, *est)
        fifo = np.vstack([s.d["fifo"][1:], row])
        return {"fifo": fifo}

    def geometry(self, head, gaze, target):
        """Bearing, elevation and distance of the target from the head (no visibility test)."""
        d = np.asarray(target, float) - head
        distance = float(np.linalg.norm(d))
        az = math.atan2(d[1], d[0])
        el = math.atan2(d[2], math.hypot(d[0], d[1]))
        gaze_az = math.atan2(gaze[1], gaze[0])
        gaze_el = math.atan2(gaze[2], math.hypot(gaze[0], gaze[1]))
        return wrap_angle(az - gaze_az), el - gaze_el, distance

    def measure(self, t, head, gaze, target, s):  # pragma: no cover - abstract
        raise NotImplementedError


@register("vision.GeometricVision")
class GeometricVision(_VisionBase):
    """What the dog sees, by geometry: inside the field of view and range, and the line
    of sight from the eyes to the target's top not below the terrain anywhere.
    """

    params = _VisionBase.base_params + (
        Param("sight_samples", "int", 40, "points tested along the line of sight", bounds=(2, 100_000)),
        Param("target_radius", "float", 0.1, "radius of the target: its top must be in sight", "m",
              bounds=(0.0, None)))

    def measure(self, t, head, gaze, target, s):
        p = self.p
        bearing, elevation, distance = self.geometry(head, gaze, target)
        if distance > p.range or abs(bearing) > p.fov / 2 or abs(elevation) > p.fov_vertical / 2:
            return None
        if not self.line_of_sight(head, np.asarray(target, float) + (0.0, 0.0, p.target_radius)):
            return None
        return bearing, elevation, distance

    def line_of_sight(self, a, b) -> bool:
        """No terrain above the segment from a to b (its end points excluded)."""
        k = np.linspace(0.0, 1.0, self.p.sight_samples)[1:-1, None]
        pts = a + (b - a) * k
        return bool(np.all(self._terrain.height(pts[:, 0], pts[:, 1]) < pts[:, 2]))


@register("vision.CameraVision")
class CameraVision(_VisionBase):
    """The dog's-eye view rendered off-screen with pyvista at a low resolution; the red
    ball found by colour; bearing and elevation from the blob's centroid through a pinhole
    camera, distance from its apparent size (r / sin(angular radius)). A swap-in for
    GeometricVision: same ports.
    """

    params = _VisionBase.base_params + (
        Param("width", "int", 240, "image width", "px", bounds=(16, 4096)),
        Param("height", "int", 160, "image height", "px", bounds=(16, 4096)),
        Param("target_radius", "float", 0.1, "radius of the ball (for the distance)", "m", bounds=(1e-3, None)),
        Param("min_pixels", "int", 2, "red pixels needed to see the ball", bounds=(1, None)),
        Param("extent", "array", [-20.0, 20.0, -20.0, 20.0], "terrain drawn: x_min, x_max, y_min, y_max", "m",
              shape=(4,)),
        Param("terrain_resolution", "float", 0.25, "terrain mesh spacing", "m", bounds=(0.01, None)))

    def __init__(self, name, p):
        super().__init__(name, p)
        aspect = p.width / p.height
        self._f = (p.height / 2.0) / math.tan(p.fov_vertical / 2.0)   # focal length in pixels
        if abs(2 * math.atan(math.tan(p.fov_vertical / 2) * aspect) - p.fov) > 0.05:
            raise ParamError(f"fov {p.fov:.3f} rad does not match fov_vertical {p.fov_vertical:.3f} rad and "
                             f"the image's aspect {p.width}x{p.height} "
                             f"(expected fov = {2 * math.atan(math.tan(p.fov_vertical / 2) * aspect):.3f})")

    def make_cache(self):
        return _Camera(self)

    def measure(self, t, head, gaze, target, s):
        p = self.p
        img = s.cache.render(head, gaze, target)
        r, g, b = (img[:, :, k].astype(np.int16) for k in range(3))
        red = (r > 110) & (r > 2 * g) & (r > 2 * b)   # the ball, and its anti-aliased rim
        n = int(red.sum())
        if n < p.min_pixels:
            return None
        rows, cols = np.nonzero(red)
        u_c, v_c = cols.mean() + 0.5, rows.mean() + 0.5
        # the centroid's ray through the pinhole, in the world: forward, left and up axes
        fwd = np.asarray(gaze, float) / np.linalg.norm(gaze)
        left = np.cross((0.0, 0.0, 1.0), fwd)
        left /= np.linalg.norm(left) or 1.0
        up = np.cross(fwd, left)
        ray = self._f * fwd + (p.width / 2.0 - u_c) * left + (p.height / 2.0 - v_c) * up
        bearing, elevation, _ = self.geometry(np.zeros(3), fwd, ray)
        r_px = math.sqrt(n / math.pi)
        distance = p.target_radius / math.sin(math.atan(r_px / self._f))
        if distance > p.range:
            return None
        return bearing, elevation, distance


class _Camera:
    """The off-screen pyvista scene of one run (a render cache, not simulation state)."""

    def __init__(self, block: CameraVision):
        import pyvista as pv
        import vtk
        vtk.vtkObject.GlobalWarningDisplayOff()   # no "bad X server" chatter off-screen
        p = block.p
        self.block = block
        x0, x1, y0, y1 = p.extent
        nx = int((x1 - x0) / p.terrain_resolution) + 1
        ny = int((y1 - y0) / p.terrain_resolution) + 1
        xs, ys = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny), indexing="ij")
        zs = block._terrain.height(xs, ys)
        ground = pv.StructuredGrid(xs, ys, zs)
        checker = ((np.floor(xs) + np.floor(ys)) % 2).ravel(order="F")
        ground.point_data["shade"] = 0.35 + 0.15 * checker
        self.plotter = pv.Plotter(off_screen=True, window_size=(p.width, p.height))
        self.plotter.set_background((0.62, 0.75, 0.9))
        self.plotter.add_mesh(ground, scalars="shade", cmap="Greens", clim=(0, 1), lighting=False,
                              show_scalar_bar=False)
        self.ball = self.plotter.add_mesh(pv.Sphere(radius=p.target_radius, theta_resolution=24,
                                                    phi_resolution=24), color=(1.0, 0.0, 0.0), lighting=False)
        self.plotter.camera.view_angle = math.degrees(p.fov_vertical)
        self.plotter.camera.clipping_range = (0.05, 200.0)

    def render(self, head, gaze, target) -> np.ndarray:
        cam = self.plotter.camera
        cam.position = tuple(float(v) for v in head)
        cam.focal_point = tuple(float(v) for v in head + gaze)
        cam.up = (0.0, 0.0, 1.0)
        cam.clipping_range = (0.05, 200.0)
        self.ball.position = tuple(float(v) for v in target)
        self.plotter.render()
        return self.plotter.screenshot(return_img=True)
