"""Study 1: dry equation of state P/(nT) from phi = 0.05 to 0.88 against the merged g_c.

NVE hard discs (dry, no thermostat), polydispersity 0.06, N = 1024, two seeds per phi.
Columns of results/s1_dry_eos.csv: phi; Z_sim, Z_sim_err (P/(nT) = compressibility,
mean over seeds, SEM from blocks and seeds); gc_sim, gc_sim_err = (Z - 1)/(2 phi);
Z_theory = 1 + 2 phi g_c(phi) and gc_theory (merged contact value), gc_henderson, gc_dense
(the two branches); dev_pct, dev_pct_err = 100 (gc_theory/gc_sim - 1); dev_sigma (deviation
in units of the error); phi_local_std (spread of the packing fraction coarse-grained on
4 d cells: the homogeneous reference for study 5); runs, events, run_wall_s.
"""
import pandas as pd

import wetgran as wg

from . import common

NAME = "s1_dry_eos"
TASK = "md"
PHI = [0.88, 0.87, 0.85, 0.83, 0.80, 0.77, 0.74, 0.72, 0.70, 0.68, 0.65, 0.60, 0.50, 0.40, 0.30, 0.20, 0.10, 0.05]


def points(size="full"):
    if size == "tiny":
        phis, n, ev, eq, seeds = [0.3, 0.8], 64, 4000, 1000, [0]
    else:
        phis, n, ev, eq, seeds = PHI, 1024, 2_000_000, 1_000_000, [0, 1]
    return [dict(n=n, phi=p, temperature=1.0, s_crit=0.07, seed=s, dry=True, delta=0.06,
                 thermostat_rate=0.0, free_cooling=True, n_steps=1, mass_scaling=False, events=ev, blocks=20,
                 equilibrate=eq) for p in phis for s in seeds]


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = raw.copy()
    raw["events_total"] = common.events_total(raw)
    t = common.group(raw, ["phi"], ["compressibility"]).rename(
        columns={"compressibility": "Z_sim", "compressibility_err": "Z_sim_err"})
    phi = t["phi"].to_numpy()
    t["gc_sim"] = (t["Z_sim"] - 1) / (2 * phi)
    t["gc_sim_err"] = t["Z_sim_err"] / (2 * phi)
    t["Z_theory"] = wg.pressure_factor_dry(phi)
    t["gc_theory"] = wg.contact_value(phi)
    t["gc_henderson"] = wg.g_dilute(phi)
    t["gc_dense"] = wg.g_dense(phi)
    t["dev_pct"] = 100 * (t["gc_theory"] / t["gc_sim"] - 1)
    t["dev_pct_err"] = 100 * t["gc_theory"] / t["gc_sim"] ** 2 * t["gc_sim_err"]
    t["dev_sigma"] = (t["gc_theory"] - t["gc_sim"]) / t["gc_sim_err"]
    t["phi_local_std"] = raw.groupby("phi")["phi_local_std"].mean().reindex(t["phi"]).to_numpy()
    cols = ["phi", "Z_sim", "Z_sim_err", "Z_theory", "gc_sim", "gc_sim_err", "gc_theory", "gc_henderson", "gc_dense",
            "dev_pct", "dev_pct_err", "dev_sigma", "phi_local_std", "runs", "events", "run_wall_s"]
    return t[cols]
