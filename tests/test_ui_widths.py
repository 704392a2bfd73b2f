"""The equation-of-state tab at 412, 768, 1280 and 2560 px wide, in the browser: no two text
boxes overlap, no text line is cut by its box, no plot title runs past its figure, and
no legend lies on the plot's frame (where the data are drawn).

Text boxes are the page's text lines (every text node's line boxes, through the shadow roots,
clipped by the boxes that clip them: header lines, widget and tab labels, the legends' labels,
which BokehJS 3 draws as HTML) and the figures' titles, which BokehJS draws on the canvas: their
geometry comes from the plot views (``Bokeh.index``)."""
from __future__ import annotations

import pytest

import pagejs
from test_ui_support import ARTIFACTS, open_app, settle, show_tab, wait_stable

pytestmark = pytest.mark.ui

WIDTHS = [412, 768, 1280, 1920, 2560]
#: tall enough that the whole tab is on screen (the template's main area scrolls inside)
HEIGHT = 7000
#: a text box overlaps another, or is cut, by more than this [px] (sub-pixel rounding aside)
TOL = 1.5


#: the page's text lines: [{text, box: [left, top, right, bottom], cut, node}], each clipped by
#: its clipping ancestors (through shadow hosts); ``cut``: a line that a box clips, neither
#: wholly shown nor wholly hidden (an ellipsis that ends it on purpose aside); ``node``: which text node it is a line of (the lines
#: of one node do not overlap; an ellipsis gives a node two boxes, the whole and the shown part)
JS_TEXT_LINES = pagejs.deep("""() => {
  const parent = (e) => e.parentElement ?? (e.getRootNode() instanceof ShadowRoot ? e.getRootNode().host : null);
  const clipOf = (el) => { let c = [-Infinity, -Infinity, Infinity, Infinity];
    for (let a = el; a; a = parent(a)) { const s = getComputedStyle(a);
      if (s.display === 'none' || s.visibility === 'hidden' || s.opacity === '0') return null;
      if (s.overflowX !== 'visible' || s.overflowY !== 'visible') { const r = a.getBoundingClientRect();
        c = [Math.max(c[0], r.left), Math.max(c[1], r.top), Math.min(c[2], r.right), Math.min(c[3], r.bottom)]; } }
    return c; };
  // text that its nearest clipping box ends with an ellipsis (shortened on purpose)
  const ellipsis = (el) => { for (let a = el; a; a = parent(a)) { const s = getComputedStyle(a);
      if (s.textOverflow === 'ellipsis') return true;
      if (s.overflowX !== 'visible') return false; }
    return false; };
  const out = [];
  let node = 0;
  for (const el of wgAll()) {
    let clip;
    for (const n of el.childNodes) {
      node += 1;
      if (n.nodeType !== 3 || !n.textContent.trim()) continue;
      if (clip === undefined) clip = clipOf(el);
      if (clip === null) break;
      const rg = document.createRange(); rg.selectNodeContents(n);
      for (const r of rg.getClientRects()) {
        if (r.width < 1 || r.height < 1) continue;
        const b = [Math.max(r.left, clip[0]), Math.max(r.top, clip[1]), Math.min(r.right, clip[2]), Math.min(r.bottom, clip[3])];
        if (b[2] - b[0] < 1 || b[3] - b[1] < 1) continue;          // wholly hidden (scrolled away)
        const cut = b[3] - b[1] < r.height - 2 || (b[2] - b[0] < r.width - 2 && !ellipsis(el));
        out.push({text: n.textContent.trim().slice(0, 60), box: b, cut, node});
      } } }
  return out;
}""")

