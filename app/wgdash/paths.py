"""Where the app finds what the checkout ships: the simulation results (one function,
:func:`results_dir`, for every view: ``$WGDASH_RESULTS``, else ``validation/results``
of the checkout) and the documentation (figures, docs/validation.md)."""
from __future__ import annotations

import os
from pathlib import Path

#: the checkout (the folder holding app/, docs/, validation/)
ROOT = Path(__file__).resolve().parents[2]
#: environment variable naming another results folder (e.g. synthetic tables in tests)
RESULTS_ENV = "WGDASH_RESULTS"
#: the documentation folder of the checkout
DOCS = ROOT / "docs"


def results_dir(path=None) -> Path:
    """The simulation results folder: ``path``, else ``$WGDASH_RESULTS``, else the checkout's
    validation/results (read at each call, so the environment can change it)."""
    return Path(path or os.environ.get(RESULTS_ENV) or ROOT / "validation" / "results")
