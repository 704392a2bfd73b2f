"""Dashboard logic without a browser: domain clamping, the session objects, the tick guard."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

import wetgran as wg  # noqa: E402
from wgdash import theory as th  # noqa: E402


def test_clamp_state_keeps_widgets_in_the_domain():
    s, t, p, msg = th.clamp_state(0.15, 9.0, 0.01)
    assert s == 0.15 and t == th.T_RANGE[1]
    assert p >= wg.phi_min(0.15) and "phi clamped" in msg and "T clamped" in msg
    s, t, p, msg = th.clamp_state(0.07, 0.3, 0.8)
    assert (s, t, p, msg) == (0.07, 0.3, 0.8, "")
    for s in np.linspace(*th.S_RANGE, 7):
        lo = th.phi_lower(s)
        assert lo > wg.phi_min(s) and lo >= th.PHI_RANGE[0]
        wg.state(lo, th.T_RANGE[0], s)          # the lowest reachable state is valid


@pytest.mark.parametrize("s", [0.005, 0.07, 0.15])
@pytest.mark.parametrize("conv", ["literal", "per-dof"])
def test_every_view_at_the_slider_corners(s, conv):
    lo = th.phi_lower(s)
    for phi in (lo, 0.9):
        for T in th.T_RANGE:
            ro = th.readout(phi, T, s, conv, False)
            assert "error" not in ro, ro.get("error")
            ts = th.temperature_scan(phi, s, conv, False)
            assert np.isfinite(ts["K"]).all()
    ph = th.phase(s, conv, False)
    fam = th.isotherms(s, conv, False, th.family_temperatures(ph["cp"]))
    assert fam["P"].shape[0] == len(th.FAMILY_FACTORS)
    assert np.isfinite(fam["P"]).any()


def test_phase_says_when_there_is_no_critical_point():
    ph = th.phase(0.07, "literal", False)
    assert not ph["cp"].found and ph["dome_T"].size == 0
    ph = th.phase(0.07, "per-dof", False)
    assert ph["cp"].found and ph["dome_T"].size > 0
    assert ph["cp"].T_c == pytest.approx(0.254, abs=0.01)


def test_safe_state_masks_only_rejected_points():
    out = th.safe_state(np.array([0.5, 0.8]), 0.3, 0.07, "literal", False)
    assert np.isfinite(out["pressure"]).all()


def test_md_temperature_mapping():
    # the live panel's MD target and the shipped rows' theory T come from wetgran.Reading
    from wgdash import mdresults as mr

    assert wg.reading("literal").md_temperature(0.3) == 0.3
    assert wg.reading("per-dof").md_temperature(0.3) == 0.15
    row = {"T_sim": "0.2", "T_sim_err": "0.01"}
    assert mr.theory_T(row, "literal") == 0.2 and mr.theory_T(row, "per-dof") == 0.4
    assert mr.theory_T_err(row, "per-dof") == 0.02
    assert mr.theory_T({**row, "T_sum": "0.41"}, "per-dof") == 0.41
    assert mr.theory_T({**row, "T_sum": "0.41"}, "literal") == 0.2
    assert mr.theory_T({}, "per-dof") is None


@pytest.fixture
def session():
    from wgdash import create_app

    return create_app()


@pytest.mark.slow
def test_session_updates_and_csv(session):
    d = session.dash
    p0 = d.state_dict["pressure"]
    d.T_w.value = 0.5
    assert d.state_dict["pressure"] != p0
    d.s_w.value = 0.15
    assert d.phi_w.start >= wg.phi_min(0.15)
    d.phi_w.value = d.phi_w.start
    d.conv_w.value = "per-dof"
    d.conv_w.value = "literal"
    assert "No wet critical point" in d.phase_info.object
    assert len(d.plots.sources["pd_spinodal"].data["phi"]) == 0
    text = d.csv().read()
    assert "P/P_dry vs T" in text and "g near contact" in text


@pytest.mark.slow
def test_tick_guard_and_stop(session):
    live = session.live
    if live.sim is None:
        pytest.skip("MD engine unavailable")
    live.tick()
    assert live.frame == 1
    live._busy = True            # a tick still running: the next one is skipped, not started twice
    live.tick()
    assert live.frame == 1 and live.skipped == 1
    live._busy = False
    live.backpressure, live.sent, live.acked = True, 10, 0   # browser behind: wait
    live.tick()
    assert live.frame == 1 and live.waiting == 1
    live.acked = 10
    live.tick()
    assert live.frame == 2
    live.stop()
    assert live.cb is None and live.sim is None
    live.tick()                   # after the session is gone a stray tick does nothing
    assert live.frame == 2


@pytest.mark.slow
def test_a_live_frame_keeps_the_figure_pool_filler_waiting(session, monkeypatch):
    """A frame the live panel draws counts as session activity (prebuild.touch), so the pool's
    filler does not build figure sets on the GIL while a simulation plays; a tick that only
    waits for the browser (backpressure) is no frame and leaves the idle clock alone."""
    from wgdash import prebuild

    live = session.live
    if live.sim is None:
        pytest.skip("MD engine unavailable")
    monkeypatch.setattr(prebuild, "_last_activity", [0.0])
    f0 = live.frame
    live.backpressure, live.sent, live.acked = True, 10, 0
    live.tick()
    assert live.frame == f0 and prebuild._last_activity[0] == 0.0
    live.acked = 10
    live.tick()
    assert live.frame == f0 + 1 and prebuild._last_activity[0] > 0.0
    live.stop()


@pytest.mark.slow
def test_sessions_do_not_share_state():
    from wgdash import create_app

    a, b = create_app(), create_app()
    a.dash.T_w.value = 1.0
    assert b.dash.T_w.value == 0.3
    assert a.live.sim is not b.live.sim
    assert a.dash.plots.sources["iso_selected"] is not b.dash.plots.sources["iso_selected"]


@pytest.mark.slow
def test_widget_values_from_outside_the_domain_are_clamped():
    # Panel's sliders accept any value (a URL parameter sets it): the dashboard clamps it to the
    # slider range (theory.S_RANGE, T_RANGE) and says so; an unknown reading becomes the default
    from wgdash import create_app
    from wgdash import reading

    app = create_app()
    d = app.dash
    d.s_w.value = 9.0
    assert d.s_w.value == th.S_RANGE[1] and "clamped" in d.notice.object
    d.T_w.value = -1.0
    assert d.T_w.value == th.T_RANGE[0] and "clamped" in d.notice.object
    d.conv_w.value = "nonsense"
    assert d.conv_w.value == reading.DEFAULT_CONVENTION
    assert "error" not in d.state_dict
    app.live.stop()


def test_validation_tables_render_from_shipped_results():
    # The Validation tab reads the tables shipped in validation/results (docs/validation.md).
    from wgdash import validation as v
    found = 0
    for title, fname, fig, cols in v.STUDIES:
        path, label = v.table_path(fname)     # the current table, else the labelled square-well one
        if path is None:
            continue
        found += 1
        assert (label == "") == (path.name == fname)
        html_, n = v.table_html(path, cols)
        assert n > 0 and html_.count("<tr>") == n + 1
    assert found >= 3
    summary = v.summary_markdown()
    assert "Summary" in summary
    # the doc's in-page links ([study](#anchor)) lead nowhere in the tab: their text is kept
    doc = v.DOC.read_text()
    assert "](#study-" in doc[doc.find("## Summary"):] and "](#" not in summary and "| 0a. run length |" in summary
    col = v.validation_tab()
    col.fill()
    assert len(col) > 5


@pytest.mark.slow
def test_live_frame_sends_positions_as_one_float32_buffer_and_the_rest_when_changed(session, monkeypatch):
    """A live frame is one message: its number and the positions as float32 bytes, with the
    diameters and box only for a new simulation, the colours (and palette) and bridges only
    when they changed; a page that (re)renders the picture gets all of it."""
    from wgdash import live as live_mod
    from wgdash.livecanvas import DiscCanvas

    live = session.live
    assert isinstance(live.canvas, DiscCanvas)
    assert live_mod.PERIOD_MS <= 10      # below a frame's server time (tornado skips overrun periods)
    msgs = []
    monkeypatch.setattr(live.canvas, "_send_msg", msgs.append)
    live.tick()
    (msg,) = msgs
    assert msg["n"] == live.sent and isinstance(msg["pos"], bytes)
    assert "diameters" not in msg and "box" not in msg           # the same simulation as before
    pos = np.frombuffer(msg["pos"], dtype=np.float32).reshape(-1, 2)
    snap = live.sim.snapshot()
    np.testing.assert_array_equal(pos, snap["positions"].astype(np.float32))
    held = live._held
    np.testing.assert_array_equal(np.frombuffer(held["diameters"], np.float32), snap["diameters"].astype(np.float32))
    assert held["box"] == [float(v) for v in snap["box"]]
    bonds = np.frombuffer(held["bonds"], np.uint32).reshape(-1, 2)
    np.testing.assert_array_equal(bonds, snap["bridges"])
    assert len(bonds) > 0 and np.all(bonds < live.sim.n)
    lab, sizes = snap["cluster_labels"], snap["cluster_sizes"]
    np.testing.assert_array_equal(np.frombuffer(held["colours"], np.uint8), np.where(sizes[lab] > 1, lab % 20 + 1, 0))
    live.draw()                                      # nothing changed: the positions alone
    assert set(msgs[-1]) == {"n", "pos"}
    live.color_w.value = "bonds"                     # the colouring changes: colours and palette
    assert set(msgs[-1]) == {"n", "pos", "colours", "palette"} and msgs[-1]["palette"] == live_mod.BOND_PALETTE
    np.testing.assert_array_equal(np.frombuffer(msgs[-1]["colours"], np.uint8),
                                  np.minimum(snap["bonds_per_particle"], 7))
    live._on_ready()                                 # a page rendered the picture: everything
    assert set(msgs[-1]) == {"n", "pos", "colours", "palette", "bonds", "diameters", "box"}
    live.n_w.value = 600
    live.n_w.param.trigger("value_throttled")        # a new simulation: diameters and box too
    assert {"diameters", "box", "bonds"} <= set(msgs[-1])
    assert len(np.frombuffer(msgs[-1]["diameters"], np.float32)) == 600
    live._on_drawn(10 ** 9)                          # an acknowledgement never counts unsent frames
    assert live.acked == live.sent
    live._on_drawn("x")
    assert live.acked == live.sent
    live.stop()


@pytest.mark.slow
def test_prebuilt_figures_are_used_once_and_refilled(monkeypatch):
    from wgdash import prebuild

    assert prebuild.join(60)             # no filler of an earlier test still running
    monkeypatch.setattr(prebuild, "_pool", [])
    monkeypatch.setattr(prebuild, "IDLE_S", 0.0)
    monkeypatch.setattr(prebuild, "POOL_SIZE", 2)
    monkeypatch.setattr(prebuild, "ENABLED", True)
    prebuild._last_activity[0] = 0.0
    prebuild.refill()
    import time
    t0 = time.time()
    while prebuild.ready() < 2 and time.time() - t0 < 60:
        time.sleep(0.05)
    assert prebuild.join(60)             # the filler has seen the full pool and ended
    assert prebuild.ready() == 2
    a, b = prebuild.take(), prebuild.take()
    assert prebuild.ready() == 0
    assert a[0] is not b[0] and a[1] is not b[1]
    assert not set(map(id, a[0].sources.values())) & set(map(id, b[0].sources.values()))
    c = prebuild.take()                  # empty pool: built now, never None
    assert c[0].figs["isotherms"] is not a[0].figs["isotherms"]
    monkeypatch.setattr(prebuild, "ENABLED", False)
    prebuild.refill()
    assert prebuild.ready() == 0 and not prebuild._filling.is_set()


@pytest.mark.slow
def test_prebuild_filler_waits_for_an_idle_server(monkeypatch):
    from wgdash import prebuild
    import time

    monkeypatch.setattr(prebuild, "_pool", [])
    monkeypatch.setattr(prebuild, "IDLE_S", 0.6)
    monkeypatch.setattr(prebuild, "POOL_SIZE", 1)
    monkeypatch.setattr(prebuild, "ENABLED", True)
    assert prebuild.join(60)             # no filler of an earlier test still running
    prebuild.touch()
    prebuild.refill()
    for _ in range(4):                   # a busy session: the filler does not build
        time.sleep(0.2)
        prebuild.touch()
    assert prebuild.ready() == 0
    t0 = time.time()
    while prebuild.ready() < 1 and time.time() - t0 < 60:
        time.sleep(0.05)
    assert prebuild.ready() == 1 and time.time() - t0 >= 0.5
    assert prebuild.join(60)             # no filler left for the tests after this one


@pytest.mark.slow
def test_closeup_figure_is_built_when_first_shown(session):
    """create_app leaves the close-up out of the first view (on a server it is built after the
    first paint, pn.state.onload); shown, it is built at once and filled."""
    dash = session.dash
    assert dash.closeup is None and len(dash.panes["closeup"]) == 0
    dash.iso_view.value = dash.iso_view.options[1]
    assert dash.closeup is not None and dash.closeup.fig.visible
    assert not dash.plots.figs["isotherms"].visible
    assert len(dash.closeup.sources["cu_family"].data["xs"]) > 0
    dash.iso_view.value = dash.iso_view.options[0]
    assert not dash.closeup.fig.visible and dash.plots.figs["isotherms"].visible


@pytest.mark.slow
def test_prebuild_warm_up_fills_the_pool_once(monkeypatch):
    from wgdash import prebuild

    monkeypatch.setattr(prebuild, "_pool", [])
    monkeypatch.setattr(prebuild, "POOL_SIZE", 2)
    monkeypatch.setattr(prebuild, "ENABLED", True)
    monkeypatch.setattr(prebuild, "_warmed", [False])
    prebuild.warm_up()
    assert prebuild.ready() == 2
    prebuild.take()
    prebuild.warm_up()                   # once per process: the idle-time filler tops it up
    assert prebuild.ready() == 1


@pytest.mark.slow
def test_the_app_document_passes_bokehs_validation(session):
    """The served app skips Bokeh's per-session validation (wgdash._compat.skip_session_validation,
    0.5 s per session), so its document is validated here: no error, and the only warning is
    the empty slot of the close-up figure (filled when first shown)."""
    from bokeh.core.validation.check import check_integrity
    from bokeh.document import Document
    from bokeh.models import Column
    from panel.io.state import set_curdoc

    doc = Document()
    with set_curdoc(doc):
        session.server_doc(doc, title="validation")
    refs = {m for r in doc.roots for m in r.references()}
    assert len(refs) > 500                     # the whole dashboard, not an empty document
    issues = check_integrity(refs)
    assert issues.error == [], [i.text for i in issues.error]
    empty = [m for m in refs if isinstance(m, Column) and not m.children]
    assert all(w.code == 1002 for w in issues.warning), [w.text for w in issues.warning]
    assert len(issues.warning) == len(empty) <= 2


def _norm(o):
    """``o`` with each binary buffer replaced by a hash of its bytes (the buffers' own ids and
    addresses differ from one serialisation to the next)."""
    import hashlib

    if type(o).__name__ == "Buffer":
        return hashlib.sha1(bytes(o.data)).hexdigest()
    if type(o).__name__ == "Serialized":
        return _norm(o.content)
    if isinstance(o, dict):
        return {k: _norm(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_norm(v) for v in o]
    return o


def _doc_json(doc):
    import json

    return json.dumps(_norm(doc.to_json()), sort_keys=True, default=repr)


@pytest.mark.slow
def test_memoized_property_defaults_leave_the_app_document_unchanged(session):
    """wgdash._compat.memoize_stable_defaults (the served app's: Bokeh's stable defaults built
    once per class) changes no byte of the document Bokeh sends, and no model of its graph.
    The reference is the same document serialised by Bokeh's own code."""
    from bokeh.document import Document
    from panel.io.state import set_curdoc
    from wgdash import _compat

    doc = Document()
    with set_curdoc(doc):
        session.server_doc(doc, title="memo")
    _compat.forget_stable_defaults()
    try:
        plain, plain_refs = _doc_json(doc), {m.id for r in doc.roots for m in r.references()}
        assert len(plain_refs) > 500 and len(plain) > 100_000     # the whole dashboard
        _compat.memoize_stable_defaults()
        memo_refs = {m.id for r in doc.roots for m in r.references()}
        first = _doc_json(doc)
        assert len(_compat._STABLE_DEFAULTS) > 100                 # the memo is what answered
        assert first == plain and _doc_json(doc) == plain and memo_refs == plain_refs
    finally:
        _compat.forget_stable_defaults()


