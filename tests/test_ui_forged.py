"""Forged websocket messages against the server as `make serve` starts it.

A client that speaks the Bokeh websocket protocol itself (no page, no BokehJS) sends what
no page of the app sends: slider values outside their bounds, not finite or of the wrong
type, a patch to a model that does not exist, a message of megabytes, a flood of
"Measure this state" presses, a websocket from a foreign origin.  The server must refuse
each, log one line per kind of refusal, keep its memory bounded and keep serving an
honest session (docs/app.md, "Serving safely"; the guards are in app/wgdash/capacity.py).

One server (the Makefile's serve line with a free port) serves the whole module.
"""
from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor
import html
import json
import re
import shlex
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "test-artifacts"
sys.path.insert(0, str(ROOT / "app"))

from wgdash import capacity  # noqa: E402

pytestmark = pytest.mark.ui

#: seconds a session may take to be built on a loaded 2-core machine
BUILD_S = 240
#: the server's resident memory may grow by this much over the whole module [kB]
RSS_GROWTH_KB = 400 * 1024
BIG_BYTES = 4 * 2**20


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve_argv(port):
    """The Makefile's serve line for ``port``, as `make -n` prints it, run by this Python."""
    out = subprocess.run(["make", "-s", "-n", "serve", f"PORT={port}"], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    line = [ln for ln in out.stdout.replace("\\\n", " ").splitlines() if "panel serve" in ln][0]
    argv = shlex.split(line)
    assert argv[0].endswith("panel") and argv[1] == "serve", argv
    return [sys.executable, "-m", "panel", *argv[1:]]


def _rss_kb(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


def _until(cond, timeout, what, poll=0.2):
    deadline = time.monotonic() + timeout
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s: {what}")
        time.sleep(poll)


class Server:
    def __init__(self):
        self.port = _free_port()
        ARTIFACTS.mkdir(exist_ok=True)
        self.log_path = ARTIFACTS / f"panel-serve-forged-{self.port}.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(_serve_argv(self.port), cwd=ROOT, stdout=self._log,
                                     stderr=subprocess.STDOUT)
        self.url = f"http://127.0.0.1:{self.port}/app"
        # up when it serves a static file (no session is built for that)
        _until(self._static_ok, 120, "panel serve answers")

    def _static_ok(self):
        assert self.proc.poll() is None, f"panel serve exited; see {self.log_path}"
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/static/js/bokeh.min.js", timeout=30) as r:
                return r.status == 200
        except OSError:
            return False

    def log(self):
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def refusals(self, kind=None):
        return [ln for ln in self.log().splitlines()
                if ln.startswith("wgdash: refused") and (kind is None or kind in ln)]

    def rss_kb(self):
        return _rss_kb(self.proc.pid)

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._log.close()


#: one thread for every event loop of these clients: in the full suite Playwright's loop runs
#: in the main thread, where no other loop may run
_IO = ThreadPoolExecutor(max_workers=1, thread_name_prefix="forged-io")


def _io(fn):
    """``fn()`` in the clients' own thread (see _IO), its result or exception here."""
    return _IO.submit(fn).result()


def _run(loop, coro):
    return _io(lambda: loop.run_until_complete(coro))


class Raw:
    """A Bokeh websocket spoken by hand: whole messages as (header, metadata, content); the
    model changes the server sends are kept in ``changes`` ((model id, attr, new) triples)."""

    def __init__(self, port, session_id, origin=None):
        from bokeh.util.token import generate_jwt_token
        from tornado.httpclient import HTTPRequest
        from tornado.websocket import websocket_connect

        self.loop = _io(asyncio.new_event_loop)
        req = HTTPRequest(f"ws://127.0.0.1:{port}/app/ws", headers={"Origin": origin} if origin else {},
                          connect_timeout=60, request_timeout=BUILD_S)

        async def connect():
            return await websocket_connect(req, subprotocols=["bokeh", generate_jwt_token(session_id)],
                                           max_message_size=64 * 2**20)
        self.n, self.changes = 0, []
        try:
            self.ws = _run(self.loop, connect())
        except BaseException:
            _io(self.loop.close)
            raise
        assert self.recv(BUILD_S)[0]["msgtype"] == "ACK"

    def send(self, msgtype, content, metadata=None):
        self.n += 1
        head = {"msgid": f"forged{self.n}", "msgtype": msgtype}

        async def go():
            for frag in (json.dumps(head), json.dumps(metadata or {}), json.dumps(content)):
                await self.ws.write_message(frag)
        try:
            _run(self.loop, asyncio.wait_for(go(), BUILD_S))
        except Exception:  # noqa: BLE001 - the server closed the socket: seen by recv
            pass
        return head["msgid"]

    def recv(self, timeout=BUILD_S):
        """The next whole message; None when the server closed the socket, "timeout" after
        ``timeout`` seconds without one."""
        async def go():
            frags = []
            while len(frags) < 3:
                f = await self.ws.read_message()
                if f is None:
                    return None
                frags.append(f)
            head = json.loads(frags[0])
            for _ in range(2 * head.get("num_buffers", 0)):
                await self.ws.read_message()
            return head, json.loads(frags[1]), json.loads(frags[2])
        try:
            m = _run(self.loop, asyncio.wait_for(go(), timeout))
        except asyncio.TimeoutError:
            return "timeout"
        if m is not None and m[0]["msgtype"] == "PATCH-DOC":
            for ev in m[2].get("events", []):
                if ev.get("kind") == "ModelChanged":
                    self.changes.append((ev["model"]["id"], ev["attr"], ev["new"]))
        return m

    def reply(self, msgid):
        """The server's reply to ``msgid`` (OK or ERROR), or None when it closed the socket."""
        while True:
            m = self.recv()
            if m is None or m == "timeout" or m[0].get("reqid") == msgid:
                return None if m == "timeout" else m

    def wait_change(self, pred, timeout, what):
        """The first kept change (model id, attr, new) for which ``pred`` holds, reading on."""
        deadline = time.monotonic() + timeout
        while True:
            for c in self.changes:
                if pred(*c):
                    return c
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"timed out after {timeout} s: {what}")
            if self.recv(min(left, 2.0)) is None:
                raise AssertionError(f"connection closed waiting for {what}")

    def patch(self, model_id, attr, new):
        ev = [{"kind": "ModelChanged", "model": {"id": model_id}, "attr": a, "new": new}
              for a in ([attr] if isinstance(attr, str) else attr)]
        return self.reply(self.send("PATCH-DOC", {"events": ev}))

    def event(self, name, model_id=None, times=1, wait=True):
        entries = [["model", {"id": model_id}]] if model_id is not None else []
        ev = {"kind": "MessageSent", "msg_type": "bokeh_event",
              "msg_data": {"type": "event", "name": name, "values": {"type": "map", "entries": entries}}}
        ids = [self.send("PATCH-DOC", {"events": [ev]}) for _ in range(times)]
        return self.reply(ids[-1]) if wait else None

    @property
    def close_code(self):
        return self.ws.close_code

    def close(self):
        async def go():          # (in its own loop: tornado's close needs a running loop)
            self.ws.close()
            await asyncio.sleep(0.05)
        try:
            _run(self.loop, go())
        finally:
            _io(self.loop.close)


