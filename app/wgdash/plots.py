"""Bokeh figures of the equation-of-state tab.  Every figure is built once per session;
callbacks only replace ``ColumnDataSource.data`` and move spans/labels (updates in place).

Each source has a stable ``name`` (``Bokeh.documents[0].get_model_by_name(name)`` in the
browser tests)."""
from __future__ import annotations

import math

import numpy as np
from bokeh.models import BoxAnnotation, ColumnDataSource, CustomJS, HoverTool, Label, Range1d, Span, Title
from bokeh.palettes import Viridis6
from bokeh.plotting import figure

TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
#: render level of what marks the selected state (markers, T and s_crit lines).  BokehJS
#: repaints only the overlay layer of a figure when nothing else in it changed, so moving
#: the state redraws neither the curves nor the axes of the figures whose curves stay.
MARK = "overlay"
FAMILY_COLORS = list(Viridis6)


#: height [px] of a figure's frame (where the data are drawn); titles, axes and the legend
#: below it add to the figure's height
FRAME_HEIGHT = 250


def _fig(title, x_label, y_label, name, x_axis_type="linear", y_axis_type="linear", frame_height=FRAME_HEIGHT,
         **kw):
    f = figure(title=title, x_axis_label=x_label, y_axis_label=y_label, tools=TOOLS, name=name,
               x_axis_type=x_axis_type, y_axis_type=y_axis_type, frame_height=frame_height,
               sizing_mode="stretch_width", min_width=320, toolbar_location="above", **kw)
    f.title.text_font_size = "11pt"
    f.toolbar.logo = None        # room for the title beside the toolbar on a narrow figure
    return f


def nice_bounds(lo, hi, log=False):
    """Axis bounds around [lo, hi], rounded outward: whole decades on a log axis, multiples of
    a 1-2-5 step (about five ticks) on a linear one."""
    if log:
        a, b = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
        return 10.0 ** a, 10.0 ** max(b, a + 1)
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        pad = max(0.1 * abs(hi), 1e-3)
        lo, hi = lo - pad, hi + pad
    raw = (hi - lo) / 5.0
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 5.0, 10.0) if m * mag >= raw)
    return math.floor(lo / step) * step, math.ceil(hi / step) * step


class StickyRange:
    """A ``Range1d`` fitted to the data on the server, and only moved when it must be.

    A browser-side ``DataRange1d`` recomputes the range on every data change; new tick labels
    can change the axis size and then Bokeh lays the whole figure out again (tens of ms per
    figure and slider step).  Here the bounds are nice numbers (:func:`nice_bounds`) and stay
    as they are while the data stay inside and fill at least ``fill`` of them.  Once the user
    pans or zooms, the range is theirs until they press reset (which returns to the last
    fitted bounds)."""

    def __init__(self, rng, log=False, fill=0.4):
        self.rng, self.log, self.fill = rng, log, fill
        self.bounds = None

    def _user_moved(self):
        if self.bounds is None:
            return False
        return not all(math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                       for a, b in zip((self.rng.start, self.rng.end), self.bounds))

    def _span(self, a, b):
        return math.log10(b / a) if self.log else b - a

    def fit(self, *arrays):
        """Fit to the finite values (positive ones on a log axis) of ``arrays``; True if moved."""
        v = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays] or [np.empty(0)])
        v = v[np.isfinite(v) & (v > 0)] if self.log else v[np.isfinite(v)]
        if v.size == 0 or self._user_moved():
            return False
        lo, hi = float(v.min()), float(v.max())
        if self.bounds is not None:
            a, b = self.bounds
            if a <= lo and hi <= b and self._span(lo, hi) >= self.fill * self._span(a, b):
                return False
        a, b = nice_bounds(lo, hi, self.log)
        self.bounds = (a, b)
        self.rng.update(start=a, end=b, reset_start=a, reset_end=b)
        return True


