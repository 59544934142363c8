"""Simulated vision (§3, §8: "with simulated visual sensors, we compute the position of the
ball"). Two sensors with the same ports, so one swaps for the other in a diagram:

* ``vision.GeometricVision``: from the head's pose and the target's position, what the
  dog would see: field of view, range, the line of sight blocked by the terrain.
* ``vision.CameraVision``: renders the dog's-eye view off-screen (VTK, the renderer
  pyvista wraps), finds the red ball by colour and estimates bearing and distance from
  the blob.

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
    """The dog's-eye view rendered off-screen at the sensor's low resolution; the red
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
        # the camera's forward, left and up axes, world (its view-up is world z)
        fwd = np.asarray(gaze, float) / np.linalg.norm(gaze)
        left = np.cross((0.0, 0.0, 1.0), fwd)
        left /= np.linalg.norm(left) or 1.0
        up = np.cross(fwd, left)
        seen = s.cache.render(np.asarray(head, float), fwd, left, up, target)
        if seen is None:
            return None
        img, u0, v0 = seen
        r, g, b = (img[:, :, k].astype(np.int16) for k in range(3))
        red = (r > 110) & (r > 2 * g) & (r > 2 * b)   # the ball (the only red thing drawn)
        n = int(red.sum())
        if n < p.min_pixels:
            return None
        rows, cols = np.nonzero(red)
        u_c, v_c = u0 + cols.mean() + 0.5, v0 + rows.mean() + 0.5
        # the centroid's ray through the pinhole, in the world
        ray = self._f * fwd + (p.width / 2.0 - u_c) * left + (p.height / 2.0 - v_c) * up
        bearing, elevation, _ = self.geometry(np.zeros(3), fwd, ray)
        r_px = math.sqrt(n / math.pi)
        distance = p.target_radius / math.sin(math.atan(r_px / self._f))
        if distance > p.range:
            return None
        return bearing, elevation, distance


