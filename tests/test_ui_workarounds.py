"""The registry of workarounds of framework internals (``wgdash.workarounds``): each installs
under the locked versions, none installs outside its tested range (one log line says so), the
switch leaves them out, install and undo restore what they replaced, and each probe answers
whether the upstream problem is still there."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from packaging.specifiers import SpecifierSet

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "app"))

from bokeh.document import Document  # noqa: E402

from wgdash import paintshim  # noqa: E402
from wgdash import workarounds as wk  # noqa: E402

NAMES = list(wk.REGISTRY)
#: the probes' answers under the locked versions: every problem still there, except where no
#: cheap deterministic check exists (None)
EXPECTED = {name: True for name in NAMES} | {"paint_position_once": None}


def _params(names):
    return [pytest.param(n, marks=pytest.mark.slow) if wk.REGISTRY[n].slow_probe else n for n in names]


@pytest.fixture
def registry():
    """Every workaround installed, as in the served app; afterwards the registry is as before."""
    before = wk.active()
    wk.install()
    yield wk
    for name in wk.active():
        if name not in before:
            wk.undo(name)
    wk.install(before)


def _locked():
    text = (ROOT / "requirements.lock").read_text()
    return {m[1].lower(): m[2] for m in re.finditer(r"^([A-Za-z0-9_.-]+)==([^\s;]+)", text, re.M)}


def test_the_locked_versions_are_installed_and_in_every_tested_range(registry):
    locked = _locked()
    for entry in wk.ENTRIES:
        assert wk.installed_version(entry.package) == locked[entry.package], entry.package
        assert wk.version_ok(entry) == (True, locked[entry.package]), entry.name
        assert SpecifierSet(entry.tested), entry.name


def test_every_workaround_installs_under_the_locked_versions(registry):
    if "BOKEH_VALIDATE_DOC" in os.environ:
        pytest.skip("BOKEH_VALIDATE_DOC is set: Bokeh's own validation setting rules")
    assert wk.active() == NAMES
    assert wk.browser_parts() == [n for n in NAMES if n.startswith("paint_")]
    line = wk.active_line()
    assert line.startswith(f"workarounds active ({len(NAMES)} of {len(NAMES)}): ") and "not active" not in line


def test_each_entry_says_what_where_and_links_its_reports():
    for entry in wk.ENTRIES:
        assert entry.behaviour and entry.where and entry.package in ("panel", "bokeh", "param"), entry.name
        assert entry.when in ("import", "serve") and entry.side in ("server", "browser"), entry.name
        for ref in entry.upstream:
            assert ref.startswith("https://github.com/") or (ROOT / ref).is_file(), (entry.name, ref)
    reports = {ref for e in wk.ENTRIES for ref in e.upstream if ref.startswith("docs/")}
    assert reports == {f"docs/upstream/{n}.md" for n in
                       ("panel-orphaned-writes", "bokeh-reference-tables", "panel-html-pane-stylesheets")}


@pytest.mark.parametrize("name", NAMES)
def test_out_of_its_tested_versions_it_does_not_install_and_says_so_once(registry, name):
    entry = wk.REGISTRY[name]
    wk.undo(name)
    lines = []
    try:
        assert name not in wk.install([name], versions={entry.package: "99.0"}, log=lines.append)
        wk.install([name], versions={entry.package: "99.0"}, log=lines.append)      # asked again
        assert len(lines) == 1, lines
        assert name in lines[0] and "99.0" in lines[0] and entry.tested in lines[0], lines
        assert not wk.is_active(name)
        if entry.side == "browser":
            assert name not in wk.browser_parts()
    finally:
        assert name in wk.install([name])
    assert len(lines) == 1


@pytest.mark.parametrize("name", NAMES)
def test_install_and_undo_restore_what_they_replace(registry, name):
    entry = wk.REGISTRY[name]
    wk.undo(name)
    before = wk.snapshot(name)
    if wk.kind(entry) == "patch":
        assert entry.targets(), name
    if name == "skip_document_validation" and "BOKEH_VALIDATE_DOC" in os.environ:
        pytest.skip("BOKEH_VALIDATE_DOC is set: this workaround declines to install")
    assert name in wk.install([name])
    after = wk.snapshot(name)
    if wk.kind(entry) == "patch":
        assert all(a is not b for a, b in zip(after, before)), name
    assert wk.install([name]) and wk.snapshot(name) == after       # idempotent
    wk.undo(name)
    assert wk.snapshot(name) == before and not wk.is_active(name)
    assert name in wk.install([name])


@pytest.mark.parametrize("name", _params(NAMES))
def test_each_probe_answers_with_a_reason(registry, name):
    answer, reason = wk.still_needed(name)
    assert answer in (True, False, None) and isinstance(reason, str) and reason.strip(), (answer, reason)
    assert answer == EXPECTED[name], reason            # under the locked versions
    declined = name == "skip_document_validation" and "BOKEH_VALIDATE_DOC" in os.environ
    assert wk.is_active(name) or declined              # put back after its probe


def test_the_switch_is_read_in_one_place_and_leaves_workarounds_out(registry):
    env = wk.ENV
    assert wk.switched_off({}) == (set(), [])
    assert wk.switched_off({env: "on"}) == (set(), [])
    assert wk.switched_off({env: "off"}) == (set(NAMES), [])
    assert wk.switched_off({env: "0"}) == (set(NAMES), [])
    off, unknown = wk.switched_off({env: "lazy_*, paint_css_variables,no_such_thing"})
    assert off == {"lazy_serializer_references", "lazy_patch_references", "paint_css_variables"}
    assert unknown == ["no_such_thing"]
    paint = [n for n in NAMES if n.startswith("paint_")]
    for name in paint:
        wk.undo(name)
    lines = []
    assert not set(paint) & set(wk.install(environ={env: "paint_*,nothing_here"}, log=lines.append))
    assert lines == [f"{env} names no workaround: nothing_here"]
    doc = Document()
    paintshim.install(doc)                     # no part active: no shim sent
    assert not doc.callbacks._js_event_callbacks
    src = (ROOT / "app" / "wgdash").glob("*.py")
    readers = [p.name for p in src if env in p.read_text() and "environ" in p.read_text()]
    assert readers == ["workarounds.py"]


def test_the_paint_shim_applies_the_active_parts_alone(registry):
    js = paintshim.shim_js(["paint_css_variables", "paint_fast_select"])
    assert 'new Set(["css", "select"])' in js and "__WG_PARTS__" not in js
    doc = Document()
    paintshim.install(doc)
    (cb,) = doc.callbacks._js_event_callbacks["document_ready"]
    assert 'new Set(["circles", "css", "index", "position", "select", "sheet"])' in cb.code


def _switch(name, on):
    if on:
        wk.install([name])
    else:
        wk.undo(name)


def test_apply_entries_fall_back_to_the_public_behaviour(registry):
    import panel as pn
    import param

    for on in (True, False):
        _switch("background_frames", on)
        cb = wk.apply("background_frames", pn.state.add_periodic_callback(lambda: None, start=False))
        assert cb._background is on
        _switch("undebounced_widgets", on)
        w = pn.widgets.FloatSlider()
        wk.apply("undebounced_widgets", w)
        assert w._debounce == (0 if on else 50)

    class Obj(param.Parameterized):
        x = param.Number(0)

    order = []
    for on in (True, False):      # the guard set after the app's watcher: first only while active
        _switch("guard_watches_first", on)
        obj = Obj()
        obj.param.watch(lambda e: order.append(("app", on)), "x")
        wk.apply("guard_watches_first", obj, lambda e: order.append(("guard", on)), ["x"])
        obj.x = 1
    assert order == [("guard", True), ("app", True), ("app", False), ("guard", False)]
    for on in (True, False):
        _switch("one_walk_for_roots", on)
        doc = Document()
        with wk.apply("one_walk_for_roots", doc):
            assert doc.models._freeze_count == (1 if on else 0)


def test_the_active_line_is_logged_once(registry, monkeypatch):
    monkeypatch.setattr(wk, "_LOGGED_ACTIVE", [])
    wk.undo("paint_fast_select")
    lines = []
    line = wk.log_active(log=lines.append)
    wk.log_active(log=lines.append)
    assert lines == [line] and "not active: paint_fast_select" in line


def test_the_framework_internals_are_touched_only_in_compat():
    """The dashboard's modules reach the internals the registry replaces only through it."""
    internals = ["._syncing", "._debounce", "._background", "param._watch(", "._resources",
                 "_template_variables", "models.freeze", "_dispatch_msgs", "perform_document_validation"]
    allowed = {"_compat.py", "workaround_probes.py", "workarounds.py"}
    hits = [(p.name, i) for p in (ROOT / "app" / "wgdash").glob("*.py") if p.name not in allowed
            for i in internals if i in p.read_text()]
    assert not hits, hits


@pytest.mark.slow
def test_the_app_script_logs_one_line_of_active_workarounds():
    """app/app.py run outside a server (as the tests build it): one line names the active
    workarounds, the switched-off ones listed as not active."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), WGDASH_PREBUILD="0", WETGRAN_WORKAROUNDS="paint_*")
    env.pop("BOKEH_VALIDATE_DOC", None)
    code = "import runpy, sys; runpy.run_path(sys.argv[1], run_name='app')"
    r = subprocess.run([sys.executable, "-c", code, str(ROOT / "app" / "app.py")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [ln for ln in r.stderr.splitlines() if "workarounds active" in ln]
    assert len(lines) == 1, r.stderr[-3000:]
    n = len(NAMES) - len([x for x in NAMES if x.startswith("paint_")])
    assert lines[0].startswith(f"wgdash: workarounds active ({n} of {len(NAMES)}): text_only_html,")
    assert lines[0].endswith("not active: " + ", ".join(x for x in NAMES if x.startswith("paint_")))
