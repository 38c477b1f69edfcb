"""Triangle quality of sweep surfaces."""

from __future__ import annotations

import numpy as np

__all__ = ["min_angles"]


def min_angles(P: np.ndarray) -> np.ndarray:
    """Smallest angle of each triangle, degrees (the sweep's quality measure).

    Parameters
    ----------
    P : (..., 3, 3) float array
        Triangle corners, e.g. ``V[T]`` or ``Vs[:, T]`` for several bodies.

    Returns
    -------
    (...) float64
    """
    P = np.asarray(P, float)
    ang = []
    for i in range(3):
        u = P[..., (i + 1) % 3, :] - P[..., i, :]
        w = P[..., (i + 2) % 3, :] - P[..., i, :]
        c = (u * w).sum(axis=-1) / np.maximum(
            np.linalg.norm(u, axis=-1) * np.linalg.norm(w, axis=-1), 1e-30)
        ang.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.min(ang, axis=0)