class _Camera:
    """The dog's-eye scene of one run, off-screen (VTK, the renderer pyvista wraps; EGL):
    a render cache, not simulation state. Built once -- the terrain mesh (a single quad
    where the terrain is a plane), the ball, a window of the sensor's resolution with no
    anti-aliasing or lighting -- then each frame moves the camera and the ball and reads
    back only the pixels the ball can cover (none, and no render, when it is out of view).
    """

    SKY = (0.62, 0.75, 0.9)
    GROUND = (0.42, 0.62, 0.38)
    NEAR, FAR = 0.05, 200.0

    def __init__(self, block: CameraVision):
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL render window)
        from vtkmodules.vtkCommonCore import vtkObject, vtkUnsignedCharArray
        from vtkmodules.vtkFiltersSources import vtkSphereSource
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow
        vtkObject.GlobalWarningDisplayOff()   # no "bad X server" chatter off-screen
        p = block.p
        self.width, self.height, self.f = p.width, p.height, block._f
        self.radius = p.target_radius
        self.window = vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetMultiSamples(0)
        self.window.SetSize(p.width, p.height)
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*self.SKY)
        self.window.AddRenderer(self.renderer)

        def actor(mapper_input, color):
            mapper = vtkPolyDataMapper()
            mapper.SetInputData(mapper_input)
            mapper.ScalarVisibilityOff()
            a = vtkActor()
            a.SetMapper(mapper)
            a.GetProperty().SetColor(*color)
            a.GetProperty().LightingOff()
            self.renderer.AddActor(a)
            return a

        actor(terrain_mesh(block._terrain, p.extent, p.terrain_resolution), self.GROUND)
        sphere = vtkSphereSource()
        sphere.SetRadius(p.target_radius)
        sphere.SetThetaResolution(24)
        sphere.SetPhiResolution(24)
        sphere.Update()
        self.ball = actor(sphere.GetOutput(), (1.0, 0.0, 0.0))
        self.camera = self.renderer.GetActiveCamera()
        self.camera.SetViewAngle(math.degrees(p.fov_vertical))
        self.pixels = vtkUnsignedCharArray()

    def ball_box(self, head, fwd, left, up, target) -> tuple[int, int, int, int] | None:
        """Columns u0..u1 and rows v0..v1 (from the top) the ball can cover, a pixel of margin
        around the projected corners of its bounding cube; the whole image when a corner is
        behind the near plane; None when the ball is out of the image."""
        w, h = self.width, self.height
        corners = np.asarray(target, float) + self.radius * _CUBE - head
        z = corners @ fwd
        if np.any(z <= self.NEAR):
            return (0, w - 1, 0, h - 1) if np.any(z > 0) else None
        u = w / 2.0 - self.f * (corners @ left) / z
        v = h / 2.0 - self.f * (corners @ up) / z
        u0, u1 = max(int(math.floor(u.min())) - 1, 0), min(int(math.ceil(u.max())) + 1, w - 1)
        v0, v1 = max(int(math.floor(v.min())) - 1, 0), min(int(math.ceil(v.max())) + 1, h - 1)
        if u0 > u1 or v0 > v1 or z.min() > self.FAR:
            return None
        return u0, u1, v0, v1

    def render(self, head, fwd, left, up, target) -> tuple[np.ndarray, int, int] | None:
        """The RGB pixels around the ball (rows from the top) and the column and row of the
        first of them; None when the ball is out of view (nothing rendered)."""
        box = self.ball_box(head, fwd, left, up, target)
        if box is None:
            return None
        u0, u1, v0, v1 = box
        cam = self.camera
        cam.SetPosition(*(float(c) for c in head))
        cam.SetFocalPoint(*(float(c) for c in head + fwd))
        cam.SetViewUp(0.0, 0.0, 1.0)
        cam.SetClippingRange(self.NEAR, self.FAR)
        self.ball.SetPosition(*(float(c) for c in target))
        self.window.Render()
        h = self.height
        # VTK's rows run from the bottom; the back buffer is the frame just drawn
        self.window.GetPixelData(u0, h - 1 - v1, u1, h - 1 - v0, 0, self.pixels, 0)
        img = np.frombuffer(self.pixels, np.uint8).reshape(v1 - v0 + 1, u1 - u0 + 1, 3)[::-1]
        return img, u0, v0


_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)


def terrain_mesh(terrain, extent, resolution: float):
    """The terrain over ``extent`` as a VTK triangle mesh, ``resolution`` apart -- or two
    triangles when the heights are a plane (the mesh would draw the same surface)."""
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
    x0, x1, y0, y1 = (float(v) for v in extent)
    nx = int((x1 - x0) / resolution) + 1
    ny = int((y1 - y0) / resolution) + 1
    xs, ys = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny), indexing="ij")
    zs = np.asarray(terrain.height(xs, ys), float).reshape(xs.shape)
    a = np.column_stack([xs.ravel(), ys.ravel(), np.ones(xs.size)])
    coef = np.linalg.lstsq(a, zs.ravel(), rcond=None)[0]
    if np.max(np.abs(a @ coef - zs.ravel())) < 1e-9:
        xs, ys = np.array([[x0, x0], [x1, x1]]), np.array([[y0, y1], [y0, y1]])
        zs = np.asarray(terrain.height(xs, ys), float).reshape(xs.shape)
        nx = ny = 2
    idx = np.arange(nx * ny).reshape(nx, ny)
    q00, q10, q11, q01 = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.concatenate([np.column_stack([q00, q10, q11]), np.column_stack([q00, q11, q01])])
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.column_stack([xs.ravel(), ys.ravel(), zs.ravel()]), deep=True))
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(0, 3 * len(tris) + 1, 3, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(tris.ravel().astype(np.int64), deep=True))
    mesh = vtkPolyData()
    mesh.SetPoints(points)
    mesh.SetPolys(cells)
    return mesh
