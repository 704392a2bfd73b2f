"""Sweep results files: CSV (appended row by row) or Parquet (``--out`` ending in ``.parquet``).

Both are resumable: the rows already in the file are read back and the points finished
with status ``ok`` are skipped.  ``run_sweep`` picks the format from the file name (:func:`is_parquet`);
:func:`load_results` reads either into a pandas DataFrame.

Parquet cannot be appended to, so :class:`ParquetResultWriter` keeps the rows and rewrites
the file atomically (temporary file + rename) after every finished run: the file on disk is
always a complete, valid Parquet table, and a killed sweep loses no finished row.  Above
:data:`REWRITE_ALL_ROWS` rows the rewrite is throttled to one per :data:`REWRITE_INTERVAL`
seconds (and one at ``close``), so a huge grid does not spend its time rewriting; a kill then
loses at most that many seconds of rows, which the resumed sweep reruns.  Values
keep their types (numbers, bools, strings); a column whose values mix types that Arrow
cannot hold together is stored as strings.

A CSV results file is read by :func:`read_csv_rows`, which keeps only complete records: a
record must end with its newline and have one field per header column.  A torn last line
(a process killed while appending, a full disk) or any other malformed record is dropped,
never read as data; :class:`~wetgran.sweep.engine.ResultWriter` then rewrites the file
without it (its point is rerun) and :func:`load_results` warns.
"""
from __future__ import annotations

import csv
import io
import math
import os
import time
import warnings

#: tables up to this many rows are rewritten after every run [-]
REWRITE_ALL_ROWS: int = 2000
#: above it, at most one rewrite per this many seconds [s]
REWRITE_INTERVAL: float = 5.0


def replace_atomically(path: str, write) -> None:
    """Write a new version of ``path`` with ``write(tmp_path)`` into ``path + ".tmp"``, fsync it
    and rename it over ``path``: the old file stays whole until the rename, and a failed write
    leaves no temporary file behind."""
    tmp = path + ".tmp"
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise


def is_parquet(path) -> bool:
    return str(path).lower().endswith(".parquet")


def read_csv_rows(path: str):
    """``(header, records, text, dropped)`` of a CSV results file, complete records only.

    ``records`` are lists of strings, one per header column; ``text`` is the header and the
    complete records as CSV text; ``dropped`` counts the records left out (unterminated or
    with the wrong number of fields).  An empty file gives ``([], [], "", 0)``.
    """
    with open(path, "rb") as fh:
        data = fh.read()
    text = data.decode("utf-8", errors="replace")
    if not text:
        return [], [], "", 0
    pieces = text.split("\n")
    lines = [ln + "\n" for ln in pieces[:-1]] + ([pieces[-1]] if pieces[-1] else [])
    state = {"i": 0}

    def feed():
        while state["i"] < len(lines):
            state["i"] += 1
            yield lines[state["i"] - 1]

    reader = csv.reader(feed())
    header, records, parts, dropped = [], [], [], 0
    start = 0
    while True:
        try:
            rec = next(reader)
        except StopIteration:
            break
        except csv.Error:   # e.g. an unterminated quoted field at the end of the file
            start = len(lines)
            dropped += 1
            break
        chunk = "".join(lines[start:state["i"]])
        start = state["i"]
        terminated = chunk.endswith("\n")
        if not header:
            if not terminated:
                return [], [], "", 1
            header = rec
            parts.append(chunk)
            continue
        if not rec:   # a blank line
            continue
        if terminated and len(rec) == len(header):
            records.append(rec)
            parts.append(chunk)
        else:
            dropped += 1
    if start < len(lines):   # what the reader gave up on
        dropped += 1
    return header, records, "".join(parts), dropped


def _column(values):
    import pyarrow as pa
    try:
        return pa.array(values, from_pandas=True)
    except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError):
        return pa.array([None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v) for v in values],
                        type=pa.string())


def _read_parquet_table(path: str):
    """The Parquet table at ``path`` read through one open file: a sweep may rename a new
    version over it meanwhile, and a reader that opens the path twice (its size, then its
    pages) could mix two versions."""
    import pyarrow.parquet as pq
    with open(path, "rb") as fh:
        return pq.read_table(fh)


class ParquetResultWriter:
    """Parquet results file with the interface of :class:`wetgran.sweep.engine.ResultWriter`."""

    def __init__(self, path: str, resume: bool = True):
        self.path = path
        self.header: list[str] = []
        self.rows: list[dict] = []
        self._last = 0.0
        self._dirty = False
        try:   # left by a run killed in the middle of a rewrite (the table itself is whole)
            os.remove(path + ".tmp")
        except OSError:
            pass
        if resume and os.path.exists(path) and os.path.getsize(path) > 0:
            import pyarrow.parquet as pq
            try:
                table = _read_parquet_table(path)
            except Exception as exc:  # noqa: BLE001 - any unreadable file
                raise ValueError(f"{path} exists but is not a Parquet file ({type(exc).__name__}); "
                                 "use another --out or --no-resume") from None
            self.header = list(table.column_names)
            if "key" not in self.header or "status" not in self.header:
                raise ValueError(f"{path} exists but is not a sweep results file (no key/status columns); "
                                 "use another --out or --no-resume")
            self.rows = [r for r in table.to_pylist() if r.get("key")]
        elif not resume and os.path.exists(path):
            os.remove(path)

    def done_keys(self) -> set[str]:
        return {r["key"] for r in self.rows if r.get("status") == "ok"}

    def _rewrite(self):
        import pyarrow as pa
        import pyarrow.parquet as pq
        cols = {k: _column([r.get(k) for r in self.rows]) for k in self.header}
        replace_atomically(self.path, lambda tmp: pq.write_table(pa.table(cols), tmp))
        self._last = time.monotonic()
        self._dirty = False

    def close(self) -> None:
        """Write the rows not yet on disk (throttled rewrites)."""
        if self._dirty:
            self._rewrite()

    def add(self, row: dict) -> None:
        row = {k: (v.item() if hasattr(v, "item") and not isinstance(v, (list, dict)) else v) for k, v in row.items()}
        self.rows = [r for r in self.rows if r.get("key") != row["key"]]   # a rerun replaces its old row
        self.rows.append(row)
        self.header += [k for k in row if k not in self.header]
        self._dirty = True
        if len(self.rows) <= REWRITE_ALL_ROWS or time.monotonic() - self._last >= REWRITE_INTERVAL:
            self._rewrite()


def load_results(path: str):
    """A results file (CSV or Parquet, by its name) as a pandas DataFrame (status column included)."""
    import pandas as pd
    if is_parquet(path):
        return _read_parquet_table(path).to_pandas()
    header, _, text, dropped = read_csv_rows(path)
    if dropped:
        warnings.warn(f"{path}: {dropped} incomplete row(s) left out (a torn last line: the sweep was killed "
                      "while writing it; resuming the sweep reruns its point)", RuntimeWarning, stacklevel=2)
    if not header:
        return pd.read_csv(path)   # empty or no complete header: pandas' own error
    return pd.read_csv(io.StringIO(text))
