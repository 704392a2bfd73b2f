"""Analysis of a configuration, apart from the dynamics (compute objects, as in freud).

Each class is built with its parameters, then ``compute(sim)`` reads the current configuration
of a :class:`wetgran.md.Simulation` (never advancing it, never drawing a random number) and
exposes read-only results; ``compute(sim, reset=False)`` adds the configuration to those already
accumulated (a time average over configurations the caller advances between).  ``to_dict()``
gives the results as a row of plain numbers and lists.

* :class:`Clusters`: connected components of the bridge graph (:mod:`wetgran.md.clusters`);
* :class:`Hexatic`: psi_6 per disc and the global |Psi_6| (:mod:`wetgran.md.hexatic`, freud);
* :class:`PairCorrelation`: near-contact g(s) of the surface separation s, normalised by the exact
  ideal-gas pair count of each shell;
* :class:`SlabProfile`: the packing-fraction profile phi(x) across a slab box in the slab's frame
  (its centre the circular mean of the disc areas' x), with the two-interface tanh fit;
* :class:`SubboxDensity`: moments of the sub-box packing fraction and its Binder cumulant.

Units: d = 1 (lengths), packing fractions and orders dimensionless [-].
"""
from __future__ import annotations

import math

import numpy as np


def _need(obj, name):
    v = getattr(obj, name)
    if v is None:
        raise AttributeError(f"{type(obj).__name__}: call compute() first")
    return v


class Clusters:
    """Connected components of the bridge graph, labelled in the order of their smallest disc index."""

    def __init__(self):
        self._labels = self._sizes = None

    def compute(self, sim) -> "Clusters":
        from .clusters import component_labels
        self._labels, self._sizes = component_labels(sim._st.bpart)
        self._labels.flags.writeable = False
        self._sizes.flags.writeable = False
        return self

    labels = property(lambda s: _need(s, "_labels"), doc="cluster label of each disc, shape (N,) [-]")
    sizes = property(lambda s: _need(s, "_sizes"), doc="discs in each cluster, shape (n_clusters,) [-]")

    @property
    def num_clusters(self) -> int:
        return int(self.sizes.size)

    @property
    def largest_fraction(self) -> float:
        """Discs in the largest cluster over N [-]."""
        return float(self.sizes.max() / self.labels.size) if self.labels.size else math.nan

    def to_dict(self) -> dict:
        return {"num_clusters": self.num_clusters, "largest_cluster_fraction": self.largest_fraction}


class Hexatic:
    """psi_6,j = (1/6) sum_k exp(6 i theta_jk) over the 6 nearest neighbours, and |<psi_6,j>|."""

    def __init__(self):
        self._psi = None

    def compute(self, sim) -> "Hexatic":
        from .hexatic import particle_psi6
        Lx, Ly = sim.box
        self._psi = np.asarray(particle_psi6(sim._st.pos, float(Lx), float(Ly)))
        self._psi.flags.writeable = False
        return self

    particle_order = property(lambda s: _need(s, "_psi"), doc="psi_6,j of each disc (complex, shape (N,)) [-]")

    @property
    def order(self) -> float:
        """Global |Psi_6| = |<psi_6,j>| [-]."""
        return float(abs(np.mean(self.particle_order)))

    def to_dict(self) -> dict:
        return {"psi6": self.order}


