"""The "still needed?" probes of ``wgdash.workarounds``: each runs an upstream behaviour
without the workaround and returns ``(answer, reason)``: True while the problem is still
there, False once upstream behaves, None where no cheap deterministic check exists (the
reason then says why, and where the problem is checked instead).

The server-side probes build small documents, widgets or callbacks in this process (tens of
milliseconds each, ``websocket_document_uses_cdn`` serves an app in a subprocess: seconds).
The browser-side ones read BokehJS's own source as the installed Bokeh serves it
(``bokeh.js``): running it needs a browser, which the UI tests have
(``tests/test_ui_app.py``).  Call them through ``workarounds.still_needed(name)``, which
undoes an installed workaround around its probe.
"""
from __future__ import annotations

import asyncio
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path


def _in_thread(coro_fn, timeout=30):
    """``asyncio.run(coro_fn())`` in a thread of its own (the caller may hold a running loop)."""
    box = {}

    def target():
        try:
            box["value"] = asyncio.run(coro_fn())
        except BaseException as exc:   # handed to the caller
            box["error"] = exc

    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(timeout)
    if "error" in box:
        raise box["error"]
    return box.get("value")


# ---------------------------------------------------------------- Panel
def html_pane_resends_stylesheets():
    """An HTML pane in a FastListTemplate's document, its object changed once."""
    import panel as pn
    from bokeh.document import Document
    from panel.io.state import set_curdoc

    doc = Document()
    pane = pn.pane.HTML("0", stylesheets=["td { color: red; }"], height=40)
    with set_curdoc(doc):
        pn.template.FastListTemplate(title="probe", main=[pane]).server_doc(doc)
    changed = []
    doc.on_change(lambda e: changed.append(getattr(e, "attr", None)))
    with set_curdoc(doc):
        pane.object = "1"
    extra = sorted(set(changed) - {"text", None})
    return bool(extra), f"an object update changed {extra or 'only the text'}"


def fast_design_links_web_font():
    """Panel's Fast design's resources, as Panel defines them."""
    from panel.theme.fast import Fast

    font = (getattr(Fast, "_resources", None) or {}).get("font") or {}
    external = [u for u in font.values() if str(u).startswith("http")]
    return bool(external), f"the Fast design links {external or 'no external font'}"


def update_query_reads_back():
    """A Location with one synced object; a query value written by ``update_query``."""
    import param
    from panel.io.location import Location

    class _Synced(param.Parameterized):
        x = param.Integer(1)

    loc, obj = Location(), _Synced()
    loc.sync(obj, {"x": "x"})
    loc.update_query(x=5)
    return obj.x == 5, f"after update_query(x=5) the synced object holds x = {obj.x}"


def widget_changes_wait():
    """Panel's wait for more browser-side events of one widget change, and whether a public
    parameter sets it.  (The wait itself runs only in a served document: read, not timed.)"""
    from panel.widgets import FloatSlider

    if "debounce" in FloatSlider.param:
        return False, "Panel widgets have a public debounce parameter"
    wait = getattr(FloatSlider, "_debounce", None)
    if not isinstance(wait, (int, float)):
        return None, "Panel has no _debounce: how long it waits cannot be read"
    return wait > 0, f"Panel waits {wait} ms for more events of a widget change; no public parameter sets it"


def periodic_callback_busy():
    """A periodic callback made by ``pn.state.add_periodic_callback``, run for 0.15 s."""
    import panel as pn

    seen = []

    async def main():
        cb = pn.state.add_periodic_callback(lambda: seen.append(len(pn.state._busy_counter)), period=10)
        await asyncio.sleep(0.15)
        cb.stop()

    _in_thread(main)
    if not seen:
        return None, "the callback did not run within 0.15 s"
    return min(seen) > 0, f"busy events open during its {len(seen)} calls: {sorted(set(seen))}"


def orphaned_write():
    """Panel's patch writer with a fake socket whose writes complete when told: a second patch
    queued in the step of the event loop where the first writer's write completes."""
    from bokeh.document import Document
    from panel.io import document as pdoc

    class _Socket:
        pass

    class _Conn:
        def __init__(self):
            self._socket, self.protocol, self.sent, self.pending = _Socket(), self, [], []

        def create(self, kind, events):
            return tuple(events)

    def write(conn, events=None, msg=None):
        conn.sent.extend(msg if msg is not None else events)
        fut = asyncio.get_running_loop().create_future()
        conn.pending.append(fut)
        return [fut]

    async def race():
        doc, conn = Document(), _Conn()
        pdoc.schedule_write_events(doc, [conn], ["first"])
        for _ in range(3):
            await asyncio.sleep(0)             # the first writer writes and awaits its write
        conn.pending[0].set_result(None)       # its write completes ...
        pdoc.schedule_write_events(doc, [conn], ["second"])   # ... and a second patch is queued
        for _ in range(20):
            await asyncio.sleep(0.005)
            for f in conn.pending:
                if not f.done():
                    f.set_result(None)
        queued = doc in pdoc._WRITE_MSGS
        pdoc._WRITE_MSGS.pop(doc, None)
        pdoc._WRITE_BLOCK.pop(doc, None)
        return conn.sent, queued

    pdoc.extra_socket_handlers[_Socket] = write
    try:
        sent, queued = _in_thread(race)
    finally:
        del pdoc.extra_socket_handlers[_Socket]
    return queued, f"written {sent}, a patch left queued: {queued}"


