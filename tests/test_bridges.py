"""The hysteretic bridge system: matrix solution against the closed forms (HystereticSystem,
ExactContactLimit, TightBindingRatio, ExpliciteCC, BridgeCoordination)."""
import numpy as np
import pytest
from scipy import integrate

import wetgran as wg
from wetgran import bridges as br


def _gammas(phi, T, s, convention="literal"):
    g = br.geometry(phi, s)
    beta = float(br.boltzmann_beta(T, convention))
    gu = float(np.exp(g.log_gamma_u))
    gb = gu * np.exp(-beta)
    return g, beta, gu, gb, float(g.gamma_vol), float(g.gamma_pass)


def _integral_reference(phi, s, beta):
    # independent adaptive quadrature of int_0^s gamma_u(x) exp(-beta x/s) (1+x) dx
    f = lambda x: float(wg.gamma_u(x, phi)) * np.exp(-beta * x / s) * (1 + x)
    return integrate.quad(f, 0, s, epsabs=0, epsrel=1e-13, limit=200)[0]


@pytest.mark.parametrize("phi, s, T", [(0.3, 0.07, 0.3), (0.75, 0.07, 0.2), (0.87, 0.02, 1.0), (0.6, 0.15, 0.05)])
def test_bond_integrals_against_adaptive_quadrature(phi, s, T):
    # Reference: scipy.integrate.quad of the integrands of I^u and I^b (ExpliciteCC).
    g, beta, *_ = _gammas(phi, T, s)
    st = br.solve_bridges(g, beta)
    assert float(g.I_u) == pytest.approx(_integral_reference(phi, s, 0.0), rel=1e-12)
    assert float(st.I_b) == pytest.approx(_integral_reference(phi, s, beta), rel=1e-12)


@pytest.mark.parametrize("phi, s, T", [(0.3, 0.07, 0.3), (0.75, 0.07, 0.2), (0.87, 0.02, 1.0), (0.6, 0.15, 0.5)])
def test_matrix_solution_equals_closed_forms(phi, s, T):
    # Reference: LU solution of the 6x6 HystereticSystem with the E3 source (1 - K/K_sites) g_c,
    # K from BridgeCoordination; must equal TightBindingRatio and ExpliciteCC.
    g, beta, gu, gb, gv, gp = _gammas(phi, T, s)
    st = br.solve_bridges(g, beta)
    K = float(st.K)
    x = br.solve_hysteretic_numeric(gu, gb, gv, gp, (1 - K / float(g.K_sites)) * float(g.g_c))
    assert br.k_from_coefficients(x, phi, float(st.I_b)) == pytest.approx(K, rel=1e-10)
    assert x[0] + x[1] + x[2] == pytest.approx(float(st.g_c_wet), rel=1e-10)  # g^u_c + g^b_c
    assert x[3] == pytest.approx(gp * x[5], rel=1e-12)  # spectators (E6)
    assert x[0] == pytest.approx(gv * x[4], rel=1e-12)  # stationarity f_bind = f_rupt (E10)


def test_forceless_limit_recovers_dry_contact_and_ksites():
    # Reference: HTLofWGM: with gamma_b = gamma_u the contact value must be the dry g_c, and the
    # K solving the system is K_sites times (KZwischenFormel).
    phi, s = 0.7, 0.07
    g = br.geometry(phi, s)
    gu, gv, gp = float(np.exp(g.log_gamma_u)), float(g.gamma_vol), float(g.gamma_pass)
    ks = float(g.K_sites)
    K = ks * (1 - gu * gv / (1 + gp)) / (1 + gu * gv)
    x = br.solve_hysteretic_numeric(gu, gu, gv, gp, (1 - K / ks) * float(g.g_c))
    assert x[0] + x[1] + x[2] == pytest.approx(float(g.g_c), rel=1e-12)
    assert br.k_from_coefficients(x, phi, float(g.I_u)) == pytest.approx(K, rel=1e-12)


@pytest.mark.parametrize("gb", [1e-6, 0.3, 0.9])
def test_determinant_twice_the_printed_value(gb):
    # Reference: theory notes 4: det = 2 gamma_b gamma_vol (2 + gamma_pass) (printed without the 2).
    gv, gp = 1.07, 0.07 / 1.07
    det = np.linalg.det(br.hysteretic_matrix(0.8, gb, gv, gp))
    assert det == pytest.approx(br.hysteretic_determinant(gb, gv, gp), rel=1e-10)
    assert det == pytest.approx(2 * gv * (2 + gp) * gb, rel=1e-10)


@pytest.mark.parametrize("phi", [0.2, 0.5, 0.71, 0.8, 0.85])
def test_ksites_tends_to_four_linearly(phi):
    # Reference: ExactContactLimitD=2, K_sites = 4 + O(s_crit) at any density.
    d = [abs(float(wg.k_sites(phi, s)) - 4.0) for s in (1e-3, 1e-4, 1e-5)]
    assert d[2] < 1e-3
    assert d[0] / d[1] == pytest.approx(10, rel=0.05) and d[1] / d[2] == pytest.approx(10, rel=0.05)


def test_low_temperature_limit_k_to_ksites():
    # Reference: LTLproof, lim_{T->0} K = K_sites; and I(T) = T s_crit + O(T^2) (LowTempExpansion).
    g = br.geometry(0.75, 0.07)
    for T in (0.02, 0.01, 0.005):
        st = br.solve_bridges(g, 1 / T)
        assert float(st.K / st.K_sites) == pytest.approx(1.0, abs=1e-15 + 1e-12)
        assert float(st.I_b) == pytest.approx(T * 0.07, rel=3 * T + 2 * 0.75 * float(g.g_c) * 0.07 * T)


def test_wet_contact_exceeds_dry_and_converges():
    # Reference: ExpliciteCC text: g_c^wet strictly greater than g_c, -> g_c for T >> E_cb, ~ 1/T as T -> 0.
    T = np.geomspace(0.01, 1e4, 60)
    for phi in (0.2, 0.6, 0.88):
        st = br.scalar_state(phi, T, 0.07)
        r = st.g_c_wet / st.geometry.g_c
        assert np.all(r > 1)
        assert r[-1] == pytest.approx(1.0, abs=1e-3)
        assert float(st.g_c_wet[0] * T[0]) == pytest.approx(float(st.g_c_wet[1] * T[1]), rel=0.05)


def test_convention_scales_boltzmann_factor():
    # per-dof uses T/D in the Boltzmann factors (notes 7): per-dof at T equals literal at T/2.
    a = br.scalar_state(0.7, 0.4, 0.07, "per-dof")
    b = br.scalar_state(0.7, 0.2, 0.07, "literal")
    assert float(a.K) == pytest.approx(float(b.K), rel=1e-14)


@pytest.mark.kernels
def test_bond_integral_kernel_matches_numpy_reference():
    # The numba kernel (also run with NUMBA_DISABLE_JIT=1) against the numpy implementation of the same rule,
    # on both sides of the Legendre/Laguerre switch.
    rng = np.random.default_rng(3)
    pg = rng.uniform(0.05, 50, 64)
    m = rng.uniform(0, 1, 64)
    s = rng.uniform(1e-4, 0.2, 64)
    kap = 2 * pg + rng.choice([0.0, 1.0, 30.0, 3000.0], 64) / s
    a = br.bond_integral(pg, m, kap, s)
    b = br.bond_integral(pg, m, kap, s, backend="numpy")
    np.testing.assert_allclose(a, b, rtol=1e-13)
