"""Equation of state (FinalPressureExpression), two-fluid model, limits, references."""
import numpy as np
import pytest

import wetgran as wg
from wetgran import frozen
from wetgran.constants import number_density


def test_dry_and_ideal_references():
    # Reference: gpwgpp, P_dry = n T (1 + 2 phi g_c); ideal gas n T.
    phi, T = np.array([0.1, 0.5, 0.8]), 0.7
    n = 4 * phi / np.pi
    np.testing.assert_allclose(wg.pressure_ideal(phi, T), n * T)
    np.testing.assert_allclose(wg.pressure_dry(phi, T), n * T * (1 + 2 * phi * wg.contact_value(phi)))


@pytest.mark.parametrize("convention", wg.CONVENTIONS)
@pytest.mark.parametrize("phi", [0.2, 0.5, 0.8, 0.9])
def test_high_temperature_limit_is_dry(convention, phi):
    # Reference: exact limit T >> E_cb: P -> P_dry, with 1 - P/P_dry = O(1/T) (bridges become forceless).
    T = np.array([1e3, 1e4, 1e5])
    st = wg.state(phi, T, 0.07, convention)
    dev = np.abs(st.pressure / st.pressure_dry - 1)
    assert dev[-1] < 1e-3
    assert dev[-1] < dev[0]


@pytest.mark.parametrize("phi", [0.2, 0.6, 0.85])
def test_low_temperature_limit_k_to_ksites(phi):
    # Reference: LTLproof: K -> K_sites as T -> 0.
    st = wg.state(phi, np.array([0.05, 0.02, 0.01]), 0.07)
    q = st.K / st.K_sites
    assert np.all(np.diff(q) >= 0) and np.all(q <= 1)
    np.testing.assert_allclose(q[1:], 1.0, atol=1e-9)


def test_two_fluid_sum_rules():
    # Reference: DualFluidCond1/2: K_frozen + K_free = 6 and K_frozen/n_frozen + K_free/n_free = 6/n.
    st = wg.state(np.linspace(0.2, 0.9, 15), 0.25, 0.07)
    n = number_density(st.phi)
    k_free = 6 - st.K_frozen
    np.testing.assert_allclose(st.K_frozen / st.n_frozen + k_free / st.n_free, 6 / n, rtol=1e-12)


def test_kfrozen_is_erf_fraction():
    # Reference: Kfrozen, K_frozen = K erf(sqrt(E_cb/T)).
    from scipy.special import erf
    st = wg.state(0.7, np.array([0.1, 0.5, 2.0]), 0.07)
    np.testing.assert_allclose(st.K_frozen, st.K * erf(np.sqrt(1 / st.temperature)), rtol=1e-14)


def test_nfrozen_against_direct_average():
    # Reference: BondDensityCondition with gammaFrozen, computed by direct quadrature using the
    # paper's substitution s -> s + s^2/2 in the bond exponent (makes nfrozen exact).
    from scipy import integrate
    phi, T, s = 0.75, 0.3, 0.07
    g = float(wg.contact_value(phi))
    w = lambda x: np.exp(-phi * g * ((1 + x) ** 2 - 1) - (x + x * x / 2) / (T * s)) * (1 + x)
    num = integrate.quad(lambda x: (1 + x) ** 2 * w(x), 0, s, epsrel=1e-13)[0]
    den = integrate.quad(w, 0, s, epsrel=1e-13)[0]
    n_j = number_density(wg.PHI_J)
    assert float(frozen.n_frozen(phi, g, 1 / T, s)) == pytest.approx(n_j / (num / den), rel=1e-11)


def test_langevin_like_stable_small_alpha():
    # 1/a - 1/(e^a - 1) -> 1/2 - a/12 (series), continuous across the switch at 1e-4.
    a = np.array([1e-8, 9.99e-5, 1.001e-4, 1e-2])
    np.testing.assert_allclose(frozen._langevin_like(a), 0.5 - a / 12 + a**3 / 720, rtol=1e-10)


