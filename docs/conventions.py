"""The convention investigation of docs/theory.md: .venv/bin/python docs/conventions.py

For each reading of the temperature (wetgran.conventions.INVESTIGATED) print the critical
point at s_crit = 0.07 (source Eq. (41) and self-consistent source) and P/P_dry at low T, next to the
paper's T_c = 0.273(5) and 0.216(5) and its statement that the wet pressure lies below the dry one.
"""
import numpy as np

import wetgran as wg
from wetgran.conventions import INVESTIGATED


def fmt(cp):
    return f"{cp.T_c:.4f} / {cp.phi_c:.4f}" if cp.found else "no unstable branch"


print("| reading | bond factor | erf factor | kinetic factor | T_c / phi_c (source Eq. (41)) | T_c / phi_c (self-consistent) "
      "| P/P_dry at phi=0.1, T=0.1 | P/P_dry at phi=0.87, T=0.2 | max P/P_dry, T<=0.5 |")
print("|---|---|---|---|---|---|---|---|---|")
phi = np.linspace(0.1, 0.9, 81)[:, None]
T = np.geomspace(0.05, 0.5, 40)[None, :]
for name, rd in INVESTIGATED.items():
    a = wg.critical_point(0.07, rd)
    b = wg.critical_point(0.07, rd, True)
    s1 = wg.state(0.1, 0.1, 0.07, rd)
    s2 = wg.state(0.87, 0.2, 0.07, rd)
    g = wg.state(phi, T, 0.07, rd)
    # compare with the dry pressure at the same kinetic temperature
    dry_scale = rd.kinetic
    r = lambda s: float(s.pressure / (s.pressure_dry * dry_scale))
    print(f"| {name} | T/{rd.bond:g}... | {rd.erf:g} | {rd.kinetic:g} | {fmt(a)} | {fmt(b)} | {r(s1):.3f} | {r(s2):.3f} "
          f"| {float(np.max(g.pressure / (g.pressure_dry * dry_scale))):.2f} |".replace("T/1...", "1").replace("T/2...", "2"))
print("\npaper: T_c = 0.273(5) (source Eq. (41)), 0.216(5) (self-consistent), wet pressure below the dry one")
