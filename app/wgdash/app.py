"""Template, tabs and session wiring of the dashboard."""
from __future__ import annotations

import html
import os
import sys

import panel as pn

import wetgran as wg

from . import prebuild, responsive
from . import theory as th
from .dashboard import Dashboard
from .doclock import under_lock
from .live import LivePanel
from .validation import validation_tab

ABOUT = r"""
### The model

Wet granular matter in 2D after **A. Fingerle and S. Herminghaus, Phys. Rev. E 77, 011306 (2008)**:
hard discs (diameter $d$) that form a capillary bridge on contact; the bridge ruptures when the surface
separation exceeds $s_{{\mathrm{{crit}}}}$ and costs the energy $E_{{\mathrm{{cb}}}}$ (the *Minimal Capillary Model*, hysteretic).
A driven steady state with granular temperature $T$ is described by a two-fluid model (free discs and
frozen clusters) and the pressure (Eq. (74))

$$P = n_{{\mathrm{{free}}}}\,T\,\bigl(1 + 2\,\phi\,g_{{\mathrm{{c}}}}^{{\mathrm{{wet}}}}\bigr) - n_{{\mathrm{{free}}}}\,E_{{\mathrm{{cb}}}}\,\frac{{K\,d}}{{2D\,s_{{\mathrm{{crit}}}}}} .$$

Units: $d = 1$, $E_{{\mathrm{{cb}}}} = 1$, so $T$ is in $E_{{\mathrm{{cb}}}}$, $P$ in $E_{{\mathrm{{cb}}}}/d^2$, $s_{{\mathrm{{crit}}}}$ in $d$.

### Conventions

* **literal** — one temperature everywhere, as printed ($\beta = 1/T$). {literal_cp}
* **per-dof** — $T = \langle m\,\mathbf{{v}}\cdot\mathbf{{v}}\rangle$ is the summed kinetic temperature and Boltzmann factors use the temperature per
  degree of freedom $T/D$ ($\beta = D/T$). {perdof_cp}
* **self-consistent K** — the appendix extension (slower; computed in a worker thread).

The MD engine measures the temperature per degree of freedom, $m\langle v_x^2\rangle$: under *literal* that is the theory's
$T$, under *per-dof* the theory's $T$ is $2\,m\langle v_x^2\rangle$; the live panel runs the MD accordingly.

### The plots

1. isotherms $P(\phi)$ at {factors} T_c (around E_cb/4 without a critical point) with the selected $T$, the spinodal,
   the critical point and the dry hard-disc and ideal-gas references (Fig. 14);
2. the phase diagram in the $\phi$–$T$ plane, the grey band is the dry ordering loop near φ ≈ {phi_o:.2f} excluded
   from the wet critical search;
3. $K$, $K_{{\mathrm{{frozen}}}}$ and $K_{{\mathrm{{sites}}}}$ against $T$ (Fig. 10(b)); 4. $P/P_{{\mathrm{{dry}}}}$ against $T$ (Fig. 12);
5. $K_{{\mathrm{{sites}}}}$ against $\phi$ and its $s_{{\mathrm{{crit}}}} \to 0$ limit (Fig. 10(a));
6. $T_{{\mathrm{{c}}}}$ and $\phi_{{\mathrm{{c}}}}$ against $s_{{\mathrm{{crit}}}}$ ({n_line} values from {s_lo} to {s_hi} d) with the scaling line $s_{{\mathrm{{crit}}}} = 4\bigl(\sqrt{{\phi_{{\mathrm{{J}}}}/\phi_{{\mathrm{{c}}}}}} - 1\bigr)$ (Fig. 15);
7. the near-contact pair correlation $g_{{\mathrm{{A}}}} + g_{{\mathrm{{B}}}}$, the bridge range $s < s_{{\mathrm{{crit}}}}$ shaded (Fig. 4).

The sliders cannot leave the theory's domain: $\phi$ stays above $\phi_{{\mathrm{{min}}}}(s_{{\mathrm{{crit}}}})$, where $K_{{\mathrm{{sites}}}}$ reaches 6.
The view is in the URL (`?s_crit=…&T=…&phi=…&convention=…&self_consistent=…`): copy it to share.
"""


#: s_crit of the critical point quoted in the About text [d]
ABOUT_S_CRIT = 0.07


def _cp_sentence(s_crit, conv):
    cp = th.phase_best(s_crit, conv, False, False)["cp"]
    if cp.found:
        return f"At s_crit = {s_crit:g} d: T_c = {cp.T_c:.4f} E_cb, φ_c = {cp.phi_c:.4f}."
    return f"At s_crit = {s_crit:g} d this reading has **no wet critical point**."


