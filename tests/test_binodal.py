"""Equal-area (Maxwell) binodal of the wet EOS -- the equilibrium analogue."""
import json

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson, quad

import wetgran as wg
from wetgran.cli import main
from wetgran.tolerances import BINODAL_AREA_RTOL

S = 0.07


@pytest.fixture(scope="module")
def cp():
    return wg.critical_point(S, "per-dof")


@pytest.fixture(scope="module")
def bn(cp):
    return wg.binodal(S, "per-dof", n_points=10, critical=cp)


def _p_of_v(v, T, conv="per-dof"):
    return float(wg.pressure(np.pi / (4.0 * v), T, S, conv))  # phi = pi n / 4, n = 1/v


@pytest.mark.slow
def test_equal_areas_by_independent_quadrature(bn):
    # Reference: the equal-area rule int_{v_d}^{v_g} P dv = P_coex (v_g - v_d), integrated here in v
    # directly with adaptive scipy.quad (the implementation uses Gauss-Legendre in phi).
    assert bn.found and bn.temperature.size == 10
    for T, vg, vd, p in zip(bn.temperature[:-1], bn.v_gas[:-1], bn.v_dense[:-1], bn.pressure[:-1]):
        area, _ = quad(_p_of_v, vd, vg, args=(T,), epsabs=0, epsrel=1e-12, limit=200)
        assert area == pytest.approx(p * (vg - vd), rel=BINODAL_AREA_RTOL)
        # the construction is not trivial: the loop itself encloses areas much larger than the residual
        v = np.linspace(vd, vg, 2001)
        dev = wg.pressure(np.pi / (4.0 * v), T, S, "per-dof") - p
        assert np.abs(dev).max() * (vg - vd) > 1e3 * BINODAL_AREA_RTOL * p * (vg - vd)


def test_pressures_equal_at_both_ends(bn):
    # Reference: mechanical equilibrium of the two coexisting phases, P(phi_gas) = P(phi_dense) = P_coex.
    pg = wg.pressure(bn.phi_gas, bn.temperature, S, "per-dof")
    pd = wg.pressure(bn.phi_dense, bn.temperature, S, "per-dof")
    np.testing.assert_allclose(pg, bn.pressure, rtol=1e-10)
    np.testing.assert_allclose(pd, bn.pressure, rtol=1e-10)


def test_ends_outside_the_spinodal_and_stable(bn, cp):
    # Reference: the binodal encloses the spinodal (the ends are on the stable branches, dP/dphi > 0);
    # spinodal from wg.spinodal at the same T, slopes by an independent 2-point difference.
    sp = wg.spinodal(S, "per-dof", n_points=10, t_min=bn.temperature[0], critical=cp)
    np.testing.assert_allclose(sp.temperature, bn.temperature, rtol=1e-14)
    assert np.all(bn.phi_gas[:-1] < sp.phi_low[:-1]) and np.all(bn.phi_dense[:-1] > sp.phi_high[:-1])
    h = 1e-6
    for T, a, b in zip(bn.temperature[:-1], bn.phi_gas[:-1], bn.phi_dense[:-1]):
        for x in (a, b):
            assert wg.pressure(x + h, T, S, "per-dof") > wg.pressure(x - h, T, S, "per-dof")


@pytest.mark.slow
def test_merges_at_the_critical_point_with_mean_field_exponent(cp):
    # Reference: wg.critical_point (dP/dphi = d2P/dphi2 = 0); an analytic EOS closes its binodal with
    # the mean-field exponent 1/2: (phi_d - phi_g)^2 / (T_c - T) -> const.  The temperatures
    # crowd quadratically towards T_c (wg.spinodal), so 8 of them from T_c - 0.007 put the last
    # three within 1.3e-3 of T_c.
    b = wg.binodal(S, "per-dof", n_points=8, t_min=cp.T_c - 0.007, critical=cp)
    assert (b.temperature[-1], b.phi_gas[-1], b.phi_dense[-1], b.pressure[-1]) == (cp.T_c, cp.phi_c, cp.phi_c, cp.P_c)
    assert np.all(np.diff(b.temperature) > 0) and np.all(np.diff(b.phi_dense - b.phi_gas) < 0)
    dt = cp.T_c - b.temperature[-4:-1]
    amp = (b.phi_dense[-4:-1] - b.phi_gas[-4:-1]) ** 2 / dt
    assert dt[-1] < 2e-4 and (b.phi_dense[-2] - b.phi_gas[-2]) < 0.01
    assert amp.max() / amp.min() < 1.05
    # the diameter (phi_g + phi_d)/2 tends to phi_c
    assert abs(0.5 * (b.phi_gas[-2] + b.phi_dense[-2]) - cp.phi_c) < 1e-3


