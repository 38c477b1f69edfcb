"""A pose of the input that does not depend on how it was placed.

The intake's grids (voxels, floor cells), its subsamples and the frame
search's discrete steps all live in the coordinates they are given, so the
same body rotated, moved or with its points in another order would come out
a few millimetres different, and where a rule picks a level from a flat
profile, centimetres. Cleaning and orienting therefore run in the input's
*canonical* pose: centred on its centroid, turned onto its principal axes
(signs from the third moments, right-handed), points in a fixed order. The
frame found there is mapped back, so that everything leaves in the input's
own frame as before; a rigid motion, a uniform scaling or a reordering of
the input changes the canonical pose only by rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..frame import Frame

__all__ = ["Canonical", "canonical_pose", "point_order"]

# A generic direction to order points by: two points tie on it only when
# they coincide.
_ORDER_KEY = np.array([1.0, 0.318309886, 0.141421356])


@dataclass(frozen=True)
class Canonical:
    """The rigid map ``q = rotation @ (p - centre)`` from input to canonical
    coordinates (input units).

    Attributes
    ----------
    rotation : (3, 3) float64 array, a proper rotation
    centre : (3,) float64 array
    """

    rotation: np.ndarray
    centre: np.ndarray

    def points(self, p: np.ndarray) -> np.ndarray:
        """(N, 3) input points -> canonical."""
        return (np.asarray(p, np.float64) - self.centre) @ self.rotation.T

    def vectors(self, v: np.ndarray) -> np.ndarray:
        """(N, 3) or (3,) input directions -> canonical."""
        return np.asarray(v, np.float64) @ self.rotation.T

    def plane_to_input(self, plane: np.ndarray | None) -> np.ndarray | None:
        """A canonical plane ``n.q + d = 0`` (4,) as the same plane in input
        coordinates."""
        if plane is None:
            return None
        n = plane[:3] @ self.rotation
        return np.r_[n, plane[3] - n @ self.centre]

    def frame_to_input(self, f: Frame, up: np.ndarray | None = None,
                       front: np.ndarray | None = None) -> Frame:
        """A frame found on canonical points, as the same frame of the input.

        ``up`` / ``front``: the input axes the user gave, kept exactly (the
        round trip through the canonical pose would leave them 1e-16 off).
        """
        R = self.rotation
        u = f.up @ R if up is None else np.asarray(up, np.float64)
        fr = f.front @ R if front is None else np.asarray(front, np.float64)
        if up is not None and front is None:
            fr = fr - (fr @ u) * u
            fr = fr / np.linalg.norm(fr)
        elif front is not None and up is None:
            u = u - (u @ fr) * fr
            u = u / np.linalg.norm(u)
        left = np.cross(u, fr) if (up is not None or front is not None) else f.left @ R
        return Frame(up=u, front=fr, left=left, units=f.units,
                     origin=f.origin @ R + self.centre, confidence=f.confidence)


def canonical_pose(points: np.ndarray) -> Canonical:
    """The canonical pose of a point set.

    Parameters
    ----------
    points : (N, 3) float array
        Mesh vertices or scan points, input units.

    Returns
    -------
    Canonical
        Centre: the centroid. Axes: the principal axes, largest variance
        first; the two with the largest third moments signed so that it is
        positive, the third completing a right-handed frame.
    """
    p = np.asarray(points, np.float64)
    c = p.mean(axis=0)
    q = p - c
    _, vecs = np.linalg.eigh(q.T @ q)
    axes = vecs.T[::-1].copy()
    m3 = np.array([np.sum((q @ a) ** 3) for a in axes])
    # The two axes along which the points are most lopsided get the signs;
    # the third follows (right-handed). A mirror-symmetric body (MakeHuman's
    # are exactly) has no third moment across its symmetry plane: rounding
    # alone would pick that sign.
    free = int(np.argmin(np.abs(m3)))
    for i in range(3):
        if i != free and m3[i] < 0:
            axes[i] = -axes[i]
    if np.linalg.det(axes) < 0:
        axes[free] = -axes[free]
    return Canonical(rotation=axes, centre=c)


def point_order(q: np.ndarray) -> np.ndarray:
    """A fixed order of canonical points: by a generic direction (stable, so
    coinciding points keep their input order, which does not matter).

    Parameters
    ----------
    q : (N, 3) float array

    Returns
    -------
    (N,) int64 array
        ``q[order]`` is the ordered set.
    """
    return np.argsort(np.asarray(q) @ _ORDER_KEY, kind="stable")
