"""Ground model kernel: terrain height fields, friction fields and the ground reaction (paper §6).

A pure numerical module with no dependency on the rest of the framework.

Conventions (docs/design.md §2): world frame, x forward, y left, z up, SI units.

- A terrain is a height field G(x, y) (§6). Every terrain is immutable and answers vectorised
  queries: ``height(x, y)``, ``gradient(x, y) -> (dG/dx, dG/dy)``, ``normal(x, y) -> (..., 3)``
  (the unit upward normal (-dG/dx, -dG/dy, 1) / |.|) and ``clearance(points_W)`` (z - G(x, y)).
  ``x`` and ``y`` are scalars or numpy arrays that broadcast together, e.g. shape (n_legs,).
  Where G has a kink (ramp ends, grid cell edges) the gradient is the one-sided derivative
  from the +x (or +y) side; on a height grid's far edges, from the inside.
- A friction field gives the Coulomb coefficient mu(x, y) of eq. (8), vectorised the same way.
- ``ground_reaction`` is eq. (9), written for the force the ground exerts ON THE BODY.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "TerrainModel",
    "Flat",
    "Ramp",
    "RampUpDown",
    "Bump",
    "Sinusoidal",
    "HeightGrid",
    "RandomRough",
    "TerrainSum",
    "FrictionField",
    "UniformFriction",
    "Patch",
    "Ground",
    "rough_grid_size",
    "ground_reaction",
    "ground_reaction_legs",
    "ground_reaction_into",
]


_TINY = np.finfo(float).tiny
_TINY_FLOAT = float(_TINY)   # a Python float: numpy scalars in float arithmetic cost ~5x


def _broadcast_zeros(x, y) -> np.ndarray:
    return np.zeros(np.broadcast(x, y).shape)


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


# --------------------------------------------------------------------------------------------
# Terrains
# --------------------------------------------------------------------------------------------


class TerrainModel(ABC):
    """A ground elevation G(x, y) (§6). Subclasses give ``height`` and ``gradient``."""

    @abstractmethod
    def height(self, x, y) -> np.ndarray:
        """G(x, y) in m."""

    @abstractmethod
    def gradient(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(dG/dx, dG/dy), dimensionless, each of the broadcast shape of x and y."""

    def normal(self, x, y) -> np.ndarray:
        """Unit upward surface normal(s), shape (..., 3): (-dG/dx, -dG/dy, 1) normalised."""
        gx, gy = self.gradient(x, y)
        n = np.empty(np.shape(gx) + (3,))
        n[..., 0] = gx
        n[..., 1] = gy
        n[..., 2] = -1.0
        n *= (-1.0 / np.sqrt(1.0 + gx * gx + gy * gy))[..., None]
        return n

    def clearance(self, points_W) -> np.ndarray:
        """Vertical height of 3-D points (..., 3) above the terrain: z - G(x, y), in m."""
        p = np.asarray(points_W, dtype=float)
        return p[..., 2] - self.height(p[..., 0], p[..., 1])

    def heights_at(self, xs: list, ys: list) -> list:
        """G at a few points given as lists of floats, as a list (for callers on plain floats)."""
        return self.height(np.array(xs, dtype=float), np.array(ys, dtype=float)).tolist()

    def __add__(self, other):
        if not isinstance(other, TerrainModel):
            return NotImplemented
        return TerrainSum((self, other))


@dataclass(frozen=True)
class Flat(TerrainModel):
    """Level ground G = z0."""

    z0: float = 0.0

    def height(self, x, y):
        return _broadcast_zeros(x, y) + self.z0

    def gradient(self, x, y):
        zeros = _broadcast_zeros(x, y)
        return zeros, zeros

    def heights_at(self, xs, ys):
        return [float(self.z0)] * len(xs)


