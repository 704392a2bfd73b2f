"""Dry contact values (Table gTab, gpwgpp, DilutePP, DensePP, merge)."""
from fractions import Fraction

import numpy as np
import pytest

import wetgran as wg
from wetgran import contact


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("pair, wall", [(contact.g_spt, contact.g_wall_spt), (contact.g_heuristic, contact.g_wall_heuristic)])
def test_table_gtab_obeys_pair_wall_relation(dim, pair, wall):
    # Reference: gpwgpp, g_wall = 1 + 2^(D-1) phi g_c, must hold for every row of Table gTab.
    phi = np.linspace(0.01, 0.6, 60)
    np.testing.assert_allclose(contact.pair_wall(phi, pair(phi, dim), dim), wall(phi, dim), rtol=1e-13)


def test_one_dimensional_gas_is_exact():
    # Reference: footnote of Table gTab, P (L - N d) = N T  =>  g_wall = 1/(1 - phi).
    phi = np.linspace(0.05, 0.9, 10)
    np.testing.assert_allclose(contact.g_wall_heuristic(phi, 1), 1 / (1 - phi))


def test_henderson_exact_rational_value():
    # Reference: independent exact rational evaluation of DilutePP's compressibility at phi = 1/2.
    p = Fraction(1, 2)
    z = (1 + p**2 / 8) / (1 - p) ** 2 - (p**4 / 64) / (1 - p) ** 4
    assert float(wg.pressure_factor_dry(0.5)) == pytest.approx(float(z), rel=1e-6)  # merge weight ~ 5e-9 at 0.5


def test_dense_form_has_free_volume_limit():
    # Reference: FreeVolumeGC, (2^(D-1)/D) phi g_c = 1/(phi_J/phi - 1) close to jamming (D = 2).
    for x in (1e-4, 1e-6, 1e-8):
        phi = wg.PHI_J - x
        assert phi * contact.g_dense(phi) * (wg.PHI_J / phi - 1) == pytest.approx(1.0, abs=3 * x)


def test_merge_orientation_dilute_below_dense_above():
    # Reference: theory notes 1 (printed merge is inverted); Luding's global EOS uses dilute below phi_o.
    assert float(wg.contact_value(0.3)) == pytest.approx(float(contact.g_dilute(0.3)), rel=1e-12)
    assert float(wg.contact_value(0.85)) == pytest.approx(float(contact.g_dense(0.85)), rel=1e-5)
    assert float(wg.merge_weight(wg.PHI_O)) == 0.5


def test_contact_value_positive_and_divergent_near_jamming():
    # Henderson's form turns negative near 0.90 (theory notes 2); the merged g_c must not.
    assert float(contact.g_dilute(0.905)) < 0
    phi = wg.PHI_J - np.geomspace(1e-9, 0.1, 50)
    g = wg.contact_value(phi)
    assert np.all(g > 0) and np.all(np.isfinite(g))
    assert float(wg.contact_value(wg.PHI_J - 1e-9)) > 1e8


@pytest.mark.parametrize("bad", [0.0, -0.1, wg.PHI_J, 0.95, float("nan")])
def test_contact_value_rejects_out_of_domain(bad):
    with pytest.raises(ValueError, match="phi"):
        wg.contact_value(bad)


@pytest.mark.parametrize("phi", [0.05, 0.3, 0.69, 0.71, 0.73, 0.85, 0.9, 0.906])
def test_contact_derivative_against_finite_differences(phi):
    # thermo-style check: analytic derivatives against central finite differences (Richardson, two steps).
    h = 1e-6 * min(1.0, (wg.PHI_J - phi) / 0.01)
    fd = lambda hh: (contact.contact_value(phi + hh) - contact.contact_value(phi - hh)) / (2 * hh)
    rich = (4 * fd(h / 2) - fd(h)) / 3
    assert float(contact.contact_value_derivative(phi)) == pytest.approx(float(rich), rel=1e-7)
    fz = lambda hh: (phi + hh) * wg.pressure_factor_dry(phi + hh) - (phi - hh) * wg.pressure_factor_dry(phi - hh)
    assert float(contact.pressure_factor_dry_derivative(phi)) == pytest.approx(float(fz(h) / (2 * h)), rel=1e-6)


def test_ordering_loop_of_dry_eos():
    # Reference: theory notes 8: the dry merged EOS has a weak loop at phi ~ 0.710-0.718.
    a, b = wg.ordering_band(widen=0.0)
    assert 0.705 < a < 0.712 and 0.715 < b < 0.72
    assert float(contact.pressure_factor_dry_derivative((a + b) / 2)) < 0
    assert float(contact.pressure_factor_dry_derivative(a - 1e-4)) > 0 < float(contact.pressure_factor_dry_derivative(b + 1e-4))
