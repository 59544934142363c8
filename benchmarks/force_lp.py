"""Time the persistent ForceDistributor against a fresh scipy linprog per step (Section 5).

Run: /work/venv/bin/python benchmarks/force_lp.py [--rounds 5] [--steps 300]

For 2, 3 and 4 of a dog's 4 legs in contact, and for both modes, each round generates a
sequence of problems that changes every call the way a simulation does (d_W drifts a
little each step, the contact set changes every few steps, a foot touching down gets the
normal of its new foothold), then solves the same sequence with our persistent model and
with scipy.optimize.linprog(method="highs") built from the *_program_matrices functions.
Prints per-solve median and 95th percentile in microseconds; ratio is the median of
linprog with the matrices built over ours; max rel gap is the largest
|our objective - linprog's| / (1 + |linprog's|) (linprog's default tolerances can leave
it ~1e-6 above the optimum).
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np
from scipy.optimize import linprog

from gaitflow.blocks.physics.force_lp import (ForceDistributor, friction_program_matrices,
                                              paper_program_matrices)

MASS_KG, G = 30.0, 9.81
F_MAX_N = 2.0 * MASS_KG * G
MU = 0.8
WEIGHTS = np.ones(6)
TANGENTIAL_WEIGHT = BALANCE_WEIGHT = 1e-3
# LF, RF, LH, RH feet relative to the c.o.g. (60 % of the weight on the fore legs).
D_STAND_W = np.array([[0.24, 0.1, -0.55], [0.24, -0.1, -0.55],
                      [-0.36, 0.1, -0.55], [-0.36, -0.1, -0.55]])
STEPS_PER_CONTACT = 5
CONTACT_SCHEDULES = {  # legs in swing, cycled every STEPS_PER_CONTACT steps
    4: [[]],
    3: [[0], [3], [1], [2]],  # walk order LF, RH, RF, LH
    2: [[1, 2], [0, 3]],  # trot: diagonals LF+RH, RF+LH alternate
}


def problem_sequence(n_stance, steps, rng):
    """[(F_req, T_req, d_W, contact, normals_W)] for one simulated stretch.

    The request and the foot offsets follow mean-reverting random walks (per step about
    4 N, 1 N m and 1 mm), as controller outputs and kinematics do at a 1 ms step.
    """
    schedule = CONTACT_SCHEDULES[n_stance]
    keep = 0.98
    kick = np.sqrt(1.0 - keep**2)
    wrench_noise = np.zeros(6)
    d_noise_W = np.zeros((4, 3))
    normals_W = np.tile([0.0, 0.0, 1.0], (4, 1))
    contact = np.ones(4, dtype=bool)
    problems = []
    for step in range(steps):
        new_contact = np.ones(4, dtype=bool)
        new_contact[schedule[(step // STEPS_PER_CONTACT) % len(schedule)]] = False
        touchdown = new_contact & ~contact
        normals_W[touchdown] = [0.0, 0.0, 1.0] + rng.normal(0, 0.1, (touchdown.sum(), 3))
        contact = new_contact
        wrench_noise = keep * wrench_noise + kick * rng.normal(0, [20.0] * 3 + [5.0] * 3)
        d_noise_W = keep * d_noise_W + kick * rng.normal(0, 5e-3, (4, 3))
        F_req = np.array([0.0, 0.0, MASS_KG * G]) + wrench_noise[:3]
        problems.append((F_req, wrench_noise[3:].copy(), D_STAND_W + d_noise_W, contact,
                         normals_W.copy()))
    return problems


def linprog_matrices(mode, F_req, T_req, d_W, contact, normals_W):
    if mode == "paper":
        return paper_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, F_MAX_N)
    return friction_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, F_MAX_N, MU,
                                     normals_W, TANGENTIAL_WEIGHT, BALANCE_WEIGHT)


def time_round(distributor, mode, problems):
    """Per-solve seconds: ours, linprog incl. building matrices, linprog alone; max gap."""
    ours, ours_objective = [], []
    gc.collect()
    for F_req, T_req, d_W, contact, normals_W in problems:
        start = time.perf_counter()
        result = distributor.solve(F_req, T_req, d_W, contact, MU, normals_W)
        ours.append(time.perf_counter() - start)
        ours_objective.append(result.objective)
    built, solved, linprog_objective = [], [], []
    gc.collect()
    for F_req, T_req, d_W, contact, normals_W in problems:
        start = time.perf_counter()
        matrices = linprog_matrices(mode, F_req, T_req, d_W, contact, normals_W)
        middle = time.perf_counter()
        solution = linprog(*matrices, method="highs")
        end = time.perf_counter()
        built.append(end - start)
        solved.append(end - middle)
        linprog_objective.append(solution.fun)
    gap = np.max(np.abs(np.subtract(ours_objective, linprog_objective))
                 / (1.0 + np.abs(linprog_objective)))
    return ours, built, solved, gap


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    rng = np.random.default_rng(1995)

    def us(samples):
        return np.median(samples) * 1e6, np.percentile(samples, 95) * 1e6

    print(f"{args.rounds} rounds x {args.steps} solves; microseconds per solve, median / p95")
    print(f"{'mode':9s}{'stance':>7s}{'ours':>17s}{'linprog+build':>19s}{'linprog only':>19s}"
          f"{'ratio':>8s}{'max rel gap':>13s}")
    for mode in ("friction", "paper"):
        for n_stance in (2, 3, 4):
            distributor = ForceDistributor(4, mode, f_max=F_MAX_N, weights=WEIGHTS, mu=MU,
                                           tangential_weight=TANGENTIAL_WEIGHT,
                                           balance_weight=BALANCE_WEIGHT)
            ours, built, solved, gaps = [], [], [], []
            for _ in range(args.rounds):
                o, b, s, gap = time_round(distributor, mode,
                                          problem_sequence(n_stance, args.steps, rng))
                ours += o
                built += b
                solved += s
                gaps.append(gap)
            (om, op), (bm, bp), (sm, sp) = us(ours), us(built), us(solved)
            print(f"{mode:9s}{n_stance:7d}{om:9.1f} /{op:6.1f}{bm:11.1f} /{bp:6.1f}"
                  f"{sm:11.1f} /{sp:6.1f}{bm / om:8.1f}{max(gaps):13.1e}")


if __name__ == "__main__":
    main()
