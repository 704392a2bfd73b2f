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

from wgdash import workarounds as wk  # noqa: E402

NAMES = list(wk.REGISTRY)
#: the probes' answers under the locked versions: every problem still there, except where no
#: cheap deterministic check exists (None)
EXPECTED = {name: True for name in NAMES}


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
    assert wk.browser_parts() == []          # no BokehJS method is replaced (test below)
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
    off, unknown = wk.switched_off({env: "lazy_*, text_only_html,no_such_thing"})
    assert off == {"lazy_serializer_references", "lazy_patch_references", "text_only_html"}
    assert unknown == ["no_such_thing"]
    lazy = [n for n in NAMES if n.startswith("lazy_")]
    for name in lazy:
        wk.undo(name)
    lines = []
    assert not set(lazy) & set(wk.install(environ={env: "lazy_*,nothing_here"}, log=lines.append))
    assert lines == [f"{env} names no workaround: nothing_here"]
    src = (ROOT / "app" / "wgdash").glob("*.py")
    readers = [p.name for p in src if env in p.read_text() and "environ" in p.read_text()]
    assert readers == ["workarounds.py"]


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
    wk.undo("one_walk_for_roots")
    lines = []
    line = wk.log_active(log=lines.append)
    wk.log_active(log=lines.append)
    assert lines == [line] and "not active: one_walk_for_roots" in line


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
    off = ["lazy_serializer_references", "lazy_patch_references"]
    env = dict(os.environ, PYTHONPATH=str(ROOT), WGDASH_PREBUILD="0", WETGRAN_WORKAROUNDS="lazy_*")
    env.pop("BOKEH_VALIDATE_DOC", None)
    code = "import runpy, sys; runpy.run_path(sys.argv[1], run_name='app')"
    r = subprocess.run([sys.executable, "-c", code, str(ROOT / "app" / "app.py")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [ln for ln in r.stderr.splitlines() if "workarounds active" in ln]
    assert len(lines) == 1, r.stderr[-3000:]
    n = len(NAMES) - len(off)
    assert lines[0].startswith(f"wgdash: workarounds active ({n} of {len(NAMES)}): text_only_html,")
    assert lines[0].endswith("not active: " + ", ".join(off))


#: an assignment to a method or property of a class's prototype, in JavaScript
PROTOTYPE_WRITE = re.compile(r"\.prototype(\.[A-Za-z_$][\w$]*|\[[^\]]+\])?\s*=[^=]|defineProperty\([^,]*\.prototype\b")


def test_prototype_write_pattern_finds_the_forms_it_is_for():
    """The pattern of the next test, on the forms a replaced BokehJS method takes."""
    hits = ['GV.prototype.index_data = function () {}', 'X.prototype["_paint"] = f',
            'Object.defineProperty(GV.prototype, "index", {get() {}})', 'P.prototype = Orig.prototype']
    misses = ['if (a.prototype.x === b) {}', 'const f = GV.prototype.index_data;', 'a.prototype.x == b']
    assert all(PROTOTYPE_WRITE.search(h) for h in hits), [h for h in hits if not PROTOTYPE_WRITE.search(h)]
    assert not any(PROTOTYPE_WRITE.search(m) for m in misses), [m for m in misses if PROTOTYPE_WRITE.search(m)]


def test_no_bokehjs_prototype_is_replaced_in_app():
    """No file of app/ assigns to a prototype's method (a BokehJS internal replaced in the
    page); the registry holds no browser entry.  (In the page: tests/test_ui_app.py.)"""
    hits = [(str(p.relative_to(ROOT)), m.group(0)) for p in sorted((ROOT / "app").rglob("*"))
            if p.is_file() and p.suffix in (".py", ".js", ".ts", ".mjs", ".html")
            for m in PROTOTYPE_WRITE.finditer(p.read_text(encoding="utf-8"))]
    assert not hits, hits
    assert not [e.name for e in wk.ENTRIES if e.side == "browser"]
