"""The verdict of a slab run from its whole history of chunk measurements.

A long slab run (``validation/s6_slabs.py``) is measured chunk by chunk
(:func:`wetgran.md.coexist.measure`: tanh plateaus phi_gas, phi_dense, width xi, half-width h,
per-phase temperatures, normal pressure).  :class:`SlabHistory` decides, over the measured
window (the second half of the run's age by default), three things apart:

* **separated**: the density contrast phi_dense - phi_gas, averaged over the window's chunks,
  exceeds :data:`CONTRAST_MIN` and :data:`CONTRAST_SIGMA` of its honest error (SEM x sqrt(g) of
  the chunk means, :func:`wetgran.stats.honest_error`); None (undecided) with a single chunk;
* **room**: the gas and the slab widths in units of the 10-90 % interface width
  (2 atanh(0.8) xi = 2.197 xi); reported, never used to call a state one-phase (a box too short for
  its interfaces is a limit of the box, not a property of the state);
* **stationary**: no drift of phi_gas, phi_dense, P_xx or T_gas over the window beyond
  :func:`wetgran.stats.drift_limit` of its error (3 at 10 chunks, the Student-t quantile of the
  same tail for fewer: 3.93 at 6), :func:`wetgran.stats.stationarity`; None (too short to
  tell) below :data:`wetgran.tolerances.STATIONARY_MIN_BLOCKS` chunks in the window.  A steady
  slab is so called non-stationary in about 7 % of windows of 6-10 chunks
  (tests/test_slab_history.py).

Beside them, **profile_spread**: the standard deviation of a chunk's profile phi(x) over the
box's length (its 1-d bins, the profile being that chunk's time average), averaged over the
window [-].  A slab is read from the tanh fit; a box that breaks into domains narrower than
the box, or several of them, has no single slab to fit, and its spread still grows as the
domains grow and live longer than a chunk, while a homogeneous fluid's spread is the bins'
noise averaged over the chunk.

Results are read-only attributes after :meth:`SlabHistory.compute`.  Units: d = 1, E_cb = 1.
"""
from __future__ import annotations

import math

import numpy as np

from ..stats import honest_error, stationarity
from ..tolerances import SLAB_CONTRAST_MIN

#: smallest density contrast called two phases [-] (as in wetgran.md.coexist.measure; its
#: calibration: wetgran.tolerances.SLAB_CONTRAST_MIN)
CONTRAST_MIN = SLAB_CONTRAST_MIN
#: and its size in honest errors [-]
CONTRAST_SIGMA = 5.0
#: 10-90 % width of a tanh interface in units of its xi [-]
WIDTH_10_90 = 2.0 * math.atanh(0.8)
#: the room a binodal point needs: gas and slab each at least this many interface widths [-]
ROOM_MIN = 3.0

_SERIES = ("phi_gas", "phi_dense", "P_xx", "T_gas")


class SlabHistory:
    """Verdict of one slab run over a window of its chunk history (see the module docstring)."""

    def __init__(self, window_from: float = 0.5):
        if not 0.0 <= window_from < 1.0:
            raise ValueError(f"window_from must be in [0, 1), got {window_from!r}")
        self._from = float(window_from)
        self._res: dict | None = None

    def compute(self, rows, box_length: float) -> "SlabHistory":
        """``rows``: the run's chunk rows (dicts with t_start, t_end and the columns of
        ``validation.s6_slabs.FIELDS``); ``box_length``: Lx [d]."""
        rows = sorted(rows, key=lambda r: float(r["t_end"]))
        if not rows:
            raise ValueError("rows must hold at least one chunk")
        age = float(rows[-1]["t_end"])
        # the window: the chunks that start in its last part, at least the last chunk
        w = [r for r in rows if float(r["t_start"]) >= self._from * age - 1e-9] or rows[-1:]

        def col(name):
            return np.array([float(r[name]) for r in w], float)

        t = 0.5 * (col("t_start") + col("t_end"))
        pg, pd = col("phi_gas"), col("phi_dense")
        contrast = pd - pg
        c, c_e = _mean(contrast), honest_error(contrast)
        xi, h = _mean(col("xi")), _mean(col("half_width"))
        width = WIDTH_10_90 * xi
        res = dict(age=age, window_start=float(w[0]["t_start"]), chunks=len(w),
                   contrast=c, contrast_err=c_e,
                   separated=(bool(c > max(CONTRAST_MIN, CONTRAST_SIGMA * c_e)) if math.isfinite(c_e)
                              else None),     # undecided without an error (one chunk)
                   interface_width=width, gas_room=(box_length - 2.0 * h) / width if width > 0 else math.nan,
                   slab_room=2.0 * h / width if width > 0 else math.nan)
        res["room"] = bool(res["gas_room"] >= ROOM_MIN and res["slab_room"] >= ROOM_MIN)
        if res["separated"] is False:     # one phase: no interfaces to hold (a flat profile's fit width is noise)
            res.update(room=None, gas_room=math.nan, slab_room=math.nan)
        for name in ("phi_gas", "phi_dense", "T_gas", "T_gas_sum", "T_dense", "T_dense_sum", "T_box", "P_xx",
                     "psi6_dense", "dense_diffusion", "K"):
            v = col(name)
            res[name], res[f"{name}_err"] = _mean(v), honest_error(v)
        spread = np.array([profile_spread(r.get("profile")) for r in w], float)
        res["profile_spread"], res["profile_spread_err"] = _mean(spread), honest_error(spread)
        st = stationarity(t, {k: col(k) for k in _SERIES})
        res.update(st)
        self._res = res
        return self

    def _get(self, k):
        if self._res is None:
            raise AttributeError("call compute() first")
        return self._res[k]

    @property
    def result(self) -> dict:
        """All results as a new dict."""
        if self._res is None:
            raise AttributeError("call compute() first")
        return dict(self._res)

    separated = property(lambda s: s._get("separated"))
    stationary = property(lambda s: s._get("stationary"))
    room = property(lambda s: s._get("room"))


def profile_spread(profile) -> float:
    """The standard deviation of a profile phi(x) over its bins [-]: ``profile`` a sequence of
    packing fractions or their ';'-joined text (as a chunk row stores it); NaN without one."""
    if profile is None or (isinstance(profile, float) and not math.isfinite(profile)):
        return math.nan
    if isinstance(profile, str):
        profile = [float(x) for x in profile.split(";") if x.strip()]
    v = np.asarray(profile, float)
    v = v[np.isfinite(v)]
    return float(v.std()) if v.size > 1 else math.nan


def _mean(v) -> float:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan
