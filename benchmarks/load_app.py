"""Measure the dashboard in headless Chromium against `panel serve` on loopback.

    python benchmarks/load_app.py latency   # slider-to-redraw latency and first render
    python benchmarks/load_app.py fps       # live simulation frames per second, N = 100, 500, 2000
    python benchmarks/load_app.py load      # 50 concurrent sessions against the caps; memory, busy page
    python benchmarks/load_app.py first     # first render of --repeats fresh sessions, and how many the server built
    python benchmarks/load_app.py all

``--session-lifetime-ms`` is the server's ``--unused-session-lifetime`` (default Bokeh's
15000, what ``make serve`` runs with).  A session whose page took longer than that to
connect its websocket is discarded and built a second time when it connects (``first``
reports ``sessions_built``); a shorter lifetime (e.g. 2000 ms) discards
more of the slow pages' sessions.

Every run is bounded in count and time (see the options) and prints one JSON document
(also written to --out).  Uses Debian's /usr/bin/chromium (WETGRAN_CHROMIUM overrides).
"""
from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

try:
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
except ImportError:        # pragma: no cover - the benchmark needs playwright anyway
    PlaywrightTimeout = TimeoutError

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("WETGRAN_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
        "--disable-renderer-backgrounding", "--disable-background-timer-throttling",
        "--disable-backgrounding-occluded-windows"]

JS_READY = """() => {
  if (!window.Bokeh || !Bokeh.documents.length) return false;
  const doc = Bokeh.documents[0];
  for (const n of ['iso_selected', 'iso_family', 'pd_state', 'ks_T', 'ratio_T', 'ks_phi', 'cl_line', 'gab']) {
    const m = doc.get_model_by_name(n);
    if (!m) return false;
    const d = m.data; const cols = d instanceof Map ? Array.from(d.values()) : Object.values(d);
    if (!cols.length || !cols[0].length) return false;
  }
  return true;
}"""

# records the time of every document change and the paint after it (double rAF)
JS_PROBE = """() => {
  const doc = Bokeh.documents[0];
  window.__wg = {changes: 0, last_change: 0, last_paint: 0, t0: 0, frames: 0, frame_times: []};
  // only what the plots and the readout show: source data, spans, boxes, titles, HTML text
  const SHOWN = new Set(['data', 'location', 'left', 'right', 'text']);
  doc.on_change((ev) => {
    const w = window.__wg;
    const m = ev.model;
    if (m && m.name === 'sim_discs') { w.frames += 1; w.frame_times.push(performance.now()); }
    const name = m ? (m.name || '') : '';
    if (!m || name === 'location' || name === 'busy_indicator' || (ev.attr && !SHOWN.has(ev.attr))) return;
    w.changes += 1; w.last_change = performance.now();
    requestAnimationFrame(() => requestAnimationFrame(() => { w.last_paint = performance.now(); }));
  });
  document.addEventListener('keydown', () => { window.__wg.t0 = performance.now(); }, true);
  return true;
}"""


# timestamps of the websocket traffic (installed before the page loads), for the latency breakdown
JS_WS_TRACE = """
(() => {
  const T = window.__wgws = {sends: [], recvs: []};
  const Orig = window.WebSocket;
  window.WebSocket = function (...a) {
    const ws = new Orig(...a);
    const send = ws.send.bind(ws);
    ws.send = (d) => { T.sends.push(performance.now()); return send(d); };
    ws.addEventListener('message', () => { T.recvs.push(performance.now()); });
    return ws;
  };
  window.WebSocket.prototype = Orig.prototype;
  Object.assign(window.WebSocket, {CONNECTING: 0, OPEN: 1, CLOSING: 2, CLOSED: 3});
})();
"""

JS_BREAKDOWN = """() => {
  const w = window.__wg, T = window.__wgws, t0 = w.t0;
  const s = T.sends.filter(t => t >= t0), r = T.recvs.filter(t => t >= t0);
  return {send: s.length ? s[0] - t0 : null, first_recv: r.length ? r[0] - t0 : null,
          last_recv: r.length ? r[r.length - 1] - t0 : null, n_recv: r.length, n_send: s.length,
          last_change: w.last_change - t0, paint: w.last_paint - t0};
}"""


