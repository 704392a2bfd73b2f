"""Sweep engine: grids of independent MD runs on ``dask.distributed``.

* :func:`expand_grid` -- the Cartesian product of parameter lists (plus fixed values), validated.
* :func:`point_key` -- a stable key (hash of the task name and the parameter tuple); a
  results file is resumed by skipping the keys already finished with status ``ok``.
* :class:`ResultWriter` -- one CSV row per run, appended (and flushed) as each run finishes
  (:class:`~wetgran.sweep.results.ParquetResultWriter` when the file name ends in ``.parquet``).
* :func:`run_sweep` -- submit the unfinished points to a ``LocalCluster`` (default) or an
  existing scheduler, write rows in completion order (``as_completed``), show a progress bar.

Faults
------
Only the coordinating process (the one running :func:`run_sweep`, e.g. ``python -m wetgran
sweep``) writes the results file; workers return rows to it.  What each fault costs:

* **A worker dies** (killed, out of memory, a crash) in the middle of a run: dask reruns the
  run on another worker (or the restarted one); its row is written once, when it finishes.
  A point whose run kills three workers in turn (dask's ``allowed-failures``) gets a row with
  status ``error`` (``KilledWorker``) and the sweep goes on; the next resume reruns it.
* **The coordinator dies** (SIGKILL, a crash) while rows are being written: every row
  already written is kept.  A CSV row is appended with one ``write`` and is complete only
  with its newline; a torn last line (or any record with the wrong number of fields) is never
  read as data: resuming drops it, rewrites the file without it and reruns its point, and
  :func:`load_results` leaves it out with a warning.  Parquet is rewritten as a temporary
  file renamed over the table, so the file on disk is always a whole, valid table (up to
  :data:`~wetgran.sweep.results.REWRITE_INTERVAL` seconds of rows behind above
  :data:`~wetgran.sweep.results.REWRITE_ALL_ROWS` rows).  Running the same command again
  finishes the table; with fixed seeds it equals an uninterrupted run's (apart from the
  ``wall_time``, ``worker`` and ``finished_at`` columns and the md task's own timings
  ``wall_init`` and ``events_per_second``).  CSV appends are not fsynced: after a power cut
  the last rows may be missing (and are rerun), the file is still read as above.
* **The scheduler goes away** (``--scheduler``): once the client gives up reconnecting
  (``connect_timeout``), :func:`run_sweep` raises :class:`SweepAborted` (the CLI prints one
  line and exits 3); the rows written so far are kept and a rerun with a new scheduler
  completes the table.
* **The results file cannot be written**: checked before anything is submitted (the folder,
  the file, a temporary file beside it), a :class:`GridError` (the CLI: exit 2, one line).
  A write that fails later (disk full, a file-size limit) raises :class:`SweepAborted`
  (exit 3): a partly appended CSV row is cut off again, a failed Parquet rewrite leaves the
  previous table, so no row already written is lost; rerunning finishes the sweep.
"""
from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import socket
import sys
import time
import traceback
from dataclasses import dataclass, field

from ..domain import in_interval
from . import budget
from .results import ParquetResultWriter, is_parquet, read_csv_rows, replace_atomically
from .results import load_results as _load_results
from .tasks import MD_DEFAULTS, RUN_DEFAULTS, TASKS, model_params

#: columns that lead every results file
META_COLUMNS = ["key", "task", "status", "error", "wall_time", "worker", "finished_at"]

_MAX_POINTS = 100_000

# name: (kind, lo, hi, lo_open, hi_open) used to validate a grid before anything is submitted
_SPEC = {
    "n": ("int", 2, None, False, False),
    "phi": ("float", 0.0, 0.89, True, False),
    "temperature": ("float", 0.0, None, True, False),
    "s_crit": ("float", 0.0, 0.2, True, False),
    "seed": ("int", 0, None, False, False),
    "delta": ("float", 0.0, 0.2, False, True),
    "thermostat_rate": ("float", 0.0, None, False, False),
    "n_steps": ("int", 1, None, False, False),
    "events": ("int", 1, None, False, False),
    "blocks": ("int", 1, None, False, False),
    "equilibrate": ("int", 0, None, False, False),
    "measure_time": ("float", 0.0, None, True, False),
    "equilibrate_time": ("float", 0.0, None, False, False),
    "dry": ("bool",), "free_cooling": ("bool",), "mass_scaling": ("bool",),
    "bridge": ("choice", "constant-force", "square-well", "none"),
}


