"""Near-contact structure of the dry pair correlation g(s), s = surface separation [d].

Paper: A-neighbours ``ShortRangeCorr`` (free-volume form), B-neighbours
``ShortRangeCorrB`` (appendix AppendixgB2D), the dilute form ``ShortRangeCorrDepl``
(Z = 2), the decay factors ``ShortRangeGammaDilute`` and ``ShortRangeGammaDense`` and the
isostatic integral ``IsostaticResult`` (K_A = 2D).

gamma_u is built from the *merged* contact value (theory notes 2); the B-neighbour factor
of the dense branch enters with the merge weight m(phi):
gamma_u = exp(-phi g_c [(1+s)^2 - 1]) [1 + m(phi) (phi g_c s)^2], which equals
(1 - m) gamma_dilute + m gamma_dense.  Validity: leading order in s/d, s <~ 0.2 d.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate

from .constants import PHI_MAX
from .contact import contact_value, merge_weight
from .domain import check_phi, check_separation


def gamma_u_dilute(s, phi, g_c=None):
    """Dilute near-contact decay exp(-phi g_c [(1+s)^2 - 1]) [-] (ShortRangeGammaDilute)."""
    s = check_separation(s)
    g_c = contact_value(phi) if g_c is None else g_c
    return np.exp(-np.asarray(phi) * g_c * (s * (2.0 + s)))


def gamma_u_dense(s, phi, g_c=None):
    """Dense near-contact decay gamma_dilute [1 + (phi g_c s)^2] [-] (ShortRangeGammaDense)."""
    s = check_separation(s)
    g_c = contact_value(phi) if g_c is None else g_c
    return gamma_u_dilute(s, phi, g_c) * (1.0 + (np.asarray(phi) * g_c * s) ** 2)


def gamma_u(s, phi, g_c=None):
    """Merged near-contact decay of unbridged pairs gamma_u(s) = g(s)/g_c [-] (see module doc)."""
    s = check_separation(s)
    phi = check_phi(phi)
    g_c = contact_value(phi) if g_c is None else g_c
    m = merge_weight(phi)
    return np.exp(-phi * g_c * (s * (2.0 + s))) * (1.0 + m * (phi * g_c * s) ** 2)


def g_A(s, phi, dim=2, g_c=None):
    """A-neighbour contribution g_A(s) = g_c exp(-(2^(D-1)/D) phi g_c [(1+s)^D - 1]) [-] (ShortRangeCorr)."""
    s = check_separation(s)
    phi = check_phi(phi)
    g_c = contact_value(phi) if g_c is None else g_c
    return g_c * np.exp(-(2.0 ** (dim - 1) / dim) * phi * g_c * ((1.0 + s) ** dim - 1.0))


def g_B(s, phi):
    """B-neighbour contribution, leading order in s [-] (ShortRangeCorrB), D = 2.

    g_B = s^2 exp(-[(1+s)^2 - 1]/c_B) / (phi c_B^3), c_B = phi_max/phi - 1; it is
    normalised to two B-neighbours, 8 phi int g_B (1+s) ds = 2 (to leading order).
    """
    s = check_separation(s)
    phi = check_phi(phi)
    c_b = PHI_MAX / phi - 1.0
    return s**2 * np.exp(-(s * (2.0 + s)) / c_b) / (phi * c_b**3)


def g_near_contact(s, phi):
    """Near-contact pair correlation g_c gamma_u(s) as used by the theory [-]."""
    phi = check_phi(phi)
    g_c = contact_value(phi)
    return g_c * gamma_u(s, phi, g_c)


def coordination_number(phi, g_of_s, s_max=np.inf, dim=2):
    """Neighbour count n int_0^s_max g(s) dvol [-] with dvol = sigma_D (1+s)^(D-1) ds (d = 1).

    The prefactor n sigma_D = 2^D D phi (DefPairCorr, IsostaticResult; theory notes 3: the
    2D shell element is 2 pi (1+s) ds).  Computed by adaptive quadrature.
    """
    pref = 2.0**dim * dim * float(phi)
    val, _ = integrate.quad(lambda s: g_of_s(s) * (1.0 + s) ** (dim - 1), 0.0, s_max, limit=200, epsabs=0, epsrel=1e-12)
    return pref * val


def isostatic_coordination(phi, dim=2, g_c=None):
    """K_A = n int g_A dvol, computed numerically [-] (IsostaticResult: exactly 2D)."""
    phi = float(check_phi(phi)) if dim == 2 else float(phi)
    if g_c is None:
        g_c = float(contact_value(phi)) if dim == 2 else 1.0 / (1.0 - phi)
    a = (2.0 ** (dim - 1) / dim) * phi * g_c
    return coordination_number(phi, lambda s: g_c * math.exp(-a * ((1.0 + s) ** dim - 1.0)), dim=dim)