class PairCorrelation:
    """Near-contact pair correlation g(s), s = r - (d_i + d_j)/2 [d], in ``bins`` bins up to ``s_max``."""

    def __init__(self, s_max: float = 0.5, bins: int = 50):
        if not (isinstance(s_max, (int, float)) and math.isfinite(s_max) and s_max > 0):
            raise ValueError(f"s_max must be a number in (0, inf), got {s_max!r}")
        if not (isinstance(bins, (int, np.integer)) and not isinstance(bins, bool) and bins >= 1):
            raise ValueError(f"bins must be an integer >= 1, got {bins!r}")
        self._edges = np.linspace(0.0, float(s_max), int(bins) + 1)
        self._counts = None
        self._ideal = None
        self._frames = 0
        self._key = None

    def compute(self, sim, reset: bool = True) -> "PairCorrelation":
        _, s = sim._near_pairs(float(self._edges[-1]))
        counts = np.histogram(s, bins=self._edges)[0].astype(float)
        n = sim.n
        Lx, Ly = sim.box
        sc = self.bin_centers
        # sum over ordered pairs i != j of 2 pi (sigma_ij + s) ds / A, halved for unordered
        sum_sig = (n - 1) * float(np.sum(sim._st.diam))
        ideal = np.pi * np.diff(self._edges) / (Lx * Ly) * (n * (n - 1) * sc + sum_sig)
        if reset or self._counts is None or self._key != (n, Lx, Ly):
            self._counts, self._ideal, self._frames, self._key = counts, ideal, 1, (n, Lx, Ly)
        else:               # (same N and box: the ideal count of one frame, times the frames)
            self._counts = self._counts + counts
            self._frames += 1
        return self

    @property
    def bin_edges(self) -> np.ndarray:
        return self._edges.copy()

    @property
    def bin_centers(self) -> np.ndarray:
        return 0.5 * (self._edges[1:] + self._edges[:-1])

    counts = property(lambda s: _need(s, "_counts").copy(), doc="pairs counted in each bin, all frames [-]")
    frames = property(lambda s: s._frames, doc="configurations accumulated [-]")

    @property
    def g(self) -> np.ndarray:
        """g(s) [-] of the accumulated configurations."""
        return _need(self, "_counts") / (self._ideal * self._frames)

    def to_dict(self) -> dict:
        return {"s": self.bin_centers.tolist(), "g": self.g.tolist(), "frames": self.frames}


def slab_centre(x, w, Lx):
    """Centre [d] of the densest region: the circular mean of the weights ``w`` at ``x`` in a
    periodic length ``Lx`` (a uniform gas adds nothing to it)."""
    th = 2 * np.pi * x / Lx
    c = np.sum(w * np.cos(th))
    s = np.sum(w * np.sin(th))
    return (math.atan2(s, c) % (2 * np.pi)) * Lx / (2 * np.pi)


def tanh_profile(x, pg, pd, h, xi, c):
    """Two-interface profile: gas ``pg`` [-], dense ``pd`` [-] between c - h and c + h [d], width xi [d]."""
    return pg + 0.5 * (pd - pg) * (np.tanh((x - (c - h)) / xi) - np.tanh((x - (c + h)) / xi))


def fit_tanh_profile(xc, phi, Lx, p0=None):
    """Least-squares fit of :func:`tanh_profile`; (pg, pd, h, xi, c) or None."""
    from scipy.optimize import curve_fit
    p0 = [float(np.min(phi)), float(np.max(phi)), Lx / 4, 1.5, Lx / 2] if p0 is None else list(p0)
    lo = np.array([0, 0, 0.5, 0.05, Lx / 2 - Lx / 4])
    hi = np.array([0.95, 0.95, Lx / 2, Lx / 4, Lx / 2 + Lx / 4])
    p0 = np.clip(np.asarray(p0, float), lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))
    try:
        popt, _ = curve_fit(tanh_profile, xc, phi, p0=p0, maxfev=20000, bounds=(lo, hi))
        return popt
    except (RuntimeError, ValueError):
        return None