def test_tie_line_is_a_global_common_tangent_ordering_loop_not_taken(bn):
    # Reference: the Maxwell construction is the convex envelope of a(v) = -int P dv; over the whole
    # domain (phi_min ... 0.905, ordering band near phi_o = 0.71 included) a(v) + P_coex v has its lowest
    # values at both ends of the tie line (Simpson on a fine grid that has the two ends as nodes,
    # independent of the implementation); the barrier between them is the scale.
    lo = wg.phi_min(S) + 1e-6
    for k in (0, 4, 8):
        T, p, a, b = bn.temperature[k], bn.pressure[k], bn.phi_gas[k], bn.phi_dense[k]
        phi = np.concatenate([np.linspace(lo, a, 20001), np.linspace(a, b, 20001)[1:], np.linspace(b, 0.905, 2001)[1:]])
        ia, ib = 20000, 40000
        P = wg.pressure(phi, T, S, "per-dof")
        # a(v) + p v up to a constant: d/dv = p - P, dv = -pi/(4 phi^2) dphi
        F = cumulative_simpson((P - p) * np.pi / (4 * phi**2), x=phi, initial=0.0)
        barrier = F[ia:ib].max() - F[ia]
        assert barrier > 0
        assert abs(F[ia] - F[ib]) < 1e-5 * barrier
        assert F.min() > min(F[ia], F[ib]) - 1e-5 * barrier
    assert np.all(bn.phi_gas > wg.ordering_band()[1])  # at s_crit = 0.07 the gas end stays above the band


def test_literal_has_no_binodal_at_0p07():
    # Reference: theory notes 7 / docs/theory.md: the literal reading has no wet loop at s_crit = 0.07,
    # although the dry ordering loop exists (tests/test_phase.py); it must not be turned into a binodal.
    b = wg.binodal(S, "literal")
    assert not b.found and b.temperature.size == 0
    assert "no van der Waals loop" in b.note and "ordering loop" in b.note and "equilibrium analogue" in b.label


def test_literal_binodal_where_it_has_a_loop():
    # Reference: docs/theory.md note 7: the literal reading has a wet critical point below s_crit ~ 0.066
    # (T_c = 0.207 at s_crit = 0.02).
    b = wg.binodal(0.02, "literal", n_points=4)
    assert b.found and b.temperature[-1] == pytest.approx(0.207, abs=0.001)
    assert np.all(b.phi_gas[:-1] < b.spinodal_low[:-1]) and np.all(b.phi_dense[:-1] > b.spinodal_high[:-1])


def test_clapeyron_slope_by_finite_differences(cp):
    # Reference: differentiating the equal-area condition in T (the boundary terms vanish because
    # P = P_coex at both ends) gives dP_coex/dT = int_{v_d}^{v_g} dP/dT dv / (v_g - v_d); the left side by
    # a central difference of two independent constructions, the right by quad of a T-difference of P.
    T0, h = 0.15, 1e-4
    one = lambda t: wg.binodal(S, "per-dof", n_points=2, t_min=t, critical=cp)
    b0, bp, bm = one(T0), one(T0 + h), one(T0 - h)
    assert b0.temperature[0] == T0 and b0.temperature.size == 2
    lhs = (bp.pressure[0] - bm.pressure[0]) / (2 * h)
    dpdt = lambda v: (_p_of_v(v, T0 + h) - _p_of_v(v, T0 - h)) / (2 * h)
    vg, vd = b0.v_gas[0], b0.v_dense[0]
    rhs = quad(dpdt, vd, vg, epsrel=1e-10)[0] / (vg - vd)
    assert lhs == pytest.approx(rhs, rel=1e-5)


def test_self_consistent_closes_at_its_own_critical_point():
    # Reference: docs/theory.md convention table: per-dof self-consistent T_c = 0.2269.
    b = wg.binodal(S, "per-dof", self_consistent=True, n_points=3)
    assert b.found and b.temperature[-1] == pytest.approx(0.2269, abs=1e-4)
    np.testing.assert_allclose(wg.pressure(b.phi_gas, b.temperature, S, "per-dof", True), b.pressure, rtol=1e-9)


@pytest.mark.parametrize("kw, name", [(dict(n_points=1), "n_points"), (dict(t_min=0.0), "t_min"),
                                      (dict(t_min=0.3), "t_min"), (dict(s_crit=0.5), "s_crit"),
                                      (dict(convention="x"), "convention")])
def test_bad_input_names_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        wg.binodal(**{"s_crit": S, "convention": "per-dof", **kw})


def test_cli_json_and_errors(capsys):
    rc = main(["binodal", "--convention", "per-dof", "--points", "4", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["found"] and len(out["phi_gas"]) == 4 and "equilibrium analogue" in out["label"]
    assert out["phi_gas"][-1] == out["phi_dense"][-1] == out["phi_c"]
    rc = main(["binodal", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["found"] is False and out["phi_gas"] == [] and out["T_c"] is None
    rc = main(["binodal", "--convention", "per-dof", "--points", "3"])
    text = capsys.readouterr().out
    assert rc == 0 and "equilibrium analogue" in text and "temperature,phi_gas,phi_dense,pressure_coex" in text
    for bad in (["--points", "1"], ["--t-min", "-1"], ["--s-crit", "0"]):
        rc = main(["binodal", "--convention", "per-dof", *bad])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and err.startswith("error:")
