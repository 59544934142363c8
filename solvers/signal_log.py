"""The log of a run: every logged signal in one preallocated array (docs/design.md §8).

A major step hands its row to :attr:`SignalLog.add` as one tuple of the values
themselves, not copies: a block never changes a value after returning it
(blocks/framework/block.py), so the reference keeps the value of that step. The rows
wait in a list and are converted :data:`BATCH` at a time, one numpy conversion per
signal: a float costs 0.03 us there against 0.5 us written into its row one by one, a
small array 0.2-0.3 against 0.35-0.45 us, an array held over rows (the same object)
converted once. Whatever the batch conversion would not
give exactly as the row-by-row writes did (a value of another shape that broadcasts, a
float into an int signal) is written row by row, with the same result and errors.
"""
from __future__ import annotations

from itertools import compress
from operator import is_, is_not

import numpy as np

BATCH = 256   # rows converted at a time: what waits, referenced, between conversions
PROBE = 8     # the pairs of rows looked at for repeated values

#: the kinds of numpy value a signal's array takes in one conversion, by the signal's kind
_EXACT = {"f": "biuf", "i": "bi", "b": "b"}


class SignalLog:
    """The logged signals of a run (``system.log_points``, in order): call ``add(row)``
    with a tuple of one value per signal, read :meth:`signals`."""

    def __init__(self, system, rows: int = 1024):
        self.names = [name for name, _, _ in system.log_points]
        self.arrays = [np.zeros((max(rows, 1),) + shape, dtype=dt)
                       for (_, _, shape), dt in zip(system.log_points, system.log_dtypes)]
        self.pending: list[tuple] = []
        self.add = self.pending.append   # what the generated major step calls (its ``R``)
        self.done = 0                    # rows converted into the arrays

    def __len__(self) -> int:
        return self.done + len(self.pending)

    def flush(self) -> None:
        """Convert the rows waiting into the arrays (grown when full)."""
        rows = self.pending
        if not rows:
            return
        a, b = self.done, self.done + len(rows)
        if self.arrays and b > len(self.arrays[0]):
            size = max(b, 2 * len(self.arrays[0]))
            self.arrays = [np.concatenate([arr, np.zeros((size - len(arr),) + arr.shape[1:], arr.dtype)])
                           for arr in self.arrays]
        for arr, column in zip(self.arrays, zip(*rows)):
            _fill(arr[a:b], column)
        rows.clear()   # the same list: ``add`` is bound to it
        self.done = b

    def signals(self, rows: int | None = None, first: int = 0, copy: bool = False) -> dict[str, np.ndarray]:
        """Rows ``first`` to ``rows`` (default: all) of each signal, by name (``copy``:
        arrays the log will not write into)."""
        self.flush()
        rows = self.done if rows is None else rows
        return {name: (arr[first:rows].copy() if copy else arr[first:rows]) for name, arr in zip(self.names, self.arrays)}


def _fill(dst: np.ndarray, column: tuple) -> None:
    """dst[j] = column[j] for every j, in one conversion when that gives the same. A value
    held over several rows (a sampled block's output between its hits, a block that
    returns the same array while nothing changes) is the same object in each: when the
    first rows of an array signal show repeats, each object is converted once and
    repeated (floats convert too fast for that to pay)."""
    n = len(column)
    if dst.ndim > 1 and n > PROBE and sum(map(is_, column[1:PROBE + 1], column[:PROBE])) >= 2:
        starts = [0, *compress(range(1, n), map(is_not, column[1:], column[:-1]))]
        values = _converted([column[j] for j in starts], dst.dtype.kind, (len(starts),) + dst.shape[1:])
        if values is not None:
            dst[...] = np.repeat(values, np.diff(starts + [n]), axis=0)
            return
    values = _converted(column, dst.dtype.kind, dst.shape)
    if values is not None:
        dst[...] = values
    else:
        for j, value in enumerate(column):
            dst[j] = value


def _converted(values, kind: str, shape: tuple) -> np.ndarray | None:
    """The values as one array when it has ``shape`` and casts to a signal of ``kind`` as
    each value written into its row would; None otherwise."""
    try:
        array = np.asarray(values)
    except (ValueError, TypeError):   # ragged: values of different shapes
        return None
    return array if array.shape == shape and array.dtype.kind in _EXACT[kind] else None


__all__ = ["SignalLog", "BATCH"]
