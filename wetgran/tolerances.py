"""All numerical tolerances and default method knobs, in one place.

The defaults were chosen from the accuracy-against-cost charts in
``docs/performance.md`` (``benchmarks/bench_eos.py`` regenerates them).
"""
from __future__ import annotations

#: Order of the hybrid Gauss-Legendre/Laguerre rule for the bridge integrals I^u, I^b
#: (:mod:`wetgran.quadrature`).  From the chart in docs/performance.md: max relative error
#: 2e-9 over the whole domain (T down to 0.005, s_crit down to 1e-4), T_c converged to
#: 4e-13, 200 x 200 grid in ~7 ms; order 10 buys 1e-11 for +15 % cost.
QUAD_ORDER: int = 8
#: Coarse order of the accuracy-against-cost chart (benchmarks/bench_eos.py): max relative
#: error 2e-5, T_c within 4e-6; order 4's T_c error jumps to 4e-3.  The app keeps QUAD_ORDER
#: while a slider drags (it coarsens the grid instead; docs/performance-app.md).
QUAD_ORDER_COARSE: int = 5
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
#: Staircase steps of the constant-force bridge (E_cb s/s_crit on [0, s_crit)) for
#: quantitative MD runs [-].  From the dense-regime convergence chart in
#: docs/performance-md.md (validation study 0, ``python -m validation.run_all s0``): the
#: cheapest n_steps whose K, P, T and largest-cluster fraction agree with n_steps = 32 at
#: phi = 0.6, 0.75, 0.85 and T = 0.12, 0.25 (no deviation above 3 sigma, chi2 p = 0.11);
#: n_steps = 8 fails on T (up to 5.7 sigma, 2-3 % low), at half the cost.
MD_N_STEPS: int = 16
#: Staircase steps of the live animation (cheapest still faithful; stated on screen).
LIVE_N_STEPS: int = 4
#: Cell hysteresis margin of the MD engine [d]: a disc changes cell only once it is this far
#: beyond its cell's edge, and the cells are d_max + 2 margin wide (wetgran.md._kernels
#: ._cell_exit).  Exact either way (a performance knob): fewer cell crossings against more
#: candidates per prediction; chosen from the chart in docs/performance-md.md.
MD_CELL_MARGIN_DRY: float = 0.0
MD_CELL_MARGIN_WET: float = 0.0
#: Storage in spatial order during runs (wetgran.md.order): a call of the event loop on a state
#: of at least MD_RESORT_MIN_N discs that will take at least MD_RESORT_CALL_MIN events per disc
#: renumbers the discs in Morton order of their cells, again every MD_RESORT_EVENTS events per
#: disc, and restores the user's order at its end.  Exact either way (a performance knob);
#: chosen from the chart in docs/performance-md.md.
MD_RESORT_MIN_N: int = 2048
MD_RESORT_CALL_MIN: float = 20.0
MD_RESORT_EVENTS: float = 20.0
#: Gauss-Legendre nodes per sub-interval of the equal-area integral int P dv of the
#: Maxwell construction (:func:`wetgran.phase.binodal`); P(phi) is analytic on the tie line,
#: 64 nodes integrate it to ~1e-13 relative (checked against scipy.quad in tests/test_binodal.py).
BINODAL_GL_NODES: int = 64
#: Absolute tolerance on the coexistence pressure of the Maxwell construction [E_cb/d^2].
BINODAL_PTOL: float = 1e-11
#: Relative tolerance used in tests for the equal-area condition (residual / (P_coex (v_g - v_d))).
BINODAL_AREA_RTOL: float = 1e-8
#: Stationarity verdict of an MD window (:func:`wetgran.stats.stationarity`): a window is
#: stationary when no observable's block means drift by more than a limit in units of the
#: slope's own error.  The limit is this value [-] at the reference window of
#: :data:`STATIONARY_REFERENCE_BLOCKS` blocks, where the slope's t statistic has 8 degrees of
#: freedom and a stationary series exceeds 3 with probability 0.017 per observable (about 8 %
#: for the five observables of a wet row: K, T_x, P, P_xy, largest cluster), while 2 would flag
#: 8 % per observable, a third of all stationary rows.  Shorter windows keep that false-alarm
#: probability: their limit is the Student-t quantile of n - 2 degrees of freedom at the same
#: tail (:func:`wetgran.stats.drift_limit`: 3.93 at 6 blocks, 3.27 at 8); longer windows keep
#: the limit 3 (fewer false alarms, no verdict of a long window changed).  Its power: the net
#: change's own error is about sqrt(12) standard errors of the mean whatever the number of
#: blocks, so a window of 10 blocks flags a drift of about 10 SEM half the time and one of
#: 20 SEM almost always (6 blocks: 18 % and 93 %); smaller drifts are told apart only by
#: longer runs (the run-length chart, validation/s0_age.py) or by many windows together
#: (:func:`wetgran.stats.sign_test`).  Both rates are checked on synthetic correlated series in
#: tests/test_stats.py and on synthetic slab histories in tests/test_slab_history.py.
STATIONARY_DRIFT_SIGMA: float = 3.0
#: the window length [blocks] at which the drift limit is :data:`STATIONARY_DRIFT_SIGMA`
STATIONARY_REFERENCE_BLOCKS: int = 10
#: fewest blocks for a stationarity verdict [blocks]: below it the verdict is None (too short
#: to tell).  With 5 blocks (3 degrees of freedom) the limit would be 4.8 and a drift of
#: 10 SEM would be flagged 7 % of the time, with 4 blocks the limit is 7.6 and with 3 it is 37,
#: a test that passes nearly everything; a pass there is no evidence of stationarity.
STATIONARY_MIN_BLOCKS: int = 6

#: smallest density contrast phi_dense - phi_gas of a slab profile's tanh plateaus called two
#: phases [-] (wetgran.md.coexist.measure, wetgran.md.slab_history.SlabHistory), beside 5 of its
#: errors.  Calibrated on the null the slab study itself has: the homogeneous starts of
#: docs/validation.md, study 6b (N = 2048, aspect 6, mean phi 0.35, targets 0.25-0.45, age
#: 3300), which formed no slab (their largest bridge cluster holds 0.07-0.24 of the discs, a
#: slab's 0.76-0.94), give window contrasts of 0.04-0.08 (the largest 0.083 +- 0.024): the fit
#: reads the box's long-wavelength density fluctuations, and a threshold of 0.05 makes two of
#: them (targets 0.25 and 0.34) stationary binodal points.  0.15, about twice the largest, calls
#: none of them two phases and lies far below every slab that holds one spanning bridge cluster
#: (0.48-0.64).
SLAB_CONTRAST_MIN: float = 0.15
