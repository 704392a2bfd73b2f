"""Dry contact values of the hard-disc pair correlation, g_c(phi).

Paper: Table ``gTab`` (scaled-particle theory and heuristic forms for D = 1, 2, 3),
the pair-wall relation ``gpwgpp`` (P/(nT) = g_wall = 1 + 2^(D-1) phi g_c),
the dilute Henderson form ``DilutePP``, the dense free-volume form ``DensePP`` and
their logistic merge across phi_o = 0.71 (appendix AppendixExplicitPairCorrelation).

Erratum (theory notes 1): the merge as printed, g = m g_dilute + (1 - m) g_dense with
m = 1 / (1 + exp((phi_o - phi)/m0)), weights the *dense* branch at low density. Here the
intended orientation is used: g = (1 - m) g_dilute + m g_dense.
"""
from __future__ import annotations

import numpy as np
from scipy.special import expit

from .constants import A0, A2, M0, PHI_J, PHI_O
from .domain import check_phi


def pair_wall(phi, g_c, dim=2):
    """Particle-wall contact value g_wall = 1 + 2^(D-1) phi g_c [-] (gpwgpp)."""
    return 1.0 + 2.0 ** (dim - 1) * np.asarray(phi) * g_c


def g_spt(phi, dim=2):
    """Scaled-particle-theory contact value g_c(phi) [-] for D = 1, 2, 3 (Table gTab)."""
    phi = np.asarray(phi, dtype=float)
    if dim == 1:
        return 1.0 / (1.0 - phi)
    if dim == 2:
        return (1.0 - phi / 2.0) / (1.0 - phi) ** 2
    if dim == 3:
        return (1.0 - phi / 2.0 + phi**2 / 4.0) / (1.0 - phi) ** 3
    raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")


def g_wall_spt(phi, dim=2):
    """Scaled-particle-theory particle-wall value g_wall(phi) [-] (Table gTab)."""
    phi = np.asarray(phi, dtype=float)
    if dim == 1:
        return 1.0 / (1.0 - phi)
    if dim == 2:
        return 1.0 / (1.0 - phi) ** 2
    if dim == 3:
        return (1.0 + phi + phi**2) / (1.0 - phi) ** 3
    raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")


def g_heuristic(phi, dim=2):
    """Heuristic contact value [-]: exact (D=1), Henderson (D=2), Carnahan-Starling (D=3) (Table gTab)."""
    phi = np.asarray(phi, dtype=float)
    if dim == 1:
        return 1.0 / (1.0 - phi)
    if dim == 2:
        return (1.0 - 7.0 * phi / 16.0) / (1.0 - phi) ** 2 - (phi**3 / 128.0) / (1.0 - phi) ** 4
    if dim == 3:
        return (1.0 - phi / 2.0) / (1.0 - phi) ** 3
    raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")


def g_wall_heuristic(phi, dim=2):
    """Heuristic particle-wall value g_wall(phi) [-] (Table gTab)."""
    phi = np.asarray(phi, dtype=float)
    if dim == 1:
        return 1.0 / (1.0 - phi)
    if dim == 2:
        return (1.0 + phi**2 / 8.0) / (1.0 - phi) ** 2 - (phi**4 / 64.0) / (1.0 - phi) ** 4
    if dim == 3:
        return (1.0 + phi + phi**2 - phi**3) / (1.0 - phi) ** 3
    raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")


def g_dilute(phi):
    """Henderson-Luding contact value for 0 < phi < phi_o [-] (DilutePP)."""
    return g_heuristic(phi, dim=2)


def g_dense(phi):
    """Dense free-volume contact value for phi_o < phi < phi_J [-] (DensePP).

    g = (1/x + a0 + a2 x^2) phi_J / phi with x = phi_J - phi, a0 = -1.07, a2 = 5.89.
    Its leading term reproduces the free-volume result (FreeVolumeGC).
    """
    phi = np.asarray(phi, dtype=float)
    x = PHI_J - phi
    return (1.0 / x + A0 + A2 * x**2) * PHI_J / phi


def merge_weight(phi):
    """Logistic weight m(phi) = 1 / (1 + exp((phi_o - phi)/m0)) of the dense branch [-]."""
    return expit((np.asarray(phi, dtype=float) - PHI_O) / M0)


def contact_value(phi):
    """Merged dry contact value g_c(phi) [-], valid for 0 < phi < phi_J.

    Dilute (DilutePP) below phi_o, dense (DensePP) above, joined by the logistic merge
    with the corrected orientation (theory notes 1).  The contact *value* is merged
    (theory notes 2); near jamming the dilute branch (negative above phi ~ 0.903) enters
    with weight < 1e-7 against a dense branch ~ 1/(phi_J - phi), so g_c stays positive.
    """
    phi = check_phi(phi)
    m = merge_weight(phi)
    return (1.0 - m) * g_dilute(phi) + m * g_dense(phi)


def contact_value_derivative(phi):
    """Analytic d g_c / d phi [-] of the merged contact value (checked against finite differences)."""
    phi = check_phi(phi)
    x = PHI_J - phi
    m = merge_weight(phi)
    dm = m * (1.0 - m) / M0
    # Henderson: (1 - 7p/16)(1-p)^-2 - (p^3/128)(1-p)^-4
    d_dil = (-7.0 / 16.0) / (1.0 - phi) ** 2 + 2.0 * (1.0 - 7.0 * phi / 16.0) / (1.0 - phi) ** 3 \
        - (3.0 * phi**2 / 128.0) / (1.0 - phi) ** 4 - 4.0 * (phi**3 / 128.0) / (1.0 - phi) ** 5
    # dense: f(x) phi_J/phi with f = 1/x + a0 + a2 x^2, dx/dphi = -1
    f = 1.0 / x + A0 + A2 * x**2
    df = -(-1.0 / x**2 + 2.0 * A2 * x)
    d_den = df * PHI_J / phi - f * PHI_J / phi**2
    return (1.0 - m) * d_dil + m * d_den + dm * (g_dense(phi) - g_dilute(phi))


def pressure_factor_dry_derivative(phi):
    """d/dphi of phi (1 + 2 phi g_c) [-]: the slope of the dry isotherm P_dry pi/(4 T)."""
    phi = check_phi(phi)
    return 1.0 + 4.0 * phi * contact_value(phi) + 2.0 * phi**2 * contact_value_derivative(phi)


def pressure_factor_dry(phi):
    """Compressibility factor of dry hard discs P/(nT) = 1 + 2 phi g_c [-] (gpwgpp, D = 2)."""
    return pair_wall(phi, contact_value(phi), dim=2)
