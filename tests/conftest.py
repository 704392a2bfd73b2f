"""Shared pytest configuration.

Playwright cannot download its own browser on these machines: the UI tests launch
Debian's ``/usr/bin/chromium`` through pytest-playwright's ``browser_type_launch_args``.
"""
from __future__ import annotations

import os
import shutil

import pytest

CHROMIUM = os.environ.get("WETGRAN_CHROMIUM", "/usr/bin/chromium")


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
