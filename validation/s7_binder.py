"""Study 7: Binder cumulants of sub-box densities near the top of the binodal (s_crit = 0.07).

Constant-force bridges (n_steps = MD_N_STEPS = 16), Andersen rate 1, polydispersity 0.06, square
periodic box, N = 1024, started homogeneous at phi = 0.33 (about the rectilinear diameter of the
slab runs), 150 time units of equilibration, 250 measured in 5 blocks, sampled every time unit;
the box (side L = 49 d) cut into 4 x 4 and 8 x 8 sub-boxes (sides L/4 = 12 d, L/8 = 6 d)
(wetgran.md.coexist.subbox_cumulants).  Columns of results/binder.csv: temperature (target),
measured_temperature (T_x), temperature_sum, U_4, U_4_err, U_8, U_8_err, m2_4, m2_8, L_4, L_8, phi,
n, s_crit, bridge, n_steps, status.
"""
import pandas as pd

from wetgran.tolerances import MD_N_STEPS

NAME = "binder"
TASK = "subbox"
T_TARGET = [0.3, 0.45, 0.38, 0.55]
#: the larger box: N = 4096 (L = 98 d) cut into 4, 8 and 16 per side (sub-boxes 24.5, 12.3, 6.1 d)
T_TARGET_4096 = [0.3, 0.38, 0.45]


def points(size="full"):
    if size == "tiny":
        return [dict(n=300, phi=0.33, temperature=0.3, s_crit=0.07, seed=0, time=4.0, equilibrate=1.0, blocks=2,
                     divisions="2 4", bridge="constant-force", n_steps=MD_N_STEPS)]
    return [dict(n=1024, phi=0.33, temperature=t, s_crit=0.07, seed=0, time=250.0, equilibrate=150.0, blocks=5,
                 divisions="4 8", bridge="constant-force", n_steps=MD_N_STEPS) for t in T_TARGET] + [
        dict(n=4096, phi=0.33, temperature=t, s_crit=0.07, seed=0, time=300.0, equilibrate=150.0, blocks=6,
             divisions="4 8 16", bridge="constant-force", n_steps=MD_N_STEPS) for t in T_TARGET_4096]


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in raw.columns if c.startswith(("U_", "m2_", "L_"))]
    keep = ["temperature", "measured_temperature", "temperature_err", "temperature_sum", *cols, "phi", "n", "s_crit",
            "bridge", "n_steps", "events", "wall_time", "status"]
    return raw[[c for c in keep if c in raw]].sort_values("measured_temperature")
