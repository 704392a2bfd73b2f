"""Validity limits of the leading-order theory."""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .constants import PHI_J
from .domain import check_s_crit
from .tolerances import KSITES_DENOMINATOR_MIN


def phi_min(s_crit):
    """Lowest packing fraction [-] where K_sites(phi, s_crit) is finite (theory notes 8).

    Below it the denominator 1 - gamma_u gamma_vol/(1 + gamma_pass) of ExactContactLimit
    is <= 0 (phi g_c ~ s_crit/2): the leading order in s_crit breaks down.
    """
    from .bridges import ksites_denominator

    s = np.atleast_1d(check_s_crit(s_crit)).astype(float)
    out = np.empty_like(s)
    for i, si in enumerate(s):
        f = lambda p: float(ksites_denominator(p, si)) - 2.0 * KSITES_DENOMINATOR_MIN
        out[i] = brentq(f, 1e-9, 0.5, xtol=1e-14)
    return out.reshape(np.shape(s_crit)) if np.ndim(s_crit) else float(out[0])


def phi_valid_range(s_crit, margin=1e-6):
    """(phi_lo, phi_hi) [-]: the open density interval where the theory applies."""
    return phi_min(s_crit) + margin, PHI_J - margin
