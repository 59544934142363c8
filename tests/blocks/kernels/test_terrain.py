"""Tests of the ground model kernel (paper §6, eqs. 8–9)."""

import dataclasses
import math

import numpy as np
import pytest

from gaitflow.blocks.kernels.terrain import (
    Bump,
    Flat,
    Ground,
    HeightGrid,
    Patch,
    Ramp,
    RampUpDown,
    RandomRough,
    Sinusoidal,
    TerrainSum,
    UniformFriction,
    ground_reaction,
    ground_reaction_legs,
    rough_grid_size,
)

GRID_HEIGHTS = np.random.default_rng(7).normal(0.0, 0.05, (12, 9))
SMALL_ROUGH = dict(std=0.03, correlation_length=0.4, extent=(-1.0, 6.0, -2.0, 2.0), resolution=0.05)


def _away_from(values, kinks, margin=1e-3):
    return np.all(np.abs(np.subtract.outer(values, np.asarray(kinks))) > margin, axis=-1)


def _grid_kinks(x0, dx, n):
    return x0 + dx * np.arange(n)


TERRAINS = {
    "flat": (Flat(0.3), (), ()),
    "ramp": (Ramp(0.25, 1.0, 3.0), (1.0, 3.0), ()),
    "ramp_up_down": (RampUpDown(-0.2, 0.5, 2.0, 1.0), (0.5, 2.0, 3.0, 4.5), ()),
    "bump_ridge": (Bump(0.1, 0.8, 2.0), (), ()),
    "bump_2d": (Bump(0.1, 0.8, 2.0, center_y=0.2, y_width=0.6), (), ()),
    "sinusoidal": (Sinusoidal(0.05, 1.3, 2.1), (), ()),
    "height_grid": (
        HeightGrid(GRID_HEIGHTS, -0.5, -1.0, 0.4, 0.3),
        _grid_kinks(-0.5, 0.4, 12),
        _grid_kinks(-1.0, 0.3, 9),
    ),
    "random_rough": (
        RandomRough(seed=3, **SMALL_ROUGH),
        _grid_kinks(-1.0, 0.05, 141),
        _grid_kinks(-2.0, 0.05, 81),
    ),
    "sum": (Bump(0.1, 0.8, 2.0) + Sinusoidal(0.05, 1.3, 2.1), (), ()),
}


def _sample_points(kinks_x, kinks_y, n=400):
    """Points over (and beyond) the terrains' features, kept off the kinks of piecewise ones."""
    rng = np.random.default_rng(0)
    x = rng.uniform(-2.0, 7.0, n)
    y = rng.uniform(-3.0, 3.0, n)
    keep = np.ones(n, dtype=bool)
    if len(kinks_x):
        keep &= _away_from(x, kinks_x)
    if len(kinks_y):
        keep &= _away_from(y, kinks_y)
    return x[keep], y[keep]


@pytest.mark.parametrize("name", TERRAINS)
def test_gradient_matches_finite_differences(name):
    terrain, kinks_x, kinks_y = TERRAINS[name]
    x, y = _sample_points(kinks_x, kinks_y)
    assert x.size > 200
    h = 1e-6
    fd_x = (terrain.height(x + h, y) - terrain.height(x - h, y)) / (2 * h)
    fd_y = (terrain.height(x, y + h) - terrain.height(x, y - h)) / (2 * h)
    gx, gy = terrain.gradient(x, y)
    assert gx.shape == gy.shape == x.shape
    np.testing.assert_allclose(gx, fd_x, atol=1e-6)
    np.testing.assert_allclose(gy, fd_y, atol=1e-6)
    if name != "flat":
        assert np.abs(gx).max() + np.abs(gy).max() > 1e-2  # the test exercised a slope


