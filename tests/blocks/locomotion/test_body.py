"""body.RigidBody: its parameters (the start state, inertia and gravity are finite), and
its compiled outputs and derivative on the arrays a diagram may wire in."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.blocks.framework.params import ParamError, bind_params
from gaitflow.blocks.kernels.rigid_body import quat_to_rotmat, rotmat_to_rpy, rpy_to_quat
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


# ---- the compiled plant (kernels.plant) -------------------------------------------------
def _body():
    pset, errors = bind_params(RigidBody.params, {"inertia": [[0.8, 0.05, 0.02], [0.05, 1.2, -0.03],
                                                              [0.02, -0.03, 1.9]]})
    assert not errors
    blk = RigidBody("body", pset)
    blk.bind_shapes([(4, 3), (4, 3), (3,), (3,)], blk.output_shapes([]))
    return blk, BlockState(None, blk.make_cache(), np.random.default_rng(0))


def test_the_outputs_are_the_state_read_out_and_do_not_alias_it():
    blk, s = _body()
    x = np.r_[0.1, 0.2, 0.5, rpy_to_quat(0.1, -0.2, 2.0), 1.0, 0.5, 0.0, 0.3, -0.1, 0.2]
    c, c_dot, rpy, omega, R = blk.output(0.0, None, x, s)
    np.testing.assert_array_equal(R, quat_to_rotmat(x[3:7]))
    np.testing.assert_allclose(rpy, [0.1, -0.2, 2.0], atol=1e-15)
    np.testing.assert_allclose(rpy, rotmat_to_rpy(R), atol=1e-15)
    x[:] = 0.0                                                   # the integrator's next state
    np.testing.assert_array_equal(np.r_[c, c_dot, omega], [0.1, 0.2, 0.5, 1.0, 0.5, 0.0, 0.3, -0.1, 0.2])


def test_at_gimbal_lock_the_output_takes_the_kernels_convention():
    blk, s = _body()
    x = np.r_[0.0, 0.0, 0.5, rpy_to_quat(0.3, math.pi / 2, 0.2), np.zeros(6)]
    _, _, rpy, _, R = blk.output(0.0, None, x, s)
    assert rpy.tolist() == list(rotmat_to_rpy(R))
    assert rpy[0] == 0.0 and rpy[1] == pytest.approx(math.pi / 2)   # roll 0, the rotation in yaw


def test_the_derivative_takes_integer_and_strided_feet_arrays():
    blk, s = _body()
    x = blk.initial_continuous_state()
    f = np.array([[10.0, 0.0, 80.0], [0.0, -5.0, 70.0], [3.0, 0.0, 60.0], [0.0, 0.0, 75.0]])
    p = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]])
    zero = np.zeros(3)
    want = blk.derivative(0.0, blk.Inputs(f, p, zero, zero), x, s)
    assert want[7] == pytest.approx(13.0 / 30.0) and want[11] != 0.0    # pushed forward, pitched
    wide = np.zeros((4, 6))
    wide[:, ::2] = p
    for f_in, p_in in ((f.astype(int), p), (f, wide[:, ::2]), (np.asfortranarray(f), p)):
        fresh = BlockState(None, blk.make_cache(), None)
        np.testing.assert_array_equal(blk.derivative(0.0, blk.Inputs(f_in, p_in, zero, zero), x, fresh), want)


# ---- the body's own RK4 step (Block.fused_step, kernels.fused_step) -----------------------
def _paths(monkeypatch, compiled: bool):
    """The body's step compiled (the kernel, compiled here if the cache lacks it) or not
    (as on a cold cache: the integrator's step)."""
    from gaitflow.blocks.kernels import fused_step
    from gaitflow.blocks.locomotion import body
    kernel = fused_step.body_rk4
    if compiled:
        kernel.compile_declared()
    monkeypatch.setattr(body, "_rk4_kernel", lambda: kernel if compiled else None)


def _run(name, monkeypatch, compiled, duration):
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.simulate import simulate
    _paths(monkeypatch, compiled)
    diagram = load_diagram(name)
    system = CompiledSystem(diagram)
    assert (system.own_step("rk4") is not None) == compiled
    return simulate(diagram, duration=duration, system=system, progress=False)


def _same(a, b):
    assert a.status == b.status == "ok", (a.message, b.message)
    assert set(a.signals) == set(b.signals)
    for key in a.signals:
        if not key.endswith("solve_time"):    # a wall-clock reading
            assert a[key].tobytes() == b[key].tobytes(), key
    assert (a.steps, a.nfev, a.block_evaluations) == (b.steps, b.nfev, b.block_evaluations)


@pytest.mark.parametrize("name", ["dog_trot", "dog_pursuit"])
def test_a_run_with_the_compiled_step_is_the_run_without_it_to_the_bit(name, monkeypatch):
    _same(_run(name, monkeypatch, True, 1.5), _run(name, monkeypatch, False, 1.5))


def test_a_steered_session_with_the_compiled_step_is_the_one_without_it(monkeypatch):
    """In slices, with a command and the body's mass changed between them (the new body's
    step from then on)."""
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.session import Session
    runs = []
    for compiled in (True, False):
        _paths(monkeypatch, compiled)
        s = Session(load_diagram("dog_live"))
        assert (s.stepper.own is not None) == compiled
        s.advance_to(0.3)
        s.set_input("command.throttle", 1.0)
        s.advance_to(0.8)
        s.set("body.mass", 33.0)
        assert (s.stepper.own is not None) == compiled
        s.advance_to(1.3)
        runs.append(s.result())
    _same(*runs)
