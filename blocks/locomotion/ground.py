"""The ground (paper §6): terrain G(x, y), friction mu(x, y), and the reaction of eq. 9.

A terrain and a friction field are written as mappings, the same in every block that
needs the ground (usually once, as diagram parameters ``${terrain}``, ``${friction}``)::

    terrain:  {kind: flat}                       # z0
              {kind: ramp, angle: 0.26, x_start: 1.0, x_end: 4.0}   # angle_deg also accepted
              {kind: ramp_up_down, angle: 0.26, x_start: 1.0, x_end: 3.0, plateau_length: 1.0}
              {kind: bump, height: 0.1, width: 0.8, center_x: 2.0}  # center_y, y_width
              {kind: sinusoidal, amplitude: 0.05, wavelength_x: 2.0}  # wavelength_y
              {kind: rough, std: 0.03, correlation_length: 0.3, seed: 1}  # extent, resolution, flat_region
              {kind: grid, file: heights.npy, x0: 0, y0: -5, dx: 0.05, dy: 0.05}
    friction: {kind: uniform, mu: 0.8}
              {kind: patch, mu_inside: 0.1, mu_outside: 0.8, x_min: 3, x_max: 5}  # y_min, y_max
"""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.block import Block, Port, SampleTime
from gaitflow.blocks.framework.errors import SimulationError
from gaitflow.blocks.framework.params import Param, ParamError
from gaitflow.blocks.framework.registry import register
from gaitflow.blocks.kernels import terrain as _t
from gaitflow.blocks.kernels.plant import ground_reaction_into

_TERRAIN_KEYS = {
    "flat": ("z0",),
    "ramp": ("angle", "angle_deg", "x_start", "x_end", "direction", "z0"),
    "ramp_up_down": ("angle", "angle_deg", "x_start", "x_end", "plateau_length", "direction", "z0"),
    "bump": ("height", "width", "center_x", "center_y", "y_width"),
    "sinusoidal": ("amplitude", "wavelength_x", "wavelength_y", "z0"),
    "rough": ("std", "correlation_length", "seed", "extent", "resolution", "flat_region"),
    "grid": ("file", "x0", "y0", "dx", "dy"),
}
_FRICTION_KEYS = {"uniform": ("mu",), "patch": ("mu_inside", "mu_outside", "x_min", "x_max", "y_min", "y_max")}
#: Keys that may be infinite (a patch without an edge, ground that does not vary along y);
#: every other number of a terrain or friction field is finite.
_MAY_BE_INFINITE = ("wavelength_y", "x_min", "x_max", "y_min", "y_max")
#: Keys that are a rectangle [x_min, x_max, y_min, y_max]; every other key is one number.
_RECTANGLES = ("extent", "flat_region")
#: Most grid points a rough terrain may have (8 bytes each, held about ten times over while
#: the grid is made, once per run): 4e6 is 100 m x 100 m at 5 cm, about 0.4 GB at its peak.
MAX_ROUGH_POINTS = 4 * 10**6
#: Most multiply-adds of a rough terrain's Gaussian filter (about a second).
MAX_ROUGH_FILTER_WORK = 10**9


def _check_keys(spec: dict, table: dict, what: str) -> tuple[str, dict]:
    if not isinstance(spec, dict) or "kind" not in spec:
        got = "" if isinstance(spec, dict) else f", got {spec!r}"
        raise ParamError(f"{what}: expected a mapping with a kind ({', '.join(table)}){got}",
                         hint=f"e.g. {{kind: {next(iter(table))}}}")
    kind = spec["kind"]
    if not isinstance(kind, str) or kind not in table:
        import difflib
        near = difflib.get_close_matches(str(kind), list(table), n=2)
        raise ParamError(f"{what}: unknown kind {kind!r}", hint=(f"did you mean {near[0]!r}? " if near else "")
                         + f"kinds: {', '.join(table)}")
    args = {k: v for k, v in spec.items() if k != "kind"}
    for key in args:
        if key not in table[kind]:
            raise ParamError(f"{what} {kind}: unknown key {key!r}", hint=f"keys: {', '.join(table[kind])}")
    return kind, args


def _num(args: dict, key: str, what: str):
    value = args[key]
    try:
        out = tuple(_float(v) for v in value) if isinstance(value, (list, tuple)) else _float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParamError(f"{what}: {key} must be a number, got {value!r}") from None
    if isinstance(out, tuple) != (key in _RECTANGLES) or (isinstance(out, tuple) and len(out) != 4):
        shape = "[x_min, x_max, y_min, y_max]" if key in _RECTANGLES else "one number"
        raise ParamError(f"{what}: {key} must be {shape}, got {value!r}")
    if not all(math.isfinite(v) or (key in _MAY_BE_INFINITE and not math.isnan(v))
               for v in (out if isinstance(out, tuple) else (out,))):
        raise ParamError(f"{what}: {key} must be finite, got {value!r}")
    return out


