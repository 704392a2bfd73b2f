"""The shipped simulation results (``validation/results/``) as the main views need them.

Only rows of the constant-force bridge model are used: a row counts when its ``bridge``
column says "constant-force"; tables without that column are the old square-well runs and
are left out (they are shown, labelled, in the Validation tab only).  Every loader
tolerates an absent file, absent columns and unparsable cells (that row or field is
dropped), so the app never fails on a table that is being rewritten.  The results folder
is :func:`wgdash.paths.results_dir` (``$WGDASH_RESULTS`` or ``validation/results`` of the
checkout, or an argument).

Temperatures: the MD measures T_x = m<v_x^2>.  The theory's T is T_x under 'literal' and
T_sum = m<v.v> = 2 T_x under 'per-dof' (a ``T_sum``/``temperature_sum`` column wins), by
:meth:`wetgran.Reading.theory_temperature`.
"""
from __future__ import annotations

import csv
import json
import math

import wetgran as wg

from .paths import RESULTS_ENV, results_dir  # noqa: F401  (RESULTS_ENV: for callers and tests)

CONSTANT_FORCE = "constant-force"

#: fixed parameters of a study that its table has no column for (from the study's module
#: docstring in validation/); a column of the same name in the table wins
STUDY_PARAMS = {
    "s4_k_vs_t.csv": {"phi": 0.75, "s_crit": 0.07, "n": 512, "thermostat_rate": 1.0},
    "s5_isotherms.csv": {"s_crit": 0.07, "n": 512, "thermostat_rate": 1.0},
    "s5_hot.csv": {"s_crit": 0.07, "n": 512, "thermostat_rate": 5.0},
    "s5_branch.csv": {"s_crit": 0.07, "n": 1024, "thermostat_rate": 5.0},
    "coexistence.csv": {"s_crit": 0.07},
}

#: the tables of driven isotherms (thermostat targets T_target): study 5 (N = 512, rate 1),
#: its hotter isotherms (N = 512, rate 5) and its falling branch (N = 1024, rate 5)
ISOTHERM_TABLES = ("s5_isotherms.csv", "s5_hot.csv", "s5_branch.csv")


def num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _mtime(path):
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return None


_CACHE: dict = {}


def read_rows(name, folder=None):
    """Constant-force rows of one table, as dicts with the study's fixed parameters filled
    in; [] when the file is absent or unreadable.  Re-read when the file changes."""
    path = results_dir(folder) / name
    key, stamp = str(path), _mtime(path)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] == stamp:
        return hit[1]
    rows = []
    if stamp is not None:
        try:
            with open(path, newline="") as fh:
                for r in csv.DictReader(fh):
                    if (r.get("bridge") or "").strip() != CONSTANT_FORCE:
                        continue
                    row = dict(STUDY_PARAMS.get(name, {}))
                    row.update({k: v for k, v in r.items() if k is not None and v not in (None, "")})
                    rows.append(row)
        except (OSError, csv.Error, UnicodeDecodeError):
            rows = []
    _CACHE[key] = (stamp, rows)
    return rows


def theory_T(row, convention, tx="T_sim", tsum=("T_sum", "temperature_sum")):
    """The theory's T of a measured row under ``convention`` (None if not measured):
    :meth:`wetgran.Reading.theory_temperature` of its T_x column ``tx`` and of the first
    ``tsum`` column present."""
    t_sum = next((v for v in (num(row.get(k)) for k in tsum) if v is not None), None)
    return wg.reading(convention).theory_temperature(num(row.get(tx)), t_sum)


def theory_T_err(row, convention, tx_err="T_sim_err", tsum_err=("T_sum_err", "temperature_sum_err")):
    """The error of :func:`theory_T` (the same rule applied to the error columns)."""
    return theory_T(row, convention, tx=tx_err, tsum=tsum_err)


def hover_fields(row):
    """N, n_steps, thermostat rate, seeds, events, age (time units at the end of the measured
    window) and stationarity ("yes", "no (k of n)", "untested") of a row, as text."""
    def txt(*keys):
        for k in keys:
            v = row.get(k)
            if v not in (None, ""):
                f = num(v)
                return f"{f:.0f}" if f is not None and float(f).is_integer() else str(v)
        return "–"
    age = num(row.get("age"))
    st = row.get("stationary")
    return {"N": txt("n", "N"), "n_steps": txt("n_steps"), "rate": txt("thermostat_rate", "rate"),
            "seeds": txt("seeds", "runs"), "events": txt("events"),
            "age": f"{age:.0f}" if age is not None else "–",
            "stationarity": str(st) if st not in (None, "") and not (isinstance(st, float) and math.isnan(st))
            else "untested"}


