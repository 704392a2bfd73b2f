"""Every workaround of a Panel, Bokeh, BokehJS or param internal that the dashboard uses, in
one registry (docs/app.md, "Workarounds").

Each entry (``Workaround``) names the upstream behaviour it works around and where that is
reported (an upstream tracker URL, or a report ready to send in ``docs/upstream/``), the
versions of its package it was tested against (a PEP 440 range, checked against the
installed version), how it is installed and undone, and a probe (``wgdash.workaround_probes``)
that runs the upstream behaviour without it: True while the problem is still there, False
once upstream behaves, None (with the reason) where no cheap deterministic check exists.

Three kinds, by what installing does:

* a *patch* replaces attributes of a framework class or module (``targets`` lists them);
* an *apply* entry is a per-object step that the dashboard's code asks for through
  ``apply(name, ...)``: while installed the entry's ``apply`` runs, otherwise its public
  ``fallback`` (or nothing);
* a *browser* entry replaces a BokehJS internal in the served page while it is installed
  (``side="browser"``; ``browser_parts`` lists the active ones).  None is registered: the
  dashboard replaces no BokehJS method (``tests/test_ui_workarounds.py`` checks ``app/``).

The switch is one environment variable, ``WETGRAN_WORKAROUNDS``, read by ``switched_off``
alone: unset, ``on``, ``all`` or ``1``: every workaround; ``off``, ``none`` or ``0``: none;
otherwise a comma list of names, or ``fnmatch`` patterns such as ``lazy_*``, to leave out.

Two moments install: importing ``wgdash`` installs the entries with ``when="import"`` (what
the dashboard's modules use wherever they run, the tests included); ``app/app.py`` installs
the rest and logs one line naming the active ones (``log_active``).  A workaround outside its
tested versions is not installed, and one stderr line says so.
"""
from __future__ import annotations

import contextlib
import fnmatch
import os
import sys
from dataclasses import dataclass
from importlib import metadata
from typing import Callable

from packaging.specifiers import SpecifierSet
from packaging.version import InvalidVersion, Version

from . import _compat as c
from . import workaround_probes as probes

#: the switch's environment variable
ENV = "WETGRAN_WORKAROUNDS"
PANEL, BOKEH, PARAM = ">=1.9.6,<1.10", ">=3.9.2,<3.10", ">=2.5.0,<2.6"
UPSTREAM = "docs/upstream/"


def _true():
    return True


def _nothing(*args):
    return None


@dataclass(frozen=True)
class Workaround:
    """One workaround: what it is, where it applies, how it is switched and checked."""
    name: str
    package: str                  # the distribution whose behaviour it works around
    tested: str                   # PEP 440 range of that package's versions it was tested with
    behaviour: str                # the upstream behaviour, in a sentence or two
    where: str                    # the code that holds it
    probe: Callable[[], tuple]    # () -> (True | False | None, reason)
    upstream: tuple = ()          # tracker URLs and reports in docs/upstream/
    install: Callable[[], bool] = _true
    undo: Callable[[], None] = _nothing
    targets: Callable[[], list] = list    # () -> [(owner, attribute)] that install replaces
    apply: Callable | None = None
    fallback: Callable = _nothing
    when: str = "serve"           # "import" or "serve" (see the module's docstring)
    side: str = "server"          # "server" or "browser"
    slow_probe: bool = False      # the probe serves an app in a subprocess (seconds)
    notes: str = ""


def _targets(*pairs):
    """``targets`` for a patch: ``pairs`` of (import path, attribute), imported when asked."""
    def resolve():
        import importlib
        out = []
        for path, attr in pairs:
            module, _, cls = path.partition(":")
            owner = importlib.import_module(module)
            out.append((getattr(owner, cls) if cls else owner, attr))
        return out
    return resolve


