"""Study 0: convergence of the constant-force staircase in n_steps, in the dense wet regime.

Driven runs (Andersen, rate 1 per particle per unit time), N = 512, polydispersity 0.06,
s_crit = 0.07, phi = 0.6, 0.75, 0.85, thermostat targets T = 0.12 and 0.25 (T_x = m<v_x^2>),
two seeds, each run 40 time units of equilibration then 120 time units measured in 10 blocks
(fixed *simulated time*, so that every n_steps sees the same physics window).
n_steps = 1 is the square well (bridge = "square-well"), n_steps >= 2 the constant-force staircase.
Columns of results/s0_staircase.csv: phi, T_target, n_steps, bridge; T_sim (T_x), T_sum; K_sim, P_sim,
LCF (largest-cluster fraction, block mean), each with ``_err``; events_per_time (cost), cpu_per_time_s;
dK_sigma, dP_sigma, dT_sigma, dLCF_sigma: (value - value at n_steps = 32) / combined error (NaN where both errors vanish,
e.g. LCF = 1 exactly); chi2 (sum of the squared deviations of this row); runs, events, run_wall_s.
:func:`convergence` tabulates, per n_steps, the deviations over all (phi, T): max |dev|, chi2,
degrees of freedom and the p-value; an n_steps *agrees with n_steps = 32* when no deviation
exceeds 3 combined errors and the chi2 p-value is above 0.05 (24 comparisons: a 2-sigma cut on
each would fail a converged staircase by chance about two times in three).
"""
import numpy as np
import pandas as pd
from scipy import stats

from . import common

NAME = "s0_staircase"
TASK = "md"
N_STEPS = [1, 2, 4, 8, 16, 32]
PHI = [0.6, 0.75, 0.85]
T_TARGET = [0.12, 0.25]
FINEST = 32


def _pt(n, phi, t, k, seed, tm=120.0, te=40.0):
    model = dict(bridge="square-well") if k == 1 else dict(bridge="constant-force", n_steps=k)
    return dict(n=n, phi=phi, temperature=t, s_crit=0.07, seed=seed, dry=False, delta=0.06, thermostat_rate=1.0,
                free_cooling=False, mass_scaling=False, blocks=10, measure_time=tm, equilibrate_time=te, **model)


def points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.75, 0.25, k, 0, tm=2.0, te=0.5) for k in (1, 4)]
    return [_pt(512, phi, t, k, s) for phi in PHI for t in T_TARGET for k in N_STEPS for s in (0, 1)]


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = raw.copy()
    raw["events_total"] = common.events_total(raw)
    raw["LCF"] = raw["largest_cluster_fraction_mean"]
    raw["LCF_err"] = raw["largest_cluster_fraction_err"]
    raw["cpu_per_time"] = raw["wall_time"] / (common.time_measured(raw) + raw["equilibrate_time"].fillna(0))
    t = common.group(raw, ["phi", "temperature", "n_steps"],
                     ["measured_temperature", "pressure", "bridges_per_particle", "LCF", "events_per_time",
                      "cpu_per_time"])
    t = t.rename(columns={"temperature": "T_target", "measured_temperature": "T_sim",
                          "measured_temperature_err": "T_sim_err", "pressure": "P_sim", "pressure_err": "P_sim_err",
                          "bridges_per_particle": "K_sim", "bridges_per_particle_err": "K_sim_err",
                          "cpu_per_time": "cpu_per_time_s"})
    t["bridge"] = np.where(t["n_steps"] == 1, "square-well", "constant-force")
    t["T_sum"] = 2 * t["T_sim"]
    agree = []
    for q, e in (("K_sim", "dK_sigma"), ("P_sim", "dP_sigma"), ("T_sim", "dT_sigma"), ("LCF", "dLCF_sigma")):
        vals = []
        for _, r in t.iterrows():
            ref = t[(t["phi"] == r["phi"]) & (t["T_target"] == r["T_target"]) & (t["n_steps"] == FINEST)]
            if ref.empty:
                vals.append(np.nan)
                continue
            ref = ref.iloc[0]
            err = np.hypot(r[q + "_err"], ref[q + "_err"])
            vals.append((r[q] - ref[q]) / err if err > 0 else np.nan)
        t[e] = vals
        agree.append(e)
    t["chi2"] = np.nansum(t[agree].to_numpy() ** 2, axis=1)
    cols = ["phi", "T_target", "n_steps", "bridge", "T_sim", "T_sim_err", "T_sum", "K_sim", "K_sim_err", "P_sim",
            "P_sim_err", "LCF", "LCF_err", "events_per_time", "cpu_per_time_s", "dK_sigma", "dP_sigma", "dT_sigma",
            "dLCF_sigma", "chi2", "runs", "events", "run_wall_s"]
    return t[cols]


SIGMA_COLS = ("dK_sigma", "dP_sigma", "dT_sigma", "dLCF_sigma")


def convergence(table: pd.DataFrame) -> pd.DataFrame:
    """Per n_steps: max |deviation|, chi2, dof, p-value against n_steps = 32, relative cost, agrees."""
    rows = []
    for k, g in table.groupby("n_steps"):
        if k == FINEST:
            continue
        d = g[list(SIGMA_COLS)].to_numpy().ravel()
        d = d[np.isfinite(d)]
        chi2 = float(np.sum(d**2))
        p = float(stats.chi2.sf(chi2, d.size)) if d.size else float("nan")
        cost = float((g["events_per_time"].to_numpy() /
                      table[table["n_steps"] == FINEST]["events_per_time"].to_numpy()).mean())
        rows.append(dict(n_steps=int(k), max_abs_sigma=float(np.max(np.abs(d))), chi2=chi2, dof=int(d.size),
                         p_value=p, cost_vs_32=cost, agrees=bool(np.max(np.abs(d)) <= 3.0 and p > 0.05)))
    return pd.DataFrame(rows)


def default_n_steps(table: pd.DataFrame) -> int:
    """The cheapest n_steps (>= 2) that agrees with n_steps = 32 (see :func:`convergence`); 32 if none."""
    c = convergence(table)
    ok = c[(c["n_steps"] >= 2) & c["agrees"]]
    return int(ok["n_steps"].min()) if len(ok) else FINEST
