"""The force distributor (paper Section 5): a persistent HiGHS model of the program of
:mod:`.force_program`, changed in place between solves, with the basis reuse of
:mod:`.basis_reuse`."""
from __future__ import annotations

import math
import operator
import time
from typing import NamedTuple

import highspy
import numpy as np

from gaitflow.blocks.kernels.basis_reuse import BasisReuse
from gaitflow.blocks.kernels.force_program import (
    LOCAL_COLS_PER_LEG,
    MODES,
    N_WRENCH,
    TORQUE_D,
    TORQUE_ENTRIES,
    TORQUE_SIGN,
    dense_program,
    ground_coefficients,
    ground_entries,
    leg_columns,
    leg_ground_coefficients,
    net_wrench,
    stance_bounds,
)

_OPTIMAL = highspy.HighsModelStatus.kOptimal
_STATUS = {
    highspy.HighsModelStatus.kInfeasible: "infeasible",
    highspy.HighsModelStatus.kUnbounded: "unbounded",
    highspy.HighsModelStatus.kIterationLimit: "iteration_limit",
    highspy.HighsModelStatus.kTimeLimit: "time_limit",
}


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
    """Persistent HiGHS model distributing a required wrench to the legs (Section 5).

    One model for all ``n_legs`` legs is built once. A leg not in contact keeps its
    columns with zero bounds, so a contact change is a bound change, never a rebuild.
    Each :meth:`solve` changes only what differs from the model: the torque-arm
    coefficients of stance legs (d_W changes every step), the six right-hand sides, the
    bounds of legs whose contact changed, and in friction mode the ground coefficients
    of stance legs whose normal or mu changed; then dual simplex restarts from the
    previous basis. Before that, while the contact set and the ground stay the same, the
    previous optimal basis is checked against the new data (:class:`BasisReuse`); if it
    is still optimal its vertex is the answer and HiGHS is not run (``basis_reuses``
    counts these; their ``iterations`` is 0). The coefficient and bound changes are
    then written to HiGHS at its next run.

    Parameters: ``mode`` "friction" or "paper" (module docstring); ``f_max``, N:
    per-component limit of eq. (7) in paper mode (scalar or per world axis), normal-force
    limit in friction mode; ``weights`` c^1..c^6 of eq. (6), > 0; ``tangential_weight``
    and ``balance_weight``: friction-mode secondary costs per N; ``mu``: friction
    coefficient until :meth:`solve` is given one; ``highs_options``: extra HiGHS options
    (e.g. {"time_limit": 1e-3}).

    HiGHS keeps one thread scheduler per process. The distributor asks for a
    one-thread scheduler (a multi-thread one costs ~10 us more per solve of so small a
    program); if another HiGHS user in the process created a scheduler first, it uses
    that one, and a later user asking for several threads must call
    ``highspy.Highs.resetThreadScheduler()`` first.

    The model, its basis and the last optimal forces are a solver cache, not simulation
    state: every optimal answer is optimal for its own inputs. When the optimum is not
    unique (common in paper mode) the vertex returned may depend on the warm-start basis,
    i.e. on earlier calls; call :meth:`reset` at the start of a run for bit-identical
    reruns.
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
        self._weight_list = weights.tolist()
        self._friction = mode == "friction"
        self._e_plus = 3 * n + (LOCAL_COLS_PER_LEG * n + 1 if self._friction else 0)
        self._program_args = (f_max, float(mu), tangential_weight, balance_weight)
        self._highs_options = dict(highs_options or {})
        self._leg_cols = leg_columns(n, self._friction).astype(np.int32)
        self._stance_lo, self._stance_hi = stance_bounds(mode, f_max)
        self._wrench_rows = np.arange(N_WRENCH, dtype=np.int32)
        self._torque_entries = [[(row, 3 * leg + f_comp) for row, f_comp, _, _ in
                                 TORQUE_ENTRIES] for leg in range(n)]
        if self._friction:
            self.ground_entries = ground_entries(n)
        self.reset()

    def reset(self):
        """Rebuild the model as constructed: no basis, no cached forces.

        Two distributors fed the same calls from construction or from reset() give
        bit-identical results.
        """
        n = self.n_legs
        f_max, mu, tangential_weight, balance_weight = self._program_args
        # Every leg in swing, d = 0 and flat ground, so that all later changes go
        # through the incremental path. The per-leg state is kept in Python lists:
        # for four legs, comparing lists costs a fraction of a numpy call.
        self._contact = [False] * n
        self._set_contact_cache([False] * n)
        self._mu = [mu] * n
        self._normals_given = None  # the normals array of the last call, as a list
        self._mu_given_object = self._normals_given_object = None  # ... and the objects
        self._normals = [[0.0, 0.0, 1.0]] * n
        program = dense_program(self.mode, np.zeros(3), np.zeros(3), np.zeros((n, 3)),
                           np.zeros(n, bool), self.weights, f_max, self._mu, self._normals,
                           tangential_weight, balance_weight)
        self._highs = _build_highs(*program, self._highs_options)
        self._reuse = BasisReuse(
            *program,
            self._highs.getOptionValue("primal_feasibility_tolerance")[1],
            self._highs.getOptionValue("dual_feasibility_tolerance")[1])
        # In-model coefficient values, per leg.
        self._torque_model = [[0.0] * len(TORQUE_ENTRIES) for _ in range(n)]
        if self._friction:
            self._ground_model = ground_coefficients(self._mu, self._normals).tolist()
            self._ground_stale = [False] * n
        self._last_good_forces = np.zeros((n, 3))
        self.basis_reuses = 0  # solves answered by the last basis, without a HiGHS run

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
        n = self.n_legs
        required = np.concatenate((F_req, T_req), dtype=float)
        if required.shape != (N_WRENCH,):
            raise ValueError(f"F_req and T_req must have 3 components each, got {required.shape}")
        d_W = np.asarray(d_W, dtype=float).reshape(n, 3)
        contact = np.asarray(contact, dtype=bool).reshape(n)
        valid = math.isfinite(sum(required.tolist()) + sum(map(sum, d_W.tolist())))
        if self._friction and valid and (mu is not None or normals is not None):
            valid = self._request_ground(mu, normals)
        if not valid:
            return self._fallback("invalid_input", required, d_W, contact, 0, start)

        reuse = self._reuse
        same_basis_may_hold = reuse.basic is not None
        contact_list = contact.tolist()
        if contact_list != self._contact:
            self._set_contact(contact_list)
            same_basis_may_hold = False
        if self._friction and True in self._ground_stale and self._sync_ground():
            same_basis_may_hold = False
        # The stance legs' torque coefficients (n_stance, 6), as TORQUE_ENTRIES. KT
        # mirrors the HiGHS model exactly: a swing leg's columns may be basic (at zero),
        # and their coefficients then enter the duals.
        torque = d_W[self._stance_d_index] * TORQUE_SIGN
        reuse.KT[self._stance_KT_index] = torque.ravel()
        reuse.set_required(required)
        if same_basis_may_hold:
            v = reuse.check()
            if v is not None:
                self.basis_reuses += 1
                x = v[:reuse.n_cols]
                return self._optimal(x, float(reuse.column_cost @ x), 0, start)

        highs = self._highs
        change_coeff = highs.changeCoeff
        for leg, values in zip(self._stance_legs, torque.tolist()):
            if values != self._torque_model[leg]:
                for (row, col), value in zip(self._torque_entries[leg], values):
                    change_coeff(row, col, value)
                self._torque_model[leg] = values
        highs.changeRowsBounds(N_WRENCH, self._wrench_rows, required, required)

        highs.run()
        model_status = highs.getModelStatus()
        iterations = highs.getInfoValue("simplex_iteration_count")[1]
        if model_status != _OPTIMAL:
            highs.clearSolver()  # the next solve starts clean rather than from this basis
            reuse.basic = None
            return self._fallback(_STATUS.get(model_status, "failed"), required, d_W,
                                  contact, iterations, start)

        solution = highs.getSolution()
        x = solution.col_value
        reuse.adopt(highs.getBasicVariables()[1], x, solution.row_value)
        return self._optimal(x, highs.getObjectiveValue(), iterations, start)

    def _optimal(self, x, objective, iterations, start) -> LPResult:
        """The result for an optimal column vector x (a list or an array)."""
        n = self.n_legs
        if isinstance(x, np.ndarray):
            forces = x[:3 * n].reshape(n, 3) * self._stance_mask
            e = x[self._e_plus:self._e_plus + 2 * N_WRENCH].tolist()
        else:
            forces = np.array(x[:3 * n]).reshape(n, 3) * self._stance_mask
            e = x[self._e_plus:self._e_plus + 2 * N_WRENCH]
        # C = sum_k c^k |e+_k - e-_k| (eq. 6), on floats
        residual = sum(map(operator.mul, self._weight_list,
                           map(abs, map(operator.sub, e[:N_WRENCH], e[N_WRENCH:]))))
        self._last_good_forces = forces
        return LPResult(forces.copy(), float(residual), "optimal", objective,
                        time.perf_counter() - start, iterations)

    def _request_ground(self, mu, normals) -> bool:
        """Take new mu / normals if valid, marking the stance legs whose values changed.

        Inputs equal to the previous call's are recognised cheaply, as a simulation
        passes the same ground data step after step.
        """
        if (mu is self._mu_given_object and normals is self._normals_given_object
                and _read_only(mu) and _read_only(normals)):
            return True  # the same read-only arrays as last time (e.g. flat ground)
        self._mu_given_object, self._normals_given_object = mu, normals
        n = self.n_legs
        new_mu = self._mu
        if mu is not None:
            if isinstance(mu, np.ndarray) and mu.shape == (n,):
                mu = mu.tolist()
            else:
                mu = np.broadcast_to(np.asarray(mu, dtype=float).reshape(-1), (n,)).tolist()
            if mu != self._mu:
                if not (math.isfinite(sum(mu)) and min(mu) >= 0):
                    return False
                new_mu = mu
        new_normals = self._normals
        if normals is not None:
            given = np.asarray(normals, dtype=float).reshape(n, 3).tolist()
            if given != self._normals_given:
                if not all(math.isfinite(x * x + y * y + z * z) and x * x + y * y + z * z > 0
                           for x, y, z in given):
                    return False
                self._normals_given = given
                new_normals = given
        if new_mu is not self._mu or new_normals is not self._normals:
            stale = self._ground_stale
            for leg in range(n):
                if new_mu[leg] != self._mu[leg] or new_normals[leg] != self._normals[leg]:
                    stale[leg] = True
            self._mu, self._normals = new_mu, new_normals
        return True

    def _set_contact(self, contact):
        changed = [leg for leg in range(self.n_legs) if contact[leg] != self._contact[leg]]
        cols = self._leg_cols[changed].ravel()
        in_stance = np.array([contact[leg] for leg in changed])[:, None]
        lo = np.where(in_stance, self._stance_lo, 0.0).ravel()
        hi = np.where(in_stance, self._stance_hi, 0.0).ravel()
        self._highs.changeColsBounds(cols.size, cols, lo, hi)
        self._reuse.set_column_bounds(cols, lo, hi)
        self._set_contact_cache(contact)

    def _set_contact_cache(self, contact):
        self._contact = contact
        self._stance_legs = [leg for leg in range(self.n_legs) if contact[leg]]
        self._stance_mask = np.array(contact, dtype=float)[:, None]
        self._stance_d_index = (np.array(self._stance_legs, dtype=int)[:, None],
                                np.array(TORQUE_D)[None, :])
        entries = [entry for leg in self._stance_legs for entry in self._torque_entries[leg]]
        self._stance_KT_index = (np.array([col for _, col in entries], dtype=int),
                                 np.array([row for row, _ in entries], dtype=int))

    def _sync_ground(self) -> bool:
        """Write the ground coefficients of stance legs whose mu or normal changed.

        A swing leg's coefficients do not matter (its columns are fixed at zero), so
        they are written when it touches down. Returns whether any were written.
        """
        change_coeff = self._highs.changeCoeff
        KT = self._reuse.KT
        written = False
        for leg in self._stance_legs:
            if not self._ground_stale[leg]:
                continue
            values = leg_ground_coefficients(self._mu[leg], self._normals[leg])
            for (row, col), value, old in zip(self.ground_entries[leg], values,
                                              self._ground_model[leg]):
                if value != old:
                    change_coeff(row, col, value)
                    KT[col, row] = value
                    written = True
            self._ground_model[leg] = values
            self._ground_stale[leg] = False
        return written

    def _fallback(self, status, required, d_W, contact, iterations, start) -> LPResult:
        forces = self._last_good_forces * contact[:, None]
        error = required - net_wrench(forces, d_W)
        return LPResult(forces, float(self.weights @ np.abs(error)), status, math.nan,
                        time.perf_counter() - start, iterations)


def _read_only(a) -> bool:
    return a is None or (isinstance(a, np.ndarray) and not a.flags.writeable)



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