class _LinearProfile:
    """Piecewise-linear height h(s) along the horizontal direction (cos d, sin d), constant
    beyond its first and last knots. Shared by the ramps."""

    __slots__ = ("knots", "heights", "slopes", "cos_d", "sin_d", "z0")

    def __init__(self, knots, heights, direction_rad: float, z0: float):
        self.knots = np.asarray(knots, dtype=float)
        self.heights = np.asarray(heights, dtype=float)
        inner = np.diff(self.heights) / np.diff(self.knots)
        # Segment k of searchsorted(side="right") lies right of knot k-1; 0 and the last are flat.
        self.slopes = np.concatenate(([0.0], inner, [0.0]))
        self.cos_d = math.cos(direction_rad)
        self.sin_d = math.sin(direction_rad)
        self.z0 = z0

    def along(self, x, y):
        return np.multiply(x, self.cos_d) + np.multiply(y, self.sin_d)

    def height(self, x, y):
        return self.z0 + np.interp(self.along(x, y), self.knots, self.heights)

    def gradient(self, x, y):
        slope = self.slopes[np.searchsorted(self.knots, self.along(x, y), side="right")]
        return slope * self.cos_d, slope * self.sin_d


def _check_ramp(angle_rad: float, x_start: float, x_end: float) -> None:
    _require(abs(angle_rad) < math.pi / 2, f"ramp angle must be in (-pi/2, pi/2), got {angle_rad}")
    _require(x_end > x_start, f"ramp needs x_end > x_start, got {x_start}, {x_end}")


@dataclass(frozen=True)
class Ramp(TerrainModel):
    """Level at z0, then a slope of ``angle_rad`` between ``x_start`` and ``x_end``, then a
    plateau (§8, Fig. 6). Distances are measured along the horizontal rise direction
    ``direction_rad`` (0: rising along +x, so they are plain x). A negative angle descends."""

    angle_rad: float
    x_start: float
    x_end: float
    direction_rad: float = 0.0
    z0: float = 0.0
    _profile: _LinearProfile = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        _check_ramp(self.angle_rad, self.x_start, self.x_end)
        rise = math.tan(self.angle_rad) * (self.x_end - self.x_start)
        profile = _LinearProfile(
            (self.x_start, self.x_end), (0.0, rise), self.direction_rad, self.z0
        )
        object.__setattr__(self, "_profile", profile)

    def height(self, x, y):
        return self._profile.height(x, y)

    def gradient(self, x, y):
        return self._profile.gradient(x, y)


@dataclass(frozen=True)
class RampUpDown(TerrainModel):
    """Up a ramp, across a plateau, and down again (§8, Fig. 6 "walking up and down a ramp").

    Rises at ``angle_rad`` from ``x_start`` to ``x_end``, stays level for ``plateau_length``,
    then descends symmetrically back to z0 over the same horizontal run. Distances are measured
    along ``direction_rad`` as in :class:`Ramp`."""

    angle_rad: float
    x_start: float
    x_end: float
    plateau_length: float
    direction_rad: float = 0.0
    z0: float = 0.0
    _profile: _LinearProfile = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        _check_ramp(self.angle_rad, self.x_start, self.x_end)
        _require(self.plateau_length >= 0, f"plateau_length must be >= 0: {self.plateau_length}")
        run = self.x_end - self.x_start
        rise = math.tan(self.angle_rad) * run
        top_end = self.x_end + self.plateau_length
        profile = _LinearProfile(
            (self.x_start, self.x_end, top_end, top_end + run),
            (0.0, rise, rise, 0.0),
            self.direction_rad,
            self.z0,
        )
        object.__setattr__(self, "_profile", profile)

    def height(self, x, y):
        return self._profile.height(x, y)

    def gradient(self, x, y):
        return self._profile.gradient(x, y)


def _raised_cosine_phase(s, width: float):
    """2 pi s / width, clipped to [-pi, pi] where the raised cosine ends."""
    return np.minimum(np.maximum((2.0 * math.pi / width) * s, -math.pi), math.pi)


def _raised_cosine(phase):
    """0.5 (1 + cos(phase)): 1 at the centre, exactly 0 at phase = +-pi and beyond."""
    return 0.5 + 0.5 * np.cos(phase)


