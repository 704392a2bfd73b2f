"""The simulated critical point from the long-slab binodal (study 7).

    python -m validation.critical_md          # reads results/coexistence.csv (+ results/binder.csv)

Input: the per-run verdicts of study 6b (``validation.s6_slabs_report``: separated, room,
stationary over the second half of each run's age).  Per box size N:

* **bound**: the lower end is the hottest *binodal point* (separated, stationary, gas and slab
  each holding at least three interface widths) whose dense phase moves; the upper end the coolest slab that dissolved
  into a stationary single phase (its T_sum is 2 T_x: one isotropic phase).  Both ends come from stationary runs; a run that still ages
  is listed with its age and never used.  A homogeneous start that stays homogeneous is not an
  upper end (the homogeneous box coarsens too slowly to tell, study 7's Binder runs): it, a
  slab started denser than the liquid and one started looser are reported side by side
  (``both_sides``, with whether the dense densities reached from above and below agree).
* **order-parameter law**: phi_dense - phi_gas = B (T_c - T)^beta with beta = 1/8 (2D Ising)
  and free, fitted to the binodal points whose dense phase moves (D >= DENSE_MOBILE_MIN), each run
  one point; the rectilinear diameter (phi_dense + phi_gas)/2 = phi_c + A (T_c - T) gives phi_c.
  A fit needs more points than parameters (3 for beta fixed, 4 for beta free); it is fitted in
  the gas's T_x = m<v_x^2> and, separately, in its T_sum = <m v.v>.
* **Binder cumulant crossing** (``results/binder.csv``, homogeneous square boxes): the crossing of
  U_L = 1 - <m^4>/(3<m^2>^2) of two sub-box sizes, located on the thermostat target and carried to
  the gas T_x by the slabs' target -> T_x relation.

``reached`` is true when a fit with degrees of freedom left describes its points (chi2/dof <=
CHI2_OK) and its T_c lies inside a bound with both ends.  The paper's T_c = 0.273(5) is compared
with the bound in T_x and in T_sum.  Writes results/critical_point_md.json.  Units: E_cb = 1.
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np
import pandas as pd
from scipy.optimize import curve_fit

from wetgran.md.coexist import DENSE_MOBILE_MIN

from . import common

BETA_ISING = 0.125
#: a Binder crossing must be a sign change of U_a - U_b by more than this many errors on each side
BINDER_SIGMA = 2.0
#: a fit whose chi2 per degree of freedom exceeds this does not describe the data (not "reached")
CHI2_OK = 4.0
#: two starts reach one dense density when they differ by at most this many combined errors
BOTH_SIDES_SIGMA = 3.0
#: the starts of study 6b: dense slabs from above (``slab``) and below (``loose``), homogeneous (``mixed``)
STARTS = ("slab", "loose", "mixed")
SLAB_STARTS = ("slab", "loose")


def _width(T, B, Tc, beta=BETA_ISING):
    return B * np.clip(Tc - T, 1e-12, None) ** beta


def fit_order_parameter(T, dphi, err, beta=None):
    """Weighted fit of dphi = B (T_c - T)^beta; returns dict with T_c, T_c_err, B, beta, chi2/dof."""
    T, dphi, err = (np.asarray(a, float) for a in (T, dphi, err))
    err = np.where(np.isfinite(err) & (err > 0), err, np.nanmax(err[np.isfinite(err)]) if np.isfinite(err).any() else 0.01)
    tc0 = T.max() * 1.05 + 1e-3
    if beta is None:
        f = lambda t, B, Tc, b: _width(t, B, Tc, b)  # noqa: E731
        p0, lo, hi = [dphi.max() / (tc0 - T.min()) ** 0.3, tc0, 0.3], [0, T.max() + 1e-6, 0.01], [10, 10 * T.max(), 1.0]
    else:
        f = lambda t, B, Tc: _width(t, B, Tc, beta)  # noqa: E731
        p0, lo, hi = [dphi.max() / (tc0 - T.min()) ** beta, tc0], [0, T.max() + 1e-6], [10, 10 * T.max()]
    popt, pcov = curve_fit(f, T, dphi, p0=p0, sigma=err, absolute_sigma=True, bounds=(lo, hi), maxfev=50000)
    res = (dphi - f(T, *popt)) / err
    dof = max(1, T.size - len(popt))
    red = float(np.sum(res**2) / dof)
    scale = math.sqrt(max(red, 1.0))
    perr = np.sqrt(np.diag(pcov)) * scale
    out = dict(T_c=float(popt[1]), T_c_err=float(perr[1]), B=float(popt[0]), chi2_dof=red,
               beta=float(popt[2]) if beta is None else beta, beta_err=float(perr[2]) if beta is None else 0.0)
    return out


def fit_diameter(T, diam, err, T_c, T_c_err):
    """Rectilinear diameter: linear fit of (phi_d + phi_g)/2 in T, evaluated at T_c (error incl. T_c's)."""
    w = 1.0 / np.maximum(np.asarray(err, float), 1e-6) ** 2
    A = np.vstack([np.ones_like(T), T]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * diam))
    phi_c = coef[0] + coef[1] * T_c
    var = cov[0, 0] + 2 * T_c * cov[0, 1] + T_c**2 * cov[1, 1] + (coef[1] * T_c_err) ** 2
    return float(phi_c), float(math.sqrt(max(var, 0.0)))


