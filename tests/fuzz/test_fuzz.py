"""The fuzz tier (issue 12 item 8): mutants of the shipped diagrams, creatures and
experiments go through ``gaitflow validate`` (``sweep --dry-run`` for experiments) in-process:
exit 0 or 2, no traceback, every error line located, bounded time.

A few hundred examples run by default (``-m fuzz`` selects the tier, ``-m 'not fuzz'``
skips it); tests/fuzz/campaign.py runs thousands, each in a child with time and memory limits.
"""
from __future__ import annotations

import contextlib
import importlib.util
import io
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from gaitflow.cli.main import main

_spec = importlib.util.spec_from_file_location("fuzz_mutate", Path(__file__).with_name("mutate.py"))
mutate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutate)

pytestmark = pytest.mark.fuzz
#: A bound on this thread's CPU time (the work, not how busy the machine is): the largest rough
#: terrain the limits accept (4e6 points, 1e9 filter multiply-adds) costs about 2 s alone, and CPU
#: time itself stretches on a shared machine's contended caches (a 5 s bound failed at 5.8 s in CI).
SECONDS = 10.0


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    return mutate.workspace(tmp_path_factory.mktemp("fuzz"))


def check(args: list[str]) -> tuple[int, str, float]:
    err = io.StringIO()
    t0 = time.thread_time()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            code = main(args)
        except SystemExit as exc:   # argparse
            code = exc.code
    return code, err.getvalue(), time.thread_time() - t0


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          phases=(Phase.explicit, Phase.generate),   # no shrinking: the failure shows its input
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(rng=st.randoms(use_true_random=False))
def test_mutants_of_shipped_files_get_clean_errors(ws, rng):
    args, path, data = mutate.mutant(rng, ws)
    code, err, seconds = check(args)
    found = mutate.problems(code, err)
    assert not found, f"{found} for {args}\n--- input ---\n{data[:2000]!r}\n--- stderr ---\n{err[-3000:]}"
    assert seconds < SECONDS, f"{seconds:.1f} s for {args}"


@pytest.mark.parametrize("kind", ["diagram", "creature", "experiment"])
def test_every_kind_of_file_is_mutated(ws, kind):
    assert any(k == kind for k, _ in mutate.originals(ws))
