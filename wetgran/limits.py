"""Validity limits of the leading-order theory."""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .constants import PHI_J
from .domain import check_s_crit
from .constants import VORONOI_NEIGHBOURS as K_SITES_MAX
from .tolerances import KSITES_DENOMINATOR_MIN


def phi_pole(s_crit):
    """Packing fraction [-] where K_sites(phi, s_crit) diverges (theory notes 8).

    There the denominator 1 - gamma_u gamma_vol/(1 + gamma_pass) of ExactContactLimit
    vanishes (phi g_c ~ s_crit/2): the leading order in s_crit breaks down.
    """
    from .bridges import ksites_denominator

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
    from .bridges import geometry

    s = np.atleast_1d(check_s_crit(s_crit)).astype(float)
    out = np.empty_like(s)
    for i, si in enumerate(s):
        lo = phi_pole(si) * (1.0 + 1e-9) + 1e-15
        f = lambda p: float(geometry(p, si, check=False).K_sites) - K_SITES_MAX
        out[i] = brentq(f, lo, 0.5, xtol=1e-14)
    return out.reshape(np.shape(s_crit)) if np.ndim(s_crit) else float(out[0])


def phi_valid_range(s_crit, margin=1e-6):
    """(phi_lo, phi_hi) [-]: the open density interval where the theory applies."""
    return phi_min(s_crit) + margin, PHI_J - margin
