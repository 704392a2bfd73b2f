"""Small shims for Panel, Bokeh and param: version differences, and work they repeat per
session or per message.  Each is installed, undone and checked through the registry in
``wgdash.workarounds`` (docs/app.md, "Workarounds"); the functions here are its parts."""
import contextlib
import threading

import panel as pn

#: Panel >= 1.8 calls a widget's caption ``label`` (``name`` is deprecated there).
LABEL = "label" if "label" in pn.widgets.FloatSlider.param else "name"


def label(text):
    return {LABEL: text}


#: marks an attribute that its owner did not hold itself (it was inherited, or absent)
ABSENT = object()


def _replace(store, *changes):
    """Set each ``(owner, name, value)`` (owner: a class or module), keeping what the owner
    itself held under ``name`` (``ABSENT`` for an inherited attribute) in ``store`` (a list),
    so that ``_restore(store)`` puts back exactly that; the shims below install and undo
    through these."""
    for owner, name, value in changes:
        store.append((owner, name, vars(owner).get(name, ABSENT)))
        setattr(owner, name, value)


def _restore(store):
    """Put back, last first, what ``_replace`` replaced into ``store`` (deleting what the
    owner had inherited)."""
    while store:
        owner, name, value = store.pop()
        if value is ABSENT:
            delattr(owner, name)
        else:
            setattr(owner, name, value)


class TextHTML(pn.pane.HTML):
    """An HTML pane whose updates send only the new text, while ``text_only_html`` is
    installed (otherwise it is Panel's HTML pane).

    Panel's HTML pane (1.9) inside a template sends its ``stylesheets`` and ``tags`` again
    with the first update of its ``object`` (the design's ``theme/default.css`` added, the
    template's area tag dropped: docs/upstream/panel-html-pane-stylesheets.md);
    the browser then re-lays-out the whole page (Bokeh's ``invalidate_layout`` runs up to the
    root), 25-45 ms per update with the dashboard's eight figures.  A text change alone only
    replaces the pane's innerHTML.  Use it for panes whose text changes often and whose size
    is fixed (``height`` set), so the new text cannot need a new layout."""


def _text_only_update(self, ref, model):
    """``TextHTML._update`` while installed: only the model's ``text`` is set."""
    model.update(text=self._get_properties(model.document)["text"])


_TEXT_HTML = []


def text_only_html():
    """Make ``TextHTML`` send only its text on an update (idempotent; undone by
    ``html_updates``).  Returns True."""
    if not _TEXT_HTML:
        _replace(_TEXT_HTML, (TextHTML, "_update", _text_only_update))
    return True


def html_updates():
    """Undo ``text_only_html``: ``TextHTML`` updates as Panel's HTML pane does."""
    _restore(_TEXT_HTML)


_FONT = []


def template_without_web_font():
    """Drop the Google-fonts stylesheet that Panel's Fast design links (``Fast._resources``
    ``"font"``) for this process: the dashboard must work offline, without console errors.
    Idempotent; undone by ``template_with_web_font``.  Returns True, or False where the
    design links no such font."""
    from panel.theme.fast import Fast

    if _FONT:
        return True
    resources = getattr(Fast, "_resources", None)
    if not isinstance(resources, dict) or "font" not in resources:
        return False
    _replace(_FONT, (Fast, "_resources", {k: v for k, v in resources.items() if k != "font"}))
    return True


def template_with_web_font():
    """Undo ``template_without_web_font``."""
    _restore(_FONT)


def update_query_unsynced(loc, new):
    """``loc.update_query(**new)`` (``loc``: Panel's ``Location``) with Panel's
    ``Location._syncing`` set, so that this write of the query is not read back into the
    objects synced with the URL (``Location.sync``)."""
    loc._syncing = True
    try:
        loc.update_query(**new)
    finally:
        loc._syncing = False


def update_query(loc, new):
    """``loc.update_query(**new)``: Panel's public call (the fallback of the one above)."""
    loc.update_query(**new)


def undebounced(widget):
    """Send a widget's browser-side changes to its watchers at once: Panel's ``_debounce``
    (50 ms by default: the wait for more events of one change) set to 0 ms."""
    widget._debounce = 0


def background(callback):
    """Mark a Panel ``PeriodicCallback`` as a background one (``_background``): Panel opens
    no busy event around its calls.  Returns the callback."""
    callback._background = True
    return callback


