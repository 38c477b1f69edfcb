"""Area-uniform sampling of a triangle mesh: how a mesh input joins the
point-cloud-first pipeline."""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError

__all__ = ["sample_surface"]


def sample_surface(vertices: np.ndarray, triangles: np.ndarray, n: int, seed: int = 0):
    """Sample points uniformly by area on a triangle mesh (deterministic).

    Parameters
    ----------
    vertices : (N, 3) float array
    triangles : (M, 3) int array
    n : int
        Number of samples.
    seed : int

    Returns
    -------
    points : (n, 3) float64 array
    normals : (n, 3) float64 array
        Unit face normals of the sampled triangles (winding order).
    """
    rng = np.random.default_rng(seed)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    area2 = np.linalg.norm(cross, axis=1)
    keep = area2 > 0
    if not keep.any():
        raise GeometryError("mesh has only degenerate (zero-area) triangles")
    cdf = np.cumsum(area2 * keep)
    face = _search_right(cdf, rng.random(n) * cdf[-1])
    face = np.minimum(face, len(triangles) - 1)
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    u, w = 1.0 - s, s * r2
    # u a + v b + w c, in place (the same sums, fewer temporaries); np.take
    # gathers rows several times faster than fancy indexing.
    pts = np.take(a, face, axis=0)
    pts *= u[:, None]
    tmp = np.take(b, face, axis=0)
    tmp *= (s * (1 - r2))[:, None]
    pts += tmp
    tmp = np.take(c, face, axis=0)
    tmp *= w[:, None]
    pts += tmp
    nrm = np.take(cross, face, axis=0)
    nrm /= np.maximum(np.take(area2, face), 1e-300)[:, None]
    return pts, nrm


def _search_right(cdf: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``np.searchsorted(cdf, x, side='right')`` for many unordered `x` in
    [0, cdf[-1]] (`cdf` non-decreasing, positive last value), without its
    cache-missing binary search per query: a table over equal-width buckets
    gives a start at or before each answer, a few vectorized steps finish.
    """
    m = len(cdf)
    width = cdf[-1] / m
    table = np.searchsorted(cdf, np.arange(m + 1) * width, side="right")  # sorted: fast
    # One bucket back: its start lies below x whatever the rounding.
    idx = table[np.clip((x / width).astype(np.int64) - 1, 0, m)]
    todo = np.arange(len(x))
    while len(todo):
        i = idx[todo]
        step = i < m
        step[step] = cdf[i[step]] <= x[todo[step]]
        todo = todo[step]
        idx[todo] += 1
    return idx
