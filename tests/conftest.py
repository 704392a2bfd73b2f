"""Shared pytest configuration.

Playwright cannot download its own browser on these machines: the UI tests launch
Debian's ``/usr/bin/chromium`` through pytest-playwright's ``browser_type_launch_args``.
"""
from __future__ import annotations

import os
import shutil

import pytest
from hypothesis import settings

CHROMIUM = os.environ.get("WETGRAN_CHROMIUM", "/usr/bin/chromium")

# Hypothesis profiles, chosen by HYPOTHESIS_PROFILE: "ci" (`make test`, and the default) runs
# each property test's own example count; "dev" (`make check`, the fast loop) a fifth of it
# (the tests take their counts through hypothesis_counts.examples).  Tests without a count of
# their own: 100 (Hypothesis' default) and 20.
settings.register_profile("ci", max_examples=100)
settings.register_profile("dev", max_examples=20)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    exe = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    if exe is None:
        pytest.fail("Debian's chromium is required for the UI tests (apt-get install chromium)")
    return {
        **browser_type_launch_args,
        "executable_path": exe,
        "args": [
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--disable-quic",
        ],
    }


@pytest.fixture(scope="module")
def client():
    """A small in-process dask LocalCluster client for the sweep tests (closed after the module)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0",
                           silence_logs=40)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


class ServedApp:
    """A ``panel serve`` of the dashboard on the synthetic result tables of
    ``test_ui_support.write_synthetic_results``: ``url``, and ``log`` (the server's log file)."""

    def __init__(self, url, log):
        self.url, self.log = url, log

    def application_errors(self):
        """The first lines of the log's application errors: a callback or handler that raised.
        (A message that reaches a session the server has already destroyed fails in Bokeh with
        "assert self._session is not None": that is the browser's late patch, not an app error.)"""
        blocks = self.log.read_text().split("\n20")
        return [b.splitlines()[0] for b in blocks
                if "Exception in callback" in b or "Error running application handler" in b
                or "error handling message" in b and "WebSocketClosedError" not in b
                and "assert self._session is not None" not in b]


@pytest.fixture(scope="session")
def served_app(browser):
    """One server for every browser test that needs no server of its own (test_ui_app,
    test_ui_widths, test_ui_valfigs; one per pytest-xdist worker).  One browser session is
    opened before the tests (it fills the figure pool and the theory caches), so that they see
    the server as its users do after start-up.  At the end no session of any of the tests may
    have raised on the server, and none of the pages of this process's browser tests may
    have asked Panel's CDN for a stylesheet (the teardown fails otherwise).  Without
    wgdash._compat.local_stylesheets the second fails: a page whose session had been discarded
    before its websocket connected gets a second session with CDN URLs
    (test_ui_app.test_a_session_created_by_its_websocket_has_the_servers_stylesheets)."""
    from test_ui_support import ARTIFACTS, free_port, open_app, start_server, stop_server, write_synthetic_results

    ARTIFACTS.mkdir(exist_ok=True)
    port = free_port()
    results = write_synthetic_results(ARTIFACTS / "synthetic-results")
    proc, url = start_server(port, {"WGDASH_RESULTS": str(results)})
    app = ServedApp(url, ARTIFACTS / f"panel-serve-{port}.log")
    ctx = browser.new_context()
    open_app(ctx.new_page(), url)
    ctx.close()
    yield app
    stop_server(proc)
    bad = app.application_errors()
    assert not bad, "application errors in the server log:\n" + "\n".join(bad[:5])
    from test_ui_support import CDN_FAILURES

    assert not CDN_FAILURES, CDN_FAILURES[:3]


@pytest.fixture(scope="session")
def app_url(served_app):
    """The URL of :func:`served_app`, which shows MD results from the synthetic constant-force
    tables of test_ui_support."""
    return served_app.url


@pytest.fixture(scope="session")
def read_page(browser, app_url):
    """(page, errors, warnings, requests): one page of the app at its default URL (1500 x 1100
    px), opened once per test process for the tests that only read it (they change no widget:
    tabs, downloads, the window size; test_ui_app, test_ui_valfigs); ``errors``: its console
    errors from the load on, ``warnings``: its warnings and errors, ``requests``: the URL of
    every request the page made."""
    from test_ui_support import console_watch, open_app

    ctx = browser.new_context(viewport={"width": 1500, "height": 1100})
    page = ctx.new_page()
    errors = console_watch(page, ("error",))
    warnings = console_watch(page, ("warning", "error"))
    requests = []
    page.on("request", lambda r: requests.append(r.url))
    open_app(page, app_url)
    yield page, errors, warnings, requests
    ctx.close()
