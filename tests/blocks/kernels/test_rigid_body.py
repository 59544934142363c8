"""Tests of the rigid-body kernel (paper Sections 3-4; docs/design.md §2)."""

import math

import numpy as np
import pytest

from gaitflow.blocks.kernels import rigid_body as rb

# ------------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------------

def rk4(f, x0, h, n_steps):
    """Plain fixed-step RK4; returns the final state (no normalisation anywhere)."""
    x = np.array(x0, dtype=float)
    for _ in range(n_steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


MASS = 30.0
ZERO3 = np.zeros(3)
NO_GRAVITY = (0.0, 0.0, 0.0)

# Asymmetric body: principal moments 1, 2, 3 in axes rotated away from the body axes, so the inertia
# tensor has off-diagonal terms. Initial omega close to the intermediate principal axis (unstable).
_Q0 = rot_z(0.4) @ rot_y(-0.3) @ rot_x(0.7)
I_ASYM = _Q0 @ np.diag([1.0, 2.0, 3.0]) @ _Q0.T
OMEGA_ASYM = _Q0 @ np.array([0.01, 2.0, 0.01])
I_SYM = np.diag([0.5, 0.5, 0.8])          # axisymmetric (symmetric top)
OMEGA_SYM = np.array([0.7, -0.4, 2.0])


def free_flight(inertia, omega0, h, t_end=10.0):
    body = rb.RigidBodyDynamics(MASS, inertia, gravity=NO_GRAVITY)
    x0 = rb.make_state(c=(0.1, -0.2, 0.5), q=rb.rpy_to_quat(0.2, -0.1, 0.3), v=(0.3, -0.1, 0.2),
                       omega_B=omega0)
    x1 = rk4(lambda x: body.derivative(x, ZERO3, ZERO3), x0, h, int(round(t_end / h)))
    return x0, x1


def invariants(x, inertia):
    return (rb.linear_momentum(x, MASS), rb.angular_momentum_world(x, inertia),
            rb.rotational_kinetic_energy(x, inertia))


def relative_drifts(x0, x1, inertia):
    p0, L0, E0 = invariants(x0, inertia)
    p1, L1, E1 = invariants(x1, inertia)
    return (np.linalg.norm(p1 - p0) / np.linalg.norm(p0),
            np.linalg.norm(L1 - L0) / np.linalg.norm(L0),
            abs(E1 - E0) / E0)


# ------------------------------------------------------------------------------------------------
# free body: conservation
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("inertia, omega0", [(I_SYM, OMEGA_SYM), (I_ASYM, OMEGA_ASYM)],
                         ids=["symmetric", "asymmetric-tumbling"])
def test_free_body_conserves_momenta_and_energy(inertia, omega0):
    x0, x1 = free_flight(inertia, omega0, h=1e-3)
    dp, dL, dE = relative_drifts(x0, x1, inertia)
    assert dp < 1e-14
    assert dL < 1e-8, dL
    assert dE < 1e-8, dE
    assert abs(np.linalg.norm(x1[rb.IDX_Q]) - 1.0) < 1e-9
    # linear motion is uniform
    np.testing.assert_allclose(x1[rb.IDX_C], x0[rb.IDX_C] + 10.0 * x0[rb.IDX_V], rtol=0, atol=1e-12)


def test_asymmetric_body_really_tumbles():
    """The intermediate-axis rotation is unstable: omega must move far from its start in 10 s,
    otherwise the conservation test above would be trivial."""
    body = rb.RigidBodyDynamics(MASS, I_ASYM, gravity=NO_GRAVITY)
    x = rb.make_state(omega_B=OMEGA_ASYM)
    e2 = _Q0[:, 1]
    min_proj = 1.0
    h = 2e-3
    for _ in range(5):
        x = rk4(lambda s: body.derivative(s, ZERO3, ZERO3), x, h, 1000)
        w = x[rb.IDX_W]
        min_proj = min(min_proj, float(w @ e2) / np.linalg.norm(OMEGA_ASYM))
    assert min_proj < 0.0  # the body has flipped over (omega along the intermediate axis reversed)


def test_free_body_error_scales_as_h4():
    """RK4 is fourth order on this derivative (consistent frames): halving h shrinks the angular
    momentum drift and the global state error ~16x (energy drift shrinks at least that fast; here it
    is ~h^5)."""
    _, x_a = free_flight(I_ASYM, OMEGA_ASYM, h=16e-3)
    x0, x_b = free_flight(I_ASYM, OMEGA_ASYM, h=8e-3)
    _, x_ref = free_flight(I_ASYM, OMEGA_ASYM, h=2e-3)
    _, dLa, dEa = relative_drifts(x0, x_a, I_ASYM)
    _, dLb, dEb = relative_drifts(x0, x_b, I_ASYM)
    assert 13.0 < dLa / dLb < 19.0, dLa / dLb
    assert dEa / dEb > 13.0, dEa / dEb
    ea = np.linalg.norm(x_a - x_ref)
    eb = np.linalg.norm(x_b - x_ref)
    assert 13.0 < ea / eb < 19.0, ea / eb


def test_spherical_body_spins_uniformly():
    body = rb.RigidBodyDynamics(MASS, np.eye(3) * 0.6, gravity=NO_GRAVITY)
    w = np.array([0.0, 0.0, 1.0])
    x0 = rb.make_state(omega_B=w)
    x1 = rk4(lambda s: body.derivative(s, ZERO3, ZERO3), x0, 1e-3, 2000)
    np.testing.assert_allclose(x1[rb.IDX_W], w, atol=1e-14)
    roll, pitch, yaw = rb.quat_to_rpy(x1[rb.IDX_Q])
    assert abs(yaw - 2.0) < 1e-10 and abs(roll) < 1e-12 and abs(pitch) < 1e-12


# ------------------------------------------------------------------------------------------------
# forced motion, frames
# ------------------------------------------------------------------------------------------------

def test_constant_force_gives_parabola():
    g = np.array([0.0, 0.0, -9.81])
    F = np.array([12.0, -6.0, 150.0])
    body = rb.RigidBodyDynamics(MASS, I_ASYM, gravity=g)
    c0, v0 = np.array([0.5, 1.0, 0.6]), np.array([1.0, 0.0, 0.5])
    x0 = rb.make_state(c=c0, q=rb.rpy_to_quat(0.1, 0.2, 0.3), v=v0, omega_B=(0.3, 0.1, -0.2))
    a = F / MASS + g
    h, n = 1e-3, 2000
    x1 = rk4(lambda s: body.derivative(s, F, ZERO3), x0, h, n)
    t = h * n
    np.testing.assert_allclose(x1[rb.IDX_C], c0 + v0 * t + 0.5 * a * t * t, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(x1[rb.IDX_V], v0 + a * t, rtol=1e-13, atol=1e-12)


def test_constant_torque_about_principal_axis():
    """A world z torque on a level body with diagonal inertia: yaw(t) = 0.5 (T/I_zz) t^2."""
    I = np.diag([0.4, 1.8, 2.0])
    body = rb.RigidBodyDynamics(MASS, I)
    T = np.array([0.0, 0.0, 0.5])
    x1 = rk4(lambda s: body.derivative(s, ZERO3, T), rb.make_state(), 1e-3, 1500)
    t = 1.5
    np.testing.assert_allclose(x1[rb.IDX_W], [0.0, 0.0, 0.5 / 2.0 * t], atol=1e-13)
    assert abs(rb.quat_to_rpy(x1[rb.IDX_Q])[2] - 0.5 * (0.5 / 2.0) * t * t) < 1e-10


def test_derivative_matches_numpy_reference():
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.normal(size=4) * rng.uniform(0.5, 1.5)  # deliberately non-unit
        x = np.concatenate([rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=3)])
        F, T = rng.normal(size=3) * 50.0, rng.normal(size=3) * 5.0
        g = rng.normal(size=3)
        d = rb.state_derivative(x, F, T, MASS, I_ASYM, gravity=g)
        R = rb.quat_to_rotmat(q / np.linalg.norm(q))
        w = x[10:13]
        np.testing.assert_allclose(d[0:3], x[7:10], rtol=1e-15)
        np.testing.assert_allclose(d[3:7], 0.5 * rb.quat_multiply(q, np.r_[0.0, w]), atol=1e-14)
        np.testing.assert_allclose(d[7:10], F / MASS + g, atol=1e-13)
        wdot = np.linalg.solve(I_ASYM, R.T @ T - np.cross(w, I_ASYM @ w))
        np.testing.assert_allclose(d[10:13], wdot, rtol=1e-10, atol=1e-12)
        # the class and the function agree, and `out` works
        body = rb.RigidBodyDynamics(MASS, I_ASYM, gravity=g)
        out = np.empty(13)
        assert body.derivative(x, F, T, out=out) is out
        np.testing.assert_allclose(out, d, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(body.derivative_list(x, F, T), d, rtol=1e-12, atol=1e-13)


def test_omega_is_body_frame():
    """R_dot R^T = [omega_W]x with omega_W = R omega_B (checked on the quaternion derivative)."""
    q = rb.rpy_to_quat(0.3, -0.5, 1.2)
    wB = np.array([0.4, -1.1, 0.7])
    x = rb.make_state(q=q, omega_B=wB)
    qdot = rb.state_derivative(x, ZERO3, ZERO3, MASS, I_ASYM)[rb.IDX_Q]
    eps = 1e-6
    Rdot = (rb.quat_to_rotmat(q + eps * qdot) - rb.quat_to_rotmat(q - eps * qdot)) / (2 * eps)
    R = rb.quat_to_rotmat(q)
    wW = rb.omega_body_to_world(q, wB)
    np.testing.assert_allclose(wW, R @ wB)
    np.testing.assert_allclose(Rdot @ R.T, skew(wW), atol=1e-8)
    np.testing.assert_allclose(rb.omega_world_to_body(q, wW), wB, atol=1e-14)


def test_torque_input_is_world_frame():
    """Body rolled +90 deg about x (body y now points up): a world z torque acts about body +y."""
    q = rb.rpy_to_quat(math.pi / 2, 0.0, 0.0)
    I = np.diag([0.5, 2.0, 2.5])
    d = rb.state_derivative(rb.make_state(q=q), ZERO3, (0.0, 0.0, 1.0), MASS, I)
    np.testing.assert_allclose(d[rb.IDX_W], [0.0, 1.0 / 2.0, 0.0], atol=1e-15)


def test_wrench_from_feet_convention():
    c = np.array([0.0, 0.0, 0.5])
    feet = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]])
    f = np.tile([0.0, 0.0, MASS * 9.81 / 4], (4, 1))
    F, T = rb.wrench_from_feet(f, feet, c)
    np.testing.assert_allclose(F, [0, 0, MASS * 9.81], atol=1e-12)
    np.testing.assert_allclose(T, 0.0, atol=1e-12)
    # one front foot pushing up: T = d x f, nose-up pitch is a negative torque about +y (y to the left)
    F, T = rb.wrench_from_feet([[0.0, 0.0, 100.0]], [[0.3, 0.0, 0.0]], c)
    np.testing.assert_allclose(T, [0.0, -30.0, 0.0], atol=1e-12)
    # matches the numpy cross product for random data
    rng = np.random.default_rng(2)
    fs, ps, cc = rng.normal(size=(4, 3)), rng.normal(size=(4, 3)), rng.normal(size=3)
    F, T = rb.wrench_from_feet(fs, ps, cc)
    np.testing.assert_allclose(F, fs.sum(0), atol=1e-14)
    np.testing.assert_allclose(T, np.cross(ps - cc, fs).sum(0), atol=1e-13)
    F, T = rb.wrench_from_feet(np.zeros((0, 3)), np.zeros((0, 3)), cc)
    assert F.shape == T.shape == (3,) and not F.any() and not T.any()
    with pytest.raises(ValueError):
        rb.wrench_from_feet(fs, ps[:3], cc)