def _close(a, b, step=1e-3):
    return a is not None and b is not None and abs(float(a) - float(b)) <= 0.5 * step + 1e-12


def isotherm(s_crit, T, convention, folder=None):
    """MD isotherm points for the isotherm plot: the isotherm (rows of one table and one
    T_target, from :data:`ISOTHERM_TABLES`) whose mean theory T is the selected T, else the
    nearest one (on a tie the earlier table's).  Returns (rows, T_shown, matched) with each
    row's phi, P, P_err, T and hover fields, or ([], None, False)."""
    groups = {}
    for name in ISOTHERM_TABLES:
        for r in read_rows(name, folder):
            if _close(num(r.get("s_crit")), s_crit):
                groups.setdefault((name, r.get("T_target")), []).append(r)
    best, best_d, best_T = None, math.inf, None
    for g in groups.values():
        ts = [theory_T(r, convention) for r in g]
        ts = [t for t in ts if t is not None]
        if not ts:
            continue
        tm = sum(ts) / len(ts)
        d = abs(tm - T)
        if d < best_d:
            best, best_d, best_T = g, d, tm
    if best is None:
        return [], None, False
    out = []
    for r in best:
        phi, P, t = num(r.get("phi")), num(r.get("P_sim")), theory_T(r, convention)
        if phi is None or P is None or t is None:
            continue
        out.append({"phi": phi, "P": P, "P_err": num(r.get("P_sim_err")) or 0.0, "T": t, **hover_fields(r)})
    out.sort(key=lambda r: r["phi"])
    # "matched": the table's isotherm lies within 2 % of the selected T (the MD thermostat's T
    # differs from its target by a few per cent at dense states)
    return out, best_T, best_d <= 0.02 * T


def temperature_points(phi, s_crit, convention, folder=None):
    """MD K(T) and P/P_dry(T) points at the selected φ and s_crit, from the K(T) study
    and the isotherms.  Returns rows with T, T_err, K, K_err, ratio, ratio_err (None where
    the table has no such column) and the hover fields."""
    out = []
    for name in ("s4_k_vs_t.csv",) + ISOTHERM_TABLES:
        for r in read_rows(name, folder):
            if not (_close(num(r.get("phi")), phi) and _close(num(r.get("s_crit")), s_crit)):
                continue
            t = theory_T(r, convention)
            if t is None:
                continue
            ratio, ratio_err = num(r.get("R_sim")), num(r.get("R_sim_err"))
            if ratio is None and num(r.get("P_sim")) is not None and num(r.get("P_dry")):
                ratio = num(r.get("P_sim")) / num(r.get("P_dry"))
            out.append({"T": t, "T_err": theory_T_err(r, convention) or 0.0, "K": num(r.get("K_sim")),
                        "K_err": num(r.get("K_sim_err")) or 0.0, "ratio": ratio, "ratio_err": ratio_err or 0.0,
                        "study": name.split("_")[0], **hover_fields(r)})
    out.sort(key=lambda r: r["T"])
    return out


def binodal(s_crit, convention, folder=None):
    """Coexisting densities (gas and dense branch) of the separated long-slab runs
    (coexistence.csv, one row per run) with the theory's T of each row.  A point's
    ``stationarity`` is "yes" only for a binodal point (stationary, with room for its interfaces);
    a run that still ages or lacks room says so (hollow in the plot), with its age."""
    out = []
    for r in read_rows("coexistence.csv", folder):
        if not _close(num(r.get("s_crit")), s_crit) or str(r.get("separated")) != "True":
            continue     # (one phase or undecided: no coexisting densities)
        t = theory_T(r, convention, tx="T_x", tsum=("T_sum",))
        te = theory_T_err(r, convention, tx_err="T_x_err", tsum_err=("T_sum_err",)) or 0.0
        arrested = str(r.get("dense_phase", "")).startswith("arrested")
        fields = hover_fields(r)
        st, room = str(r.get("stationary")), str(r.get("room"))
        fields["stationarity"] = ("yes" if st == "True" and room == "True" else
                                  "yes, but no room for the interfaces" if st == "True" else
                                  "no (still ageing)" if st == "False" else "untested")
        if fields["seeds"] == "–" and r.get("seed") not in (None, ""):
            fields["seeds"] = str(r.get("seed"))
        for branch in ("gas", "dense"):
            phi = num(r.get(f"phi_{branch}"))
            if phi is None or t is None or (branch == "dense" and arrested):
                continue     # (an arrested dense phase keeps its start density: not a coexistence point)
            out.append({"phi": phi, "phi_err": num(r.get(f"phi_{branch}_err")) or 0.0, "T": t, "T_err": te,
                        "branch": branch, **fields})
    return out


