"""The list of validation studies, by key (``python -m validation.run_all s1 s4``).

Its own module so that :mod:`validation.run_all` (which runs them) and
:mod:`validation.cost` (which tabulates their cost) both import it, and neither imports
the other.  Each value is a study module or class with ``NAME``, ``TASK``, ``points(size)``
and ``analyze(raw)`` (see :mod:`validation.common`).
"""
from __future__ import annotations

from . import s0_staircase, s1_dry_eos, s2_contact_slope, s3_sticky, s4_k_vs_t, s5_isotherms, s6_coexistence, s7_binder

STUDIES = {"s0": s0_staircase, "s1": s1_dry_eos, "s3": s3_sticky, "s4": s4_k_vs_t, "s5": s5_isotherms, "s5c": s5_isotherms.Checks,
           "s2": s2_contact_slope, "s2h": s2_contact_slope.Histogram, "s5h": s5_isotherms.Hot,
           "s5b": s5_isotherms.Branch, "s5i": s5_isotherms.Init,
           "s5s": s5_isotherms.Size,
           "s6": s6_coexistence, "s7": s7_binder}
