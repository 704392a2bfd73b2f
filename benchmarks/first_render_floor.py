"""The first render of the dashboard against the floor of this machine's stack.

    python benchmarks/first_render_floor.py --repeats 6

How long does *any* Panel page take to show its first plot here?  Three minimal apps
(written to a temporary folder) and the dashboard itself are served one after the other by
``panel serve`` on loopback and opened in headless Debian Chromium:

- ``bare``: one Bokeh figure with one line, as a Panel pane, no template;
- ``template``: the dashboard's template (``FastListTemplate``) with one Markdown pane;
- ``template_figure``: the same template with that one figure;
- ``dashboard``: ``app/app.py`` (its first view: eight sources holding data).

Each page is opened ``--repeats`` times in a **fresh** browser context (empty cache: every
script is fetched and compiled) and then once more in the **same** context (``cached``: the
scripts come from the browser's cache, as for a returning user).  The time is from navigation
start to the second animation frame after the page's Bokeh document exists (for the dashboard:
after its eight first-view sources hold data, ``load_app.JS_READY``), i.e. a painted first view.
The script prints a table of medians and one JSON document (also written to ``--out``).
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import load_app as L  # noqa: E402

APPS = {
    "bare": """
import panel as pn
from bokeh.plotting import figure
pn.extension(notifications=False)
f = figure(width=600, height=330)
f.line([1, 2, 3], [1, 4, 9])
pn.pane.Bokeh(f).servable()
""",
    "template": """
import panel as pn
pn.extension(notifications=False)
pn.template.FastListTemplate(title="floor", sidebar=[pn.pane.Markdown("side")],
                             main=[pn.pane.Markdown("# hello")]).servable()
""",
    "template_figure": """
import panel as pn
from bokeh.plotting import figure
pn.extension(notifications=False)
f = figure(width=600, height=330)
f.line([1, 2, 3], [1, 4, 9])
pn.template.FastListTemplate(title="floor", sidebar=[pn.pane.Markdown("side")],
                             main=[pn.pane.Bokeh(f)]).servable()
""",
}
JS_DOC = "() => !!(window.Bokeh && Bokeh.documents.length && Bokeh.index && Object.keys(Bokeh.index).length)"
JS_PAINTED = "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(performance.now()))))"
JS_HTML = "() => performance.getEntriesByType('navigation')[0].responseEnd"


def serve(script: Path):
    """``panel serve`` of one script on 127.0.0.1: (process, URL)."""
    port = L.free_port()
    proc = subprocess.Popen([sys.executable, "-m", "panel", "serve", str(script), "--port", str(port),
                             "--address", "127.0.0.1", f"--allow-websocket-origin=localhost:{port}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://localhost:{port}/{script.stem}"
    if L.wait_until_served(url):
        return proc, url
    proc.terminate()
    raise RuntimeError(f"{script.name} did not start")


def visit(page, url, ready_js):
    """Navigate; (first view painted [ms], HTML in [ms]) from navigation start."""
    page.goto(url)
    page.wait_for_function(ready_js, timeout=120_000, polling="raf")
    return page.evaluate(JS_PAINTED), page.evaluate(JS_HTML)


def measure(b, url, ready_js, repeats):
    fresh, cached, html_fresh, html_cached = [], [], [], []
    for _ in range(repeats):
        ctx = b.new_context(viewport={"width": 1500, "height": 1100})
        page = ctx.new_page()
        t, h = visit(page, url, ready_js)
        fresh.append(round(t)), html_fresh.append(round(h))
        time.sleep(1.0)
        t, h = visit(page, url, ready_js)
        cached.append(round(t)), html_cached.append(round(h))
        ctx.close()
        time.sleep(1.0)
    med = lambda v: round(statistics.median(v))  # noqa: E731
    return {"fresh_ms": fresh, "cached_ms": cached, "html_fresh_ms": html_fresh, "html_cached_ms": html_cached,
            "fresh_median_ms": med(fresh), "cached_median_ms": med(cached),
            "html_fresh_median_ms": med(html_fresh), "html_cached_median_ms": med(html_cached)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=6, help="fresh browser contexts per page (each then revisited)")
    ap.add_argument("--apps", default="bare,template,template_figure,dashboard")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    result = {"cpu_count": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
              "loadavg_start": [round(x, 2) for x in os.getloadavg()], "repeats": a.repeats, "pages": {}}
    names = [n.strip() for n in a.apps.split(",") if n.strip()]
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        b = L._browser(p)
        for name in names:
            if name == "dashboard":
                srv = L.Server()
                try:
                    result["pages"][name] = measure(b, srv.url, L.JS_READY, a.repeats)
                finally:
                    srv.stop()
                continue
            script = Path(tmp) / f"{name}.py"
            script.write_text(APPS[name])
            proc, url = serve(script)
            try:
                result["pages"][name] = measure(b, url, JS_DOC, a.repeats)
            finally:
                proc.terminate()
                proc.wait(30)
    print(f"{'page':<16} {'fresh [ms]':>11} {'cached [ms]':>12} {'HTML in, fresh / cached [ms]':>30}")
    for name, r in result["pages"].items():
        print(f"{name:<16} {r['fresh_median_ms']:>11} {r['cached_median_ms']:>12} "
              f"{r['html_fresh_median_ms']:>17} / {r['html_cached_median_ms']}")
    L.emit(result, a.out)


if __name__ == "__main__":
    main()
