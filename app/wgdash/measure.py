""""Measure this state": one constant-force MD run of the selected (φ, T, s_crit) in a worker
thread, with block averages, a wall-clock budget, progress and cancel.

:class:`Measurement` is the run (no Panel in it; the MD kernels release the GIL, so the
session's event loop keeps serving while it runs).  :class:`MeasurePanel` holds one
session's widgets, its list of measurements (a table and a CSV) and hands the points to
the plots.  One measurement per session at a time, and each takes one of the server's
simulation slots (``capacity.SIMULATIONS``).
"""
from __future__ import annotations

import html
import io
import math
import threading
import time

import numpy as np

import wetgran as wg

from . import capacity

#: the first EQUIL_FRACTION of the budget equilibrates (not measured)
EQUIL_FRACTION = 0.25
#: measured blocks (the error bar is the standard error of their means times sqrt(g); the
#: drift of the block means decides whether the window was stationary: wetgran.stats)
BLOCKS = 10
#: target wall time of one engine call [s] (how often cancel and the budget are checked)
CHUNK_S = 0.1
#: CSV and table columns of a measurement
FIELDS = ("phi", "s_crit", "convention", "T_target_x", "T_x", "T_x_err", "T_sum", "T_sum_err", "P", "P_err", "K",
          "K_err", "P_dry", "N", "n_steps", "bridge", "thermostat_rate", "seed", "blocks", "events", "age_start", "md_time",
          "K_drift_sigma", "T_x_drift_sigma", "P_drift_sigma", "stationary", "wall_s", "status")


class Measurement:
    """Run ``Simulation(**params, bridge="constant-force")`` for ``budget_s`` wall seconds.

    ``progress`` (0..1), ``state`` ("running", "done", "cancelled", "failed") and, when
    done, ``result`` (a dict of FIELDS) are read by the session; ``cancel()`` stops it at
    the next engine call.  ``on_update(self)`` is called from the worker thread."""

    def __init__(self, params, budget_s, convention, on_update=None, simulation=None, blocks=BLOCKS):
        lo, hi = capacity.BUDGET_RANGE
        self.budget_s = float(min(max(budget_s, lo), hi)) if simulation is None else float(budget_s)
        self.params, self.convention, self.blocks = dict(params), convention, int(blocks)
        self.on_update = on_update or (lambda m: None)
        self._factory = simulation
        self.progress, self.state, self.result, self.error = 0.0, "running", None, ""
        self._cancel = threading.Event()
        self.thread = threading.Thread(target=self._run, name="wgdash-measure", daemon=True)

    def start(self):
        self.thread.start()
        return self

    def cancel(self):
        self._cancel.set()

    def _advance_for(self, sim, seconds, t_start, span):
        """Advance ``sim`` for ``seconds`` of wall time in short calls; False if cancelled."""
        dt, t_end = 0.05, time.perf_counter() + seconds
        while True:
            now = time.perf_counter()
            if now >= t_end:
                return True
            if self._cancel.is_set():
                return False
            t0 = time.perf_counter()
            sim.advance(dt)
            el = max(time.perf_counter() - t0, 1e-4)
            dt = min(max(dt * min(max(CHUNK_S / el, 0.5), 2.0), 1e-3), 50.0)
            self.progress = min(1.0, (time.perf_counter() - t_start) / span)
            self.on_update(self)

    def _run(self):
        t_start = time.perf_counter()
        try:
            if self._factory is None:
                from wetgran.md import Simulation
                sim = Simulation(**self.params, bridge="constant-force")
            else:
                sim = self._factory(**self.params)
            left = self.budget_s - (time.perf_counter() - t_start)
            span = max(left, 1e-3)
            t_run = time.perf_counter()
            if not self._advance_for(sim, EQUIL_FRACTION * left, t_run, span):
                return self._finish("cancelled")
            sim.reset_measurements()
            from wetgran.md import BlockRecorder
            rec = BlockRecorder(sim)
            for b in range(self.blocks):
                block = (self.budget_s - (time.perf_counter() - t_start)) / (self.blocks - b)
                if not self._advance_for(sim, block, t_run, span):
                    return self._finish("cancelled")
                rec.record()
            self.result = self._summary(sim, rec, time.perf_counter() - t_start)
            self._finish("done")
        except Exception as exc:  # noqa: BLE001 - reported to the session, never raised into the loop
            self.error = f"{type(exc).__name__}: {exc}"
            self._finish("failed")

    def _finish(self, state):
        self.state = state
        if state == "done":
            self.progress = 1.0
        self.on_update(self)

    def _summary(self, sim, rec, wall):
        """The window's means, honest errors (SEM x sqrt(g)) and stationarity
        (:meth:`wetgran.md.blocks.BlockRecorder.summary`)."""
        o = sim.observables()
        st = rec.summary()
        p = self.params
        num = lambda k: float(st[k]) if st.get(k) is not None else float("nan")  # noqa: E731
        out = {"phi": float(sim.phi), "s_crit": float(sim.s_crit), "convention": self.convention,
               "T_target_x": float(p.get("temperature", float("nan"))),
               "T_x": float(o["temperature"]), "T_x_err": num("T_x_honest_err"),
               "T_sum": float(o["temperature_sum"]), "T_sum_err": 2 * num("T_x_honest_err"),
               "P": float(o["pressure"]), "P_err": num("P_honest_err"),
               "K": float(o["bridges_per_particle"]), "K_err": num("K_honest_err"),
               "N": int(sim.n), "n_steps": int(sim.n_steps), "bridge": str(sim.bridge), "seed": int(p.get("seed", 0)),
               "thermostat_rate": float(p.get("thermostat_rate", 1.0)),
               "blocks": int(st["blocks"]), "events": int(o["events"]),
               "age_start": float(st["age_start"]), "md_time": float(sim.time),
               "K_drift_sigma": num("K_drift_sigma"), "T_x_drift_sigma": num("T_x_drift_sigma"),
               "P_drift_sigma": num("P_drift_sigma"), "stationary": stationarity_word(st["stationary"]),
               "wall_s": round(wall, 2), "status": "done"}
        out["P_dry"] = float(wg.pressure_dry(out["phi"], wg.reading(self.convention).theory_temperature(
            out["T_x"], out["T_sum"])))
        return out


