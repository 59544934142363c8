"""The log converts its rows a batch at a time into exactly what writing each row into its
array gives (values, dtypes, broadcasts, errors), grows past its first size, and keeps a
logged discrete state as it was at the step even when its block changes it in place."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gaitflow.blocks.framework.block import Block, Port, SampleTime, State
from gaitflow.blocks.framework.registry import all_blocks, register
from gaitflow.diagrams.model.diagram import DiagramBuilder, Endpoint
from gaitflow.solvers.signal_log import BATCH, SignalLog
from gaitflow.solvers.simulate import simulate


class Points:
    """What SignalLog reads of a compiled system: the log points and their dtypes."""

    def __init__(self, shapes, dtypes):
        self.log_points = [(f"s{k}", Endpoint("b", f"s{k}"), shape) for k, shape in enumerate(shapes)]
        self.log_dtypes = dtypes


def row_by_row(shapes, dtypes, rows):
    arrays = [np.zeros((len(rows),) + shape, dtype=dt) for shape, dt in zip(shapes, dtypes)]
    for r, row in enumerate(rows):
        for arr, value in zip(arrays, row):
            arr[r] = value
    return arrays


def logged(shapes, dtypes, rows, size=4):
    log = SignalLog(Points(shapes, dtypes), size)
    for row in rows:
        log.add(row)
        if len(log.pending) >= 7:   # batches of several lengths
            log.flush()
    return list(log.signals().values())


def test_a_batch_gives_what_writing_each_row_gives():
    """Floats, ints and bools into float, int and bool signals; numbers, numpy scalars,
    0-d arrays, lists, arrays of other dtypes, strided views, a scalar and a (1, 3) row
    that broadcast (these written row by row), a float into an int signal; past the
    log's first size (4 rows), over several batches."""
    rng = np.random.default_rng(3)
    shapes = [(), (3,), (4, 3), (), (2,), (3,)]
    dtypes = [float, float, float, np.int64, bool, float]
    rows = []
    for n in range(40):
        v = rng.normal(size=3)
        scalar = [float(n) / 3, np.float64(n) / 7, np.array(n / 9), n, True][n % 5]
        vector = [v, v.tolist(), v.astype(np.float32), np.arange(3) * n, np.array([[1.0, n, 2.0]]),
                  np.repeat(v, 2)[::2], 0.5 * n][n % 7]
        ints = [n, np.int32(n), True, 2.0 * n + 0.5][n % 4]   # a float into an int signal: truncated
        flags = [np.array([n % 2 == 0, True]), [0, 1], np.array([0.0, 2.5])][n % 3]
        rows.append((scalar, vector, rng.normal(size=(4, 3)), ints, flags, v))
    for ours, theirs in zip(logged(shapes, dtypes, rows), row_by_row(shapes, dtypes, rows)):
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        np.testing.assert_array_equal(ours, theirs)
    # the same numbers as the row writes, whichever path: the vector's broadcast scalar rows
    np.testing.assert_array_equal(logged(shapes, dtypes, rows)[1][6], [3.0, 3.0, 3.0])


@pytest.mark.parametrize("value, error", [(math.nan, ValueError), (None, TypeError), ([1.0, 2.0], ValueError)])
def test_what_a_row_write_refuses_the_log_refuses(value, error):
    """A NaN or None into an int signal, a vector that does not fit the row: the error of
    the row write (a batch would have cast the NaN to some integer)."""
    shapes, dtypes = [(), (3,)], [np.int64, float]
    rows = [(1, np.zeros(3)), (2, np.ones(3))]
    rows.append((3, value) if isinstance(value, list) else (value, np.zeros(3)))
    with pytest.raises(error):
        row_by_row(shapes, dtypes, rows)
    with pytest.raises(error):
        logged(shapes, dtypes, rows)


def test_a_long_run_flushes_in_batches_and_grows():
    """A run of many batches, logged from a first size of one row: every row kept."""
    b = DiagramBuilder("ramp")
    b.add("r", "sources.Ramp", height=1.0, duration=1.0)
    b.log("r.y")
    b.settings = b.settings.replace(duration=3 * BATCH * 0.001 + 0.0005, step=0.001)
    d = b.build()
    r = simulate(d)
    n = 3 * BATCH + 1
    assert len(r.t) == n and r["r.y"].shape == (n,)
    np.testing.assert_allclose(r["r.y"], np.minimum(np.arange(n) * 0.001, 1.0), atol=1e-12)


class Counts(Block):
    """Test-only: a counter whose update changes its state array in place (allowed for
    a block's own state) and returns the same dict."""

    outputs = (Port("y", ()),)
    discrete_states = (State("count", (2,)),)

    def sample_time(self):
        return SampleTime(0.01)

    def initial_discrete_state(self):
        return {"count": np.zeros(2)}

    def output(self, t, u, x, s):
        return (float(s.d["count"][0]),)

    def update(self, t, u, x, s):
        s.d["count"] += 1.0
        return s.d


if "test.Counts" not in all_blocks():
    register("test.Counts")(Counts)


def test_a_logged_state_is_its_value_at_the_step():
    """The state's value at each logged step before that step's update, though the block
    changes the array in place afterwards."""
    b = DiagramBuilder("counts")
    b.add("c", "test.Counts")
    b.log("c.count")
    b.log("c.y")
    b.settings = b.settings.replace(duration=0.05, step=0.01)
    r = simulate(b.build())
    assert r.status == "ok", r.message
    np.testing.assert_array_equal(r["c.count"], np.repeat(np.arange(6.0)[:, None], 2, axis=1))
    np.testing.assert_array_equal(r["c.y"], np.arange(6.0))


def test_scalars_into_a_vector_signal_are_broadcast_row_by_row():
    """A batch of three scalars for a 3-vector: each row is its scalar three times (one
    conversion of the batch would have the shape of the rows and be wrong)."""
    ours = logged([(3,)], [float], [(1.0,), (2.0,), (3.0,)])[0]
    np.testing.assert_array_equal(ours, [[1.0] * 3, [2.0] * 3, [3.0] * 3])


def test_values_held_over_rows_are_logged_as_row_writes_give():
    """The same objects over runs of rows (a sampled block's held outputs): float and
    int arrays, a list, a (1, 3) row that broadcasts, in runs of 1 to 5 rows; and a
    column whose first rows repeat and whose later ones do not."""
    rng = np.random.default_rng(5)
    kinds = [lambda: rng.normal(size=3), lambda: np.arange(3) * 2, lambda: rng.normal(size=3).tolist(),
             lambda: rng.normal(size=(1, 3))]
    rows, held = [], None
    for n in range(60):
        if n % (1 + n % 5) == 0 or held is None:
            held = kinds[(n // 3) % len(kinds)]()
        rows.append((held, held if n < 20 else rng.normal(size=3)))
    shapes, dtypes = [(3,), (3,)], [float, float]
    for batch in (12, 60):
        log = SignalLog(Points(shapes, dtypes), 4)
        for row in rows:
            log.add(row)
            if len(log.pending) >= batch:
                log.flush()
        for ours, theirs in zip(log.signals().values(), row_by_row(shapes, dtypes, rows)):
            np.testing.assert_array_equal(ours, theirs)
