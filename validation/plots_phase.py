"""Figures of the constant-force studies: staircase convergence (study 0) and the phase diagram
(study 6 + theory).  Called by ``python -m validation.plots``."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import wetgran as wg  # noqa: E402

from .critical_md import target_to_gas  # noqa: E402


def staircase(t: pd.DataFrame, out):
    """K, P, T and the largest-cluster fraction against n_steps, and the cost."""
    qs = (("K_sim", "K (bridges per disc)"), ("P_sim", "P [E_cb/d^2]"), ("T_sim", "T_x = m<v_x^2>"),
          ("LCF", "largest-cluster fraction"), ("events_per_time", "events per MD time unit (N = 512)"))
    fig, axes = plt.subplots(1, len(qs), figsize=(17, 3.6))
    for (phi, T), g in t.groupby(["phi", "T_target"]):
        g = g.sort_values("n_steps")
        for a, (q, lab) in zip(axes, qs):
            e = g[q + "_err"] if q + "_err" in g else None
            a.errorbar(g["n_steps"], g[q], e, fmt="o-", ms=3, capsize=2, label=f"phi={phi:g}, T={T:g}")
            a.set_xscale("log", base=2)
            a.set_xlabel("n_steps (1 = square well)")
            a.set_title(lab, fontsize=9)
    axes[-1].set_yscale("log")
    axes[0].legend(fontsize=6)
    fig.suptitle("Study 0: constant-force staircase convergence (N = 512, s_crit = 0.07, Andersen rate 1, "
                 "2 seeds, 120 time units each)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


#: mean packing fraction of the slab runs' box (validation/s6_coexistence.py)
PHI_MEAN = 0.35


def phase_diagram(c: pd.DataFrame, out, crit: dict | None = None, s_crit=0.07):
    """Simulated binodal (gas T_x) with theory spinodals, critical points and Maxwell binodals."""
    fig, ax = plt.subplots(figsize=(8.5, 7.5))
    c = c[c["s_crit"] == s_crit]
    for (n,), g in c.groupby(["n"]):
        g = g.sort_values("T_x")
        sep = g["separated"].astype(str).str.split("/").str[0].astype(int) > 0
        mk = "o" if n == c["n"].min() else "s"
        arrested = g["dense_phase"].astype(str).str.startswith("arrested") if "dense_phase" in g else sep & False
        for col, lab in (("phi_gas", "gas"), ("phi_dense", "dense")):
            m = sep & ~arrested if col == "phi_dense" else sep
            ax.errorbar(g[col][m], g["T_x"][m], xerr=g[col + "_err"][m], yerr=g["T_x_err"][m], fmt=mk,
                        color="C3" if col == "phi_dense" else "C0", ms=5 if mk == "o" else 4, mfc="none" if n != c["n"].min() else None,
                        capsize=2, label=f"MD {lab}, N = {n}, constant force n_steps {int(g['n_steps'].iloc[0])}")
        if (sep & arrested).any():
            ax.plot(g["phi_dense"][sep & arrested], g["T_x"][sep & arrested], mk, mfc="none", color="0.5",
                    label=f"MD dense phase arrested (D < 1e-3: its start density), N = {n}")
        if (~sep).any() and sep.sum() >= 2:
            # one phase: no gas of its own, so drawn at the gas T_x a slab has at that thermostat target
            # (the separated runs' target -> T_x line, extrapolated), at the box's mean phi
            ty = [target_to_gas(t, g[sep]) for t in g["T_target"][~sep]]
            ax.plot(np.full(len(ty), PHI_MEAN), ty, "x", color="0.4",
                    label=f"MD one phase (no two plateaus) at mean phi; T_x of a slab at its thermostat target, N = {n}")
    for conv, col in (("per-dof", "C2"), ("literal", "C1")):
        cp = wg.critical_point(s_crit, convention=conv)
        if not cp.found:
            ax.plot([], [], " ", label=f"theory {conv}: no critical point at s_crit = {s_crit:g}")
            continue
        # plotted in the MD's T_x (per-dof: T_theory / 2)
        f = wg.reading(conv).md_temperature(1.0)
        sp = wg.spinodal(s_crit, convention=conv)
        b = wg.binodal(s_crit, convention=conv)
        ax.plot(sp.phi_low, sp.temperature * f, "--", color=col, lw=1, label=f"theory {conv}: spinodal")
        ax.plot(sp.phi_high, sp.temperature * f, "--", color=col, lw=1)
        if b.found:
            ax.plot(b.phi_gas, b.temperature * f, "-", color=col, lw=1, label=f"theory {conv}: Maxwell binodal (equilibrium analogue)")
            ax.plot(b.phi_dense, b.temperature * f, "-", color=col, lw=1)
        ax.plot([cp.phi_c], [cp.T_c * f], "*", color=col, ms=12,
                label=f"theory {conv}: T_c {cp.T_c:.4f} (T_x {cp.T_c * f:.4f}), phi_c {cp.phi_c:.3f}")
    ax.plot([wg.PHI_O], [np.nan], " ")
    if crit:
        for m in crit.get("methods", []):
            if m.get("T_c") is None or m.get("inside_bracket") is False:
                continue
            ax.errorbar([m["phi_c"] if m.get("phi_c") is not None else np.nan], [m["T_c"]],
                        xerr=[m.get("phi_c_err") or 0], yerr=[m["T_c_err"]], fmt="D", ms=7, capsize=3,
                        label=(f"MD T_c, two-state solve, beta = {m['beta']:g}: {m['T_c']:.3f} +- {m['T_c_err']:.3f}"
                               if m["method"].startswith("two-state") else
                               f"MD T_c ({m['method'][:30]}): {m['T_c']:.3f} +- {m['T_c_err']:.3f}"))
        if not crit.get("reached", False) and crit.get("bracket_T_x"):
            lo, hi = crit["bracket_T_x"]
            ax.axhspan(lo, hi if hi is not None else 0.45, color="0.85", alpha=0.6,
                       label=f"MD: top between gas T_x = {lo:.3f} and {hi:.3f} (not reached)")
    ax.axhline(wg.reading("per-dof").md_temperature(0.273), color="k", ls=":", lw=0.8, label="paper's T_c = 0.273(5) (as T_sum, i.e. T_x = 0.137)")
    ax.set_xlabel("phi")
    ax.set_ylabel("T_x = m<v_x^2> of the gas [E_cb]   (T_sum = 2 T_x)")
    ax.set_xlim(0, 0.92)
    ax.set_ylim(0, 0.45)
    ax.set_title(f"Phase diagram at s_crit = {s_crit:g}: direct simulation (constant force, Andersen rate 1) vs theory",
                 fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=6.5, loc="lower center", ncol=2, frameon=False)
    fig.tight_layout(rect=(0, 0.22, 1, 1))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(root: Path, img: Path) -> list[str]:
    done = []
    p = root / "s0_staircase.csv"
    if p.exists():
        staircase(pd.read_csv(p), img / "md-staircase-dense.png")
        done.append("md-staircase-dense.png")
    p = root / "coexistence.csv"
    if p.exists():
        cj = root / "critical_point_md.json"
        crit = json.loads(cj.read_text()) if cj.exists() else None
        phase_diagram(pd.read_csv(p), img / "val-phase-diagram.png", crit)
        done.append("val-phase-diagram.png")
    return done
