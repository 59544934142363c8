"""The compiled head pose (blocks/kernels/head_pose.py) gives the plain function's floats
(its one home) to the last bit, and the head block gives the same with either."""
from __future__ import annotations

import numpy as np

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import bind_params
from gaitflow.blocks.kernels import head_pose
from gaitflow.blocks.kernels import rigid_body as rb
from gaitflow.blocks.locomotion import kinematics
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file

DOG = creature_to_dict(parse_creature(load_file(shipped.path("creatures") / "dog.yaml")))


def head_block(**params) -> kinematics.HeadNeckTail:
    pset, errors = bind_params(kinematics.HeadNeckTail.params, {"creature": DOG, **params})
    assert not errors, errors
    blk = kinematics.HeadNeckTail("head", pset)
    blk.bind_shapes([(3,), (3, 3), (), (3,)], [(5,), (3,), (3,), (5, 3)])
    return blk


def _compiled(kernel):
    """jit.optional as on a warm cache: the kernel compiled (here, if the cache lacks it)."""
    kernel.compile_declared()
    return kernel


def test_the_compiled_pose_gives_the_plain_functions_floats():
    compiled = _compiled(head_pose.pose)
    rng = np.random.default_rng(4)
    for _ in range(500):
        shape = rng.uniform(-1.0, 1.0, 19)
        R = rb.rpy_to_rotmat(*rng.uniform(-3, 3, 3))
        c = rng.uniform(-5, 5, 3)
        args = rng.uniform(-2.0, 2.0, 3).tolist() + [float(rng.uniform(0, 100))]
        want, got = np.empty(head_pose.SIZE), np.full(head_pose.SIZE, np.nan)
        head_pose.head_pose_into(tuple(shape.tolist()), R, c, *args, want)
        readonly = shape.copy()
        readonly.setflags(write=False)
        compiled(readonly, R, c, *args, got)
        assert got.tobytes() == want.tobytes()


def test_the_head_block_gives_the_same_with_the_plain_pose(monkeypatch):
    monkeypatch.setattr(kinematics.jit, "optional", _compiled)      # as on a warm cache
    fast = head_block(head_noise=0.3)
    monkeypatch.setattr(kinematics.jit, "optional", lambda kernel: None)   # as on a cold one
    plain = head_block(head_noise=0.3)
    assert plain._pose is head_pose.head_pose_into and fast._pose is not head_pose.head_pose_into
    rng = np.random.default_rng(9)
    for _ in range(50):
        u = fast.Inputs(c=rng.uniform(-2, 2, 3), R=rb.rpy_to_rotmat(*rng.uniform(-1, 1, 3)), look=False,
                        target=np.zeros(3))
        d = {"noise": float(rng.normal()), "look_angles": tuple(rng.uniform(-1, 1, 2).tolist())}
        t = float(rng.uniform(0, 20))
        outs = [blk.output(t, u, None, BlockState(dict(d), None, None)) for blk in (fast, plain)]
        for a, b in zip(*outs):
            assert a.shape == b.shape and a.tobytes() == b.tobytes()
