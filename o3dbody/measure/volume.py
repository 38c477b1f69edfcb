"""Whole-body surface area and volume of a closed triangle surface.

    A = sum_f |(b - a) x (c - a)| / 2
    V = sum_f a . (b x c) / 6        (divergence theorem, outward winding)
"""

from __future__ import annotations

import numpy as np

__all__ = ["is_closed", "area_volume"]


def is_closed(triangles: np.ndarray) -> bool:
    """Every edge shared by exactly two triangles (a closed 2-manifold's
    edges; orientation is not checked)."""
    t = np.asarray(triangles, np.int64)
    if len(t) == 0:
        return False
    a = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
    b = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
    k = np.sort(np.minimum(a, b) * (int(t.max()) + 1) + np.maximum(a, b))
    # sorted edge keys in equal pairs, no key thrice: each edge exactly twice
    return bool(len(k) % 2 == 0 and (k[0::2] == k[1::2]).all() and (k[1:-1:2] != k[2::2]).all())


def area_volume(vertices: np.ndarray, triangles: np.ndarray) -> tuple[float, float]:
    """Surface area and enclosed volume (positive for outward winding).

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array

    Returns
    -------
    area, volume : float
        In the vertices' unit squared and cubed.
    """
    v = np.asarray(vertices, float)
    t = np.asarray(triangles, np.int64)
    # (a take: a fancy index of rows costs several times more)
    a, b, c = (v.take(t[:, k], 0) for k in range(3))
    # about the centroid: smaller terms, less cancellation
    used = np.zeros(len(v), bool)
    used[t.ravel()] = True
    o = v[used].mean(axis=0)
    a, b, c = a - o, b - o, c - o
    cr = np.cross(b - a, c - a)
    area = 0.5 * float(np.linalg.norm(cr, axis=1).sum())
    vol = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0
    return area, vol