ENTRIES = (
    # ---------------------------------------------------------------- installed on import
    Workaround(
        name="text_only_html", package="panel", tested=PANEL, when="import",
        behaviour="Panel's HTML pane inside a template sends its stylesheets and tags again with "
                  "the first update of its object; BokehJS then lays out the whole page.",
        where="wgdash._compat.TextHTML (its _update)", probe=probes.html_pane_resends_stylesheets,
        upstream=(UPSTREAM + "panel-html-pane-stylesheets.md",),
        install=c.text_only_html, undo=c.html_updates, targets=lambda: [(c.TextHTML, "_update")]),
    Workaround(
        name="template_without_web_font", package="panel", tested=PANEL, when="import",
        behaviour="Panel's Fast design links a Google-fonts stylesheet: offline pages log a "
                  "failed request for it.",
        where="wgdash._compat.template_without_web_font (Fast._resources)", probe=probes.fast_design_links_web_font,
        install=c.template_without_web_font, undo=c.template_with_web_font,
        targets=_targets(("panel.theme.fast:Fast", "_resources"))),
    Workaround(
        name="query_write_unsynced", package="panel", tested=PANEL, when="import",
        behaviour="Location.update_query reads the new query back into every object synced "
                  "with the URL; Panel has no public call that writes the query alone.",
        where="wgdash.dashboard._query_rounded (Location._syncing)", probe=probes.update_query_reads_back,
        apply=c.update_query_unsynced, fallback=c.update_query),
    Workaround(
        name="undebounced_widgets", package="panel", tested=PANEL, when="import",
        behaviour="Panel holds every browser-side widget change 50 ms for more events "
                  "(Syncable._debounce); no public parameter sets that wait.",
        where="wgdash.dashboard.Dashboard (widget._debounce = 0)", probe=probes.widget_changes_wait,
        apply=c.undebounced),
    Workaround(
        name="background_frames", package="panel", tested=PANEL, when="import",
        behaviour="A periodic callback made by pn.state.add_periodic_callback opens and closes a "
                  "busy event around every call (5-9 ms per live frame); the call has no "
                  "background argument.",
        where="wgdash.live.frame_callback (PeriodicCallback._background)", probe=probes.periodic_callback_busy,
        apply=c.background, fallback=lambda cb: cb),
    Workaround(
        name="guard_watches_first", package="param", tested=PARAM, when="import",
        behaviour="param.watch refuses negative precedences (kept for param's own watchers), so "
                  "a watcher cannot run before the app's watchers of precedence 0 that were set "
                  "earlier.",
        where="wgdash.capacity.guard_widgets (param's _watch, precedence -1)", probe=probes.negative_precedence_refused,
        apply=c.watch_first, fallback=c.watch,
        notes="Without it the guard runs after the app's own watchers of the widget."),
    # ---------------------------------------------------------------- installed by app/app.py
    Workaround(
        name="skip_document_validation", package="bokeh", tested=BOKEH,
        behaviour="Bokeh validates every new document of the server (Application.initialize_document): "
                  "0.5 s per page of the dashboard; the tests validate its document instead.",
        where="wgdash._compat.skip_session_validation (a public Bokeh setting)", probe=probes.documents_validated,
        install=c.skip_session_validation, undo=c.validate_documents,
        targets=_targets(("bokeh.settings:Settings", "perform_document_validation")),
        notes="Not installed while BOKEH_VALIDATE_DOC is set (Bokeh's own setting then rules)."),
    Workaround(
        name="memoize_stable_defaults", package="bokeh", tested=BOKEH,
        behaviour="Reading a never-set Bokeh property rebuilds and validates its default every time.",
        where="wgdash._compat.memoize_stable_defaults", probe=probes.defaults_rebuilt,
        upstream=("https://github.com/bokeh/bokeh/pull/13174",),
        install=c.memoize_stable_defaults, undo=c.forget_stable_defaults,
        targets=_targets(("bokeh.core.property.descriptors:PropertyDescriptor", "_get_default"),
                         ("bokeh.core.has_props:HasProps", "themed_values"))),
    Workaround(
        name="lazy_serializer_references", package="bokeh", tested=BOKEH,
        behaviour="Bokeh's Serializer builds a Ref of every synced model of the document for "
                  "every outgoing message.",
        where="wgdash._compat.lazy_serializer_references", probe=probes.serializer_table_eager,
        upstream=(UPSTREAM + "bokeh-reference-tables.md",),
        install=c.lazy_serializer_references, undo=c.eager_serializer_references,
        targets=_targets(("bokeh.core.serialization:Serializer", "__init__"))),
    Workaround(
        name="lazy_patch_references", package="bokeh", tested=BOKEH,
        behaviour="Document.apply_json_patch gives every incoming patch's deserializer a new "
                  "table of all the document's models.",
        where="wgdash._compat.lazy_patch_references", probe=probes.patch_table_eager,
        upstream=(UPSTREAM + "bokeh-reference-tables.md",),
        install=c.lazy_patch_references, undo=c.eager_patch_references,
        targets=_targets(("bokeh.core.serialization:Deserializer", "__init__"),
                         ("bokeh.document:Document", "apply_json_patch"))),
    Workaround(
        name="dispatch_orphaned_writes", package="panel", tested=PANEL,
        behaviour="A patch that Panel queues while its last writer task finishes stays queued "
                  "until the next one (the live panel's Pause answered 1 time in 10-40 late).",
        where="wgdash._compat.dispatch_orphaned_writes (panel.io.document._dispatch_msgs)",
        probe=probes.orphaned_write,
        upstream=(UPSTREAM + "panel-orphaned-writes.md",),
        install=c.dispatch_orphaned_writes, undo=c.undo_dispatch_orphaned_writes,
        targets=_targets(("panel.io.document", "_dispatch_msgs"))),
    Workaround(
        name="local_stylesheets", package="panel", tested=PANEL,
        behaviour="Panel points its stylesheets at the server only in its page handler; a "
                  "document built when a websocket connects (its page's one discarded as "
                  "unused) asks Panel's CDN for them.",
        where="wgdash._compat.local_stylesheets, called at the end of app/app.py",
        probe=probes.websocket_document_uses_cdn, slow_probe=True,
        upstream=("https://github.com/holoviz/panel/issues/7073",),
        apply=c.local_stylesheets,
        notes="panel#7073 reports Panel's CDN resources offline in general; this is one path to it."),
    Workaround(
        name="one_walk_for_roots", package="bokeh", tested=BOKEH,
        behaviour="Document.add_root walks the whole model graph after every root (the "
                  "template's ~18 roots: 2.3-2.8 s per page); DocumentModelManager.freeze, "
                  "which defers the walk, is not in Bokeh's documented API.",
        where="app/app.py (servable inside wgdash._compat.models_frozen)", probe=probes.roots_walk_each,
        upstream=("https://github.com/bokeh/bokeh/issues/11707", "https://github.com/bokeh/bokeh/issues/14962"),
        apply=c.models_frozen, fallback=lambda doc: contextlib.nullcontext()),
)
REGISTRY = {w.name: w for w in ENTRIES}

