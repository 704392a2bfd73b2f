"""Speed and accuracy of the analytic core (prints markdown tables; writes docs/img/quadrature.png).

Run: .venv/bin/python benchmarks/bench_eos.py   (JIT compile time is excluded by a warm-up call)
"""
from __future__ import annotations

import sys
import time

import numpy as np

import wetgran as wg
from wetgran import bridges as br
from wetgran.tolerances import QUAD_ORDER_COARSE


def best_of(fn, repeat=7, number=1):
    fn()  # warm-up (JIT compile, caches)
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        ts.append((time.perf_counter() - t) / number)
    return min(ts), float(np.median(ts))


def quadrature_chart():
    """Max relative error of I^b against an order-64 reference over the whole domain, vs order."""
    rng = np.random.default_rng(1)
    s = rng.uniform(1e-4, 0.2, 4000)
    lo = wg.phi_min(0.2) + 1e-3
    phi = rng.uniform(lo, wg.PHI_J - 1e-6, 4000)
    T = np.exp(rng.uniform(np.log(0.005), np.log(100), 4000))
    g_c = wg.contact_value(phi)
    m = wg.merge_weight(phi)
    pg = phi * g_c
    kap = 2 * pg + 1 / (T * s)
    ref = br.bond_integral(pg, m, kap, s, order=64)
    ref_u = br.bond_integral(pg, m, 2 * pg, s, order=64)
    P_grid = (np.linspace(0.3, 0.9, 200)[None, :], np.linspace(0.1, 2, 200)[:, None])
    rows = []
    for n in (2, 3, 4, 5, 6, 8, 10, 12, 16):
        e_b = np.max(np.abs(br.bond_integral(pg, m, kap, s, order=n) / ref - 1))
        e_u = np.max(np.abs(br.bond_integral(pg, m, 2 * pg, s, order=n) / ref_u - 1))
        t, _ = best_of(lambda: wg.pressure(*P_grid, 0.07, order=n), repeat=5)
        cp = wg.critical_point(0.07, "per-dof", order=n)
        rows.append((n, max(e_b, 1e-17), max(e_u, 1e-17), t * 1e3, cp.T_c))
    ref_tc = wg.critical_point(0.07, "per-dof", order=32).T_c
    return rows, ref_tc


def main(plot=True):
    print("## Analytic core: accuracy against cost of the quadrature order\n")
    rows, ref_tc = quadrature_chart()
    print("| order n | max rel. error I^b | max rel. error I^u | 200x200 grid [ms] | |T_c(n) - T_c(32)| (per-dof, s=0.07) |")
    print("|---:|---:|---:|---:|---:|")
    for n, eb, eu, t, tc in rows:
        print(f"| {n} | {eb:.1e} | {eu:.1e} | {t:.2f} | {abs(tc - ref_tc):.1e} |")
    print(f"\n(errors over 4000 random (phi, T, s_crit) in the whole domain, T in [0.005, 100], s_crit in [1e-4, 0.2];"
          f" reference order 64; T_c(32) = {ref_tc:.12f})\n")
    if plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            fig, ax = plt.subplots(figsize=(6, 4))
            n = [r[0] for r in rows]
            ax.semilogy([r[3] for r in rows], [r[1] for r in rows], "o-", label="I^b (bonded)")
            ax.semilogy([r[3] for r in rows], [r[2] for r in rows], "s--", label="I^u (unbonded)")
            for x, y, k in zip([r[3] for r in rows], [r[1] for r in rows], n):
                ax.annotate(f"n={k}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
            ax.axhline(1e-12, color="grey", lw=0.5)
            ax.set_xlabel("cost: 200 x 200 pressure grid [ms]")
            ax.set_ylabel("max relative error over the domain")
            ax.set_title("Hybrid Gauss-Legendre/Laguerre rule: error vs cost")
            ax.legend()
            fig.tight_layout()
            fig.savefig("docs/img/quadrature.png", dpi=110)
            print("chart: docs/img/quadrature.png\n")
        except ImportError:
            pass

    print("## Analytic core: timings (best of 7, warm; this machine)\n")
    phi = np.linspace(0.3, 0.9, 200)[None, :]
    T = np.linspace(0.1, 2, 200)[:, None]
    s30 = np.linspace(0.005, 0.15, 30)
    cases = [
        ("pressure, 200 x 200 (phi, T) grid, literal", lambda: wg.pressure(phi, T, 0.07), 10),
        ("pressure, 200 x 200 grid, per-dof", lambda: wg.pressure(phi, T, 0.07, "per-dof"), 10),
        (f"pressure, 200 x 200 grid, order {QUAD_ORDER_COARSE} (coarse, slider drag)", lambda: wg.pressure(phi, T, 0.07, order=QUAD_ORDER_COARSE), None),
        ("pressure, 200 x 200 grid, self-consistent", lambda: wg.pressure(phi, T, 0.07, self_consistent=True), None),
        ("state, one point", lambda: wg.state(0.8, 0.2, 0.07), None),
        ("critical point, per-dof, s=0.07", lambda: wg.critical_point(0.07, "per-dof"), 20),
        ("critical point, literal, s=0.07 (none)", lambda: wg.critical_point(0.07, "literal"), 20),
        ("critical point, per-dof self-consistent", lambda: wg.critical_point(0.07, "per-dof", True), None),
        ("critical line, 30 s_crit, per-dof", lambda: wg.critical_line(s30, "per-dof"), 500),
        ("critical line, 30 s_crit, literal", lambda: wg.critical_line(s30, "literal"), 500),
        ("spinodal, 40 temperatures, per-dof", lambda: wg.spinodal(0.07, "per-dof"), None),
    ]
    print("| task | best [ms] | median [ms] | target [ms] |")
    print("|---|---:|---:|---:|")
    for name, fn, target in cases:
        b, med = best_of(fn, repeat=5 if "line" in name else 7)
        print(f"| {name} | {b * 1e3:.2f} | {med * 1e3:.2f} | {target if target else '-'} |")


if __name__ == "__main__":
    main(plot="--no-plot" not in sys.argv)
