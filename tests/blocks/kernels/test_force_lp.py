"""Tests of the force-distribution LP (paper Section 5, eqs. 4-7).

Wrenches are recomputed here with np.cross, and the optimal costs are checked against
scipy.optimize.linprog on the *_program_matrices, whose encoding is itself checked
against the definitions.
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import linprog

from gaitflow.blocks.kernels.force_distributor import ForceLP
from gaitflow.blocks.kernels.force_program import (
    OCTAGON_K,
    friction_program_matrices,
    paper_program_matrices,
    tangent_basis,
)

N_LEGS = 4
WEIGHTS = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 3.0])
F_MAX = 400.0
TANGENTIAL_WEIGHT = BALANCE_WEIGHT = 1e-3
TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
# LF, RF, LH, RH feet about the c.o.g.
D_RECTANGLE_W = np.array([[0.3, 0.1, -0.5], [0.3, -0.1, -0.5],
                          [-0.3, 0.1, -0.5], [-0.3, -0.1, -0.5]])


def wrench(forces, d_W):
    return np.concatenate([forces.sum(axis=0), np.cross(d_W, forces).sum(axis=0)])


def cost_C(forces, d_W, F_req, T_req, weights=WEIGHTS):
    return weights @ np.abs(np.concatenate([F_req, T_req]) - wrench(forces, d_W))


def random_stance(rng, n_stance):
    contact = np.zeros(N_LEGS, dtype=bool)
    contact[rng.choice(N_LEGS, n_stance, replace=False)] = True
    return contact


def random_ground(rng, max_slope=0.4):
    normals = np.column_stack([rng.uniform(-max_slope, max_slope, (N_LEGS, 2)),
                               np.ones(N_LEGS)])
    return normals, rng.uniform(0.2, 1.0, N_LEGS)


def random_d(rng):
    return D_RECTANGLE_W + rng.normal(0, 0.05, (N_LEGS, 3))


def pyramid_forces(rng, contact, normals, mu, f_max=F_MAX):
    """Random forces inside each stance foot's linearised friction cone, the inscribed
    octagon (zero for swing legs)."""
    n_W, t1_W, t2_W = tangent_basis(normals)
    fn = rng.uniform(0, f_max, N_LEGS)
    a = rng.uniform(-1, 1, (N_LEGS, 2))
    facet = np.maximum(np.abs(a[:, 0]) + OCTAGON_K * np.abs(a[:, 1]), OCTAGON_K * np.abs(a[:, 0]) + np.abs(a[:, 1]))
    a /= np.maximum(facet, 1.0)[:, None]
    ft = mu[:, None] * fn[:, None] * a
    forces = n_W * fn[:, None] + t1_W * ft[:, :1] + t2_W * ft[:, 1:]
    return forces * contact[:, None]


def assert_in_pyramid(forces, normals, mu, f_max=F_MAX, tol=1e-6):
    n_W, t1_W, t2_W = tangent_basis(normals)
    fn = (forces * n_W).sum(axis=1)
    assert np.all(fn >= -tol) and np.all(fn <= f_max + tol)
    a1, a2 = (np.abs((forces * t_W).sum(axis=1)) for t_W in (t1_W, t2_W))
    assert np.all(a1 + OCTAGON_K * a2 <= mu * fn + tol) and np.all(OCTAGON_K * a1 + a2 <= mu * fn + tol)
    assert np.all(np.hypot(a1, a2) <= mu * fn + tol)   # inside the Coulomb cone: the ground never clips it


def linprog_optimum(matrices):
    result = linprog(*matrices, method="highs", options=TIGHT)
    assert result.status == 0
    return result.fun


def friction_matrices(F_req, T_req, d_W, contact, normals, mu, f_max=F_MAX):
    return friction_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, f_max, mu,
                                     normals, TANGENTIAL_WEIGHT, BALANCE_WEIGHT)


def make(mode, **kwargs):
    kwargs.setdefault("f_max", F_MAX)
    return ForceLP(N_LEGS, mode, weights=WEIGHTS, tangential_weight=TANGENTIAL_WEIGHT,
                            balance_weight=BALANCE_WEIGHT, **kwargs)


def test_tangent_basis_is_orthonormal_and_follows_the_heading():
    rng = np.random.default_rng(0)
    normals, _ = random_ground(rng, max_slope=2.0)
    n_W, t1_W, t2_W = tangent_basis(normals)
    for a, b in [(n_W, t1_W), (n_W, t2_W), (t1_W, t2_W)]:
        np.testing.assert_allclose((a * b).sum(axis=1), 0, atol=1e-12)
    for v in (n_W, t1_W, t2_W):
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(np.cross(n_W, t1_W), t2_W, atol=1e-12)
    # t1 is the world x axis projected on the ground plane: in the plane of n and x.
    np.testing.assert_allclose((np.cross(n_W, [1.0, 0, 0]) * t1_W).sum(axis=1), 0, atol=1e-12)
    assert np.all(t1_W[:, 0] > 0)
    n_flat, t1_flat, t2_flat = tangent_basis([[0, 0, 2.0]])
    np.testing.assert_allclose(np.vstack([n_flat, t1_flat, t2_flat]), np.eye(3)[[2, 0, 1]])


def test_paper_matrices_encode_eqs_4_to_7():
    rng = np.random.default_rng(1)
    d_W, contact = random_d(rng), np.array([True, False, True, True])
    F_req, T_req = rng.normal(0, 50, 3), rng.normal(0, 10, 3)
    c, A_ub, b_ub, A_eq, b_eq, bounds = paper_program_matrices(F_req, T_req, d_W, contact,
                                                               WEIGHTS, F_MAX)
    assert A_ub is None and b_ub is None
    forces = rng.normal(0, 100, (N_LEGS, 3))
    e_plus, e_minus = rng.uniform(0, 10, 6), rng.uniform(0, 10, 6)
    x = np.concatenate([forces.ravel(), e_plus, e_minus])
    np.testing.assert_allclose(A_eq @ x, wrench(forces, d_W) + e_plus - e_minus, atol=1e-9)
    np.testing.assert_allclose(b_eq, np.concatenate([F_req, T_req]))
    np.testing.assert_allclose(c @ x, WEIGHTS @ (e_plus + e_minus))
    for leg in range(N_LEGS):
        expected = (-F_MAX, F_MAX) if contact[leg] else (0.0, 0.0)
        assert bounds[3 * leg:3 * leg + 3] == [expected] * 3
    assert bounds[3 * N_LEGS:] == [(0.0, None)] * 12


def test_friction_matrices_encode_the_wrench_and_the_pyramid():
    rng = np.random.default_rng(2)
    d_W, contact = random_d(rng), np.array([True, True, False, True])
    normals, mu = random_ground(rng)
    n_W, t1_W, t2_W = tangent_basis(normals)
    forces = pyramid_forces(rng, contact, normals, mu)
    F_req, T_req = wrench(forces, d_W)[:3], wrench(forces, d_W)[3:]
    c, A_ub, b_ub, A_eq, b_eq, bounds = friction_matrices(F_req, T_req, d_W, contact,
                                                          normals, mu)

    def point(forces, z):
        """The program's variables for given leg forces: f, (fn, p1, m1, p2, m2), z, e."""
        fn, a1, a2 = ((forces * v).sum(axis=1) for v in (n_W, t1_W, t2_W))
        local = np.column_stack([fn, np.maximum(a1, 0), np.maximum(-a1, 0),
                                 np.maximum(a2, 0), np.maximum(-a2, 0)])
        return np.concatenate([forces.ravel(), local.ravel(), [z], np.zeros(12)])

    x = point(forces, z=(forces * n_W).sum(axis=1).max())
    np.testing.assert_allclose(A_eq @ x, b_eq, atol=1e-9)  # wrench rows and tie rows
    assert np.all(A_ub @ x <= b_ub + 1e-9)
    lo, hi = np.array([(-np.inf if b[0] is None else b[0], np.inf if b[1] is None else b[1])
                       for b in bounds]).T
    assert np.all((lo <= x) & (x <= hi))
    tangential, z = x[3 * N_LEGS:8 * N_LEGS].reshape(N_LEGS, 5)[:, 1:].sum(), x[8 * N_LEGS]
    np.testing.assert_allclose(c @ x, TANGENTIAL_WEIGHT * tangential + BALANCE_WEIGHT * z)
    # Outside the pyramid of a stance leg: some inequality breaks.
    leg = int(np.flatnonzero(contact)[0])
    outside = forces.copy()
    outside[leg] = n_W[leg] * 100 + t1_W[leg] * (1.01 * mu[leg] * 100)
    assert np.any(A_ub @ point(outside, z=1e4) > b_ub + 1e-9)


