"""Appendix extension: self-consistent bridge coordination K (AppendixSelfConsistentK).

The source term E3 is replaced by E3Altered,
    phi (g_unc + g_unr/gamma_u) = (1 - K/K_sites) phi_free g_c(phi_free),
with phi_free = pi n_free / 4 and n_free(K) from Kfrozen, DualFluidCond1/2.  The hysteretic
system is still linear for given K, so K solves the scalar fixed point (SelfConsistentK)
    K = F(K) = K_sites (Y/X) (1 - K/K_sites) r(K),  r = phi_free g_c(phi_free) / (phi g_c(phi)),
solved here by a vectorised safeguarded secant iteration (see solve_self_consistent).  g_c^wet scales with the same source:
g_c^wet(SC) = r(K) (1 - K/K_sites)/(1 - K0/K_sites) g_c^wet(E3), K0 the E3 solution.
"""
from __future__ import annotations

import math

import numpy as np

from .constants import PHI_J
from .contact import contact_value
from .frozen import k_frozen, n_free
from .tolerances import SELF_CONSISTENT_MAXITER, SELF_CONSISTENT_RTOL


def _phi_free_gc(nf):
    phi_f = np.clip(nf * math.pi / 4.0, 1e-300, PHI_J * (1 - 1e-12))
    return phi_f * contact_value(phi_f)


def solve_self_consistent(geom, bridges, temperature, n, nfz):
    # ``temperature`` is the one entering erf (Kfrozen) under the chosen reading
    """Return (K, g_c_wet, K_frozen, n_free) of the self-consistent extension (arrays).

    Written for the unbound fraction p = 1 - K/K_sites, the fixed point reads
    p = 1/(1 + r(p) Y/X) (TightBindingRatio with the altered source).  Since 0 < r <= 1
    the root lies in [p0, 1] with p0 = 1/(1 + Y/X) the E3 solution, and p - 1/(1 + r Y/X)
    is increasing, so the root is unique.  A safeguarded secant iteration on log p keeps relative accuracy
    when p is tiny (T -> 0, where 1 - K/K_sites ~ exp(-E_cb/T)).
    """
    ks = geom.K_sites
    log_xy = np.log(np.maximum(bridges.x_over_y, 1e-300))
    log_p0 = -np.logaddexp(0.0, -log_xy)  # log(1/(1 + Y/X))
    pg = geom.phi * geom.g_c

    def ratio(log_p):
        kf = k_frozen(-np.expm1(log_p) * ks, temperature)
        nf = n_free(n, kf, nfz)
        ok = np.isfinite(nf) & (nf > 0)
        return np.where(ok, _phi_free_gc(np.where(ok, nf, 1.0)) / pg, 1e-300)

    def residual(log_p):
        r = ratio(log_p)
        # log p - log(1/(1 + r Y/X)) = log p + log(1 + exp(log r - log X/Y))
        return log_p + np.logaddexp(0.0, np.log(r) - log_xy)

    # vectorised safeguarded secant on log p: the bracket [a, b] = [log p0, 0] is kept by sign,
    # secant steps from the last two iterates are accepted inside it, bisection otherwise
    a = log_p0.copy()
    b = np.zeros_like(a)
    x0, f0 = a, residual(a)
    x = np.minimum(-np.logaddexp(0.0, np.log(ratio(a)) - log_xy), 0.0)  # one fixed-point step
    x = np.where(x > a, x, 0.5 * a)
    for it in range(SELF_CONSISTENT_MAXITER):
        fx = residual(x)
        pos = fx > 0
        b = np.where(pos, np.minimum(b, x), b)
        a = np.where(pos, a, np.maximum(a, x))
        with np.errstate(divide="ignore", invalid="ignore"):
            sec = x - fx * (x - x0) / (fx - f0)
        ok = np.isfinite(sec) & (sec > a) & (sec < b)
        x_new = np.where(ok, sec, 0.5 * (a + b))
        x_new = np.where(fx == 0, x, x_new)
        x0, f0 = x, fx
        done = np.abs(x_new - x) <= SELF_CONSISTENT_RTOL * (1.0 + np.abs(x))
        x = x_new
        if np.all(done):
            break
    log_p = x
    r = ratio(log_p)
    K = -np.expm1(log_p) * ks
    g_wet = _scale_contact(geom, bridges, r * np.exp(log_p - log_p0))
    kf = k_frozen(K, temperature)
    return K, g_wet, kf, n_free(n, kf, nfz)


def _scale_contact(geom, bridges, scale):
    """g_c^wet = g^u_c + g^b_c with all coefficients scaled by the altered source.

    For the E3 source, g^wet = (1 + 1/(gamma_b gamma_vol)) g_unc and g_unc is linear in the
    source; the altered source multiplies g_unc (hence g^wet) by ``scale``.
    """
    return bridges.g_c_wet * scale