def _raised_cosine_slope(phase, width: float):
    """d/ds of the raised cosine, exactly 0 outside |s| < width / 2."""
    return (-math.pi / width) * np.sin(phase) * (np.abs(phase) < math.pi)


@dataclass(frozen=True, init=False)
class Bump(TerrainModel):
    """A smooth raised-cosine bump (§8, Fig. 6 "walking over a bump").

    ``Bump(height, width, center_x, center_y=0.0, y_width=None)``:
    G = height * c(x - center_x; width) * c(y - center_y; y_width) with
    c(s; w) = 0.5 (1 + cos(2 pi s / w)) for |s| < w/2 and 0 outside, so ``height`` (stored as
    ``peak_height``) is the peak and ``width`` the full base width along x. With
    ``y_width=None`` the bump is a ridge that spans all y (a speed bump across the path).
    G is C1: heights and slopes are continuous."""

    peak_height: float
    width: float
    center_x: float
    center_y: float
    y_width: float | None

    def __init__(self, height: float, width: float, center_x: float, center_y: float = 0.0,
                 y_width: float | None = None):
        _require(width > 0, f"bump width must be > 0, got {width}")
        _require(y_width is None or y_width > 0, f"y_width must be > 0, got {y_width}")
        for name, value in (("peak_height", height), ("width", width), ("center_x", center_x),
                            ("center_y", center_y), ("y_width", y_width)):
            object.__setattr__(self, name, value)

    def height(self, x, y):
        cx = _raised_cosine(_raised_cosine_phase(np.subtract(x, self.center_x), self.width))
        if self.y_width is None:
            return self.peak_height * cx + _broadcast_zeros(x, y)
        cy = _raised_cosine(_raised_cosine_phase(np.subtract(y, self.center_y), self.y_width))
        return self.peak_height * cx * cy

    def gradient(self, x, y):
        phase_x = _raised_cosine_phase(np.subtract(x, self.center_x), self.width)
        slope_x = _raised_cosine_slope(phase_x, self.width)
        if self.y_width is None:
            zeros = _broadcast_zeros(x, y)
            return self.peak_height * slope_x + zeros, zeros
        phase_y = _raised_cosine_phase(np.subtract(y, self.center_y), self.y_width)
        slope_y = _raised_cosine_slope(phase_y, self.y_width)
        return (self.peak_height * slope_x * _raised_cosine(phase_y),
                self.peak_height * _raised_cosine(phase_x) * slope_y)


@dataclass(frozen=True)
class Sinusoidal(TerrainModel):
    """Rolling ground G = z0 + amplitude cos(2 pi x / wavelength_x) cos(2 pi y / wavelength_y).

    An infinite wavelength drops that factor (default for y: waves along x only). The origin is
    a crest, so an animal starting there stands on a level tangent plane."""

    amplitude: float
    wavelength_x: float
    wavelength_y: float = math.inf
    z0: float = 0.0

    def __post_init__(self):
        _require(self.wavelength_x > 0, f"wavelength_x must be > 0, got {self.wavelength_x}")
        _require(self.wavelength_y > 0, f"wavelength_y must be > 0, got {self.wavelength_y}")

    def _factors(self, x, y):
        kx = 2.0 * math.pi / self.wavelength_x
        ky = 2.0 * math.pi / self.wavelength_y
        ax, ay = np.multiply(x, kx), np.multiply(y, ky)
        return kx, ky, np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay)

    def height(self, x, y):
        _, _, cos_x, _, cos_y, _ = self._factors(x, y)
        return self.z0 + self.amplitude * cos_x * cos_y

    def gradient(self, x, y):
        kx, ky, cos_x, sin_x, cos_y, sin_y = self._factors(x, y)
        return (-self.amplitude * kx) * sin_x * cos_y, (-self.amplitude * ky) * cos_x * sin_y


