"""Clean stage: floor, outliers, flying pixels and stray parts out of a raw cloud.

Point-cloud first. All thresholds derive from one scale, the working voxel
size, itself a fixed fraction of the body's robust extent, so the same code
works in metres, centimetres or millimetres before the units are known.
Filters report what they kept (indices into the raw input), never lose
provenance.

Thresholds (``v`` = working voxel = robust extent / ``VOXELS_PER_HEIGHT``,
about 5 mm on an adult; ``s`` = link scale = ``v``, or the point spacing
when the raw scan is sparser than the voxel grid: max(v, median distance
to the 4th neighbour / 1.2)):

==========================  =============================================
floor RANSAC inlier band     2.5 v (final cut at max(3 sigma, 0.6 v))
floor outline cells          4 v (a cell counts with >= 4 points)
statistical outliers         mean distance to 15 neighbours > max(mean +
                             3 std, 2.5 s)
radius outliers              fewer than 4 neighbours within 2.5 s
clusters                     neighbour links shorter than 3 s
normals                      PCA of the 16 nearest neighbours within 4 v
visibility (orientation)     40 views, z-buffer pixels of 2.5 v, depth
                             tolerance 2 v
==========================  =============================================

The heavy steps run at working density only (about 80 k points for a whole
body, whatever the raw count), and one neighbour query serves the outlier
filters, the clustering and the normal orientation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from ..errors import GeometryError, NotHumanError
from ..geometry.graphs import rank_by_size, sparse_components

__all__ = [
    "VOXELS_PER_HEIGHT",
    "REASONS",
    "CleanCloud",
    "robust_extent",
    "voxel_downsample",
    "segment_floor",
    "remove_outliers",
    "largest_mesh_component",
    "add_voxel_neighbours",
    "estimate_outward_normals",
    "orient_normals_outward",
    "pca_normals",
    "clean_cloud",
    "clean_mesh_samples",
]

#: Working density: the body's height spans this many voxels (about 5 mm on
#: an adult), fine enough for 1 cm landmarks, coarse enough for speed.
VOXELS_PER_HEIGHT = 360

#: Reason codes of :attr:`CleanCloud.reason` (per raw point).
REASONS = {0: "body", 1: "floor", 2: "outliers", 3: "stray_clusters"}

# Neighbours per point of the shared query (the point itself included).
_K = 16
# Raw points beyond which the voxel keys are computed in chunks.
_CHUNK = 1 << 21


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
        Counts of raw points removed per reason ('floor', 'outliers',
        'stray_clusters').
    reason : (N,) int8 array or None
        Per raw input point, why it was dropped (:data:`REASONS`; 0 = kept).
    n_raw : int
        Number of raw input points.
    normal_confidence : (K,) float32 array or None
        Per point, how sure the outward sign is, in [0, 1] (0: decided only
        from neighbours).
    spacing : float
        The link scale (input units): the voxel, or the raw point spacing
        when the scan is sparser than the voxel grid; see :attr:`link`.
    tree : scipy.spatial.cKDTree or None
        A KD-tree over `points` when cleaning built one (later stages reuse
        it instead of building their own), else None.
    """

    points: np.ndarray
    normals: np.ndarray
    voxel: float
    kept: np.ndarray
    floor_plane: np.ndarray | None
    removed: dict = field(default_factory=dict)
    reason: np.ndarray | None = None
    n_raw: int = 0
    normal_confidence: np.ndarray | None = None
    spacing: float = 0.0
    tree: object = field(default=None, repr=False, compare=False)

    @property
    def link(self) -> float:
        """Working point spacing (input units): the voxel, or more on scans
        sparser than the voxel grid. Later stages derive their tolerances
        from it."""
        return self.spacing if self.spacing > 0 else self.voxel


