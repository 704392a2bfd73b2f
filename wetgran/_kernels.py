"""numba kernels of the analytic core (the physics stays in bridges.py; this is its backend).

``bond_integral_flat`` fuses the hybrid Gauss-Legendre / Gauss-Laguerre rule of
:mod:`wetgran.quadrature` for the bridge integrals into one loop without temporaries
(~5x faster than the numpy expression on a 200 x 200 grid).  JIT options: :mod:`wetgran._jit`.
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import jit


@jit
def _h(s, p, m):
    ps = p * s
    return math.exp(-ps * s) * (1.0 + m * ps * ps) * (1.0 + s)


@jit
def bond_integral_flat(pg, m, kappa, s_crit, xl, wl, xg, wg, switch, out):
    """out[i] = int_0^s_crit[i] exp(-kappa s) h(s) ds, h = exp(-pg s^2)(1 + m (pg s)^2)(1 + s)."""
    n = xl.shape[0]
    for i in range(pg.shape[0]):
        k = kappa[i]
        a = s_crit[i]
        p = pg[i]
        mi = m[i]
        acc = 0.0
        if k * a <= switch * n:
            for j in range(n):
                s = a * xl[j]
                acc += wl[j] * math.exp(-k * s) * _h(s, p, mi)
            out[i] = a * acc
        else:
            tail = math.exp(-k * a)
            for j in range(n):
                u = xg[j] / k
                acc += wg[j] * (_h(u, p, mi) - tail * _h(a + u, p, mi))
            out[i] = acc / k
    return out


def bond_integral_nb(pg, m, kappa, s_crit, order, switch):
    """Broadcasting wrapper around :func:`bond_integral_flat`."""
    from .quadrature import gauss_laguerre, gauss_legendre01

    pg, m, kappa, s_crit = np.broadcast_arrays(
        np.asarray(pg, dtype=float), np.asarray(m, dtype=float), np.asarray(kappa, dtype=float),
        np.asarray(s_crit, dtype=float))
    shape = pg.shape
    out = np.empty(pg.size)
    xl, wl = gauss_legendre01(order)
    xg, wg = gauss_laguerre(order)
    bond_integral_flat(np.ascontiguousarray(pg).ravel(), np.ascontiguousarray(m).ravel(),
                       np.ascontiguousarray(kappa).ravel(), np.ascontiguousarray(s_crit).ravel(),
                       xl, wl, xg, wg, float(switch), out)
    return out.reshape(shape)
