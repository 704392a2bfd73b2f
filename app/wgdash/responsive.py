"""Any window size: the sidebar starts collapsed on a narrow window (the Fast template's own
``closeNav``, run once on Bokeh's ``document_ready``; its menu button opens it again), and
the helpers lay panels out as wrapping flex boxes whose items keep a readable minimum width."""
from __future__ import annotations

import panel as pn
from bokeh.models import CustomJS

#: below this window width [px] the sidebar starts collapsed
NARROW_PX = 800
#: smallest width [px] of one plot in a wrapping row (two side by side from ~2 x this)
ITEM_MIN_PX = 340

JS = f"""
if (window.innerWidth < {NARROW_PX} && typeof closeNav === "function") {{
  try {{ closeNav(); }} catch (e) {{}}
}}
"""


def install(doc):
    if doc is not None:
        doc.js_on_event("document_ready", CustomJS(code=JS))


def wrap(*items, basis=460, css_classes=None):
    """A wrapping row: each item grows from ``basis`` px and never shrinks below ITEM_MIN_PX."""
    for it in items:
        it.styles = {**(it.styles or {}), "flex": f"1 1 {basis}px", "min-width": f"min({ITEM_MIN_PX}px, 100%)"}
        it.sizing_mode = "stretch_width"
    return pn.FlexBox(*items, flex_wrap="wrap", sizing_mode="stretch_width", css_classes=css_classes or [])
