"""The close-up of the loop (app/wgdash/closeup.py), without a browser.

References: the spinodal points are checked against dP/dφ = 0 by central differences of
``wetgran.state`` and against the dome of ``wetgran.spinodal``; the window against the
critical point of ``wetgran.critical_point``."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

import wetgran as wg  # noqa: E402
from wgdash import closeup as cu  # noqa: E402


@pytest.mark.parametrize("s", [0.03, 0.07, 0.12])
def test_spinodal_points_are_where_the_isotherm_is_flat(s):
    d = cu.closeup(s, "per-dof", False)
    cp = wg.critical_point(s, "per-dof")
    assert d["loop"] and cp.found
    below = [t for t, f in zip(d["temps"], cu.FACTORS) if f < 1]
    pts = d["points"]
    assert sorted(set(pts["T"])) == sorted(below)           # two points per isotherm below T_c
    assert len(pts["phi"]) == 2 * len(below)
    h = 1e-4
    sp = wg.spinodal(s, "per-dof", n_points=40, critical=cp)
    for x, P, T in zip(pts["phi"], pts["P"], pts["T"]):
        slope = (wg.pressure(x + h, T, s, "per-dof") - wg.pressure(x - h, T, s, "per-dof")) / (2 * h)
        assert abs(float(wg.pressure(x, T, s, "per-dof")) - P) < 1e-6 * abs(P) + 1e-9
        # flat against the dense isotherm's slope scale P/(φ_J - φ) (g_c ~ 1/(φ_J - φ))
        assert abs(float(slope)) < 0.02 * P / (wg.PHI_J - x), (x, T, slope)
        lo = np.interp(T, sp.temperature, sp.phi_low)
        hi = np.interp(T, sp.temperature, sp.phi_high)
        assert min(abs(x - lo), abs(x - hi)) < 2e-3, (x, lo, hi)


def test_window_follows_the_spinodal():
    d = cu.closeup(0.07, "per-dof", False)
    cp = d["cp"]
    (x0, x1), (y0, y1) = d["phi_win"], d["P_win"]
    assert x0 < cp.phi_c < x1 and y0 < cp.P_c < y1
    assert min(d["points"]["phi"]) > x0 and max(d["points"]["phi"]) < x1
    assert min(d["points"]["P"]) > y0 and max(d["points"]["P"]) < y1
    assert x1 - x0 < 0.2                                  # a close-up, not the full φ range
    assert np.all(np.isfinite(d["P"]))


def test_no_loop_without_a_critical_point():
    d = cu.closeup(0.07, "literal", False)
    assert not d["loop"] and d["points"]["phi"] == []
    p = cu.CloseupPlot()
    p.update(0.07, "literal", False)
    assert "No wet critical point" in p.note.text
    assert len(p.sources["cu_points"].data["phi"]) == 0
    p.update(0.07, "per-dof", False)
    below = sum(1 for f in cu.FACTORS if f < 1)
    assert p.note.text == "" and len(p.sources["cu_points"].data["phi"]) == 2 * below
    assert p.fig.x_range.start == pytest.approx(d_win := cu.closeup(0.07, "per-dof", False)["phi_win"][0]) and d_win > 0.5


@pytest.mark.slow
def test_dashboard_switches_between_the_views():
    from wgdash import create_app

    app = create_app()
    d = app.dash
    d.conv_w.value = "per-dof"   # the reading with a loop at s_crit = 0.07 (the default is literal)
    # the close-up figure is built when first shown (first render), so at the start there is none
    assert d.plots.figs["isotherms"].visible and d.closeup is None
    d.iso_view.value = d.iso_view.options[1]
    assert d.closeup is not None and d.closeup.fig.visible and not d.plots.figs["isotherms"].visible
    assert len(d.closeup.sources["cu_family"].data["xs"]) == len(cu.FACTORS)
    n0 = len(d.closeup.sources["cu_selected"].data["phi"])
    d.T_w.value = 0.25
    assert len(d.closeup.sources["cu_selected"].data["phi"]) == n0 > 0
    d.iso_view.value = d.iso_view.options[0]
    assert not d.closeup.fig.visible and d.plots.figs["isotherms"].visible
    if app.live is not None:   # the live panel is built after the first paint (not here)
        app.live.stop()
