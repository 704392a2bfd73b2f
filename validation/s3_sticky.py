"""Study 3: sticky limit -- free cooling from T = 50 until the bridge network freezes.

Constant-force bridges (staircase n_steps = MD_N_STEPS = 16; the square-well runs are in
results/s3_sticky_square_well.csv), N = 1000, polydispersity 0.06, frozen-test chunks of 2 time units
(not 20 events per disc: the staircase makes 16 times more events per time unit), phi = phi_o = 0.71 (the packing at which the theory evaluates
K_sites), s_crit from 0.002 to 0.1, two seeds (three for the square well); a check at phi = 0.6.  Frozen: no rupture
and K constant to 0.2 % over the last 5 chunks (10 time units).
Columns of results/s3_sticky.csv: phi, s_crit; K_sim, K_sim_err (final bridges per particle,
mean and SEM over seeds); K_sites_theory (K_sites(phi_o = 0.71, s_crit)); K_sites_phi
(K_sites at the run's phi); diff, diff_sigma; frozen_runs (runs that met the criterion);
T_final (kinetic temperature left, m<v_x^2>); runs, events, run_wall_s.
"""
import numpy as np
import pandas as pd

import wetgran as wg
from wetgran.tolerances import MD_N_STEPS

from . import common

NAME = "s3_sticky"
TASK = "free_cooling"
S_CRIT = [0.1, 0.07, 0.05, 0.035, 0.02, 0.01, 0.005, 0.002]


def points(size="full"):
    m = dict(bridge="constant-force", n_steps=MD_N_STEPS)
    if size == "tiny":
        return [dict(n=64, phi=0.71, s_crit=0.05, seed=0, max_events=200_000, **m)]
    tw = dict(chunk_time=2.0, max_events=60_000_000)
    pts = [dict(n=1000, phi=0.71, s_crit=s, seed=k, **tw, **m) for s in S_CRIT for k in range(2)]
    pts += [dict(n=1000, phi=0.6, s_crit=s, seed=k, **tw, **m) for s in (0.07, 0.01) for k in range(2)]
    return pts


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (phi, s), g in raw.groupby(["phi", "s_crit"]):
        k, ke = common.mean_sem(g["K_final"].to_numpy())
        if len(g) == 1:
            ke = float(g["K_window_spread"].iloc[0])
        kt = float(wg.k_sites(wg.PHI_O, s))
        frozen = g["frozen"].astype(str).str.lower().eq("true").sum()
        rows.append(dict(phi=phi, s_crit=s, bridge=str(g["bridge"].iloc[0]) if "bridge" in g else "square-well",
                         n_steps=int(g["n_steps"].iloc[0]) if "n_steps" in g else 1, K_sim=k, K_sim_err=ke, K_sites_theory=kt, K_sites_phi=float(wg.k_sites(phi, s)),
                         diff=k - kt, diff_sigma=(k - kt) / ke if ke > 0 else np.nan, frozen_runs=int(frozen),
                         T_final=float(g["temperature_final"].mean()), runs=len(g), events=int(g["events"].sum()),
                         run_wall_s=float(g["wall_time"].sum())))
    return pd.DataFrame(rows)
