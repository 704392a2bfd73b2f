"""Helpers of the dashboard's browser tests (a served app, Bokeh model access); no tests here."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pagejs

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "test-artifacts"
LOAD_TIMEOUT_MS = 90_000

JS_CDS = """(name) => {
  const m = Bokeh.documents[0].get_model_by_name(name);
  if (!m) return null;
  const conv = (v) => (v != null && typeof v === 'object' && v.length !== undefined) ? Array.from(v, conv) : v;
  const out = {};
  const d = m.data;
  const entries = d instanceof Map ? Array.from(d.entries()) : Object.entries(d);
  for (const [k, v] of entries) out[k] = conv(v);
  return out;
}"""

JS_READY = """() => {
  if (!window.Bokeh || !Bokeh.documents.length) return false;
  const m = Bokeh.documents[0].get_model_by_name('iso_selected');
  const l = Bokeh.documents[0].get_model_by_name('cl_line');
  if (!m || !l) return false;
  const n = (s) => { const d = s.data; const v = d instanceof Map ? d.get(Object.keys ? 'phi' : 'phi') : d['phi']; return v ? v.length : 0; };
  return n(m) > 0;
}"""


CDN_FAILURES = []


def console_watch(page, types):
    """Console messages of ``types`` and page errors, except the failed loads of Panel's CDN
    stylesheets (a race in Panel, see ``conftest.served_app``), which are recorded
    in CDN_FAILURES instead."""
    out, cdn = [], []
    page.on("requestfailed", lambda r: cdn.append(r.url) if "cdn.holoviz.org" in r.url else None)

    def on_console(m):
        if m.type not in types:
            return
        if "Failed to load resource" in m.text and "ERR_NAME_NOT_RESOLVED" in m.text:
            page.wait_for_timeout(50)   # the requestfailed event of the same load
            if cdn:
                CDN_FAILURES.append(cdn[-1])
                return
        out.append(f"console {m.type}: {m.text}")
    page.on("console", on_console)
    page.on("pageerror", lambda e: out.append(f"pageerror: {e}"))
    return out


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port, extra_env=None):
    env = dict(os.environ)
    env.setdefault("PYTHONPATH", str(ROOT))
    env.update(extra_env or {})
    # WG_APP_SCRIPT: serve another script in place of app/app.py (an instrumented copy, when
    # debugging the server side of a browser test)
    cmd = [sys.executable, "-m", "panel", "serve", os.environ.get("WG_APP_SCRIPT", str(ROOT / "app" / "app.py")), "--port", str(port),
           "--address", "127.0.0.1", f"--allow-websocket-origin=localhost:{port}",
           f"--allow-websocket-origin=127.0.0.1:{port}", "--num-procs", "1",
           # destroy closed sessions within ~6 s, so that the tests can see their callbacks stop;
           # not less: a session is "unused" also between its page and its websocket, and a page
           # whose JavaScript took longer than this to connect got its session built twice
           # (with 1000 ms, on 2 busy cores, about half the pages; wgdash._compat)
           "--check-unused-sessions", "1000", "--unused-session-lifetime", "5000"]
    log = open(ARTIFACTS / f"panel-serve-{port}.log", "w")
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://localhost:{port}/app"
    deadline = time.time() + 90
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}; see {log.name}")
        try:
            with urllib.request.urlopen(url, timeout=30) as r:
                if r.status == 200:
                    return proc, url
        except OSError:
            time.sleep(0.5)
    proc.terminate()
    raise RuntimeError("panel serve did not answer with HTTP 200 within 90 s")


def stop_server(proc):
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def open_app(page, url, query=""):
    page.goto(url + query, timeout=LOAD_TIMEOUT_MS)   # (Playwright's default, 30 s, is not enough on 2 busy cores)
    page.wait_for_function(JS_READY, timeout=LOAD_TIMEOUT_MS)


def cds(page, name):
    return page.evaluate(JS_CDS, name)


def model_prop(page, name, prop):
    """The property ``prop`` of the page's model ``name`` (None without that model).  A property
    that holds a model comes back as its name, e.g. "Range1d(p1042)": handing Playwright the model
    itself makes it serialize the model's whole document (tens of seconds)."""
    return page.evaluate("([n, p]) => { const m = Bokeh.documents[0].get_model_by_name(n); if (!m) return null;"
                         " const v = m[p]; return (v !== null && typeof v === 'object' && !Array.isArray(v))"
                         " ? String(v) : v; }", [name, prop])


def readout(page):
    """{key: value text} of the state readout table."""
    return page.evaluate(pagejs.READOUT)


def text_of(page, css):
    loc = page.locator(css)
    return loc.first.text_content() if loc.count() else None


def press_slider(page, css_class, key, times=1):
    handle = page.locator(f".{css_class} .noUi-handle").first
    handle.focus()
    for _ in range(times):
        handle.press(key)


#: the title of the dashboard's active tab, as the page's Tabs model holds it
JS_ACTIVE_TAB = """() => { for (const m of Bokeh.documents[0].all_models) {
  if (m.css_classes && m.css_classes.includes('wg-tabs')) return m.tabs[m.active].title; }
  return null; }"""


