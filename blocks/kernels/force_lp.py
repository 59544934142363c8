"""Force distribution to the legs by linear programming (paper Section 5, eqs. 4-7).

The dynamic controllers ask for a net force ``F_req`` and torque ``T_req`` about the
centre of gravity (c.o.g.). This module finds leg forces whose net wrench matches that
request as well as possible in the weighted L1 sense of eq. (6).

Conventions (docs/design.md §2): ``f_feet_W[l]`` is the force the ground exerts on the
body through leg l, world frame, N; ``d_W[l]`` runs from the c.o.g. to the tip of leg l,
world frame, m. Net force F = sum_l f_l (eq. 4); net torque T = sum_l d_l x f_l, which is
the paper's eq. (5) written with the d x f sign convention (the paper prints F_l x d_l,
the same torque with the opposite sign convention for d or F).

Both programs have the columns ``[f_1 .. f_n (world xyz each) | mode columns | e+ | e-]``
and the six wrench rows A_k(f) + e+_k - e-_k = R_k with e+, e- >= 0 (the paper's slack
variables), so that C = sum_k c^k (e+_k + e-_k) is eq. (6) at an optimum.

* ``"paper"``: eqs. (4)-(7) exactly. Eq. (7), F_l <= F_max, is read component-wise
  in both directions: every world component of f_l lies in [-F_max, F_max] (``f_max``
  is a scalar or one limit per world axis). No unilateral or friction constraint.
* ``"friction"`` (default): the same L1 wrench cost, and each foot's force is also
  written in its ground frame (unit normal n_l, tangents t1_l, t2_l, see
  :func:`tangent_basis`): f_l = n_l fn_l + t1_l (p1_l - m1_l) + t2_l (p2_l - m2_l)
  (three tie rows per leg), with 0 <= fn_l <= f_max (unilateral, bounded normal force)
  and p, m >= 0. The Coulomb cone of eq. (8) is linearised as the regular octagon
  inscribed in it (vertices on the cone along +-t1, +-t2 and the diagonals):
  (p1 + m1) + k (p2 + m2) <= mu fn and k (p1 + m1) + (p2 + m2) <= mu fn, k = sqrt 2 - 1.
  Every force it allows is inside the cone, so the ground (eq. 9) never clips it, and
  along either tangent axis it allows exactly mu fn. Two small secondary costs make the distribution balanced:
  ``tangential_weight * sum (p + m)``, the L1 tangential magnitude, stops legs from
  pulling against each other; ``balance_weight * z`` with z >= fn_l for every leg
  minimises the largest normal force. A statically indeterminate stance (4 legs, 3
  equations Fz, Tx, Ty) has a one-parameter family of exact vertical distributions; any
  L1 cost is flat along it (a simplex may return either end, one leg unloaded), and the
  min-max term picks its most even member, which for a left/right-symmetric stance is the equal
  left/right split per axle.
"""

from __future__ import annotations

import math
import operator
import time
from typing import NamedTuple

import highspy
import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv
from scipy.linalg.lapack import dgetrs as _dgetrs

MODES = ("paper", "friction")
N_WRENCH = 6
LOCAL_COLS_PER_LEG = 5  # fn, p1, m1, p2, m2
FRICTION_ROWS_PER_LEG = 6  # tie x, y, z; two octagon facets; peak normal force
OCTAGON_K = math.sqrt(2.0) - 1.0   # facets of the regular octagon with vertices on the cone
_INF = highspy.kHighsInf
_OPTIMAL = highspy.HighsModelStatus.kOptimal
_STATUS = {
    highspy.HighsModelStatus.kInfeasible: "infeasible",
    highspy.HighsModelStatus.kUnbounded: "unbounded",
    highspy.HighsModelStatus.kIterationLimit: "iteration_limit",
    highspy.HighsModelStatus.kTimeLimit: "time_limit",
}
# The six non-zero entries of d x f per leg: (torque row, force component, sign,
# d component), e.g. T_x = d_y f_z - d_z f_y.
_TORQUE_ENTRIES = ((3, 2, 1.0, 1), (3, 1, -1.0, 2), (4, 0, 1.0, 2),
                   (4, 2, -1.0, 0), (5, 1, 1.0, 0), (5, 0, -1.0, 1))
_TORQUE_D = [d for _, _, _, d in _TORQUE_ENTRIES]
_TORQUE_SIGN = np.array([sign for _, _, sign, _ in _TORQUE_ENTRIES])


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


