"""The animal drawn from smooth primitives, proportioned from its creature file (paper §2, Figure 1).

Every part is a small mesh made once in its own frame and moved each frame by its
actor's 4x4 matrix, so a frame costs a few matrix products, not new meshes:

* the body (rigid, §2): a rounded torso with a deeper chest over the fore hips and a
  rump over the hind hips (the creature's ``body.size`` and the leg's ``hip`` positions),
  for a dog a dark saddle on the back; placed by body.c and body.rpy;
* each leg: one tapered segment per leg segment, between the joint positions the run
  recorded (``legs.points``: hip, middle joint, paw joint, tip), a ball at every joint and
  a paw at the tip. A 2-segment front leg has its paw joint on the tip; a 3-segment hind
  leg shows the paw segment and its extra joint (Figure 1);
* neck, head and tail from ``head.points`` (neck base, head joint, nose, tail base, tail
  tip): a tapered neck, a skull with muzzle, nose, eyes and ears, a curved tapered tail.

The same code draws any creature: a hexapod gets its six legs and its short head from
its own file. Ears are drawn on four-legged creatures unless the creature's ``head``
mapping says ``ears: false`` (or ``ears: true`` for others); a tail of length 0 is not drawn.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Colours (RGB 0-1). A German Shepherd: tan with a black saddle and muzzle.
DOG = {"coat": (0.78, 0.55, 0.30), "saddle": (0.20, 0.16, 0.13), "dark": (0.12, 0.10, 0.09),
       "leg": (0.74, 0.52, 0.29), "paw": (0.35, 0.25, 0.18), "eye": (0.05, 0.05, 0.05),
       "joint": (0.70, 0.49, 0.27), "tail": (0.45, 0.33, 0.22)}
ROBOT = {"coat": (0.55, 0.60, 0.68), "saddle": (0.30, 0.34, 0.42), "dark": (0.18, 0.20, 0.24),
         "leg": (0.62, 0.66, 0.72), "paw": (0.20, 0.22, 0.26), "eye": (0.9, 0.75, 0.1),
         "joint": (0.30, 0.34, 0.42), "tail": (0.30, 0.34, 0.42)}


# ---- small geometry ----------------------------------------------------------------------
def frame_matrix(R: np.ndarray, origin, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = R * np.asarray(scale, float)[None, :]
    m[:3, 3] = origin
    return m


def segment_matrix(a, b, radius: float, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, float]:
    """The matrix that puts the unit segment (z from 0 to 1, radius 1) between a and b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    m = np.eye(4)
    if length < 1e-9:
        m[:3, :3] = 0.0
        m[:3, 3] = a
        return m, 0.0
    z = d / length
    ref = np.asarray(up, float)
    if abs(float(z @ ref)) > 0.95:
        ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x * radius, y * radius, z * length, a
    return m, length


def sphere_matrix(center, radius: float) -> np.ndarray:
    m = np.eye(4) * radius
    m[3, 3] = 1.0
    m[:3, 3] = center
    return m


def _pv():
    import pyvista as pv
    return pv


def frustum(taper: float = 1.0, sides: int = 20, rings: int = 2):
    """Unit tapered tube along z, radius 1 at z = 0 and ``taper`` at z = 1, open-ended
    (the caller puts a ball on each joint, so segments join smoothly)."""
    pv = _pv()
    pts, faces = [], []
    th = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    profile = [(z, 1.0 + (taper - 1.0) * z) for z in np.linspace(0.0, 1.0, rings)]
    for z, r in profile:
        for t in th:
            pts.append((r * math.cos(t), r * math.sin(t), z))
    for i in range(len(profile) - 1):
        for j in range(sides):
            a, b = i * sides + j, i * sides + (j + 1) % sides
            faces += [4, a, b, b + sides, a + sides]
    mesh = pv.PolyData(np.array(pts, float), np.array(faces))
    return mesh.compute_normals(auto_orient_normals=False, consistent_normals=False, split_vertices=False)


