"""Live event-driven MD panel: one :class:`wetgran.md.Simulation` per browser session.

The periodic callback (every PERIOD_MS) advances the simulation, sends the frame to the disc
picture (``wgdash.livecanvas``: one message, the positions as a float32 buffer) and streams
the traces.  A busy flag prevents a tick from starting
while the previous one still runs; the callback is stopped on pause, on reset and when
the session is destroyed.
"""
from __future__ import annotations

import html
import time

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, Range1d
from bokeh.palettes import Category20_20, Viridis8
from bokeh.plotting import figure

import wetgran as wg
from wetgran.tolerances import LIVE_N_STEPS

from . import capacity, prebuild, workarounds
from ._compat import LABEL, TextHTML, label
from .doclock import under_lock
from .livecanvas import DiscCanvas, as_bytes
from .measurepanel import MeasurePanel
from .plots import StickyRange, add
from .simparams import SIM_DELTA, SIM_RATE

#: period of the live callback [ms].  Tornado skips the periods a callback overran, so the
#: period must stay well below a frame's server time (27 ms at N = 2000): with 25 ms a
#: 27 ms tick ran every 50 ms.  Between frames a tick that finds the browser behind
#: (backpressure) returns at once.
PERIOD_MS = 10

#: frames sent but not yet drawn by the browser before ticks pause (backpressure: a slow
#: client never makes the server queue frames, so memory stays bounded)
MAX_IN_FLIGHT = 2
MD_PHI_MAX = 0.89          # wetgran.md accepts phi <= 0.89
#: the live run's seed (its polydispersity and Andersen rate: simparams)
LIVE_SEED = 0
TRACE_LEN = 400
OBS_EVERY = 8              # frames per measurement window of the traces
REF_EVERY = 10             # trace windows between moves of the theory reference lines


def frame_callback(tick):
    """The session's periodic frame callback, started: every PERIOD_MS, as a *background*
    callback of Panel's, i.e. not counted in Panel's busy state.  Panel (1.9) otherwise adds
    and removes a busy event around every call (a ``param`` update of ``state._busy_counter``
    and ``state.busy`` with their watchers), 5-9 ms of the server's CPU per frame on the
    2-core machine (docs/performance-app.md), for a busy indicator this app does
    not show (``busy_indicator=None``); while the ``background_frames`` workaround is off, a
    plain one.  Panel still registers it with the session, which stops it when the session
    ends."""
    cb = pn.state.add_periodic_callback(tick, period=PERIOD_MS, start=False)
    workarounds.apply("background_frames", cb)     # kept in Panel's registry all the same
    cb.start()
    return cb


#: colour index 0: a disc in no cluster (or a cluster of one); k + 1: cluster label k mod 20
CLUSTER_PALETTE = ["#d9d9d9"] + list(Category20_20)
#: colour index k: k bonds (the last colour: that many or more)
BOND_PALETTE = list(Viridis8)

#: frames kept for "download trajectory (GSD)": one every RECORD_EVERY shown frames, the last
#: RECORD_FRAMES of them (at the default 0.1 time units per frame: the last 30 time units)
RECORD_EVERY = 3
RECORD_FRAMES = 100

try:  # the MD engine is optional for the theory tabs
    from wetgran.md import Simulation, TrajectoryRecorder
except Exception:  # pragma: no cover
    Simulation = TrajectoryRecorder = None


def bridge_text(n_steps=LIVE_N_STEPS):
    """The live panel's bridge model in words (shown on screen)."""
    return f"constant force, {n_steps}-step staircase"


