"""numba kernels of the analytic core (the physics stays in bridges.py; this is its backend).

``bond_integral_flat`` fuses the exponentially mapped Gauss-Legendre sum of
:func:`wetgran.bridges.bond_integral` into one loop without temporaries; it is ~5x faster
than the numpy expression on a 200 x 200 grid.  JIT options come from :mod:`wetgran._jit`.
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import jit


@jit
def bond_integral_flat(pg, m, kappa, s_crit, x, w, out):
    """out[i] = sum_k W_k h(s_k) for flat float64 arrays (see bridges.bond_integral)."""
    for i in range(pg.shape[0]):
        k = kappa[i]
        t_max = -math.expm1(-k * s_crit[i])
        p = pg[i]
        mi = m[i]
        acc = 0.0
        for j in range(x.shape[0]):
            s = -math.log1p(-t_max * x[j]) / k
            ps = p * s
            acc += w[j] * math.exp(-ps * s) * (1.0 + mi * ps * ps) * (1.0 + s)
        out[i] = acc * t_max / k
    return out


def bond_integral_nb(pg, m, kappa, s_crit, x, w):
    """Broadcasting wrapper around :func:`bond_integral_flat`."""
    pg, m, kappa, s_crit = np.broadcast_arrays(
        np.asarray(pg, dtype=float), np.asarray(m, dtype=float), np.asarray(kappa, dtype=float),
        np.asarray(s_crit, dtype=float))
    shape = pg.shape
    out = np.empty(pg.size)
    bond_integral_flat(np.ascontiguousarray(pg).ravel(), np.ascontiguousarray(m).ravel(),
                       np.ascontiguousarray(kappa).ravel(), np.ascontiguousarray(s_crit).ravel(),
                       np.ascontiguousarray(x), np.ascontiguousarray(w), out)
    return out.reshape(shape)
