"""One registered workaround of the served app (app/wgdash/workarounds.py), A/B in interleaved
windows: two servers, one with the workaround switched off (``WETGRAN_WORKAROUNDS=<pattern>``, "0"
below) and one with every workaround on ("1"), a live page on each, playing in turn.

    python benchmarks/live_ab_servers.py lazy_patch_references 2000 [rounds]

Each round plays each page for 6 s (after 1.5 s of warm-up), in alternating order, and
prints frames/s and the server's and Chromium's CPU per frame; then the medians.  On this
machine, whose speed drifts by tens of per cent within minutes, separate runs of
``load_app.py fps`` compare unlike stretches; windows a few seconds apart do not.  Live
settings as in ``load_app.py fps`` (the app's defaults: constant-force bridges, live
n_steps, Andersen rate 1, seed 0, phi 0.8, T 0.3, s_crit 0.07, 0.1 time units per frame)."""
import os
import statistics as st
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import load_app as la  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

var, n = sys.argv[1], int(sys.argv[2])
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 4
srvs = {}
for v in ("0", "1"):
    if v == "0":
        os.environ["WETGRAN_WORKAROUNDS"] = var
    else:
        os.environ.pop("WETGRAN_WORKAROUNDS", None)
    srvs[v] = la.Server()
os.environ.pop("WETGRAN_WORKAROUNDS", None)
res = {"0": [], "1": []}
try:
    with sync_playwright() as p:
        b = la._browser(p)
        pages = {}
        for v, s in srvs.items():
            ctx = b.new_context(viewport={"width": 1500, "height": 1100})
            pg = ctx.new_page(); la.open_live(pg, s.url, n); pg.evaluate(la.JS_PROBE); pages[v] = pg
        for r in range(rounds):
            for v in (("0", "1") if r % 2 == 0 else ("1", "0")):
                pg, s = pages[v], srvs[v]
                pg.bring_to_front()
                pg.locator(".wg-play button").first.click(); pg.wait_for_timeout(1500)
                f0 = pg.evaluate("() => window.__wg.frames"); c0 = s.cpu_s(); b0 = la.chromium_cpu(); t0 = time.time()
                pg.wait_for_timeout(6000)
                f1 = pg.evaluate("() => window.__wg.frames"); c1 = s.cpu_s(); br = la.chromium_cpu_since(b0); t1 = time.time()
                pg.locator(".wg-play button").first.click(); pg.wait_for_timeout(800)
                fr = max(f1 - f0, 1)
                res[v].append(((f1 - f0) / (t1 - t0), 1e3 * (c1 - c0) / fr, 1e3 * br / fr))
                print(r, var, v, "fps %.1f server %.1f chromium %.1f" % res[v][-1], flush=True)
        b.close()
finally:
    for s in srvs.values(): s.stop()
for v in ("0", "1"):
    print(var, v, "median fps %.1f server %.1f chromium %.1f" % tuple(st.median(x[i] for x in res[v]) for i in range(3)))
