"""Figures built ahead of the session that will use them.

Building the equation-of-state figures (``EOSPlots``) and the simulation layer on them
(``SimLayer``: about 100 glyph renderers) is most of a new session's Python time on the
server.  They are plain Bokeh models that belong to no document yet, so a background
thread builds the next sessions' sets after a session has drawn its first view, and a new
session takes a ready set instead of building one.  Every set is used by one session only
(nothing is shared between sessions); with the pool empty a session builds its own.

The pool is filled once when the server's first session starts (``warm_up``, on the event
loop: that one request waits about a second longer), and topped up by a background thread
only while the server is idle (no session started, loaded or updated, no live frame and no
measurement update for IDLE_S), so that the filler does not compete for the GIL with a
session's start, a slider's redraw or a playing simulation (a build already under way runs
to its end, 0.5-1 s).  A
burst of more than POOL_SIZE new sessions builds the rest inline, as without the pool.
``WGDASH_PREBUILD=0`` turns the pool off.
"""
from __future__ import annotations

import os
import threading
import time

from .plots import EOSPlots
from .simlayer import SimLayer

#: sets kept ready (each about 1.5 MB of Python objects)
POOL_SIZE = 3
#: seconds without session activity before the filler builds the next set
IDLE_S = 3.0
ENABLED = os.environ.get("WGDASH_PREBUILD", "1") != "0"

_pool: list = []
_lock = threading.Lock()
_filling = threading.Event()
_thread = [None]
_last_activity = [0.0]
_warmed = [False]
#: sets taken from the pool and built on demand (for the tests and the log)
stats = {"taken": 0, "built_inline": 0, "built_ahead": 0}


def build():
    """A fresh (EOSPlots, SimLayer) pair."""
    plots = EOSPlots()
    return plots, SimLayer(plots)


def touch():
    """A session did something (started, loaded, updated, drew a live frame, got a
    measurement update): the filler waits."""
    _last_activity[0] = time.monotonic()


def take():
    """A ready (EOSPlots, SimLayer) pair from the pool, else a new one built now."""
    touch()
    if ENABLED:
        with _lock:
            item = _pool.pop() if _pool else None
        if item is not None:
            stats["taken"] += 1
            return item
    stats["built_inline"] += 1
    return build()


def _fill():
    try:
        while True:
            with _lock:
                if len(_pool) >= POOL_SIZE:
                    return
            while time.monotonic() - _last_activity[0] < IDLE_S:
                time.sleep(0.1)
            item = build()
            with _lock:
                _pool.append(item)
            stats["built_ahead"] += 1
    finally:
        _filling.clear()


def warm_up():
    """Fill the pool now, once per server process (the first session's request)."""
    if not ENABLED or _warmed[0]:
        return
    _warmed[0] = True
    while ready() < POOL_SIZE:
        item = build()
        with _lock:
            _pool.append(item)
        stats["built_ahead"] += 1


def refill():
    """Top the pool up in a background thread (returns at once; one filler at a time)."""
    if not ENABLED or _filling.is_set():
        return
    _filling.set()
    _thread[0] = threading.Thread(target=_fill, name="wgdash-prebuild", daemon=True)
    _thread[0].start()


def join(timeout=None):
    """Wait for the filler thread to end (tests); True if none is running."""
    t = _thread[0]
    if t is not None:
        t.join(timeout)
    return t is None or not t.is_alive()


def ready():
    """Number of sets in the pool."""
    with _lock:
        return len(_pool)