@dataclass(frozen=True, eq=False)
class HeightGrid(TerrainModel):
    """Sampled elevation (§6: "G(x, y) with respect to a 2D grid"), bilinearly interpolated.

    ``heights[i, j]`` is G at (x0 + i dx, y0 + j dy): the first axis is x, the second y; at
    least 2 x 2 samples. The gradient is that of the bilinear interpolant, cell by cell.
    Outside the grid the height is clamped to the edge value (the nearest point of the grid's
    rectangle), so the ground continues level there and the gradient component across the
    edge is zero. The stored array is a read-only copy; equality is identity."""

    heights: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float
    _patches: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        h = np.array(self.heights, dtype=float)
        _require(h.ndim == 2 and min(h.shape) >= 2, f"heights must be 2-D, >= 2 x 2: {h.shape}")
        _require(bool(np.all(np.isfinite(h))), "heights must be finite")
        _require(self.dx > 0 and self.dy > 0, f"dx and dy must be > 0, got {self.dx}, {self.dy}")
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)
        # At grid point (i, j), G = a + b tx + c ty + d tx ty for tx, ty in [0, 1): the bilinear
        # patch of cell (i, j). Points on the last row / column reuse the slopes of the cell
        # before them (there tx or ty is 0), so the edges need no special index.
        ip = np.minimum(np.arange(h.shape[0]), h.shape[0] - 2)[:, None]
        jp = np.minimum(np.arange(h.shape[1]), h.shape[1] - 2)[None, :]
        i = np.arange(h.shape[0])[:, None]
        j = np.arange(h.shape[1])[None, :]
        b = h[ip + 1, j] - h[ip, j]
        c = h[i, jp + 1] - h[i, jp]
        d = h[ip + 1, jp + 1] - h[ip + 1, jp] - h[ip, jp + 1] + h[ip, jp]
        object.__setattr__(self, "_patches", np.stack((h, b, c, d), axis=-1).reshape(-1, 4))

    @classmethod
    def from_npy(cls, path: str | Path, x0: float, y0: float, dx: float, dy: float) -> HeightGrid:
        """Load ``heights`` from a ``.npy`` file (no pickles)."""
        return cls(np.load(path, allow_pickle=False), x0, y0, dx, dy)

    def _locate(self, x, y):
        """In-cell fractions (tx, ty) of the queries clamped to the grid, the bilinear patch
        (..., 4) of their cell, and whether x and y lie inside the grid's extent."""
        nx, ny = self.heights.shape
        ux = (np.asarray(x, dtype=float) - self.x0) / self.dx
        uy = (np.asarray(y, dtype=float) - self.y0) / self.dy
        fx = np.minimum(np.maximum(ux, 0.0), nx - 1.0)
        fy = np.minimum(np.maximum(uy, 0.0), ny - 1.0)
        i = fx.astype(np.intp)
        j = fy.astype(np.intp)
        return fx - i, fy - j, self._patches.take(i * ny + j, axis=0), ux == fx, uy == fy

    def height(self, x, y):
        tx, ty, patch, _, _ = self._locate(x, y)
        return patch[..., 0] + tx * (patch[..., 1] + ty * patch[..., 3]) + ty * patch[..., 2]

    def gradient(self, x, y):
        tx, ty, patch, in_x, in_y = self._locate(x, y)
        twist = patch[..., 3]
        return (
            (patch[..., 1] + ty * twist) * (in_x / self.dx),
            (patch[..., 2] + tx * twist) * (in_y / self.dy),
        )


_TRUNCATE = 4.0   # the Gaussian filter's kernel reaches 4 sigma each side


def _sigma_cells(correlation_length: float, dx: float, dy: float) -> tuple[float, float]:
    """The filter sigma, correlation_length / 2, in cells along x and y."""
    return 0.5 * correlation_length / dx, 0.5 * correlation_length / dy


