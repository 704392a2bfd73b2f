"""A browser-side shim that takes six avoidable costs out of BokehJS repaints.

BokehJS 3.9 does these on every paint or data change of every renderer; the first two cost
the dashboard about 20-30 ms of the browser's main thread per slider step, the third to
sixth about 10, 6, 10-20 and 15 % of the browser's CPU per live frame (docs/performance-app.md):

1. Each scalar visual property (line colour, fill alpha, text font, ...) is first looked
   up as a CSS variable, ``getComputedStyle(el).getPropertyValue("--bk-...")``, which
   forces a style recalculation whenever the page's styles are dirty (upstream report:
   bokeh/bokeh#15286, open).  The dashboard defines no ``--bk-*`` variables (neither do
   Panel's templates), so the lookup always returns "" and the model's value is used.
2. Each renderer rewrites its ``:host`` position stylesheet (``InlineStyleSheet``) even
   when the text is the same, which dirties the styles again for the next lookup.
3. A glyph renderer's position is its data's bounding box on screen, so the stylesheet
   of a renderer whose data move (the live panel's discs and bridges, every frame) is new
   on every paint: a style recalculation, layout and hit test of the page per frame, for
   an element that is empty (a glyph is drawn on the canvas, not in its element).
4. Each glyph builds a spatial index of its data whenever the data change, also where
   nothing asks for it: the live panel's 12,000 bridge points every frame, while only
   hover and selection tools, viewport culling and data ranges read it; and each plot
   reads all its renderers' bounds (from the index) on every paint after a data change,
   to update its ``DataRange1d``'s, also when it has none.
5. A circle glyph sets the canvas's fill and stroke styles for each circle, from a colour
   string built for it and parsed by the canvas: 2 x 2000 times per live frame at
   N = 2000, where the discs have at most 21 fill colours and one outline style.
6. A glyph takes each column of its data through its view's index set
   (``BitSet.select``), which copies it element by element through a list of the set's
   indices, also when the set holds every row (always, on this page): 35,000 elements
   per live frame at N = 2000.

The shim answers (1) with "" at once (what the lookup returns on this page anyway), makes
(2) skip identical rewrites, and (3) positions an empty glyph-renderer element once, at its
first paint (an element with content, e.g. a renderer's menu, is still positioned on every
paint), (4) builds the index on its first read after a change instead and skips the
bounds of a plot whose ranges are all ``Range1d``'s, (5) draws a circle glyph whose outline
and fill alpha are the same for all circles (and that has no hatch) colour by colour, with
the styles set once per colour, and (6) copies a column taken through a set of every row in
one go. Only the fifth changes what is drawn: it draws the circles of one colour after those
of another, which moves the anti-aliasing of a few pixels where two discs of different
colours touch (tests/test_ui_app.py). It is applied once per page on Bokeh's
``document_ready``; ``window.__wg_paintshim`` says whether it was applied ("applied", or why
not), and it does nothing on a BokehJS without these internals.

Each part is a workaround of ``wgdash.workarounds`` (``paint_css_variables``,
``paint_same_stylesheet``, ``paint_position_once``, ``paint_lazy_index``,
``paint_batch_circles``, ``paint_fast_select``), gated there on the installed Bokeh's version
(the server serves its own BokehJS); the page gets the active ones.  Switched off with the
registry's switch (``WETGRAN_WORKAROUNDS=paint_*`` serves the app without the shim); in the
page, ``window.__wg_position_once = false`` turns (3) off, ``window.__wg_lazy_index = false``
(4), ``window.__wg_batch_circles = false`` (5) and ``window.__wg_fast_select = false`` (6)
(for side-by-side measurements, ``benchmarks/live_frame_browser.py``).
"""
from __future__ import annotations

import json

from bokeh.models import CustomJS

from . import workarounds

#: the registry's name of each part -> its key in SHIM_JS
PARTS = {"paint_css_variables": "css", "paint_same_stylesheet": "sheet", "paint_position_once": "position",
         "paint_lazy_index": "index", "paint_batch_circles": "circles", "paint_fast_select": "select"}

