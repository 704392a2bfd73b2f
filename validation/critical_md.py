"""The simulated critical point: two independent estimates from the coexistence runs.

    python -m validation.critical_md          # reads results/coexistence.csv (+ results/binder.csv)

Method 1 (``order-parameter fit``): the width of the binodal, phi_dense - phi_gas = B (T_c - T)^beta,
fitted to the separated states nearest the top (beta fixed to the 2D-Ising 1/8, and free), with
the law of rectilinear diameters (phi_dense + phi_gas)/2 = phi_c + A (T_c - T) giving phi_c.
Method 2 (``Binder cumulant crossing``): homogeneous square-box runs at the diameter's phi_c; the
cumulant U_L = 1 - <m^4>/(3<m^2>^2) of sub-box packing fractions of two sub-box sizes L;
their crossing in T estimates T_c (one-phase: U -> 0, two-phase: U -> 2/3).
Temperatures are the gas's T_x = m<v_x^2> (the state's T); T_sum = <m v.v> is quoted too
(T_sum / T_x from the runs).  If the top of the binodal is not reached, ``reached`` is false and
the bound is the highest separated temperature.  Writes results/critical_point_md.json.
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np
import pandas as pd
from scipy.optimize import brentq, curve_fit

from wetgran.md.coexist import DENSE_MOBILE_MIN

from . import common

BETA_ISING = 0.125
#: states used for the order-parameter fit: the separated ones nearest the top
N_TOP = 6
#: a Binder crossing must be a sign change of U_a - U_b by more than this many errors on each side
BINDER_SIGMA = 2.0
#: a fit whose chi2 per degree of freedom exceeds this does not describe the data (not "reached")
CHI2_OK = 4.0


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


def two_state_tc(T, dphi, diam, beta):
    """T_c and phi_c from two states: dphi_i = B (T_c - T_i)^beta solved exactly for (B, T_c);
    phi_c from the straight diameter through the two states at T_c.  NaN if no solution above both T."""
    T, dphi, diam = (np.asarray(a, float) for a in (T, dphi, diam))
    i, j = np.argsort(T)
    if not (dphi[i] > dphi[j] > 0):
        return float("nan"), float("nan")
    r = (dphi[i] / dphi[j]) ** (1.0 / beta)          # (T_c - T_i) / (T_c - T_j)
    tc = (r * T[j] - T[i]) / (r - 1.0)
    slope = (diam[j] - diam[i]) / (T[j] - T[i])
    return float(tc), float(diam[i] + slope * (tc - T[i]))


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


def analyze(root=None, s_crit=0.07, n=1024, binder=True):
    res_dir = common.RESULTS if root is None else root
    c = pd.read_csv(res_dir / "coexistence.csv")
    c = c[(c["s_crit"] == s_crit) & (c["n"] == n)].sort_values("T_x")
    sep = c[c["separated"].astype(str).str.split("/").str[0].astype(int) > 0]
    sep = sep[np.isfinite(sep["phi_dense"]) & np.isfinite(sep["phi_gas"])]
    out = {"s_crit": s_crit, "n": n, "bridge": str(c["bridge"].iloc[0]), "n_steps": int(c["n_steps"].iloc[0]),
           "thermostat_rate": float(c["thermostat_rate"].iloc[0]), "temperature": "gas T_x = m<v_x^2>",
           "methods": []}
    # T_sum / T_x of the gas (from the separated runs: a one-phase row's T_x is the box's)
    t_sum_ratio = float(np.nanmean(sep["T_sum"] / sep["T_x"])) if len(sep) else float(np.nanmean(c["T_sum"] / c["T_x"]))
    out["T_sum_over_T_x"] = t_sum_ratio
    # the bracket is located in the control parameter (the thermostat target): a run without two
    # plateaus has no gas phase, so no gas T_x of its own; its upper end is carried to the gas T_x
    # by the separated runs' target -> gas-T_x relation (target_to_gas, extrapolated)
    top_sep = sep.sort_values("T_target").tail(1)
    highest_sep = float(top_sep["T_x"].iloc[0]) if len(sep) else float("nan")
    hs_target = float(top_sep["T_target"].iloc[0]) if len(sep) else float("nan")
    unsep = c[(c["T_target"] > hs_target) & ~c.index.isin(sep.index)]
    out["highest_separated_T_x"] = highest_sep
    out["highest_separated_T_target"] = hs_target
    lm_target = float(unsep["T_target"].min()) if len(unsep) else None
    out["lowest_merged_T_target"] = lm_target
    out["lowest_merged_T_x"] = (target_to_gas(lm_target, sep) if lm_target is not None and len(sep) >= 2
                                else None)
    # the order-parameter fit uses separated states where the dense phase moves (above the arrested
    # regime) and the slab is in mechanical balance (steady: no net evaporation or condensation)
    moving = sep[sep["dense_diffusion"] >= DENSE_MOBILE_MIN] if "dense_diffusion" in sep else sep
    if "balanced" in moving:
        nb = moving["balanced"].astype(str).str.split("/")
        ok = nb.str[0].astype(int) >= 1      # at least one of the state's runs in mechanical balance
        out["excluded_unbalanced_T_x"] = [float(x) for x in moving.loc[~ok, "T_x"]]
        moving = moving[ok]
    top = moving.tail(N_TOP)
    if len(top) >= 3:
        T = top["T_x"].to_numpy()
        dphi = (top["phi_dense"] - top["phi_gas"]).to_numpy()
        derr = np.hypot(top["phi_dense_err"], top["phi_gas_err"]).to_numpy()
        diam = 0.5 * (top["phi_dense"] + top["phi_gas"]).to_numpy()
        for beta, name in ((BETA_ISING, "order-parameter fit, beta = 1/8 (2D Ising)"),
                           (None, "order-parameter fit, beta free")):
            try:
                f = fit_order_parameter(T, dphi, derr, beta)
            except (RuntimeError, ValueError) as exc:
                out["methods"].append({"method": name, "error": str(exc)})
                continue
            pc, pce = fit_diameter(T, diam, 0.5 * derr, f["T_c"], f["T_c_err"])
            out["methods"].append({"method": name, "T_c": f["T_c"], "T_c_err": f["T_c_err"],
                                   "T_c_sum": f["T_c"] * t_sum_ratio, "T_c_sum_err": f["T_c_err"] * t_sum_ratio,
                                   "phi_c": pc, "phi_c_err": pce, "beta": f["beta"], "beta_err": f["beta_err"],
                                   "chi2_dof": f["chi2_dof"], "points": int(T.size),
                                   "T_range": [float(T.min()), float(T.max())]})
    elif len(top) == 2:
        # two states: B and T_c exactly determined for a fixed beta; errors by resampling the inputs
        T = top["T_x"].to_numpy()
        Te = top["T_x_err"].to_numpy()
        dphi = (top["phi_dense"] - top["phi_gas"]).to_numpy()
        derr = np.hypot(top["phi_dense_err"], top["phi_gas_err"]).to_numpy()
        diam = 0.5 * (top["phi_dense"] + top["phi_gas"]).to_numpy()
        for beta, name in ((BETA_ISING, "two-state order-parameter solve, beta = 1/8 (2D Ising)"),
                           (0.5, "two-state order-parameter solve, beta = 1/2 (mean field), for the spread")):
            tc, pc = two_state_tc(T, dphi, diam, beta)
            rng = np.random.default_rng(0)
            samp = [two_state_tc(T + rng.normal(0, 1, 2) * Te, dphi + rng.normal(0, 1, 2) * derr,
                                 diam + rng.normal(0, 1, 2) * 0.5 * derr, beta) for _ in range(2000)]
            samp = np.array([x for x in samp if np.isfinite(x[0])])
            out["methods"].append({"method": name, "T_c": tc, "T_c_err": float(np.std(samp[:, 0])),
                                   "T_c_sum": tc * t_sum_ratio, "T_c_sum_err": float(np.std(samp[:, 0])) * t_sum_ratio,
                                   "phi_c": pc, "phi_c_err": float(np.std(samp[:, 1])), "beta": beta, "points": 2,
                                   "T_range": [float(T.min()), float(T.max())],
                                   "note": "exactly determined by two separated states with a mobile dense phase "
                                           "(no degrees of freedom left); a free-beta fit needs three"})
    else:
        out["methods"].append({"method": "order-parameter fit (beta = 1/8 and free) with rectilinear diameter",
                               "note": f"not possible: {len(top)} separated state(s) with a mobile dense phase "
                                       "(2 needed for a fixed beta, 3 for a free one)"})
    bpath = res_dir / "binder.csv"
    if binder and bpath.exists():
        b = pd.read_csv(bpath)
        b = b[(b["status"] == "ok") & (b["s_crit"] == s_crit)]
        if len(b):
            out["methods"] += binder_methods(b, c, t_sum_ratio)
    # reached: a T_c from a Binder crossing, or from an acceptable fit with degrees of freedom left
    # (>= 3 states, chi2/dof <= CHI2_OK, T_c between the highest separated and the lowest merged state);
    # an exactly determined two-state solve is reported, but does not count as having reached the top
    def acceptable(m):
        if m.get("T_c") is None:
            return False
        if m["method"].startswith("Binder"):
            hi_ = out["lowest_merged_T_x"]
            return highest_sep <= m["T_c"] and (hi_ is None or m["T_c"] <= hi_)
        hi = out["lowest_merged_T_x"]
        return (m.get("points", 0) >= 3 and m.get("chi2_dof", np.inf) <= CHI2_OK and hi is not None
                and highest_sep <= m["T_c"] <= hi)
    hi = out["lowest_merged_T_x"]
    for m in out["methods"]:
        if m.get("T_c") is not None:
            m["acceptable"] = bool(acceptable(m))
            # an estimate outside the simulated bracket contradicts the runs themselves
            m["inside_bracket"] = bool(highest_sep <= m["T_c"] and (hi is None or m["T_c"] <= hi))
    out["reached"] = bool(out["lowest_merged_T_x"] is not None and any(acceptable(m) for m in out["methods"]))
    if not out["reached"]:
        lo, hi = highest_sep, out["lowest_merged_T_x"]
        out["bound"] = (f"T_c(T_x) > {lo:.4g} (highest gas temperature with two plateaus)" if hi is None else
                        f"{lo:.4g} < T_c(T_x) < {hi:.4g}: two plateaus at thermostat target {hs_target:g} (gas "
                        f"T_x {lo:.4g}), none at {lm_target:g} (gas T_x of a slab there: {hi:.4g}, extrapolated "
                        f"from the separated runs) (N = {n}; the upper end may be a finite-size effect of broad "
                        f"interfaces)")
        out["bracket_T_x"] = [lo, hi]
        out["bracket_T_target"] = [hs_target, lm_target]
        out["bracket_T_sum"] = [lo * t_sum_ratio, None if hi is None else hi * t_sum_ratio]
    return out


def analyze_all(root=None):
    """The main estimate (s_crit = 0.07, N = 1024, both methods) plus the same order-parameter
    analysis for every other (s_crit, N) of the coexistence table: the finite-size check and the
    second s_crit."""
    res_dir = common.RESULTS if root is None else root
    out = analyze(root)
    c = pd.read_csv(res_dir / "coexistence.csv")
    others = []
    for (sc, n), _ in c.groupby(["s_crit", "n"]):
        if sc == out["s_crit"] and n == out["n"]:
            continue
        o = analyze(root, s_crit=float(sc), n=int(n), binder=False)
        others.append({k: o[k] for k in ("s_crit", "n", "reached", "highest_separated_T_x", "lowest_merged_T_x",
                                         "highest_separated_T_target", "lowest_merged_T_target", "bracket_T_target",
                                         "methods", "bound", "bracket_T_x") if k in o})
    out["other_runs"] = others
    # all sizes at this s_crit: a larger box that still separates above the main size's upper
    # bracket end shows that end to be a finite-size effect (the slab dissolves in the small box)
    same = [o for o in others if o["s_crit"] == out["s_crit"]]
    lo_all = max([out["highest_separated_T_x"]] + [o["highest_separated_T_x"] for o in same
                                                   if o.get("highest_separated_T_x") is not None])
    out["highest_separated_T_x_all_sizes"] = lo_all
    hi = out["lowest_merged_T_x"]
    if hi is not None and lo_all > hi:
        n_big = max(o["n"] for o in same if o.get("highest_separated_T_x") == lo_all)
        out["reached"] = False
        out["bound"] = (f"T_c(T_x) > {lo_all:.4g}: N = {n_big} still has two plateaus at gas T_x {lo_all:.4g}, above "
                        f"the N = {out['n']} bracket's upper end ({hi:.4g}), which is therefore a finite-size effect "
                        f"(the slab dissolves in the smaller box)")
        out["bracket_T_x"] = [lo_all, None]
        out["bracket_T_sum"] = [lo_all * out["T_sum_over_T_x"], None]
        for m in out["methods"]:
            if m.get("T_c") is not None:
                m["inside_bracket"] = bool(m["T_c"] >= lo_all)
                m["acceptable"] = bool(m.get("acceptable") and m["inside_bracket"])
    return out


def main(argv=None):
    out = analyze_all()
    path = common.RESULTS / "critical_point_md.json"
    path.write_text(json.dumps(out, indent=1, allow_nan=False, default=lambda x: None) + "\n")
    print(json.dumps(out, indent=1, default=lambda x: None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