def net_wrench(f_feet_W, d_W) -> np.ndarray:
    """[F, T] of eqs. (4)-(5) with T = sum d_l x f_l; shape (6,)."""
    f_feet_W = np.asarray(f_feet_W, dtype=float)
    d_W = np.asarray(d_W, dtype=float)
    return np.concatenate([f_feet_W.sum(axis=0), np.cross(d_W, f_feet_W).sum(axis=0)])


def tangent_basis(normals_W):
    """Unit normals and the two pyramid tangents of the ground plane at each foot.

    n = normals / |normals|; t1 = the world x axis (the initial heading) projected onto
    the ground plane and normalised (the world y axis when n is within ~0.06 deg of x);
    t2 = n x t1. Returns (n_W, t1_W, t2_W), each (n_legs, 3), orthonormal and
    right-handed per foot.
    """
    frames = [_ground_frame(normal) for normal in np.asarray(normals_W, dtype=float).tolist()]
    return tuple(np.array(axis, dtype=float).reshape(-1, 3) for axis in zip(*frames))


def _ground_frame(normal):
    """(n, t1, t2) of :func:`tangent_basis` for one foot, as tuples of floats.

    Plain float arithmetic: the distributor calls it per touchdown, where numpy's
    per-call overhead would dominate.
    """
    x, y, z = normal
    length = math.sqrt(x * x + y * y + z * z)
    nx, ny, nz = x / length, y / length, z / length
    ax, ay, az = 1.0 - nx * nx, -nx * ny, -nx * nz  # e_x - n_x n
    if math.sqrt(ax * ax + ay * ay + az * az) < 1e-3:
        ax, ay, az = -ny * nx, 1.0 - ny * ny, -ny * nz  # e_y - n_y n
    length = math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax / length, ay / length, az / length
    return ((nx, ny, nz), (ax, ay, az),
            (ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax))


def _leg_ground_coefficients(mu, normal):
    """The 17 friction-mode coefficients of one leg that depend on the ground.

    Entries 0-14: tie rows x, y, z against columns fn, p1, m1, p2, m2 (-n, -t1, t1, -t2,
    t2), row-major; entries 15-16: -mu against fn in the two pyramid rows.
    """
    n, t1, t2 = _ground_frame(normal)
    values = []
    for axis in range(3):
        values += [-n[axis], -t1[axis], t1[axis], -t2[axis], t2[axis]]
    return values + [-mu, -mu]


def _ground_coefficients(mu, normals_W):
    """(n_legs, 17): :func:`_leg_ground_coefficients` of every leg."""
    normals_W = np.asarray(normals_W, dtype=float).reshape(-1, 3)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), (len(normals_W),))
    return np.array([_leg_ground_coefficients(m, normal)
                     for m, normal in zip(mu.tolist(), normals_W.tolist())]).reshape(-1, 17)


def _ground_entries(n_legs):
    """(row, col) of the 17 coefficients of :func:`_ground_coefficients`, per leg."""
    entries = []
    for leg in range(n_legs):
        row0 = N_WRENCH + FRICTION_ROWS_PER_LEG * leg
        col0 = 3 * n_legs + LOCAL_COLS_PER_LEG * leg
        entries.append([(row0 + axis, col0 + k) for axis in range(3) for k in range(5)]
                       + [(row0 + 3, col0), (row0 + 4, col0)])
    return entries


def _f_max_axes(f_max) -> np.ndarray:
    f_max_axes = np.broadcast_to(np.asarray(f_max, dtype=float), (3,)).copy()
    if not (np.all(np.isfinite(f_max_axes)) and np.all(f_max_axes >= 0)):
        raise ValueError(f"f_max must be finite and >= 0, got {f_max!r}")
    return f_max_axes


def _stance_bounds(mode, f_max):
    """Lower and upper bounds of one stance leg's columns: f (3), then fn, p1..m2."""
    if mode == "paper":
        f_max_axes = _f_max_axes(f_max)
        return -f_max_axes, f_max_axes
    return (np.array([-_INF] * 3 + [0.0] * 5),
            np.array([_INF] * 3 + [f_max] + [_INF] * 4))


