"""The force distributor (paper Section 5): the program of :mod:`.force_program` solved by
the compiled warm-started dual simplex of :mod:`.basis_reuse`, with a persistent HiGHS
model as the fallback where that cannot certify its answer."""
from __future__ import annotations

import math
import time
from typing import NamedTuple

import highspy
import numpy as np
from numba import types

from gaitflow.blocks.kernels import basis_reuse
from gaitflow.blocks.kernels.basis_reuse import F1, F2, F3, INDEX, STATUS, Basis, dual_simplex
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
from gaitflow.blocks.kernels.jit import entry, njit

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
        max_pivots = int(self._highs_options.get("simplex_iteration_limit", MAX_PIVOTS))
        self._leg_cols = leg_columns(n, self._friction).astype(np.int32)
        self._stance_lo, self._stance_hi = stance_bounds(mode, f_max)
        self._wrench_rows = np.arange(N_WRENCH, dtype=np.int32)
        self._torque_entries = [[(row, 3 * leg + f_comp) for row, f_comp, _, _ in
                                 TORQUE_ENTRIES] for leg in range(n)]
        self._e_plus = 3 * n + (LOCAL_COLS_PER_LEG * n + 1 if self._friction else 0)
        if self._friction:
            self.ground_entries = ground_entries(n)
        # The compiled step's arrays, packed so that a call takes few arguments (each costs
        # ~0.1 us); the request is staged into them: the kernel gets arrays of one type
        # whatever it is given.
        request = self._request = np.zeros((n + 3, 3))   # F, T, c.o.g., feet
        self._required = request[:2].reshape(N_WRENCH)
        self._feet = request[3:]
        self._contact_in = np.zeros(n, dtype=bool)
        # ground: normals given, normals in use, mu given (column 0), mu in use (column 0)
        ground = self._ground = np.zeros((4, n, 3))
        self._normals_in, self._normals = ground[0], ground[1]
        self._mu_in, self._mu = ground[2, :, 0], ground[3, :, 0]
        out = self._out = np.zeros((2 * n + 1, 3))   # forces, lever arms, (objective, C)
        self._forces, self._d_W = out[:n], out[n:2 * n]
        n_cols, n_rows = kernel_shape(mode, n)
        K = np.zeros((n_rows, n_cols + n_rows))
        program = np.zeros((3, n_cols + n_rows))   # cost, lo, hi
        artificial = np.zeros(n_cols + n_rows, dtype=np.int8)
        basis = self._basis = Basis(n_cols, n_rows)
        if self._friction:
            self._kernel = friction_step
            params = np.array([float(f_max), float(tangential_weight), float(balance_weight),
                               *self.weights])
        else:
            self._kernel = paper_step
            params = np.array([*self._f_max_axes, *self.weights])
        self._step = self._kernel   # jit.entry once compiled: the arguments are these arrays
        self._step_args = (K, program, artificial, basis.basic, basis.status, basis.vectors,
                           basis.square, request, ground, params, out, self._contact_in,
                           max_pivots)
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

    def solve(self, F_req, T_req, d_W, contact, mu=None, normals=None, cog=None) -> LPResult:
        """Distribute F_req (N) and T_req (N m, about the c.o.g.) to the legs in contact.

        d_W: (n_legs, 3) c.o.g.-to-foot vectors, world frame, m; or, with ``cog`` (3,)
        given, the feet's positions (the lever arms are then d_W - cog, taken in the
        compiled step). contact: (n_legs,) bool.
        Friction mode only: mu, the friction coefficient per foot (scalar or (n_legs,)),
        and normals, (n_legs, 3) ground normals at the feet (any length); None keeps
        the previous values (initially the constructor's mu and +z).
        Never raises for bad numbers: non-finite input, a zero normal or a negative mu
        returns status "invalid_input" and leaves the model untouched.
        """
        start = time.perf_counter()
        request = self._request
        try:
            request[0] = F_req
            request[1] = T_req
        except ValueError:
            raise ValueError("F_req and T_req must have 3 components each") from None
        request[2] = 0.0 if cog is None else cog
        _stage(self._feet, d_W)
        _stage(self._contact_in, contact)
        given = 0
        if self._friction:
            # The same read-only arrays as last time (a simulation on flat ground) are
            # not read again: they cannot have changed.
            if mu is not None and not (mu is self._mu_object and _read_only(mu)):
                _stage(self._mu_in, mu)
                given = GIVEN_MU
            if normals is not None and not (normals is self._normals_object
                                            and _read_only(normals)):
                _stage(self._normals_in, normals)
                given |= GIVEN_NORMALS
        code, pivots = self._step(*self._step_args, given)
        if self._step is self._kernel:   # the first solve (compiled or loaded): from now on its entry point
            self._step = entry(self._kernel)
        if code == basis_reuse.OPTIMAL:
            if mu is not None:
                self._mu_object = mu
            if normals is not None:
                self._normals_object = normals
            if not pivots:
                self.basis_reuses += 1
            forces = self._forces.copy()
            self._last_good_forces = forces
            info = self._out[-1]
            return LPResult(forces, float(info[1]), "optimal", float(info[0]),
                            time.perf_counter() - start, pivots)
        if code == INVALID_INPUT:
            return self._fallback("invalid_input", self._required, self._d_W,
                                  self._contact_in.copy(), 0, start)
        if mu is not None:
            self._mu_object = mu
        if normals is not None:
            self._normals_object = normals
        self._basis.reset()   # the next solve starts from the slack basis, not this one
        return self._solve_highs(self._required, self._d_W, self._contact_in.copy(), start)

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


