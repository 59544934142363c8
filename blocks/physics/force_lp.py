"""Force distribution to the legs by linear programming (paper Section 5, eqs. 4-7).

The dynamic controllers ask for a net force ``F_req`` and torque ``T_req`` about the
centre of gravity (c.o.g.). This module finds leg forces whose net wrench matches that
request as well as possible in the weighted L1 sense of eq. (6).

Conventions (DESIGN.md section 2): ``f_feet_W[l]`` is the force the ground exerts on the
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
import time
from typing import NamedTuple

import highspy
import numpy as np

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
    normals_W = np.asarray(normals_W, dtype=float)
    n_W = normals_W / np.linalg.norm(normals_W, axis=1, keepdims=True)
    t1_W = np.eye(3)[0] - n_W[:, :1] * n_W
    along_x = np.linalg.norm(t1_W, axis=1) < 1e-3
    t1_W[along_x] = (np.eye(3)[1] - n_W[:, 1:2] * n_W)[along_x]
    t1_W /= np.linalg.norm(t1_W, axis=1, keepdims=True)
    return n_W, t1_W, np.cross(n_W, t1_W)


def _ground_coefficients(mu, normals_W):
    """Per leg, the 17 friction-mode coefficients that depend on the ground.

    Entries 0-14: tie rows x, y, z against columns fn, p1, m1, p2, m2 (-n, -t1, t1, -t2,
    t2), row-major; entries 15-16: -mu against fn in the two pyramid rows.
    """
    n_W, t1_W, t2_W = tangent_basis(normals_W)
    tie = np.stack([-n_W, -t1_W, t1_W, -t2_W, t2_W], axis=2)  # (legs, xyz, column)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), (len(n_W),))
    return np.hstack([tie.reshape(-1, 15), -mu[:, None], -mu[:, None]])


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
    previous basis.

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
        # through the incremental path.
        self._contact = np.zeros(n, dtype=bool)
        self._stance_legs = []
        self._stance_mask = np.zeros((n, 1))
        self._mu = np.full(n, mu)
        self._mu_uniform = mu  # the scalar mu was given as, else None
        self._normals_raw = np.tile([0.0, 0.0, 1.0], (n, 1))
        self._normals = self._normals_raw.copy()
        self._highs = _build_highs(*_program(
            self.mode, np.zeros(3), np.zeros(3), np.zeros((n, 3)), self._contact,
            self.weights, f_max, self._mu, self._normals, tangential_weight,
            balance_weight), self._highs_options)
        # In-model coefficient values, per leg, kept as Python lists for a cheap diff.
        self._torque_model = [[0.0] * len(_TORQUE_ENTRIES) for _ in range(n)]
        if self._friction:
            self._ground_model = _ground_coefficients(self._mu, self._normals).tolist()
            self._ground_stale = np.zeros(n, dtype=bool)
        self._last_good_forces = np.zeros((n, 3))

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
        required = np.concatenate([np.asarray(F_req, dtype=float).reshape(3),
                                   np.asarray(T_req, dtype=float).reshape(3)])
        d_W = np.asarray(d_W, dtype=float).reshape(n, 3)
        contact = np.asarray(contact, dtype=bool).reshape(n)
        valid = math.isfinite(required.sum() + d_W.sum())  # NaN or inf if any entry is
        if self._friction and valid and (mu is not None or normals is not None):
            valid = self._request_ground(mu, normals)
        if not valid:
            return self._fallback("invalid_input", required, d_W, contact, 0, start)

        highs = self._highs
        contact_changed = contact != self._contact
        if contact_changed.any():
            self._set_contact(contact, contact_changed)
        if self._friction and self._ground_stale.any():
            self._sync_ground()

        change_coeff = highs.changeCoeff
        d_list = d_W.tolist()
        for leg in self._stance_legs:
            dx, dy, dz = d_list[leg]
            torque = [dy, -dz, dz, -dx, dx, -dy]  # sign * d component of _TORQUE_ENTRIES
            if torque != self._torque_model[leg]:
                for (row, col), value in zip(self._torque_entries[leg], torque):
                    change_coeff(row, col, value)
                self._torque_model[leg] = torque
        highs.changeRowsBounds(N_WRENCH, self._wrench_rows, required, required)

        highs.run()
        iterations = highs.getInfoValue("simplex_iteration_count")[1]
        model_status = highs.getModelStatus()
        if model_status != _OPTIMAL:
            highs.clearSolver()  # the next solve starts clean rather than from this basis
            return self._fallback(_STATUS.get(model_status, "failed"), required, d_W,
                                  contact, iterations, start)

        x = highs.getSolution().col_value
        forces = np.array(x[:3 * n]).reshape(n, 3) * self._stance_mask
        e = np.array(x[self._e_plus:self._e_plus + 2 * N_WRENCH]).reshape(2, N_WRENCH)
        self._last_good_forces = forces
        return LPResult(forces.copy(), float(self.weights @ np.abs(e[0] - e[1])), "optimal",
                        highs.getObjectiveValue(), time.perf_counter() - start, iterations)

    def _request_ground(self, mu, normals) -> bool:
        """Take new mu / normals if valid, marking the legs whose values changed.

        Inputs equal to the previous call's are recognised cheaply, as a simulation
        passes the same ground data step after step.
        """
        new_mu, mu_uniform = self._mu, self._mu_uniform
        if mu is not None and not (isinstance(mu, float) and mu == mu_uniform):
            mu_uniform = float(mu) if np.ndim(mu) == 0 else None
            new_mu = np.array(mu, dtype=float).reshape(-1) * np.ones(self.n_legs)
            if not (math.isfinite(new_mu.sum()) and new_mu.min() >= 0):
                return False
        new_normals = self._normals
        if normals is not None:
            normals = np.asarray(normals, dtype=float).reshape(self.n_legs, 3)
            if not (normals == self._normals_raw).all():
                length = np.sqrt((normals * normals).sum(axis=1))
                if not (math.isfinite(normals.sum()) and length.min() > 0):
                    return False
                self._normals_raw = normals.copy()
                new_normals = normals / length[:, None]
        if new_mu is not self._mu or new_normals is not self._normals:
            self._ground_stale |= (new_mu != self._mu) | (new_normals != self._normals).any(1)
            self._mu, self._mu_uniform, self._normals = new_mu, mu_uniform, new_normals
        return True

    def _set_contact(self, contact, changed):
        cols = self._leg_cols[changed]
        in_stance = contact[changed][:, None]
        self._highs.changeColsBounds(cols.size, cols.ravel(),
                                     np.where(in_stance, self._stance_lo, 0.0).ravel(),
                                     np.where(in_stance, self._stance_hi, 0.0).ravel())
        self._contact = contact.copy()
        self._stance_legs = np.flatnonzero(contact).tolist()
        self._stance_mask = contact[:, None].astype(float)

    def _sync_ground(self):
        """Write the ground coefficients of stance legs whose mu or normal changed.

        A swing leg's coefficients do not matter (its columns are fixed at zero), so
        they are written when it touches down.
        """
        legs = np.flatnonzero(self._ground_stale & self._contact)
        if not len(legs):
            return
        ground = _ground_coefficients(self._mu[legs], self._normals[legs]).tolist()
        change_coeff = self._highs.changeCoeff
        for leg, values in zip(legs.tolist(), ground):
            for (row, col), value, old in zip(self._ground_entries[leg], values,
                                              self._ground_model[leg]):
                if value != old:
                    change_coeff(row, col, value)
            self._ground_model[leg] = values
        self._ground_stale[legs] = False

    def _fallback(self, status, required, d_W, contact, iterations, start) -> LPResult:
        forces = self._last_good_forces * contact[:, None]
        error = required - net_wrench(forces, d_W)
        return LPResult(forces, float(self.weights @ np.abs(error)), status, math.nan,
                        time.perf_counter() - start, iterations)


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