class LivePanel:
    def __init__(self, dash):
        self.dash = dash
        self.doc = pn.state.curdoc
        self.sim = None
        self.cb = None
        self.slot = None          # this session's simulation slot while playing (capacity.SIMULATIONS)
        self._frame_sim = None    # the simulation whose radii the disc source holds
        self.busy_note = ""
        self._busy = False
        self.frame = 0
        self.skipped = 0
        self.waiting = 0
        self.tick_ms = 0.0
        self.advance_cpu_ms = 0.0      # CPU time in the engine's advance, summed over this session's frames
        self._t_start = None
        self._frames_start = 0
        self.fps = 0.0
        self.play = pn.widgets.Toggle(**label("Play"), value=False, button_type="success",
                                      css_classes=["wg-play"], width=110)
        self.reset = pn.widgets.Button(**label("Reset"), button_type="warning", css_classes=["wg-reset"], width=110)
        self.n_w = pn.widgets.IntSlider(**label("N (discs)"), start=capacity.N_RANGE[0], end=capacity.N_RANGE[1],
                                        step=capacity.N_STEP, value=500,
                                        css_classes=["wg-slider-N"], width=260)
        self.color_w = pn.widgets.RadioButtonGroup(**label("colour"), options=["cluster", "bonds"], value="cluster",
                                                   css_classes=["wg-colour"], button_type="primary",
                                                   button_style="outline", width=200)
        self.dt_w = pn.widgets.FloatSlider(**label("MD time per frame [d √(m/E_cb)]"), start=0.01, end=0.5,
                                           step=0.01, value=0.1, css_classes=["wg-slider-dt"], width=260)
        self.status = TextHTML("", css_classes=["wg-sim-status"], sizing_mode="stretch_width", height=64)
        self.traces = ColumnDataSource({"t": [], "T": [], "P": [], "K": []}, name="sim_traces")
        self.sent = 0
        self.acked = 0
        self.backpressure = bool(self.doc is not None and getattr(self.doc, "session_context", None))
        self._held = {}            # what the picture holds besides the positions (sent when it changes)
        self._frame_pos = None
        # the disc picture: a custom component on its own canvas (wgdash.livecanvas), fed the
        # positions as one float32 buffer per frame; the browser acknowledges each drawn frame
        self.canvas = DiscCanvas(on_drawn=self._on_drawn, on_ready=self._on_ready,
                                 caption="Event-driven MD (discs to scale, bridges as segments)",
                                 css_classes=["wg-plot-sim"],
                                 sizing_mode="stretch_width", min_width=280, max_width=560, height=580,
                                 margin=(5, 10))
        self.spans = {}
        self.trace_figs = []
        # one x range for the three traces, moved on the server with each streamed window (a
        # browser DataRange1d on the still empty traces gives BokehJS "could not set initial ranges")
        self.trace_x = Range1d(0.0, 1.0, name="sim_trace_x")
        # the y ranges fitted on the server too, moved only when the data leave them (StickyRange),
        # and the measured curves on the overlay level: a streamed window repaints that layer
        # alone, not the axes, whose tick labels are measured on every repaint
        self.trace_y = {}
        for col, lab in (("T", "m⟨v_x²⟩ [E_cb]"), ("P", "P [E_cb/d²]"), ("K", "bridges per particle K")):
            y = Range1d(0.0, 1.0, name=f"sim_trace_y_{col}")
            self.trace_y[col] = StickyRange(y, fill=0.3)
            tf = figure(height=175, sizing_mode="stretch_width", min_width=300, tools="pan,wheel_zoom,reset,save",
                        name=f"fig_trace_{col}", x_axis_label="MD time", y_axis_label=lab, x_range=self.trace_x,
                        y_range=y, toolbar_location="right")
            # legend entries drawn by proxies (plots.add): a legend whose renderers' sources
            # change re-renders its DOM, every streamed window otherwise
            add(tf, "line", "t", col, source=self.traces, line_width=1.8, color="#1f77b4", legend_label="measured",
                level="overlay")
            sp = ColumnDataSource({"t": [0.0, 1.0], "v": [1.0, 1.0]}, name=f"sim_ref_{col}")
            add(tf, "line", "t", "v", source=sp, color="#d62728", line_dash="dashed", line_width=2,
                legend_label="theory")
            tf.legend.location = "top_left"
            tf.legend.orientation = "horizontal"
            tf.legend.background_fill_alpha = 0.5
            tf.legend.label_text_font_size = "8pt"
            tf.add_tools(HoverTool(tooltips=[("t", "@t{0.0}"), (col, f"@{col}{{0.000}}")], mode="vline",
                                   renderers=[tf.renderers[0]]))
            self.spans[col] = sp
            self.trace_figs.append(tf)
        self.note = pn.pane.HTML("", css_classes=["wg-sim-note"], sizing_mode="stretch_width")
        self.recorder = TrajectoryRecorder(RECORD_FRAMES) if TrajectoryRecorder is not None else None
        self.gsd_w = pn.widgets.FileDownload(callback=self._gsd_bytes, filename="wetgran-live.gsd",
                                             label="download trajectory (GSD)", button_type="light",
                                             css_classes=["wg-gsd"], width=230, disabled=True)
        # (under_lock: these change Bokeh sources and the canvas; doclock.py says why)
        self.play.param.watch(under_lock(self._on_play), "value")
        self.reset.on_click(under_lock(lambda e: self.rebuild()))
        self.n_w.param.watch(under_lock(lambda e: self.rebuild()), "value_throttled")
        self._dirty = False
        self.visible = False
        self.color_w.param.watch(under_lock(self._on_color), "value")
        for w in (dash.s_w, dash.T_w, dash.phi_w):
            w.param.watch(under_lock(lambda e: self.invalidate()), "value_throttled")
        dash.conv_w.param.watch(under_lock(lambda e: self.invalidate()), "value")
        dash.sc_w.param.watch(under_lock(lambda e: self._update_reference()), "value")
        self.measure = MeasurePanel(dash, self)
        self.rebuild()

    # ------------------------------------------------------------------ layout
    def layout(self):
        from .responsive import wrap

        controls = pn.FlexBox(self.play, self.reset, self.color_w, self.gsd_w, flex_wrap="wrap",
                              sizing_mode="stretch_width")
        sliders = pn.FlexBox(self.n_w, self.dt_w, flex_wrap="wrap", sizing_mode="stretch_width")
        left = pn.Column(controls, sliders, self.canvas, self.status)
        right = pn.Column(*[pn.pane.Bokeh(tf, sizing_mode="stretch_width", css_classes=[f"wg-plot-trace-{i}"])
                            for i, tf in enumerate(self.trace_figs)], self.note, self.measure.layout())
        return wrap(left, right, basis=520, css_classes=["wg-live"])

    # ------------------------------------------------------------------ simulation
    def params(self):
        s, T, phi, conv, sc = self.dash.values()
        return dict(n=int(self.n_w.value), phi=min(phi, MD_PHI_MAX), temperature=wg.reading(conv).md_temperature(T),
                    s_crit=s), (s, T, phi, conv, sc)

    def invalidate(self):
        """The sidebar changed: restart now if the panel is shown or playing, else when it is."""
        if self.visible or self.play.value:
            self.rebuild()
        else:
            self._dirty = True

    def show(self, visible):
        self.visible = bool(visible)
        if self.visible and self._dirty:
            self.rebuild()

    def rebuild(self):
        """New simulation from the current sliders (keeps playing if it was)."""
        if Simulation is None:
            self.note.object = "<b>The MD engine (wetgran.md) is not available.</b>"
            return
        kw, _ = self.params()
        try:
            self.sim = Simulation(**kw, bridge="constant-force", n_steps=LIVE_N_STEPS, dry=False, delta=SIM_DELTA,
                                  thermostat_rate=SIM_RATE, seed=LIVE_SEED)
            self.error = ""
        except ValueError as exc:
            self.sim = None
            self.error = str(exc)
        self._dirty = False
        self.frame = 0
        self._t_start = None
        if self.recorder is not None:
            if self.sim is not None:
                self.recorder.record(self.sim)     # a new simulation starts a new buffer
            else:
                self.recorder.clear()
            self.gsd_w.disabled = self.sim is None
        self.traces.data = {"t": [], "T": [], "P": [], "K": []}
        self.trace_x.update(start=0.0, end=1.0)
        for sr in self.trace_y.values():
            sr.bounds = None
        if self.sim is not None:
            self.draw()
        self._update_reference()
        self._status()

    def _update_reference(self):
        kw, (s, T, phi, conv, sc) = self.params()
        phi_md = kw["phi"]
        try:
            st = wg.state(phi_md, T, s, conv, sc)
            p_ref, k_ref = float(st.pressure), float(st.K)
        except ValueError:
            p_ref = k_ref = float("nan")
        self.ref = {"T": kw["temperature"], "P": p_ref, "K": k_ref}
        self._draw_reference()
        clamp = f" (φ clamped to {MD_PHI_MAX}, the engine's limit)" if phi > MD_PHI_MAX else ""
        conv_txt = ("'per-dof': the theory's T = ⟨m v·v⟩ = 2 m⟨v_x²⟩, so the MD runs at m⟨v_x²⟩ = T/2"
                    if conv == "per-dof" else "'literal': the theory's T is the MD's m⟨v_x²⟩")
        err = f'<div style="color:#b00020">{html.escape(self.error)}</div>' if getattr(self, "error", "") else ""
        self.note.object = (
            f"{err}<div style='font-size:0.85em'>Driven by the sidebar: φ = {phi_md:.3f}{clamp}, s_crit = {s:.3f} d, "
            f"theory T = {T:.3f} E_cb; convention {conv_txt}. The dashed red lines are the theory's "
            f"m⟨v_x²⟩ = {self.ref['T']:.3f}, P = {p_ref:.4g} E_cb/d² and K = {k_ref:.3f} at this state "
            f"({'self-consistent' if sc else 'leading order'}). N = {kw['n']} discs, Andersen thermostat at rate "
            f"{SIM_RATE:g} per disc and time unit, seed {LIVE_SEED}; bridge model: "
            f"<b class='wg-bridge-model'>{bridge_text()}</b>; "
            f"{100 * SIM_DELTA:g} % polydispersity. Changing a slider restarts the simulation.</div>")

    def _draw_reference(self):
        now = self.sim.time if self.sim is not None else 0.0
        t1 = now + REF_EVERY * OBS_EVERY * float(self.dt_w.value) + 1.0
        t0 = self.traces.data["t"][0] if len(self.traces.data["t"]) else now
        for col, sp in self.spans.items():
            v = self.ref[col]
            sp.data = {"t": [float(t0), float(t1)], "v": [v, v] if np.isfinite(v) else [0.0, 0.0]}

    def _on_color(self, event):
        self.draw()

    def draw(self):
        """Send the current frame: its positions every time; diameters and box with a new
        simulation (or to a page that asks for everything), colours and bridges only when
        they changed."""
        snap = self.sim.snapshot()
        if self.color_w.value == "cluster":
            lab, sizes = snap["cluster_labels"], snap["cluster_sizes"]
            c, palette = np.where(sizes[lab] > 1, lab % 20 + 1, 0), CLUSTER_PALETTE
        else:
            c, palette = np.minimum(snap["bonds_per_particle"], len(BOND_PALETTE) - 1), BOND_PALETTE
        now = {"colours": as_bytes(c, np.uint8), "palette": palette, "bonds": as_bytes(snap["bridges"], np.uint32)}
        if self._frame_sim is not self.sim:      # a new simulation: radii and box too
            self._frame_sim = self.sim
            self._held = {}
            now.update(diameters=as_bytes(snap["diameters"], np.float32), box=[float(v) for v in snap["box"]])
        changed = {k: v for k, v in now.items() if self._held.get(k) != v}
        self._held.update(changed)
        self._frame_pos = snap["positions"]
        self.sent += 1
        self.canvas.send_frame(self.sent, self._frame_pos, **changed)

    def _gsd_bytes(self):
        """The recorded frames as a GSD file (HOOMD-blue schema; bridges as bonds)."""
        import io
        if self.recorder is None or not len(self.recorder):
            return io.BytesIO(b"")
        return io.BytesIO(self.recorder.to_bytes())

    def _on_drawn(self, n):
        try:
            # an acknowledgement never counts frames that were not sent (a forged one cannot
            # switch the backpressure off)
            self.acked = max(0, min(int(n), self.sent))
        except (TypeError, ValueError, OverflowError):
            pass

    def _on_ready(self):
        """A page (re)rendered the picture: it gets the current frame and all the rest."""
        if self._frame_pos is not None:
            self.sent += 1
            self.canvas.send_frame(self.sent, self._frame_pos, **self._held)

    def tick(self):
        if self._busy:          # never run two ticks at once
            self.skipped += 1
            return
        if self.sim is None:
            return
        if self.backpressure and self.sent - self.acked > MAX_IN_FLIGHT:
            self.waiting += 1   # the browser has not drawn the last frames yet
            return
        self._busy = True
        prebuild.touch()        # a playing simulation: the figure pool's filler waits
        try:
            now = time.perf_counter()
            if self._t_start is None:
                self._t_start, self._frames_start = now, self.frame
            c0 = time.thread_time()
            self.sim.advance(float(self.dt_w.value))
            self.advance_cpu_ms += 1e3 * (time.thread_time() - c0)   # the engine's share, apart
            self.frame += 1
            if self.recorder is not None and self.frame % RECORD_EVERY == 0:
                self.recorder.record(self.sim)
            self.draw()
            self.tick_ms = 0.9 * self.tick_ms + 0.1 * 1e3 * (time.perf_counter() - now)
            if self.frame % OBS_EVERY == 0:
                obs = self.sim.observables()
                self.sim.reset_measurements()
                self.traces.stream({"t": [obs["time"]], "T": [obs["temperature"]], "P": [obs["pressure"]],
                                    "K": [obs["bridges_per_particle"]]}, rollover=TRACE_LEN)
                self._fit_traces()
                if (self.frame // OBS_EVERY) % REF_EVERY == 0:
                    self._draw_reference()
                el = now - self._t_start
                if el > 0:
                    self.fps = (self.frame - self._frames_start) / el
                if el > 5:
                    self._t_start, self._frames_start = now, self.frame
                self._status()
        finally:
            self._busy = False

    def _fit_traces(self):
        """Move the traces' axes only where the measured data leave them: the time axis starts
        at the first point shown and ends a quarter of its span (at least four windows) ahead
        of the last; each y axis holds its data and the theory's value."""
        d = self.traces.data
        t = d["t"]
        t0, t1 = float(t[0]), float(t[-1])
        start, end = self.trace_x.start, self.trace_x.end
        if t1 > end or t0 - start > 0.2 * (end - start):      # (the start moves once the traces roll over)
            self.trace_x.update(start=t0, end=t1 + max(0.25 * (t1 - t0), 4 * OBS_EVERY * float(self.dt_w.value)))
        for col, sr in self.trace_y.items():
            sr.fit(d[col], [self.ref[col]])

    def _status(self):
        if self.sim is None:
            self.status.object = f'<div class="wg-sim-error" style="color:#b00020">{html.escape(self.error)}</div>'
            return
        state = "running" if self.play.value else "paused"
        busy = f'<div class="wg-sim-busy" style="color:#b00020">{html.escape(self.busy_note)}</div>' \
            if self.busy_note else ""
        self.status.object = busy + (
            f'<div style="font-size:0.85em">N = {self.sim.n}, box {self.sim.box[0]:.1f} × {self.sim.box[1]:.1f} d, '
            f'MD time {self.sim.time:.1f}; frame <span class="wg-frame">{self.frame}</span>; '
            f'<span class="wg-sim-state">{state}</span>; frames/s {self.fps:.1f} '
            f'(server <span class="wg-tick-ms">{self.tick_ms:.1f}</span> ms per frame)'
            f'<span class="wg-advance-cpu" style="display:none">{self.advance_cpu_ms:.3f} {self.frame}</span></div>')

    def _release_slot(self):
        if self.slot is not None:
            capacity.SIMULATIONS.release(self.slot)
            self.slot = None

    def _on_play(self, event):
        if event.new and self.slot is None:
            # only a play that builds a new simulation counts against the session's start rate
            self.slot = capacity.SIMULATIONS.acquire(counts=self._dirty or self.sim is None)
            if self.slot is None:            # every simulation slot of the server is taken
                self.play.value = False      # (runs this watcher again with new=False)
                self.busy_note = capacity.busy_simulation_text()
                self._status()
                return
        if event.new:
            self.busy_note = ""
            if self._dirty or self.sim is None:
                self.rebuild()
            self.sent = self.acked
            setattr(self.play, LABEL, "Pause")
            if self.cb is None:
                self.cb = frame_callback(self.tick)
            else:
                self.cb.start()
        else:
            setattr(self.play, LABEL, "Play")
            if self.cb is not None:
                self.cb.stop()
            self._t_start = None
            self._release_slot()
        self._status()

    def stop(self):
        if self.cb is not None:
            try:
                self.cb.stop()
            except Exception:  # pragma: no cover - already stopped
                pass
            self.cb = None
        self._release_slot()
        self.measure.stop()
        self.sim = None
