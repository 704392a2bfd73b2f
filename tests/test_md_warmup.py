"""The kernel warm-up that ``make setup`` runs (wetgran.md.warmup): it reaches every entry
kernel of the engine and the theory, so that a fresh install compiles them before the first
simulation.  Reference: the numba dispatchers themselves (a dispatcher that was called holds a
compiled signature; the helpers inlined into them hold none and are not listed)."""
from __future__ import annotations

import os

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="nothing is compiled without the JIT")

#: the kernels a user's run enters from Python (module, name)
ENTRY = [("wetgran.md._kernels", n) for n in ("cells_build", "predict_all", "run_kernel", "run_kernel_ph",
                                               "permute_state", "rsa_kernel", "thermostat_reschedule")]
ENTRY += [("wetgran.md.clusters", "component_labels"), ("wetgran._kernels", "bond_integral_flat")]


_PROBE = """
import importlib, json, sys
from wetgran.md.warmup import compile_kernels
steps = compile_kernels()
entry = json.loads(sys.argv[1])
print(json.dumps({"steps": sorted(steps),
                  "missing": [f"{m}.{n}" for m, n in entry if not getattr(importlib.import_module(m), n).signatures]}))
"""


def test_warmup_compiles_every_entry_kernel():
    """In a fresh interpreter (no other test has called a kernel there), the warm-up alone
    leaves every entry kernel compiled (or loaded from the cache, which is what it filled)."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(ENTRY)], capture_output=True, text=True,
                         timeout=900, check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["steps"] == sorted(["theory", "bridge models", "thermostat changes", "analysis", "spatial re-sort"])
    assert not got["missing"], got["missing"]
