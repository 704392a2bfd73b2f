"""The Validation tab's live figures: the MD results shipped in ``validation/results/`` (read by
the :mod:`wgdash.mdresults` loaders) against the theory (the public ``wetgran`` API, through the
caches of :mod:`wgdash.theory`), drawn with HoloViews on its Bokeh backend.

* :func:`isotherm_figure`: P(φ) of each isotherm of one table, with the theory at its T;
* :func:`temperature_figure`: K(T) or P/P_dry(T) at each φ the tables hold at :data:`MIN_T` or more T;
* :func:`phase_figure`: the long-slab coexistence densities and the MD critical-point estimates
  with the theory's spinodal, critical point and (when computed) Maxwell binodal.

The temperature axis is the MD's T_x = m<v_x^2>, the loaders' T under the *literal* reading;
the theory is drawn in the same T_x: *literal* at T = T_x (solid), *per-dof* at T = 2 T_x
(dashed, :meth:`wetgran.Reading.md_temperature`).  Each MD point's hover names N, n_steps, the
thermostat rate, seeds, the run length (age at the end of the measured window) and its
stationarity; a point whose runs were not all shown stationary is hollow.
"""
from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor

import holoviews as hv
import holoviews.plotting.bokeh  # noqa: F401  (registers the Bokeh backend)
import numpy as np
import panel as pn

import wetgran as wg

from . import mdresults as mr
from . import theory as th
from .simlayer import STEADY

hv.Store.set_current_backend("bokeh")

#: the reading whose theory T the loaders give as the MD's own T_x
AXIS = "literal"
S_CRIT = mr.STUDY_PARAMS["coexistence.csv"]["s_crit"]
#: the theory's readings and their line dash
READINGS = (("literal", "solid"), ("per-dof", "dashed"))
#: the hover fields of every MD point (mdresults.hover_fields) and their labels
HOVER = (("N", "N"), ("n_steps", "n_steps"), ("rate", "thermostat rate"), ("seeds", "seeds"),
         ("events", "events"), ("age", "run length (age)"), ("stationarity", "stationary"))
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
#: fewest temperatures at one φ for a K(T) or P/P_dry(T) series (the φ values the tables sweep
#: in T, not every point of an isotherm)
MIN_T = 8
WIDTH, HEIGHT = 820, 480
#: temperatures of the theory's Maxwell binodal (``wetgran.binodal``'s n_points)
BINODAL_POINTS = 16


def _at_s_crit(row):
    s = mr.num(row.get("s_crit"))
    return s is not None and abs(s - S_CRIT) < 5e-4


def steady(row):
    """Whether a row's runs were all shown stationary (the main views' rule: filled points)."""
    return str(row.get("stationarity")).split(" ")[0] in STEADY


def _md(groups, x, y, xerr, yerr, xl, yl, logy=False):
    """MD points of ``groups`` ([(label, colour, rows)]) with error bars: one Scatter coloured by
    group (its legend), hovering the :data:`HOVER` fields, filled where the row is stationary
    (``filled`` 1) and hollow elsewhere (0); on a log axis non-positive points are left out and
    the lower bar stays above zero."""
    pts = []
    for label, color, rows in groups:
        for r in rows:
            if all(r.get(k) is not None and math.isfinite(r[k]) for k in (x, y)) and not (logy and r[y] <= 0):
                pts.append((label, color, r))
    els = []
    for err, horizontal in ((yerr, False), (xerr, True)):
        if err is None or not pts:
            continue
        e = [abs(r.get(err) or 0.0) for _, _, r in pts]
        data = {x: [r[x] for _, _, r in pts], y: [r[y] for _, _, r in pts], "pos": e, "color": [c for _, c, _ in pts],
                "neg": [min(v, 0.9 * r[y]) if logy and not horizontal else v for v, (_, _, r) in zip(e, pts)]}
        els.append(hv.ErrorBars(data, kdims=[x], vdims=[y, "neg", "pos", "color"], horizontal=horizontal)
                   .opts(color="color", line_width=1.2, lower_head=None, upper_head=None))
    data = {x: [r[x] for _, _, r in pts], y: [r[y] for _, _, r in pts], "group": [g for g, _, _ in pts],
            "filled": [1.0 if steady(r) else 0.0 for _, _, r in pts]}
    data.update({k: [str(r.get(k, "–")) for _, _, r in pts] for k, _ in HOVER})
    tips = [(xl, f"@{{{x}}}{{0.000}}"), (yl, f"@{{{y}}}{{0.000}}")] + [(t, f"@{{{k}}}") for k, t in HOVER]
    els.append(hv.Scatter(data, kdims=[x], vdims=[y, "group", "filled"] + [k for k, _ in HOVER]).opts(
        color="group", cmap={g: c for g, c, _ in groups}, fill_alpha="filled", line_width=2, size=8,
        tools=["hover"], hover_tooltips=tips, show_legend=True))
    return els


