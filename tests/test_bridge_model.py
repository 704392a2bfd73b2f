"""The bridge model as a named choice: constant force (the paper's model) by default.

Reference values: the constant-force bond factor exp(-(E_cb/T) s/s_crit) of the paper's
Eq. BondStretch (notes, "The Minimal Capillary Model"), i.e. the Boltzmann density of the
bridged pair's separation under the potential E_cb s/s_crit, times the 2D shell factor
r = sigma + s.  A staircase of n steps has the exact bond factor exp(-V_n(s)/T) with
V_n(s) = E_cb floor(n s/s_crit)/n, whose L1 distance from the linear one shrinks like 1/n.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from wetgran.md import Simulation, resolve_bridge
from wetgran.sweep.engine import GridError, expand_grid
from wetgran.sweep.tasks import md_run
from wetgran.tolerances import MD_N_STEPS


def test_default_is_constant_force_with_the_converged_staircase():
    sim = Simulation(n=64, phi=0.4, temperature=0.5, seed=1)
    assert sim.bridge == "constant-force"
    assert sim.n_steps == MD_N_STEPS >= 8
    o = sim.observables()
    assert o["bridge"] == "constant-force" and o["n_steps"] == MD_N_STEPS


def test_square_well_only_when_asked():
    sim = Simulation(n=64, phi=0.4, temperature=0.5, seed=1, bridge="square-well")
    assert sim.bridge == "square-well" and sim.n_steps == 1
    assert Simulation(n=64, phi=0.4, dry=True, seed=1).bridge == "none"


@pytest.mark.parametrize("bridge, n_steps, msg", [
    ("square-well", 8, r"n_steps must be 1 for bridge='square-well'"),
    ("constant-force", 1, r"n_steps must be an integer >= 2 for bridge='constant-force'"),
    ("sticky", None, r"bridge must be one of 'constant-force', 'square-well'"),
])
def test_contradictions_are_rejected(bridge, n_steps, msg):
    with pytest.raises(ValueError, match=msg):
        resolve_bridge(bridge, n_steps)
    with pytest.raises(ValueError, match=msg):
        Simulation(n=64, phi=0.4, bridge=bridge, n_steps=n_steps)


@pytest.mark.slow
def test_cli_md_defaults_to_constant_force():
    out = subprocess.run([sys.executable, "-m", "wetgran", "md", "--n", "64", "--phi", "0.6", "--s-crit", "0.07",
                          "--temperature", "0.2", "--events", "20000", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["bridge"] == "constant-force" and d["n_steps"] == MD_N_STEPS
    assert d["time_measured"] > 0 and "elapsed" not in d
    bad = subprocess.run([sys.executable, "-m", "wetgran", "md", "--bridge", "square-well", "--n-steps", "4"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "n_steps must be 1" in bad.stderr and "Traceback" not in bad.stderr


def test_sweep_rows_record_the_model():
    pts = expand_grid({"phi": [0.4]}, {"n": 64, "events": 4000, "blocks": 2, "equilibrate": 0})
    assert pts[0]["bridge"] == "constant-force" and pts[0]["n_steps"] == MD_N_STEPS
    sw = expand_grid({"phi": [0.4]}, {"n": 64, "bridge": "square-well"})
    assert sw[0]["n_steps"] == 1
    dry = expand_grid({"phi": [0.4]}, {"n": 64, "dry": True})
    assert dry[0]["bridge"] == "none"
    with pytest.raises(GridError, match="n_steps must be 1"):
        expand_grid({"phi": [0.4]}, {"n": 64, "bridge": "square-well", "n_steps": 4})
    row = md_run(pts[0])
    assert row["bridge_used"] == "constant-force" and row["n_steps_used"] == MD_N_STEPS


def _binned_l1(dens, T, s_crit, edges):
    """L1 distance of a binned density from the binned linear-potential factor exp(-s/(T s_crit))."""
    w = edges[1] - edges[0]
    fine = np.linspace(0.0, s_crit, 20 * (len(edges) - 1) + 1)
    mid = 0.5 * (fine[1:] + fine[:-1])
    ref = np.exp(-mid / (T * s_crit)).reshape(len(edges) - 1, 20).mean(1)
    ref /= ref.sum() * w
    return 0.5 * np.sum(np.abs(dens - ref)) * w


def _staircase_exact_l1(n_steps, T, s_crit, edges):
    """The same distance for the exact staircase Boltzmann factor exp(-floor(n s/s_crit)/(n T))."""
    fine = np.linspace(0.0, s_crit, 20 * (len(edges) - 1) + 1)
    mid = 0.5 * (fine[1:] + fine[:-1])
    f = np.exp(-np.floor(n_steps * mid / s_crit) / (n_steps * T)).reshape(len(edges) - 1, 20).mean(1)
    f /= f.sum() * (edges[1] - edges[0])
    return _binned_l1(f, T, s_crit, edges)


def _pair_histogram(n_steps, T=0.2, s_crit=0.07, samples=20000, dt=0.05, bins=14, seed=2):
    """Separation histogram of one bridged pair under an Andersen thermostat, density per unit s
    divided by the shell factor r = 1 + s and normalised on [0, s_crit)."""
    sim = Simulation.from_arrays([[1.0, 1.5], [2.0, 1.5]], [[0.0, 0.0], [0.0, 0.0]], [1.0, 1.0], (3.2, 3.2),
                                 bonds=[(0, 1)], n_steps=n_steps, s_crit=s_crit, temperature=T,
                                 thermostat_rate=5.0, free_cooling=False, seed=seed)
    edges = np.linspace(0.0, s_crit, bins + 1)
    h = np.zeros(bins)
    for _ in range(samples):
        sim.advance(dt)
        pairs = sim.bond_pairs()
        if len(pairs):
            h += np.histogram(sim.separations(pairs), bins=edges)[0]
    sc = 0.5 * (edges[1:] + edges[:-1])
    dens = h / (1.0 + sc)
    dens /= dens.sum() * (edges[1] - edges[0])
    return _binned_l1(dens, T, s_crit, edges), _staircase_exact_l1(n_steps, T, s_crit, edges), h.sum()


@pytest.mark.slow
def test_two_body_staircase_histogram_approaches_the_constant_force_boltzmann_factor():
    # T = 0.2 E_cb: ruptures are rare (factor e^-5 at s_crit), so the bridged pair samples the
    # Boltzmann density of its (staircase) potential; the square well's is flat.
    l1 = {}
    for k in (1, 4, 16):
        l1[k], exact, count = _pair_histogram(k)
        assert count > 10000
        # each measured distance matches the exact staircase's within the sampling noise
        assert abs(l1[k] - exact) < 0.04, (k, l1[k], exact)
    assert l1[1] > l1[4] > l1[16]
    assert l1[1] > 0.35          # exact square-well distance 0.47
    assert l1[16] < 0.05         # exact 16-step distance 0.006 (+ noise): the constant force is approached
