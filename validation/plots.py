"""Figures of docs/validation.md from the shipped tables: ``python -m validation.plots``.

Writes docs/img/val-dry-eos.png, val-contact-slope.png, val-sticky.png, val-k-vs-t.png,
val-isotherms.png, val-isotherms-hot.png (each only if its table exists).
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import wetgran as wg  # noqa: E402

from .common import RESULTS  # noqa: E402

IMG = Path(__file__).resolve().parents[1] / "docs" / "img"


def _model(t):
    """The bridge-model caption of a table: 'constant force, n_steps = 16' / 'square well'."""
    if t is None or "bridge" not in t:
        return "square well (n_steps = 1)"
    b = "/".join(sorted(set(t["bridge"].astype(str))))
    ns = "/".join(str(int(v)) for v in sorted(set(t["n_steps"]))) if "n_steps" in t else "?"
    return "square well (n_steps = 1)" if b == "square-well" else f"{b.replace('-', ' ')}, n_steps = {ns}"


def _read(name, root):
    p = Path(root) / f"{name}.csv"
    return pd.read_csv(p) if p.exists() else None


def dry_eos(t, out):
    fig, (a, b) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    x = np.linspace(0.02, 0.895, 400)
    a.semilogy(x, wg.pressure_factor_dry(x), "k-", lw=1, label="theory: 1 + 2 phi g_c (merged)")
    a.semilogy(x, 1 + 2 * x * wg.g_dilute(x), "C0:", lw=1, label="Henderson branch")
    xd = x[x > 0.6]
    a.semilogy(xd, 1 + 2 * xd * wg.g_dense(xd), "C2--", lw=1, label="dense free-volume branch")
    a.errorbar(t["phi"], t["Z_sim"], t["Z_sim_err"], fmt="o", color="C3", ms=4, capsize=2, label="MD (N=1024, delta=0.06)")
    a.set_ylabel("P/(nT)")
    a.legend(fontsize=8)
    a.set_title("Study 1: dry equation of state")
    b.errorbar(t["phi"], t["dev_pct"], t["dev_pct_err"], fmt="o", color="C3", ms=4, capsize=2)
    b.axhline(0, color="k", lw=0.8)
    b.axvline(wg.PHI_O, color="0.6", ls=":", lw=0.8)
    b.set_ylabel("g_c theory / g_c MD - 1 [%]")
    b.set_xlabel("phi")
    lim = max(5.0, float(np.nanmax(np.abs(t["dev_pct"]))) * 1.1)
    b.set_ylim(-lim, min(lim, 60))
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def contact_slope(t, out):
    fig, a = plt.subplots(figsize=(6.4, 4))
    a.axhline(wg.z_ao(), color="C0", ls="--", label=f"Z_AO = {wg.z_ao():.3f}")
    a.axhline(wg.z_corr(), color="C1", ls="-.", label=f"Z_corr = {wg.z_corr():.3f}")
    a.axhline(2.0, color="k", lw=1, label="Z = 2 (theory)")
    a.errorbar(t["phi"], t["Z_sim"], t["Z_sim_err"], fmt="o", color="C3", capsize=2,
               label="MD, -g'(0)/(phi g(0)^2), g(0) from P")
    if "Z_free" in t:
        a.errorbar(t["phi"] + 0.006, t["Z_free"], t["Z_free_err"], fmt="s", color="0.5", ms=4, capsize=2,
                   label="MD, free-intercept fit")
    a.set_xlabel("phi")
    a.set_ylabel("Z")
    a.set_title("Study 2: near-contact slope of g(s) (dry, monodisperse)")
    a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def sticky(t, out):
    fig, a = plt.subplots(figsize=(6.4, 4))
    s = np.geomspace(0.001, 0.12, 200)
    a.semilogx(s, wg.k_sites(wg.PHI_O, s), "k-", lw=1, label="theory K_sites(phi_o = 0.71, s_crit)")
    a.axhline(4, color="0.5", ls=":", label="isostatic K = 4")
    for phi, g in t.groupby("phi"):
        a.errorbar(g["s_crit"], g["K_sim"], g["K_sim_err"], fmt="o" if phi == 0.71 else "s", capsize=2,
                   label=f"MD free cooling, phi = {phi:g}")
    a.set_xlabel("s_crit [d]")
    a.set_ylabel("frozen bridge coordination K")
    a.set_title(f"Study 3: sticky limit (free cooling from T = 50, N = 1000, 3 seeds; {_model(t)})", fontsize=8)
    a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def k_vs_t(t, out):
    fig, a = plt.subplots(figsize=(6.4, 4))
    T = np.geomspace(0.03, 5, 200)
    st = wg.state(0.75, T, 0.07, "literal")
    a.semilogx(T, st.K, "k-", lw=1, label="theory K (literal at T; = per-dof at 2T)")
    a.semilogx(T, st.K_frozen, "C0--", lw=1, label="theory K_frozen")
    a.semilogx(T, wg.state(0.75, 2 * T, 0.07, "literal").K, "C1:", lw=1,
               label="theory K if bonds felt T_sum = 2T (excluded)")
    a.axhline(float(wg.k_sites(0.75, 0.07)), color="0.5", ls=":", label="K_sites(0.75, 0.07)")
    steady = t["stationary"].astype(str).eq("yes") if "stationary" in t else np.zeros(len(t), bool)
    age = f"age {t['age'].max():.0f}" if "age" in t else "age unknown"
    for sel, face, what in ((steady, "C3", "stationary"), (~steady, "white", "still ageing")):
        if sel.any():
            a.errorbar(t["T_sim"][sel], t["K_sim"][sel], t["K_sim_err"][sel], xerr=t["T_sim_err"][sel], fmt="o",
                       color="C3", mfc=face, capsize=2,
                       label=f"MD, {what} (N=512, rate 1, 2 seeds, {age}; {_model(t)})")
    a.set_xlabel("T = m<v_x^2> [E_cb]")
    a.set_ylabel("K (bridges per particle)")
    a.set_title("Study 4: K(T) at phi = 0.75, s_crit = 0.07")
    a.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _isotherm_panels(groups, out, title):
    """One column per isotherm: P(phi) (top) and P/P_dry (bottom), MD against both readings.
    ``groups``: [(label, rows of one T_target)]."""
    fig, axes = plt.subplots(2, len(groups), figsize=(3.0 * len(groups), 6.6), squeeze=False, sharex=True)
    for j, (label, g) in enumerate(groups):
        g = g.sort_values("phi")
        tm = g["T_sim"].mean()
        a, b = axes[0][j], axes[1][j]
        a.errorbar(g["phi"], g["P_sim"], g["P_sim_err"], fmt="o", color="C3", ms=4, capsize=2, label="MD")
        a.plot(g["phi"], g["P_literal"], "k-", lw=1, label="theory, literal (T = T_MD)")
        a.plot(g["phi"], g["P_perdof"], "C0--", lw=1, label="theory, per-dof (T = 2 T_MD)")
        a.plot(g["phi"], g["P_dry"], "C2:", lw=1, label="theory dry n T (1 + 2 phi g_c)")
        a.set_yscale("symlog", linthresh=0.1)
        a.axhline(0, color="0.7", lw=0.6)
        a.set_title(f"{label}\nT_MD ~ {tm:.3f} (T_sum ~ {2 * tm:.2f})", fontsize=8)
        b.errorbar(g["phi"], g["R_sim"], g["R_sim_err"], fmt="o", color="C3", ms=4, capsize=2, label="MD / MD dry")
        b.plot(g["phi"], g["R_literal"], "k-", lw=1, label="literal / dry")
        b.plot(g["phi"], g["R_perdof"], "C0--", lw=1, label="per-dof / dry")
        b.axhline(1, color="C2", ls=":", lw=1)
        b.axhline(0, color="0.7", lw=0.6)
        b.set_yscale("symlog", linthresh=0.1)
        b.set_xlabel("phi")
    axes[0][0].set_ylabel("P [E_cb/d^2]")
    axes[1][0].set_ylabel("P / P_dry (same T)")
    axes[0][0].legend(fontsize=6)
    axes[1][0].legend(fontsize=6)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def isotherms(t, out):
    """Study 5's isotherms (N = 512, rate 1, two seeds)."""
    groups = [(f"T_target {x:g}, N 512, rate 1", g) for x, g in t.groupby("T_target")]
    _isotherm_panels(groups, out, f"Study 5: isotherms at s_crit = 0.07, N = 512, rate 1, 2 seeds, {_model(t)} "
                     f"(per-dof T_c = {wg.critical_point(0.07, 'per-dof').T_c:.4f} in T_sum)")


