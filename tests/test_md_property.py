"""Property-based checks (hypothesis) of the event-driven MD kernels on random few-body
systems: exact energy bookkeeping, no overlaps, bridged pairs inside their range, and
bitwise restore.  Reference: the model's conservation law (kinetic + staircase potential
+ dissipated - thermostat work = const) and the hard-core constraint."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_counts import examples

from wetgran.md import Simulation

pytestmark = pytest.mark.kernels


def _random_system(seed, n, n_steps, s_crit, thermostat):
    rng = np.random.default_rng(seed)
    box = (7.0, 6.0)
    d = rng.uniform(0.9, 1.1, n)
    pos = []
    while len(pos) < n:
        p = rng.uniform(0, 1, 2) * box
        ok = True
        for q, dq in zip(pos, d):
            dx = p - q
            dx -= np.round(dx / box) * box
            if np.hypot(*dx) < 0.5 * (d[len(pos)] + dq) + 0.05:
                ok = False
                break
        if ok:
            pos.append(p)
    vel = rng.normal(0, 1, (n, 2))
    return Simulation.from_arrays(np.array(pos), vel, d, box, masses=rng.uniform(0.5, 2, n),
                                  n_steps=n_steps, s_crit=s_crit, temperature=0.3,
                                  free_cooling=not thermostat, thermostat_rate=1.0, seed=seed)


@settings(max_examples=examples(12), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(2, 6), n_steps=st.integers(1, 4),
       s_crit=st.floats(0.01, 0.2), thermostat=st.booleans())
def test_random_few_body_systems_keep_the_invariants(seed, n, n_steps, s_crit, thermostat):
    sim = _random_system(seed, n, n_steps, s_crit, thermostat)
    saved = sim.state()
    sim.run(events=200)
    o = sim.observables()
    scale = o["kinetic_energy"] + o["dissipated_energy"] + abs(o["thermostat_work"]) + o["potential_energy"] + 1.0
    assert abs(o["energy_total"] - o["energy_initial"]) < 1e-12 * scale
    assert o["max_overlap"] < 1e-9
    bp = sim.bond_pairs()
    if len(bp):
        s = sim.separations(bp)
        k = sim.bond_steps()
        assert np.all(s > -1e-9) and np.all(s < s_crit + 1e-9)
        # each bond sits in its step interval [k, k+1) * s_crit / n_steps
        assert np.all(s >= k * s_crit / n_steps - 1e-9)
        assert np.all(s <= (k + 1) * s_crit / n_steps + 1e-9)
    assert o["dissipated_energy"] == float(o["ruptures"])
    again = Simulation.from_state(saved)
    again.run(events=200)
    assert np.array_equal(again._st.pos, sim._st.pos) and np.array_equal(again._st.vel, sim._st.vel)
