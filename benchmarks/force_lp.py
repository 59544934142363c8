"""Time the persistent force distributor (kernels.force_distributor.ForceLP) against a fresh scipy linprog per step (Section 5).

Run: python benchmarks/force_lp.py [--rounds 5] [--steps 300]
     [--problems recorded|random|both] [--save PATH.npz]

Two sets of problems, each solved in the same order by our persistent model and by
scipy.optimize.linprog(method="highs") built from the *_program_matrices functions:

* recorded: the programs the dog's force distributor is given in a simulation, recorded
  from dog_trot (2 legs in contact), dog_walk (3) and dog_stand (4, pushed sideways and
  turned), at the diagram's 200 Hz;
* random: a stress set, harsher than a simulation: each foot's d_W random-walks on its
  own (about 1 mm a step), the request random-walks (about 4 N and 1 N m a step), the
  contact set changes every 5 steps and a foot touching down gets a random normal.

Between contact events a simulation's programs change little, and the distributor then
answers most of them from its last basis (re-checked, no pivot); the random set defeats
that much more often. Prints per-solve CPU time (time.process_time, as the machine is
shared), median and 95th percentile in microseconds, each the median over the rounds;
ratio is linprog with the matrices built over ours (medians); reused is the share of
solves answered from the last basis without a pivot; no HiGHS the share answered by
the compiled dual simplex (the rest went to the HiGHS fallback); max rel gap is the
largest |our objective - linprog's| / (1 + |linprog's|), linprog at 1e-10 tolerances.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

import numpy as np
from scipy.optimize import linprog

from gaitflow.blocks.kernels.force_distributor import ForceLP
from gaitflow.blocks.kernels.force_program import friction_program_matrices, paper_program_matrices
from gaitflow.blocks.locomotion import forces
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.solvers.simulate import one_blas_thread, simulate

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


TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
RECORDED_FROM = {2: "dog_trot", 3: "dog_walk", 4: "dog_stand"}


PERIOD_S = 0.005   # the dog diagrams' distributor period
SETTLE_S = 0.5     # the dog getting going: not recorded


def record_calls(diagram_name, steps):
    """[(F_req, T_req, d_W, contact, normals_W, mu)] of the diagram's distributor, every
    call of the ``steps`` after the first SETTLE_S."""
    calls = []

    class Recording(ForceLP):
        def solve(self, F_req, T_req, d_W, contact, mu=None, normals=None, cog=None):
            lever_arms = np.array(d_W, float) - (0.0 if cog is None else np.asarray(cog, float))
            calls.append((np.array(F_req, float), np.array(T_req, float), lever_arms,
                          np.array(contact, bool), np.array(normals, float),
                          np.broadcast_to(np.asarray(mu, float), (len(contact),)).copy()))
            return super().solve(F_req, T_req, d_W, contact, mu, normals, cog)

    kernel, forces.ForceLP = forces.ForceLP, Recording
    try:
        simulate(load_diagram(diagram_name), duration=SETTLE_S + (steps + 1) * PERIOD_S,
                 progress=False)
    finally:
        forces.ForceLP = kernel
    return calls[int(SETTLE_S / PERIOD_S):][:steps]


def recorded_sequence(diagram_name, steps):
    """[(F_req, T_req, d_W, contact, normals_W)] the diagram's distributor is given, with
    the number of legs down that the diagram has most of the time."""
    calls = [call[:5] for call in record_calls(diagram_name, steps)]
    assert all(c[3].sum() == calls[0][3].sum() for c in calls), diagram_name
    return calls


def save_recorded(path, steps):
    """Store ``steps`` consecutive recorded calls per diagram (tests/blocks/kernels uses
    them as its recorded problems): arrays <name>_<field>, fields as :func:`record_calls`."""
    fields = ("F_req", "T_req", "d_W", "contact", "normals_W", "mu")
    arrays = {}
    for name in RECORDED_FROM.values():
        calls = record_calls(name, steps)
        for k, field in enumerate(fields):
            arrays[f"{name}_{field}"] = np.array([call[k] for call in calls])
    np.savez_compressed(path, **arrays)
    print(f"saved {steps} calls of {', '.join(RECORDED_FROM.values())} to {path}")


def linprog_matrices(mode, F_req, T_req, d_W, contact, normals_W):
    if mode == "paper":
        return paper_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, F_MAX_N)
    return friction_program_matrices(F_req, T_req, d_W, contact, WEIGHTS, F_MAX_N, MU,
                                     normals_W, TANGENTIAL_WEIGHT, BALANCE_WEIGHT)


def time_round(distributor, mode, problems):
    """Per-solve CPU seconds: ours, linprog incl. building matrices, linprog alone; the
    largest relative objective gap to linprog at tight tolerances."""
    ours, ours_objective = [], []
    distributor.reset()
    gc.collect()
    clock = time.process_time
    for F_req, T_req, d_W, contact, normals_W in problems:
        start = clock()
        result = distributor.solve(F_req, T_req, d_W, contact, MU, normals_W)
        ours.append(clock() - start)
        ours_objective.append(result.objective)
    built, solved, linprog_objective = [], [], []
    gc.collect()
    for F_req, T_req, d_W, contact, normals_W in problems:
        start = clock()
        matrices = linprog_matrices(mode, F_req, T_req, d_W, contact, normals_W)
        middle = clock()
        solution = linprog(*matrices, method="highs", options=TIGHT)
        end = clock()
        built.append(end - start)
        solved.append(end - middle)
        linprog_objective.append(solution.fun)
    gap = np.max(np.abs(np.subtract(ours_objective, linprog_objective))
                 / (1.0 + np.abs(linprog_objective)))
    return ours, built, solved, gap


def table(title, sequences, rounds):
    """Time both modes on sequences(n_stance, round) -> problems; print one table. Each
    round is one repeat of the whole sequence; the figures are medians over rounds."""
    def us(samples):
        return np.median(samples) * 1e6, np.percentile(samples, 95) * 1e6

    print(f"\n{title}; CPU microseconds per solve, median / p95 (median of {rounds} rounds)")
    print(f"{'mode':9s}{'stance':>7s}{'ours':>15s}{'linprog+build':>19s}{'linprog only':>19s}"
          f"{'ratio':>8s}{'reused':>8s}{'no HiGHS':>10s}{'max rel gap':>13s}")
    for mode in ("friction", "paper"):
        for n_stance in (2, 3, 4):
            distributor = ForceLP(4, mode, f_max=F_MAX_N, weights=WEIGHTS, mu=MU,
                                  tangential_weight=TANGENTIAL_WEIGHT,
                                  balance_weight=BALANCE_WEIGHT)
            rows, gaps, solves, reused, highs_runs = [], [], 0, 0, 0
            for round_ in range(rounds):
                o, b, s, gap = time_round(distributor, mode, sequences(n_stance, round_))
                rows.append((*us(o), *us(b), *us(s)))
                gaps.append(gap)
                solves += len(o)
                reused += distributor.basis_reuses
                highs_runs += distributor.highs_runs
            om, op, bm, bp, sm, sp = np.median(rows, axis=0)
            print(f"{mode:9s}{n_stance:7d}{om:7.1f} /{op:6.1f}{bm:11.1f} /{bp:6.1f}"
                  f"{sm:11.1f} /{sp:6.1f}{bm / om:8.0f}{100 * reused / solves:7.0f}%"
                  f"{100 * (solves - highs_runs) / solves:9.1f}%{max(gaps):13.1e}")


def main():
    with one_blas_thread():
        run()


def run():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--problems", choices=("recorded", "random", "both"), default="both")
    parser.add_argument("--save", metavar="PATH.npz",
                        help="store --steps recorded calls per diagram instead of timing")
    args = parser.parse_args()
    if args.save:
        save_recorded(args.save, args.steps)
        return
    print(f"{args.rounds} rounds x {args.steps} solves, BLAS on one thread as in a simulation; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    if args.problems in ("recorded", "both"):
        recorded = {n: recorded_sequence(name, args.steps) for n, name in RECORDED_FROM.items()}
        table("recorded from simulations (" + ", ".join(
            f"{n} legs: {name}" for n, name in RECORDED_FROM.items()) + ")",
            lambda n, _: recorded[n], args.rounds)
    if args.problems in ("random", "both"):
        rng = np.random.default_rng(1995)
        table("random-walk stress problems",
              lambda n, _: problem_sequence(n, args.steps, rng), args.rounds)


if __name__ == "__main__":
    main()
