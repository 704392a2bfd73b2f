"""Which reading of the theory the dashboard starts on, and what the simulation says about
each reading, in one line.  The one place to change either (the header, the convention
selector's default and the URL clamping read them from here)."""
from __future__ import annotations

import wetgran as wg

#: the reading a session starts on (a URL ``convention=`` overrides it)
DEFAULT_CONVENTION = "literal"   # the reading the constant-force validation supports (docs/validation.md)
assert DEFAULT_CONVENTION in wg.CONVENTIONS

#: the s_crit of the shipped isotherm and coexistence studies (validation/s5_isotherms.py, s6_slabs.py)
STUDY_S_CRIT = 0.07


def simulation_verdict(convention, folder=None):
    """One line: what direct simulation (docs/validation.md, constant-force bridges) says about
    ``convention``; its numbers are read from the shipped tables
    (:func:`mdresults.verdict_figures`), and left out when a table is absent."""
    from . import mdresults as mr
    from . import theory as th

    f = mr.verdict_figures(folder)
    tx = f.get("coexist_T_x")
    coexist = "" if tx is None else f"{tx:.3f}"
    age = f.get("coexist_age")
    steady = ("stationary slabs" if f.get("coexist_stationary") else
              "slabs not yet shown stationary") + (f", age {age:.0f}" if age is not None else "")
    if f.get("binodal_T_x") is not None:
        steady += f"; stationary two-phase slabs up to T_x = {f['binodal_T_x']:.3f}"
    if convention == "literal":
        cp = th.safe_critical_point(STUDY_S_CRIT, "literal", False)
        loop = (f"its critical point at s_crit = {STUDY_S_CRIT:g} is at T_c = {cp.T_c:.3f}" if cp.found
                else f"it has no loop at s_crit = {STUDY_S_CRIT:g}")
        return ("simulation (constant-force bridges): supports this reading's T = m⟨v_x²⟩ and wet P below dry P, "
                f"but its P is too high where the MD's turns negative (dense states still ageing at the ages "
                f"measured), and {loop}"
                + (f", while the MD holds two phases up to T_x = {coexist} ({steady})" if coexist else "")
                + " (docs/validation.md).")
    pr, mx = f.get("perdof_ratio"), f.get("md_ratio_max")
    ratio = (f"P {pr[0]:.0f}-{pr[1]:.0f} × the dry pressure" if pr else "P far above the dry pressure")
    ratio += f" where the MD's is at most {mx:.2f} of it" if mx is not None else ""
    tc = ""
    if tx is not None:
        # the highest separating T_x, as this reading's T, against its T_c
        cp = th.safe_critical_point(STUDY_S_CRIT, "per-dof", False)
        times = wg.reading("per-dof").theory_temperature(tx) / float(cp.T_c) if cp.found else None
        tc = "" if times is None else f"; the MD's slabs hold two phases up to {times:.1f} × this reading's T_c ({steady})"
    return f"simulation (constant-force bridges): excluded: {ratio}{tc} (docs/validation.md)."


def convention_or_default(value):
    """``value`` if it names a reading, else the default (for URL parameters)."""
    return value if value in wg.CONVENTIONS else DEFAULT_CONVENTION


def header_html(convention):
    """The header line: the reading shown and, in one line, the simulation's verdict on it."""
    import html

    other = next(c for c in wg.CONVENTIONS if c != convention)
    default = " (default)" if convention == DEFAULT_CONVENTION else ""
    return (f'<div class="wg-reading" data-convention="{html.escape(convention)}" style="font-size:0.9em">'
            f'<b>Reading shown: {html.escape(convention)}</b>{default}, the other ({html.escape(other)}) is one '
            f'click away in the sidebar. <span class="wg-verdict" style="color:#555">'
            f'{html.escape(simulation_verdict(convention))}</span></div>')
