"""Statistics of MD time series: block means, honest errors, drift and stationarity.

One module serves the engine's sweep tasks, the studies and the app.  Inputs are series of
block means of one observable (any unit [u]) at block mid-times [d sqrt(m/E_cb)].

* :func:`mean_sem` -- (time-)weighted mean and the standard error of the block means.
* :func:`statistical_inefficiency` and :func:`equilibration` -- the statistical inefficiency
  g and the automated start of the steady window (Chodera, J. Chem. Theory Comput. 12, 1799
  (2016)), from ``pymbar.timeseries``, the field's standard implementation.
* :func:`honest_error` -- the error of the mean of correlated block means, SEM x sqrt(g).
* :func:`drift` -- the least-squares slope of the block means against time and the net change
  it implies over the window, in units of its own error (t statistic; residual correlation
  inflates the slope's error by sqrt(g) of the residuals).
* :func:`bridge_balance` -- the exact net change of the bridge coordination K over a window,
  2 (formations - ruptures) / N, and its size against the instantaneous fluctuation of K.
* :func:`drift_limit` -- the largest |drift sigma| a stationary window of n blocks passes:
  :data:`wetgran.tolerances.STATIONARY_DRIFT_SIGMA` at the reference length, the Student-t
  quantile of the same tail probability for shorter windows.
* :func:`stationarity` -- all of it for a set of observables, with the verdict (None below
  :data:`wetgran.tolerances.STATIONARY_MIN_BLOCKS` blocks).
* :func:`sign_test` -- whether many windows drift the same way (an ensemble that ages).
"""
from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass

import numpy as np

from .tolerances import STATIONARY_DRIFT_SIGMA, STATIONARY_MIN_BLOCKS, STATIONARY_REFERENCE_BLOCKS

_TS = None


def _timeseries():
    """``pymbar.timeseries``, imported once; its import banners (about JAX) are not ours to print."""
    global _TS
    if _TS is None:
        import logging
        logging.getLogger("pymbar").setLevel(logging.ERROR)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            from pymbar import timeseries
        _TS = timeseries
    return _TS


def _finite(values, weights=None):
    v = np.asarray(values, dtype=float).ravel()
    w = np.ones_like(v) if weights is None else np.asarray(weights, dtype=float).ravel()
    ok = np.isfinite(v) & np.isfinite(w)
    return v[ok], w[ok]