JS_FIRST_SPLIT = """() => {
  const n = performance.getEntriesByType('navigation')[0], T = window.__wgws || {sends: [], recvs: []};
  const r = (v) => v == null ? null : Math.round(v);
  return {html: r(n.responseEnd), scripts_run: r(n.domContentLoadedEventEnd), ws_send: r(T.sends[0]),
          ws_recv1: r(T.recvs[0]), ws_recv2: r(T.recvs[1])};
}"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until_served(url, seconds=120):
    """Whether ``url`` answered 200 within ``seconds`` (a server that is starting)."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=60) as r:
                if r.status == 200:
                    return True
        except OSError:
            time.sleep(0.5)
    return False


def proc_cpu_s(pid):
    """CPU seconds (user + system) of process ``pid`` so far, from /proc."""
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


class Server:
    """``panel serve`` on 127.0.0.1 only (never another interface), with the given caps."""

    def __init__(self, max_sessions=None, max_simulations=None, lifetime_ms=15000):
        self.port = free_port()
        env = dict(os.environ)
        env.setdefault("PYTHONPATH", str(ROOT))
        self.max_sessions, self.max_simulations = max_sessions, max_simulations
        if max_sessions:
            env["WGDASH_MAX_SESSIONS"] = str(max_sessions)
        if max_simulations:
            env["WGDASH_MAX_SIMULATIONS"] = str(max_simulations)
        cmd = [sys.executable, "-m", "panel", "serve", str(ROOT / "app" / "app.py"), "--port", str(self.port),
               "--address", "127.0.0.1", f"--allow-websocket-origin=localhost:{self.port}", "--num-procs", "1",
               "--check-unused-sessions", "2000", "--unused-session-lifetime", str(int(lifetime_ms))]
        self.lifetime_ms = int(lifetime_ms)
        self.log_path = Path("/tmp") / f"wetgran-load-{self.port}.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        self.url = f"http://localhost:{self.port}/app"
        assert "--address" in cmd and cmd[cmd.index("--address") + 1] == "127.0.0.1"   # loopback only
        if not wait_until_served(self.url):
            raise RuntimeError("server did not start")

    def rss_mb(self):
        for line in open(f"/proc/{self.proc.pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
        return float("nan")

    def cpu_s(self):
        return proc_cpu_s(self.proc.pid)

    def log_text(self):
        self.log.flush()
        return self.log_path.read_text()

    def errors(self):
        text = self.log_text()
        return [ln for ln in text.splitlines() if "Traceback" in ln or "ERROR" in ln or "Exception" in ln]

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def _browser(p):
    return p.chromium.launch(executable_path=CHROMIUM, args=ARGS)


def open_app(page, url, query=""):
    t = time.time()
    page.goto(url + query, timeout=120_000)
    page.wait_for_function(JS_READY, timeout=120_000, polling="raf")
    ready_ms = page.evaluate("() => performance.now()")
    return ready_ms, time.time() - t


def press_and_wait(page, handle, key):
    """Press ``key`` on a slider handle; the latency [ms] from the key press to the paint
    after the last shown change, once settled (a change arrived, none for 400 ms)."""
    page.evaluate("() => { window.__wg.last_paint = 0; window.__wg.changes = 0; }")
    handle.press(key)
    page.wait_for_function("() => window.__wg.changes > 0 && window.__wg.last_paint > 0 &&"
                           " performance.now() - window.__wg.last_change > 400", timeout=30_000, polling=50)
    w = page.evaluate("() => window.__wg")
    return w["last_paint"] - w["t0"]


def sessions_destroyed(srv):
    """Sessions the server has destroyed so far (its log's destroy lines)."""
    return srv.log_text().count("wgdash: session destroyed")


def open_fresh(b, url):
    """A new browser context on the app: (context, page, first render [ms], live panel
    there [ms]), both from navigation start.  The first render is when all eight sources of
    the first view hold data; the live panel, built after the first paint
    (app/wgdash/app.py), is there when the live tab's disc source exists."""
    ctx = b.new_context(viewport={"width": 1500, "height": 1100})
    ctx.add_init_script(JS_WS_TRACE)
    page = ctx.new_page()
    ready_ms, _ = open_app(page, url)
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('sim_traces') !== null",
                           timeout=120_000, polling="raf")
    return ctx, page, round(ready_ms), round(page.evaluate("() => performance.now()"))


