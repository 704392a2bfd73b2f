"""The wetgran Panel dashboard (``panel serve app/app.py``); see docs/app.md."""
from . import workarounds
from .app import create_app

# the workarounds the dashboard's modules use wherever they run (app/app.py installs the rest)
workarounds.install(when="import")

__all__ = ["create_app"]