def watch_first(obj, fn, names):
    """``obj.param.watch(fn, names)`` at precedence -1, before every watcher of precedence
    >= 0 (all that ``param.watch`` accepts), through param's ``_watch``.  Returns the watcher."""
    return obj.param._watch(fn, names, precedence=-1)


def watch(obj, fn, names):
    """``obj.param.watch(fn, names, precedence=0)``: param's public call (the fallback of
    ``watch_first``: ``fn`` then runs after the watchers of precedence 0 set before it)."""
    return obj.param.watch(fn, names, precedence=0)


def models_frozen(doc):
    """``doc.models.freeze()`` (Bokeh's ``DocumentModelManager``, not in its documented API):
    inside it, adding roots walks the model graph once, on exit; a ``nullcontext`` where the
    document has no such manager."""
    freeze = getattr(getattr(doc, "models", None), "freeze", None)
    return freeze() if freeze is not None else contextlib.nullcontext()


def local_stylesheets(doc):
    """Point the session's Panel stylesheets at this server, as Panel's page handler does.

    Panel (1.9) builds its components' stylesheets with its CDN's URLs and rewrites them to
    the server's own (``static/extensions/panel/...``) only when it renders the session's
    HTML page (``server_html_page_for_session``).  A session that Bokeh creates when the
    browser's websocket connects, because the page's own session had already been
    discarded as unused (``--unused-session-lifetime``: a browser that took longer than
    that to load the page's JavaScript), never gets that page: all its stylesheets then
    ask the CDN, and offline the page is drawn without Panel's styles.  Calling this at the
    end of the app script does that rewrite for a session built for a websocket (its
    request is the websocket's, ``.../ws``) and returns the dist URL; a session built for its
    page request is left to the page handler (None), as the walk over the document's ~1,200
    models costs 0.2-0.4 s on a 2-core machine, on the path to the first render.
    With ``--resources cdn`` (Panel's dist path is the CDN) it leaves the URLs alone."""
    from panel.io.resources import get_dist_path, patch_model_css

    request = getattr(getattr(doc, "session_context", None), "request", None)
    if not str(getattr(request, "path", "")).endswith("/ws"):
        return None
    dist_url = doc._template_variables.setdefault("dist_url", get_dist_path())
    for root in doc.roots:
        patch_model_css(root, dist_url=dist_url)
    return dist_url


def skip_session_validation(environ=None):
    """Turn off Bokeh's integrity check of every new session's document, unless
    ``BOKEH_VALIDATE_DOC`` is set (then Bokeh's own setting rules).

    Bokeh (3.9) validates each session's document after the app script has run
    (``Application.initialize_document``): a walk over its ~1,000 models and every check,
    0.5 s per session on the 2-core machine (docs/performance-app.md), on the
    path to the first render, whose findings the served app never shows.  The app's
    document is validated by the tests instead (``tests/test_ui_logic.py``).  Returns
    whether validation is now off."""
    import os

    from bokeh.settings import settings

    if "BOKEH_VALIDATE_DOC" in (os.environ if environ is None else environ):
        return False
    settings.perform_document_validation.set_value(False)
    return True


def validate_documents():
    """Undo ``skip_session_validation``: Bokeh's setting is left to its own configuration."""
    from bokeh.settings import settings

    settings.perform_document_validation.unset_value()


_STABLE_DEFAULTS = {}     # (descriptor id, class) -> the class's default, for defaults that never change
_UNSTABLE = set()         # (descriptor id, class) whose default is built per instance (lists, models, ...)
_ORIGINAL = []            # what memoize_stable_defaults replaced (see _replace)


def _themed_values(self):
    """``HasProps.themed_values`` without the failed attribute lookup: Bokeh asks
    ``getattr(self, "__themed_values__", None)``, and for the (usual) unthemed model that
    goes through ``HasProps.__getattr__`` and an AttributeError, ~40,000 times per session.
    The attribute only ever lives in the instance's ``__dict__`` (``HasProps.apply_theme``)."""
    return self.__dict__.get("__themed_values__")


