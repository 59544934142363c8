"""The compiled gait step (blocks/kernels/gait_step.py) against its twin, the plain-Python
update of gait.GaitController: the same states, outputs and events to the last bit, step
by step (turns, gait changes, slips, jams, standing, 4 to 8 legs) and over whole runs;
replays, copies and states set from outside; inputs the kernel does not take."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from gaitflow.blocks.kernels import gait_step, warm_up
from gaitflow.blocks.locomotion import gait
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.gait import JAMMED, LIFT, PLACE, STANCE, GaitController
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.loader import load_diagram
from gaitflow.diagrams.model.yamlio import load_file
from gaitflow.solvers.simulate import simulate

H = 1.0 / 256


def creature(name):
    return creature_to_dict(parse_creature(load_file(shipped.path("creatures", f"{name}.yaml"))))


def still(n):
    return dict(c=np.array([0.0, 0.0, 0.5]), c_dot=np.zeros(3), rpy=np.zeros(3), omega=np.zeros(3),
                v_d=np.zeros(2), slip=np.zeros(n, bool), f_cmd=np.zeros((n, 3)))


@pytest.fixture
def kernel():
    """The compiled step, as gait.compiled_step has it: for its declared signature alone
    (compiled here if the cache does not have it yet)."""
    step = gait_step.gait_step
    if not step.signatures:
        step.compile_declared()
    step.disable_compile()
    return step


@pytest.fixture
def paths(kernel, monkeypatch):
    """make(compiled, build, ...): build(...) (a block, a diagram) with the compiled step
    or without it (as on a cold cache)."""
    def make(compiled, build, *args, **kw):
        monkeypatch.setattr(gait, "compiled_step", (lambda: kernel) if compiled else (lambda: None))
        return build(*args, **kw)
    return make


def stepper(blocks, wired, **params):
    """A gait controller (period H) and its state across updates."""
    return blocks.Stepper(blocks.build("gait.GaitController", wired, period=H, **params))


def assert_same_output(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray)
            assert (x.dtype, x.shape, x.flags.writeable) == (y.dtype, y.shape, y.flags.writeable)
            assert x.tobytes() == y.tobytes()          # (bit for bit: -0.0 and nan too)
        else:
            assert type(x) is type(y) and x == y


def assert_same_state(a, b, exact=True):
    """Every entry the same: as Python values (floats' reprs are exact), or, not
    ``exact``, as arrays of floats to the bit."""
    assert a.keys() == b.keys()
    for key in a:
        if exact:
            assert repr(a[key]) == repr(b[key]), key
        else:
            assert np.asarray(a[key], float).tobytes() == np.asarray(b[key], float).tobytes(), key


def wander(k, n, rng):
    """Inputs of step k: a body speeding up from a walk to a trot (and back), turning,
    shoved sideways at steps 300 and 600 (the planted feet jam), feet slipping at random."""
    speed = 0.3 + 2.0 * k / 800 if k < 800 else 2.3 - 2.0 * (k - 800) / 400
    yaw = 0.4 * math.sin(k * H)
    c_dot = np.array([speed * math.cos(yaw), speed * math.sin(yaw), 0.0])
    return dict(c_dot=c_dot, rpy=np.array([0.02, -0.03, yaw]), omega=np.array([0.1, -0.2, 0.4 * math.cos(k * H)]),
                v_d=0.9 * c_dot[:2], slip=rng.random(n) < 0.1, f_cmd=rng.normal(0.0, 50.0, (n, 3)))


@pytest.mark.parametrize("name, params", [
    ("dog", {}), ("dog", {"start_gait": 1}), ("dog", {"stand_speed": 0.5}), ("dog", {"k_sway": 0.0}),
    ("horse", {}), ("spider", {}), ("hexapod", {"slide_speed": 0.0}),
])
def test_step_by_step_the_compiled_step_is_its_twin_to_the_bit(blocks, paths, name, params):
    """Both paths from the same inputs: the same state (every float's bits), outputs (values,
    dtypes, shapes, read-only) and jam messages at each of 1200 steps, through a change of
    gait and back, turns, slips, jams and (stand_speed) standing."""
    legs = creature(name)
    n = len(legs["legs"])
    fast, twin = (paths(compiled, stepper, blocks, still(n), creature=legs, jam_recovery_time=32 * H, **params)
                  for compiled in (True, False))
    assert not fast.state.cache.python and twin.state.cache.python
    rng_inputs = np.random.default_rng(5)
    c = np.array([0.0, 0.0, 0.5])
    seen, betas = set(), set()
    for k in range(1200):
        u = wander(k, n, rng_inputs)
        c = c + H * u["c_dot"]
        if k in (300, 600):
            c = c + [0.0, 0.25, 0.0]
        u["c"] = c
        assert_same_output(fast.output(**u), twin.output(**u))
        a, b = fast.update(**u), twin.update(**u)
        assert_same_state(a, b)
        seen.update(a["state"])
        betas.add(a["beta"])
    assert fast.events == twin.events
    assert not fast.state.cache.python                 # the compiled step ran throughout
    assert seen == {STANCE, LIFT, PLACE, JAMMED} and a["jam_count"] > 0
    assert any(b % 1.0 for b in betas) and len(fast.events) > 0


@pytest.mark.parametrize("name", ["dog_walk", "dog_trot", "dog_ice", "dog_walk_trot", "dog_turn", "dog_live",
                                  "spider_walk", "hexapod_tripod"])
def test_a_run_with_the_compiled_step_is_a_run_with_its_twin(paths, monkeypatch, name):
    """Whole runs (the first run on a cold cache takes the twin, the next the kernel):
    every logged signal and event the same to the bit; the twin not called at all."""
    python_steps = []
    update = GaitController._update_python
    monkeypatch.setattr(GaitController, "_update_python",
                        lambda self, *args: python_steps.append(1) or update(self, *args))
    runs, twin_steps = [], []
    for compiled in (True, False):
        python_steps.clear()
        runs.append(simulate(paths(compiled, load_diagram, name), duration=3.0, progress=False))
        twin_steps.append(len(python_steps))
    assert twin_steps[0] == 0 and twin_steps[1] > 500
    fast, twin = runs
    assert fast.status == twin.status == "ok"
    assert fast.events == twin.events
    for key, value in twin.signals.items():
        if not key.endswith("solve_time"):            # (a wall-clock reading)
            assert np.asarray(fast.signals[key]).tobytes() == np.asarray(value).tobytes(), key


def test_a_replayed_or_copied_state_steps_as_the_twin_does(blocks, paths):
    """A step again from the state before (as benchmarks replay a step), a copied state
    (a snapshot) and a state set from outside (linearize: new entries) step to the twin's
    answer; each copy goes on as the original."""
    legs = creature("dog")
    fast, twin = (paths(compiled, stepper, blocks, still(4), creature=legs) for compiled in (True, False))
    rng = np.random.default_rng(3)
    u = dict(still(4), c_dot=np.array([0.5, 0.05, 0.0]), v_d=np.array([0.6, 0.0]))
    for _ in range(150):
        fast.update(**u), twin.update(**u)
    before = fast.state.d
    again = [fast.block.update(fast.t, blocks.inputs(fast.block, **u), None, fast.state) for _ in range(3)]
    expected = twin.block.update(twin.t, blocks.inputs(twin.block, **u), None, twin.state)
    for d in again:
        assert_same_state(d, expected)
        assert fast.state.d is before
    copied = copy.deepcopy(fast.state)          # a snapshot: the same memo, copied with it
    other = blocks.Stepper(fast.block)
    other.state, other.t, other.k = copied, fast.t, fast.k
    for _ in range(200):
        u["slip"] = rng.random(4) < 0.2
        u["f_cmd"] = rng.normal(0.0, 30.0, (4, 3))
        a, b, c = fast.update(**u), other.update(**u), twin.update(**u)
        assert_same_state(a, c)
        assert_same_state(b, c)
        assert_same_output(fast.output(**u), twin.output(**u))
    # set from outside: another dict whose entries are arrays (linearize's perturbations)
    for one in (fast, twin):
        d = dict(one.state.d)
        d["foot"] = np.array(d["foot"]) + [0.001, -0.002, 0.0]
        d["mid"] = np.array(d["mid"], float)
        d["phi"] = d["phi"] + 1e-7
        d["waited"] = 1e-9
        one.state.d = d
    assert_same_output(fast.output(**u), twin.output(**u))
    assert_same_state(fast.update(**u), twin.update(**u), exact=False)   # (the twin keeps the arrays' rows)
    assert_same_output(fast.output(**u), twin.output(**u))
    for _ in range(50):
        assert_same_state(fast.update(**u), twin.update(**u), exact=False)
        assert_same_output(fast.output(**u), twin.output(**u))
    assert not fast.state.cache.python


def test_inputs_the_kernel_does_not_take_go_to_the_twin(blocks, paths):
    """Unwired slip and f_cmd (their defaults: a 0-d array and a float), integer positions:
    the plain-Python update for the run, the same answers."""
    legs = creature("dog")
    u = dict(still(4), c_dot=np.array([0.5, 0.0, 0.0]), v_d=np.array([0.6, 0.0]))
    for changed in ({"slip": np.asarray(False), "f_cmd": 0.0}, {"c": np.array([0, 0, 1])}):
        inputs = dict(u, **changed)
        fast, twin = (paths(compiled, stepper, blocks, still(4), creature=legs) for compiled in (True, False))
        for _ in range(100):
            assert_same_state(fast.update(**inputs), twin.update(**inputs))
            assert_same_output(fast.output(**inputs), twin.output(**inputs))
        assert fast.state.cache.python


def test_the_kernel_is_optional_and_compiled_for_what_the_block_gives_it(blocks, kernel):
    """The warm-up compiles it for the next run (a cold run uses the twin); the declared
    signature is the one the block's calls take (compiling is off once it is had: a call
    of other types would go to the twin)."""
    assert ("gaitflow.blocks.kernels.gait_step", "gait_step") in warm_up.OPTIONAL
    assert gait.compiled_step() is kernel and gait.compiled_step() is kernel
    dog = stepper(blocks, still(4), creature=creature("dog"))
    for _ in range(10):
        dog.update(**still(4))
    assert not dog.state.cache.python
    assert len(kernel.signatures) == 1 and tuple(kernel.signatures[0]) == tuple(kernel.declared)
