"""Study 6: gas-liquid coexistence of the driven wet discs by direct simulation (slab runs).

Constant-force bridges (the paper's model, staircase n_steps = MD_N_STEPS = 16, converged by
study 0), s_crit = 0.07 (and a coarser grid at 0.03), Andersen thermostat rate 1 per particle
per unit time, polydispersity 0.06, elongated periodic box (aspect Lx/Ly = 4), mean packing
fraction 0.35, started from a disordered dense slab (phi 0.70) next to a gas (phi 0.03).
Equilibration: at least 200 time units, then in chunks of 100 until the normal pressure is
uniform (P_xx of the dense plateau equal to the gas's within 3 errors + 0.005, on two
consecutive chunks: momentum balance of a steady slab) or 800 time units; then 300 measured in
6 blocks (wetgran.md.coexist).  Main size N = 1024 (Lx x Ly = 90 x 22), finite-size check
N = 2048 at three temperatures; a second seed at six; s_crit = 0.03 at three.  A first pass with 80 + 160 time units
(N = 2048) was not steady -- the dense slab kept expanding and the gas changing -- and is not used.
Columns of results/s6_short_boxes.csv (one row per s_crit, T_target, N): T_target; T_x, T_x_err
(gas-phase m<v_x^2>: the state's temperature; without two plateaus the box mean, T_x_kind says which), T_sum (gas <m v.v>), T_dense, T_dense_sum; phi_gas,
phi_gas_err, phi_dense, phi_dense_err; pressure_normal (P_xx), pressure_normal_err,
pressure_tangential; psi6_dense, dense_phase, dense_diffusion; interface_width; separated
(runs with two plateaus / runs); n, aspect, seeds, bridge, n_steps, thermostat_rate, events,
run_wall_s.
"""
import numpy as np
import pandas as pd

from wetgran.md.coexist import classify_dense
from wetgran.tolerances import MD_N_STEPS

from . import common

NAME = "s6_short_boxes"
TASK = "coexist"
#: thermostat targets of the main grid (s_crit = 0.07, N = 1024), hot and cold interleaved so that
#: a partial run already brackets the top
T_MAIN = [0.3, 0.45, 0.38, 0.25, 0.34, 0.41, 0.2, 0.15, 0.1, 0.36, 0.32]
N_MAIN = 1024
#: the second seed: the separated states near the top, where the critical-point fit needs them
#: (at N = 1024 no slab survives from T_target 0.34 up)
T_SEED1 = [0.25, 0.3, 0.32, 0.2]
T_LARGE = [0.25, 0.3, 0.34]
#: from this thermostat target up (to 0.4) the slab is given up to TE_MAX_TOP time units to balance
#: (at 0.34 and 0.38 it was still evaporating after 800: the first runs there are superseded)
T_TOP = 0.32
TE_MAX_TOP = 2400.0
N_LARGE = 2048
T_SCRIT2 = [0.25, 0.35, 0.45]


def _pt(n, t, seed, s_crit=0.07, tm=300.0, te=200.0, te_max=None):
    if te_max is None:
        te_max = TE_MAX_TOP if (s_crit == 0.07 and T_TOP <= t <= 0.4) else 800.0
    return dict(n=n, temperature=t, s_crit=s_crit, aspect=4.0, phi=0.35, seed=seed, thermostat_rate=1.0,
                delta=0.06, time=tm, equilibrate=te, equilibrate_max=te_max, blocks=6, dt_sample=1.0,
                bridge="constant-force", n_steps=MD_N_STEPS)


def points(size="full"):
    if size == "tiny":
        return [_pt(300, 0.1, 0, tm=4.0, te=1.0, te_max=2.0)]
    pts = [_pt(N_MAIN, t, 0) for t in T_MAIN]
    pts += [_pt(N_LARGE, t, 0) for t in T_LARGE]
    pts += [_pt(N_MAIN, t, 0, s_crit=0.03) for t in T_SCRIT2]
    pts += [_pt(N_MAIN, t, 1) for t in T_SEED1]
    return pts