_ACTIVE: set = set()       # names installed through this registry
_REFUSED: dict = {}        # name -> why it was not installed (logged once per reason)
_LOGGED_ACTIVE = []        # the active line, once logged


def _log(line):
    print(f"wgdash: {line}", file=sys.stderr, flush=True)


def switched_off(environ=None):
    """(names switched off, patterns in the switch that name no workaround), from
    ``WETGRAN_WORKAROUNDS`` in ``environ`` (default ``os.environ``): the switch's one reader."""
    raw = (os.environ if environ is None else environ).get(ENV, "").strip()
    if raw.lower() in ("", "on", "all", "1"):
        return set(), []
    if raw.lower() in ("off", "none", "0"):
        return set(REGISTRY), []
    off, unknown = set(), []
    for pattern in filter(None, (p.strip() for p in raw.split(","))):
        hits = fnmatch.filter(REGISTRY, pattern)
        off.update(hits)
        if not hits:
            unknown.append(pattern)
    return off, unknown


def installed_version(package):
    """The installed version of ``package`` (a distribution name), or None."""
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def version_ok(entry, versions=None):
    """(whether the installed version of ``entry.package`` is in ``entry.tested``, that
    version); ``versions`` ({package: version}) stands in for the installed ones."""
    have = (versions or {}).get(entry.package) or installed_version(entry.package)
    try:
        return have is not None and Version(have) in SpecifierSet(entry.tested), have
    except InvalidVersion:
        return False, have