def stationarity_word(verdict) -> str:
    """The verdict of :func:`wetgran.stats.stationarity` in the app's words."""
    return {True: "stationary", False: "ageing"}.get(verdict, "untested")


def plot_row(m, convention):
    """A measurement as a plotted point under ``convention`` (the theory's T: T_x for
    'literal', T_sum for 'per-dof'); None for a missing value."""
    rd = wg.reading(convention)
    T, Te = rd.theory_temperature(m["T_x"], m["T_sum"]), rd.theory_temperature(m["T_x_err"], m["T_sum_err"])
    pdry = float(wg.pressure_dry(m["phi"], T))
    fin = lambda v: v if v is not None and math.isfinite(v) else 0.0  # noqa: E731
    return {"phi": m["phi"], "P": m["P"], "P_err": fin(m["P_err"]), "T": T, "T_err": fin(Te), "K": m["K"],
            "K_err": fin(m["K_err"]), "ratio": m["P"] / pdry if pdry > 0 else None,
            "ratio_err": fin(m["P_err"]) / pdry if pdry > 0 else 0.0, "N": str(m["N"]),
            "n_steps": str(m["n_steps"]), "rate": f"{m['thermostat_rate']:g}",
            "seeds": str(m["seed"]), "events": str(m["events"]),
            "age": f"{m['age_start']:.0f}-{m['md_time']:.0f}", "stationarity": m.get("stationary", "untested")}


def csv_text(measurements):
    out = io.StringIO()
    out.write("# wetgran dashboard: this session's MD measurements (constant-force bridges; T_x = m<v_x^2>, "
              "T_sum = m<v.v>; errors: standard error over blocks x sqrt(statistical inefficiency); "
              "age_start-md_time: the measured window's ages; stationary: drift of the block means within "
              "3 of its errors, else ageing); units d=1, E_cb=1\n")
    out.write(",".join(FIELDS) + "\n")
    for m in measurements:
        out.write(",".join(f"{m[k]:.8g}" if isinstance(m.get(k), float) else str(m.get(k, "")) for k in FIELDS) + "\n")
    return out.getvalue()


def table_html(measurements):
    if not measurements:
        return "<i>No measurements yet in this session.</i>"
    def pm(v, e):
        return f"{v:.4g} ± {e:.2g}" if e is not None and math.isfinite(e) else f"{v:.4g}"
    rows = "".join(
        f"<tr><td>{i + 1}</td><td>{m['phi']:.3f}</td><td>{m['s_crit']:.3f}</td><td>{pm(m['T_x'], m['T_x_err'])}</td>"
        f"<td>{pm(m['P'], m['P_err'])}</td><td>{pm(m['K'], m['K_err'])}</td><td>{m['N']}</td>"
        f"<td>{m['n_steps']}</td><td>{m['blocks']}</td>"
        f"<td>{m.get('age_start', 0):.0f}–{m.get('md_time', 0):.0f}</td><td>{html.escape(str(m.get('stationary', '')))}</td>"
        f"<td>{m['wall_s']:.0f}</td></tr>"
        for i, m in enumerate(measurements))
    return ('<table class="wg-meas-table" style="border-collapse:collapse;font-size:0.85em">'
            "<thead><tr><th>#</th><th>φ</th><th>s_crit</th><th>m⟨v_x²⟩</th><th>P</th><th>K</th><th>N</th>"
            "<th>n_steps</th><th>blocks</th><th>age</th><th>verdict</th><th>wall s</th></tr></thead><tbody>" + rows + "</tbody></table>"
            + f'<div style="font-size:0.8em;color:#555">{html.escape(str(len(measurements)))} kept '
            f"(at most {capacity.MAX_MEASUREMENTS}).</div>")
