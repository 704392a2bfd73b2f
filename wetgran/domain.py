"""Validation of inputs: every public function rejects out-of-domain values with a
``ValueError`` whose message names the parameter and its valid range."""
from __future__ import annotations

import math

import numpy as np

from .constants import PHI_J, S_CRIT_MAX
from .tolerances import PHI_J_MARGIN

CONVENTIONS = ("literal", "per-dof")


def in_interval(x, lo=None, hi=None, lo_open=False, hi_open=False):
    """True if the scalar x is finite and lies in the interval from lo to hi (None: unbounded;
    ``lo_open``/``hi_open`` exclude the end).  Shared by the MD and sweep parameter checks."""
    ok = math.isfinite(x)
    if ok and lo is not None:
        ok = x > lo if lo_open else x >= lo
    if ok and hi is not None:
        ok = x < hi if hi_open else x <= hi
    return ok


def _as_float_array(name, value):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _fmt(value):
    arr = np.asarray(value)
    return f"{float(arr):g}" if arr.ndim == 0 else f"values in [{arr.min():g}, {arr.max():g}]"


def check_phi(phi, upper=PHI_J - PHI_J_MARGIN, lower=0.0):
    """Packing fraction phi [-] in (lower, phi_J)."""
    arr = _as_float_array("phi", phi)
    if np.any(arr <= lower) or np.any(arr > upper):
        raise ValueError(f"phi must be in ({lower:g}, phi_J = {PHI_J:.6f}), got {_fmt(arr)}")
    return arr


def check_temperature(temperature):
    """Granular temperature T [E_cb], T > 0."""
    arr = _as_float_array("temperature", temperature)
    if np.any(arr <= 0.0):
        raise ValueError(f"temperature must be > 0 (in units of E_cb), got {_fmt(arr)}")
    return arr


def check_s_crit(s_crit):
    """Rupture length s_crit [d] in the capillary regime (0, 0.2]."""
    arr = _as_float_array("s_crit", s_crit)
    if np.any(arr <= 0.0) or np.any(arr > S_CRIT_MAX):
        raise ValueError(f"s_crit must be in (0, {S_CRIT_MAX:g}] (capillary regime, units of d), got {_fmt(arr)}")
    return arr


def check_separation(s):
    """Surface separation s [d] >= 0."""
    arr = _as_float_array("s", s)
    if np.any(arr < 0.0):
        raise ValueError(f"s (surface separation) must be >= 0, got {_fmt(arr)}")
    return arr


def check_convention(convention):
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {', '.join(CONVENTIONS)}; got {convention!r}")
    return convention