def _critical_json(folder=None):
    """critical_point_md.json as a dict when it is readable and of the constant-force model,
    else None."""
    try:
        d = json.loads((results_dir(folder) / "critical_point_md.json").read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) and d.get("bridge") == CONSTANT_FORCE else None


def critical_points(s_crit, convention, folder=None):
    """The MD critical point estimates (one per method) of critical_point_md.json, in the
    theory's T (the file's T_c is m<v_x^2>, like coexistence.csv's T_x)."""
    d = _critical_json(folder)
    if d is None:
        return []
    s = num(d.get("s_crit"))
    if s is not None and not _close(s, s_crit):
        return []
    if s is None and not _close(STUDY_PARAMS["coexistence.csv"]["s_crit"], s_crit):
        return []
    f = wg.reading(convention).theory_temperature(1.0)
    reached = bool(d.get("reached"))
    br = d.get("bracket_T_x") or []
    lo, hi = (num(br[0]), num(br[1])) if len(br) == 2 else (None, None)
    if reached:
        status = "top of the binodal reached"
    elif lo is not None and hi is not None:
        status = f"top not reached: {f * lo:.3f} < T_c < {f * hi:.3f}"
    elif lo is not None:
        status = f"top not reached: T_c > {f * lo:.3f}"
    else:
        status = "top not reached"
    out = []
    for m in d.get("methods") or []:
        if not isinstance(m, dict):
            continue
        T, phi = num(m.get("T_c")), num(m.get("phi_c"))
        if T is None or phi is None or m.get("inside_bracket") is False:
            continue     # (an estimate outside the runs' own bracket is not drawn)
        out.append({"method": f"{m.get('method', '')}; {status}", "T": f * T, "T_err": f * (num(m.get("T_c_err")) or 0.0),
                    "phi": phi, "phi_err": num(m.get("phi_c_err")) or 0.0, "reached": reached,
                    "N": "–", "n_steps": str(d.get("n_steps", "–")), "rate": str(d.get("thermostat_rate", "–")),
                    "seeds": "–", "events": "–"})
    return out


def verdict_figures(folder=None):
    """The numbers the header's one-line verdicts quote (``reading.simulation_verdict``), from
    the shipped tables; a key is absent when its table is.

    * ``perdof_ratio``: (min, max) of the per-dof theory's P/P_dry on study 5's isotherms;
    * ``md_ratio_max``: the MD's largest P/P_dry there below the jamming wall (phi < 0.88);
    * ``coexist_T_x``: the highest gas T_x at which a slab holds two phases (critical_point_md.json's
      ``highest_separated_any``), with ``coexist_stationary`` (that run's verdict) and its
      ``coexist_age``; a table without that run gives the highest stationary binodal point
      (``highest_separated_T_x``) with ``coexist_stationary`` True;
    * ``binodal_T_x``: the highest stationary binodal point's gas T_x, when it lies below a hottest
      two-phase slab that is not shown stationary.  The hottest two-phase slab is
      quoted beside it because the slabs above the binodal points still age (docs/validation.md,
      study 6b)."""
    out = {}
    rows = read_rows("s5_isotherms.csv", folder)
    perdof = [v for v in (num(r.get("R_perdof")) for r in rows) if v is not None]
    md = [num(r.get("R_sim")) for r in rows if (num(r.get("phi")) or 1.0) < 0.88]
    md = [v for v in md if v is not None]
    if perdof:
        out["perdof_ratio"] = (min(perdof), max(perdof))
    if md:
        out["md_ratio_max"] = max(md)
    d = _critical_json(folder)
    if d is not None:
        top = num(d.get("highest_separated_T_x"))
        young = d.get("highest_separated_any") if isinstance(d.get("highest_separated_any"), dict) else {}
        if num(young.get("T_x")) is not None:
            out["coexist_T_x"] = num(young["T_x"])
            out["coexist_stationary"] = young.get("stationary") is True
            out["coexist_age"] = num(young.get("age"))
            if top is not None and not out["coexist_stationary"] and top < out["coexist_T_x"]:
                out["binodal_T_x"] = top
        elif top is not None:
            out["coexist_T_x"] = top
            out["coexist_stationary"] = True
    return out
