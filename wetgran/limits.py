"""Validity limits of the leading-order theory: the density domain at each s_crit.

Built on the athermal bridge geometry (:mod:`wetgran.bridge_geometry`), without its
domain check; :mod:`wetgran.bridges` imports this module for the check's message.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .bridge_geometry import ksites_denominator, raw_geometry
from .constants import PHI_J
from .constants import VORONOI_NEIGHBOURS as K_SITES_MAX
from .domain import check_s_crit
from .tolerances import KSITES_DENOMINATOR_MIN


def phi_pole(s_crit):
    """Packing fraction [-] where K_sites(phi, s_crit) diverges (theory notes 8).

    There the denominator 1 - gamma_u gamma_vol/(1 + gamma_pass) of ExactContactLimit
    vanishes (phi g_c ~ s_crit/2): the leading order in s_crit breaks down.
    """
    s = np.atleast_1d(check_s_crit(s_crit)).astype(float)
    out = np.empty_like(s)
    for i, si in enumerate(s):
        f = lambda p: float(ksites_denominator(p, si)) - 2.0 * KSITES_DENOMINATOR_MIN
        out[i] = brentq(f, 1e-12, 0.5, xtol=1e-15)
    return out.reshape(np.shape(s_crit)) if np.ndim(s_crit) else float(out[0])


def phi_min(s_crit):
    """Lowest packing fraction [-] of the theory's domain at this s_crit.

    Below it K_sites(phi, s_crit) exceeds the 6 Voronoi neighbours of a disc, so the
    two-fluid model (DualFluidCond1: K_frozen + K_free = 6) has K_free < 0 at low T; closer
    still to :func:`phi_pole` K_sites diverges.  (Above phi = 0.5, K_sites < 6 for every
    s_crit in the capillary regime; its jamming limit is 5.891.)
    """
    s = np.atleast_1d(check_s_crit(s_crit)).astype(float)
    out = np.array([_phi_min_scalar(float(si)) for si in s])
    return out.reshape(np.shape(s_crit)) if np.ndim(s_crit) else float(out[0])


@lru_cache(maxsize=4096)
def _phi_min_scalar(s):
    lo = phi_pole(s) * (1.0 + 1e-9) + 1e-15
    f = lambda p: float(raw_geometry(p, s).K_sites) - K_SITES_MAX
    return brentq(f, lo, 0.5, xtol=1e-14)


@lru_cache(maxsize=4096)
def _phi_max_scalar(s):
    x = np.geomspace(0.06, 2e-9, 400)
    k = raw_geometry(PHI_J - x, np.full_like(x, s)).K_sites
    over = np.nonzero(k >= K_SITES_MAX)[0]
    if over.size == 0:
        return PHI_J
    j = over[0]  # first (lowest phi) crossing
    f = lambda xx: float(raw_geometry(PHI_J - xx, s).K_sites) - K_SITES_MAX
    return PHI_J - brentq(f, x[j], x[j - 1], xtol=1e-16, rtol=1e-14)


def phi_max(s_crit):
    """Highest packing fraction [-] of the theory's domain at this s_crit.

    For s_crit < ~0.012 the leading-order K_sites overshoots the 6 Voronoi neighbours by up
    to 0.3 % in a narrow band just below jamming (max 6.018 at phi_J - 3.5 s_crit); the
    domain ends where K_sites first reaches 6.  Elsewhere it is phi_J.
    """
    s = np.atleast_1d(check_s_crit(s_crit)).astype(float)
    out = np.array([_phi_max_scalar(float(si)) for si in s])
    return out.reshape(np.shape(s_crit)) if np.ndim(s_crit) else float(out[0])


def phi_valid_range(s_crit, margin=1e-9):
    """(phi_lo, phi_hi) [-]: the open density interval where the theory applies at s_crit [d]."""
    return phi_min(s_crit) + margin, phi_max(s_crit) - margin