def _line_sentence(conv):
    fut = th.critical_line_future(conv, False)
    if not fut.done():
        return "Plot 6 shows at which s_crit it has a critical point."
    cl = fut.result()
    found = cl["s"][cl["found"]]
    if found.size == 0:
        return f"It has **no wet critical point** on any of the {cl['s'].size} s_crit values of plot 6."
    return (f"It has a wet critical point at {found.size} of the {cl['s'].size} s_crit values of plot 6 "
            f"(between {found.min():g} and {found.max():g} d).")


def about_markdown():
    """The About text; every number in it is computed here from the code (cached theory)."""
    return ABOUT.format(
        literal_cp=_cp_sentence(ABOUT_S_CRIT, "literal") + " " + _line_sentence("literal") + " The plots say so.",
        perdof_cp=_cp_sentence(ABOUT_S_CRIT, "per-dof") + " " + _line_sentence("per-dof"),
        factors="/".join(f"{f:g}" for f in th.FAMILY_FACTORS),
        phi_o=float(wg.PHI_O), n_line=len(th.S_LINE), s_lo=f"{th.S_LINE[0]:g}", s_hi=f"{th.S_LINE[-1]:g}")


def _math_markup(tex, opts):
    """Math of the About text, kept in KaTeX's delimiters for the KaTeX pane to typeset."""
    d = "$$" if opts.get("display_mode") else "$"
    return d + html.escape(tex.strip(), quote=False) + d


def about_html():
    """The About text as HTML with its math in $...$ / $$...$$, which the About tab's KaTeX pane
    (``pn.pane.LaTeX``, KaTeX from Panel's own static files) typesets in the browser."""
    from markdown_it import MarkdownIt
    from mdit_py_plugins.dollarmath import dollarmath_plugin

    md = MarkdownIt("commonmark").use(dollarmath_plugin, renderer=_math_markup)
    return md.render(about_markdown())

CSS = """
@media (max-width: 800px) {
  #header a.title { font-size: 1.05em !important; max-width: calc(100vw - 130px); overflow: hidden;
                    text-overflow: ellipsis; white-space: nowrap; display: inline-block; }
}
.wg-readout-table td, .wg-readout-table th { padding: 1px 6px; border-bottom: 1px solid #eee; }
.wg-val-table td, .wg-val-table th { padding: 2px 6px; border-bottom: 1px solid #ddd; }
.wg-repro-table td, .wg-repro-table th { padding: 3px 6px; border-bottom: 1px solid #ddd; vertical-align: top; }
/* square corners on the main card: with rounded ones (and the card's paint containment) the
   compositor draws the whole card through an extra masked pass whenever anything in it
   repaints, e.g. every live frame (docs/performance-app.md) */
fast-card.pn-wrapper { border-radius: 0; }
"""



#: the tab labels wrap to a second row on a narrow window (else the last ones lie past its edge)
TABS_CSS = ":host(.bk-above) .bk-headers-wrapper { flex-wrap: wrap; }"


def _args():
    out = {}
    try:
        for k, v in (pn.state.session_args or {}).items():
            if v:
                out[k] = v[0].decode() if isinstance(v[0], bytes) else v[0]
    except Exception:  # pragma: no cover
        pass
    for k in ("s_crit", "T", "phi"):
        if k in out:
            try:
                out[k] = float(out[k])
            except ValueError:
                out.pop(k)
    return out


def _repro_html(rows):
    colors = {"reproduced": "#2e7d32", "erratum": "#ef6c00", "differs": "#c62828"}
    body = []
    for r in rows:
        st = str(r.get("status", ""))
        def cell(v):
            if isinstance(v, float):
                return f"{v:.6g}"
            return html.escape("" if v is None else str(v))
        body.append(f'<tr data-id="{cell(r.get("id"))}"><td><code>{cell(r.get("id"))}</code></td>'
                    f'<td>{cell(r.get("description"))}</td><td>{cell(r.get("paper"))}</td>'
                    f'<td>{cell(r.get("computed"))}</td>'
                    f'<td style="color:{colors.get(st, "#333")};font-weight:bold">{cell(st)}</td>'
                    f'<td style="font-size:0.85em">{cell(r.get("note"))}</td></tr>')
    return ('<div style="overflow-x:auto"><table class="wg-repro-table" style="border-collapse:collapse;font-size:0.9em">'
            '<thead><tr><th>id</th><th>claim</th><th>paper</th><th>computed</th><th>status</th><th>note</th>'
            '</tr></thead><tbody>' + "".join(body) + "</tbody></table></div>")


def _repro_pane():
    pane = pn.pane.HTML("computing the reproduction table …", css_classes=["wg-repro"], sizing_mode="stretch_width",
                        stylesheets=["td, th { padding: 3px 6px; border-bottom: 1px solid #ddd; vertical-align: top; }"])
    try:
        fut = th.reproduce_future()
    except Exception as exc:  # pragma: no cover
        pane.object = f"reproduce() is not available: {html.escape(str(exc))}"
        return pane
    doc = pn.state.curdoc

    def fill():
        try:
            rows = fut.result()
            pane.object = (f'<p>{len(rows)} claims of the paper checked by <code>wetgran.reproduce.reproduce()</code> '
                           '(also <code>python -m wetgran reproduce</code>).</p>' + _repro_html(rows))
        except Exception as exc:
            pane.object = f"<b>reproduce() failed:</b> {html.escape(repr(exc))}"
    if fut.done():
        fill()
    else:

        def done(f):
            def apply():
                fill()
            if doc is not None:
                doc.add_next_tick_callback(apply)
            else:  # pragma: no cover
                apply()
        fut.add_done_callback(done)
    return pane


