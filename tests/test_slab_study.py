"""The long-slab coexistence campaign (validation/s6_slabs.py): resumable to the bit, every chunk
measured, both starts built.

References: a checkpoint restarts the engine bitwise (Simulation.save/load), so a campaign
stopped after every chunk gives the rows of one straight run (up to wall times); the slab start
puts the dense phase in the middle of the box and the mixed start is homogeneous (its profile
is flat to the noise of 256 discs in 1-d bins, no bin above phi 0.8).
"""
from __future__ import annotations

import csv

import numpy as np
import pytest

from validation import s6_slabs, s6_slabs_report


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    monkeypatch.setattr(s6_slabs, "CHUNK", 1.0)
    monkeypatch.setattr(s6_slabs, "STATES", [(256, 0.25, "slab", 0), (256, 0.25, "mixed", 0)])
    monkeypatch.setattr(s6_slabs, "PACE", {256: 1.0})
    monkeypatch.setattr(s6_slabs, "CHUNKS_CSV", tmp_path / "raw" / "chunks.csv")
    monkeypatch.setattr(s6_slabs, "CHECKPOINTS", tmp_path / "ck")
    return tmp_path


def _rows(path):
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(fh)]


def test_resumed_slab_campaign_gives_the_rows_of_one_straight_run(tiny):
    r = s6_slabs.runs()[0]
    straight = s6_slabs.advance(r, None, 2.0, str(tiny / "straight.npz"))
    s6_slabs.campaign(workers=1, until=1.0)
    assert s6_slabs.ages() == {x["run"]: pytest.approx(1.0) for x in s6_slabs.runs()}
    s6_slabs.campaign(workers=1, until=2.0)
    got = [g for g in _rows(s6_slabs.CHUNKS_CSV) if g["run"] == r["run"]]
    want = [{k: str(v) for k, v in w.items() if k != "wall_s"} for w in straight]
    assert [g["t_end"] for g in got] == ["1.0", "2.0"]
    assert got == want
    t = s6_slabs_report.table(s6_slabs.CHUNKS_CSV)
    assert sorted(t["run"]) == sorted(x["run"] for x in s6_slabs.runs())
    assert (t["age"] == 2.0).all() and (t["chunks"] == 1).all()     # the second half of age 2


def test_the_two_starts(tiny):
    slab, mixed = (s6_slabs.new_sim(r) for r in s6_slabs.runs())
    for sim in (slab, mixed):
        Lx, Ly = sim.box
        assert Lx / Ly == pytest.approx(s6_slabs.ASPECT)
        assert sim.phi == pytest.approx(s6_slabs.PHI_MEAN, rel=1e-9)
        assert s6_slabs_report.box_length(sim.n, s6_slabs.PHI_MEAN) == pytest.approx(Lx, rel=1e-12)
    x = np.mod(slab._st.pos[:, 0], slab.box[0])
    area = np.pi * slab._st.diam ** 2 / 4
    mid = np.abs(x - slab.box[0] / 2) < slab.box[0] / 8
    assert area[mid].sum() / (slab.box[0] / 4 * slab.box[1]) > 0.6     # the dense slab in the middle
    xm = np.mod(mixed._st.pos[:, 0], mixed.box[0])
    prof = np.histogram(xm, bins=int(mixed.box[0]), range=(0, mixed.box[0]),
                        weights=np.pi * mixed._st.diam ** 2 / 4)[0] / mixed.box[1]
    assert prof.max() < 0.8


def test_a_bad_start_is_refused():
    with pytest.raises(ValueError, match="start must be"):
        s6_slabs.new_sim(dict(n=256, T_target=0.3, start="reverse", seed=0))


def test_the_loose_start_puts_a_slab_below_the_liquid_density(tiny):
    """The loose start's dense slab is built at PHI_LOOSE (0.58), below the slab start's 0.70: the
    middle quarter of the box holds PHI_LOOSE to the noise of 256 discs, the slab start's more."""
    def middle(start):
        sim = s6_slabs.new_sim(dict(n=256, T_target=0.25, start=start, seed=0))
        x = np.mod(sim._st.pos[:, 0], sim.box[0])
        area = np.pi * sim._st.diam ** 2 / 4
        mid = np.abs(x - sim.box[0] / 2) < sim.box[0] / 8
        return area[mid].sum() / (sim.box[0] / 4 * sim.box[1])
    loose, dense = middle("loose"), middle("slab")
    assert loose == pytest.approx(s6_slabs.PHI_LOOSE, abs=0.05) and dense > loose + 0.07
