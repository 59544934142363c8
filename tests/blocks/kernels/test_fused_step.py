"""The body's compiled RK4 step (blocks/kernels/fused_step.py): bit for bit the
integrator's step (solvers.integrators.RK4 with the compiled derivative as f), at the
run's step and at other lengths (an event's partial step), and right against motions
known in closed form (free fall, a torque-free spin about a principal axis)."""
from __future__ import annotations

import math

import numpy as np

from gaitflow.blocks.kernels import fused_step, plant
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.solvers.integrators import RK4

I_ASYM = np.array([[0.8, 0.05, 0.02], [0.05, 1.2, -0.03], [0.02, -0.03, 1.9]])


def _kernel_step(x, wrench, k, h, k1):
    out = np.empty(13)
    fused_step.body_rk4(x, wrench, k, h, k1, out)
    return out


def _integrator_step(integ, x, wrench, k, h, k1):
    def f(t, y):
        dx = np.empty(13)
        plant.body_derivative(y, wrench, k, dx)
        return dx
    return integ.step(f, 0.0, x, h, k1)


def test_the_step_is_the_integrators_step_to_the_bit():
    rng = np.random.default_rng(7)
    body = rb.RigidBodyDynamics(30.0, I_ASYM, gravity=[0.0, 0.0, -9.81])
    integ = RK4()
    for trial in range(300):
        q = rng.normal(size=4) * rng.uniform(0.5, 1.5)          # non-unit, as a stage's may be
        x = np.concatenate([rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=3) * 3.0])
        wrench = np.concatenate([rng.normal(size=6) * 100.0, rng.normal(size=6) * 5.0])
        k1 = np.empty(13)
        plant.body_derivative(x, wrench, body.constants, k1)
        # the run's step (the integrator's weights as arrays) and others (as floats)
        for h in (0.005, 0.005, float(rng.uniform(1e-6, 0.005)), 0.02):
            got = _kernel_step(x, wrench, body.constants, h, k1)
            want = _integrator_step(integ, x, wrench, body.constants, h, k1)
            assert got.tobytes() == want.tobytes(), (trial, h, got - want)


def test_free_fall_is_the_parabola():
    """No force, no spin: c + v h + g h^2 / 2 and v + g h (RK4 is exact on a quadratic)."""
    body = rb.RigidBodyDynamics(30.0, I_ASYM, gravity=[0.5, 0.0, -9.81])
    x = np.r_[0.1, -0.2, 0.55, 1.0, 0.0, 0.0, 0.0, 1.2, 0.3, 2.0, 0.0, 0.0, 0.0]
    k1 = np.empty(13)
    wrench = np.zeros(12)
    plant.body_derivative(x, wrench, body.constants, k1)
    h, g = 0.005, np.array([0.5, 0.0, -9.81])
    got = _kernel_step(x, wrench, body.constants, h, k1)
    np.testing.assert_allclose(got[0:3], x[0:3] + x[7:10] * h + 0.5 * g * h * h, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[7:10], x[7:10] + g * h, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(got[3:7], x[3:7])
    np.testing.assert_array_equal(got[10:13], 0.0)


def test_a_torque_free_spin_about_a_principal_axis_turns_the_quaternion_at_half_the_rate():
    """omega = w e_z about a principal axis stays constant; q(h) = (cos(w h / 2), 0, 0, sin(w h / 2))
    to RK4's error, (w h / 2)^5 / 120 a step: 4e-11 in the second here (a first-order
    slip in a weight would be ~1e-6)."""
    body = rb.RigidBodyDynamics(30.0, np.diag([0.38, 1.83, 1.76]), gravity=[0.0, 0.0, 0.0])
    w, h = 3.0, 0.005
    x = np.r_[0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, w]
    for _ in range(200):                                        # one second
        k1 = np.empty(13)
        plant.body_derivative(x, np.zeros(12), body.constants, k1)
        x = _kernel_step(x, np.zeros(12), body.constants, h, k1)
    np.testing.assert_allclose(x[3:7], [math.cos(w / 2), 0.0, 0.0, math.sin(w / 2)], rtol=0, atol=1e-10)
    np.testing.assert_array_equal(x[10:13], [0.0, 0.0, w])