@pytest.mark.parametrize("mode", ["paper", "friction"])
@pytest.mark.parametrize("n_stance", [2, 3, 4])
def test_feasible_wrenches_are_matched(mode, n_stance):
    rng = np.random.default_rng(10 + n_stance)
    distributor = make(mode)
    for _ in range(60):
        d_W, contact = random_d(rng), random_stance(rng, n_stance)
        normals, mu = random_ground(rng)
        if mode == "paper":
            admissible = rng.uniform(-F_MAX, F_MAX, (N_LEGS, 3)) * contact[:, None]
        else:
            admissible = pyramid_forces(rng, contact, normals, mu)
        F_req, T_req = wrench(admissible, d_W)[:3], wrench(admissible, d_W)[3:]
        result = distributor.solve(F_req, T_req, d_W, contact, mu, normals)
        assert result.status == "optimal"
        assert result.residual < 1e-6
        np.testing.assert_allclose(wrench(result.forces, d_W), np.concatenate([F_req, T_req]),
                                   atol=1e-6)
        assert np.all(result.forces[~contact] == 0.0)
        if mode == "paper":
            assert np.all(np.abs(result.forces) <= F_MAX + 1e-9)
        else:
            assert_in_pyramid(result.forces, normals, mu)


@pytest.mark.slow
def test_paper_mode_cost_equals_linprog():
    rng = np.random.default_rng(20)
    distributor = make("paper")
    weak = make("paper", f_max=[5.0, 5.0, 20.0])
    unmatched = 0
    for trial in range(150):
        d_W, contact = random_d(rng), random_stance(rng, int(rng.integers(1, 5)))
        scale = [50.0, 300.0, 3000.0][trial % 3]  # the largest cannot be matched
        F_req, T_req = rng.normal(0, scale, 3), rng.normal(0, scale / 5, 3)
        for lp, f_max in [(distributor, F_MAX), (weak, [5.0, 5.0, 20.0])]:
            result = lp.solve(F_req, T_req, d_W, contact)
            optimum = linprog_optimum(paper_program_matrices(F_req, T_req, d_W, contact,
                                                             WEIGHTS, f_max))
            assert result.status == "optimal"
            assert abs(result.residual - optimum) <= 1e-6 * max(1.0, optimum)
            assert abs(result.objective - optimum) <= 1e-6 * max(1.0, optimum)
            # The reported C is that of the returned forces, which obey eq. (7).
            C = cost_C(result.forces, d_W, F_req, T_req)
            assert abs(C - result.residual) <= 1e-6 * max(1.0, C)
            assert np.all(np.abs(result.forces) <= np.asarray(f_max) + 1e-9)
            assert np.all(result.forces[~contact] == 0.0)
            unmatched += optimum > 1.0
    assert unmatched > 100


