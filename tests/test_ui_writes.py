"""Panel's queued patch writer and ``wgdash._compat.dispatch_orphaned_writes``, without a browser.

The race, made deterministic: a writer task for a session's first queued patch is awaiting
its write when the write completes and, in the same step of the event loop, a second patch
is queued (Panel starts a second writer for it).  The first writer resumes first and lifts
the write block; the second then finds no block.  Measured in the browser without the wrapper:
the live panel's Pause left the button at "Pause" and the status at "running" in 1 of 10-40
play/pause cycles, until the next click (docs/performance-app.md)."""
from __future__ import annotations

import asyncio
import sys
import threading
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

pdoc = pytest.importorskip("panel.io.document")
from bokeh.document import Document  # noqa: E402

from wgdash import _compat  # noqa: E402


class _Socket:
    """A connection's socket: records what is written; a write completes when the test says."""


class _Conn:
    def __init__(self):
        self._socket = _Socket()
        self.protocol = self
        self.sent, self.pending = [], []

    def create(self, kind, events):          # conn.protocol.create('PATCH-DOC', events)
        return tuple(events)


def _write(conn, events=None, msg=None):
    """Panel's per-socket-type writer hook: records the message, returns its write future."""
    conn.sent.extend(msg if msg is not None else events)
    fut = asyncio.get_running_loop().create_future()
    conn.pending.append(fut)
    return [fut]


def _run(coro_fn):
    """``asyncio.run(coro_fn())`` in a thread of its own: the browser tests before this module
    leave Playwright's event loop running in the main thread."""
    box = {}

    def target():
        try:
            box["value"] = asyncio.run(coro_fn())
        except BaseException as exc:   # re-raised in the test's thread
            box["error"] = exc

    t = threading.Thread(target=target)
    t.start()
    t.join(60)
    if "error" in box:
        raise box["error"]
    return box["value"]


async def _race():
    doc, conn = Document(), _Conn()
    pdoc.schedule_write_events(doc, [conn], ["first"])
    for _ in range(3):
        await asyncio.sleep(0)              # the first writer writes and awaits its write
    assert conn.sent == ["first"]
    conn.pending[0].set_result(None)        # the write completes: the first writer may resume ...
    pdoc.schedule_write_events(doc, [conn], ["second"])   # ... and a second patch is queued
    for _ in range(20):
        await asyncio.sleep(0.005)
        for f in conn.pending:
            if not f.done():
                f.set_result(None)
    queued = doc in pdoc._WRITE_MSGS
    pdoc._WRITE_MSGS.pop(doc, None)
    pdoc._WRITE_BLOCK.pop(doc, None)
    return conn.sent, queued


@pytest.fixture
def fake_socket():
    pdoc.extra_socket_handlers[_Socket] = _write
    yield
    del pdoc.extra_socket_handlers[_Socket]


def test_a_patch_queued_as_the_last_writer_finishes_is_sent(fake_socket):
    installed = bool(_compat._DISPATCH)
    try:
        _compat.undo_dispatch_orphaned_writes()
        sent_before, queued_before = _run(_race)
        assert _compat.dispatch_orphaned_writes()
        sent, queued = _run(_race)
    finally:
        _compat.undo_dispatch_orphaned_writes()
        if installed:
            _compat.dispatch_orphaned_writes()
    assert sent == ["first", "second"] and not queued
    # Panel's own writer, where it still has the race, leaves the second patch queued:
    # the case above is the one the wrapper mends (a Panel that fixed it sends both)
    assert sent_before in (["first"], ["first", "second"])
    assert queued_before == (sent_before == ["first"])


def test_the_wrapper_is_installed_once_and_keeps_the_writer_order(fake_socket):
    installed = bool(_compat._DISPATCH)
    try:
        assert _compat.dispatch_orphaned_writes() and _compat.dispatch_orphaned_writes()
        wrapped = pdoc._dispatch_msgs
        assert _compat.dispatch_orphaned_writes() and pdoc._dispatch_msgs is wrapped

        async def many():
            doc, conn = Document(), _Conn()
            for i in range(30):
                pdoc.schedule_write_events(doc, [conn], [i])
                await asyncio.sleep(0)
                if i % 3 == 0:
                    for f in conn.pending:
                        if not f.done():
                            f.set_result(None)
            for _ in range(40):
                await asyncio.sleep(0.005)
                for f in conn.pending:
                    if not f.done():
                        f.set_result(None)
            return conn.sent, doc in pdoc._WRITE_MSGS, doc in pdoc._WRITE_BLOCK

        sent, queued, blocked = _run(many)
        assert sent == list(range(30)) and not queued and not blocked
    finally:
        _compat.undo_dispatch_orphaned_writes()
        if installed:
            _compat.dispatch_orphaned_writes()
