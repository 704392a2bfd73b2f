"""No hand-typed numbers: every number that docs/app.md states about the app is checked
here against the constant or the computation it comes from (the app's own texts are
computed at run time; ``test_about_text_numbers_come_from_the_code`` checks that)."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "app"))

import wetgran as wg  # noqa: E402
from wgdash import capacity, closeup, live, measure, responsive  # noqa: E402
from wgdash import theory as th  # noqa: E402
from wgdash import valfigs  # noqa: E402

import test_ui_widths as widths  # noqa: E402

DOC = (ROOT / "docs" / "app.md").read_text()


def _flat(text):
    return re.sub(r"\s+", " ", text)


def g(x):
    return f"{x:g}"


# each phrase of docs/app.md, as the code's constants would write it
PHRASES = [
    f"*s_crit* ({g(th.S_RANGE[0])}–{g(th.S_RANGE[1])} d, step {g(th.S_STEP)})",
    f"*T/E_cb* ({g(th.T_RANGE[0])}–{g(th.T_RANGE[1])}, step {g(th.T_STEP)})",
    f"({g(th.PHI_RANGE[0])}–{g(th.PHI_RANGE[1])}, step {g(th.PHI_STEP)})",
    f"`max({g(th.PHI_RANGE[0])}, φ_min(s_crit))`",
    f"({g(min(th.FAMILY_FACTORS))}–{g(max(th.FAMILY_FACTORS))} T_c)",
    f"on {len(th.S_LINE)} s_crit values from {g(th.S_LINE[0])} to {g(th.S_LINE[-1])}",
    f"for s_crit → 0 (s_crit = {th.S_ZERO:.4f})",
    f"N from {capacity.N_RANGE[0]} to {capacity.N_RANGE[1]}",
    f"a window of {live.OBS_EVERY} frames",
    f"period={live.PERIOD_MS})",
    f"φ ≤ {g(live.MD_PHI_MAX)}",
    f"(default {capacity.DEFAULT_MAX_SESSIONS})",
    f"(default {capacity.DEFAULT_MAX_SIMULATIONS})",
    f"budget of {capacity.BUDGET_RANGE[0]}–{capacity.BUDGET_RANGE[1]} s",
    f"at most {capacity.MAX_MEASUREMENTS} measurements kept",
    f"{len(closeup.FACTORS)} isotherms from {g(min(closeup.FACTORS))} to {g(max(closeup.FACTORS))} T_c",
    f"then {measure.BLOCKS} blocks",
    f"below {responsive.NARROW_PX} px the sidebar starts collapsed",
    f"loads the app at {', '.join(map(str, widths.WIDTHS[:-1]))} and {widths.WIDTHS[-1]} px",
    f"overlap by more than {g(widths.TOL)} px both ways",
    f"each φ the tables sweep in T ({valfigs.MIN_T} or more temperatures)",
    f"`wetgran.binodal` (Maxwell binodal, {valfigs.BINODAL_POINTS} temperatures)",
    f"*literal* at T = T_x ({dict(valfigs.READINGS)['literal']}), *per-dof* at T = 2 T_x "
    f"({dict(valfigs.READINGS)['per-dof']},",
]
assert measure.EQUIL_FRACTION == 0.25     # docs/app.md: "a quarter to equilibrate"


@pytest.mark.parametrize("phrase", PHRASES)
def test_docs_app_numbers_match_the_code(phrase):
    assert phrase in _flat(DOC), f"docs/app.md should say: {phrase}"


def test_docs_app_quadrature_claim():
    # reference: wg.critical_point at the default order (8) against order 4, per-dof, s_crit = 0.07
    a = wg.critical_point(0.07, "per-dof")
    b = wg.critical_point(0.07, "per-dof", order=4)
    assert f"order 4 moves T_c by {abs(a.T_c - b.T_c):.1e}" in _flat(DOC)
    assert abs(a.T_c - b.T_c) > th.T_STEP          # the reason the doc gives


def test_docs_app_dense_pressure_claim():
    # reference: the theory's P at the state the "Known limitations" names
    p = float(wg.state(0.8, 0.3, 0.07, "per-dof").pressure)
    assert f"the theory gives P ≈ {p:.0f} E_cb/d²" in _flat(DOC)


def test_about_text_numbers_come_from_the_code():
    from wgdash.app import ABOUT_S_CRIT, about_markdown

    text = about_markdown()
    cp = wg.critical_point(ABOUT_S_CRIT, "per-dof")
    assert f"T_c = {cp.T_c:.4f} E_cb, φ_c = {cp.phi_c:.4f}" in text
    lit = wg.critical_point(ABOUT_S_CRIT, "literal")
    assert ("no wet critical point" in text) == (not lit.found)
    assert "0.254" not in text                 # the old hand-typed value
