"""The results of a sweep: a journal written as runs finish, and one table.

In the output folder:

- ``runs.jsonl``: one JSON line per finished attempt, appended and flushed at once (synced
  to disk every second; the record an interrupted sweep resumes from; it also keeps each run's whole
  ``summary.json`` metrics, so a metric added to the experiment later is filled in on
  ``--resume`` without running again);
- ``results.parquet`` (where pyarrow is installed) or ``results.csv``: one row per run,
  sorted by ``point_id``, rewritten atomically as runs finish (at most every few
  seconds) and at the end;
- ``sweep.json``: what the table holds (axes, metrics, variants, column types, counts);
- ``experiment.yaml``: the experiment file as it was run.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError, Loc
from gaitflow.blocks.framework.values import hashable, number_or_none

JOURNAL = "runs.jsonl"
MANIFEST = "sweep.json"
TABLES = {"parquet": "results.parquet", "csv": "results.csv"}
TEXT_COLUMNS = ("variant", "status", "failure", "message", "worker", "run_key")
WRITE_EVERY_S = 2.0
SYNC_EVERY_S = 1.0


def have_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def choose_format(fmt: str = "auto") -> str:
    if fmt == "auto":
        return "parquet" if have_pyarrow() else "csv"
    if fmt not in TABLES:
        raise GaitflowError(f"unknown table format {fmt!r}", Loc("<command line>"), hint="parquet or csv")
    if fmt == "parquet" and not have_pyarrow():
        raise GaitflowError("Parquet needs pyarrow", Loc("<command line>"),
                            hint="pip install pyarrow (or gaitflow[sweep]), or --format csv")
    return fmt


# ---- column types ------------------------------------------------------------------------
def _kind(values: Iterable) -> str:
    kinds = set()
    for v in values:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            continue
        if isinstance(v, bool):
            kinds.add("bool")
        elif isinstance(v, int):
            kinds.add("int")
        elif isinstance(v, float):
            kinds.add("float")
        elif isinstance(v, str):
            kinds.add("str")
        else:
            kinds.add("json")
    if not kinds:
        return "null"
    if kinds == {"int", "float"}:
        return "float"
    if len(kinds) == 1:
        return kinds.pop()
    return "json"


def _cell(v, kind: str):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    if kind == "float":
        return float(v)
    if kind == "json":
        return v if isinstance(v, str) else json.dumps(v)
    return v


def column_kinds(rows: list[dict], columns: list[str]) -> dict[str, str]:
    out = {c: _kind(r.get(c) for r in rows) for c in columns}
    for c in TEXT_COLUMNS:
        if c in out and out[c] in ("null", "json"):
            out[c] = "str"
    return out


def write_table(path: Path, rows: list[dict], columns: list[str], fmt: str) -> dict[str, str]:
    """Write rows (already sorted) atomically; returns the column kinds."""
    from gaitflow.solvers.files import atomic_write
    kinds = column_kinds(rows, columns)
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq
        types = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string(),
                 "json": pa.string(), "null": pa.null()}
        arrays = {c: pa.array([_cell(r.get(c), kinds[c]) for r in rows], type=types[kinds[c]]) for c in columns}
        table = pa.table(arrays)
        atomic_write(path, lambda fh: pq.write_table(table, fh), binary=True)
    else:
        def write(fh):
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(columns)
            for r in rows:
                w.writerow([_csv_cell(_cell(r.get(c), kinds[c])) for c in columns])
        atomic_write(path, write)
    return kinds


def _csv_cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _from_csv(text: str, kind: str):
    if text == "" and kind != "str":
        return None
    if kind == "bool":
        return text.lower() == "true"
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if kind == "null":
        return None
    if kind in ("str", "json"):
        return text
    try:   # no type recorded: numbers as numbers
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            return {"true": True, "false": False}.get(text, text)


def read_rows(path: Path, kinds: dict[str, str] | None = None) -> list[dict]:
    path = Path(path)
    if path.suffix == ".parquet":
        if not have_pyarrow():
            raise GaitflowError(f"{path}: reading Parquet needs pyarrow", Loc(str(path)),
                                hint="pip install pyarrow (or gaitflow[sweep])")
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pylist()
    kinds = kinds or {}
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return [{k: _from_csv(v, kinds.get(k, "str" if k in TEXT_COLUMNS else "")) for k, v in row.items()}
                for row in reader]


# ---- the journal and the table while a sweep runs -----------------------------------------------
class ResultStore:
    """Where a running sweep's rows go: the journal at once, the table now and then."""

    def __init__(self, out_dir: str | Path, columns: list[str], fmt: str, manifest: dict, resume: bool):
        self.dir = Path(out_dir)
        self.columns = columns
        self.manifest = manifest
        self.journal_path = self.dir / JOURNAL
        existing = [p for p in [self.journal_path, *(self.dir / t for t in TABLES.values())] if p.exists()]
        if existing and not resume:
            raise GaitflowError(f"{self.dir} already holds sweep results ({existing[0].name})", Loc(str(self.dir)),
                                hint="--resume continues that sweep; or give another --out")
        old_fmt = next((f for f, t in TABLES.items() if (self.dir / t).exists()), None)
        self.fmt = old_fmt if (resume and old_fmt and fmt == "auto") else choose_format(fmt)
        self.table_path = self.dir / TABLES[self.fmt]
        if self.fmt == "parquet":   # imported now, not while the first runs finish
            import pyarrow.parquet  # noqa: F401
        self.recorded: dict[str, dict] = self._recorded() if resume else {}
        self.rows: dict[str, dict] = {}
        self._journal = None
        self._last_write = 0.0
        self._last_sync = 0.0

    @property
    def is_open(self) -> bool:
        return self._journal is not None

    def open(self) -> None:
        """Create the folder and the journal (not before the workers are up)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        cut = False
        if self.journal_path.exists() and self.journal_path.stat().st_size:
            with open(self.journal_path, "rb") as fh:
                fh.seek(-1, os.SEEK_END)
                cut = fh.read(1) != b"\n"
        self._journal = open(self.journal_path, "a", encoding="utf-8")
        if cut:   # a line cut short by a kill: the next row starts on a line of its own
            self._journal.write("\n")

    def _recorded(self) -> dict[str, dict]:
        """Rows of an earlier run of this sweep: the table's, then the journal's (later wins)."""
        out: dict[str, dict] = {}
        kinds = {}
        if (self.dir / MANIFEST).exists():
            try:
                kinds = json.loads((self.dir / MANIFEST).read_text()).get("column_kinds", {})
            except ValueError:
                kinds = {}
        for t in TABLES.values():
            if (self.dir / t).exists():
                try:
                    for row in read_rows(self.dir / t, kinds):
                        if row.get("run_key"):
                            out[row["run_key"]] = row
                except Exception:   # a damaged table: the journal has the rows
                    pass
        if self.journal_path.exists():
            with open(self.journal_path, encoding="utf-8") as fh:
                for line in fh:
                    try:
                        row = json.loads(line)
                    except ValueError:   # a line cut short when the sweep was killed
                        continue
                    if isinstance(row, dict) and row.get("run_key"):
                        out[row["run_key"]] = row
        return out

    def add(self, row: dict) -> None:
        self._journal.write(json.dumps(row, default=str) + "\n")
        self._journal.flush()   # a killed sweep keeps the row; the disk gets it every SYNC_EVERY_S
        if time.monotonic() - self._last_sync >= SYNC_EVERY_S:
            os.fsync(self._journal.fileno())
            self._last_sync = time.monotonic()
        self.rows[row["run_key"]] = row
        if time.monotonic() - self._last_write >= WRITE_EVERY_S:
            self.write()

    def keep(self, row: dict) -> None:
        """A row recorded before (a resumed sweep): into the table, not the journal again."""
        self.rows[row["run_key"]] = row

    def sorted_rows(self) -> list[dict]:
        return sorted(self.rows.values(), key=lambda r: r["point_id"])

    def write(self, **manifest_changes) -> None:
        from gaitflow.solvers.files import atomic_write
        rows = self.sorted_rows()
        kinds = write_table(self.table_path, rows, self.columns, self.fmt)
        self.manifest.update(manifest_changes)
        self.manifest.update(table=self.table_path.name, format=self.fmt, column_kinds=kinds,
                             rows=len(rows), counts=count_status(rows))
        text = json.dumps(self.manifest, indent=2, default=str)
        atomic_write(self.dir / MANIFEST, lambda fh: fh.write(text + "\n"))
        self._last_write = time.monotonic()

    def close(self, **manifest_changes) -> None:
        try:
            self.write(**manifest_changes)
        finally:
            self._journal.flush()
            os.fsync(self._journal.fileno())
            self._journal.close()
            self._journal = None


def count_status(rows: list[dict]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[r.get("status") or "?"] = out.get(r.get("status") or "?", 0) + 1
    return out


# ---- reading a finished (or interrupted) sweep ---------------------------------------------------
@dataclass
class Stats:
    mean: float
    std: float
    min: float
    max: float
    n: int            # runs with a value
    n_missing: int    # runs without one (e.g. no steady window after an early fall)
    n_failed: int     # runs that failed (not counted in the figures)


class SweepTable:
    """A sweep's rows with what they mean (axes, metrics, variants), for plots and checks."""

    def __init__(self, rows: list[dict], manifest: dict, path: Path | None = None):
        self.rows = sorted(rows, key=lambda r: r.get("point_id", 0))
        self.manifest = manifest
        self.path = path

    @property
    def columns(self) -> list[str]:
        return list(self.manifest.get("columns") or (self.rows[0].keys() if self.rows else []))

    @property
    def axes(self) -> list[str]:
        return [a["name"] for a in self.manifest.get("axes", [])]

    @property
    def metrics(self) -> list[str]:
        return list(self.manifest.get("metrics", {}))

    @property
    def variants(self) -> list[str]:
        return list(self.manifest.get("variants") or self.values("variant"))

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> list:
        return [r.get(name) for r in self.rows]

    def values(self, name: str) -> list:
        """The distinct values of a column, in the experiment's order where it has one."""
        for a in self.manifest.get("axes", []):
            if a["name"] == name:
                present = set(map(hashable, self.column(name)))
                return [v for v in a["values"] if hashable(v) in present]
        if name == "variant" and self.manifest.get("variants"):
            present = set(self.column(name))
            return [v for v in self.manifest["variants"] if v in present]
        seen = {}
        for v in self.column(name):
            seen.setdefault(hashable(v), v)
        return list(seen.values())

    def where(self, **equal) -> SweepTable:
        rows = [r for r in self.rows if all(hashable(r.get(k)) == hashable(v) for k, v in equal.items())]
        return SweepTable(rows, self.manifest, self.path)

    def aggregate(self, metric: str, by: list[str]) -> dict[tuple, Stats]:
        """The metric over the runs of each combination of ``by`` (seeds and any other
        axes pooled); booleans count as 0/1, so ``fell`` gives the fraction that fell."""
        groups: dict[tuple, list[dict]] = {}
        for r in self.rows:
            groups.setdefault(tuple(hashable(r.get(b)) for b in by), []).append(r)
        out = {}
        for key, rows in groups.items():
            vals, missing, failed = [], 0, 0
            for r in rows:
                if r.get("status") == "failed":
                    failed += 1
                    continue
                v = number_or_none(r.get(metric))
                if v is None:
                    missing += 1
                else:
                    vals.append(v)
            if vals:
                mean = sum(vals) / len(vals)
                std = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals))
                out[key] = Stats(mean, std, min(vals), max(vals), len(vals), missing, failed)
            else:
                out[key] = Stats(math.nan, math.nan, math.nan, math.nan, 0, missing, failed)
        return out


def read_table(path: str | Path) -> SweepTable:
    """A sweep's table from its output folder (or the table file itself)."""
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    manifest = {}
    if (folder / MANIFEST).exists():
        try:
            manifest = json.loads((folder / MANIFEST).read_text())
        except ValueError as exc:
            raise GaitflowError(f"{folder / MANIFEST}: not JSON ({exc})", Loc(str(folder / MANIFEST))) from None
    if path.is_dir():
        name = manifest.get("table")
        candidates = [path / name] if name else []
        candidates += [path / t for t in TABLES.values()]
        table = next((c for c in candidates if c.exists()), None)
        if table is None:
            raise GaitflowError(f"{path}: no sweep table here (results.parquet or results.csv)", Loc(str(path)),
                                hint="gaitflow sweep EXPERIMENT.yaml --out DIR writes one")
    elif path.exists():
        table = path
    else:
        raise GaitflowError(f"no such sweep table: {path}", Loc(str(path)))
    return SweepTable(read_rows(table, manifest.get("column_kinds")), manifest, table)


__all__ = ["ResultStore", "SweepTable", "Stats", "read_table", "write_table", "read_rows", "choose_format",
           "have_pyarrow"]