def measure_first(srv, p, repeats=6):
    """First render of ``repeats`` fresh sessions one after the other (the first is the
    server's first after its start-up probe), then how many sessions the server built for
    them: one each, unless a page connected after its session had been discarded."""
    b = _browser(p)
    out = {"session_lifetime_ms": srv.lifetime_ms}
    try:
        first, live, split = [], [], []
        for i in range(repeats):
            ctx, page, ready_ms, live_ms = open_fresh(b, srv.url)
            first.append(ready_ms)
            live.append(live_ms)
            split.append({**page.evaluate(JS_FIRST_SPLIT), "ready": ready_ms})
            ctx.close()
        out["first_render_ms"] = first
        out["first_render_median_ms"] = round(statistics.median(first))
        out["live_panel_ready_ms"] = live
        # per session [ms from navigation start]: the page's HTML in (the server has built the
        # session's document), its scripts run (DOMContentLoaded), the websocket's first
        # message out (the document asked for) and its first two messages in (the document)
        out["split_ms"] = split
        out["split_median_ms"] = {k: round(statistics.median(d[k] for d in split if d[k] is not None))
                                  for k in split[0] if any(d[k] is not None for d in split)}
        # every closed session is destroyed within lifetime + check interval (+ the probe's)
        deadline = time.time() + srv.lifetime_ms / 1000.0 + 30
        while sessions_destroyed(srv) < repeats + 1 and time.time() < deadline:
            time.sleep(1.0)
        time.sleep(3.0)
        out["sessions_opened"] = repeats
        out["sessions_built"] = sessions_destroyed(srv) - 1      # less the start-up probe's
    finally:
        b.close()
    return out


def measure_latency(srv, p, repeats=10):
    b = _browser(p)
    out = {}
    try:
        first, live = [], []
        for i in range(3):      # first render of fresh sessions (i = 0 is the server's first session)
            ctx, page, ready_ms, live_ms = open_fresh(b, srv.url)
            first.append(ready_ms)
            live.append(live_ms)
            if i < 2:
                ctx.close()
        out["first_render_ms"] = first        # all eight sources of the first view hold data
        out["live_panel_ready_ms"] = live     # the live tab's disc source exists (built after load)
        page.wait_for_timeout(1500)
        page.evaluate(JS_PROBE)
        lat, parts = {}, []
        for slider, keys in (("wg-slider-T", ("PageUp", "PageDown")), ("wg-slider-phi", ("PageDown", "PageUp")),
                             ("wg-slider-s", ("PageUp", "PageDown"))):
            handle = page.locator(f".{slider} .noUi-handle").first
            handle.focus()
            vals = []
            for k in range(repeats):
                vals.append(press_and_wait(page, handle, keys[k % 2]))
                parts.append(page.evaluate(JS_BREAKDOWN))
            lat[slider] = vals
        allv = [v for vs in lat.values() for v in vs]
        # s_crit to values never shown before (one slider step each, ~1 s apart as when a
        # user steps through them): the phase data are new, unless prefetched meanwhile
        handle = page.locator(".wg-slider-s .noUi-handle").first
        handle.focus()
        fresh = []
        for k in range(repeats):
            page.wait_for_timeout(1000)
            fresh.append(press_and_wait(page, handle, "ArrowRight"))

        out["latency_ms"] = {k: {"median": round(statistics.median(v), 1), "max": round(max(v), 1)}
                             for k, v in lat.items()}
        out["latency_ms"]["all"] = {"median": round(statistics.median(allv), 1), "max": round(max(allv), 1),
                                    "n": len(allv)}
        out["latency_ms"]["wg-slider-s new values"] = {"median": round(statistics.median(fresh), 1),
                                                       "max": round(max(fresh), 1)}
        # where the time goes (medians over all presses, ms after the key press): the slider's
        # message leaves, the server's first and last reply arrive, Bokeh applies the last
        # change, the browser paints
        out["breakdown_ms"] = {k: round(statistics.median([q[k] for q in parts if q[k] is not None]), 1)
                               for k in ("send", "first_recv", "last_recv", "last_change", "paint")}
        out["breakdown_ms"]["messages_received"] = statistics.median([q["n_recv"] for q in parts])
        out["breakdown_ms"]["messages_sent"] = statistics.median([q["n_send"] for q in parts])
    finally:
        b.close()
    return out


