"""The environment the tests run in is the locked one (requirements.lock), and the lock
covers what pyproject.toml declares: a Panel or Bokeh release cannot slip in unnoticed.

Reference: the lock file itself (written by `make lock` from pip freeze) and the declared
dependencies of pyproject.toml."""
from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _lock():
    pins = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[re.sub(r"[-_.]+", "-", name).lower()] = version
    return pins


def _declared():
    proj = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(proj["dependencies"]) + [r for group in proj["optional-dependencies"].values() for r in group]
    return {re.sub(r"[-_.]+", "-", re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0]).lower() for r in reqs}


def test_every_declared_dependency_is_locked():
    missing = _declared() - set(_lock())
    assert not missing, f"declared but not in requirements.lock: {sorted(missing)} (run make lock)"


def test_the_installed_versions_are_the_locked_ones():
    drift = {}
    for name, version in _lock().items():
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            drift[name] = (version, None)
            continue
        if have != version:
            drift[name] = (version, have)
    assert not drift, f"installed versions differ from requirements.lock (locked, installed): {drift}"
