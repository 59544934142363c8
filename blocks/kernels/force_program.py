"""The force-distribution program (paper Section 5, eqs. 4-7): its dense form and the
scipy ``linprog`` oracle. The persistent solver is :mod:`.force_distributor`.

The dynamic controllers ask for a net force ``F_req`` and torque ``T_req`` about the
centre of gravity (c.o.g.). The program finds leg forces whose net wrench matches that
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

import numpy as np

from gaitflow.blocks.kernels.jit import njit

MODES = ("paper", "friction")
N_WRENCH = 6
LOCAL_COLS_PER_LEG = 5  # fn, p1, m1, p2, m2
FRICTION_ROWS_PER_LEG = 6  # tie x, y, z; two octagon facets; peak normal force
OCTAGON_K = math.sqrt(2.0) - 1.0   # facets of the regular octagon with vertices on the cone
CONE_MARGIN = 1.0 - 1e-9   # the tangential force delivered, as a share of the program's
INF = math.inf   # = highspy.kHighsInf: no bound
# The six non-zero entries of d x f per leg: (torque row, force component, sign,
# d component), e.g. T_x = d_y f_z - d_z f_y.
TORQUE_ENTRIES = ((3, 2, 1.0, 1), (3, 1, -1.0, 2), (4, 0, 1.0, 2),
                   (4, 2, -1.0, 0), (5, 1, 1.0, 0), (5, 0, -1.0, 1))
TORQUE_D = [d for _, _, _, d in TORQUE_ENTRIES]
TORQUE_SIGN = np.array([sign for _, _, sign, _ in TORQUE_ENTRIES])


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
    frames = [ground_frame(normal) for normal in np.asarray(normals_W, dtype=float).reshape(-1, 3)]
    return tuple(np.array(axis, dtype=float).reshape(-1, 3) for axis in zip(*frames))


def ground_frame(normal):
    """(n, t1, t2) of :func:`tangent_basis` for one foot, as tuples of floats.

    Plain Python where Python calls it; the compiled kernels call its compiled twin,
    :func:`compiled_ground_frame` (the same source, hence the same numbers).
    """
    x, y, z = normal[0], normal[1], normal[2]
    length = math.sqrt(x * x + y * y + z * z)
    nx, ny, nz = x / length, y / length, z / length
    ax, ay, az = 1.0 - nx * nx, -nx * ny, -nx * nz  # e_x - n_x n
    if math.sqrt(ax * ax + ay * ay + az * az) < 1e-3:
        ax, ay, az = -ny * nx, 1.0 - ny * ny, -ny * nz  # e_y - n_y n
    length = math.sqrt(ax * ax + ay * ay + az * az)
    ax, ay, az = ax / length, ay / length, az / length
    return ((nx, ny, nz), (ax, ay, az),
            (ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax))


compiled_ground_frame = njit(no_cpython_wrapper=True)(ground_frame)


def leg_ground_coefficients(mu, normal):
    """The 17 friction-mode coefficients of one leg that depend on the ground.

    Entries 0-14: tie rows x, y, z against columns fn, p1, m1, p2, m2 (-n, -t1, t1, -t2,
    t2), row-major; entries 15-16: -mu against fn in the two pyramid rows.
    """
    n, t1, t2 = ground_frame(np.asarray(normal, dtype=float))
    values = []
    for axis in range(3):
        values += [-n[axis], -t1[axis], t1[axis], -t2[axis], t2[axis]]
    return values + [-mu, -mu]


def ground_coefficients(mu, normals_W):
    """(n_legs, 17): :func:`leg_ground_coefficients` of every leg."""
    normals_W = np.asarray(normals_W, dtype=float).reshape(-1, 3)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), (len(normals_W),))
    return np.array([leg_ground_coefficients(m, normal)
                     for m, normal in zip(mu.tolist(), normals_W.tolist())]).reshape(-1, 17)


def ground_entries(n_legs):
    """(row, col) of the 17 coefficients of :func:`ground_coefficients`, per leg."""
    entries = []
    for leg in range(n_legs):
        row0 = N_WRENCH + FRICTION_ROWS_PER_LEG * leg
        col0 = 3 * n_legs + LOCAL_COLS_PER_LEG * leg
        entries.append([(row0 + axis, col0 + k) for axis in range(3) for k in range(5)]
                       + [(row0 + 3, col0), (row0 + 4, col0)])
    return entries


def force_limit_axes(f_max) -> np.ndarray:
    """Eq. (7)'s limit per world axis (3,), from a scalar or three values."""
    f_max_axes = np.broadcast_to(np.asarray(f_max, dtype=float), (3,)).copy()
    if not (np.all(np.isfinite(f_max_axes)) and np.all(f_max_axes >= 0)):
        raise ValueError(f"f_max must be finite and >= 0, got {f_max!r}")
    return f_max_axes


