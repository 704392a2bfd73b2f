"""Study 0a, rate against rate: does T_x alone fix the state of the driven wet packing?

Each pair of :data:`validation.s0_age.RATE_PAIRS` is a rate-5 state and the rate-1 state of
about the same T_x at the same phi (constant-force bridges, n_steps 16, N 512, s_crit 0.07,
lattice-born starts, seeds 0 and 1, the blocks of :mod:`validation.s0_age`).  For each age
window of :data:`WINDOWS` that both runs of a seed reached, the window means of K, T_x, P and
|Psi_6| (last block) are taken per run, with honest errors of their 10-unit block means
(:func:`wetgran.stats.honest_error`), then averaged over the seeds that reached it
(:func:`validation.common.mean_sem`).  ``dK = K(rate 5) - K(rate 1)`` is given raw and, where
the same phi has two rate-5 states (phi 0.75), moved to the rate-1 T_x along the rate-5 slope
dK/dT_x of that window (``dK_at_Tx``, its error with both T_x errors carried through the slope
and the slope's own); ``dK_sigma`` and ``dK_at_Tx_sigma`` are the differences over their
combined errors.
A pair **agrees** in a window when |dK| (at matched T_x where available) is within
:data:`wetgran.tolerances.STATIONARY_DRIFT_SIGMA` combined errors.

    python -m validation.s0_rate_report      # writes results/s0_rate.csv and docs/img/val-rate.png
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from wetgran import stats
from wetgran.tolerances import STATIONARY_DRIFT_SIGMA

from . import s0_age
from .common import mean_sem
from .s0_age_report import read

HERE = Path(__file__).resolve().parent
TABLE = s0_age.RESULTS / "s0_rate.csv"
FIGURE = HERE.parent / "docs" / "img" / "val-rate.png"
#: age windows compared [time units]
WINDOWS = ((20.0, 50.0), (50.0, 100.0), (100.0, 200.0), (200.0, 400.0), (400.0, 900.0), (900.0, 2000.0))
OBS = ("K", "T_x", "P")


def window_means(b: pd.DataFrame, lo: float, hi: float) -> dict | None:
    """One run's means over the blocks inside [lo, hi] with honest errors; None unless the run
    reached ``hi``."""
    if b.empty or float(b["t_end"].max()) < hi - 1e-9:
        return None
    w = b[(b["t_start"] >= lo - 1e-9) & (b["t_end"] <= hi + 1e-9)].sort_values("t_end")
    if len(w) < 3:
        return None
    out = {}
    for k in OBS:
        v = w[k].to_numpy(float)
        out[k], out[k + "_err"] = float(np.mean(v)), stats.honest_error(v)
    out["psi6"] = float(w["psi6_end"].iloc[-1])
    return out


def _state(blocks, phi, t, rate, lo, hi):
    """Seed-averaged window means of one state (phi, T_target, rate) over the seeds that
    reached ``hi``; None when none did."""
    per = []
    for seed in s0_age.SEEDS:
        run = s0_age.run_id(phi, t, "auto", seed, rate)
        m = window_means(blocks[blocks["run"] == run], lo, hi)
        if m is not None:
            per.append((seed, m))
    if not per:
        return None
    out = {"seeds": ",".join(str(s) for s, _ in per)}
    for k in OBS + ("psi6",):
        errs = None if k == "psi6" else np.array([m[k + "_err"] for _, m in per])
        out[k], out[k + "_err"] = mean_sem(np.array([m[k] for _, m in per]), errs)
    return out


def compare(blocks: pd.DataFrame) -> pd.DataFrame:
    """One row per pair and age window both rates reached (see the module docstring)."""
    rows = []
    for phi, t5, t1 in s0_age.RATE_PAIRS:
        others = [p for p in s0_age.RATE_PAIRS if p[0] == phi and p[1] != t5]
        for lo, hi in WINDOWS:
            a, b = _state(blocks, phi, t1, 1.0, lo, hi), _state(blocks, phi, t5, 5.0, lo, hi)
            if a is None or b is None:
                continue
            row = dict(phi=phi, T_target_rate1=t1, T_target_rate5=t5, window_start=lo, window_end=hi,
                       seeds_rate1=a["seeds"], seeds_rate5=b["seeds"], bridge="constant-force",
                       n_steps=s0_age.MD_N_STEPS, n=s0_age.N)
            for k in OBS + ("psi6",):
                row[f"{k}_rate1"], row[f"{k}_rate1_err"] = a[k], a[k + "_err"]
                row[f"{k}_rate5"], row[f"{k}_rate5_err"] = b[k], b[k + "_err"]
            row["dT_x"] = b["T_x"] - a["T_x"]
            row["dK"] = b["K"] - a["K"]
            err = math.hypot(a["K_err"], b["K_err"])
            row["dK_sigma"] = row["dK"] / err if err > 0 else float("nan")
            row["dP"] = b["P"] - a["P"]
            row["dP_sigma"] = row["dP"] / math.hypot(a["P_err"], b["P_err"])
            row["dK_dTx_rate5"] = row["dK_at_Tx"] = row["dK_at_Tx_sigma"] = float("nan")
            c = _state(blocks, phi, others[0][1], 5.0, lo, hi) if others else None
            if c is not None and abs(c["T_x"] - b["T_x"]) > 0:
                dk, dt = c["K"] - b["K"], c["T_x"] - b["T_x"]
                slope = dk / dt
                slope_err = abs(slope) * math.hypot(math.hypot(c["K_err"], b["K_err"]) / dk,
                                                    math.hypot(c["T_x_err"], b["T_x_err"]) / dt)
                k5 = b["K"] + slope * (a["T_x"] - b["T_x"])
                row["dK_dTx_rate5"] = slope
                row["dK_at_Tx"] = k5 - a["K"]
                # K errors, both T_x errors through the slope, and the slope's own error
                e = math.sqrt(err**2 + (slope * a["T_x_err"]) ** 2 + (slope * b["T_x_err"]) ** 2
                              + (abs(a["T_x"] - b["T_x"]) * slope_err) ** 2)
                row["dK_at_Tx_sigma"] = row["dK_at_Tx"] / e
            s = row["dK_at_Tx_sigma"] if math.isfinite(row["dK_at_Tx_sigma"]) else row["dK_sigma"]
            row["agree"] = bool(abs(s) <= STATIONARY_DRIFT_SIGMA)
            rows.append(row)
    return pd.DataFrame(rows)


def figure(blocks: pd.DataFrame, path: Path = FIGURE) -> None:
    """K and T_x against age, rate 1 solid and rate 5 dashed, one colour per pair (seed 0)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    cmap = plt.get_cmap("tab10")
    for i, (phi, t5, t1) in enumerate(s0_age.RATE_PAIRS):
        for rate, t, ls in ((1.0, t1, "-"), (5.0, t5, "--")):
            g = blocks[blocks["run"] == s0_age.run_id(phi, t, "auto", 0, rate)].sort_values("t_end")
            if g.empty:
                continue
            tm = 0.5 * (g["t_start"] + g["t_end"])
            kw = dict(color=cmap(i), ls=ls, lw=1.2, label=f"φ {phi:g}, rate {rate:g}, T_target {t:g}")
            axes[0].plot(tm, g["K"], **kw)
            axes[1].plot(tm, g["T_x"], **kw)
    for ax, lab in zip(axes, ("K (bridges per disc)", "T_x = m<v_x²> [E_cb]")):
        ax.set_xscale("log")
        ax.set_xlabel("age [time units]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Thermostat rate 1 (solid) against rate 5 (dashed) at about the same T_x: constant force "
                 "n_steps 16, N 512, s_crit 0.07, seed 0", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    blocks = read()
    table = compare(blocks) if not blocks.empty else pd.DataFrame()
    if table.empty:
        print("s0_rate_report: no window reached by both rates yet", file=sys.stderr)
        return 1
    table.to_csv(TABLE, index=False, float_format="%.6g")
    figure(blocks)
    cols = ["phi", "T_target_rate1", "T_target_rate5", "window_start", "window_end", "T_x_rate1", "T_x_rate5",
            "K_rate1", "K_rate5", "dK", "dK_sigma", "dK_at_Tx", "dK_at_Tx_sigma", "dP_sigma", "agree"]
    print(table[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
