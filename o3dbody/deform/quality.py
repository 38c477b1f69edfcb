"""Checks of a deformed sweep surface: girths on its rings, and whether its
mesh is still clean (watertight, not crossing itself, no thin triangles)."""

from __future__ import annotations

import numpy as np

from ..sweep import min_angles

__all__ = ["ring", "ring_girth", "crossing_triangles", "mesh_report", "volume", "stature"]


def ring(sweep, section: int) -> np.ndarray:
    """The ``resolution`` vertices of one section's ring, (N, 3), in column
    order (split ends left out)."""
    ids = np.flatnonzero(np.asarray(sweep.vertex_section) == int(section))
    cols = np.asarray(sweep.vertex_column)[ids]
    first = ids[np.unique(cols, return_index=True)[1]]
    return np.asarray(sweep.vertices)[first]


def ring_girth(sweep, section: int) -> float:
    """Perimeter of a section's ring (closed polygon), metres."""
    R = ring(sweep, section)
    return float(np.linalg.norm(R - np.roll(R, -1, axis=0), axis=1).sum())


def volume(sweep) -> float:
    """Enclosed volume of a closed sweep (divergence theorem), m^3."""
    V, T = np.asarray(sweep.vertices), np.asarray(sweep.triangles)
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def stature(sweep) -> float:
    """Height of the sweep along the internal up axis (Y), metres."""
    y = np.asarray(sweep.vertices)[:, 1]
    return float(y.max() - y.min())


def crossing_triangles(vertices, triangles, near=None) -> np.ndarray:
    """Triangles that intersect another one (Open3D's exact triangle-triangle
    test, :meth:`open3d.geometry.TriangleMesh.get_self_intersecting_triangles`).

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array
    near : (F,) bool array, optional
        Only look near these triangles (those an edit moved): the test runs
        on them and every triangle whose bounding box meets theirs, as a
        crossing between two unmoved triangles was there before. Open3D's
        test compares all pairs, so this is what keeps it fast.

    Returns
    -------
    (F,) bool
    """
    import open3d as o3d

    V, T = np.asarray(vertices, float), np.asarray(triangles, np.int64)
    cand = np.arange(len(T))
    if near is not None:
        near = np.asarray(near, bool)
        if not near.any():
            return np.zeros(len(T), bool)
        P = V[T]
        lo, hi = P.min(axis=1), P.max(axis=1)
        blo, bhi = lo[near].min(axis=0), hi[near].max(axis=0)
        cand = np.flatnonzero(((hi >= blo) & (lo <= bhi)).all(axis=1))
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V),
                                  o3d.utility.Vector3iVector(T[cand]))
    pairs = cand[np.asarray(m.get_self_intersecting_triangles(), np.int64).reshape(-1, 2)]
    if near is not None:
        pairs = pairs[near[pairs].any(axis=1)]          # the pairs a moved triangle is in
    out = np.zeros(len(T), bool)
    out[pairs.ravel()] = True
    return out


def mesh_report(vertices, triangles, thin_deg: float = 10.0, near=None) -> dict:
    """Whether a triangle mesh is clean.

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array
    thin_deg : float
        Triangles whose smallest angle is below this count as thin.
    near : (F,) bool array, optional
        Look for crossings only near these triangles (:func:`crossing_triangles`).

    Returns
    -------
    dict
        ``watertight`` (bool: every edge in two triangles, every vertex's
        fan one disc), ``crossing`` (F,) bool (triangles that intersect
        another one), ``thin`` (F,) bool. Watertight and no crossing is
        Open3D's ``is_watertight``.
    """
    import open3d as o3d

    V, T = np.asarray(vertices, float), np.asarray(triangles, np.int64)
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(T))
    # closed 2-manifold (Open3D's is_watertight also runs its all-pairs
    # crossing test, which `crossing` does, near the moved triangles)
    closed = m.is_edge_manifold(allow_boundary_edges=False) and m.is_vertex_manifold()
    return {"watertight": bool(closed),
            "crossing": crossing_triangles(V, T, near),
            "thin": min_angles(V[T]) < thin_deg}
