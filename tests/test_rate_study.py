"""The rate-against-rate comparison of the run-length study (validation/s0_rate_report.py) on
synthetic block series whose answer is known.

References: block series drawn on one line K = 6 - 9 T_x for every run (so T_x fixes K, and
the rate-5 slope moves a rate-5 K to the rate-1 T_x exactly), and the same series with the
rate-5 K shifted by 0.2 (the rate matters)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from validation import s0_age, s0_rate_report

PAIRS = ((0.75, 0.235, 0.3), (0.75, 0.285, 0.5))
TX = {(0.3, 1.0): 0.205, (0.5, 1.0): 0.233, (0.235, 5.0): 0.208, (0.285, 5.0): 0.230}


def _blocks(shift=0.0, age=400.0, noise=0.002):
    rng = np.random.default_rng(0)
    edges = np.arange(0.0, age + 1, 10.0)
    out = []
    for phi, t5, t1 in PAIRS:
        for t, rate in ((t1, 1.0), (t5, 5.0)):
            for seed in (0, 1):
                tx = TX[(t, rate)] + noise * rng.normal(size=edges.size - 1)
                k = 6.0 - 9.0 * TX[(t, rate)] + (shift if rate == 5.0 else 0.0) + noise * rng.normal(size=tx.size)
                out.append(pd.DataFrame(dict(run=s0_age.run_id(phi, t, "auto", seed, rate), t_start=edges[:-1],
                                             t_end=edges[1:], K=k, T_x=tx, P=1.0 + noise * rng.normal(size=tx.size),
                                             psi6_end=0.3)))
    return pd.concat(out, ignore_index=True)


@pytest.fixture(autouse=True)
def _pairs(monkeypatch):
    monkeypatch.setattr(s0_age, "RATE_PAIRS", PAIRS)


def test_same_line_agrees_at_matched_T_x_though_the_raw_K_differs():
    t = s0_rate_report.compare(_blocks())
    assert set(zip(t["window_start"], t["window_end"])) == {(20, 50), (50, 100), (100, 200), (200, 400)}
    late = t[t["window_end"] == 400]
    assert late["agree"].all()
    assert (late["dK_at_Tx"].abs() < 0.01).all()
    # the raw difference is the T_x mismatch times the slope, -9 x (0.208 - 0.205) = -0.027
    row = late[late["T_target_rate1"] == 0.3].iloc[0]
    assert row["dK"] == pytest.approx(-9 * 0.003, abs=0.005)
    assert row["dK_dTx_rate5"] == pytest.approx(-9.0, rel=0.1)


def test_a_rate_offset_is_found():
    t = s0_rate_report.compare(_blocks(shift=0.2))
    late = t[t["window_end"] == 400]
    assert not late["agree"].any()
    assert ((late["dK_at_Tx"] - 0.2).abs() < 0.01).all()


def test_a_window_neither_rate_reached_is_left_out():
    b = _blocks(age=150.0)
    t = s0_rate_report.compare(b)
    assert t["window_end"].max() == 100
