"""The compiled body control law (blocks/kernels/body_control.py) gives the plain-Python
law's floats (controllers.law_on_floats, its one home) to the last bit, for every switch
and for angle errors that need wrapping; the block gives the same with either."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.kernels import body_control, jit
from gaitflow.blocks.kernels import controllers as ctl
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.blocks.locomotion import control

_Q = rb.rpy_to_rotmat(0.4, -0.2, 0.9)
INERTIAS = (np.diag([0.38, 1.83, 1.76]), _Q @ np.diag([0.5, 2.0, 2.2]) @ _Q.T)


@pytest.mark.parametrize("inertia", INERTIAS, ids=("diagonal", "full"))
def test_the_compiled_law_gives_the_plain_laws_floats(inertia):
    law = ctl.BodyControlLaw(27.0, inertia, ctl.ControllerGains.make((0.7, 0.8, 0.707, 0.6, 0.9, 0.5),
                                                                      (3.0, 2.5, 3.14, 4.0, 5.0, 2.0)))
    compiled = _compiled(body_control.law)
    rng = np.random.default_rng(5)
    for flags in itertools.product((False, True), repeat=3):
        for _ in range(300):
            args = rng.uniform(-2.0, 2.0, 26)
            args[[8, 9, 10, 2, 18, 19]] *= rng.choice([1.0, 4.0])    # roll, pitch, yaw and their goals past pi
            args = args.tolist()
            want = ctl.law_on_floats(law.constants, *flags, *args)
            assert compiled(law.constants_array, *flags, *args) == want
            assert jit.entry(compiled)(law.constants_array, *flags, *args) == want


def _compiled(kernel):
    """jit.optional as on a warm cache: the kernel compiled (here, if the cache lacks it)."""
    kernel.compile_declared()
    return kernel


def test_the_block_gives_the_same_with_the_plain_law(monkeypatch):
    def make():
        pset, errors = bind_params(control.BodyController.params, {"mass": 27.0, "period": 0.005})
        assert not errors
        return control.BodyController("controller", pset)

    monkeypatch.setattr(control.jit, "optional", _compiled)      # as on a warm cache
    fast = make()
    monkeypatch.setattr(control.jit, "optional", lambda kernel: None)   # as on a cold one
    plain = make()
    assert plain._law is ctl.law_on_floats and fast._law is not ctl.law_on_floats
    rng = np.random.default_rng(2)
    for _ in range(50):
        u = fast.Inputs(v_d=rng.uniform(-2, 2, 2), yaw_d=float(rng.uniform(-3, 3)), height_d=0.5,
                        c=rng.uniform(-1, 1, 3), c_dot=rng.uniform(-1, 1, 3), rpy=rng.uniform(-3, 3, 3),
                        omega=rng.uniform(-1, 1, 3), ground_height=0.1, roll_d=0.0, pitch_d=0.1,
                        a_d=rng.uniform(-1, 1, 2), yaw_rate_d=float(rng.uniform(-1, 1)))
        z = tuple(rng.uniform(-1, 1, 2).tolist())
        outs = [blk.output(0.0, u, None, BlockState({"z": z}, blk.make_cache(), None)) for blk in (fast, plain)]
        for a, b in zip(*outs):
            assert a.tobytes() == b.tobytes()
