"""Study 0a's table and figure: per run of :mod:`validation.s0_age`, the age it reached,
whether it reached a plateau (and from which age), its steady values, or its ageing law.

For each run the 10-unit blocks from age 10 on are analysed with :mod:`wetgran.stats`:

* the steady window starts where ``pymbar.timeseries.detect_equilibration`` puts it in the K
  series (the slowest observable); the run has a **plateau** when that window holds at least
  half of the run's age and 10 blocks, no observable (K, T_x, P, P_xy) drifts in it by more
  than :func:`wetgran.stats.drift_limit` of its error (:data:`wetgran.tolerances.STATIONARY_DRIFT_SIGMA`
  from 10 blocks on), and neither K nor T_x has a slope against ln t over the last decade of
  ages beyond that limit;
* otherwise it **ages**, and its law is the slope of K against ln t over the last decade of
  ages [age/10, age] (``dK_dlnt`` with its error, correlated residuals accounted for);
* ``K_15_45``, ``T_x_15_45``, ``P_15_45`` are the means over ages 15-45, the window of the
  isotherm tables, for comparison with them; ``K_last``, ``T_x_last``, ``P_last``, ``P_xy_last``
  the means over the last 10 % of the run.

    python -m validation.s0_age_report          # writes results/s0_age.csv and docs/img/val-age.png
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from wetgran import stats

from .s0_age import RESULTS

HERE = Path(__file__).resolve().parent
TABLE = RESULTS / "s0_age.csv"
FIGURE = HERE.parent / "docs" / "img" / "val-age.png"
OBS = ("K", "T_x", "P", "P_xy")


def _window_mean(b, lo, hi, col):
    m = (b["t_start"] >= lo - 1e-9) & (b["t_end"] <= hi + 1e-9)
    if not m.any():
        return float("nan")
    w = (b["t_end"] - b["t_start"])[m]
    return float(np.sum(b[col][m] * w) / np.sum(w))


def analyze_run(b: pd.DataFrame) -> dict:
    """One run's row (``b``: its block rows, sorted by age)."""
    b = b.sort_values("t_end").reset_index(drop=True)
    age = float(b["t_end"].iloc[-1])
    out = {k: b[k].iloc[0] for k in ("run", "phi", "T_target", "init", "seed", "n", "thermostat_rate", "bridge",
                                      "n_steps")}
    out["age"] = age
    late = b[b["t_start"] >= 10.0 - 1e-9].reset_index(drop=True)
    mid = 0.5 * (late["t_start"] + late["t_end"]).to_numpy()
    out["K_15_45"], out["T_x_15_45"] = _window_mean(b, 15, 45, "K"), _window_mean(b, 15, 45, "T_x")
    out["K_last"] = _window_mean(b, 0.9 * age, age, "K")
    out["T_x_last"] = _window_mean(b, 0.9 * age, age, "T_x")
    out["P_15_45"], out["P_last"] = _window_mean(b, 15, 45, "P"), _window_mean(b, 0.9 * age, age, "P")
    out["P_xy_last"] = _window_mean(b, 0.9 * age, age, "P_xy")
    out["psi6_last"] = float(b["psi6_end"].iloc[-1])
    out["lcf_last"] = float(b["lcf_end"].iloc[-1])
    if len(late) < 6:
        out.update(verdict="too short", t_steady=float("nan"))
        return out
    t0, g, neff = stats.equilibration(late["K"].to_numpy())
    steady = late.iloc[t0:]
    smid = mid[t0:]
    st = stats.stationarity(smid, {k: steady[k].to_numpy() for k in OBS})
    out["t_steady"] = float(steady["t_start"].iloc[0])
    for k in OBS:
        out[f"{k}_steady"] = float(np.mean(steady[k]))
        out[f"{k}_steady_err"] = stats.honest_error(steady[k].to_numpy())
        out[f"{k}_drift_sigma"] = st[f"{k}_drift_sigma"]
    dec = late[(mid >= age / 10)]
    d = stats.drift(np.log(0.5 * (dec["t_start"] + dec["t_end"]).to_numpy()), dec["K"].to_numpy())
    out["dK_dlnt"], out["dK_dlnt_err"] = d.slope, d.slope_err
    dt = stats.drift(np.log(0.5 * (dec["t_start"] + dec["t_end"]).to_numpy()), dec["T_x"].to_numpy())
    out["dTx_dlnt"], out["dTx_dlnt_err"] = dt.slope, dt.slope_err
    holds = (age - out["t_steady"]) >= 0.5 * age and len(steady) >= 10
    flat = all(abs(x.sigma) <= stats.drift_limit(x.n) for x in (d, dt) if not math.isnan(x.sigma))
    out["verdict"] = "plateau" if (holds and st["stationary"] and flat) else "ageing"
    return out


def analyze(blocks: pd.DataFrame) -> pd.DataFrame:
    rows = [analyze_run(g) for _, g in blocks.groupby("run", sort=False)]
    return pd.DataFrame(rows).sort_values(["init", "phi", "T_target", "seed"]).reset_index(drop=True)


def read(path: Path | None = None) -> pd.DataFrame:
    from .s0_age import read_blocks
    df = pd.DataFrame(read_blocks(path))
    for c in df.columns:
        if c not in ("run", "init", "bridge"):
            df[c] = pd.to_numeric(df[c])
    return df


def figure(blocks: pd.DataFrame, path: Path = FIGURE) -> None:
    """K, T_x, P and |Psi_6| against age (log axis), one colour per state, seeds by line style."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    blocks = blocks[blocks["thermostat_rate"] == 1.0]      # rate 5: validation.s0_rate_report
    states = blocks.groupby(["phi", "T_target", "init"], sort=True)
    cmap = plt.get_cmap("tab20")
    for i, ((phi, t, init), g) in enumerate(states):
        for seed, gs in g.groupby("seed"):
            gs = gs.sort_values("t_end")
            tm = 0.5 * (gs["t_start"] + gs["t_end"])
            kw = dict(color=cmap(i % 20), lw=1.2, ls="-" if seed == 0 else "--",
                      label=f"φ {phi:g}, T_target {t:g}{' random' if init == 'random' else ''}" if seed == 0 else None)
            axes[0, 0].plot(tm, gs["K"], **kw)
            axes[0, 1].plot(tm, gs["T_x"], **kw)
            axes[1, 0].plot(tm, gs["P"], **kw)
            axes[1, 1].plot(gs["t_end"], gs["psi6_end"], **kw)
    for ax, lab in zip(axes.flat, ("K (bridges per disc)", "T_x = m<v_x²> [E_cb]", "P [E_cb/d²]",
                                   "|Ψ6| at block end")):
        ax.set_xscale("log")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("age [time units]")
    axes[0, 0].legend(fontsize=7, ncol=2, loc="lower right")
    ages = blocks.groupby("run")["t_end"].max()
    fig.suptitle(f"Run-length chart: constant force n_steps 16, N 512, Andersen rate 1, s_crit 0.07 "
                 f"(solid seed 0, dashed seed 1; ages reached {ages.min():.0f}-{ages.max():.0f})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    blocks = read()
    if blocks.empty:
        print("s0_age_report: no block rows yet", file=sys.stderr)
        return 1
    table = analyze(blocks)
    table.to_csv(TABLE, index=False, float_format="%.6g")
    figure(blocks)
    cols = ["run", "age", "verdict", "t_steady", "K_15_45", "K_last", "dK_dlnt", "dK_dlnt_err", "T_x_15_45",
            "T_x_last"]
    print(table[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