class GridError(ValueError):
    """A grid that cannot be run (the message names the parameter and the problem)."""


class SweepAborted(RuntimeError):
    """A sweep stopped before its end (scheduler lost, results file no longer writable);
    the rows already written are kept and a rerun of the same sweep finishes it."""


def check_writable(out: str) -> None:
    """Raise :class:`GridError` unless ``out`` can be written: its folder exists and takes a
    new file (the temporary file of an atomic rewrite), and ``out`` itself, if present, is a
    file open for appending.  Nothing is changed."""
    d = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(d):
        what = "is not a folder" if os.path.exists(d) else "does not exist"
        raise GridError(f"directory of --out {what}: {d}")
    if os.path.isdir(out):
        raise GridError(f"--out is a folder, not a file: {out}")
    probe = out + ".tmp"
    existed = os.path.exists(probe)
    try:
        if os.path.exists(out):
            with open(out, "ab"):
                pass
        with open(probe, "ab") as fh:
            if not existed:
                fh.write(b"\n")
                fh.flush()
    except OSError as exc:
        raise GridError(f"cannot write --out {out}: {exc.strerror or exc}") from None
    finally:
        if not existed:
            try:
                os.remove(probe)
            except OSError:
                pass


def _range_text(lo, hi, lo_open, hi_open):
    a = "-inf" if lo is None else f"{lo:g}"
    b = "inf" if hi is None else f"{hi:g}"
    return f"{'(' if lo_open or lo is None else '['}{a}, {b}{')' if hi_open or hi is None else ']'}"


def _check_value(name, v):
    spec = _SPEC.get(name)
    if spec is None:
        return v
    if spec[0] == "choice":
        if v not in spec[1:]:
            raise GridError(f"{name} must be one of {', '.join(spec[1:])}, got {v!r}")
        return v
    if spec[0] == "bool":
        if isinstance(v, str) and v.lower() in ("true", "false", "1", "0"):
            return v.lower() in ("true", "1")
        if isinstance(v, (bool, int)) and v in (0, 1):
            return bool(v)
        raise GridError(f"{name} must be true or false, got {v!r}")
    kind, lo, hi, lo_open, hi_open = spec
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise GridError(f"{name} must be a number, got {v!r}") from None
    if kind == "int":
        if not math.isfinite(x) or x != int(x):
            raise GridError(f"{name} must be an integer, got {v!r}")
        x = int(x)
    if not in_interval(x, lo, hi, lo_open, hi_open):
        raise GridError(f"{name} must be in {_range_text(lo, hi, lo_open, hi_open)}, got {v!r}")
    return x


def _check_point(p, task):
    if task not in ("md", "free_cooling", "contact_slope"):
        return
    q = {**MD_DEFAULTS, **p}
    if task == "md" and not q["free_cooling"] and not q["thermostat_rate"] > 0:
        raise GridError("thermostat_rate must be > 0 for a driven run (or set free_cooling)")
    if task == "md":
        r = {**RUN_DEFAULTS, **p}
        if r["blocks"] > r["events"]:
            raise GridError(f"blocks ({r['blocks']}) must not exceed events ({r['events']})")
        if r["blocks"] < 2:
            raise GridError("blocks must be >= 2 (error bars are standard errors over blocks)")
    # the engine's smallest box: side >= max(3 d_max, 2 (d_max + s_crit)) (checked before submitting)
    dmax = 1.0 + q["delta"] / 2.0
    dry = q["dry"] if task != "contact_slope" else True
    reach = dmax + (0.0 if dry else q["s_crit"])
    side = max(3 * dmax, 2 * reach) * (1 + 1e-5)
    mean_d2 = 1.0 + q["delta"] ** 2 / 12.0
    need = int(math.ceil(side**2 * q["phi"] / (math.pi / 4 * mean_d2)))
    if q["n"] < need:
        raise GridError(f"n too small at phi={q['phi']:g}: the periodic box needs n >= {need}, got {q['n']}")


