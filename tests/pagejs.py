"""JavaScript that the browser tests and the app benchmarks evaluate in the dashboard's page.

BokehJS and Panel draw into shadow roots, so ``document.querySelectorAll`` does not see the
page's elements; every snippet that looks for one walks the shadow roots with ``DEEP``'s
helpers (no tests here)."""
from __future__ import annotations

#: ``wgAll()``: every element of the page, in document order, through every shadow root;
#: ``wgRoots()``: the document and every shadow root in it
DEEP = """const wgAll = () => { const all = [];
    const walk = (r) => { for (const el of r.querySelectorAll('*')) { all.push(el); if (el.shadowRoot) walk(el.shadowRoot); } };
    walk(document); return all; };
  const wgRoots = () => [document, ...wgAll().filter((e) => e.shadowRoot).map((e) => e.shadowRoot)];
"""


#: ``wgPlotView(name)``: the BokehJS view of the plot named ``name`` (its ``renderer_views``
#: map each renderer model to its view), found through every view of the page
VIEWS = """const wgPlotView = (name) => { const views = [];
    const walk = (v) => { if (!v || views.includes(v)) return; views.push(v);
      for (const c of (v.child_views ?? [])) walk(c);
      if (v.renderer_views) for (const [, c] of v.renderer_views) walk(c); };
    for (const v of Object.values(Bokeh.index)) walk(v);
    return views.find((v) => v.model.name === name && v.renderer_views); };
"""


def inject(fn: str, *helpers: str) -> str:
    """The JS arrow function ``fn`` (``"(args) => { body }"`` or ``"async (args) => { body }"``)
    with the ``helpers`` (snippets such as ``DEEP`` or ``VIEWS``) at the top of its body."""
    head, sep, body = fn.partition("=> {")
    if not sep:
        raise ValueError("inject() takes an arrow function with a block body: (args) => { ... }")
    return f"{head}=> {{ {''.join(helpers)}{body}"


def deep(fn: str) -> str:
    """The JS arrow function ``fn`` with ``DEEP``'s helpers in its body."""
    return inject(fn, DEEP)


def with_views(fn: str) -> str:
    """The JS arrow function ``fn`` with ``VIEWS``' helper in its body."""
    return inject(fn, VIEWS)


#: Count the DOM mutations on every root from now on, in ``window.__wgmut``: {"<type>
#: <attribute> <tag> in <first class of the shadow host, or document>": count}; stop with
#: ``window.__wgmutobs.disconnect()``.  Returns the number of roots watched.
MUTATION_WATCH = deep("""() => {
  const roots = wgRoots();
  if (window.__wgmutobs) window.__wgmutobs.disconnect();   // one watch at a time on a page
  const C = window.__wgmut = {};
  const obs = window.__wgmutobs = new MutationObserver((ms) => { for (const m of ms) {
    const t = m.target.nodeType == 1 ? m.target : m.target.parentElement;
    const host = t && t.getRootNode().host;
    const k = m.type + ' ' + (m.attributeName || '') + ' ' + (t ? t.tagName.toLowerCase() : '?') +
              ' in ' + (host ? String(host.className).split(' ')[0] : 'document');
    C[k] = (C[k] || 0) + 1; } });
  for (const r of roots) obs.observe(r, {subtree: true, attributes: true, childList: true, characterData: true});
  return roots.length;
}""")

#: Whether a Bokeh tooltip showing ``label`` is on screen
TOOLTIP_SHOWN = deep("""(label) => {
  return wgAll().some(e => e.classList && e.classList.contains('bk-Tooltip') && getComputedStyle(e).display !== 'none'
                       && (e.shadowRoot ? e.shadowRoot.textContent : e.textContent).includes(label));
}""")

#: {x, y, width, height} on screen of the live panel's disc canvas
SIM_CANVAS_BOX = """() => {
  const c = window.__wg_live.canvas.getBoundingClientRect();
  return {x: c.x, y: c.y, width: c.width, height: c.height};
}"""

