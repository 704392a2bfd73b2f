"""wetgran.md.clusters.component_labels against scipy's connected_components (the reference:
an independent implementation, labelling components in the order of their smallest node,
as the function promises), on random partner tables and on a simulation's own."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst
from hypothesis_counts import examples
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from wetgran.md import Simulation
from wetgran.md.clusters import component_labels


def _scipy(bpart):
    n = bpart.shape[0]
    i, m = np.nonzero(bpart >= 0)
    j = bpart[i, m]
    nc, labels = connected_components(coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n)), directed=False)
    return labels.astype(np.int64), np.bincount(labels, minlength=nc)


def _table(n, edges, slots=6):
    """A symmetric partner table (as the engine keeps it) holding ``edges``."""
    bpart = np.full((n, slots), -1, np.int32)
    fill = np.zeros(n, np.int64)
    for a, b in edges:
        if a == b or b in bpart[a] or fill[a] == slots or fill[b] == slots:
            continue
        bpart[a, fill[a]], bpart[b, fill[b]] = b, a
        fill[a] += 1
        fill[b] += 1
    return bpart


@pytest.mark.kernels
@settings(max_examples=examples(60), deadline=None)
@given(hst.integers(1, 60).flatmap(
    lambda n: hst.tuples(hst.just(n), hst.lists(hst.tuples(hst.integers(0, n - 1), hst.integers(0, n - 1)),
                                                 max_size=3 * n))))
def test_labels_and_sizes_are_scipys(case):
    n, edges = case
    bpart = _table(n, edges)
    labels, sizes = component_labels(bpart)
    ref_labels, ref_sizes = _scipy(bpart)
    assert labels.dtype == np.int64 and sizes.dtype == np.int64
    assert np.array_equal(labels, ref_labels) and np.array_equal(sizes, ref_sizes)


@pytest.mark.kernels
def test_exact_cases():
    # no bonds: every disc its own cluster, in index order
    labels, sizes = component_labels(np.full((4, 3), -1, np.int32))
    assert labels.tolist() == [0, 1, 2, 3] and sizes.tolist() == [1, 1, 1, 1]
    # a chain 3 - 1 - 4 and a pair 0 - 2: labelled by the smallest member (0, then 1)
    labels, sizes = component_labels(_table(5, [(3, 1), (1, 4), (0, 2)]))
    assert labels.tolist() == [0, 1, 0, 1, 1] and sizes.tolist() == [2, 3]


def test_a_simulations_clusters_are_scipys():
    sim = Simulation(n=300, phi=0.6, temperature=0.1, s_crit=0.07, seed=2)
    sim.run(events=20_000)
    bpart = sim._st.bpart
    assert (bpart >= 0).sum() > 100            # bridges formed
    labels, sizes = sim.clusters()
    ref_labels, ref_sizes = _scipy(bpart)
    assert np.array_equal(labels, ref_labels) and np.array_equal(sizes, ref_sizes)
    assert sizes.sum() == sim.n and sizes.max() > 2
