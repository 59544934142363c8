"""Tier 1: the body controller block (blocks/locomotion/control.py, paper §4, eq. 2-3):
its output, update and derivative are the control law's (blocks/kernels/controllers.py,
checked against eq. 3 in tests/blocks/kernels/test_controllers.py) on the block's inputs,
with the feed-forwards the block adds (a_d, yaw_rate_d)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.kernels import controllers as ctl
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.blocks.locomotion.control import BodyController

M = 27.0
_Q = rb.rpy_to_rotmat(0.4, -0.2, 0.9)
I_FULL = _Q @ np.diag([0.5, 2.0, 2.2]) @ _Q.T
I_DIAG = np.diag([0.38, 1.83, 1.76])


def block(**params) -> BodyController:
    pset, errors = bind_params(BodyController.params, {"mass": M, **params})
    assert not errors, errors
    return BodyController("controller", pset)


def random_inputs(rng, blk):
    vec = lambda n, s=1.0: rng.uniform(-s, s, n)      # noqa: E731
    return blk.Inputs(v_d=vec(2, 2.0), yaw_d=float(rng.uniform(-3.1, 3.1)), height_d=0.5, c=vec(3) + [0, 0, 0.5],
                      c_dot=vec(3), rpy=vec(3, 0.4) + [0, 0, rng.uniform(-3, 3)], omega=vec(3), ground_height=0.1,
                      roll_d=float(rng.uniform(-0.1, 0.1)), pitch_d=float(rng.uniform(-0.2, 0.2)), a_d=vec(2),
                      yaw_rate_d=float(rng.choice([0.0, rng.uniform(-1, 1)])))


def law_of(u, inertia, frame, z):
    """What the block must give: the law's wrench and z_dot on the same inputs."""
    law = ctl.BodyControlLaw(M, inertia, velocity_frame=frame)
    out = law.compute(v_d_xy=u.v_d, yaw_d=u.yaw_d, height_d=u.height_d, c=u.c, c_dot=u.c_dot, rpy=u.rpy,
                      omega_B=u.omega, ground_height=u.ground_height, z_xy=z, roll_d=u.roll_d, pitch_d=u.pitch_d,
                      rpy_rate_d=(0.0, 0.0, u.yaw_rate_d))
    return out.force_W + M * np.array([u.a_d[0], u.a_d[1], 0.0]), out.torque_W, out.z_dot


@pytest.mark.parametrize("frame", ["world", "heading"])
@pytest.mark.parametrize("inertia", [I_DIAG, I_FULL], ids=["diagonal", "full"])
def test_sampled_block_is_the_law_on_its_inputs(frame, inertia):
    blk = block(inertia=inertia.tolist(), velocity_frame=frame, period=0.005)
    rng = np.random.default_rng(3)
    for _ in range(50):
        u = random_inputs(rng, blk)
        z = rng.uniform(-1, 1, 2)
        s = BlockState({"z": z.copy()}, None, np.random.default_rng(0))
        force, torque = blk.output(0.0, u, None, s)
        want_f, want_t, z_dot = law_of(u, inertia, frame, z)
        np.testing.assert_allclose(force, want_f, rtol=1e-14, atol=1e-12)
        np.testing.assert_allclose(torque, want_t, rtol=1e-14, atol=1e-12)
        np.testing.assert_array_equal(blk.update(0.0, u, None, s)["z"], z + 0.005 * z_dot)   # forward Euler
        np.testing.assert_array_equal(s.d["z"], z)                                            # state left alone


def test_continuous_block_integrates_z():
    blk = block(inertia=I_FULL.tolist(), velocity_frame="heading")
    u = random_inputs(np.random.default_rng(5), blk)
    x = np.array([0.3, -0.7])
    s = BlockState(None, None, np.random.default_rng(0))
    want_f, want_t, z_dot = law_of(u, I_FULL, "heading", x)
    force, torque = blk.output(0.0, u, x, s)
    np.testing.assert_allclose(force, want_f, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(torque, want_t, rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(blk.derivative(0.0, u, x, s), z_dot)


def test_a_diagonal_inertia_gives_the_general_products():
    """The law leaves out the zero products of a diagonal inertia tensor: the same torque,
    to the last bit, as the nine products (x + 0.0 = x)."""
    lean = ctl.BodyControlLaw(M, I_DIAG)
    full = copy.copy(lean)
    full._diagonal = False
    assert lean._diagonal and not ctl.BodyControlLaw(M, I_FULL)._diagonal
    rng = np.random.default_rng(11)
    for _ in range(200):
        args = rng.uniform(-1, 1, 26).tolist()
        assert lean.on_floats(*args) == full.on_floats(*args)


@pytest.mark.parametrize("frame", ["world", "heading"])
def test_update_takes_the_outputs_z_rate_only_on_its_inputs(frame):
    """The update reuses the z rate the output worked out only when it is given the same
    Inputs and z: after an output on other inputs, or with z changed since, it is the
    law's on its own (the forward Euler step of eq. 3's velocity controllers)."""
    blk = block(inertia=I_FULL.tolist(), velocity_frame=frame, period=0.005)
    rng = np.random.default_rng(8)
    for _ in range(20):
        u1, u2 = random_inputs(rng, blk), random_inputs(rng, blk)
        z1, z2 = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        s = BlockState({"z": z1}, blk.make_cache(), np.random.default_rng(0))
        blk.output(0.0, u1, None, s)
        for u, z in ((u1, z1), (u2, z1), (u1, z2)):
            s.d = {"z": z}
            np.testing.assert_array_equal(blk.update(0.0, u, None, s)["z"], z + 0.005 * law_of(u, I_FULL, frame, z)[2])
