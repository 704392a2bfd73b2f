"""Athermal geometry of the capillary-bridge theory at (phi, s_crit), D = 2, d = 1.

The ingredients of the hysteretic system that do not depend on temperature: gamma_vol,
gamma_pass, the bond integrals I^u / I^b, the ExactContactLimit denominator and K_sites
(:func:`raw_geometry`, no domain check).  The bottom layer of the bridge theory:
:mod:`wetgran.limits` (the density domain) is computed from it, and
:mod:`wetgran.bridges` (the full system, whose :func:`~wetgran.bridges.geometry` checks the
domain) builds on both.  Errata as in :mod:`wetgran.bridges` (note 5: the ExactContactLimit
integrand is gamma_u(s) gamma_vol(s)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contact import contact_value, merge_weight
from .domain import check_phi, check_s_crit
from ._kernels import bond_integral_nb
from .quadrature import SWITCH, truncated_laplace
from .tolerances import QUAD_ORDER


def gamma_vol(s):
    """Shell-size ratio (1 + s/d)^(D-1) [-] (after frupt)."""
    return 1.0 + np.asarray(s, dtype=float)


def gamma_pass(s_crit):
    """Fraction of spectator pairs 1/(1 + d/s_crit) [-] (after E6)."""
    s_crit = np.asarray(s_crit, dtype=float)
    return s_crit / (1.0 + s_crit)


@dataclass(frozen=True)
class BridgeGeometry:
    """Athermal ingredients at (phi, s_crit): arrays broadcast together.

    Attributes: phi [-], s_crit [d], g_c [-] (merged dry contact value), merge [-],
    log_gamma_u [-] (log gamma_u(s_crit)), gamma_vol [-], gamma_pass [-],
    I_u [d] (int_0^s_crit gamma_u gamma_vol ds), denominator [-] of ExactContactLimit,
    K_sites [-].
    """

    phi: np.ndarray
    s_crit: np.ndarray
    g_c: np.ndarray
    merge: np.ndarray
    log_gamma_u: np.ndarray
    gamma_vol: np.ndarray
    gamma_pass: np.ndarray
    I_u: np.ndarray
    denominator: np.ndarray
    K_sites: np.ndarray
    order: int


def _h(s, pg, m):
    """Smooth (entire) factor of the bridge integrands: exp(-phi g s^2)(1 + m (phi g s)^2)(1 + s)."""
    return np.exp(-pg * s * s) * (1.0 + m * (pg * s) ** 2) * (1.0 + s)


def bond_integral(phi_g, merge, kappa, s_crit, order=QUAD_ORDER, backend="numba"):
    """int_0^s_crit exp(-kappa s) exp(-phi g s^2)(1 + m (phi g s)^2)(1 + s) ds [d].

    With kappa = 2 phi g_c this is I^u; with kappa = 2 phi g_c + beta/s_crit it is I^b
    (= I(T) of LowTempExpansion).  Hybrid Gauss-Legendre/Laguerre rule (quadrature.py);
    ``backend`` 'numba' (fused kernel, _kernels.py) or 'numpy' (reference expression).
    """
    if backend == "numpy":
        pg = np.asarray(phi_g, dtype=float)[..., None]
        m = np.asarray(merge, dtype=float)[..., None]
        return truncated_laplace(lambda s: _h(s, pg, m), kappa, s_crit, order)
    return bond_integral_nb(phi_g, merge, kappa, s_crit, order, SWITCH)


def ksites_denominator(phi, s_crit, g_c=None):
    """1 - gamma_u(s_crit) gamma_vol(s_crit)/(1 + gamma_pass) [-] (ExactContactLimit)."""
    phi = np.asarray(phi, dtype=float)
    s_crit = np.asarray(s_crit, dtype=float)
    g_c = contact_value(phi) if g_c is None else g_c
    pg = phi * g_c
    log_gu = -pg * s_crit * (2.0 + s_crit) + np.log1p(merge_weight(phi) * (pg * s_crit) ** 2)
    # gamma_vol/(1+gamma_pass) = (1+s)^2/(1+2s)
    log_ratio = 2.0 * np.log1p(s_crit) - np.log1p(2.0 * s_crit)
    return -np.expm1(log_gu + log_ratio)



def raw_geometry(phi, s_crit, order=QUAD_ORDER) -> BridgeGeometry:
    """The athermal :class:`BridgeGeometry` without the domain check (K_sites may be inf/> 6).

    phi [-] and s_crit [d] are only checked for their basic ranges (check_phi, check_s_crit).
    """
    phi = check_phi(phi)
    s_crit = check_s_crit(s_crit)
    phi, s_crit = np.broadcast_arrays(phi, s_crit)
    g_c = contact_value(phi)
    m = merge_weight(phi)
    pg = phi * g_c
    log_gu = -pg * s_crit * (2.0 + s_crit) + np.log1p(m * (pg * s_crit) ** 2)
    gv = gamma_vol(s_crit)
    gp = gamma_pass(s_crit)
    I_u = bond_integral(pg, m, 2.0 * pg, s_crit, order)
    den = ksites_denominator(phi, s_crit, g_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        k_sites = 8.0 * pg * I_u / den
    return BridgeGeometry(phi, s_crit, g_c, m, log_gu, gv, gp, I_u, den, k_sites, order)
