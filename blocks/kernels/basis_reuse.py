"""Reuse of the force program's last optimal basis (paper Section 5): a compiled dense
dual simplex on the tiny program, warm-started from the previous solve's basis.

Between contact events consecutive programs differ only in the lever arms d and the
six right-hand sides, and their optimal basis seldom changes: the check of the old basis
is then the whole solve. At a contact change or when the basis no longer holds, a few
dual simplex pivots from it reach the new optimum.

Standard form (that of :func:`..force_program.fill_paper` / ``fill_friction``): K v = 0
with K = [A, -I], v = (columns, row activities), lo <= v <= hi, every bound finite (the
``artificial`` ones stand for infinite bounds). With every variable boxed, any basis is
made dual feasible by putting each nonbasic variable on the bound its reduced cost
asks for; the dual simplex then restores primal feasibility. The answer is returned
only with an optimality certificate for the program with the artificial bounds removed
(:func:`certify`); otherwise the caller asks HiGHS.

The basis inverse is kept explicitly (at most 18 x 18 here), formed by Gauss-Jordan at
each solve and updated by one eta row operation per pivot. Leaving rows are priced by
dual steepest edge (exact weights from the inverse), entering columns by Harris's
two-pass ratio test.
"""
from __future__ import annotations

import math

import numpy as np
from numba import types

from gaitflow.blocks.kernels.jit import njit

BASIC, AT_LOWER, AT_UPPER = 0, 1, 2
NO_BASIS = -1      # status[0] after Basis.reset: start from the slack basis
OPTIMAL, SINGULAR, ITERATION_LIMIT, PRIMAL_INFEASIBLE, NOT_CERTIFIED = 0, 1, 2, 3, 4
PIVOT_TOL = 1e-7    # smallest |pivot row entry| a column may enter on
MAX_RESTARTS = 2

# The argument types of the solver's arrays (:class:`Basis`, the kernel form): the
# signatures the warm-up compiles ahead of the callers (blocks/kernels/warm_up.py).
F1, F2, F3 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1]
INDEX, STATUS = types.int64[::1], types.int8[::1]


class Basis:
    """The solver's arrays for an (n_rows x n_cols + n_rows) kernel-form program, packed
    in four arrays so that a compiled call takes few arguments: ``basic`` (n_rows),
    ``status`` (n), ``vectors`` (6, n): x, d, then the solver's scratch rows (right-hand
    side, y, pivot row, column), ``square`` (2, n_rows, n_rows): the basis inverse and
    the basis matrix being eliminated."""

    def __init__(self, n_cols, n_rows):
        n = n_cols + n_rows
        self.basic = np.empty(n_rows, dtype=np.int64)
        self.status = np.empty(n, dtype=np.int8)
        self.vectors = np.zeros((6, n))
        self.square = np.zeros((2, n_rows, n_rows))
        self.x = self.vectors[0]
        self.reset()

    def reset(self):
        """Back to the slack basis (made by the next :func:`dual_simplex`)."""
        self.status[:] = NO_BASIS


@njit(no_cpython_wrapper=True)
def slack_basis(basic, status, n_cols):
    """Every row activity basic, every column at its lower bound."""
    for i in range(basic.shape[0]):
        basic[i] = n_cols + i
    for j in range(status.shape[0]):
        status[j] = BASIC if j >= n_cols else AT_LOWER


@njit(no_cpython_wrapper=True, signature=(F2, INDEX, F2, F2))
def invert(K, basic, B, inverse):
    """inverse = K[:, basic]^-1 by Gauss-Jordan with partial pivoting; False if singular."""
    m = basic.shape[0]
    for i in range(m):
        for r in range(m):
            B[r, i] = K[r, basic[i]]
    for i in range(m):
        for j in range(m):
            inverse[i, j] = 1.0 if i == j else 0.0
    for col in range(m):
        pivot, largest = col, abs(B[col, col])
        for r in range(col + 1, m):
            if abs(B[r, col]) > largest:
                pivot, largest = r, abs(B[r, col])
        if largest < 1e-11:
            return False
        # B's columns up to col are not read again: only those after it are updated
        if pivot != col:
            for j in range(col, m):
                B[col, j], B[pivot, j] = B[pivot, j], B[col, j]
            for j in range(m):
                inverse[col, j], inverse[pivot, j] = inverse[pivot, j], inverse[col, j]
        scale = 1.0 / B[col, col]
        for j in range(col + 1, m):
            B[col, j] *= scale
        for j in range(m):
            inverse[col, j] *= scale
        for r in range(m):
            factor = B[r, col]
            if r != col and factor != 0.0:
                for j in range(col + 1, m):
                    B[r, j] -= factor * B[col, j]
                for j in range(m):
                    inverse[r, j] -= factor * inverse[col, j]
    return True


