"""Phase behaviour: critical point, spinodal, ordering loop, critical line."""
import numpy as np
import pytest

import wetgran as wg
from wetgran.phase import _Model


def _slope(phi, T, s=0.07, conv="per-dof", sc=False, h=5e-5):
    # independent 2-point central difference (not the 5-point stencil the solver uses)
    return (wg.pressure(phi + h, T, s, conv, sc) - wg.pressure(phi - h, T, s, conv, sc)) / (2 * h)


@pytest.fixture(scope="module")
def cp_perdof():
    return wg.critical_point(0.07, "per-dof")


def test_critical_point_solves_both_conditions(cp_perdof):
    # Reference: definition (Fig. chpEqStKritPkt caption): dP/dphi = d2P/dphi2 = 0 at (phi_c, T_c).
    cp = cp_perdof
    assert cp.found
    m = _Model(0.07, "per-dof", False)
    d1, d2 = m.slope_curv(cp.phi_c, cp.T_c)
    scale = float(wg.pressure(cp.phi_c, cp.T_c, 0.07, "per-dof")) / 0.01
    assert abs(float(d1)) < 1e-6 * scale and abs(float(d2)) < 1e-3 * scale / 0.01
    assert float(_slope(cp.phi_c, cp.T_c)) == pytest.approx(0.0, abs=1e-5 * scale)
    assert cp.P_c == pytest.approx(float(wg.pressure(cp.phi_c, cp.T_c, 0.07, "per-dof")), rel=1e-12)


def test_loop_below_and_none_above_critical_temperature(cp_perdof):
    # Independent brute-force check on a fine grid: an unstable branch exists just below T_c, none above.
    cp = cp_perdof
    phi = np.linspace(cp.phi_c - 0.03, cp.phi_c + 0.03, 3001)
    below = np.diff(wg.pressure(phi, cp.T_c * 0.99, 0.07, "per-dof"))
    above = np.diff(wg.pressure(phi, cp.T_c * 1.01, 0.07, "per-dof"))
    assert below.min() < 0 < above.min()


def test_literal_has_no_wet_branch_at_0p07_but_the_ordering_loop():
    # Reference: theory notes 7 and 8; brute-force scan above the ordering band confirms no loop,
    # while the weak ordering loop near phi_o exists and must not be reported.
    cp = wg.critical_point(0.07, "literal")
    assert not cp.found and cp.T_c is None and "no unstable branch" in cp.note
    lo, hi = wg.ordering_band()
    phi = np.linspace(hi, wg.PHI_J - 2e-4, 4000)
    for T in np.geomspace(0.01, 3, 25):
        assert np.diff(wg.pressure(phi, T, 0.07)).min() > 0
    band = np.linspace(0.70, 0.73, 2000)
    assert np.diff(wg.pressure(band, 0.1, 0.07)).min() < 0


def test_spinodal_branches(cp_perdof):
    sp = wg.spinodal(0.07, "per-dof", critical=cp_perdof, n_points=12)
    assert sp.exists
    assert np.all(sp.phi_low <= cp_perdof.phi_c + 1e-9) and np.all(sp.phi_high >= cp_perdof.phi_c - 1e-9)
    assert sp.temperature[-1] == cp_perdof.T_c and np.all(np.diff(sp.temperature) > 0)
    for T, a, b in zip(sp.temperature[:-1], sp.phi_low[:-1], sp.phi_high[:-1]):
        scale = float(wg.pressure(a, T, 0.07, "per-dof"))
        assert abs(float(_slope(a, T))) < 1e-4 * scale / 0.01
        assert abs(float(_slope(b, T))) < 1e-4 * scale / 0.01
    phi, T = sp.curve()
    assert phi.size == 2 * sp.temperature.size


def test_no_spinodal_where_no_branch():
    sp = wg.spinodal(0.07, "literal")
    assert not sp.exists and sp.temperature.size == 0


def test_critical_line_and_scaling():
    # Reference: Fig. chpEqStKritPkt: phi_c -> phi_J as s_crit -> 0 and decreases with s_crit.
    cps = wg.critical_line([0.02, 0.05, 0.1], "per-dof")
    assert all(c.found for c in cps)
    phic = [c.phi_c for c in cps]
    assert phic[0] > phic[1] > phic[2]
    ratio = [c.s_crit / c.s_bar for c in cps]
    assert all(2 < r < 5 for r in ratio)
    np.testing.assert_allclose(wg.s_bar_scaling(wg.PHI_J / (1 + 0.07 / 4) ** 2), 0.07, rtol=1e-12)


def test_self_consistent_lowers_tc(cp_perdof):
    # Reference: appendix AppendixSelfConsistentK: T_c is shifted down (0.273 -> 0.216 in the paper).
    sc = wg.critical_point(0.07, "per-dof", self_consistent=True)
    assert sc.found and sc.T_c < cp_perdof.T_c


def test_near_critical_point_is_smooth(cp_perdof):
    # Stability next to the critical point: P is smooth (small relative third differences).
    cp = cp_perdof
    phi = cp.phi_c + np.linspace(-1e-4, 1e-4, 41)
    P = wg.pressure(phi, cp.T_c, 0.07, "per-dof")
    d3 = np.diff(P, 3)
    assert np.all(np.isfinite(P)) and np.max(np.abs(d3)) < 1e-8 * np.max(P)


def test_critical_point_validates():
    with pytest.raises(ValueError, match="s_crit"):
        wg.critical_point(0.5)
    with pytest.raises(ValueError, match="convention"):
        wg.critical_point(0.07, "x")


@pytest.mark.parametrize("conv", wg.CONVENTIONS)
@pytest.mark.parametrize("sc", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_critical_line_never_raises_over_capillary_regime(conv, sc):
    # Robustness: every s_crit of the app's slider range (0.005-0.15) and beyond gives a verdict,
    # with phi_c inside the theory's domain when found.
    s = np.linspace(0.005, 0.2, 40 if not sc else 14)
    for cp in wg.critical_line(s, conv, sc):
        if cp.found:
            lo, hi = wg.phi_valid_range(cp.s_crit)
            assert lo < cp.phi_c < hi and 0.01 < cp.T_c < 3.0
        else:
            assert cp.T_c is None and cp.note