def _program(mode, F_req, T_req, d_W, contact, weights, f_max, mu=None, normals_W=None,
             tangential_weight=0.0, balance_weight=0.0):
    """Dense row-bounded form of the program: cost, A, row_lo, row_hi, col_lo, col_hi."""
    d_W = np.asarray(d_W, dtype=float)
    n_legs = d_W.shape[0]
    contact = np.asarray(contact, dtype=bool).reshape(n_legs)
    friction = mode == "friction"
    local0 = 3 * n_legs
    z = local0 + LOCAL_COLS_PER_LEG * n_legs
    e_plus = z + 1 if friction else local0
    n_cols = e_plus + 2 * N_WRENCH
    n_rows = N_WRENCH + (FRICTION_ROWS_PER_LEG * n_legs if friction else 0)

    A = np.zeros((n_rows, n_cols))
    cost = np.zeros(n_cols)
    col_lo, col_hi = np.zeros(n_cols), np.zeros(n_cols)
    row_lo, row_hi = np.zeros(n_rows), np.zeros(n_rows)

    row_lo[:N_WRENCH] = row_hi[:N_WRENCH] = np.concatenate(
        [np.asarray(F_req, float).reshape(3), np.asarray(T_req, float).reshape(3)])
    A[:3, :local0] = np.tile(np.eye(3), n_legs)
    for leg in range(n_legs):
        for row, f_comp, sign, d_comp in _TORQUE_ENTRIES:
            A[row, 3 * leg + f_comp] = sign * d_W[leg, d_comp]
    A[:N_WRENCH, e_plus:e_plus + N_WRENCH] = np.eye(N_WRENCH)
    A[:N_WRENCH, e_plus + N_WRENCH:] = -np.eye(N_WRENCH)
    cost[e_plus:] = np.tile(np.asarray(weights, dtype=float).reshape(N_WRENCH), 2)
    col_hi[e_plus:] = _INF

    stance_lo, stance_hi = _stance_bounds(mode, f_max)
    leg_cols = _leg_columns(n_legs, friction)
    col_lo[leg_cols[contact]] = stance_lo
    col_hi[leg_cols[contact]] = stance_hi
    if not friction:
        return cost, A, row_lo, row_hi, col_lo, col_hi

    ground = _ground_coefficients(mu, normals_W)
    for leg, entries in enumerate(_ground_entries(n_legs)):
        for (row, col), value in zip(entries, ground[leg]):
            A[row, col] = value
        row0 = N_WRENCH + FRICTION_ROWS_PER_LEG * leg
        col0 = local0 + LOCAL_COLS_PER_LEG * leg
        A[row0:row0 + 3, 3 * leg:3 * leg + 3] = np.eye(3)  # tie: f - (local sum) = 0
        # the octagon inscribed in the cone: |f1| + k |f2| <= mu fn and k |f1| + |f2| <= mu fn
        A[row0 + 3, col0 + 1:col0 + 3] = 1.0
        A[row0 + 3, col0 + 3:col0 + 5] = OCTAGON_K
        A[row0 + 4, col0 + 1:col0 + 3] = OCTAGON_K
        A[row0 + 4, col0 + 3:col0 + 5] = 1.0
        A[row0 + 5, col0] = 1.0  # fn - z <= 0
        A[row0 + 5, z] = -1.0
        row_lo[row0 + 3:row0 + 6] = -_INF
        cost[col0 + 1:col0 + 5] = tangential_weight
    cost[z] = balance_weight
    col_hi[z] = _INF
    return cost, A, row_lo, row_hi, col_lo, col_hi


