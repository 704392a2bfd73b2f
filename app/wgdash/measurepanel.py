"""The "Measure this state" controls of one session (in the live panel): budget, start,
cancel, progress, the session's table of measurements and its CSV download."""
from __future__ import annotations

import html
import io
import time

import panel as pn

from . import capacity, prebuild
from ._compat import TextHTML, label
from .doclock import under_lock
from .measure import Measurement, csv_text, table_html
from .simparams import SIM_DELTA, SIM_RATE

#: seconds between progress updates sent to the browser
PROGRESS_EVERY_S = 0.25


class MeasurePanel:
    def __init__(self, dash, live):
        self.dash, self.live = dash, live
        self.doc = pn.state.curdoc
        self.current = None
        self.slot = None
        self.measurements = []
        self._last_push = 0.0
        lo, hi = capacity.BUDGET_RANGE
        self.budget_w = pn.widgets.IntSlider(**label("time budget [s]"), start=lo, end=hi, step=5, value=20,
                                             css_classes=["wg-budget"], width=200)
        self.start_b = pn.widgets.Button(**label("Measure this state"), button_type="primary",
                                         css_classes=["wg-measure"], width=170)
        self.cancel_b = pn.widgets.Button(**label("Cancel"), button_type="danger", css_classes=["wg-cancel"],
                                          width=90, disabled=True)
        self.progress = pn.indicators.Progress(value=0, max=100, css_classes=["wg-progress"], sizing_mode="stretch_width",
                                              max_width=400, height=16)
        self.status = TextHTML(self._help(), css_classes=["wg-meas-status"], sizing_mode="stretch_width", height=48)
        self.table = pn.pane.HTML(table_html([]), css_classes=["wg-meas"], sizing_mode="stretch_width",
                                  stylesheets=["td, th { padding: 1px 6px; border-bottom: 1px solid #eee; }"])
        self.download = pn.widgets.FileDownload(callback=self.csv, filename="wetgran_measurements.csv",
                                                label="Download measurements (CSV)", css_classes=["wg-meas-download"],
                                                button_type="success", width=260)
        self.start_b.on_click(under_lock(lambda e: self.start()))
        self.cancel_b.on_click(under_lock(lambda e: self.cancel()))

    @staticmethod
    def _help():
        return ('<div style="font-size:0.85em">Runs the selected (φ, T, s_crit) with the constant-force bridge model '
                "(the converged staircase), a quarter of the budget to equilibrate, then block averages; the point "
                "with its error bars goes onto the isotherm, K(T) and P/P_dry plots.</div>")

    def layout(self):
        return pn.Column(pn.pane.Markdown("#### Measure this state"),
                         pn.FlexBox(self.budget_w, self.start_b, self.cancel_b, flex_wrap="wrap",
                                    sizing_mode="stretch_width"),
                         self.progress, self.status, self.table, self.download, sizing_mode="stretch_width",
                         css_classes=["wg-measure-panel"])

    # ------------------------------------------------------------------ run
    def params(self):
        kw, _ = self.live.params()
        n = min(max(int(kw["n"]), capacity.N_RANGE[0]), capacity.N_RANGE[1])
        return dict(kw, n=n, seed=len(self.measurements) + 1, delta=SIM_DELTA, thermostat_rate=SIM_RATE)

    def start(self):
        if self.current is not None:          # one measurement per session at a time
            return False
        self.slot = capacity.SIMULATIONS.acquire()
        if self.slot is None:
            self._say(capacity.busy_simulation_text(), error=True)
            return False
        conv = self.dash.values()[3]
        try:
            self.current = Measurement(self.params(), self.budget_w.value, conv, on_update=self._from_thread)
        except Exception as exc:  # noqa: BLE001
            self._release()
            self._say(f"could not start: {exc}", error=True)
            return False
        self.start_b.disabled, self.cancel_b.disabled = True, False
        self.progress.value = 0
        p = self.current.params
        self._say(f"measuring N = {p['n']}, φ = {p['phi']:.3f}, m⟨v_x²⟩ = {p['temperature']:.3f}, "
                  f"s_crit = {p['s_crit']:.3f} for {self.current.budget_s:.0f} s …")
        self.current.start()
        return True

    def cancel(self):
        if self.current is not None:
            self.current.cancel()

    def stop(self):
        """Session end: cancel the run and free its slot."""
        self.cancel()
        self._release()

    def _release(self):
        if self.slot is not None:
            capacity.SIMULATIONS.release(self.slot)
            self.slot = None

    def _from_thread(self, m):
        """Called in the worker thread: refresh the widgets on the session's event loop."""
        now = time.perf_counter()
        if m.state == "running" and now - self._last_push < PROGRESS_EVERY_S:
            return
        self._last_push = now
        doc = self.doc
        if doc is not None and getattr(doc, "session_context", None):
            try:
                doc.add_next_tick_callback(lambda: self._refresh(m))
            except Exception:  # noqa: BLE001 - the session is gone
                pass
        else:
            self._refresh(m)

    def _refresh(self, m):
        prebuild.touch()        # a running measurement: the figure pool's filler waits
        if m is not self.current:
            return
        self.progress.value = int(round(100 * m.progress))
        if m.state == "running":
            return
        self.current = None
        self._release()
        self.start_b.disabled, self.cancel_b.disabled = False, True
        if m.state == "done":
            self.measurements.append(m.result)
            del self.measurements[:-capacity.MAX_MEASUREMENTS]
            r = m.result
            self._say(f"done: P = {r['P']:.4g} ± {r['P_err']:.2g}, K = {r['K']:.4g} ± {r['K_err']:.2g}, "
                      f"m⟨v_x²⟩ = {r['T_x']:.4g} ({r['blocks']} blocks, {r['events']} events, {r['wall_s']:.0f} s); "
                      f"{r['stationary']} over ages {r['age_start']:.0f}–{r['md_time']:.0f}")
            self.table.object = table_html(self.measurements)
            self.dash.show_measurements(self.measurements)
        elif m.state == "cancelled":
            self.progress.value = 0
            self._say("cancelled; nothing was kept.")
        else:
            self._say(f"failed: {m.error}", error=True)

    def _say(self, text, error=False):
        color = "#b00020" if error else "#333"
        self.status.object = (f'<div class="wg-meas-msg" style="font-size:0.85em;color:{color}">'
                              f"{html.escape(text)}</div>")

    def csv(self):
        return io.StringIO(csv_text(self.measurements))
