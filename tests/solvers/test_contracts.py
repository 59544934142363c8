"""The contract speed relies on (blocks.framework.block): a reader is handed the same,
unmutated object until its source's next hit. The executor's side is checked here; the
two caches that trust it show what a block that breaks it would get."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, BlockState, Port
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.framework.registry import all_blocks, lookup, register
from gaitflow.blocks.kernels.force_distributor import ForceLP
from gaitflow.diagrams.model.diagram import DiagramBuilder
from gaitflow.solvers.simulate import simulate


class Identity(Block):
    """Test-only: keeps the array it is handed at every evaluation (it reads
    the time, so it runs at every step, not at the rate of its input)."""

    inputs = (Port("u", (2,)),)
    outputs = (Port("n", ()),)
    uses_time = True
    ids: list = []

    def output(self, t, u, x, s):
        Identity.ids.append((t, u.u, u.u.copy()))
        return (float(len(Identity.ids)),)


if "test.Identity" not in all_blocks():
    register("test.Identity")(Identity)


def test_a_held_output_is_the_same_object_between_hits():
    """A ZOH at 0.1 s into a continuous-rate reader at 0.01 s: the reader sees one object
    from a hit to the next, unchanged, and a new one at each hit."""
    b = DiagramBuilder("held")
    b.add("sig", "sources.TimeTable", table=[[0.0, 0.0, 1.0], [1.0, 1.0, 3.0]])
    b.add("zoh", "discrete.ZeroOrderHold", period=0.1)
    b.add("reader", "test.Identity")
    b.connect("sig.y", "zoh.u")
    b.connect("zoh.y", "reader.u")
    b.settings = b.settings.replace(duration=0.5, step=0.01, solver="euler")
    Identity.ids.clear()
    assert simulate(b.build()).status == "ok"
    majors = {}
    for t, obj, value in Identity.ids:
        majors.setdefault(round(t / 0.01), (obj, value))   # the first evaluation of each step
    for n, (obj, value) in majors.items():
        first_obj, first_value = majors[10 * (n // 10)]
        assert obj is first_obj, n                           # the same object ...
        np.testing.assert_array_equal(value, first_value)    # ... unchanged
    assert len({id(majors[n][0]) for n in range(0, 50, 10)}) == 5   # a new object at each hit


def rigid_body():
    cls = lookup("body.RigidBody")
    pset, errors = bind_params(cls.params, {})
    assert not errors
    blk = cls("body", pset)
    blk.bind_shapes([(4, 3), (4, 3), (3,), (3,)], blk.output_shapes([]))
    return blk


def test_the_rigid_body_trusts_a_held_input_by_identity():
    """The wrench memo recognises the feet's force array by identity: a new array is read,
    the same array mutated in place is not (the violation the contract forbids)."""
    blk = rigid_body()
    s = BlockState(None, blk.make_cache(), np.random.default_rng(0))
    x = blk.initial_continuous_state()
    f = np.tile([0.0, 0.0, 30.0 * 9.81 / 4], (4, 1))
    p = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]])
    zero = np.zeros(3)
    still = blk.derivative(0.0, blk.Inputs(f, p, zero, zero), x, s)
    np.testing.assert_allclose(still[7:10], 0.0, atol=1e-12)           # weight carried: no acceleration
    pushed = f.copy()
    pushed[:, 0] = 15.0                                                  # a new array: read
    a_new = blk.derivative(0.0, blk.Inputs(pushed, p, zero, zero), x, s)
    assert a_new[7] == pytest.approx(4 * 15.0 / 30.0)
    pushed[:, 0] = 0.0                                                   # the same array, mutated:
    stale = blk.derivative(0.0, blk.Inputs(pushed, p, zero, zero), x, s)
    np.testing.assert_array_equal(stale, a_new)                          # the memo is not told
    fresh = BlockState(None, blk.make_cache(), np.random.default_rng(0))
    np.testing.assert_allclose(blk.derivative(0.0, blk.Inputs(pushed, p, zero, zero), x, fresh), still)


def test_the_force_distributor_trusts_only_read_only_ground_arrays():
    """mu and normals skip re-reading only when they are the same *read-only* arrays, so a
    mutation in place is either impossible (read-only: it raises) or seen (writable)."""
    lp = ForceLP(4, f_max=600.0)
    d = np.array([[0.3, 0.15, -0.5], [0.3, -0.15, -0.5], [-0.3, 0.15, -0.5], [-0.3, -0.15, -0.5]])
    contact = np.ones(4, bool)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    F, T = np.array([40.0, 0.0, 294.0]), np.zeros(3)
    mu = np.full(4, 0.8)
    grippy = lp.solve(F, T, d, contact, mu=mu, normals=normals)
    assert grippy.status == "optimal" and grippy.residual == pytest.approx(0.0, abs=1e-6)
    mu[:] = 0.01                                    # writable, mutated in place: read again
    slippery = lp.solve(F, T, d, contact, mu=mu, normals=normals)
    assert slippery.residual > 30.0                 # 0.01 * 294 N of friction cannot give 40 N
    frozen = copy.copy(mu)
    frozen.setflags(write=False)
    normals.setflags(write=False)
    lp.solve(F, T, d, contact, mu=frozen, normals=normals)
    with pytest.raises(ValueError, match="read-only"):
        frozen[:] = 0.8                             # the violation cannot happen silently