def test_normalize_quaternion_in_state():
    x = rb.make_state(q=rb.rpy_to_quat(0.1, 0.2, 0.3), v=(1, 2, 3))
    y = x.copy()
    y[3:7] *= 1.01
    z = rb.normalize_quaternion_in_state(y)
    assert z is not y and abs(np.linalg.norm(y[3:7]) - 1.01) < 1e-14
    np.testing.assert_allclose(z, x, atol=1e-15)
    assert rb.normalize_quaternion_in_state(y, inplace=True) is y
    np.testing.assert_allclose(y, x, atol=1e-15)
    y[3:7] = 0.0
    with pytest.raises(ValueError):
        rb.normalize_quaternion_in_state(y)


def test_rigid_body_validates_parameters():
    with pytest.raises(ValueError):
        rb.RigidBodyDynamics(-1.0, np.eye(3))
    with pytest.raises(ValueError):
        rb.RigidBodyDynamics(1.0, [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]])   # not symmetric
    with pytest.raises(ValueError):
        rb.RigidBodyDynamics(1.0, np.diag([1.0, -1.0, 1.0]))           # not positive definite
    with pytest.raises(ValueError):
        rb.RigidBodyDynamics(1.0, np.diag([1.0, 1.0, 3.0]))            # violates triangle inequality
    with pytest.raises(ValueError):
        rb.RigidBodyDynamics(1.0, np.eye(2))


