"""Resumable campaigns of long runs: each run advanced chunk by chunk from engine checkpoints.

A :class:`Campaign` names its runs (dicts with a unique ``run``), a worker function
``advance(r, ckpt, target, out_ckpt) -> rows`` that takes run ``r`` from its checkpoint (or from
creation, ``ckpt=None``) to age ``target`` [time units], saves the end state to ``out_ckpt`` and
returns the rows it measured, the CSV those rows are appended to, and the checkpoint folder.
:func:`run` keeps ``workers`` processes busy (one worker: this process) on the run that is youngest
in units of its pace;
a finished chunk's rows are appended (flushed, fsync'd) before its checkpoint replaces the old
one, and :func:`ages` removes rows beyond a run's checkpoint (a chunk whose rows were written but
whose checkpoint was not), so a stopped campaign leaves every run at a known age and resumes
bit for bit (:meth:`wetgran.md.Simulation.save` restarts bitwise).
"""
from __future__ import annotations

import argparse
import csv
import fnmatch
import math
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from wetgran.sweep.results import replace_atomically


class CampaignError(RuntimeError):
    """The campaign's files disagree in a way a repair would resolve by deleting data."""


def _unit_pace(r: dict) -> float:
    return 1.0


@dataclass(frozen=True)
class Campaign:
    name: str
    runs: Callable[[], list]
    advance: Callable            # top-level (picklable): (r, ckpt | None, target, out_ckpt) -> rows
    fields: tuple
    rows_csv: Path
    checkpoints: Path
    chunk: float                 # [time units]
    pace: Callable = _unit_pace  # run r is advanced when its age x pace(r) is the smallest


