"""What one server process and one session may ask for (docs/app.md, "Serving safely").

Two counters are shared by every session of one ``panel serve`` process (module state,
guarded by a lock): open sessions and running simulations (a playing live panel or a
"measure this state" run).  Beyond a cap a new session gets the busy page, a play press
or a measurement a "busy, try again" note.  The bounds on one session's requests (N,
time budget, measurements kept) are here too, so the widgets and the tests read them
from one place.  Each cap can be set with an environment variable when serving.

A forged websocket message (one no browser page of the app sends) is refused here too:
``guard_widgets`` sets a widget value outside the widget's own bounds or options back to
its last good value, the server's ``--websocket-max-message-size`` (the Makefile's MAX_MESSAGE_BYTES) caps the size of an incoming message,
``SIMULATIONS`` limits how often one session may start a simulation, and ``refuse`` logs
the first refusal of each kind (one stderr line) and counts the rest.
"""
from __future__ import annotations

import collections
import logging
import math
import numbers
import os
import sys
import threading
import time
import weakref

from . import workarounds


def _env_int(name, default, lo=1, hi=10_000):
    try:
        v = int(os.environ.get(name, default))
    except ValueError:
        v = default
    return min(max(v, lo), hi)


DEFAULT_MAX_SESSIONS = 40
DEFAULT_MAX_SIMULATIONS = 8
#: open sessions per server process (WGDASH_MAX_SESSIONS)
MAX_SESSIONS = _env_int("WGDASH_MAX_SESSIONS", DEFAULT_MAX_SESSIONS)
#: running simulations per server process, live and measurements together (WGDASH_MAX_SIMULATIONS)
MAX_SIMULATIONS = _env_int("WGDASH_MAX_SIMULATIONS", DEFAULT_MAX_SIMULATIONS)

#: discs one session may simulate (live panel and measurement)
N_RANGE = (100, 2000)
N_STEP = 100
#: wall-clock budget of one measurement [s]
BUDGET_RANGE = (10, 120)
#: measurements kept per session (the oldest is dropped beyond)
MAX_MEASUREMENTS = 50
#: new simulations (a play that builds one, or "measure this state") per session within
#: START_WINDOW_S seconds; resuming a paused simulation does not count
MAX_STARTS = 6
START_WINDOW_S = 30.0
#: the largest incoming websocket message [bytes] that ``make serve`` lets through (its
#: MAX_MESSAGE_BYTES, passed as --websocket-max-message-size); the browser's largest is a
#: slider change or a frame acknowledgement, well under 1 kB
MAX_MESSAGE_BYTES = 1 << 20

#: refusals of forged requests by kind, in this server process (``refuse``)
REFUSED = collections.Counter()
_refused_lock = threading.Lock()


def refuse(kind, detail=""):
    """Count one refused request of ``kind``; the first of each kind in this server process is
    logged as one stderr line, the rest only counted (a flood of forged messages is not a flood
    of log lines)."""
    with _refused_lock:
        first = REFUSED[kind] == 0
        REFUSED[kind] += 1
    if first:
        detail = " ".join(str(detail).split())
        detail = detail if len(detail) <= 200 else detail[:200] + " ..."
        print(f"wgdash: refused {kind}: {detail} (further refusals of this kind are counted, not logged)",
              file=sys.stderr, flush=True)


def _session_doc():
    """The served session whose callback is running (Panel sets ``curdoc``), or None."""
    try:
        import panel as pn

        doc = pn.state.curdoc
    except Exception:  # pragma: no cover - no Panel
        return None
    return doc if doc is not None and getattr(doc, "session_context", None) else None


