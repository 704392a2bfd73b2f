"""Example counts of the property tests under the Hypothesis profile that tests/conftest.py
loads (HYPOTHESIS_PROFILE); no tests here."""
from __future__ import annotations

from hypothesis import settings

#: the share of a test's examples that the "dev" profile (`make check`) runs
DEV_SHARE = 5


def examples(n: int) -> int:
    """``n`` (a test's own count) under the "ci" profile; a fifth of it, at least 3, under "dev"."""
    if settings.get_current_profile_name() == "dev":
        return max(3, n // DEV_SHARE)
    return n
