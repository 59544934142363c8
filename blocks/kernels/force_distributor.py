"""The force distributor (paper Section 5): the program of :mod:`.force_program` solved by
the compiled warm-started dual simplex of :mod:`.basis_reuse`, with a persistent HiGHS
model as the fallback where that cannot certify its answer."""
from __future__ import annotations

import math
import time
from typing import NamedTuple

import highspy
import numpy as np

from gaitflow.blocks.kernels import basis_reuse
from gaitflow.blocks.kernels.basis_reuse import Basis, dual_simplex
from gaitflow.blocks.kernels.force_program import (
    LOCAL_COLS_PER_LEG,
    MODES,
    N_WRENCH,
    TORQUE_ENTRIES,
    dense_program,
    fill_friction,
    fill_paper,
    force_limit_axes,
    friction_forces,
    ground_entries,
    kernel_shape,
    leg_columns,
    leg_ground_coefficients,
    net_wrench,
    stance_bounds,
)
from gaitflow.blocks.kernels.jit import njit

_OPTIMAL = highspy.HighsModelStatus.kOptimal
_STATUS = {
    highspy.HighsModelStatus.kInfeasible: "infeasible",
    highspy.HighsModelStatus.kUnbounded: "unbounded",
    highspy.HighsModelStatus.kIterationLimit: "iteration_limit",
    highspy.HighsModelStatus.kTimeLimit: "time_limit",
}
# The compiled solver's tolerances (N, and cost per N): tighter than HiGHS's 1e-7, so
# that its optimum is the exact vertex optimum to ~1e-12 relative.
PRIMAL_TOL, DUAL_TOL = 1e-9, 1e-10
MAX_PIVOTS = 200   # far more than a solve takes (a few, ~20 from the slack basis)


class LPResult(NamedTuple):
    """Outcome of one force distribution.

    forces: (n_legs, 3) leg forces f_l, world frame, N (exactly zero for swing legs).
    residual: C of eq. (6) for ``forces`` (the wrench error only, no secondary cost).
    status: "optimal", or why not: "invalid_input", "infeasible", "iteration_limit",
        "time_limit", "unbounded", "failed". When not "optimal", ``forces`` are the last
        optimal forces with the legs now in swing zeroed, and ``residual`` is their C
        for this request.
        With valid parameters both programs are feasible (zero forces are admissible),
        so only invalid input or a solver limit or failure makes a solve non-optimal.
    objective: full LP objective (C plus secondary costs); NaN when not optimal.
    solve_time_s: wall time of the whole call (updates, solve, extraction), s.
    iterations: simplex iterations of this solve.
    """

    forces: np.ndarray
    residual: float
    status: str
    objective: float
    solve_time_s: float
    iterations: int


