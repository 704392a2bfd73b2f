"""Time-averaged near-contact pair histogram accumulated inside the event loop.

The kernel (:func:`wetgran.md._kernels.run_kernel_ph`) integrates, for every pair within
``s_max`` of contact, the exact time it spends in each bin of the surface separation
s = r - (d_i + d_j)/2 [d] along its free flights (r^2 is a quadratic in time between two
events of either particle), so that the histogram is the continuous time average of the
pair count -- no snapshots, no KD-tree.  This module sets the histogram up and normalises
it; :class:`wetgran.md.Simulation` exposes it as ``start_pair_histogram`` /
``pair_histogram``.

Normalisation: the ideal-gas (uncorrelated) mean number of pairs in the shell of bin k,
sum_{i<j} 2 pi (sigma_ij + s_k) ds / A = pi ds / A [N (N-1) s_k + (N-1) sum_i d_i], exact for
the annulus with s_k the bin centre, so that g(s) -> 1 for an ideal gas and at large s.
g(s) is the pair correlation at contact distance sigma + s, the g(s) of the paper's
DefinitionZ (Z = -g'(0)/(phi g(0)^2)).
"""
from __future__ import annotations

import math

import numpy as np

from . import _kernels as K


def new_histogram(st, s_max: float, bins: int) -> np.ndarray:
    """The ``ph`` array of :func:`run_kernel_ph` for state ``st``: s_max [d] in (0, s_lim],
    bins >= 1, with s_lim such that the box holds the pair range twice and the cell stencil
    stays small (s_max <= 3 cell widths - d_max)."""
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
        raise ValueError(f"bins must be an integer >= 1, got {bins!r}")
    try:
        s_max = float(s_max)
    except (TypeError, ValueError):
        raise ValueError(f"s_max must be a number in (0, s_lim] [d], got {s_max!r}") from None
    Lx, Ly = float(st.fpar[K.F_LX]), float(st.fpar[K.F_LY])
    w = min(float(st.fpar[K.F_WX]), float(st.fpar[K.F_WY]))
    dmax = float(st.diam.max())
    m = float(st.fpar[K.F_MARGIN])     # a disc lies within m of its cell
    # one image within range at a time (L > 2 r_max) and at most a 7 x 7 cell stencil
    s_lim = min(0.5 * min(Lx, Ly) - dmax, 3.0 * w - dmax - 2 * m) * (1 - 1e-9)
    if not (math.isfinite(s_max) and 0.0 < s_max <= s_lim):
        raise ValueError(f"s_max must be in (0, {s_lim:.4g}] [d] for this box and cell size, got {s_max!r}")
    ph = np.zeros(K.PH_HDR + 2 * int(bins) + 1)
    ph[K.PH_ON] = 1.0
    ph[K.PH_SMAX] = s_max
    ph[K.PH_NBIN] = int(bins)
    ph[K.PH_HALF] = math.ceil((dmax + s_max + 2 * m) / w)
    ph[K.PH_DMAX] = dmax
    return ph


def reset(ph: np.ndarray) -> None:
    """Start a new histogram window (keeps s_max and the bins)."""
    ph[K.PH_TIME] = 0.0
    ph[K.PH_SEGS] = 0.0
    ph[K.PH_HDR:] = 0.0


def ideal_pairs(st, edges: np.ndarray) -> np.ndarray:
    """Ideal-gas mean number of pairs with s in each bin [-] (see the module docstring)."""
    n = st.pos.shape[0]
    area = float(st.fpar[K.F_LX] * st.fpar[K.F_LY])
    sc = 0.5 * (edges[1:] + edges[:-1])
    sum_sig = (n - 1) * float(np.sum(st.diam))
    return np.pi * np.diff(edges) / area * (n * (n - 1) * sc + sum_sig)


def result(st, ph: np.ndarray, rel_var=None) -> dict:
    """Normalised histogram: ``s`` (bin centres [d]), ``edges`` [d], ``g`` (pair
    correlation [-]), ``pair_time`` (sum over pairs of the time in the bin [time]),
    ``mean_pairs`` (pair_time / time: time-averaged pair count per bin [-]), ``ideal``
    (the ideal-gas mean count [-]), ``time`` (length of the window [time]) and ``segments``
    (pair flights integrated).  g is NaN before any time has elapsed.

    Second estimator, at the edges: ``crossings`` (both directions, edges 1 .. bins; entry 0,
    contact, is NaN) and ``g_edges`` = crossings / (time x ideal flux).  In equilibrium, and for
    hard discs also in the microcanonical NVE ensemble (velocities independent of positions),
    the pair flux through the circle r = sigma + s is g(s) times the ideal one,
    sum_{i<j} 2 pi r / A x 2 sqrt(w/(2 pi)) (both directions), w = <(v_i - v_j)_x^2> the
    pair-averaged relative-velocity variance per component [d^2/time^2] given as ``rel_var``
    (2 T N/(N-1) for zero total momentum: momentum conservation correlates the velocities, a
    2.4e-4 effect on the flux at N = 2048); NaN unless the masses are equal and w is given."""
    nbin = int(ph[K.PH_NBIN])
    edges = np.linspace(0.0, float(ph[K.PH_SMAX]), nbin + 1)
    pt = ph[K.PH_HDR:K.PH_HDR + nbin].copy()
    cross = ph[K.PH_HDR + nbin:K.PH_HDR + 2 * nbin + 1].copy()
    cross[0] = np.nan
    t = float(ph[K.PH_TIME])
    ideal = ideal_pairs(st, edges)
    mean = pt / t if t > 0 else np.full(nbin, np.nan)
    flux = np.full(nbin + 1, np.nan)
    m = st.mass
    if rel_var is not None and t > 0 and np.all(m == m[0]):
        n = m.size
        area = float(st.fpar[K.F_LX] * st.fpar[K.F_LY])
        length = np.pi * (n * (n - 1) * edges + (n - 1) * float(np.sum(st.diam))) / area
        flux = length * 2.0 * math.sqrt(float(rel_var) / (2.0 * math.pi)) * t
    return {"s": 0.5 * (edges[1:] + edges[:-1]), "edges": edges, "g": mean / ideal, "pair_time": pt,
            "mean_pairs": mean, "ideal": ideal, "time": t, "segments": int(ph[K.PH_SEGS]),
            "crossings": cross, "g_edges": cross / flux}