def chromium_cpu():
    """CPU seconds (user + system) so far of every running Chromium process (browser,
    renderers, GPU and utility processes), by pid, from /proc."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            exe = open(f"/proc/{d}/cmdline", "rb").read().split(b"\0", 1)[0]
            if b"chromium" in exe:
                out[int(d)] = proc_cpu_s(d)
        except (OSError, IndexError, ValueError):
            continue
    return out


def chromium_cpu_since(before):
    """Chromium's CPU seconds since ``before`` (a :func:`chromium_cpu` reading): the growth of
    the processes still running and all of the new ones.  (A total of all processes would
    drop when one exits in between; the exited one's last seconds are lost instead.)"""
    return sum(c - before.get(pid, 0.0) for pid, c in chromium_cpu().items())


#: frames the live picture received: the disc canvas's count (``window.__wg_live``), or, on a
#: checkout whose picture is a Bokeh figure, the changes of its ``sim_discs`` source
JS_FRAMES = "() => window.__wg_live ? window.__wg_live.received : window.__wg.frames"
#: discs in the live picture (either kind, as JS_FRAMES)
JS_DISCS = """() => { if (window.__wg_live) return window.__wg_live.n ?? -1;
  const m = Bokeh.documents[0].get_model_by_name('sim_discs'); if (!m) return -1;
  const d = m.data; const v = d instanceof Map ? d.get('x') : d['x']; return v.length; }"""


def open_live(page, url, n):
    """Open the app on its live tab with an ``n``-disc simulation (a multiple of 100) built."""
    open_app(page, url)
    page.locator(".bk-tab", has_text="Live simulation").first.click()
    page.wait_for_function(f"() => ({JS_DISCS})() > 0", timeout=60_000)
    handle = page.locator(".wg-slider-N .noUi-handle").first
    handle.focus()
    if n >= 2000:           # the slider's end (capacity.N_RANGE): one step, one rebuild
        handle.press("End")
    else:
        handle.press("Home")
        for _ in range((n - 100) // 100):
            handle.press("ArrowRight")
    page.wait_for_function(f"() => ({JS_DISCS})() === {n}", timeout=120_000)


def _advance(page):
    """(the engine's advance CPU ms summed so far, frames so far) from the live status, or None
    on a checkout that does not report it."""
    t = page.locator(".wg-advance-cpu").first
    if not t.count():
        return None
    ms, frames = (t.text_content() or "").split()
    return float(ms), int(frames)


def measure_fps(srv, p, ns=(100, 500, 2000), seconds=10.0):
    """Frames/s the page receives and draws, and the CPU time a frame costs: the server's
    and all of Chromium's processes' (``cpu_ms_per_frame``).  With two cores the frame rate
    cannot exceed 2 x 1000 / (their sum) (``fps_cpu_bound_2_cores``), however the work is
    spread."""
    b = _browser(p)
    out = {}
    try:
        for n in ns:
            ctx = b.new_context(viewport={"width": 1500, "height": 1100})
            page = ctx.new_page()
            open_live(page, srv.url, n)
            page.evaluate(JS_PROBE)
            page.locator(".wg-play button").first.click()
            page.wait_for_timeout(2000)     # warm-up
            f0, a0 = page.evaluate(JS_FRAMES), _advance(page)
            t0, c_srv0, c_br0 = time.time(), srv.cpu_s(), chromium_cpu()
            page.wait_for_timeout(int(seconds * 1000))
            f1 = page.evaluate(JS_FRAMES)
            dt, c_srv1, br_s = time.time() - t0, srv.cpu_s(), chromium_cpu_since(c_br0)
            a1 = _advance(page)
            tick_ms = float(page.locator(".wg-tick-ms").first.text_content())
            page.locator(".wg-play button").first.click()
            frames = max(f1 - f0, 1)
            srv_ms, br_ms = 1e3 * (c_srv1 - c_srv0) / frames, 1e3 * br_s / frames
            row = {"fps": round((f1 - f0) / dt, 1), "server_ms_per_frame": tick_ms,
                   "cpu_ms_per_frame": {"server": round(srv_ms, 1), "chromium": round(br_ms, 1)},
                   "fps_cpu_bound_2_cores": round(2e3 / (srv_ms + br_ms), 1) if srv_ms + br_ms > 0 else None}
            if a0 is not None and a1 is not None and a1[1] > a0[1]:
                # the engine's advance, its CPU per frame from the status's running sum; the rest
                # of the server's and all of Chromium's CPU per frame is the frame's cost outside it
                adv = (a1[0] - a0[0]) / (a1[1] - a0[1])
                row["cpu_ms_per_frame"]["engine_advance"] = round(adv, 1)
                row["cpu_ms_per_frame"]["outside_engine"] = round(srv_ms - adv + br_ms, 1)
            out[str(n)] = row
            ctx.close()
    finally:
        b.close()
    return out


JS_ACKED = "() => { if (window.__wg_live) return window.__wg_live.drawn;" \
    " const m = Bokeh.documents[0].get_model_by_name('sim_ack'); if (!m) return -1;" \
    " const d = m.data; const v = d instanceof Map ? d.get('n') : d['n']; return v[0]; }"


def _admitted(page, url, timeout_ms=120_000):
    """Open ``url``; True if the server admitted the session (the dashboard renders), False
    if it answered with its busy page."""
    page.goto(url)
    page.locator(".wg-busy, .wg-readout-table").first.wait_for(timeout=timeout_ms)
    if page.locator(".wg-busy").count():
        return False
    page.wait_for_function(JS_READY, timeout=timeout_ms, polling=200)
    return True


def _readout_T(page):
    return page.locator(".wg-readout-table tr[data-key='temperature'] .wg-val").first.text_content()


def measure_load(srv, p, sessions=50, seconds=30.0, render=False, deadline=None):
    """``sessions`` browser sessions at once against a server capped at ``srv.max_sessions``
    sessions and ``srv.max_simulations`` running simulations.  Each session opens with its
    own T in the URL; beyond the cap the busy page must be shown.  Every admitted session
    checks that its readout shows its own T, then presses play: beyond the simulation cap
    the panel must say busy.  Without ``render`` each page goes back to the equation-of-state
    tab after pressing play (the server still advances, snapshots and sends every frame and
    the page acknowledges it, but Chromium does not draw it: 2 cores).  ``deadline``
    (time.time()) stops the run early; what was measured until then is reported."""
    deadline = deadline or time.time() + 900
    b = _browser(p)
    out = {"sessions": sessions, "seconds": seconds, "max_sessions": srv.max_sessions,
           "max_simulations": srv.max_simulations, "url": srv.url, "completed": False}
    pages, busy_pages = [], []
    try:
        # the server's start-up probe was a session: let it be destroyed (unused for the
        # session lifetime, checked every 2 s)
        time.sleep(srv.lifetime_ms / 1000.0 + 3.0)
        out["rss_idle_mb"] = round(srv.rss_mb(), 1)
        t_open = time.time()
        for i in range(sessions):          # open every session, keep them all open
            if time.time() > deadline:
                out["stopped_early"] = f"deadline while opening session {i + 1}"
                return out
            ctx = b.new_context(viewport={"width": 1280, "height": 900})
            page = ctx.new_page()
            T = f"{0.2 + 0.01 * i:.2f}"
            ok = _admitted(page, srv.url + f"?T={T}")
            (pages if ok else busy_pages).append((ctx, page, T))
            print(f"session {i + 1}/{sessions}: {'admitted' if ok else 'busy page'}", file=sys.stderr, flush=True)
        out["open_all_s"] = round(time.time() - t_open, 1)
        out["admitted"], out["busy_pages"] = len(pages), len(busy_pages)
        out["busy_page_beyond_cap"] = (len(pages) == min(sessions, srv.max_sessions)
                                       and len(busy_pages) == sessions - len(pages))
        out["rss_all_open_mb"] = round(srv.rss_mb(), 1)
        out["own_state"] = sum(1 for _, pg, T in pages if float(_readout_T(pg)) == float(T))
        playing, refused, no_reply, reply_s = [], 0, [], []
        for k, (ctx, page, T) in enumerate(pages):
            page.locator(".bk-tab", has_text="Live simulation").first.click()
            page.wait_for_selector(".wg-frame", timeout=120_000)
            t_press = time.time()
            page.locator(".wg-play button").first.click()
            # either the panel says busy or the simulation runs (the reply may take a while under load)
            try:
                page.locator(".wg-sim-busy, .wg-sim-state:text('running')").first.wait_for(timeout=60_000)
            except PlaywrightTimeout:
                no_reply.append(k + 1)
                print(f"play {k + 1}: no reply within 60 s", file=sys.stderr, flush=True)
            else:
                reply_s.append(round(time.time() - t_press, 2))
                if page.locator(".wg-sim-busy").count():
                    refused += 1
                else:
                    playing.append(page)
                print(f"play {k + 1}: {'busy' if page.locator('.wg-sim-busy').count() else 'running'} "
                      f"after {reply_s[-1]} s", file=sys.stderr, flush=True)
            if not render:
                page.locator(".bk-tab", has_text="Equation of state").first.click()
        out["simulations_started"], out["simulations_refused_busy"] = len(playing), refused
        out["play_presses_without_reply_in_60s"] = no_reply
        out["play_reply_s"] = reply_s
        out["simulation_cap_held"] = len(playing) == min(len(pages), srv.max_simulations)

        def frames():       # frames each playing page received and acknowledged
            return [int(pg.evaluate(JS_ACKED)) for pg in playing]

        f0, c0, t0 = frames(), srv.cpu_s(), time.time()
        rss = []
        while time.time() - t0 < seconds and time.time() < deadline:
            time.sleep(min(5.0, seconds / 6))
            rss.append(round(srv.rss_mb(), 1))
        f1, c1, dt = frames(), srv.cpu_s(), time.time() - t0
        per = [(b_ - a_) / dt for a_, b_ in zip(f0, f1)]
        out["rss_samples_mb"] = rss
        if per:
            out["frames_per_s_per_session"] = {"min": round(min(per), 2), "median": round(statistics.median(per), 2),
                                               "max": round(max(per), 2)}
        out["sessions_advancing"] = sum(1 for v in per if v > 0)
        out["server_cpu_fraction"] = round((c1 - c0) / dt, 2)
        out["distinct_frame_counts"] = len(set(f1))
        out["own_state_after_play"] = sum(1 for _, pg, T in pages if float(_readout_T(pg)) == float(T))
        out["server_alive"] = srv.proc.poll() is None
        out["server_errors_while_running"] = srv.errors()[:10]
        n_destroyed0 = sessions_destroyed(srv)
        for ctx, _, _ in pages + busy_pages:
            ctx.close()
        admitted, pages, busy_pages = len(pages), [], []
        t_close = time.time()
        while time.time() - t_close < 60 and time.time() < deadline:
            time.sleep(1.0)
            if sessions_destroyed(srv) - n_destroyed0 >= admitted:
                break
        out["sessions_destroyed"] = sessions_destroyed(srv) - n_destroyed0
        out["destroy_wait_s"] = round(time.time() - t_close, 1)
        time.sleep(2.0)
        out["rss_after_close_mb"] = round(srv.rss_mb(), 1)
        out["completed"] = True
    finally:
        for ctx, _, _ in pages + busy_pages:
            ctx.close()
        b.close()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["latency", "fps", "load", "first", "all"])
    ap.add_argument("--repeats", type=int, default=10, help="key presses per slider (latency)")
    ap.add_argument("--seconds", type=float, default=None, help="measurement window (fps: 10, load: 60)")
    ap.add_argument("--sessions", type=int, default=50, help="concurrent sessions (load), at most 60")
    ap.add_argument("--max-sessions", type=int, default=40, help="load: the server's session cap")
    ap.add_argument("--max-simulations", type=int, default=8, help="load: the server's simulation cap")
    ap.add_argument("--max-minutes", type=float, default=15.0, help="load: stop the whole run after this")
    ap.add_argument("--render", action="store_true", help="load: keep every page drawing the simulation")
    ap.add_argument("--session-lifetime-ms", type=int, default=15000,
                    help="the server's --unused-session-lifetime (Bokeh's default 15000)")
    ap.add_argument("--ns", default="100,500,2000", help="fps: the disc counts, comma-separated")
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    a = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    result = {"mode": a.mode, "cpu_count": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
              "loadavg_start": [round(x, 2) for x in os.getloadavg()]}
    t_start = time.time()
    if a.mode in ("load", "all"):
        srv = Server(min(a.max_sessions, 60), min(a.max_simulations, 60), lifetime_ms=a.session_lifetime_ms)
    else:
        srv = Server(lifetime_ms=a.session_lifetime_ms)
    try:
        with sync_playwright() as p:
            if a.mode == "first":
                result["first"] = measure_first(srv, p, a.repeats)
            if a.mode in ("latency", "all"):
                result["latency"] = measure_latency(srv, p, a.repeats)
            if a.mode in ("fps", "all"):
                result["fps"] = measure_fps(srv, p, ns=tuple(int(v) for v in a.ns.split(",")),
                                            seconds=a.seconds or 10.0)
            if a.mode in ("load", "all"):
                result["load"] = measure_load(srv, p, min(a.sessions, 60), min(a.seconds or 30.0, 300.0),
                                              a.render, t_start + 60.0 * min(a.max_minutes, 30.0))
    finally:
        srv.stop()
    emit(result, a.out)


def emit(result, out=None):
    """Print ``result`` (with the load average at the end) as JSON, and write it to ``out``."""
    result["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    text = json.dumps(result, indent=2)
    print(text)
    if out:
        Path(out).write_text(text)


if __name__ == "__main__":
    main()
