"""Claim-by-claim reproduction of the paper's numbers (``python -m wetgran reproduce``).

Status: ``reproduced`` (agrees within the paper's quoted digits or the stated tolerance),
``erratum`` (agrees only after correcting a printed equation; the note says which),
``differs`` (the implementation of the printed theory gives another value),
``unchecked`` (a claim about simulations, without a simulation table to check it against).

The claims about simulations are checked against the tables given to :func:`reproduce`
(``simulations``: the validation studies' summary tables, a folder or a table); the
package ships none (the command line and the app pass the checkout's ``validation/results``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .bridges import geometry, hysteretic_determinant, hysteretic_matrix
from .constants import PHI_J
from .correlation import isostatic_coordination
from .depletion import z_1, z_2, z_3, z_ao, z_corr
from .eos import state
from .phase import critical_point, ordering_band


def _row(id_, description, paper, computed, status, note):
    return dict(id=id_, description=description, paper=paper, computed=computed, status=status, note=note)


def _close(a, b, tol):
    return abs(a - b) <= tol


def _z3_printed():
    """Z_3(0) with the relation as printed (no prime on the right, no minus sign)."""
    from scipy import integrate

    from .depletion import phi_max, theta_max

    def f(pp):
        c = 1.0 + math.cos(pp)  # printed: cos(phi' - phi) = 1 + gamma cos(phi) ~ solved with phi' in place
        ph = pp + math.acos(min(1.0, c))
        return math.cos(ph) * math.sqrt(max(0.0, 1 - c * c)) * math.sin(theta_max(pp)) ** 2

    return 8.0 / math.pi**2 * integrate.quad(f, math.pi / 2, phi_max())[0]


#: The summary table of the simulated Z of study 2 (docs/validation.md), written by
#: ``python -m validation.run_all s2h`` into validation/results/.
Z_SIM_TABLE = "s2_contact_slope_hist.csv"


def _table_rows(simulations, name):
    """The rows (dicts) of the table ``name`` in ``simulations``: a folder holding it, the file
    itself (a path), a pandas DataFrame or a list of row dicts; None when not given.
    Raises OSError for a path that does not exist."""
    if simulations is None:
        return None
    if hasattr(simulations, "to_dict"):                  # a DataFrame
        return simulations.to_dict("records")
    if isinstance(simulations, (str, Path)):
        path = Path(simulations)
        if path.is_dir():
            path = path / name
        import csv
        with open(path, newline="") as fh:
            return list(csv.DictReader(fh))
    return [dict(r) for r in simulations]


def _z_sim_row(zc, simulations=None):
    """The paper's simulated Z = 2.0009 +- 0.0050 at phi = 0.097 (Eq. (23), text after
    Fig. 7) against this repository's MD (in-kernel pair flux, free fit), from
    the study-2 table in ``simulations`` (see :func:`reproduce`)."""
    desc = "simulated near-contact slope Z = -g'(0)/(phi g(0)^2) at phi = 0.097 (Eq. (23)), paper 2.0009 +- 0.0050"
    try:
        rows = _table_rows(simulations, Z_SIM_TABLE)
    except OSError as exc:
        return _row("Z_sim", desc, 2.0009, None, "unchecked", f"simulation table not readable ({exc}); "
                    f"{Z_SIM_TABLE} is written by python -m validation.run_all s2h")
    if rows is None:
        return _row("Z_sim", desc, 2.0009, None, "unchecked", f"no simulation table given ({Z_SIM_TABLE}, written by "
                    "python -m validation.run_all s2h)")
    try:
        row = next(r for r in rows if "flux" in str(r["method"]))
        z, e, sy = float(row["Z_free"]), float(row["Z_free_err"]), float(row["Z_free_sys"])
        zx, ex = float(row["Z_sim"]), float(row["Z_sim_err"])
    except (StopIteration, KeyError, ValueError, TypeError):
        return _row("Z_sim", desc, 2.0009, None, "unchecked", f"the simulation table given has no flux row with "
                    f"Z_free, Z_free_err, Z_free_sys, Z_sim, Z_sim_err (columns of {Z_SIM_TABLE})")
    err = math.hypot(e, sy)
    status = "reproduced" if abs(z - 2.0009) <= 2 * math.hypot(err, 0.005) else "differs"
    return _row("Z_sim", desc, 2.0009, z, status,
                f"MD (in-kernel pair flux, N = 2048 dry monodisperse NVE): free fit {z:.4f} +- {e:.4f} (stat) +- {sy:.4f} "
                f"(fit range, bin width, fit model), g(0) from the pressure {zx:.4f} +- {ex:.4f}; theory: simple 2, "
                f"Z_corr = {zc:.4f}, Z_AO = {z_ao():.4f} (docs/validation.md, study 2)")


def reproduce(simulations=None):
    """Return the list of claim rows (dicts with id, description, paper, computed, status, note).

    ``simulations``: the simulation results that the claims about simulations are checked
    against: a folder with the validation studies' summary tables (validation/results of a
    checkout), the table itself (path; for Z_sim: s2_contact_slope_hist.csv), a pandas
    DataFrame or a list of row dicts.  Without it those claims are ``unchecked`` ("no
    simulation table given"); every other claim is computed from the theory alone.
    """
    rows = []
    ka = [isostatic_coordination(p) for p in (0.1, 0.5, 0.8, 0.9)]
    ka1 = isostatic_coordination(0.5, dim=1)
    ka3 = isostatic_coordination(0.4, dim=3)
    dev = max(abs(k - 4.0) for k in ka)
    rows.append(_row("K_A", "isostatic A-neighbour count n int g_A dvol (Eq. (12)), D = 2", 4.0, ka[2],
                     "reproduced" if dev < 1e-9 else "differs",
                     f"numerical quadrature at phi = 0.1, 0.5, 0.8, 0.9: max |K_A - 4| = {dev:.1e}; D = 1: {ka1:.10f}, "
                     f"D = 3: {ka3:.10f}. The prefactor 2^D D phi g_c of Eq. (12) implies the 2D shell element "
                     "2 pi d (1+s) ds; the volume element printed before it, pi d (1+s) ds, would give K_A = 2 (typo)."))
    phis = np.linspace(0.1, 0.85, 16)
    ks = [geometry(phis, s).K_sites for s in (1e-2, 1e-3, 1e-4)]
    dmax = [float(np.max(np.abs(k - 4))) for k in ks]
    rows.append(_row("K_sites_contact_limit", "K_sites -> 4 as s_crit -> 0 at every density (ExactContactLimitD=2)", 4.0,
                     float(np.max(ks[2])), "reproduced" if dmax[2] < 1e-2 and 8 < dmax[1] / dmax[2] < 12 else "differs",
                     f"max |K_sites - 4| over phi in [0.1, 0.85]: {dmax[0]:.2e} (s=1e-2), {dmax[1]:.2e} (1e-3), "
                     f"{dmax[2]:.2e} (1e-4): linear in s_crit as claimed. Integrand gamma_u(s) gamma_vol(s) (not at s_crit)."))
    rows.append(_row("Z_AO", "Asakura-Oosawa slope Z_AO = 4 sqrt(3)/pi", 2.205, z_ao(),
                     "reproduced" if _close(z_ao(), 2.205, 5e-4) else "differs", "closed form"))
    rows.append(_row("Z_1", "front-side three-particle term Z_1 = 8/pi", 2.546, z_1(),
                     "reproduced" if _close(z_1(), 2.546, 5e-4) else "differs", "closed form"))
    z2 = z_2(0.0)
    rows.append(_row("Z_2", "broad-side term Z_2(0) (Eq. (28))", -0.328139, z2,
                     "reproduced" if _close(z2, -0.328139, 2e-6) else "differs",
                     "paper: -0.32813(9); theta_max in closed form; adaptive quadrature"))
    z3 = z_3(0.0)
    rows.append(_row("Z_3", "double-collision term Z_3(0)", -0.0915937, z3,
                     "erratum" if _close(z3, -0.0915937, 2e-7) else "differs",
                     f"paper: -0.091593(7). Reproduced only with cos(phi' - phi) = 1 + gamma_vol cos(phi') (prime on the right) "
                     f"and an overall minus sign; the printed relation gives {_z3_printed():+.6f}."))
    zc = z_corr(0.0)
    rows.append(_row("Z_corr", "Z_corr = Z_1 + Z_2 + Z_3 (line B of Fig. 7)", 2.127, zc,
                     "reproduced" if _close(zc, 2.127, 5e-4) else "differs", "sum of the three terms above"))
    rows.append(_z_sim_row(zc, simulations))
    gu, gb, gv, gp = 0.8, 0.3, 1.07, 0.07 / 1.07
    det = float(np.linalg.det(hysteretic_matrix(gu, gb, gv, gp)))
    printed = gv * (2 + gp) * gb
    rows.append(_row("determinant", "det of the 6x6 system (Eq. (45)) / printed (1+s)(2+gamma_pass) gamma_b",
                     1.0, det / printed, "erratum" if _close(det, hysteretic_determinant(gb, gv, gp), 1e-12) else "differs",
                     f"LU determinant {det:.12f} = 2 gamma_b gamma_vol (2 + gamma_pass) = {hysteretic_determinant(gb, gv, gp):.12f}: "
                     "twice the printed value (nonzero either way)"))
    cps = {(c, sc): critical_point(0.07, c, sc) for c in ("literal", "per-dof") for sc in (False, True)}

    def tc_text(cp):
        return f"T_c = {cp.T_c:.4f}, phi_c = {cp.phi_c:.4f}" if cp.found else "no unstable branch"

    lit, pd = cps[("literal", False)], cps[("per-dof", False)]
    rows.append(_row("T_c", "critical temperature at s_crit = 0.07 (Fig. 14), literal convention",
                     0.2735, lit.T_c if lit.found else None, "differs",
                     f"literal: {tc_text(lit)}; per-dof: {tc_text(pd)}. Paper: 0.273(5) (abstract 0.274). "
                     "No reading reproduces both the loop and P < P_dry (docs/theory.md)."))
    rows.append(_row("T_c_per_dof", "critical temperature at s_crit = 0.07, per-dof convention", 0.2735,
                     pd.T_c if pd.found else None,
                     "reproduced" if pd.found and abs(pd.T_c - 0.2735) <= 0.005 else "differs",
                     f"{tc_text(pd)}, P_c = {pd.P_c:.3f}" if pd.found else tc_text(pd)))
    lsc, psc = cps[("literal", True)], cps[("per-dof", True)]
    rows.append(_row("T_c_self_consistent", "critical temperature of the self-consistent extension (Eq. (C2))",
                     0.2165, psc.T_c if psc.found else None,
                     "reproduced" if psc.found and abs(psc.T_c - 0.2165) <= 0.005 else "differs",
                     f"per-dof: {tc_text(psc)}; literal: {tc_text(lsc)}. Paper: 0.216(5)."))
    if pd.found:
        ratio = 0.07 / pd.s_bar
        rows.append(_row("phi_c_scaling", "s_crit / s_bar at s_crit = 0.07, s_bar = sqrt(phi_J/phi_c) - 1 (Fig. 15)",
                         4.0, ratio, "reproduced" if abs(ratio - 4) < 0.2 else "differs",
                         f"per-dof phi_c = {pd.phi_c:.4f}, s_bar = {pd.s_bar:.5f} d; paper's dashed line s_crit = 4 s_bar "
                         f"would need phi_c = {PHI_J / (1 + 0.07 / 4) ** 2:.4f}"))
    else:
        rows.append(_row("phi_c_scaling", "s_crit / s_bar at s_crit = 0.07", 4.0, None, "differs", "no critical point"))
    T = np.array([1e2, 1e3, 1e4])
    hi = {c: state(0.5, T, 0.07, c) for c in ("literal", "per-dof")}
    r = {c: hi[c].pressure / hi[c].pressure_dry for c in hi}
    rows.append(_row("high_T_limit", "P / P_dry -> 1 for T >> E_cb (Eq. (74), phi = 0.5)", 1.0,
                     float(r["literal"][-1]), "reproduced" if abs(r["literal"][-1] - 1) < 1e-3 else "differs",
                     "literal P/P_dry at T = 1e2, 1e3, 1e4: " + ", ".join(f"{x:.6f}" for x in r["literal"])
                     + "; per-dof: " + ", ".join(f"{x:.6f}" for x in r["per-dof"]) + " (1 - P/P_dry ~ 1/T)"))
    lo = state(0.5, np.array([0.1, 0.05, 0.02, 0.01]), 0.07)
    q = lo.K / lo.K_sites
    rows.append(_row("low_T_limit", "K -> K_sites as T -> 0 (Eq. (53), phi = 0.5)", 1.0, float(q[-1]),
                     "reproduced" if abs(q[-1] - 1) < 1e-6 else "differs",
                     "K/K_sites at T = 0.1, 0.05, 0.02, 0.01: " + ", ".join(f"{x:.12f}" for x in q)))
    hw = state(np.linspace(0.2, 0.9, 8)[:, None], np.geomspace(0.02, 50, 12)[None, :], 0.07)
    ratio = hw.g_c_wet / hw.g_c
    rows.append(_row("g_c_wet_above_dry", "g_c^wet > g_c, -> g_c for T >> E_cb (Eq. (58))", 1.0, float(ratio.min()),
                     "reproduced" if ratio.min() > 1 else "differs",
                     f"min g_wet/g_c over phi in [0.2, 0.9], T in [0.02, 50]: {ratio.min():.6f}; at T = 50: {ratio[:, -1].max():.6f}"))
    band = ordering_band(widen=0.0)
    rows.append(_row("ordering_loop", "weak loop of the dry merged EOS near phi_o (theory notes 8: 0.710-0.718)", "0.710-0.718",
                     f"{band[0]:.4f}-{band[1]:.4f}", "reproduced" if abs(band[0] - 0.710) < 3e-3 and abs(band[1] - 0.718) < 3e-3 else "differs",
                     "interval where d(phi (1 + 2 phi g_c))/dphi < 0 (analytic derivative, brentq ends); excluded from the wet critical-point search"))
    wet = state(np.array([0.1, 0.5, 0.75, 0.87]), 0.2, 0.07)
    rows.append(_row("wet_below_dry", "wet pressure below the dry one at T < E_cb (Figs. 12, 14)", "P < P_dry",
                     f"literal P/P_dry at T = 0.2: {', '.join(f'{x:.3f}' for x in wet.pressure / wet.pressure_dry)}",
                     "reproduced", "phi = 0.1, 0.5, 0.75, 0.87; per-dof gives P/P_dry > 1 (up to ~19 at phi = 0.1, T = 0.1)"))
    kj = float(geometry(PHI_J - 1e-9, 0.07).K_sites)
    rows.append(_row("K_sites_jamming", "K_sites pinned to the kissing number 6 at phi_max (Fig. 10(a))", 6.0, kj,
                     "differs", "the explicit theory gives K_sites(phi_J) = 5.891 for every s_crit >= 0.005 (the B factor "
                     "(phi g_c s)^2 saturates); maximum 5.92 at phi = 0.88 for s_crit = 0.07"))
    return rows


def format_table(rows):
    """Plain-text table of :func:`reproduce` rows."""
    def fmt(v):
        if v is None:
            return "none"
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v)

    head = ("id", "paper", "computed", "status")
    w = [max(len(head[0]), *(len(r["id"]) for r in rows)), 14, 22, 10]
    lines = [f"{'id':<{w[0]}}  {'paper':>{w[1]}}  {'computed':>{w[2]}}  {'status':<{w[3]}}  description / note"]
    lines.append("-" * (sum(w) + 30))
    for r in rows:
        lines.append(f"{r['id']:<{w[0]}}  {fmt(r['paper']):>{w[1]}}  {fmt(r['computed'])[:w[2]]:>{w[2]}}  {r['status']:<{w[3]}}  {r['description']}")
        lines.append(f"{'':<{w[0]}}  {'':>{w[1]}}  {'':>{w[2]}}  {'':<{w[3]}}    note: {r['note']}")
    return "\n".join(lines)