def _float(value) -> float:
    if isinstance(value, (bool, list, tuple, dict)):
        raise ValueError
    return float(value)


def _rough_size(nums: dict) -> None:
    """Refuse a rough terrain whose grid would not fit (extent / resolution per axis) or
    whose filter would take too long (grid points x kernel taps, the kernel 4 correlation
    lengths / resolution wide)."""
    x_min, x_max, y_min, y_max = nums.get("extent", (-2.0, 20.0, -5.0, 5.0))
    res = nums.get("resolution", 0.05)
    if res > 0:
        points = ((x_max - x_min) / res + 1) * ((y_max - y_min) / res + 1)
        if points > MAX_ROUGH_POINTS:
            raise ParamError(f"terrain rough: extent {nums.get('extent', 'default')} at resolution {res:g} m "
                             f"is {points:.3g} grid points, more than the limit of {MAX_ROUGH_POINTS:.0e}",
                             hint="use a coarser resolution or a smaller extent")
        x_ok = x_max > x_min and y_max > y_min
        if x_ok and "correlation_length" in nums and nums["correlation_length"] > 0:
            *_, work = _t.rough_grid_size((x_min, x_max, y_min, y_max), res, nums["correlation_length"])
            if work > MAX_ROUGH_FILTER_WORK:
                raise ParamError(f"terrain rough: correlation_length {nums['correlation_length']:g} m is "
                                 f"{nums['correlation_length'] / res:.3g} times the resolution: filtering the grid "
                                 f"takes {work:.3g} multiply-adds, more than the limit of {MAX_ROUGH_FILTER_WORK:.0e}",
                                 hint="a correlation length of a few resolutions up to about a metre is rough ground")


def make_terrain(spec) -> _t.TerrainModel:
    """A terrain object from its mapping (see the module docstring); ParamError for
    anything else (text, null, unknown keys, numbers that are not finite)."""
    kind, args = _check_keys(spec, _TERRAIN_KEYS, "terrain")
    what = f"terrain {kind}"
    if kind in ("ramp", "ramp_up_down"):
        if "angle_deg" in args:
            args["angle"] = math.radians(_num(args, "angle_deg", what))
            del args["angle_deg"]
        if "angle" in args:
            args["angle_rad"] = args.pop("angle")
        if "direction" in args:
            args["direction_rad"] = args.pop("direction")
    if kind == "grid":
        path = Path(str(args.pop("file")))
        if not path.exists():
            raise ParamError(f"terrain grid: no such file {str(path)!r}")
        nums = {k: _num(args, k, what) for k in args}
        try:
            return _t.HeightGrid.from_npy(path, **nums)
        except (TypeError, ValueError) as exc:
            raise ParamError(f"terrain grid: {exc}") from None
    if kind == "rough" and "seed" in args:
        seed = _num(args, "seed", what)
        if not (isinstance(seed, float) and seed.is_integer() and seed >= 0):
            raise ParamError(f"{what}: seed must be a non-negative integer, got {args['seed']!r}")
        args["seed"] = int(seed)
    nums = {k: (_num(args, k, what) if k != "seed" else v) for k, v in args.items()}
    if kind == "rough":
        _rough_size(nums)
    cls = {"flat": _t.Flat, "ramp": _t.Ramp, "ramp_up_down": _t.RampUpDown, "bump": _t.Bump,
           "sinusoidal": _t.Sinusoidal, "rough": _t.RandomRough}[kind]
    try:
        return _cached(cls, tuple(sorted(nums.items())))
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise ParamError(f"{what}: {exc}") from None


@lru_cache(maxsize=32)
def _cached(cls, items):
    """Terrains are immutable; a rough terrain's grid is costly, so each is made once."""
    return cls(**dict(items))


def make_friction(spec) -> _t.FrictionField:
    """A friction field from its mapping; ParamError for anything else."""
    kind, args = _check_keys(spec, _FRICTION_KEYS, "friction")
    nums = {k: _num(args, k, f"friction {kind}") for k in args}
    try:
        return _t.UniformFriction(**nums) if kind == "uniform" else _t.Patch(**nums)
    except (TypeError, ValueError) as exc:
        raise ParamError(f"friction {kind}: {exc}") from None


TERRAIN = Param("terrain", "any", {"kind": "flat"}, "the terrain G(x, y), a mapping with a kind (see ground)",
                check=make_terrain)
FRICTION = Param("friction", "any", {"kind": "uniform", "mu": 0.8}, "friction mu(x, y), a mapping with a kind",
                 check=make_friction)