class Model:
    """One model of a pulled document, as the server serialised it: its ``id`` and the
    attributes it sent (an attribute it did not send reads as None)."""

    def __init__(self, rep):
        self.id, self.type, self._attrs = rep["id"], rep.get("name"), rep.get("attributes", {})

    def __getattr__(self, attr):
        if attr.startswith("_"):
            raise AttributeError(attr)
        return self._attrs.get(attr)


class Doc:
    """The server's document of a session as it is now: pulled afresh over a websocket of its
    own (Bokeh's PULL-DOC-REQ, what a page and Bokeh's client send) and read from the JSON the
    server replies with, without building Python models of it (that took ~20 s for the app's
    ~1300 models on 2 busy cores; the server's reply itself, ~1 s)."""

    def __init__(self, server, session_id):
        raw = Raw(server.port, session_id)
        try:
            reply = raw.reply(raw.send("PULL-DOC-REQ", {}))
        finally:
            raw.close()
        assert reply is not None and reply[0]["msgtype"] == "PULL-DOC-REPLY", reply
        found = {}

        def walk(v):
            if isinstance(v, dict):
                if v.get("type") == "object" and "id" in v and "name" in v:
                    found.setdefault(v["id"], Model(v))
                for x in v.values():
                    walk(x)
            elif isinstance(v, list):
                for x in v:
                    walk(x)
        walk(reply[2]["doc"])
        self.models = list(found.values())
        assert self.models, "the pulled document has no models"

    def find(self, title=None, label=None, css=None, name=None):
        for m in self.models:
            if ((title is not None and m.title == title)
                    or (label is not None and m.label == label)
                    or (css is not None and css in (m.css_classes or ()))
                    or (name is not None and m.name == name)):
                return m
        return None


