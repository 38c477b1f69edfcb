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

__all__ = ["components", "slab_components", "sparse_components", "rank_by_size",
           "cluster_labels"]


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
        # (count_nonzero, tobytes: the same tests as any() and all() at a
        # fraction of their Python wrappers' cost, which a run pays thousands
        # of times on arrays of a few hundred)
        if not np.count_nonzero(diff):
            return lab
        # A link inside one component stays inside it: drop it.
        i, j, li, lj = i[diff], j[diff], li[diff], lj[diff]
        np.minimum.at(lab, np.maximum(li, lj), np.minimum(li, lj))
        while True:                                   # shortcut to the roots
            nxt = lab[lab]
            if nxt.tobytes() == lab.tobytes():
                break
            lab = nxt


#: A grid cell's forward neighbours (dx, dy) in its 5 x 5 block (the link
#: relation is symmetric: the other half looks back).
_FORWARD = np.array([(0, 1), (0, 2)] + [(dx, dy) for dx in (1, 2) for dy in (-2, -1, 0, 1, 2)])
#: Bits of the point index in :func:`slab_components`' sort keys.
_INDEX_BITS = 24


def slab_components(xy: np.ndarray, slab: np.ndarray, gap: float) -> np.ndarray:
    """Connected components of planar points per slab: two points of one
    slab are linked when ``dx*dx + dy*dy <= gap*gap`` (the test
    ``cKDTree.query_pairs`` applies), labelled as :func:`components` labels.

    A grid of square cells of side ``gap / 1.5`` per slab. Two points of one
    cell are at most 0.943 gap apart, so linked: a cell is connected by
    itself. Points more than two cells apart along an axis are more than
    ``gap`` apart, so only the 12 forward cells of a cell's 5 x 5 block can
    hold its links. The cells' first points are tested against those of
    their neighbours; the neighbouring cells this leaves apart have all
    their point pairs tested. Every link used is one, and every link either
    joins cells already joined or is tested: the components are the link
    graph's. Several times cheaper than a KD-tree's pairs and a union-find
    over them for a section search's slabs (a few hundred points each, a
    dozen neighbours per point).

    Parameters
    ----------
    xy : (M, 2) float array
        Plane coordinates.
    slab : (M,) int array
        Each point's slab (>= 0): points of different slabs are never linked.
    gap : float
        Link distance (> 0).

    Returns
    -------
    (M,) int64 array
        Each point's label: the smallest point index of its component.
    """
    xy = np.asarray(xy, np.float64)
    slab = np.asarray(slab, np.int64)
    n = len(xy)
    if n < 2:
        return np.arange(n, dtype=np.int64)
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    inv = 1.5 / gap
    # two empty rows and columns past the last: a neighbour offset never
    # reaches into the next column's or slab's cells
    x0, x1, y0, y1 = x.min(), x.max(), y.min(), y.max()
    grid = (float(slab.max()) + 1.0) * (float(x1 - x0) * inv + 4.0) * (
        float(y1 - y0) * inv + 4.0)
    if (n >= 1 << _INDEX_BITS or slab.min() < 0 or not np.isfinite(grid)
            or grid >= 2.0 ** (60 - _INDEX_BITS)):
        # too big a grid for the keys: a KD-tree with the slabs set apart
        far = 4.0 * (float(np.abs(xy).max()) + gap)
        pr = cKDTree(np.column_stack([xy, slab * far]), balanced_tree=False,
                     compact_nodes=False).query_pairs(gap, output_type="ndarray")
        return components(n, pr[:, 0], pr[:, 1])
    qx = ((x - x0) * inv).astype(np.int64)
    qy = ((y - y0) * inv).astype(np.int64)
    nx, ny = int(qx.max()) + 3, int(qy.max()) + 3
    base = 2 * ny + 2
    size = (int(slab.max()) + 1) * nx * ny + 2 * base
    key = ((slab * nx + qx) * ny + qy + base) << _INDEX_BITS
    key |= np.arange(n)
    key.sort()                                       # by cell, ties by point index
    order = key & ((1 << _INDEX_BITS) - 1)
    key >>= _INDEX_BITS
    new = np.empty(n + 1, bool)
    new[0] = new[n] = True
    np.not_equal(key[1:], key[:-1], out=new[1:n])
    bounds = new.nonzero()[0]
    starts, counts = bounds[:-1], bounds[1:] - bounds[:-1]
    nc = len(starts)
    cells = key[starts]
    xs, ys = x[order], y[order]
    # each cell's forward neighbours (-1: empty), by a dense table or, for a
    # sparse grid, a binary search
    tgt = cells[:, None] + (_FORWARD[:, 0] * ny + _FORWARD[:, 1])
    if size <= max(1 << 17, 64 * n):
        table = np.full(int(cells[-1]) + base + 1, -1, np.int64)
        table[cells] = np.arange(nc)
        nb = table[tgt]
    else:
        nb = np.searchsorted(cells, tgt)
        nb[cells[np.minimum(nb, nc - 1)] != tgt] = -1
    e = (nb >= 0).ravel().nonzero()[0]
    a, b = e // len(_FORWARD), nb.ravel()[e]         # neighbouring cells a < b
    g2 = gap * gap
    # the cells' first points
    dx = xs[starts[a]] - xs[starts[b]]
    dy = ys[starts[a]] - ys[starts[b]]
    ok = dx * dx + dy * dy <= g2
    lab = components(nc, a[ok], b[ok])
    # every point pair of the neighbouring cells still apart
    c = (lab[a] != lab[b]).nonzero()[0]
    if len(c):
        ra, rb = a[c], b[c]
        cb = counts[rb]
        m = counts[ra] * cb
        cm = np.cumsum(m)
        pp = np.repeat(np.arange(len(c)), m)
        t = np.arange(int(cm[-1])) - (cm - m)[pp]
        i = starts[ra][pp] + t // cb[pp]
        j = starts[rb][pp] + t % cb[pp]
        dx = xs[i] - xs[j]
        dy = ys[i] - ys[j]
        hit = np.zeros(len(c), bool)
        hit[pp[dx * dx + dy * dy <= g2]] = True
        if np.count_nonzero(hit):
            lab = components(nc, lab[ra[hit]], lab[rb[hit]])[lab]
    # a component's label: its smallest point (each cell's first, by the sort)
    low = np.full(nc, n, np.int64)
    np.minimum.at(low, lab, order[starts])
    out = np.empty(n, np.int64)
    out[order] = np.repeat(low[lab], counts)
    return out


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