def test_memoized_property_defaults_follow_classes_themes_and_set_values():
    """Reference values: Bokeh's own property semantics. A subclass's overridden default, a
    theme's value for one instance, a set value, and the class default again after the
    instance's theme is removed."""
    from bokeh.core.has_props import HasProps, Local
    from bokeh.core.properties import Int, Override, String
    from wgdash import _compat

    class A(HasProps, Local):
        n = Int(1)
        s = String("a")

    class B(A):
        n = Override(default=2)

    from bokeh.core.property.descriptors import PropertyDescriptor

    _compat.forget_stable_defaults()
    bokeh_get_default, bokeh_themed_values = PropertyDescriptor._get_default, HasProps.themed_values
    _compat.memoize_stable_defaults()
    try:
        assert PropertyDescriptor._get_default is not bokeh_get_default      # installed
        a, b, themed = A(), B(), A()
        assert (a.n, b.n, a.n, b.n) == (1, 2, 1, 2)        # per class, read twice
        themed.apply_theme({"n": 7})
        assert (themed.n, themed.s, A().n) == (7, "a", 1)
        themed.apply_theme({})
        assert themed.n == 1
        a.n = 5
        assert (a.n, A().n, B().n) == (5, 1, 2)
        assert _compat.memoize_stable_defaults()           # idempotent
    finally:
        _compat.forget_stable_defaults()
    assert PropertyDescriptor._get_default is bokeh_get_default                # undone
    assert HasProps.themed_values is bokeh_themed_values