class Slots:
    """A counting cap: ``acquire()`` gives a token (or None when full), ``release(token)``
    gives it back; releasing a token twice, or None, does nothing.  With ``starts`` =
    (n, seconds) one served session gets at most n counted tokens (new simulations) within
    any ``seconds``; its further requests are refused (``rate_limited()`` then says so)."""

    def __init__(self, name, cap, starts=None):
        self.name, self.cap = name, int(cap)
        self._held = set()
        self._lock = threading.Lock()
        self._next = 0
        self.refused = 0
        self.starts = starts
        self._times = weakref.WeakKeyDictionary()    # session document -> its recent start times
        self._limited = weakref.WeakKeyDictionary()  # session document -> last request refused by the rate

    def rate_limited(self):
        """Whether the running session's last request was refused by the rate limit."""
        doc = _session_doc()
        return bool(doc is not None and self._limited.get(doc))

    def acquire(self, counts=True):
        """A token, or None.  ``counts``: the request starts a new simulation and so counts
        against the session's start rate (resuming a paused one does not)."""
        doc = _session_doc() if (self.starts and counts) else None
        with self._lock:
            if doc is not None:
                n, window = self.starts
                now = time.monotonic()
                times = [t for t in self._times.get(doc, ()) if now - t < window]
                self._times[doc] = times
                self._limited[doc] = len(times) >= n
                if self._limited[doc]:
                    self.refused += 1
                    limited = True
            if doc is None or not self._limited[doc]:
                if len(self._held) >= self.cap:
                    self.refused += 1
                    return None
                self._next += 1
                self._held.add(self._next)
                if doc is not None:
                    times.append(now)
                return self._next
        refuse(f"{self.name} start rate (more than {n} in {window:g} s from one session)",
               f"session {getattr(doc.session_context, 'id', '?')}")
        return None

    def release(self, token):
        with self._lock:
            self._held.discard(token)

    @property
    def in_use(self):
        with self._lock:
            return len(self._held)


SESSIONS = Slots("sessions", MAX_SESSIONS)
SIMULATIONS = Slots("simulations", MAX_SIMULATIONS, starts=(MAX_STARTS, START_WINDOW_S))


def admit_session():
    """A session slot for the session being built (released when the server destroys the
    session), or None at the cap.  (The callback lives here, not in the served script:
    Bokeh clears the script's module globals after it ran.)"""
    token = SESSIONS.acquire()
    if token is not None:
        import panel as pn

        pn.state.on_session_destroyed(lambda ctx: SESSIONS.release(token))
    return token


def busy_simulation_text():
    if SIMULATIONS.rate_limited():
        return (f"Too many starts: a session may start {MAX_STARTS} simulations in {START_WINDOW_S:g} s. "
                "Try again in a moment.")
    return (f"Busy: all {SIMULATIONS.cap} simulation slots of this server are in use. "
            "Try again in a moment.")


BUSY_PAGE = """
<div class="wg-busy" style="font-family:Helvetica,Arial,sans-serif;max-width:36em;margin:3em auto;padding:1em">
<h2>The wetgran dashboard is busy</h2>
<p>This server already serves {n} sessions, its limit. Please try again in a minute
(<a href="">reload this page</a>).</p>
<p style="color:#555;font-size:0.9em">Each session runs its own plots and simulation; the limit keeps
the server responsive for the sessions it has.</p>
</div>
"""


def busy_page_html():
    return BUSY_PAGE.format(n=SESSIONS.cap)


# ---------------------------------------------------------------- forged messages
def _label(w):
    return getattr(w, "label", None) or getattr(w, "name", "") or type(w).__name__


def _tolerance(w):
    """How far outside [start, end] a value may come from a browser (its float sums of steps):
    the app's own clamps take such a value; further out it is forged."""
    step = getattr(w, "step", None)
    try:
        return 0.5 * abs(float(step)) if step else 1e-9
    except (TypeError, ValueError):
        return 1e-9


def _why_invalid(w, name, v):
    """Why ``v`` cannot be widget ``w``'s ``name`` (a refusal kind), or None when it can."""
    if "options" in w.param and "start" not in w.param:
        opts = w.options
        values = list(opts.values()) if isinstance(opts, dict) else list(opts)
        try:
            return None if v in values else "widget value outside its options"
        except Exception:  # noqa: BLE001 - a value that cannot even be compared
            return "widget value outside its options"
    if v is None and name != "value":
        return None
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return "widget value of the wrong type"
    f = float(v)
    if not math.isfinite(f):
        return "widget value that is not a finite number"
    tol = _tolerance(w)
    lo, hi = getattr(w, "start", None), getattr(w, "end", None)
    if (lo is not None and f < lo - tol) or (hi is not None and f > hi + tol):
        return "widget value outside its bounds"
    import param

    if isinstance(w.param["value"], param.Integer) and f != int(f):
        return "widget value of the wrong type"
    return None


