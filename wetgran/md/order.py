"""Storage in spatial order during a run, invisible from outside.

The discs' data are stored in the user's order between calls.  A long call of the event loop
(:func:`run_in_spatial_order`) renumbers the discs along a Z-order (Morton) curve of their cells
(:func:`wetgran.md._kernels.permute_state`), runs in chunks of
:data:`wetgran.tolerances.MD_RESORT_EVENTS` events per disc, renumbers again between chunks as
the discs diffuse, and restores the user's order at the end.  The renumbering renames the heap's
slots and the cell lists' links (both keep their shape), and the kernel takes the thermostat's
choice of a disc and its kinetic sums through the user's numbering (``uinv``), so the run is the
one on the user's order bit for bit, with the same chunks (the pair histogram, whose end-of-call
flush sums in storage order, to round-off).  (Chunks themselves move round-off:
every kernel call ends by synchronising the discs, as two calls of ``run`` do.)

Why: once the state outgrows the L2 cache (N of a few thousand), every prediction waits on the
memory of the discs in its cell stencil; contiguous neighbours share cache lines and pages
(docs/performance-md.md, "Spatial order kept during the run").
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..tolerances import MD_RESORT_CALL_MIN, MD_RESORT_EVENTS, MD_RESORT_MIN_N
from . import _kernels as K


def morton_key(cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    """Z-order key of integer cell coordinates (0 <= cx, cy < 2**15) [-]."""
    cx = np.asarray(cx, dtype=np.int64)
    cy = np.asarray(cy, dtype=np.int64)
    key = np.zeros(cx.shape, dtype=np.int64)
    for b in range(15):
        key |= ((cx >> b) & 1) << (2 * b)
        key |= ((cy >> b) & 1) << (2 * b + 1)
    return key


@lru_cache(maxsize=16)
def _cell_rank(ncx: int, ncy: int) -> np.ndarray:
    """Rank of each cell (index cy * ncx + cx) along the Z-order curve."""
    c = np.arange(ncx * ncy, dtype=np.int64)
    rank = np.empty_like(c)
    rank[np.argsort(morton_key(c % ncx, c // ncx), kind="stable")] = c
    return rank


def cell_order(st) -> np.ndarray:
    """The permutation that stores state ``st``'s discs in Morton order of their cells (stable
    within a cell)."""
    rank = _cell_rank(int(st.ipar[K.I_NCX]), int(st.ipar[K.I_NCY]))
    return np.argsort(rank[st.cell], kind="stable")


def permute(st, perm: np.ndarray) -> None:
    """Renumber ``st`` in place: new index k holds the disc stored at ``perm[k]``."""
    K.permute_state(np.ascontiguousarray(perm, dtype=np.int64), st.pos, st.vel, st.tloc,
                    st.diam, st.mass, st.cell, st.head, st.nxt, st.prv, st.bpart, st.bstep,
                    st.nb, st.ecount, st.heap, st.hpos, st.etime, st.etype, st.epart,
                    st.estamp, st.ipar)


def _chunk_events(n: int, every: float) -> int:
    return max(1, int(every * n))


def _expected_events(st, max_ev: int, t_end: float) -> float:
    """Events this call will process: ``max_ev``, or ``t_end`` times the state's past rate
    (infinite when the state has no past)."""
    ttot = float(st.acc[K.A_TTOT])
    if ttot > 0.0 and t_end < np.inf:
        return min(float(max_ev), t_end * float(st.cnt[K.C_TOTAL]) / ttot)
    return float(max_ev) if t_end == np.inf else np.inf


def should_sort(st, max_ev: int, t_end: float, *, min_n: int = MD_RESORT_MIN_N,
                call_min: float = MD_RESORT_CALL_MIN) -> bool:
    """Whether a call is long enough (at least ``call_min`` events per disc expected) and the
    state large enough (at least ``min_n`` discs; 0 switches the spatial order off) for the
    spatial order to pay for its renumbering (about 1 us per disc and call)."""
    n = int(st.ipar[K.I_N])
    if min_n <= 0 or n < min_n:
        return False
    return _expected_events(st, max_ev, t_end) >= call_min * n


def run_in_spatial_order(st, ph, max_ev: int, t_end: float, *, every: float = MD_RESORT_EVENTS,
                         sort: bool = True) -> tuple[int, int]:
    """Run the event loop on ``st`` in chunks of ``every`` events per disc, the discs renumbered
    in spatial order before each chunk (``sort=False``: the same chunks without renumbering,
    the reference of the tests), the user's order restored at the end.

    Returns (events processed, renumberings).  ``ph``: the pair-histogram array of
    :func:`wetgran.md._kernels.run_kernel_ph`.
    """
    n = int(st.ipar[K.I_N])
    chunk = _chunk_events(n, every)
    uid = np.arange(n, dtype=np.int64)        # user id of the disc stored at each index
    uinv = np.arange(n, dtype=np.int64)       # storage index of each user id
    done = 0
    sorts = 0
    t_left = float(t_end)
    try:
        while done < max_ev:
            if sort:
                p = cell_order(st)
                permute(st, p)
                uid = uid[p]
                uinv[uid] = np.arange(n, dtype=np.int64)
                sorts += 1
            t0 = float(st.acc[K.A_TTOT])
            want = min(chunk, max_ev - done)
            nev = int(K.run_kernel_ph(*st.args(), want, t_left, ph, uinv))
            done += nev
            t_left -= float(st.acc[K.A_TTOT]) - t0
            if nev < want or t_left <= 0.0:
                break
    finally:
        if sort:
            permute(st, uinv)
    return done, sorts