class Session:
    """A session driven by a hand-made connection (what the page sends: document ready,
    clicks, widget values) and read back by fresh pulls; its live panel is built."""

    def __init__(self, server, session_id=None):
        from bokeh.util.token import generate_session_id

        self.server, self.id = server, session_id or generate_session_id()
        self.raw = Raw(server.port, self.id)          # builds the session
        self.raw.event("document_ready")              # what BokehJS sends once the page is drawn
        self.doc = _until(lambda: (lambda d: d.find(title="N (discs)") and d)(self.read()), BUILD_S,
                          "the live panel is built", poll=1.0)

    def read(self):
        return Doc(self.server, self.id)

    def close(self):
        self.raw.close()


@pytest.fixture(scope="module")
def server():
    s = Server()
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="module")
def forged(server):
    """The session the forged messages go to (its live panel built)."""
    p = Session(server)
    p.rss0 = server.rss_kb()
    yield p
    p.close()


def test_forged_websocket_from_a_foreign_origin_is_refused(server, forged):
    # (after the first session: its script installs the log filter, capacity.quiet_refusals)
    from tornado.httpclient import HTTPClientError

    for _ in range(3):
        with pytest.raises(HTTPClientError) as err:
            Raw(server.port, "forged-origin-session", origin="http://evil.example")
        assert err.value.code == 403
    kind = capacity._REFUSAL_LINES[0][1]
    _until(lambda: server.refusals(kind), 30, "the refusal is logged")
    assert len(server.refusals(kind)) == 1, server.refusals()


@pytest.mark.parametrize("title, new, kind", [
    ("φ (packing fraction)", 2, "outside its bounds"),
    ("T [E_cb] (granular temperature)", -1, "outside its bounds"),
    ("T [E_cb] (granular temperature)", {"type": "number", "value": "nan"}, "not a finite number"),
    ("s_crit [d] (rupture length)", {"type": "number", "value": "+inf"}, "not a finite number"),
    ("N (discs)", 10**8, "outside its bounds"),
    ("MD time per frame [d √(m/E_cb)]", 1e9, "outside its bounds"),
])
def test_forged_slider_values_are_set_back(server, forged, title, new, kind):
    m = forged.doc.find(title=title)
    assert m is not None, title
    before = m.value              # as the session was built: each forged value is set back
    raw = Raw(server.port, forged.id)
    try:
        answer = raw.patch(m.id, ["value", "value_throttled"], new)
        assert answer is not None and answer[0]["msgtype"] == "OK", answer
        # the server sets the value back: a change of it sent to every connection of the session
        _, _, back = raw.wait_change(lambda mid, attr, v: mid == m.id and attr == "value", 60,
                                     f"{title} set back")
    finally:
        raw.close()
    assert back == before and m.start <= back <= m.end, (back, before)
    assert forged.read().find(title=title).value == before     # read back from the server afresh
    _until(lambda: server.refusals(kind), 30, f"'{kind}' logged")
    assert len(server.refusals(kind)) == 1, server.refusals()


def test_forged_value_of_the_wrong_type_is_refused(server, forged):
    m = forged.doc.find(title="φ (packing fraction)")
    before = forged.read().find(title=m.title).value
    raw = Raw(server.port, forged.id)
    try:
        answer = raw.patch(m.id, "value", "0.5; not a number")
    finally:
        raw.close()
    # Bokeh's own property check refuses it: an error, the connection closed
    assert answer is None or answer[0]["msgtype"] == "ERROR", answer
    assert forged.read().find(title=m.title).value == before
    kind = capacity._REFUSAL_LINES[1][1]
    _until(lambda: server.refusals(kind), 30, "the refusal is logged")


