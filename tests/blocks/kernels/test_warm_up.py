"""The first run's compile shared with a forked child (blocks/kernels/warm_up.py): the
child's kernels are loaded, not compiled, by the parent; a failed or stuck child is
stopped and its share compiled in the parent; no warm-up where it cannot help. Each case
runs in a process of its own with a fresh cache (the warm-up acts on a process's first
compile)."""
import json
import os
import subprocess
import sys
import textwrap
import time

import pytest

from gaitflow.blocks.kernels import warm_up

# The parent's record: the kernels it compiled itself (numba:compile events), its answer.
_PRELUDE = """
import json, os, sys, time
import numpy as np
from numba.core import event
compiled = []
class _Listener(event.Listener):
    def on_start(self, ev): pass
    def on_end(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__name__)
event.register("numba:compile", _Listener())
from gaitflow.blocks.kernels import warm_up
from gaitflow.blocks.kernels.force_distributor import ForceLP

def solve():
    lp = ForceLP(4, "friction", f_max=500.0)
    d = np.array([[0.3, 0.2, -0.4], [0.3, -0.2, -0.4], [-0.3, 0.2, -0.4], [-0.3, -0.25, -0.4]])
    result = lp.solve(np.array([5.0, -3.0, 200.0]), np.array([1.0, 2.0, -0.5]), d, np.ones(4, bool))
    return result.forces.tolist()
"""


def _run(tmp_path, body, warm=True, timeout=300):
    env = {k: v for k, v in os.environ.items() if "NUMBA_CACHE" not in k and k != warm_up.ENABLE}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    if not warm:
        env[warm_up.ENABLE] = "0"
    script = _PRELUDE + textwrap.dedent(body) + "\nprint(json.dumps(record))\n"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env,
                         timeout=timeout)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def _stamped(tmp_path, seconds: float = 120.0) -> bool:
    """Whether the warm-up's stamp is in the cache, waiting for it at most ``seconds``
    (the child finishes the optional kernels after its parent has ended)."""
    root = tmp_path / "cache" / "gaitflow" / "numba"
    deadline = time.monotonic() + seconds
    while not list(root.glob(f"*/{warm_up.STAMP}")):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


_SOLVE = """
start = time.perf_counter()
forces = solve()
stamp = (warm_up._cache_dir() / warm_up.STAMP).exists()
record = dict(forces=forces, compiled=compiled, stamp=stamp, seconds=time.perf_counter() - start,
              child=warm_up._State.pid)
"""


@pytest.mark.slow
def test_the_parent_loads_the_childs_kernels_and_a_second_run_compiles_nothing(tmp_path):
    cold = _run(tmp_path, _SOLVE)
    assert _stamped(tmp_path)          # once the child has compiled the optional kernels too
    assert not {"friction_step", "_pivot"} & set(cold["compiled"])   # the child's share
    assert {"invert", "certified"} <= set(cold["compiled"])       # the parent's
    again = _run(tmp_path, _SOLVE)
    assert again["compiled"] == [] and again["forces"] == cold["forces"]
    serial = _run(tmp_path / "serial", _SOLVE, warm=False)     # all compiled here, no child
    assert {"friction_step", "_pivot", "invert"} <= set(serial["compiled"])
    assert not serial["stamp"] and serial["forces"] == cold["forces"]


@pytest.mark.slow
def test_the_declared_signatures_are_those_the_callers_use(tmp_path):
    """Compiled from their declarations, the dual simplex's helpers and the step are
    what the step's compile and a solve then load: nothing is compiled twice."""
    record = _run(tmp_path, """
    from gaitflow.blocks.kernels import basis_reuse, force_distributor
    for kernel in (basis_reuse.invert, basis_reuse.certified, basis_reuse._pivot):
        kernel.compile_declared()
    force_distributor.friction_step.compile_declared()
    force_distributor.paper_step.compile_declared()
    lp_paper = ForceLP(4, "paper", f_max=500.0)
    lp_paper.solve(np.array([0, 0, 200.0]), np.zeros(3), np.ones((4, 3)), np.ones(4, bool))
    forces = solve()
    record = dict(compiled=compiled)
    """, warm=False)
    names = [name for name in record["compiled"] if name != "impl"]   # (numba's own overloads)
    assert len(names) == len(set(names)), names
    assert names[:3] == ["invert", "certified", "_pivot"] and "friction_step" in names


