"""Clean stage: floor, outliers, flying pixels and stray parts out of a raw cloud.

Point-cloud first. All thresholds derive from one scale, the working voxel
size, itself a fixed fraction of the body's robust extent, so the same code
works in metres, centimetres or millimetres before the units are known.
Filters report what they kept (indices into the raw input), never lose
provenance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .errors import GeometryError, NotHumanError

__all__ = [
    "VOXELS_PER_HEIGHT",
    "CleanCloud",
    "robust_extent",
    "voxel_downsample",
    "segment_floor",
    "remove_outliers",
    "cluster_labels",
    "estimate_outward_normals",
    "clean_cloud",
]

#: Working density: the body's height spans this many voxels (about 5 mm on
#: an adult), fine enough for 1 cm landmarks, coarse enough for speed.
VOXELS_PER_HEIGHT = 360


@dataclass(frozen=True)
class CleanCloud:
    """The cleaned body at working density, in the input's frame and units.

    Attributes
    ----------
    points : (K, 3) float64 array
        Voxel-averaged body points.
    normals : (K, 3) float64 array
        Unit normals oriented outwards.
    voxel : float
        Working voxel size (input units); all thresholds derive from it.
    kept : (R,) int64 array
        Indices of the raw input points kept as body.
    floor_plane : (4,) float64 array or None
        ``a x + b y + c z + d = 0`` with unit normal pointing to the body, when
        a floor was found.
    removed : dict
        Counts of raw points removed per reason.
    """

    points: np.ndarray
    normals: np.ndarray
    voxel: float
    kept: np.ndarray
    floor_plane: np.ndarray | None
    removed: dict = field(default_factory=dict)


def robust_extent(points: np.ndarray) -> float:
    """Largest axis-aligned extent ignoring the outer 0.5 % of points per side."""
    lo, hi = np.percentile(points, [0.5, 99.5], axis=0)
    return float((hi - lo).max())


def voxel_downsample(points: np.ndarray, voxel: float):
    """Average points per voxel.

    Parameters
    ----------
    points : (N, 3) float array
    voxel : float

    Returns
    -------
    centres : (K, 3) float64 array
        Mean of the points in each occupied voxel (sorted by voxel key, so
        deterministic).
    inverse : (N,) int64 array
        Voxel index of every input point.
    """
    keys = np.floor((points - points.min(axis=0)) / voxel).astype(np.int64)
    dims = keys.max(axis=0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    _, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    centres = np.zeros((len(counts), 3))
    for d in range(3):
        centres[:, d] = np.bincount(inverse, weights=points[:, d], minlength=len(counts))
    return centres / counts[:, None], inverse


def segment_floor(points: np.ndarray, voxel: float, seed: int = 0):
    """Find a floor or platform plane under the body.

    Only a large plane at one end of the body counts, with (nearly) all other
    points on one side of it: a flat back or thigh never satisfies both.

    Parameters
    ----------
    points : (K, 3) float array
        Working-density cloud.
    voxel : float

    Returns
    -------
    mask : (K,) bool array
        Points on or beyond the floor.
    plane : (4,) float64 array or None
        Unit normal towards the body, offset.
    """
    import open3d as o3d

    none = np.zeros(len(points), bool), None
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.utility.random.seed(seed)
    try:
        plane, inliers = pcd.segment_plane(distance_threshold=2.5 * voxel, ransac_n=3,
                                           num_iterations=400, probability=0.9999)
    except RuntimeError:
        return none
    inl = np.asarray(inliers, dtype=np.int64)
    if len(inl) < 0.02 * len(points):
        return none
    # Refit on the inliers by least squares: RANSAC's 3-point plane is noisy.
    q = points[inl]
    c = q.mean(axis=0)
    n = np.linalg.svd(q - c, full_matrices=False)[2][2]
    d = (points - c) @ n
    rest = np.abs(d) > 4 * voxel
    if not rest.any():
        return none
    side = np.sign(np.median(d[rest]))
    n, d = n * side, d * side
    # Floor: at the feet end, the whole body above it (a platform's sides may
    # hang a little below), the inliers spanning a wide area. A flat back or
    # thigh fails: the body reaches past it, or not far beyond it.
    height = np.percentile(d, 99.9)
    # Outliers and flying pixels may lie anywhere (a few %); body parts
    # beyond the plane would be many more.
    if height < 0.5 * robust_extent(points) or np.mean(d < -0.1 * height) > 0.05:
        return none
    span = np.ptp(q - c, axis=0)
    if np.sort(span)[-2] < 0.2 * height:
        return none
    sigma = 1.4826 * np.median(np.abs(d[np.abs(d) < 2.5 * voxel]))
    thr = max(3.0 * sigma, 0.6 * voxel)
    mask = d < thr
    return mask, np.append(n, -n @ c)


def remove_outliers(points: np.ndarray, voxel: float) -> np.ndarray:
    """Statistical and radius outlier removal at working density.

    Returns
    -------
    keep : (K,) bool array
    """
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    _, ind = pcd.remove_statistical_outlier(nb_neighbors=16, std_ratio=3.0)
    keep = np.zeros(len(points), bool)
    keep[np.asarray(ind, dtype=np.int64)] = True
    _, ind = pcd.remove_radius_outlier(nb_points=5, radius=2.5 * voxel)
    radius_keep = np.zeros(len(points), bool)
    radius_keep[np.asarray(ind, dtype=np.int64)] = True
    return keep & radius_keep


def cluster_labels(points: np.ndarray, eps: float) -> np.ndarray:
    """Connected components of the eps-neighbourhood graph (DBSCAN with
    min_points = 1), labelled by decreasing size.

    Returns
    -------
    labels : (K,) int64 array
        0 is the largest component.
    """
    tree = cKDTree(points)
    pairs = tree.query_pairs(eps, output_type="ndarray")
    k = len(points)
    graph = coo_matrix((np.ones(len(pairs), bool), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    _, lab = connected_components(graph, directed=False)
    order = np.argsort(-np.bincount(lab), kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[lab]


def estimate_outward_normals(points: np.ndarray, voxel: float,
                             hint: np.ndarray | None = None) -> np.ndarray:
    """PCA normals, flipped to point away from the local interior.

    The local interior is the centroid of the points within a limb-sized
    ball: on the cylinder-like parts of a body it lies inside the surface.

    Parameters
    ----------
    points : (K, 3) float array
    voxel : float
    hint : (K, 3) float array, optional
        Normals the scanner exported; when given they decide the sign.

    Returns
    -------
    (K, 3) float64 array of unit normals
    """
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=4 * voxel, max_nn=24))
    nrm = np.asarray(pcd.normals).copy()
    if hint is not None:
        sign = np.sign(np.einsum("ij,ij->i", nrm, hint))
    else:
        tree = cKDTree(points)
        # ~8 cm on an adult: about a limb's radius.
        _, idx = tree.query(points, k=48, distance_upper_bound=16 * voxel, workers=-1)
        valid = idx < len(points)
        safe = np.where(valid, idx, 0)
        cnt = valid.sum(axis=1)
        cen = (points[safe] * valid[..., None]).sum(axis=1) / cnt[:, None]
        sign = np.sign(np.einsum("ij,ij->i", nrm, points - cen))
    sign[sign == 0] = 1.0
    return nrm * sign[:, None]


def clean_cloud(points: np.ndarray, normals: np.ndarray | None = None,
                seed: int = 0) -> CleanCloud:
    """Clean a raw scan: floor, outliers, flying pixels, stray clusters.

    Parameters
    ----------
    points : (N, 3) float64 array
        Raw points in the input's frame and units.
    normals : (N, 3) float64 array, optional
        Normals from the scanner, used only to orient the estimated ones.
    seed : int
        RANSAC seed (determinism).

    Returns
    -------
    CleanCloud

    Raises
    ------
    GeometryError
        Nothing body-like is left after cleaning.
    NotHumanError
        Two or more people-sized clusters.
    """
    extent = robust_extent(points)
    voxel = extent / VOXELS_PER_HEIGHT
    work, inverse = voxel_downsample(points, voxel)
    removed: dict[str, int] = {}
    alive = np.ones(len(work), bool)

    floor_mask, plane = segment_floor(work, voxel, seed=seed)
    alive &= ~floor_mask
    if plane is not None:
        removed["floor"] = int(floor_mask[inverse].sum())
    idx = np.flatnonzero(alive)
    keep = remove_outliers(work[idx], voxel)
    out_w = np.zeros(len(work), bool)
    out_w[idx[~keep]] = True
    removed["outliers"] = int(out_w[inverse].sum())
    alive &= ~out_w

    idx = np.flatnonzero(alive)
    if len(idx) < 200:
        raise GeometryError("almost nothing is left after removing floor and outliers; "
                            "the input holds no dense body surface")
    lab = cluster_labels(work[idx], 3.0 * voxel)
    sizes = np.bincount(lab)
    if len(sizes) > 1 and sizes[1] > 0.3 * sizes[0]:
        cen = [work[idx[lab == i]].mean(axis=0) for i in (0, 1)]
        if np.linalg.norm(cen[0] - cen[1]) > 0.1 * extent:
            raise NotHumanError("the scan holds two or more separate people-sized objects; "
                                "crop it to one person")
    stray = np.zeros(len(work), bool)
    stray[idx[lab != 0]] = True
    removed["stray_clusters"] = int(stray[inverse].sum())
    alive &= ~stray

    wk = np.flatnonzero(alive)
    body = work[wk]
    hint = None
    if normals is not None:
        hint = np.zeros((len(work), 3))
        np.add.at(hint, inverse, normals)
        hint = hint[wk]
    nrm = estimate_outward_normals(body, voxel, hint)
    kept = np.flatnonzero(alive[inverse])
    return CleanCloud(points=body, normals=nrm, voxel=voxel, kept=kept,
                      floor_plane=plane, removed=removed)