def _curves(groups, kdim, vdim, dash):
    """One Contours element (one line per path) of the theory's curves ([(label, colour, x, y)]), coloured
    like the MD groups (whose legend entries name them)."""
    paths = [{kdim: np.asarray(cx, float), vdim: np.asarray(cy, float), "group": g} for g, _, cx, cy in groups]
    return hv.Contours(paths, kdims=[kdim, vdim], vdims=["group"]).opts(
        color="group", cmap={g: c for g, c, _, _ in groups}, line_dash=dash, line_width=1.5, show_legend=False)


def _overlay(els, title, xlabel, ylabel, **opts):
    """The figure: as wide as the tab (at most :data:`WIDTH`), the legend below the frame (the
    app's main figures do the same)."""
    return hv.Overlay(els).opts(title=title, xlabel=xlabel, ylabel=ylabel, responsive=True, max_width=WIDTH, height=HEIGHT,
                                legend_position="bottom", legend_cols=2, show_grid=True, **opts)


# ------------------------------------------------------------------ data (from the loaders)
def isotherm_groups(table, folder=None):
    """The isotherms of one table of :data:`mdresults.ISOTHERM_TABLES`: [(T_target, mean T_x,
    rows with phi, P, P_err, T and the hover fields)], by T_target."""
    groups = {}
    for r in mr.read_rows(table, folder):
        phi, P, t = mr.num(r.get("phi")), mr.num(r.get("P_sim")), mr.theory_T(r, AXIS)
        if not _at_s_crit(r) or phi is None or P is None or t is None:
            continue
        groups.setdefault(r.get("T_target"), []).append(
            {"phi": phi, "P": P, "P_err": mr.num(r.get("P_sim_err")) or 0.0, "T": t, **mr.hover_fields(r)})
    out = []
    for key, rows in groups.items():
        rows.sort(key=lambda r: r["phi"])
        out.append((key, sum(r["T"] for r in rows) / len(rows), rows))
    out.sort(key=lambda g: g[1])
    return out


def temperature_series(quantity, folder=None):
    """{φ: rows of :func:`mdresults.temperature_points` with ``quantity`` ("K" or "ratio")} for
    each φ of the K(T) and isotherm tables that has it at :data:`MIN_T` or more temperatures."""
    phis = sorted({p for name in ("s4_k_vs_t.csv",) + mr.ISOTHERM_TABLES for p in
                   (mr.num(r.get("phi")) for r in mr.read_rows(name, folder)) if p is not None})
    out = {}
    for phi in phis:
        rows = [r for r in mr.temperature_points(phi, S_CRIT, AXIS, folder) if r.get(quantity) is not None]
        if len({round(r["T"], 4) for r in rows}) >= MIN_T:
            out[phi] = rows
    return out


# ------------------------------------------------------------------ figures
def isotherm_figure(table, folder=None):
    """P(φ) of each isotherm of ``table`` (log P) with the theory's isotherms at its mean T_x
    (literal at T_x, per-dof at 2 T_x); None when the table has no row."""
    groups = isotherm_groups(table, folder)
    if not groups:
        return None
    md = [(f"T_x {tx:.3f} (target {key})", COLORS[i % len(COLORS)], rows) for i, (key, tx, rows) in enumerate(groups)]
    els = []
    for conv, dash in READINGS:
        curves = []
        for (label, color, _), (_, tx, _) in zip(md, groups):
            T = th.snap(wg.reading(conv).theory_temperature(tx), 1e-4, 1e-4, 1e3)
            c = th.isotherm_selected(S_CRIT, conv, False, T)
            curves.append((label, color, c["phi"], c["P"]))
        els.append(_curves(curves, "phi", "P", dash))
    els += _md(md, "phi", "P", None, "P_err", "φ", "P", logy=True)
    r0 = groups[0][2][0]
    return _overlay(els, f"{table}: P(φ) at s_crit = {S_CRIT:g}, N {r0['N']}, thermostat rate {r0['rate']}",
                    "φ", "P [E_cb/d²]", logy=True)


