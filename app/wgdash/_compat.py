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
