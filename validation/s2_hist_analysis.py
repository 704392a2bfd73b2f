"""Analysis of study 2 redone with the in-kernel pair histogram (task ``contact_slope_hist``).

Z = -g'(0)/(phi g(0)^2) (paper, DefinitionZ) at phi = 0.097 from the pooled blocks of all runs,
for two estimators of g(s) and two ways of fixing the intercept:

* ``flux``: g at the bin edges from the pair flux through the circle r = sigma + s
  (edge crossings; wetgran.md.pairhist), Poisson counts;
* ``time``: g at the bin centres from the exact time average of the pair count;
* ``free``: weighted quadratic fit of ln g(s) on s < s_fit with a free intercept;
* ``fixed``: the intercept fixed to the contact value from the pressure,
  g_c = (P/(nT) - 1)/(2 phi) (gpwgpp; exact for monodisperse hard discs).

Errors: jackknife over groups of blocks (each run's blocks cut into 6 consecutive groups).
Systematics: the fit range s_fit and the bin width (edge spacing; for ``flux`` every k-th
edge, for ``time`` k bins merged), each varied around the default (s_fit = 0.25, width 0.005
for flux and 0.01 for time); and the fit model (a cubic in ln g, rows with ``order`` 3).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

import wetgran as wg

from .tasks import fit_contact_slope

S_FIT = (0.1, 0.15, 0.2, 0.25, 0.3)
WIDTH = (0.005, 0.01, 0.015, 0.02, 0.03)
DEFAULT = {"flux": (0.25, 0.005), "time": (0.25, 0.01)}
GROUPS_PER_RUN = 6


def mean_abs_vr(T, n):
    """<|v_r|> of a pair [d/time] in the NVE ensemble of n equal discs (m = 1) at zero total
    momentum and T = <v_x^2>: the velocities are uniform on the sphere sum v^2 = 2 n T of the
    d = 2n - 2 dimensional zero-momentum subspace, and v_r = sqrt(2) x a unit projection, so
    <|v_r|> = sqrt(2) R Gamma(d/2) / (sqrt(pi) Gamma((d+1)/2)) with R^2 = 2 n T.  This is
    2 sqrt(w/(2 pi)) (the Gaussian value with w = 2 T n/(n-1)) times 1 + 1/(4d) + ...: the pair
    flux that counts the crossings (g = crossings / (time x ideal length x <|v_r|>))."""
    from scipy.special import gammaln
    d = 2.0 * n - 2.0
    R = math.sqrt(2.0 * n * T)
    return math.sqrt(2.0) * R * math.exp(gammaln(d / 2) - gammaln((d + 1) / 2)) / math.sqrt(math.pi)


def _arr(text):
    return np.array([float(v) for v in str(text).split()])


def load_blocks(raw: pd.DataFrame) -> dict:
    """Per-group sums over all runs: pair-time (G x bins), crossings (G x bins+1), time (G),
    time-weighted g_c from P (G), flux normalisation per unit time (bins+1), ideal (bins)."""
    pt, cr, tm, gct, norm = [], [], [], [], None
    ideal = None
    for _, r in raw.iterrows():
        # the sweep writes a result named like a parameter (block_time) as measured_block_time
        t = _arr(r["measured_block_time"] if "measured_block_time" in r else r["block_time"])
        nbk = t.size
        p = _arr(r["block_pair_time"]).reshape(nbk, -1)
        c = _arr(r["block_crossings"]).reshape(nbk, -1)
        gc = _arr(r["block_gc"])
        temp = _arr(r["block_temperature"])
        n = int(r["n"]) if "n" in r else 2048
        nb = p.shape[1]
        ideal = _arr(r["ideal"])
        s_max = float(r["s_max"]) if "s_max" in r else 0.3
        edges = np.linspace(0, s_max, nb + 1)
        # flux normalisation per unit time: ideal pairs per unit length x 2 sqrt(T/pi) (m = 1):
        # ideal[k] / ds is the pair density on the circle at the bin centre; at the edges use the
        # exact linear form L(s) = pi (N(N-1) s + (N-1) sum d)/A, recovered from ideal by a linear fit.
        sc = 0.5 * (edges[1:] + edges[:-1])
        ds = edges[1] - edges[0]
        a, b = np.polyfit(sc, ideal / ds, 1)
        L_edges = a * edges + b
        for gi in np.array_split(np.arange(nbk), min(GROUPS_PER_RUN, nbk)):
            pt.append(p[gi].sum(0))
            cr.append(c[gi].sum(0))
            tm.append(t[gi].sum())
            gct.append(np.sum(gc[gi] * t[gi]))
            n_k = L_edges * mean_abs_vr(np.mean(temp[gi]), n)
            norm = n_k if norm is None else norm
        phi = float(r["phi_actual"])
    return dict(pt=np.array(pt), cr=np.array(cr), tm=np.array(tm), gct=np.array(gct), flux=norm, ideal=ideal,
                edges=edges, phi=phi)


def _g(B, sel, estimator, width):
    """(s, g, weights) of the groups ``sel`` for an estimator and a bin width [d]."""
    edges = B["edges"]
    ds = edges[1] - edges[0]
    k = max(1, int(round(width / ds)))
    T = B["tm"][sel].sum()
    if estimator == "flux":
        idx = np.arange(k, edges.size, k)
        c = B["cr"][sel].sum(0)[idx]
        return edges[idx], c / (T * B["flux"][idx]), c
    nb = (B["pt"].shape[1] // k) * k
    p = B["pt"][sel].sum(0)[:nb].reshape(-1, k).sum(1)
    ideal = B["ideal"][:nb].reshape(-1, k).sum(1)
    s = 0.5 * (edges[:nb:k] + edges[k:nb + 1:k])
    return s, p / (T * ideal), p


def _fit(s, g, c, phi, s_fit, order, g0=None):
    """Weighted polynomial fit of ln g on s < s_fit (order 2: fit_contact_slope; order 3: a cubic):
    (g0, Z = -g'(0)/(phi g0^2))."""
    if order == 2:
        g0f, _, z = fit_contact_slope(s, g, c, phi, s_fit, g0=g0)
        return g0f, z
    sel = (s < s_fit) & (c > 0)
    w = np.sqrt(c[sel])
    y = np.log(g[sel])
    x = s[sel]
    if g0 is None:
        A = np.vstack([np.ones(x.size), x, x**2, x**3]).T
        coef = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)[0]
        g0, slope = math.exp(coef[0]), coef[1]
    else:
        A = np.vstack([x, x**2, x**3]).T
        slope = np.linalg.lstsq(A * w[:, None], (y - math.log(g0)) * w, rcond=None)[0][0]
    return g0, -slope / (phi * g0)


