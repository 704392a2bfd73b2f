"""One results folder for the whole app (app/wgdash/paths.py): every view that reads the
shipped tables, the Validation tab and the reproduction table included, finds them through
``results_dir()`` and so honours ``$WGDASH_RESULTS``."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from wgdash import mdresults as mr  # noqa: E402
from wgdash import paths  # noqa: E402
from wgdash import validation as v  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_results_dir_default_env_and_argument(tmp_path, monkeypatch):
    monkeypatch.delenv(paths.RESULTS_ENV, raising=False)
    assert paths.results_dir() == ROOT / "validation" / "results"
    monkeypatch.setenv(paths.RESULTS_ENV, str(tmp_path))
    assert paths.results_dir() == tmp_path
    assert paths.results_dir(tmp_path / "x") == tmp_path / "x"
    assert mr.results_dir is paths.results_dir and mr.RESULTS_ENV == paths.RESULTS_ENV == "WGDASH_RESULTS"


def test_validation_tab_honours_the_results_folder(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.RESULTS_ENV, str(tmp_path))
    _, fname, _, _ = v.STUDIES[0]
    assert v.table_path(fname) == (None, "")         # an empty folder: nothing from the checkout
    (tmp_path / fname).write_text("phi\n0.5\n")
    assert v.table_path(fname) == (tmp_path / fname, "")
    (tmp_path / fname).unlink()
    old = tmp_path / fname.replace(".csv", "_square_well.csv")
    old.write_text("phi\n0.5\n")
    path, label = v.table_path(fname)
    assert path == old and "square-well" in label


def test_no_other_module_of_the_app_locates_the_checkout():
    # paths.py is the only module that derives the checkout's folders from its own location
    # (the file's own location: parents[...]; the variable's name as a string literal)
    hits = [f.name for f in sorted((ROOT / "app" / "wgdash").glob("*.py"))
            if f.name != "paths.py" and ("parents[" in f.read_text() or '"WGDASH_RESULTS"' in f.read_text())]
    assert hits == []