def temperature_figure(quantity, folder=None):
    """K(T) (``quantity`` "K") or P/P_dry(T) ("ratio") against the MD's T_x at each φ of
    :func:`temperature_series`, with the theory's curve at that φ; None without a series."""
    series = temperature_series(quantity, folder)
    if not series:
        return None
    name = {"K": "K", "ratio": "P/P_dry"}[quantity]
    md = [(f"φ {phi:g}", COLORS[i % len(COLORS)], rows) for i, (phi, rows) in enumerate(series.items())]
    els = []
    for conv, dash in READINGS:
        curves = []
        for (label, color, _), phi in zip(md, series):
            c = th.temperature_scan(th.snap(phi, th.PHI_STEP, 0.0, 1.0), S_CRIT, conv, False)
            y = np.asarray(c[quantity], float)
            curves.append((label, color, wg.reading(conv).md_temperature(c["T"]), np.where(y > 0, y, np.nan)))
        els.append(_curves(curves, "T", quantity, dash))
    logy = quantity == "ratio"      # (the MD's P/P_dry lies a decade or more below per-dof's)
    els += _md(md, "T", quantity, "T_err", f"{quantity}_err", "T_x", name, logy=logy)
    return _overlay(els, f"{name} against T at s_crit = {S_CRIT:g}", "T_x = m⟨v_x²⟩ [E_cb]",
                    "K (bridges per particle)" if quantity == "K" else "P/P_dry (same T)", logx=True, logy=logy)


def theory_binodals():
    """{reading: (phi_gas, phi_dense, T)} of the theory's Maxwell binodal at :data:`S_CRIT`
    (``wetgran.binodal`` at :data:`BINODAL_POINTS` temperatures; seconds each, so the tab asks for it in the theory's
    worker thread); a reading without a critical point is left out."""
    out = {}
    for conv, _ in READINGS:
        cp = th.safe_critical_point(S_CRIT, conv, False)
        if not cp.found:
            continue
        b = wg.binodal(S_CRIT, conv, n_points=BINODAL_POINTS, t_min=min(0.05, 0.5 * cp.T_c), critical=cp)
        if b.found:
            out[conv] = (np.asarray(b.phi_gas), np.asarray(b.phi_dense), np.asarray(b.temperature))
    return out


_BINODAL = {}
_LOCK = threading.Lock()


def binodal_future():
    """Future of :func:`theory_binodals` (computed once per server process)."""
    with _LOCK:
        if "f" not in _BINODAL:
            _BINODAL["f"] = th.submit(theory_binodals)
        return _BINODAL["f"]


def phase_figure(folder=None, binodals=None):
    """φ–T_x: the MD coexistence densities of the long slabs (:func:`mdresults.binodal`: gas and
    dense branch, error bars, hollow where the run still ages or lacks room), the MD
    critical-point estimates and, per reading, the theory's spinodal (dashed) and critical point
    and (``binodals`` from :func:`theory_binodals`) its Maxwell binodal (solid).  Returns
    (figure, note): the note counts the runs of coexistence.csv and the separated ones."""
    stars, curves = [], {"dashed": [], "solid": []}
    for conv, _ in READINGS:
        ph, f = th.phase(S_CRIT, conv, False), wg.reading(conv).md_temperature(1.0)
        color = "#2ca02c" if conv == "per-dof" else "#ff7f0e"
        if ph["cp"].found:
            curves["dashed"].append((f"theory {conv}", color, ph["dome_phi"], f * ph["dome_T"]))
            stars.append(hv.Scatter(([ph["cp"].phi_c], [f * ph["cp"].T_c]), kdims=["phi"], vdims=["T"],
                                    label=f"theory {conv}: critical point").opts(marker="star", size=16, color=color))
        if binodals and conv in binodals:
            g, d, T = binodals[conv]
            curves["solid"].append((f"theory {conv}", color, np.concatenate([g, d[::-1]]),
                                    f * np.concatenate([T, T[::-1]])))
    els = [_curves(c, "phi", "T", dash) for dash, c in curves.items() if c] + stars
    b = mr.binodal(S_CRIT, AXIS, folder)
    els += _md([(f"MD coexistence, {branch}", color, [r for r in b if r["branch"] == branch])
                for branch, color in (("gas", "#1f77b4"), ("dense", "#d62728"))], "phi", "T", "phi_err", "T_err",
               "φ", "T_x")
    cps = mr.critical_points(S_CRIT, AXIS, folder)
    if cps:
        data = {k: [r[k] for r in cps] for k in ("phi", "T", "method")}
        els.append(hv.Scatter(data, kdims=["phi"], vdims=["T", "method"], label="MD critical-point estimate").opts(
            marker="diamond", size=12, color="black", tools=["hover"],
            hover_tooltips=[("φ_c", "@phi{0.000}"), ("T_c", "@T{0.0000}"), ("method", "@method")]))
    runs = [r for r in mr.read_rows("coexistence.csv", folder) if _at_s_crit(r)]
    separated = sum(str(r.get("separated")) == "True" for r in runs)
    note = (f"coexistence.csv: {len(runs)} long-slab runs at s_crit = {S_CRIT:g}, {separated} of them separated "
            "into coexisting phases" + ("" if separated else " (no MD coexistence point to draw)") + ". Theory "
            "in T_x (per-dof green, literal orange): spinodal dashed, Maxwell binodal solid.")
    fig = _overlay(els, f"Phase diagram at s_crit = {S_CRIT:g}: long slabs against the theory", "φ",
                   "T_x = m⟨v_x²⟩ of the gas [E_cb]", xlim=(0.0, 0.92), ylim=(0.0, None))
    return fig, note