def binder_crossing(df, d1, d2, tcol="measured_temperature"):
    """T where U_d1(T) and U_d2(T) cross (linear interpolation of the difference); error from
    the scatter of the difference propagated to the crossing.  ``tcol``: the temperature scale
    ("measured_temperature", the box's T_x, or "temperature", the thermostat target)."""
    g = df.groupby("temperature").agg({"measured_temperature": "mean", f"U_{d1}": "mean", f"U_{d2}": "mean",
                                       f"U_{d1}_err": lambda e: math.sqrt(np.sum(np.square(e))) / len(e),
                                       f"U_{d2}_err": lambda e: math.sqrt(np.sum(np.square(e))) / len(e)})
    g = g.reset_index().sort_values(tcol)
    T = g[tcol].to_numpy()
    diff = (g[f"U_{d1}"] - g[f"U_{d2}"]).to_numpy()
    derr = np.hypot(g[f"U_{d1}_err"], g[f"U_{d2}_err"]).to_numpy()
    for i in range(len(T) - 1):
        # a crossing counts when the difference changes sign by more than BINDER_SIGMA errors on
        # both sides (two noisy near-zero cumulants of a one-phase system "cross" by chance)
        if diff[i] * diff[i + 1] < 0 and min(abs(diff[i]) / derr[i], abs(diff[i + 1]) / derr[i + 1]) > BINDER_SIGMA:
            t0, t1, a, b = T[i], T[i + 1], diff[i], diff[i + 1]
            tc = t0 + (t1 - t0) * a / (a - b)
            slope = (b - a) / (t1 - t0)
            err = float(math.hypot(derr[i], derr[i + 1]) / abs(slope)) if slope else float("nan")
            return float(tc), err, g
    return None, None, g


def target_to_gas(T_target, coex):
    """The gas-phase T_x of a slab run at thermostat target ``T_target``: linear interpolation
    (and extrapolation by the end segments) of the slab runs' (T_target, T_x); the common scale
    for a method run in a homogeneous box, whose mean T_x differs from the gas's."""
    c = coex.sort_values("T_target")
    x, y = c["T_target"].to_numpy(float), c["T_x"].to_numpy(float)
    if x.size < 2:
        return float("nan")
    if T_target <= x[0]:
        return float(y[0] + (y[1] - y[0]) / (x[1] - x[0]) * (T_target - x[0]))
    if T_target >= x[-1]:
        return float(y[-1] + (y[-1] - y[-2]) / (x[-1] - x[-2]) * (T_target - x[-1]))
    return float(np.interp(T_target, x, y))


