"""One browser session of the wetgran dashboard (built fresh by ``create_app``)."""
from __future__ import annotations

import html
import io
import math
import os
import sys
import time

import numpy as np
import panel as pn

import wetgran as wg

from . import prebuild, reading, responsive, workarounds
from . import theory as th
from ._compat import LABEL, TextHTML, label  # noqa: F401
from .doclock import under_lock
from .closeup import CloseupPlot
from .plots import FAMILY_COLORS

TABLE_CSS = """
table { border-collapse: collapse; }
td, th { padding: 1px 8px; border-bottom: 1px solid #eee; }
td.wg-val { text-align: right; font-family: monospace; }
"""
_PROFILE = bool(os.environ.get("WGDASH_PROFILE"))
#: the two views of the isotherms (plot 1), switched by ``Dashboard.iso_view``
ISO_VIEWS = ("full view (log P)", "close-up of the loop (linear)")

UNITS = {
    "phi": ("φ", "-", "packing fraction"),
    "temperature": ("T", "E_cb", "granular temperature"),
    "s_crit": ("s_crit", "d", "bridge rupture length"),
    "convention": ("", "", "temperature convention"),
    "self_consistent": ("", "", "self-consistent K (appendix)"),
    "g_c": ("g_c", "-", "dry contact value"),
    "K_sites": ("K_sites", "-", "bridge sites per particle"),
    "K": ("K", "-", "bridges per particle"),
    "K_frozen": ("K_frozen", "-", "bridges per particle in frozen clusters"),
    "g_c_wet": ("g_c^wet", "-", "wet contact value"),
    "n_free": ("n_free", "1/d²", "number density of the free fluid"),
    "n_frozen": ("n_frozen", "1/d²", "number density of the frozen fluid"),
    "pressure": ("P", "E_cb/d²", "pressure"),
    "pressure_dry": ("P_dry", "E_cb/d²", "dry hard-disc pressure"),
    "pressure_ideal": ("P_ideal", "E_cb/d²", "ideal-gas pressure n T"),
    "pressure_ratio": ("P/P_dry", "-", "wet over dry pressure"),
}


def _fmt(v):
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, str):
        return html.escape(v)
    if v is None:
        return "–"
    v = float(v)
    if not math.isfinite(v):
        return "–"
    return f"{v:.6g}"


def _arr(a):
    return np.ascontiguousarray(np.asarray(a, dtype=float))


def _rounded(value, step):
    """``value`` rounded to the slider ``step``'s decimals, or None when it is no number."""
    try:
        return round(float(value), max(0, -math.floor(math.log10(step))))
    except (TypeError, ValueError, OverflowError):
        return None


def _query_rounded(loc, values):
    """Write ``values`` ({key: (value, step)}) into the URL's query at their steps' precision,
    in one change of the URL, and only where the URL differs."""
    new = {}
    for key, (value, step) in values.items():
        v = _rounded(value, step)
        if v is not None and loc.query_params.get(key) != v:
            new[key] = repr(v)
    if not new:
        return
    # not read back into the synced widgets (workarounds: query_write_unsynced)
    workarounds.apply("query_write_unsynced", loc, new)


