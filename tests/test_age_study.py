"""The run-length study (validation/s0_age.py, s0_age_report.py): resumable to the bit,
torn rows repaired, and the verdicts of the report on series whose answer is known.

References: a run resumed from its checkpoint must give the same block rows as one run
straight through (the engine's bitwise restart); synthetic series with a known plateau or
a known K = a + b ln t law."""
from __future__ import annotations

import csv

import numpy as np
import pandas as pd
import pytest

from validation import s0_age, s0_age_report


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    monkeypatch.setattr(s0_age, "N", 64)
    monkeypatch.setattr(s0_age, "BLOCK_EDGES", (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0))
    monkeypatch.setattr(s0_age, "CHUNK", 1.0)
    monkeypatch.setattr(s0_age, "STATES", [(0.6, 0.25, "auto")])
    monkeypatch.setattr(s0_age, "SEEDS", (0,))
    monkeypatch.setattr(s0_age, "RATE_STATES", [])
    monkeypatch.setattr(s0_age, "BLOCKS_CSV", tmp_path / "raw" / "blocks.csv")
    monkeypatch.setattr(s0_age, "CHECKPOINTS", tmp_path / "ck")
    return tmp_path


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_resumed_campaign_gives_the_rows_of_one_straight_run(tiny):
    r = s0_age.runs()[0]
    straight = s0_age.advance(r, None, 2.0, str(tiny / "straight.npz"))
    s0_age.campaign(workers=1, until=1.0)
    assert s0_age.ages()[r["run"]] == pytest.approx(1.0)
    s0_age.campaign(workers=1, until=2.0)
    got = _rows(s0_age.BLOCKS_CSV)
    ref = _strip([{k: str(v) for k, v in x.items()} for x in straight])
    assert _strip(got) == ref
    assert [float(x["t_end"]) for x in got] == [0.5, 1.0, 1.5, 2.0]


def test_rows_beyond_the_checkpoint_and_a_torn_line_are_dropped(tiny):
    s0_age.campaign(workers=1, until=1.0)
    good = _rows(s0_age.BLOCKS_CSV)
    with open(s0_age.BLOCKS_CSV, "a") as fh:
        extra = dict(good[-1], t_start="1.0", t_end="1.5")
        fh.write(",".join(str(extra[k]) for k in s0_age.FIELDS) + "\n")   # written, checkpoint not renamed
        other = dict(good[0], run="another_study_run", t_end="99.0")
        fh.write(",".join(str(other[k]) for k in s0_age.FIELDS) + "\n")     # a run this study does not list
        fh.write("phi0.6_T0.25_auto_s0,0.6,0.25,au")                       # cut short
    assert len(s0_age.read_blocks()) == len(good) + 2                      # the torn line is never data
    s0_age.ages(repair=False)
    assert len(_rows(s0_age.BLOCKS_CSV)) == len(good) + 3                  # a read-only look repairs nothing
    s0_age.ages()
    assert _rows(s0_age.BLOCKS_CSV) == good + [other]


def _synthetic(k_of_t, age=1000.0, seed=0, tx=0.2):
    rng = np.random.default_rng(seed)
    edges = np.r_[0.0, 1, 2, 3, 5, 7, np.arange(10.0, age + 1, 10)]
    t0, t1 = edges[:-1], edges[1:]
    tm = 0.5 * (t0 + t1)
    n = tm.size
    return pd.DataFrame(dict(run="r", phi=0.75, T_target=0.25, init="auto", seed=0, n=512, thermostat_rate=1.0,
                             bridge="constant-force", n_steps=16, t_start=t0, t_end=t1,
                             K=k_of_t(tm) + 0.01 * rng.normal(size=n), T_x=tx + 0.002 * rng.normal(size=n),
                             P=1.0 + 0.02 * rng.normal(size=n), P_xy=0.02 * rng.normal(size=n),
                             psi6_end=0.1, lcf_end=1.0))


def test_report_finds_a_plateau_and_its_start():
    row = s0_age_report.analyze_run(_synthetic(lambda t: 4.5 - 0.5 * np.exp(-t / 30.0)))
    assert row["verdict"] == "plateau"
    assert 30 <= row["t_steady"] <= 250
    assert row["K_steady"] == pytest.approx(4.5, abs=0.01)


def test_report_finds_logarithmic_ageing_and_its_slope():
    row = s0_age_report.analyze_run(_synthetic(lambda t: 4.0 + 0.08 * np.log(t)))
    assert row["verdict"] == "ageing"
    assert row["dK_dlnt"] == pytest.approx(0.08, abs=4 * row["dK_dlnt_err"])
    assert row["K_15_45"] < row["K_last"]


def test_rows_without_their_checkpoint_are_never_repaired_away(tiny):
    """A run with rows but no checkpoint at all (a checkout without the checkpoints) stops the
    repair with a message; the rows stay."""
    from validation.campaign import CampaignError
    s0_age.campaign(workers=1, until=1.0)
    rows = _rows(s0_age.BLOCKS_CSV)
    for ck in (tiny / "ck").glob("*.npz"):
        ck.unlink()
    with pytest.raises(CampaignError, match="no checkpoint"):
        s0_age.ages()
    assert _rows(s0_age.BLOCKS_CSV) == rows


def test_only_advances_the_runs_its_pattern_names(tiny, monkeypatch):
    """``--only PATTERN`` advances the matching runs and leaves the others at their age; a
    pattern that matches nothing is refused by the command line (exit 2) before any work."""
    monkeypatch.setattr(s0_age, "STATES", [(0.6, 0.25, "auto"), (0.6, 0.5, "auto")])
    assert s0_age.main(["--workers", "1", "--until", "1", "--only", "*T0.5*"]) == 0
    age = s0_age.ages()
    assert age == {"phi0.6_T0.25_auto_s0": 0.0, "phi0.6_T0.5_auto_s0": pytest.approx(1.0)}
    with pytest.raises(SystemExit) as e:
        s0_age.main(["--only", "nothing*"])
    assert e.value.code == 2
    assert s0_age.ages() == age


def test_a_rate_state_runs_at_its_own_thermostat_rate(tiny, monkeypatch):
    """A state of RATE_STATES is a run of its own (name ending in _r5) whose engine and rows
    carry its rate; the rate-1 run of the same (phi, T_target) keeps rate 1."""
    from wetgran.md import Simulation
    monkeypatch.setattr(s0_age, "RATE_STATES", [(0.6, 0.25, "auto", 5.0)])
    names = [r["run"] for r in s0_age.runs()]
    assert names == ["phi0.6_T0.25_auto_s0", "phi0.6_T0.25_auto_s0_r5"]
    s0_age.campaign(workers=1, until=0.5)
    rows = _rows(s0_age.BLOCKS_CSV)
    assert {(x["run"], float(x["thermostat_rate"])) for x in rows} == {
        ("phi0.6_T0.25_auto_s0", 1.0), ("phi0.6_T0.25_auto_s0_r5", 5.0)}
    sim = Simulation.load(tiny / "ck" / "phi0.6_T0.25_auto_s0_r5.npz")
    assert sim.thermostat_rate == 5.0
