"""The ``md`` sub-command (wetgran.md.cli.register): JSON output and exit code 2 on bad
parameters.  Reference values: the JSON keys the CLI promises (REQUIRED); Z = P/(n T)."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from wetgran.md import cli

REQUIRED = ["n", "phi", "temperature", "temperature_sum", "pressure", "compressibility",
            "bridges_per_particle", "events", "collisions", "ruptures", "events_per_second",
            "energy_drift", "max_overlap"]


def _parser():
    p = argparse.ArgumentParser(prog="wetgran")
    sub = p.add_subparsers(dest="command", required=True)
    cli.register(sub)
    return p


def test_md_json_output(capsys):
    args = _parser().parse_args(["md", "--n", "64", "--phi", "0.3", "--events", "5000",
                                 "--temperature", "0.5", "--json", "--seed", "2",
                                 "--equilibrate-events", "1000", "--n-steps", "2"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "NaN" not in out
    obs = json.loads(out)
    for k in REQUIRED:
        assert k in obs, k
    assert obs["n"] == 64 and obs["phi"] == pytest.approx(0.3)
    assert obs["events"] == 5000
    n_density = obs["n"] / (obs["box"][0] * obs["box"][1])
    assert obs["compressibility"] == pytest.approx(obs["pressure"] / (n_density * obs["temperature"]), rel=1e-12)
    assert obs["temperature_sum"] == pytest.approx(2 * obs["temperature"])


def test_md_dry_time_limited(capsys):
    args = _parser().parse_args(["md", "--n", "64", "--phi", "0.4", "--dry", "--free-cooling",
                                 "--time", "2.0", "--json", "--delta", "0"])
    args.func(args)
    obs = json.loads(capsys.readouterr().out)
    assert obs["time_measured"] == pytest.approx(2.0) and "elapsed" not in obs
    assert obs["ruptures"] == 0 and obs["bridges_per_particle"] == 0
    assert abs(obs["energy_drift"]) < 1e-10


@pytest.mark.parametrize("argv, word", [
    (["--phi", "0.95"], "phi"),
    (["--n", "1"], "n"),
    (["--s-crit", "0.5"], "s_crit"),
    (["--events", "-1"], "events"),
    (["--blocks", "0"], "blocks"),
])
def test_md_bad_parameters_exit_2(capsys, argv, word):
    args = _parser().parse_args(["md", "--json"] + argv)
    with pytest.raises(SystemExit) as exc:
        args.func(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and word in err and "\n" not in err


def test_md_subprocess_wrapper():
    code = ("import argparse,sys; from wetgran.md import cli; p=argparse.ArgumentParser(); "
            "s=p.add_subparsers(); cli.register(s); a=p.parse_args(sys.argv[1:]); sys.exit(a.func(a))")
    r = subprocess.run([sys.executable, "-c", code, "md", "--n", "32", "--phi", "0.2",
                        "--events", "2000", "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["n"] == 32
    r = subprocess.run([sys.executable, "-c", code, "md", "--phi", "0.95"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("error: phi must be in (0, 0.89], got 0.95")


def test_json_separates_physical_from_bookkeeping_events():
    """events = physical + bookkeeping (cell crossings); the physical count is the sum of
    the kernel's physical counters (collisions, steps in/out, reflections, ruptures, kicks)."""
    from wetgran.md import Simulation
    sim = Simulation(n=128, phi=0.5, temperature=0.3, seed=2)
    sim.run(events=20_000)
    o = sim.observables()
    phys = (o["collisions"] + o["steps_in"] + o["steps_out"] + o["reflections"] + o["ruptures"]
            + o["thermostat_kicks"])
    assert o["events_physical"] == phys and o["events_bookkeeping"] == o["cell_crossings"] > 0
    assert o["events"] == o["events_physical"] + o["events_bookkeeping"]
    assert o["events_per_time"] == pytest.approx(phys / o["time_measured"])


def test_md_json_carries_the_windows_stationarity(capsys):
    """The window in 10 blocks: block series whose time-weighted mean is the window's mean
    (the same integrals two ways), drift columns and a verdict."""
    import numpy as np
    from wetgran import stats
    args = _parser().parse_args(["md", "--n", "64", "--phi", "0.6", "--time", "2", "--temperature", "0.25",
                                 "--json", "--seed", "3", "--equilibrate-events", "2000"])
    assert args.func(args) == 0
    o = json.loads(capsys.readouterr().out)
    st = o["stationarity"]
    assert st["blocks"] == 10 and st["stationary"] in (True, False)
    k = stats.text_to_blocks(st["K_blocks"])
    t = stats.text_to_blocks(st["block_t"])
    assert k.size == 10 and np.all(np.diff(t) > 0)
    assert float(np.mean(k)) == pytest.approx(o["bridges_per_particle"], rel=1e-6)
    assert st["age"] == pytest.approx(o["time"]) and st["age"] - st["age_start"] == pytest.approx(2.0)
    for name in ("K", "T_x", "P", "P_xy", "lcf"):
        assert name + "_drift_sigma" in st
