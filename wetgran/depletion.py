"""Depletion analysis of the near-contact slope in the dilute regime (section SecDeplForce).

Z = -g'_c/(phi g_c^2) (DefinitionZ).  Asakura-Oosawa: Z_AO = 4 sqrt(3)/pi
(OACrossSection); correlated three-particle events: front side Z_1 = 8/pi, broad side
Z_2(s) (chpEqStZ2) and double collisions Z_3(s); Z_corr = Z_1 + Z_2 + Z_3 ~ 2.127.
The simulation value used by the theory is Z = 2 (Z=2).

Geometry (P at the origin, partner P' at distance gamma_vol = 1 + s on the -x axis,
all diameters 1, angle phi on P measured from +x): a third disc touching P at angle phi is
clear of P' for cos(phi) >= -gamma_vol/2, so phi_max(s) = arccos(-gamma_vol/2)
(= 2 pi/3 at s = 0).  The shadow condition
(1 + gamma_vol cos phi) sin(theta_max) = 1 - gamma_vol cos(theta_max) sin(phi)
reads R sin(theta_max + delta) = 1 with R = |(1 + g cos phi, g sin phi)|, delta its angle,
so theta_max = pi - arcsin(1/R) - delta (the branch that gives the paper's explicit s = 0
form 2 cos theta_max = tan(phi/2) - sqrt(1 + 2 cos phi)).

Errata (theory notes 6): for Z_3 the collision points are related by
cos(phi' - phi) = 1 + gamma_vol cos(phi') (prime on the right), and Z_3 carries a
minus sign; with that Z_3(0) = -0.091593.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate


def v_depletion(s, phi_g):
    """Asakura-Oosawa depletion potential V_depl/T [-] for 0 <= s <= d (DeplExponentVoll).

    V/T = (2/pi) phi g_c (4 arctan(gamma_vol/W) + gamma_vol W - C), W = sqrt((1-s)(3+s)),
    C = 2 pi/3 + sqrt(3); ``phi_g`` = phi g_c.
    """
    s = np.asarray(s, dtype=float)
    if np.any((s < 0) | (s > 1)):
        raise ValueError("s must be in [0, 1] (units of d) for the depletion potential")
    g = 1.0 + s
    w = np.sqrt((1.0 - s) * (3.0 + s))
    c = 2.0 * math.pi / 3.0 + math.sqrt(3.0)
    return 2.0 / math.pi * phi_g * (4.0 * np.arctan2(g, w) + g * w - c)


def z_ao(s=0.0):
    """Asakura-Oosawa slope Z_AO(s) = (V_depl/T)'/(phi g_c) = (4/pi) sqrt((1-s)(3+s)) [-].

    (d/ds of DeplExponentVoll is (4/pi) phi g_c W(s) exactly); Z_AO(0) = 4 sqrt(3)/pi.
    """
    s = np.asarray(s, dtype=float)
    val = 4.0 / math.pi * np.sqrt((1.0 - s) * (3.0 + s))
    return float(val) if val.ndim == 0 else val


def z_1():
    """Front-side contribution Z_1 = 8/pi [-] (F_1 = 2 T n g_c d)."""
    return 8.0 / math.pi


def phi_max(s=0.0):
    """Largest angle on P reachable by a third disc, arccos(-(1+s)/2) [rad]."""
    return math.acos(-(1.0 + s) / 2.0)


def theta_max(phi, s=0.0):
    """Largest incidence angle not shadowed by the partner [rad] (relation before chpEqStF2)."""
    g = 1.0 + s
    a = 1.0 + g * np.cos(phi)
    b = g * np.sin(phi)
    r = np.hypot(a, b)
    return math.pi - np.arcsin(np.minimum(1.0, 1.0 / r)) - np.arctan2(b, a)


def theta_max_explicit_s0(phi):
    """The paper's explicit s = 0 form: 2 cos theta_max = tan(phi/2) - sqrt(1 + 2 cos phi)."""
    c = 0.5 * (np.tan(phi / 2.0) - np.sqrt(np.maximum(0.0, 1.0 + 2.0 * np.cos(phi))))
    return np.arccos(np.clip(c, -1.0, 1.0))


def z_2(s=0.0):
    """Broad-side contribution Z_2(s) [-] (chpEqStZ2); Z_2(0) = -0.32813(9)."""
    def f(phi):
        t = theta_max(phi, s)
        return math.cos(phi) * (0.5 + t / math.pi + math.sin(2.0 * t) / (2.0 * math.pi))

    val, _ = integrate.quad(f, math.pi / 2.0, phi_max(s), epsabs=1e-14, epsrel=1e-13, limit=200)
    return 8.0 / math.pi * val


def z_3(s=0.0):
    """Double-collision contribution Z_3(s) [-]; Z_3(0) = -0.091593(7) (with theory notes 6).

    Z_3 = -(8/pi^2) int_{pi/2}^{phi_max} cos(phi(phi')) cos(theta(phi')) sin^2(theta_max(phi')) dphi'
    with sin(theta) = 1 + gamma_vol cos(phi') and cos(phi' - phi) = 1 + gamma_vol cos(phi').
    """
    g = 1.0 + s

    def f(pp):
        c = 1.0 + g * math.cos(pp)
        c = min(1.0, max(-1.0, c))
        ph = pp - math.acos(c)
        cos_theta = math.sqrt(max(0.0, 1.0 - c * c))
        return math.cos(ph) * cos_theta * math.sin(theta_max(pp, s)) ** 2

    val, _ = integrate.quad(f, math.pi / 2.0, phi_max(s), epsabs=1e-14, epsrel=1e-13, limit=200)
    return -8.0 / math.pi**2 * val


def z_corr(s=0.0):
    """Z_corr = Z_1 + Z_2(s) + Z_3(s) [-] (line B of Fig. chpEqStTestDepl), ~2.127 at s = 0."""
    return z_1() + z_2(s) + z_3(s)
