"""Force distribution to the legs by linear programming (paper Section 5, eqs. 4-7).

The dynamic controllers ask for a net force ``F_req`` and torque ``T_req`` about the
centre of gravity (c.o.g.). This module finds leg forces whose net wrench matches that
request as well as possible in the weighted L1 sense of eq. (6).

Conventions (DESIGN.md section 2): ``f_feet_W[l]`` is the force the ground exerts on the
body through leg l, world frame, N; ``d_W[l]`` runs from the c.o.g. to the tip of leg l,
world frame, m. Net force F = sum_l f_l (eq. 4); net torque T = sum_l d_l x f_l, which is
the paper's eq. (5) written with the d x f sign convention (the paper prints F_l x d_l,
the same torque with the opposite sign convention for d or F).

Two programs share the variable layout ``[f_1 .. f_n | mode-specific columns | e+ | e-]``
with the residual split R_k - A_k = e+_k - e-_k, e+, e- >= 0, so that
C = sum_k c^k (e+_k + e-_k) is eq. (6) (at an optimum one of the pair is zero):

* ``"paper"``: eqs. (4)-(7) exactly. Eq. (7), F_l <= F_max, is read component-wise
  in both directions: every world component of f_l lies in [-F_max, F_max] (``f_max``
  is a scalar or one limit per world axis). No unilateral or friction constraint.
* ``"friction"`` (default): the same L1 wrench cost plus, for each stance foot with unit
  ground normal n_l and tangents t1_l, t2_l (see :func:`tangent_basis`):
  unilateral and bounded normal force 0 <= n_l.f_l <= f_max; the linearised friction
  pyramid |t_i.f_l| <= mu_l n_l.f_l, i = 1, 2, with s_il >= |t_i.f_l| as slack columns;
  and two small secondary costs. ``tangential_weight * sum s_il`` (the L1 tangential
  magnitude) stops legs from pulling against each other. ``balance_weight * z`` with
  z >= n_l.f_l for every leg minimises the largest normal force: a statically
  indeterminate stance (4 legs, 3 equations Fz, Tx, Ty) has a one-parameter family of
  exact vertical distributions, every L1 program is flat along it (a simplex returns an
  extreme end of it), and the min-max term picks the most even member of the family,
  which for a left/right-symmetric stance is the equal left/right split per axle.
  Note that the pyramid circumscribes the Coulomb cone of eq. (8): a force on a pyramid
  edge is sqrt(2) mu f_n tangential and the ground model (eq. 9) will clip it; pass
  mu / sqrt(2) to get the inscribed pyramid instead.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import highspy
import numpy as np

MODES = ("paper", "friction")
N_WRENCH = 6
FRICTION_ROWS_PER_LEG = 8  # normal, (s1-t1.f, s1+t1.f, s1-mu n.f), same for t2, peak
_INF = highspy.kHighsInf

# d x f: (torque row, force component, sign, d component) for the six non-zero entries.
_TORQUE_ROW = np.array([3, 3, 4, 4, 5, 5])
_TORQUE_F_COMPONENT = np.array([2, 1, 0, 2, 1, 0])
_TORQUE_D_COMPONENT = np.array([1, 2, 2, 0, 0, 1])
_TORQUE_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])

_STATUS = {
    highspy.HighsModelStatus.kOptimal: "optimal",
    highspy.HighsModelStatus.kInfeasible: "infeasible",
    highspy.HighsModelStatus.kUnbounded: "unbounded",
    highspy.HighsModelStatus.kIterationLimit: "iteration_limit",
    highspy.HighsModelStatus.kTimeLimit: "time_limit",
}


@dataclass(frozen=True, slots=True)
class LPResult:
    """Outcome of one force distribution.

    forces: (n_legs, 3) leg forces f_l, world frame, N (exactly zero for swing legs).
    residual: C of eq. (6) for ``forces`` (the wrench error only, no secondary cost).
    status: "optimal", or why not: "invalid_input", "infeasible", "iteration_limit",
        "time_limit", "unbounded", "failed". When not "optimal", ``forces`` are the last
        optimal forces (swing legs zeroed) and ``residual`` is their C for this request.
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


def net_wrench(f_feet_W, d_W) -> np.ndarray:
    """[F, T] of eqs. (4)-(5) with T = sum d_l x f_l; shape (6,)."""
    f_feet_W = np.asarray(f_feet_W, dtype=float)
    d_W = np.asarray(d_W, dtype=float)
    return np.concatenate([f_feet_W.sum(axis=0), np.cross(d_W, f_feet_W).sum(axis=0)])


