"""Frozen bonds and the reciprocal two-fluid model (section "Frozen Degrees of Freedom").

Paper: ``Kfrozen`` (K_frozen = K erf(sqrt(E_cb/T))), ``BondDensityCondition`` /
``gammaFrozen`` / ``nfrozen`` / ``AlphaExponentBelDim`` (density of the frozen component)
and ``DualFluidCond1``/``DualFluidCond2`` (K_frozen + K_free = 6,
K_frozen/n_frozen + K_free/n_free = 6/n).  D = 2, units d = 1, E_cb = 1.
"""
from __future__ import annotations

import numpy as np
from scipy.special import erf

from .constants import D, PHI_J, VORONOI_NEIGHBOURS, number_density


def k_frozen(K, temperature):
    """Frozen bonds K erf(sqrt(E_cb/T)) [-] (Kfrozen; erf as printed in both conventions)."""
    return np.asarray(K) * erf(np.sqrt(1.0 / np.asarray(temperature, dtype=float)))


def _langevin_like(alpha):
    """1/alpha - 1/(e^alpha - 1), stable for all alpha > 0 (-> 1/2 - alpha/12 at 0)."""
    alpha = np.asarray(alpha, dtype=float)
    small = alpha < 1e-4
    a = np.where(small, 1.0, alpha)
    big = 1.0 / a - 1.0 / np.expm1(np.minimum(a, 700.0))
    return np.where(small, 0.5 - alpha / 12.0, big)


def n_frozen(phi, g_c, beta, s_crit):
    """Number density of the frozen component n_frozen [1/d^2] (nfrozen, AlphaExponentBelDim).

    n_J/n_frozen - 1 = U (1/alpha - 1/(e^alpha - 1)), U = (1+s_crit)^D - 1,
    alpha = U (phi g_c + beta/(D s_crit)), with beta the Boltzmann inverse temperature.
    """
    u = (1.0 + np.asarray(s_crit, dtype=float)) ** D - 1.0
    alpha = u * (np.asarray(phi) * g_c + np.asarray(beta) / (D * np.asarray(s_crit)))
    return number_density(PHI_J) / (1.0 + u * _langevin_like(alpha))


def n_free(n, K_frozen, n_frozen_):
    """Density of free degrees of freedom [1/d^2] from DualFluidCond1 and DualFluidCond2.

    n_free = (6 - K_frozen) / (6/n - K_frozen/n_frozen); may be non-positive or infinite
    outside the theory's domain (checked by the caller).
    """
    k = VORONOI_NEIGHBOURS
    with np.errstate(divide="ignore", invalid="ignore"):
        return (k - K_frozen) / (k / n - K_frozen / n_frozen_)
