"""Shared helpers of the validation studies: running a study as a sweep, cost log, stats.

Each study module defines ``NAME``, ``TASK``, ``points(size)`` (size "full" or "tiny") and
``analyze(raw: DataFrame) -> DataFrame`` (the summary table with the theory columns).
``run(study, size)`` runs the sweep (resumable) into ``results/raw/<NAME>.csv``, appends to
``results/cost_log.csv`` and writes the summary ``results/<NAME>.csv``.
"""
from __future__ import annotations

import csv
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd

from wetgran import stats
from wetgran.sweep import run_sweep

from . import tasks  # noqa: F401  (registers the study tasks with the sweep engine)

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
RAW = RESULTS / "raw"


def paths(name: str, size: str = "full", root: Path | None = None):
    root = Path(root) if root is not None else RESULTS
    sfx = "" if size == "full" else f"-{size}"
    return root / "raw" / f"{name}{sfx}.csv", root / f"{name}{sfx}.csv", root / f"cost_log{sfx}.csv"


def run(study, size: str = "full", root: Path | None = None, client=None, n_workers: int = 2, progress: bool = True):
    raw, summary, cost = paths(study.NAME, size, root)
    raw.parent.mkdir(parents=True, exist_ok=True)
    pts = study.points(size)
    t0 = time.time()
    res = run_sweep(pts, str(raw), study.TASK, client=client, n_workers=n_workers, progress=progress)
    elapsed = time.time() - t0
    new = not cost.exists()
    with open(cost, "a", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        if new:
            w.writerow(["study", "size", "started_at", "points", "ran", "skipped", "failed", "workers", "elapsed_s", "host"])
        w.writerow([study.NAME, size, time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t0)), res.total, res.ok,
                    res.skipped, res.failed, res.n_workers, f"{elapsed:.1f}", platform.node()])
    df = pd.read_csv(raw)
    df = df[df["status"] == "ok"]
    table = _analyze(study, df, summary.parent)
    table.to_csv(summary, index=False, float_format="%.6g")
    return res, table


def _analyze(study, df, folder):
    """``study.analyze(df)``; a study that writes extra tables takes ``folder`` (the results folder
    of this run: a test's temporary folder must never overwrite the shipped tables)."""
    import inspect
    if "folder" in inspect.signature(study.analyze).parameters:
        return study.analyze(df, folder=folder)
    return study.analyze(df)


def reanalyze(study, size: str = "full", root: Path | None = None):
    """Rewrite the summary table of a study from its raw sweep rows (nothing is run)."""
    raw, summary, _ = paths(study.NAME, size, root)
    df = pd.read_csv(raw)
    table = _analyze(study, df[df["status"] == "ok"], summary.parent)
    table.to_csv(summary, index=False, float_format="%.6g")
    return table


def mean_sem(values, errors=None):
    """Mean over independent runs and its standard error.

    With one run the block SEM of that run is returned; with several, the larger of the
    scatter SEM (:func:`wetgran.stats.sem`) and the combined block SEM (sqrt(sum err^2)/n),
    so neither is underestimated.
    """
    v = np.asarray(values, float)
    e = None if errors is None else np.asarray(errors, float)
    m = float(np.mean(v))
    if v.size == 1:
        return m, float(e[0]) if e is not None else float("nan")
    sem = stats.sem(v)
    if e is not None and np.all(np.isfinite(e)):
        sem = max(sem, float(np.sqrt(np.sum(e**2)) / v.size))
    return m, sem


def group(df: pd.DataFrame, by: list[str], cols: list[str]) -> pd.DataFrame:
    """Seed-averaged table: for each col its mean and ``<col>_err`` (see :func:`mean_sem`)."""
    out = []
    for keys, g in df.groupby(by, sort=True):
        keys = keys if isinstance(keys, tuple) else (keys,)
        row = dict(zip(by, keys))
        row["runs"] = len(g)
        # the bridge model of the rows (old square-well files have n_steps 1 and no bridge column)
        row["bridge"] = "/".join(sorted(set(g["bridge"].astype(str)))) if "bridge" in g else (
            "none" if g["dry"].astype(str).str.lower().eq("true").all() else "square-well")
        row["n_steps"] = int(g["n_steps"].iloc[0]) if "n_steps" in g else 1
        for c in cols:
            ec = c + "_err" if c + "_err" in g else c.removeprefix("measured_") + "_err"
            err = g[ec] if ec in g else None
            row[c], row[c + "_err"] = mean_sem(g[c].to_numpy(), None if err is None else err.to_numpy())
        row.update(run_length(g))
        ev = "events_total" if "events_total" in g else ("measured_events" if "measured_events" in g else "events")
        row["events"] = int(g[ev].sum())
        row["run_wall_s"] = float(g["wall_time"].sum())
        out.append(row)
    return pd.DataFrame(out)


def _col(g: pd.DataFrame, *names):
    for n in names:
        if n in g:
            return pd.to_numeric(g[n], errors="coerce").to_numpy(float)
    return None


def run_length(g: pd.DataFrame) -> dict:
    """Run length and stationarity of a group of runs of one state.

    ``age`` [time units]: the runs' age at the end of the measured window (``age``, else
    equilibration + measurement time); ``window``: the measured window's length; ``K_net``:
    the mean over runs of the window's exact bridge balance 2 (formations - ruptures) / N
    (the net change of K inside the window; wet rows); ``stationary``: "yes" when every run's
    window passed :func:`wetgran.stats.stationarity`, "no (k of n)" when k ageing, "untested"
    for rows without block series."""
    out = {}
    age = _col(g, "age")
    if age is None or not np.isfinite(age).any():
        eq, ms = _col(g, "equilibrate_time"), _col(g, "measure_time", "time_measured", "elapsed")
        age = (np.nan_to_num(eq) + ms) if ms is not None else None
    win = _col(g, "time_measured", "elapsed")
    out["age"] = float(np.nanmax(age)) if age is not None and np.isfinite(age).any() else float("nan")
    out["window"] = float(np.nanmean(win)) if win is not None and np.isfinite(win).any() else float("nan")
    f, r, n = _col(g, "bridge_formations"), _col(g, "ruptures"), _col(g, "n")
    wet = not g["dry"].astype(str).str.lower().eq("true").all() if "dry" in g else True
    out["K_net"] = float(np.mean(2 * (f - r) / n)) if wet and f is not None and r is not None else float("nan")
    st = g["stationary"] if "stationary" in g else None
    if st is None or st.isna().all():
        out["stationary"] = "untested"
    else:
        v = st.astype(str).str.lower()
        bad = int(v.eq("false").sum())
        out["stationary"] = "yes" if v.eq("true").all() else (f"no ({bad} of {len(v)})" if bad else "untested")
    return out


def events_total(df: pd.DataFrame) -> pd.Series:
    """All events of a md_run row: equilibration + measurement."""
    ev = df["measured_events"] if "measured_events" in df else df["events"]
    return ev + df.get("events_equilibrate", 0)


def time_measured(df: pd.DataFrame) -> pd.Series:
    """Simulated time of each md_run row's measurement window [time units]: ``time_measured``,
    else (rows written before the rename) ``elapsed``; NaN where neither."""
    cols = [pd.to_numeric(df[c], errors="coerce") for c in ("time_measured", "elapsed") if c in df]
    if not cols:
        return pd.Series(np.nan, index=df.index)
    return cols[0].fillna(cols[1]) if len(cols) == 2 else cols[0]