def _legs_shape(shape, port: str) -> int:
    if shape is None or len(shape) != 2 or shape[1] != 3:
        raise ParamError(f"{port} must have shape (n_legs, 3), got {shape}")
    return shape[0]


@register("ground.Terrain")
class Terrain(Block):
    """The ground under the feet (§6): G(x, y), its unit normal and mu(x, y) at each foot.
    """

    params = (TERRAIN, FRICTION)
    inputs = (Port("p_feet", None, unit="m", doc="foot positions, world (n, 3)"),)
    outputs = (Port("height", None, unit="m", doc="G(x, y) under each foot"),
               Port("normal", None, doc="unit ground normal under each foot (n, 3)"),
               Port("mu", None, doc="friction coefficient under each foot"))

    def __init__(self, name, p):
        self._terrain = make_terrain(dict(p.terrain))
        self._friction = make_friction(dict(p.friction))
        super().__init__(name, p)

    def output_shapes(self, in_shapes):
        n = _legs_shape(in_shapes[0], "p_feet")
        return [(n,), (n, 3), (n,)]

    def make_cache(self):
        """The outputs that do not depend on where the feet are: height and normal on flat
        ground, mu when it is uniform (read-only arrays, computed once per run)."""
        n = self.in_shapes[0][0]
        flat = isinstance(self._terrain, _t.Flat)
        uniform = isinstance(self._friction, _t.UniformFriction)
        zeros = np.zeros(n)
        constant = (self._terrain.height(zeros, zeros) if flat else None,
                    self._terrain.normal(zeros, zeros) if flat else None,
                    self._friction.mu(zeros, zeros) if uniform else None)
        for value in constant:
            if value is not None:
                value.setflags(write=False)
        return constant

    def output(self, t, u, x, s):
        height, normal, mu = s.cache
        if height is None or mu is None:
            fx, fy = u.p_feet[:, 0], u.p_feet[:, 1]
            if height is None:
                height, normal = self._terrain.height(fx, fy), self._terrain.normal(fx, fy)
            if mu is None:
                mu = self._friction.mu(fx, fy)
        return height, normal, mu


