"""The temperature mapping of a reading (wetgran.conventions.Reading) between the theory's T
and the MD's T_x = m<v_x^2>.

Reference: docs/validation.md, "Temperature mapping": literal at T_theory = T_x, per-dof at
T_theory = T_sum = <m v.v> = D T_x (D = 2); the per-dof bond factors exp(-D V/T_theory) are
then exp(-V/T_x), the literal ones at the same T_x.
"""
from __future__ import annotations

import numpy as np
import pytest

import wetgran as wg
from wetgran.conventions import INVESTIGATED


def test_documented_factor():
    assert wg.D == 2
    assert wg.reading("literal").md_temperature(0.3) == 0.3
    assert wg.reading("per-dof").md_temperature(0.3) == pytest.approx(0.15, rel=1e-15)
    assert wg.reading("literal").theory_temperature(0.2) == 0.2
    assert wg.reading("per-dof").theory_temperature(0.2) == pytest.approx(0.4, rel=1e-15)


@pytest.mark.parametrize("name", sorted(INVESTIGATED))
def test_round_trip(name):
    rd = INVESTIGATED[name]
    T = np.array([0.05, 0.2, 1.0, 3.0])
    np.testing.assert_allclose(rd.theory_temperature(rd.md_temperature(T)), T, rtol=1e-15)
    np.testing.assert_allclose(rd.md_temperature(rd.theory_temperature(T)), T, rtol=1e-15)


@pytest.mark.parametrize("convention", wg.CONVENTIONS)
def test_bonds_feel_the_md_temperature(convention):
    # both public readings' bond Boltzmann factor at the mapped T is the MD's exp(-V/T_x)
    rd = wg.reading(convention)
    T_x = 0.197
    assert rd.bond / rd.theory_temperature(T_x) == pytest.approx(1.0 / T_x, rel=1e-15)


def test_measured_sum_wins_only_for_the_summed_reading():
    assert wg.reading("per-dof").theory_temperature(0.2, T_sum=0.41) == 0.41
    assert wg.reading("literal").theory_temperature(0.2, T_sum=0.41) == 0.2
    assert wg.reading("per-dof").theory_temperature(None) is None
    assert wg.reading("per-dof").theory_temperature(None, T_sum=0.41) == 0.41


def test_reading_passes_through():
    rd = wg.reading("per-dof")
    assert wg.reading(rd) is rd and isinstance(rd, wg.Reading)
