"""Reuse of the force program's last optimal basis (paper Section 5): a check, cheaper than a
HiGHS run, that the basis is still optimal for new lever arms and requirements."""
from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv
from scipy.linalg.lapack import dgetrs as _dgetrs

from gaitflow.blocks.kernels.force_program import INF, N_WRENCH


class BasisReuse:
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
        self.free = (lo == -INF) & (hi == INF)
        self.upper_only = (lo == -INF) & (hi < INF) & ~fixed
        self.lower_only = (lo > -INF) & (hi == INF) & ~fixed
        boxed = (lo > -INF) & (hi < INF) & ~fixed
        self.boxed_mid = np.full(len(lo), INF)  # above it: at the upper bound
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
