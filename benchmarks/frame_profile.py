"""Where Chromium's CPU goes per live frame (not a test; prints one JSON document).

    .venv/bin/python benchmarks/frame_profile.py --n 2000 --seconds 6 [--hidden] [--trace PATH]

Serves the app as ``load_app.py`` does, opens the live tab with an ``--n``-disc simulation,
plays, and over ``--seconds`` after 2 s of warm-up reads, per frame the page received:

- ``process_ms``: the CPU of each Chromium process kind (browser, renderer, GPU, utility, i.e.
  the network service) from ``/proc``, and ``renderer_threads_ms`` the renderer's threads
  (``CrRendererMain``: JavaScript, style, layout, paint; ``Compositor``, raster workers ...);
- ``draw_script_ms``: the disc canvas's drawing script per drawing, on the page's clock;
- ``js_self_ms``: a CDP ``Profiler`` sampling profile of the page, self time summed by
  function and script (the top entries), in a second window of the same length;
- with ``--trace``: a Chrome trace (``devtools.timeline``) of a third window, written to PATH,
  and ``trace_ms`` the renderer main thread's top-level task time by event name.

``--hidden`` switches to the first tab after pressing play (the frames are still received and
acknowledged, nothing is drawn).  ``--probe`` installs ``load_app.py``'s document-change probe
(its ``fps`` mode does).
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import load_app  # noqa: E402


def kinds():
    """{pid: kind} of the running Chromium processes."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            # Chromium rewrites its command line into one string: split at NULs and spaces
            args = open(f"/proc/{d}/cmdline", "rb").read().replace(b"\0", b" ").split()
        except OSError:
            continue
        if not args or b"chromium" not in args[0]:
            continue
        kind = "browser"
        for a in args:
            if a.startswith(b"--type="):
                kind = a[7:].decode()
                if kind == "utility":
                    sub = [x for x in args if x.startswith(b"--utility-sub-type=")]
                    kind = "utility:" + (sub[0].split(b"=")[1].decode().split(".")[-1] if sub else "?")
        out[int(d)] = kind
    return out


def threads(pid):
    """{thread name: CPU s} of process ``pid`` (threads of one name summed)."""
    out = collections.Counter()
    tck = os.sysconf("SC_CLK_TCK")
    for t in os.listdir(f"/proc/{pid}/task"):
        try:
            stat = open(f"/proc/{pid}/task/{t}/stat").read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        f = stat.rsplit(")", 1)[1].split()
        out[name] += (int(f[11]) + int(f[12])) / tck
    return out


def snapshot():
    k = kinds()
    cpu = {pid: load_app.proc_cpu_s(pid) for pid in k}
    thr = {pid: threads(pid) for pid, kind in k.items() if kind == "renderer"}
    return k, cpu, thr


def diff(a, b, frames):
    ka, ca, ta = a
    kb, cb, tb = b
    per = collections.Counter()
    for pid, c in cb.items():
        per[kb[pid]] += c - ca.get(pid, 0.0)
    thr = collections.Counter()
    for pid, t in tb.items():
        for name, c in t.items():
            thr[name] += c - ta.get(pid, {}).get(name, 0.0)
    r = lambda c: {k: round(1e3 * v / frames, 2) for k, v in sorted(c.items(), key=lambda kv: -kv[1]) if v > 0}
    return r(per), r(thr)


def js_profile(prof, frames, top=25):
    nodes = {n["id"]: n for n in prof["nodes"]}
    self_us = collections.Counter()
    dts = prof["timeDeltas"]
    for sid, dt in zip(prof["samples"], dts[1:] + [0]):
        cf = nodes[sid]["callFrame"]
        url = cf.get("url", "").rsplit("/", 1)[-1][:40]
        key = f"{cf['functionName'] or '(anon)'} {url}:{cf.get('lineNumber', -1)}"
        self_us[key] += dt
    total = sum(self_us.values())
    out = {"total_ms_per_frame": round(total / 1e3 / frames, 2)}
    for k, v in self_us.most_common(top):
        out[k] = round(v / 1e3 / frames, 3)
    return out


