"""The compiled kernels of the body plant and the ground (blocks/kernels/plant.py): the
same floats as the plain-Python functions they compile, checked against references
written here (numpy Newton-Euler, cross products, the vectorised eq. 9), one compiled
signature whatever arrays they are given."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.kernels import plant
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.blocks.kernels.terrain import ground_reaction, ground_reaction_into

I_ASYM = np.array([[0.8, 0.05, 0.02], [0.05, 1.2, -0.03], [0.02, -0.03, 1.9]])


def _read_only(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def test_the_compiled_derivative_is_the_python_derivative_and_newton_euler():
    """x_dot from the wrench (F, M about the origin, f_e, t_e): bit for bit the Python
    function on lists, and eq. (Newton-Euler) with T = M - c x F + t_e in numpy."""
    rng = np.random.default_rng(3)
    body = rb.RigidBodyDynamics(12.0, I_ASYM, gravity=[0.1, -0.2, -9.81])
    for _ in range(50):
        q = rng.normal(size=4) * rng.uniform(0.5, 1.5)          # deliberately non-unit
        x = np.concatenate([rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=3)])
        wrench = np.concatenate([rng.normal(size=3) * 100.0, rng.normal(size=3) * 10.0,
                                 rng.normal(size=3) * 5.0, rng.normal(size=3)])
        compiled = np.empty(13)
        plant.body_derivative(x, wrench, body.constants, compiled)
        python = [0.0] * 13
        rb.derivative_into(x.tolist(), wrench.tolist(), body.constants.tolist(), python)
        np.testing.assert_array_equal(compiled, python)
        c, w = x[0:3], x[10:13]
        F, M, f_e, t_e = wrench[0:3], wrench[3:6], wrench[6:9], wrench[9:12]
        R = rb.quat_to_rotmat(q / np.linalg.norm(q))
        T = M - np.cross(c, F) + t_e
        np.testing.assert_allclose(compiled[0:3], x[7:10], rtol=0, atol=0)
        np.testing.assert_allclose(compiled[3:7], 0.5 * rb.quat_multiply(q, np.r_[0.0, w]), atol=1e-14)
        np.testing.assert_allclose(compiled[7:10], (F + f_e) / 12.0 + [0.1, -0.2, -9.81], rtol=1e-14, atol=1e-14)
        wdot = np.linalg.solve(I_ASYM, R.T @ T - np.cross(w, I_ASYM @ w))
        np.testing.assert_allclose(compiled[10:13], wdot, rtol=1e-10, atol=1e-12)


def test_the_compiled_feet_wrench_is_the_sum_of_forces_and_moments():
    rng = np.random.default_rng(5)
    f, p, c = rng.normal(size=(6, 3)) * 50.0, rng.normal(size=(6, 3)), rng.normal(size=3)
    out = np.empty(6)
    assert plant.feet_wrench(f, p, c, out)
    np.testing.assert_allclose(out[0:3], f.sum(axis=0), rtol=1e-14)
    np.testing.assert_allclose(out[3:6], np.cross(p - c, f).sum(axis=0), rtol=1e-12, atol=1e-12)
    python = [0.0] * 6
    assert rb.feet_wrench_into(f.tolist(), p.tolist(), c.tolist(), python)
    np.testing.assert_array_equal(out, python)
    untouched = np.full(6, 7.0)
    assert not plant.feet_wrench(f, p[:5], c, untouched)       # a force without a foot: nothing summed
    np.testing.assert_array_equal(untouched, 7.0)


def test_the_compiled_ground_reaction_is_eq9_for_the_legs_down():
    rng = np.random.default_rng(9)
    n = 200
    f = rng.normal(0.0, 50.0, (n, 3)) + [0.0, 0.0, 30.0]
    f[:20] = 0.0                                              # nothing asked
    normal = rng.normal(0.0, 0.3, (n, 3)) + [0.0, 0.0, 1.0]
    mu = rng.uniform(0.0, 1.2, n)
    down = rng.uniform(size=n) < 0.8
    f_out, slip = np.empty((n, 3)), np.empty(n, bool)
    assert plant.ground_reaction_into(f, normal, mu, down, f_out, slip)
    want, want_slip = ground_reaction(f, normal, mu)
    np.testing.assert_allclose(f_out[down], want[down], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(slip[down], want_slip[down])
    np.testing.assert_array_equal(f_out[~down], 0.0)          # a leg in the air: no force, no slip
    assert not slip[~down].any()
    assert 20 < slip.sum() < 150 and (~down).sum() > 10        # every branch is exercised
    py_f, py_slip = [[0.0] * 3 for _ in range(n)], [False] * n
    assert ground_reaction_into(f.tolist(), normal.tolist(), mu.tolist(), down.tolist(), py_f, py_slip)
    np.testing.assert_array_equal(f_out, py_f)
    np.testing.assert_array_equal(slip, py_slip)
    assert not plant.ground_reaction_into(f, normal[:-1], mu, down, f_out, slip)   # a leg without a normal


def test_the_readout_is_the_state_its_rotation_and_roll_pitch_yaw():
    rng = np.random.default_rng(2)
    for _ in range(20):
        x = np.concatenate([rng.normal(size=3), rb.rpy_to_quat(*rng.uniform(-1.5, 1.5, 3)) * 1.01,
                            rng.normal(size=6)])
        out = np.empty((7, 3))
        assert plant.body_readout(x, out)
        R = rb.quat_to_rotmat(x[3:7])
        np.testing.assert_array_equal(out[4:7], R)
        np.testing.assert_allclose(out[2], rb.rotmat_to_rpy(R), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(out[[0, 1, 3]], [x[0:3], x[7:10], x[10:13]])
    locked = np.r_[0.0, 0.0, 0.5, rb.rpy_to_quat(0.3, math.pi / 2, 0.2), np.zeros(6)]
    out = np.full((7, 3), 7.0)
    assert not plant.body_readout(locked, out)                # gimbal lock: rpy left to the caller
    np.testing.assert_array_equal(out[2], 7.0)
    np.testing.assert_allclose(out[4:7], rb.quat_to_rotmat(locked[3:7]), atol=1e-15)


def test_each_kernel_compiles_once_for_read_only_strided_and_writable_arrays():
    rng = np.random.default_rng(1)
    f, p = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    strided = np.asfortranarray(p)                           # another layout
    wide = np.zeros((4, 6))
    wide[:, ::2] = f                                         # a strided view
    for f_in, p_in in ((f, p), (_read_only(f), _read_only(p)), (wide[:, ::2], strided)):
        out = np.empty(6)
        assert plant.feet_wrench(f_in, p_in, np.zeros(3), out)
        want = np.empty(6)
        plant.feet_wrench(f, p, np.zeros(3), want)
        np.testing.assert_array_equal(out, want)
    for kernel in (plant.body_derivative, plant.feet_wrench, plant.ground_reaction_into, plant.body_readout):
        assert len(kernel.signatures) == 1, kernel
    with pytest.raises(TypeError):
        plant.feet_wrench(f.astype(int), p, np.zeros(3), np.empty(6))   # the blocks coerce other dtypes
