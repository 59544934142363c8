"""The creature drawn from smooth primitives, proportioned by its creature file (paper §2,
Figure 1) and dressed by its ``appearance`` (blocks/locomotion/appearance.py).

Every part is a small mesh made once in its own frame and moved each frame by its
actor's 4x4 matrix, so a frame costs a few matrix products, not new meshes:

* the body (rigid, §2), by the look's ``build``: a ``quadruped``'s rounded torso with a deeper
  chest over the fore hips and a rump over the hind hips (``body.size`` and the ``hip``
  positions) with its markings (a dog's saddle, a tabby's stripes) and belly; a ``box``
  (robot) torso with its hip joints; a spider's (``abdomen``) small body and round
  abdomen behind; an ``upright`` trunk with shoulders and arms;
* each leg: one tapered segment per leg segment, between the joint positions the run
  recorded (``legs.points``: hip, each joint, tip), a ball at every joint and
  a paw, hoof, pad or tip at the foot. A 2-segment front leg has its paw joint on the tip; a
  3-segment hind leg shows the paw segment and its extra joint (Figure 1);
* neck, head and tail from ``head.points`` (neck base, head joint, nose, tail base, tail
  tip): a tapered neck (a horse's with its mane), the head by its shape (a dog's snout, a
  cat's round head, a horse's long one, a robot's plain one) with muzzle, nose, eyes and
  ears, and the tail by its kind (bushy and curved, thin and held up, long hair hanging).
  An ``upright`` build carries its head on top of the trunk.

The look comes from the preset and the file's overrides, never from the number of legs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


# ---- small geometry ----------------------------------------------------------------------
def frame_matrix(R: np.ndarray, origin, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = R * np.asarray(scale, float)[None, :]
    m[:3, 3] = origin
    return m


def segment_matrix(a, b, radius: float, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, float]:
    """The matrix that puts the unit segment (z from 0 to 1, radius 1) between a and b
    (in floats: a frame poses dozens of these, np.cross on 3-vectors costs ten times more)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    d0, d1, d2 = float(b[0]) - a0, float(b[1]) - a1, float(b[2]) - a2
    length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    m = np.eye(4)
    if length < 1e-9:
        m[:3, :3] = 0.0
        m[:3, 3] = (a0, a1, a2)
        return m, 0.0
    z0, z1, z2 = d0 / length, d1 / length, d2 / length
    r0, r1, r2 = float(up[0]), float(up[1]), float(up[2])
    if abs(z0 * r0 + z1 * r1 + z2 * r2) > 0.95:
        r0, r1, r2 = (1.0, 0.0, 0.0) if abs(z0) < 0.9 else (0.0, 1.0, 0.0)
    x0, x1, x2 = r1 * z2 - r2 * z1, r2 * z0 - r0 * z2, r0 * z1 - r1 * z0    # ref x z
    n = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0, x1, x2 = x0 / n, x1 / n, x2 / n
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0    # z x x
    m[:3, :] = ((x0 * radius, y0 * radius, z0 * length, a0), (x1 * radius, y1 * radius, z1 * length, a1),
                (x2 * radius, y2 * radius, z2 * length, a2))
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
    (n, S + 1, 3) world, head/tail points (5, 3) world (or None: the rest pose)."""

    c: np.ndarray
    R: np.ndarray
    legs: np.ndarray
    head: np.ndarray | None = None


#: Leg segment radii per body width (thigh, shank, paw segment) for 2- and 3-segment legs,
#: and the taper of the upper segment, by preset.
LEG_BUILD = {
    "dog": ((0.19, 0.12, 0.095), (0.24, 0.13, 0.10), (0.24, 0.13, 0.10, 0.08)),
    "cat": ((0.21, 0.14, 0.11), (0.26, 0.15, 0.11), (0.26, 0.15, 0.11, 0.09)),
    "horse": ((0.17, 0.075, 0.07), (0.22, 0.10, 0.07), (0.22, 0.10, 0.07, 0.06)),
    "robot": ((0.19, 0.12, 0.095), (0.24, 0.13, 0.10), (0.06, 0.07, 0.055, 0.04)),
    "spider": ((0.10, 0.08, 0.06), (0.10, 0.08, 0.06), (0.06, 0.07, 0.055, 0.04)),
    "biped": ((0.30, 0.20, 0.15), (0.30, 0.20, 0.15), (0.30, 0.20, 0.15, 0.12)),
}


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _cone(height: float, radius: float, color, flat: float = 0.55, tilt: float = 0.0, spread: float = 0.0,
          at=(0.0, 0.0, 0.0)):
    """An ear: a cone standing on z = 0, flattened front to back, leaned back by ``tilt``
    and out by ``spread`` (rad), its base at ``at``."""
    ear = _pv().Cone(center=(0.0, 0.0, 0.0), direction=(0.0, 0.0, 1.0), height=height, radius=radius,
                     resolution=16, capping=True)
    ear.points = ear.points * np.array([1.0, flat, 1.0])
    ear.points = ear.points @ (_rot_x(spread) @ _rot_y(tilt)).T + np.asarray(at, float)
    return _painted(ear.triangulate(), color)


class AnimalGeometry:
    """Proportions and looks of the drawn creature, from the creature (a Creature or its mapping)."""

    def __init__(self, creature, head: dict | None = None, tail: dict | None = None):
        from gaitflow.blocks.locomotion.appearance import resolve
        from gaitflow.blocks.locomotion.creature import parse_creature
        c = parse_creature(creature)
        self.creature = c
        self.n_legs = c.n_legs
        self.look = look = resolve(c.appearance)
        self.palette = look.colors
        L, W, H = (float(v) for v in c.size)
        self.L, self.W, self.H = L, W, H
        head = dict(c.head or {}) if head is None else head
        tail = dict(c.tail or {}) if tail is None else tail
        self.neck_base = np.array(head.get("neck_base", [0.5 * L, 0.0, 0.25 * H]), float)
        self.neck_length = float(head.get("neck_length", 0.0))
        self.head_length = float(head.get("head_length", 0.25 * L))
        self.neck_pitch = float(head.get("neck_pitch", 0.0))
        self.tail_base = np.array(tail.get("base", [-0.5 * L, 0.0, 0.25 * H]), float)
        self.tail_length = float(tail.get("length", 0.0)) if look.tail != "none" else 0.0
        self.tail_pitch = float(tail.get("pitch", 0.0))
        self.ears = look.ears != "none"
        hips = c.hips_B
        self.hips = hips
        self.front_x = float(hips[:, 0].max())
        self.rear_x = float(hips[:, 0].min())
        self.upright = look.build == "upright"
        # segment radii: thick thigh, thinner shank, thin paw segment (4 segments: a sprawled leg, slender)
        builds = LEG_BUILD[look.preset]
        self.seg_radius = []
        for leg in c.legs:
            f = builds[len(leg.segments) - 2]
            self.seg_radius.append(tuple(min(W * f[k], 0.3 * s) for k, s in enumerate(leg.segments)))

    def rest_head_points(self) -> np.ndarray:
        """Neck base, head joint, nose, tail base, tail tip in the body frame, head level."""
        np_ = self.neck_pitch
        pivot = self.neck_base + self.neck_length * np.array([math.cos(np_), 0.0, math.sin(np_)])
        nose = pivot + self.head_length * np.array([1.0, 0.0, 0.0])
        tp = self.tail_pitch
        tip = self.tail_base + self.tail_length * np.array([-math.cos(tp), 0.0, math.sin(tp)])
        return np.array([self.neck_base, pivot, nose, self.tail_base, tip])

    def head_top(self) -> np.ndarray:
        """An upright build's neck base: the top of the trunk (body frame)."""
        return np.array([0.5 * (self.front_x + self.rear_x), 0.0, 0.5 * self.H])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box (lo, hi; body frame, at the c.o.g.) that holds the standing creature:
        the body box, the legs down to the ground (``body.height`` below the c.o.g.), the
        feet at their stance offsets, the neck, head and tail at rest."""
        L, W, H = self.L, self.W, self.H
        mid = 0.5 * (self.front_x + self.rear_x)
        pts = [np.array([mid - 0.5 * L, -0.5 * W, -0.5 * H]), np.array([mid + 0.5 * L, 0.5 * W, 0.5 * H])]
        for leg in self.creature.legs:
            foot = leg.hip_B + np.array([leg.stance_offset[0], leg.stance_offset[1], 0.0])
            foot[2] = -self.creature.height
            pts += [leg.hip_B, foot]
        neck_base, pivot, nose, tail_base, tip = self.rest_head_points()
        hl = self.head_length
        if self.look.build == "abdomen":
            r, centre = self._abdomen()
            pts += [centre - (1.05 * r, 0.85 * r, 0.8 * r), centre + (1.05 * r, 0.85 * r, 0.8 * r),
                    neck_base + (hl, 0.0, 0.45 * hl)]
        elif self.upright:
            top = self.head_top()
            pts += [top + np.array([0.0, 0.0, 2.2 * 0.55 * hl]), top + np.array([0.55 * hl, 0.0, 0.0])]
        else:
            pts += [neck_base, pivot, nose, pivot + np.array([0.0, 0.0, 0.45 * hl])]
            if self.ears:
                pts.append(pivot + np.array([0.0, 0.0, 0.7 * hl]))
        if self.tail_length > 0:
            pts += [tail_base, tip]
            if self.look.tail == "long":
                pts.append(tail_base + np.array([-0.35, 0.0, -0.85]) * self.tail_length)
        pts = np.array(pts)
        return pts.min(axis=0), pts.max(axis=0)

    # meshes in their own frames -------------------------------------------------------
    def body_mesh(self):
        """The body by the look's build, body frame (x forward, z up, at the c.o.g.)."""
        build = self.look.build
        if build == "quadruped":
            return _merged(self._quadruped_body())
        if build == "abdomen":
            return _merged(self._abdomen_body())
        if build == "upright":
            return _merged(self._upright_body())
        pal, L, W, H = self.palette, self.L, self.W, self.H
        mid = 0.5 * (self.front_x + self.rear_x)
        parts = [_ellipsoid((mid, 0.0, 0.0), (0.5 * L, 0.42 * W, 0.40 * H), pal["body"], n1=0.55, n2=0.8)]
        for hip in self.hips:
            parts.append(_ellipsoid((hip[0], hip[1], hip[2]), (0.05 * L, 0.05 * L, 0.05 * L), pal["joints"]))
        return _merged(parts)

    def _quadruped_body(self) -> list:
        """Torso, chest, rump, the markings and belly, shoulder blades and thighs."""
        pal, L, W, H = self.palette, self.L, self.W, self.H
        fx, rx = self.front_x, self.rear_x
        mid = 0.5 * (fx + rx)
        span = max(fx - rx, 0.3 * L)
        coat = pal["body"]
        parts = [_ellipsoid((mid, 0.0, 0.0), (0.5 * L, 0.42 * W, 0.40 * H), coat, n1=0.55, n2=0.8)]
        # deeper chest at the shoulders, rump over the hips, a tuck-up in between
        parts.append(_ellipsoid((fx - 0.05 * span, 0.0, -0.06 * H), (0.30 * span, 0.50 * W, 0.56 * H), coat))
        parts.append(_ellipsoid((rx + 0.06 * span, 0.0, 0.04 * H), (0.24 * span, 0.50 * W, 0.48 * H), coat))
        marks = self.look.markings
        if "saddle" in marks:
            parts.append(_ellipsoid((mid + 0.02 * span, 0.0, 0.22 * H), (0.58 * span, 0.43 * W, 0.30 * H),
                                    pal["markings"]))
        if "stripes" in marks:
            # a tabby's bands across the back: thin upright slices standing out of the coat
            for x in np.linspace(rx + 0.05 * span, fx - 0.12 * span, 6):
                parts.append(_ellipsoid((x, 0.0, 0.10 * H), (0.035 * span, 0.47 * W, 0.40 * H), pal["markings"],
                                        res=20))
        if pal["belly"] != coat:
            parts.append(_ellipsoid((mid, 0.0, -0.20 * H), (0.46 * span, 0.40 * W, 0.27 * H), pal["belly"]))
        # shoulder blades and thighs where the legs join
        for hip in self.hips:
            hind = hip[0] < mid
            r = 0.30 * W if hind else 0.24 * W
            parts.append(_ellipsoid((hip[0] + (0.02 if hind else -0.01) * L, 0.92 * hip[1], hip[2] - 0.06 * H),
                                    (1.35 * r, 0.62 * r, 1.45 * r), coat))
        return parts

    def _abdomen_body(self) -> list:
        """A spider's: a small body over the hips and a round abdomen behind, patterned on top."""
        pal, L, W, H = self.palette, self.L, self.W, self.H
        fx, rx = self.front_x, self.rear_x
        span = max(fx - rx, 0.3 * L)
        mid = 0.5 * (fx + rx)
        parts = [_ellipsoid((mid, 0.0, 0.0), (0.62 * span, 0.45 * W, 0.45 * max(H, 0.3 * W)), pal["body"])]
        r, centre = self._abdomen()
        parts.append(_ellipsoid(centre, (1.05 * r, 0.85 * r, 0.8 * r), pal["belly"]))
        if "stripes" in self.look.markings:      # a chevron of pale spots along the top
            for k, x in enumerate(np.linspace(0.55, -0.55, 4)):
                for side in (1.0, -1.0):
                    y = side * (0.12 + 0.07 * k) * r
                    z = math.sqrt(max(0.0, 1.0 - x * x - (y / (0.85 * r)) ** 2)) * 0.8 * r
                    parts.append(_ellipsoid(centre + (x * r, y, z), (0.10 * r, 0.07 * r, 0.04 * r),
                                            pal["markings"], res=10))
        for hip in self.hips:
            parts.append(_ellipsoid(hip, (0.6 * self.seg_radius[0][0],) * 3, pal["joints"], res=12))
        return parts

    def _abdomen(self) -> tuple[float, np.ndarray]:
        """A spider's abdomen: its radius and centre (body frame), just behind the hind hips."""
        r = max(0.25 * self.L, 0.42 * self.W)
        return r, np.array([self.rear_x - 0.8 * r, 0.0, 0.15 * r])

    def _upright_body(self) -> list:
        """An upright trunk: chest, pelvis over the hips, shoulders and hanging arms."""
        pal, L, W, H = self.palette, self.L, self.W, self.H
        mid = 0.5 * (self.front_x + self.rear_x)
        hip_z = float(np.mean(self.hips[:, 2]))
        parts = [_ellipsoid((mid, 0.0, 0.12 * H), (0.45 * L, 0.42 * W, 0.38 * H), pal["body"], n1=0.8, n2=0.8),
                 _ellipsoid((mid, 0.0, hip_z + 0.06 * H), (0.42 * L, 0.40 * W, 0.14 * H), pal["legs"]),
                 _ellipsoid((mid, 0.0, 0.44 * H), (0.16 * L, 0.12 * W, 0.08 * H), pal["head"])]   # the neck
        arm_r = 0.09 * W
        for side in (1.0, -1.0):
            shoulder = np.array([mid, side * 0.47 * W, 0.38 * H])
            elbow = shoulder + np.array([0.02 * L, side * 0.05 * W, -0.36 * H])
            hand = elbow + np.array([0.06 * L, 0.0, -0.30 * H])
            parts.append(_ellipsoid(shoulder, (1.3 * arm_r,) * 3, pal["body"], res=14))
            for a, b, r0, r1, col in ((shoulder, elbow, arm_r, 0.85 * arm_r, pal["body"]),
                                      (elbow, hand, 0.8 * arm_r, 0.7 * arm_r, pal["head"])):
                seg = frustum(r1 / r0)
                m, _ = segment_matrix(a, b, r0, up=(1.0, 0.0, 0.0))
                seg.points = seg.points @ m[:3, :3].T + m[:3, 3]
                parts.append(_painted(seg, col))
            parts.append(_ellipsoid(elbow, (0.85 * arm_r,) * 3, pal["body"], res=12))
            parts.append(_ellipsoid(hand, (arm_r,) * 3, pal["head"], res=12))
        return parts

    def head_mesh(self):
        """Skull, muzzle, nose, eyes, ears (and a mane's forelock or hair) by the head shape,
        in the head frame: x from the head joint to the nose (length head_length), z up."""
        shape = self.look.head
        parts = (self._snout_head() if shape == "snout" else self._round_head() if shape == "round"
                 else self._long_head() if shape == "long" else self._plain_head())
        return _merged(parts)

    def _snout_head(self) -> list:
        """A dog's: a skull, a muzzle tapering to a dark snout and nose, upright pointed ears."""
        pal, hl, m = self.palette, self.head_length, self.look.muzzle
        r = 0.27 * hl
        parts = [_ellipsoid((0.24 * hl, 0.0, 0.03 * hl), (0.36 * hl, 1.0 * r, 0.92 * r), pal["head"])]
        if m > 0:
            parts.append(_ellipsoid(((1 - 0.96 * m) * hl, 0.0, -0.07 * hl), (0.68 * m * hl, 0.62 * r, 0.58 * r),
                                    pal["head"]))
            parts.append(_ellipsoid(((1 - 0.52 * m) * hl, 0.0, -0.08 * hl), (0.52 * m * hl, 0.44 * r, 0.42 * r),
                                    pal["muzzle"]))
            parts.append(_ellipsoid((0.985 * hl, 0.0, -0.05 * hl), (0.06 * hl, 0.08 * hl, 0.06 * hl), pal["nose"]))
        for s in (1.0, -1.0):
            parts.append(_ellipsoid((0.44 * hl, s * 0.14 * hl, 0.13 * hl), (0.045 * hl,) * 3, pal["eyes"], res=12))
        if self.look.ears == "pointed":
            for s in (1.0, -1.0):
                parts.append(_cone(0.42 * hl, 0.13 * hl, pal["ears"], tilt=np.radians(-15.0),
                                   spread=s * np.radians(16.0), at=(0.10 * hl, s * 0.13 * hl, 0.36 * hl)))
        elif self.look.ears == "small":
            for s in (1.0, -1.0):
                parts.append(_cone(0.18 * hl, 0.07 * hl, pal["ears"], tilt=np.radians(-10.0),
                                   spread=s * np.radians(12.0), at=(0.12 * hl, s * 0.12 * hl, 0.26 * hl)))
        return parts

    def _round_head(self) -> list:
        """A cat's (or a spider's, a biped's): a round skull, a short muzzle with a small
        nose, large eyes, triangular ears upright on top."""
        pal, hl, m = self.palette, self.head_length, self.look.muzzle
        r = 0.42 * hl
        cx = 0.48 * hl
        parts = [_ellipsoid((cx, 0.0, 0.04 * hl), (0.95 * r, 1.05 * r, 0.92 * r), pal["head"])]
        front = cx + 0.92 * r
        if m > 0:
            # two cheek pads and a chin below the nose
            for s in (1.0, -1.0):
                parts.append(_ellipsoid((front - 0.35 * m * hl, s * 0.10 * hl, -0.10 * hl),
                                        (0.55 * m * hl + 0.04 * hl, 0.13 * hl, 0.10 * hl), pal["muzzle"]))
            parts.append(_ellipsoid((front + 0.02 * hl, 0.0, -0.03 * hl), (0.04 * hl, 0.055 * hl, 0.035 * hl),
                                    pal["nose"], res=12))
        if self.look.build == "abdomen":       # a spider's eyes: a cluster on the front
            for y, z, rr in ((0.09, 0.10, 0.06), (0.03, 0.14, 0.07), (0.15, 0.04, 0.045)):
                for s in (1.0, -1.0):
                    parts.append(_ellipsoid((front - 0.03 * hl, s * y * hl, z * hl), (rr * hl,) * 3, pal["eyes"],
                                            res=10))
        else:
            eye = 0.085 * hl
            for s in (1.0, -1.0):
                at = np.array([cx + 0.80 * r, s * 0.16 * hl, 0.10 * hl])
                parts.append(_ellipsoid(at, (0.6 * eye, eye, eye), pal["eyes"], res=14))
                parts.append(_ellipsoid(at + (0.45 * eye, 0.0, 0.0), (0.25 * eye, 0.28 * eye, 0.75 * eye),
                                        (0.02, 0.02, 0.02), res=10))
        if self.look.ears == "pointed":
            for s in (1.0, -1.0):
                parts.append(_cone(0.48 * hl, 0.19 * hl, pal["ears"], flat=0.45, tilt=np.radians(-8.0),
                                   spread=s * np.radians(22.0), at=(cx - 0.05 * hl, s * 0.20 * hl, 0.28 * hl)))
        elif self.look.ears == "small":      # at the sides (a biped's)
            for s in (1.0, -1.0):
                parts.append(_ellipsoid((cx - 0.05 * hl, s * 1.02 * r, 0.02 * hl), (0.08 * hl, 0.04 * hl, 0.12 * hl),
                                        pal["ears"], res=12))
        if self.look.mane and self.upright:  # hair: a cap over the back and top of the skull
            parts.append(_ellipsoid((cx - 0.06 * hl, 0.0, 0.10 * hl), (0.97 * r, 1.04 * r, 0.93 * r), pal["mane"]))
        return parts

    def _long_head(self) -> list:
        """A horse's: the jowl, a long face tapering to a deep muzzle, nostrils, eyes high
        on the sides, small ears and a forelock; held nose down."""
        pal, hl, m = self.palette, self.head_length, self.look.muzzle
        parts = [_ellipsoid((0.16 * hl, 0.0, -0.05 * hl), (0.24 * hl, 0.19 * hl, 0.24 * hl), pal["head"]),
                 _ellipsoid((0.50 * hl, 0.0, -0.02 * hl), (0.42 * hl, 0.15 * hl, 0.17 * hl), pal["head"], n1=0.8)]
        if m > 0:
            parts.append(_ellipsoid(((1 - 0.22 * m) * hl, 0.0, -0.04 * hl), (0.28 * m * hl, 0.15 * hl, 0.16 * hl),
                                    pal["muzzle"]))
            for s in (1.0, -1.0):
                parts.append(_ellipsoid((0.96 * hl, s * 0.06 * hl, 0.0), (0.03 * hl, 0.025 * hl, 0.03 * hl),
                                        pal["nose"], res=10))
        for s in (1.0, -1.0):
            parts.append(_ellipsoid((0.22 * hl, s * 0.15 * hl, 0.08 * hl), (0.04 * hl, 0.03 * hl, 0.035 * hl),
                                    pal["eyes"], res=12))
        if self.look.ears != "none":
            h = 0.20 if self.look.ears == "small" else 0.34
            for s in (1.0, -1.0):
                parts.append(_cone(h * hl, 0.06 * hl, pal["ears"], tilt=np.radians(-10.0),
                                   spread=s * np.radians(15.0), at=(0.04 * hl, s * 0.08 * hl, 0.15 * hl)))
        if self.look.mane:
            parts.append(_ellipsoid((0.12 * hl, 0.0, 0.16 * hl), (0.09 * hl, 0.06 * hl, 0.05 * hl), pal["mane"]))
        # nose down about the head joint
        tilt = _rot_y(0.55)
        for p in parts:
            p.points = p.points @ tilt.T
        return parts

    def _plain_head(self) -> list:
        """A robot's: a smooth skull with two lamps for eyes."""
        pal, hl = self.palette, self.head_length
        r = 0.35 * hl
        parts = [_ellipsoid((0.24 * hl, 0.0, 0.03 * hl), (0.36 * hl, 1.0 * r, 0.92 * r), pal["head"])]
        for s in (1.0, -1.0):
            parts.append(_ellipsoid((0.45 * hl, s * 0.18 * hl, 0.10 * hl), (0.045 * hl,) * 3, pal["eyes"], res=12))
        if self.look.ears != "none":
            for s in (1.0, -1.0):
                parts.append(_cone(0.25 * hl, 0.08 * hl, pal["ears"], at=(0.15 * hl, s * 0.15 * hl, 0.28 * hl)))
        return parts

    def foot_mesh(self, radius: float):
        """The foot at the leg's tip, resting on z = 0: a paw or pad (a flattened ellipsoid
        pointing forward, +x), a hoof (a short rounded cylinder), or a tip (a small ball)."""
        feet, color = self.look.feet, self.palette["feet"]
        if feet == "hooves":
            return _ellipsoid((0.15 * radius, 0.0, 0.55 * radius), (1.25 * radius, 1.15 * radius, 0.62 * radius),
                              color, res=18, n1=0.35, n2=1.0)
        if feet == "tips":
            return _ellipsoid((0.0, 0.0, 0.55 * radius), (0.7 * radius,) * 3, color, res=12)
        return _ellipsoid((0.45 * radius, 0.0, 0.55 * radius), (1.6 * radius, 1.1 * radius, 0.6 * radius),
                          color, res=16)


