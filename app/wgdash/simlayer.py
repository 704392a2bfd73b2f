"""Simulation on the main views: the shipped constant-force results (``mdresults``) and the
session's own measurements as points with error bars on the isotherm, phase-diagram,
K(T) and P/P_dry figures.

One "show simulation" switch shows or hides the shipped results (glyphs and legend
entries); the session's measurements stay.  Sources are named (``md_*``, ``meas_*``) for
the browser tests; each is replaced only when what it shows changed."""
from __future__ import annotations

import math

from bokeh.models import HoverTool, Title

from . import mdresults as mr
from .plots import add, src

MD_COLOR = "#e6550d"
MEAS_COLOR = "#17becf"
HOVER_MD = [("model", "constant force"), ("N", "@N"), ("n_steps", "@n_steps"), ("thermostat rate", "@rate"), ("seeds", "@seeds"),
            ("events", "@events"), ("age", "@age"), ("stationary", "@stationarity")]
COLS = ("x", "y", "x_lo", "x_hi", "y_lo", "y_hi", "T", "N", "n_steps", "rate", "seeds", "events", "method", "age",
        "stationarity", "fill")
#: a point is drawn filled only when its runs were shown stationary (drift of the block means
#: within errors); ageing or untested points are hollow, and say so in the legend and hover
STEADY = ("yes", "stationary")


def _fill(stationarity, color):
    return color if str(stationarity).split(" ")[0] in STEADY else "white"


def _empty():
    return {c: [] for c in COLS}


def _columns(rows, x, y, xerr=None, yerr=None, log_y=False, color=None):
    """Source columns of (x, y) points with error bars; on a log y axis non-positive points
    are left out and the lower bar is kept above zero.  ``fill``: ``color`` for stationary
    points, white for ageing or untested ones."""
    color = color or MD_COLOR
    out = _empty()
    for r in rows:
        xv, yv = r.get(x), r.get(y)
        if xv is None or yv is None or not (math.isfinite(xv) and math.isfinite(yv)):
            continue
        if log_y and yv <= 0:
            continue
        ex = abs(r.get(xerr) or 0.0) if xerr else 0.0
        ey = abs(r.get(yerr) or 0.0) if yerr else 0.0
        lo = yv - ey
        if log_y and lo <= 0:
            lo = 0.1 * yv
        for k, v in (("x", xv), ("y", yv), ("x_lo", xv - ex), ("x_hi", xv + ex), ("y_lo", lo), ("y_hi", yv + ey),
                     ("T", r.get("T", float("nan")))):
            out[k].append(float(v))
        for k in ("N", "n_steps", "rate", "seeds", "events", "method", "age", "stationarity"):
            out[k].append(str(r.get(k, "–")))
        out["fill"].append(_fill(r.get("stationarity"), color))
    return out


def _points(f, source, color, marker, legend, size=8, fill="fill"):
    """Scatter with x and y error bars on ``f`` (fill colour from the source's ``fill`` column:
    filled when stationary); returns every renderer added (with the legend proxy)."""
    before = list(f.renderers)
    f.segment("x", "y_lo", "x", "y_hi", source=source, line_color=color, line_width=1.5)
    f.segment("x_lo", "y", "x_hi", "y", source=source, line_color=color, line_width=1.5)
    pts = add(f, "scatter", "x", "y", source=source, marker=marker, size=size, fill_color=fill, line_color=color,
              line_width=2, legend_label=legend, legend_kw={"fill_color": color})
    return [r for r in f.renderers if r not in before], pts