# ------------------------------------------------------------------------------------------------
# rotations
# ------------------------------------------------------------------------------------------------

def _random_rpy(rng, n):
    return np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-1.5, 1.5, n),
                            rng.uniform(-math.pi, math.pi, n)])


def test_rpy_conventions_and_round_trips():
    rng = np.random.default_rng(3)
    for r, p, y in _random_rpy(rng, 200):
        R = rb.rpy_to_rotmat(r, p, y)
        np.testing.assert_allclose(R, rot_z(y) @ rot_y(p) @ rot_x(r), atol=1e-15)
        q = rb.rpy_to_quat(r, p, y)
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
        np.testing.assert_allclose(rb.quat_to_rotmat(q), R, atol=1e-15)
        np.testing.assert_allclose(rb.rotmat_to_rpy(R), (r, p, y), atol=1e-12)
        np.testing.assert_allclose(rb.quat_to_rpy(q), (r, p, y), atol=1e-12)
        q2 = rb.rotmat_to_quat(R)
        assert abs(abs(q2 @ q) - 1.0) < 1e-13      # same rotation (up to sign)
        assert q2[0] >= 0.0


def test_rpy_to_rotmat_takes_arrays_of_angles():
    """A recorded rpy (k, 3) gives (k, 3, 3), each the matrix of its row; scalars broadcast."""
    rpy = _random_rpy(np.random.default_rng(8), 30)
    R = rb.rpy_to_rotmat(*rpy.T)
    assert R.shape == (30, 3, 3)
    for k, (r, p, y) in enumerate(rpy):
        np.testing.assert_allclose(R[k], rot_z(y) @ rot_y(p) @ rot_x(r), atol=1e-15)
    np.testing.assert_allclose(rb.rpy_to_rotmat(0.0, 0.0, rpy[:, 2]), [rot_z(y) for y in rpy[:, 2]], atol=1e-15)
    assert rb.rpy_to_rotmat(*rpy.reshape(5, 6, 3).T).shape == (6, 5, 3, 3)