def _widgets(obj, seen):
    if id(obj) in seen:
        return
    seen.add(id(obj))
    import panel as pn

    if isinstance(obj, pn.widgets.Widget):
        yield obj
    for child in list(getattr(obj, "objects", None) or ()):
        yield from _widgets(child, seen)


def guard_widgets(*objs):
    """Check on the server every value a widget inside ``objs`` (widgets, layouts, a
    template's ``sidebar``/``main``) receives: a number outside the widget's own
    [start, end], not finite or of the wrong type, or a choice not among its options, is set
    back to the widget's last good value before any other watcher of the app reads it, and
    refused (``refuse``).  The bounds only bind the browser's slider handle; a hand-made
    websocket message can carry any value.  Idempotent per widget; returns the number of
    widgets newly guarded."""
    import param

    seen, n = set(), 0
    for obj in objs:
        for w in _widgets(obj, seen):
            if getattr(w, "_wg_guarded", False):
                continue
            bounded = "start" in w.param and "end" in w.param and "value" in w.param
            chosen = "options" in w.param and "value" in w.param and not bounded
            if bounded and isinstance(getattr(w, "value", None), (tuple, list)):
                continue                      # a range slider: not in this app
            if not (bounded or chosen):
                continue                      # buttons, toggles, checkboxes: param checks their type
            names = [k for k in ("value", "value_throttled") if k in w.param]
            good = {k: getattr(w, k) for k in names}

            def check(*events, w=w, good=good):
                for ev in events:
                    why = _why_invalid(w, ev.name, ev.new)
                    if why is None:
                        good[ev.name] = ev.new
                        continue
                    refuse(why, f"{type(w).__name__} {_label(w)!r}.{ev.name} = {ev.new!r:.80}")
                    if getattr(w, ev.name) is ev.new:
                        with param.edit_constant(w):
                            setattr(w, ev.name, good[ev.name])

            # precedence -1, before the app's own watchers (0) that act on the value: param's
            # ``watch`` keeps negative precedences for its own watchers (workarounds:
            # guard_watches_first)
            workarounds.apply("guard_watches_first", w, check, names)
            w._wg_guarded = True
            n += 1
    return n


#: Bokeh's and Panel's log lines about a refused websocket message, and the kind each is
#: counted as (None: it follows one of the others and is dropped)
_REFUSAL_LINES = (
    ("Refusing websocket connection from Origin", "websocket from a foreign origin"),
    ("Handler or its work threw an exception", "message the document cannot apply"),
    ("error handling message", "message the document cannot apply"),
    ("Unhandled exception receiving a message", "message that cannot be parsed"),
    ("Bokeh Server protocol error", "message outside the protocol"),
    ("Bokeh Server internal error", None),
    ("Callback failed for object named", "widget change that raised"),
)


class _RefusalLog(logging.Filter):
    """Bokeh logs each refused message with its whole text (megabytes for a big one) and a
    traceback: this filter turns them into ``refuse`` calls, one line per kind."""

    def filter(self, record):
        msg = record.msg if isinstance(record.msg, str) else ""
        for prefix, kind in _REFUSAL_LINES:
            if msg.startswith(prefix):
                if kind is not None:
                    args = record.args if isinstance(record.args, tuple) else ()
                    # (the message itself, megabytes for a big one, is not repeated)
                    what = args[-1] if args and prefix == "error handling message" else (args[0] if args else msg)
                    refuse(kind, repr(what)[:200])
                return False
        return True


def quiet_refusals():
    """Install ``_RefusalLog`` on Bokeh's websocket and Panel's widget loggers (idempotent)."""
    for name in ("bokeh.server.views.ws", "bokeh.server.protocol_handler", "panel.reactive"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, _RefusalLog) for f in logger.filters):
            logger.addFilter(_RefusalLog())