def tangent_basis(normals_W):
    """Unit normals and the two pyramid tangents of the ground plane at each foot.

    n = normals / |normals|; t1 = the world x axis (the initial heading) projected onto
    the ground plane and normalised (the world y axis when x is within ~0.06 deg of n);
    t2 = n x t1. Returns (n_W, t1_W, t2_W), each (n_legs, 3), orthonormal and
    right-handed per foot.
    """
    normals_W = np.asarray(normals_W, dtype=float)
    n_W = normals_W / np.linalg.norm(normals_W, axis=1, keepdims=True)
    t1_W = np.eye(3)[0] - n_W[:, :1] * n_W
    near_vertical_wall = np.linalg.norm(t1_W, axis=1) < 1e-3
    t1_W[near_vertical_wall] = (np.eye(3)[1] - n_W[:, 1:2] * n_W)[near_vertical_wall]
    t1_W /= np.linalg.norm(t1_W, axis=1, keepdims=True)
    return n_W, t1_W, np.cross(n_W, t1_W)


def _f_max_paper(f_max) -> np.ndarray:
    f_max_axes = np.broadcast_to(np.asarray(f_max, dtype=float), (3,)).copy()
    if not (np.all(np.isfinite(f_max_axes)) and np.all(f_max_axes >= 0)):
        raise ValueError(f"f_max must be finite and >= 0, got {f_max!r}")
    return f_max_axes


def _friction_coefficients(mu, n_W, t1_W, t2_W) -> np.ndarray:
    """(n_legs, 8 rows, 3 force components) of the per-leg friction rows."""
    mu_n = mu[:, None] * n_W
    return np.stack([n_W, -t1_W, t1_W, -mu_n, -t2_W, t2_W, -mu_n, n_W], axis=1)


def _program(mode, F_req, T_req, d_W, contact, weights, f_max, mu=None, normals_W=None,
             tangential_weight=0.0, balance_weight=0.0):
    """Dense row-bounded form of the program: cost, A, row_lo, row_hi, col_lo, col_hi."""
    d_W = np.asarray(d_W, dtype=float)
    n_legs = d_W.shape[0]
    contact = np.asarray(contact, dtype=bool).reshape(n_legs)
    weights = np.asarray(weights, dtype=float).reshape(N_WRENCH)
    extra_cols = 2 * n_legs + 1 if mode == "friction" else 0
    n_cols = 3 * n_legs + extra_cols + 2 * N_WRENCH
    e_plus = 3 * n_legs + extra_cols
    e_minus = e_plus + N_WRENCH
    n_rows = N_WRENCH + (FRICTION_ROWS_PER_LEG * n_legs if mode == "friction" else 0)

    A = np.zeros((n_rows, n_cols))
    cost = np.zeros(n_cols)
    col_lo = np.zeros(n_cols)
    col_hi = np.zeros(n_cols)
    row_lo = np.zeros(n_rows)
    row_hi = np.zeros(n_rows)

    required = np.concatenate([np.asarray(F_req, float).reshape(3),
                               np.asarray(T_req, float).reshape(3)])
    row_lo[:N_WRENCH] = row_hi[:N_WRENCH] = required
    for leg in range(n_legs):
        f_cols = slice(3 * leg, 3 * leg + 3)
        A[:3, f_cols] = np.eye(3)
        for row, comp, sign, d_comp in zip(_TORQUE_ROW, _TORQUE_F_COMPONENT, _TORQUE_SIGN,
                                           _TORQUE_D_COMPONENT):
            A[row, 3 * leg + comp] = sign * d_W[leg, d_comp]
    A[:N_WRENCH, e_plus:e_minus] = np.eye(N_WRENCH)
    A[:N_WRENCH, e_minus:] = -np.eye(N_WRENCH)
    cost[e_plus:e_minus] = cost[e_minus:] = weights
    col_hi[e_plus:] = _INF

    if mode == "paper":
        f_max_axes = _f_max_paper(f_max)
        col_lo[:3 * n_legs] = np.where(contact[:, None], -f_max_axes, 0.0).ravel()
        col_hi[:3 * n_legs] = np.where(contact[:, None], f_max_axes, 0.0).ravel()
        return cost, A, row_lo, row_hi, col_lo, col_hi

    mu = np.broadcast_to(np.asarray(mu, dtype=float), (n_legs,))
    coefficients = _friction_coefficients(mu, *tangent_basis(normals_W))
    s0, z = 3 * n_legs, 5 * n_legs
    for leg in range(n_legs):
        rows = N_WRENCH + FRICTION_ROWS_PER_LEG * leg + np.arange(FRICTION_ROWS_PER_LEG)
        A[rows, 3 * leg:3 * leg + 3] = coefficients[leg]
        A[rows[1:4], s0 + 2 * leg] = 1.0
        A[rows[4:7], s0 + 2 * leg + 1] = 1.0
        A[rows[7], z] = -1.0
        row_lo[rows] = [0.0, 0.0, 0.0, -_INF, 0.0, 0.0, -_INF, -_INF]
        row_hi[rows] = [f_max, _INF, _INF, 0.0, _INF, _INF, 0.0, 0.0]
        if contact[leg]:
            col_lo[3 * leg:3 * leg + 3] = -_INF
            col_hi[3 * leg:3 * leg + 3] = _INF
            col_hi[s0 + 2 * leg:s0 + 2 * leg + 2] = _INF
    cost[s0:z] = tangential_weight
    cost[z] = balance_weight
    col_hi[z] = _INF
    return cost, A, row_lo, row_hi, col_lo, col_hi