def read_rows(path: Path, last: str = "wall_s") -> list[dict]:
    """The rows of a campaign CSV; a torn last line (a write cut short: its ``last`` column
    empty) is dropped."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [r for r in rows if r.get(last) not in (None, "")]


def write_all(rows, path: Path, fields) -> None:
    def write(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fields, lineterminator="\n")
            w.writeheader()
            w.writerows(rows)
    replace_atomically(str(path), write)


def append(rows, path: Path, fields) -> None:
    new = not path.exists()
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, fields, lineterminator="\n")
        if new:
            w.writeheader()
        w.writerows(rows)
        fh.flush()
        os.fsync(fh.fileno())


def checkpoint_age(ck: Path) -> float:
    from wetgran.md import Simulation
    return float(Simulation.load(ck).time)


def _torn(path: Path) -> bool:
    with open(path, "rb") as fh:
        fh.seek(max(0, path.stat().st_size - 1))
        return fh.read(1) != b"\n"


def ages(c: Campaign, repair: bool = True) -> dict[str, float]:
    """Age [time units] of every run's checkpoint; with ``repair``, rows beyond it and a torn
    last line are removed, so rows and checkpoints agree (only while no campaign runs: the
    campaign calls it at its start).  Rows of runs the campaign does not list are kept; rows of
    a run whose checkpoint is missing altogether raise :class:`CampaignError` (nothing is
    deleted)."""
    out = {}
    for r in c.runs():
        ck = Path(c.checkpoints) / f"{r['run']}.npz"
        out[r["run"]] = checkpoint_age(ck) if ck.exists() else 0.0
    if not repair:
        return out
    path = Path(c.rows_csv)
    rows = read_rows(path)
    lost = sorted({b["run"] for b in rows if b["run"] in out and out[b["run"]] == 0.0
                   and not (Path(c.checkpoints) / f"{b['run']}.npz").exists()})
    if lost:
        raise CampaignError(
            f"{c.name}: rows of {len(lost)} run(s) ({', '.join(lost[:3])}{', ...' if len(lost) > 3 else ''}) "
            f"but no checkpoint in {c.checkpoints}: restore the checkpoints or move {path} away "
            "(a repair would delete those rows)")
    keep = [b for b in rows if b["run"] not in out or float(b["t_end"]) <= out[b["run"]] + 1e-6]
    if len(keep) != len(rows) or (rows and path.exists() and _torn(path)):
        write_all(keep, path, c.fields)
    return out


def selected(name: str, only) -> bool:
    """Whether run ``name`` matches one of the shell patterns ``only`` (all runs when None)."""
    return not only or any(fnmatch.fnmatchcase(name, p) for p in only)


def next_run(c: Campaign, age: dict, until: float, busy: set, only=None):
    best, key = None, math.inf
    for r in c.runs():
        a = age[r["run"]]
        if r["run"] in busy or a >= until - 1e-9 or not selected(r["run"], only):
            continue
        k = a * c.pace(r)
        if k < key:
            best, key = r, k
    return best


def run(c: Campaign, workers: int, until: float, hours: float | None = None, only=None) -> None:
    """Advance every run (or those whose names match a shell pattern of ``only``) to age
    ``until`` [time units], chunk by chunk; stop submitting chunks after ``hours`` of wall time."""
    ckdir = Path(c.checkpoints)
    ckdir.mkdir(parents=True, exist_ok=True)
    Path(c.rows_csv).parent.mkdir(parents=True, exist_ok=True)
    age = ages(c)
    t_stop = time.time() + hours * 3600 if hours else math.inf
    if workers <= 1:
        # one worker: the chunks run in this process (no fork of a process whose libraries may
        # already hold threads, e.g. freud's TBB pool inside a test run)
        while time.time() < t_stop:
            r = next_run(c, age, until, set(), only)
            if r is None:
                return
            ck = ckdir / f"{r['run']}.npz"
            target = min(until, (math.floor(age[r["run"]] / c.chunk + 1e-9) + 1) * c.chunk)
            tmp = str(ckdir / f"{r['run']}.next.npz")
            _finish(c, age, dict(r, target=target, tmp=tmp, ck=ck),
                    c.advance(r, str(ck) if ck.exists() else None, target, tmp))
        return
    busy: dict = {}
    with ProcessPoolExecutor(max_workers=workers) as ex:
        while True:
            while len(busy) < workers and time.time() < t_stop:
                r = next_run(c, age, until, {v["run"] for v in busy.values()}, only)
                if r is None:
                    break
                ck = ckdir / f"{r['run']}.npz"
                target = min(until, (math.floor(age[r["run"]] / c.chunk + 1e-9) + 1) * c.chunk)
                tmp = str(ckdir / f"{r['run']}.next.npz")
                fut = ex.submit(c.advance, r, str(ck) if ck.exists() else None, target, tmp)
                busy[fut] = dict(r, target=target, tmp=tmp, ck=ck)
            if not busy:
                return
            done, _ = wait(list(busy), return_when=FIRST_COMPLETED)
            for fut in done:
                job = busy.pop(fut)
                _finish(c, age, job, fut.result())


def _finish(c: Campaign, age: dict, job: dict, rows: list) -> None:
    """A chunk's rows appended (flushed), then its checkpoint put in place."""
    append(rows, Path(c.rows_csv), c.fields)
    os.replace(job["tmp"], job["ck"])
    age[job["run"]] = float(rows[-1]["t_end"]) if rows else job["target"]
    print(f"{c.name}: {job['run']} -> {age[job['run']]:.0f}", file=sys.stderr, flush=True)


def main(spec: Callable[[], Campaign], argv=None, *, prog: str, workers: int, until: float) -> int:
    """The command line of a campaign module: run it (``--workers``, ``--until``, ``--hours``)
    or print each run's age (``--status``).  ``spec`` builds the campaign at call time."""
    ap = argparse.ArgumentParser(prog=prog)
    ap.add_argument("--workers", type=int, default=workers)
    ap.add_argument("--until", type=float, default=until, help="age to reach [time units]")
    ap.add_argument("--hours", type=float, default=None, help="stop submitting chunks after this wall time")
    ap.add_argument("--only", action="append", default=None, metavar="PATTERN",
                    help="advance only the runs whose names match this shell pattern (repeatable)")
    ap.add_argument("--status", action="store_true", help="print each run's age and exit")
    a = ap.parse_args(argv)
    if a.status:
        for k, v in ages(spec(), repair=False).items():
            print(f"{k:28s} {v:8.1f}")
        return 0
    names = [r["run"] for r in spec().runs()]
    if a.only and not any(selected(n, a.only) for n in names):
        ap.error(f"--only {' '.join(a.only)}: matches none of the {len(names)} runs (see --status)")
    run(spec(), a.workers, a.until, a.hours, a.only)
    return 0
