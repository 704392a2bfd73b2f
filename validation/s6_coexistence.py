"""Study 6: gas-liquid coexistence of the driven wet discs by direct simulation (slab runs).

Constant-force bridges (the paper's model, staircase n_steps = MD_N_STEPS = 16, converged by
study 0), s_crit = 0.07 (and a coarser grid at 0.03), Andersen thermostat rate 1 per particle
per unit time, polydispersity 0.06, elongated periodic box (aspect Lx/Ly = 4), mean packing
fraction 0.35, started from a disordered dense slab (phi 0.70) next to a gas (phi 0.03);
80 time units of equilibration, then 160 measured in 8 blocks (wetgran.md.coexist.measure).
Main size N = 2048 (two seeds), finite-size check N = 4096 at three temperatures (one run of
N = 2048 costs ~8e7 events, 2-8 CPU minutes on the shared 2-core machine).
Columns of results/coexistence.csv (one row per s_crit, T_target, N): T_target; T_x, T_x_err
(gas-phase m<v_x^2>: the state's temperature), T_sum (gas <m v.v>), T_dense, T_dense_sum; phi_gas,
phi_gas_err, phi_dense, phi_dense_err; pressure_normal (P_xx), pressure_normal_err,
pressure_tangential; psi6_dense, dense_phase, dense_diffusion; interface_width; separated
(runs with two plateaus / runs); n, aspect, seeds, bridge, n_steps, thermostat_rate, events,
run_wall_s.
"""
import numpy as np
import pandas as pd

from wetgran.tolerances import MD_N_STEPS

from . import common

NAME = "coexistence"
TASK = "coexist"
T_MAIN = [0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.3, 1.7, 2.2, 3.0]
T_LARGE = [0.3, 0.8, 1.7]
N_LARGE = 4096
T_SCRIT2 = [0.1, 0.3, 0.8, 1.7]


def _pt(n, t, seed, s_crit=0.07, tm=160.0, te=80.0):
    return dict(n=n, temperature=t, s_crit=s_crit, aspect=4.0, phi=0.35, seed=seed, thermostat_rate=1.0,
                delta=0.06, time=tm, equilibrate=te, blocks=8, dt_sample=1.0, bridge="constant-force",
                n_steps=MD_N_STEPS)


def points(size="full"):
    if size == "tiny":
        return [_pt(300, 0.1, 0, tm=4.0, te=1.0)]
    pts = [_pt(2048, t, 0) for t in T_MAIN]
    pts += [_pt(2048, t, 1) for t in T_MAIN]
    pts += [_pt(N_LARGE, t, 0) for t in T_LARGE]
    pts += [_pt(2048, t, 0, s_crit=0.03) for t in T_SCRIT2]
    return pts


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = raw.copy()
    raw["separated"] = raw["separated"].astype(str).str.lower().eq("true")
    rows = []
    for (s, t, n), g in raw.groupby(["s_crit", "temperature", "n"], sort=True):
        row = dict(s_crit=s, T_target=t)
        for col, out in (("temperature_gas", "T_x"), ("phi_gas", "phi_gas"), ("phi_dense", "phi_dense"),
                         ("temperature_dense", "T_dense"), ("pressure_normal", "pressure_normal"),
                         ("pressure_tangential", "pressure_tangential")):
            ec = col + "_err"
            v = g[col].to_numpy(float)
            e = g[ec].to_numpy(float) if ec in g else None
            ok = np.isfinite(v)
            if ok.any():
                m, se = common.mean_sem(v[ok], None if e is None else e[ok])
            else:
                m, se = np.nan, np.nan
            row[out] = m
            if out in ("T_x", "phi_gas", "phi_dense", "T_dense", "pressure_normal", "pressure_tangential"):
                row[out + "_err"] = se
        row["T_sum"] = float(np.nanmean(g["temperature_gas_sum"])) if g["temperature_gas_sum"].notna().any() else np.nan
        row["T_dense_sum"] = float(np.nanmean(g["temperature_dense_sum"])) if g["temperature_dense_sum"].notna().any() else np.nan
        row["psi6_dense"] = float(np.nanmean(g["psi6_dense"])) if g["psi6_dense"].notna().any() else np.nan
        row["dense_phase"] = "/".join(sorted(set(g["dense_phase"].astype(str))))
        row["dense_diffusion"] = float(np.nanmean(g["dense_diffusion"])) if g["dense_diffusion"].notna().any() else np.nan
        row["interface_width"] = float(np.nanmean(g["interface_width"]))
        row["bridges_per_particle"] = float(np.nanmean(g["bridges_per_particle"]))
        row["separated"] = f"{int(g['separated'].sum())}/{len(g)}"
        row.update(n=int(n), aspect=float(g["aspect"].iloc[0]), seeds=" ".join(str(int(x)) for x in sorted(g["seed"])),
                   bridge=str(g["bridge"].iloc[0]), n_steps=int(g["n_steps"].iloc[0]),
                   thermostat_rate=float(g["thermostat_rate"].iloc[0]), events=int(g["events"].sum()),
                   run_wall_s=float(g["wall_time"].sum()))
        rows.append(row)
    return pd.DataFrame(rows)