def memoize_stable_defaults():
    """Compute each Bokeh property's stable default once per class, not on every read.

    Reading a property that was never set makes Bokeh (3.9) rebuild its default each time:
    ``PropertyDescriptor._get_default`` -> ``themed_default`` -> ``prepare_value``, with the
    value's validation, and first ``has_unstable_default`` (upstream report: bokeh/bokeh#13174,
    whose fix cached only the unstable ones).  The walks over the model graph (``Model.references``: Panel's
    ``server_doc`` adds ~18 roots, removes and re-adds them, selects in each figure; then
    ``Document.to_json``) read every reference-holding property of every model, ~1,000
    models per dashboard session, so much of a session's server time went there
    (docs/performance-app.md).

    A default is *stable* when it is no callable or model factory (Bokeh's own test,
    ``has_unstable_default``); such a default depends on the class alone (its
    ``__overridden_defaults__``), unless the instance is themed for that property, which is
    left to Bokeh.  Unstable defaults are left to Bokeh too (it keeps them per instance, and
    serialises them).  The value returned is the one Bokeh would have built, so documents
    and their JSON are unchanged (``tests/test_ui_logic.py`` compares them).  Also replaces
    ``HasProps.themed_values`` by an equivalent without a failed attribute lookup.
    Idempotent; undone by ``forget_stable_defaults``.  Returns True."""
    from bokeh.core.has_props import HasProps
    from bokeh.core.property.descriptors import PropertyDescriptor

    if _ORIGINAL:
        return True
    original = PropertyDescriptor._get_default

    def _get_default(self, obj):
        themed = obj.__dict__.get("__themed_values__")
        if themed is not None and self.name in themed:
            return original(self, obj)
        key = (id(self), obj.__class__)
        try:
            return _STABLE_DEFAULTS[key]
        except KeyError:
            pass
        if key in _UNSTABLE:
            return original(self, obj)
        if self.has_unstable_default(obj):
            _UNSTABLE.add(key)
            return original(self, obj)
        value = original(self, obj)
        _STABLE_DEFAULTS[key] = value
        return value

    _replace(_ORIGINAL, (PropertyDescriptor, "_get_default", _get_default), (HasProps, "themed_values", _themed_values))
    return True


def forget_stable_defaults():
    """Undo ``memoize_stable_defaults`` (the tests compare documents with and without it)."""
    _restore(_ORIGINAL)
    _STABLE_DEFAULTS.clear()
    _UNSTABLE.clear()


class _Overlay(dict):
    """A table that answers from its own entries first, then through ``get`` from a backing
    table (``_models``) that it never copies."""

    __slots__ = ("_models",)

    def __contains__(self, key):
        return dict.__contains__(self, key) or key in self._models

    def __getitem__(self, key):
        value = self.get(key, _MISSING)
        if value is _MISSING:
            raise KeyError(key)
        return value


class _LazyRefs(_Overlay):
    """A ``Serializer``'s table of the references the browser already has, filled on demand.

    Bokeh (3.9) builds ``{id(model): model.ref}`` for every synced model of the document
    for every PATCH-DOC message (``Serializer.__init__``): ~1,200 ``Ref`` dicts per
    message for the dashboard, 5-6 ms of the server's CPU per live frame on the 2-core
    machine, though a frame's message refers to a handful of them.  This table keeps the
    models by ``id`` and makes a model's ``ref`` only when the serializer asks for it; what
    it answers is what Bokeh's dict would have held."""

    __slots__ = ()

    def __init__(self, models):
        super().__init__()
        self._models = {id(m): m for m in models}

    def get(self, key, default=None):
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        model = self._models.get(key)
        if model is None:
            return default
        ref = model.ref
        dict.__setitem__(self, key, ref)
        return ref


_MISSING = object()
_SERIALIZER_INIT = []


def lazy_serializer_references():
    """Install ``_LazyRefs`` as the reference table of Bokeh's ``Serializer`` (idempotent;
    undone by ``eager_serializer_references``).  Messages and their JSON are unchanged
    (``tests/test_ui_logic.py``).  Returns True."""
    from bokeh.core.serialization import Serializer

    if _SERIALIZER_INIT:
        return True
    original = Serializer.__init__

    def __init__(self, *, references=set(), deferred=True, check_circular=False):
        original(self, references=(), deferred=deferred, check_circular=check_circular)
        self._references = _LazyRefs(references)

    _replace(_SERIALIZER_INIT, (Serializer, "__init__", __init__))
    return True


def eager_serializer_references():
    """Undo ``lazy_serializer_references``."""
    _restore(_SERIALIZER_INIT)


