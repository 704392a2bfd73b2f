"""Fixed numbers of the model (D = 2; units: mean diameter d = 1, bridge energy E_cb = 1).

Every value cites where it comes from in the paper
(``shared/paper/fingerle-herminghaus-2008-eos-wet-granular.tex``).
"""
from __future__ import annotations

import math

#: Spatial dimension (the paper's explicit results are for D = 2).
D: int = 2
#: Monodisperse close packing pi / (2 sqrt 3) [-] (section DryDense).
PHI_MAX: float = math.pi / (2.0 * math.sqrt(3.0))
#: Jamming packing fraction [-]; the explicit theory uses phi_J = phi_max
#: (appendix AppendixExplicitPairCorrelation, "weak polydispersity").
PHI_J: float = PHI_MAX
#: Ordering transition, centre of the dilute/dense merge [-] (DensePP, DilutePP).
PHI_O: float = 0.71
#: Cross-over width of the logistic merge [-] (appendix, after DilutePP).
M0: float = 0.0111
#: Coefficients of the dense contact value (DensePP), from Luding's fit.
A0: float = -1.07
A2: float = 5.89
#: Number of Voronoi neighbours per particle in 2D (DualFluidCond1).
VORONOI_NEIGHBOURS: float = 6.0
#: Largest rupture length of the capillary regime accepted by the API [d].
#: The API accepts s_crit in (0, 0.2]; the paper's own statement of the regime is
#: s_crit < 0.2 r = 0.1 d (Fig. chpEqStConfirmKsites) and s_crit < Delta d < 0.1 d (intro).
S_CRIT_MAX: float = 0.2
#: Bridge energy [E_cb] and diameter [d] (the units).
E_CB: float = 1.0
DIAMETER: float = 1.0


def number_density(phi):
    """Number density n = 4 phi / (pi d^2) [1/d^2] for D = 2 (Introduction)."""
    return 4.0 * phi / math.pi