def binder_methods(b, coex, t_sum_ratio):
    """Binder crossings of every pair of neighbouring sub-box sizes at the largest N of ``b``,
    located on the thermostat-target scale and carried to the gas T_x with :func:`target_to_gas`."""
    out = []
    n = int(b["n"].max())
    b = b[b["n"] == n].dropna(axis=1, how="all")
    divs = sorted(int(k[2:]) for k in b.columns if k.startswith("U_") and not k.endswith("_err"))
    for d1, d2 in zip(divs[:-1], divs[1:]):
        tc_t, tce_t, g = binder_crossing(b, d1, d2, tcol="temperature")
        entry = {"method": f"Binder cumulant crossing (sub-boxes L/{d1} and L/{d2})", "phi": float(b["phi"].iloc[0]),
                 "n": n, "table": {"T_target": g["temperature"].round(4).tolist(),
                                   "T_x_box": g["measured_temperature"].round(5).tolist(),
                                   f"U_{d1}": g[f"U_{d1}"].round(4).tolist(), f"U_{d2}": g[f"U_{d2}"].round(4).tolist(),
                                   f"U_{d1}_err": g[f"U_{d1}_err"].round(4).tolist(),
                                   f"U_{d2}_err": g[f"U_{d2}_err"].round(4).tolist()}}
        if tc_t is not None:
            tc = target_to_gas(tc_t, coex)
            slope = (target_to_gas(tc_t + 0.01, coex) - target_to_gas(tc_t - 0.01, coex)) / 0.02
            tce = abs(slope) * tce_t
            entry.update(T_c_target=tc_t, T_c_target_err=tce_t, T_c=tc, T_c_err=tce, T_c_sum=tc * t_sum_ratio,
                         T_c_sum_err=tce * t_sum_ratio, phi_c=float(b["phi"].iloc[0]), phi_c_err=None,
                         note="crossing located in the thermostat target; T_c is the gas T_x of a slab run at that "
                              "target (the homogeneous box's own mean T_x is lower: its dense regions dissipate more)")
        else:
            entry["note"] = (f"no crossing in the temperature range simulated (none where U_{d1} - U_{d2} changes "
                             f"sign by more than {BINDER_SIGMA:g} errors on both sides)")
        out.append(entry)
    return out


#: the paper's critical temperature at s_crit = 0.07 and its error [E_cb] (Sec. IV; its T is <m v.v>)
PAPER_T_C, PAPER_T_C_ERR = 0.273, 0.005
#: the fields of a run quoted in the JSON
_RUN = ("run", "n", "T_target", "start", "seed", "age", "T_x", "T_x_err", "T_sum", "T_dense", "phi_gas", "phi_dense",
        "separated", "stationary", "room", "gas_room", "dense_phase")