@pytest.mark.slow
def test_friction_mode_optimum_equals_linprog_and_forces_stay_in_their_pyramids():
    rng = np.random.default_rng(30)
    distributor = make("friction")
    for trial in range(150):
        d_W, contact = random_d(rng), random_stance(rng, int(rng.integers(1, 5)))
        normals, mu = random_ground(rng)
        scale = [50.0, 300.0, 3000.0][trial % 3]
        F_req = rng.normal(0, scale, 3) + [0.0, 0.0, 300.0]
        T_req = rng.normal(0, scale / 5, 3)
        result = distributor.solve(F_req, T_req, d_W, contact, mu, normals)
        optimum = linprog_optimum(friction_matrices(F_req, T_req, d_W, contact, normals, mu))
        assert result.status == "optimal"
        assert abs(result.objective - optimum) <= 1e-6 * max(1.0, optimum)
        C = cost_C(result.forces, d_W, F_req, T_req)
        assert abs(C - result.residual) <= 1e-6 * max(1.0, C)
        assert_in_pyramid(result.forces, normals, mu)
        assert np.all(result.forces[~contact] == 0.0)


def test_standing_dog_puts_its_static_share_on_each_leg():
    mass, g = 30.0, 9.81
    length, half_width, height = 0.6, 0.12, 0.55
    x_front = 0.4 * length  # so that 60 % of the weight is on the fore legs
    d_W = np.array([[x_front, half_width, -height], [x_front, -half_width, -height],
                    [x_front - length, half_width, -height],
                    [x_front - length, -half_width, -height]])
    # Statics with equal left/right split per axle: Fz and Ty give one load per axle.
    axle_load = np.linalg.solve([[2.0, 2.0], [2.0 * x_front, 2.0 * (x_front - length)]],
                                [mass * g, 0.0])
    static_share = np.repeat(axle_load, 2)
    np.testing.assert_allclose(static_share[:2].sum() / (mass * g), 0.6)
    result = ForceLP(N_LEGS, f_max=2 * mass * g).solve(
        [0.0, 0.0, mass * g], [0.0, 0.0, 0.0], d_W, np.ones(N_LEGS, dtype=bool))
    assert result.status == "optimal" and result.residual < 1e-6
    np.testing.assert_allclose(result.forces[:, 2], static_share, rtol=0.01)
    np.testing.assert_allclose(result.forces[:, :2], 0.0, atol=1e-6)