@pytest.mark.parametrize("convention", wg.CONVENTIONS)
def test_broadcasting_grid(convention):
    phi = np.linspace(0.3, 0.9, 7)[None, :]
    T = np.geomspace(0.05, 2, 5)[:, None]
    P = wg.pressure(phi, T, 0.07, convention)
    assert P.shape == (5, 7) and np.all(np.isfinite(P))
    for i in range(5):
        np.testing.assert_allclose(P[i], wg.pressure(phi[0], float(T[i, 0]), 0.07, convention), rtol=1e-13)
    s = np.array([0.02, 0.07, 0.15])
    P2 = wg.pressure(0.8, 0.3, s)
    np.testing.assert_allclose(P2, [float(wg.pressure(0.8, 0.3, x)) for x in s], rtol=1e-13)


def test_literal_wet_pressure_below_dry_at_low_temperature():
    # Reference: Figs. chpEqStGraphic10a/Schleife: wet pressure below the dry one, rising towards it with T.
    # (Above T ~ 0.7 at phi = 0.87, g_c^wet > g_c lifts P slightly above P_dry: 1.007 at T = 1.)
    T = np.geomspace(0.05, 0.5, 20)
    for phi in (0.1, 0.5, 0.87):
        st = wg.state(phi, T, 0.07)
        r = st.pressure / st.pressure_dry
        assert np.all(r < 1.0)
        assert r[-1] > r[0]


def test_pressure_vanishes_as_clusters_freeze():
    # Reference: the literal reading's bound-pair virial balance (theory notes 7): at T -> 0 the
    # collision virial of bound pairs cancels the bridge virial, so P/P_dry -> 0 (it may cross
    # slightly below zero in the dilute gas of clusters, where cohesion wins).
    st = wg.state(0.1, np.array([0.05, 0.02]), 0.07)
    assert np.all(np.abs(st.pressure / st.pressure_dry) < 2e-3)


def test_self_consistent_solves_altered_system():
    # Reference: E3Altered + SelfConsistentK, checked by solving the 6x6 system numerically with the
    # altered source at the returned K and recomputing K from BridgeCoordination.
    from wetgran import bridges as br
    from wetgran.eos import state
    phi, T, s = 0.6, 0.2, 0.07
    st = state(phi, T, s, self_consistent=True)
    g = br.geometry(phi, s)
    b = br.solve_bridges(g, 1 / T)
    phi_free = float(st.n_free) * np.pi / 4
    src = (1 - float(st.K) / float(g.K_sites)) * phi_free * float(wg.contact_value(phi_free)) / phi
    gu = float(np.exp(g.log_gamma_u))
    x = br.solve_hysteretic_numeric(gu, gu * np.exp(-1 / T), float(g.gamma_vol), float(g.gamma_pass), src)
    assert br.k_from_coefficients(x, phi, float(b.I_b)) == pytest.approx(float(st.K), rel=1e-9)
    assert x[0] + x[1] + x[2] == pytest.approx(float(st.g_c_wet), rel=1e-9)
    assert float(st.K) < float(b.K)  # fewer arriving particles -> fewer bonds (appendix text)


def test_state_to_dict_is_json_ready():
    import json
    d = wg.state(0.8, 0.2, 0.07).to_dict()
    json.dumps(d, allow_nan=False)
    assert d["convention"] == "literal" and isinstance(d["pressure"], float)


@pytest.mark.parametrize("kwargs, name", [
    (dict(phi=0.0, temperature=0.2), "phi"), (dict(phi=0.91, temperature=0.2), "phi"),
    (dict(phi=0.5, temperature=0.0), "temperature"), (dict(phi=0.5, temperature=-1), "temperature"),
    (dict(phi=0.5, temperature=0.2, s_crit=0.0), "s_crit"), (dict(phi=0.5, temperature=0.2, s_crit=0.25), "s_crit"),
    (dict(phi=0.5, temperature=0.2, convention="kelvin"), "convention"),
    (dict(phi=0.05, temperature=0.2, s_crit=0.07), "phi"),
])
def test_out_of_domain_rejected_with_named_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        wg.state(**kwargs)