class SimLayer:
    def __init__(self, plots):
        self.figs = plots.figs
        S = self.sources = {n: src(n, **_empty()) for n in (
            "md_iso", "md_binodal", "md_cp", "md_ks", "md_ratio", "meas_iso", "meas_ks", "meas_ratio")}
        self.shipped = []
        self.renderers = {}     # source name -> its renderers (bars, points, legend proxy)
        self._keys = {}
        F = self.figs
        # the legend says what a filled point is (each point's own verdict and age are in its hover)
        spec = [("md_iso", "isotherms", "circle", "MD constant force (filled: stationary)",
                 [("φ", "@x{0.000}"),
                 ("P", "@y{0.000e}"), ("T", "@T{0.0000}")]),
                ("md_binodal", "phase", "diamond", "MD coexistence, long slabs (filled: stationary)", [("φ", "@x{0.000}"),
                 ("T", "@y{0.0000}")]),
                ("md_cp", "phase", "star", "MD critical-point estimate", [("φ_c", "@x{0.000}"), ("T_c", "@y{0.0000}"),
                                                                       ("method", "@method")]),
                ("md_ks", "ks_T", "circle", "MD K, constant force (filled: stationary)", [("T", "@x{0.000}"), ("K", "@y{0.000}")]),
                ("md_ratio", "ratio", "circle", "MD P/P_dry (constant force)", [("T", "@x{0.000}"),
                 ("P/P_dry", "@y{0.000}")])]
        for name, fig, marker, legend, tips in spec:
            rs, pts = _points(F[fig], S[name], MD_COLOR, marker, legend, size=14 if marker == "star" else 8)
            F[fig].add_tools(HoverTool(renderers=[pts], tooltips=tips + HOVER_MD))
            self.shipped += rs
            self.renderers[name] = rs
            if name == "md_iso":
                # which MD isotherm is shown (a title line: changing a legend item's label while
                # the session's document is built made Panel resolve the page's stylesheets from its CDN)
                self.iso_note = Title(text="", name="md_iso_note", text_font_size="9pt", text_color=MD_COLOR)
                F[fig].add_layout(self.iso_note, "above")
        for name, fig in (("meas_iso", "isotherms"), ("meas_ks", "ks_T"), ("meas_ratio", "ratio")):
            rs, pts = _points(F[fig], S[name], MEAS_COLOR, "square", "measured here (filled: stationary)",
                              size=9)
            self.renderers[name] = rs
            F[fig].add_tools(HoverTool(renderers=[pts], tooltips=[("x", "@x{0.000}"), ("y", "@y{0.000}"),
                                                                  ("T", "@T{0.0000}"), ("N", "@N"), ("age", "@age"),
                                                                  ("stationary", "@stationarity")]))
        self.shown = True
        self.iso_T = None
        for name in self.renderers:
            self._visibility(name)

    def _set(self, name, key, data):
        if self._keys.get(name) != key:
            self._keys[name] = key
            self.sources[name].data = data
            self._visibility(name)

    def _visibility(self, name):
        """A renderer without points is hidden (BokehJS paints even empty ones, ~10 ms per
        figure and slider step); the shipped ones also follow the switch."""
        vis = len(self.sources[name].data["x"]) > 0 and (self.shown or name.startswith("meas_"))
        for r in self.renderers[name]:
            if r.visible != vis:
                r.visible = vis

    def set_shown(self, shown):
        self.shown = bool(shown)
        for name in self.renderers:
            self._visibility(name)

    def update(self, s, T, phi, conv, folder=None):
        """The shipped points at the selected state (sources change only when their rows do)."""
        rows, t_shown, matched = mr.isotherm(s, T, conv, folder)
        key = (s, conv, t_shown, len(rows))
        self._set("md_iso", key, _columns(rows, "phi", "P", yerr="P_err", log_y=True))
        label = ""
        if rows:
            label = (f"MD (constant force, N {rows[0]['N']}, rate {rows[0]['rate']}): T = {t_shown:.3f}"
                     + (" (the selected T)" if matched else " (nearest)"))
        if self.iso_note.text != label:
            self.iso_note.text = label
        self.iso_T = t_shown if rows else None
        b = mr.binodal(s, conv, folder)
        self._set("md_binodal", (s, conv, len(b), tuple(r["T"] for r in b)), _columns(b, "phi", "T", "phi_err", "T_err"))
        c = mr.critical_points(s, conv, folder)
        self._set("md_cp", (s, conv, tuple((r["phi"], r["T"]) for r in c)), _columns(c, "phi", "T", "phi_err", "T_err"))
        tp = mr.temperature_points(phi, s, conv, folder)
        tkey = (s, phi, conv, tuple(r["T"] for r in tp))
        self._set("md_ks", tkey, _columns([r for r in tp if r["K"] is not None], "T", "K", "T_err", "K_err"))
        self._set("md_ratio", tkey, _columns([r for r in tp if r["ratio"] is not None], "T", "ratio", "T_err",
                                             "ratio_err"))
        return {"isotherm": len(rows), "binodal": len(b), "critical": len(c), "temperature": len(tp)}

    def show_measurements(self, iso_rows, t_rows):
        """The session's measurements (``measure.plot_row`` dicts): ``iso_rows`` on the
        isotherm plot, ``t_rows`` (those at the selected φ) on the K(T) and P/P_dry plots."""
        c = MEAS_COLOR
        self.sources["meas_iso"].data = _columns(iso_rows, "phi", "P", yerr="P_err", log_y=True, color=c)
        self.sources["meas_ks"].data = _columns(t_rows, "T", "K", "T_err", "K_err", color=c)
        self.sources["meas_ratio"].data = _columns([r for r in t_rows if r["ratio"] is not None], "T", "ratio",
                                                   "T_err", "ratio_err", color=c)
        for name in ("meas_iso", "meas_ks", "meas_ratio"):
            self._visibility(name)