def stance_bounds(mode, f_max):
    """Lower and upper bounds of one stance leg's columns: f (3), then fn, p1..m2."""
    if mode == "paper":
        f_max_axes = force_limit_axes(f_max)
        return -f_max_axes, f_max_axes
    return (np.array([-INF] * 3 + [0.0] * 5),
            np.array([INF] * 3 + [f_max] + [INF] * 4))


def dense_program(mode, F_req, T_req, d_W, contact, weights, f_max, mu=None, normals_W=None,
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
        for row, f_comp, sign, d_comp in TORQUE_ENTRIES:
            A[row, 3 * leg + f_comp] = sign * d_W[leg, d_comp]
    A[:N_WRENCH, e_plus:e_plus + N_WRENCH] = np.eye(N_WRENCH)
    A[:N_WRENCH, e_plus + N_WRENCH:] = -np.eye(N_WRENCH)
    cost[e_plus:] = np.tile(np.asarray(weights, dtype=float).reshape(N_WRENCH), 2)
    col_hi[e_plus:] = INF

    stance_lo, stance_hi = stance_bounds(mode, f_max)
    leg_cols = leg_columns(n_legs, friction)
    col_lo[leg_cols[contact]] = stance_lo
    col_hi[leg_cols[contact]] = stance_hi
    if not friction:
        return cost, A, row_lo, row_hi, col_lo, col_hi

    ground = ground_coefficients(mu, normals_W)
    for leg, entries in enumerate(ground_entries(n_legs)):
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
        row_lo[row0 + 3:row0 + 6] = -INF
        cost[col0 + 1:col0 + 5] = tangential_weight
    cost[z] = balance_weight
    col_hi[z] = INF
    return cost, A, row_lo, row_hi, col_lo, col_hi


def leg_columns(n_legs, friction):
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
    bounds = [(None if lo == -INF else lo, None if hi == INF else hi)
              for lo, hi in zip(col_lo, col_hi)]
    if not len(b_ub):
        A_ub = b_ub = None
    return cost, A_ub, b_ub, A[equality], row_lo[equality], bounds


def paper_program_matrices(F_req, T_req, d_W, contact, weights, f_max):
    """The paper-mode LP (eqs. 4-7) as scipy.optimize.linprog arguments.

    Returns (c, A_ub, b_ub, A_eq, b_eq, bounds); A_ub and b_ub are None (eq. 7 lives in
    the bounds). Variables: [f_1 .. f_n (world xyz each), e+ (6), e- (6)], the layout
    :class:`ForceLP` uses; the optimal value is C of eq. (6).
    """
    return _linprog_form(*dense_program("paper", F_req, T_req, d_W, contact, weights, f_max))


def friction_program_matrices(F_req, T_req, d_W, contact, weights, f_max, mu, normals_W,
                              tangential_weight, balance_weight):
    """The friction-mode LP as scipy.optimize.linprog arguments.

    Returns (c, A_ub, b_ub, A_eq, b_eq, bounds). Variables: [f_1 .. f_n (world xyz),
    (fn, p1, m1, p2, m2) per leg, z, e+ (6), e- (6)]; the optimal value is C plus the
    secondary costs.
    """
    return _linprog_form(*dense_program("friction", F_req, T_req, d_W, contact, weights, f_max,
                                   mu, normals_W, tangential_weight, balance_weight))


# The kernel form: the same programs in the standard form K v = 0, K = [A, -I],
# v = (columns, row activities), lo <= v <= hi, that the distributor's compiled dual
# simplex (:mod:`.basis_reuse`) solves. Paper mode is the program above as written. In
# friction mode the world forces are eliminated: f_l = n fn + t1 (p1 - m1) + t2 (p2 - m2)
# is substituted into the wrench rows, which drops the 3 n free columns and the 3 n tie
# rows; the feasible set (in the remaining columns) and the objective are unchanged.
# Every infinite bound is replaced by a finite one (``artificial``) that no optimum
# reaches, so that every variable is boxed; the solver's optimality certificate treats
# those bounds as absent.

def kernel_shape(mode, n_legs):
    """(number of columns, number of rows) of the kernel form."""
    if mode == "paper":
        return 3 * n_legs + 2 * N_WRENCH, N_WRENCH
    return LOCAL_COLS_PER_LEG * n_legs + 1 + 2 * N_WRENCH, N_WRENCH + 3 * n_legs


@njit(no_cpython_wrapper=True)
def _max_abs(a):
    largest = 0.0
    for i in range(a.shape[0]):
        if abs(a[i]) > largest:
            largest = abs(a[i])
    return largest


@njit(no_cpython_wrapper=True)
def _clear(K, cost, artificial):
    for r in range(K.shape[0]):
        for j in range(K.shape[1]):
            K[r, j] = 0.0
    for j in range(cost.shape[0]):
        cost[j] = 0.0
        artificial[j] = 0


@njit(no_cpython_wrapper=True)
def _force_column(K, col, axis, sign, dx, dy, dz):
    """A column whose unit of value is the force sign * axis at the lever arm d."""
    vx, vy, vz = sign * axis[0], sign * axis[1], sign * axis[2]
    K[0, col], K[1, col], K[2, col] = vx, vy, vz
    K[3, col], K[4, col], K[5, col] = dy * vz - dz * vy, dz * vx - dx * vz, dx * vy - dy * vx


@njit(no_cpython_wrapper=True)
def _wrench_slacks(K, cost, lo, hi, artificial, required, weights, e_plus, n_cols, e_bound):
    """e+ and e- of the six wrench rows, and those rows' activities fixed to R."""
    for k in range(N_WRENCH):
        for side in range(2):   # e+, then e-
            e = e_plus + side * N_WRENCH + k
            K[k, e] = 1.0 - 2.0 * side
            cost[e] = weights[k]
            lo[e], hi[e], artificial[e] = 0.0, e_bound, 2
        K[k, n_cols + k] = -1.0
        lo[n_cols + k] = hi[n_cols + k] = required[k]


@njit(inline='always')
def fill_paper(K, cost, lo, hi, artificial, required, d_W, contact, f_max_axes, weights):
    """Write the paper-mode program (eqs. 4-7) for this request into the kernel form.

    Columns [f_1 .. f_n | e+ | e-], rows the six wrench components; K, cost, lo, hi and
    ``artificial`` (1: lower bound artificial, 2: upper, 0: none) are written in full.
    Inlined into the distributor's step, like :func:`fill_friction` (see
    :func:`.basis_reuse.dual_simplex`).
    """
    n = d_W.shape[0]
    n_cols = 3 * n + 2 * N_WRENCH
    e_plus = 3 * n
    _clear(K, cost, artificial)
    f_bound = 0.0
    for leg in range(n):
        c = 3 * leg
        dx, dy, dz = d_W[leg, 0], d_W[leg, 1], d_W[leg, 2]
        for axis in range(3):
            K[axis, c + axis] = 1.0
        K[3, c + 2], K[3, c + 1] = dy, -dz   # T = d x f
        K[4, c], K[4, c + 2] = dz, -dx
        K[5, c + 1], K[5, c] = dx, -dy
        for axis in range(3):
            limit = f_max_axes[axis] if contact[leg] else 0.0
            lo[c + axis], hi[c + axis] = -limit, limit
            f_bound += limit * (1.0 + 2.0 * (abs(dx) + abs(dy) + abs(dz)))
    # |e+_k - e-_k| <= |R_k| + |A_k f|: twice that bounds e+ and e- at any optimum
    e_bound = 2.0 * (_max_abs(required) + f_bound) + 1.0
    _wrench_slacks(K, cost, lo, hi, artificial, required, weights, e_plus, n_cols, e_bound)


@njit(inline='always')
def fill_friction(K, cost, lo, hi, artificial, required, d_W, contact, mu, normals_W, f_max,
                  weights, tangential_weight, balance_weight):
    """Write the friction-mode program for this request into the kernel form.

    Columns [(fn, p1, m1, p2, m2) per leg | z | e+ | e-]; rows: the six wrench rows, then
    per leg the two octagon facets and the peak normal force (fn - z <= 0).
    """
    n = d_W.shape[0]
    z = LOCAL_COLS_PER_LEG * n
    e_plus = z + 1
    n_cols = e_plus + 2 * N_WRENCH
    _clear(K, cost, artificial)
    mu_max = 0.0
    f_bound = 0.0
    for leg in range(n):
        if contact[leg] and mu[leg] > mu_max:
            mu_max = mu[leg]
    tangential_bound = 2.0 * mu_max * f_max + 1.0   # p, m <= mu fn <= mu f_max
    peak_bound = 2.0 * f_max + 1.0                  # z = max fn <= f_max at an optimum
    for leg in range(n):
        c = LOCAL_COLS_PER_LEG * leg
        n_W, t1_W, t2_W = compiled_ground_frame(normals_W[leg])
        dx, dy, dz = d_W[leg, 0], d_W[leg, 1], d_W[leg, 2]
        # the columns' force directions n, t1, -t1, t2, -t2 and their torques d x (.)
        _force_column(K, c, n_W, 1.0, dx, dy, dz)
        _force_column(K, c + 1, t1_W, 1.0, dx, dy, dz)
        _force_column(K, c + 2, t1_W, -1.0, dx, dy, dz)
        _force_column(K, c + 3, t2_W, 1.0, dx, dy, dz)
        _force_column(K, c + 4, t2_W, -1.0, dx, dy, dz)
        row = N_WRENCH + 3 * leg
        K[row, c] = K[row + 1, c] = -mu[leg]
        K[row, c + 1] = K[row, c + 2] = K[row + 1, c + 3] = K[row + 1, c + 4] = 1.0
        K[row, c + 3] = K[row, c + 4] = K[row + 1, c + 1] = K[row + 1, c + 2] = OCTAGON_K
        K[row + 2, c], K[row + 2, z] = 1.0, -1.0
        for r in range(n_cols + row, n_cols + row + 3):
            K[r - n_cols, r] = -1.0
            lo[r], hi[r], artificial[r] = -2.0 * (peak_bound + tangential_bound), 0.0, 1
        lo[c], hi[c] = 0.0, f_max if contact[leg] else 0.0
        for k in range(1, LOCAL_COLS_PER_LEG):
            cost[c + k] = tangential_weight
            lo[c + k] = 0.0
            if contact[leg]:
                hi[c + k], artificial[c + k] = tangential_bound, 2
            else:
                hi[c + k] = 0.0
        if contact[leg]:   # |f_l| per world axis <= fn + |p1 - m1| + |p2 - m2|
            f_bound += 3.0 * (1.0 + 2.0 * mu[leg]) * f_max * (1.0 + 2.0 * (abs(dx) + abs(dy) + abs(dz)))
    cost[z] = balance_weight
    lo[z], hi[z], artificial[z] = 0.0, peak_bound, 2
    e_bound = 2.0 * (_max_abs(required) + f_bound) + 1.0
    _wrench_slacks(K, cost, lo, hi, artificial, required, weights, e_plus, n_cols, e_bound)


@njit(no_cpython_wrapper=True)
def friction_forces(x, normals_W, contact, forces):
    """World forces f_l = n fn + t1 (p1 - m1) + t2 (p2 - m2) of a kernel-form solution;
    exactly zero for swing legs."""
    for leg in range(forces.shape[0]):
        if not contact[leg]:
            forces[leg, 0] = forces[leg, 1] = forces[leg, 2] = 0.0
            continue
        n_W, t1_W, t2_W = compiled_ground_frame(normals_W[leg])
        c = LOCAL_COLS_PER_LEG * leg
        # A force on an octagon vertex lies on the cone itself: shrink the tangential part
        # by 1e-9 so that rounding never puts it outside (the ground would clip it).
        fn, a1, a2 = x[c], CONE_MARGIN * (x[c + 1] - x[c + 2]), CONE_MARGIN * (x[c + 3] - x[c + 4])
        for axis in range(3):
            forces[leg, axis] = n_W[axis] * fn + t1_W[axis] * a1 + t2_W[axis] * a2


def kernel_program(mode, F_req, T_req, d_W, contact, weights, f_max, mu=None, normals_W=None,
                   tangential_weight=0.0, balance_weight=0.0):
    """The kernel form as a row-bounded program (cost, A, row_lo, row_hi, col_lo, col_hi),
    artificial bounds back to infinite; the same optimum as :func:`dense_program`."""
    d_W = np.array(d_W, dtype=float).reshape(-1, 3)
    n = len(d_W)
    n_cols, n_rows = kernel_shape(mode, n)
    K = np.zeros((n_rows, n_cols + n_rows))
    cost, lo, hi = (np.zeros(n_cols + n_rows) for _ in range(3))
    artificial = np.zeros(n_cols + n_rows, dtype=np.int8)
    required = np.concatenate([np.asarray(F_req, float).reshape(3), np.asarray(T_req, float).reshape(3)])
    contact = np.array(contact, dtype=bool).reshape(n)
    weights = np.array(weights, dtype=float).reshape(N_WRENCH)
    if mode == "paper":
        fill_paper(K, cost, lo, hi, artificial, required, d_W, contact, force_limit_axes(f_max), weights)
    else:
        mu = np.array(np.broadcast_to(np.asarray(mu, dtype=float), (n,)))
        fill_friction(K, cost, lo, hi, artificial, required, d_W, contact, mu,
                      np.array(normals_W, dtype=float).reshape(n, 3), float(f_max), weights,
                      float(tangential_weight), float(balance_weight))
    lo[artificial == 1] = -INF
    hi[artificial == 2] = INF
    return (cost[:n_cols], K[:, :n_cols], lo[n_cols:], hi[n_cols:], lo[:n_cols], hi[:n_cols])


def kernel_program_matrices(mode, F_req, T_req, d_W, contact, weights, f_max, mu=None, normals_W=None,
                            tangential_weight=0.0, balance_weight=0.0):
    """:func:`kernel_program` as scipy.optimize.linprog arguments."""
    return _linprog_form(*kernel_program(mode, F_req, T_req, d_W, contact, weights, f_max, mu,
                                         normals_W, tangential_weight, balance_weight))