class _DocRefs(_Overlay):
    """A ``Deserializer``'s table of known models for an incoming patch, read from the
    document's own table instead of copied from it.

    Bokeh (3.9) gives the deserializer of every patch the browser sends
    (``Document.apply_json_patch``) a new ``{model.id: model}`` of every model of the
    document; for the dashboard that is one dict of all its models per incoming message.
    The live panel's browser sends one per frame (its acknowledgement), a slider step about
    nine.  This table answers from the document's ``{id: model}`` (``models._models``), and
    keeps the models the patch itself brings (``Deserializer._decode_object_ref``) apart."""

    __slots__ = ()

    def __init__(self, models):
        super().__init__()
        self._models = models

    def get(self, key, default=None):
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        return self._models.get(key, default)


_PATCHING = threading.local()
_DESERIALIZER = []


def lazy_patch_references():
    """Give the deserializer of each incoming patch a ``_DocRefs`` table (idempotent; undone
    by ``eager_patch_references``).  Only the one ``Document.apply_json_patch`` makes for
    the document's whole model list; any other deserializer is Bokeh's.  The patch applied
    is the same (``tests/test_ui_patches.py``).  Returns True, or False where Bokeh has no
    such table."""
    from bokeh.core.serialization import Deserializer
    from bokeh.document import Document

    if _DESERIALIZER:
        return True
    models = getattr(getattr(Document(), "models", None), "_models", None)
    if not isinstance(models, dict):   # pragma: no cover - another Bokeh
        return False
    init, apply = Deserializer.__init__, Document.apply_json_patch

    def apply_json_patch(self, patch_json, *, setter=None):
        outer = getattr(_PATCHING, "doc", None)
        _PATCHING.doc = self
        try:
            return apply(self, patch_json, setter=setter)
        finally:
            _PATCHING.doc = outer

    def __init__(self, references=None, *, setter=None):
        doc = getattr(_PATCHING, "doc", None)
        if doc is not None and isinstance(references, list) and len(references) == len(doc.models):
            _PATCHING.doc = None                   # the patch's own deserializer only
            init(self, (), setter=setter)
            self._references = _DocRefs(doc.models._models)
        else:
            init(self, references, setter=setter)

    _replace(_DESERIALIZER, (Deserializer, "__init__", __init__), (Document, "apply_json_patch", apply_json_patch))
    return True


def eager_patch_references():
    """Undo ``lazy_patch_references``."""
    _restore(_DESERIALIZER)


_DISPATCH = []


def dispatch_orphaned_writes():
    """Send patches that Panel (1.9) queued while its last writer task was finishing.

    Panel queues a session's outgoing patches (``panel.io.document.schedule_write_events``,
    used while earlier patches of the session are still being written) in ``_WRITE_MSGS``,
    marks the document write-blocked (``_WRITE_BLOCK``) and starts a writer task
    (``_dispatch_msgs``).  A writer that awaits its own writes lifts the block when it
    resumes, without looking whether more patches were queued meanwhile; the writer started
    for those then sees no block and returns.  The patches stay queued until the session's
    next patch, which may never come: the live panel's Pause, sent as the simulation's last
    frames were written, reached the server and stopped the simulation, but the button kept
    saying "Pause" and the status "running" until the user clicked again (1 pause in 10-40
    in the browser tests, where it made the pause tests fail now and then).  Wrapped here: when a writer
    ends and patches are queued without a block, it blocks and starts another writer.
    Idempotent; returns True, or False where Panel has no such writer."""
    try:
        from panel.io import document as pdoc
        pdoc._WRITE_BLOCK, pdoc._WRITE_MSGS, pdoc._dispatch_write_task  # noqa: B018
        original = pdoc._dispatch_msgs
    except (ImportError, AttributeError):   # pragma: no cover - another Panel
        return False
    if _DISPATCH:
        return True

    async def _dispatch_msgs(doc):
        await original(doc)
        if doc in pdoc._WRITE_MSGS and doc not in pdoc._WRITE_BLOCK:   # queued, and no writer left for them
            pdoc._WRITE_BLOCK[doc] = True
            pdoc._dispatch_write_task(doc, pdoc._dispatch_msgs, doc)

    _replace(_DISPATCH, (pdoc, "_dispatch_msgs", _dispatch_msgs))
    return True


def undo_dispatch_orphaned_writes():
    """Undo ``dispatch_orphaned_writes`` (for the tests)."""
    _restore(_DISPATCH)