def _leg_columns(n_legs, friction):
    """(n_legs, k) columns that a leg's contact state bounds: f, then fn, p1..m2."""
    leg = np.arange(n_legs)[:, None]
    f_cols = 3 * leg + np.arange(3)
    if not friction:
        return f_cols
    return np.hstack([f_cols, 3 * n_legs + LOCAL_COLS_PER_LEG * leg
                      + np.arange(LOCAL_COLS_PER_LEG)])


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

    Returns (c, A_ub, b_ub, A_eq, b_eq, bounds). Variables: [f_1 .. f_n (world xyz),
    (fn, p1, m1, p2, m2) per leg, z, e+ (6), e- (6)]; the optimal value is C plus the
    secondary costs.
    """
    return _linprog_form(*_program("friction", F_req, T_req, d_W, contact, weights, f_max,
                                   mu, normals_W, tangential_weight, balance_weight))


class ForceDistributor:
    """Persistent HiGHS model distributing a required wrench to the legs (Section 5).

    One model for all ``n_legs`` legs is built once. A leg not in contact keeps its
    columns with zero bounds, so a contact change is a bound change, never a rebuild.
    Each :meth:`solve` changes only what differs from the model: the torque-arm
    coefficients of stance legs (d_W changes every step), the six right-hand sides, the
    bounds of legs whose contact changed, and in friction mode the ground coefficients
    of stance legs whose normal or mu changed; then dual simplex restarts from the
    previous basis. Before that, while the contact set and the ground stay the same, the
    previous optimal basis is checked against the new data (:class:`_BasisReuse`); if it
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
        self._leg_cols = _leg_columns(n, self._friction).astype(np.int32)
        self._stance_lo, self._stance_hi = _stance_bounds(mode, f_max)
        self._wrench_rows = np.arange(N_WRENCH, dtype=np.int32)
        self._torque_entries = [[(row, 3 * leg + f_comp) for row, f_comp, _, _ in
                                 _TORQUE_ENTRIES] for leg in range(n)]
        if self._friction:
            self._ground_entries = _ground_entries(n)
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
        program = _program(self.mode, np.zeros(3), np.zeros(3), np.zeros((n, 3)),
                           np.zeros(n, bool), self.weights, f_max, self._mu, self._normals,
                           tangential_weight, balance_weight)
        self._highs = _build_highs(*program, self._highs_options)
        self._reuse = _BasisReuse(
            *program,
            self._highs.getOptionValue("primal_feasibility_tolerance")[1],
            self._highs.getOptionValue("dual_feasibility_tolerance")[1])
        # In-model coefficient values, per leg.
        self._torque_model = [[0.0] * len(_TORQUE_ENTRIES) for _ in range(n)]
        if self._friction:
            self._ground_model = _ground_coefficients(self._mu, self._normals).tolist()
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
        # The stance legs' torque coefficients (n_stance, 6), as _TORQUE_ENTRIES. KT
        # mirrors the HiGHS model exactly: a swing leg's columns may be basic (at zero),
        # and their coefficients then enter the duals.
        torque = d_W[self._stance_d_index] * _TORQUE_SIGN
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
                                np.array(_TORQUE_D)[None, :])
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
            values = _leg_ground_coefficients(self._mu[leg], self._normals[leg])
            for (row, col), value, old in zip(self._ground_entries[leg], values,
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


class _BasisReuse:
    """The last optimal basis, checked against new data before HiGHS is asked.

    Between contact events consecutive programs differ only in the lever arms d (the
    torque rows' coefficients) and the six right-hand sides, and their optimal basis
    seldom changes (in a trot, nine solves in ten). If the last basis is still primal
    and dual feasible for the new data, within HiGHS's own tolerances, its vertex is an
    optimum: the one HiGHS's hot-started dual simplex would return after zero
    iterations. The check is one dense LU of the rows x rows basis matrix, a fraction
    of the cost of a HiGHS run with its per-call set-up.

    Standard form: K v = 0 with K = [A, -I], v = (columns x, row activities r), and
    bounds lo <= v <= hi. K is kept transposed (``KT``, C order): a basis matrix taken
    from it is in the Fortran order LAPACK wants, with no copy. The distributor keeps
    ``KT``, ``lo`` and ``hi`` current.
    """

    def __init__(self, cost, A, row_lo, row_hi, col_lo, col_hi, primal_tol, dual_tol):
        n_rows, n_cols = A.shape
        self.n_cols = n_cols
        self.KT = np.ascontiguousarray(np.hstack([A, -np.eye(n_rows)]).T)
        self.lo = np.concatenate([col_lo, row_lo])
        self.hi = np.concatenate([col_hi, row_hi])
        self.cost = np.concatenate([cost, np.zeros(n_rows)])
        self.column_cost = np.array(cost)
        self.wrench = slice(n_cols, n_cols + N_WRENCH)  # the fixed rows whose value changes
        self._all_true = np.ones(n_cols + n_rows, dtype=bool)
        self._classify_bounds()
        self.primal_tol, self.dual_tol = primal_tol, dual_tol
        self.basic = None

    def set_column_bounds(self, cols, lo, hi):
        self.lo[cols] = lo
        self.hi[cols] = hi
        self._classify_bounds()

    def _classify_bounds(self):
        """Which bound a nonbasic variable can sit on, from the bounds alone (they change
        with the contact set, not between solves). The wrench rows are fixed whatever
        value the requirement takes."""
        lo, hi = self.lo, self.hi
        fixed = lo == hi
        fixed[self.wrench] = True
        self.free = (lo == -_INF) & (hi == _INF)
        self.upper_only = (lo == -_INF) & (hi < _INF) & ~fixed
        self.lower_only = (lo > -_INF) & (hi == _INF) & ~fixed
        boxed = (lo > -_INF) & (hi < _INF) & ~fixed
        self.boxed_mid = np.full(len(lo), _INF)  # above it: at the upper bound
        self.boxed_mid[boxed] = 0.5 * (lo[boxed] + hi[boxed])
        self.boxed = boxed

    def set_required(self, required):
        self.lo[self.wrench] = required
        self.hi[self.wrench] = required

    def adopt(self, basic_variables, col_value, row_value):
        """Take HiGHS's optimal basis (getBasicVariables: col j, or -1-i for row i)."""
        basic_variables = np.asarray(basic_variables)
        basic = np.where(basic_variables >= 0, basic_variables,
                         self.n_cols - 1 - basic_variables)
        value = np.array(col_value + row_value)
        lo, hi = self.lo, self.hi
        nonbasic = self._all_true.copy()
        nonbasic[basic] = False
        above_mid = value > self.boxed_mid
        at_upper = nonbasic & (self.upper_only | above_mid)
        at_lower = nonbasic & (self.lower_only | (self.boxed & ~above_mid))
        free = nonbasic & self.free
        # Nonbasic variables sit on their bound (a free one where HiGHS left it; the
        # wrench rows' values are written at each check).
        self.value = np.where(at_upper, hi, np.where(at_lower, lo, value))
        self.value[basic] = 0.0
        # The check solves B w = K v for w = -v_basic: bounds on w are the negated ones.
        self.w_lo = -(hi[basic] + self.primal_tol)
        self.w_hi = -(lo[basic] - self.primal_tol)
        # A wrench row can be basic (degenerate: e.g. no yaw torque asked, none given);
        # its bounds are the requirement, which moves: rewritten at each check.
        self.basic_wrench = ((basic >= self.wrench.start) & (basic < self.wrench.stop)).nonzero()[0]
        self.basic_wrench_var = basic[self.basic_wrench]
        self.cost_basic = self.cost[basic]
        # Dual feasibility: reduced cost c_j - y.K_j >= 0 at a lower bound, <= 0 at an
        # upper one, 0 when free; as one signed comparison s_j y.K_j <= s_j c_j + tol.
        lower, upper, free = at_lower.nonzero()[0], at_upper.nonzero()[0], free.nonzero()[0]
        self.dual_index = np.concatenate((lower, free, upper, free))
        self.dual_sign = np.empty(len(self.dual_index))
        self.dual_sign[:len(lower) + len(free)] = 1.0
        self.dual_sign[len(lower) + len(free):] = -1.0
        self.dual_bound = self.cost[self.dual_index] * self.dual_sign + self.dual_tol
        self.basic = basic

    def check(self):
        """v of the last basis for the current data if it is still optimal, else None."""
        basic = self.basic
        KT = self.KT
        v = self.value
        v[self.wrench] = self.lo[self.wrench]   # the nonbasic wrench rows sit at the requirement
        if len(self.basic_wrench):
            v[self.basic_wrench_var] = 0.0      # a basic one is solved for, not given
            self.w_lo[self.basic_wrench] = -self.hi[self.basic_wrench_var] - self.primal_tol
            self.w_hi[self.basic_wrench] = -self.lo[self.basic_wrench_var] + self.primal_tol
        lu, piv, w, info = _dgesv(KT.take(basic, axis=0).T, v @ KT, overwrite_a=1)  # w = -v_basic
        if info != 0 or not ((w >= self.w_lo).all() and (w <= self.w_hi).all()):
            return None
        y, info = _dgetrs(lu, piv, self.cost_basic, trans=1)
        if not ((KT @ y).take(self.dual_index) * self.dual_sign <= self.dual_bound).all():
            return None
        v = v.copy()
        v[basic] = -w
        return v

def _build_highs(cost, A, row_lo, row_hi, col_lo, col_hi, highs_options):
    """A silent HiGHS model of the row-bounded program, solved once to warm it up."""
    highs = highspy._Highs()  # highspy.Highs prints a banner when constructed; this does not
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
