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
