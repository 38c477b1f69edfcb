"""What a booth vendor's software makes of a scan: a remeshed, decimated,
open body mesh.

Commercial body scanners deliver a smooth watertight-looking mesh of about
15 k vertices rebuilt from their depth images: surfaces closer than the
rebuild's resolution fuse (the fingers into "mittens", touching inner thighs
into one, hair into the head), and where no sensor saw the body the software
leaves holes (the crown, the soles on the platform, the finger tips).
:func:`booth_remesh` makes such a mesh from a clean body mesh with Open3D's
screened Poisson reconstruction of the body's outside, quadric decimation
and the holes cut by balls, so that o3dbody can be tested on it.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from ..geometry.sampling import sample_surface

__all__ = ["outside_samples", "booth_remesh"]


def outside_samples(vertices: np.ndarray, triangles: np.ndarray, n: int, seed: int = 0):
    """Area-uniform samples of the parts of a mesh's surface that face the
    outside: a sample whose point just off the surface (along its normal) is
    inside the mesh lies on a surface buried in another part (interpenetrating
    thighs, a hair bun pushed into the head) and is dropped.

    Parameters
    ----------
    vertices : (N, 3) float array
    triangles : (M, 3) int array
        A closed mesh, outward winding (pieces may overlap).
    n : int
        Samples drawn before the test.
    seed : int

    Returns
    -------
    points, normals : (K, 3) float64 arrays
    """
    pts, nrm = sample_surface(np.asarray(vertices, float), np.asarray(triangles), n, seed=seed)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(triangles, np.uint32)))
    size = float(np.ptp(vertices, axis=0).max())
    probe = (pts + 1e-3 * size * nrm).astype(np.float32)
    inside = scene.compute_occupancy(o3d.core.Tensor(probe), nsamples=3).numpy() > 0.5
    return pts[~inside], nrm[~inside]


def booth_remesh(vertices: np.ndarray, triangles: np.ndarray, *, target_vertices: int = 15000,
                 depth: int = 8, holes=(), sole_height: float | None = None,
                 samples: int = 400_000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A booth vendor's mesh of a body.

    Parameters
    ----------
    vertices : (N, 3) float array
    triangles : (M, 3) int array
        The body (metres, Y up, soles at y = 0), closed; pieces may overlap
        (their union is rebuilt).
    target_vertices : int
        About this many vertices after decimation.
    depth : int
        Poisson octree depth: at 8 a 2 m body is rebuilt on ~8 mm cells, so
        gaps of a few millimetres (between fingers, touching thighs) close.
    holes : sequence of ((3,) centre, radius)
        Balls whose triangles are removed (unseen regions: crown, finger
        tips).
    sole_height : float, optional
        Remove the downward-facing triangles below this height (the soles
        on the platform).
    samples : int
        Surface samples of the outside fed to the reconstruction.
    seed : int

    Returns
    -------
    vertices : (V, 3) float64 array
    triangles : (F, 3) int64 array
        Outward winding; open where holes were cut.
    """
    pts, nrm = outside_samples(vertices, triangles, samples, seed=seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.normals = o3d.utility.Vector3dVector(nrm)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
            pcd, depth=depth, scale=1.1, linear_fit=False, n_threads=1)
    dens = np.asarray(dens)
    mesh.remove_vertices_by_mask(dens < np.quantile(dens, 0.01))
    # the body is the largest piece (Poisson adds bubbles where it extrapolates)
    lab, cnt, _ = mesh.cluster_connected_triangles()
    lab = np.asarray(lab)
    mesh.remove_triangles_by_mask(lab != int(np.argmax(np.asarray(cnt))))
    mesh.remove_unreferenced_vertices()
    mesh = mesh.simplify_quadric_decimation(target_number_of_triangles=2 * target_vertices)
    mesh.remove_degenerate_triangles()
    mesh.remove_unreferenced_vertices()
    V = np.asarray(mesh.vertices, float)
    T = np.asarray(mesh.triangles, np.int64)
    drop = np.zeros(len(T), bool)
    for centre, radius in holes:
        near = np.linalg.norm(V - np.asarray(centre, float), axis=1) < radius
        drop |= near[T].any(axis=1)
    if sole_height is not None:
        fn = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
        fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-30)
        drop |= (V[T].max(axis=1)[:, 1] < sole_height) & (fn[:, 1] < -0.3)
    T = T[~drop]
    used = np.unique(T)
    remap = np.full(len(V), -1, np.int64)
    remap[used] = np.arange(len(used))
    return V[used], remap[T]
