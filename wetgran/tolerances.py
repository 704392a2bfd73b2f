"""All numerical tolerances and default method knobs, in one place.

The defaults were chosen from the accuracy-against-cost charts in
``docs/performance.md`` (``benchmarks/bench_eos.py`` regenerates them).
"""
from __future__ import annotations

#: Gauss-Legendre order for the bridge integrals I^u, I^b (after the exponential map,
#: see :mod:`wetgran.quadrature`). Chosen from the chart: error < 1e-13 relative at 8.
QUAD_ORDER: int = 8
#: Coarse order used while a slider drags (error still < 1e-6 relative).
QUAD_ORDER_COARSE: int = 4
#: Absolute tolerance in T and phi for the critical-point solve.
CRITICAL_XTOL: float = 1e-10
#: Relative tolerance for the self-consistent K iteration (SelfConsistentK).
SELF_CONSISTENT_RTOL: float = 1e-12
#: Maximum iterations for the self-consistent K solve.
SELF_CONSISTENT_MAXITER: int = 200
#: Minimum of the K_sites denominator 1 - gamma_u gamma_vol / (1 + gamma_pass) for the
#: theory to be applied: where it falls below this the leading-order theory breaks down
#: (K_sites diverges, note 8) and the API rejects the state.
KSITES_DENOMINATOR_MIN: float = 1e-9
#: Relative step of the central finite differences used to check derivatives in tests.
FD_REL_STEP: float = 1e-5
#: Distance from phi_J below which inputs are refused [-]. (g_c ~ 1/(phi_J - phi).)
PHI_J_MARGIN: float = 1e-9
