"""The force distributor against scipy.optimize.linprog on recorded problems (paper Section 5).

data/recorded_force_problems.npz holds consecutive calls of the dog's distributor in
dog_trot (2 legs down), dog_walk (3) and dog_stand (4), contact changes included, saved
by ``benchmarks/force_lp.py --save``. They are solved in order, as in a simulation (so the
warm-started paths run), and each optimum is compared with a fresh linprog at tight
tolerances on the program as written (force_program.*_program_matrices), to 1e-9
relative. The variants make the request unmatchable: too large for the force limits
(saturated legs), pulling the body down (a foot can only push), on ice (mu 0.05).
"""
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from gaitflow.blocks.kernels.force_distributor import ForceLP
from gaitflow.blocks.kernels.force_program import (
    friction_program_matrices,
    kernel_program_matrices,
    paper_program_matrices,
)

RECORDED = np.load(Path(__file__).parent / "data" / "recorded_force_problems.npz")
DIAGRAMS = ("dog_trot", "dog_walk", "dog_stand")
F_MAX = 2.0 * 30.0 * 9.81
WEIGHTS = np.ones(6)
TANGENTIAL_WEIGHT = BALANCE_WEIGHT = 1e-3
TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
VARIANTS = {  # (request scale, added force, mu scale), every 4th call
    "saturated": (8.0, np.zeros(3), 1.0),
    "pulled down": (1.0, np.array([0.0, 0.0, -900.0]), 1.0),
    "on ice": (1.0, np.array([120.0, -60.0, 0.0]), 0.0625),
}


def problems(diagram, variant=None):
    fields = [RECORDED[f"{diagram}_{field}"] for field in
              ("F_req", "T_req", "d_W", "contact", "normals_W", "mu")]
    calls = list(zip(*fields))
    if variant is None:
        return calls
    scale, added, mu_scale = VARIANTS[variant]
    return [(F * scale + added, T * scale, d, c, n, mu * mu_scale)
            for F, T, d, c, n, mu in calls[::4]]


def reference(mode, F_req, T_req, d_W, contact, normals, mu, f_max=F_MAX):
    if mode == "paper":
        matrices = paper_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, f_max)
    else:
        matrices = friction_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, f_max, mu,
                                             normals, TANGENTIAL_WEIGHT, BALANCE_WEIGHT)
    result = linprog(*matrices, method="highs", options=TIGHT)
    assert result.status == 0
    return result.fun


def make(mode, f_max=F_MAX):
    return ForceLP(4, mode, f_max=f_max, weights=WEIGHTS, tangential_weight=TANGENTIAL_WEIGHT,
                   balance_weight=BALANCE_WEIGHT)


def test_the_recorded_problems_cover_every_stance_size_and_contact_changes():
    for diagram, n_stance in zip(DIAGRAMS, (2, 3, 4)):
        contact = RECORDED[f"{diagram}_contact"]
        assert np.all(contact.sum(axis=1) == n_stance)
        if n_stance < 4:
            assert np.any(contact[1:] != contact[:-1]), diagram


@pytest.mark.parametrize("mode", ["friction", "paper"])
@pytest.mark.parametrize("variant", [None, *VARIANTS])
def test_recorded_optima_equal_linprog_to_1e_9(mode, variant):
    distributor = make(mode)
    worst, unmatched = 0.0, 0
    for diagram in DIAGRAMS:
        distributor.reset()
        for F_req, T_req, d_W, contact, normals, mu in problems(diagram, variant):
            result = distributor.solve(F_req, T_req, d_W, contact, mu, normals)
            optimum = reference(mode, F_req, T_req, d_W, contact, normals, mu)
            assert result.status == "optimal"
            worst = max(worst, abs(result.objective - optimum) / (1.0 + abs(optimum)))
            assert np.all(result.forces[~contact] == 0.0)
            unmatched += result.residual > 1.0
        # the compiled solver answered every one of them, HiGHS none
        assert distributor.highs_runs == 0, (diagram, distributor.highs_runs)
    assert worst <= 1e-9, worst
    if variant is not None and not (variant == "on ice" and mode == "paper"):
        assert unmatched >= 30, unmatched   # the variants do reach the limits
    if variant is None:
        assert distributor.basis_reuses > 100   # of 160 dog_stand calls


def test_the_kernel_form_is_the_same_program():
    """The eliminated friction form and the paper form the solver works on have the
    optimum of the program as written."""
    for diagram in DIAGRAMS:
        for F_req, T_req, d_W, contact, normals, mu in problems(diagram, "saturated")[::4]:
            for mode in ("friction", "paper"):
                kernel = linprog(*kernel_program_matrices(
                    mode, F_req, T_req, d_W, contact, WEIGHTS, F_MAX, mu, normals,
                    TANGENTIAL_WEIGHT, BALANCE_WEIGHT), method="highs", options=TIGHT)
                optimum = reference(mode, F_req, T_req, d_W, contact, normals, mu)
                assert abs(kernel.fun - optimum) <= 1e-9 * (1.0 + abs(optimum))


def test_a_zero_force_limit_gives_zero_forces_and_the_whole_request_as_residual():
    F_req, T_req, d_W, contact, normals, mu = problems("dog_walk")[0]
    for mode in ("friction", "paper"):
        result = make(mode, f_max=0.0).solve(F_req, T_req, d_W, contact, mu, normals)
        assert result.status == "optimal"
        np.testing.assert_array_equal(result.forces, 0.0)
        assert result.residual == pytest.approx(WEIGHTS @ np.abs(np.r_[F_req, T_req]), rel=1e-12)
