"""The block model's declarations: inputs as a namedtuple of the ports, and declared
discrete state checked against what ``initial_discrete_state`` returns."""
from __future__ import annotations

import inspect

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State, input_tuple
from gaitflow.blocks.framework.params import Param, ParamError, bind_params
from gaitflow.blocks.framework.registry import all_blocks, lookup


class Held(Block):
    """Test-only: a sampled block whose state ``d`` is set by a parameter."""

    type_name = "test.Held"
    params = (Param("n", "int", 2, "size"), Param("bad", "str", "", "what to get wrong"))
    inputs = (Port("a", ()), Port("b", ("n",)), Port("c_d", (), default=0.0))
    outputs = (Port("y", ("n",)),)
    discrete_states = (State("memory", ("n",), doc="the last b"), State("count", (), "int"))
    feedthrough = False

    def sample_time(self):
        return SampleTime(0.1)

    def initial_discrete_state(self):
        bad, n = self.p.bad, self.p.n
        d = {"memory": np.zeros(n + (bad == "shape")), "count": np.array(0.5 if bad == "dtype" else 0)}
        if bad == "missing":
            del d["count"]
        if bad == "extra":
            d["other"] = 1.0
        return None if bad == "none" else d


def held(**params) -> Held:
    pset, errors = bind_params(Held.params, params)
    assert not errors
    blk = Held("h", pset)
    blk.bind_shapes([(), (blk.p.n,), ()], [(blk.p.n,)])
    return blk


def test_inputs_are_a_namedtuple_of_the_ports():
    blk = held()
    u = blk.Inputs(1.0, np.arange(2.0), 0.5)
    assert u._fields == ("a", "b", "c_d")
    assert (u.a, u.c_d) == (1.0, 0.5) and u[0] == 1.0 and u[2] == 0.5   # by name and by position
    a, b, c = u
    assert b is u.b
    assert isinstance(u, tuple) and held().Inputs is blk.Inputs        # one class per type and ports


def test_an_input_that_is_no_field_name_is_read_by_position():
    Fn = lookup("math.Function")
    pset, errors = bind_params(Fn.params, {"expr": "x + y", "input_names": ["x", "y"]})
    assert not errors
    u = Fn("f", pset).Inputs(1.0, 2.0)
    assert (u.x, u.y) == (1.0, 2.0)
    v = input_tuple("test.Odd", ("lambda", "ok"))(1, 2)   # a keyword: renamed, positional only
    assert v[0] == 1 and v.ok == 2


def test_declared_state_gets_its_shape():
    assert held(n=3).state_shapes == {"memory": (3,), "count": ()}


@pytest.mark.parametrize("bad, message", [
    ("shape", r"'memory' has shape \(3,\), declared \(2,\)"),
    ("dtype", r"'count' is float64, declared int"),
    ("missing", r"missing count"),
    ("extra", r"undeclared other"),
    ("none", r"declares discrete state memory, count but its initial_discrete_state is None"),
])
def test_initial_state_that_does_not_match_the_declaration_is_refused(bad, message):
    with pytest.raises(ParamError, match=message):
        held(bad=bad)


def test_a_state_may_not_share_a_name_with_a_port():
    class Clash(Held):
        discrete_states = (State("y", ("n",)),)

    pset, _ = bind_params(Clash.params, {})
    with pytest.raises(ParamError, match="discrete state 'y' has the name of a port"):
        Clash("c", pset)


def test_every_block_with_discrete_state_declares_it():
    """Every registered block that overrides initial_discrete_state declares its state
    (per class, or per instance through declare_states)."""
    for name, cls in all_blocks().items():
        if "initial_discrete_state" in {k for c in inspect.getmro(cls)[:-2] for k in vars(c)}:
            declares = cls.discrete_states or any("declare_states" in vars(c) for c in inspect.getmro(cls)[:-2])
            assert declares, f"{name} has discrete state but declares none"


def test_a_former_type_name_still_works_and_resolves_to_the_file_named_by_its_prefix():
    from gaitflow.blocks.framework.registry import ALIASES, all_blocks, lookup
    cls = lookup("gait.LegKinematics")
    assert cls is lookup("kinematics.LegKinematics") and cls.type_name == "kinematics.LegKinematics"
    assert cls.__module__.endswith(".kinematics")
    assert ALIASES["gait.HeadNeckTail"] == "kinematics.HeadNeckTail"
    # every registered prefix names the file it lives in (library chapters and locomotion alike)
    for name, block in all_blocks().items():
        if not name.startswith("test."):
            assert block.__module__.rsplit(".", 1)[-1] == name.split(".")[0], (name, block.__module__)
