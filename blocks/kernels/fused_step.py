"""Compiled fixed steps of a block's own continuous state (Block.fused_step): the whole
integrator step in one call where the block's inputs are held over it.

Had through jit.optional (listed in warm_up.OPTIONAL): the integrator's own step is the
plain-Python twin, the same bits. Not in kernels.plant: the warm-up child is forked during
that module's import (its first compile), so it could not reach a kernel defined there.
"""
from __future__ import annotations

import numpy as np
from numba import types

from gaitflow.blocks.kernels import rigid_body
from gaitflow.blocks.kernels.jit import njit

_IN1 = types.Array(types.float64, 1, "A", readonly=True)
_OUT1 = types.Array(types.float64, 1, "C")

_derivative = njit(rigid_body.derivative_into, no_cpython_wrapper=True)


@njit(signature=(_IN1, _IN1, _IN1, types.float64, _IN1, _OUT1))
def body_rk4(x, wrench, k, h, k1, out):
    """One RK4 step of the rigid body's 13 states over h (§4) into out, the wrench held,
    from k1 = x_dot at x: integrators.RK4.step with :func:`rigid_body.derivative_into` as
    f, every operation in its order (the same bits): each stage at k h/2 + x (k h + x for
    the last), then x + (h/6) (2 (k2 + k3) + k1 + k4) with 2 s as s + s."""
    h2, h6 = 0.5 * h, h / 6.0
    work = np.empty(52)
    y, k2, k3, k4 = work[0:13], work[13:26], work[26:39], work[39:52]
    for i in range(13):
        y[i] = k1[i] * h2 + x[i]
    _derivative(y, wrench, k, k2)
    for i in range(13):
        y[i] = k2[i] * h2 + x[i]
    _derivative(y, wrench, k, k3)
    for i in range(13):
        y[i] = k3[i] * h + x[i]
    _derivative(y, wrench, k, k4)
    for i in range(13):
        s = k2[i] + k3[i]
        s = s + s
        s = s + k1[i]
        s = s + k4[i]
        s = s * h6
        out[i] = s + x[i]
