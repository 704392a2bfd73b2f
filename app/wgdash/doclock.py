"""Handlers that change Bokeh models directly, run where Bokeh holds the document lock.

A browser change of a Panel widget reaches its watchers in a callback that Panel schedules on
the session's event loop.  Normally Bokeh runs it holding the document lock.  When an event of
another model (a button click, or a message of the live disc canvas, which acknowledges every
frame) arrives while such a change is still waiting, Panel processes the waiting change inside
the event's own callback, which runs *without* the lock (``panel.reactive._event_coroutine``,
scheduled through ``pn.state.execute``).  Changes of Panel objects are safe there (Panel
dispatches them itself), but a change of a Bokeh model -- a figure's ``visible``, a source's
data -- raises Bokeh's "_pending_writes should be non-None when we have a document lock" and the
handler stops half-way (measured: the close-up chosen while the disc canvas was acknowledging
frames never got its data).  docs/upstream/panel-unlocked-change-flush.md is the upstream report.

:func:`under_lock` is the public remedy Bokeh documents for unlocked callbacks: the handler's
body goes into a next-tick callback of the session's document (``Document.add_next_tick_callback``),
which Bokeh runs holding the lock.  Outside a server session (tests, notebooks) it runs at once.
"""
from __future__ import annotations

import functools

import panel as pn


def under_lock(fn):
    """Wrap ``fn`` (a watcher or click handler) so that, in a server session, it runs in a
    next-tick callback of the session's document; elsewhere at once."""
    @functools.wraps(fn)
    def run(*args, **kwargs):
        doc = pn.state.curdoc
        if doc is None or getattr(doc, "session_context", None) is None:
            return fn(*args, **kwargs)
        doc.add_next_tick_callback(lambda: fn(*args, **kwargs))
        return None
    return run
