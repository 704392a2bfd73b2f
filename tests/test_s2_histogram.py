"""Study 2 with the in-kernel pair histogram: the sweep task and the analysis (jackknife,
systematics) on synthetic blocks with a known Z."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from validation import s2_hist_analysis as A
from validation.tasks import md_contact_slope_hist
from wetgran.sweep.tasks import TASKS


def _synthetic_row(rng, z=2.1, g0=1.17, phi=0.097, nblocks=30, bins=60, s_max=0.3, scale=2e6):
    # Reference: the synthetic input itself, g(s) = g0 exp(-phi g0 Z s + 0.3 s^2) (so g'(0) = -phi g0^2 Z),
    # crossings Poisson around g x flux, pair-times with 1 % noise around g x ideal.
    edges = np.linspace(0, s_max, bins + 1)
    sc = 0.5 * (edges[1:] + edges[:-1])
    g = lambda s: g0 * np.exp(-phi * g0 * z * s + 0.3 * s * s)
    ds = edges[1] - edges[0]
    ideal = (1.0 + 0.5 * sc) * ds * 1e3          # any linear-in-s annulus count
    L = (1.0 + 0.5 * edges) * 1e3
    n = 2048
    flux = L * 2.0 * math.sqrt(2.0 * n / (n - 1) / (2 * math.pi))  # T = 1, zero total momentum
    t = np.full(nblocks, 100.0)
    cr = rng.poisson(np.outer(t, g(edges) * flux) * scale / 1e3).astype(float) * 1e3 / scale
    cr[:, 0] = 0.0
    pt = np.outer(t, g(sc) * ideal) * (1 + 0.01 * rng.standard_normal((nblocks, bins)))
    gc = g0 + 0.002 * rng.standard_normal(nblocks)
    txt = lambda x: " ".join(f"{v:.12g}" for v in np.ravel(x))
    return dict(block_time=txt(t), block_pair_time=txt(pt), block_crossings=txt(cr), block_gc=txt(gc),
                block_temperature=txt(np.ones(nblocks)), ideal=txt(ideal), phi_actual=phi, s_max=s_max, n=n,
                events=1, sim_time=float(t.sum()), cpu_s=1.0, wall_time=1.0)


def test_analysis_recovers_known_z_with_sensible_errors():
    rng = np.random.default_rng(7)
    raw = pd.DataFrame([_synthetic_row(rng) for _ in range(3)])
    t = A.systematics(raw)
    s = A.summary(raw, t)
    flux = s[s.method.str.contains("flux")].iloc[0]
    assert flux.Z_free == pytest.approx(2.1, abs=4 * flux.Z_free_err + 1e-3)
    assert flux.Z_sim == pytest.approx(2.1, abs=4 * flux.Z_sim_err + 0.01)
    assert 0 < flux.Z_free_err < 0.2
    # the fitted contact value is the synthetic g0
    assert flux.g0_fit == pytest.approx(1.17, abs=4 * flux.g0_fit_err + 1e-4)
    assert set(t.estimator) == {"flux", "time"} and t.default.sum() == 2
    assert np.all(np.isfinite(t.Z_free)) and np.all(t.Z_free_err > 0)


def test_analysis_detects_a_wrong_z():
    # the same pipeline must not return 2.1 when the input has Z = 1.9 (the test can fail)
    rng = np.random.default_rng(8)
    raw = pd.DataFrame([_synthetic_row(rng, z=1.9) for _ in range(3)])
    s = A.summary(raw)
    flux = s[s.method.str.contains("flux")].iloc[0]
    assert abs(flux.Z_free - 2.1) > 5 * flux.Z_free_err


def test_task_runs_and_returns_block_data():
    assert TASKS["contact_slope_hist"] is md_contact_slope_hist
    r = md_contact_slope_hist(dict(n=256, phi=0.097, seed=0, blocks=4, block_time=20.0, equilibrate=5000,
                                   bins=30, s_max=0.3))
    for k in ("Z", "Z_err", "Z_fixed", "Z_time", "Z_time_fixed", "g0_fit", "g_c_virial", "cpu_s", "sim_time"):
        assert np.isfinite(r[k]), k
    assert len(r["block_pair_time"].split()) == 4 * 30 and len(r["block_crossings"].split()) == 4 * 31
    assert r["sim_time"] == pytest.approx(80.0) and abs(r["temperature"] - 1.0) < 1e-9
    # both estimators of the contact value agree with the pressure's within a few per cent at N = 256
    assert r["g0_fit"] == pytest.approx(r["g_c_virial"], rel=0.05)
    s = A.summary(pd.DataFrame([{**r, "s_max": 0.3}]))
    assert len(s) == 2 and np.isfinite(s.Z_free).all()


def test_mean_abs_vr_microcanonical_by_sampling():
    # Reference: direct sampling of the NVE velocity ensemble at zero momentum (n = 4 discs: uniform on the
    # sphere sum v^2 = 2 n T in the zero-momentum subspace); <|v_r|> of one pair along a fixed direction.
    rng = np.random.default_rng(3)
    n, T = 4, 0.7
    v = rng.standard_normal((400_000, n, 2))
    v -= v.mean(axis=1, keepdims=True)
    v *= np.sqrt(2 * n * T / np.sum(v**2, axis=(1, 2)))[:, None, None]
    sample = np.mean(np.abs(v[:, 0, 0] - v[:, 1, 0]))
    assert A.mean_abs_vr(T, n) == pytest.approx(sample, rel=3e-3)
    gauss = 2 * math.sqrt(2 * T * n / (n - 1) / (2 * math.pi))
    assert abs(sample / gauss - 1) > 0.03  # the n = 4 ensemble is visibly not Gaussian: the test can fail