def _linprog_form(cost, A, row_lo, row_hi, col_lo, col_hi):
    """Convert the row-bounded form to (c, A_ub, b_ub, A_eq, b_eq, bounds) of linprog."""
    equality = row_lo == row_hi
    upper = ~equality & np.isfinite(row_hi)
    lower = ~equality & np.isfinite(row_lo)
    A_ub = np.vstack([A[upper], -A[lower]])
    b_ub = np.concatenate([row_hi[upper], -row_lo[lower]])
    bounds = [(None if lo == -_INF else lo, None if hi == _INF else hi)
              for lo, hi in zip(col_lo, col_hi)]
    if not len(b_ub):
        A_ub = b_ub = None
    return cost, A_ub, b_ub, A[equality], row_lo[equality], bounds


def paper_program_matrices(F_req, T_req, d_W, contact, weights, f_max):
    """The paper-mode LP (eqs. 4-7) as scipy.optimize.linprog arguments.

    Returns (c, A_ub, b_ub, A_eq, b_eq, bounds); A_ub and b_ub are None (eq. 7 lives in
    the bounds). Variables: [f_1 .. f_n (world xyz each), e+ (6), e- (6)], the layout
    :class:`ForceDistributor` uses; the optimal value is C of eq. (6).
    """
    return _linprog_form(*_program("paper", F_req, T_req, d_W, contact, weights, f_max))


def friction_program_matrices(F_req, T_req, d_W, contact, weights, f_max, mu, normals_W,
                              tangential_weight, balance_weight):
    """The friction-mode LP as scipy.optimize.linprog arguments.

    Returns (c, A_ub, b_ub, A_eq, b_eq, bounds). Variables: [f_1 .. f_n, s_11, s_12, ..,
    s_n1, s_n2, z, e+ (6), e- (6)]; the optimal value is C plus the secondary costs.
    """
    return _linprog_form(*_program("friction", F_req, T_req, d_W, contact, weights, f_max,
                                   mu, normals_W, tangential_weight, balance_weight))


