"""The verdict of a slab run from its chunk history (wetgran.md.slab_history.SlabHistory).

References: synthetic histories with known answers.  Independent chunk values with noise sigma
have an honest error sigma / sqrt(n) of their mean (g = 1); a contrast of 0.4 with noise 0.01 is
separated, a contrast of 0.004 is not; the room is exact arithmetic: (Lx - 2h) / (2 atanh(0.8) xi);
a linear ramp of phi_dense of 10 noise widths over the window is a drift far beyond 3 sigma.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from wetgran.md.slab_history import ROOM_MIN, WIDTH_10_90, SlabHistory


def _rows(n=40, pg=0.05, pd=0.65, noise=0.01, ramp=0.0, xi=2.0, h=30.0, seed=0):
    g = np.random.default_rng(seed)
    out = []
    for k in range(n):
        out.append(dict(t_start=100.0 * k, t_end=100.0 * (k + 1),
                        phi_gas=pg + noise * g.standard_normal(),
                        phi_dense=pd + noise * g.standard_normal() + ramp * k / max(n - 1, 1),
                        P_xx=0.1 + 0.001 * g.standard_normal(), T_gas=0.3 + 0.002 * g.standard_normal(),
                        T_gas_sum=0.6, T_dense=0.28, T_dense_sum=0.56, T_box=0.29, psi6_dense=0.2,
                        dense_diffusion=0.01, K=1.5, xi=xi, half_width=h))
    return out


def test_a_steady_separated_slab_with_room():
    h = SlabHistory().compute(_rows(), box_length=166.0)
    r = h.result
    assert r["age"] == 4000.0 and r["window_start"] == 2000.0 and r["chunks"] == 20
    assert r["contrast"] == pytest.approx(0.6, abs=0.02)
    assert h.separated and h.stationary
    assert r["interface_width"] == pytest.approx(WIDTH_10_90 * 2.0)
    assert r["gas_room"] == pytest.approx((166.0 - 60.0) / (2 * math.atanh(0.8) * 2.0))
    assert h.room and r["slab_room"] > ROOM_MIN


def test_no_contrast_is_one_phase_and_room_is_reported_apart():
    r = SlabHistory().compute(_rows(pg=0.35, pd=0.354), box_length=166.0).result
    assert r["separated"] is False and r["room"] is None and math.isnan(r["gas_room"])   # no interfaces
    narrow = SlabHistory().compute(_rows(xi=12.0, h=60.0), box_length=166.0)
    assert narrow.separated and not narrow.room          # a separated slab without room stays separated


def test_a_fluctuating_homogeneous_box_is_not_two_phases():
    """A contrast many errors above zero but of the size the homogeneous starts of study 6b show
    (0.073 +- 0.005 at target 0.25, age 2700, phi 0.306 / 0.379, which a threshold of 0.05 makes a
    binodal point; their largest at age 3300 is 0.083 +- 0.024; wetgran.tolerances.SLAB_CONTRAST_MIN)
    is one phase; twice that, with the same noise, is two."""
    from wetgran.tolerances import SLAB_CONTRAST_MIN
    fluct = SlabHistory().compute(_rows(pg=0.306, pd=0.379, noise=0.005), box_length=166.0).result
    assert fluct["contrast"] > 20 * fluct["contrast_err"] and fluct["separated"] is False
    slab = SlabHistory().compute(_rows(pg=0.306, pd=0.306 + 2 * 0.073 + 0.01, noise=0.005), box_length=166.0)
    assert slab.result["contrast"] > SLAB_CONTRAST_MIN and slab.separated


def test_a_drifting_dense_phase_is_not_stationary():
    h = SlabHistory().compute(_rows(ramp=0.1), box_length=166.0)
    assert h.separated and h.stationary is False
    assert abs(h.result["phi_dense_drift_sigma"]) > 3


def test_reading_before_compute_and_bad_window():
    with pytest.raises(AttributeError):
        SlabHistory().separated
    with pytest.raises(ValueError, match="window_from"):
        SlabHistory(window_from=1.0)
    with pytest.raises(ValueError, match="rows"):
        SlabHistory().compute([], box_length=100.0)


def test_a_single_chunk_is_its_own_window():
    """A run of one chunk (age 100, chunk [0, 100]) is judged on that chunk: no stationarity test
    (fewer than 3 chunks) and no error from one value."""
    r = SlabHistory().compute(_rows(n=1), box_length=166.0).result
    assert r["chunks"] == 1 and r["window_start"] == 0.0 and r["age"] == 100.0
    assert r["stationary"] is None and r["separated"] is None      # undecided, not "one phase"


def test_short_windows_are_calibrated():
    """Steady synthetic slabs (four tested observables, white noise): a window of 3-5 chunks gets
    no verdict (too short to tell), one of 6 or 8 chunks is called non-stationary about as often
    as four tests at 1.7 % each (6.8 %; 400 seeds gave 7.8 % and 7.0 %, where the fixed limit of 3
    gave 13 % and 9 %; here 150 seeds, binomial bound 13 %).  A dense phase drifting by about 24 of
    its window-mean errors over a 6-chunk window is flagged in most seeds."""
    for w in (3, 5):
        assert all(SlabHistory().compute(_rows(n=2 * w, seed=s), 166.0).stationary is None for s in range(20))
    for w in (6, 8):
        flags = [SlabHistory().compute(_rows(n=2 * w, seed=s), 166.0).stationary is False for s in range(150)]
        assert np.mean(flags) < 0.13, (w, np.mean(flags))
    hit = [SlabHistory().compute(_rows(n=12, ramp=0.2, seed=s), 166.0).stationary is False for s in range(60)]
    assert np.mean(hit) > 0.8


def test_profile_spread_is_the_profiles_standard_deviation():
    """Exact references: a flat profile has spread 0; a box of which a fraction f is at phi_d and
    the rest at phi_g has spread |phi_d - phi_g| sqrt(f (1 - f)) (a slab of contrast 0.6 filling
    half the box: 0.3); the ';'-joined text of a chunk row reads the same as the numbers, and a
    row without a profile has none.  Over a window, growing domains give a growing mean spread."""
    from wetgran.md.slab_history import profile_spread
    assert profile_spread([0.35] * 166) == pytest.approx(0.0, abs=1e-15)
    slab = [0.65] * 83 + [0.05] * 83
    assert profile_spread(slab) == pytest.approx(0.3, rel=1e-12)
    quarter = [0.6] * 40 + [0.2] * 120
    assert profile_spread(quarter) == pytest.approx(0.4 * math.sqrt(0.25 * 0.75), rel=1e-12)
    assert profile_spread(";".join(f"{v:.4f}" for v in quarter)) == pytest.approx(profile_spread(quarter))
    assert math.isnan(profile_spread(None)) and math.isnan(profile_spread(float("nan")))

    def history(amplitudes):
        rows = _rows(n=len(amplitudes), pg=0.35, pd=0.354)
        for r, a in zip(rows, amplitudes):
            r["profile"] = ";".join(f"{0.35 + a * np.sin(2 * np.pi * x / 83):.4f}" for x in range(166))
        return SlabHistory().compute(rows, box_length=166.0).result

    flat, grown = history([0.0] * 20), history([0.01 * k for k in range(20)])
    assert flat["profile_spread"] == pytest.approx(0.0, abs=1e-4)
    # the window holds the last 10 chunks, amplitudes 0.10-0.19: mean spread 0.145 / sqrt(2)
    assert grown["profile_spread"] == pytest.approx(0.145 / math.sqrt(2), rel=0.01)
    assert grown["profile_spread_err"] > 0