@register("ground.BodyClearance")
class BodyClearance(Block):
    """The ground under the body (§4: "the body of the animal should never hit the
    ground"): G under the c.o.g. and the height of the body box's lowest corner above the
    ground. Below zero the run records a fall and stops (``stop_on_fall``).

    Also the pitch of the ground along the heading under the body (-atan of the rise
    from hind to front over the body length; nose up is negative pitch), so the posture
    can follow a slope (§8, Figure 6).
    """

    params = (TERRAIN,
              Param("body_half_size", "array", [0.4, 0.12, 0.12], "half length, width, height of the body box",
                    "m", shape=(3,)),
              Param("stop_on_fall", "bool", True, "stop the run when the body touches the ground"),
              Param("period", "float", 0.0, "sample period (0: every step)", "s", bounds=(0.0, None)))
    inputs = (Port("c", (3,), unit="m", doc="c.o.g. position, world"),
              Port("R", (3, 3), doc="rotation body -> world"))
    outputs = (Port("ground_below", (), unit="m", doc="G(x, y) under the c.o.g."),
               Port("clearance", (), unit="m", doc="lowest corner of the body box above the ground"),
               Port("ground_pitch", (), unit="rad", doc="pitch of the ground along the heading under the body"))

    def __init__(self, name, p):
        self._terrain = make_terrain(dict(p.terrain))
        hx, hy, hz = (float(v) for v in p.body_half_size)
        self._corners_list = [(sx * hx, sy * hy, sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        self._half_length = hx
        self._stop_on_fall = bool(p.stop_on_fall)
        #: On flat ground, G = z0: (z0, the half sizes, the ground's pitch), floats.
        z0 = float(self._terrain.z0) if isinstance(self._terrain, _t.Flat) else None
        self._flat = None if z0 is None else (z0, hx, hy, hz, -math.atan2(z0 - z0, 2 * hx))
        super().__init__(name, p)

    def sample_time(self):
        return SampleTime(self.p.period) if self.p.period > 0 else None

    def output(self, t, u, x, s):
        if self._flat is None:
            return self._output_terrain(t, u)
        # Flat ground: the lowest corner is the one each of whose offsets r_2j b_j is
        # -|r_2j| h_j, summed in the same order (the same floats as the eight corners' minimum).
        z0, hx, hy, hz, pitch = self._flat
        r20, r21, r22 = u.R[2].tolist()
        clearance = u.c.item(2) - abs(r20) * hx - abs(r21) * hy - abs(r22) * hz - z0
        if clearance < 0.0 and self._stop_on_fall:
            self._fell(t, u.c, clearance)
        return z0, clearance, pitch

    def _output_terrain(self, t, u):
        """:meth:`output` on any terrain: the eight corners of the body box, the front and
        hind ends and the c.o.g. in one terrain query."""
        cx, cy, cz = u.c.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = u.R.tolist()
        corners = [(cx + r00 * bx + r01 * by + r02 * bz, cy + r10 * bx + r11 * by + r12 * bz,
                    cz + r20 * bx + r21 * by + r22 * bz) for bx, by, bz in self._corners_list]
        hx = self._half_length
        norm = math.hypot(r00, r10) or 1.0
        ax, ay = hx * r00 / norm, hx * r10 / norm
        ground = self._terrain.heights_at([q[0] for q in corners] + [cx + ax, cx - ax, cx],
                                          [q[1] for q in corners] + [cy + ay, cy - ay, cy])
        clearance = min(q[2] - g for q, g in zip(corners, ground))
        if clearance < 0.0 and self._stop_on_fall:
            self._fell(t, u.c, clearance)
        return ground[10], clearance, -math.atan2(ground[8] - ground[9], 2 * hx)

    def _fell(self, t, c, clearance):
        cx, cy = c[:2].tolist()
        raise SimulationError(f"fell: the body touched the ground (clearance {clearance:.3f} m at "
                              f"x = {cx:.2f}, y = {cy:.2f})", block=self.name, time=t)


@register("ground.Contact")
class Contact(Block):
    """The ground's reaction, eq. 9: the normal part of the commanded force passes, the
    tangential part is clipped to the Coulomb cone mu |f_normal| (eq. 8); the ground only
    pushes, and a leg out of contact gets nothing.
    """

    inputs = (Port("f_cmd", None, unit="N", doc="force the distributor asks of each leg, world (n, 3)"),
              Port("normal", None, doc="ground normal under each foot (n, 3)"),
              Port("mu", None, doc="friction coefficient under each foot (n)"),
              Port("contact", None, "bool", doc="which legs touch the ground (n)"))
    outputs = (Port("f_feet", None, unit="N", doc="force the ground delivers to the body, world (n, 3)"),
               Port("slip", None, "bool", doc="legs whose force was clipped to the cone (n)"))

    def output_shapes(self, in_shapes):
        n = _legs_shape(in_shapes[0], "f_cmd")
        return [(n, 3), (n,)]

    def bind_shapes(self, in_shapes, out_shapes):
        n = in_shapes[0][0]
        normal, mu, contact = in_shapes[1:]
        if normal != (n, 3) or contact != (n,) or mu not in ((), (1,), (n,)):
            raise ParamError(f"f_cmd {in_shapes[0]}: normal must be ({n}, 3), contact ({n},) and mu one or "
                             f"({n},), got {normal}, {contact} and {mu}")
        super().bind_shapes(in_shapes, out_shapes)

    def output(self, t, u, x, s):
        n = len(u.f_cmd)
        f_feet, slip = np.empty((n, 3)), np.empty(n, bool)
        try:
            if ground_reaction_into(u.f_cmd, u.normal, u.mu, u.contact, f_feet, slip):
                return f_feet, slip
        except TypeError:       # not float (bool) arrays, or one mu for every leg
            pass
        mu = np.ascontiguousarray(np.broadcast_to(np.asarray(u.mu, dtype=float), (n,)))
        if not ground_reaction_into(np.asarray(u.f_cmd, dtype=float), np.asarray(u.normal, dtype=float), mu,
                                    np.asarray(u.contact, dtype=bool), f_feet, slip):
            raise ValueError(f"ground.Contact: f_cmd of {n} legs, but normal or contact of another length")
        return f_feet, slip


@register("ground.PlantedFeet")
class PlantedFeet(Block):
    """Feet planted at fixed (x, y) on the ground, at the terrain's height (a standing
    animal; the gait controller's leg kinematics replaces this once the animal walks).
    """

    params = (Param("xy", "array", [[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]],
                    "(x, y) of each foot, world, in leg order", "m"),
              TERRAIN)
    outputs = (Port("p_feet", None, unit="m", doc="foot positions, world (n, 3)"),
               Port("contact", None, "bool", doc="all true"))
    feedthrough = False

    def __init__(self, name, p):
        xy = p.xy
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ParamError(f"parameter 'xy': expected rows of (x, y), got shape {xy.shape}")
        terrain = make_terrain(dict(p.terrain))
        self._p = np.column_stack([xy, terrain.height(xy[:, 0], xy[:, 1])])
        self._p.setflags(write=False)
        self._contact = np.ones(len(xy), bool)
        self._contact.setflags(write=False)
        super().__init__(name, p)

    def output_shapes(self, in_shapes):
        return [self._p.shape, (len(self._p),)]

    def output(self, t, u, x, s):
        return self._p, self._contact