#: columns that describe one phase: meaningless (and left out) for a run without two plateaus
PHASE_COLUMNS = ("phi_gas", "phi_dense", "temperature_dense")


def latest(raw: pd.DataFrame) -> pd.DataFrame:
    """Per (s_crit, temperature, n, seed) only the run with the longest equilibration allowed
    (a rerun with a larger equilibrate_max supersedes the earlier one)."""
    raw = (raw.drop_duplicates("key", keep="last") if "key" in raw else raw).copy()   # a point run twice
    raw["_te"] = pd.to_numeric(raw["equilibrate_max"], errors="coerce").fillna(0.0)
    keep = raw.groupby(["s_crit", "temperature", "n", "seed"])["_te"].transform("max") == raw["_te"]
    return raw[keep].drop(columns="_te")


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = latest(raw)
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
            if col in PHASE_COLUMNS or (col == "temperature_gas" and g["separated"].any()):
                ok &= g["separated"].to_numpy(bool)     # a phase's property: from the separated runs only
            elif col == "temperature_gas":               # no gas phase: the box's mean T_x
                v = g["measured_temperature"].to_numpy(float)
                e = None
                ok = np.isfinite(v)
            if ok.any():
                m, se = common.mean_sem(v[ok], None if e is None else e[ok])
            else:
                m, se = np.nan, np.nan
            row[out] = m
            if out in ("T_x", "phi_gas", "phi_dense", "T_dense", "pressure_normal", "pressure_tangential"):
                row[out + "_err"] = se
        row["T_x_kind"] = "gas" if g["separated"].any() else "box (one phase)"
        gs = g[g["separated"]]     # the phases' own properties come from the separated runs
        row["T_sum"] = (float(np.nanmean(gs["temperature_gas_sum"])) if gs["temperature_gas_sum"].notna().any()
                        else 2.0 * row["T_x"])
        row["T_dense_sum"] = float(np.nanmean(g["temperature_dense_sum"])) if g["temperature_dense_sum"].notna().any() else np.nan
        row["psi6_dense"] = float(np.nanmean(gs["psi6_dense"])) if gs["psi6_dense"].notna().any() else np.nan
        row["dense_phase"] = "/".join(sorted({classify_dense(float(p), float(d), bool(sp)) for p, d, sp in
                                              zip(g["psi6_dense"], g["dense_diffusion"], g["separated"])}))
        row["dense_diffusion"] = (float(np.nanmean(gs["dense_diffusion"])) if gs["dense_diffusion"].notna().any()
                                  else np.nan)
        row["interface_width"] = float(np.nanmean(g["interface_width"]))
        row["bridges_per_particle"] = float(np.nanmean(g["bridges_per_particle"]))
        row["separated"] = f"{int(g['separated'].sum())}/{len(g)}"
        if "balanced" in g:
            bal = g["balanced"].astype(str).str.lower().eq("true")
            sp = g["separated"]
            # of the separated runs (a run without a slab is trivially "balanced")
            row["balanced"] = f"{int((bal & sp).sum())}/{int(sp.sum())}" if sp.any() else f"{int(bal.sum())}/{len(g)}"
            row["P_xx_dense_minus_gas"] = float(np.nanmean(g["pressure_balance"]))
            row["P_xx_gas"] = float(np.nanmean(g["pressure_normal_gas"]))
            row["P_xx_dense"] = float(np.nanmean(g["pressure_normal_dense"]))
            row["time_equilibrate"] = float(np.nanmean(g["time_equilibrate_run"]))
        row.update(n=int(n), aspect=float(g["aspect"].iloc[0]), seeds=" ".join(str(int(x)) for x in sorted(g["seed"])),
                   bridge=str(g["bridge"].iloc[0]), n_steps=int(g["n_steps"].iloc[0]),
                   thermostat_rate=float(g["thermostat_rate"].iloc[0]), events=int(g["events"].sum()),
                   run_wall_s=float(g["wall_time"].sum()))
        rows.append(row)
    return pd.DataFrame(rows)
