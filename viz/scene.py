"""The 3D scene of a recorded run (pyvista, off-screen or in a window).

    scene = Scene(load_recording("runs/dog_trot"), size=(640, 480))
    image = scene.frame(2.0)          # (480, 640, 3) uint8, the animal at t = 2 s
    uv = scene.project(points)        # where world points land in that image (pixels)

What it draws, all from the files the run wrote (see viz.recording):

* the animal (viz.creature_model) posed by body.c, body.rpy, legs.points and head.points;
* the terrain: a mesh of G(x, y) over the ground the run covered, coloured by the friction
  mu(x, y) (pale blue where slippery, green-brown where it grips; see ``friction_color``)
  with a faint 1 m checker so that motion shows;
* the red ball of a pursuit (ball.position);
* overlays, any of ``OVERLAYS``: ``forces`` (contact.f_feet as arrows from the feet, red
  when the foot slips), ``support`` (the support polygon of the feet down, gait.contact,
  and the c.o.g. projected on the ground: green inside, red outside), ``footprints`` (where
  each foot touched down so far), ``heading`` (the commanded velocity: an arrow on the
  ground along yaw_d, as long as 0.6 s of travel at v_d);
* a caption: time, gait, speed.

The camera follows the animal smoothly: its target and heading are the recorded path
filtered forward and backward (no lag, no jitter), its distance frames the creature's
bounding box (``framing``: a tall biped as a small cat); in a pursuit it keeps dog and ball in
view. ``view`` picks where it stands relative to the heading (see ``VIEWS``).
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from gaitflow.blocks.kernels.rigid_body import rpy_to_rotmat
from gaitflow.blocks.kernels.support import point_in_support
from gaitflow.viz.creature_model import AnimalActors, AnimalGeometry, Pose, segment_matrix, sphere_matrix
from gaitflow.viz.recording import Recording

OVERLAYS = ("forces", "support", "footprints", "heading")
#: view name: (azimuth from the heading [deg], elevation [deg], distance in framing sizes, see ``framing``)
VIEWS = {"follow": (-62.0, 16.0, 4.76), "side": (-90.0, 8.0, 4.55), "chase": (180.0, 20.0, 5.17),
         "front": (0.0, 12.0, 4.76), "top": (-90.0, 70.0, 6.21)}
#: The camera aims this far up the creature's bounding box from its feet.
AIM_HEIGHT = 0.36
SKY = ("#dfe9f3", "#9fbbd6")


def _pv():
    import pyvista as pv
    if os.environ.get("PYVISTA_OFF_SCREEN", "").lower() == "true":
        pv.OFF_SCREEN = True
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        # no X server: go straight to EGL instead of VTK trying X first (and warning)
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    return pv


def smooth_zero_phase(t: np.ndarray, y: np.ndarray, tau: float) -> np.ndarray:
    """A first-order low-pass run forward then backward (no lag), along axis 0."""
    y = np.asarray(y, float)
    if len(t) < 2 or tau <= 0:
        return y.copy()
    dt = float(np.median(np.diff(t)))
    a = math.exp(-dt / tau)
    out = y.copy()
    for k in range(1, len(out)):
        out[k] = a * out[k - 1] + (1 - a) * out[k]
    for k in range(len(out) - 2, -1, -1):
        out[k] = a * out[k + 1] + (1 - a) * out[k]
    return out


def friction_color(mu: np.ndarray) -> np.ndarray:
    """RGB (0-1) for friction coefficients: ice blue at mu <= 0.1, grass at mu >= 0.7."""
    ice = np.array([0.80, 0.90, 0.97])
    mud = np.array([0.62, 0.60, 0.46])
    grass = np.array([0.47, 0.60, 0.36])
    s = np.clip((np.asarray(mu, float) - 0.1) / 0.6, 0.0, 1.0)[..., None]
    low = ice + (mud - ice) * np.clip(s * 2.0, 0, 1)
    return np.where(s < 0.5, low, mud + (grass - mud) * np.clip(s * 2.0 - 1.0, 0, 1))


def convex_hull_2d(xy: np.ndarray) -> np.ndarray:
    """Indices of the convex hull of points (m, 2), counter-clockwise (monotone chain)."""
    m = len(xy)
    if m < 3:
        return np.arange(m)
    order = np.lexsort((xy[:, 1], xy[:, 0]))

    def cross(o, a, b):
        return (xy[a, 0] - xy[o, 0]) * (xy[b, 1] - xy[o, 1]) - (xy[a, 1] - xy[o, 1]) * (xy[b, 0] - xy[o, 0])

    lower, upper = [], []
    for i in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], i) <= 0:
            lower.pop()
        lower.append(i)
    for i in order[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], i) <= 0:
            upper.pop()
        upper.append(i)
    return np.array(lower[:-1] + upper[:-1])


def unhold(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A signal sampled slower than the log and held between its samples, linearly
    interpolated between the samples where it changed (so that legs computed at 100 Hz
    stay on a body logged at 200 Hz, without a jerk at every update)."""
    y = np.asarray(y, float)
    if len(t) < 3:
        return y
    flat = y.reshape(len(t), -1)
    fresh = np.ones(len(t), bool)
    fresh[1:] = np.any(flat[1:] != flat[:-1], axis=1)
    idx = np.flatnonzero(fresh)
    if len(idx) < 2 or len(idx) == len(t):
        return y
    # after the last change the signal is held for less than a period: keep it
    out = flat.copy()
    inner = slice(idx[0], idx[-1] + 1)
    tt = t[inner]
    for j in range(flat.shape[1]):
        out[inner, j] = np.interp(tt, t[idx], flat[idx, j])
    return out.reshape(y.shape)


