"""Quadrature for the bridge integrals over 0 <= s <= s_crit.

The integrands have the form exp(-kappa s) h(s) with a smooth, slowly varying h and a
decay rate kappa = 2 phi g_c + E_cb/(T s_crit) that grows without bound as T -> 0.
Plain Gauss-Legendre on [0, s_crit] then needs O(1/T) nodes.  With the exponential map
t = 1 - exp(-kappa s) (dt = kappa exp(-kappa s) ds) the integral becomes

    int_0^s_crit exp(-kappa s) h(s) ds = (1/kappa) int_0^{t_max} h(s(t)) dt,
    t_max = -expm1(-kappa s_crit),  s(t) = -log1p(-t) / kappa,

whose integrand is smooth uniformly in T, so a fixed low order suffices (see the chart in
docs/performance.md).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def gauss_legendre01(order: int):
    """Gauss-Legendre nodes and weights on [0, 1] (read-only arrays)."""
    if order < 1:
        raise ValueError(f"quadrature order must be >= 1, got {order}")
    x, w = np.polynomial.legendre.leggauss(order)
    x = 0.5 * (x + 1.0)
    w = 0.5 * w
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def exp_mapped_nodes(kappa, s_max, order):
    """Nodes s_k [d] and weights w_k for int_0^s_max exp(-kappa s) h(s) ds ~ sum w_k h(s_k).

    ``kappa`` [1/d] (> 0) and ``s_max`` broadcast; the node axis is appended last.
    """
    kappa = np.asarray(kappa, dtype=float)[..., None]
    s_max = np.asarray(s_max, dtype=float)[..., None]
    x, w = gauss_legendre01(order)
    t_max = -np.expm1(-kappa * s_max)
    t = t_max * x
    s = -np.log1p(-t) / kappa
    return s, (t_max / kappa) * w
