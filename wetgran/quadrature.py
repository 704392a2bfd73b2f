"""Quadrature for the bridge integrals over 0 <= s <= s_crit.

The integrands have the form exp(-kappa s) h(s) with a smooth, slowly varying (entire)
h(s) = exp(-phi g s^2)(1 + m (phi g s)^2)(1 + s) and a decay rate
kappa = 2 phi g_c + beta E_cb/s_crit that grows without bound as T -> 0.
Plain Gauss-Legendre on [0, s_crit] then needs O(kappa s_crit) nodes.  The rule used here
is a hybrid with one knob, the order n:

* kappa s_crit <= 0.75 n: n-point Gauss-Legendre on [0, s_crit] (integrand entire and
  only mildly varying);
* kappa s_crit  > 0.75 n: the truncated Laplace transform is written as the difference of
  two complete ones, int_0^a e^{-kappa s} h(s) ds = int_0^inf e^{-kappa u} [h(u) - e^{-kappa a} h(a + u)] du,
  each evaluated by n-point Gauss-Laguerre with nodes x_k/kappa.  It is exact in the
  T -> 0 limit (I(T) -> T s_crit, LowTempExpansion) and never underflows.

The switch point 0.75 n and the default n come from the error-against-cost chart in
docs/performance.md (benchmarks/bench_eos.py).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Switch from Gauss-Legendre to the Laguerre difference form at kappa s_crit = SWITCH * n.
SWITCH = 0.75


def _readonly(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays


@lru_cache(maxsize=64)
def gauss_legendre01(order: int):
    """Gauss-Legendre nodes and weights on [0, 1] (read-only arrays)."""
    if order < 1:
        raise ValueError(f"quadrature order must be >= 1, got {order}")
    x, w = np.polynomial.legendre.leggauss(order)
    return _readonly(0.5 * (x + 1.0), 0.5 * w)


@lru_cache(maxsize=64)
def gauss_laguerre(order: int):
    """Gauss-Laguerre nodes and weights for int_0^inf e^{-x} f(x) dx (read-only arrays)."""
    if order < 1:
        raise ValueError(f"quadrature order must be >= 1, got {order}")
    x, w = np.polynomial.laguerre.laggauss(order)
    return _readonly(x, w)


def truncated_laplace(h, kappa, a, order):
    """int_0^a exp(-kappa s) h(s) ds with the hybrid rule (numpy reference implementation).

    ``h`` is a vectorised callable of s (node axis last); kappa [1/d] > 0 and a [d] broadcast.
    """
    kappa = np.asarray(kappa, dtype=float)[..., None]
    a = np.asarray(a, dtype=float)[..., None]
    xl, wl = gauss_legendre01(order)
    s = a * xl
    legendre = np.sum(a * wl * np.exp(-kappa * s) * h(s), axis=-1)
    xg, wg = gauss_laguerre(order)
    u = xg / kappa
    laguerre = np.sum(wg * (h(u) - np.exp(-kappa * a) * h(a + u)), axis=-1) / kappa[..., 0]
    return np.where((kappa * a)[..., 0] <= SWITCH * order, legendre, laguerre)
