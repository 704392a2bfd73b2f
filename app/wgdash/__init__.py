"""The wetgran Panel dashboard (``panel serve app/app.py``); see docs/app.md."""
from .app import create_app

__all__ = ["create_app"]
