"""Any window size: the sidebar starts collapsed on a narrow window (the Fast template's own
``closeNav``, run once on Bokeh's ``document_ready``; its menu button opens it again), the
helpers lay panels out as wrapping flex boxes whose items keep a readable minimum width, and
the figures' legends and titles are fitted to their figures' widths in the browser (``FIT_JS``)."""
from __future__ import annotations

import panel as pn
from bokeh.models import CustomJS, Title

#: below this window width [px] the sidebar starts collapsed
NARROW_PX = 800
#: smallest width [px] of one plot in a wrapping row (two side by side from ~2 x this)
ITEM_MIN_PX = 340
#: room [px] kept free for the toolbar beside a figure's title lines
TOOLBAR_PX = 44
#: a title line too wide for its figure is drawn down to this fraction of its font size
MIN_FONT_SCALE = 0.6
#: between two looks of ``FIT_JS`` for figures that need fitting [ms]
FIT_POLL_MS = 250

JS = f"""
if (window.innerWidth < {NARROW_PX} && typeof closeNav === "function") {{
  try {{ closeNav(); }} catch (e) {{}}
}}
"""

#: the tag of the figures that ``FIT_JS`` fits (``fit_on_change`` gives it)
FIT_TAG = "wg-fit"

#: ``window.wgFit(doc)``: fit every shown figure of ``doc`` tagged FIT_TAG whose frame width,
#: title texts or legend labels differ from when it was last fitted (model properties only):
#: each legend below a frame gets as many columns as the frame's width (``inner_width``, set by
#: BokehJS's layout) holds, each title line too wide for the frame a smaller font (from its own
#: size down to MIN_FONT_SCALE of it).  Installed once per page on document_ready; it looks on every
#: animation frame for a second after a window resize, a title's text or a figure's visibility
#: changed, and every FIT_POLL_MS otherwise (a layout that came later, a tab shown).
FIT_JS = f"""
if (!window.wgFit) {{
  const ctx = document.createElement("canvas").getContext("2d");
  const scalar = (v) => (v != null && typeof v === "object" && "value" in v) ? v.value : v;
  const width = (font, text) => {{ ctx.font = font;
    return Math.max(0, ...String(text).split("\\n").map((l) => ctx.measureText(l).width)); }};
  const base = new WeakMap();            // a title's own font size, before any fitting
  const labels = (leg) => {{ const out = [];
    for (const it of leg.items) {{
      if (it.visible === false || it.label == null) continue;
      const lab = it.label;
      if (typeof lab === "string") out.push(lab);
      else if ("value" in lab) out.push(lab.value);
      else if ("field" in lab && it.renderers.length) {{
        const col = it.renderers[0].data_source.get_column(lab.field) ?? [];
        for (const v of new Set(Array.from(col, String))) out.push(v); }} }}
    return out.filter((l) => l !== ""); }};
  const fitLegend = (leg, W) => {{
    const labs = labels(leg);
    if (!labs.length) return;
    const font = `${{scalar(leg.label_text_font_style)}} ${{scalar(leg.label_text_font_size)}} ${{scalar(leg.label_text_font)}}`;
    const item = Math.max(...labs.map((l) => width(font, l))) + leg.glyph_width + leg.label_standoff + 8;
    const room = W - 2 * leg.margin - 2 * leg.padding;
    const n = Math.max(1, Math.min(labs.length, Math.floor((room + leg.spacing) / (item + leg.spacing))));
    if (leg.ncols !== n) leg.ncols = n; }};
  const fitTitle = (t, room) => {{
    if (!t.text) return;
    if (!base.has(t)) base.set(t, scalar(t.text_font_size));
    const size = base.get(t), m = /^([0-9.]+)(pt|px)$/.exec(size);
    if (!m) return;
    const w = width(`${{scalar(t.text_font_style)}} ${{size}} ${{scalar(t.text_font)}}`, t.text);
    const k = Math.max({MIN_FONT_SCALE}, Math.min(1, (room - t.offset) / w));
    const want = k >= 1 ? size : `${{(Math.floor(parseFloat(m[1]) * k * 10) / 10)}}${{m[2]}}`;
    if (scalar(t.text_font_size) !== want) t.text_font_size = want; }};
  const seen = new WeakMap();            // a plot's width and texts when it was last fitted
  const fitAll = (doc) => {{
    for (const p of doc.all_models) {{
      const prop = p.properties?.inner_width;
      if (prop == null || prop.is_unset || !p.visible || !(p.inner_width > 0) || !p.tags.includes("{FIT_TAG}")) continue;
      const W = p.inner_width;
      const legends = p.below.filter((l) => l.type === "Legend");
      const titles = [p.title, ...p.above].filter((t) => t != null && t.type === "Title");
      const key = [W, ...titles.map((t) => t.text), ...legends.map((l) => labels(l).join("\\n"))].join("\\t");
      if (seen.get(p) === key) continue;
      seen.set(p, key);
      for (const leg of legends) fitLegend(leg, W);
      // (the toolbar shares the row of the title line next to the frame: every line keeps room)
      const room = W - (p.toolbar_location === "above" ? {TOOLBAR_PX} : 0);
      for (const t of titles) fitTitle(t, room); }} }};
  let frames = 0, doc = null;
  const loop = () => {{ fitAll(doc); if (--frames > 0) requestAnimationFrame(loop); }};
  window.wgFit = (d) => {{ doc = d ?? doc; if (doc == null) return; const idle = frames <= 0; frames = 60;
    if (idle) requestAnimationFrame(loop); }};
  window.addEventListener("resize", () => window.wgFit());
  setInterval(() => {{ if (doc != null) fitAll(doc); }}, {FIT_POLL_MS});
}}
window.wgFit(cb_obj.document ?? Bokeh.documents[0]);
"""

KICK = "if (window.wgFit) window.wgFit(cb_obj.document);"


def install(doc):
    if doc is not None:
        doc.js_on_event("document_ready", CustomJS(code=JS))
        doc.js_on_event("document_ready", CustomJS(code=FIT_JS))


def fit_on_change(figs):
    """Fit ``figs`` to their widths in the browser (``FIT_JS``), at once when a title's text or a
    figure's visibility changes."""
    kick = CustomJS(code=KICK)
    for f in figs:
        if FIT_TAG not in f.tags:
            f.tags = [*f.tags, FIT_TAG]
        f.js_on_change("visible", kick)
        for t in [f.title, *f.above]:
            if isinstance(t, Title):
                t.js_on_change("text", kick)
    return kick


def wrap(*items, basis=460, css_classes=None):
    """A wrapping row: each item grows from ``basis`` px and never shrinks below ITEM_MIN_PX."""
    for it in items:
        it.styles = {**(it.styles or {}), "flex": f"1 1 {basis}px", "min-width": f"min({ITEM_MIN_PX}px, 100%)"}
        it.sizing_mode = "stretch_width"
    return pn.FlexBox(*items, flex_wrap="wrap", sizing_mode="stretch_width", css_classes=css_classes or [])
