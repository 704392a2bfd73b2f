"""What one server process and one session may ask for (docs/app.md, "Serving safely").

Two counters are shared by every session of one ``panel serve`` process (module state,
guarded by a lock): open sessions and running simulations (a playing live panel or a
"measure this state" run).  Beyond a cap a new session gets the busy page, a play press
or a measurement a "busy, try again" note.  The bounds on one session's requests (N,
time budget, measurements kept) are here too, so the widgets and the tests read them
from one place.  Each cap can be set with an environment variable when serving.
"""
from __future__ import annotations

import os
import threading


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


class Slots:
    """A counting cap: ``acquire()`` gives a token (or None when full), ``release(token)``
    gives it back; releasing a token twice, or None, does nothing."""

    def __init__(self, name, cap):
        self.name, self.cap = name, int(cap)
        self._held = set()
        self._lock = threading.Lock()
        self._next = 0
        self.refused = 0

    def acquire(self):
        with self._lock:
            if len(self._held) >= self.cap:
                self.refused += 1
                return None
            self._next += 1
            self._held.add(self._next)
            return self._next

    def release(self, token):
        with self._lock:
            self._held.discard(token)

    @property
    def in_use(self):
        with self._lock:
            return len(self._held)


SESSIONS = Slots("sessions", MAX_SESSIONS)
SIMULATIONS = Slots("simulations", MAX_SIMULATIONS)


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
