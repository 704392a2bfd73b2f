"""Exact few-body checks of the event-driven MD kernels (wetgran.md).

Reference numbers are analytic: collision times from the quadratic |r + v t| = sigma,
post-collision velocities from momentum and energy conservation along the line of
centres, step crossings from (mu/2) v_r'^2 = (mu/2) v_r^2 - dU with the staircase of
docs/md.md (step height E_cb/n_steps at s_k = k s_crit/n_steps).  All tests here are
fast enough to run without JIT as well (marker ``kernels``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md import _kernels as K

pytestmark = pytest.mark.kernels

BOX = (10.0, 10.0)


def pair(x1, x2, v1, v2, d=(1.0, 1.0), **kw):
    return Simulation.from_arrays([x1, x2], [v1, v2], list(d), BOX, **kw)


def run_until(sim, key, count=1, max_events=10_000):
    """Run single events until observables()[key] reaches ``count``."""
    for _ in range(max_events):
        if sim._st.cnt[_CNT[key]] >= count:
            return
        sim.run(events=1)
    raise AssertionError(f"{key} never reached {count}")


_CNT = {"collisions": K.C_COLL, "reflections": K.C_REFL, "ruptures": K.C_RUPT,
        "steps_in": K.C_IN, "steps_out": K.C_OUT, "bridge_formations": K.C_FORM}


def test_head_on_collision_time_and_velocity_exchange():
    # gap 3 - 1 = 2 closed at relative speed 2: t = 1 exactly; equal masses swap velocities
    sim = pair((2.0, 5.0), (5.0, 5.0), (1.0, 0.0), (-1.0, 0.0), dry=True)
    run_until(sim, "collisions")
    assert sim.time == pytest.approx(1.0, abs=1e-14)
    v = sim._st.vel
    assert np.allclose(v, [[-1.0, 0.0], [1.0, 0.0]], atol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_oblique_collision_time_matches_quadratic(seed):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.9, 1.1, 2)
    x1 = np.array([3.0, 5.0])
    x2 = x1 + np.array([2.5, rng.uniform(-0.4, 0.4)])
    v1 = np.array([1.0, rng.uniform(-0.2, 0.2)])
    v2 = np.array([-0.5, rng.uniform(-0.2, 0.2)])
    m = rng.uniform(0.5, 2.0, 2)
    sig = d.mean()
    r = x1 - x2
    v = v1 - v2
    b, v2n, c = r @ v, v @ v, r @ r - sig**2
    t_ref = (-b - math.sqrt(b * b - v2n * c)) / v2n          # smaller root of the quadratic
    sim = pair(x1, x2, v1, v2, d=d, masses=m, dry=True)
    run_until(sim, "collisions")
    assert sim.time == pytest.approx(t_ref, rel=1e-12)
    # post-collision velocities: impulse along the line of centres at contact
    rc = r + v * t_ref
    nrm = rc / np.linalg.norm(rc)
    mu = m[0] * m[1] / m.sum()
    dp = -2 * mu * (v @ nrm) * nrm
    got = sim._st.vel
    assert np.allclose(got[0], v1 + dp / m[0], atol=1e-13)
    assert np.allclose(got[1], v2 - dp / m[1], atol=1e-13)
    # momentum and energy conserved
    assert np.allclose((m[:, None] * got).sum(0), m[0] * v1 + m[1] * v2, atol=1e-13)
    e0 = 0.5 * (m[0] * v1 @ v1 + m[1] * v2 @ v2)
    assert sim.kinetic_energy() == pytest.approx(e0, rel=1e-13)


def bonded(s, u, n_steps=1, k=0, s_crit=0.07):
    """Bridged unit discs along x at surface separation s, relative radial speed u (>0 apart)."""
    x1 = 5.0 - 0.5 * (1.0 + s)
    x2 = 5.0 + 0.5 * (1.0 + s)
    return pair((x1, 5.0), (x2, 5.0), (-u / 2, 0.0), (u / 2, 0.0), bonds=[(0, 1)],
                bond_steps=[k], n_steps=n_steps, s_crit=s_crit)


def test_reflection_at_step_when_radial_energy_too_small():
    # mu = 1/2, u = 1: (mu/2) u^2 = 0.25 < E_cb = 1 -> reflected at s_crit, at t = 0.04/1
    sim = bonded(0.03, 1.0)
    run_until(sim, "reflections")
    assert sim.time == pytest.approx(0.04, rel=1e-12)
    assert sim.bond_pairs().tolist() == [[0, 1]]
    assert np.allclose(sim._st.vel, [[0.5, 0.0], [-0.5, 0.0]], atol=1e-14)
    assert sim.observables()["ruptures"] == 0


def test_rupture_dissipates_exactly_e_cb():
    # u = 4: (mu/2) u^2 = 4 > 1 -> rupture; kinetic 4 -> 3, dissipated exactly E_cb = 1
    sim = bonded(0.0, 4.0)
    e0 = sim.kinetic_energy()
    assert e0 == 4.0
    run_until(sim, "ruptures")
    o = sim.observables()
    assert o["bridges"] == 0 and len(sim.bond_pairs()) == 0
    assert o["dissipated_energy"] == 1.0
    assert sim.kinetic_energy() == pytest.approx(3.0, rel=1e-14)
    u_new = sim._st.vel[1, 0] - sim._st.vel[0, 0]
    assert u_new == pytest.approx(math.sqrt(16.0 - 2 * 1.0 / 0.5), rel=1e-14)
    assert o["energy_total"] == pytest.approx(o["energy_initial"], rel=1e-14)


def test_bound_pair_below_barrier_stays_bound():
    # radial energy 0.25 < 1: the pair bounces between contact and s_crit for ever
    sim = bonded(0.02, 1.0)
    e0 = sim.kinetic_energy()
    sim.run(events=400)
    o = sim.observables()
    assert o["bridges"] == 1 and o["ruptures"] == 0
    assert o["reflections"] >= 20 and o["collisions"] >= 20
    assert abs(o["reflections"] - o["collisions"]) <= 1
    assert sim.kinetic_energy() == pytest.approx(e0, rel=1e-12)
    s = sim.separations(sim.bond_pairs())
    assert -1e-12 <= s[0] <= 0.07 + 1e-12


def test_inward_step_crossing_gains_step_energy():
    # n_steps = 2: pair in step 1 (s in [0.035, 0.07)) at s = 0.05, approaching at u = 1:
    # crosses s_1 = 0.035 at t = 0.015, gains E_cb/2: u' = sqrt(1 + 2 (1/2)/mu) = sqrt(3)
    sim = bonded(0.05, -1.0, n_steps=2, k=1)
    assert sim.potential_energy() == 0.5
    e0 = sim.energy_total()
    run_until(sim, "steps_in")
    assert sim.time == pytest.approx(0.015, rel=1e-12)
    assert sim.kinetic_energy() == pytest.approx(0.25 + 0.5, rel=1e-14)
    assert sim.potential_energy() == 0.0
    assert sim.bond_steps().tolist() == [0]
    u_new = sim._st.vel[0, 0] - sim._st.vel[1, 0]
    assert u_new == pytest.approx(math.sqrt(3.0), rel=1e-14)
    assert sim.energy_total() == pytest.approx(e0, rel=1e-14)


def test_outward_step_crossing_costs_step_energy():
    # n_steps = 2, u = 3: (mu/2) u^2 = 2.25 > 0.5: crosses s_1, kinetic 2.25 -> 1.75
    sim = bonded(0.01, 3.0, n_steps=2, k=0)
    run_until(sim, "steps_out")
    assert sim.time == pytest.approx(0.025 / 3.0, rel=1e-12)
    assert sim.kinetic_energy() == pytest.approx(1.75, rel=1e-14)
    assert sim.potential_energy() == 0.5
    assert sim.bond_steps().tolist() == [1]


def test_bridge_forms_at_contact_without_energy_change():
    sim = pair((2.0, 5.0), (5.0, 5.0), (1.0, 0.0), (-1.0, 0.0))
    run_until(sim, "collisions")
    o = sim.observables()
    assert o["bridge_formations"] == 1 and sim.bond_pairs().tolist() == [[0, 1]]
    assert sim.kinetic_energy() == 1.0 and sim.potential_energy() == 0.0


def test_unbridged_pair_passes_through_bridge_range():
    # impact parameter 1.03: surface separation 0.03 < s_crit at closest approach, no contact
    sim = pair((2.0, 5.0), (6.0, 6.03), (1.0, 0.0), (-1.0, 0.0))
    sim.run(time=4.0)
    o = sim.observables()
    assert o["collisions"] == 0 and o["bridges"] == 0
    assert np.array_equal(sim._st.vel, [[1.0, 0.0], [-1.0, 0.0]])


def test_rng_is_reproducible_and_uniform():
    st = np.array([12345], dtype=np.uint64)
    xs = np.array([K.rng_uniform(st) for _ in range(2000)])
    st2 = np.array([12345], dtype=np.uint64)
    ys = np.array([K.rng_uniform(st2) for _ in range(2000)])
    assert np.array_equal(xs, ys)
    assert np.all((xs > 0) & (xs <= 1))
    assert abs(xs.mean() - 0.5) < 4 * math.sqrt(1 / 12 / 2000)


def test_indexed_heap_keeps_minimum_on_top():
    rng = np.random.default_rng(3)
    n = 33
    etime = rng.uniform(0, 1, n)
    heap = np.zeros(n, dtype=np.int64)
    hpos = np.zeros(n, dtype=np.int64)
    K.heap_build(heap, hpos, etime)
    hkey = etime[heap].copy()            # the event loop's inline keys
    for _ in range(300):
        i = int(rng.integers(n))
        etime[i] = rng.uniform(0, 1)
        K.heap_update_key(i, etime[i], heap, hpos, hkey, n)
        assert heap[0] == int(np.argmin(etime))
        assert np.array_equal(heap[hpos], np.arange(n))
        assert np.array_equal(hkey, etime[heap])
        # the binary heap property at every node: no key above its parent's
        p = np.arange(1, n)
        assert np.all(hkey[(p - 1) // 2] <= hkey[p])


@pytest.mark.parametrize("n_steps, u", [(1, 1.0), (2, 1.8), (4, 1.9)])
def test_bound_pair_exerts_no_pressure(n_steps, u):
    # An isolated bound pair with zero total momentum is a molecule at rest: the virial of
    # contact collisions, step crossings and reflections exactly cancels the kinetic term
    # over whole periods, so P -> 0 (virial identity; checks the impulse signs/factors).
    sim = bonded(0.0, u, n_steps=n_steps)
    assert 0.25 * u * u < 1.0            # radial energy below E_cb: stays bound
    sim.run(events=2000)
    o = sim.observables()
    assert o["bridges"] == 1 and o["ruptures"] == 0
    kin = 2 * 0.5 * (u / 2) ** 2 * 2      # sum m v.v of the pair at zero potential ~ u^2/2
    pa = o["pressure"] * BOX[0] * BOX[1]
    assert abs(pa) < 0.02 * kin
    if n_steps > 1:
        assert o["steps_in"] > 100 and o["steps_out"] > 100
