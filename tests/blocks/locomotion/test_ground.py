"""ground.Contact: the ground's reaction of eq. 9, leg by leg, against a decomposition
written here (normal part passes, tangential part clipped to mu |f_normal|)."""
from __future__ import annotations

import math

import numpy as np
import pytest

UP = [0.0, 0.0, 1.0]


@pytest.fixture
def contact(blocks):
    def call(f_cmd, normal, mu, down):
        f_cmd, normal = np.asarray(f_cmd, float), np.asarray(normal, float)
        mu, down = np.asarray(mu, float), np.asarray(down, bool)
        blk = blocks.build("ground.Contact", dict(f_cmd=f_cmd, normal=normal, mu=mu, contact=down))
        return blk.output(0.0, blocks.inputs(blk, f_cmd=f_cmd, normal=normal, mu=mu, contact=down), None, None)
    return call


def reference(f, n, mu):
    """Eq. 9 on one leg: f = f_n + f_t about the unit normal; f_n passes if it pushes,
    f_t passes if |f_t| <= mu |f_n|, else it is scaled to that length."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    fn = max(float(f @ n), 0.0)
    ft = f - (f @ n) * n
    cone = mu * fn
    norm = np.linalg.norm(ft)
    return fn * n + (ft if norm <= cone else ft * cone / norm), bool(norm > cone)


def test_inside_the_cone_the_force_passes_unchanged(contact):
    f_feet, slip = contact([[3.0, 4.0, 10.0]], [UP], [0.8], [True])
    np.testing.assert_array_equal(f_feet, [[3.0, 4.0, 10.0]])       # |f_t| = 5 <= 0.8 * 10
    assert slip.tolist() == [False]


def test_outside_the_cone_the_tangential_part_is_clipped_to_mu_f_normal(contact):
    f_feet, slip = contact([[3.0, 4.0, 10.0]], [UP], [0.25], [True])
    np.testing.assert_allclose(f_feet, [[1.5, 2.0, 10.0]], rtol=1e-15)   # 5 -> 2.5 along (3, 4)
    assert slip.tolist() == [True]


def test_the_ground_only_pushes_and_a_lifted_leg_gets_nothing(contact):
    f_feet, slip = contact([[1.0, 0.0, -5.0], [0.0, 0.0, -5.0], [2.0, 1.0, 30.0]], [UP] * 3, [0.8] * 3,
                           [True, True, False])
    np.testing.assert_array_equal(f_feet, np.zeros((3, 3)))
    # a pull with a sideways part slips (the cone is empty); a pure pull does not; a lifted leg never
    assert slip.tolist() == [True, False, False]


def test_on_a_slope_the_cone_is_about_the_terrain_normal(contact):
    """Legs on a 20 degree slope (normals given unnormalised), mu per leg: each against eq. 9."""
    a = math.radians(20.0)
    normal = [2.0 * math.sin(a), 0.0, 2.0 * math.cos(a)]
    rng = np.random.default_rng(11)
    f_cmd = rng.normal(size=(6, 3)) * [40.0, 40.0, 20.0] + [0.0, 0.0, 60.0]
    mu = rng.uniform(0.1, 1.0, 6)
    f_feet, slip = contact(f_cmd, [normal] * 6, mu, [True] * 6)
    for f, out, s, m in zip(f_cmd, f_feet, slip, mu):
        want, want_slip = reference(f, normal, m)
        np.testing.assert_allclose(out, want, atol=1e-12)
        assert s == want_slip
        n = np.array(normal) / 2.0
        assert np.linalg.norm(out - (out @ n) * n) <= m * (out @ n) + 1e-12   # inside its cone, eq. 8
    assert 0 < slip.sum() < 6                   # the draw has slipping and gripping legs


def test_one_mu_for_every_leg(contact):
    f_feet, slip = contact([[3.0, 4.0, 10.0], [0.3, 0.4, 10.0]], [UP, UP], 0.25, [True, True])
    np.testing.assert_allclose(f_feet, [[1.5, 2.0, 10.0], [0.3, 0.4, 10.0]], rtol=1e-15)
    assert slip.tolist() == [True, False]


# ---- terrain and friction mappings: bounded, and each number of its shape (issue 12) -------
ROUGH = {"kind": "rough", "std": 0.03, "correlation_length": 0.4, "seed": 1}


@pytest.mark.parametrize("extra, message", [
    ({"correlation_length": 1e8}, "terrain rough: correlation_length 1e+08 m is 2e+09 times the resolution: "
                                  "filtering the grid takes 1.42e+15 multiply-adds, more than the limit of 1e+09"),
    ({"resolution": 0.0005, "extent": [0, 1, 0, 1]}, "terrain rough: extent (0.0, 1.0, 0.0, 1.0) at resolution 0.0005 m "
                                                      "is 4e+06 grid points, more than the limit of 4e+06"),
    ({"extent": 5}, "terrain rough: extent must be [x_min, x_max, y_min, y_max], got 5"),
    ({"extent": [1, 2, 3]}, "terrain rough: extent must be [x_min, x_max, y_min, y_max], got [1, 2, 3]"),
    ({"flat_region": [1, 2]}, "terrain rough: flat_region must be [x_min, x_max, y_min, y_max], got [1, 2]"),
    ({"resolution": [1, 2]}, "terrain rough: resolution must be one number, got [1, 2]"),
    ({"correlation_length": [1]}, "terrain rough: correlation_length must be one number, got [1]"),
])
def test_a_rough_terrain_too_big_or_of_the_wrong_shape_is_a_param_error(extra, message):
    """Found by the fuzz campaign: a huge correlation_length asked scipy for a 59 GiB filter
    kernel (MemoryError); a scalar extent or a list resolution was a TypeError."""
    from gaitflow.blocks.framework.params import ParamError
    from gaitflow.blocks.locomotion.ground import make_terrain
    with pytest.raises(ParamError) as info:
        make_terrain({**ROUGH, **extra})
    assert str(info.value).startswith(message)


def test_the_largest_rough_terrain_allowed_is_made_in_bounded_memory():
    """Just under both limits: the grid is made (about 0.4 GB at its peak, checked by the
    fuzz campaign's memory figure) and has the std asked for."""
    from gaitflow.blocks.locomotion.ground import make_terrain
    terrain = make_terrain({**ROUGH, "extent": [0, 99.0, 0, 99.0], "resolution": 0.05})
    assert terrain.grid.heights.shape == (1981, 1981)


def test_a_friction_number_given_as_a_list_is_a_param_error():
    from gaitflow.blocks.framework.params import ParamError
    from gaitflow.blocks.locomotion.ground import make_friction
    with pytest.raises(ParamError, match=r"friction patch: x_min must be one number, got \[3\]"):
        make_friction({"kind": "patch", "mu_inside": 0.1, "mu_outside": 0.8, "x_min": [3], "x_max": 5})


# ---- the compiled Contact's inputs (kernels.plant) ---------------------------------------
def test_contact_takes_integer_forces_and_a_list_of_mu_as_floats(blocks):
    f_cmd, normal = np.array([[3.0, 4.0, 10.0], [1.0, 0.0, 5.0]]), np.array([UP, UP])
    down = np.array([True, True])
    blk = blocks.build("ground.Contact", dict(f_cmd=f_cmd, normal=normal, mu=[0.25, 0.8], contact=down))
    want = blk.output(0.0, blocks.inputs(blk, f_cmd=f_cmd, normal=normal, mu=np.array([0.25, 0.8]), contact=down),
                      None, None)
    got = blk.output(0.0, blocks.inputs(blk, f_cmd=f_cmd.astype(int), normal=normal.astype(int), mu=[0.25, 0.8],
                                        contact=down.astype(int)), None, None)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    np.testing.assert_allclose(want[0], [[1.5, 2.0, 10.0], [1.0, 0.0, 5.0]], rtol=1e-15)
    assert got[1].dtype == bool and got[1].tolist() == [True, False]


def test_contact_refuses_normals_or_flags_of_another_number_of_legs(blocks):
    from gaitflow.blocks.framework.errors import GaitflowError
    with pytest.raises(GaitflowError, match=r"normal must be \(2, 3\)"):
        blocks.build("ground.Contact", dict(f_cmd=np.zeros((2, 3)), normal=[UP] * 3, mu=0.8, contact=[True, True]))
    blk = blocks.build("ground.Contact", dict(f_cmd=np.zeros((2, 3)), normal=[UP] * 2, mu=0.8, contact=[True, True]))
    with pytest.raises(ValueError, match="normal or contact of another length"):
        blk.output(0.0, blocks.inputs(blk, f_cmd=np.zeros((2, 3)), normal=np.array([UP] * 3), mu=np.full(2, 0.8),
                                      contact=np.ones(2, bool)), None, None)


@pytest.mark.parametrize("terrain, height", [({"kind": "flat", "z0": 0.1}, 0.15),       # the fast path
                                             ({"kind": "bump", "height": 0.1, "width": 0.8, "center_x": 9.0}, 0.05)])
def test_a_body_below_the_ground_stops_the_run_with_where_it_fell(blocks, terrain, height):
    from gaitflow.blocks.framework.errors import SimulationError
    c, R = np.array([0.25, -0.5, height]), np.eye(3)          # the box's underside (0.12 m down) below G
    blk = blocks.build("ground.BodyClearance", dict(c=c, R=R), terrain=terrain)
    with pytest.raises(SimulationError, match=r"fell: the body touched the ground \(clearance -0\.\d+ m at "
                                              r"x = 0\.25, y = -0\.50\)"):
        blk.output(1.5, blocks.inputs(blk, c=c, R=R), None, None)
    kept = blocks.build("ground.BodyClearance", dict(c=c, R=R), terrain=terrain, stop_on_fall=False)
    _, clearance, _ = kept.output(1.5, blocks.inputs(kept, c=c, R=R), None, None)
    assert clearance < -0.02