@njit(no_cpython_wrapper=True)
def _primal_values(K, basic, status, x, inverse, rhs):
    """x of the basic variables from the nonbasic ones: x_B = -B^-1 K_N x_N."""
    m = basic.shape[0]
    for r in range(m):
        rhs[r] = 0.0
    for j in range(x.shape[0]):
        if status[j] != BASIC and x[j] != 0.0:
            for r in range(m):
                rhs[r] += K[r, j] * x[j]
    for i in range(m):
        total = 0.0
        for r in range(m):
            total += inverse[i, r] * rhs[r]
        x[basic[i]] = -total


@njit(no_cpython_wrapper=True)
def _reduced_costs(K, cost, basic, inverse, d, y):
    """y = B^-T c_B and d = c - K^T y."""
    m = basic.shape[0]
    for r in range(m):
        total = 0.0
        for i in range(m):
            total += inverse[i, r] * cost[basic[i]]
        y[r] = total
    for j in range(d.shape[0]):
        d[j] = cost[j]
    for r in range(m):   # row by row (contiguous), each d[j] summed in the same order
        for j in range(d.shape[0]):
            d[j] -= K[r, j] * y[r]


@njit(inline='always')
def dual_simplex(K, cost, lo, hi, artificial, basic, status, vectors, square, max_iter,
                 primal_tol, dual_tol):
    """Solve from the given basis (from the slack basis if it is singular or NO_BASIS);
    returns (code, pivots). vectors and square are those of :class:`Basis`. On OPTIMAL,
    x = vectors[0] is a certified optimal vertex (see :func:`certified`); basic and status
    describe its basis. Each helper is called at one place only: numba compiles a
    compiled callee once on its own and LLVM optimises it again inside each caller.
    This function is inlined (numba IR) into the distributor's step, which calls it
    once: a level less of that (~0.8 s less CPU of a first run's compile)."""
    x, d = vectors[0], vectors[1]
    rhs, y, alpha, column = vectors[2], vectors[3], vectors[4], vectors[5]
    inverse, work = square[0], square[1]
    n = x.shape[0]
    if status[0] == NO_BASIS:
        slack_basis(basic, status, n - basic.shape[0])
    pivots = 0
    restarts = 0      # from the slack basis, after a singular basis or a failed certificate
    refreshed = 0     # refactorings after a ratio test found no entering column
    certifying = False
    while True:
        if not invert(K, basic, work, inverse):
            if restarts == MAX_RESTARTS:
                return SINGULAR, pivots
            restarts += 1
            certifying = False
            slack_basis(basic, status, n - basic.shape[0])
            continue
        _reduced_costs(K, cost, basic, inverse, d, y)
        if not certifying:
            for j in range(n):  # nonbasic variables onto the bound their reduced cost asks for
                s = status[j]
                if s == BASIC:
                    continue
                if lo[j] == hi[j] or d[j] > dual_tol:
                    s = AT_LOWER
                elif d[j] < -dual_tol:
                    s = AT_UPPER
                status[j] = s
                x[j] = lo[j] if s == AT_LOWER else hi[j]
        _primal_values(K, basic, status, x, inverse, rhs)
        if not certifying:
            code, more = _pivot(K, lo, hi, basic, status, x, d, inverse, alpha, column,
                                max_iter - pivots, primal_tol, dual_tol)
            pivots += more
            if code == PRIMAL_INFEASIBLE and refreshed < MAX_RESTARTS:
                refreshed += 1   # rounding in the updated inverse: refactor, go on
                continue
            if code != OPTIMAL:
                return code, pivots
            if more:   # refactor and recompute from scratch before certifying
                certifying = True
                continue
        if certified(K, lo, hi, artificial, basic, status, x, d, primal_tol, dual_tol):
            return OPTIMAL, pivots
        if restarts == MAX_RESTARTS:
            return NOT_CERTIFIED, pivots
        restarts += 1
        certifying = False
        slack_basis(basic, status, n - basic.shape[0])


@njit(no_cpython_wrapper=True, signature=(F2, F1, F1, INDEX, STATUS, F1, F1, F2, F1, F1, types.int64,
                                          types.float64, types.float64))