@pytest.mark.slow
def test_a_failed_warm_up_falls_back_to_compiling_here(tmp_path):
    record = _run(tmp_path, """
    def fail():
        raise RuntimeError("the warm-up breaks")
    warm_up.CHILD = (("__main__", "fail"),) + warm_up.CHILD
    forces = solve()
    record = dict(forces=forces, compiled=compiled, child=warm_up._State.pid,
                  stamp=(warm_up._cache_dir() / warm_up.STAMP).exists())
    """)
    reference = _run(tmp_path / "serial", _SOLVE, warm=False)
    assert "friction_step" in record["compiled"] and record["forces"] == reference["forces"]
    assert record["child"] == 0 and not record["stamp"]   # stopped and reaped; no stamp


@pytest.mark.slow
def test_a_stuck_warm_up_is_stopped_after_the_timeout(tmp_path):
    record = _run(tmp_path, """
    def hang():
        time.sleep(600)
    warm_up.CHILD = (("__main__", "hang"),) + warm_up.CHILD
    warm_up.TIMEOUT = 1.0
    start = time.perf_counter()
    forces = solve()
    record = dict(forces=forces, compiled=compiled, child=warm_up._State.pid,
                  seconds=time.perf_counter() - start)
    """)
    assert "friction_step" in record["compiled"] and record["child"] == 0
    assert record["seconds"] < 120


def test_a_warm_up_only_where_it_helps(tmp_path, monkeypatch):
    """Not when a finished warm-up left its stamp, nor in a cache this process cannot
    write (here: under a file)."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "fresh"))
    assert warm_up.cold()
    (tmp_path / "fresh" / warm_up.STAMP).touch()
    assert not warm_up.cold()
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "file" / "cache"))
    assert not warm_up.cold()


_OPTIONAL_KERNEL = '''
from numba import types
from gaitflow.blocks.kernels.jit import njit

@njit(signature=(types.float64,))
def twice(x):
    return 2.0 * x
'''

_OPTIONAL = """
sys.path.insert(0, os.environ["OPTIONAL_DIR"])
import optional_kernel
from gaitflow.blocks.kernels import jit
warm_up.OPTIONAL = (("optional_kernel", "twice"),)
forces = solve()
kernel = jit.optional(optional_kernel.twice)
record = dict(forces=forces, compiled=compiled, had=kernel is not None,
              value=None if kernel is None else kernel(1.5), child=warm_up._State.pid)
"""


@pytest.mark.slow
def test_an_optional_kernel_is_compiled_by_the_child_for_the_next_run(tmp_path, monkeypatch):
    """A cold run does without the optional kernel (its twin runs) and does not compile
    it; the child, which outlives a run shorter than its compile, leaves it in the cache
    with the stamp; the next run loads it. With the warm-up off it is compiled here."""
    (tmp_path / "optional_kernel.py").write_text(_OPTIONAL_KERNEL)
    monkeypatch.setenv("OPTIONAL_DIR", str(tmp_path))
    cold = _run(tmp_path, _OPTIONAL)
    assert not cold["had"] and "twice" not in cold["compiled"] and cold["child"]
    assert _stamped(tmp_path)       # the detached child finishes after the run
    again = _run(tmp_path, _OPTIONAL)
    assert again["had"] and again["value"] == 3.0 and again["compiled"] == []
    serial = _run(tmp_path / "serial", _OPTIONAL, warm=False)
    assert serial["had"] and "twice" in serial["compiled"] and serial["forces"] == cold["forces"]


def test_one_child_at_a_time_compiles_the_optional_kernels(tmp_path, monkeypatch):
    """The cache's warm-up lock: taken by the first, refused to the next while held."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert warm_up._lock()
    assert not warm_up._lock()


@pytest.mark.slow
def test_a_cold_run_of_the_dog_compiles_no_optional_kernel(tmp_path):
    """dog_trot on a cold cache: the optional kernels (the body controller's law, the head's
    pose, the body's own step, ...) are the child's; the run uses their twins."""
    record = _run(tmp_path, """
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.simulate import simulate
    result = simulate(load_diagram("dog_trot"), duration=0.2, progress=False)
    optional = [warm_up._resolve(item).py_func.__name__ for item in warm_up.OPTIONAL]
    record = dict(compiled=compiled, optional=optional, status=result.status)
    """)
    assert record["status"] == "ok" and len(record["optional"]) >= 3
    assert not set(record["optional"]) & set(record["compiled"]), record["compiled"]
