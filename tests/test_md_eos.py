"""Dry equation of state of the event-driven MD engine against Henderson's formula.

Reference: Henderson (1975), Mol. Phys. 30, 971, for hard discs,
Z = (1 + phi^2/8)/(1 - phi)^2 - (phi^4/64)/(1 - phi)^4, equivalent to
Z = 1 + 2 phi g_c with g_c = (1 - 7 phi/16)/(1 - phi)^2 - (phi^3/128)/(1 - phi)^4.
Z = P/(n T) with the exact impulsive virial, P = (1/2A)[<sum m v.v> + sum r_ij.dp_ij / t].
Monodisperse discs (delta = 0), N = 500, NVE; the statistical error is the standard
error of 8 block averages and is printed in the assertion message.  Henderson's formula
is accurate to ~0.1% up to phi = 0.6 (it drifts high only closer to freezing, ~0.7).
"""
from __future__ import annotations

import numpy as np
import pytest

from wetgran.md import Simulation


def henderson(phi):
    return (1 + phi**2 / 8) / (1 - phi) ** 2 - (phi**4 / 64) / (1 - phi) ** 4


def henderson_gc(phi):
    return (1 - 7 * phi / 16) / (1 - phi) ** 2 - (phi**3 / 128) / (1 - phi) ** 4


def test_henderson_forms_agree():
    for phi in np.linspace(0.05, 0.7, 14):
        assert 1 + 2 * phi * henderson_gc(phi) == pytest.approx(henderson(phi), rel=1e-12)


@pytest.mark.parametrize("phi", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
def test_dry_equation_of_state_matches_henderson(phi):
    sim = Simulation(n=500, phi=phi, dry=True, free_cooling=True, delta=0.0, seed=11)
    sim.run(events=20_000)
    blocks = []
    for _ in range(8):
        sim.reset_measurements()
        sim.run(events=120_000)
        o = sim.observables()
        blocks.append(o["compressibility"])
    z = float(np.mean(blocks))
    err = float(np.std(blocks, ddof=1) / np.sqrt(len(blocks)))
    zh = henderson(phi)
    assert abs(z / zh - 1) < 0.015, f"Z={z:.4f} +- {err:.4f} (block s.e.), Henderson {zh:.4f}"
    assert err / z < 0.005, f"statistical error too large: {err:.4f}"


def test_pressure_tensor_is_isotropic_and_consistent():
    sim = Simulation(n=400, phi=0.4, dry=True, free_cooling=True, seed=2)
    sim.run(events=10_000)
    sim.reset_measurements()
    sim.run(events=300_000)
    o = sim.observables()
    p = np.array(o["pressure_tensor"])
    assert 0.5 * (p[0, 0] + p[1, 1]) == pytest.approx(o["pressure"], rel=1e-12)
    assert abs(p[0, 1]) < 0.02 * o["pressure"]
    assert p[0, 0] == pytest.approx(p[1, 1], rel=0.03)
    # P = n T Z with T = m<v_x^2> (per component)
    n_density = o["n"] / (o["box"][0] * o["box"][1])
    assert o["pressure"] == pytest.approx(n_density * o["temperature"] * o["compressibility"], rel=1e-12)
    assert o["temperature_sum"] == pytest.approx(2 * o["temperature"], rel=1e-14)