def test_standing_on_four_feet_minimises_the_largest_leg_load():
    """Any stance: the max normal force is the least possible for an exact vertical match."""
    rng = np.random.default_rng(35)
    mass_g = 30.0 * 9.81
    distributor = ForceLP(N_LEGS, f_max=2 * mass_g)
    checked = 0
    for _ in range(60):
        d_W = D_RECTANGLE_W + rng.normal(0, 0.05, (N_LEGS, 3)) * [1, 1, 0]  # level feet
        # min z over (fz, z) >= 0 with fz <= z, sum fz = mg, Tx = sum d_y fz = 0 and
        # Ty = -sum d_x fz = 0
        statics = np.column_stack([np.vstack([np.ones(4), d_W[:, 1], d_W[:, 0]]), np.zeros(3)])
        least = linprog([0, 0, 0, 0, 1], A_ub=np.hstack([np.eye(4), -np.ones((4, 1))]),
                        b_ub=np.zeros(4), A_eq=statics, b_eq=[mass_g, 0, 0], method="highs")
        if least.status != 0:
            continue  # the c.o.g. is outside the support polygon
        result = distributor.solve([0, 0, mass_g], [0, 0, 0], d_W, np.ones(N_LEGS, bool))
        assert result.residual < 1e-6
        assert result.forces[:, 2].max() == pytest.approx(least.fun, rel=1e-7)
        checked += 1
    assert checked > 40


def test_contact_changes_and_warm_starts_give_the_fresh_model_answer():
    rng = np.random.default_rng(40)
    for mode in ("paper", "friction"):
        persistent = make(mode)
        normals, mu = random_ground(rng)
        d_W = random_d(rng)
        for step in range(80):
            if step % 3 == 0:
                contact = random_stance(rng, int(rng.integers(0, 5)))
            if step % 10 == 0:
                normals, mu = random_ground(rng)
            d_W = d_W + rng.normal(0, 2e-3, d_W.shape)
            F_req, T_req = rng.normal(0, 100, 3) + [0, 0, 250], rng.normal(0, 20, 3)
            # Ground data given only when it changes: None keeps the previous values.
            given = (mu, normals) if step % 10 == 0 else (None, None)
            warm = persistent.solve(F_req, T_req, d_W, contact, *given)
            fresh = make(mode).solve(F_req, T_req, d_W, contact, mu, normals)
            assert_same_answer(mode, warm, fresh, contact, normals, mu)


def assert_same_answer(mode, warm, fresh, contact, normals, mu):
    """A persistent distributor's answer is the optimum a fresh model finds."""
    assert warm.status == fresh.status == "optimal"
    assert abs(warm.objective - fresh.objective) <= 1e-7 * max(1.0, fresh.objective)
    assert abs(warm.residual - fresh.residual) <= 1e-6 * max(1.0, fresh.residual)
    assert np.all(warm.forces[~contact] == 0.0)
    if mode == "friction":
        assert_in_pyramid(warm.forces, normals, mu)