def expand_grid(grid: dict, fixed: dict | None = None, task: str = "md") -> list[dict]:
    """All combinations of ``grid`` (name -> list of values) with ``fixed`` (name -> value).

    Raises :class:`GridError` for an unknown task, an empty list, a name in both, a value
    out of range, a run the engine would reject (box too small), or more than 100000 points.
    Duplicate values in a list are dropped (first occurrence kept).
    """
    if task not in TASKS:
        raise GridError(f"unknown task {task!r}; choose one of {', '.join(k for k in TASKS if not k.startswith('_'))}")
    fixed = dict(fixed or {})
    both = set(grid) & set(fixed)
    if both:
        raise GridError(f"parameter(s) {', '.join(sorted(both))} given both as a grid axis and as a fixed value")
    axes = {}
    for name, values in grid.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            values = [values]
        vals = []
        for v in values:
            v = _check_value(name, v)
            if v not in vals:
                vals.append(v)
        if not vals:
            raise GridError(f"grid axis {name!r} is empty")
        axes[name] = vals
    fixed = {k: _check_value(k, v) for k, v in fixed.items()}
    size = math.prod(len(v) for v in axes.values())
    if size > _MAX_POINTS:
        raise GridError(f"grid has {size} points (more than {_MAX_POINTS}); split it")
    names = list(axes)
    points = []
    # md: every parameter explicit, so that the key of a point does not depend on which were defaulted
    base = {**MD_DEFAULTS, **RUN_DEFAULTS} if task == "md" else {}
    for combo in itertools.product(*(axes[n] for n in names)):
        given = {**fixed, **dict(zip(names, combo))}
        p = {**base, **given}
        if task in ("md", "free_cooling", "coexist", "subbox"):
            if given.get("bridge") == "none":
                given.pop("bridge")
            try:
                p.update(model_params({**{k: v for k, v in given.items() if v is not None}, "dry": p.get("dry", False)}))
            except ValueError as exc:
                raise GridError(str(exc)) from None
        _check_point(p, task)
        try:
            budget.check_point(p, task)   # this machine's memory and one-run time limits
        except ValueError as exc:
            raise GridError(str(exc)) from None
        points.append(p)
    return points


def _canon(v):
    try:
        import numpy as np
        if isinstance(v, np.generic):
            return v.item()
    except ImportError:  # pragma: no cover
        pass
    return v


def point_key(params: dict, task: str = "md") -> str:
    """Stable 16-hex-digit key of (task, sorted parameters); floats by their shortest repr."""
    items = sorted((k, _canon(v)) for k, v in params.items())
    text = json.dumps([task, items], sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _fmt(v):
    try:
        import numpy as np
        if isinstance(v, np.generic):
            v = v.item()
    except ImportError:  # pragma: no cover
        pass
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, float):
        return repr(float(v)) if math.isfinite(v) else ""
    return str(v)


class ResultWriter:
    """CSV results file, one row per run, appended (one ``write``) as runs finish.

    A row whose keys are not all in the header makes the file be rewritten atomically
    with the widened header (tmp file + rename), so the file is always a valid CSV.
    On opening, incomplete records (a torn last line of a killed run) are dropped and the
    file rewritten without them (``repaired`` counts them); their points are rerun.
    An append that fails (disk full) is cut off again before the error is raised.
    """

    def __init__(self, path: str, resume: bool = True):
        self.path = path
        self.header: list[str] = []
        self.rows: list[dict] = []
        self.repaired = 0
        try:   # left by a run killed in the middle of a rewrite (the file itself is whole)
            os.remove(path + ".tmp")
        except OSError:
            pass
        if resume and os.path.exists(path) and os.path.getsize(path) > 0:
            header, records, _, dropped = read_csv_rows(path)
            self.header = list(header)
            if "key" not in self.header or "status" not in self.header:
                raise GridError(f"{path} exists but is not a sweep results file (no key/status columns); "
                                "use another --out or --no-resume")
            self.rows = [dict(zip(self.header, r)) for r in records]
            self.rows = [r for r in self.rows if r.get("key")]
            if dropped:
                self.repaired = dropped
                self._rewrite()
        elif not resume and os.path.exists(path):
            os.remove(path)

    def done_keys(self) -> set[str]:
        return {r["key"] for r in self.rows if r.get("status") == "ok"}

    def _rewrite(self):
        def write(tmp):
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh, lineterminator="\n")
                w.writerow(self.header)
                for r in self.rows:
                    w.writerow([r.get(k, "") for k in self.header])
        replace_atomically(self.path, write)   # the old file stays whole until the rename

    def _append(self, srow: dict) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([srow.get(k, "") for k in self.header])
        data = buf.getvalue().encode("utf-8")
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            size = os.fstat(fd).st_size
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view):]
            except BaseException:
                try:   # no torn row left behind
                    os.ftruncate(fd, size)
                except OSError:
                    pass
                raise
        finally:
            os.close(fd)

    def add(self, row: dict) -> None:
        srow = {k: _fmt(v) for k, v in row.items()}
        # a rerun of a failed point replaces its old row
        if any(r.get("key") == srow["key"] for r in self.rows):
            self.rows = [r for r in self.rows if r.get("key") != srow["key"]]
            self.rows.append(srow)
            self.header += [k for k in srow if k not in self.header]
            self._rewrite()
            return
        self.rows.append(srow)
        new = [k for k in srow if k not in self.header]
        if new or not self.header:
            self.header += new
            self._rewrite()
            return
        self._append(srow)


