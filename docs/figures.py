"""Regenerate the figures of docs/theory.md: .venv/bin/python docs/figures.py"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import wetgran as wg

S = 0.07
OUT = "docs/img/"


def isotherms(conv, fname):
    cp = wg.critical_point(S, conv)
    tc = cp.T_c if cp.found else 0.25
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    phi = np.linspace(0.55, wg.PHI_J - 2e-3, 800)
    for f in (0.6, 0.8, 0.9, 1.0, 1.1, 1.3, 2.0, 4.0):
        T = tc * f
        P = wg.pressure(phi, T, S, conv)
        ax.plot(phi, np.where(P > 0, P, np.nan), lw=1.4 if f == 1.0 else 0.9, label=f"T = {T:.3f}")
    ax.plot(phi, wg.pressure_dry(phi, tc), "k--", lw=1, label=f"dry, T = {tc:.3f}")
    ax.plot(phi, wg.pressure_ideal(phi, tc), "k:", lw=1, label="ideal gas")
    if cp.found:
        sp = wg.spinodal(S, conv, critical=cp)
        x, t = sp.curve()
        ax.plot(x, [float(wg.pressure(a, b, S, conv)) for a, b in zip(x, t)], "r-", lw=2, alpha=0.6, label="spinodal")
        ax.plot(cp.phi_c, cp.P_c, "r*", ms=12, label=f"critical point T_c = {cp.T_c:.4f}")
    ax.set_yscale("log")
    ax.set_xlabel("packing fraction phi")
    ax.set_ylabel("P [E_cb / d^2]")
    ax.set_title(f"isotherms, s_crit = {S} d, convention '{conv}'" + ("" if cp.found else " (no unstable branch)"))
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(OUT + fname, dpi=100)


def p_over_pdry():
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    T = np.geomspace(0.03, 10, 300)
    for conv, ls in (("literal", "-"), ("per-dof", "--")):
        for phi in (0.1, 0.5, 0.87):
            st = wg.state(phi, T, S, conv)
            ax.plot(T, st.pressure / st.pressure_dry, ls, label=f"{conv}, phi = {phi}")
    ax.axhline(1, color="k", lw=0.5)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1)
    ax.set_xlabel("T [E_cb]")
    ax.set_ylabel("P / P_dry")
    ax.set_title("P / P_dry against T (Fig. 12), s_crit = 0.07")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT + "p_over_pdry.png", dpi=100)


def k_vs_t():
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    T = np.geomspace(0.02, 5, 300)
    for conv, ls in (("literal", "-"), ("per-dof", "--")):
        st = wg.state(0.75, T, S, conv)
        ax.plot(T, st.K, ls, color="C0", label=f"K ({conv})")
        ax.plot(T, st.K_frozen, ls, color="C1", label=f"K_frozen ({conv})")
    ax.plot(T, st.K_sites, "k:", label="K_sites")
    ax.set_xscale("log")
    ax.set_xlabel("T [E_cb]")
    ax.set_ylabel("bonds per particle")
    ax.set_title("K(T) at phi = 0.75, s_crit = 0.07 (Fig. 10(b))")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT + "k_vs_t.png", dpi=100)


def ksites_phi():
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for s in (0.07, 0.04, 0.02, 0.01, 1e-4):
        lo, hi = wg.phi_valid_range(s)
        phi = np.linspace(max(lo, 0.1), hi, 500)
        ax.plot(phi, wg.k_sites(phi, s), label=f"s_crit = {s:g}")
    ax.axhline(4, color="k", lw=0.5)
    ax.axhline(6, color="k", lw=0.5)
    ax.set_xlabel("phi")
    ax.set_ylabel("K_sites")
    ax.set_title("docking sites K_sites(phi) (Fig. 10(a))")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT + "ksites_phi.png", dpi=100)


def critical_line():
    s = np.linspace(0.013, 0.19, 36)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for conv, sc, m in (("per-dof", False, "o-"), ("per-dof", True, "s--"), ("literal", False, "^-"), ("literal", True, "v--")):
        cps = wg.critical_line(s, conv, sc)
        x = [c.s_crit for c in cps if c.found]
        a1.plot(x, [c.T_c for c in cps if c.found], m, ms=3, label=f"{conv}{' SC' if sc else ''}")
        a2.plot(x, [c.phi_c for c in cps if c.found], m, ms=3, label=f"{conv}{' SC' if sc else ''}")
    a1.axhline(0.25, color="k", lw=0.5)
    a1.plot([0.07], [0.2735], "k*", ms=10, label="paper T_c = 0.273(5)")
    a1.plot([0.07], [0.2165], "kx", ms=8, label="paper SC 0.216(5)")
    a1.set_xlabel("s_crit [d]"); a1.set_ylabel("T_c [E_cb]"); a1.legend(fontsize=7)
    ss = np.linspace(0.005, 0.2, 100)
    a2.plot(ss, wg.PHI_J / (1 + ss / 4) ** 2, "k:", label="paper's line s_crit = 4 s_bar")
    a2.plot(ss, wg.PHI_J / (1 + ss / 3) ** 2, "k-.", lw=0.7, label="s_crit = 3 s_bar")
    a2.set_xlabel("s_crit [d]"); a2.set_ylabel("phi_c"); a2.legend(fontsize=7)
    fig.suptitle("critical point against s_crit (Fig. 15)")
    fig.tight_layout()
    fig.savefig(OUT + "critical_line.png", dpi=100)


if __name__ == "__main__":
    isotherms("literal", "isotherms_literal.png")
    isotherms("per-dof", "isotherms_perdof.png")
    p_over_pdry()
    k_vs_t()
    ksites_phi()
    critical_line()
    print("figures written to", OUT)
