"""Depletion analysis at contact (DefinitionZ, chpEqStZ2, Z_3, Z_corr)."""
import math

import numpy as np
import pytest

import wetgran as wg
from wetgran import depletion as dp


def test_closed_forms():
    # Reference: paper text, Z_AO = 4 sqrt(3)/pi ~ 2.205, Z_1 = 8/pi ~ 2.546.
    assert wg.z_ao() == pytest.approx(2.205, abs=5e-4)
    assert wg.z_1() == pytest.approx(2.546, abs=5e-4)


def test_z2_paper_value():
    # Reference: paper, Z_2(0) = -0.32813(9).
    assert wg.z_2(0.0) == pytest.approx(-0.328139, abs=2e-6)


def test_z3_paper_value_with_correction():
    # Reference: paper, Z_3(0) = -0.091593(7), reproduced with theory notes 6.
    assert wg.z_3(0.0) == pytest.approx(-0.0915937, abs=2e-7)


def test_z_corr():
    # Reference: paper, Z_corr = sum Z_i ~ 2.127 (line B of Fig. chpEqStTestDepl).
    assert wg.z_corr(0.0) == pytest.approx(2.127, abs=5e-4)


def test_theta_max_matches_explicit_form_at_contact():
    # Reference: paper's explicit s = 0 relation 2 cos theta_max = tan(phi/2) - sqrt(1 + 2 cos phi).
    phi = np.linspace(math.pi / 2 + 1e-3, 2 * math.pi / 3 - 1e-3, 50)
    np.testing.assert_allclose(dp.theta_max(phi), dp.theta_max_explicit_s0(phi), atol=1e-12)


@pytest.mark.parametrize("s", [0.0, 0.03, 0.1])
def test_theta_max_solves_implicit_relation(s):
    # Reference: the implicit shadow relation (1 + g cos phi) sin t = 1 - g cos t sin phi, g = 1 + s.
    g = 1 + s
    phi = np.linspace(math.pi / 2, dp.phi_max(s) - 1e-6, 40)
    t = dp.theta_max(phi, s)
    np.testing.assert_allclose((1 + g * np.cos(phi)) * np.sin(t), 1 - g * np.cos(t) * np.sin(phi), atol=1e-12)


def test_z_terms_are_functions_of_s():
    # Z_2(s), Z_3(s) are defined for s > 0 (phi_max(s) = arccos(-(1+s)/2)); continuity at s = 0.
    assert wg.z_2(1e-7) == pytest.approx(wg.z_2(0.0), abs=1e-5)
    assert wg.z_3(1e-7) == pytest.approx(wg.z_3(0.0), abs=1e-5)
    assert wg.z_corr(0.05) != pytest.approx(wg.z_corr(0.0), abs=1e-4)


def test_ao_potential_derivative_and_small_s_form():
    # Reference: DeplExponentVoll and its expansion DeplExponent: V/T = 2 g_c (phi/phi_max) s + O(s^2);
    # the analytic Z_AO(s) is checked against a finite difference of V/T.
    pg = 1.7
    for s in (0.0, 0.05, 0.3, 0.9):
        h = 1e-6
        a, b = max(s - h, 0.0), s + h
        fd = (dp.v_depletion(b, pg) - dp.v_depletion(a, pg)) / (b - a)
        assert float(fd) / pg == pytest.approx(wg.z_ao(s), rel=1e-5)
    assert float(dp.v_depletion(0.0, pg)) == pytest.approx(0.0, abs=1e-14)
    s = 1e-4
    assert float(dp.v_depletion(s, pg)) == pytest.approx(2 * pg / wg.PHI_MAX * s, rel=1e-3)
    assert wg.z_ao(0.0) == pytest.approx(4 * math.sqrt(3) / math.pi)