def test_a_reused_basis_gives_the_fresh_answer_along_a_smooth_trajectory():
    """Between contact events the last basis is re-checked before HiGHS is called; where
    it still holds, the answer must be the optimum of the new program."""
    rng = np.random.default_rng(45)
    for mode in ("paper", "friction"):
        distributor = make(mode)
        normals, mu = random_ground(rng)
        feet_W = random_d(rng)
        steps = 0
        for contact in (np.ones(N_LEGS, bool), np.array([True, True, False, True]),
                        np.array([True, False, False, True])):
            for k in range(40):
                c = np.array([0.01 * k, 0.001 * k, 0.0])  # the c.o.g. moves, the feet stay
                F_req = np.array([5.0 * math.sin(0.1 * k), 2.0, 280.0 + k])
                T_req = np.array([0.5, -1.0 + 0.05 * k, 0.2])
                warm = distributor.solve(F_req, T_req, feet_W - c, contact, mu, normals)
                fresh = make(mode).solve(F_req, T_req, feet_W - c, contact, mu, normals)
                assert_same_answer(mode, warm, fresh, contact, normals, mu)
                if mode == "friction":
                    np.testing.assert_allclose(warm.forces, fresh.forces, atol=1e-6)
                steps += 1
        assert distributor.basis_reuses > steps // 2, (mode, distributor.basis_reuses)


@pytest.mark.slow
def test_a_basis_that_no_longer_holds_is_not_reused():
    """The c.o.g. jumps by centimetres between calls: the old basis often stays primal
    feasible but stops being optimal (dual infeasible), and must then be re-solved."""
    rng = np.random.default_rng(0)
    reuses = 0
    for mode in ("friction", "paper"):
        for _ in range(12):
            distributor = make(mode)
            normals, mu = random_ground(rng)
            feet_W = random_d(rng)
            contact = rng.random(N_LEGS) < 0.8
            for _ in range(30):
                c = rng.normal(0, 0.05, 3) * [1.0, 1.0, 0.2]
                F_req, T_req = np.array([0, 0, 280.0]) + rng.normal(0, 5, 3), rng.normal(0, 1, 3)
                warm = distributor.solve(F_req, T_req, feet_W - c, contact, mu, normals)
                fresh = make(mode).solve(F_req, T_req, feet_W - c, contact, mu, normals)
                assert_same_answer(mode, warm, fresh, contact, normals, mu)
            reuses += distributor.basis_reuses
    assert reuses > 0


def test_reset_makes_reruns_bit_identical():
    rng = np.random.default_rng(50)
    problems = [(rng.normal(0, 80, 3), rng.normal(0, 15, 3), random_d(rng),
                 random_stance(rng, int(rng.integers(1, 5)))) for _ in range(40)]
    distributor = make("paper")
    first = [distributor.solve(*p).forces for p in problems]
    distributor.reset()
    second = [distributor.solve(*p).forces for p in problems]
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a, b)


BAD_INPUTS = {  # argument, index, value
    "F_nan": ("F_req", 0, np.nan), "T_inf": ("T_req", 2, np.inf),
    "d_nan": ("d_W", (1, 2), np.nan), "mu_negative": ("mu", 0, -0.1),
    "mu_nan": ("mu", 2, np.nan), "normal_zero": ("normals", 1, 0.0),
    "normal_nan": ("normals", (0, 0), np.nan)}