def rough_grid_size(extent, resolution: float, correlation_length: float) -> tuple[int, int, int]:
    """(nx, ny, filter work) of :class:`RandomRough`'s grid over ``extent``: points along x
    and y (spacing at most ``resolution``, at least 2 per axis) and the multiply-adds of its
    Gaussian filter (every point times the kernel taps along x and along y), so that a
    caller can bound time and memory before the grid is made. ``extent`` must be
    increasing and the number of points finite."""
    x_min, x_max, y_min, y_max = extent
    nx = max(2, math.ceil((x_max - x_min) / resolution - 1e-9) + 1)
    ny = max(2, math.ceil((y_max - y_min) / resolution - 1e-9) + 1)
    sx, sy = _sigma_cells(correlation_length, (x_max - x_min) / (nx - 1), (y_max - y_min) / (ny - 1))
    taps = sum(2 * int(min(_TRUNCATE * s + 0.5, 1e18)) + 1 for s in (sx, sy))
    return nx, ny, nx * ny * taps


@dataclass(frozen=True)
class RandomRough(TerrainModel):
    """Seeded random rough ground, stored as a :class:`HeightGrid` (``grid``).

    White noise on a grid over ``extent`` = (x_min, x_max, y_min, y_max) with spacing at most
    ``resolution``, Gaussian-filtered so that the height autocorrelation is about
    std^2 exp(-r^2 / correlation_length^2) (filter sigma = correlation_length / 2), then shifted
    and scaled so the fully rough part has mean 0 and standard deviation ``std`` exactly on the
    grid. If ``flat_region`` = (x_min, x_max, y_min, y_max) is given, G = 0 inside that
    rectangle (level ground to start on), blending to full roughness over one
    correlation_length outside it. Same seed, same terrain. Outside ``extent`` the grid clamps."""

    std: float
    correlation_length: float
    seed: int
    extent: tuple[float, float, float, float] = (-2.0, 20.0, -5.0, 5.0)
    resolution: float = 0.05
    flat_region: tuple[float, float, float, float] | None = None
    grid: HeightGrid = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        _require(self.std >= 0, f"std must be >= 0, got {self.std}")
        _require(self.correlation_length > 0,
                 f"correlation_length must be > 0, got {self.correlation_length}")
        _require(self.resolution > 0, f"resolution must be > 0, got {self.resolution}")
        x_min, x_max, y_min, y_max = self.extent
        _require(x_max > x_min and y_max > y_min,
                 f"extent must be (x_min, x_max, y_min, y_max), got {self.extent}")
        nx, ny, _ = rough_grid_size(self.extent, self.resolution, self.correlation_length)
        dx, dy = (x_max - x_min) / (nx - 1), (y_max - y_min) / (ny - 1)

        from scipy.ndimage import gaussian_filter  # here: importing it costs ~0.3 s CPU

        noise = np.random.default_rng(self.seed).standard_normal((nx, ny))
        smooth = gaussian_filter(noise, _sigma_cells(self.correlation_length, dx, dy), mode="reflect",
                                 truncate=_TRUNCATE)

        roughness = self._roughness_weight(x_min + dx * np.arange(nx), y_min + dy * np.arange(ny))
        fully_rough = roughness == 1.0
        _require(bool(fully_rough.any()), "flat_region and its blend cover the whole extent")
        rough_part = smooth[fully_rough]
        heights = roughness * (smooth - rough_part.mean()) * (self.std / rough_part.std())
        object.__setattr__(self, "grid", HeightGrid(heights, x_min, y_min, dx, dy))

    def _roughness_weight(self, xs, ys) -> np.ndarray:
        """0 inside flat_region, rising smoothly to 1 one correlation length away from it."""
        if self.flat_region is None:
            return np.ones((xs.size, ys.size))
        fx_min, fx_max, fy_min, fy_max = self.flat_region
        gap_x = np.maximum(np.maximum(fx_min - xs, xs - fx_max), 0.0)
        gap_y = np.maximum(np.maximum(fy_min - ys, ys - fy_max), 0.0)
        distance = np.hypot(gap_x[:, None], gap_y[None, :])
        s = np.minimum(distance / self.correlation_length, 1.0)
        return 0.5 - 0.5 * np.cos(math.pi * s)

    def height(self, x, y):
        return self.grid.height(x, y)

    def gradient(self, x, y):
        return self.grid.gradient(x, y)


