"""body.RigidBody's parameters: the start state, inertia and gravity are finite."""
from __future__ import annotations

import math

import pytest

from gaitflow.blocks.framework.params import ParamError
from gaitflow.blocks.locomotion.body import RigidBody

PARAMS = {p.name: p for p in RigidBody.params}


@pytest.mark.parametrize("name, value", [
    ("rpy_start", [math.inf, 0.0, 0.0]),      # found by the fuzz campaign: math.cos(inf) in validate
    ("c_start", [0.0, math.inf, 0.5]),
    ("v_start", [0.0, 0.0, -math.inf]),
    ("omega_start", [math.inf, 0.0, 0.0]),
    ("gravity", [0.0, 0.0, math.inf]),
    ("inertia", [[1.0, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, 1.0]]),
])
def test_a_start_state_inertia_or_gravity_that_is_not_finite_is_a_param_error(name, value):
    with pytest.raises(ParamError, match="is not finite"):
        PARAMS[name].coerce(value)


def test_finite_values_pass_unchanged():
    assert PARAMS["rpy_start"].coerce([0.1, -0.2, 3.0]).tolist() == [0.1, -0.2, 3.0]
