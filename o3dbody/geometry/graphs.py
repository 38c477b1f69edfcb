"""Connected components, the one graph operation the stages need: loops of
a section's points, stray clusters of a scan, the pieces of a mesh.

Every labelling here numbers components in the order of their smallest node
(union-find labels *are* the smallest node; scipy's labels come in that
order), so :func:`rank_by_size` breaks ties between equal sizes the same way
whichever produced them.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["components", "sparse_components", "rank_by_size", "cluster_labels"]


def components(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Connected-component labels of an undirected graph (n nodes, edges i-j).

    Vectorized union-find (hook larger root to smaller, then pointer
    jumping): O(log n) numpy rounds, several times cheaper than building a
    scipy sparse graph for the few hundred points of a slab.

    Returns
    -------
    (n,) int64 array
        Each node's label: the smallest node index of its component.
    """
    lab = np.arange(n)
    while True:
        li, lj = lab[i], lab[j]
        diff = li != lj
        if not diff.any():
            return lab
        # A link inside one component stays inside it: drop it.
        i, j, li, lj = i[diff], j[diff], li[diff], lj[diff]
        np.minimum.at(lab, np.maximum(li, lj), np.minimum(li, lj))
        while True:                                   # shortcut to the roots
            nxt = lab[lab]
            if (nxt == lab).all():
                break
            lab = nxt


def sparse_components(graph) -> np.ndarray:
    """Components of a big graph given as a scipy sparse adjacency matrix
    (direction ignored).

    Returns
    -------
    (n,) int64 array
        Labels 0, 1, ... numbered in the order of each component's smallest
        node.
    """
    _, lab = connected_components(graph, directed=True, connection="weak")
    return lab


def rank_by_size(labels: np.ndarray, min_size: int = 1) -> np.ndarray:
    """Relabel components by decreasing size.

    Parameters
    ----------
    labels : (n,) int array
        Non-negative labels, numbered in the order of each component's
        smallest node (as :func:`components` and :func:`sparse_components`
        give them).
    min_size : int
        Components with fewer nodes get -1.

    Returns
    -------
    (n,) int64 array
        0 for the largest component, 1 for the next ...; ties keep the order
        of their smallest nodes.
    """
    counts = np.bincount(labels, minlength=len(labels))
    roots = np.flatnonzero(counts)
    rank = np.argsort(-counts[roots], kind="stable")           # biggest first
    big = rank[counts[roots][rank] >= min_size]
    new = np.full(len(counts), -1, np.int64)
    new[roots[big]] = np.arange(len(big))
    return new[labels]


def cluster_labels(points: np.ndarray, eps: float) -> np.ndarray:
    """Connected components of the eps-neighbourhood graph of points (DBSCAN
    with min_points = 1).

    Parameters
    ----------
    points : (K, d) float array
    eps : float
        Link distance.

    Returns
    -------
    labels : (K,) int64 array
        0 for the largest component, 1 for the next ...
    """
    pairs = cKDTree(points).query_pairs(eps, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs), bool), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return rank_by_size(sparse_components(graph))