def mean_sem(values, weights=None) -> tuple[float, float]:
    """Weighted mean of block means [u] and their standard error (scatter / sqrt(n), ddof 1) [u].

    Non-finite blocks are ignored; (nan, nan) without any, error nan with one block.
    """
    v, w = _finite(values, weights)
    if v.size == 0:
        return float("nan"), float("nan")
    mean = float(np.sum(v * w) / np.sum(w)) if np.sum(w) > 0 else float(np.mean(v))
    err = float(np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan")
    return mean, err


def sem(values) -> float:
    """Standard error of the mean of independent values [u] (nan for fewer than two)."""
    return mean_sem(values)[1]


def statistical_inefficiency(values) -> float:
    """g = 1 + 2 tau_int >= 1 of the series [-] (pymbar.timeseries); 1 for fewer than 3 values
    or a constant series."""
    v, _ = _finite(values)
    if v.size < 3 or np.ptp(v) == 0:
        return 1.0
    try:
        g = float(_timeseries().statistical_inefficiency(v, fast=False))
    except Exception:   # pymbar's ParameterError for degenerate series
        return 1.0
    return max(1.0, g) if math.isfinite(g) else 1.0


def honest_error(values) -> float:
    """Error of the mean of correlated block means [u]: SEM x sqrt(g)."""
    return sem(values) * math.sqrt(statistical_inefficiency(values))


def equilibration(values) -> tuple[int, float, float]:
    """(t0, g, n_eff): the first index of the steady window that maximises the number of
    uncorrelated samples n_eff (pymbar.timeseries.detect_equilibration), g over that window."""
    v, _ = _finite(values)
    if v.size < 3 or np.ptp(v) == 0:
        return 0, 1.0, float(v.size)
    t0, g, neff = _timeseries().detect_equilibration(v, fast=False)
    return int(t0), float(max(g, 1.0)), float(neff)


@dataclass(frozen=True)
class Drift:
    """Least-squares drift of block means over a window."""
    slope: float        #: d(mean)/dt [u per time unit]
    slope_err: float    #: its error, inflated by sqrt(g) of the residuals [u per time unit]
    change: float       #: slope x window length: the net change over the window [u]
    sigma: float        #: slope / slope_err: the change in units of its error [-]
    n: int = 0          #: finite blocks the fit used [-]


def drift(times, values) -> Drift:
    """Slope of ``values`` [u] against ``times`` [time units] (block mid-times), its error and
    the change over the window; nan for fewer than 3 finite blocks.

    The error is the ordinary least-squares one (residual variance over n - 2) times
    sqrt(g) of the residuals, so correlated blocks do not pass off a trend as noise.  A
    constant series gives slope 0, sigma 0."""
    t = np.asarray(times, dtype=float).ravel()
    v = np.asarray(values, dtype=float).ravel()
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    nan = Drift(float("nan"), float("nan"), float("nan"), float("nan"), int(t.size))
    if t.size < 3 or np.ptp(t) == 0:
        return nan
    tc = t - t.mean()
    sxx = float(np.sum(tc * tc))
    slope = float(np.sum(tc * (v - v.mean())) / sxx)
    res = v - v.mean() - slope * tc
    s2 = float(np.sum(res * res)) / (t.size - 2)
    err = math.sqrt(s2 / sxx) * math.sqrt(statistical_inefficiency(res))
    span = float(np.ptp(t))
    if err == 0.0:
        return Drift(slope, 0.0, slope * span, 0.0 if slope == 0.0 else math.copysign(math.inf, slope), int(t.size))
    return Drift(slope, err, slope * span, slope / err, int(t.size))


def bridge_balance(formations: int, ruptures: int, n: int, k_ends=None) -> tuple[float, float]:
    """(dK, sigma): the exact net change of the bridge coordination over a window,
    dK = 2 (formations - ruptures) / N [bridges per disc], and dK over sqrt(2) times the
    scatter of the instantaneous K at the block ends ``k_ends`` (detrended), i.e. against
    the difference of two independent instantaneous values; sigma nan without ``k_ends``."""
    dk = 2.0 * (int(formations) - int(ruptures)) / int(n)
    if k_ends is None:
        return dk, float("nan")
    k = np.asarray(k_ends, float)
    k = k[np.isfinite(k)]
    if k.size < 3:
        return dk, float("nan")
    x = np.arange(k.size, dtype=float)
    res = k - np.polyval(np.polyfit(x, k, 1), x)
    sd = float(np.std(res, ddof=2))
    if sd == 0.0:
        return dk, 0.0 if dk == 0.0 else math.copysign(math.inf, dk)
    return dk, dk / (math.sqrt(2.0) * sd)


def drift_limit(n_blocks: int) -> float:
    """Largest |drift sigma| [-] that a stationary window of ``n_blocks`` block means passes.

    The slope's t statistic of n blocks has n - 2 degrees of freedom.  At
    :data:`~wetgran.tolerances.STATIONARY_REFERENCE_BLOCKS` blocks the limit is
    :data:`~wetgran.tolerances.STATIONARY_DRIFT_SIGMA`; a shorter window gets the Student-t
    quantile of the same two-sided tail probability (so a steady series is flagged equally
    often whatever the window's length), a longer one keeps the reference limit.  inf below 3
    blocks (no slope error)."""
    n = int(n_blocks)
    if n < 3:
        return math.inf
    if n >= STATIONARY_REFERENCE_BLOCKS:
        return float(STATIONARY_DRIFT_SIGMA)
    from scipy.stats import t as student_t
    tail = student_t.sf(STATIONARY_DRIFT_SIGMA, STATIONARY_REFERENCE_BLOCKS - 2)
    return float(student_t.isf(tail, n - 2))


def stationarity(times, series: dict) -> dict:
    """Drift columns of each observable of ``series`` ({name: block means}) and the verdict.

    Returns ``{name}_drift`` (net change over the window [u]), ``{name}_drift_sigma`` [-] and
    ``{name}_g`` (statistical inefficiency of the block means) for each name, and
    ``stationary``: True when every tested observable's |drift_sigma| is at most
    :func:`drift_limit` of its number of finite blocks; False otherwise; None when no
    observable has :data:`~wetgran.tolerances.STATIONARY_MIN_BLOCKS` finite blocks (too short
    to tell; the drift columns are still given from 3 blocks on)."""
    out, tested, ok = {}, 0, True
    for name, vals in series.items():
        d = drift(times, vals)
        out[f"{name}_drift"], out[f"{name}_drift_sigma"] = d.change, d.sigma
        out[f"{name}_g"] = statistical_inefficiency(vals)
        if not math.isnan(d.sigma) and d.n >= STATIONARY_MIN_BLOCKS:
            tested += 1
            ok = ok and abs(d.sigma) <= drift_limit(d.n)
    out["stationary"] = (ok if tested else None)
    return out


def sign_test(changes) -> tuple[int, int, float]:
    """(positive, nonzero, p): the two-sided binomial p-value [-] that the signs of the net
    changes of many independent windows are as lopsided as seen, were each window stationary
    (each sign then +/- with probability 1/2).  A small p says the ensemble ages even where
    no single window's drift is significant."""
    c = np.asarray(changes, float)
    c = c[np.isfinite(c) & (c != 0)]
    n, k = int(c.size), int(np.sum(c > 0))
    if n == 0:
        return 0, 0, 1.0
    from scipy.stats import binomtest
    return k, n, float(binomtest(k, n, 0.5).pvalue)


def blocks_to_text(values) -> str:
    """Block means as one space-separated string (a table cell that keeps the series)."""
    return " ".join(f"{float(x):.9g}" for x in values)


def text_to_blocks(text) -> np.ndarray:
    """Inverse of :func:`blocks_to_text` (empty or missing: an empty array)."""
    if text is None or (isinstance(text, float) and math.isnan(text)) or not str(text).strip():
        return np.zeros(0)
    return np.array([float(x) for x in str(text).split()])
