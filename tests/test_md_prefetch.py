"""The event loop's prefetch of the next event's data (wetgran.md._kernels.prefetch) is a hint
to the CPU: it must never change a result.

References: the identity (a sum computed with and without prefetching is the same number,
the array untouched) and, for the event loop in a state larger than a core's cache, the dry
NVE invariants of tests/test_md_nve.py (kinetic energy and momentum exact up to round-off,
no overlaps)."""
from __future__ import annotations

import numba
import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md import _kernels as K


@numba.njit(cache=False)
def _gather(a, idx, hint):
    s = 0.0
    for k in range(idx.size):
        if hint and k + 4 < idx.size:
            K.prefetch(a, idx[k + 4])
        s += a[idx[k]]
    return s


@numba.njit(cache=False)
def _rows(a):
    s = 0.0
    for q in range(a.shape[0]):
        K.prefetch(a, 2 * (a.shape[0] - 1 - q))   # row q of an (n, 2) array: flat index 2 q
        s += a[q, 0] - a[q, 1]
    return s


@pytest.mark.kernels
def test_prefetch_changes_no_result():
    rng = np.random.default_rng(0)
    a = rng.random(1 << 16)
    idx = rng.integers(0, a.size, 5000)
    idx[-1] = a.size - 1                      # the last element too
    before = a.copy()
    assert _gather(a, idx, True) == _gather(a, idx, False) == pytest.approx(a[idx].sum(), rel=1e-12)
    assert np.array_equal(a, before)
    two = rng.random((100, 2))                # as the event loop prefetches pos and vel
    copy = two.copy()
    assert _rows(two) == pytest.approx(float(np.sum(two[:, 0] - two[:, 1])), rel=1e-12)
    assert np.array_equal(two, copy)


def test_large_state_event_loop_keeps_the_nve_invariants():
    """N = 20,000 (a state beyond a core's L2 cache, where the prefetch matters): the same
    conservation laws as the small NVE runs."""
    sim = Simulation(n=20_000, phi=0.5, dry=True, free_cooling=True, seed=4)
    e0 = sim.kinetic_energy()
    p0 = sim.observables()["momentum"]
    nev = sim.run(events=400_000)
    o = sim.observables()
    assert abs(sim.kinetic_energy() - e0) / e0 / nev < 1e-12
    assert np.allclose(o["momentum"], p0, atol=1e-9)
    assert o["max_overlap"] < 1e-9
    assert o["collisions"] > 150_000
