"""Near-contact structure: g_A, g_B, gamma_u, K_A (ShortRangeCorr, ShortRangeCorrB, IsostaticResult)."""
import numpy as np
import pytest
from scipy import integrate

import wetgran as wg
from wetgran.tolerances import FD_REL_STEP


@pytest.mark.parametrize("phi", [0.05, 0.3, 0.71, 0.85, 0.9])
def test_isostatic_result_two_d(phi):
    # Reference: IsostaticResult, K_A = 2D = 4 independent of density (with the 2 pi (1+s) ds shell, notes 3).
    assert wg.isostatic_coordination(phi) == pytest.approx(4.0, abs=1e-10)


@pytest.mark.parametrize("dim, expected", [(1, 2.0), (3, 6.0)])
def test_isostatic_result_other_dimensions(dim, expected):
    # Reference: IsostaticResult for general D: K_A = 2D.
    assert wg.isostatic_coordination(0.4, dim=dim) == pytest.approx(expected, abs=1e-10)


@pytest.mark.parametrize("phi", [0.3, 0.8])
def test_contact_slope_formula_dense_derivative(phi):
    # Reference: FormulaDenseDerivative, d g_A'(0) = -2^(D-1) phi g_A(0)^2, checked by finite differences.
    h = FD_REL_STEP
    g0 = float(wg.g_A(0.0, phi))
    slope = (-3 * wg.g_A(0.0, phi) + 4 * wg.g_A(h, phi) - wg.g_A(2 * h, phi)) / (2 * h)
    assert float(slope) == pytest.approx(-2 * phi * g0**2, rel=1e-8)


def test_dilute_form_has_z_equal_two():
    # Reference: Z=2 / ShortRangeCorrDepl: Z = -g'(0)/(phi g_c^2) = 2 for the theory's g(s), by finite differences.
    phi, h = 0.097, 1e-6
    g = lambda s: float(wg.g_near_contact(s, phi))
    gp = (g(h) - g(0.0)) / h
    assert -gp / (phi * g(0.0) ** 2) == pytest.approx(2.0, rel=1e-4)


def test_gb_normalised_to_two_neighbours_near_close_packing():
    # Reference: appendix AppendixgB2D, 8 phi (c_B/2) int g_B dz_B = 2 (two B-neighbours), leading order in c_B.
    for phi, tol in ((0.88, 0.05), (0.9, 0.02)):
        val, _ = integrate.quad(lambda s: float(wg.g_B(s, phi)) * (1 + s), 0, 1.0, limit=200)
        assert 8 * phi * val == pytest.approx(2.0, rel=tol)


def test_gb_vanishes_quadratically_at_contact():
    # Reference: ShortRangeCorrB, g_B ~ s^2 near contact.
    s = np.array([1e-7, 2e-7])
    r = wg.g_B(s, 0.8)
    assert r[1] / r[0] == pytest.approx(4.0, rel=1e-3)


def test_gamma_u_branches_and_merge():
    # Reference: ShortRangeGammaDilute/ShortRangeGammaDense; below phi_o the dilute form, above the dense form.
    s = np.linspace(0, 0.1, 11)
    from wetgran.correlation import gamma_u_dense, gamma_u_dilute
    np.testing.assert_allclose(wg.gamma_u(s, 0.3), gamma_u_dilute(s, 0.3), rtol=1e-12)
    np.testing.assert_allclose(wg.gamma_u(s, 0.88), gamma_u_dense(s, 0.88), rtol=1e-6)  # 1 - m ~ 2e-7
    assert np.all(wg.gamma_u(s, 0.9068) >= 0)  # (underflows to 0, never negative) no negative leak of Henderson's branch near jamming (notes 2)


def test_separation_must_be_non_negative():
    with pytest.raises(ValueError, match="s \\(surface separation\\)"):
        wg.g_A(-0.1, 0.5)