def z_estimates(B, sel, estimator, s_fit, width, order=2):
    """(Z_free, Z_fixed, g0_fit, g_c from P) for the groups ``sel``."""
    s, g, w = _g(B, sel, estimator, width)
    gc = B["gct"][sel].sum() / B["tm"][sel].sum()
    g0, zf = _fit(s, g, w, B["phi"], s_fit, order)
    _, zx = _fit(s, g, w, B["phi"], s_fit, order, g0=gc)
    return zf, zx, g0, gc


def jackknife(B, estimator, s_fit, width, order=2):
    """Estimates from all groups and their jackknife standard errors (leave one group out)."""
    G = B["tm"].size
    full = np.array(z_estimates(B, np.arange(G), estimator, s_fit, width, order))
    loo = np.array([z_estimates(B, np.delete(np.arange(G), i), estimator, s_fit, width, order) for i in range(G)])
    err = np.sqrt((G - 1) / G * np.sum((loo - loo.mean(0)) ** 2, axis=0))
    return full, err


def systematics(raw: pd.DataFrame) -> pd.DataFrame:
    """Z (free and fixed) with jackknife errors for every estimator, fit range and bin width."""
    B = load_blocks(raw)
    rows = []
    for est in ("flux", "time"):
        for s_fit in S_FIT:
            for w in WIDTH:
                (zf, zx, g0, gc), (ezf, ezx, eg0, egc) = jackknife(B, est, s_fit, w)
                rows.append(dict(estimator=est, order=2, s_fit=s_fit, width=w, Z_free=zf, Z_free_err=ezf, Z_fixed=zx,
                                 Z_fixed_err=ezx, g0_fit=g0, g0_fit_err=eg0, gc_virial=gc, gc_virial_err=egc,
                                 default=(s_fit, w) == DEFAULT[est]))
    for s_fit in (0.2, 0.25, 0.3):  # fit model: a cubic in ln g (flux, finest edges)
        (zf, zx, g0, gc), (ezf, ezx, eg0, egc) = jackknife(B, "flux", s_fit, 0.005, order=3)
        rows.append(dict(estimator="flux", order=3, s_fit=s_fit, width=0.005, Z_free=zf, Z_free_err=ezf, Z_fixed=zx,
                         Z_fixed_err=ezx, g0_fit=g0, g0_fit_err=eg0, gc_virial=gc, gc_virial_err=egc, default=False))
    return pd.DataFrame(rows)


def _spread(t, est, col):
    """Largest |Z - Z_default| over the one-at-a-time variations of s_fit (0.15 ... 0.3) and width
    (0.005 ... 0.02) around the default, and over the cubic fits (fit model)."""
    s0, w0 = DEFAULT[est]
    d = t[t.estimator == est]
    cubic = d[d.order == 3] if "order" in d else d.iloc[:0]
    d = d[d.order == 2] if "order" in d else d
    ref = float(d[d.default][col].iloc[0])
    var = d[((d.s_fit == s0) & (d.width <= 0.02 + 1e-12)) | ((d.width == w0) & (d.s_fit >= 0.15 - 1e-12))]
    return float(np.max(np.abs(np.concatenate([var[col], cubic[col]]) - ref)))


def summary(raw: pd.DataFrame, sys_table: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per estimator (columns as the snapshot table s2_contact_slope.csv plus the
    systematic spreads and the cost)."""
    t = systematics(raw) if sys_table is None else sys_table
    rows = []
    for est in ("flux", "time"):
        d = t[(t.estimator == est) & t.default].iloc[0]
        rows.append(dict(phi=0.097, method=f"in-kernel histogram ({est})", Z_sim=d.Z_fixed, Z_sim_err=d.Z_fixed_err,
                         Z_sim_sys=_spread(t, est, "Z_fixed"), Z_free=d.Z_free, Z_free_err=d.Z_free_err,
                         Z_free_sys=_spread(t, est, "Z_free"), g0_fit=d.g0_fit, g0_fit_err=d.g0_fit_err,
                         gc_virial=d.gc_virial, gc_virial_err=d.gc_virial_err, gc_theory=float(wg.contact_value(0.097)),
                         Z_AO=wg.z_ao(), Z_corr=wg.z_corr(), Z_theory=2.0, s_fit=d.s_fit, width=d.width,
                         runs=len(raw), events=int(raw["events"].sum()), sim_time=float(raw["sim_time"].sum()),
                         cpu_s=float(raw["cpu_s"].sum()), run_wall_s=float(raw["wall_time"].sum())
                         if "wall_time" in raw else float("nan")))
    return pd.DataFrame(rows)