class ForceLP:
    """The force distributor for ``n_legs`` legs (Section 5), persistent between solves.

    Each :meth:`solve` writes the program for its request into the kernel form
    (:func:`.force_program.fill_paper` / ``fill_friction``) and runs the compiled dual
    simplex of :mod:`.basis_reuse` from the previous solve's basis. Between contact
    events that basis is usually still optimal: the check is then the whole solve
    (``basis_reuses`` counts those, ``iterations`` 0); otherwise a few pivots find the
    new optimum. An answer is returned only with its optimality certificate. Where the
    compiled solver cannot give one (a singular or cycling basis, a rounding-limited
    certificate) the request goes to a persistent HiGHS model of the program as written
    (:func:`.force_program.dense_program`), warm-started by HiGHS's own dual simplex
    (``highs_runs`` counts those).

    Parameters: ``mode`` "friction" or "paper" (module docstring of
    :mod:`.force_program`); ``f_max``, N: per-component limit of eq. (7) in paper mode
    (scalar or per world axis), normal-force limit in friction mode; ``weights``
    c^1..c^6 of eq. (6), > 0; ``tangential_weight`` and ``balance_weight``:
    friction-mode secondary costs per N; ``mu``: friction coefficient until
    :meth:`solve` is given one; ``highs_options``: extra HiGHS options (e.g.
    {"time_limit": 1e-3}); a ``simplex_iteration_limit`` there caps the compiled
    solver's pivots too.

    HiGHS keeps one thread scheduler per process. The distributor asks for a
    one-thread scheduler (a multi-thread one costs ~10 us more per solve of so small a
    program); if another HiGHS user in the process created a scheduler first, it uses
    that one, and a later user asking for several threads must call
    ``highspy.Highs.resetThreadScheduler()`` first.

    The basis and the last optimal forces are a solver cache, not simulation state:
    every optimal answer is optimal for its own inputs. When the optimum is not unique
    (common in paper mode) the vertex returned may depend on the warm-start basis, i.e.
    on earlier calls; call :meth:`reset` at the start of a run for bit-identical reruns.
    """

    def __init__(self, n_legs, mode="friction", *, f_max, weights=(1.0,) * N_WRENCH,
                 tangential_weight=1e-3, balance_weight=1e-3, mu=0.8, highs_options=None):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if int(n_legs) < 1:
            raise ValueError(f"n_legs must be >= 1, got {n_legs!r}")
        weights = np.asarray(weights, dtype=float).reshape(N_WRENCH)
        if not (np.all(np.isfinite(weights)) and np.all(weights > 0)):
            raise ValueError(f"weights must be 6 finite positive numbers, got {weights!r}")
        if mode == "friction" and not (np.ndim(f_max) == 0 and math.isfinite(f_max)
                                       and f_max >= 0):
            raise ValueError(f"friction mode takes a scalar f_max >= 0, got {f_max!r}")
        for name, value in (("tangential_weight", tangential_weight),
                            ("balance_weight", balance_weight), ("mu", mu)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")

        n = self.n_legs = int(n_legs)
        self.mode = mode
        self.weights = weights
        self._friction = mode == "friction"
        self._program_args = (f_max, float(mu), float(tangential_weight), float(balance_weight))
        self._f_max_axes = force_limit_axes(f_max)
        self._highs_options = dict(highs_options or {})
        self._max_pivots = int(self._highs_options.get("simplex_iteration_limit", MAX_PIVOTS))
        self._leg_cols = leg_columns(n, self._friction).astype(np.int32)
        self._stance_lo, self._stance_hi = stance_bounds(mode, f_max)
        self._wrench_rows = np.arange(N_WRENCH, dtype=np.int32)
        self._torque_entries = [[(row, 3 * leg + f_comp) for row, f_comp, _, _ in
                                 TORQUE_ENTRIES] for leg in range(n)]
        self._e_plus = 3 * n + (LOCAL_COLS_PER_LEG * n + 1 if self._friction else 0)
        if self._friction:
            self.ground_entries = ground_entries(n)
        # the request, staged: the compiled kernel gets arrays of one type whatever it is given
        self._required = np.zeros(N_WRENCH)
        self._d_W = np.zeros((n, 3))
        self._contact_in = np.zeros(n, dtype=bool)
        self._mu_in = np.zeros(n)
        self._normals_in = np.zeros((n, 3))
        n_cols, n_rows = kernel_shape(mode, n)
        self._K = np.zeros((n_rows, n_cols + n_rows))
        self._cost, self._lo, self._hi = (np.zeros(n_cols + n_rows) for _ in range(3))
        self._artificial = np.zeros(n_cols + n_rows, dtype=np.int8)
        self._basis = Basis(n_cols, n_rows)
        self._forces = np.zeros((n, 3))
        self._info = np.zeros(2)   # objective, residual
        self._e_plus_kernel = LOCAL_COLS_PER_LEG * n + 1 if self._friction else 3 * n
        self._ground_given = np.zeros(2, dtype=bool)   # mu, normals
        self._mu = np.zeros(n)
        self._normals = np.zeros((n, 3))
        basis = self._basis
        program = (self._K, self._cost, self._lo, self._hi, self._artificial)
        if self._friction:
            self._prepare = _prepare_friction
            self._prepare_args = (self._required, self._d_W, self._contact_in, self._mu_in,
                                  self._normals_in, self._ground_given, self._mu, self._normals,
                                  float(f_max), self.weights, float(tangential_weight),
                                  float(balance_weight), *program)
        else:
            self._prepare = _prepare_paper
            self._prepare_args = (self._required, self._d_W, self._contact_in, self._f_max_axes,
                                  self.weights, *program)
        self._simplex_args = (*program, basis.basic, basis.status, basis.x, basis.d,
                              basis.inverse, basis.work, basis.scratch, self._max_pivots,
                              PRIMAL_TOL, DUAL_TOL)
        self._result_args = (self._friction, basis.x, self._normals, self._contact_in,
                             self._forces, self._cost, self.weights, self._e_plus_kernel,
                             n_cols, self._info)
        self.reset()

    def reset(self):
        """Back to the state as constructed: slack basis, no cached forces, flat ground.

        Two distributors fed the same calls from construction or from reset() give
        bit-identical results.
        """
        n = self.n_legs
        f_max, mu, tangential_weight, balance_weight = self._program_args
        self._mu[:] = mu
        self._normals[:] = [0.0, 0.0, 1.0]
        self._mu_object = self._normals_object = None  # the ground arrays last given
        self._basis.reset()
        self._last_good_forces = np.zeros((n, 3))
        self._highs = _build_highs(*dense_program(
            self.mode, np.zeros(3), np.zeros(3), np.zeros((n, 3)), np.zeros(n, bool), self.weights,
            f_max, self._mu, self._normals, tangential_weight, balance_weight), self._highs_options)
        self.basis_reuses = 0  # solves answered by the last basis, no pivot, no HiGHS
        self.highs_runs = 0    # solves handed to HiGHS

    def solve(self, F_req, T_req, d_W, contact, mu=None, normals=None) -> LPResult:
        """Distribute F_req (N) and T_req (N m, about the c.o.g.) to the legs in contact.

        d_W: (n_legs, 3) c.o.g.-to-foot vectors, world frame, m. contact: (n_legs,) bool.
        Friction mode only: mu, the friction coefficient per foot (scalar or (n_legs,)),
        and normals, (n_legs, 3) ground normals at the feet (any length); None keeps
        the previous values (initially the constructor's mu and +z).
        Never raises for bad numbers: non-finite input, a zero normal or a negative mu
        returns status "invalid_input" and leaves the model untouched.
        """
        start = time.perf_counter()
        required = self._required
        try:
            required[:3] = F_req
            required[3:] = T_req
        except ValueError:
            raise ValueError("F_req and T_req must have 3 components each") from None
        _stage(self._d_W, d_W)
        _stage(self._contact_in, contact)
        given = self._ground_given
        if self._friction:
            # The same read-only arrays as last time (a simulation on flat ground) are
            # not read again: they cannot have changed.
            given[0] = mu is not None and not (mu is self._mu_object and _read_only(mu))
            given[1] = normals is not None and not (normals is self._normals_object
                                                    and _read_only(normals))
            if given[0]:
                _stage(self._mu_in, mu)
            if given[1]:
                _stage(self._normals_in, normals)
            valid = _prepare_friction(*self._prepare_args)
            if valid:
                if mu is not None:
                    self._mu_object = mu
                if normals is not None:
                    self._normals_object = normals
        else:
            valid = _prepare_paper(*self._prepare_args)
        if not valid:
            return self._fallback("invalid_input", required, self._d_W, self._contact_in.copy(), 0,
                                  start)
        code, pivots = dual_simplex(*self._simplex_args)
        if code == basis_reuse.OPTIMAL:
            info = self._info
            _result(*self._result_args)
            if not pivots:
                self.basis_reuses += 1
            forces = self._forces.copy()
            self._last_good_forces = forces
            return LPResult(forces, float(info[1]), "optimal", float(info[0]),
                            time.perf_counter() - start, pivots)
        self._basis.reset()   # the next solve starts from the slack basis, not this one
        return self._solve_highs(required, self._d_W, self._contact_in.copy(), start)

    def _solve_highs(self, required, d_W, contact, start) -> LPResult:
        """The request on the HiGHS model of the program as written (dense_program)."""
        self.highs_runs += 1
        highs = self._highs
        change_coeff = highs.changeCoeff
        for leg in range(self.n_legs):
            for (row, col), (_, _, sign, d_comp) in zip(self._torque_entries[leg], TORQUE_ENTRIES):
                change_coeff(row, col, sign * float(d_W[leg, d_comp]))
            if self._friction:
                values = leg_ground_coefficients(self._mu[leg], self._normals[leg])
                for (row, col), value in zip(self.ground_entries[leg], values):
                    change_coeff(row, col, value)
        cols = self._leg_cols.ravel()
        in_stance = contact[:, None]
        lo = np.where(in_stance, self._stance_lo, 0.0).ravel()
        hi = np.where(in_stance, self._stance_hi, 0.0).ravel()
        highs.changeColsBounds(cols.size, cols, lo, hi)
        highs.changeRowsBounds(N_WRENCH, self._wrench_rows, required, required)
        highs.run()
        model_status = highs.getModelStatus()
        iterations = highs.getInfoValue("simplex_iteration_count")[1]
        if model_status != _OPTIMAL:
            highs.clearSolver()  # the next solve starts clean rather than from this basis
            return self._fallback(_STATUS.get(model_status, "failed"), required, d_W,
                                  contact, iterations, start)
        x = np.array(highs.getSolution().col_value)
        n = self.n_legs
        forces = x[:3 * n].reshape(n, 3) * contact[:, None]
        e = x[self._e_plus:self._e_plus + 2 * N_WRENCH]
        residual = float(self.weights @ np.abs(e[:N_WRENCH] - e[N_WRENCH:]))  # C of eq. (6)
        self._last_good_forces = forces
        return LPResult(forces.copy(), residual, "optimal", highs.getObjectiveValue(),
                        time.perf_counter() - start, iterations)

    def _fallback(self, status, required, d_W, contact, iterations, start) -> LPResult:
        forces = self._last_good_forces * contact[:, None]
        error = required - net_wrench(forces, d_W)
        return LPResult(forces, float(self.weights @ np.abs(error)), status, math.nan,
                        time.perf_counter() - start, iterations)


def _read_only(a) -> bool:
    return isinstance(a, np.ndarray) and not a.flags.writeable


def _stage(staged, given):
    """Copy an input into its staging array (same shape, or the same number of values)."""
    try:
        staged[...] = given
    except ValueError:
        staged[...] = np.asarray(given, dtype=staged.dtype).reshape(staged.shape)


@njit
def _all_finite(required, d_W):
    for value in required:
        if not math.isfinite(value):
            return False
    for leg in range(d_W.shape[0]):
        for axis in range(3):
            if not math.isfinite(d_W[leg, axis]):
                return False
    return True


@njit
def _prepare_friction(required, d_W, contact, mu_in, normals_in, given, mu, normals, f_max,
                      weights, tangential_weight, balance_weight, K, cost, lo, hi, artificial):
    """Check a friction-mode request (False: invalid, nothing changed), take the new
    ground, write the program. The solve is three compiled calls (this, the dual
    simplex, :func:`_result`): nesting them would compile the solver twice over."""
    if not _all_finite(required, d_W):
        return False
    if given[0]:
        for value in mu_in:
            if not (math.isfinite(value) and value >= 0.0):
                return False
    if given[1]:
        for leg in range(normals_in.shape[0]):
            length2 = 0.0
            for axis in range(3):
                length2 += normals_in[leg, axis] * normals_in[leg, axis]
            if not (math.isfinite(length2) and length2 > 0.0):
                return False
        for leg in range(normals_in.shape[0]):
            for axis in range(3):
                normals[leg, axis] = normals_in[leg, axis]
    if given[0]:
        for leg in range(mu_in.shape[0]):
            mu[leg] = mu_in[leg]
    fill_friction(K, cost, lo, hi, artificial, required, d_W, contact, mu, normals, f_max,
                  weights, tangential_weight, balance_weight)
    return True


@njit
def _prepare_paper(required, d_W, contact, f_max_axes, weights, K, cost, lo, hi, artificial):
    """Check a paper-mode request (False: invalid), write the program."""
    if not _all_finite(required, d_W):
        return False
    fill_paper(K, cost, lo, hi, artificial, required, d_W, contact, f_max_axes, weights)
    return True


@njit
def _result(friction, x, normals, contact, forces, cost, weights, e_plus, n_cols, info):
    """The forces of an optimal x, and info[:2] = (objective, C of eq. 6)."""
    if friction:
        friction_forces(x, normals, contact, forces)
    else:
        for leg in range(forces.shape[0]):
            for axis in range(3):
                forces[leg, axis] = x[3 * leg + axis] if contact[leg] else 0.0
    objective = 0.0
    for j in range(n_cols):
        objective += cost[j] * x[j]
    residual = 0.0
    for k in range(N_WRENCH):
        residual += weights[k] * abs(x[e_plus + k] - x[e_plus + N_WRENCH + k])
    info[0] = objective
    info[1] = residual


def _build_highs(cost, A, row_lo, row_hi, col_lo, col_hi, highs_options):
    """A silent HiGHS model of the row-bounded program, solved once to warm it up."""
    # highspy's private _Highs, the C++ solver itself: the public highspy.Highs subclass
    # adds Python callbacks that cost ~20 us per run() on these tiny programs (a third of a
    # solve). tests/blocks/kernels/test_force_lp.py fails if _Highs or a method used here goes.
    highs = highspy._Highs()
    # Dantzig pricing: exact steepest-edge weights cost more than they save on so few rows.
    options = {"output_flag": False, "presolve": "off", "solver": "simplex", "threads": 1,
               "simplex_dual_edge_weight_strategy": 0, **highs_options}
    for name, value in options.items():
        if highs.setOptionValue(name, value) != highspy.HighsStatus.kOk:
            raise ValueError(f"HiGHS rejected option {name}={value!r}")
    no_int = np.zeros(0, dtype=np.int32)
    highs.addCols(len(cost), cost, col_lo, col_hi, 0, no_int, no_int, np.zeros(0))
    rows, cols = np.nonzero(A)
    starts = np.searchsorted(rows, np.arange(len(row_lo))).astype(np.int32)
    highs.addRows(len(row_lo), row_lo, row_hi, len(rows), starts, cols.astype(np.int32),
                  A[rows, cols])
    # The first run pays HiGHS's one-time set-up here rather than in a simulation step.
    # It fails only if the process already has a thread scheduler of another size:
    # then use that one.
    if highs.run() == highspy.HighsStatus.kError and "threads" not in highs_options:
        highs.setOptionValue("threads", 0)
        highs.run()
    if highs.getModelStatus() != _OPTIMAL:
        raise RuntimeError("HiGHS could not solve the empty force-distribution program")
    return highs
