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

#: {x, y, width, height} on screen of the live panel's figure (the first square canvas at
#: least 250 px wide)
SIM_CANVAS_BOX = deep("""() => {
  const c = wgAll().filter(e => e.tagName == 'CANVAS' && e.width >= 250 && e.width == e.height)[0].getBoundingClientRect();
  return {x: c.x, y: c.y, width: c.width, height: c.height};
}""")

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