def _messages_text(doc, events):
    """The PATCH-DOC messages Bokeh makes for ``events`` (content with each model id replaced
    by its order of first appearance, and buffer hashes), and whether every model of ``doc``
    is synced afterwards, as one text."""
    import hashlib
    import json
    import re

    from bokeh.protocol import Protocol

    out = []
    for ev in events:
        msg = Protocol().create("PATCH-DOC", [ev])
        out.append([_norm(msg.content), [hashlib.sha1(bytes(b.data)).hexdigest() for b in msg.buffers]])
    out.append({m.id for m in doc.models.synced_references} == {m.id for m in doc.models})
    text, seen = json.dumps(out, sort_keys=True, default=repr), {}
    return re.sub(r'"id": "p\d+"', lambda m: seen.setdefault(m.group(0), f'"id": {len(seen)}'), text)


def _events(doc, change):
    events = []
    doc.callbacks.on_change(events.append)
    change()
    doc.callbacks.remove_on_change(events.append)
    return events


@pytest.mark.slow
def test_lazy_serializer_references_leave_patch_messages_unchanged(session):
    """wgdash._compat.lazy_serializer_references (the served app's) makes the same PATCH-DOC
    messages as Bokeh's own serializer: for a dashboard slider step (data of many sources,
    spans, text) and for a change that brings a new model, which must then be sent whole and
    count as synced.  The reference is Bokeh's own serializer on the same events."""
    import numpy as np
    from bokeh.core.serialization import Serializer
    from bokeh.document import Document
    from bokeh.models import ColumnDataSource, HoverTool, Range1d
    from bokeh.plotting import figure
    from panel.io.state import set_curdoc
    from wgdash import _compat

    def small(lazy):
        (_compat.lazy_serializer_references if lazy else _compat.eager_serializer_references)()
        doc = Document()
        f = figure()
        src = ColumnDataSource({"x": np.arange(5.0)})
        r = f.line("x", "x", source=src)
        doc.add_root(f)
        doc.models.flush_synced()

        def change():
            src.data = {"x": 2 * np.arange(6.0)}
            f.x_range = Range1d(0, 3)              # a new model
            f.add_tools(HoverTool(renderers=[r]))  # a new model that refers to a synced one
        return _messages_text(doc, _events(doc, change))

    try:
        plain, lazy = small(False), small(True)
        assert plain == lazy and '"Range1d"' in plain and '"HoverTool"' in plain and plain.endswith("true]")
        doc = Document()
        with set_curdoc(doc):
            session.server_doc(doc, title="lazy refs")
            doc.models.flush_synced()                  # as after the browser's pull
            P = session.dash.plots

            def step():     # what a slider step changes: curves' data, a span, a note's text
                for name in ("iso_selected", "iso_dry", "ks_T", "ratio_T", "gab"):
                    src = P.sources[name]
                    src.data = {k: 1.01 * np.asarray(v, dtype=float) for k, v in src.data.items()}
                P.span_T3.location = 0.31
                P.iso_note.text = "step"
            events = _events(doc, step)
        assert len(events) >= 7
        _compat.eager_serializer_references()
        plain = _messages_text(doc, events)
        _compat.lazy_serializer_references()
        assert _messages_text(doc, events) == plain
        ser = Serializer(references=doc.models.synced_references)
        assert isinstance(ser._references, _compat._LazyRefs) and dict.__len__(ser._references) == 0
    finally:
        _compat.eager_serializer_references()


