"""Small Panel-version shims."""
import panel as pn

#: Panel >= 1.8 calls a widget's caption ``label`` (``name`` is deprecated there).
LABEL = "label" if "label" in pn.widgets.FloatSlider.param else "name"


def label(text):
    return {LABEL: text}


class TextHTML(pn.pane.HTML):
    """An HTML pane whose updates send only the new text.

    Panel's HTML pane (1.9) sends its ``stylesheets`` again with every new ``object``; the
    browser then re-lays-out the whole page (Bokeh's ``invalidate_layout`` runs up to the
    root), 25-45 ms per update with the dashboard's eight figures.  A text change alone only
    replaces the pane's innerHTML.  Use it for panes whose text changes often and whose size
    is fixed (``height`` set), so the new text cannot need a new layout."""

    def _update(self, ref, model):
        model.update(text=self._get_properties(model.document)["text"])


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
    0.5 s per session on the 2-core machine (docs/performance-app.md, session 9), on the
    path to the first render, whose findings the served app never shows.  The app's
    document is validated by the tests instead (``tests/test_ui_logic.py``).  Returns
    whether validation is now off."""
    import os

    from bokeh.settings import settings

    if "BOKEH_VALIDATE_DOC" in (os.environ if environ is None else environ):
        return False
    settings.perform_document_validation.set_value(False)
    return True