#: What the live disc canvas shows, read from its pixels: {n, discs_ok, discs_wrong_palette,
#: bridges, bridges_red, control_pairs, control_red}.  A disc is ``ok`` where one of 8 points
#: at 0.45 of its radius from its centre has its palette colour (within 2 of 255 per channel;
#: ``wrong_palette``: the same with the next palette colour, a control); a bridge (drawn, not
#: across a box edge) is ``red`` where a pixel within 1 of its midpoint is red (red minus the
#: larger of green and blue > 40: the bridges' #b00020 alone, anti-aliased, among the bond
#: colours); the control: midpoints of neighbouring discs (closer than 1.2 d) without a bridge.
LIVE_PIXELS = """() => {
  const s = window.__wg_live, cv = s.canvas, k = s.px_per_d, W = cv.width, H = cv.height;
  const img = cv.getContext('2d').getImageData(0, 0, W, H).data;
  const px = (x, y) => { x = Math.round(x); y = Math.round(y);
    if (x < 0 || y < 0 || x >= W || y >= H) return null; const o = 4 * (y * W + x); return [img[o], img[o + 1], img[o + 2]]; };
  const hex = (c) => [1, 3, 5].map((i) => parseInt(c.slice(i, i + 2), 16));
  const n = s.n, pos = s.pos, pal = s.palette.map(hex);
  const near = (p, c) => p && p.every((v, j) => Math.abs(v - c[j]) <= 2);
  let ok = 0, wrong = 0;
  for (let i = 0; i < n; i++) {
    const r = 0.5 * s.diameters[i] * k, c = pal[Math.min(s.colours[i], pal.length - 1)];
    const w = pal[(Math.min(s.colours[i], pal.length - 1) + 1) % pal.length];
    let a_ok = false, a_wrong = false;
    for (let a = 0; a < 8; a++) {
      const p = px(pos[2 * i] * k + 0.45 * r * Math.cos(a * Math.PI / 4), H - pos[2 * i + 1] * k + 0.45 * r * Math.sin(a * Math.PI / 4));
      a_ok = a_ok || near(p, c); a_wrong = a_wrong || near(p, w);
    }
    ok += a_ok; wrong += a_wrong;
  }
  const red = (x, y) => { for (let dx = -1; dx <= 1; dx++) for (let dy = -1; dy <= 1; dy++) {
    const p = px(x + dx, y + dy); if (p && p[0] - Math.max(p[1], p[2]) > 40) return true; } return false; };
  const mid = (i, j) => [0.5 * (pos[2 * i] + pos[2 * j]) * k, H - 0.5 * (pos[2 * i + 1] + pos[2 * j + 1]) * k];
  const bonded = new Set(), hx = 0.5 * s.box[0], hy = 0.5 * s.box[1];
  let bridges = 0, bridges_red = 0, pairs = 0, pairs_red = 0;
  for (let q = 0; q + 1 < s.bonds.length; q += 2) {
    const i = s.bonds[q], j = s.bonds[q + 1];
    bonded.add(i * 65536 + j); bonded.add(j * 65536 + i);
    if (Math.abs(pos[2 * i] - pos[2 * j]) >= hx || Math.abs(pos[2 * i + 1] - pos[2 * j + 1]) >= hy) continue;
    bridges++; bridges_red += red(...mid(i, j));
  }
  for (let i = 0; i < n && pairs < 400; i++) for (let j = i + 1; j < n; j++) {
    const dx = pos[2 * i] - pos[2 * j], dy = pos[2 * i + 1] - pos[2 * j + 1];
    if (dx * dx + dy * dy < 1.44 && !bonded.has(i * 65536 + j)) { pairs++; pairs_red += red(...mid(i, j)); }
  }
  return {n, discs_ok: ok, discs_wrong_palette: wrong, bridges, bridges_red, control_pairs: pairs, control_red: pairs_red};
}"""

#: [left, right, width] of every drawn plot canvas on screen
PLOT_BOXES = deep("""() => {
  const out = [];
  for (const el of wgAll()) if (el.tagName === 'CANVAS' && el.width > 0) {
    const r = el.getBoundingClientRect();
    if (r.width > 0 && r.height > 0) out.push([r.left, r.right, r.width]); }
  return out;
}""")

#: {key: value text} of the state readout table, or null before it is drawn
READOUT = deep("""() => {
  const t = wgAll().find((el) => el.classList && el.classList.contains('wg-readout-table'));
  if (!t) return null;
  const out = {};
  for (const tr of t.querySelectorAll('tr[data-key]')) {
    const v = tr.querySelector('.wg-val');
    if (v) out[tr.dataset.key] = v.textContent;
  }
  return out;
}""")
