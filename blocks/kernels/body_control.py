"""The body controller's law (§4, eqs. 2-3) compiled: :func:`.controllers.law_on_floats`
in one call, the same floats as the plain-Python law (its one home).

Optional (:func:`.jit.optional`): a cold run uses the plain-Python law while the warm-up
child compiles this one for the runs after it.
"""
from __future__ import annotations

from numba import types

from gaitflow.blocks.kernels import controllers
from gaitflow.blocks.kernels.jit import njit

#: law(constants, heading, diagonal, gyroscopic, 26 floats) -> 17 floats (law_on_floats)
law = njit(controllers.law_on_floats, signature=(
    types.Array(types.float64, 1, "C", readonly=True), types.boolean, types.boolean, types.boolean,
    *[types.float64] * 26))
