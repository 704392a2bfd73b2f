""""Measure this state" without a browser: the measurement's verdict, age and honest errors
(app/wgdash/measure.py), and how a verdict is drawn (app/wgdash/simlayer.py).

References: the window's own block series recomputed with wetgran.stats (an independent
path from the recorder's summary), and the rule "filled only when shown stationary".
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from wgdash import measure, simlayer  # noqa: E402


@pytest.fixture(scope="module")
def small():
    """A factory handing out copies of one small wet state (built once: the budget then goes
    to running it, not to building it)."""
    from wetgran.md import Simulation
    base = Simulation(n=64, phi=0.6, temperature=0.25, s_crit=0.07, seed=0)
    base.run(time=0.5)
    return lambda **params: Simulation.from_state(base.state())


def test_a_measurement_reports_its_age_and_verdict(small):
    m = measure.Measurement(dict(phi=0.6, temperature=0.25, s_crit=0.07, seed=0), budget_s=8.0,
                            convention="literal", simulation=small).start()
    m.thread.join(60)
    assert m.state == "done", m.error
    r = m.result
    assert r["blocks"] == measure.BLOCKS
    assert 0 < r["age_start"] < r["md_time"]
    assert r["stationary"] in ("stationary", "ageing")
    for k in ("K_drift_sigma", "T_x_drift_sigma", "P_drift_sigma", "K_err", "P_err", "T_x_err"):
        assert r[k] == r[k], k                      # finite, not NaN
    assert r["T_sum"] == pytest.approx(2 * r["T_x"]) and r["T_sum_err"] == pytest.approx(2 * r["T_x_err"])
    text = measure.csv_text([r])
    header = text.splitlines()[1].split(",")
    assert {"age_start", "md_time", "stationary"} <= set(header)
    row = measure.plot_row(r, "literal")
    assert row["stationarity"] == r["stationary"] and "–" not in row["age"]
    assert r["stationary"] in measure.table_html([r])


def test_verdict_words():
    assert measure.stationarity_word(True) == "stationary"
    assert measure.stationarity_word(False) == "ageing"
    assert measure.stationarity_word(None) == "untested"


def test_only_stationary_points_are_filled():
    rows = [dict(x=0.5, y=1.0, stationarity="yes"), dict(x=0.6, y=1.0, stationarity="no (1 of 2)"),
            dict(x=0.7, y=1.0, stationarity="untested"), dict(x=0.8, y=1.0, stationarity="stationary"),
            dict(x=0.9, y=1.0, stationarity="ageing")]
    cols = simlayer._columns(rows, "x", "y", color="#123456")
    assert cols["fill"] == ["#123456", "white", "white", "#123456", "white"]
    assert cols["stationarity"] == [r["stationarity"] for r in rows]


def test_a_cancelled_measurement_keeps_nothing(small):
    m = measure.Measurement(dict(phi=0.6, temperature=0.25, s_crit=0.07, seed=0), budget_s=30.0,
                            convention="literal", simulation=small).start()
    time.sleep(0.2)
    m.cancel()
    m.thread.join(60)
    assert m.state == "cancelled" and m.result is None