def test_rpy_edge_cases():
    # yaw = pi stays pi (not -pi)
    assert rb.rotmat_to_rpy(rb.rpy_to_rotmat(0.0, 0.0, math.pi))[2] == pytest.approx(math.pi, abs=1e-12)
    # gimbal lock: the read-out must reproduce the rotation, with roll set to 0
    for p in (math.pi / 2, -math.pi / 2):
        R = rb.rpy_to_rotmat(0.4, p, -0.9)
        r2, p2, y2 = rb.rotmat_to_rpy(R)
        assert r2 == 0.0 and p2 == pytest.approx(p)
        np.testing.assert_allclose(rb.rpy_to_rotmat(r2, p2, y2), R, atol=1e-12)
    # rotmat_to_quat branches (trace <= 0)
    for R in (rot_x(math.pi), rot_y(math.pi), rot_z(math.pi), rot_x(3.0) @ rot_y(2.5)):
        np.testing.assert_allclose(rb.quat_to_rotmat(rb.rotmat_to_quat(R)), R, atol=1e-14)


def test_quaternion_algebra():
    rng = np.random.default_rng(4)
    for _ in range(50):
        p = rb.quat_normalize(rng.normal(size=4))
        q = rb.quat_normalize(rng.normal(size=4))
        np.testing.assert_allclose(rb.quat_to_rotmat(rb.quat_multiply(p, q)),
                                   rb.quat_to_rotmat(p) @ rb.quat_to_rotmat(q), atol=1e-14)
        np.testing.assert_allclose(rb.quat_multiply(q, rb.quat_conjugate(q)), [1, 0, 0, 0], atol=1e-15)
        R = rb.quat_to_rotmat(2.0 * q)                 # non-unit q still gives a rotation
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    with pytest.raises(ValueError):
        rb.quat_normalize([0, 0, 0, 0])


