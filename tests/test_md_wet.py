"""Wet (bridged) runs of the event-driven MD engine: exact energy bookkeeping, free
cooling, observables.

Reference numbers: energy conservation by construction of the Minimal Capillary Model,
kinetic + bridge potential + dissipated - thermostat work = const (exact up to
round-off, required to 1e-10 relative); rupture dissipates exactly E_cb = 1 per event,
so dissipated energy = number of ruptures.
"""
from __future__ import annotations

import numpy as np
import pytest

from wetgran.md import Simulation


def _scale(o):
    return o["kinetic_energy"] + o["dissipated_energy"] + abs(o["thermostat_work"]) + abs(o["potential_energy"])


@pytest.mark.parametrize("n_steps", [1, 4])
def test_energy_bookkeeping_with_thermostat(n_steps):
    sim = Simulation(n=400, phi=0.4, temperature=0.5, n_steps=n_steps, thermostat_rate=2.0, seed=3)
    sim.run(events=400_000)
    o = sim.observables()
    assert o["ruptures"] > 500 and o["bridge_formations"] > 500 and o["thermostat_kicks"] > 500
    if n_steps > 1:
        assert o["steps_in"] > 0 and o["steps_out"] > 0
    assert o["reflections"] > 0
    assert abs(o["energy_total"] - o["energy_initial"]) < 1e-10 * _scale(o)
    # every rupture dissipates exactly E_cb (cumulative counters since creation)
    assert o["dissipated_energy"] == float(o["ruptures"])
    assert o["max_overlap"] < 1e-9
    assert o["bond_overflows"] == 0
    assert 0 < o["bridges_per_particle"] < 6


@pytest.mark.parametrize("bridge, events", [pytest.param("constant-force", 1_500_000, marks=pytest.mark.slow),
                                           ("square-well", 300_000)])
def test_free_cooling_dissipates_and_clusters(bridge, events):
    sim = Simulation(n=400, phi=0.3, temperature=50.0, free_cooling=True, seed=3, bridge=bridge)
    assert sim.bridge == bridge
    e0 = sim.kinetic_energy()
    sizes0 = sim.clusters()[1]
    assert sizes0.max() == 1
    sim.run(events=events)
    o = sim.observables()
    assert o["temperature_instant"] < 0.1 * 50.0
    assert o["dissipated_energy"] > 0.5 * e0
    assert abs(o["energy_total"] - o["energy_initial"]) < 1e-10 * _scale(o)
    labels, sizes = sim.clusters()
    assert sizes.max() > 100
    assert o["bridges_per_particle_instant"] > 2
    snap = sim.snapshot()
    assert snap["positions"].shape == (400, 2) and snap["bridges"].shape[1] == 2
    assert np.array_equal(snap["cluster_labels"], labels)
    assert snap["bonds_per_particle"].sum() == 2 * len(snap["bridges"])
    # bridged pairs stay within the bridge range
    s = sim.separations(snap["bridges"])
    assert s.min() > -1e-9 and s.max() < sim.s_crit + 1e-9


def test_g_of_s_tends_to_one():
    sim = Simulation(n=500, phi=0.3, dry=True, free_cooling=True, seed=4)
    sim.run(events=20_000)
    s, g = sim.advance_sampling_g_of_s(20, dt=0.5, s_max=1.5, bins=15)
    assert len(s) == len(g) == 15
    assert g[-5:].mean() == pytest.approx(1.0, abs=0.08)
    assert g[0] > 1.3   # contact value of hard discs at phi = 0.3 (Henderson g_c ~ 1.77)


def test_g_of_s_reads_and_the_sampler_advances():
    sim = Simulation(n=200, phi=0.3, dry=True, free_cooling=True, seed=5)
    sim.run(events=5_000)
    t0, pos = sim.time, sim.snapshot()["positions"].copy()
    s, g = sim.g_of_s(s_max=0.5, bins=10)
    assert sim.time == t0 and np.array_equal(sim.snapshot()["positions"], pos)   # analysis only
    s1, g1 = sim.advance_sampling_g_of_s(1, dt=0.5, s_max=0.5, bins=10)
    assert sim.time == t0 and np.array_equal(g1, g) and np.array_equal(s1, s)
    sim.advance_sampling_g_of_s(4, dt=0.25, s_max=0.5, bins=10)
    assert sim.time == pytest.approx(t0 + 3 * 0.25, rel=1e-12)
    with pytest.raises(TypeError):
        sim.g_of_s(0.5, 10, 3)          # no sampling argument: the getter never advances
    with pytest.raises(ValueError, match="samples"):
        sim.advance_sampling_g_of_s(0)


def test_advance_synchronises_and_counts():
    sim = Simulation(n=200, phi=0.4, temperature=0.5, seed=5)
    t0 = sim.time
    for _ in range(10):
        sim.advance(1 / 30)
    assert sim.time == pytest.approx(t0 + 10 / 30, rel=1e-12)
    assert np.all(sim._st.tloc == 0.0)
    o = sim.observables()
    assert o["events"] > 0 and o["cell_crossings"] > 0
    assert o["time_measured"] == pytest.approx(10 / 30, rel=1e-12)
    sim.reset_measurements()
    assert sim.observables()["events"] == 0


def test_changing_thermostat_on_the_fly():
    sim = Simulation(n=200, phi=0.3, dry=True, temperature=1.0, thermostat_rate=5.0, seed=6)
    assert sim.thermostat_rate == 5.0
    sim.set_temperature(3.0)
    sim.run(time=5.0)
    sim.reset_measurements()
    sim.run(time=10.0)
    assert sim.observables()["temperature"] == pytest.approx(3.0, rel=0.05)
    sim.set_thermostat_rate(0.0)
    assert sim.thermostat_rate == 0.0
    sim.reset_measurements()
    sim.run(events=20_000)
    o = sim.observables()
    assert o["thermostat_kicks"] == 0
    assert abs(o["energy_total"] - o["energy_initial"]) < 1e-10 * _scale(o)
    with pytest.raises(ValueError, match="temperature must be in"):
        sim.set_temperature(-1)