# ------------------------------------------------------------------ the tab's panes
#: the live figures of each study of the Validation tab (validation.STUDIES' table names):
#: [(figure name, builder of the HoloViews object from the results folder)]
LIVE = {
    "s4_k_vs_t.csv": [("val_k_T", lambda folder: temperature_figure("K", folder))],
    "s5_isotherms.csv": [("val_iso_s5", lambda folder: isotherm_figure("s5_isotherms.csv", folder)),
                         ("val_ratio_T", lambda folder: temperature_figure("ratio", folder))],
    "s5_hot.csv": [("val_iso_s5_hot", lambda folder: isotherm_figure("s5_hot.csv", folder))],
    "s5_branch.csv": [("val_iso_s5_branch", lambda folder: isotherm_figure("s5_branch.csv", folder))],
}
KEY = ("Live figures: hover a point for N, n_steps, thermostat rate, seeds, run length (age) and "
       "stationarity; filled: every run behind it shown stationary, hollow: ageing or untested. Theory "
       "solid: literal at T = T_x; dashed: per-dof at T = 2 T_x. Drag to pan, wheel to zoom, click a "
       "legend entry to hide it.")


_RENDER = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wgdash-valfigs")


def render(obj, name):
    """The Bokeh figure that HoloViews draws for ``obj``, named ``name``."""
    fig = hv.render(obj, backend="bokeh")
    fig.name = name
    return fig


def figures(fname, folder=None, binodals=None):
    """[(figure name, Bokeh figure, note or "")] of one study's live figures (:data:`LIVE`, and
    the phase diagram for coexistence.csv with ``binodals``); [] when it has none to draw."""
    if fname == "coexistence.csv":
        fig, note = phase_figure(folder, binodals)
        return [("val_phase", render(fig, "val_phase"), note)]
    out = []
    for name, build in LIVE.get(fname, []):
        obj = build(folder)
        if obj is not None:
            out.append((name, render(obj, name), ""))
    return out


def study_column(fname, fallback, folder=None):
    """A Column with the live figures of one study, or ``fallback`` (its image: a list of
    panes) when it has none.  In a served session the figures are drawn in a worker thread
    and put in on the next tick of the event loop ("drawing …" until then), so other sessions
    are not held up; outside a server at once.  The phase diagram gets the theory's Maxwell
    binodal when :func:`binodal_future` (once per server process) is done."""
    col = pn.Column(sizing_mode="stretch_width", css_classes=["wg-valfigs"])
    if fname not in LIVE and fname != "coexistence.csv":
        col.objects = list(fallback)
        return col
    doc = pn.state.curdoc
    served = doc is not None and getattr(doc, "session_context", None) is not None
    binodal = binodal_future() if served and fname == "coexistence.csv" else None

    def ready():
        return binodal is not None and binodal.done() and binodal.exception() is None

    def put(figs, pending):
        if not figs:
            col.objects = list(fallback)
            return
        objs = []
        for _, fig, note in figs:
            objs.append(pn.pane.Bokeh(fig, css_classes=["wg-valfig"], sizing_mode="stretch_width", max_width=WIDTH))
            if note or pending:
                objs.append(pn.pane.Markdown(f"*{note}{WAITING if pending else ''}*", css_classes=["wg-valfig-note"]))
        for old in col.objects:          # a figure drawn again: its name moves to the new one
            if isinstance(old, pn.pane.Bokeh) and old.object is not None:
                old.object.name = None
        col.objects = objs

    def build():
        return figures(fname, folder, binodal.result() if ready() else None)

    if not served:
        put(build(), False)
        return col
    col.objects = [pn.pane.Markdown("*drawing the live figure …*")]

    def later(fut, pending):
        def apply():
            if fut.exception() is None:
                put(fut.result(), pending)
            else:
                col.objects = [pn.pane.Markdown(f"*The live figure failed: {fut.exception()!r}*")] + list(fallback)
        try:
            doc.add_next_tick_callback(apply)
        except Exception:  # noqa: BLE001 - the session ended meanwhile: nothing to draw into
            pass

    pending = binodal is not None and not binodal.done()     # (asked before the first drawing starts)
    first = _RENDER.submit(build)
    first.add_done_callback(lambda f: later(f, pending))
    if pending:       # redrawn with the binodal once it is computed
        binodal.add_done_callback(lambda b: first.add_done_callback(
            lambda _: _RENDER.submit(build).add_done_callback(lambda f: later(f, False))))
    return col


#: the phase diagram's note while the theory's binodal is computed
WAITING = " The theory's Maxwell binodal is being computed (once per server) and is added when it is ready."