def test_forged_patch_to_an_unknown_model_is_refused(server, forged):
    kind = capacity._REFUSAL_LINES[1][1]
    for _ in range(3):
        raw = Raw(server.port, forged.id)
        try:
            answer = raw.patch("p999999999", "value", 1)
            assert answer is None or answer[0]["msgtype"] == "ERROR", answer
        finally:
            raw.close()
    _until(lambda: server.refusals(kind), 30, "the refusal is logged")
    assert len(server.refusals(kind)) == 1, server.refusals()
    assert forged.read().find(title="N (discs)") is not None   # the session lives on


def test_forged_message_of_megabytes_is_refused(server, forged):
    argv = _serve_argv(server.port)
    cap = int(argv[argv.index("--websocket-max-message-size") + 1])   # what make serve passes
    assert cap == capacity.MAX_MESSAGE_BYTES
    assert BIG_BYTES > capacity.MAX_MESSAGE_BYTES
    rss0 = server.rss_kb()
    for _ in range(3):
        raw = Raw(server.port, forged.id)
        try:
            msgid = raw.send("PATCH-DOC", {"events": []}, metadata={"pad": "x" * BIG_BYTES})
            assert raw.reply(msgid) is None           # closed, unread (code 1009, aborted)
            assert raw.close_code in (1009, None), raw.close_code
        finally:
            raw.close()
    assert server.rss_kb() < rss0 + 100 * 1024
    assert max(len(ln) for ln in server.log().splitlines()) < 10_000   # nothing of it in the log
    assert forged.read().find(title="N (discs)") is not None


def _texts(raw, model_id):
    return [html.unescape(str(v)) for mid, attr, v in raw.changes if mid == model_id and attr == "text"]


def test_forged_measure_flood_is_rate_limited(server, forged):
    start_b = forged.doc.find(label="Measure this state")
    cancel_b = forged.doc.find(label="Cancel")
    meas = forged.doc.find(css="wg-meas-status")
    deadline, limited = time.monotonic() + 120, False
    while time.monotonic() < deadline and not limited:
        for _ in range(5):
            forged.raw.event("button_click", start_b.id, times=5, wait=False)
            forged.raw.event("button_click", cancel_b.id, wait=False)
        forged.raw.event("button_click", cancel_b.id)
        limited = any("Too many starts" in t for t in _texts(forged.raw, meas.id))
    assert limited, _texts(forged.raw, meas.id)[-3:]
    kind = "simulations start rate"
    _until(lambda: server.refusals(kind), 30, "the rate refusal is logged")
    assert len(server.refusals(kind)) == 1, server.refusals()
    forged.raw.event("button_click", cancel_b.id)
    # the session lives on
    assert forged.read().find(title="N (discs)") is not None


def test_forged_messages_leave_the_server_up_bounded_and_logged_once(server, forged):
    """Forged messages of four kinds, each sent twice more here (on top of whatever the other
    tests sent to this server, in whichever order pytest-xdist ran them): the server still
    serves, its memory is bounded, and each kind of refusal is in its log once."""
    from tornado.httpclient import HTTPClientError

    phi = forged.doc.find(title="φ (packing fraction)")
    for _ in range(2):
        with pytest.raises(HTTPClientError):
            Raw(server.port, "forged-origin-session", origin="http://evil.example")
        raw = Raw(server.port, forged.id)
        try:
            raw.patch(phi.id, ["value", "value_throttled"], 2)
            raw.patch(phi.id, ["value", "value_throttled"], {"type": "number", "value": "nan"})
        finally:
            raw.close()
        raw = Raw(server.port, forged.id)
        try:
            raw.patch("p999999999", "value", 1)
        finally:
            raw.close()
    sent = [capacity._REFUSAL_LINES[0][1], "outside its bounds", "not a finite number", capacity._REFUSAL_LINES[1][1]]
    _until(lambda: all(server.refusals(k) for k in sent), 30, "each kind logged")
    with urllib.request.urlopen(server.url, timeout=BUILD_S) as r:
        assert r.status == 200
        page = r.read().decode(errors="replace")
    assert "<title>wetgran" in page and "(busy)" not in page
    assert server.proc.poll() is None
    assert server.rss_kb() < forged.rss0 + RSS_GROWTH_KB, (server.rss_kb(), forged.rss0)
    lines = server.refusals()
    kinds = [ln.split(":")[1] for ln in lines]
    assert len(kinds) == len(set(kinds)) >= len(sent), lines
    assert "Traceback" not in server.log()