class Dashboard:
    """Widgets, figures and callbacks of one session.  No state is shared with other
    sessions except the read-only caches of :mod:`theory`."""

    def __init__(self, args=None):
        args = args or {}
        self.doc = pn.state.curdoc
        s0, t0, p0, msg = th.clamp_state(args.get("s_crit", 0.07), args.get("T", 0.3),
                                         args.get("phi", 0.8))
        conv0 = reading.convention_or_default(args.get("convention", reading.DEFAULT_CONVENTION))
        sc0 = str(args.get("self_consistent", "false")).lower() in ("true", "1", "yes")
        self.s_w = pn.widgets.FloatSlider(**label("s_crit [d] (rupture length)"), start=th.S_RANGE[0],
                                          end=th.S_RANGE[1], step=th.S_STEP, value=s0, format="0.000",
                                          css_classes=["wg-slider-s"], sizing_mode="stretch_width")
        self.T_w = pn.widgets.FloatSlider(**label("T [E_cb] (granular temperature)"), start=th.T_RANGE[0],
                                          end=th.T_RANGE[1], step=th.T_STEP, value=t0, format="0.000",
                                          css_classes=["wg-slider-T"], sizing_mode="stretch_width")
        self.phi_w = pn.widgets.FloatSlider(**label("φ (packing fraction)"), start=th.phi_lower(s0),
                                            end=th.PHI_RANGE[1], step=th.PHI_STEP, value=p0, format="0.000",
                                            css_classes=["wg-slider-phi"], sizing_mode="stretch_width")
        self.conv_w = pn.widgets.RadioButtonGroup(**label("convention"), options=["per-dof", "literal"],
                                                  value=conv0, css_classes=["wg-convention"],
                                                  button_type="primary", button_style="outline",
                                                  sizing_mode="stretch_width")
        self.sc_w = pn.widgets.Checkbox(**label("self-consistent K (appendix)"), value=sc0,
                                        css_classes=["wg-selfconsistent"])
        self.T_fine = pn.widgets.FloatInput(**label("T exact"), value=t0, step=0.001, start=th.T_RANGE[0],
                                            end=th.T_RANGE[1], format="0.000", width=110,
                                            css_classes=["wg-T-input"])
        self.notice = TextHTML(self._notice_html(msg), css_classes=["wg-notice"], height=60,
                                   sizing_mode="stretch_width")
        self.download = pn.widgets.FileDownload(callback=self.csv, filename="wetgran_curves.csv",
                                                label="Download shown curves (CSV)", button_type="success",
                                                css_classes=["wg-download"], sizing_mode="stretch_width")
        self.plots, self.simlayer = prebuild.take()     # figures built ahead (prebuild.py)
        responsive.fit_on_change(self.plots.figs.values())
        self.sim_w = pn.widgets.Checkbox(**label("show simulation (constant-force MD)"), value=True,
                                         css_classes=["wg-show-sim"])
        self.sim_w.param.watch(under_lock(lambda e: self.simlayer.set_shown(e.new)), "value")
        self.readout = TextHTML("", css_classes=["wg-readout"], sizing_mode="stretch_width", height=400,
                                    stylesheets=[TABLE_CSS])
        # text-only updates, as tall as their text: on a narrow window a header line wraps and
        # pushes what follows down (it is neither cut nor drawn over the next line)
        self.phase_info = TextHTML("", css_classes=["wg-phase-info"], sizing_mode="stretch_width", min_height=24)
        self.reading_info = TextHTML(reading.header_html(conv0), css_classes=["wg-reading-info"],
                                     sizing_mode="stretch_width", min_height=24)
        self._keys = {}
        self._curves = {}
        self._phase_pending = None
        self._cl_shown = None
        self._cl_waiting = set()
        self.updates = 0
        names = ("isotherms", "phase", "ks_T", "ratio", "ks_phi", "critical_line", "gab")
        self.panes = {k: pn.pane.Bokeh(self.plots.figs[k], sizing_mode="stretch_width",
                                       css_classes=[f"wg-plot-{k}"]) for k in names}
        # plot 1 is switchable with the close-up of the loop (linear axes); the close-up figure is
        # built when it is first shown (fewer models in the first view: a faster first render)
        self.closeup = None
        self.panes["closeup"] = pn.Column(sizing_mode="stretch_width", css_classes=["wg-closeup-slot"])
        self.iso_view = pn.widgets.RadioButtonGroup(options=list(ISO_VIEWS), value=ISO_VIEWS[0],
                                                    css_classes=["wg-iso-view"], button_type="primary",
                                                    button_style="outline")
        self.iso_view.param.watch(under_lock(self._on_iso_view), "value")
        self._cu_T = None
        for w in (self.s_w, self.T_w, self.phi_w, self.conv_w, self.sc_w, self.T_fine, self.sim_w):
            # Panel waits 50 ms for more events by default; one key press is one event
            workarounds.apply("undebounced_widgets", w)
        # first of all: Panel's sliders and selector take any value the URL gives them (the bounds
        # only bind the browser's handle), so a value out of the domain is clamped at once
        for w in (self.s_w, self.T_w, self.phi_w, self.conv_w):
            w.param.watch(self._keep_in_domain, "value")
        self.s_w.param.watch(self._on_s, "value")
        for w in (self.s_w, self.T_w, self.phi_w):
            w.param.watch(lambda e: self.request(coarse=True), "value")
            w.param.watch(lambda e: self.request(coarse=False), "value_throttled")
        self.T_w.param.watch(lambda e: setattr(self.T_fine, "value", e.new)
                             if self.T_w.start <= e.new <= self.T_w.end else None, "value")
        self.T_fine.param.watch(self._on_T_fine, "value")
        self.conv_w.param.watch(lambda e: self.request(coarse=False), "value")
        self.conv_w.param.watch(lambda e: setattr(self.reading_info, "object",
                                                           reading.header_html(reading.convention_or_default(e.new))), "value")
        self.sc_w.param.watch(lambda e: self.request(coarse=False), "value")
        self._pending = None
        self.update(coarse=False)

    def request(self, coarse):
        """Coalesce the events of one interaction into one update on the next tick.

        A key press or a click on the track sends ``value`` and then ``value_throttled``
        (two messages, ~15 ms apart on the server); a drag sends a burst of ``value``.  The
        first gives a coarse update at once; the refined one that follows sends only what
        differs (``_set`` compares keys), which for T and φ is nothing, and for s_crit only
        the refined phase data when they were not computed before."""
        if self.doc is None or not getattr(self.doc, "session_context", None):
            self.update(coarse)
            return
        if self._pending is None:
            self._pending = coarse
            self.doc.add_next_tick_callback(self._flush)
        else:
            self._pending = self._pending and coarse

    def _flush(self):
        coarse, self._pending = self._pending, None
        if coarse is not None:
            self.update(coarse)

    # ------------------------------------------------------------------ widgets
    @property
    def closeup_shown(self):
        return self.iso_view.value == ISO_VIEWS[1]

    def _build_closeup(self):
        """The close-up figure, on first use."""
        if self.closeup is None:
            self.closeup = CloseupPlot()
            # (the figures' own `visible` is switched: setting it on a Bokeh pane raises a TypeError
            # about 'Bokeh.stylesheets' in Panel 1.9)
            self.closeup.fig.visible = False
            responsive.fit_on_change([self.closeup.fig])
            self.panes["closeup"].objects = [pn.pane.Bokeh(self.closeup.fig, sizing_mode="stretch_width",
                                                           css_classes=["wg-plot-closeup"])]
        return self.closeup

    def _on_iso_view(self, event):
        shown = self.closeup_shown
        if shown and self.closeup is None:
            self._build_closeup()
            if self.doc is not None and getattr(self.doc, "session_context", None):
                # the browser must know the new figure before its first change: the switch
                # itself goes in the next tick (else BokehJS: "reference ... isn't known")
                self.doc.add_next_tick_callback(lambda: self._on_iso_view(None))
                return
        self.plots.figs["isotherms"].visible = not shown
        if self.closeup is not None:
            self.closeup.fig.visible = shown
        if shown:
            self.update(coarse=False)

    @staticmethod
    def _notice_html(msg):
        return f'<div class="wg-clamp" style="color:#b00020;font-size:0.85em">{html.escape(msg)}</div>' if msg else ""

    def _keep_in_domain(self, event):
        w = event.obj
        if w.value is not event.new and not w.value == event.new:
            return   # already set back to its last good value (capacity.guard_widgets: a forged value)
        if w is self.conv_w:
            conv = reading.convention_or_default(event.new)
            if conv != event.new:
                w.value = conv
            return
        try:
            v = float(event.new)
        except (TypeError, ValueError):
            v = float(event.old)
        v = min(max(v, w.start), w.end) if math.isfinite(v) else float(event.old)
        if v != event.new:
            w.value = v
            self.request(coarse=False)
            s, t, p, msg = th.clamp_state(float(event.new) if w is self.s_w else self.s_w.value,
                                          float(event.new) if w is self.T_w else self.T_w.value,
                                          float(event.new) if w is self.phi_w else self.phi_w.value)
            self.notice.object = self._notice_html(msg or f"{w.name} clamped to {v:g}")

    def _on_s(self, event):
        if not (self.s_w.start <= event.new <= self.s_w.end):
            return           # out of the domain: _keep_in_domain has set it back (a new event)
        lo = th.phi_lower(th.snap(event.new, th.S_STEP, *th.S_RANGE))
        msg = ""
        if self.phi_w.value < lo:
            msg = (f"φ raised to {lo:.3f}: below φ_min(s_crit = {event.new:.3f}) = {float(wg.phi_min(event.new)):.4f} "
                   "K_sites exceeds 6 and the theory does not apply.")
            self.phi_w.param.update(start=lo, value=lo)
        else:
            self.phi_w.start = lo
        self.notice.object = self._notice_html(msg) if msg else (
            f'<div style="font-size:0.8em;color:#555">φ ≥ φ_min(s_crit) = {lo:.3f}</div>')

    def _on_T_fine(self, event):
        v = th.snap(event.new, th.T_STEP, *th.T_RANGE)
        if abs(v - self.T_w.value) > 1e-12:
            self.T_w.param.update(value=v, value_throttled=v)

    def values(self):
        s = th.snap(self.s_w.value, th.S_STEP, *th.S_RANGE)
        T = th.snap(self.T_w.value, th.T_STEP, *th.T_RANGE)
        phi = th.snap(self.phi_w.value, th.PHI_STEP, th.phi_lower(s), th.PHI_RANGE[1])
        return s, T, phi, reading.convention_or_default(self.conv_w.value), bool(self.sc_w.value)

    def sync_location(self):
        loc = pn.state.location
        if loc is None:
            return
        ignore = lambda mapped: None  # noqa: E731  (values were validated before syncing)
        loc.sync(self.conv_w, {"value": "convention"}, on_error=ignore)
        loc.sync(self.sc_w, {"value": "self_consistent"}, on_error=ignore)
        # The sliders are written into the URL at their steps' precision, by these watchers
        # alone (no ``sync``: it would write the browser's float sums, 0.3 + 5 x 0.001 =
        # 0.30500000000000005, and each write is a history entry of the browser).  The URL is
        # read into them once, when the session starts (app._args, clamped by the Dashboard).
        sliders = {"s_crit": (self.s_w, th.S_STEP), "T": (self.T_w, th.T_STEP), "phi": (self.phi_w, th.PHI_STEP)}
        _query_rounded(loc, {k: (w.value, step) for k, (w, step) in sliders.items()})
        for key, (w, step) in sliders.items():
            w.param.watch(lambda e, key=key, step=step: _query_rounded(loc, {key: (e.new, step)}), "value")

    # ------------------------------------------------------------------ data
    def _set(self, name, key, data):
        """Replace a source's data only when what it shows changed (key)."""
        if self._keys.get(name) == key:
            return
        self._keys[name] = key
        self.plots.sources[name].data = data

    def _phase_data(self, s, conv, sc, coarse):
        """Phase data now, or None while it is computed in the worker thread.

        Self-consistent critical points cost ~0.2 s and spinodals ~0.7 s: they never run on
        the event loop; while a slider drags they are not requested at all."""
        if not sc:
            return th.phase_best(s, conv, sc, coarse)
        key = (s, conv, sc, 40)
        fut = th.phase_future(*key)
        if fut.done():
            return fut.result()
        if coarse:
            return None
        if self._phase_pending == key:
            return None
        self._phase_pending = key
        # (Panel's `loading` spinner on a Bokeh pane raises in Panel 1.9.4: notes instead)
        self.plots.iso_note.text = self.plots.pd_note.text = "computing the self-consistent\nspinodal …"
        doc = self.doc

        def done(f):
            def apply():
                if self._phase_pending == key:
                    self._phase_pending = None
                    self.update(coarse=False)
            if doc is not None:
                doc.add_next_tick_callback(apply)
        fut.add_done_callback(done)
        return None

    def update(self, coarse=False):
        prebuild.touch()
        t0 = time.perf_counter()
        try:
            self._update(coarse)
        finally:
            self.last_update_ms = 1e3 * (time.perf_counter() - t0)
            if _PROFILE:
                print(f"wgdash update coarse={coarse} {self.last_update_ms:.1f} ms", file=sys.stderr, flush=True)

    def _update(self, coarse=False):
        s, T, phi, conv, sc = self.values()
        ph = self._phase_data(s, conv, sc, coarse)
        if ph is None:
            ph = getattr(self, "_last_phase", None)
            if ph is None or ph["cp"].s_crit != s:
                ph = None
        else:
            self._last_phase = ph
        with pn.io.hold(self.doc):
            if ph is not None:
                self._update_phase(ph, s, conv, sc, coarse)
            self._update_state(s, T, phi, conv, sc, ph)
            self._update_critical_line(conv, sc, s, ph)
            self._fit_ranges()
            if self.closeup_shown and ph is not None:
                if not coarse:
                    self.closeup.update(s, conv, sc)
                if self._cu_T != (s, conv, sc, T):
                    self._cu_T = (s, conv, sc, T)
                    self.closeup.update_selected(s, conv, sc, T)
        self.updates += 1
        if not coarse and not sc:
            th.prefetch_phase(s, conv)

    def _fit_ranges(self):
        """Move the data-dependent axis ranges only where the shown data left them."""
        S, R = self.plots.sources, self.plots.ranges
        R["iso_y"].fit(*S["iso_family"].data["ys"], *(S[k].data["P"] for k in (
            "iso_selected", "iso_dry", "iso_ideal", "iso_spinodal", "iso_critical")))
        R["ratio_y"].fit(S["ratio_T"].data["ratio"], [0.0, 1.0])
        R["gab_x"].fit(S["gab"].data["s"])
        R["gab_y"].fit(S["gab"].data["g"], S["gab"].data["g_A"], S["gab"].data["g_B"], [0.0])

    def _update_phase(self, ph, s, conv, sc, coarse):
        P = self.plots
        cp = ph["cp"]
        key = (s, conv, sc, len(ph["dome_T"]))
        temps = th.family_temperatures(cp)
        fam = th.isotherms(s, conv, sc, temps)
        xs = [_arr(fam["phi"])] * len(temps)
        ys = [_arr(r) for r in fam["P"]]
        labels = [f"T = {t:.3f}" + (" (T_c)" if cp.found and i == 2 else "") for i, t in enumerate(temps)]
        self._set("iso_family", key, {"xs": xs, "ys": ys, "label": labels, "color": FAMILY_COLORS[:len(temps)],
                                      "T": list(temps)})
        self._set("iso_family_legend", tuple(labels), {"xs": [[]] * len(temps), "ys": [[]] * len(temps),
                                                       "label": labels, "color": FAMILY_COLORS[:len(temps)]})
        self._curves["isotherm family"] = [("phi", f"P(T={t:.4f})", fam["phi"], row) for t, row in zip(temps, fam["P"])]
        self._set("iso_spinodal", key, {"phi": _arr(ph["dome_phi"]), "P": _arr(ph["dome_P"])})
        self._set("pd_spinodal", key, {"phi": _arr(ph["dome_phi"]), "T": _arr(ph["dome_T"])})
        if cp.found:
            self._set("iso_critical", key, {"phi": [cp.phi_c], "P": [cp.P_c]})
            self._set("pd_critical", key, {"phi": [cp.phi_c], "T": [cp.T_c]})
            P.iso_note.text = ""
            P.pd_note.text = ""
            self._curves["spinodal"] = [("phi", "T", ph["dome_phi"], ph["dome_T"])]
            self._curves["critical point"] = [("phi_c", "T_c", [cp.phi_c], [cp.T_c])]
        else:
            self._set("iso_critical", key, {"phi": [], "P": []})
            self._set("pd_critical", key, {"phi": [], "T": []})
            # (short lines: a figure's title line does not wrap by itself)
            msg = f"No wet critical point and no spinodal\nfor '{conv}' at s_crit = {s:.3f}"
            P.iso_note.text = msg + ";\nisotherms around T = E_cb/4"
            P.pd_note.text = msg
            self._curves.pop("spinodal", None)
            self._curves.pop("critical point", None)
        band = wg.ordering_band()
        P.band.left, P.band.right = band
        if cp.found:
            info = (f"<b>Critical point</b> ({conv}{', self-consistent' if sc else ''}, s_crit = {s:.3f} d): "
                    f"T_c = {cp.T_c:.4f} E_cb, φ_c = {cp.phi_c:.4f}, P_c = {cp.P_c:.4g} E_cb/d²")
        else:
            info = (f"<b>No wet critical point</b> for the '{conv}' reading at s_crit = {s:.3f} d "
                    f"({html.escape(cp.note)}): no spinodal is drawn.")
        self.phase_info.object = f'<div class="wg-cp" data-found="{int(cp.found)}">{info}</div>'

    def _update_state(self, s, T, phi, conv, sc, ph):
        P = self.plots
        sel = th.isotherm_selected(s, conv, sc, T)
        k = (s, conv, sc, T)
        self._set("iso_selected", k, {"phi": _arr(sel["phi"]), "P": _arr(sel["P"])})
        self._set("iso_dry", (s, T), {"phi": _arr(sel["phi"]), "P": _arr(sel["P_dry"])})
        self._set("iso_ideal", (s, T), {"phi": _arr(sel["phi"]), "P": _arr(sel["P_ideal"])})
        ro = th.readout(phi, T, s, conv, sc)
        p_state = ro["pressure"] if ro["pressure"] > 0 else float("nan")  # log axis
        self._set("iso_state", (k, phi), {"phi": [phi], "P": [p_state]})
        self._set("pd_state", (phi, T), {"phi": [phi], "T": [T]})
        ts = th.temperature_scan(phi, s, conv, sc)
        kt = (phi, s, conv, sc)
        self._set("ks_T", kt, {"T": _arr(ts["T"]), "K": _arr(ts["K"]), "K_frozen": _arr(ts["K_frozen"]),
                               "K_sites": _arr(ts["K_sites"])})
        self._set("ks_T_state", (kt, T), {"T": [T], "K": [ro["K"]], "K_frozen": [ro["K_frozen"]],
                                          "K_sites": [ro["K_sites"]]})
        self._set("ratio_T", kt, {"T": _arr(ts["T"]), "ratio": _arr(ts["ratio"])})
        self._set("ratio_state", (kt, T), {"T": [T], "ratio": [ro["pressure_ratio"]]})
        P.span_T3.location = T
        P.span_T4.location = T
        ks = th.ksites_curve(s)
        self._set("ks_phi", s, {"phi": _arr(ks["phi"]), "K_sites": _arr(ks["K_sites"])})
        self._set("ks_phi0", 0, {"phi": _arr(ks["phi0"]), "K_sites": _arr(ks["K_sites0"])})
        self._set("ks_phi_state", (s, phi), {"phi": [phi], "K_sites": [ro["K_sites"]]})
        P.span_phimin.location = float(wg.phi_min(s))
        g = th.gab_curve(phi, s)
        self._set("gab", (phi, float(g["s"][-1])), {"s": _arr(g["s"]), "g_A": _arr(g["g_A"]), "g_B": _arr(g["g_B"]),
                                    "g": _arr(g["g"])})
        P.range_box.right = s
        self._curves["selected isotherm"] = [("phi", f"P(T={T:.4f})", sel["phi"], sel["P"]),
                                             ("phi", "P_dry", sel["phi"], sel["P_dry"]),
                                             ("phi", "P_ideal", sel["phi"], sel["P_ideal"])]
        self._curves["K vs T"] = [("T", c, ts["T"], ts[c]) for c in ("K", "K_frozen", "K_sites")]
        self._curves["P/P_dry vs T"] = [("T", "P/P_dry", ts["T"], ts["ratio"])]
        self._curves["K_sites vs phi"] = [("phi", f"K_sites(s_crit={s:g})", ks["phi"], ks["K_sites"]),
                                          ("phi", "K_sites(s_crit->0)", ks["phi0"], ks["K_sites0"])]
        self._curves["g near contact"] = [("s", c, g["s"], g[c]) for c in ("g_A", "g_B", "g")]
        self.sim_counts = self.simlayer.update(s, T, phi, conv)
        self._update_measurements(s, phi, conv)
        self.readout.object = self._readout_html(ro, ph)
        self.state_dict = ro

    def show_measurements(self, measurements):
        """The session's measurements (``measure.Measurement.result`` dicts) on the plots."""
        self.measurements = list(measurements)
        self._meas_key = None
        s, T, phi, conv, sc = self.values()
        self._update_measurements(s, phi, conv)

    def _update_measurements(self, s, phi, conv):
        ms = getattr(self, "measurements", [])
        key = (s, phi, conv, len(ms))
        if getattr(self, "_meas_key", None) == key:
            return
        self._meas_key = key
        from .measure import plot_row
        same = lambda a, b: abs(a - b) < 1e-6  # noqa: E731
        iso = [plot_row(m, conv) for m in ms if same(m["s_crit"], s)]
        at_phi = [plot_row(m, conv) for m in ms if same(m["s_crit"], s) and same(m["phi"], phi)]
        self.simlayer.show_measurements(iso, at_phi)

    def _readout_html(self, ro, ph):
        rows = []
        if ro.get("error"):
            rows.append(f'<tr data-key="error"><td colspan="4" style="color:#b00020">{html.escape(ro["error"])}</td></tr>')
        for key, (sym, unit, desc) in UNITS.items():
            v = ro.get(key)
            rows.append(f'<tr data-key="{key}"><td>{html.escape(desc)}</td><td><i>{html.escape(sym)}</i></td>'
                        f'<td class="wg-val" style="text-align:right;font-family:monospace">{_fmt(v)}</td>'
                        f'<td>{html.escape(unit)}</td></tr>')
        if ph is not None:
            cp = ph["cp"]
            rows.append(f'<tr data-key="T_c"><td>critical temperature</td><td><i>T_c</i></td>'
                        f'<td class="wg-val" style="text-align:right;font-family:monospace">{_fmt(cp.T_c)}</td><td>E_cb</td></tr>')
            rows.append(f'<tr data-key="phi_c"><td>critical packing fraction</td><td><i>φ_c</i></td>'
                        f'<td class="wg-val" style="text-align:right;font-family:monospace">{_fmt(cp.phi_c)}</td><td>-</td></tr>')
        return ('<table class="wg-readout-table" style="font-size:0.85em;border-collapse:collapse;width:100%">'
                '<thead><tr><th style="text-align:left">quantity</th><th>symbol</th><th>value</th><th>unit</th></tr>'
                '</thead><tbody>' + "".join(rows) + "</tbody></table>")

    def _update_critical_line(self, conv, sc, s, ph):
        P = self.plots
        fut = th.critical_line_future(conv, sc)
        key = (conv, sc)
        if ph is not None and ph["cp"].found:
            self._set("cl_state", ("st", s, conv, sc), {"s": [s], "T_c": [ph["cp"].T_c], "phi_c": [ph["cp"].phi_c]})
        else:
            self._set("cl_state", ("st", s, conv, sc, None), {"s": [], "T_c": [], "phi_c": []})
        P.span_s.location = s
        self._set("cl_scaling", 0, {k: _arr(v) for k, v in th.scaling_line().items()})
        if self._cl_shown == key:
            return
        if not fut.done():
            P.cl_note.text = "computing the critical line …"
            if key in self._cl_waiting:
                return
            self._cl_waiting.add(key)
            doc = self.doc

            def done(f):
                if doc is not None:
                    doc.add_next_tick_callback(lambda: self._update_critical_line(*self._cl_args()))
            fut.add_done_callback(done)
            return
        cl = fut.result()
        self._cl_shown = key
        self._set("cl_line", key, {"s": _arr(cl["s"]), "T_c": _arr(cl["T_c"]), "phi_c": _arr(cl["phi_c"])})
        self.plots.ranges["cl_y"].fit(cl["T_c"], [0.0])
        missing = cl["s"][~cl["found"]]
        if missing.size:
            P.cl_note.text = (f"'{conv}': no wet critical point at {missing.size} of {cl['s'].size}\n"
                              f"s_crit values (from s_crit = {missing.min():.3f} d)")
        else:
            P.cl_note.text = ""
        self._curves["critical line"] = [("s_crit", "T_c", cl["s"], cl["T_c"]), ("s_crit", "phi_c", cl["s"], cl["phi_c"])]

    def _cl_args(self):
        s, T, phi, conv, sc = self.values()
        return conv, sc, s, getattr(self, "_last_phase", None)

    # ------------------------------------------------------------------ CSV
    def csv(self):
        s, T, phi, conv, sc = self.values()
        out = io.StringIO()
        out.write(f"# wetgran dashboard curves: s_crit={s} d, T={T} E_cb, phi={phi}, convention={conv}, "
                  f"self_consistent={sc}; units d=1, E_cb=1\n")
        out.write("plot,series,x_name,x,y\n")
        for plot, series in self._curves.items():
            for xname, yname, x, y in series:
                for xv, yv in zip(np.asarray(x, float), np.asarray(y, float)):
                    out.write(f"{plot},{yname},{xname},{xv:.8g},{yv:.8g}\n")
        out.seek(0)
        return out