def run_point(task: str, params: dict, key: str) -> dict:
    """Run one grid point on a worker; never raises (errors become a row with status 'error')."""
    t0 = time.perf_counter()
    row = {"key": key, "task": task, "status": "ok", "error": "", **params}
    try:
        res = TASKS[task](dict(params))
        for k, v in res.items():
            row[k if k not in params else f"measured_{k}"] = v
    except Exception as exc:  # noqa: BLE001 - reported in the row
        row["status"] = "error"
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" at {os.path.basename(tb[-1].filename)}:{tb[-1].lineno}" if tb else ""
        row["error"] = f"{type(exc).__name__}: {exc}{where}".replace("\n", " ")
    row["wall_time"] = time.perf_counter() - t0
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return {k: row[k] for k in META_COLUMNS} | {k: v for k, v in row.items() if k not in META_COLUMNS}


def _row_of(fut, task, key, params, *, client, scheduler, written, todo, out) -> dict:
    """The row of a finished future; a run that killed its workers becomes an error row,
    a lost scheduler raises :class:`SweepAborted`."""
    from distributed.scheduler import KilledWorker
    try:
        return fut.result()
    except KilledWorker as exc:
        try:
            text = " ".join(f"KilledWorker: {exc}".split())
        except Exception:  # noqa: BLE001 - its message needs a scheduler-side object
            text = f"KilledWorker: the run killed the workers it was given ({exc.args[:1]})"
        return {"key": key, "task": task, "status": "error", "error": text, "wall_time": None, "worker": "",
                "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **params}
    except BaseException as exc:
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        where = f"the scheduler {scheduler}" if scheduler else "the cluster"
        why = getattr(exc, "reason", None) or " ".join(str(exc).split())[:200] or type(exc).__name__
        raise SweepAborted(f"lost {where} after {written} of {todo} runs ({type(exc).__name__}: {why}); "
                           f"the rows written are kept in {out}, rerun the same sweep to finish it") from None


@dataclass
class SweepResult:
    path: str
    total: int
    skipped: int
    ok: int
    failed: int
    wall_time: float
    n_workers: int
    errors: list = field(default_factory=list)


class _Bar:
    """Progress bar on stderr (tqdm if installed, else a plain text bar)."""

    def __init__(self, total, initial, enabled):
        self.enabled = enabled
        self.total, self.n = total, initial
        self.t = None
        if enabled:
            try:
                from tqdm import tqdm
                self.t = tqdm(total=total, initial=initial, unit="run", file=sys.stderr, dynamic_ncols=True,
                              desc="sweep")
            except ImportError:
                self._draw()

    def _draw(self):
        w = 30
        f = self.n / self.total if self.total else 1.0
        sys.stderr.write(f"\rsweep [{'#' * int(w * f):<{w}}] {self.n}/{self.total}")
        sys.stderr.flush()

    def update(self, failed=0):
        self.n += 1
        if not self.enabled:
            return
        if self.t is not None:
            self.t.update(1)
            if failed:
                self.t.set_postfix(failed=failed)
        else:
            self._draw()

    def close(self):
        if self.enabled:
            if self.t is not None:
                self.t.close()
            else:
                sys.stderr.write("\n")


def run_sweep(points: list[dict], out: str, task: str = "md", *, scheduler: str | None = None,
              n_workers: int = 2, threads_per_worker: int = 1, processes: bool = True, resume: bool = True,
              progress: bool = True, client=None, order: str = "given",
              connect_timeout: float = 10.0) -> SweepResult:
    """Run every point not already finished in ``out`` and append its row as it completes.

    ``scheduler``: address of an existing dask scheduler; otherwise a ``LocalCluster`` of
    ``n_workers`` workers (``processes`` as in LocalCluster) is started and closed at the end.
    ``client``: an existing ``distributed.Client`` (not closed here).  ``order="reverse"``
    submits the last points first (put the slowest points last in the grid to start them first).
    """
    if task not in TASKS:
        raise GridError(f"unknown task {task!r}")
    if not points:
        raise GridError("the grid is empty")
    check_writable(out)   # before any run: an output that cannot be written is bad input
    try:   # before the writer, which may remove the old file
        budget.check_points(points, task, n_workers, time=False)
    except ValueError as exc:
        raise GridError(str(exc)) from None
    writer = ParquetResultWriter(out, resume=resume) if is_parquet(out) else ResultWriter(out, resume=resume)
    done = writer.done_keys()
    keyed = []
    seen = set()
    for p in points:
        if task in ("md", "free_cooling", "coexist", "subbox"):
            # the bridge model is always explicit in a row (and in its key)
            try:
                p = {**p, **model_params(p)}
            except ValueError as exc:
                raise GridError(str(exc)) from None
        k = point_key(p, task)
        if k in seen:
            continue
        seen.add(k)
        keyed.append((k, p))
    todo = [(k, p) for k, p in keyed if k not in done]
    try:
        budget.check_points([p for _, p in todo], task, n_workers)
    except ValueError as exc:
        raise GridError(str(exc)) from None
    if order == "reverse":
        todo = todo[::-1]
    skipped = len(keyed) - len(todo)
    t0 = time.perf_counter()
    res = SweepResult(out, len(keyed), skipped, 0, 0, 0.0, 0)
    if not todo:
        if progress:
            print(f"sweep: all {len(keyed)} points already finished in {out}", file=sys.stderr)
        return res
    from distributed import Client, LocalCluster, as_completed

    cluster = own_client = None
    try:
        if client is None:
            if scheduler:
                own_client = Client(scheduler, timeout=f"{connect_timeout}s")
            else:
                cluster = LocalCluster(n_workers=n_workers, threads_per_worker=threads_per_worker,
                                       processes=processes, dashboard_address=":0", silence_logs=40)
                own_client = Client(cluster)
            client = own_client
        res.n_workers = len(client.scheduler_info().get("workers", {}))
        bar = _Bar(len(keyed), skipped, progress)
        write_failed = False
        futs = []
        try:
            futs = [client.submit(run_point, task, p, k, key=f"sweep-{task}-{k}", pure=False) for k, p in todo]
            point_of = {f.key: (k, p) for f, (k, p) in zip(futs, todo)}
            for fut in as_completed(futs):
                row = _row_of(fut, task, *point_of[fut.key], client=client, scheduler=scheduler,
                              written=res.ok + res.failed, todo=len(todo), out=out)
                try:
                    writer.add(row)
                except OSError as exc:
                    write_failed = True
                    raise SweepAborted(f"cannot write {out}: {exc.strerror or exc}; the rows written before "
                                       f"({res.ok + res.failed} of {len(todo)} runs of this sweep) are kept, "
                                       "rerun the same sweep to finish it") from None
                if row["status"] == "ok":
                    res.ok += 1
                else:
                    res.failed += 1
                    res.errors.append(f"{row['key']}: {row['error']}")
                bar.update(res.failed)
        except BaseException:
            try:
                client.cancel(futs)
            except Exception:  # noqa: BLE001 - the client may be gone already
                pass
            raise
        finally:
            bar.close()
            if hasattr(writer, "close") and not write_failed:
                try:
                    writer.close()   # Parquet: rows of throttled rewrites
                except OSError as exc:
                    raise SweepAborted(f"cannot write {out}: {exc.strerror or exc}; the rows of its last "
                                       "complete version are kept, rerun the same sweep to finish it") from None
    finally:
        if own_client is not None:
            try:
                own_client.close(timeout=5)
            except Exception:  # noqa: BLE001 - a lost scheduler
                pass
        if cluster is not None:
            cluster.close()
    res.wall_time = time.perf_counter() - t0
    return res


def load_results(path: str):
    """The results file (CSV, or Parquet when the name ends in .parquet) as a pandas DataFrame."""
    return _load_results(path)
