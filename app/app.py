"""wetgran dashboard: ``panel serve app/app.py`` (see docs/app.md).

Each browser session runs this script and gets its own widgets, figures, simulation and
periodic callback; the only things shared are the read-only theory cache and the
session and simulation counters of ``wgdash.capacity`` (beyond their caps a new session
gets a "busy, try again" page).
"""
import functools
import os
import sys

_here = os.path.dirname(os.path.abspath(__file__))
if _here not in sys.path:
    sys.path.insert(0, _here)
try:
    import wetgran  # noqa: F401
except ImportError:  # running from a checkout without `pip install -e .`
    sys.path.insert(0, os.path.dirname(_here))

import panel as pn  # noqa: E402

from wgdash import capacity, create_app  # noqa: E402
from wgdash import prebuild, theory, workarounds  # noqa: E402

pn.extension("katex", notifications=False)   # the About tab typesets its math with KaTeX (Panel's static files)
# every workaround of a framework internal, in their tested versions and unless switched off
# (WETGRAN_WORKAROUNDS; wgdash/workarounds.py); idempotent, so each session's run is cheap
workarounds.install()
workarounds.log_active()          # once per server process: which are active
capacity.quiet_refusals()         # one log line per kind of refused message (wgdash/capacity.py)
theory.warm_up()
prebuild.warm_up()  # figures for the next sessions, built ahead (once; then refilled when idle: wgdash/prebuild.py)
_slot = capacity.admit_session()
if _slot is None:   # the server is at its session cap: a light page, no figures, no simulation
    # a plain Bokeh Div, not a Panel pane: the first Panel pane of a kind in a server process gets
    # its design stylesheets (loading.css, theme/default.css, native.css) with Panel's CDN URLs, so
    # an offline busy page asked the CDN (tests/test_ui_serve.py); a Div needs no stylesheet
    from bokeh.models import Div

    pn.state.curdoc.add_root(Div(text=capacity.busy_page_html(), sizing_mode="stretch_width",
                                 css_classes=["wg-busy-page"]))
    pn.state.curdoc.title = "wetgran dashboard (busy)"
else:
    try:
        _app = create_app()
    except Exception:
        capacity.SESSIONS.release(_slot)
        raise
    # Adding the template's ~18 roots one by one makes Bokeh walk the session's whole model graph
    # after each (about 2 s per session); inside one freeze the walk happens once, on exit.
    _doc = pn.state.curdoc
    with workarounds.apply("one_walk_for_roots", _doc):
        _app.servable(title="wetgran dashboard")
    # every widget value a websocket message brings is checked on the server against the
    # widget's own bounds and options (wgdash/capacity.py); the live panel's widgets exist
    # once its onload callback (registered by create_app, so run before this one) built it
    # (a partial: Bokeh clears this script's globals after it ran)
    capacity.guard_widgets(_app.sidebar, _app.main)
    pn.state.onload(functools.partial(capacity.guard_widgets, _app.sidebar, _app.main))
    # the server's own stylesheet URLs also for a session built when its websocket connected
    # (its page's session already discarded as unused), which no page handler rewrites
    # (workarounds: local_stylesheets)
    try:
        workarounds.apply("local_stylesheets", _doc)
    except Exception as exc:   # pragma: no cover - Panel internals changed: a page may ask its CDN
        print(f"wgdash: could not point the stylesheets at this server: {exc!r}", file=sys.stderr, flush=True)