class ForceDistributor:
    """Persistent HiGHS model distributing a required wrench to the legs (Section 5).

    One model for all ``n_legs`` legs is built once. A leg not in contact keeps its
    columns with zero bounds, so a contact change is a bound change, never a rebuild.
    Each :meth:`solve` changes only what differs from the model: the torque-arm
    coefficients of stance legs (d_W changes every step), the six right-hand sides, the
    bounds of legs whose contact changed, and in friction mode the pyramid coefficients
    of stance legs whose normal or mu changed; then it re-solves with dual simplex from
    the previous basis.

    Parameters: ``mode`` "friction" or "paper" (module docstring); ``weights`` c^1..c^6 of
    eq. (6), > 0; ``f_max``, N: per-component limit of eq. (7) in paper mode (scalar or
    per world axis), normal-force limit in friction mode; ``tangential_weight`` and
    ``balance_weight``: secondary costs per N of friction mode; ``mu``: friction
    coefficient until :meth:`solve` is given one; ``highs_options``: extra HiGHS options
    (e.g. {"time_limit": 1e-3}).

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
        if mode == "paper":
            f_max_axes = _f_max_paper(f_max)
        elif not (np.ndim(f_max) == 0 and math.isfinite(f_max) and f_max >= 0):
            raise ValueError(f"friction mode takes a scalar f_max >= 0, got {f_max!r}")
        for name, value in (("tangential_weight", tangential_weight),
                            ("balance_weight", balance_weight), ("mu", mu)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")

        n = self.n_legs = int(n_legs)
        self.mode = mode
        self.weights = weights
        self._friction = mode == "friction"
        extra_cols = 2 * n + 1 if self._friction else 0
        self._f_cols = 3 * n
        self._e_plus = 3 * n + extra_cols
        self._wrench_rows = np.arange(N_WRENCH, dtype=np.int32)

        # Start with every leg in swing, d = 0, flat ground: every update then goes
        # through the same incremental path as in the simulation.
        self._contact = np.zeros(n, dtype=bool)
        self._mu_requested = np.full(n, float(mu))
        self._normals_requested = np.tile([0.0, 0.0, 1.0], (n, 1))
        cost, A, row_lo, row_hi, col_lo, col_hi = _program(
            mode, np.zeros(3), np.zeros(3), np.zeros((n, 3)), self._contact, weights,
            f_max, self._mu_requested, self._normals_requested, tangential_weight,
            balance_weight)
        self._highs = self._build_highs(cost, A, row_lo, row_hi, col_lo, col_hi,
                                        highs_options or {})

        # Coefficients kept in sync with the model: (rows, cols, in-model values), each
        # (n_legs, k), so that a leg's entries are updated only while it is in stance.
        leg = np.arange(n)[:, None]
        self._torque_rows = np.broadcast_to(_TORQUE_ROW, (n, 6))
        self._torque_cols = 3 * leg + _TORQUE_F_COMPONENT
        self._torque_model = np.zeros((n, 6))
        if self._friction:
            rows = N_WRENCH + FRICTION_ROWS_PER_LEG * leg + np.arange(FRICTION_ROWS_PER_LEG)
            self._geometry_rows = np.repeat(rows, 3, axis=1)
            self._geometry_cols = np.tile(3 * leg + np.arange(3), FRICTION_ROWS_PER_LEG)
            self._geometry_model = A[self._geometry_rows, self._geometry_cols]
            self._mu_model = self._mu_requested.copy()
            self._normals_model = self._normals_requested.copy()

        # Column bounds of each leg in stance and in swing.
        self._leg_cols = np.hstack([3 * leg + np.arange(3)] + (
            [3 * n + 2 * leg + np.arange(2)] if self._friction else [])).astype(np.int32)
        if self._friction:
            self._stance_lo = np.array([-_INF] * 3 + [0.0, 0.0])
            self._stance_hi = np.full(5, _INF)
        else:
            self._stance_lo, self._stance_hi = -f_max_axes, f_max_axes
        self._swing_bound = np.zeros(self._leg_cols.shape[1])

        self._last_good_forces = np.zeros((n, 3))

    @staticmethod
    def _build_highs(cost, A, row_lo, row_hi, col_lo, col_hi, highs_options):
        # highspy.Highs prints a banner when constructed; the bare binding does not.
        highs = highspy._Highs()
        options = {"output_flag": False, "presolve": "off", "solver": "simplex",
                   **highs_options}
        for name, value in options.items():
            if highs.setOptionValue(name, value) != highspy.HighsStatus.kOk:
                raise ValueError(f"HiGHS rejected option {name}={value!r}")
        no_int = np.zeros(0, dtype=np.int32)
        highs.addCols(len(cost), cost, col_lo, col_hi, 0, no_int, no_int, np.zeros(0))
        rows, cols = np.nonzero(A)
        starts = np.searchsorted(rows, np.arange(len(row_lo))).astype(np.int32)
        highs.addRows(len(row_lo), row_lo, row_hi, len(rows), starts,
                      cols.astype(np.int32), A[rows, cols])
        return highs

    def reset(self):
        """Forget the basis and the last optimal forces (the model itself is kept)."""
        self._highs.clearSolver()
        self._last_good_forces[:] = 0.0

    def solve(self, F_req, T_req, d_W, contact, mu=None, normals=None) -> LPResult:
        """Distribute F_req (N) and T_req (N m, about the c.o.g.) to the legs in contact.

        d_W: (n_legs, 3) c.o.g.-to-foot vectors, world frame, m. contact: (n_legs,) bool.
        mu: friction coefficient per foot (scalar or (n_legs,)), normals: (n_legs, 3)
        ground normals at the feet (any length); both friction mode only, None keeps the
        previous values (initially the constructor's mu and +z).
        Never raises for bad numbers: non-finite input or negative mu returns status
        "invalid_input" without touching the model.
        """
        start = time.perf_counter()
        n = self.n_legs
        F_req = np.asarray(F_req, dtype=float).reshape(3)
        T_req = np.asarray(T_req, dtype=float).reshape(3)
        d_W = np.asarray(d_W, dtype=float).reshape(n, 3)
        contact = np.asarray(contact, dtype=bool).reshape(n)
        checksum = F_req.sum() + T_req.sum() + d_W.sum()  # NaN/inf if any entry is
        if self._friction:
            if mu is not None:
                mu = np.broadcast_to(np.asarray(mu, dtype=float), (n,)).copy()
                checksum += mu.sum() + (0.0 if mu.min() >= 0 else math.nan)
            if normals is not None:
                normals = np.asarray(normals, dtype=float).reshape(n, 3)
                with np.errstate(invalid="ignore", divide="ignore"):
                    normals = normals / np.sqrt((normals * normals).sum(axis=1))[:, None]
                checksum += normals.sum()
        if not math.isfinite(checksum):
            return self._fallback("invalid_input", F_req, T_req, d_W, contact, 0, start)

        highs = self._highs
        contact_changed = contact != self._contact
        if contact_changed.any():
            cols = self._leg_cols[contact_changed]
            in_stance = contact[contact_changed][:, None]
            highs.changeColsBounds(cols.size, cols.ravel(),
                                   np.where(in_stance, self._stance_lo, 0.0).ravel(),
                                   np.where(in_stance, self._stance_hi, 0.0).ravel())
            self._contact = contact.copy()

        torque = d_W[:, _TORQUE_D_COMPONENT] * _TORQUE_SIGN
        self._sync(self._torque_rows, self._torque_cols, self._torque_model, torque, contact)

        if self._friction:
            if mu is not None:
                self._mu_requested = mu
            if normals is not None:
                self._normals_requested = normals
            if mu is not None or normals is not None or contact_changed.any():
                self._sync_geometry(contact)

        required = np.concatenate([F_req, T_req])
        highs.changeRowsBounds(N_WRENCH, self._wrench_rows, required, required)
        highs.run()
        status = _STATUS.get(highs.getModelStatus(), "failed")
        iterations = highs.getInfoValue("simplex_iteration_count")[1]
        if status != "optimal":
            highs.clearSolver()  # next solve starts clean rather than from a bad basis
            return self._fallback(status, F_req, T_req, d_W, contact, iterations, start)

        x = np.array(highs.getSolution().col_value)
        forces = x[:self._f_cols].reshape(n, 3)
        forces[~contact] = 0.0
        e = x[self._e_plus:self._e_plus + N_WRENCH] - x[self._e_plus + N_WRENCH:]
        self._last_good_forces = forces
        return LPResult(forces=forces.copy(), residual=float(self.weights @ np.abs(e)),
                        status=status, objective=highs.getObjectiveValue(),
                        solve_time_s=time.perf_counter() - start, iterations=iterations)

    def _sync(self, rows, cols, model_values, values, contact):
        """changeCoeff every stance-leg entry whose value differs from the model's."""
        stale = (values != model_values) & contact[:, None]
        if stale.any():
            change = self._highs.changeCoeff
            for row, col, value in zip(rows[stale].tolist(), cols[stale].tolist(),
                                       values[stale].tolist()):
                change(row, col, value)
            model_values[stale] = values[stale]

    def _sync_geometry(self, contact):
        legs = contact & ((self._mu_requested != self._mu_model)
                          | (self._normals_requested != self._normals_model).any(axis=1))
        if not legs.any():
            return
        coefficients = _friction_coefficients(self._mu_requested[legs],
                                              *tangent_basis(self._normals_requested[legs]))
        values = self._geometry_model.copy()
        values[legs] = coefficients.reshape(-1, 3 * FRICTION_ROWS_PER_LEG)
        self._sync(self._geometry_rows, self._geometry_cols, self._geometry_model, values,
                   legs)
        self._mu_model[legs] = self._mu_requested[legs]
        self._normals_model[legs] = self._normals_requested[legs]

    def _fallback(self, status, F_req, T_req, d_W, contact, iterations, start) -> LPResult:
        forces = self._last_good_forces * contact[:, None]
        error = np.concatenate([F_req, T_req]) - net_wrench(forces, d_W)
        return LPResult(forces=forces, residual=float(self.weights @ np.abs(error)),
                        status=status, objective=math.nan,
                        solve_time_s=time.perf_counter() - start, iterations=iterations)