def _pivot(K, lo, hi, basic, status, x, d, inverse, alpha, column, max_iter, primal_tol, dual_tol):
    """Dual simplex pivots until the basic variables are within their bounds; returns
    (OPTIMAL, ITERATION_LIMIT or PRIMAL_INFEASIBLE, pivots)."""
    m = basic.shape[0]
    n = x.shape[0]
    pivots = 0
    while True:
        # leaving row: the largest infeasibility^2 / |row of B^-1|^2 (dual steepest edge)
        leave, best, to_lower = -1, 0.0, False
        for i in range(m):
            j = basic[i]
            if x[j] < lo[j] - primal_tol:
                gap, below = lo[j] - x[j], True
            elif x[j] > hi[j] + primal_tol:
                gap, below = x[j] - hi[j], False
            else:
                continue
            weight = 0.0
            for r in range(m):
                weight += inverse[i, r] * inverse[i, r]
            score = gap * gap / weight
            if score > best:
                leave, best, to_lower = i, score, below
        if leave < 0:
            return OPTIMAL, pivots
        if pivots >= max_iter:
            return ITERATION_LIMIT, pivots
        p = basic[leave]
        target = lo[p] if to_lower else hi[p]
        # pivot row alpha_j = (B^-1 K)_{leave, j}; signed so that eligible entries are
        # > 0 at a lower bound and < 0 at an upper one
        sign = -1.0 if to_lower else 1.0
        for j in range(n):
            total = 0.0
            for r in range(m):
                total += inverse[leave, r] * K[r, j]
            alpha[j] = total
        # Harris: the largest step within the dual tolerance, then the largest |alpha|
        bound_step = math.inf
        for j in range(n):
            s = status[j]
            if s == BASIC or lo[j] == hi[j]:
                continue
            a = sign * alpha[j]
            if s == AT_LOWER and a > PIVOT_TOL:
                ratio = (d[j] + dual_tol) / a
                if ratio < bound_step:
                    bound_step = ratio
            elif s == AT_UPPER and a < -PIVOT_TOL:
                ratio = (d[j] - dual_tol) / a
                if ratio < bound_step:
                    bound_step = ratio
        if bound_step == math.inf:
            return PRIMAL_INFEASIBLE, pivots
        enter, largest = -1, 0.0
        for j in range(n):
            s = status[j]
            if s == BASIC or lo[j] == hi[j]:
                continue
            a = sign * alpha[j]
            if (s == AT_LOWER and a > PIVOT_TOL) or (s == AT_UPPER and a < -PIVOT_TOL):
                if d[j] / a <= bound_step and abs(a) > largest:
                    enter, largest = j, abs(a)
        q = enter
        step = d[q] / (sign * alpha[q])
        if step < 0.0:
            step = 0.0
        for j in range(n):
            if status[j] != BASIC:
                d[j] -= step * sign * alpha[j]
        d[q] = 0.0
        d[p] = step if to_lower else -step
        # the entering column and the primal step that puts p on its bound
        for i in range(m):
            total = 0.0
            for r in range(m):
                total += inverse[i, r] * K[r, q]
            column[i] = total
        delta = (x[p] - target) / column[leave]
        for i in range(m):
            x[basic[i]] -= delta * column[i]
        x[q] += delta
        x[p] = target
        # eta update of the inverse
        scale = 1.0 / column[leave]
        for r in range(m):
            inverse[leave, r] *= scale
        for i in range(m):
            factor = column[i]
            if i != leave and factor != 0.0:
                for r in range(m):
                    inverse[i, r] -= factor * inverse[leave, r]
        basic[leave] = q
        status[q] = BASIC
        status[p] = AT_LOWER if to_lower else AT_UPPER
        pivots += 1


@njit(no_cpython_wrapper=True, signature=(F2, F1, F1, STATUS, INDEX, STATUS, F1, F1, types.float64,
                                          types.float64))
def certified(K, lo, hi, artificial, basic, status, x, d, primal_tol, dual_tol):
    """Whether x, with reduced costs d (both freshly computed from the basis), is optimal
    for the program without its artificial bounds: K x = 0 to rounding, every bound kept
    within primal_tol, and reduced costs of the right sign within dual_tol (zero at an
    artificial bound)."""
    m = basic.shape[0]
    largest = 0.0
    for j in range(x.shape[0]):
        if abs(x[j]) > largest:
            largest = abs(x[j])
        if x[j] < lo[j] - primal_tol or x[j] > hi[j] + primal_tol:
            return False
        s = status[j]
        if s == BASIC:
            if abs(d[j]) > dual_tol:
                return False
        elif lo[j] != hi[j]:
            if s == AT_LOWER and (d[j] < -dual_tol or (artificial[j] == 1 and d[j] > dual_tol)):
                return False
            if s == AT_UPPER and (d[j] > dual_tol or (artificial[j] == 2 and d[j] < -dual_tol)):
                return False
    for r in range(m):
        residual = 0.0
        for j in range(x.shape[0]):
            residual += K[r, j] * x[j]
        if abs(residual) > 1e-12 * (1.0 + largest):
            return False
    return True
