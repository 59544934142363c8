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
