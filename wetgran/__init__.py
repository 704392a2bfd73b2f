"""wetgran: the equation of state of driven wet granular matter in 2D.

Theory: A. Fingerle and S. Herminghaus, Phys. Rev. E 77, 011306 (2008).
Units: mean diameter d = 1, bridge energy E_cb = 1, so T is in E_cb, P in E_cb/d^2,
s_crit in d.  D = 2.

Public API (the app imports only this):

>>> import wetgran as wg
>>> st = wg.state(0.8, 0.2, s_crit=0.07)          # WetState of arrays/scalars
>>> wg.pressure([0.5, 0.8], 0.3, 0.07)             # vectorised, broadcasting
>>> wg.critical_point(0.07, convention="per-dof")  # CriticalPoint(found, T_c, phi_c, P_c)
"""
from __future__ import annotations

from .bridges import boltzmann_beta, gamma_pass, gamma_vol, hysteretic_determinant, hysteretic_matrix, k_sites
from .constants import D, E_CB, PHI_J, PHI_MAX, PHI_O, S_CRIT_MAX, number_density
from .conventions import Reading, reading
from .contact import contact_value, g_dense, g_dilute, merge_weight, pressure_factor_dry
from .correlation import g_A, g_B, g_near_contact, gamma_u, isostatic_coordination
from .depletion import z_1, z_2, z_3, z_ao, z_corr
from .domain import CONVENTIONS
from .eos import WetState, pressure, pressure_dry, pressure_ideal, state
from .limits import phi_max, phi_min, phi_pole, phi_valid_range
from .phase import Binodal, CriticalPoint, Spinodal, binodal, critical_line, critical_point, ordering_band, s_bar_scaling, spinodal

__version__ = "0.1.0"

__all__ = [
    "Binodal", "CONVENTIONS", "CriticalPoint", "D", "E_CB", "PHI_J", "PHI_MAX", "PHI_O", "Reading", "S_CRIT_MAX", "Spinodal", "WetState",
    "binodal", "boltzmann_beta", "contact_value", "critical_line", "critical_point", "g_A", "g_B", "g_dense", "g_dilute",
    "g_near_contact", "gamma_pass", "gamma_u", "gamma_vol", "hysteretic_determinant", "hysteretic_matrix",
    "isostatic_coordination", "k_sites", "merge_weight", "phi_max", "number_density", "ordering_band", "phi_min", "phi_pole",
    "phi_valid_range", "pressure", "pressure_dry", "pressure_factor_dry", "pressure_ideal", "reading", "s_bar_scaling",
    "spinodal", "state", "z_1", "z_2", "z_3", "z_ao", "z_corr",
]
