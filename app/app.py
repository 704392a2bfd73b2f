"""wetgran dashboard: ``panel serve app/app.py`` (see docs/app.md).

Each browser session runs this script and gets its own widgets, figures, simulation and
periodic callback; the only thing shared is the read-only theory cache.
"""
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

from wgdash import create_app  # noqa: E402
from wgdash import theory  # noqa: E402

pn.extension(notifications=False)
theory.warm_up()
create_app().servable(title="wetgran dashboard")