@dataclass(frozen=True)
class TerrainSum(TerrainModel):
    """The sum of several terrains, e.g. ``Ramp(...) + RandomRough(...)`` (rough ramp)."""

    parts: tuple[TerrainModel, ...]

    def __post_init__(self):
        _require(len(self.parts) > 0, "TerrainSum needs at least one part")

    def height(self, x, y):
        return sum(part.height(x, y) for part in self.parts)

    def gradient(self, x, y):
        gradients = [part.gradient(x, y) for part in self.parts]
        return sum(g[0] for g in gradients), sum(g[1] for g in gradients)


# --------------------------------------------------------------------------------------------
# Friction fields
# --------------------------------------------------------------------------------------------


class FrictionField(ABC):
    """A Coulomb friction coefficient mu(x, y) >= 0 (§6, eq. 8)."""

    @abstractmethod
    def mu(self, x, y) -> np.ndarray:
        """mu at (x, y), of the broadcast shape of x and y."""


@dataclass(frozen=True, init=False)
class UniformFriction(FrictionField):
    """``UniformFriction(mu)``: the same mu (stored as ``value``) everywhere."""

    value: float

    def __init__(self, mu: float):
        _require(mu >= 0, f"mu must be >= 0, got {mu}")
        object.__setattr__(self, "value", mu)

    def mu(self, x, y):
        return _broadcast_zeros(x, y) + self.value


