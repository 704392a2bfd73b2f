"""The in-kernel near-contact pair histogram (wetgran.md.pairhist).

References: analytic free-flight times (r^2(t) is a quadratic between events), the exact
snapshot count of a configuration without relative motion, the definition of a time average
(= the average of snapshots of the same trajectory, Simulation.g_of_s), the ideal-gas limit
g -> 1 at low density (dilute contact value 1 + O(phi), Henderson, DilutePP) and the
microcanonical flux identity used by the edge-crossing estimator (docs in pairhist).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md import _kernels as K
from wetgran.md import pairhist

BOX = (10.0, 10.0)


def pair(x1, x2, v1, v2, box=BOX):
    return Simulation.from_arrays([x1, x2], [v1, v2], [1.0, 1.0], box, dry=True)


@pytest.mark.kernels
def test_head_on_pair_times_and_crossings_exact():
    # Reference: relative speed 1, start at s = 0.5, contact at t = 0.5, back at s = 0.5 at t = 1:
    # each 0.05-bin below s = 0.3 is crossed in 0.05 on the way in and out: 0.1 time, 2 crossings.
    sim = pair([4.25, 5.0], [5.75, 5.0], [0.5, 0.0], [-0.5, 0.0])
    sim.start_pair_histogram(0.3, 6)
    sim.run(time=1.0)
    h = sim.pair_histogram()
    np.testing.assert_allclose(h["pair_time"], 0.1, rtol=1e-12)
    np.testing.assert_array_equal(h["crossings"][1:], 2.0)
    assert h["time"] == 1.0 and math.isnan(h["crossings"][0])


@pytest.mark.kernels
@pytest.mark.parametrize("box", [BOX, (4.5, 4.5)])  # 9 cells (minimum image) and 4 cells (image loop)
def test_grazing_pair_times_exact(box):
    # Reference: impact parameter b = 1.1 > sigma, relative speed 1: time below R is 2 sqrt(R^2 - b^2).
    sim = pair([1.0, 2.0], [3.0, 3.1], [0.5, 0.0], [-0.5, 0.0], box=box)
    sim.start_pair_histogram(0.3, 6)
    sim.run(time=4.0)
    h = sim.pair_histogram()
    R = 1.0 + h["edges"]
    below = 2 * np.sqrt(np.clip(R**2 - 1.1**2, 0, None))
    np.testing.assert_allclose(h["pair_time"], np.diff(below), atol=1e-6)
    np.testing.assert_array_equal(h["crossings"][3:], 2.0)  # edges above b: in and out
    assert h["crossings"][1] == 0.0


@pytest.mark.kernels
def test_no_relative_motion_equals_snapshot_count():
    # Reference: with one common velocity nothing collides and every pair keeps its separation, so
    # the time histogram is exactly time x the snapshot count (KD-tree in Simulation.g_of_s) and no
    # edge is crossed: checks that the cell-stencil search finds every pair in range, periodic
    # images included.
    sim = Simulation(n=60, phi=0.3, dry=True, delta=0.06, free_cooling=True, seed=3)
    st = sim._st
    st.vel[:] = [0.37, -0.21]
    from wetgran.md.state import _new_state  # noqa: F401  (state stays consistent: re-predict)
    K.predict_all(*st.predict_args())
    edges = np.linspace(0, 0.4, 9)
    _, s0 = sim._near_pairs(0.4)
    count = np.histogram(s0, bins=edges)[0]
    sim.start_pair_histogram(0.4, 8)
    sim.run(time=7.0)
    h = sim.pair_histogram()
    assert h["time"] == pytest.approx(7.0, rel=1e-12)
    np.testing.assert_allclose(h["pair_time"], 7.0 * count, rtol=1e-9, atol=1e-9)
    assert np.nansum(h["crossings"]) == 0.0


@pytest.mark.kernels
def test_trajectory_bitwise_identical_with_histogram_on():
    # Reference: the histogram only reads the state. Wet, driven (thermostat kicks, step events,
    # ruptures, cell crossings: every hook of the event loop), same seed with and without it.
    kw = dict(n=48, phi=0.45, temperature=0.3, s_crit=0.07, seed=5, delta=0.06)
    a, b = Simulation(**kw), Simulation(**kw)
    b.start_pair_histogram(0.2, 10)
    for sim in (a, b):
        sim.run(events=1500)
        sim.advance(0.7)
    for f in ("pos", "vel", "tloc", "bpart", "bstep", "etime", "rng", "acc", "cnt"):
        assert np.array_equal(getattr(a._st, f), getattr(b._st, f)), f
    oa, ob = a.observables(), b.observables()
    for k in ("pressure", "temperature", "bridges_per_particle", "collisions", "ruptures", "thermostat_kicks"):
        assert oa[k] == ob[k]
    assert b.pair_histogram()["segments"] > 0


@pytest.mark.slow
def test_time_average_agrees_with_snapshots_of_the_same_run():
    # Reference: a time average equals the average over snapshots of the same trajectory; the snapshot
    # g(s) (Simulation.advance_sampling_g_of_s, KD-tree) is sampled every 0.2 while the kernel integrates; blocks give
    # the snapshots' error (they are the noisier estimate).
    sim = Simulation(n=400, phi=0.3, dry=True, delta=0.0, free_cooling=True, seed=11)
    sim.run(events=40_000)
    sim.reset_measurements()
    sim.start_pair_histogram(0.3, 6)
    snaps = []
    for _ in range(8):
        s, g = sim.advance_sampling_g_of_s(100, dt=0.2, s_max=0.3, bins=6)
        snaps.append(g)
    h = sim.pair_histogram()
    snaps = np.array(snaps)
    err = snaps.std(0, ddof=1) / math.sqrt(len(snaps))
    # the histogram window also holds the 0.2 after the last snapshot and before the first one
    assert h["time"] == pytest.approx(8 * 99 * 0.2, rel=1e-9)
    assert np.all(np.abs(h["g"] - snaps.mean(0)) < 4 * err + 1e-3)
    # the two kernel estimators (time at the bin centres, flux at the edges) agree as well
    ge = np.interp(h["s"], h["edges"][1:], h["g_edges"][1:])
    assert np.all(np.abs(ge[1:] - h["g"][1:]) < 0.03 * h["g"][1:])


@pytest.mark.slow
def test_ideal_gas_limit_low_density():
    # Reference: g(s) -> 1 as phi -> 0; at phi = 0.004 the dilute contact value is 1 + 0.78 phi ... = 1.003
    # (Henderson, DilutePP), below the statistical error of this run (~1 %).
    sim = Simulation(n=300, phi=0.004, dry=True, delta=0.0, free_cooling=True, seed=2)
    sim.run(events=5000)
    sim.reset_measurements()
    sim.start_pair_histogram(0.3, 3)
    sim.run(time=4000.0)
    h = sim.pair_histogram()
    assert h["segments"] > 1000
    np.testing.assert_allclose(h["g"], 1.0, atol=0.03)
    np.testing.assert_allclose(h["g_edges"][1:], 1.0, atol=0.03)
    assert abs(np.mean(h["g"]) - 1.0) < 0.015


def test_flux_estimator_needs_equal_masses_and_bad_input():
    sim = Simulation(n=64, phi=0.3, dry=True, delta=0.1, mass_scaling=True, free_cooling=True, seed=1)
    with pytest.raises(ValueError, match="start_pair_histogram"):
        sim.pair_histogram()
    sim.start_pair_histogram(0.2, 4)
    sim.run(time=5.0)
    h = sim.pair_histogram()
    assert np.all(np.isfinite(h["g"])) and np.all(np.isnan(h["g_edges"]))
    for kw, name in ((dict(s_max=0.0), "s_max"), (dict(s_max=5.0), "s_max"), (dict(bins=0), "bins"),
                     (dict(bins=2.5), "bins"), (dict(s_max="x"), "s_max")):
        with pytest.raises(ValueError, match=name):
            sim.start_pair_histogram(**{"s_max": 0.2, "bins": 4, **kw})
    sim.stop_pair_histogram()
    with pytest.raises(ValueError):
        sim.pair_histogram()


def test_reset_measurements_restarts_the_histogram():
    sim = Simulation(n=64, phi=0.3, dry=True, free_cooling=True, seed=1)
    sim.start_pair_histogram(0.2, 4)
    sim.run(time=3.0)
    sim.reset_measurements()
    h = sim.pair_histogram()
    assert h["time"] == 0.0 and np.all(h["pair_time"] == 0) and h["segments"] == 0
    assert np.all(np.isnan(h["g"]))


def test_ideal_normalisation_matches_g_of_s():
    # Reference: the same exact annulus count as Simulation.g_of_s (sum over pairs of 2 pi (sigma_ij + s) ds / A).
    sim = Simulation(n=100, phi=0.2, dry=True, delta=0.06, free_cooling=True, seed=4)
    edges = np.linspace(0, 0.3, 7)
    ideal = pairhist.ideal_pairs(sim._st, edges)
    d = sim._st.diam
    iu = np.triu_indices(100, 1)
    sig = 0.5 * (d[iu[0]] + d[iu[1]])
    A = sim.box[0] * sim.box[1]
    exact = np.array([np.sum(np.pi * ((sig + b) ** 2 - (sig + a) ** 2)) / A for a, b in zip(edges[:-1], edges[1:])])
    np.testing.assert_allclose(ideal, exact, rtol=1e-12)