def test_wrap_angle():
    pi = math.pi
    assert rb.wrap_angle(pi) == pi
    assert rb.wrap_angle(-pi) == pi
    assert rb.wrap_angle(3 * pi) == pytest.approx(pi)
    assert rb.wrap_angle(-3 * pi) == pytest.approx(pi)
    assert rb.wrap_angle(0.0) == 0.0
    assert rb.wrap_angle(0) == 0.0
    assert rb.wrap_angle(2 * pi) == pytest.approx(0.0, abs=1e-15)
    assert rb.wrap_angle(pi + 0.1) == pytest.approx(-pi + 0.1)
    assert rb.wrap_angle(-pi - 0.1) == pytest.approx(pi - 0.1)
    assert rb.wrap_angle(-1e-300) == -1e-300
    assert rb.wrap_angle(np.nextafter(-pi, 0.0)) > -pi
    # one ulp above pi: the modulo rounds to 2 pi, the result must still be in (-pi, pi]
    above = float(np.nextafter(pi, 4.0))
    assert -pi < rb.wrap_angle(above) <= pi
    assert -pi < float(rb.wrap_angle(np.array([above]))[0]) <= pi
    a = np.random.default_rng(5).uniform(-50, 50, 10000)
    w = rb.wrap_angle(a)
    assert np.all(w > -pi) and np.all(w <= pi)
    k = (a - w) / (2 * pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-12)
    np.testing.assert_array_equal(rb.wrap_angle(np.array([pi, -pi, 0.0])), [pi, pi, 0.0])
    np.testing.assert_allclose([rb.wrap_angle(float(v)) for v in a[:100]], w[:100], atol=0)


def test_wrap_angle_is_the_one_convention():
    """The blocks that had their own wrap gave -pi for pi (the [-pi, pi) convention): the
    bearing of a target straight behind, a yaw command half a turn round. Every wrap is
    now (-pi, pi], also for numpy scalars of any kind (a Python float comes back)."""
    from gaitflow.blocks.locomotion import metrics, planning, vision
    pi = math.pi
    for mod in (metrics, planning, vision):
        assert not hasattr(mod, "_wrap") and mod.wrap_angle is rb.wrap_angle
    for a in (np.float32(-pi), np.float64(-pi), np.int64(-3), np.float32(3 * pi)):
        w = rb.wrap_angle(a)
        assert type(w) is float and -pi < w <= pi
    assert rb.wrap_angle(np.float64(-pi)) == pi and rb.wrap_angle(np.int64(-3)) == -3.0
    assert rb.wrap_angle(np.float32(2 * pi)) == pytest.approx(0.0, abs=1e-6)


# ------------------------------------------------------------------------------------------------
# Euler-rate kinematics
# ------------------------------------------------------------------------------------------------

def test_euler_rate_maps():
    rng = np.random.default_rng(6)
    for rpy in _random_rpy(rng, 30):
        rpy_dot = rng.normal(size=3)
        rpy_ddot = rng.normal(size=3)
        wB = rb.euler_rates_to_omega_body(rpy, rpy_dot)
        np.testing.assert_allclose(rb.omega_body_to_euler_rates(rpy, wB), rpy_dot, atol=1e-11)
        # omega_B from finite differences of R(theta(t)):  R^T R_dot = [omega_B]x
        eps = 1e-6
        Rp = rb.rpy_to_rotmat(*(rpy + eps * rpy_dot))
        Rm = rb.rpy_to_rotmat(*(rpy - eps * rpy_dot))
        W = rb.rpy_to_rotmat(*rpy).T @ (Rp - Rm) / (2 * eps)
        np.testing.assert_allclose(wB, [W[2, 1], W[0, 2], W[1, 0]], atol=1e-8)
        # omega_dot_B against the finite difference of omega_B along theta(t)
        def wB_at(t):
            th = rpy + rpy_dot * t + 0.5 * rpy_ddot * t * t
            return rb.euler_rates_to_omega_body(th, rpy_dot + rpy_ddot * t)
        fd = (wB_at(eps) - wB_at(-eps)) / (2 * eps)
        np.testing.assert_allclose(rb.euler_accel_to_omega_dot_body(rpy, rpy_dot, rpy_ddot), fd,
                                   atol=1e-7)


# ------------------------------------------------------------------------------------------------
# speed
# ------------------------------------------------------------------------------------------------


