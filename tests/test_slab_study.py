"""The long-slab coexistence campaign (validation/s6_slabs.py): resumable to the bit, every chunk
measured, both starts built.

References: a checkpoint restarts the engine bitwise (Simulation.save/load), so a campaign
stopped after every chunk gives the rows of one straight run (up to wall times); the slab start
puts the dense phase in the middle of the box and the mixed start is homogeneous (its profile
is flat to the noise of 256 discs in 1-d bins, no bin above phi 0.8).
"""
from __future__ import annotations

import csv
import math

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
    t = s6_slabs_report.table(s6_slabs.CHUNKS_CSV, s6_slabs.CHECKPOINTS)
    assert sorted(t["run"]) == sorted(x["run"] for x in s6_slabs.runs())
    assert (t["age"] == 2.0).all() and (t["chunks"] == 1).all()     # the second half of age 2
    # the end state's bridge clusters, from the checkpoints at age 2 (recounted here from the
    # saved bridge partners with scipy's connected components, independently of wetgran's)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from wetgran.md import Simulation
    for _, row in t.iterrows():
        sim = Simulation.load(s6_slabs.CHECKPOINTS / f"{row['run']}.npz")
        bp = sim._st.bpart
        i, j = np.nonzero(bp >= 0)
        g = coo_matrix((np.ones(i.size), (i, bp[i, j])), shape=(sim.n, sim.n))
        k, lab = connected_components(g, directed=False)
        assert row["clusters_final"] == k
        assert row["largest_cluster_final"] == pytest.approx(np.bincount(lab).max() / sim.n)
    # a checkpoint at another age (or none) gives no census
    assert math.isnan(s6_slabs_report.final_clusters(r["run"], 1.0, s6_slabs.CHECKPOINTS)["clusters_final"])
    assert math.isnan(s6_slabs_report.final_clusters("no_such_run", 2.0, s6_slabs.CHECKPOINTS)["clusters_final"])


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


def _chunks(n=12, ramp_from=None, ramp=0.05, seed=0):
    """Synthetic chunk rows of an N 2048 aspect-6 slab (gas 0.05, dense 0.65, noise 0.002, room
    for its interfaces); from chunk ``ramp_from`` on the dense plateau falls by ``ramp`` per
    chunk, 25 noise widths."""
    import numpy as np
    g = np.random.default_rng(seed)
    out = []
    for k in range(n):
        drop = ramp * (k - ramp_from + 1) if ramp_from is not None and k >= ramp_from else 0.0
        out.append(dict(run="r", n=2048, phi_mean=0.35, aspect=6.0, t_start=100.0 * k, t_end=100.0 * (k + 1),
                        phi_gas=0.05 + 0.002 * g.standard_normal(), phi_dense=0.65 - drop + 0.002 * g.standard_normal(),
                        P_xx=0.1 + 0.001 * g.standard_normal(), T_gas=0.3 + 0.002 * g.standard_normal(),
                        T_gas_sum=0.6, T_dense=0.28, T_dense_sum=0.56, T_box=0.29, psi6_dense=0.2,
                        dense_diffusion=0.01, K=1.5, xi=2.0, half_width=30.0))
    return out


def test_binodal_ages_follow_the_verdict_at_each_age():
    """The history lists exactly the judged ages at which the run, cut there, is a binodal
    point: a slab whose dense plateau starts to fall after chunk 16 is one at some ages before
    and at none once the fall has lasted three chunks (a step at the window's end is a weak
    linear slope: -1.8 and -2.7 of its error after one and two chunks); no age before the window holds STATIONARY_MIN_BLOCKS (6) chunks, age
    1200 (window 600-1200), is one.  Reference: synthetic chunk rows (noise 0.002, a fall of 25
    noise widths per chunk); the verdict at each age is the table's own (``_verdict`` of the
    rows cut there)."""
    from validation import s6_slabs_report as rep
    rows = _chunks(n=20, ramp_from=16)
    falling = rep.binodal_ages(rows)
    assert falling == [float(rows[k - 1]["t_end"]) for k in range(3, 21) if rep._verdict(rows[:k])[1]]
    assert falling and min(falling) >= 1200.0 and max(falling) <= 1800.0
    steady = rep.binodal_ages(_chunks(n=20))
    assert steady and min(steady) >= 1200.0
    assert rep.binodal_ages(_chunks(n=2)) == []
