"""Study 2: near-contact slope Z = -g'(0)/(phi g(0)^2) of dry monodisperse discs (DefinitionZ).

Two versions: the module-level study (key ``s2``, results/s2_contact_slope.csv, column
``method`` = "snapshots (KD-tree)") is the first one, kept for comparison; :class:`Histogram`
(key ``s2h``, results/s2_contact_slope_hist*.csv) redoes phi = 0.097 with the in-kernel pair
histogram at the paper's precision.

Snapshot version: g(s) histogrammed from snapshots (dt = 0.3 apart, NVE, T = 1, delta = 0), a weighted
quadratic fit of ln g on s < 0.25 per block with g(0) fixed to the block's contact value from
the pressure (exact for monodisperse hard discs: P/(nT) = 1 + 2 phi g(0)); several seeds per
phi (the most at phi = 0.097, where the paper reports Z = 2.0009 +- 0.0050).
Columns of results/s2_contact_slope.csv: phi; Z_sim, Z_sim_err (fixed-intercept fit; mean
over seeds, SEM from blocks and seeds); Z_free, Z_free_err (free-intercept fit, noisier);
g0_fit, g0_fit_err (fitted contact value of the free fit); gc_virial, gc_virial_err (contact
value from the pressure); gc_theory (merged g_c); Z_AO, Z_corr, Z_theory (= 2); pairs (pair
separations counted); runs, events, run_wall_s.
"""
import pandas as pd

import wetgran as wg

from . import common

NAME = "s2_contact_slope"
TASK = "contact_slope"


def points(size="full"):
    if size == "tiny":
        return [dict(n=64, phi=0.3, seed=0, samples=40, blocks=4, equilibrate=2000)]
    pts = [dict(n=2048, phi=0.097, seed=s, samples=10000, blocks=10, equilibrate=200_000) for s in range(8)]
    for phi in (0.2, 0.3, 0.4, 0.5, 0.6, 0.65):
        pts += [dict(n=1024, phi=phi, seed=s, samples=3000, blocks=10, equilibrate=300_000) for s in range(3)]
    return pts


def analyze(raw: pd.DataFrame) -> pd.DataFrame:
    raw = raw.copy()
    raw["events_total"] = raw["events"]
    raw["pairs_counted"] = raw["pairs_counted"].astype(float)
    rows = []
    for phi, g in raw.groupby("phi"):
        z, ze = common.mean_sem(g["Z"].to_numpy(), g["Z_err"].to_numpy())
        if "Z_fixed" in g:
            zf, zfe = common.mean_sem(g["Z_fixed"].to_numpy(), g["Z_fixed_err"].to_numpy())
            gv, gve = common.mean_sem(g["g_c_virial"].to_numpy(), g["g_c_virial_err"].to_numpy())
        else:  # rows of the first version of the task (free fit only)
            zf, zfe = float("nan"), float("nan")
            gv, gve = common.mean_sem(g["g_c_virial"].to_numpy())
        g0, g0e = common.mean_sem(g["g0_fit"].to_numpy(), g["g0_fit_err"].to_numpy())
        rows.append(dict(phi=phi, method="snapshots (KD-tree)", Z_sim=zf, Z_sim_err=zfe, Z_free=z, Z_free_err=ze, g0_fit=g0, g0_fit_err=g0e, gc_virial=gv,
                         gc_virial_err=gve, gc_theory=float(wg.contact_value(phi)), Z_AO=wg.z_ao(), Z_corr=wg.z_corr(),
                         Z_theory=2.0, pairs=int(g["pairs_counted"].sum()), runs=len(g), events=int(g["events"].sum()),
                         run_wall_s=float(g["wall_time"].sum())))
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- in-kernel pair histogram
class Histogram:
    """Study 2 redone at phi = 0.097 with the in-kernel pair histogram (task
    ``contact_slope_hist``, wetgran.md.pairhist): N = 2048 dry monodisperse NVE discs at T = 1,
    14 seeds x 60 blocks x 1000 time units, s_max = 0.3 in 60 bins (0.005 d).  Analysis in
    :mod:`validation.s2_hist_analysis` (both estimators, jackknife over blocks, fit-range and
    bin-width systematics)."""

    NAME = "s2_contact_slope_hist"
    TASK = "contact_slope_hist"

    @staticmethod
    def points(size="full"):
        if size == "tiny":
            return [dict(n=256, phi=0.097, seed=0, blocks=4, block_time=20.0, equilibrate=5000)]
        return [dict(n=2048, phi=0.097, seed=1000 + s, blocks=60, block_time=1000.0, equilibrate=200_000)
                for s in range(14)]

    @staticmethod
    def analyze(raw, folder=None):
        from .s2_hist_analysis import summary, systematics
        sys_table = systematics(raw)
        folder = common.RESULTS if folder is None else folder
        sys_table.to_csv(folder / "s2_contact_slope_hist_systematics.csv", index=False, float_format="%.6g")
        return summary(raw, sys_table)