def add(f, method, x, y, legend_label=None, legend_kw=None, **kw):
    """``f.<method>(x, y, **kw)`` with its legend entry drawn by a proxy renderer.

    A BokehJS legend re-renders its items (DOM) whenever anything its renderers reference
    changes, data sources included, and that forces a style and layout pass of the page
    (~10 ms per legend per update).  The proxy has the same look and a one-point (NaN)
    source that never changes; its ``visible`` is linked in the browser to the real renderer, so
    clicking the entry still hides the curve."""
    r = getattr(f, method)(x, y, **kw)
    if legend_label is not None:
        # ``legend_kw`` replaces styles the proxy cannot take from a field of the real source
        style = {**{k: v for k, v in kw.items() if k not in ("source", "level")}, **(legend_kw or {})}
        # one NaN point: nothing is drawn in the frame, but the legend has a row to style its icon
        proxy = getattr(f, method)([math.nan], [math.nan], legend_label=legend_label, **style)
        link_visible(proxy, r, f"{f.name}:{legend_label}")
    return r


#: the proxy's callback finds the real renderer by name: with the renderer itself in the
#: callback's args, the legend would again depend on the renderer's data source
_LINK_JS = "const r = cb_obj.document.get_model_by_name(name); if (r != null) r.visible = cb_obj.visible;"


def link_visible(proxy, renderer, name):
    """Show/hide ``renderer`` (named ``name``, unique in the document) with ``proxy``."""
    renderer.name = name
    proxy.js_on_change("visible", CustomJS(args={"name": name}, code=_LINK_JS))


def src(name, **cols):
    return ColumnDataSource({k: list(v) for k, v in cols.items()}, name=name)


def _legend(f):
    """The figure's legend, below the frame (it never covers data): its entries in rows, as many
    columns as the frame's width holds (``responsive.FIT_JS`` sets ``ncols`` in the browser)."""
    leg = f.legend[0]
    leg.update(location="top_left", orientation="horizontal", ncols=1, click_policy="hide",
               background_fill_alpha=0.6, label_text_font_size="8pt", spacing=4, padding=4, margin=4)
    if leg not in f.below:
        f.center = [r for r in f.center if r is not leg]
        f.add_layout(leg, "below")
    return leg


def _note(f, name, x=None, y=None):
    """A red second title line for plain statements ('no critical point here')."""
    lab = Title(text="", name=name, text_font_size="10pt", text_color="#b00020", text_font_style="bold")
    f.add_layout(lab, "above")
    return lab


