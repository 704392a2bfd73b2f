"""Study 4: bridge coordination under driving, K(T) at phi = 0.75, s_crit = 0.07.

Constant-force bridges (the paper's model; staircase n_steps = wetgran.tolerances.MD_N_STEPS = 16,
converged by study 0), Andersen thermostat (rate 1 per particle per unit time), N = 512, two
seeds per target T, 20 time units of equilibration then 60 measured in 10 blocks.  The earlier
square-well runs are in results/s4_k_vs_t_square_well.csv (a different model, kept as a
model-sensitivity comparison).
Columns of results/s4_k_vs_t.csv: T_target; T_sim, T_sim_err (measured m<v_x^2>); K_sim,
K_sim_err (time-averaged bridges per particle); K_literal (theory K at T = T_sim, literal),
K_perdof (theory at T = 2 T_sim, per-dof; identical bond factors, hence equal), K_sites,
K_frozen_literal; K_bonds_at_Tsum (literal theory at T = 2 T_sim, i.e. bond Boltzmann
factors exp(-V/T_sum): the reading in which the bridges would feel the summed temperature); diff_sigma = (K_sim - K_literal)/K_sim_err;
age, window, K_net, stationary (validation.common.run_length: the age at the window's end,
its length, the window's exact bridge balance and the runs' stationarity verdict); runs, events, run_wall_s.
"""
import numpy as np
import pandas as pd

import wetgran as wg
from wetgran.tolerances import MD_N_STEPS

from . import common

NAME = "s4_k_vs_t"
TASK = "md"
T_TARGET = [0.05, 0.08, 0.12, 0.2, 0.3, 0.5, 0.8, 1.5, 3.0]


def points(size="full"):
    if size == "tiny":
        ts, n, tm, te, seeds = [0.2], 64, 1.0, 0.5, [0]
    else:
        ts, n, tm, te, seeds = T_TARGET, 512, 60.0, 20.0, [0, 1]
    return [dict(n=n, phi=0.75, temperature=t, s_crit=0.07, seed=s, dry=False, delta=0.06, thermostat_rate=1.0,
                 free_cooling=False, bridge="constant-force", n_steps=MD_N_STEPS, mass_scaling=False,
                 measure_time=tm, equilibrate_time=te, blocks=10)
            for t in ts for s in seeds]


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = raw.copy()
    raw["events_total"] = common.events_total(raw)
    t = common.group(raw, ["temperature"], ["measured_temperature", "bridges_per_particle"]).rename(columns={
        "temperature": "T_target", "measured_temperature": "T_sim", "measured_temperature_err": "T_sim_err",
        "bridges_per_particle": "K_sim", "bridges_per_particle_err": "K_sim_err"})
    T = t["T_sim"].to_numpy()
    lit = wg.state(0.75, wg.reading("literal").theory_temperature(T), 0.07, "literal")
    pd_ = wg.state(0.75, wg.reading("per-dof").theory_temperature(T), 0.07, "per-dof")
    t["K_literal"] = np.asarray(lit.K, float)
    t["K_perdof"] = np.asarray(pd_.K, float)
    t["K_sites"] = np.asarray(lit.K_sites, float) * np.ones_like(T)
    t["K_frozen_literal"] = np.asarray(lit.K_frozen, float)
    t["K_bonds_at_Tsum"] = np.asarray(wg.state(0.75, 2 * T, 0.07, "literal").K, float)
    t["diff_sigma"] = (t["K_sim"] - t["K_literal"]) / t["K_sim_err"]
    t["T_sum"] = 2 * t["T_sim"]
    return t[["T_target", "bridge", "n_steps", "T_sim", "T_sim_err", "T_sum", "K_sim", "K_sim_err", "K_literal", "K_perdof", "K_sites",
              "K_frozen_literal", "K_bonds_at_Tsum", "diff_sigma", "age", "window", "K_net", "stationary", "runs",
              "events", "run_wall_s"]]