def _destroyed(live):
    """Stop the session's periodic callback and drop its simulation (``live`` is None when the
    session ended before its live panel was built)."""
    frames = live.frame if live is not None else 0
    if live is not None:
        live.stop()
    print(f"wgdash: session destroyed, callback stopped after {frames} frames", file=sys.stderr, flush=True)


def create_app():
    """Build one session's template (call once per session)."""
    dash = Dashboard(_args())
    responsive.install(pn.state.curdoc)
    dash.sync_location()
    # The live panel (its four figures, the measure controls and a first simulation) is built
    # after the first paint: the first view is the equation-of-state tab, and a document with
    # fewer models is built faster on the server and in the browser.
    live_tab = pn.Column(pn.pane.Markdown("starting the live simulation …"), sizing_mode="stretch_width",
                         css_classes=["wg-live-slot"])
    holder = {}

    def build_live():
        if "live" not in holder:
            holder["live"] = tmpl.live = LivePanel(dash)
            live_tab.objects = [holder["live"].layout()]
            holder["live"].show(tabs.active == 1)
        return holder["live"]

    pn.state.on_session_destroyed(lambda ctx: _destroyed(holder.get("live")))
    P = dash.panes
    grid = responsive.wrap(P["phase"], P["ks_T"], P["ratio"], P["ks_phi"], P["critical_line"],
                           P["gab"], pn.Column(pn.pane.Markdown("**State at (φ, T, s_crit)**"), dash.readout),
                           css_classes=["wg-grid"])
    val = validation_tab()
    about = pn.pane.LaTeX("", renderer="katex", sizing_mode="stretch_width", css_classes=["wg-about"])
    eos = pn.Column(dash.reading_info, dash.phase_info, dash.iso_view, P["isotherms"], P["closeup"], grid, sizing_mode="stretch_width", name="Equation of state")
    tabs = pn.Tabs(("Equation of state", eos), ("Live simulation", live_tab),
                   ("Reproduction", pn.Column(_repro_pane(), sizing_mode="stretch_width")),
                   ("Validation", val),
                   ("About", about),
                   sizing_mode="stretch_width", css_classes=["wg-tabs"], dynamic=False,
                   stylesheets=[TABS_CSS])
    tabs.param.watch(under_lock(lambda e: build_live().show(True) if e.new == 1 else
                                holder["live"].show(False) if "live" in holder else None), "active")
    tabs.param.watch(under_lock(lambda e: val.fill() if e.new == 3 else None), "active")
    tabs.param.watch(lambda e: setattr(about, "object", about_html()) if e.new == 4 else None, "active")
    sidebar = [
        pn.pane.Markdown("#### State"), dash.s_w, dash.T_w, pn.Row(dash.T_fine), dash.phi_w, dash.notice,
        pn.pane.Markdown("#### Reading of the theory"), dash.conv_w, dash.sc_w,
        pn.pane.Markdown("#### Simulation"), dash.sim_w,
        pn.pane.Markdown("#### Export"), dash.download,
        pn.pane.Markdown(f"<small>wetgran {wg.__version__}; units d = 1, E_cb = 1. φ_J = {wg.PHI_J:.4f}.</small>"),
    ]
    title = "wetgran — equation of state of wet granular matter"
    kind = os.environ.get("WGDASH_TEMPLATE", "fast")
    if kind == "bootstrap":
        tmpl = pn.template.BootstrapTemplate(title=title, sidebar=sidebar, main=[tabs], sidebar_width=300,
                                             header_background="#1f5f8b", raw_css=[CSS], busy_indicator=None)
    else:
        tmpl = pn.template.FastListTemplate(title=title, sidebar=sidebar, main=[tabs], sidebar_width=300,
                                            accent="#1f5f8b", raw_css=[CSS], busy_indicator=None,
                                            font="Helvetica, Arial, sans-serif")
    tmpl.dash, tmpl.live = dash, None
    tmpl.build_live = build_live
    doc = pn.state.curdoc
    if doc is not None and getattr(doc, "session_context", None):
        # after the browser has drawn the first view: the live panel, then the next sessions' figures
        pn.state.onload(build_live)
        pn.state.onload(dash._build_closeup)   # hidden until "close-up" is chosen
        pn.state.onload(lambda: (prebuild.touch(), prebuild.refill()))
    else:                                 # no server (tests, notebooks): now
        build_live()
    return tmpl