def framing(geometry) -> tuple[np.ndarray, float]:
    """Where the camera aims (body frame, from the c.o.g.) and the creature's framing size,
    from the box that holds it standing (``AnimalGeometry.bounds``: body, legs, head, tail):
    the size is the larger of half the box's horizontal diagonal and 3/4 of its height, so a
    long horse, a small cat and a tall biped all fill the frame alike (the dog's 0.77 m)."""
    lo, hi = geometry.bounds()
    extent = hi - lo
    aim = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2] + AIM_HEIGHT * extent[2]])
    return aim, float(max(0.5 * math.hypot(extent[0], extent[1]), 0.75 * extent[2]))


def ground_height(rec: Recording, x, y) -> np.ndarray:
    """G(x, y) of the run's terrain, as floats."""
    return np.asarray(rec.terrain.height(np.asarray(x, float), np.asarray(y, float)), float)


@dataclass(frozen=True)
class Shot:
    """The camera of one frame: its composite projection ``matrix`` (world -> normalised
    device coordinates), the image ``size`` (w, h) and the ``ground`` drawn (x0, x1, y0, y1).
    Plain numbers, so a frame rendered in another process can be clicked on here."""

    matrix: np.ndarray
    size: tuple[int, int]
    ground: tuple[float, float, float, float]

    def project(self, points) -> np.ndarray:
        """Pixel coordinates (column from the left, row from the top) of world points (m, 3);
        NaN for points behind the camera."""
        pts = np.atleast_2d(np.asarray(points, float))
        w, h = self.size
        hom = np.column_stack([pts, np.ones(len(pts))]) @ self.matrix.T
        out = np.full((len(pts), 2), np.nan)
        ok = hom[:, 3] > 1e-9
        ndc = hom[ok, :2] / hom[ok, 3:4]
        out[ok, 0] = (ndc[:, 0] + 1.0) * 0.5 * w - 0.5
        out[ok, 1] = (1.0 - ndc[:, 1]) * 0.5 * h - 0.5
        return out

    def ground_point(self, u: float, v: float, ground_z) -> np.ndarray | None:
        """The terrain point (x, y, G(x, y)) seen at pixel (u, v) (as ``project``), or None
        where the pixel shows sky: the ray from the camera through the pixel, met with the
        ground ``ground_z(x, y)`` by bisection on z - G(x, y) (exact on flat ground, within
        1 mm on any terrain)."""
        w, h = self.size
        A = np.linalg.inv(self.matrix)
        x, y = 2.0 * (u + 0.5) / w - 1.0, 1.0 - 2.0 * (v + 0.5) / h
        near, far = (A @ np.array([x, y, z, 1.0]) for z in (-1.0, 1.0))
        a, b = near[:3] / near[3], far[:3] / far[3]

        def above(s):
            p = a + s * (b - a)
            return p[2] - float(ground_z(p[0], p[1]))

        ss = np.linspace(0.0, 1.0, 513)
        pts = a[None] + ss[:, None] * (b - a)[None]
        gap = pts[:, 2] - ground_z(pts[:, 0], pts[:, 1])
        below = np.flatnonzero(gap <= 0.0)
        if not len(below) or below[0] == 0:
            return None
        lo, hi = ss[below[0] - 1], ss[below[0]]
        while (hi - lo) * np.linalg.norm(b - a) > 1e-4:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if above(mid) > 0.0 else (lo, mid)
        p = a + 0.5 * (lo + hi) * (b - a)
        x0, x1, y0, y1 = self.ground
        if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):   # beyond the ground drawn: sky there
            return None
        return np.array([p[0], p[1], float(ground_z(p[0], p[1]))])


