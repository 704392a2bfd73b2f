"""Figures of the constant-force studies: staircase convergence (study 0) and the phase diagram
(study 6b + theory).  Called by ``python -m validation.plots``."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import wetgran as wg  # noqa: E402

from .critical_md import dissolved_slabs, read_binodal  # noqa: E402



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


def phase_diagram(c: pd.DataFrame, out, crit: dict | None = None, s_crit=0.07):
    """Simulated binodal of the long slabs (study 6b: gas T_x of each run's second half) with the
    theory's spinodals, critical points and Maxwell binodals.  Filled: binodal points (separated,
    stationary, room for the interfaces); ``c`` as :func:`validation.critical_md.read_binodal` reads
    it (verdicts True / False / None); open grey: separated runs that still age or lack room,
    with their ages; x: slabs that dissolved into a stationary single phase (box T_x, mean phi)."""
    fig, ax = plt.subplots(figsize=(8.5, 7.5))
    c = c[c["s_crit"] == s_crit]
    sizes = sorted(c["n"].unique())
    for n in sizes:
        g = c[c["n"] == n].sort_values("T_x")
        mk = "o" if n == sizes[0] else "s"
        point = g["binodal_point"] == True       # noqa: E712
        arrested = g["dense_phase"].astype(str).str.startswith("arrested")
        for col, lab, colour in (("phi_gas", "gas", "C0"), ("phi_dense", "dense", "C3")):
            m = point & ~arrested if col == "phi_dense" else point
            if m.any():
                ax.errorbar(g[col][m], g["T_x"][m], xerr=g[col + "_err"][m], yerr=g["T_x_err"][m], fmt=mk,
                            color=colour, ms=5, capsize=2,
                            label=f"MD binodal, {lab}, N = {n} (stationary, room for the interfaces)")
        young = (g["separated"] == True) & ~point     # noqa: E712
        if young.any():
            ages = g["age"][young]
            ax.plot(pd.concat([g["phi_gas"][young], g["phi_dense"][young]]), pd.concat([g["T_x"][young]] * 2),
                    mk, mfc="none", color="0.55", ms=5,
                    label=f"MD separated, not shown stationary or without room, N = {n} (ages {ages.min():g}" + (f"-{ages.max():g})" if ages.max() > ages.min() else ")"))
        gone = dissolved_slabs(g)
        if gone.any():
            ax.plot(g["phi_mean"][gone], g["T_x"][gone], "x", color="0.3", ms=7,
                    label=f"MD slab dissolved (stationary one phase), box T_x, N = {n}")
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
    if crit:
        for m in crit.get("methods", []):
            if m.get("T_c") is None or m.get("inside_bracket") is False:
                continue
            ax.errorbar([m["phi_c"] if m.get("phi_c") is not None else np.nan], [m["T_c"]],
                        xerr=[m.get("phi_c_err") or 0], yerr=[m["T_c_err"]], fmt="D", ms=7, capsize=3,
                        label=f"MD T_c ({m['method'][:34]}, N = {m.get('n')}): {m['T_c']:.3f} +- {m['T_c_err']:.3f}")
        lo, hi = (crit.get("bracket_T_x") or [None, None])[:2]
        if not crit.get("reached", False) and lo is not None:
            top = ax.get_ylim()[1]      # an open end: the band runs to the top of the frame
            ax.axhspan(lo, hi if hi is not None else top, color="0.85", alpha=0.6,
                       label=(f"MD: T_c above gas T_x = {lo:.3f}" if hi is None else
                              f"MD: T_c between gas T_x = {lo:.3f} and {hi:.3f}") + " (top not reached)")
            if hi is None:
                ax.set_ylim(top=top)
    ax.axhline(wg.reading("per-dof").md_temperature(0.273), color="k", ls=":", lw=0.8,
               label="paper's T_c = 0.273(5) read as T_sum (T_x = 0.137)")
    ax.axhline(0.273, color="k", ls="-.", lw=0.8, label="paper's T_c = 0.273(5) read as T_x")
    ax.set_xlabel("phi")
    ax.set_ylabel("T_x = m<v_x^2> of the gas [E_cb] (one phase: of the box)")
    ax.set_xlim(0, 0.92)
    ax.set_ylim(0, max(0.45, float(np.nanmax(c["T_x"])) + 0.03) if len(c) else 0.45)
    ax.set_title(f"Phase diagram at s_crit = {s_crit:g}: long slabs (constant force n_steps 16, Andersen rate 1, "
                 f"aspect 6) vs theory",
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
        phase_diagram(read_binodal(root), img / "val-phase-diagram.png", crit)
        done.append("val-phase-diagram.png")
    return done