SHIM_JS = """
if (window.__wg_paintshim === undefined) {
  window.__wg_paintshim = (() => {
    try {
      const on = new Set(__WG_PARTS__);   // the parts to apply (the registry's active ones)
      const req = window.Bokeh && window.Bokeh.require;
      if (!req) return "no Bokeh.require";
      const VP = req("core/visuals/visual").VisualProperties;
      const SS = req("core/dom").InlineStyleSheet;
      if ((on.has("css") && !(VP && VP.prototype._get_css_value)) ||
          (on.has("sheet") && !(SS && SS.prototype._update))) return "BokehJS internals differ";
      if (on.has("css")) VP.prototype._get_css_value = function () { return ""; };
      if (on.has("sheet")) {
        const update = SS.prototype._update;
        SS.prototype._update = function (css) {
          if (this.el.textContent !== css) update.call(this, css);
        };
      }
      const GRV = req("models/renderers/glyph_renderer").GlyphRendererView;
      if (on.has("position") && GRV && GRV.prototype.update_position) {
        const position = GRV.prototype.update_position;
        GRV.prototype.update_position = function () {
          if (this.__wg_positioned && window.__wg_position_once !== false) {
            let empty = true;
            for (const c of this.shadow_el.children) {
              if (c.tagName !== "STYLE" && c.tagName !== "LINK") { empty = false; break; }
            }
            if (empty) return;
          }
          this.__wg_positioned = true;
          position.call(this);
        };
      }
      const GV = req("models/glyphs/glyph").GlyphView;
      const index = GV && Object.getOwnPropertyDescriptor(GV.prototype, "index");
      if (on.has("index") && GV && GV.prototype.index_data && index && index.get) {
        const build = GV.prototype.index_data;
        GV.prototype.index_data = function () {
          if (window.__wg_lazy_index === false) return build.call(this);
          this._index = null;
          this.__wg_index_stale = true;
        };
        Object.defineProperty(GV.prototype, "index", {
          configurable: true,
          get() {
            if (this.__wg_index_stale) {
              this.__wg_index_stale = false;
              build.call(this);
            }
            return index.get.call(this);
          },
        });
        // the index's main reader: every paint after a data change, a plot computes all its
        // renderers' bounds for its DataRange1d's -- also when it has none (Range1d only)
        const RM = req("models/plots/range_manager").RangeManager;
        const DR = req("models/ranges/data_range1d").DataRange1d;
        if (RM && DR && RM.prototype._update_dataranges) {
          const update = RM.prototype._update_dataranges;
          RM.prototype._update_dataranges = function (frame) {
            if (window.__wg_lazy_index !== false) {
              let auto = false;
              for (const [, r] of frame.x_ranges) if (r instanceof DR) { auto = true; break; }
              if (!auto) for (const [, r] of frame.y_ranges) if (r instanceof DR) { auto = true; break; }
              if (!auto) return;     // nothing to update (the rest is about DataRange1d's follow)
            }
            update.call(this, frame);
          };
        }
      }
      // (5) circles that share one outline style, grouped by fill colour: the canvas's fill and
      // stroke styles set once per colour and once, in place of per circle (2 x 2000 colour
      // strings built and parsed per live frame at N = 2000).  Each circle is still its own
      // path: the canvas draws a path of one full arc as an oval, much faster than a path of
      // many (one path per colour cost 1.14-1.26 times as much as this at N = 2000).
      const CV = req("models/glyphs/circle").CircleView;
      if (on.has("circles") && CV && CV.prototype._paint) {
        const paint = CV.prototype._paint;
        const scalar = (v, names) => names.every((a) => v[a] != null && v[a].is_Scalar && v[a].is_Scalar());
        CV.prototype._paint = function (ctx, indices, data) {
          const {fill, line, hatch} = this.visuals;
          if (window.__wg_batch_circles === false || hatch.doit || fill.v_doit == null || line.v_doit == null ||
              !scalar(fill, ["fill_alpha"]) || !scalar(line, line.attrs))
            return paint.call(this, ctx, indices, data);
          const {sx, sy, sradius} = {...this, ...data};
          const groups = new Map();     // fill colour (RGBA as an integer) -> circles
          let first = -1;               // the first circle drawn (its outline style is all's)
          for (const i of indices) {
            if (!isFinite(sx[i] + sy[i] + sradius[i])) continue;
            if (first < 0) first = i;
            const c = fill.fill_color.get(i);
            const g = groups.get(c);
            if (g === undefined) groups.set(c, [i]); else g.push(i);
          }
          if (first < 0) return;
          const stroke = line.doit && line.v_doit(first);
          if (stroke) line.set_vectorize(ctx, first);
          for (const g of groups.values()) {
            const filled = fill.v_doit(g[0]);
            if (filled) fill.set_vectorize(ctx, g[0]);
            for (const i of g) {
              ctx.beginPath();
              ctx.arc(sx[i], sy[i], sradius[i], 0, 2 * Math.PI, false);
              if (filled) ctx.fill();
              if (stroke) ctx.stroke();
            }
          }
        };
      }
      // (6) a glyph takes its columns through its view's index set (BitSet.select), which
      // copies them element by element through a list of the set's indices, also when the set
      // holds every row (always, on this page): copy such a column in one go
      const BS = req("core/util/bitset").BitSet;
      if (on.has("select") && BS && BS.prototype.select) {
        const select = BS.prototype.select;
        BS.prototype.select = function (array) {
          if (window.__wg_fast_select !== false && this.size <= array.length && this.count === this.size &&
              typeof array.slice === "function")
            return array.slice(0, this.size);
          return select.call(this, array);
        };
      }
      return "applied";
    } catch (e) {
      return "not applied: " + e;
    }
  })();
}
"""


def shim_js(parts):
    """SHIM_JS applying ``parts`` (registry names, see PARTS) alone."""
    return SHIM_JS.replace("__WG_PARTS__", json.dumps(sorted(PARTS[p] for p in parts)))


def install(doc, parts=None):
    """Run the shim's ``parts`` (default: the registry's active ones) in the browser when
    ``doc`` (a Bokeh Document) is ready; with no part, nothing is sent."""
    parts = workarounds.browser_parts() if parts is None else list(parts)
    if doc is not None and parts:
        doc.js_on_event("document_ready", CustomJS(code=shim_js(parts)))
