"""What one live frame costs the browser, without the server in the loop (not a test).

    .venv/bin/python benchmarks/live_frame_browser.py --n 100 --rounds 4 --frames 120

The dashboard is served on loopback and opened in headless Chromium; the live panel
plays for 3 s (so that its disc and bridge sources hold a real state of N discs) and is
paused.  The page then replays frames itself: each frame moves the discs and the bridges
(new ``x``, ``y`` columns of the same lengths), and every ``OBS_EVERY``-th frame streams one
point to the three traces, moves their x range and rewrites the status line, which is what
the server's frames change (``app/wgdash/live.py``).  The changes are kept from going back
to the server (as the server's own changes are); the page's frame acknowledgement still
goes.  Each frame then waits for two animation frames.

Variants, alternated in one page (order reversed every other round):

* ``as served``: the dashboard as it is;
* ``position every paint``: the paint shim's third part off (``window.__wg_position_once =
  false``: every glyph renderer rewrites its position stylesheet on every paint, as
  BokehJS does);
* ``index every change``: the shim's fourth part off (``window.__wg_lazy_index = false``:
  every glyph builds its spatial index on every data change, as BokehJS does);
* ``rounded card``: the main card's rounded corners back (4 px, Panel's Fast default);
* ``circles one by one``: the shim's fifth part off (``window.__wg_batch_circles = false``:
  each disc's fill and outline styles set on its own, as BokehJS does);
* ``columns copied by index``: the shim's sixth part off (``window.__wg_fast_select = false``);
* ``all five``: the five parts above off together, i.e. the browser's side of a frame as
  plain BokehJS and Panel draw it (but for the trace legends, drawn by proxies).

With ``--parts``, the variants hide parts of the live figure instead: the discs' outlines
(``line_alpha`` 0), the bridges, the discs, both.

Prints the median Chromium CPU (all processes, from /proc) per frame and its ratio to
``as served`` in the same round, and, for ``as served``, the DOM mutations per frame
(stylesheet rewrites, legend rebuilds) seen by a MutationObserver on every shadow root.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import load_app as la  # noqa: E402
import pagejs  # noqa: E402  (the JS the browser tests use too)

OBS_EVERY = 8       # app/wgdash/live.py
VARIANTS = {"as served": "", "circles one by one": "nobatch", "columns copied by index": "noselect", "position every paint": "pos",
            "index every change": "idx", "rounded card": "radius", "all five": "pos idx radius nobatch noselect"}
#: --parts: what the live figure's parts cost (hidden in the page, as served otherwise)
PARTS = {"as served": "", "disc outlines off": "nooutline", "bridges hidden": "nobridges",
         "discs hidden": "nodiscs", "discs and bridges hidden": "nodiscs nobridges"}

JS_SETUP = """(obsEvery) => {
  const doc = Bokeh.documents[0];
  const get = (n) => doc.get_model_by_name(n);
  const discs = get('sim_discs'), br = get('sim_bridges'), tr = get('sim_traces'), tx = get('sim_trace_x');
  const col = (d, k) => d instanceof Map ? d.get(k) : d[k];
  const x0 = Float32Array.from(col(discs.data, 'x')), y0 = Float32Array.from(col(discs.data, 'y'));
  const bx0 = Float32Array.from(col(br.data, 'x')), by0 = Float32Array.from(col(br.data, 'y'));
  let status = null;
  for (const m of doc.all_models) if (m.css_classes && m.css_classes.includes('wg-sim-status')) status = m;
  // the replayed changes stand for the server's: they do not go back to it
  const mine = new Set([discs, br, tr, tx, status]);
  for (const [cb, batches] of doc._callbacks) {
    if (batches && String(cb).includes('_document_changed')) {
      doc._callbacks.delete(cb);
      const drop = (ev) => ev.model != null && mine.has(ev.model);
      doc._callbacks.set((ev) => {
        if (ev.events) { for (const e of ev.events) if (!drop(e)) cb(e); return; }
        if (!drop(ev)) cb(ev);
      }, true);
      break;
    }
  }
  const style = document.createElement('style'); document.head.appendChild(style);
  const raf2 = () => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  let t = 0;
  const fig = get('fig_sim'), circ = fig.renderers[0], line = fig.renderers[1];
  window.__wgframes = async (variant, frames) => {
    window.__wg_position_once = !variant.includes('pos');
    window.__wg_lazy_index = !variant.includes('idx');
    window.__wg_batch_circles = !variant.includes('nobatch');
    window.__wg_fast_select = !variant.includes('noselect');
    circ.glyph.line_alpha = variant.includes('nooutline') ? 0 : 1;
    circ.visible = !variant.includes('nodiscs');
    line.visible = !variant.includes('nobridges');
    style.textContent = variant.includes('radius') ? 'fast-card.pn-wrapper { border-radius: 4px !important; }' : '';
    await raf2();
    for (let i = 0; i < frames; i++) {
      const j = 0.02 * Math.sin(i);
      const x = x0.map(v => v + j), y = y0.map(v => v - j);
      if (discs.data instanceof Map) { const d = new Map(discs.data); d.set('x', x); d.set('y', y); discs.data = d; }
      else discs.data = {...discs.data, x: x, y: y};
      br.data = new Map([['x', bx0.map(v => v + j)], ['y', by0.map(v => v - j)]]);
      if (i % obsEvery == 0) {
        t += 0.8;
        tr.stream({t: [t], T: [0.15 + 0.01 * Math.sin(t)], P: [0.5 + 0.01 * Math.cos(t)], K: [2 + 0.1 * Math.sin(t)]}, 400);
        tx.setv({start: Math.max(0, t - 320), end: t});
        if (status) status.text = '<div style="font-size:0.85em">frame ' + i + '; MD time ' + t.toFixed(1) + '</div>';
      }
      await raf2();
    }
    return true;
  };
  return {discs: x0.length, bridge_points: bx0.length, status: status != null};
}"""

JS_MUTATIONS = """async (frames) => {
  await window.__wgframes('', frames);
  window.__wgmutobs.disconnect();
  const C = window.__wgmut;
  for (const k in C) C[k] = Math.round(1000 * C[k] / frames) / 1000;
  return C;
}"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100, help="discs (a multiple of 100, 100-2000)")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--frames", type=int, default=120, help="frames per variant and round")
    ap.add_argument("--parts", action="store_true", help="hide parts of the live figure instead")
    ap.add_argument("--only", default=None, help="comma-separated variant names to run (with 'as served')")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.n % 100 or not 100 <= a.n <= 2000:
        ap.error(f"--n must be a multiple of 100 from 100 to 2000 (the live panel's N slider), not {a.n}")
    if a.rounds < 1 or a.frames < 1:
        ap.error("--rounds and --frames must be at least 1")
    from playwright.sync_api import sync_playwright

    srv = la.Server()
    variants = PARTS if a.parts else VARIANTS
    if a.only:
        keep = {"as served", *(v.strip() for v in a.only.split(","))}
        if unknown := keep - set(variants):
            ap.error(f"--only: unknown variants {sorted(unknown)}; choose from {sorted(variants)}")
        variants = {k: v for k, v in variants.items() if k in keep}
    res = {v: [] for v in variants}
    try:
        with sync_playwright() as p:
            b = la._browser(p)
            page = b.new_context(viewport={"width": 1500, "height": 1100}).new_page()
            la.open_live(page, srv.url, a.n)
            play = page.locator(".wg-play button").first
            play.click()
            page.wait_for_timeout(3000)
            play.click()
            page.wait_for_timeout(2000)
            page.mouse.move(0, 0)
            setup = page.evaluate(JS_SETUP, OBS_EVERY)
            assert page.evaluate("() => window.__wg_paintshim") == "applied"
            page.evaluate("() => window.__wgframes('', 30)")           # warm-up
            page.evaluate(pagejs.MUTATION_WATCH)
            mutations = page.evaluate(JS_MUTATIONS, 60)
            names = list(variants)
            for r in range(a.rounds):
                for v in (names if r % 2 == 0 else names[::-1]):
                    c0, t0 = la.chromium_cpu(), time.time()
                    page.evaluate(f"() => window.__wgframes({json.dumps(variants[v])}, {a.frames})")
                    res[v].append((1e3 * la.chromium_cpu_since(c0) / a.frames, 1e3 * (time.time() - t0) / a.frames))
            b.close()
    finally:
        srv.stop()
    base = res["as served"]
    out = {"n": a.n, "frames": a.frames, "rounds": a.rounds, "setup": setup, "mutations_per_frame": mutations,
           "variants": {}}
    print(f"N = {a.n}, {a.frames} frames x {a.rounds} rounds; {setup}")
    print(f"{'variant':24s} {'Chromium CPU ms/frame':>22s} {'ratio to as served':>19s} {'wall ms/frame':>14s}")
    for v, rows in res.items():
        cpu = [x[0] for x in rows]
        ratio = statistics.median(x[0] / y[0] for x, y in zip(rows, base))
        wall = statistics.median(x[1] for x in rows)
        out["variants"][v] = {"cpu_ms_per_frame": [round(c, 2) for c in cpu], "median": round(statistics.median(cpu), 2),
                              "ratio_to_as_served": round(ratio, 3), "wall_ms_per_frame": round(wall, 1)}
        print(f"{v:24s} {statistics.median(cpu):14.1f} ({min(cpu):.1f}-{max(cpu):.1f}) {ratio:12.3f} {wall:14.1f}")
    print("DOM mutations per frame (as served):", json.dumps(mutations))
    if a.out:
        la.emit(out, a.out)


if __name__ == "__main__":
    main()