def test_session_validation_is_skipped_unless_bokeh_validate_doc_is_set(monkeypatch):
    from bokeh.settings import settings
    from wgdash._compat import skip_session_validation

    monkeypatch.delenv("BOKEH_VALIDATE_DOC", raising=False)
    try:
        settings.perform_document_validation.unset_value()
        assert not skip_session_validation({"BOKEH_VALIDATE_DOC": "true"})
        assert settings.perform_document_validation() is True      # Bokeh's default left alone
        assert skip_session_validation({})
        assert settings.perform_document_validation() is False
    finally:
        settings.perform_document_validation.unset_value()


def test_the_live_frame_callback_counts_no_busy_event():
    """wgdash.live.frame_callback runs the frames as a background callback of Panel's: no busy
    event is open while a frame runs (Panel's default callback, the control here, opens one
    per call), at the live panel's period."""
    import asyncio

    import panel as pn
    from wgdash.live import frame_callback

    seen = {"frame": [], "control": []}

    async def main():
        cbs = [frame_callback(lambda: seen["frame"].append(len(pn.state._busy_counter))),
               pn.state.add_periodic_callback(lambda: seen["control"].append(len(pn.state._busy_counter)),
                                              period=10)]
        await asyncio.sleep(0.3)
        for cb in cbs:
            cb.stop()
        return cbs[0]

    import threading

    out = {}      # a loop of its own: the browser tests' sync Playwright keeps one running here
    worker = threading.Thread(target=lambda: out.setdefault("cb", asyncio.run(main())))
    worker.start()
    worker.join(30)
    cb = out["cb"]
    assert len(seen["frame"]) >= 3 and set(seen["frame"]) == {0}
    assert len(seen["control"]) >= 3 and min(seen["control"]) >= 1     # the busy event the frames skip
    assert cb._background and cb.period == 10


def test_under_lock_runs_at_once_outside_a_session_and_defers_inside_one():
    """wgdash.doclock.under_lock: without a server session the handler runs at once (its
    value returned); in one it goes into a next-tick callback of the session's document
    (what Bokeh runs holding the lock) and runs only when that callback does."""
    import panel as pn
    from wgdash.doclock import under_lock
    calls = []
    h = under_lock(lambda x: calls.append(x) or x)
    assert h(1) == 1 and calls == [1]

    class Doc:                      # a session's document: what under_lock uses of it
        session_context = object()

        def __init__(self):
            self.ticks = []

        def add_next_tick_callback(self, cb):
            self.ticks.append(cb)

    doc = Doc()
    old = pn.state.curdoc
    pn.state.curdoc = doc
    try:
        assert h(2) is None and calls == [1]
    finally:
        pn.state.curdoc = old
    assert len(doc.ticks) == 1
    doc.ticks[0]()
    assert calls == [1, 2]