def unit_sphere(res: int = 20):
    return _pv().Sphere(radius=1.0, theta_resolution=res, phi_resolution=max(8, res * 2 // 3))


def _ellipsoid(center, semi, color, res=28, n1=1.0, n2=1.0):
    """A (super)ellipsoid mesh with RGB colours, in its parent's frame."""
    pv = _pv()
    if n1 == 1.0 and n2 == 1.0:
        m = pv.Sphere(radius=1.0, theta_resolution=res, phi_resolution=max(10, res * 2 // 3))
        m.points = m.points * np.asarray(semi, float) + np.asarray(center, float)
    else:
        m = pv.ParametricSuperEllipsoid(xradius=semi[0], yradius=semi[1], zradius=semi[2], n1=n1, n2=n2,
                                        u_res=res, v_res=max(10, res * 2 // 3), w_res=1)
        m = m.triangulate().clean()
        m.points = m.points + np.asarray(center, float)
    return _painted(m, color)


def _painted(mesh, color):
    mesh = mesh.extract_surface(algorithm=None) if not isinstance(mesh, _pv().PolyData) else mesh
    mesh.point_data["rgb"] = np.tile((np.asarray(color) * 255).astype(np.uint8), (mesh.n_points, 1))
    return mesh


def _merged(parts):
    out = parts[0].copy()
    for p in parts[1:]:
        out = out.merge(p, merge_points=False)
    out = out.extract_surface(algorithm=None) if not isinstance(out, _pv().PolyData) else out
    return out.compute_normals(split_vertices=False, auto_orient_normals=False, consistent_normals=False)


# ---- the animal ------------------------------------------------------------------------
@dataclass
class Pose:
    """What a frame needs: c.o.g. (3), rotation body -> world (3, 3), leg joint points
    (n, 4, 3) world, head/tail points (5, 3) world (or None: the rest pose)."""

    c: np.ndarray
    R: np.ndarray
    legs: np.ndarray
    head: np.ndarray | None = None


class AnimalGeometry:
    """Proportions of the drawn animal, from the creature (a Creature or its mapping)."""

    def __init__(self, creature, head: dict | None = None, tail: dict | None = None):
        from gaitflow.blocks.locomotion.creature import parse_creature
        c = parse_creature(creature)
        self.creature = c
        self.n_legs = c.n_legs
        L, W, H = (float(v) for v in c.size)
        self.L, self.W, self.H = L, W, H
        head = dict(c.head or {}) if head is None else head
        tail = dict(c.tail or {}) if tail is None else tail
        self.neck_base = np.array(head.get("neck_base", [0.5 * L, 0.0, 0.25 * H]), float)
        self.neck_length = float(head.get("neck_length", 0.0))
        self.head_length = float(head.get("head_length", 0.25 * L))
        self.neck_pitch = float(head.get("neck_pitch", 0.0))
        self.tail_base = np.array(tail.get("base", [-0.5 * L, 0.0, 0.25 * H]), float)
        self.tail_length = float(tail.get("length", 0.0))
        self.tail_pitch = float(tail.get("pitch", 0.0))
        self.ears = bool(head.get("ears", c.n_legs == 4))
        self.palette = DOG if c.n_legs == 4 else ROBOT
        hips = c.hips_B
        self.hips = hips
        self.front_x = float(hips[:, 0].max())
        self.rear_x = float(hips[:, 0].min())
        # segment radii: thick thigh, thinner shank, thin paw segment
        self.seg_radius = []
        for leg in c.legs:
            f = (0.19, 0.12, 0.095) if len(leg.segments) == 2 else (0.24, 0.13, 0.10)
            self.seg_radius.append(tuple(min(W * f[k], 0.3 * s) for k, s in enumerate(leg.segments)))

    def rest_head_points(self) -> np.ndarray:
        """Neck base, head joint, nose, tail base, tail tip in the body frame, head level."""
        np_ = self.neck_pitch
        pivot = self.neck_base + self.neck_length * np.array([math.cos(np_), 0.0, math.sin(np_)])
        nose = pivot + self.head_length * np.array([1.0, 0.0, 0.0])
        tp = self.tail_pitch
        tip = self.tail_base + self.tail_length * np.array([-math.cos(tp), 0.0, math.sin(tp)])
        return np.array([self.neck_base, pivot, nose, self.tail_base, tip])

    # meshes in their own frames -------------------------------------------------------
    def body_mesh(self):
        """Torso, chest, rump (and a dog's saddle), body frame (x forward, z up, at the c.o.g.)."""
        pal, L, W, H = self.palette, self.L, self.W, self.H
        fx, rx = self.front_x, self.rear_x
        mid = 0.5 * (fx + rx)
        span = max(fx - rx, 0.3 * L)
        parts = [_ellipsoid((mid, 0.0, 0.0), (0.5 * L, 0.42 * W, 0.40 * H), pal["coat"], n1=0.55, n2=0.8)]
        if self.n_legs == 4:
            # deeper chest at the shoulders, rump over the hips, a tuck-up in between
            parts.append(_ellipsoid((fx - 0.05 * span, 0.0, -0.06 * H), (0.30 * span, 0.50 * W, 0.56 * H),
                                    pal["coat"]))
            parts.append(_ellipsoid((rx + 0.06 * span, 0.0, 0.04 * H), (0.24 * span, 0.50 * W, 0.48 * H),
                                    pal["coat"]))
            parts.append(_ellipsoid((mid + 0.02 * span, 0.0, 0.22 * H), (0.58 * span, 0.43 * W, 0.30 * H),
                                    pal["saddle"]))
            # shoulder blades and thighs where the legs join
            for hip in self.hips:
                hind = hip[0] < mid
                r = 0.30 * W if hind else 0.24 * W
                parts.append(_ellipsoid((hip[0] + (0.02 if hind else -0.01) * L, 0.92 * hip[1], hip[2] - 0.06 * H),
                                        (1.35 * r, 0.62 * r, 1.45 * r), pal["coat"]))
        else:
            for hip in self.hips:
                parts.append(_ellipsoid((hip[0], hip[1], hip[2]), (0.05 * L, 0.05 * L, 0.05 * L), pal["joint"]))
        return _merged(parts)

    def head_mesh(self):
        """Skull, muzzle, nose, eyes, ears in the head frame: x from the head joint to the
        nose (length head_length), z up."""
        pal, hl = self.palette, self.head_length
        r = 0.27 * hl if self.n_legs == 4 else 0.35 * hl
        parts = [_ellipsoid((0.24 * hl, 0.0, 0.03 * hl), (0.36 * hl, 1.0 * r, 0.92 * r), pal["coat"])]
        if self.n_legs == 4:
            # the muzzle tapers from the cheeks (coat) to a dark snout and nose
            parts.append(_ellipsoid((0.52 * hl, 0.0, -0.07 * hl), (0.34 * hl, 0.62 * r, 0.58 * r), pal["coat"]))
            parts.append(_ellipsoid((0.74 * hl, 0.0, -0.08 * hl), (0.26 * hl, 0.44 * r, 0.42 * r), pal["saddle"]))
            parts.append(_ellipsoid((0.985 * hl, 0.0, -0.05 * hl), (0.06 * hl, 0.08 * hl, 0.06 * hl), pal["dark"]))
            eye_x, eye_z, eye_y = 0.44 * hl, 0.13 * hl, 0.14 * hl
        else:
            eye_x, eye_z, eye_y = 0.45 * hl, 0.10 * hl, 0.18 * hl
        for s in (1.0, -1.0):
            parts.append(_ellipsoid((eye_x, s * eye_y, eye_z), (0.045 * hl,) * 3, pal["eye"], res=12))
        if self.ears:
            pv = _pv()
            for s in (1.0, -1.0):
                ear = pv.Cone(center=(0.0, 0.0, 0.0), direction=(0.0, 0.0, 1.0), height=0.42 * hl,
                              radius=0.13 * hl, resolution=16, capping=True)
                ear.points = ear.points * np.array([1.0, 0.55, 1.0])       # flattened front to back
                tilt = np.radians(-15.0)                                    # leaning back a little
                spread = s * np.radians(16.0)                               # and out to the side
                Ry = np.array([[math.cos(tilt), 0, math.sin(tilt)], [0, 1, 0], [-math.sin(tilt), 0, math.cos(tilt)]])
                Rx = np.array([[1, 0, 0], [0, math.cos(spread), -math.sin(spread)], [0, math.sin(spread), math.cos(spread)]])
                ear.points = ear.points @ (Rx @ Ry).T + np.array([0.10 * hl, s * 0.13 * hl, 0.36 * hl])
                parts.append(_painted(ear.triangulate(), pal["saddle"]))
        return _merged(parts)

    def paw_mesh(self, radius: float):
        """A paw: a flattened ellipsoid pointing forward (+x), resting on z = 0 at its bottom."""
        return _ellipsoid((0.45 * radius, 0.0, 0.55 * radius), (1.6 * radius, 1.1 * radius, 0.6 * radius),
                          self.palette["paw"], res=16)


class AnimalActors:
    """The animal's actors in a pyvista plotter; ``update(pose)`` moves them."""

    def __init__(self, plotter, geometry: AnimalGeometry, smooth: bool = True):
        self.g = g = geometry
        self.plotter = plotter
        pal = g.palette
        kw = dict(smooth_shading=smooth, specular=0.15, specular_power=12.0, diffuse=0.85, ambient=0.18,
                  reset_camera=False, render=False)
        self.body = plotter.add_mesh(g.body_mesh(), scalars="rgb", rgb=True, **kw)
        self.head = plotter.add_mesh(g.head_mesh(), scalars="rgb", rgb=True, **kw)
        sphere = unit_sphere(18)
        self.leg_segments: list[list] = []
        self.leg_joints: list[list] = []
        self.paws = []
        for i, leg in enumerate(g.creature.legs):
            segs, joints = [], []
            radii = g.seg_radius[i]
            for k in range(3):
                taper = (0.62 if len(leg.segments) == 3 else 0.78) if k == 0 else 0.85
                if k < len(leg.segments):
                    segs.append(plotter.add_mesh(frustum(taper), color=pal["leg"], **kw))
                else:
                    segs.append(None)
            for k in range(4):   # hip, middle, paw joint, tip
                joints.append(plotter.add_mesh(sphere, color=pal["joint"] if k else pal["coat"], **kw))
            self.leg_segments.append(segs)
            self.leg_joints.append(joints)
            self.paws.append(plotter.add_mesh(g.paw_mesh(radii[-1] * 1.05), scalars="rgb", rgb=True, **kw))
        self.neck = plotter.add_mesh(frustum(0.72), color=pal["coat"], **kw) if g.neck_length > 0 else None
        self.neck_ball = plotter.add_mesh(sphere, color=pal["coat"], **kw) if g.neck_length > 0 else None
        self.tail = []
        if g.tail_length > 0:
            for k in range(3):
                self.tail.append(plotter.add_mesh(frustum(0.75), color=pal["tail"] if k == 2 else pal["coat"], **kw))
            self.tail_joints = [plotter.add_mesh(sphere, color=pal["coat"], **kw) for _ in range(2)]
        self.neck_radius = 0.30 * g.H if g.n_legs == 4 else 0.25 * g.H
        self.tail_radius = 0.075 * g.H

    @property
    def actors(self) -> list:
        out = [self.body, self.head, *self.paws, *(a for s in self.leg_segments for a in s if a is not None),
               *(a for j in self.leg_joints for a in j), *self.tail]
        if self.neck is not None:
            out += [self.neck, self.neck_ball]
        if self.tail:
            out += self.tail_joints
        return out

    def update(self, pose: Pose) -> None:
        g = self.g
        R, c = pose.R, pose.c
        self.body.user_matrix = frame_matrix(R, c)
        up = R[:, 2]
        fwd = R[:, 0]
        # legs: a tapered segment between consecutive joints, a ball on each joint
        for i, leg in enumerate(g.creature.legs):
            pts = pose.legs[i]
            radii = g.seg_radius[i]
            nseg = len(leg.segments)
            ends = [pts[0], pts[1], pts[2] if nseg == 3 else pts[3], pts[3]]
            for k in range(nseg):
                m, _ = segment_matrix(ends[k], ends[k + 1], radii[k], up=fwd)
                self.leg_segments[i][k].user_matrix = m
            joint_r = [0.9 * radii[0], 0.85 * radii[min(1, nseg - 1)], 0.9 * radii[-1], 0.9 * radii[-1]]
            for k in range(4):
                if k == 2 and nseg == 2:
                    self.leg_joints[i][k].user_matrix = sphere_matrix(ends[3], 1e-6)
                    continue
                pos = pts[0] if k == 0 else ends[k]
                self.leg_joints[i][k].user_matrix = sphere_matrix(pos, joint_r[k])
            # paw: at the tip, pointing along the body's heading, level with the ground
            h = np.array([fwd[0], fwd[1], 0.0])
            h = h / (np.linalg.norm(h) or 1.0)
            side = np.array([-h[1], h[0], 0.0])
            paw_R = np.column_stack([h, side, [0.0, 0.0, 1.0]])
            self.paws[i].user_matrix = frame_matrix(paw_R, pts[3] - np.array([0.0, 0.0, 0.6 * radii[-1] * 1.05]))
        # neck, head, tail
        hp = pose.head if pose.head is not None else (g.rest_head_points() @ R.T + c)
        neck_base, pivot, nose, tail_base, tail_tip = hp
        if self.neck is not None:
            m, _ = segment_matrix(neck_base, pivot, self.neck_radius, up=up)
            self.neck.user_matrix = m
            self.neck_ball.user_matrix = sphere_matrix(pivot, 0.72 * self.neck_radius)
        hx = nose - pivot
        hx = hx / (np.linalg.norm(hx) or 1.0)
        hz = up - (up @ hx) * hx
        hz = hz / (np.linalg.norm(hz) or 1.0)
        hy = np.cross(hz, hx)
        self.head.user_matrix = frame_matrix(np.column_stack([hx, hy, hz]), pivot)
        if self.tail:
            # a tail that curves down and up again: a quadratic Bezier through a lowered middle
            mid = 0.5 * (tail_base + tail_tip) - 0.12 * g.tail_length * up
            s = np.array([0.0, 0.36, 0.70, 1.0])
            curve = ((1 - s) ** 2)[:, None] * tail_base + (2 * s * (1 - s))[:, None] * mid + (s ** 2)[:, None] * tail_tip
            r = self.tail_radius
            radii = [r, 0.75 * r, 0.56 * r]
            for k in range(3):
                m, _ = segment_matrix(curve[k], curve[k + 1], radii[k], up=up)
                self.tail[k].user_matrix = m
            for k in range(2):
                self.tail_joints[k].user_matrix = sphere_matrix(curve[k + 1], radii[k + 1] * 0.99)