def hot_isotherms(hot, branch, out):
    """The hotter isotherms (s5_hot: N = 512, rate 5, one seed) and the falling branch at
    N = 1024 (s5_branch: rate 5, two seeds); either table may be absent."""
    groups = []
    for t, n in ((hot, 512), (branch, 1024)):     # N: the studies' (validation/s5_isotherms.py)
        if t is not None and len(t):
            for x, g in t.groupby("T_target"):
                lo, hi = int(g["runs"].min()), int(g["runs"].max())    # one run per seed and state
                seeds = f"{lo} seed{'s' * (lo > 1)}" if lo == hi else f"{lo}-{hi} seeds"
                groups.append((f"T_target {x:g}, N {n}, rate 5, {seeds}", g))
    both = pd.concat([t for t in (hot, branch) if t is not None], ignore_index=True)
    _isotherm_panels(groups, out, f"Study 5, hotter: isotherms at s_crit = 0.07, thermostat rate 5, {_model(both)}")


def main(root=None):
    root = Path(root) if root else RESULTS
    IMG.mkdir(parents=True, exist_ok=True)
    done = []
    for name, fn, img in (("s1_dry_eos", dry_eos, "val-dry-eos.png"), ("s2_contact_slope", contact_slope, "val-contact-slope.png"),
                          ("s3_sticky", sticky, "val-sticky.png"), ("s4_k_vs_t", k_vs_t, "val-k-vs-t.png"),
                          ("s5_isotherms", isotherms, "val-isotherms.png")):
        t = _read(name, root)
        if t is not None and len(t):
            fn(t, IMG / img)
            done.append(img)
    hot, branch = _read("s5_hot", root), _read("s5_branch", root)
    if any(t is not None and len(t) for t in (hot, branch)):
        hot_isotherms(hot, branch, IMG / "val-isotherms-hot.png")
        done.append("val-isotherms-hot.png")
    from .plots_phase import main as phase_main
    done += phase_main(root, IMG)
    print("wrote " + ", ".join(done), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