def _truth(v):
    """A verdict cell of coexistence.csv as True, False or None."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    t = str(v).strip().lower()
    return True if t == "true" else False if t == "false" else None


def _run(r) -> dict:
    out = {}
    for k in _RUN:
        v = r[k] if k in r else None
        if isinstance(v, (np.floating, float)):
            v = float(v) if math.isfinite(v) else None
        elif isinstance(v, (np.integer,)):
            v = int(v)
        elif isinstance(v, (np.bool_,)):
            v = bool(v)
        out[k] = v
    for k in ("separated", "stationary", "room"):
        out[k] = _truth(out[k])
    return out


def read_binodal(root=None) -> pd.DataFrame:
    """coexistence.csv (study 6b's verdicts) with its verdict columns as True/False/None."""
    res_dir = common.RESULTS if root is None else root
    c = pd.read_csv(res_dir / "coexistence.csv")
    for k in ("separated", "stationary", "room", "binodal_point"):
        c[k] = [_truth(v) for v in c[k]]
    return c


def fits(pts: pd.DataFrame) -> list[dict]:
    """Order-parameter law (beta = 1/8 and free) with the rectilinear diameter, in T_x and in T_sum,
    on the binodal points ``pts``; a fit needs more points than parameters."""
    out = []
    dphi = (pts["phi_dense"] - pts["phi_gas"]).to_numpy(float)
    derr = np.hypot(pts["phi_dense_err"], pts["phi_gas_err"]).to_numpy(float)
    diam = 0.5 * (pts["phi_dense"] + pts["phi_gas"]).to_numpy(float)
    for beta, name, n_par in ((BETA_ISING, "order-parameter fit, beta = 1/8 (2D Ising)", 2),
                              (None, "order-parameter fit, beta free", 3)):
        entry = {"method": name, "points": int(len(pts)), "n": int(pts["n"].iloc[0]) if len(pts) else None}
        if len(pts) <= n_par:
            entry["note"] = (f"not possible: {len(pts)} binodal point(s) with a mobile dense phase, "
                             f"{n_par + 1} needed")
            out.append(entry)
            continue
        for scale, col in (("", "T_x"), ("_sum", "T_sum")):
            T = pts[col].to_numpy(float)
            try:
                f = fit_order_parameter(T, dphi, derr, beta)
            except (RuntimeError, ValueError) as exc:
                entry[f"error{scale}"] = str(exc)
                continue
            pc, pce = fit_diameter(T, diam, 0.5 * derr, f["T_c"], f["T_c_err"])
            entry.update({f"T_c{scale}": f["T_c"], f"T_c{scale}_err": f["T_c_err"], f"chi2_dof{scale}": f["chi2_dof"],
                          f"beta{scale}": f["beta"], f"beta{scale}_err": f["beta_err"]})
            if not scale:
                entry.update(phi_c=pc, phi_c_err=pce, chi2_dof=f["chi2_dof"], beta=f["beta"],
                             T_range=[float(T.min()), float(T.max())])
        out.append(entry)
    return out


def dissolved_slabs(c: pd.DataFrame) -> pd.Series:
    """Which rows of ``c`` (verdicts as :func:`read_binodal` gives them) are slabs, started dense or
    loose, that dissolved into a stationary single phase: the candidates for an upper end."""
    return c["start"].isin(SLAB_STARTS) & (c["separated"] == False) & (c["stationary"] == True)  # noqa: E712


def size_analysis(c: pd.DataFrame) -> dict:
    """The bound and the fits of one box size (rows of one N)."""
    n = int(c["n"].iloc[0])
    sep_ok = c[c["binodal_point"] == True]   # noqa: E712  (None is not a point)
    mobile = sep_ok[sep_ok["dense_diffusion"] >= DENSE_MOBILE_MIN].sort_values("T_x")
    dissolved = c[dissolved_slabs(c)]
    ageing = c[~c.index.isin(sep_ok.index) & ~c.index.isin(dissolved.index)]
    lo = mobile.sort_values("T_target").tail(1)     # (an arrested dense slab keeps its start density)
    hi = dissolved.sort_values("T_target").head(1)
    out = {"n": n, "runs": int(len(c)), "age_range": [float(c["age"].min()), float(c["age"].max())],
           "binodal_points": int(len(sep_ok)), "mobile_binodal_points": int(len(mobile)),
           "highest_separated": _run(lo.iloc[0]) if len(lo) else None,
           "lowest_dissolved": _run(hi.iloc[0]) if len(hi) else None,
           "not_used": [_run(r) for _, r in ageing.sort_values(["T_target", "start", "seed"]).iterrows()],
           "methods": fits(mobile)}
    lo_x = out["highest_separated"]["T_x"] if len(lo) else None
    hi_x = out["lowest_dissolved"]["T_x"] if len(hi) else None
    lo_s = out["highest_separated"]["T_sum"] if len(lo) else None
    # a dissolved slab is one isotropic phase: its T_sum = <m v.v> = 2 T_x (the table's T_sum is the gas's)
    hi_s = 2.0 * hi_x if hi_x is not None else None
    out["bracket_T_x"], out["bracket_T_sum"] = [lo_x, hi_x], [lo_s, hi_s]
    out["bracket_T_target"] = [float(lo["T_target"].iloc[0]) if len(lo) else None,
                               float(hi["T_target"].iloc[0]) if len(hi) else None]
    # the dense phase's own T_x at the lower end (it differs from the gas's in a driven slab)
    out["bracket_T_dense"] = [out["highest_separated"]["T_dense"] if len(lo) else None, hi_x]
    for m in out["methods"]:
        if m.get("T_c") is None:
            continue
        m["inside_bracket"] = bool((lo_x is None or m["T_c"] >= lo_x) and (hi_x is None or m["T_c"] <= hi_x))
        m["acceptable"] = bool(m["inside_bracket"] and lo_x is not None and hi_x is not None
                               and m["chi2_dof"] <= CHI2_OK)
    out["reached"] = any(m.get("acceptable") for m in out["methods"])
    if lo_x is None and hi_x is None:
        out["bound"] = f"none at N = {n}: no stationary run yet ({len(c)} runs, ages {out['age_range'][0]:g}-{out['age_range'][1]:g})"
    elif hi_x is None:
        out["bound"] = (f"T_c(T_x) > {lo_x:.4g} at N = {n} (binodal point at target {out['bracket_T_target'][0]:g}, "
                        f"age {out['highest_separated']['age']:g}; no stationary dissolved slab)")
    elif lo_x is None:
        out["bound"] = (f"T_c(T_x) < {hi_x:.4g} at N = {n} (slab dissolved at target {out['bracket_T_target'][1]:g}; "
                        f"no stationary binodal point)")
    else:
        out["bound"] = (f"{lo_x:.4g} < T_c(T_x) < {hi_x:.4g} at N = {n} (binodal point at target "
                        f"{out['bracket_T_target'][0]:g}, slab dissolved at {out['bracket_T_target'][1]:g}; the upper "
                        f"end is the one-phase box's T_x)")
    return out


def _dense_agree(g: pd.DataFrame) -> bool | None:
    """Whether the separated runs of ``g`` share one dense density within BOTH_SIDES_SIGMA combined
    errors (None with fewer than two separated runs)."""
    sep = g[g["separated"] == True]   # noqa: E712
    if len(sep) < 2:
        return None
    d, e = sep["phi_dense"].to_numpy(float), sep["phi_dense_err"].to_numpy(float)
    return bool(all(abs(d[i] - d[j]) <= BOTH_SIDES_SIGMA * math.hypot(e[i], e[j])
                    for i in range(len(d)) for j in range(i + 1, len(d))))


def both_sides(c: pd.DataFrame) -> list[dict]:
    """Each (N, target) run from more than one start (``slab`` from above, ``loose`` from below the
    dense branch, ``mixed`` homogeneous): the verdicts side by side.  ``agree``: every run decided,
    stationary and with one verdict; ``dense_agree``: the separated runs' dense densities agree."""
    out = []
    for (n, t), g in c.groupby(["n", "T_target"]):
        if len(set(g["start"])) < 2:
            continue
        v = [_truth(x) for x in g["separated"]]
        entry = {"n": int(n), "T_target": float(t)}
        for start in STARTS:
            entry[start] = [_run(r) for _, r in g[g["start"] == start].iterrows()]
        entry["agree"] = bool(all(x is not None for x in v) and len(set(v)) == 1
                              and all(_truth(x) for x in g["stationary"]))
        entry["dense_agree"] = _dense_agree(g)
        out.append(entry)
    return out


def paper_comparison(bracket_T_x, bracket_T_sum) -> dict:
    """Where the paper's T_c = 0.273(5) lies against the bound, read as T_sum (its T) and as T_x."""
    def where(br):
        lo, hi = br
        if lo is not None and PAPER_T_C + PAPER_T_C_ERR < lo:
            return "below the bound (excluded)"
        if hi is not None and PAPER_T_C - PAPER_T_C_ERR > hi:
            return "above the bound (excluded)"
        if lo is None and hi is None:
            return "no bound"
        return "inside or beyond an open end (not excluded)"
    return {"T_c": PAPER_T_C, "T_c_err": PAPER_T_C_ERR, "as_T_sum": where(bracket_T_sum), "as_T_x": where(bracket_T_x)}


def analyze(root=None, binder=True):
    res_dir = common.RESULTS if root is None else root
    c = read_binodal(res_dir)
    first = c.iloc[0]
    out = {"source": "coexistence.csv: long slab boxes (study 6b), verdicts over the second half of each run's age",
           "s_crit": float(first["s_crit"]), "bridge": str(first["bridge"]), "n_steps": int(first["n_steps"]),
           "thermostat_rate": float(first["thermostat_rate"]), "aspect": float(first["aspect"]),
           "phi_mean": float(first["phi_mean"]),
           "temperature": "gas T_x = m<v_x^2> (a one-phase row: the box's); T_sum = <m v.v> of the gas quoted apart",
           "sizes": [size_analysis(g) for _, g in c.groupby("n")], "both_sides": both_sides(c), "methods": []}
    for s in out["sizes"]:
        out["methods"] += [m for m in s["methods"] if m.get("T_c") is not None]
    sep = c[c["separated"] == True]   # noqa: E712
    ratio = sep["T_sum"] / sep["T_x"]
    out["T_sum_over_T_x"] = float(np.nanmean(ratio)) if len(sep) else None
    bpath = res_dir / "binder.csv"
    if binder and bpath.exists() and len(sep) >= 2:
        b = pd.read_csv(bpath)
        b = b[(b["status"] == "ok") & (b["s_crit"] == out["s_crit"])]
        if len(b):
            bm = binder_methods(b, sep, out["T_sum_over_T_x"])
            hot = float(sep["T_x"].max())
            for m in bm:
                if m.get("T_c") is not None:
                    # a crossing below a gas temperature where a slab still holds two phases (stationary
                    # or not) is no critical point: flagged, and not drawn
                    m["inside_bracket"] = bool(m["T_c"] >= hot and all(
                        (s["bracket_T_x"][0] is None or m["T_c"] >= s["bracket_T_x"][0]) and
                        (s["bracket_T_x"][1] is None or m["T_c"] <= s["bracket_T_x"][1]) for s in out["sizes"]))
                    m["below_separated_T_x"] = hot if m["T_c"] < hot else None
                    m["acceptable"] = False     # one crossing of one size: reported, not the estimate
            out["methods"] += bm
    los = [s["bracket_T_x"][0] for s in out["sizes"] if s["bracket_T_x"][0] is not None]
    lo_s = [s["bracket_T_sum"][0] for s in out["sizes"] if s["bracket_T_sum"][0] is not None]
    lo_t = [s["bracket_T_target"][0] for s in out["sizes"] if s["bracket_T_target"][0] is not None]
    # every size's lower end bounds T_c from below (a box can only lower the top it shows);
    # the upper end is the largest size's (a small box dissolves a slab below the true top)
    big = max(out["sizes"], key=lambda s: s["n"])
    out["highest_separated_T_x"] = max(los) if los else None
    # the hottest run with two phases whatever its stationarity (reported with its age, never a bound)
    out["highest_separated_any"] = _run(sep.sort_values("T_x").iloc[-1]) if len(sep) else None
    out["bracket_T_x"] = [max(los) if los else None, big["bracket_T_x"][1]]
    out["bracket_T_sum"] = [max(lo_s) if lo_s else None, big["bracket_T_sum"][1]]
    # the same bound on the control parameter, the thermostat's target (the phases' own T differ)
    out["bracket_T_target"] = [max(lo_t) if lo_t else None, big["bracket_T_target"][1]]
    out["reached"] = any(s["reached"] for s in out["sizes"])
    out["bound"] = "; ".join(s["bound"] for s in out["sizes"])
    out["paper"] = paper_comparison(out["bracket_T_x"], out["bracket_T_sum"])
    return out


def main(argv=None):
    out = analyze()
    path = common.RESULTS / "critical_point_md.json"
    path.write_text(json.dumps(out, indent=1, allow_nan=False, default=lambda x: None) + "\n")
    print(json.dumps({k: out[k] for k in ("reached", "bound", "bracket_T_x", "bracket_T_sum", "bracket_T_target",
                                          "paper")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
