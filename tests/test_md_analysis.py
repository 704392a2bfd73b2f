"""Analysis compute objects (wetgran.md.analysis): they read a configuration and never advance it.

References: exact identities (the mean of a profile's or sub-boxes' packing fraction is the box's
phi; two equal halves give the two-phase cumulant 2/3 exactly; accumulating one configuration
twice leaves g(s) unchanged), the engine's own accessors (Simulation.clusters, g_of_s), and
bitwise equality of a trajectory with and without analysis between its calls.
"""
import hashlib
from types import SimpleNamespace

import numpy as np
import pytest

from wetgran.md import Simulation
from wetgran.md.analysis import Clusters, Hexatic, PairCorrelation, SlabProfile, SubboxDensity
from wetgran.md.coexist import slab_simulation


def _hash(sim) -> str:
    h = hashlib.sha256()
    for k, v in sorted(sim.state().items()):
        h.update(k.encode())
        h.update(np.ascontiguousarray(np.asarray(v)).tobytes())
    return h.hexdigest()


def _wet(seed=4):
    return Simulation(n=100, phi=0.55, temperature=0.2, s_crit=0.07, seed=seed, bridge="constant-force", n_steps=4)


def _all(sim):
    return [Clusters().compute(sim), Hexatic().compute(sim), PairCorrelation(0.3, 30).compute(sim),
            SlabProfile().compute(sim), SubboxDensity((2, 4)).compute(sim)]


def test_compute_leaves_the_state_and_the_trajectory_bitwise_unchanged():
    a, b = _wet(), _wet()
    a.run(time=0.5)
    b.run(time=0.5)
    before = _hash(a)
    objs = _all(a)
    assert _hash(a) == before
    for _ in range(3):
        a.run(time=0.2)
        b.run(time=0.2)
        _all(a)
    assert _hash(a) == _hash(b)
    assert all(isinstance(o.to_dict(), dict) for o in objs)


def test_results_are_read_only_and_need_compute():
    c = Clusters()
    with pytest.raises(AttributeError, match="compute"):
        c.labels
    sim = _wet()
    sim.run(time=1.0)
    c.compute(sim)
    with pytest.raises(ValueError):
        c.labels[0] = 5
    with pytest.raises(AttributeError):
        c.labels = np.zeros(3)


@pytest.mark.kernels          # (Clusters runs the numba union-find)
def test_clusters_and_pair_correlation_agree_with_the_engine_accessors():
    sim = _wet()
    sim.run(time=1.0)
    labels, sizes = sim.clusters()
    c = Clusters().compute(sim)
    assert np.array_equal(c.labels, labels) and np.array_equal(c.sizes, sizes)
    assert c.largest_fraction == sizes.max() / sim.n
    s, g = sim.g_of_s(0.3, 30)
    p = PairCorrelation(0.3, 30).compute(sim)
    assert np.array_equal(p.bin_centers, s) and np.array_equal(p.g, g)
    twice = PairCorrelation(0.3, 30).compute(sim).compute(sim, reset=False)
    assert twice.frames == 2 and np.allclose(twice.g, g, rtol=1e-15, atol=0)


def test_profile_mean_is_the_packing_fraction_and_the_fit_finds_the_slab():
    sim = slab_simulation(n=256, temperature=0.3, s_crit=0.07, aspect=4.0, phi=0.35, seed=1)
    sp = SlabProfile(1.0).compute(sim)
    assert np.mean(sp.phi) == pytest.approx(sim.phi, rel=1e-12)
    f = sp.fit()
    assert f["phi_dense"] > 0.55 and f["phi_gas"] < 0.1 and abs(f["centre"] - sim.box[0] / 2) < 2.0
    sp.compute(sim, reset=False)
    assert sp.frames == 2 and np.mean(sp.phi) == pytest.approx(sim.phi, rel=1e-12)


def test_two_equal_halves_give_the_two_phase_cumulant():
    """All discs in the left half of a 2 x 2 cut: phi_sub = (2 phi, 2 phi, 0, 0), m = +-phi, U = 2/3."""
    rng = np.random.default_rng(0)
    L = 20.0
    y = np.concatenate([rng.uniform(0, L / 2 - 1e-9, 25), rng.uniform(L / 2, L, 25)])
    pos = np.column_stack([rng.uniform(0, L / 2 - 1e-9, 50), y])
    stub = SimpleNamespace(_st=SimpleNamespace(pos=pos, diam=np.ones(50)), box=(L, L))
    sub = SubboxDensity((2,)).compute(stub)
    phi = 50 * np.pi / 4 / L**2
    assert sub.cumulant[0] == pytest.approx(2.0 / 3.0, abs=1e-12) and sub.m2[0] == pytest.approx(phi**2, rel=1e-12)
    assert sub.sizes == [L / 2]


@pytest.mark.parametrize("make, name", [(lambda: PairCorrelation(s_max=-1.0), "s_max"),
                                         (lambda: PairCorrelation(bins=0), "bins"),
                                         (lambda: SlabProfile(bin_width=float("nan")), "bin_width"),
                                         (lambda: SubboxDensity((1, 4)), "divisions")])
def test_bad_parameters_are_refused_by_name(make, name):
    with pytest.raises(ValueError, match=name):
        make()