@pytest.mark.parametrize("bad", BAD_INPUTS)
def test_invalid_input_returns_the_last_good_forces(bad):
    rng = np.random.default_rng(60)
    distributor = make("friction")
    contact = np.array([True, True, True, False])
    d_W, (normals, mu) = random_d(rng), random_ground(rng)
    F_req, T_req = np.array([10.0, -5.0, 250.0]), np.array([1.0, 2.0, -0.5])
    good = distributor.solve(F_req, T_req, d_W, contact, mu, normals)
    assert good.status == "optimal"

    args = dict(F_req=F_req.copy(), T_req=T_req.copy(), d_W=d_W.copy(), mu=mu.copy(),
                normals=normals.copy())
    name, index, value = BAD_INPUTS[bad]
    args[name][index] = value
    failed = distributor.solve(contact=contact, **args)
    assert failed.status == "invalid_input"
    np.testing.assert_array_equal(failed.forces, good.forces)
    assert np.isnan(failed.objective)

    # A leg that has lifted since gets no force from the cache.
    lifted = np.array([True, False, True, False])
    failed = distributor.solve(contact=lifted, **args)
    assert failed.status == "invalid_input"
    np.testing.assert_array_equal(failed.forces, good.forces * lifted[:, None])

    # The model was left untouched: the next valid request gets the fresh answer.
    d_next = d_W + 0.01
    after = distributor.solve(F_req, T_req, d_next, lifted, mu, normals)
    fresh = make("friction").solve(F_req, T_req, d_next, lifted, mu, normals)
    assert after.status == "optimal"
    assert abs(after.objective - fresh.objective) <= 1e-7 * max(1.0, fresh.objective)


def test_solver_failure_is_reported_not_raised():
    distributor = make("friction", highs_options={"simplex_iteration_limit": 0})
    F_req, T_req = np.array([20.0, 0.0, 250.0]), np.array([0.0, 3.0, 0.0])
    result = distributor.solve(F_req, T_req, D_RECTANGLE_W, np.ones(N_LEGS, dtype=bool))
    assert result.status == "iteration_limit"
    np.testing.assert_array_equal(result.forces, 0.0)  # no optimal solve yet
    np.testing.assert_allclose(result.residual, WEIGHTS @ np.abs(np.r_[F_req, T_req]))
    assert np.isnan(result.objective)


def test_tiny_force_limit_is_optimal_with_a_large_residual():
    distributor = make("friction", f_max=1e-3)
    normals, mu = random_ground(np.random.default_rng(70))
    result = distributor.solve([0, 0, 300.0], [0, 0, 0], D_RECTANGLE_W,
                               np.ones(N_LEGS, dtype=bool), mu, normals)
    assert result.status == "optimal"
    assert result.residual > 299.0
    assert_in_pyramid(result.forces, normals, mu, f_max=1e-3, tol=1e-9)


@pytest.mark.parametrize("kwargs", [dict(mode="other"), dict(f_max=-1.0), dict(f_max=np.nan),
                                    dict(weights=(1, 1, 1, 1, 1, 0)), dict(mu=-0.5),
                                    dict(tangential_weight=-1.0), dict(f_max=[1.0, 2.0, 3.0]),
                                    dict(highs_options={"no_such_option": 1})])
def test_bad_parameters_are_rejected(kwargs):
    kwargs.setdefault("f_max", F_MAX)
    with pytest.raises(ValueError):
        ForceLP(N_LEGS, **kwargs)