def show_tab(page, name, timeout=30.0):
    """Click the tab ``name`` until the page's Tabs model has it active (a click that lands
    while the page still lays out is repeated, once a second)."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    deadline = time.time() + timeout
    while True:
        page.locator(".bk-tab", has_text=name).first.click()
        try:
            page.wait_for_function(f"() => ({JS_ACTIVE_TAB})() === {name!r}", timeout=1000)
            return
        except PlaywrightTimeout:
            if time.time() > deadline:
                raise AssertionError(f"tab {name!r} not shown within {timeout} s "
                                     f"(active: {page.evaluate(JS_ACTIVE_TAB)!r})")


#: true once every BokehJS view of the page has finished drawing (its first render, the
#: images and the text it waits for)
JS_DRAWN = "() => !!window.Bokeh && Object.values(Bokeh.index).every((v) => v.has_finished())"


def settle(page, timeout_ms=30_000):
    """Wait until the page has drawn what it has: two animation frames (a resize or a tab
    switch lays out and paints in the next frames), then every Bokeh view finished."""
    page.evaluate("() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)))")
    page.wait_for_function(JS_DRAWN, timeout=timeout_ms)


def wait_stable(page, fn, polls=3, timeout=30.0, poll=0.1):
    """Wait until fn() gives the same non-empty value ``polls`` times in a row, ``poll`` s and
    at least one animation frame apart (a layout that has settled); returns it."""
    deadline = time.time() + timeout
    last, same = None, 0
    while time.time() < deadline:
        page.evaluate("() => new Promise((r) => requestAnimationFrame(r))")
        now = fn()
        same = same + 1 if (now and now == last) else 0
        if same >= polls - 1:
            return now
        last = now
        page.wait_for_timeout(int(poll * 1000))
    raise AssertionError(f"not stable within {timeout} s: {fn}, last {last!r}")


def wait_changed(page, fn, before, timeout=20.0, poll=0.1):
    """Wait until fn() != before; returns the new value (or raises AssertionError)."""
    deadline = time.time() + timeout
    now = fn()
    while now == before and time.time() < deadline:
        page.wait_for_timeout(int(poll * 1000))
        now = fn()
    assert now != before, "value did not change"
    return now


def wait_true(page, fn, timeout=20.0, poll=0.1, what=None):
    """Wait until fn() is truthy (a value the server sends in its own patch may arrive after the
    one a test waited for); returns it, or raises AssertionError naming ``what``."""
    def probe():   # a model or readout row not there yet reads as "not yet"
        try:
            return fn()
        except (KeyError, TypeError, ValueError, IndexError):
            return None

    deadline = time.time() + timeout
    now = probe()
    while not now and time.time() < deadline:
        page.wait_for_timeout(int(poll * 1000))
        now = probe()
    assert now, f"not true within {timeout} s: {what or fn}"
    return now


def write_synthetic_results(folder):
    """Small constant-force result tables in ``folder`` (for WGDASH_RESULTS), shaped like the
    ones validation/ writes, with one square-well row and one unlabelled row that must be
    left out.  The values are made up; tests compare what is shown with these rows.  The
    tables that only the Validation tab reads (studies 0a-3) are copied from the shipped ones."""
    folder = Path(folder)
    if folder.is_relative_to(ARTIFACTS):     # one folder per pytest-xdist worker: no two write one file
        folder = folder.with_name(folder.name + os.environ.get("PYTEST_XDIST_WORKER", ""))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "s5_isotherms.csv").write_text(
        "T_target,phi,T_sim,T_sim_err,P_sim,P_sim_err,K_sim,K_sim_err,P_dry,R_sim,R_sim_err,runs,events,bridge,n_steps\n"
        "0.15,0.5,0.148,0.001,0.40,0.02,3.1,0.05,0.9,0.44,0.02,2,4000000,constant-force,8\n"
        "0.15,0.8,0.149,0.001,2.50,0.10,4.2,0.05,9.0,0.28,0.01,2,4000000,constant-force,8\n"
        "0.15,0.6,0.149,0.001,0.70,0.03,3.5,0.05,1.5,0.47,0.02,2,4000000,square-well,1\n"
        "0.30,0.5,0.290,0.002,1.10,0.05,2.0,0.05,1.8,0.61,0.03,2,4000000,constant-force,8\n"
        "0.30,0.8,0.291,0.002,6.00,0.20,3.0,0.05,18.0,0.33,0.01,2,4000000,constant-force,8\n")
    (folder / "s4_k_vs_t.csv").write_text(
        "T_target,T_sim,T_sim_err,K_sim,K_sim_err,runs,events,bridge,n_steps\n"
        "0.1,0.099,0.001,4.5,0.04,2,4000000,constant-force,8\n"
        "0.2,0.198,0.001,3.9,0.04,2,4000000,constant-force,8\n"
        "0.4,0.396,0.002,2.8,0.04,2,4000000,\n")
    (folder / "coexistence.csv").write_text(
        "T_x,T_x_err,T_sum,phi_gas,phi_gas_err,phi_dense,phi_dense_err,pressure_normal,pressure_normal_err,"
        "psi6_dense,n,aspect,seeds,bridge,n_steps,events,separated,room,stationary,age\n"
        "0.10,0.001,0.20,0.10,0.01,0.82,0.01,0.01,0.001,0.6,4096,3,4,constant-force,8,80000000,True,True,True,2000\n"
        "0.12,0.001,0.24,0.18,0.02,0.78,0.02,0.02,0.001,0.5,4096,3,4,constant-force,8,80000000,True,True,False,"
        "600\n")
    # the tables only the Validation tab reads are the shipped ones (the main views never read them)
    shipped = Path(__file__).resolve().parents[1] / "validation" / "results"
    for name in ("s0_age.csv", "s0_staircase.csv", "s1_dry_eos.csv", "s2_contact_slope.csv", "s3_sticky.csv"):
        if (shipped / name).exists():
            (folder / name).write_bytes((shipped / name).read_bytes())
    (folder / "critical_point_md.json").write_text(
        '{"s_crit": 0.07, "bridge": "constant-force", "n_steps": 8, "reached": true, "methods": '
        '[{"method": "rectilinear diameter", "T_c": 0.13, "T_c_err": 0.005, "phi_c": 0.5, "phi_c_err": 0.03}]}')
    return folder
