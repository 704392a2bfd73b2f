"""Property tests over the whole valid domain, and the degenerate regimes."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis_counts import examples

import wetgran as wg

S = st.floats(1e-4, 0.2)
T = st.floats(0.01, 100.0)
U = st.floats(1e-6, 1 - 1e-6)
CONV = st.sampled_from(wg.CONVENTIONS)


def _phi(s, u):
    lo, hi = wg.phi_valid_range(s)
    return lo + (hi - lo) * u


@settings(max_examples=examples(150), deadline=None)
@given(s=S, u=U, T=T, conv=CONV, sc=st.booleans())
def test_state_finite_and_bounded(s, u, T, conv, sc):
    phi = _phi(s, u)
    x = wg.state(phi, T, s, conv, sc)
    for k in ("g_c", "K_sites", "K", "K_frozen", "g_c_wet", "n_free", "n_frozen", "pressure", "pressure_dry"):
        assert np.isfinite(getattr(x, k)), k
    assert 0 <= x.K <= x.K_sites * (1 + 1e-12)
    assert 0 <= x.K_frozen <= x.K
    assert x.K_sites < 6
    assert x.n_free > 0
    if not sc:  # E3Altered lowers the source by phi_free g(phi_free)/(phi g(phi)) < 1, so no bound there
        assert x.g_c_wet >= x.g_c * (1 - 1e-12)


@settings(max_examples=examples(60), deadline=None)
@given(s=S, u=U)
def test_ksites_at_least_four_below_six(s, u):
    # Fig. chpEqStKsites A: K_sites >= 4 (isostatic) and < 6 (Voronoi neighbours) across the domain.
    k = float(wg.k_sites(_phi(s, u), s))
    assert 4 - 1e-9 <= k < 6


@settings(max_examples=examples(40), deadline=None)
@given(s=st.floats(1e-3, 0.2), frac=st.floats(0.0, 0.999))
def test_below_domain_is_rejected(s, frac):
    with pytest.raises(ValueError, match="phi must be in"):
        wg.state(wg.phi_min(s) * frac + 1e-12, 0.3, s)


# --- degenerate regimes -------------------------------------------------------------------

@pytest.mark.parametrize("conv", wg.CONVENTIONS)
@pytest.mark.parametrize("sc", [False, True])
def test_near_jamming(conv, sc):
    phi = wg.PHI_J - np.array([1e-3, 1e-5, 1e-6, 2e-6])
    x = wg.state(phi, 0.3, 0.07, conv, sc)
    assert np.all(np.isfinite(x.pressure)) and np.all(x.pressure > 0)
    assert np.all(np.diff(x.pressure[:3]) > 0)  # P diverges towards jamming
    assert np.all(x.K <= x.K_sites)


@pytest.mark.parametrize("conv", wg.CONVENTIONS)
def test_low_temperature_log_space(conv):
    # T -> 0: gamma_b ~ exp(-E_cb/T) underflows (exp(-1/0.001) = 0 in float64); results stay exact.
    T = np.array([0.01, 0.005, 0.002, 0.001])
    x = wg.state(0.6, T, 0.07, conv)
    assert np.all(np.isfinite(x.pressure)) and np.all(np.isfinite(x.g_c_wet))
    np.testing.assert_allclose(x.K, x.K_sites, rtol=1e-12)
    # g_c^wet ~ 1/T (ExpliciteCC text)
    assert x.g_c_wet[-1] * T[-1] == pytest.approx(x.g_c_wet[-2] * T[-2], rel=0.01)


def test_small_rupture_length():
    s = np.array([1e-4, 3e-4, 1e-3])
    x = wg.state(0.5, 0.2, s)
    assert np.all(np.isfinite(x.pressure))
    np.testing.assert_allclose(x.K_sites, 4, atol=5e-3)


def test_phi_max_band_below_jamming_for_small_s():
    # For s_crit < ~0.012 the leading-order K_sites overshoots 6 just below phi_J (max 6.018):
    # the domain ends where K_sites first reaches 6, and states beyond are rejected.
    top = wg.phi_max(0.001)
    assert wg.PHI_J - 1e-3 < top < wg.PHI_J
    assert float(wg.k_sites(top - 1e-9, 0.001)) < 6
    with pytest.raises(ValueError, match="phi must be in"):
        wg.state(top + 1e-5, 0.3, 0.001)
    assert wg.phi_max(0.07) == wg.PHI_J


def test_phi_min_monotone_and_matches_ksites_six():
    s = np.array([0.005, 0.02, 0.07, 0.15, 0.2])
    lo = wg.phi_min(s)
    assert np.all(np.diff(lo) > 0)
    for si, p in zip(s, lo):
        assert float(wg.k_sites(p * (1 + 1e-6), si)) < 6
    assert np.all(wg.phi_pole(s) < lo)
