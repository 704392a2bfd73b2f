"""The hysteretic capillary-bridge system (section "The Pair Correlation under the
Hysteretic Interaction"), D = 2, units d = 1, E_cb = 1.

Paper equations: the 6x6 system ``HystereticSystem`` (rows E2, E4, E5, E10, E6, E3),
``BondStretch`` (gamma_b = gamma_u exp(-beta E_cb s/s_crit)), ``BridgeCoordination``,
the forceless limit ``KZwischenFormel``/``Elimgbc``/``ExactContactLimit`` (K_sites),
``TightBindingRatio`` (K/K_sites = 1/(1 + X/Y)), ``LowTempExpansion`` and ``ExpliciteCC``
(g_c^wet).  gamma functions in the matrix are evaluated at s = s_crit; gamma_vol(s) = 1 + s,
gamma_pass = s_crit/(1 + s_crit).

Errata applied (theory notes): the determinant is 2 gamma_b gamma_vol (2 + gamma_pass),
twice the printed value (note 4); in ExactContactLimit the integrand is gamma_u(s)
gamma_vol(s), not evaluated at s_crit (note 5).

``beta`` is the inverse temperature that enters Boltzmann factors: 1/T for the
``literal`` convention, D/T for ``per-dof`` (theory notes 7; see :func:`boltzmann_beta`).
Validity: leading order in s_crit/d; K_sites is finite only where the denominator
1 - gamma_u gamma_vol/(1 + gamma_pass) > 0, i.e. roughly phi g_c > s_crit/2 (note 8).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import expit

from .bridge_geometry import (BridgeGeometry, bond_integral, gamma_pass, gamma_vol,  # noqa: F401 (public API)
                              ksites_denominator, raw_geometry)
from .constants import VORONOI_NEIGHBOURS
from .domain import check_phi, check_s_crit, check_temperature
from .limits import phi_max, phi_min
from .tolerances import KSITES_DENOMINATOR_MIN, QUAD_ORDER

LOG8 = np.log(8.0)


def boltzmann_beta(temperature, convention="literal"):
    """Inverse temperature [1/E_cb] used in the bond Boltzmann factors.

    ``literal``: beta = 1/T (one temperature everywhere, as printed).
    ``per-dof``: beta = D/T, i.e. T = <m v.v> is the summed kinetic temperature and the
    Boltzmann factors use the temperature per degree of freedom T/D (theory notes 7).
    The factor is the reading's ``bond`` entry (:mod:`wetgran.conventions`).
    """
    from .conventions import reading

    return reading(convention).bond / np.asarray(temperature, dtype=float)


def geometry(phi, s_crit, order=QUAD_ORDER, check=True):
    """Compute the athermal :class:`BridgeGeometry`; raises ValueError where K_sites diverges."""
    g = raw_geometry(phi, s_crit, order)
    if check:
        bad = (g.denominator <= KSITES_DENOMINATOR_MIN) | ~(g.K_sites < VORONOI_NEIGHBOURS)
        if np.any(bad):
            s_bad = float(np.max(g.s_crit[bad]))
            raise ValueError(
                f"phi must be in ({phi_min(s_bad):.6f}, {phi_max(s_bad):.6f}) for s_crit = {s_bad:g}: outside, "
                f"K_sites exceeds the 6 Voronoi neighbours (it diverges at low density where phi g_c ~ s_crit/2) "
                f"and the leading-order theory breaks down; got phi = {float(np.min(g.phi[bad])):g}"
            )
    return g


def k_sites(phi, s_crit, order=QUAD_ORDER):
    """Number of docking sites K_sites(phi, s_crit) [-] (ExactContactLimit); -> 4 as s_crit -> 0."""
    return geometry(phi, s_crit, order).K_sites


@dataclass(frozen=True)
class BridgeState:
    """Solution of the hysteretic system at (phi, T, s_crit).

    K [-] (BridgeCoordination), K_sites [-], g_c_wet [-] (ExpliciteCC), I_b [d],
    log_gamma_b [-] (log gamma_b(s_crit)), x_over_y [-] (TightBindingRatio's X/Y),
    g_unc [-] (approaching unbridged pairs at contact, per unit source).
    """

    geometry: BridgeGeometry
    beta: np.ndarray
    I_b: np.ndarray
    log_gamma_b: np.ndarray
    x_over_y: np.ndarray
    K: np.ndarray
    g_c_wet: np.ndarray

    @property
    def K_sites(self):
        return self.geometry.K_sites


def solve_bridges(geom: BridgeGeometry, beta):
    """Closed-form solution of the hysteretic system (TightBindingRatio, ExpliciteCC).

    Works in log space: gamma_b(s_crit) ~ exp(-beta) underflows for T -> 0 while K/K_sites
    = expit(-log(X/Y)) stays exact.
    """
    beta = np.asarray(beta, dtype=float)
    pg = geom.phi * geom.g_c
    kappa_b = 2.0 * pg + beta / geom.s_crit
    I_b = bond_integral(pg, geom.merge, kappa_b, geom.s_crit, geom.order)
    log_gb = geom.log_gamma_u - beta
    gp, gv = geom.gamma_pass, geom.gamma_vol
    # X = gamma_b K_sites (gp + 2) gv ;  Y = 8 I_b phi g_c (gp + 1)
    log_x_over_y = (
        log_gb + np.log(geom.K_sites) + np.log(gp + 2.0) + np.log(gv)
        - LOG8 - np.log(I_b) - np.log(pg) - np.log1p(gp)
    )
    ratio = expit(-log_x_over_y)
    K = geom.K_sites * ratio
    gb = np.exp(log_gb)
    gu = np.exp(geom.log_gamma_u)
    num = (1.0 + gp) * (1.0 + gb * gv) * geom.I_u
    den = (1.0 + gp - gu * gv) * I_b + (2.0 + gp) * gb * gv * geom.I_u
    g_wet = geom.g_c * num / den
    return BridgeState(geom, beta, I_b, log_gb, np.exp(np.minimum(log_x_over_y, 700.0)), K, g_wet)


# ---------------------------------------------------------------------------------------
# The 6x6 system itself, solved numerically (used to check the closed forms).
# Unknown order: (g_unc, g_bnc, g_bpc, g_upr, g_bpr, g_unr) =
# (unbridged approaching @contact, bridged approaching @contact, bridged leaving @contact,
#  unbridged leaving @rupture, bridged leaving @rupture, unbridged approaching @rupture).
# ---------------------------------------------------------------------------------------

def hysteretic_matrix(gamma_u_c, gamma_b_c, gamma_vol_c, gamma_pass_c):
    """The 6x6 matrix of HystereticSystem (rows: collision, with bridge, unconnected,
    stationarity, spectators, source), gammas evaluated at s_crit."""
    gu, gb, gv, gp = (float(x) for x in (gamma_u_c, gamma_b_c, gamma_vol_c, gamma_pass_c))
    return np.array(
        [
            [1.0, 1.0, -1.0, 0.0, 0.0, 0.0],
            [0.0, gb, gb, 0.0, -1.0, 0.0],
            [gu, 0.0, 0.0, -1.0, 0.0, -1.0],
            [-1.0, 0.0, 0.0, 0.0, gv, 0.0],
            [0.0, 0.0, 0.0, -1.0, 0.0, gp],
            [1.0, 0.0, 0.0, 0.0, 0.0, 1.0 / gu],
        ]
    )


def hysteretic_determinant(gamma_b_c, gamma_vol_c, gamma_pass_c):
    """det of HystereticSystem = 2 gamma_b gamma_vol (2 + gamma_pass) (theory notes 4)."""
    return 2.0 * gamma_b_c * gamma_vol_c * (2.0 + gamma_pass_c)


def solve_hysteretic_numeric(gamma_u_c, gamma_b_c, gamma_vol_c, gamma_pass_c, source):
    """Solve HystereticSystem by LU for the six correlation coefficients [-]."""
    a = hysteretic_matrix(gamma_u_c, gamma_b_c, gamma_vol_c, gamma_pass_c)
    rhs = np.zeros(6)
    rhs[5] = float(source)
    return np.linalg.solve(a, rhs)


def k_from_coefficients(coeffs, phi, I_b):
    """K = 2^D D phi g^b_c I_b with g^b_c = g_bnc + g_bpc (BridgeCoordination)."""
    return 8.0 * phi * (coeffs[1] + coeffs[2]) * I_b


def scalar_state(phi, temperature, s_crit, convention="literal", order=QUAD_ORDER):
    """Convenience: :class:`BridgeState` for validated inputs (arrays broadcast)."""
    temperature = check_temperature(temperature)
    geom = geometry(*np.broadcast_arrays(check_phi(phi), check_s_crit(s_crit), temperature)[:2], order=order)
    return solve_bridges(geom, boltzmann_beta(temperature, convention))
