"""Equation of state of driven wet granular matter, P(phi, T, s_crit) (D = 2).

Paper: ``FinalPressureExpression``
    P = n_free T (1 + 2 phi g_c^wet) - n_free E_cb K d/(2 D s_crit)   [E_cb/d^2],
with n_free from the two-fluid model (frozen.py), K and g_c^wet from the hysteretic
system (bridges.py); the references are the dry hard-disc pressure
P_dry = n T (1 + 2 phi g_c) (gpwgpp) and the ideal gas n T.

Everything is vectorised over numpy arrays phi [-], T [E_cb], s_crit [d] (broadcasting).
The appendix extension (E3Altered, SelfConsistentK) is selected with
``self_consistent=True`` (selfconsistent.py).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .bridges import geometry, solve_bridges
from .conventions import reading
from .constants import D, number_density
from .contact import contact_value
from .domain import check_phi, check_s_crit, check_temperature
from .frozen import k_frozen, n_free, n_frozen
from .tolerances import QUAD_ORDER


@dataclass(frozen=True)
class WetState:
    """The theory's state at (phi, T, s_crit); arrays broadcast together.

    phi [-], temperature [E_cb], s_crit [d], convention, g_c [-] (dry contact value),
    K_sites [-], K [-] (bridges per particle), K_frozen [-], g_c_wet [-],
    n_free [1/d^2], n_frozen [1/d^2], pressure [E_cb/d^2], pressure_dry [E_cb/d^2],
    self_consistent [bool].
    """

    phi: np.ndarray
    temperature: np.ndarray
    s_crit: np.ndarray
    convention: str
    g_c: np.ndarray
    K_sites: np.ndarray
    K: np.ndarray
    K_frozen: np.ndarray
    g_c_wet: np.ndarray
    n_free: np.ndarray
    n_frozen: np.ndarray
    pressure: np.ndarray
    pressure_dry: np.ndarray
    self_consistent: bool = False

    def to_dict(self):
        """JSON-ready dict (floats for scalar states, lists for arrays)."""
        out = {}
        for k, v in asdict(self).items():
            if isinstance(v, np.ndarray):
                v = float(v) if v.ndim == 0 else v.tolist()
            out[k] = v
        return out


def pressure_ideal(phi, temperature):
    """Ideal-gas pressure n T [E_cb/d^2]."""
    return number_density(check_phi(phi)) * check_temperature(temperature)


def pressure_dry(phi, temperature):
    """Dry hard-disc pressure n T (1 + 2 phi g_c) [E_cb/d^2] (gpwgpp with the merged g_c)."""
    phi = check_phi(phi)
    return number_density(phi) * check_temperature(temperature) * (1.0 + 2.0 * phi * contact_value(phi))


def _check_free(nf, n):
    bad = ~(np.isfinite(nf) & (nf > 0))
    if np.any(bad):
        raise ValueError(
            "phi/temperature outside the domain of the two-fluid model: n_free is not positive "
            "(K_frozen/n_frozen exceeds 6/n); lower phi or raise temperature"
        )


def state(phi, temperature, s_crit=0.07, convention="literal", self_consistent=False, order=QUAD_ORDER):
    """Full :class:`WetState` of the theory at (phi [-], T [E_cb], s_crit [d]).

    Raises ValueError (naming the parameter and range) outside the domain:
    phi in (phi_min(s_crit), phi_J), T > 0, s_crit in (0, 0.2], convention in
    {'literal', 'per-dof'}.
    """
    rd = reading(convention)
    convention = rd.name
    phi = check_phi(phi)
    temperature = check_temperature(temperature)
    s_crit = check_s_crit(s_crit)
    # the athermal geometry depends on (phi, s_crit) only: compute it before broadcasting
    # against T, so that a (phi x T) grid costs len(phi) geometry evaluations
    geom = geometry(phi, s_crit, order=order)
    phi, temperature, s_crit = np.broadcast_arrays(phi, temperature, s_crit)
    beta = rd.bond / temperature
    t_erf = temperature / rd.erf
    bridges = solve_bridges(geom, beta)
    n = number_density(phi)
    nfz = n_frozen(phi, geom.g_c, beta, s_crit)
    if self_consistent:
        from .selfconsistent import solve_self_consistent

        K, g_wet, kf, nf = solve_self_consistent(geom, bridges, t_erf, n, nfz)
    else:
        K, g_wet = bridges.K, bridges.g_c_wet
        kf = k_frozen(K, t_erf)
        nf = n_free(n, kf, nfz)
    _check_free(nf, n)
    p = nf * (rd.kinetic * temperature) * (1.0 + 2.0 * phi * g_wet) - nf * K / (2.0 * D * s_crit)
    g_c, k_s = np.broadcast_arrays(geom.g_c, geom.K_sites, phi)[:2]
    p_dry = n * temperature * (1.0 + 2.0 * phi * g_c)
    K, kf, g_wet, nf, nfz = np.broadcast_arrays(K, kf, g_wet, nf, nfz, phi)[:5]
    return WetState(phi, temperature, s_crit, convention, g_c, k_s, K, kf, g_wet, nf, nfz, p, p_dry,
                    bool(self_consistent))


def pressure(phi, temperature, s_crit=0.07, convention="literal", self_consistent=False, order=QUAD_ORDER):
    """Pressure of wet granular matter P(phi, T, s_crit) [E_cb/d^2] (FinalPressureExpression)."""
    return state(phi, temperature, s_crit, convention, self_consistent, order).pressure
