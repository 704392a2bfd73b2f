"""Dry NVE runs of the event-driven MD engine: conservation laws, no overlaps,
determinism and bitwise restore-and-rerun.

Reference numbers: for elastic hard discs without a thermostat the total kinetic energy
and momentum are exact invariants (Newton's laws); the only allowed change is floating-
point round-off, required below 1e-12 relative per event on average.  Overlaps must stay
below 1e-9 mean diameters.
"""
from __future__ import annotations

import numpy as np
import pytest

from wetgran.md import Simulation


def _nve(n, phi, seed=1, **kw):
    return Simulation(n=n, phi=phi, dry=True, free_cooling=True, seed=seed, **kw)


@pytest.mark.parametrize("n,events,seed,p_atol,min_collisions", [
    (500, 300_000, 1, 1e-10, 100_000),
    # a state beyond a core's L2 cache, where the event loop's prefetch of the next event's
    # data matters (tests/test_md_prefetch.py); momentum: a sum over 40 times as many discs
    pytest.param(20_000, 400_000, 4, 1e-9, 150_000, marks=pytest.mark.slow),
])
def test_dry_nve_conserves_energy_and_momentum(n, events, seed, p_atol, min_collisions):
    sim = _nve(n, 0.5, seed=seed)
    e0 = sim.kinetic_energy()
    p0 = sim.observables()["momentum"]
    nev = sim.run(events=events)
    o = sim.observables()
    drift = abs(sim.kinetic_energy() - e0) / e0
    assert drift / nev < 1e-12
    assert np.allclose(o["momentum"], p0, atol=p_atol)
    assert o["max_overlap"] < 1e-9
    assert o["collisions"] > min_collisions
    assert o["temperature"] == pytest.approx(1.0, rel=1e-10)


@pytest.mark.parametrize("phi", [0.05, 0.75, pytest.param(0.89, marks=pytest.mark.slow)])
def test_initial_states_have_no_overlap(phi):
    sim = Simulation(n=1000, phi=phi, seed=2)
    assert sim.phi == pytest.approx(phi, rel=1e-12)
    assert sim.max_overlap() < 1e-9
    sim.run(events=20_000)
    assert sim.max_overlap() < 1e-9


def test_deterministic_for_a_seed():
    a = Simulation(n=300, phi=0.4, temperature=0.5, seed=7)
    b = Simulation(n=300, phi=0.4, temperature=0.5, seed=7)
    a.run(events=50_000)
    b.run(events=50_000)
    assert np.array_equal(a._st.pos, b._st.pos) and np.array_equal(a._st.vel, b._st.vel)
    c = Simulation(n=300, phi=0.4, temperature=0.5, seed=8)
    assert not np.array_equal(a._st.diam, c._st.diam)


def test_restore_and_rerun_is_bitwise(tmp_path):
    sim = Simulation(n=300, phi=0.45, temperature=0.5, n_steps=3, seed=4)
    sim.run(events=20_000)
    path = tmp_path / "state.npz"
    sim.save(path)
    copy = Simulation.from_state(sim.state())
    sim.run(events=30_000)
    sim.advance(0.7)
    copy.run(events=30_000)
    copy.advance(0.7)
    loaded = Simulation.load(path)
    loaded.run(events=30_000)
    loaded.advance(0.7)
    for other in (copy, loaded):
        for name in ("pos", "vel", "bpart", "bstep", "rng", "acc", "cnt", "etime"):
            assert np.array_equal(getattr(sim._st, name), getattr(other._st, name)), name


@pytest.mark.kernels
def test_small_nve_without_jit_too():
    """Small enough to run in pure Python (NUMBA_DISABLE_JIT=1)."""
    sim = _nve(16, 0.3, seed=5)
    e0 = sim.kinetic_energy()
    st = sim.state()
    sim.run(events=600)
    assert abs(sim.kinetic_energy() - e0) / e0 < 1e-12
    assert sim.max_overlap() < 1e-9
    again = Simulation.from_state(st)
    again.run(events=600)
    assert np.array_equal(again._st.pos, sim._st.pos)


@pytest.mark.kernels
def test_small_wet_thermostat_bookkeeping_without_jit_too():
    sim = Simulation(n=16, phi=0.3, temperature=0.5, n_steps=2, thermostat_rate=2.0, seed=6)
    sim.run(events=600)
    o = sim.observables()
    assert o["thermostat_kicks"] > 0 and o["collisions"] > 0
    assert abs(o["energy_total"] - o["energy_initial"]) < 1e-10 * (
        o["kinetic_energy"] + o["dissipated_energy"] + abs(o["thermostat_work"]))


@pytest.mark.parametrize("phi", [0.2, 0.5, 0.8])
def test_initial_temperature_and_momentum_exact(phi):
    # compression with diameter (and mass) swaps must leave m<v_x^2> = T and zero momentum
    sim = Simulation(n=256, phi=phi, temperature=0.7, mass_scaling=True, delta=0.15, seed=5)
    st = sim._st
    assert np.sum(st.mass[:, None] * st.vel**2) / (2 * 256) == pytest.approx(0.7, rel=1e-12)
    assert np.allclose((st.mass[:, None] * st.vel).sum(0), 0.0, atol=1e-12)
    assert np.allclose(st.mass, st.diam**2 / np.mean(st.diam**2), rtol=1e-12)


def test_unreachable_density_is_a_clear_value_error():
    # 100 discs in a square box fit no triangular crystal dense enough for phi = 0.89
    from wetgran.md import CompressionError
    with pytest.raises(ValueError, match=r"phi=0.89 cannot be reached for n=100.*Use phi <= 0\.8"):
        Simulation(n=100, phi=0.89, seed=0)
    assert issubclass(CompressionError, ValueError)


@pytest.mark.slow
@pytest.mark.parametrize("n", [300, 500])
def test_dense_initialisation_for_app_sizes(n):
    sim = Simulation(n=n, phi=0.89, seed=0)
    assert sim.max_overlap() < 1e-9 and sim.phi == pytest.approx(0.89, rel=1e-12)
