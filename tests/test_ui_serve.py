"""Safe to serve: `make serve` defaults, the session and simulation caps, the busy page.

The caps and bounds come from ``app/wgdash/capacity.py``; the browser test serves with
``WGDASH_MAX_SESSIONS=1`` so that the second page is beyond the cap."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "app"))

from wgdash import capacity  # noqa: E402


def _make_n(*args):
    out = subprocess.run(["make", "-s", "-n", "serve", *args], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ln for ln in out.stdout.replace("\\\n", " ").splitlines() if "panel serve" in ln][0]


def test_make_serve_listens_on_loopback_for_its_own_origin_only():
    cmd = _make_n()
    assert "--address 127.0.0.1" in cmd
    assert "0.0.0.0" not in cmd and "'*'" not in cmd and "origin=*" not in cmd
    origins = [a.split("=", 1)[1].strip("'") for a in cmd.split() if a.startswith("--allow-websocket-origin")]
    assert origins and all(o.split(":")[0] in ("localhost", "127.0.0.1") for o in origins), origins


def test_make_serve_to_a_network_is_explicit():
    cmd = _make_n("ADDRESS=0.0.0.0", "ORIGIN=wet.example.org:8080,10.0.0.2:5006", "PORT=5010")
    assert "--address 0.0.0.0" in cmd and "--port 5010" in cmd
    origins = [a.split("=", 1)[1].strip("'") for a in cmd.split() if a.startswith("--allow-websocket-origin")]
    assert origins == ["wet.example.org:8080", "10.0.0.2:5006"]


def test_dockerfile_serves_to_the_network_explicitly():
    text = (ROOT / "Dockerfile").read_text()
    assert "make serve ADDRESS=0.0.0.0 ORIGIN=" in text


def test_slots_cap_and_release():
    s = capacity.Slots("t", 2)
    a, b = s.acquire(), s.acquire()
    assert a is not None and b is not None and a != b
    assert s.acquire() is None and s.refused == 1
    s.release(a)
    s.release(a)            # twice: nothing more is freed
    s.release(None)
    assert s.in_use == 1
    c = s.acquire()
    assert c is not None and s.acquire() is None


def test_env_caps_are_clamped(monkeypatch):
    monkeypatch.setenv("WGDASH_X", "-5")
    assert capacity._env_int("WGDASH_X", 3) == 1
    monkeypatch.setenv("WGDASH_X", "many")
    assert capacity._env_int("WGDASH_X", 3) == 3


def test_play_beyond_the_simulation_cap_says_busy(monkeypatch):
    from wgdash import create_app

    monkeypatch.setattr(capacity, "SIMULATIONS", capacity.Slots("simulations", 1))
    held = capacity.SIMULATIONS.acquire()          # another session plays
    app = create_app()
    live = app.live
    live.play.value = True
    assert live.play.value is False and live.slot is None
    assert "Busy" in live.status.object and "try again" in live.status.object.lower()
    capacity.SIMULATIONS.release(held)
    live.stop()
    assert capacity.SIMULATIONS.in_use == 0


def test_session_bounds_are_what_the_widgets_allow():
    from wgdash import create_app

    app = create_app()
    assert (app.live.n_w.start, app.live.n_w.end) == capacity.N_RANGE
    app.live.stop()


def _open_when_admitted(page, url, timeout=45.0):
    """Reload until the server admits the page (a closed session's slot is freed once the
    server destroys it, within ~6 s here); True if admitted."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        page.goto(url)
        page.locator(".wg-busy, .wg-readout-table").first.wait_for(timeout=60_000)
        if page.locator(".wg-readout-table").count():
            return True
        time.sleep(1.0)
    return False


@pytest.mark.ui
def test_busy_page_beyond_the_session_cap(browser):
    from test_ui_support import ARTIFACTS, console_watch, free_port, open_app, start_server, stop_server

    ARTIFACTS.mkdir(exist_ok=True)
    port = free_port()
    proc, url = start_server(port, {"WGDASH_MAX_SESSIONS": "1"})
    try:
        ctx_a, ctx_b = browser.new_context(), browser.new_context()
        a, b = ctx_a.new_page(), ctx_b.new_page()
        # the busy page is a plain Bokeh Div: no request of it may fail (as a Panel pane it asked
        # Panel's CDN for three stylesheets when it was the server's first busy page), and no
        # warning or error in the console
        errs = console_watch(b, ("error", "warning"))
        failed = []
        b.on("requestfailed", lambda r: failed.append(r.url))
        # (the server's start-up probe was a session too: wait until it is destroyed)
        assert _open_when_admitted(a, url)
        b.goto(url)
        b.wait_for_selector(".wg-busy", timeout=60_000)
        assert "busy" in b.locator(".wg-busy").first.inner_text().lower()
        assert b.evaluate("() => Bokeh.documents[0].get_model_by_name('iso_selected')") is None
        b.screenshot(path=str(ARTIFACTS / "app-busy.png"))
        b.wait_for_load_state("networkidle")   # the page's stylesheet loads have ended
        assert not failed, failed
        assert not errs, errs
        ctx_a.close()                       # the admitted session ends: its slot is freed
        assert _open_when_admitted(b, url), "the freed session slot was not given to the next session"
        ctx_b.close()
    finally:
        stop_server(proc)