def _stride(n: int, cap: int) -> int:
    return max(1, -(-n // cap))


def robust_extent(points: np.ndarray) -> float:
    """Largest axis-aligned extent ignoring the outer 0.5 % of points per side.

    Above a million points a regular subsample is used (same answer within
    noise, bounded memory).
    """
    sub = points[:: _stride(len(points), 1_000_000)]
    lo, hi = np.percentile(sub, [0.5, 99.5], axis=0)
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
    lo = points.min(axis=0)
    dims = np.floor((points.max(axis=0) - lo) / voxel).astype(np.int64) + 1
    if float(dims[0]) * float(dims[1]) * float(dims[2]) >= 2.0 ** 62:
        raise GeometryError(f"voxel size {voxel:g} is too small for an extent of "
                            f"{np.ptp(points, axis=0).max():g}")
    flat = np.empty(len(points), np.int64)
    for s in range(0, len(points), _CHUNK):
        k = np.floor((points[s:s + _CHUNK] - lo) / voxel).astype(np.int64)
        np.minimum(k, dims - 1, out=k)
        flat[s:s + _CHUNK] = (k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2]
    inverse, counts = _group(flat)
    del flat
    centres = np.empty((len(counts), 3))
    for d in range(3):
        centres[:, d] = np.bincount(inverse, weights=points[:, d], minlength=len(counts))
    return centres / counts[:, None], inverse


def _group(keys: np.ndarray):
    """Group equal integer keys in key order: ``np.unique(keys,
    return_inverse=True, return_counts=True)`` without its slow argsort.

    The point index is packed below the key, so one plain (radix) sort of
    int64 values orders both. Consumes `keys` (overwritten).

    Returns
    -------
    inverse : (N,) int64 array
    counts : (K,) int64 array
    """
    n = len(keys)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if int(keys.max()) + 1 >= (2 ** 62) // n:
        _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
        return inverse.ravel(), counts
    packed = keys
    packed *= n
    packed += np.arange(n, dtype=np.int64)
    packed.sort()
    order = packed % n
    packed //= n
    new = np.empty(n, bool)
    new[0] = True
    np.not_equal(packed[1:], packed[:-1], out=new[1:])
    del packed
    gid = np.cumsum(new)
    gid -= 1
    del new
    inverse = np.empty(n, np.int64)
    inverse[order] = gid
    return inverse, np.bincount(gid)


def segment_floor(points: np.ndarray, voxel: float, seed: int = 0, sample: int = 12_000,
                  screen: np.ndarray | None = None):
    """Find a floor or platform plane under the body.

    RANSAC proposes planes: the largest plane of a regular subsample (at
    most `sample` points), then the largest near each end of each principal
    axis (12 % of its length). Each is refitted by least squares on all its
    inliers and the first accepted only if (nearly) everything
    else lies on one side of it, its inliers span a wide area, and either

    - it is at the feet end of a standing body: the rest varies most along
      the plane's normal, and at least 30 % of the inliers lie
      outside the outline of the feet (the points up to 15 % of the height
      above it) projected onto it, or
    - a body lies on it: it holds at least 10 % of the points and at least
      30 % of them lie outside the outline of the whole body projected
      onto it.

    A flat back, thigh or sole fails: the body reaches past it, not far
    beyond it, or it lies within the body's own outline.

    Parameters
    ----------
    points : (K, 3) float array
        Working-density cloud.
    voxel : float
    seed : int
        RANSAC seed.
    sample : int
        Size of the RANSAC subsample (RANSAC costs points x iterations; the
        tests always run on all points).
    screen : (S, 3) float array, optional
        A regular subsample of `points`: a plane is tested on all points
        only after passing, on it, the tests that do not depend on the point
        density (all but the outlines). Cheap where no floor is expected.

    Returns
    -------
    mask : (K,) bool array
        Points on or beyond the floor.
    plane : (4,) float64 array or None
        Unit normal towards the body, offset.
    """
    sub = points[:: _stride(len(points), sample)]
    # Candidate point sets: the whole cloud (a booth floor is usually its
    # largest plane), then each end of each principal axis (a small platform
    # is only the largest plane near the feet).
    cen = sub.mean(axis=0)
    axes = np.linalg.eigh(np.cov((sub - cen).T))[1].T[::-1]
    subsets = [sub]
    for ax in axes:
        t = (sub - cen) @ ax
        lo, hi = np.percentile(t, [1.0, 99.0])
        subsets += [sub[t < lo + 0.12 * (hi - lo)], sub[t > hi - 0.12 * (hi - lo)]]
    rng = np.random.default_rng(seed)
    for cand in subsets:
        if len(cand) < 50:
            continue
        plane, inliers = ransac_plane(cand, 2.5 * voxel, RANSAC_ITERATIONS, rng)
        if plane is None:
            continue
        if len(inliers) < 0.02 * len(sub):
            continue
        if screen is not None and _accept_floor(screen, plane, voxel, outline=False) is None:
            continue
        found = _accept_floor(points, plane, voxel)
        if found is not None and _flat_under(points, found[0], found[1][:3], voxel):
            return found
    return np.zeros(len(points), bool), None


#: RANSAC draws per candidate point set of :func:`segment_floor`.
RANSAC_ITERATIONS = 400


def ransac_plane(points: np.ndarray, threshold: float, iterations: int,
                 rng: np.random.Generator):
    """The largest plane of a point set: RANSAC over seeded draws of three
    points, the plane with the most points within ``threshold`` (the first
    on ties), refitted by least squares on those.

    Deterministic for a given generator state whatever the machine's thread
    count (Open3D's multi-threaded ``segment_plane`` is not, even seeded).

    Parameters
    ----------
    points : (K, 3) float array
    threshold : float
    iterations : int
    rng : numpy.random.Generator

    Returns
    -------
    plane : (4,) float64 array or None
        Unit normal and offset (``n . p + d = 0``); None when every draw was
        degenerate.
    inliers : (M,) int64 array
    """
    p = np.asarray(points, float)
    draw = rng.integers(0, len(p), size=(iterations, 3))
    a, b, c = p[draw[:, 0]], p[draw[:, 1]], p[draw[:, 2]]
    nrm = np.cross(b - a, c - a)
    ln = np.linalg.norm(nrm, axis=1)
    ok = ln > 1e-12 * max(float(np.ptp(p, axis=0).max()) ** 2, 1e-300)
    if not ok.any():
        return None, np.zeros(0, np.int64)
    nrm, a = nrm[ok] / ln[ok, None], a[ok]
    off = -(nrm * a).sum(axis=1)
    best, best_n = None, -1
    for k in range(0, len(nrm), 64):                 # (64, K) distances at a time
        cnt = (np.abs(p @ nrm[k:k + 64].T + off[k:k + 64]) <= threshold).sum(axis=0)
        i = int(np.argmax(cnt))
        if cnt[i] > best_n:
            best, best_n = k + i, int(cnt[i])
    inl = np.flatnonzero(np.abs(p @ nrm[best] + off[best]) <= threshold)
    q = p[inl]
    cen = q.mean(axis=0)
    n = np.linalg.eigh(np.cov((q - cen).T))[1][:, 0]
    if n @ nrm[best] < 0:
        n = -n
    plane = np.r_[n, -n @ cen]
    return plane, np.flatnonzero(np.abs(p @ plane[:3] + plane[3]) <= threshold)


#: A floor's points are a flat sheet: the median |cos| between the plane's
#: normal and their local surface normals (PCA of their neighbours in the
#: whole cloud) is at least this. A plane that only cuts through the legs
#: (picked by RANSAC among the feet and a few stray outliers) crosses
#: surfaces whose normals lie along it.
FLOOR_FLATNESS = 0.8


def _flat_under(points: np.ndarray, mask: np.ndarray, normal: np.ndarray, voxel: float) -> bool:
    """:data:`FLOOR_FLATNESS` test of a floor candidate's points."""
    on = np.flatnonzero(mask & (np.abs(points @ normal - np.median(points[mask] @ normal))
                                < 2.5 * voxel))
    if len(on) < 10:
        return False
    on = on[:: max(1, len(on) // 2000)]
    _, nb = cKDTree(points).query(points[on], k=12)
    q = points[nb] - points[nb].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", q, q)
    n = np.linalg.eigh(cov)[1][:, :, 0]
    return bool(np.median(np.abs(n @ normal)) >= FLOOR_FLATNESS)


def _accept_floor(points: np.ndarray, plane: np.ndarray, voxel: float, outline: bool = True):
    """The floor tests of :func:`segment_floor` for one RANSAC plane
    (``outline=False``: all but the outline tests, which need full density)."""
    inl = np.abs(points @ plane[:3] + plane[3]) < 2.5 * voxel
    if inl.sum() < 10:
        return None
    # Refit on the inliers by least squares: RANSAC's 3-point plane is noisy.
    q = points[inl]
    c = q.mean(axis=0)
    basis = np.linalg.svd(q - c, full_matrices=False)[2]
    n = basis[2]
    d = (points - c) @ n
    rest = np.abs(d) > 4 * voxel
    if rest.sum() < 10:
        return None
    side = np.sign(np.median(d[rest]))
    n, d = n * side, d * side
    # The whole body on one side (a platform's sides may hang a little below):
    # outliers and flying pixels may lie anywhere (a few %); body parts beyond
    # the plane would be many more.
    height = np.percentile(d, 99.0)
    if height <= 0 or np.mean(d < -0.1 * height) > 0.05:
        return None
    # The inliers span a wide area in both directions (stray outliers in
    # the plane do not stretch it).
    uv = (q - c) @ basis[:2].T
    if (np.percentile(uv, 98, axis=0) - np.percentile(uv, 2, axis=0)).min() < 0.2 * height:
        return None
    above = d > 6 * voxel
    body = points[above]
    cell = 4 * voxel
    # At the feet end of a standing body: the rest is spread most along
    # the plane's normal (a standing body is taller than wide, arms spread
    # or not; a plane along a flank or an arm fails) and the floor reaches
    # beyond the outline of the feet (a sole lies within it).
    feet = above & (d < 0.15 * height)
    standing = (_along_main_axis(body, n)
                and (not outline
                     or _outside_outline(uv, (points[feet] - c) @ basis[:2].T, cell) >= 0.3))
    # Under a body lying on it (or several people): a large share of the
    # points, most of them outside the outline of everything above it.
    if not standing and (len(q) < 0.1 * len(points)
                         or (outline
                             and _outside_outline(uv, (body - c) @ basis[:2].T, cell) < 0.3)):
        return None
    sigma = 1.4826 * np.median(np.abs(d[np.abs(d) < 2.5 * voxel]))
    thr = max(3.0 * sigma, 0.6 * voxel)
    return d < thr, np.append(n, -n @ c)


def _along_main_axis(points: np.ndarray, normal: np.ndarray) -> bool:
    """Whether the points vary along `normal` at least 80 % as much as along
    their principal axis (a standing body over its floor, arms spread or
    not)."""
    if len(points) < 10:
        return False
    c = points - points.mean(axis=0)
    cov = c.T @ c
    return bool(normal @ cov @ normal >= 0.8 * np.linalg.eigvalsh(cov)[-1])


def _dense_cells(uv: np.ndarray, cell: float, lo: np.ndarray, shape) -> np.ndarray:
    """Grid of the cells holding at least 4 of the points (stray flying
    pixels do not count)."""
    ij = ((uv - lo) / cell).astype(np.int64)
    count = np.bincount(ij[:, 0] * shape[1] + ij[:, 1], minlength=int(shape[0] * shape[1]))
    return count.reshape(tuple(shape)) >= 4


def _outside_outline(plane_uv: np.ndarray, body_uv: np.ndarray, cell: float) -> float:
    """Fraction of plane points outside the (dilated) outline of the body
    projected onto the plane (cells of `cell` holding at least 4 points),
    counting only plane points in such dense cells: stray outliers that
    happen to lie in a plane through the feet do not make it a floor."""
    from scipy.ndimage import binary_dilation, binary_fill_holes

    if len(body_uv) == 0:
        return 1.0
    lo = np.minimum(plane_uv.min(axis=0), body_uv.min(axis=0))
    ij_b = ((body_uv - lo) / cell).astype(np.int64)
    ij_p = ((plane_uv - lo) / cell).astype(np.int64)
    shape = np.maximum(ij_b.max(axis=0), ij_p.max(axis=0)) + 1
    if shape[0] * shape[1] > 4_000_000:
        return 0.0
    # Filled: a floor lies outside the body's silhouette, not inside a
    # hollow outline (the cap of a cylinder, the top of a box).
    grid = binary_dilation(binary_fill_holes(_dense_cells(body_uv, cell, lo, shape)),
                           iterations=2)
    dense = _dense_cells(plane_uv, cell, lo, shape)[ij_p[:, 0], ij_p[:, 1]]
    return float(np.mean(~grid[ij_p[:, 0], ij_p[:, 1]] & dense))


def _knn(points: np.ndarray, k: int = _K):
    """k nearest neighbours (the point itself first), distances and indices."""
    tree = cKDTree(points)
    k = min(k, len(points))
    dist, idx = tree.query(points, k=k, workers=-1)
    return dist, idx


def _link_scale(dist: np.ndarray, voxel: float) -> float:
    """The working cloud's point spacing: the voxel, or more when the raw
    scan is sparser than the voxel grid (the median distance to the 4th
    neighbour is about 1.2 voxels on a densely sampled surface)."""
    if dist.shape[1] < 5:
        return voxel
    return voxel * max(1.0, float(np.median(dist[:, 4])) / (1.2 * voxel))


def _outlier_keep(dist: np.ndarray, voxel: float, link: float | None = None) -> np.ndarray:
    """Statistical (mean neighbour distance > max(mean + 3 std, 2.5 link
    scales)) and radius (fewer than 5 points, itself included, within 2.5
    link scales) outlier tests."""
    link = voxel if link is None else link
    mean_d = dist[:, 1:].mean(axis=1)
    # Never below 2.5 link scales: on a clean surface the 3-sigma tail is
    # just creases and folds, not outliers.
    keep = mean_d <= max(mean_d.mean() + 3.0 * mean_d.std(), 2.5 * link)
    if dist.shape[1] >= 5:
        keep &= dist[:, 4] <= 2.5 * link
    else:
        keep[:] = False
    return keep


def remove_outliers(points: np.ndarray, voxel: float) -> np.ndarray:
    """Statistical and radius outlier removal at working density.

    A point is an outlier when the mean distance to its 15 nearest neighbours
    exceeds the cloud's mean by 3 standard deviations (and 2.5 voxels), or
    when fewer than 4 other points lie within ``2.5 * voxel`` (Open3D's
    ``remove_statistical_outlier(16, 3.0)`` and
    ``remove_radius_outlier(5, 2.5 * voxel)``, sharing one KD-tree query).

    Parameters
    ----------
    points : (K, 3) float array
    voxel : float

    Returns
    -------
    keep : (K,) bool array
    """
    dist, _ = _knn(points)
    return _outlier_keep(dist, voxel)


def _knn_components(alive: np.ndarray, dist: np.ndarray, idx: np.ndarray,
                    eps: float) -> np.ndarray:
    """Components of the alive points linked by kNN edges shorter than eps.

    Returns labels of the alive points (in order), 0 = largest.
    """
    from scipy.sparse import csr_matrix

    sub = np.flatnonzero(alive)
    pos = np.full(len(alive), -1, np.int64)
    pos[sub] = np.arange(len(sub))
    d, j = dist[sub, 1:], idx[sub, 1:]
    ok = (d < eps) & alive[j]
    # Row-major boolean indexing keeps the rows grouped: a CSR matrix as is.
    indptr = np.concatenate([[0], np.cumsum(ok.sum(axis=1))])
    graph = csr_matrix((np.ones(int(indptr[-1]), np.int8), pos[j[ok]].astype(np.int32),
                        indptr.astype(np.int32)), shape=(len(sub), len(sub)))
    return rank_by_size(sparse_components(graph))


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    phi = np.arccos(1.0 - 2.0 * i / n)
    theta = np.pi * (1.0 + 5.0 ** 0.5) * i
    return np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]


def _visibility_votes(points: np.ndarray, normals: np.ndarray, voxel: float,
                      n_views: int = 40, pixel: float = 2.5, tol: float = 2.0):
    """Sum over orthographic views from all around of n . view for the views
    in which the point is the frontmost surface (a z-buffer of 2.5-voxel
    pixels, 2-voxel depth tolerance). Outward normals face the viewers that
    see them.

    Returns
    -------
    score : (K,) float64 array
    seen : (K,) int64 array
        Number of views that see the point.
    """
    q = points - points.mean(axis=0)
    score = np.zeros(len(q))
    seen = np.zeros(len(q), np.int64)
    cell = pixel * voxel
    for d in _fibonacci_sphere(n_views):
        a = np.cross(d, [1.0, 0, 0] if abs(d[0]) < 0.9 else [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(d, a)
        u = np.floor(q @ a / cell).astype(np.int64)
        w = np.floor(q @ b / cell).astype(np.int64)
        u -= u.min()
        w -= w.min()
        key = u * (w.max() + 1) + w
        depth = q @ d
        zbuf = np.full(int(key.max()) + 1, -np.inf)
        np.maximum.at(zbuf, key, depth)
        vis = depth >= zbuf[key] - tol * voxel
        score[vis] += normals[vis] @ d
        seen += vis
    return score, seen


def orient_normals_outward(points: np.ndarray, normals: np.ndarray, voxel: float,
                           neighbours: np.ndarray | None = None):
    """Flip unoriented normals to point out of the body.

    Each point votes with the views (40 directions around the body) in
    which it is the frontmost surface: an outward normal faces the viewer.
    Points no view sees (deep in the armpit, between the fingers, inside
    the mouth) and points whose vote is weak take the sign that agrees with
    their confidently oriented neighbours, propagated along the kNN graph.

    Parameters
    ----------
    points : (K, 3) float array
    normals : (K, 3) float array
        Unit normals, arbitrary sign.
    voxel : float
    neighbours : (K, k) int array, optional
        Neighbour indices per point (-1 or K for none); computed if absent.

    Returns
    -------
    normals : (K, 3) float64 array
    confidence : (K,) float32 array
        Mean |n . view| over the views that see the point with the majority
        sign, 0 for points decided from their neighbours.
    """
    k = len(points)
    if neighbours is None:
        _, neighbours = _knn(points, 11)
        neighbours = neighbours[:, 1:]
    nb = np.where((neighbours >= 0) & (neighbours < k), neighbours, k)
    score, seen = _visibility_votes(points, normals, voxel)
    conf = np.where(seen > 0, np.abs(score) / np.maximum(seen, 1), 0.0)
    sign = np.sign(score)
    known = (seen > 0) & (conf > 0.05)
    sign[~known] = 0.0
    # Agreement between neighbouring normals (0 for padding), weighted by
    # how tangential the link is: a neighbour across a thin wall (the other
    # side of a lip, an ear, a finger) sits along the normal, not beside it.
    npad = np.vstack([normals, np.zeros((1, 3))])
    align = np.einsum("ij,ikj->ik", normals, npad[nb])
    ppad = np.vstack([points, points[:1]])
    off = ppad[nb] - points[:, None, :]
    off_n = np.linalg.norm(off, axis=2)
    across = np.abs(np.einsum("ij,ikj->ik", normals, off)) / np.maximum(off_n, 1e-300)
    align *= np.clip(1.0 - across, 0.0, 1.0) ** 2
    for _ in range(200):
        spad = np.append(sign, 0.0)
        vote = (spad[nb] * align).sum(axis=1)
        new = (~known) & (vote != 0)
        if not new.any():
            break
        sign[new] = np.sign(vote[new])
        known |= new
    # A few smoothing sweeps: a point outvoted by its neighbours flips
    # (isolated mistakes where a view saw through a gap in the surface).
    for _ in range(3):
        spad = np.append(sign, 0.0)
        vote = (spad[nb] * align).sum(axis=1)
        flip = (np.sign(vote) == -sign) & (np.abs(vote) > 0.4 * nb.shape[1])
        if not flip.any():
            break
        sign[flip] *= -1.0
        conf[flip] = 0.0
    sign[sign == 0] = 1.0
    return normals * sign[:, None], conf.astype(np.float32)


def estimate_outward_normals(points: np.ndarray, voxel: float,
                             hint: np.ndarray | None = None,
                             neighbours: np.ndarray | None = None) -> np.ndarray:
    """PCA normals, oriented out of the body.

    Parameters
    ----------
    points : (K, 3) float array
    voxel : float
    hint : (K, 3) float array, optional
        Normals the scanner exported; when given they decide the sign.
    neighbours : (K, k) int array, optional
        Neighbour indices per point, the point itself first (-1 for none);
        computed (k = 24) if absent.

    Returns
    -------
    (K, 3) float64 array of unit normals
    """
    return _estimate_outward_normals(points, voxel, hint, neighbours)[0]


def _smallest_eigenvectors(cov: np.ndarray) -> np.ndarray:
    """Unit eigenvector of the smallest eigenvalue of each symmetric 3x3
    matrix (closed form: trigonometric eigenvalues, then the largest cross
    product of two rows of ``A - lambda I``).

    Parameters
    ----------
    cov : (K, 3, 3) float array

    Returns
    -------
    (K, 3) float64 array
    """
    a00, a11, a22 = cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2]
    a01, a02, a12 = cov[:, 0, 1], cov[:, 0, 2], cov[:, 1, 2]
    q = (a00 + a11 + a22) / 3.0
    p1 = a01 ** 2 + a02 ** 2 + a12 ** 2
    p2 = (a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2.0 * p1
    p = np.sqrt(p2 / 6.0)
    ps = np.where(p > 0, p, 1.0)
    b00, b11, b22 = (a00 - q) / ps, (a11 - q) / ps, (a22 - q) / ps
    b01, b02, b12 = a01 / ps, a02 / ps, a12 / ps
    det = (b00 * (b11 * b22 - b12 ** 2) - b01 * (b01 * b22 - b12 * b02)
           + b02 * (b01 * b12 - b11 * b02))
    phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    lam = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    r0 = np.stack([a00 - lam, a01, a02], axis=1)
    r1 = np.stack([a01, a11 - lam, a12], axis=1)
    r2 = np.stack([a02, a12, a22 - lam], axis=1)
    cands = np.stack([np.cross(r0, r1), np.cross(r0, r2), np.cross(r1, r2)], axis=1)
    norms = np.einsum("kci,kci->kc", cands, cands)
    best = np.argmax(norms, axis=1)
    v = cands[np.arange(len(cov)), best]
    n = np.sqrt(norms[np.arange(len(cov)), best])
    out = np.zeros_like(v)
    good = n > 0
    out[good] = v[good] / n[good, None]
    out[~good] = (0.0, 0.0, 1.0)
    return out


def pca_normals(points: np.ndarray, neighbours: np.ndarray,
                weights: np.ndarray | None = None) -> np.ndarray:
    """Unoriented normals: the least-variance direction of each neighbourhood.

    Parameters
    ----------
    points : (K, 3) float array
    neighbours : (K, k) int array
        Indices into ``points`` (the point itself may be included).
    weights : (K, k) float or bool array, optional
        0 drops a neighbour.

    Returns
    -------
    (K, 3) float64 array of unit normals, arbitrary sign
    """
    q = points[neighbours] - points[:, None, :]
    if weights is None:
        weights = np.ones(neighbours.shape)
    w = np.asarray(weights, np.float64)
    ws = np.maximum(w.sum(axis=1), 1e-300)
    m = np.einsum("kn,knj->kj", w, q) / ws[:, None]
    q -= m[:, None, :]
    q *= np.sqrt(w)[..., None]
    cov = np.einsum("kni,knj->kij", q, q)
    return _smallest_eigenvectors(cov)


def _estimate_outward_normals(points, voxel, hint=None, neighbours=None, dist=None):
    if neighbours is None:
        dist, neighbours = _knn(points, 24)
    w = (neighbours >= 0) & (neighbours < len(points))
    if dist is not None:
        w &= dist < 4.0 * voxel
    w[:, 0] = True
    nrm = pca_normals(points, np.where(w, neighbours, 0), w)
    if hint is not None:
        dot = np.einsum("ij,ij->i", nrm, hint)
        sign = np.sign(dot)
        sign[sign == 0] = 1.0
        # A mesh wound inside out (or a scanner exporting inward normals):
        # on a body about 80 % of outward normals point away from the
        # centroid; fewer than half means the hints point in.
        away = np.einsum("ij,ij->i", nrm * sign[:, None], points - points.mean(axis=0)) > 0
        if away.mean() < 0.5:
            sign = -sign
        hn = np.linalg.norm(hint, axis=1)
        conf = np.abs(dot) / np.maximum(hn, 1e-300)
        return nrm * sign[:, None], conf.astype(np.float32)
    return orient_normals_outward(points, nrm, voxel, neighbours[:, 1:11])


def _working_grid(points: np.ndarray):
    """The working voxel and the voxel-averaged cloud.

    Returns
    -------
    extent, voxel : float
    work : (K, 3) float64 array
    inverse : (N,) int64 array
        Voxel index of every raw point.
    """
    extent = robust_extent(points)
    if not extent > 0:
        raise GeometryError("the input's points are (almost) all in one place; "
                            "give a whole-body scan")
    voxel = extent / VOXELS_PER_HEIGHT
    work, inverse = voxel_downsample(points, voxel)
    return extent, voxel, work, inverse


def _voxel_sum(values: np.ndarray, inverse: np.ndarray, k: int) -> np.ndarray:
    """Per-voxel sums of (N, 3) values: (k, 3) float64 array."""
    out = np.empty((k, 3))
    for d in range(3):
        out[:, d] = np.bincount(inverse, weights=values[:, d], minlength=k)
    return out


def clean_cloud(points: np.ndarray, normals: np.ndarray | None = None,
                seed: int = 0) -> CleanCloud:
    """Clean a raw scan: floor, outliers, flying pixels, stray clusters.

    Steps, all at working density (one voxel-averaged point per occupied
    voxel): floor plane (RANSAC), statistical + radius outliers, the largest
    connected cluster as the subject, PCA normals oriented outwards.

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
    extent, voxel, work, inverse = _working_grid(points)
    reason_w = np.zeros(len(work), np.int8)

    floor_mask, plane = segment_floor(work, voxel, seed=seed)
    reason_w[floor_mask] = 1
    idx = np.flatnonzero(~floor_mask)
    if len(idx) < 200:
        raise GeometryError("almost nothing is left after removing the floor; "
                            "the input holds no dense body surface")
    rest = work[idx]
    dist, nbr = _knn(rest)
    link = _link_scale(dist, voxel)
    keep = _outlier_keep(dist, voxel, link)
    reason_w[idx[~keep]] = 2
    if keep.sum() < 200:
        raise GeometryError("almost nothing is left after removing floor and outliers; "
                            "the input holds no dense body surface")
    lab = _knn_components(keep, dist, nbr, 3.0 * link)
    sizes = np.bincount(lab)
    alive_rest = np.flatnonzero(keep)
    if len(sizes) > 1 and sizes[1] > 0.3 * sizes[0]:
        cen = [rest[alive_rest[lab == i]].mean(axis=0) for i in (0, 1)]
        if np.linalg.norm(cen[0] - cen[1]) > 0.1 * extent:
            raise NotHumanError("the scan holds two or more separate people-sized objects; "
                                "crop it to one person")
    body_rest = alive_rest[lab == 0]
    reason_w[idx[alive_rest[lab != 0]]] = 3

    body = rest[body_rest]
    # Neighbours among the body points, from the shared query.
    pos = np.full(len(rest), -1, np.int64)
    pos[body_rest] = np.arange(len(body_rest))
    nb = pos[nbr[body_rest]]
    hint = None if normals is None else _voxel_sum(normals, inverse, len(work))[idx[body_rest]]
    nrm, nconf = _estimate_outward_normals(body, voxel, hint, nb, dist[body_rest])

    reason = reason_w[inverse]
    kept = np.flatnonzero(reason == 0)
    counts = np.bincount(reason, minlength=4)
    removed = {"outliers": int(counts[2]), "stray_clusters": int(counts[3])}
    if plane is not None:
        removed = {"floor": int(counts[1]), **removed}
    return CleanCloud(points=body, normals=nrm, voxel=voxel, kept=kept,
                      floor_plane=plane, removed=removed, reason=reason,
                      n_raw=len(points), normal_confidence=nconf, spacing=link)


# Working points in clean_mesh_samples' RANSAC subsample (a mesh rarely
# has a floor; RANSAC costs points x iterations) and winding check.
#: A mesh piece of at least this share of the largest piece's area ...
SECOND_PIECE_AREA = 0.3
#: ... whose points lie a median of this share of the largest piece's extent
#: away from it (a second person; a garment's shell lies within a few cm).
SECOND_PIECE_APART = 0.05

_MESH_FLOOR_SUB = 1500
_MESH_SUB = 8000


def clean_mesh_samples(points: np.ndarray, face_normals: np.ndarray,
                       seed: int = 0) -> CleanCloud:
    """Clean the points sampled on a mesh (:func:`o3dbody.geometry.sampling.sample_surface`).

    The light version of :func:`clean_cloud`: the samples lie exactly on
    one connected surface, so there are no outliers or stray clusters to
    remove, and the face normals are exact. Steps: working voxel grid as in
    :func:`clean_cloud`; floor/platform search with RANSAC on a smaller
    subsample, each plane screened on a subsample before the tests on all
    points; normals = the mean face normal over each voxel and those of its
    6 face neighbours facing the same way; their sign is the mesh's winding, checked by the visibility
    vote of
    :func:`orient_normals_outward` on a subsample: kept when it agrees,
    flipped when the mesh is wound inside out, and when the winding is
    inconsistent (mixed) the whole :func:`clean_cloud` without the face
    normals runs instead.

    Parameters
    ----------
    points : (N, 3) float64 array
        Surface samples, input frame and units.
    face_normals : (N, 3) float64 array
        Unit normal of each sample's triangle (winding order).
    seed : int
        RANSAC seed (determinism).

    Returns
    -------
    CleanCloud
        ``removed`` counts zero outliers and stray clusters; ``normal_confidence``
        is the mean resultant length of the face normals in each voxel.
    """
    _, voxel, work, inverse = _working_grid(points)
    floor_mask, plane = segment_floor(work, voxel, seed=seed, sample=_MESH_FLOOR_SUB,
                                      screen=work[:: _stride(len(work), _MESH_SUB)])
    if floor_mask.sum() > len(work) - 200:
        raise GeometryError("almost nothing is left after removing the floor; "
                            "the input holds no dense body surface")
    hint = _voxel_sum(face_normals, inverse, len(work))
    conf = np.linalg.norm(hint, axis=1) / np.bincount(inverse, minlength=len(work))
    # Over the voxel and its 6 face neighbours: about the 16-neighbour
    # support of the PCA normals the feature rules were calibrated with.
    hint = add_voxel_neighbours(hint, work, points.min(axis=0), voxel)
    length = np.linalg.norm(hint, axis=1)
    nrm = hint / np.maximum(length, 1e-300)[:, None]
    nrm[length == 0] = (0.0, 0.0, 1.0)
    body = ~floor_mask
    agree = _winding_agreement(work[body], nrm[body], voxel)
    if 0.1 < agree < 0.9:
        # Mixed winding: face normals cancel or lie; estimate them instead.
        return clean_cloud(points, None, seed=seed)
    if agree <= 0.1:  # wound inside out
        nrm = -nrm
    reason = floor_mask.astype(np.int8)[inverse]
    removed = {"outliers": 0, "stray_clusters": 0}
    if plane is not None:
        removed = {"floor": int(np.count_nonzero(reason)), **removed}
    pts = work[body]
    tree = cKDTree(pts, balanced_tree=False)         # faster to build, as fast to query
    # The link scale of clean_cloud, from the 5-neighbour distances of a
    # 5 k subsample (the median hardly moves; mesh samples are dense).
    dist, _ = tree.query(pts[:: _stride(len(pts), 5000)], k=5)
    return CleanCloud(points=pts, normals=nrm[body], voxel=voxel,
                      kept=np.flatnonzero(reason == 0), floor_plane=plane, removed=removed,
                      reason=reason, n_raw=len(points),
                      normal_confidence=conf[body].astype(np.float32),
                      spacing=_link_scale(dist, voxel), tree=tree)


def add_voxel_neighbours(normals: np.ndarray, work: np.ndarray, lo: np.ndarray,
                           voxel: float) -> np.ndarray:
    """Per working point, its (K, 3) normal sum plus those of the occupied
    voxels sharing a face with its voxel (grid origin `lo`, as in
    :func:`voxel_downsample`) that point the same way: the other side of
    a thin part (an ear, a lip, a finger) is left out."""
    ijk = np.floor((work - lo) / voxel).astype(np.int64)
    dims = ijk.max(axis=0) + 2                       # room for the +1 neighbour: no wrap
    key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    order = np.argsort(key, kind="stable")           # voxel_downsample sorted them already
    skey = key[order]
    out = normals.copy()
    for stride in (1, dims[2], dims[1] * dims[2]):   # +z, +y, +x; each pair added both ways
        q = skey + stride
        j = np.minimum(np.searchsorted(skey, q), len(skey) - 1)
        a = np.flatnonzero(skey[j] == q)
        a, b = order[a], order[j[a]]
        na, nb = np.take(normals, a, axis=0), np.take(normals, b, axis=0)
        same = np.einsum("ij,ij->i", na, nb) > 0
        out[a[same]] += nb[same]
        out[b[same]] += na[same]
    return out


def _winding_agreement(points: np.ndarray, normals: np.ndarray, voxel: float) -> float:
    """Share of the points seen from outside whose normal faces the viewers
    (the visibility vote of :func:`orient_normals_outward`, 20 views, on a
    subsample with pixels widened to its spacing): about 1 for a mesh
    wound consistently outwards, 0 inside out, between for mixed winding."""
    step = _stride(len(points), _MESH_SUB)
    score, seen = _visibility_votes(points[::step], normals[::step], voxel, n_views=20,
                                    pixel=2.5 * np.sqrt(step))
    if not (seen > 0).any():
        return 0.5
    return float(np.mean(score[seen > 0] > 0))


def largest_mesh_component(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Triangles of the mesh's largest connected piece (by area; pieces
    sharing a vertex are one); refuse two people.

    Stray parts, props and detached bits (eyes, teeth) are dropped. A second
    piece of at least SECOND_PIECE_AREA of the largest's area whose points
    lie a median SECOND_PIECE_APART of the largest's extent away from it is a
    second person: refused (a garment's shell lies on the body).

    Parameters
    ----------
    vertices : (N, 3) float array
    triangles : (M, 3) int array

    Returns
    -------
    (K, 3) int64 array
        The largest piece's triangles.

    Raises
    ------
    NotHumanError
        Two people-sized pieces apart from each other.
    """
    t = np.asarray(triangles, np.int64)
    n = len(vertices)
    # Pieces = components of the vertex graph (two triangle edges link all
    # three corners); a few ms where Open3D's edge clustering takes 30.
    graph = coo_matrix((np.ones(2 * len(t), np.int8), (t[:, :2].ravel(), t[:, 1:].ravel())),
                       shape=(n, n))
    vlab = sparse_components(graph)
    lab = vlab[t[:, 0]]
    _, cl = np.unique(lab, return_inverse=True)
    cl = cl.ravel()
    if cl.max() == 0:
        return t
    v = np.asarray(vertices, np.float64)
    area = np.bincount(cl, weights=np.linalg.norm(
        np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1))
    order = np.argsort(-area, kind="stable")
    big = t[cl == order[0]]
    bv = v[np.unique(big)]
    tree = None
    for other in order[1:]:
        if area[other] < SECOND_PIECE_AREA * area[order[0]]:
            break
        # A garment or an inner shell hugs the body; a second person beside
        # it (their boxes overlap when arms are out) lies mostly away from it.
        if tree is None:
            tree = cKDTree(bv)
        pts = v[np.unique(t[cl == other])]
        d, _ = tree.query(pts[:: max(1, len(pts) // 2000)], workers=1)
        if np.median(d) > SECOND_PIECE_APART * float(np.ptp(bv, axis=0).max()):
            raise NotHumanError("the mesh holds two or more separate people-sized pieces; "
                                "keep one person in the file")
    return big