class EOSPlots:
    """The seven equation-of-state figures with their sources, spans and notes."""

    def __init__(self):
        S = self.sources = {}
        for name, cols in {
            "iso_family": ("xs", "ys", "label", "color", "T"),
            "iso_family_legend": ("xs", "ys", "label", "color"),
            "iso_selected": ("phi", "P"),
            "iso_dry": ("phi", "P"),
            "iso_ideal": ("phi", "P"),
            "iso_spinodal": ("phi", "P"),
            "iso_critical": ("phi", "P"),
            "iso_state": ("phi", "P"),
            "pd_spinodal": ("phi", "T"),
            "pd_critical": ("phi", "T"),
            "pd_state": ("phi", "T"),
            "ks_T": ("T", "K", "K_frozen", "K_sites"),
            "ks_T_state": ("T", "K", "K_frozen", "K_sites"),
            "ratio_T": ("T", "ratio"),
            "ratio_state": ("T", "ratio"),
            "ks_phi": ("phi", "K_sites"),
            "ks_phi0": ("phi", "K_sites"),
            "ks_phi_state": ("phi", "K_sites"),
            "cl_line": ("s", "T_c", "phi_c"),
            "cl_scaling": ("s", "phi_c"),
            "cl_state": ("s", "T_c", "phi_c"),
            "gab": ("s", "g_A", "g_B", "g"),
        }.items():
            S[name] = src(name, **{c: [] for c in cols})
        self.figs = {}
        self.ranges = {}
        self._iso()
        self._phase()
        self._ks_T()
        self._ratio()
        self._ks_phi()
        self._critical_line()
        self._gab()

    # 1 -----------------------------------------------------------------------------------
    def _iso(self):
        S = self.sources
        f = _fig("Isotherms P(φ)", "packing fraction φ", "pressure P [E_cb/d²]", "fig_isotherms",
                 y_axis_type="log", frame_height=290, x_range=(0.0, 0.92), y_range=Range1d(1e-3, 1e3))
        self.ranges["iso_y"] = StickyRange(f.y_range, log=True, fill=0.6)
        r = f.multi_line("xs", "ys", source=S["iso_family"], line_color="color", line_width=1.6)
        # legend proxy (see `add`): its source changes only when the family's labels do
        leg = f.multi_line("xs", "ys", source=S["iso_family_legend"], line_color="color", line_width=1.6,
                           legend_field="label")
        link_visible(leg, r, "fig_isotherms:family")
        sel = add(f, "line", "phi", "P", source=S["iso_selected"], line_color="black", line_width=3,
               legend_label="selected T")
        add(f, "line", "phi", "P", source=S["iso_dry"], line_color="#888888", line_dash="dashed", line_width=1.5,
               legend_label="dry hard discs (selected T)")
        add(f, "line", "phi", "P", source=S["iso_ideal"], line_color="#888888", line_dash="dotted", line_width=1.5,
               legend_label="ideal gas (selected T)")
        add(f, "line", "phi", "P", source=S["iso_spinodal"], line_color="#d62728", line_dash="dashed", line_width=2,
               legend_label="spinodal")
        add(f, "scatter", "phi", "P", source=S["iso_critical"], marker="star", size=16, color="#d62728",
                  legend_label="critical point")
        add(f, "scatter", "phi", "P", source=S["iso_state"], level=MARK, marker="circle", size=9, color="black",
                  line_color="white")
        f.add_tools(HoverTool(renderers=[r], tooltips=[("T", "@T{0.000} E_cb"), ("φ", "$data_x{0.000}"),
                                                       ("P", "$data_y{0.000e}")], line_policy="nearest"))
        f.add_tools(HoverTool(tooltips=[("φ", "$data_x{0.000}"), ("P", "$data_y{0.000e}")], mode="mouse",
                              renderers=[sel]))
        _legend(f)
        self.iso_note = _note(f, "iso_note")
        self.figs["isotherms"] = f

    # 2 -----------------------------------------------------------------------------------
    def _phase(self):
        S = self.sources
        f = _fig("Phase diagram (φ, T)", "packing fraction φ", "temperature T [E_cb]", "fig_phase",
                 y_axis_type="log", x_range=(0.0, 0.91), y_range=(0.05, 2.0))
        self.band = BoxAnnotation(left=0.71, right=0.71, fill_color="#999999", fill_alpha=0.15,
                                  name="pd_band")
        f.add_layout(self.band)
        add(f, "patch", "phi", "T", source=S["pd_spinodal"], fill_color="#d62728", fill_alpha=0.12,
                line_color="#d62728", line_width=2, legend_label="spinodal (unstable inside)")
        add(f, "scatter", "phi", "T", source=S["pd_critical"], marker="star", size=16, color="#d62728",
                  legend_label="critical point")
        add(f, "scatter", "phi", "T", source=S["pd_state"], level=MARK, marker="circle_cross", size=14, fill_color="white",
                  line_color="black", line_width=2, legend_label="selected state")
        f.add_tools(HoverTool(tooltips=[("φ", "@phi{0.0000}"), ("T", "@T{0.0000} E_cb")]))
        _legend(f)
        self.pd_note = _note(f, "pd_note", x=10, y=10)
        self.figs["phase"] = f

    # 3 -----------------------------------------------------------------------------------
    def _ks_T(self):
        S = self.sources
        f = _fig("Bridges per particle vs T (selected φ)", "temperature T [E_cb]", "bridges per particle",
                 "fig_ks_T", x_axis_type="log",
                 x_range=(0.045, 2.1), y_range=(0.0, 6.2))
        rs = []
        for col, color, lab in (("K", "#1f77b4", "K (bridges)"), ("K_frozen", "#2ca02c", "K_frozen"),
                                ("K_sites", "#ff7f0e", "K_sites")):
            rs.append(add(f, "line", "T", col, source=S["ks_T"], line_color=color, line_width=2, legend_label=lab))
            add(f, "scatter", "T", col, source=S["ks_T_state"], level=MARK, color=color, size=8)
        self.span_T3 = Span(level=MARK, location=0.3, dimension="height", line_dash="dotted", line_color="black")
        f.add_layout(self.span_T3)
        f.add_tools(HoverTool(tooltips=[("T", "@T{0.000} E_cb"), ("K", "@K{0.000}"),
                                        ("K_frozen", "@K_frozen{0.000}"), ("K_sites", "@K_sites{0.000}")],
                              mode="vline", renderers=[rs[0]]))
        _legend(f)
        self.figs["ks_T"] = f

    # 4 -----------------------------------------------------------------------------------
    def _ratio(self):
        S = self.sources
        f = _fig("P / P_dry vs T (selected φ)", "temperature T [E_cb]", "P / P_dry", "fig_ratio",
                 x_axis_type="log", x_range=(0.045, 2.1), y_range=Range1d(0.0, 1.2))
        self.ranges["ratio_y"] = StickyRange(f.y_range)
        r = add(f, "line", "T", "ratio", source=S["ratio_T"], line_color="#9467bd", line_width=2, legend_label="P/P_dry")
        add(f, "scatter", "T", "ratio", source=S["ratio_state"], level=MARK, color="#9467bd", size=9)
        f.add_layout(Span(location=1.0, dimension="width", line_color="#888888", line_dash="dashed"))
        f.add_layout(Span(location=0.0, dimension="width", line_color="#cccccc"))
        self.span_T4 = Span(level=MARK, location=0.3, dimension="height", line_dash="dotted", line_color="black")
        f.add_layout(self.span_T4)
        f.add_tools(HoverTool(tooltips=[("T", "@T{0.000} E_cb"), ("P/P_dry", "@ratio{0.0000}")],
                              mode="vline", renderers=[r]))
        _legend(f)
        self.figs["ratio"] = f

    # 5 -----------------------------------------------------------------------------------
    def _ks_phi(self):
        S = self.sources
        f = _fig("K_sites vs φ", "packing fraction φ", "K_sites", "fig_ks_phi", x_range=(0.0, 0.92),
                 y_range=(3.8, 6.2))
        r = add(f, "line", "phi", "K_sites", source=S["ks_phi"], line_color="#ff7f0e", line_width=2,
               legend_label="selected s_crit")
        add(f, "line", "phi", "K_sites", source=S["ks_phi0"], line_color="black", line_dash="dashed", line_width=1.5,
               legend_label="s_crit → 0")
        add(f, "scatter", "phi", "K_sites", source=S["ks_phi_state"], level=MARK, color="#ff7f0e", size=9)
        f.add_layout(Span(location=6.0, dimension="width", line_color="#888888", line_dash="dotted"))
        self.span_phimin = Span(location=0.08, dimension="height", line_color="#b00020", line_dash="dotted")
        f.add_layout(self.span_phimin)
        f.add_tools(HoverTool(tooltips=[("φ", "@phi{0.000}"), ("K_sites", "@K_sites{0.000}")], mode="vline",
                              renderers=[r]))
        _legend(f)
        self.figs["ks_phi"] = f

    # 6 -----------------------------------------------------------------------------------
    def _critical_line(self):
        S = self.sources
        f = _fig("Critical point vs s_crit", "rupture length s_crit [d]", "T_c [E_cb]", "fig_critical_line",
                 x_range=(0.0, 0.155))
        tc = [add(f, "line", "s", "T_c", source=S["cl_line"], line_color="#d62728", line_width=2, legend_label="T_c"),
              add(f, "scatter", "s", "T_c", source=S["cl_line"], color="#d62728", size=6),
              add(f, "scatter", "s", "T_c", source=S["cl_state"], level=MARK, marker="star", color="#d62728", size=15)]
        # T_c only (φ_c has its own axis), fitted on the server: a browser DataRange1d on the
        # still empty line gives BokehJS "could not set initial ranges"
        f.y_range = Range1d(0.0, 0.5)
        self.ranges["cl_y"] = StickyRange(f.y_range)
        from bokeh.models import LinearAxis
        f.extra_y_ranges = {"phi": Range1d(0.78, 0.91)}
        f.add_layout(LinearAxis(y_range_name="phi", axis_label="φ_c"), "right")
        add(f, "line", "s", "phi_c", source=S["cl_line"], y_range_name="phi", line_color="#1f77b4", line_width=2,
               legend_label="φ_c")
        add(f, "scatter", "s", "phi_c", source=S["cl_line"], y_range_name="phi", color="#1f77b4", size=6)
        add(f, "line", "s", "phi_c", source=S["cl_scaling"], y_range_name="phi", line_color="#1f77b4",
               line_dash="dashed", legend_label="scaling s_crit = 4(√(φ_J/φ_c) − 1)")
        add(f, "scatter", "s", "phi_c", source=S["cl_state"], level=MARK, y_range_name="phi", marker="star", color="#1f77b4",
                  size=15)
        self.span_s = Span(level=MARK, location=0.07, dimension="height", line_dash="dotted", line_color="black")
        f.add_layout(self.span_s)
        f.add_tools(HoverTool(tooltips=[("s_crit", "@s{0.000} d"), ("T_c", "@T_c{0.0000} E_cb"),
                                        ("φ_c", "@phi_c{0.0000}")], renderers=[tc[1]]))
        _legend(f)
        self.cl_note = _note(f, "cl_note", x=10, y=60)
        self.figs["critical_line"] = f

    # 7 -----------------------------------------------------------------------------------
    def _gab(self):
        S = self.sources
        f = _fig("Near-contact pair correlation (selected φ)", "surface separation s [d]", "g(s)", "fig_gab",
                 x_range=Range1d(0.0, 0.3), y_range=Range1d(0.0, 10.0))
        self.ranges["gab_x"] = StickyRange(f.x_range, fill=0.9)
        self.ranges["gab_y"] = StickyRange(f.y_range)
        self.range_box = BoxAnnotation(level=MARK, left=0.0, right=0.07, fill_color="#1f77b4", fill_alpha=0.15,
                                       name="gab_range")
        f.add_layout(self.range_box)
        r = add(f, "line", "s", "g", source=S["gab"], line_color="black", line_width=2.5, legend_label="g_A + g_B")
        add(f, "line", "s", "g_A", source=S["gab"], line_color="#1f77b4", line_dash="dashed", legend_label="g_A")
        add(f, "line", "s", "g_B", source=S["gab"], line_color="#ff7f0e", line_dash="dashed", legend_label="g_B")
        f.add_tools(HoverTool(tooltips=[("s", "@s{0.0000} d"), ("g_A+g_B", "@g{0.000}"), ("g_A", "@g_A{0.000}"),
                                        ("g_B", "@g_B{0.000}")], mode="vline", renderers=[r]))
        _legend(f)
        f.add_layout(Label(x=0.0, y=0.0, x_units="data", y_units="screen", text=" bridge range s < s_crit",
                           text_font_size="8pt", text_color="#1f77b4", name="gab_label"))
        self.figs["gab"] = f
