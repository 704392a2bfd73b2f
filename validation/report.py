"""Markdown tables of the shipped results (for docs/validation.md): ``python -m validation.report``."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .common import RESULTS


def _pm(v, e, nd=3):
    """v ± e with the error to two significant digits (at least ``nd`` decimals shown); "–" for NaN."""
    if not np.isfinite(v):
        return "–"
    if not np.isfinite(e):
        return f"{v:.{nd}f}"
    if e > 0:
        nd = max(nd, min(8, int(-np.floor(np.log10(e))) + 1))
    return f"{v:.{nd}f} ± {e:.{nd}f}"


def md_table(df, cols, fmt=None):
    fmt = fmt or {}
    head = "| " + " | ".join(c for c, _ in cols) + " |\n|" + "---|" * len(cols) + "\n"
    lines = []
    for _, r in df.iterrows():
        cells = []
        for _, f in cols:
            cells.append(f(r) if callable(f) else (f"{r[f]:.4g}" if isinstance(r[f], (float, np.floating)) else str(r[f])))
        lines.append("| " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def s2h_tables(t, sy) -> str:
    """Study 2h (Z at phi = 0.097 from the in-kernel pair histogram): estimates, distances from the
    theories in total errors, cubic fits and the fit-range x bin-width systematics."""
    est = {"pair flux": t[t["method"].str.contains("flux")].iloc[0],
           "time average": t[t["method"].str.contains("time")].iloc[0]}
    lines = ["| estimator | Z, free fit | Z, g(0) from P | g(0) of the free fit | g_c from P | g_c theory |",
             "|---|---|---|---|---|---|"]
    for name, r in est.items():
        lines.append(f"| {name} | {r.Z_free:.4f} ± {r.Z_free_err:.4f} (stat) ± {r.Z_free_sys:.4f} (sys) | "
                     f"{r.Z_sim:.4f} ± {r.Z_sim_err:.4f} (stat) ± {r.Z_sim_sys:.4f} (sys) | "
                     f"{r.g0_fit:.5f} ± {r.g0_fit_err:.5f} | {r.gc_virial:.5f} ± {r.gc_virial_err:.5f} | {r.gc_theory:.5f} |")
    r0 = est["pair flux"]
    lines += ["", f"Theory: simple Z = {r0.Z_theory:g}, corrected depletion Z_corr = {r0.Z_corr:.4f}, "
              f"Asakura-Oosawa Z_AO = {r0.Z_AO:.4f}; the paper's own simulation 2.0009 ± 0.0050. Distance in "
              "total errors (stat and sys in quadrature):", "",
              "| estimator | Z | from 2 | from Z_corr | from Z_AO | from the paper's 2.0009 ± 0.0050 |",
              "|---|---|---|---|---|---|"]
    for name, r in est.items():
        for lab, z, e, sy_ in (("free", r.Z_free, r.Z_free_err, r.Z_free_sys), ("g(0) from P", r.Z_sim, r.Z_sim_err,
                                                                               r.Z_sim_sys)):
            tot = float(np.hypot(e, sy_))
            lines.append(f"| {name.split()[-1] if name == 'pair flux' else 'time'}, {lab} | {z:.4f} ± {tot:.4f} | "
                         f"{(z - 2) / tot:+.1f} | {(z - r.Z_corr) / tot:+.1f} | {(z - r.Z_AO) / tot:+.1f} | "
                         f"{(z - 2.0009) / np.hypot(tot, 0.005):+.1f} |")
    cub = sy[(sy["estimator"] == "flux") & (sy["order"] == 3)].sort_values("s_fit")
    lines += ["", "Fit model, pair flux, width 0.005: a cubic in ln g instead of the quadratic:", "",
              "| s_fit | Z free (cubic) | Z g(0) from P (cubic) |", "|---|---|---|"]
    for _, r in cub[cub["width"] == 0.005].iterrows():
        lines.append(f"| {r.s_fit:g} | {r.Z_free:.4f} ± {r.Z_free_err:.4f} | {r.Z_fixed:.4f} ± {r.Z_fixed_err:.4f} |")
    for e, ename in (("flux", "pair flux"), ("time", "time average")):
        for col, lab in (("Z_free", "free fit"), ("Z_fixed", "g(0) from P")):
            q = sy[(sy["estimator"] == e) & (sy["order"] == 2)]
            widths = sorted(q["width"].unique())
            lines += ["", f"Systematics, {ename}, {lab} (rows: fit range s_fit [d]; columns: bin width / edge "
                      "spacing [d]):", "", "| s_fit \\ width | " + " | ".join(f"{w:g}" for w in widths) + " |",
                      "|---|" + "---|" * len(widths)]
            for sf, g in q.groupby("s_fit"):
                g = g.set_index("width")
                lines.append(f"| {sf:g} | " + " | ".join(f"{g.loc[w, col]:.4f} ± {g.loc[w, col + '_err']:.4f}"
                                                        if w in g.index else "–" for w in widths) + " |")
    return "\n".join(lines) + "\n"


def sections(root=None) -> dict:
    """Markdown tables keyed by study name."""
    root = Path(root) if root else RESULTS
    out = {}

    def rd(n):
        p = root / f"{n}.csv"
        return pd.read_csv(p) if p.exists() else None

    t = rd("s0_age")
    if t is not None:
        t = t[t["thermostat_rate"] == 1.0] if "thermostat_rate" in t else t    # rate 5: the s0r table
        out["s0a"] = (md_table(t, [
            ("phi", lambda r: f"{r.phi:g}"), ("T target", lambda r: f"{r.T_target:g}"),
            ("start", lambda r: "amorphous" if r.init == "random" else "lattice"), ("seed", lambda r: f"{int(r.seed)}"),
            ("age reached", lambda r: f"{r.age:.0f}"), ("verdict", lambda r: str(r.verdict)),
            ("K, ages 15-45", lambda r: f"{r.K_15_45:.3f}"), ("K, last 10 %", lambda r: f"{r.K_last:.3f}"),
            ("dK/d ln t, last decade", lambda r: _pm(r.dK_dlnt, r.dK_dlnt_err)),
            ("T_x, ages 15-45", lambda r: f"{r.T_x_15_45:.4f}"), ("T_x, last 10 %", lambda r: f"{r.T_x_last:.4f}"),
            ("P, ages 15-45", lambda r: f"{r.P_15_45:.3f}"), ("P, last 10 %", lambda r: f"{r.P_last:.3f}"),
            ("P_xy, last 10 %", lambda r: f"{r.P_xy_last:+.3f}"),
            ("psi6 at the end", lambda r: f"{r.psi6_last:.2f}")]))
    t = rd("s0_rate")
    if t is not None:
        out["s0r"] = (md_table(t, [
            ("phi", lambda r: f"{r.phi:g}"), ("T target rate 1 / 5", lambda r: f"{r.T_target_rate1:g} / {r.T_target_rate5:g}"),
            ("ages", lambda r: f"{r.window_start:.0f}-{r.window_end:.0f}"),
            ("seeds rate 1 / 5", lambda r: f"{r.seeds_rate1} / {r.seeds_rate5}"),
            ("T_x rate 1", lambda r: _pm(r.T_x_rate1, r.T_x_rate1_err, 4)),
            ("T_x rate 5", lambda r: _pm(r.T_x_rate5, r.T_x_rate5_err, 4)),
            ("K rate 1", lambda r: _pm(r.K_rate1, r.K_rate1_err)), ("K rate 5", lambda r: _pm(r.K_rate5, r.K_rate5_err)),
            ("dK (sigma)", lambda r: f"{r.dK:+.3f} ({r.dK_sigma:+.1f})"),
            ("dK at the rate-1 T_x (sigma)", lambda r: f"{r.dK_at_Tx:+.3f} ({r.dK_at_Tx_sigma:+.1f})"
             if np.isfinite(r.dK_at_Tx) else "–"),
            ("P rate 1 / 5", lambda r: f"{r.P_rate1:.3f} / {r.P_rate5:.3f}"), ("dP (sigma)", lambda r: f"{r.dP_sigma:+.1f}"),
            ("psi6 rate 1 / 5", lambda r: f"{r.psi6_rate1:.2f} / {r.psi6_rate5:.2f}")]))
    t = rd("s1_dry_eos")
    if t is not None:
        out["s1"] = (md_table(t.sort_values("phi"), [
            ("phi", lambda r: f"{r.phi:g}"), ("P/(nT) MD", lambda r: _pm(r.Z_sim, r.Z_sim_err)),
            ("P/(nT) theory", lambda r: f"{r.Z_theory:.5g}"), ("g_c MD", lambda r: _pm(r.gc_sim, r.gc_sim_err)),
            ("g_c theory", lambda r: f"{r.gc_theory:.5g}"), ("theory/MD - 1 [%]", lambda r: _pm(r.dev_pct, r.dev_pct_err, 2))]))
    t = rd("s2_contact_slope")
    if t is not None:
        out["s2"] = (md_table(t, [
            ("phi", lambda r: f"{r.phi:g}"), ("Z MD (g(0) from P)", lambda r: _pm(r.Z_sim, r.Z_sim_err)),
            ("Z MD (free fit)", lambda r: _pm(r.Z_free, r.Z_free_err)), ("g(0) fit", lambda r: _pm(r.g0_fit, r.g0_fit_err)), ("g_c from P", lambda r: _pm(r.gc_virial, r.gc_virial_err)),
            ("g_c theory", lambda r: f"{r.gc_theory:.3f}"), ("pairs", lambda r: f"{int(r.pairs):,}"), ("runs", "runs")]))
    t, sy = rd("s2_contact_slope_hist"), rd("s2_contact_slope_hist_systematics")
    if t is not None and sy is not None:
        out["s2h"] = s2h_tables(t, sy)
    t = rd("s3_sticky")
    if t is not None:
        out["s3"] = (md_table(t.sort_values(["phi", "s_crit"]), [
            ("phi", lambda r: f"{r.phi:g}"), ("s_crit", lambda r: f"{r.s_crit:g}"), ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err)),
            ("K_sites(phi_o, s_crit)", lambda r: f"{r.K_sites_theory:.3f}"), ("MD - theory", lambda r: f"{r['diff']:+.3f}"),
            ("frozen/runs", lambda r: f"{int(r.frozen_runs)}/{int(r.runs)}"), ("T left", lambda r: f"{r.T_final:.3f}")]))
    t = rd("s4_k_vs_t")
    if t is not None:
        out["s4"] = (md_table(t, [
            ("T target", lambda r: f"{r.T_target:g}"), ("T_x MD", lambda r: _pm(r.T_sim, r.T_sim_err, 4)),
            ("T_sum MD", lambda r: f"{2 * r.T_sim:.4f}"),
            ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err)), ("K theory", lambda r: f"{r.K_literal:.3f}"),
            ("(MD - theory)/err", lambda r: f"{r.diff_sigma:+.1f}"), ("age", lambda r: f"{r.age:.0f}"),
            ("K_net", lambda r: f"{r.K_net:+.3f}"), ("stationary", lambda r: str(r.stationary))]))
    t = rd("s5_isotherms")
    if t is not None:
        out["s5"] = (md_table(t.sort_values(["T_target", "phi"]), [
            ("T target", lambda r: f"{r.T_target:g}"), ("phi", lambda r: f"{r.phi:g}"),
            ("T_x MD", lambda r: _pm(r.T_sim, r.T_sim_err, 4)), ("T_sum", lambda r: f"{2 * r.T_sim:.4f}"),
            ("P MD", lambda r: _pm(r.P_sim, r.P_sim_err)),
            ("P literal", lambda r: f"{r.P_literal:.3f}"), ("P per-dof", lambda r: f"{r.P_perdof:.3f}"),
            ("P dry", lambda r: f"{r.P_dry:.3f}"), ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err)),
            ("K theory", lambda r: f"{r.K_literal:.3f}"), ("largest cluster", lambda r: f"{r.largest_cluster_fraction:.2f}"),
            ("phi spread", lambda r: f"{r.phi_local_std:.3f}"), ("abs(P_xy)", lambda r: f"{r.P_xy_abs:.3f}"),
            ("age", lambda r: f"{r.age:.0f}"), ("K_net", lambda r: f"{r.K_net:+.3f}"),
            ("stationary", lambda r: str(r.stationary))]))
    t = rd("s5_checks")
    if t is not None:
        out["s5c"] = (md_table(t, [
            ("phi", lambda r: f"{r.phi:g}"), ("T target", lambda r: f"{r.T_target:g}"), ("N", lambda r: f"{int(r.n)}"),
            ("rate", lambda r: f"{r.thermostat_rate:g}"), ("T MD", lambda r: _pm(r.T_sim, r.T_sim_err, 4)),
            ("P MD", lambda r: _pm(r.P_sim, r.P_sim_err)), ("P literal(T MD)", lambda r: f"{r.P_literal:.3f}"),
            ("(P MD - P lit)/err", lambda r: f"{r.dev_literal_sigma:+.1f}"), ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err))]))
    t = rd("cost")
    if t is not None:
        out["cost"] = (md_table(t, [
            ("study", "study"), ("runs", lambda r: f"{int(r.runs)}"), ("events", lambda r: f"{r.events:.3g}"),
            ("one core [s]", lambda r: f"{r.cpu_wall_s:.0f}"), ("LocalCluster [s]", lambda r: f"{r.cluster_wall_s:.0f}"),
            ("speed-up", lambda r: f"{r.speedup:.2f}"), ("events/s (one core)", lambda r: f"{r.events_per_s:.3g}")]))
    t = rd("s6_short_boxes")
    if t is not None:
        out["s6"] = md_table(t.sort_values(["s_crit", "n", "T_target"]), [
            ("s_crit", lambda r: f"{r.s_crit:g}"), ("N", lambda r: f"{int(r.n)}"), ("T target", lambda r: f"{r.T_target:g}"),
            ("T_x (gas, or box if one phase)", lambda r: _pm(r.T_x, r.T_x_err, 3) + ("" if r.get("T_x_kind", "gas") == "gas"
                                                                                    else " (box)")),
            ("T_x dense", lambda r: _pm(r.T_dense, r.T_dense_err, 3)),
            ("phi gas", lambda r: _pm(r.phi_gas, r.phi_gas_err, 3)), ("phi dense", lambda r: _pm(r.phi_dense, r.phi_dense_err, 3)),
            ("P_N", lambda r: _pm(r.pressure_normal, r.pressure_normal_err, 3)),
            ("|psi_6|", lambda r: f"{r.psi6_dense:.2f}" if np.isfinite(r.psi6_dense) else "–"),
            ("dense phase", "dense_phase"),
            ("D dense", lambda r: f"{r.dense_diffusion:.1e}" if np.isfinite(r.dense_diffusion) else "–"),
            ("xi", lambda r: f"{r.interface_width:.1f}"), ("separated", "separated"), ("balanced", "balanced"),
            ("t_eq", lambda r: f"{r.time_equilibrate:.0f}"), ("seeds", "seeds"), ("events", lambda r: f"{r.events:.2g}")])
    t = rd("coexistence")
    if t is not None and "binodal_point" in t:
        def _room(r):
            return "–" if not np.isfinite(r.gas_room) else f"{r.gas_room:.1f} / {r.slab_room:.1f}"

        def _v(x, none):
            return none if str(x) in ("nan", "None", "") else str(x)
        out["s6b"] = md_table(t.sort_values(["n", "T_target", "start", "seed"]), [
            ("N", lambda r: f"{int(r.n)}"), ("T target", lambda r: f"{r.T_target:g}"), ("start", "start"),
            ("seed", lambda r: f"{int(r.seed)}"), ("age", lambda r: f"{r.age:.0f}"),
            ("window", lambda r: f"{r.window_start:.0f}-{r.age:.0f}"),
            ("contrast", lambda r: _pm(r.contrast, r.contrast_err, 3)), ("separated", lambda r: _v(r.separated, "undecided")),
            ("room gas / slab [widths]", _room), ("stationary", lambda r: _v(r.stationary, "untested")),
            ("T_x (gas, or box)", lambda r: _pm(r.T_x, r.T_x_err, 3)), ("T_x dense", lambda r: _pm(r.T_dense, r.T_dense_err, 3)),
            ("phi gas", lambda r: _pm(r.phi_gas, r.phi_gas_err, 3)), ("phi dense", lambda r: _pm(r.phi_dense, r.phi_dense_err, 3)),
            ("D dense", lambda r: f"{r.dense_diffusion:.1e}" if np.isfinite(r.dense_diffusion) else "–"),
            ("profile spread", lambda r: _pm(r.profile_spread, r.profile_spread_err, 3)
             if np.isfinite(r.get("profile_spread", np.nan)) else "–"),
            ("largest bridge cluster at the end", lambda r: f"{r.largest_cluster_final:.2f}"
             if np.isfinite(r.get("largest_cluster_final", np.nan)) else "–"),
            ("binodal point", lambda r: "yes" if str(r.binodal_point) == "True" else "no"),
            ("binodal point at ages", lambda r: str(r.binodal_at).replace(";", ", ")
             if "binodal_at" in r and isinstance(r.binodal_at, str) and r.binodal_at else "none")])
    t = rd("binder")
    if t is not None:
        parts = []
        for n, g in t.groupby("n"):
            g = g.dropna(axis=1, how="all")
            divs = sorted(int(k[2:]) for k in g.columns if k.startswith("U_") and not k.endswith("_err"))
            cols = [("N", lambda r: f"{int(r.n)}"), ("T target", lambda r: f"{r.temperature:g}"),
                    ("box T_x", lambda r: f"{r.measured_temperature:.4f}")]
            for d in divs:
                cols.append((f"U (L/{d} = {g[f'L_{d}'].iloc[0]:.1f} d)",
                             lambda r, d=d: _pm(r[f"U_{d}"], r[f"U_{d}_err"], 3)))
            cols.append(("events", lambda r: f"{r.events:.3g}"))
            parts.append(md_table(g.sort_values("temperature"), cols))
        out["s7"] = "\n".join(parts)
    for name, key in (("s5_hot", "s5h"), ("s5_branch", "s5b"), ("s5_init", "s5i")):
        t = rd(name)
        if t is None:
            continue
        out[key] = md_table(t.sort_values(["T_target", "phi"]), [
            ("T target", lambda r: f"{r.T_target:g}"), ("phi", lambda r: f"{r.phi:g}"),
            ("T_x MD", lambda r: _pm(r.T_sim, r.T_sim_err, 4)), ("T_sum", lambda r: f"{2 * r.T_sim:.4f}"),
            ("P MD", lambda r: _pm(r.P_sim, r.P_sim_err)),
            ("P literal", lambda r: f"{r.P_literal:.3f}"), ("P per-dof", lambda r: f"{r.P_perdof:.3f}"),
            ("P/P_dry MD", lambda r: _pm(r.R_sim, r.R_sim_err)), ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err)),
            ("K theory", lambda r: f"{r.K_literal:.3f}"), ("phi spread", lambda r: f"{r.phi_local_std:.3f}")])
    t = rd("s5_size")
    if t is not None:
        out["s5s"] = md_table(t.sort_values(["T_target", "phi", "n"]), [
            ("T target", lambda r: f"{r.T_target:g}"), ("phi", lambda r: f"{r.phi:g}"), ("N", lambda r: f"{int(r.n)}"),
            ("T_x MD", lambda r: _pm(r.T_sim, r.T_sim_err, 4)), ("P MD", lambda r: _pm(r.P_sim, r.P_sim_err)),
            ("P/P_dry MD", lambda r: _pm(r.R_sim, r.R_sim_err)), ("K MD", lambda r: _pm(r.K_sim, r.K_sim_err)),
            ("largest cluster", lambda r: f"{r.largest_cluster_fraction:.2f}"), ("phi spread", lambda r: f"{r.phi_local_std:.3f}"),
            ("seeds", lambda r: f"{int(r.runs)}")])
    return out


def main(root=None):
    for k, v in sections(root).items():
        print(f"### {k}\n\n{v}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