@pytest.mark.parametrize("name", TERRAINS)
def test_normals_are_unit_upward_and_perpendicular_to_tangents(name):
    terrain, kinks_x, kinks_y = TERRAINS[name]
    x, y = _sample_points(kinks_x, kinks_y)
    n = terrain.normal(x, y)
    gx, gy = terrain.gradient(x, y)
    assert n.shape == x.shape + (3,)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, rtol=1e-12)
    assert np.all(n[:, 2] > 0)
    tangent_x = np.stack([np.ones_like(gx), np.zeros_like(gx), gx], axis=-1)
    tangent_y = np.stack([np.zeros_like(gy), np.ones_like(gy), gy], axis=-1)
    np.testing.assert_allclose(np.sum(n * tangent_x, axis=-1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(n * tangent_y, axis=-1), 0.0, atol=1e-12)


@pytest.mark.parametrize("name", TERRAINS)
def test_scalar_and_broadcast_queries(name):
    terrain = TERRAINS[name][0]
    assert np.shape(terrain.height(1.7, 0.1)) == ()
    assert terrain.normal(1.7, 0.1).shape == (3,)
    xs = np.linspace(0.0, 4.0, 5)
    row = terrain.height(xs, 0.1)
    assert row.shape == (5,)
    np.testing.assert_allclose(row, [terrain.height(x, 0.1) for x in xs])
    assert terrain.height(xs[:, None], np.array([0.0, 0.1, 0.2])).shape == (5, 3)
    # the plain-float query the gait controller uses agrees with height()
    ys = [0.1, -0.3, 0.0, 0.25, 0.1]
    heights = terrain.heights_at(xs.tolist(), ys)
    assert isinstance(heights, list) and all(isinstance(h, float) for h in heights)
    np.testing.assert_allclose(heights, terrain.height(xs, np.array(ys)), rtol=0, atol=1e-15)


def test_flat_is_level():
    terrain = Flat(0.3)
    np.testing.assert_array_equal(terrain.height(np.array([0.0, 5.0]), np.array([1.0, -2.0])), 0.3)
    normals = terrain.normal(np.zeros(4), np.zeros(4))
    np.testing.assert_array_equal(normals, np.tile([0.0, 0.0, 1.0], (4, 1)))


def test_ramp_angle_measured_from_heights():
    angle = math.radians(15.0)
    ramp = Ramp(angle, 1.0, 4.0, z0=0.2)
    x = np.array([1.5, 3.5])
    measured = math.atan((ramp.height(x[1], 0.0) - ramp.height(x[0], 0.3)) / (x[1] - x[0]))
    assert measured == pytest.approx(angle, rel=1e-12)
    assert ramp.height(0.0, 0.0) == pytest.approx(0.2)  # level before
    top = 0.2 + 3.0 * math.tan(angle)
    np.testing.assert_allclose(ramp.height(np.array([4.0, 6.0, 50.0]), 0.0), top)  # plateau after
    gx, _ = ramp.gradient(np.array([1.0, 4.0]), 0.0)  # at the kinks: the slope on the +x side
    np.testing.assert_allclose(gx, [math.tan(angle), 0.0])
    normal = ramp.normal(2.0, 0.0)
    assert math.acos(normal[2]) == pytest.approx(angle, rel=1e-12)
    assert normal[0] < 0  # the normal leans back, against the rise


def test_ramp_direction_rotates_the_rise():
    angle = 0.2
    ramp = Ramp(angle, 1.0, 3.0, direction_rad=math.pi / 2)  # rises along +y
    assert ramp.height(10.0, 0.0) == 0.0
    assert ramp.height(-4.0, 2.0) == pytest.approx(math.tan(angle))
    gx, gy = ramp.gradient(0.0, 2.0)
    assert gx == pytest.approx(0.0, abs=1e-15)
    assert gy == pytest.approx(math.tan(angle))


def test_ramp_up_down_climbs_and_returns():
    angle = math.radians(10.0)
    terrain = RampUpDown(angle, 1.0, 3.0, plateau_length=2.0)
    top = 2.0 * math.tan(angle)
    x = np.array([0.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 20.0])
    expected = [0.0, top / 2, top, top, top, top / 2, 0.0, 0.0]
    np.testing.assert_allclose(terrain.height(x, 0.0), expected, atol=1e-15)
    gx, _ = terrain.gradient(np.array([2.0, 4.0, 6.0]), 0.0)
    np.testing.assert_allclose(gx, [math.tan(angle), 0.0, -math.tan(angle)])


def test_bump_peak_and_width():
    bump = Bump(0.12, 0.8, 2.0)
    assert bump.height(2.0, 5.0) == pytest.approx(0.12)
    np.testing.assert_allclose(bump.height(np.array([1.8, 2.2]), 0.0), 0.06)  # half height at +-w/4
    np.testing.assert_array_equal(bump.height(np.array([1.6, 2.4, 0.0, 9.0]), 0.0), 0.0)  # base
    inside = np.linspace(1.61, 2.39, 50)
    assert np.all(bump.height(inside, 0.0) > 0)
    x = np.linspace(0.0, 4.0, 4001)
    assert np.all(np.diff(bump.height(x[x <= 2.0], 0.0)) >= 0)
    edge_slope = bump.gradient(np.array([1.6, 2.4]), 0.0)[0]
    np.testing.assert_allclose(edge_slope, 0.0, atol=1e-12)  # C1 at the base
    np.testing.assert_array_equal(bump.gradient(np.array([1.0, 3.0]), 0.0)[0], 0.0)


def test_bump_with_y_extent():
    bump = Bump(0.1, 0.8, 2.0, center_y=0.5, y_width=0.4)
    assert bump.height(2.0, 0.5) == pytest.approx(0.1)
    np.testing.assert_array_equal(bump.height(2.0, np.array([0.3, 0.7, 2.0])), 0.0)
    assert bump.height(2.0, 0.6) == pytest.approx(0.05)


def test_sinusoidal_amplitude_and_wavelength():
    terrain = Sinusoidal(0.05, 2.0)
    x = np.array([0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(terrain.height(x, 3.0), [0.05, 0.0, -0.05, 0.05], atol=1e-15)
    np.testing.assert_allclose(terrain.gradient(x, 3.0)[1], 0.0)


def test_random_rough_is_seeded_and_has_requested_std():
    a = RandomRough(seed=1, **SMALL_ROUGH)
    b = RandomRough(seed=1, **SMALL_ROUGH)
    c = RandomRough(seed=2, **SMALL_ROUGH)
    rng = np.random.default_rng(5)
    x = rng.uniform(-1.0, 6.0, 20000)
    y = rng.uniform(-2.0, 2.0, 20000)
    np.testing.assert_array_equal(a.height(x, y), b.height(x, y))
    assert a == b and a != c
    assert np.abs(a.height(x, y) - c.height(x, y)).max() > 0.01
    assert a.height(x, y).std() == pytest.approx(0.03, rel=0.1)
    assert a.grid.heights.std() == pytest.approx(0.03, rel=1e-9)


def test_random_rough_correlation_length():
    rough = RandomRough(
        std=0.02, correlation_length=0.5, seed=4, extent=(0.0, 20.0, 0.0, 10.0), resolution=0.05
    )
    h = rough.grid.heights
    lag = 10  # cells = one correlation length
    correlation = np.mean(h[:-lag] * h[lag:]) / np.mean(h * h)
    assert correlation == pytest.approx(math.exp(-1.0), abs=0.08)


def test_random_rough_flat_start_region():
    rough = RandomRough(seed=1, flat_region=(-1.0, 1.0, -0.5, 0.5), **SMALL_ROUGH)
    x, y = np.meshgrid(np.linspace(-1.0, 1.0, 21), np.linspace(-0.5, 0.5, 11))
    np.testing.assert_array_equal(rough.height(x, y), 0.0)
    np.testing.assert_array_equal(rough.normal(0.0, 0.0), [0.0, 0.0, 1.0])
    far = rough.grid.heights[60:]  # x >= 2 m (row 60 at 0.05 m from x = -1 m): fully rough
    assert far.std() == pytest.approx(0.03, rel=0.1)


def test_height_grid_from_npy_interpolates_bilinearly(tmp_path):
    heights = np.arange(20.0).reshape(5, 4) ** 1.5
    path = tmp_path / "ground.npy"
    np.save(path, heights)
    grid = HeightGrid.from_npy(path, x0=1.0, y0=-2.0, dx=0.5, dy=0.25)
    xi, yj = np.meshgrid(1.0 + 0.5 * np.arange(5), -2.0 + 0.25 * np.arange(4), indexing="ij")
    np.testing.assert_allclose(grid.height(xi, yj), heights, rtol=1e-14)
    centres = grid.height(xi[:-1, :-1] + 0.25, yj[:-1, :-1] + 0.125)
    corner_mean = (heights[:-1, :-1] + heights[1:, :-1] + heights[:-1, 1:] + heights[1:, 1:]) / 4
    np.testing.assert_allclose(centres, corner_mean, rtol=1e-14)
    edge_midpoints = grid.height(xi[:-1, :] + 0.25, yj[:-1, :])
    np.testing.assert_allclose(edge_midpoints, (heights[:-1, :] + heights[1:, :]) / 2, rtol=1e-14)


def test_height_grid_clamps_outside_its_extent():
    grid = HeightGrid(GRID_HEIGHTS, -0.5, -1.0, 0.4, 0.3)
    x_max, y_max = -0.5 + 0.4 * 11, -1.0 + 0.3 * 8
    corners = grid.height(-10.0, np.array([-1.0, y_max]))
    np.testing.assert_allclose(corners, GRID_HEIGHTS[0, [0, -1]])
    np.testing.assert_allclose(grid.height(x_max + 3.0, y_max + 3.0), GRID_HEIGHTS[-1, -1])
    y = -1.0 + 0.3 * 2.5
    assert grid.height(x_max + 1.0, y) == pytest.approx(grid.height(x_max, y))
    gx, gy = grid.gradient(x_max + 1.0, y)
    assert gx == 0.0
    assert gy == pytest.approx((GRID_HEIGHTS[-1, 3] - GRID_HEIGHTS[-1, 2]) / 0.3)


def test_height_grid_far_edge_slope_is_the_last_cells():
    grid = HeightGrid(np.array([[0.0, 0.0], [1.0, 3.0]]), 0.0, 0.0, 1.0, 1.0)
    gx, gy = grid.gradient(1.0, 0.5)  # on the far x edge: slope from the inside
    assert gx == pytest.approx(2.0)
    assert gy == pytest.approx(2.0)


def test_terrains_are_immutable():
    heights = GRID_HEIGHTS.copy()
    grid = HeightGrid(heights, 0.0, 0.0, 0.1, 0.1)
    heights[0, 0] = 99.0  # the grid keeps its own copy
    assert grid.height(0.0, 0.0) == GRID_HEIGHTS[0, 0]
    with pytest.raises(ValueError):
        grid.heights[0, 0] = 1.0
    for terrain in (Flat(), Ramp(0.1, 0.0, 1.0), Bump(0.1, 1.0, 0.0), grid):
        with pytest.raises(dataclasses.FrozenInstanceError):
            terrain.x0 = 1.0


def test_rough_grid_size_is_the_grid_made_and_its_filter_taps():
    """The size a caller can bound before the grid is made (issue 12: a huge
    correlation_length once meant a 59 GiB kernel): the grid's own shape, and per axis the
    support of the filter's response to one impulse, 4 sigma each side."""
    nx, ny, work = rough_grid_size(SMALL_ROUGH["extent"], SMALL_ROUGH["resolution"], SMALL_ROUGH["correlation_length"])
    assert (nx, ny) == RandomRough(seed=0, **SMALL_ROUGH).grid.heights.shape == (141, 81)
    from scipy.ndimage import gaussian_filter
    impulse = np.zeros((101, 101))
    impulse[50, 50] = 1.0
    sigma = 0.5 * SMALL_ROUGH["correlation_length"] / 0.05
    response = gaussian_filter(impulse, sigma, mode="constant")
    taps = int(np.count_nonzero(response[:, 50])) + int(np.count_nonzero(response[50, :]))
    assert taps == 2 * (2 * 16 + 1)
    assert work == nx * ny * taps


def test_a_resolution_coarser_than_the_extent_gives_two_points_per_axis():
    rough = RandomRough(std=0.03, correlation_length=0.4, seed=0, extent=(0.0, 1.0, 0.0, 1.0), resolution=1e300)
    assert rough.grid.heights.shape == (2, 2)
    assert rough_grid_size((0.0, 1.0, 0.0, 1.0), 1e300, 0.4)[:2] == (2, 2)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Ramp(0.1, 2.0, 1.0),
        lambda: Ramp(math.pi / 2, 0.0, 1.0),
        lambda: Bump(0.1, 0.0, 1.0),
        lambda: Sinusoidal(0.1, -1.0),
        lambda: HeightGrid(np.zeros((1, 5)), 0.0, 0.0, 0.1, 0.1),
        lambda: HeightGrid(np.zeros((3, 3)), 0.0, 0.0, 0.0, 0.1),
        lambda: RandomRough(0.01, 0.0, 0),
        lambda: UniformFriction(-0.1),
        lambda: Patch(0.1, 0.8, 2.0, 1.0),
    ],
)
def test_bad_parameters_are_rejected(make):
    with pytest.raises(ValueError):
        make()


def test_terrain_sum_adds_heights():
    ramp, bump = Ramp(0.1, 0.0, 5.0), Bump(0.1, 1.0, 2.0)
    total = ramp + bump
    assert isinstance(total, TerrainSum)
    x = np.linspace(-1.0, 6.0, 30)
    np.testing.assert_allclose(total.height(x, 0.0), ramp.height(x, 0.0) + bump.height(x, 0.0))


def test_clearance_is_height_above_ground():
    terrain = Sinusoidal(0.05, 2.0)
    points = np.array([[0.0, 0.0, 0.15], [1.0, 0.3, -0.05], [0.5, 1.0, 0.0]])
    np.testing.assert_allclose(terrain.clearance(points), [0.1, 0.0, 0.0], atol=1e-15)
    assert Ground(Flat(0.2), UniformFriction(0.5)).clearance([3.0, 1.0, 0.5]) == pytest.approx(0.3)


def test_friction_fields():
    ice = Patch(0.1, 0.8, x_min=2.0, x_max=3.0, y_min=-1.0, y_max=1.0)
    x = np.array([2.5, 2.0, 3.0, 1.9, 3.1, 2.5, 2.5])
    y = np.array([0.0, 1.0, -1.0, 0.0, 0.0, 1.1, -1.1])
    np.testing.assert_array_equal(ice.mu(x, y), [0.1, 0.1, 0.1, 0.8, 0.8, 0.8, 0.8])
    strip = Patch(0.1, 0.8, x_min=2.0, x_max=3.0)  # spans all y by default
    assert strip.mu(2.5, 100.0) == 0.1
    np.testing.assert_array_equal(UniformFriction(0.6).mu(x, 0.0), np.full(7, 0.6))


# ---- ground reaction, eq. (9) -------------------------------------------------------------

FLAT_NORMAL = np.array([0.0, 0.0, 1.0])
SLOPE_NORMAL = Ramp(math.radians(20.0), 0.0, 5.0).normal(1.0, 0.0)


def _split(f, n):
    normal_part = np.sum(f * n, axis=-1)[..., None] * n
    return normal_part, f - normal_part


@pytest.mark.parametrize("n", [FLAT_NORMAL, SLOPE_NORMAL], ids=["flat", "slope"])
def test_force_inside_the_cone_passes_unchanged(n):
    mu = 0.6
    tangent = np.cross(n, [0.0, 1.0, 0.0])
    f = 100.0 * n + 0.5 * mu * 100.0 * tangent / np.linalg.norm(tangent)
    delivered, slipping = ground_reaction(f[None], n[None], mu)
    np.testing.assert_allclose(delivered[0], f, rtol=1e-12, atol=1e-12)
    assert not slipping[0]


@pytest.mark.parametrize("n", [FLAT_NORMAL, SLOPE_NORMAL], ids=["flat", "slope"])
def test_force_outside_the_cone_is_clipped_to_its_surface(n):
    mu = 0.3
    f = np.array([[60.0, 25.0, 80.0], [-40.0, 10.0, 50.0]])
    normal_in, tangential_in = _split(f, n)
    delivered, slipping = ground_reaction(f, n, mu)
    normal_out, tangential_out = _split(delivered, n)
    assert np.all(slipping)
    np.testing.assert_allclose(normal_out, normal_in, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(tangential_out, axis=-1), mu * np.linalg.norm(normal_in, axis=-1), rtol=1e-12
    )
    unit_in = tangential_in / np.linalg.norm(tangential_in, axis=-1, keepdims=True)
    unit_out = tangential_out / np.linalg.norm(tangential_out, axis=-1, keepdims=True)
    np.testing.assert_allclose(unit_out, unit_in, atol=1e-12)


def test_pulling_leg_gets_no_force():
    f = np.array([[10.0, 0.0, -50.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0]])
    delivered, slipping = ground_reaction(f, FLAT_NORMAL, 0.8)
    np.testing.assert_array_equal(delivered, 0.0)
    np.testing.assert_array_equal(slipping, [True, False, False])  # a pure pull has nothing to slip
    pull_on_slope = -30.0 * SLOPE_NORMAL + np.array([0.0, 5.0, 0.0])
    np.testing.assert_array_equal(ground_reaction(pull_on_slope, SLOPE_NORMAL, 0.8)[0], 0.0)


def test_ground_reaction_is_per_leg():
    f = np.array([[20.0, 0.0, 100.0], [20.0, 0.0, 100.0], [0.0, 0.0, -10.0], [5.0, 5.0, 100.0]])
    normals = np.array([FLAT_NORMAL, FLAT_NORMAL, FLAT_NORMAL, 3.0 * FLAT_NORMAL])  # normalised
    delivered, slipping = ground_reaction(f, normals, np.array([0.5, 0.1, 0.5, 0.5]))
    np.testing.assert_array_equal(slipping, [False, True, False, False])
    expected = [[20.0, 0.0, 100.0], [10.0, 0.0, 100.0], [0.0, 0.0, 0.0], f[3]]
    np.testing.assert_allclose(delivered, expected)


def test_ground_reaction_on_plain_floats_is_the_array_form():
    rng = np.random.default_rng(9)
    f = rng.normal(0.0, 50.0, (200, 3)) + [0.0, 0.0, 30.0]
    f[:20] = [[0.0, 0.0, 0.0]] * 20                        # nothing asked
    f[20:40, :2] = 0.0                                     # straight down the normal on flat ground
    normals = rng.normal(0.0, 0.3, (200, 3)) + [0.0, 0.0, 1.0]
    normals[20:40] = [0.0, 0.0, 2.0]
    mu = rng.uniform(0.0, 1.2, 200)
    delivered, slipping = ground_reaction(f, normals, mu)
    legs, slips = ground_reaction_legs(f.tolist(), normals.tolist(), mu.tolist())
    np.testing.assert_allclose(legs, delivered, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(slips, slipping)
    assert 20 < slipping.sum() < 180  # both branches are exercised


def test_ground_uses_terrain_normal_and_friction_under_each_tip():
    ground = Ground(Ramp(math.radians(20.0), 0.0, 10.0), Patch(0.05, 0.9, 4.0, 6.0))
    tips = np.array([[1.0, 0.0, 0.0], [5.0, 0.0, 0.0]])
    tips[:, 2] = ground.terrain.height(tips[:, 0], tips[:, 1])
    f = np.tile([0.0, 0.0, 100.0], (2, 1))  # straight up: on a slope it has a tangential part
    delivered, slipping = ground.reaction(tips, f)
    np.testing.assert_array_equal(slipping, [False, True])  # tan(20 deg) = 0.36 < 0.9, > 0.05
    np.testing.assert_allclose(delivered[0], f[0], atol=1e-12)
    expected, _ = ground_reaction(f[1], SLOPE_NORMAL, 0.05)
    np.testing.assert_allclose(delivered[1], expected, atol=1e-12)