def _refuse(entry, why, log):
    if _REFUSED.get(entry.name) != why:
        _REFUSED[entry.name] = why
        (log or _log)(f"workaround {entry.name} not installed: {why} (app/wgdash/workarounds.py)")


def install(names=None, *, when=None, environ=None, versions=None, log=None):
    """Install the registered workarounds ``names`` (default: all) whose ``when`` is
    ``when`` (default: either), unless switched off, outside their tested versions or
    refused by their own install; idempotent.  Each refusal for a new reason is logged in
    one line (``log``: a callable taking the line; default stderr).  Returns the names now
    active."""
    off, unknown = switched_off(environ)
    if unknown and _REFUSED.get(ENV) != unknown:
        _REFUSED[ENV] = unknown
        (log or _log)(f"{ENV} names no workaround: {', '.join(unknown)}")
    for name in (REGISTRY if names is None else names):
        entry = REGISTRY[name]
        if name in _ACTIVE or name in off or (when is not None and entry.when != when):
            continue
        ok, have = version_ok(entry, versions)
        if not ok:
            _refuse(entry, f"{entry.package} {have} is outside its tested {entry.tested}", log)
        elif entry.install():
            _ACTIVE.add(name)
            _REFUSED.pop(name, None)
        else:
            _refuse(entry, f"its install declined ({entry.notes or 'the internal it replaces is missing'})", log)
    return active()


def undo(name):
    """Undo one workaround (a no-op where it is not active)."""
    if name in _ACTIVE:
        REGISTRY[name].undo()
        _ACTIVE.discard(name)


def undo_all():
    for name in reversed(list(REGISTRY)):
        undo(name)


def is_active(name):
    return name in _ACTIVE


def active():
    """The active workarounds' names, in the registry's order."""
    return [n for n in REGISTRY if n in _ACTIVE]


def apply(name, *args):
    """Run the apply entry ``name`` on ``args``: its ``apply`` while it is active, otherwise
    its public ``fallback``; returns what that returns."""
    entry = REGISTRY[name]
    return (entry.apply if name in _ACTIVE else entry.fallback)(*args)


def browser_parts():
    """The active browser entries' names (none is registered)."""
    return [n for n in active() if REGISTRY[n].side == "browser"]


def active_line():
    """One line: how many and which workarounds are active, and which are not (and why)."""
    on = active()
    off = [n for n in REGISTRY if n not in _ACTIVE]
    line = f"workarounds active ({len(on)} of {len(REGISTRY)}): {', '.join(on) or 'none'}"
    if off:
        line += f"; not active: {', '.join(off)}"
    return line


def log_active(log=None):
    """Log ``active_line()`` once per process (the served app's first page); returns the line."""
    if not _LOGGED_ACTIVE:
        _LOGGED_ACTIVE.append(active_line())
        (log or _log)(_LOGGED_ACTIVE[0])
    return _LOGGED_ACTIVE[0]


def snapshot(name):
    """What the owners of ``name``'s targets hold themselves under those attributes
    (``_compat.ABSENT`` where they inherit it): equal before an install and after its undo."""
    out = []
    for owner, attr in REGISTRY[name].targets():
        held = vars(owner).get(attr, c.ABSENT)
        out.append(getattr(held, "_user_value", held))   # a Bokeh setting: the value set on it
    return out


def still_needed(name):
    """Run ``name``'s probe with the workaround undone (put back afterwards):
    (True | False | None, reason)."""
    entry, was = REGISTRY[name], name in _ACTIVE
    if was:
        entry.undo()
    try:
        return entry.probe()
    finally:
        if was:
            entry.install()


def kind(entry):
    """``"patch"``, ``"apply"`` or ``"browser"`` (see the module's docstring)."""
    if entry.side == "browser":
        return "browser"
    return "apply" if entry.apply is not None else "patch"


__all__ = ["ENV", "ENTRIES", "REGISTRY", "Workaround", "active", "active_line", "apply", "browser_parts",
           "install", "installed_version", "is_active", "kind", "log_active", "snapshot", "still_needed",
           "switched_off", "undo", "undo_all", "version_ok"]