def trace_summary(path, frames):
    data = json.loads(Path(path).read_text())
    ev = data["traceEvents"] if isinstance(data, dict) else data
    names = {}
    for e in ev:
        if e.get("ph") == "M" and e.get("name") == "thread_name":
            names[(e["pid"], e["tid"])] = e["args"]["name"]
    main = {k for k, v in names.items() if v == "CrRendererMain"}
    tot = collections.Counter()
    cnt = collections.Counter()
    for e in ev:
        if (e.get("pid"), e.get("tid")) in main and e.get("ph") == "X" and "dur" in e:
            tot[e["name"]] += e["dur"]
            cnt[e["name"]] += 1
    return {k: [round(v / 1e3 / frames, 3), round(cnt[k] / frames, 2)] for k, v in tot.most_common(40)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--hidden", action="store_true")
    ap.add_argument("--probe", action="store_true")
    ap.add_argument("--trace", type=Path, default=None)
    ap.add_argument("--no-profile", action="store_true")
    a = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    res = {"n": a.n, "hidden": a.hidden, "loadavg_start": [round(x, 2) for x in os.getloadavg()]}
    srv = load_app.Server()
    try:
        with sync_playwright() as p:
            b = load_app._browser(p)
            ctx = b.new_context(viewport={"width": 1500, "height": 1100})
            page = ctx.new_page()
            load_app.open_live(page, srv.url, a.n)
            if a.probe:
                page.evaluate(load_app.JS_PROBE)
            page.locator(".wg-play button").first.click()
            if a.hidden:
                page.locator(".bk-tab", has_text="Equation of state").first.click()
            frames = lambda: page.evaluate(load_app.JS_FRAMES)
            # warm-up: 2 s after the first 10 frames (a fresh server compiles the engine first)
            page.wait_for_function("() => window.__wg_live && window.__wg_live.received > 10", timeout=120_000)
            page.wait_for_timeout(2000)
            # 1: /proc
            draws = "() => [window.__wg_live.draw_ms_total, window.__wg_live.drawn]"
            f0, s0, c0, t0, d0 = frames(), snapshot(), srv.cpu_s(), time.time(), page.evaluate(draws)
            page.wait_for_timeout(int(a.seconds * 1000))
            f1, s1, c1, dt, d1 = frames(), snapshot(), srv.cpu_s(), time.time() - t0, page.evaluate(draws)
            # the drawing's script per drawing (the page's own clock around it)
            res["draw_script_ms"] = round((d1[0] - d0[0]) / max(d1[1] - d0[1], 1), 2)
            nf = max(f1 - f0, 1)
            res["fps"] = round(nf / dt, 1)
            res["server_ms"] = round(1e3 * (c1 - c0) / nf, 2)
            res["process_ms"], res["renderer_threads_ms"] = diff(s0, s1, nf)
            res["chromium_ms"] = round(sum(res["process_ms"].values()), 2)
            # 2: JS sampling profile
            if not a.no_profile:
                cdp = ctx.new_cdp_session(page)
                cdp.send("Profiler.enable")
                cdp.send("Profiler.setSamplingInterval", {"interval": 200})
                f0 = frames()
                cdp.send("Profiler.start")
                page.wait_for_timeout(int(a.seconds * 1000))
                prof = cdp.send("Profiler.stop")["profile"]
                nf2 = max(frames() - f0, 1)
                res["js_self_ms"] = js_profile(prof, nf2)
            # 3: trace
            if a.trace:
                f0 = frames()
                b.start_tracing(page=page, path=str(a.trace),
                                categories=["devtools.timeline", "toplevel", "v8.execute", "blink",
                                            "disabled-by-default-devtools.timeline"])
                page.wait_for_timeout(int(a.seconds * 1000))
                b.stop_tracing()
                nf3 = max(frames() - f0, 1)
                res["trace_frames"] = nf3
                res["trace_ms"] = trace_summary(a.trace, nf3)
            if not a.hidden:
                page.locator(".wg-play button").first.click()
            ctx.close()
            b.close()
    finally:
        srv.stop()
    res["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
