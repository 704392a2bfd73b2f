"""Incoming patches with ``wgdash._compat.lazy_patch_references`` (the served app's): the
document a patch leaves is the same as with Bokeh's own deserializer, on the dashboard's
document, for the kinds of patch the browser sends (a widget's value, a source's data with
a binary buffer, a new model, a reference the document does not know)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from bokeh.core.serialization import Deserializer, UnknownReferenceError  # noqa: E402
from bokeh.document import Document  # noqa: E402
from bokeh.models import ColumnDataSource, Range1d  # noqa: E402
from bokeh.protocol import Protocol  # noqa: E402

from test_ui_logic import _doc_json  # noqa: E402
from wgdash import _compat  # noqa: E402


@pytest.fixture(scope="module")
def app_json():
    """The dashboard's document as JSON, as a browser holds it after its pull."""
    from panel.io.state import set_curdoc

    from wgdash import create_app

    doc = Document()
    with set_curdoc(doc):
        create_app().server_doc(doc, title="patches")
    return doc.to_json()


def _clone(doc_json):
    doc = Document.from_json(doc_json)
    doc.models.flush_synced()
    return doc


def _browser_patches(doc_json, changes):
    """The PATCH-DOC payloads a browser holding ``doc_json`` sends after each of ``changes``
    (applied one after another to its document)."""
    browser = _clone(doc_json)
    out = []
    for change in changes:
        events = []
        browser.callbacks.on_change(events.append)
        change(browser)
        browser.callbacks.remove_on_change(events.append)
        assert events
        out.append(Protocol().create("PATCH-DOC", events).payload)
    return out


def _state(doc):
    return _doc_json(doc)      # the document's JSON, buffers as hashes (tests/test_ui_logic.py)


def _first(doc, cls, pred=lambda m: True):
    return next(m for m in doc.models if isinstance(m, cls) and pred(m))


def _slider_to(v):
    from bokeh.models import Slider

    def change(doc):
        _first(doc, Slider).value = v
    return change


def _source_data(doc):
    src = _first(doc, ColumnDataSource, lambda m: len(m.data) > 0)
    src.data = {k: np.arange(7.0) * 1.5 for k in src.data}


def _new_range(doc):
    from bokeh.models import Plot

    _first(doc, Plot).x_range = Range1d(0.25, 0.75)


CHANGES = {"a slider's value": _slider_to(0.123), "a source's data": _source_data, "a new model": _new_range}


@pytest.fixture(scope="module")
def payloads(app_json):
    """The browser's PATCH-DOC payload after each of CHANGES, in order (one browser document
    for them all: building one from the app's JSON takes ~15 s on 2 busy cores)."""
    return _browser_patches(app_json, list(CHANGES.values()))


def _applied(doc_json, payloads, lazy):
    """The document's state after each payload, with Bokeh's deserializer or the lazy one."""
    (_compat.lazy_patch_references if lazy else _compat.eager_patch_references)()
    doc = _clone(doc_json)
    states = [_state(doc)]
    for payload in payloads:
        doc.apply_json_patch(payload)
        states.append(_state(doc))
    return states


@pytest.mark.slow
def test_incoming_patches_leave_the_same_document(app_json, payloads, monkeypatch):
    made = []
    orig = _compat._DocRefs.__init__
    monkeypatch.setattr(_compat._DocRefs, "__init__", lambda self, m: (made.append(len(m)), orig(self, m))[1])
    try:
        plain = _applied(app_json, payloads, lazy=False)
        assert not made
        lazy = _applied(app_json, payloads, lazy=True)
        assert len(made) == len(payloads) and min(made) > 500     # the dashboard's own table answered
    finally:
        _compat.eager_patch_references()
    assert lazy == plain
    assert len(set(plain)) == len(plain)        # each patch changed the document


@pytest.mark.slow
def test_an_unknown_reference_is_refused_the_same_way(app_json, payloads):
    # the browser's new x range of a plot (CHANGES' "a new model"), sent as a bare reference:
    # a model the server's document never had
    content = json.loads(json.dumps(payloads[list(CHANGES).index("a new model")].content))
    assert [ev["kind"] for ev in content["events"]] == ["ModelChanged"], content["events"]
    assert content["events"][0]["attr"] == "x_range" and "attributes" in content["events"][0]["new"]
    content["events"][0]["new"] = {"id": content["events"][0]["new"]["id"]}   # a bare reference
    doc = _clone(app_json)
    try:
        for lazy in (False, True):
            (_compat.lazy_patch_references if lazy else _compat.eager_patch_references)()
            with pytest.raises(UnknownReferenceError):
                doc.apply_json_patch(content)
    finally:
        _compat.eager_patch_references()


def test_other_deserializers_stay_bokehs():
    bokeh_init = Deserializer.__init__
    try:
        assert _compat.lazy_patch_references() and _compat.lazy_patch_references()   # idempotent
        assert Deserializer.__init__ is not bokeh_init
        d = Deserializer([ColumnDataSource()])
        assert type(d._references) is dict and len(d._references) == 1
    finally:
        _compat.eager_patch_references()
    assert Deserializer.__init__ is bokeh_init