class SlabProfile:
    """phi(x) across the box in the slab's frame (slab centre moved to Lx/2), bins ~``bin_width`` [d]."""

    def __init__(self, bin_width: float = 1.0):
        if not (isinstance(bin_width, (int, float)) and math.isfinite(bin_width) and bin_width > 0):
            raise ValueError(f"bin_width must be a number in (0, inf), got {bin_width!r}")
        self._bw = float(bin_width)
        self._area = None
        self._frames = 0
        self._centre = self._bins = None
        self._box = None

    def bins_for(self, Lx: float) -> int:
        """Bins across a box of length ``Lx`` [d] (at least 8; the width rounded to divide Lx)."""
        return max(8, int(round(Lx / self._bw)))

    def compute(self, sim, reset: bool = True) -> "SlabProfile":
        st = sim._st
        Lx, Ly = sim.box
        nb = self.bins_for(Lx)
        area_i = np.pi * st.diam**2 / 4.0
        x = np.mod(st.pos[:, 0], Lx)
        c = slab_centre(x, area_i, Lx)
        xs = np.mod(x - c + Lx / 2, Lx)
        ib = np.minimum((xs / Lx * nb).astype(np.int64), nb - 1)
        area = np.bincount(ib, weights=area_i, minlength=nb)
        if reset or self._area is None or self._box != (Lx, Ly):
            self._area, self._frames, self._box = area, 1, (Lx, Ly)
        else:
            self._area = self._area + area
            self._frames += 1
        self._centre, self._bins = c, ib
        self._bins.flags.writeable = False
        return self

    centre = property(lambda s: _need(s, "_centre"), doc="slab centre of the last configuration, lab frame [d]")
    bin_index = property(lambda s: _need(s, "_bins"), doc="each disc's bin (slab frame) in the last configuration [-]")
    frames = property(lambda s: s._frames, doc="configurations accumulated [-]")

    @property
    def x(self) -> np.ndarray:
        """Bin centres across the box in the slab's frame [d]."""
        Lx = _need(self, "_box")[0]
        edges = np.linspace(0.0, Lx, self.bins_for(Lx) + 1)
        return 0.5 * (edges[1:] + edges[:-1])

    @property
    def area(self) -> np.ndarray:
        """Disc area in each bin, summed over the accumulated configurations [d^2]."""
        return _need(self, "_area").copy()

    @property
    def phi(self) -> np.ndarray:
        """Mean packing fraction of each bin over the accumulated configurations [-]."""
        Lx, Ly = _need(self, "_box")
        return self._area / (self._frames * Ly * Lx / self.bins_for(Lx))

    def fit(self) -> dict:
        """The two-interface tanh fit of :attr:`phi`: phi_gas, phi_dense [-], half_width, width, centre
        [d]; NaN where it fails."""
        p = fit_tanh_profile(self.x, self.phi, _need(self, "_box")[0])
        keys = ("phi_gas", "phi_dense", "half_width", "width", "centre")
        return dict(zip(keys, (math.nan,) * 5 if p is None else (float(v) for v in p)))

    def to_dict(self) -> dict:
        return {"x": self.x.tolist(), "phi": self.phi.tolist(), "frames": self.frames, **self.fit()}


class SubboxDensity:
    """Sub-box packing fractions of a box cut into d x d squares for each d of ``divisions``:
    per division the count, sum m^2 and sum m^4 of m = phi_sub - <phi_sub> over the accumulated
    configurations, and the cumulant U = 1 - <m^4> / (3 <m^2>^2)."""

    def __init__(self, divisions=(4, 8)):
        divisions = tuple(divisions)
        if not divisions or not all(isinstance(d, (int, np.integer)) and not isinstance(d, bool) and d >= 2
                                    for d in divisions):
            raise ValueError(f"divisions must be integers >= 2, got {divisions!r}")
        self._div = tuple(int(d) for d in divisions)
        self._mom = None
        self._box = None

    def compute(self, sim, reset: bool = True) -> "SubboxDensity":
        st = sim._st
        Lx, Ly = sim.box
        area_i = np.pi * st.diam**2 / 4.0
        if reset or self._mom is None:
            self._mom = {d: np.zeros(3) for d in self._div}
        self._box = (Lx, Ly)
        x = np.mod(st.pos[:, 0], Lx)
        y = np.mod(st.pos[:, 1], Ly)
        for d in self._div:
            ix = np.minimum((x / Lx * d).astype(np.int64), d - 1)
            iy = np.minimum((y / Ly * d).astype(np.int64), d - 1)
            phi_s = np.bincount(ix * d + iy, weights=area_i, minlength=d * d) / (Lx * Ly / (d * d))
            m = phi_s - phi_s.mean()
            self._mom[d] += (m.size, np.sum(m**2), np.sum(m**4))
        return self

    divisions = property(lambda s: s._div)

    @property
    def sizes(self) -> list:
        """Sub-box side of each division [d]."""
        return [_need(self, "_box")[0] / d for d in self._div]

    @property
    def m2(self) -> list:
        """<m^2> of each division [-]."""
        return [float(_need(self, "_mom")[d][1] / self._mom[d][0]) for d in self._div]

    @property
    def cumulant(self) -> list:
        """U = 1 - <m^4> / (3 <m^2>^2) of each division [-]."""
        out = []
        for d in self._div:
            c, s2, s4 = _need(self, "_mom")[d]
            m2 = s2 / c
            out.append(float(1.0 - (s4 / c) / (3.0 * m2 * m2)))
        return out

    def to_dict(self) -> dict:
        return {"sizes": self.sizes, "m2": self.m2, "cumulant": self.cumulant}