#: the shown figures: {name, canvas, frame, titles: [{text, box}], legends: [box]}, boxes in page
#: coordinates [left, top, right, bottom]
JS_FIGURES = """() => {
  const views = [];
  const walk = (v) => { if (!v || views.includes(v)) return; views.push(v);
    for (const c of (v.child_views ?? [])) walk(c);
    if (v.renderer_views) for (const [, c] of v.renderer_views) walk(c); };
  for (const v of Object.values(Bokeh.index)) walk(v);
  const out = [];
  for (const v of views) {
    if (!v.renderer_views || !v.frame || !v.model.visible || !v.canvas_view) continue;
    const c = v.canvas_view.el.getBoundingClientRect();
    if (c.width < 1 || c.height < 1 || !v.canvas_view.el.checkVisibility({visibilityProperty: true})) continue;
    const box = (b) => [c.left + b.left, c.top + b.top, c.left + b.right, c.top + b.bottom];
    const fig = {name: v.model.name, canvas: [c.left, c.top, c.right, c.bottom], frame: box(v.frame.bbox),
                 titles: [], legends: []};
    for (const [m, rv] of v.renderer_views) {
      if (m.type === 'Title' && m.visible && m.text && rv.layout) {
        const size = rv._get_size(), pos = rv._get_position(), panel = rv.layout.bbox;
        fig.titles.push({text: m.text, box: [c.left + pos.sx, c.top + panel.top, c.left + pos.sx + size.width,
                                             c.top + panel.bottom]});
      }
      if (m.type === 'Legend' && m.visible && rv.bbox.width > 0) fig.legends.push(box(rv.bbox));
    }
    out.push(fig);
  }
  return out;
}"""


def _overlap(a, b):
    """How far the boxes a and b overlap in x and in y [px] (negative: apart)."""
    return min(a[2], b[2]) - max(a[0], b[0]), min(a[3], b[3]) - max(a[1], b[1])


def overlapping(boxes):
    """The pairs of ``boxes`` ([(label, [l, t, r, b], node)]) of different nodes that overlap by
    more than TOL both ways."""
    out = []
    for i, (la, a, na) in enumerate(boxes):
        for lb, b, nb in boxes[i + 1:]:
            if na == nb:
                continue
            dx, dy = _overlap(a, b)
            if dx > TOL and dy > TOL:
                out.append((la, lb, round(dx, 1), round(dy, 1)))
    return out


def layout_problems(lines, figures):
    """Every overlap of text boxes, text line cut, title past its figure and legend on
    its plot's frame (or past its figure), as readable strings."""
    problems = []
    boxes = [(f"text '{t['text']}'", t["box"], t["node"]) for t in lines]
    for f in figures:
        boxes += [(f"{f['name']} title '{t['text'][:60]}'", t["box"], (f["name"], i))
                  for i, t in enumerate(f["titles"])]
    for la, lb, dx, dy in overlapping(boxes):
        problems.append(f"overlap {dx} x {dy} px: {la} / {lb}")
    problems += [f"cut line: '{t['text']}'" for t in lines if t["cut"]]
    for f in figures:
        c = f["canvas"]
        for t in f["titles"]:
            b = t["box"]
            if b[2] > c[2] + TOL or b[0] < c[0] - TOL:
                problems.append(f"{f['name']} title cut: '{t['text'][:60]}' is {b[2] - b[0]:.0f} px from x = "
                                f"{b[0] - c[0]:.0f} in a figure {c[2] - c[0]:.0f} px wide")
        for b in f["legends"]:
            dx, dy = _overlap(b, f["frame"])
            if dx > TOL and dy > TOL:
                problems.append(f"{f['name']} legend on the frame: {dx:.0f} x {dy:.0f} px of its "
                                f"{b[2] - b[0]:.0f} x {b[3] - b[1]:.0f} px")
            if b[2] > c[2] + TOL or b[0] < c[0] - TOL:
                problems.append(f"{f['name']} legend past its figure: x {b[0] - c[0]:.0f} to {b[2] - c[0]:.0f} "
                                f"in {c[2] - c[0]:.0f} px")
    return problems


def test_overlap_finds_overlapping_boxes_only():
    """The check itself: overlapping boxes are found, touching and distant ones are not."""
    a = ("a", [0, 0, 100, 20], 1)
    assert overlapping([a, ("b", [50, 10, 150, 30], 2)]) == [("a", "b", 50, 10)]
    assert overlapping([a, ("same node", [50, 10, 150, 30], 1)]) == []
    assert overlapping([a, ("touching", [100, 0, 200, 20], 2), ("below", [0, 20, 100, 40], 3)]) == []
    assert overlapping([a, ("far", [300, 300, 400, 320], 2)]) == []
    fig = {"name": "f", "canvas": [0, 0, 300, 300], "frame": [50, 50, 290, 250],
           "titles": [{"text": "long", "box": [50, 0, 340, 20]}], "legends": [[60, 60, 120, 120]]}
    probs = layout_problems([], [fig])
    assert any("title cut" in p for p in probs) and any("legend on the frame" in p for p in probs)


