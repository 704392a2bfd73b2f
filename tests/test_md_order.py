"""Storage in spatial order during the run (wetgran.md.order): a renumbering of the discs must be
invisible from outside.

References: a renumbering changes no arithmetic of any event (every pair is computed from its
two discs' data, whatever their indices), and the kernel takes the thermostat's choice of a disc
and its kinetic sums through the user's numbering, so the same state run in the same chunks with
and without renumbering is the same trajectory bit for bit as long as no two events are
simultaneous; and since the renumbering renames the heap's slots and the cell lists' links
instead of rebuilding them, even simultaneous events keep their order.  Only sums taken in
storage order (the pair histogram's end-of-call flush) may differ by round-off.  The renumbering is a
permutation: applying its inverse gives back every array of the state exactly.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md import _kernels as K
from wetgran.md import order
from wetgran.tolerances import MD_RESORT_CALL_MIN, MD_RESORT_EVENTS, MD_RESORT_MIN_N

#: pure Python (NUMBA_DISABLE_JIT=1) runs the same tests on a small state
N_SMALL = 60 if os.environ.get("NUMBA_DISABLE_JIT") == "1" else 400
PER_DISC = ("pos", "vel", "tloc", "diam", "mass", "cell", "bpart", "bstep", "nb", "ecount")
GLOBAL = ("acc", "cnt", "rng", "fpar")
EVENTS = ("etime", "etype", "epart", "estamp", "heap", "hpos", "head", "nxt", "prv")


def _sim(dry, n=N_SMALL, margin=None, **kw):
    args = dict(n=n, phi=0.5 if dry else 0.7, temperature=0.5 if dry else 0.4, seed=7, dry=dry)
    args.update(kw)
    if margin is not None:
        args["cell_margin"] = margin
    s = Simulation(**args)
    s.run(events=20 * n)
    return s


def _twins(sim):
    return Simulation.from_state(sim.state()), Simulation.from_state(sim.state())


def _assert_same(a, b, fields=PER_DISC + GLOBAL + EVENTS):
    for f in fields:
        np.testing.assert_array_equal(getattr(a._st, f), getattr(b._st, f), err_msg=f)


@pytest.mark.kernels
@pytest.mark.parametrize("dry,margin", [(True, None), (False, None), (False, 0.15)])
def test_renumbered_chunks_are_the_same_trajectory(dry, margin):
    """Chunks of 2 events per disc, renumbered before each (many renumberings in a short run,
    thermostat on, bridges forming and breaking in the wet case), against the same chunks
    without renumbering: every per-disc array, accumulator, counter and the random stream
    equal bit for bit."""
    a, b = _twins(_sim(dry, margin=margin))
    n_ev = 30 * a.n
    na, sorts = order.run_in_spatial_order(a._st, np.zeros(K.PH_HDR), n_ev, np.inf, every=2.0)
    nb, _ = order.run_in_spatial_order(b._st, np.zeros(K.PH_HDR), n_ev, np.inf, every=2.0,
                                       sort=False)
    assert na == nb == n_ev and sorts == 15
    assert a._st.cnt[K.C_THERMO] > a.n // 4
    if not dry:
        assert a._st.cnt[K.C_RUPT] > a.n // 40 and a._st.cnt[K.C_NBONDS] > a.n // 4
    _assert_same(a, b)
    assert sorted(map(tuple, a.bond_pairs())) == sorted(map(tuple, b.bond_pairs()))


@pytest.mark.kernels
def test_renumbered_chunks_keep_time_limits_and_the_pair_histogram():
    """A run to a time limit ends at the same time with the same state bit for bit; the pair
    histogram agrees to round-off (1e-12 relative): its flush at the end of each call visits the
    pairs by storage index, so a renumbering changes the order of its sums (seen: 1 ulp in one
    bin without JIT)."""
    a, b = _twins(_sim(False))
    for s in (a, b):
        s.start_pair_histogram(0.2, 20)
    t_end = 3.0 if N_SMALL > 100 else 0.6
    _, sorts = order.run_in_spatial_order(a._st, a._ph, 10**12, t_end, every=1.0)
    order.run_in_spatial_order(b._st, b._ph, 10**12, t_end, every=1.0, sort=False)
    assert sorts > 2
    assert a._st.acc[K.A_TTOT] == b._st.acc[K.A_TTOT]
    _assert_same(a, b)
    np.testing.assert_allclose(a._ph, b._ph, rtol=1e-12, atol=0)
    assert a.pair_histogram()["pair_time"].sum() > 0


@pytest.mark.kernels
def test_permutation_round_trip():
    """A random renumbering and its inverse give back every array of the state exactly (the
    heap and the cell lists included: they are renamed, not rebuilt); renumbered, the cell
    lists hold each cell's discs in the same order and the heap is a valid min-heap."""
    s = _sim(False)
    ref = s._st.copy()
    n = s.n
    p = np.random.default_rng(3).permutation(n)
    order.permute(s._st, p)
    np.testing.assert_array_equal(s._st.pos, ref.pos[p])
    inv = np.empty(n, dtype=np.int64)
    inv[p] = np.arange(n)
    bonded = s._st.bpart >= 0
    np.testing.assert_array_equal(s._st.bpart[bonded], inv[ref.bpart[p][bonded]])
    st = s._st
    for c in range(st.head.shape[0]):
        members, i = [], st.head[c]
        while i >= 0:
            members.append(i)
            i = st.nxt[i]
        assert [int(p[i]) for i in members] == _members(ref, c)
        assert sorted(members) == sorted(np.flatnonzero(st.cell == c).tolist())
    keys = st.etime[st.heap]
    for q in range(1, n + 1):
        assert keys[(q - 1) // 2] <= keys[q]
    assert all(st.hpos[st.heap[q]] == q for q in range(n + 1))
    order.permute(s._st, inv)
    for f in PER_DISC + ("etime", "etype", "epart", "estamp", "heap", "hpos", "head", "nxt", "prv"):
        np.testing.assert_array_equal(getattr(s._st, f), getattr(ref, f), err_msg=f)


def _members(st, c):
    out, i = [], st.head[c]
    while i >= 0:
        out.append(int(i))
        i = st.nxt[i]
    return out


@pytest.mark.kernels
def test_a_permuted_state_runs_the_users_trajectory():
    """The kernel run on a renumbered store with ``uinv`` (thermostat choice and kinetic sums in
    the user's numbering) and renumbered back equals the run on the user's order."""
    a, b = _twins(_sim(True, free_cooling=False))
    n = a.n
    p = np.random.default_rng(4).permutation(n)
    uinv = np.empty(n, dtype=np.int64)
    uinv[p] = np.arange(n)
    order.permute(a._st, p)
    K.run_kernel_ph(*a._st.args(), 10 * n, np.inf, np.zeros(K.PH_HDR), uinv)
    order.permute(a._st, uinv)
    K.run_kernel(*b._st.args(), 10 * n, np.inf)
    assert a._st.cnt[K.C_THERMO] > a.n // 8
    _assert_same(a, b)


def test_should_sort_thresholds():
    """Small states and short calls stay on the user's order; long calls of large states sort."""
    s = _sim(True, n=N_SMALL)
    assert not order.should_sort(s._st, 10**9, np.inf)               # N below MD_RESORT_MIN_N
    assert order.should_sort(s._st, 10**9, np.inf, min_n=100)
    short = int(MD_RESORT_CALL_MIN * s.n) - 1
    assert not order.should_sort(s._st, short, np.inf, min_n=100)
    rate = s._st.cnt[K.C_TOTAL] / s._st.acc[K.A_TTOT]                 # events per time unit so far
    assert not order.should_sort(s._st, 10**12, 0.5 * short / rate, min_n=100)
    assert order.should_sort(s._st, 10**12, 2.0 * short / rate, min_n=100)
    assert not order.should_sort(s._st, 10**12, np.inf, min_n=0)
    assert MD_RESORT_MIN_N > N_SMALL


@pytest.mark.slow
def test_simulation_run_at_large_n_keeps_user_identities():
    """Above MD_RESORT_MIN_N a long ``run`` renumbers internally; from outside it is the same
    run as the chunked reference without renumbering (positions, velocities, bonds, clusters,
    observables), and each disc keeps its identity (displacements stay small)."""
    n = max(MD_RESORT_MIN_N, 2048)
    base = Simulation(n=n, phi=0.7, temperature=0.2, seed=2)
    base.run(events=5 * n)
    a, b = _twins(base)
    ev = int(3 * MD_RESORT_EVENTS * n)
    assert order.should_sort(a._st, ev, np.inf)
    a.run(events=ev)
    order.run_in_spatial_order(b._st, np.zeros(K.PH_HDR), ev, np.inf, sort=False)
    _assert_same(a, b)
    np.testing.assert_array_equal(a.clusters()[0], b.clusters()[0])
    oa, ob = a.observables_json(), b.observables_json()
    for o in (oa, ob):
        for k in ("wall_time", "events_per_second", "physical_events_per_second"):
            o.pop(k, None)
    assert oa == ob
    d = a._st.pos - base._st.pos
    L = np.asarray(a.box)
    d -= np.round(d / L) * L
    assert np.abs(d).max() < 0.25 * L.min()
