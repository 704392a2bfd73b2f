"""The event loop's prefetch of the next event's data (wetgran.md._kernels.prefetch) is a hint
to the CPU: it must never change a result.

Reference: the identity (a sum computed with and without prefetching is the same number,
the array untouched).  The event loop with the prefetch in a state larger than a core's cache
is checked against the dry NVE invariants in tests/test_md_nve.py (its N = 20,000 case)."""
from __future__ import annotations

import numba
import numpy as np
import pytest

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

