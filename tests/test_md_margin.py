"""The cell lists' hysteresis margin (``cell_margin``, wetgran.md._kernels._cell_exit): a
bookkeeping choice, so it must change no physics.

References: the same initial state run with and without a margin is the same trajectory up
to round-off over a short window (the physics is exact either way; only the times at which
a disc changes cell differ, and with them where round-off enters), so positions, velocities,
bonds and the pair histogram agree to 1e-9 there; elastic hard discs conserve energy and
momentum exactly (Newton's laws); a disc that rattles across a cell edge is moved back and
forth only without a margin, so the margin has fewer crossings (benchmarks/skin_estimate.py
--margin: 0.39 against 1.08 per disc per time unit at margin 0.15, dry phi = 0.5).
"""
from __future__ import annotations

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md import _kernels as K


def _pair(margin, dry, **kw):
    args = dict(n=600, phi=0.5 if dry else 0.62, temperature=0.5 if dry else 0.2, seed=5, dry=dry,
                free_cooling=dry)
    args.update(kw)
    return Simulation(cell_margin=margin, **args)


def _wrapped(sim):
    Lx, Ly = sim.box
    p = sim._st.pos.copy()
    return np.stack([np.mod(p[:, 0], Lx), np.mod(p[:, 1], Ly)], axis=1)


def _close(a, b, L):
    d = a - b
    d -= np.round(d / np.asarray(L)) * np.asarray(L)
    return np.abs(d).max()


# windows short enough for round-off, which grows by chaos about tenfold per 0.05 time units
# in the dense wet state (1e-14 at t = 0.1, 1e-7 at 1.0, 5e-2 at 1.5, seed 5), to stay below 1e-9
@pytest.mark.parametrize("dry,window", [(True, 1.5), (False, 0.5)])
def test_a_margin_keeps_the_trajectory(dry, window):
    base, wide = _pair(0.0, dry), _pair(0.15, dry)
    assert float(wide._st.fpar[K.F_WX]) >= float(wide._st.diam.max()) + 0.3
    assert int(wide._st.ipar[K.I_NCX]) < int(base._st.ipar[K.I_NCX])
    np.testing.assert_array_equal(base._st.pos, wide._st.pos)
    for sim in (base, wide):
        sim.reset_measurements()
        sim.advance(window)
    ob, ow = base.observables(), wide.observables()
    assert ob["collisions"] > 2000
    assert _close(_wrapped(base), _wrapped(wide), base.box) < 1e-9
    np.testing.assert_allclose(base._st.vel, wide._st.vel, atol=1e-9)
    assert ob["collisions"] == ow["collisions"]
    if not dry:
        for k in ("bridge_formations", "ruptures", "steps_in", "steps_out"):
            assert ob[k] == ow[k], k
        assert sorted(map(tuple, base.bond_pairs())) == sorted(map(tuple, wide.bond_pairs()))
    assert ow["cell_crossings"] < ob["cell_crossings"]
    if dry:   # hysteresis, not only wider cells (which alone would give 1.04 / 1.34 = 0.78 of them)
        assert ow["cell_crossings"] < 0.55 * ob["cell_crossings"], (ow["cell_crossings"], ob["cell_crossings"])


def test_a_margin_conserves_energy_and_momentum_and_keeps_discs_apart():
    sim = Simulation(n=2000, phi=0.5, dry=True, free_cooling=True, seed=3, cell_margin=0.2)
    e0 = sim.kinetic_energy()
    p0 = sim.observables()["momentum"]
    nev = sim.run(events=300_000)
    o = sim.observables()
    assert abs(sim.kinetic_energy() - e0) / e0 / nev < 1e-12
    assert np.allclose(o["momentum"], p0, atol=1e-10)
    assert o["max_overlap"] < 1e-9 and sim.max_overlap() < 1e-9
    # every disc lies within the margin of its cell
    st = sim._st
    sim.advance(0.0)
    wx, wy, m = st.fpar[K.F_WX], st.fpar[K.F_WY], st.fpar[K.F_MARGIN]
    assert m == 0.2
    ncx = int(st.ipar[K.I_NCX])
    cx, cy = st.cell % ncx, st.cell // ncx
    pos = st.pos - st.vel * st.tloc[:, None]       # at the common time (as trajectory.py)
    assert np.all(pos[:, 0] >= cx * wx - m - 1e-9) and np.all(pos[:, 0] <= (cx + 1) * wx + m + 1e-9)
    assert np.all(pos[:, 1] >= cy * wy - m - 1e-9) and np.all(pos[:, 1] <= (cy + 1) * wy + m + 1e-9)


def test_a_margin_keeps_the_pair_histogram():
    base, wide = _pair(0.0, True, n=800), _pair(0.2, True, n=800)
    for sim in (base, wide):
        sim.start_pair_histogram(0.3, 12)
        sim.advance(1.0)
    hb, hw = base.pair_histogram(), wide.pair_histogram()
    assert hb["pair_time"].sum() > 0
    np.testing.assert_allclose(hw["pair_time"], hb["pair_time"], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(hw["crossings"][1:], hb["crossings"][1:])


@pytest.mark.kernels
@pytest.mark.parametrize("bad", [-0.1, 0.6, float("nan"), "x"])
def test_cell_margin_is_checked(bad):
    with pytest.raises(ValueError, match=r"cell_margin.*\[0, 0.5\]"):
        Simulation(n=200, phi=0.3, cell_margin=bad)


@pytest.mark.kernels
def test_a_box_of_few_cells_gets_no_margin():
    sim = Simulation.from_arrays([[1.0, 1.0], [2.5, 2.5]], [[0.3, 0.1], [-0.2, 0.4]], [1.0, 1.0], (3.5, 3.5),
                                 dry=True, cell_margin=0.3)
    assert sim._st.fpar[K.F_MARGIN] == 0.0 and int(sim._st.ipar[K.I_NCX]) == 3
    sim.run(time=20.0)
    assert sim.max_overlap() < 1e-9
