"""Block series of a measurement window: the observables per block, their means, honest
errors and the stationarity verdict (:mod:`wetgran.stats`).

A :class:`BlockRecorder` samples a :class:`~wetgran.md.Simulation`'s window averages at block
boundaries without resetting them (time averages times the window length are additive), so it
works beside any other use of the window (the ``md`` command's totals, GSD frames).  It only
reads the simulation; the caller advances it between :meth:`BlockRecorder.record` calls.

Observables (:data:`OBSERVABLES`): K, the time-averaged bridges per disc [-]; T_x = m<v_x^2>
[E_cb]; P, the pressure [E_cb/d^2]; P_xy, the shear stress (off-diagonal pressure tensor)
[E_cb/d^2]; lcf, the largest bridge cluster's fraction of the discs at the block's end [-]
(wet runs).  Times in [d sqrt(m/E_cb)].
"""
from __future__ import annotations

import math

import numpy as np

from .. import stats

OBSERVABLES = ("K", "T_x", "P", "P_xy", "lcf")
#: the observables' columns in a result row (md_run's names)
ROW_NAMES = {"K": "bridges_per_particle", "T_x": "temperature", "P": "pressure", "P_xy": "pressure_xy",
             "lcf": "largest_cluster_fraction"}


class BlockRecorder:
    """Cumulative window integrals at block boundaries; :meth:`summary` turns them into
    block means, means with honest errors and the drift/stationarity columns."""

    def __init__(self, sim, clusters: bool | None = None):
        self.sim = sim
        self.wet = not sim.dry
        self.clusters = self.wet if clusters is None else bool(clusters)
        self._rows = []
        self.record()

    def record(self) -> None:
        """Sample the window's integrals now (call at every block boundary)."""
        o = self.sim.observables()
        t = o["time_measured"]
        pt = o["pressure_tensor"]
        lcf = float("nan")
        if self.clusters:
            _, sizes = self.sim.clusters()
            lcf = float(sizes.max() / self.sim.n)
            self._sizes = sizes
        integ = (lambda x: x * t if t > 0 else 0.0)
        self._rows.append(dict(age=self.sim.time, t=t, K=integ(o["bridges_per_particle"]),
                               T_x=integ(o["temperature"]), P=integ(o["pressure"]), P_xy=integ(pt[0][1]),
                               K_end=o["bridges_per_particle_instant"], lcf=lcf,
                               formations=o["bridge_formations"], ruptures=o["ruptures"]))

    @property
    def cluster_sizes(self):
        """Sizes of the bridge clusters at the last :meth:`record` (None without clusters)."""
        return getattr(self, "_sizes", None)

    @property
    def n_blocks(self) -> int:
        return max(0, len(self._rows) - 1)

    def series(self) -> dict:
        """Per-block arrays: t_start, t_end (ages), and each of :data:`OBSERVABLES`, K_end."""
        r = self._rows
        if len(r) < 2:
            return {k: np.zeros(0) for k in ("t_start", "t_end", "K_end") + OBSERVABLES}
        t = np.array([x["t"] for x in r])
        dt = np.diff(t)
        out = {"t_start": np.array([x["age"] for x in r[:-1]]), "t_end": np.array([x["age"] for x in r[1:]]),
               "K_end": np.array([x["K_end"] for x in r[1:]]), "lcf": np.array([x["lcf"] for x in r[1:]])}
        with np.errstate(invalid="ignore", divide="ignore"):
            for k in ("K", "T_x", "P", "P_xy"):
                out[k] = np.where(dt > 0, np.diff([x[k] for x in r]) / dt, np.nan)
        return out

    def summary(self) -> dict:
        """Flat dict: ``{obs}_blocks`` (space-separated block means), ``block_t`` (mid-times),
        ``{obs}_honest_err`` (SEM x sqrt(g)), the :func:`wetgran.stats.stationarity` columns
        (``{obs}_drift``, ``{obs}_drift_sigma``, ``{obs}_g``, ``stationary``), the bridge
        balance ``K_balance``/``K_balance_sigma`` (wet), ``age_start`` and ``age`` (the
        window's start and end [time units]) and ``blocks``."""
        s = self.series()
        names = OBSERVABLES if self.wet else ("T_x", "P", "P_xy")
        if not self.clusters:
            names = tuple(n for n in names if n != "lcf")
        mid = 0.5 * (s["t_start"] + s["t_end"])
        out = {"blocks": self.n_blocks, "age_start": float(self._rows[0]["age"]),
               "age": float(self._rows[-1]["age"]), "block_t": stats.blocks_to_text(mid)}
        for k in names:
            out[f"{k}_blocks"] = stats.blocks_to_text(s[k])
            out[f"{k}_honest_err"] = stats.honest_error(s[k]) if s[k].size > 1 else float("nan")
        out.update(stats.stationarity(mid, {k: s[k] for k in names}))
        if self.wet:
            a, b = self._rows[0], self._rows[-1]
            dk, sig = stats.bridge_balance(b["formations"] - a["formations"], b["ruptures"] - a["ruptures"],
                                           self.sim.n, s["K_end"])
            out["K_balance"], out["K_balance_sigma"] = dk, sig
            if out["stationary"] is not None and math.isfinite(sig):
                out["stationary"] = bool(out["stationary"] and abs(sig) <= stats.STATIONARY_DRIFT_SIGMA)
        return out