class AnimalActors:
    """The creature's actors in a pyvista plotter; ``update(pose)`` moves them."""

    def __init__(self, plotter, geometry: AnimalGeometry, smooth: bool = True):
        self.g = g = geometry
        self.plotter = plotter
        pal, look = g.palette, g.look
        kw = dict(smooth_shading=smooth, specular=0.15, specular_power=12.0, diffuse=0.85, ambient=0.18,
                  reset_camera=False, render=False)
        self.body = plotter.add_mesh(g.body_mesh(), scalars="rgb", rgb=True, **kw)
        self.head = plotter.add_mesh(g.head_mesh(), scalars="rgb", rgb=True, **kw)
        sphere = unit_sphere(18)
        socks = "socks" in look.markings
        self.leg_segments: list[list] = []
        self.leg_joints: list[list] = []
        self.paws = []
        for i, leg in enumerate(g.creature.legs):
            segs, joints = [], []
            radii = g.seg_radius[i]
            nseg = len(leg.segments)
            for k in range(nseg):
                taper = (0.62 if nseg == 3 else 0.78) if k == 0 else 0.85
                color = pal["markings"] if socks and k == nseg - 1 else pal["legs"]
                segs.append(plotter.add_mesh(frustum(taper), color=color, **kw))
            for k in range(nseg + 1):   # hip, each joint, tip
                color = pal["body"] if k == 0 else pal["markings"] if socks and k >= nseg else pal["joints"]
                joints.append(plotter.add_mesh(sphere, color=color, **kw))
            self.leg_segments.append(segs)
            self.leg_joints.append(joints)
            self.paws.append(plotter.add_mesh(g.foot_mesh(radii[-1] * 1.05), scalars="rgb", rgb=True, **kw))
        neck = g.neck_length > 0 and look.build in ("quadruped", "box")
        taper = 0.55 if look.mane else 0.72
        self.neck = plotter.add_mesh(frustum(taper), color=pal["body"], **kw) if neck else None
        self.neck_ball = plotter.add_mesh(sphere, color=pal["body"], **kw) if self.neck is not None else None
        self.mane = None
        if self.neck is not None and look.mane:
            self.mane = plotter.add_mesh(frustum(0.8), color=pal["mane"], **kw)
        self.tail = []
        self.tail_joints = []
        if g.tail_length > 0:
            colors = {"bushy": (pal["body"], pal["body"], pal["tail"]),
                      "thin": (pal["tail"], pal["tail"], pal["markings"] if "stripes" in look.markings
                               else pal["tail"]),
                      "long": (pal["body"], pal["tail"], pal["tail"])}[look.tail]
            tapers = {"bushy": (0.75,) * 3, "thin": (0.9,) * 3, "long": (1.0, 1.2, 0.8)}[look.tail]
            for k in range(3):
                self.tail.append(plotter.add_mesh(frustum(tapers[k]), color=colors[k], **kw))
            self.tail_joints = [plotter.add_mesh(sphere, color=colors[k + 1], **kw) for k in range(2)]
        self.neck_radius = (0.25 * g.H if look.build != "quadruped" else 0.36 * g.H if look.mane else 0.30 * g.H)
        self.tail_radius = {"thin": 0.05 * g.tail_length, "long": 0.06 * g.tail_length}.get(look.tail, 0.075 * g.H)

    @property
    def actors(self) -> list:
        out = [self.body, self.head, *self.paws, *(a for s in self.leg_segments for a in s),
               *(a for j in self.leg_joints for a in j), *self.tail, *self.tail_joints]
        if self.neck is not None:
            out += [self.neck, self.neck_ball]
        if self.mane is not None:
            out.append(self.mane)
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
            ends = pts[:nseg + 1]          # hip, each segment's end (legs.points pads with the tip)
            for k in range(nseg):
                m, _ = segment_matrix(ends[k], ends[k + 1], radii[k], up=fwd)
                self.leg_segments[i][k].user_matrix = m
            joint_r = [0.9 * radii[0], *(0.85 * radii[k] for k in range(1, nseg - 1)),
                       0.9 * radii[-1] if nseg > 2 else 0.85 * radii[1], 0.9 * radii[-1]]
            for k in range(nseg + 1):
                self.leg_joints[i][k].user_matrix = sphere_matrix(ends[k], joint_r[k])
            # the foot: at the tip, pointing along the body's heading, level with the ground
            h = np.array([fwd[0], fwd[1], 0.0])
            h = h / (np.linalg.norm(h) or 1.0)
            side = np.array([-h[1], h[0], 0.0])
            paw_R = np.column_stack([h, side, [0.0, 0.0, 1.0]])
            self.paws[i].user_matrix = frame_matrix(paw_R, pts[nseg] - np.array([0.0, 0.0, 0.6 * radii[-1] * 1.05]))
        # neck, head, tail
        hp = pose.head if pose.head is not None else (g.rest_head_points() @ R.T + c)
        neck_base, pivot, nose, tail_base, tail_tip = hp
        if g.upright:
            # the head on top of the trunk, looking where the recorded head looks
            pivot = R @ g.head_top() + c + 0.55 * g.head_length * up - 0.5 * g.head_length * fwd
            nose = pivot + (hp[2] - hp[1])
        elif g.look.build == "abdomen":      # no neck: the head at the front of the body
            pivot, nose = neck_base, neck_base + (nose - pivot)
        if self.neck is not None:
            m, _ = segment_matrix(neck_base, pivot, self.neck_radius, up=up)
            self.neck.user_matrix = m
            # at the head joint: a dog's neck rounds into the skull, a horse's narrows to the throat
            self.neck_ball.user_matrix = sphere_matrix(pivot, (0.45 if g.look.head == "long" else 0.72) * self.neck_radius)
            if self.mane is not None:
                # the mane: a flat crest along the top of the neck, to between the ears
                d = pivot - neck_base
                d = d / (np.linalg.norm(d) or 1.0)
                top = up - (up @ d) * d
                top = top / (np.linalg.norm(top) or 1.0)
                r = self.neck_radius
                m, _ = segment_matrix(neck_base + 0.75 * r * top - 0.2 * r * d, pivot + 0.55 * r * top,
                                      0.55 * r, up=up)
                m[:3, 0] *= 0.35      # thin from side to side
                self.mane.user_matrix = m
        hx = nose - pivot
        hx = hx / (np.linalg.norm(hx) or 1.0)
        hz = up - (up @ hx) * hx
        hz = hz / (np.linalg.norm(hz) or 1.0)
        hy = np.cross(hz, hx)
        self.head.user_matrix = frame_matrix(np.column_stack([hx, hy, hz]), pivot)
        if self.tail:
            self._update_tail(tail_base, tail_tip, up)

    def _update_tail(self, base, tip, up) -> None:
        """A bushy tail curves down and up again, a thin one rises in an arc, a long one
        hangs from its dock: quadratic Beziers through the recorded base and tip."""
        g, kind = self.g, self.g.look.tail
        n = g.tail_length
        if kind == "long":
            back = tip - base
            back = back - (back @ up) * up
            back = back / (np.linalg.norm(back) or 1.0)
            mid = base + 0.30 * n * back
            tip = base + 0.38 * n * back - 0.80 * n * up
            s = np.array([0.0, 0.2, 0.6, 1.0])
        elif kind == "thin":
            mid = 0.5 * (base + tip) + 0.25 * n * up
            s = np.array([0.0, 0.36, 0.70, 1.0])
        else:
            mid = 0.5 * (base + tip) - 0.12 * n * up
            s = np.array([0.0, 0.36, 0.70, 1.0])
        curve = ((1 - s) ** 2)[:, None] * base + (2 * s * (1 - s))[:, None] * mid + (s ** 2)[:, None] * tip
        r = self.tail_radius
        radii = {"long": [0.8 * r, r, 1.2 * r], "thin": [r, 0.9 * r, 0.8 * r]}.get(kind, [r, 0.75 * r, 0.56 * r])
        for k in range(3):
            m, _ = segment_matrix(curve[k], curve[k + 1], radii[k], up=up)
            self.tail[k].user_matrix = m
        for k in range(2):
            self.tail_joints[k].user_matrix = sphere_matrix(curve[k + 1], radii[k + 1] * 0.99)
