"""House language: the tracked files speak of the project as it is, not of its history.

A comment, docstring or doc sentence states what the code or a measurement is (or points to a
doc section); when and why something changed lives in ``git log``.  This test fails, listing
``file:line``, on phrases that date a sentence to the project's own work history (``HISTORY``)
and on tracked file names that carry a calendar date (``DATED_NAME``).  A reference to an
upstream project's bug tracker is fine when written as "upstream report: owner/repo#number"
or as its URL.

The patterns are built from pieces so that this file's own source does not match them.
Reference: ``git ls-files`` (the tracked files); binary files (images, trajectories, ...) are
skipped by extension and by a NUL byte in their first 8 KiB.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_SESSION = "sess" + "ion"
_ISSUE = "iss" + "ue"
#: phrases of the project's own history: a numbered work session, a numbered tracker item,
#: the tracker item as a contract
HISTORY = re.compile(rf"\b{_SESSION} [0-9]|\b{_ISSUE} [0-9]+|\b{_ISSUE} contract", re.IGNORECASE)
#: a calendar date in a file's name (YYYY-MM-DD)
DATED_NAME = re.compile(r"20[0-9]{2}-[0-9]{2}-[0-9]{2}")
#: extensions never read as text
BINARY_EXT = {".png", ".jpg", ".jpeg", ".gif", ".svg", ".ico", ".pdf", ".gsd", ".parquet", ".npz",
              ".npy", ".pkl", ".gz", ".zip", ".xz", ".bz2", ".woff", ".woff2", ".ttf", ".so", ".pyc"}


def is_text(path: Path) -> bool:
    """Whether ``path`` is read as text: not a binary extension, no NUL byte in its first 8 KiB."""
    if path.suffix.lower() in BINARY_EXT:
        return False
    with open(path, "rb") as fh:
        return b"\0" not in fh.read(8192)


def history_lines(text: str, name: str) -> list[str]:
    """``name:line: text`` for every line of ``text`` that matches ``HISTORY``."""
    return [f"{name}:{i}: {line.strip()[:160]}"
            for i, line in enumerate(text.splitlines(), start=1) if HISTORY.search(line)]


def scan(root: Path, names: list[str]) -> tuple[list[str], list[str]]:
    """(history lines, dated file names) of the files ``names`` (relative to ``root``).

    Names that are not there (a file deleted but not yet committed) and binary files are
    skipped for their content; every name is checked for a date."""
    hits, dated = [], []
    for name in names:
        if DATED_NAME.search(name):
            dated.append(name)
        path = root / name
        if not path.is_file() or not is_text(path):
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        hits.extend(history_lines(text, name))
    return hits, dated


def tracked_files(root: Path) -> list[str]:
    """``git ls-files`` of ``root``; skips the calling test where that is no git checkout."""
    try:
        out = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True,
                             timeout=60, check=False)
    except (FileNotFoundError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"git is not available here ({exc}): the tracked files cannot be listed")
    if out.returncode != 0:
        pytest.skip(f"{root} is not a git checkout (git ls-files: {out.stderr.decode(errors='replace').strip()})")
    return [n for n in out.stdout.decode("utf-8", errors="replace").split("\0") if n]


def test_tracked_files_speak_only_of_the_project():
    names = tracked_files(ROOT)
    assert names, "git ls-files listed no file"
    hits, dated = scan(ROOT, names)
    msg = []
    if hits:
        msg.append(f"{len(hits)} line(s) speak of the project's history (state what the code or "
                   "measurement is; history lives in git log):\n  " + "\n  ".join(hits))
    if dated:
        msg.append("file names with a date (name them by what they hold):\n  " + "\n  ".join(dated))
    assert not msg, "\n".join(msg)


def test_the_scan_finds_history_lines_and_dated_names(tmp_path):
    """The scanner itself, on files written here: it reports file:line for each phrase, reads
    no binary file, and flags a dated name; the project's own uses of the words pass."""
    bad = tmp_path / "notes.md"
    bad.write_text("\n".join([
        "A clean first line.",
        f"Fixed in {_SESSION} 8, see {_ISSUE} 12.",           # line 2: two phrases, one hit
        f"The {_ISSUE.upper()} CONTRACT says so.",           # line 3: case-insensitive
        f"this {_SESSION}'s measurements; 20 {_SESSION}s; --max-{_SESSION}s 10",  # browser sessions
        f"upstream report: bokeh/bokeh#15286 ({_ISSUE}s of Bokeh)",
    ]) + "\n", encoding="utf-8")
    binary = tmp_path / "data.bin"
    binary.write_bytes(b"\0\1" + f"{_SESSION} 9".encode())
    image = tmp_path / "shot.png"
    image.write_bytes(f"{_ISSUE} 4".encode())
    dated = "results-2026-12-17.json"
    (tmp_path / dated).write_text("{}\n")

    hits, dated_names = scan(tmp_path, ["notes.md", "data.bin", "shot.png", dated, "gone.txt"])
    assert [h.split(": ", 1)[0] for h in hits] == ["notes.md:2", "notes.md:3"], hits
    assert dated_names == [dated]
    assert not is_text(binary) and not is_text(image) and is_text(bad)
    assert history_lines(f"x\n{_ISSUE} 5 part 2", "f.py") == [f"f.py:2: {_ISSUE} 5 part 2"]
    assert history_lines(f"{_SESSION}_id = 3; mis{_ISSUE} 7", "f.py") == []