_PULL = """
import json, sys
import panel  # noqa: F401  (registers the Panel models the document holds)
from bokeh.client import pull_session
from bokeh.models import ImportedStyleSheet
with pull_session(url=sys.argv[1]) as s:
    print(json.dumps(sorted({str(m.url) for m in s.document.models if isinstance(m, ImportedStyleSheet)})))
"""


def websocket_document_uses_cdn(timeout=120):
    """A one-pane Panel app served in a subprocess; a Bokeh client pulls a document over the
    websocket alone (no page), as a browser whose page's document was discarded does."""
    with tempfile.TemporaryDirectory() as tmp:
        app = Path(tmp) / "probe.py"
        app.write_text("import panel as pn\npn.pane.Markdown('probe').servable()\n")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        server = subprocess.Popen([sys.executable, "-m", "panel", "serve", str(app), "--port", str(port),
                                   "--address", "127.0.0.1", f"--allow-websocket-origin=127.0.0.1:{port}"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.time() + timeout
            while time.time() < deadline:
                r = subprocess.run([sys.executable, "-c", _PULL, f"http://127.0.0.1:{port}/probe"],
                                   capture_output=True, text=True, timeout=timeout)
                if r.returncode == 0:
                    break
                time.sleep(1)
            else:
                return None, f"no document pulled from the probe's server within {timeout} s"
        finally:
            server.terminate()
            server.wait(30)
    urls = json.loads(r.stdout.strip().splitlines()[-1])
    cdn = [u for u in urls if u.startswith("http")]
    return bool(cdn), f"{len(cdn)} of its {len(urls)} stylesheets ask a CDN"


# ---------------------------------------------------------------- param
def negative_precedence_refused():
    """``param.watch`` with precedence -1."""
    import param

    class _Watched(param.Parameterized):
        x = param.Number(0)

    try:
        _Watched().param.watch(lambda *e: None, "x", precedence=-1)
    except ValueError as exc:
        return True, f"param.watch refuses it: {exc}"
    return False, "param.watch accepts a negative precedence"


# ---------------------------------------------------------------- Bokeh
def documents_validated():
    """Bokeh's Application initialising a one-root document."""
    from bokeh.application import Application
    from bokeh.application.handlers import FunctionHandler
    from bokeh.document import Document
    from bokeh.models import Div

    calls, doc = [], Document()
    doc.validate = lambda: calls.append(1)      # this document's own, counted
    Application(FunctionHandler(lambda d: d.add_root(Div()))).initialize_document(doc)
    return bool(calls), f"the new document was validated {len(calls)} time(s)"


def defaults_rebuilt():
    """A never-set property of a Div read twice; calls that build its default counted."""
    from bokeh.models import Div

    div, desc = Div(), Div.lookup("text")
    calls, build = [], desc.instance_default
    try:
        desc.instance_default = lambda obj: (calls.append(1), build(obj))[1]
    except AttributeError:
        return None, "Bokeh's PropertyDescriptor takes no per-instance attribute: not counted"
    try:
        div.text    # noqa: B018
        calls.clear()
        div.text    # noqa: B018
    finally:
        del desc.instance_default
    return bool(calls), f"the second read built the default {len(calls)} time(s)"


def serializer_table_eager():
    """A Serializer made with three models as the references the browser has."""
    from bokeh.core.serialization import Serializer
    from bokeh.models import Div

    table = vars(Serializer(references={Div(), Div(), Div()})).get("_references")
    if table is None:
        return None, "Bokeh's Serializer keeps no _references table: cannot tell"
    built = dict.__len__(table) if isinstance(table, dict) else None
    return built == 3, f"its table holds {built} refs before anything is serialised"


def patch_table_eager():
    """A one-event patch applied to a document of three roots; the references the patch's
    Deserializer was given counted."""
    from bokeh.core.serialization import Deserializer
    from bokeh.document import Document
    from bokeh.models import Div

    doc, divs = Document(), [Div(text=str(i)) for i in range(3)]
    for d in divs:
        doc.add_root(d)
    given, init = [], Deserializer.__init__

    def spy(self, references=None, *, setter=None):
        given.append(None if references is None else len(list(references)))
        init(self, references, setter=setter)

    Deserializer.__init__ = spy
    try:
        doc.apply_json_patch({"events": [{"kind": "ModelChanged", "model": divs[0].ref,
                                          "attr": "text", "new": "x"}], "references": []})
    finally:
        Deserializer.__init__ = init
    return max(given or [0]) == len(doc.models), f"its deserializer was given {given} of {len(doc.models)} models"


def roots_walk_each():
    """Three roots added one by one; walks over the model graph counted."""
    from bokeh.document import Document
    from bokeh.models import Div

    doc, walks = Document(), []
    recompute = doc.models.recompute
    doc.models.recompute = lambda: (walks.append(1), recompute())[1]
    for _ in range(3):
        doc.add_root(Div())
    return len(walks) >= 3, f"3 roots added: {len(walks)} walks over the model graph"
