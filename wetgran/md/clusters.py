"""Clusters: connected components of the bridge graph, from the engine's partner table.

A numba union-find over ``bpart`` (each disc's bridge partners, -1 for an empty slot).
Components are labelled 0, 1, ... in the order of their smallest disc index, the labelling
of ``scipy.sparse.csgraph.connected_components`` on the same graph (``tests/test_md_clusters.py``
checks the two agree), at about a fiftieth of its cost for the live panel's 2000 discs
(it colours the discs by cluster every frame; docs/performance-app.md).
"""
from __future__ import annotations

import numpy as np

from .._jit import jit


@jit
def component_labels(bpart: np.ndarray) -> tuple:
    """(labels (N,) int64, sizes (n_clusters,) int64) of the graph whose edges are
    ``i - bpart[i, m]`` for every slot with ``bpart[i, m] >= 0`` (a disc index)."""
    n, slots = bpart.shape
    parent = np.arange(n)
    for i in range(n):
        for m in range(slots):
            j = bpart[i, m]
            if j < 0:
                continue
            a = i                       # roots of i and j, with path halving
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            b = j
            while parent[b] != b:
                parent[b] = parent[parent[b]]
                b = parent[b]
            if a != b:                  # the smaller index becomes the root
                if a < b:
                    parent[b] = a
                else:
                    parent[a] = b
    labels = np.empty(n, np.int64)
    root_label = np.full(n, -1, np.int64)
    nc = 0
    for i in range(n):
        a = i
        while parent[a] != a:
            a = parent[a]
        if root_label[a] < 0:
            root_label[a] = nc
            nc += 1
        labels[i] = root_label[a]
    sizes = np.zeros(nc, np.int64)
    for i in range(n):
        sizes[labels[i]] += 1
    return labels, sizes