class Track:
    """The recorded motion, ready to pose the animal at any time t (nearest sample)."""

    def __init__(self, rec: Recording, geometry: AnimalGeometry | None = None):
        rec.require("body.c", "body.rpy")
        self.rec = rec
        self.t = rec.t
        self.c = rec.get("body.c")
        self.rpy = rec.get("body.rpy")
        self.R = rpy_to_rotmat(*self.rpy.T)
        if geometry is None:   # (a live view passes the one it has: the same creature every frame)
            if rec.creature is None:
                from gaitflow.blocks.framework.errors import GaitflowError
                raise GaitflowError(f"{rec.path}: the run has no creature (no gait.GaitController in diagram.yaml)")
            geometry = AnimalGeometry(rec.creature)
        self.geometry = geometry
        creature = geometry.creature
        n = creature.n_legs
        legs = rec.get("legs.points")
        if legs is None:
            # no joint positions logged: straight legs from the hips to the feet
            feet = rec.get("gait.p_feet")
            hips = np.einsum("kij,lj->kli", self.R, creature.hips_B) + self.c[:, None, :]
            if feet is None:
                feet = hips - np.array([0.0, 0.0, creature.height])
            mid = 0.5 * (hips + feet)
            # as legs.points: hip, joints, tip, padded with the tip to the most segments (at least 3)
            tips = max(3, max(len(leg.segments) for leg in creature.legs)) - 1
            legs = np.stack([hips, mid, *[feet] * tips], axis=2)
        self.legs = unhold(self.t, legs.reshape(len(self.t), n, -1, 3))
        self.head = rec.get("head.points")
        if self.head is not None:
            self.head = unhold(self.t, self.head)
        self.contact = rec.get("gait.contact")
        self.forces = rec.get("contact.f_feet")
        self.slip = rec.get("contact.slip")
        self.feet = rec.get("gait.p_feet")
        if self.feet is None:
            self.feet = self.legs[:, :, -1]
        self.ball = rec.get("ball.position")
        self.v_d = rec.get("v_d")
        self.yaw_d = rec.get("yaw_d")
        self.gait = rec.get("gait.gait")
        self.c_dot = rec.get("body.c_dot")
        self.footprints = self._footprints()

    def index(self, t: float) -> int:
        return self.rec.index(t)

    def pose(self, t: float) -> Pose:
        k = self.index(t)
        return Pose(self.c[k], self.R[k], self.legs[k], None if self.head is None else self.head[k])

    def _footprints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Touch-downs: times (m), positions (m, 3), leg index (m), in time order."""
        if self.contact is None:
            return np.zeros(0), np.zeros((0, 3)), np.zeros(0, int)
        c = self.contact.astype(bool)
        down = c[1:] & ~c[:-1]
        ks, legs = np.nonzero(down)
        ks = ks + 1
        first = np.nonzero(c[0])[0]
        ks = np.concatenate([np.zeros(len(first), int), ks])
        legs = np.concatenate([first, legs])
        order = np.argsort(ks, kind="stable")
        ks, legs = ks[order], legs[order]
        # where the foot stood a little after touch-down (the set-down point)
        k2 = np.minimum(ks + 2, len(self.t) - 1)
        return self.t[ks], self.feet[k2, legs], legs


class Scene:
    """A pyvista scene of one recorded run; ``frame(t)`` renders the image at time t."""

    def __init__(self, rec: Recording, size: tuple[int, int] = (640, 480), overlays=OVERLAYS,
                 view: str = "follow", off_screen: bool = True, caption: bool = True, plotter=None,
                 terrain_step: float | None = None, antialias: bool = False):
        pv = _pv()
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r}: one of {', '.join(VIEWS)}")
        unknown = [o for o in overlays if o not in OVERLAYS]
        if unknown:
            raise ValueError(f"unknown overlay {unknown[0]!r}: any of {', '.join(OVERLAYS)}")
        self.rec = rec
        self.track = track = Track(rec)
        self.size = (int(size[0]), int(size[1]))
        self.overlays = tuple(overlays)
        self.view = view
        g = track.geometry
        self.plotter = p = plotter or pv.Plotter(off_screen=off_screen, window_size=list(self.size))
        p.set_background(SKY[0], top=SKY[1])
        # anti-aliasing costs about 4x the render time in software (EGL/OSMesa): stills only
        if antialias:
            p.enable_anti_aliasing("msaa")
        else:
            p.disable_anti_aliasing()
        self._lights(p)
        self._camera_path()
        self._terrain(terrain_step)
        self.animal = AnimalActors(p, g)
        self._ball = None
        if track.ball is not None:
            self._ball = p.add_mesh(pv.Sphere(radius=1.0, theta_resolution=24, phi_resolution=16), color="#e01010",
                                    smooth_shading=True, specular=0.4, specular_power=20, ambient=0.25,
                                    reset_camera=False, render=False)
        self._overlay_actors(pv)
        self._caption = p.add_text("", position="upper_left", font_size=9, color="#1a1a1a") if caption else None
        self._t = None

    # ---- set-up -------------------------------------------------------------------------
    def _lights(self, p) -> None:
        pv = _pv()
        p.remove_all_lights()
        sun = pv.Light(position=(0.5, -0.7, 0.55), light_type="scene light", intensity=0.9)   # low: relief shows
        sun.positional = False
        fill = pv.Light(position=(-0.6, 0.8, 0.5), light_type="scene light", intensity=0.35)
        fill.positional = False
        head = pv.Light(light_type="headlight", intensity=0.25)
        for light in (sun, fill, head):
            p.add_light(light)

    def _camera_path(self) -> None:
        """Target, heading and distance of the camera over the run, smoothed both ways.

        The heading is smoothed as a unit vector (no wrap-around). In a pursuit the camera
        looks at the stretch between dog and ball, from the side of the line joining them,
        and steps back as they part, so that both stay in view."""
        tr, g = self.track, self.track.geometry
        t = tr.t
        aim, size = framing(g)
        yaw = tr.rpy[:, 2]
        head = np.column_stack([np.cos(yaw), np.sin(yaw)])
        target = tr.c.copy()
        target[:, 0] += head[:, 0] * aim[0] - head[:, 1] * aim[1]
        target[:, 1] += head[:, 1] * aim[0] + head[:, 0] * aim[1]
        target[:, 2] += aim[2]
        az, el, dist_l = VIEWS[self.view]
        self.view_angle = 30.0
        base = dist_l * size
        dist = np.full(len(t), base)
        if tr.ball is not None:
            gap = tr.ball[:, :2] - tr.c[:, :2]
            d = np.linalg.norm(gap, axis=1)
            seen = np.minimum(d, 9.0)
            w = np.clip(d / 3.0, 0.0, 1.0)[:, None]
            head = w * gap / np.maximum(d, 1e-9)[:, None] + (1.0 - w) * head
            target[:, :2] += (0.45 * seen / np.maximum(d, 1e-9))[:, None] * gap
            dist = base + 1.1 * seen
            self.view_angle = 40.0
            if self.view == "follow":
                az, el = -80.0, 24.0
        head = smooth_zero_phase(t, head, 1.6)
        self.cam_target = smooth_zero_phase(t, target, 0.6)
        self.cam_yaw = np.arctan2(head[:, 1], head[:, 0])
        self.cam_dist = smooth_zero_phase(t, dist, 1.0)
        self.cam_az, self.cam_el = math.radians(az), math.radians(el)

    def camera_at(self, t: float):
        k = self.track.index(t)
        f = self.cam_target[k]
        a = self.cam_yaw[k] + self.cam_az
        d, e = self.cam_dist[k], self.cam_el
        pos = f + d * np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        return tuple(pos), tuple(f), (0.0, 0.0, 1.0)

    def _terrain(self, step: float | None) -> None:
        """G(x, y) as a mesh as coarse as its shape allows, coloured by a texture of the
        friction mu(x, y) with a faint 1 m checker (sharp at any mesh resolution)."""
        pv = _pv()
        tr = self.track
        pts = [tr.c[:, :2]]
        if tr.ball is not None:
            pts.append(tr.ball[:, :2])
        xy = np.concatenate(pts)
        margin = 3.0 * float(np.max(self.cam_dist)) + 4.0
        lo = np.floor(xy.min(axis=0) - margin)
        hi = np.ceil(xy.max(axis=0) + margin)
        span = float(max(hi - lo))
        step = step or self._terrain_step(lo, hi, span)
        nx = int(math.ceil((hi[0] - lo[0]) / step)) + 1
        ny = int(math.ceil((hi[1] - lo[1]) / step)) + 1
        x = lo[0] + step * np.arange(nx)
        y = lo[1] + step * np.arange(ny)
        X, Y = np.meshgrid(x, y, indexing="ij")
        Z = self._ground_z(X.ravel(), Y.ravel()).reshape(X.shape)
        surf = pv.StructuredGrid(X, Y, Z).extract_surface(algorithm=None)
        surf.active_texture_coordinates = np.column_stack([(surf.points[:, 0] - lo[0]) / (x[-1] - lo[0]),
                                                           (surf.points[:, 1] - lo[1]) / (y[-1] - lo[1])])
        surf = surf.compute_normals(cell_normals=False, split_vertices=False)
        # the texture: pixel centres over [lo, (x[-1], y[-1])]
        ppm = float(np.clip(2048.0 / span, 4.0, 40.0))          # pixels per metre
        tx = int(min(2048, max(64, round((x[-1] - lo[0]) * ppm))))
        ty = int(min(2048, max(64, round((y[-1] - lo[1]) * ppm))))
        u = lo[0] + (np.arange(tx) + 0.5) * (x[-1] - lo[0]) / tx
        v = lo[1] + (np.arange(ty) + 0.5) * (y[-1] - lo[1]) / ty
        U, V = np.meshgrid(u, v, indexing="xy")                # rows: y, columns: x
        mu = np.asarray(self.rec.friction.mu(U.ravel(), V.ravel()), float) * np.ones(U.size)
        rgb = friction_color(mu).reshape(ty, tx, 3)
        checker = ((np.floor(U) + np.floor(V)) % 2 == 0)
        rgb = rgb * np.where(checker, 0.93, 1.0)[:, :, None]
        self.texture_image = (np.clip(rgb, 0, 1) * 255).astype(np.uint8)
        texture = pv.Texture(self.texture_image)
        texture.interpolate = True
        self.terrain_mesh = surf
        self.terrain_step = step
        self.plotter.add_mesh(surf, texture=texture, smooth_shading=True, ambient=0.25, diffuse=0.8, specular=0.0,
                              reset_camera=False, render=False)
        self.mu_range = (float(mu.min()), float(mu.max()))

    def _terrain_step(self, lo, hi, span) -> float:
        """The coarsest grid step (0.5 m down to span/300) that follows G within 5 mm."""
        finest = max(0.03, span / 300.0)
        rng = np.random.default_rng(0)
        q = lo + rng.random((4000, 2)) * (hi - lo)
        for step in (0.5, 0.25, 0.1, 0.05, finest):
            if step < finest:
                break
            # bilinear interpolation of the grid against the true height at random points
            i = np.floor((q - lo) / step)
            f = (q - lo) / step - i
            x0, y0 = lo[0] + i[:, 0] * step, lo[1] + i[:, 1] * step
            z00, z10 = self._ground_z(x0, y0), self._ground_z(x0 + step, y0)
            z01, z11 = self._ground_z(x0, y0 + step), self._ground_z(x0 + step, y0 + step)
            zi = (z00 * (1 - f[:, 0]) * (1 - f[:, 1]) + z10 * f[:, 0] * (1 - f[:, 1])
                  + z01 * (1 - f[:, 0]) * f[:, 1] + z11 * f[:, 0] * f[:, 1])
            if np.max(np.abs(zi - self._ground_z(q[:, 0], q[:, 1]))) < 0.005:
                return step
        return finest

    def _overlay_actors(self, pv) -> None:
        p, tr, g = self.plotter, self.track, self.track.geometry
        kw = dict(reset_camera=False, render=False)
        n = g.n_legs
        self._force_actors = []
        # m per N: a foot carrying its even share of the weight draws 0.4 of the standing height
        # (the dog's four feet: the whole weight 1.6 heights), whatever the number of legs
        self.force_scale = 0.4 * g.creature.n_legs * g.creature.height / (g.creature.mass * 9.81)
        if "forces" in self.overlays and tr.forces is not None:
            arrow = pv.Arrow(start=(0, 0, 0), direction=(0, 0, 1), tip_length=0.22, tip_radius=0.09,
                             shaft_radius=0.035, scale=1.0)
            for _ in range(n):
                self._force_actors.append(p.add_mesh(arrow, color="#ff8c00", smooth_shading=True, ambient=0.3, **kw))
        self._support = None
        if "support" in self.overlays and tr.contact is not None:
            self._support_mesh = pv.PolyData(np.zeros((n, 3)))
            self._support = p.add_mesh(self._support_mesh, color="#2a6fdb", opacity=0.35, **kw)
            self._support_line_mesh = pv.PolyData(np.zeros((n, 3)))
            self._support_line = p.add_mesh(self._support_line_mesh, color="#1a4fa8", line_width=2.5, **kw)
            self._cog = p.add_mesh(pv.Sphere(radius=1.0, theta_resolution=16, phi_resolution=10), color="#18a018",
                                   ambient=0.4, **kw)
            self._cog_line = p.add_mesh(pv.Line((0, 0, 0), (0, 0, 1)), color="#555555", line_width=1.0, **kw)
        self._prints = None
        if "footprints" in self.overlays and len(tr.footprints[0]):
            self._prints_mesh = pv.PolyData(np.zeros((1, 3)))
            self._prints = p.add_mesh(self._prints_mesh, color="#4a3a2c", opacity=0.75, ambient=0.5, **kw)
            self._prints_shown = -1
            self._disc = self._disc_template(1.3 * g.seg_radius[0][-1])
        self._heading = None
        if "heading" in self.overlays and tr.yaw_d is not None:
            arrow = pv.Arrow(start=(0, 0, 0), direction=(1, 0, 0), tip_length=0.25, tip_radius=0.12,
                             shaft_radius=0.045, scale=1.0)
            self._heading = p.add_mesh(arrow, color="#1f5fbf", ambient=0.4, **kw)

    @staticmethod
    def _disc_template(radius: float, sides: int = 14) -> np.ndarray:
        th = np.linspace(0, 2 * np.pi, sides, endpoint=False)
        return np.column_stack([1.5 * radius * np.cos(th), radius * np.sin(th), np.zeros(sides)])

    # ---- per frame ----------------------------------------------------------------------
    def set_time(self, t: float) -> None:
        tr, p = self.track, self.plotter
        k = tr.index(t)
        self._t = float(tr.t[k])
        self.animal.update(tr.pose(t))
        if self._ball is not None:
            self._ball.user_matrix = sphere_matrix(tr.ball[k], self.rec.ball_radius)
        self._update_forces(k)
        self._update_support(k)
        self._update_prints(k)
        self._update_heading(k)
        if self._caption is not None:
            self._caption.set_text("upper_left", self.caption(k))
        pos, focal, up = self.camera_at(t)
        cam = p.camera   # (through VTK: pyvista's setters reset the clipping range, set right here)
        cam.SetPosition(pos)
        cam.SetFocalPoint(focal)
        cam.SetViewUp(up)
        cam.SetViewAngle(self.view_angle)
        cam.SetClippingRange(0.05, 4.0 * self.cam_dist[k] + 30.0)

    def caption(self, k: int) -> str:
        tr = self.track
        parts = [f"{self.rec.name}   t = {tr.t[k]:5.2f} s"]
        if tr.gait is not None:
            gaits = [gg.name for gg in tr.geometry.creature.gaits]
            gi = float(tr.gait[k])
            parts.append(gaits[int(round(gi))] if abs(gi - round(gi)) < 0.02 and 0 <= round(gi) < len(gaits)
                         else f"{gaits[int(gi)]} -> {gaits[min(int(gi) + 1, len(gaits) - 1)]}")
        if tr.c_dot is not None:
            parts.append(f"{np.hypot(*tr.c_dot[k, :2]):.2f} m/s")
        return "   ".join(parts)

    def _update_forces(self, k: int) -> None:
        tr = self.track
        if not self._force_actors:
            return
        f = tr.forces[k]
        on = tr.contact[k] if tr.contact is not None else np.ones(len(f), bool)
        for i, actor in enumerate(self._force_actors):
            mag = float(np.linalg.norm(f[i]))
            if not on[i] or mag < 1e-3:
                actor.visibility = False
                continue
            actor.visibility = True
            length = mag * self.force_scale
            m, _ = segment_matrix(tr.feet[k, i], tr.feet[k, i] + f[i] / mag * length, 1.0)
            thick = 1.4 * max(length, 0.15)  # thickness follows length, not below a floor
            m[:3, 0] *= thick
            m[:3, 1] *= thick
            actor.user_matrix = m
            slip = tr.slip is not None and bool(tr.slip[k, i])
            if getattr(actor, "_slip", False) != slip:   # (a colour parsed only when it changes)
                actor.prop.color = "#e02020" if slip else "#ff8c00"
                actor._slip = slip

    def _ground_z(self, x, y) -> np.ndarray:
        return ground_height(self.rec, x, y)

    def _update_support(self, k: int) -> None:
        if self._support is None:
            return
        pv = _pv()
        tr = self.track
        down = np.nonzero(tr.contact[k])[0]
        feet = tr.feet[k, down]
        lift = 0.006
        xy = feet[:, :2]
        hull = down[convex_hull_2d(xy)] if len(down) else down
        pts = tr.feet[k, hull].copy()
        if len(pts):
            pts[:, 2] = self._ground_z(pts[:, 0], pts[:, 1]) + lift
        m = len(pts)
        if m >= 3:
            poly = pv.PolyData(pts, np.concatenate([[m], np.arange(m)]))
            line = pv.PolyData(pts, lines=np.concatenate([[m + 1], np.arange(m), [0]]))
        elif m == 2:
            poly = pv.PolyData(pts)
            line = pv.PolyData(pts, lines=np.array([2, 0, 1]))
        else:
            poly = pv.PolyData(np.zeros((1, 3)))
            line = pv.PolyData(np.zeros((1, 3)))
        self._support_mesh.copy_from(poly)
        self._support_line_mesh.copy_from(line)
        c = tr.c[k]
        gz = float(self._ground_z(c[0], c[1]))
        inside = point_in_support(c[:2], feet[:, :2])
        r = 0.035 * max(tr.geometry.L, 0.3)
        self._cog.user_matrix = sphere_matrix((c[0], c[1], gz + lift), r)
        if getattr(self, "_cog_inside", None) != inside:
            self._cog.prop.color = "#18a018" if inside else "#d02020"
            self._cog_inside = inside
        self._cog_line.user_matrix = np.column_stack([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, c[2] - gz, 0],
                                                      [c[0], c[1], gz, 1]])

    def _update_prints(self, k: int) -> None:
        if self._prints is None:
            return
        pv = _pv()
        times, pos, _legs = self.track.footprints
        count = int(np.searchsorted(times, self.track.t[k], side="right"))
        if count == self._prints_shown:
            return
        self._prints_shown = count
        if count == 0:
            self._prints_mesh.copy_from(pv.PolyData(np.zeros((1, 3))))
            return
        yaw = self.track.rpy[np.searchsorted(self.track.t, times[:count]).clip(0, len(self.track.t) - 1), 2]
        d = self._disc
        cy, sy = np.cos(yaw), np.sin(yaw)
        px = pos[:count, 0:1] + cy[:, None] * d[None, :, 0] - sy[:, None] * d[None, :, 1]
        py = pos[:count, 1:2] + sy[:, None] * d[None, :, 0] + cy[:, None] * d[None, :, 1]
        pz = self._ground_z(px.ravel(), py.ravel()).reshape(px.shape) + 0.004
        s = d.shape[0]
        pts = np.stack([px, py, pz], axis=-1).reshape(-1, 3)
        faces = np.hstack([np.full((count, 1), s), np.arange(count * s).reshape(count, s)]).ravel()
        self._prints_mesh.copy_from(pv.PolyData(pts, faces))

    def _update_heading(self, k: int) -> None:
        if self._heading is None:
            return
        tr = self.track
        c = tr.c[k]
        yaw_d = float(np.ravel(tr.yaw_d[k])[0])
        speed = float(np.linalg.norm(np.ravel(tr.v_d[k])[:2])) if tr.v_d is not None else 0.5
        length = max(0.25, 0.6 * speed) * 1.0
        gz = float(self._ground_z(c[0], c[1])) + 0.01
        d = np.array([math.cos(yaw_d), math.sin(yaw_d), 0.0])
        side = np.array([-d[1], d[0], 0.0])
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2] = d * length, side * 0.5, np.array([0, 0, 0.5 * 0.3])
        m[:3, 3] = (c[0], c[1], gz)
        self._heading.user_matrix = m

    # ---- output -------------------------------------------------------------------------
    def frame(self, t: float) -> np.ndarray:
        """The image at time t: (height, width, 3) uint8."""
        self.set_time(t)
        self.plotter.render()
        img = self.plotter.screenshot(return_img=True)
        return np.ascontiguousarray(img[:, :, :3])

    def shot(self) -> Shot:
        """The camera of the last frame, apart from the plotter (it can be sent elsewhere)."""
        w, h = self.plotter.window_size
        M = self.plotter.camera.GetCompositeProjectionTransformMatrix(w / h, -1, 1)
        x0, x1, y0, y1, _, _ = self.terrain_mesh.bounds
        return Shot(np.array([[M.GetElement(i, j) for j in range(4)] for i in range(4)]), (w, h), (x0, x1, y0, y1))

    def project(self, points) -> np.ndarray:
        """Pixel coordinates of world points with the camera of the last frame (``Shot.project``)."""
        return self.shot().project(points)

    def ground_point(self, u: float, v: float) -> np.ndarray | None:
        """The terrain point seen at pixel (u, v) of the last frame (``Shot.ground_point``)."""
        return self.shot().ground_point(u, v, self._ground_z)

    def follow(self, rec: Recording, target, yaw: float, dist: float | None = None) -> None:
        """Show ``rec`` (the latest seconds of the same run: a live session's window) with
        the camera aimed at ``target`` from ``yaw`` (and ``dist``, or the distance it had),
        held there instead of the recorded path; then ``set_time`` poses it."""
        self.rec = rec
        self.track = Track(rec, self.track.geometry)
        n = len(self.track.t)
        dist = float(self.cam_dist[-1]) if dist is None else float(dist)
        self.cam_target = np.repeat(np.asarray(target, float)[None], n, 0)
        self.cam_yaw = np.full(n, float(yaw))
        self.cam_dist = np.full(n, dist)

    def close(self) -> None:
        self.plotter.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
