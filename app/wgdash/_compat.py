"""Small Panel-version shims."""
import panel as pn

#: Panel >= 1.8 calls a widget's caption ``label`` (``name`` is deprecated there).
LABEL = "label" if "label" in pn.widgets.FloatSlider.param else "name"


def label(text):
    return {LABEL: text}