#: true once the source ``name`` has data in its column ``col``
JS_HAS_DATA = ("([name, col]) => { const m = Bokeh.documents[0].get_model_by_name(name); if (!m) return false;"
               " const d = m.data; const v = d instanceof Map ? d.get(col) : d[col]; return !!v && v.length > 0; }")


def _check(page, width, tag):
    """The layout problems of the page's equation-of-state tab, once it is laid out."""
    settle(page)
    figures = wait_stable(page, lambda: page.evaluate(JS_FIGURES))      # laid out
    lines = page.evaluate(JS_TEXT_LINES)
    page.screenshot(path=str(ARTIFACTS / f"app-widths-{width}{tag}.png"), full_page=True)
    assert len(figures) >= 7, [f["name"] for f in figures]
    assert all(f["titles"] for f in figures), [f["name"] for f in figures if not f["titles"]]
    assert all(f["canvas"][3] <= HEIGHT for f in figures), "the tab is taller than the window"
    assert any("Reading shown" in t["text"] for t in lines)
    problems = layout_problems(lines, figures)
    assert not problems, f"{len(problems)} at {width} px{tag}:\n" + "\n".join(problems)


def _whole(page, width, tab):
    """No plot canvas of the shown tab reaches past the window, and the page does not scroll
    sideways."""
    boxes = wait_stable(page, lambda: page.evaluate(pagejs.PLOT_BOXES))     # laid out
    assert boxes, tab
    cut = [b for b in boxes if b[1] > width + 1 or b[0] < -1]
    assert not cut, (tab, cut)
    assert page.evaluate("() => document.documentElement.scrollWidth") <= width + 1, tab


@pytest.mark.parametrize("width", WIDTHS)
def test_no_text_overlaps_no_title_cut_no_legend_on_data(browser, app_url, width):
    """At ``width`` px (test-artifacts/app-widths-<width>.png): the text boxes of the tab (its
    header lines, widget and tab labels, legend labels and the figures' titles) do not overlap,
    no line is cut, every title fits its figure, every legend lies off its frame; on this tab
    and on the live simulation's (test-artifacts/app-widths-<width>-live.png) no plot reaches
    past the window and the page does not scroll sideways."""
    ctx = browser.new_context(viewport={"width": width, "height": HEIGHT})
    page = ctx.new_page()
    try:
        open_app(page, app_url)
        page.wait_for_function(JS_HAS_DATA, arg=["cl_line", "s"], timeout=90_000)
        _check(page, width, "")
        _whole(page, width, "Equation of state")
        show_tab(page, "Live simulation")
        page.wait_for_selector(".wg-frame", timeout=30_000)
        settle(page)
        _whole(page, width, "Live simulation")
        page.screenshot(path=str(ARTIFACTS / f"app-widths-{width}-live.png"), full_page=True)
    finally:
        ctx.close()


def test_closeup_and_the_other_reading_at_the_narrowest_width(browser, app_url):
    """The same at 412 px for per-dof (a dome, a critical point, other notes) with the close-up
    of the loop shown in place of plot 1 (test-artifacts/app-widths-412-closeup.png)."""
    width = WIDTHS[0]
    ctx = browser.new_context(viewport={"width": width, "height": HEIGHT})
    page = ctx.new_page()
    try:
        open_app(page, app_url, "?convention=per-dof")
        page.wait_for_function(JS_HAS_DATA, arg=["cl_line", "s"], timeout=90_000)
        page.locator(".wg-iso-view button", has_text="close-up").click()
        page.wait_for_function(JS_HAS_DATA, arg=["cu_family", "xs"], timeout=60_000)
        page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('fig_closeup').visible", timeout=30_000)
        _check(page, width, "-closeup")
    finally:
        ctx.close()