GIVEN_MU, GIVEN_NORMALS = 1, 2   # the step's ``given`` bits: new ground data staged
INVALID_INPUT = -1                # the step's code for a request it refused


@njit(no_cpython_wrapper=True)
def _lever_arms(request, d_W):
    """d_W = feet - c.o.g. (rows 3.. and 2 of the request); False if the request or
    the lever arms are not all finite."""
    finite = True
    for row in range(2):
        for axis in range(3):
            finite = finite and math.isfinite(request[row, axis])
    for leg in range(d_W.shape[0]):
        for axis in range(3):
            d_W[leg, axis] = request[3 + leg, axis] - request[2, axis]
            finite = finite and math.isfinite(d_W[leg, axis])
    return finite


@njit(no_cpython_wrapper=True)
def _take_ground(ground, given):
    """Check newly given mu and normals (False: invalid, nothing changed), then use them."""
    mu_in, normals_in = ground[2, :, 0], ground[0]
    if given & GIVEN_MU:
        for value in mu_in:
            if not (math.isfinite(value) and value >= 0.0):
                return False
    if given & GIVEN_NORMALS:
        for leg in range(normals_in.shape[0]):
            length2 = 0.0
            for axis in range(3):
                length2 += normals_in[leg, axis] * normals_in[leg, axis]
            if not (math.isfinite(length2) and length2 > 0.0):
                return False
        for leg in range(normals_in.shape[0]):
            for axis in range(3):
                ground[1, leg, axis] = normals_in[leg, axis]
    if given & GIVEN_MU:
        for leg in range(mu_in.shape[0]):
            ground[3, leg, 0] = mu_in[leg]
    return True


@njit(no_cpython_wrapper=True)
def _report(program, x, weights, e_plus, n_cols, info):
    """info[:2] = (objective, C of eq. 6) of an optimal x."""
    cost = program[0]
    objective = 0.0
    for j in range(n_cols):
        objective += cost[j] * x[j]
    residual = 0.0
    for k in range(N_WRENCH):
        residual += weights[k] * abs(x[e_plus + k] - x[e_plus + N_WRENCH + k])
    info[0] = objective
    info[1] = residual


#: The step's argument types (those of ForceLP._step_args and ``given``).
_STEP = (F2, F2, STATUS, INDEX, STATUS, F2, F3, F2, F3, F1, F2, types.boolean[::1], types.int64, types.int64)


@njit(signature=_STEP)
def friction_step(K, program, artificial, basic, status, vectors, square, request, ground,
                  params, out, contact, max_pivots, given):
    """One friction-mode solve (arrays of :class:`ForceLP`): check the request and the
    newly given ground, write the program, run the dual simplex from the last basis,
    write the forces. Returns (code, pivots): INVALID_INPUT (nothing changed) or the
    dual simplex's code. One compiled call per solve: few arguments, one dispatch."""
    n = contact.shape[0]
    d_W = out[n:2 * n]
    if not (_lever_arms(request, d_W) and _take_ground(ground, given)):
        return INVALID_INPUT, 0
    f_max, weights = params[0], params[3:]
    mu, normals = ground[3, :, 0], ground[1]
    fill_friction(K, program[0], program[1], program[2], artificial, request[:2].reshape(N_WRENCH),
                  d_W, contact, mu, normals, f_max, weights, params[1], params[2])
    code, pivots = dual_simplex(K, program[0], program[1], program[2], artificial, basic,
                                status, vectors, square, max_pivots, PRIMAL_TOL, DUAL_TOL)
    if code == basis_reuse.OPTIMAL:
        x = vectors[0]
        friction_forces(x, normals, contact, out[:n])
        _report(program, x, weights, LOCAL_COLS_PER_LEG * n + 1, K.shape[1] - K.shape[0],
                out[2 * n])
    return code, pivots


@njit(signature=_STEP)
def paper_step(K, program, artificial, basic, status, vectors, square, request, ground,
               params, out, contact, max_pivots, given):
    """One paper-mode solve, as :func:`friction_step` (no ground: ``ground`` and ``given``
    are not read)."""
    n = contact.shape[0]
    d_W = out[n:2 * n]
    if not _lever_arms(request, d_W):
        return INVALID_INPUT, 0
    weights = params[3:]
    fill_paper(K, program[0], program[1], program[2], artificial, request[:2].reshape(N_WRENCH),
               d_W, contact, params[:3], weights)
    code, pivots = dual_simplex(K, program[0], program[1], program[2], artificial, basic,
                                status, vectors, square, max_pivots, PRIMAL_TOL, DUAL_TOL)
    if code == basis_reuse.OPTIMAL:
        x = vectors[0]
        for leg in range(n):
            for axis in range(3):
                out[leg, axis] = x[3 * leg + axis] if contact[leg] else 0.0
        _report(program, x, weights, 3 * n, K.shape[1] - K.shape[0], out[2 * n])
    return code, pivots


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