def test_works_beside_an_existing_multithread_scheduler():
    script = (
        "import highspy, numpy as np\n"
        "h = highspy._Highs(); h.setOptionValue('output_flag', False)\n"
        "h.addVars(1, np.array([0.0]), np.array([1.0])); h.run()\n"  # default threads
        "from gaitflow.blocks.kernels.force_distributor import ForceLP\n"
        "r = ForceLP(2, f_max=100.0).solve([0, 0, 10.0], [0, 0, 0],\n"
        "    [[0.1, 0.1, -0.5], [-0.1, -0.1, -0.5]], [True, True])\n"
        "print(r.status, round(r.residual, 9))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["optimal", "0.0"]


def test_ground_given_as_the_same_read_only_arrays_is_taken_once_and_stays_valid():
    """A simulation on flat ground passes the very same read-only mu and normal arrays at
    every step; they are recognised by identity, and a new array is read again."""
    rng = np.random.default_rng(70)
    distributor = make("friction")
    contact = np.ones(N_LEGS, bool)
    normals, mu = random_ground(rng)
    normals.setflags(write=False)
    mu.setflags(write=False)
    d_W = random_d(rng)
    F_req, T_req = np.array([30.0, -10.0, 280.0]), np.array([1.0, -2.0, 0.5])
    for _ in range(3):
        warm = distributor.solve(F_req, T_req, d_W, contact, mu, normals)
        assert_same_answer("friction", warm, make("friction").solve(F_req, T_req, d_W, contact, mu, normals),
                           contact, normals, mu)
    slippery = np.full(N_LEGS, 0.05)
    warm = distributor.solve(F_req, T_req, d_W, contact, slippery, normals)
    assert_same_answer("friction", warm, make("friction").solve(F_req, T_req, d_W, contact, slippery, normals),
                       contact, normals, slippery)


def test_the_private_highs_class_the_distributor_uses_is_still_there():
    """The distributor builds highspy's private ``_Highs`` (the public ``Highs`` adds
    per-run Python callbacks). This fails if highspy renames it, if ``Highs`` stops being
    the same solver, or if a method the distributor calls on it goes."""
    import inspect
    import re

    import highspy

    from gaitflow.blocks.kernels import force_distributor

    assert issubclass(highspy.Highs, highspy._Highs)
    source = inspect.getsource(force_distributor)
    assert "highspy._Highs()" in source
    called = set(re.findall(r"\bhighs\.(\w+)\(", source)) | set(re.findall(r"self\._highs\.(\w+)\(", source))
    called |= {"changeCoeff"}   # bound to a local name before its loop
    assert {"run", "addCols", "addRows", "changeRowsBounds", "getSolution"} <= called
    missing = sorted(name for name in called if not callable(getattr(highspy._Highs, name, None)))
    assert not missing, f"highspy._Highs has no {missing}"


@pytest.mark.parametrize("mode", ["paper", "friction"])
def test_feet_and_cog_give_the_lever_arms_answer_bit_for_bit(mode):
    """solve(..., feet, cog=c) takes d = feet - c in the compiled step: the same numbers
    as numpy's subtraction before the call."""
    rng = np.random.default_rng(80)
    with_cog, lever_arms = make(mode), make(mode)
    normals, mu = random_ground(rng)
    for _ in range(30):
        feet, cog = random_d(rng) + rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)
        contact = random_stance(rng, int(rng.integers(1, 5)))
        F_req, T_req = rng.normal(0, 80, 3) + [0, 0, 250], rng.normal(0, 15, 3)
        a = with_cog.solve(F_req, T_req, feet, contact, mu, normals, cog=cog)
        b = lever_arms.solve(F_req, T_req, feet - cog, contact, mu, normals)
        assert a.status == b.status == "optimal"
        np.testing.assert_array_equal(a.forces, b.forces)
        assert (a.residual, a.objective, a.iterations) == (b.residual, b.objective, b.iterations)


def test_a_run_compiles_one_step_of_its_own_mode_whatever_the_inputs_types():
    """Constructing a distributor compiles nothing; a friction-mode run compiles (or
    loads) the friction step alone, once: lists, read-only, non-contiguous or integer
    inputs are staged into the step's own arrays, never a new signature."""
    script = (
        "import numpy as np\n"
        "from gaitflow.blocks.kernels import force_distributor as fd\n"
        "lp = fd.ForceLP(4, 'friction', f_max=400.0)\n"
        "assert not fd.friction_step.signatures, 'compiled at construction'\n"
        "d = np.array([[0.3, 0.1, -0.5], [0.3, -0.1, -0.5], [-0.3, 0.1, -0.5], [-0.3, -0.1, -0.5]])\n"
        "ro = d.copy(); ro.setflags(write=False)\n"
        "wide = np.zeros((4, 6)); wide[:, ::2] = d\n"
        "calls = [(d, np.ones(4, bool)), (ro, [True, True, False, True]), (wide[:, ::2], np.array([1, 1, 1, 0])),\n"
        "         (d.tolist(), np.ones(4, bool)[::-1])]\n"
        "for feet, contact in calls:\n"
        "    r = lp.solve([0, 0, 250], np.zeros(3), feet, contact, mu=0.8, normals=np.tile([0, 0, 1], (4, 1)),\n"
        "                 cog=np.array([0, 0, 0.01])[::1])\n"
        "    assert r.status == 'optimal', r.status\n"
        "print(len(fd.friction_step.signatures), len(fd.paper_step.signatures))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "0"]
