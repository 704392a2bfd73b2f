"""The loop, visible: isotherms close to the critical point on linear axes (the paper's
close-up, Fig. 14), with the spinodal points of each isotherm.

The window follows the spinodal: φ spans the dome at the lowest isotherm shown, P the
pressures along that part of the dome, both padded.  The data are a cached function of
(s_crit, reading) from the public ``wetgran`` API; the figure is built once per session
and only its sources and ranges change.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from bokeh.models import HoverTool, Range1d
from bokeh.palettes import Viridis6

from . import theory as th
from .plots import _fig, _legend, _note, add, src

#: close-up isotherms in units of T_c (the middle one is the critical isotherm)
FACTORS = (0.88, 0.92, 0.96, 1.0, 1.04, 1.08)
#: padding of the window around the spinodal, in units of its width [-]
PAD = 0.35
N_PHI = 500
#: without a critical point: isotherms around E_cb/4 over this φ window
NO_LOOP_PHI = (0.6, 0.9)
COLORS = list(Viridis6)


def _extrema(phi, P):
    """(φ, P) of the interior local extrema of P(φ) (where dP/dφ changes sign), refined
    by a parabola through the three grid points around each."""
    ok = np.isfinite(P)
    phi, P = phi[ok], P[ok]
    if phi.size < 5:
        return [], []
    d = np.diff(P)
    idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0] + 1
    xs, ys = [], []
    for i in idx:
        x0, x1, x2 = phi[i - 1:i + 2]
        y0, y1, y2 = P[i - 1:i + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
        xv = -b / (2 * a) if a != 0 else x1
        xv = min(max(xv, x0), x2)
        xs.append(float(xv))
        ys.append(float(np.interp(xv, [x0, x1, x2], [y0, y1, y2])))
    return xs, ys


def _window(ph, temps):
    """φ and P bounds following the spinodal down to the lowest isotherm."""
    t_lo = min(temps)
    keep = ph["dome_T"] >= t_lo
    dphi, dP = ph["dome_phi"][keep], ph["dome_P"][keep]
    dP = dP[np.isfinite(dP)]
    if dphi.size < 2 or dP.size < 2:
        return None
    a, b = float(dphi.min()), float(dphi.max())
    w = max(b - a, 0.01)
    lo, hi = float(dP.min()), float(dP.max())
    h = max(hi - lo, 1e-3 * max(abs(hi), 1e-3))
    return ((max(a - PAD * w, th.PHI_RANGE[0]), min(b + PAD * w, th.PHI_RANGE[1])),
            (lo - PAD * h, hi + PAD * h))


@lru_cache(maxsize=512)
def closeup(s_crit, convention, self_consistent):
    """Close-up data: temps, phi (N_PHI), P (len(temps), N_PHI), the spinodal points of each
    isotherm below T_c, the dome (φ, P) and the window; ``loop`` False without a critical point."""
    ph = th.phase_best(s_crit, convention, self_consistent, False)
    cp = ph["cp"]
    if cp.found:
        temps = tuple(round(cp.T_c * f, 6) for f in FACTORS)
        win = _window(ph, temps)
    else:
        temps, win = th.family_temperatures(cp)[1:4], None
    if win is None:
        lo = max(NO_LOOP_PHI[0], th.phi_lower(s_crit))
        phi_win = (lo, NO_LOOP_PHI[1])
    else:
        phi_win = win[0]
    phi = np.linspace(phi_win[0], phi_win[1], N_PHI)
    P = th.safe_state(phi[None, :], np.asarray(temps)[:, None], s_crit, convention, self_consistent)["pressure"]
    pts = {"phi": [], "P": [], "T": []}
    below = FACTORS if cp.found else ()
    for t, f, row in zip(temps, below, P):
        if f < 1.0:                       # the critical isotherm's extrema merge at φ_c
            xs, _ = _extrema(phi, row)
            if xs:     # P exactly at the refined φ (the parabola only places it)
                ys = th.safe_state(np.asarray(xs), t, s_crit, convention, self_consistent)["pressure"]
                pts["phi"] += xs
                pts["P"] += [float(y) for y in ys]
                pts["T"] += [t] * len(xs)
    if win is None:
        fin = P[np.isfinite(P)]
        p_win = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 1.0)
    else:
        p_win = win[1]
    return {"loop": bool(cp.found and win is not None), "cp": cp, "temps": temps, "phi": phi, "P": P,
            "points": pts, "phi_win": phi_win, "P_win": p_win,
            "dome_phi": ph["dome_phi"], "dome_P": ph["dome_P"]}


def labels(data):
    cp = data["cp"]
    out = []
    for t in data["temps"]:
        if cp.found:
            f = t / cp.T_c
            out.append(f"T = {t:.4f}" + (" = T_c" if abs(f - 1) < 1e-9 else f" ({f:.2f} T_c)"))
        else:
            out.append(f"T = {t:.3f}")
    return out


class CloseupPlot:
    """The close-up figure and its named sources (``cu_*``)."""

    def __init__(self):
        S = self.sources = {n: src(n, **{c: [] for c in cols}) for n, cols in {
            "cu_family": ("xs", "ys", "label", "color", "T"),
            "cu_spinodal": ("phi", "P"),
            "cu_points": ("phi", "P", "T"),
            "cu_critical": ("phi", "P"),
            "cu_selected": ("phi", "P"),
        }.items()}
        f = _fig("Isotherms near T_c (linear axes)", "packing fraction φ",
                 "pressure P [E_cb/d²]", "fig_closeup", x_range=Range1d(0.7, 0.9), y_range=Range1d(0.0, 1.0),
                 frame_height=290)
        fam = f.multi_line("xs", "ys", source=S["cu_family"], line_color="color", line_width=2,
                           legend_field="label")
        add(f, "line", "phi", "P", source=S["cu_spinodal"], line_color="#d62728", line_dash="dashed", line_width=2,
            legend_label="spinodal")
        pts = add(f, "scatter", "phi", "P", source=S["cu_points"], marker="circle", size=9, fill_color="white",
                  line_color="#d62728", line_width=2, legend_label="spinodal points (dP/dφ = 0)")
        add(f, "scatter", "phi", "P", source=S["cu_critical"], marker="star", size=16, color="#d62728",
            legend_label="critical point")
        # (glyph level, not the overlay: an overlay line is not clipped to the frame)
        add(f, "line", "phi", "P", source=S["cu_selected"], line_color="black", line_width=2.5,
            line_dash="dotdash", legend_label="selected T")
        f.add_tools(HoverTool(renderers=[fam], tooltips=[("T", "@T{0.0000} E_cb"), ("φ", "$data_x{0.0000}"),
                                                         ("P", "$data_y{0.0000}")], line_policy="nearest"))
        f.add_tools(HoverTool(renderers=[pts], tooltips=[("spinodal at T", "@T{0.0000}"), ("φ", "@phi{0.0000}"),
                                                         ("P", "@P{0.0000}")]))
        _legend(f)
        self.note = _note(f, "cu_note")
        self.fig = f
        self.key = None

    def update(self, s, conv, sc):
        """Show the close-up of (s, conv, sc); only when the key changed."""
        key = (s, conv, sc)
        if key == self.key:
            return
        self.key = key
        d = closeup(s, conv, sc)
        S = self.sources
        n = len(d["temps"])
        S["cu_family"].data = {"xs": [d["phi"]] * n, "ys": [np.ascontiguousarray(r) for r in d["P"]],
                               "label": labels(d), "color": COLORS[:n], "T": list(d["temps"])}
        S["cu_points"].data = {k: list(v) for k, v in d["points"].items()}
        cp = d["cp"]
        if cp.found:
            S["cu_spinodal"].data = {"phi": np.asarray(d["dome_phi"]), "P": np.asarray(d["dome_P"])}
            S["cu_critical"].data = {"phi": [cp.phi_c], "P": [cp.P_c]}
            self.note.text = "" if d["loop"] else "the spinodal is too narrow to frame here"
        else:
            S["cu_spinodal"].data = {"phi": [], "P": []}
            S["cu_critical"].data = {"phi": [], "P": []}
            self.note.text = f"No wet critical point for '{conv}'\nat s_crit = {s:.3f}: no loop to show"
        (x0, x1), (y0, y1) = d["phi_win"], d["P_win"]
        if not all(map(math.isfinite, (x0, x1, y0, y1))) or y1 <= y0:
            y0, y1 = 0.0, 1.0
        self.fig.x_range.update(start=x0, end=x1, reset_start=x0, reset_end=x1)
        self.fig.y_range.update(start=y0, end=y1, reset_start=y0, reset_end=y1)

    def update_selected(self, s, conv, sc, T):
        sel = th.isotherm_selected(s, conv, sc, T)
        self.sources["cu_selected"].data = {"phi": np.asarray(sel["phi"]), "P": np.asarray(sel["P"])}