@dataclass(frozen=True)
class Patch(FrictionField):
    """``mu_inside`` on the closed rectangle [x_min, x_max] x [y_min, y_max] (e.g. an ice patch,
    mu = 0.1), ``mu_outside`` elsewhere."""

    mu_inside: float
    mu_outside: float
    x_min: float
    x_max: float
    y_min: float = -math.inf
    y_max: float = math.inf

    def __post_init__(self):
        _require(self.mu_inside >= 0 and self.mu_outside >= 0, "mu must be >= 0")
        _require(self.x_max >= self.x_min and self.y_max >= self.y_min, "patch needs min <= max")

    def mu(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        inside = (x >= self.x_min) & (x <= self.x_max) & (y >= self.y_min) & (y <= self.y_max)
        return np.where(inside, self.mu_inside, self.mu_outside)


# --------------------------------------------------------------------------------------------
# Ground reaction
# --------------------------------------------------------------------------------------------


def ground_reaction(f_leg_W, normal_W, mu) -> tuple[np.ndarray, np.ndarray]:
    """The force the ground actually delivers to the body through each leg (§6, eqs. 8–9).

    Sign convention (docs/design.md §2): ``f_leg_W`` (..., 3) is f_l, the force the force distributor
    wants the ground to exert ON THE BODY through leg l; the leg pushes on the ground with -f_l
    (the paper's f^l). Eq. (9) then says: with f_l = f_n + f_t split along the unit surface
    normal n (``normal_W``, (..., 3) or (3,), normalised here) and its tangent plane, the ground
    delivers f_n unchanged and f_t clipped to the Coulomb cone of eq. (8),
    |f_t| <= mu (f_l . n), keeping its direction.

    The ground can only push: where f_l . n <= 0 the leg would pull on the ground and the ground
    delivers zero force (the paper is silent on this; its eq. (9) would deliver the pull).

    ``mu`` is a scalar or per-leg array. Returns ``(f_ground_W, slipping)``: the delivered force
    on the body, same shape and frame as ``f_leg_W``, and a boolean per leg, true where the
    tangential demand exceeded the cone and was clipped; for a pulling leg (cone of size 0)
    that is any nonzero tangential demand.
    """
    f = np.asarray(f_leg_W, dtype=float)
    n = np.asarray(normal_W, dtype=float)
    n = n / np.sqrt(np.add.reduce(n * n, axis=-1))[..., None]
    f_normal = np.add.reduce(f * n, axis=-1)
    f_tangential = f - f_normal[..., None] * n
    tangential_norm = np.sqrt(np.add.reduce(f_tangential * f_tangential, axis=-1))
    pushing_normal = np.maximum(f_normal, 0.0)
    cone_limit = np.multiply(mu, pushing_normal)
    slipping = tangential_norm > cone_limit
    # 1 inside the cone (x / x), cone / |f_t| outside it; 0 / tiny = 0 when both are zero.
    scale = cone_limit / np.maximum(np.maximum(tangential_norm, cone_limit), _TINY)
    f_ground = pushing_normal[..., None] * n + scale[..., None] * f_tangential
    return f_ground, slipping


def ground_reaction_legs(f_legs, normals, mus) -> tuple[list, list]:
    """:func:`ground_reaction` leg by leg on plain floats: ``f_legs`` and ``normals`` are
    lists of (x, y, z), ``mus`` a list of mu. Returns (delivered forces as lists, slipping
    flags): :func:`ground_reaction_into` with every leg down."""
    n = len(f_legs)
    delivered, slipping = [[0.0, 0.0, 0.0] for _ in range(n)], [False] * n
    if not ground_reaction_into(f_legs, normals, mus, [True] * n, delivered, slipping):
        raise ValueError(f"{n} forces, {len(normals)} normals and {len(mus)} mu: one of each per leg")
    return delivered, slipping


def ground_reaction_into(f_cmd, normal, mu, down, f_out, slip_out) -> bool:
    """Eq. 9 leg by leg, the same arithmetic as :func:`ground_reaction`, for the legs that
    are ``down``; a leg in the air gets no force and does not slip. Writes ``f_out`` (n, 3)
    and ``slip_out`` (n); False (nothing written) unless every argument has n rows. Plain
    indexing only, so it runs on lists in Python and compiled on arrays (kernels.plant, for
    ground.Contact), where numpy's per-call cost would dominate."""
    n = len(f_cmd)
    if len(normal) != n or len(mu) != n or len(down) != n or len(f_out) != n or len(slip_out) != n:
        return False
    for k in range(n):
        gx = gy = gz = 0.0
        slip = False
        if down[k]:
            fx, fy, fz = f_cmd[k][0], f_cmd[k][1], f_cmd[k][2]
            nx, ny, nz = normal[k][0], normal[k][1], normal[k][2]
            inv = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx * inv, ny * inv, nz * inv
            f_normal = fx * nx + fy * ny + fz * nz
            tx, ty, tz = fx - f_normal * nx, fy - f_normal * ny, fz - f_normal * nz
            tangential_norm = math.sqrt(tx * tx + ty * ty + tz * tz)
            pushing = 0.0 if 0.0 > f_normal else f_normal                        # max(f_normal, 0)
            cone = mu[k] * pushing
            largest = cone if cone > tangential_norm else tangential_norm
            scale = cone / (_TINY_FLOAT if _TINY_FLOAT > largest else largest)   # max(|f_t|, cone, tiny)
            gx, gy, gz = pushing * nx + scale * tx, pushing * ny + scale * ty, pushing * nz + scale * tz
            slip = tangential_norm > cone
        f_out[k][0], f_out[k][1], f_out[k][2] = gx, gy, gz
        slip_out[k] = slip
    return True


@dataclass(frozen=True)
class Ground:
    """The ground of §6: a terrain G(x, y) and a friction field mu(x, y)."""

    terrain: TerrainModel
    friction: FrictionField

    def clearance(self, points_W) -> np.ndarray:
        """Vertical height of 3-D points (..., 3) above the terrain, in m."""
        return self.terrain.clearance(points_W)

    def reaction(self, tips_W, f_leg_W) -> tuple[np.ndarray, np.ndarray]:
        """:func:`ground_reaction` for legs whose tips are at ``tips_W`` (..., 3), using the
        terrain normal and mu under each tip (their x, y)."""
        tips = np.asarray(tips_W, dtype=float)
        x, y = tips[..., 0], tips[..., 1]
        return ground_reaction(f_leg_W, self.terrain.normal(x, y), self.friction.mu(x, y))
