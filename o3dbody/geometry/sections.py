"""Planar sections of point clouds (approximately) and triangle meshes (exactly).

The feature-point stage (armpits, crotch, neck, joint sections) and the sweep
stage both work on *sections*: the intersection of the body with a plane,
split into closed loops (torso, arms, legs) with their centre, perimeter and
area.

Point path (:class:`PointSlicer`)
    The points within a slab ``|(p - origin) . n| <= thickness / 2`` stand in
    for the exact intersection. Projected onto the plane they form a band one
    or two spacings wide around the true contour; with normals, each point is
    first moved within the plane to where its tangent plane crosses the
    cutting plane, which collapses the band an oblique surface leaves. The
    band is split into loops (:func:`split_loops`: connected components with
    a link distance), each loop is ordered into a closed contour
    (:func:`order_loop`: by angle when star-shaped, else along the boundary of
    the region the loop encloses, else along the longest path of a minimum
    spanning tree) and the ordered contour is smoothed (:func:`smooth_contour`,
    a circular twiced-Gaussian filter, which removes the zig-zag across the
    band without shrinking the loop) before its perimeter, area and centroid
    are measured.

Mesh path (:func:`mesh_section`)
    Every triangle edge is intersected with the plane (vectorized) and the
    segments are chained into closed loops. On-plane vertices are handled by
    symbolic perturbation: a vertex within ``tol`` of the plane counts as
    lying on its positive side and an edge reaching it is cut at the vertex
    itself. So every crossing edge yields exactly one point, every triangle at
    most one segment, and the segments of a closed manifold mesh always chain
    into closed loops, even when the plane passes through vertices, along
    edges or contains whole faces (a face in the plane contributes its
    boundary only if the mesh continues on the negative side).

Many parallel planes reuse one dot product (as trimesh's ``mesh_multiplane``
does): :meth:`PointSlicer.sections_parallel` (and :class:`SectionStack`) sorts
``points @ normal`` once and finds each slab with ``searchsorted``;
:func:`mesh_sections_parallel` sorts the triangles by their lowest corner.

Everything is unit-agnostic: every length tolerance derives from one scale,
the working point ``spacing`` (about 5 mm on an adult at working density):
slab thickness ``THICKNESS_FACTOR * spacing``, loop link distance
``GAP_FACTOR * spacing``, smoothing width ``SMOOTH_FACTOR`` x the band's noise
but at least one spacing; the mesh tolerance is relative to the mesh's size.

In-plane coordinates are ``(u, v)`` with ``u = normalize(n x Az)``, the paper's
principal axis ``Dp = N x Az`` with ``Az = (0, 0, 1)`` (``n x X`` when ``n`` is
parallel to Z), and ``v = n x u``; ``(u, v, n)`` is right-handed, so loops,
which are always returned counter-clockwise in ``(u, v)``, run
counter-clockwise seen from the tip of ``n``. A loop is one closed contour:
a section with a hole (a torso cut along a ring) gives the outer and the
inner contour as two loops.

Examples
--------
>>> slicer = PointSlicer(points, normals)                     # doctest: +SKIP
>>> s = slicer.section(origin=[0, 1.0, 0], normal=[0, 1, 0])  # doctest: +SKIP
>>> len(s.loops), s.loops[0].perimeter                        # doctest: +SKIP
(1, 0.82)
>>> stack = slicer.sections_parallel([0, 1, 0], np.linspace(0.1, 1.6, 200))  # doctest: +SKIP
>>> exact = mesh_section(vertices, triangles, [0, 1.0, 0], [0, 1, 0])       # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import breadth_first_order, depth_first_order, minimum_spanning_tree
from scipy.ndimage import label
from scipy.spatial import ConvexHull, cKDTree

from ..tolerances import (CELL_FACTOR, GAP_FACTOR, MIN_LOOP_POINTS, SMOOTH_FACTOR,  # noqa: F401
                          THICKNESS_FACTOR)
from .graphs import components, rank_by_size, slab_components, sparse_components
from .vectors import as_unit, plane_basis

__all__ = [
    "Loop",
    "Section",
    "PointSlicer",
    "SectionStack",
    "section_basis",
    "plane_distances",
    "tilt_shift",
    "SortedCoordinate",
    "loop_labels",
    "hull_perimeter",
    "slab_centroids",
    "slab_girths",
    "estimate_spacing",
    "split_loops",
    "order_loop",
    "smooth_contour",
    "polygon_properties",
    "mesh_section",
    "mesh_segments",
    "mesh_sections_parallel",
]

# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Loop:
    """One closed contour of a section.

    Attributes
    ----------
    indices : (M,) int64 array
        Indices into the section's points (``Section.points2d``), ordered
        counter-clockwise (in ``(u, v)``) along the closed contour.
    points2d : (M, 2) float64 array
        The ordered contour in plane coordinates. For point sections this is
        the *smoothed* position of ``Section.points2d[indices]`` (see
        :func:`smooth_contour`); for mesh sections the exact intersection.
    points3d : (M, 3) float64 array
        The same contour in 3-D (on the plane).
    centre : (3,) float64 array
        Area centroid of the closed polygon, mapped to 3-D.
    centre2d : (2,) float64 array
    perimeter : float
        Length of the closed polygon.
    area : float
        Polygon (shoelace) area, >= 0.
    max_gap : float
        Longest edge of the closed polygon, closing edge included: much more
        than a spacing means the loop had a hole (e.g. a scanner shadow),
        closed with a straight edge.
    residual : float
        RMS distance of the raw points from the smoothed contour (0 for mesh
        sections): about the band half-width; large values flag a slab that
        grazed a surface nearly parallel to the plane.
    """

    indices: np.ndarray
    points2d: np.ndarray
    points3d: np.ndarray
    centre: np.ndarray
    centre2d: np.ndarray
    perimeter: float
    area: float
    max_gap: float = 0.0
    residual: float = 0.0

    def __len__(self) -> int:
        return len(self.indices)


@dataclass(frozen=True)
class Section:
    """A planar section: the points in (or on) a plane and their loops.

    Attributes
    ----------
    origin : (3,) float64 array
        A point of the plane; in-plane coordinates are relative to it.
    normal : (3,) float64 array
        Unit normal.
    u, v : (3,) float64 arrays
        Orthonormal in-plane basis, ``u = normalize(normal x Az)`` (the
        paper's principal axis, ``normal x X`` if normal is parallel to Z),
        ``v = normal x u``.
    points2d : (K, 2) float64 array
        All slab points (point sections) or intersection points (mesh
        sections), in plane coordinates.
    points3d : (K, 3) float64 array
        The same, projected onto the plane.
    indices : (K,) int64 array
        Indices of those points in the source cloud; -1 for mesh sections.
    normals : (K, 3) float64 array or None
        Source normals of the slab points when the cloud has normals; for
        mesh sections the mean normal of the (up to two) cut triangles.
    loops : tuple of Loop
        Sorted by decreasing area.
    thickness : float
        Slab thickness (0 for exact mesh sections).
    crossings2d : (K, 2) float64 array or None
        Point sections with normals: each slab point moved, within the plane,
        to where its tangent plane crosses the cutting plane (the loops are
        built from these; see :class:`PointSlicer`). None otherwise.
    """

    origin: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    points2d: np.ndarray
    points3d: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None
    loops: tuple
    thickness: float = 0.0
    crossings2d: np.ndarray | None = None

    @property
    def basis(self) -> np.ndarray:
        """(2, 3) rows ``u, v``."""
        return np.stack([self.u, self.v])

    def to_plane(self, p3) -> np.ndarray:
        """3-D points (N, 3) or (3,) -> plane coordinates (N, 2) or (2,).

        Points off the plane are projected orthogonally.
        """
        return (np.asarray(p3, float) - self.origin) @ self.basis.T

    def to_3d(self, p2) -> np.ndarray:
        """Plane coordinates (N, 2) or (2,) -> 3-D points (N, 3) or (3,)."""
        return self.origin + np.asarray(p2, float) @ self.basis

    @property
    def perimeter(self) -> float:
        """Sum of the loops' perimeters."""
        return float(sum(lp.perimeter for lp in self.loops))


# --------------------------------------------------------------------------- geometry helpers


def _point3(origin, name: str = "origin") -> np.ndarray:
    o = np.asarray(origin, dtype=np.float64).reshape(-1)
    if o.shape != (3,) or not np.isfinite(o).all():
        raise ValueError(f"{name} must be a finite 3-vector, got {origin!r}")
    return o


def section_basis(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal and in-plane basis of a cutting plane.

    Parameters
    ----------
    normal : (3,) array_like
        Any non-zero length.

    Returns
    -------
    n, u, v : (3,) float64 arrays
        ``n`` unit; ``u, v`` from :func:`o3dbody.geometry.vectors.plane_basis`
        (``u = normalize(n x Az)``, the paper's principal axis ``Dp = N x
        Az``; ``normalize(n x X)`` when ``n`` is parallel to Z; ``v = n x
        u``). ``(u, v, n)`` is right-handed.
    """
    n = as_unit(normal)
    u, v = plane_basis(n)
    return n, u, v


def _zprops(z: np.ndarray) -> tuple[float, float, complex, float]:
    """Signed area, perimeter, centroid and longest edge of a closed polygon
    given as complex vertices (M,)."""
    zn = np.concatenate((z[1:], z[:1]))
    edges = np.abs(zn - z)
    perimeter = float(edges.sum())
    c0 = z.mean()                                 # shoelace about the mean: less cancellation
    a, b = z - c0, zn - c0
    cross = (a.conj() * b).imag
    area2 = float(cross.sum())
    if abs(area2) <= 1e-12 * perimeter * perimeter:
        return 0.5 * area2, perimeter, complex(c0), float(edges.max(initial=0.0))
    centroid = c0 + ((a + b) * cross).sum() / (3.0 * area2)
    return 0.5 * area2, perimeter, complex(centroid), float(edges.max())


def _as_complex(p2: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(p2, dtype=np.float64).view(np.complex128).reshape(-1)


def _as_real(z: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(z).view(np.float64).reshape(-1, 2)


def polygon_properties(points2d) -> tuple[float, float, np.ndarray]:
    """Signed area, perimeter and area centroid of a closed polygon.

    Parameters
    ----------
    points2d : (M, 2) array_like
        Vertices in order; the closing edge is implied.

    Returns
    -------
    area : float
        Signed shoelace area, > 0 when counter-clockwise.
    perimeter : float
    centroid : (2,) float64 array
        Area centroid; the vertex mean when the area is (near) zero.
    """
    p = np.asarray(points2d, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points2d must have shape (M, 2), got {p.shape}")
    if len(p) == 0:
        return 0.0, 0.0, np.zeros(2)
    area, perimeter, c, _ = _zprops(_as_complex(p))
    return area, perimeter, np.array([c.real, c.imag])


def estimate_spacing(points, k: int = 12, sample: int = 4000, seed: int = 0,
                     tree: cKDTree | None = None) -> float:
    """Surface sample spacing ``1 / sqrt(density)`` of a cloud.

    The density is read from the distance ``r`` to the ``k``-th neighbour
    (``k + 1`` points in a disc of area ``pi r^2``), so the estimate is the
    same for regular (voxel-downsampled) and random (Poisson) samplings; the
    median nearest-neighbour distance is not (it is about half the spacing of
    a random sampling).

    Parameters
    ----------
    points : (N, 3) float array
    k : int
    sample : int
        Points used for the estimate (a seeded random subset).
    seed : int
    tree : cKDTree, optional
        Of ``points``, if already built.

    Returns
    -------
    float
        Median over the sample of ``r_k * sqrt(pi / (k + 1))``.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) <= k:
        raise ValueError(f"points must hold more than k={k} points to estimate the spacing, "
                         f"got {len(p)}")
    tree = cKDTree(p) if tree is None else tree
    rng = np.random.default_rng(seed)
    q = p if len(p) <= sample else p[rng.choice(len(p), sample, replace=False)]
    dist, _ = tree.query(q, k + 1)
    return float(np.median(dist[:, k]) * np.sqrt(np.pi / (k + 1)))


# --------------------------------------------------------------------------- loops of points


def _split(p: np.ndarray, gap: float, min_points: int):
    """Components of ``p`` (K, 2) with link ``gap``, and each component's links.

    Returns a list of ``(indices (M,), links (L, 2) local to the component)``,
    largest component first; components of fewer than ``min_points`` are
    dropped.
    """
    k = len(p)
    if k < max(min_points, 1):
        return []
    pairs = cKDTree(p, balanced_tree=False, compact_nodes=False).query_pairs(
        gap, output_type="ndarray")
    labels = components(k, pairs[:, 0], pairs[:, 1])
    counts = np.bincount(labels)
    big = np.flatnonzero(counts >= min_points)          # labels of kept components
    if len(big) == 0:
        return []
    order = np.argsort(labels, kind="stable")          # grouped by label, ascending within
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    # rank of each point within its component, for local link indices
    local = np.empty(k, dtype=np.int64)
    local[order] = np.arange(k) - np.repeat(starts, counts)
    plab = labels[pairs[:, 0]]
    porder = np.argsort(plab, kind="stable")
    pl = plab[porder]
    pairs = local[pairs[porder]]
    first = np.searchsorted(pl, big, side="left")
    last = np.searchsorted(pl, big, side="right")
    out = [(order[starts[g]:starts[g] + counts[g]].astype(np.int64), pairs[f:e])
           for g, f, e in zip(big.tolist(), first.tolist(), last.tolist())]
    out.sort(key=lambda ge: len(ge[0]), reverse=True)
    return out


def split_loops(points2d, gap: float, min_points: int = MIN_LOOP_POINTS) -> list[np.ndarray]:
    """Connected components of planar points with link distance ``gap``.

    ``cKDTree.query_pairs`` finds the links, a vectorized union-find labels
    the components.

    Parameters
    ----------
    points2d : (K, 2) float array
    gap : float
        Two points closer than ``gap`` belong to the same loop (e.g.
        ``GAP_FACTOR * spacing``).
    min_points : int
        Components with fewer points are dropped as noise.

    Returns
    -------
    list of (M_i,) int64 arrays
        Indices into ``points2d``, ascending, largest component first.
    """
    p = np.asarray(points2d, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points2d must have shape (K, 2), got {p.shape}")
    if not (np.isfinite(gap) and gap > 0):
        raise ValueError(f"gap must be finite and > 0, got {gap!r}")
    return [g for g, _ in _split(p, float(gap), int(min_points))]


def loop_labels(points2d: np.ndarray, gap: float, min_points: int) -> np.ndarray:
    """Loop label of every point of a planar slab (the labelling behind
    :func:`split_loops`).

    Parameters
    ----------
    points2d : (K, 2) float array
    gap : float
        Link distance.
    min_points : int
        Smaller loops are noise.

    Returns
    -------
    (K,) int64 array
        0, 1, ... by decreasing loop size; -1 for points of loops under
        ``min_points``.
    """
    # the KD-tree's link components, on a grid (the same, cheaper)
    p = np.asarray(points2d, dtype=np.float64)
    return rank_by_size(slab_components(p, np.zeros(len(p), np.int64), gap), min_points)


def hull_perimeter(points2d: np.ndarray) -> float:
    """Perimeter of the convex hull of planar points (K, 2): a girth that
    ignores noise and small notches, as a tape measure does. NaN for fewer
    than 4 points or a degenerate (collinear) set."""
    if len(points2d) < 4:
        return float("nan")
    try:
        return float(ConvexHull(points2d).area)
    except Exception:  # degenerate (collinear) slab
        return float("nan")


def slab_centroids(points: np.ndarray, origin: np.ndarray, d: np.ndarray, t0: float, t1: float,
                   width: float, min_points: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Centres of consecutive slabs perpendicular to a limb axis.

    The slabs are ``width`` thick from ``t0`` to ``t1`` along ``d`` (metres
    from ``origin``); each centre is the mean position along ``d`` and, across
    it, the middle of the slab's extent in the plane basis of ``d`` (a scan
    samples the side facing its sensors more densely, which would pull a
    mean).

    Parameters
    ----------
    points : (N, 3) float array
    origin : (3,) float array
    d : (3,) unit axis
    t0, t1, width : float
    min_points : int
        Slabs with fewer points are skipped.

    Returns
    -------
    t : (T,) float64 array
        Slab centres along ``d``.
    centres : (T, 3) float64 array
    """
    t = (points - origin) @ d
    sel = (t >= t0) & (t < t1)
    if not sel.any():
        return np.zeros(0), np.zeros((0, 3))
    b = np.floor((t[sel] - t0) / width).astype(np.int64)
    nb = int(b.max()) + 1
    cnt = np.bincount(b, minlength=nb)
    sums = np.stack([np.bincount(b, points[sel, i], minlength=nb) for i in range(3)], axis=1)
    ok = cnt >= min_points
    tc = t0 + (np.arange(nb) + 0.5) * width
    cen = sums / np.maximum(cnt, 1)[:, None]
    u, v = plane_basis(d)
    q = points[sel] - origin
    mid = []
    for e in (u, v):
        qe = q @ e
        lo, hi = np.full(nb, np.inf), np.full(nb, -np.inf)
        np.minimum.at(lo, b, qe)
        np.maximum.at(hi, b, qe)
        lo[cnt == 0] = hi[cnt == 0] = 0.0
        mid.append(0.5 * (lo + hi))
    tm = (cen - origin) @ d
    cen = origin + tm[:, None] * d + mid[0][:, None] * u + mid[1][:, None] * v
    return tc[ok], cen[ok]


def slab_girths(points: np.ndarray, origin: np.ndarray, d: np.ndarray, ts: np.ndarray,
                thickness: float, radius: float,
                min_coverage: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Convex-hull girth and centroid of slabs perpendicular to a limb axis.

    Parameters
    ----------
    points : (N, 3) float array
    origin : (3,) float array
    d : (3,) unit axis
    ts : (T,) float array
        Slab centres along ``d`` from ``origin``.
    thickness : float
    radius : float
        Only the slab's points within this distance of its median (in the
        plane) count: the other limb segment or the body stay out.
    min_coverage : float
        Share of 16 directions around the slab's centre its points must
        cover: a section a scan saw only part of has a short hull (a false
        narrowest section).

    Returns
    -------
    girth : (T,) float64 array
        NaN where a slab holds fewer than 8 such points or covers too little.
    centroid : (T, 3) float64 array
    """
    u, v = plane_basis(d)
    rel = points - origin
    q2 = np.stack([rel @ u, rel @ v], axis=1)
    along = SortedCoordinate(rel @ d)
    g = np.full(len(ts), np.nan)
    cen = np.full((len(ts), 3), np.nan)
    for i, tt in enumerate(ts):
        sel = along.slab(tt - 0.5 * thickness, tt + 0.5 * thickness, closed=False)
        if len(sel) < 8:
            continue
        q = q2[sel]
        keep = np.linalg.norm(q - np.median(q, axis=0), axis=1) < radius
        if keep.sum() < 8:
            continue
        if min_coverage > 0.0:
            a = q[keep] - q[keep].mean(axis=0)
            bins = (np.floor(np.arctan2(a[:, 1], a[:, 0]) / (np.pi / 8)).astype(np.int64) + 16) % 16
            if len(np.unique(bins)) < min_coverage * 16:
                continue
        g[i] = hull_perimeter(q[keep])
        cen[i] = points[sel[keep]].mean(axis=0)
    return g, cen


def _csr(n: int, rows: np.ndarray, cols: np.ndarray, data: np.ndarray) -> csr_matrix:
    """CSR matrix built directly (scipy's coo -> csr path costs ~5x more)."""
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return csr_matrix((data[order], cols[order].astype(np.int32), indptr), shape=(n, n))


def _star_order(p: np.ndarray, spacing: float) -> np.ndarray | None:
    """Angular order about the mean if the loop is star-shaped about it, else None.

    The points are binned by angle (bins of about two spacings of arc).
    Star-shaped (every ray from the centre crosses the band once, at a
    non-grazing angle) means, in every bin:

    * no radial gap between consecutive radii wider than the loop link
      distance ``GAP_FACTOR * spacing``: a wider gap is a second crossing (a
      notch, a U, a centre outside the loop);
    * a radial spread within ``2.5 spacings + 2 x`` the median spread (the
      band width): a larger one means the contour runs nearly radially,
      where the angle no longer orders the points along it.
    """
    d = _as_complex(p)
    d = d - d.mean()
    r = np.abs(d)
    rmean = float(r.mean())
    if rmean < 2.0 * spacing:
        return None
    ang = np.angle(d)
    nbin = int(min(max(np.pi * rmean / spacing, 8), 720))
    b = ((ang + np.pi) * (nbin / (2 * np.pi))).astype(np.int64)
    by_bin = np.lexsort((r, b))                   # by bin, then by radius
    rs, bs = r[by_bin], b[by_bin]
    new_bin = np.concatenate(([True], bs[1:] != bs[:-1]))
    dr = np.diff(rs)
    if (dr[~new_bin[1:]] > GAP_FACTOR * spacing).any():
        return None
    starts = np.flatnonzero(new_bin)
    spread = rs[np.append(starts[1:], len(rs)) - 1] - rs[starts]
    if spread.max() > 2.5 * spacing + 2.0 * float(np.median(spread)):
        return None
    return np.argsort(ang, kind="stable")


def _angular_order(p: np.ndarray) -> np.ndarray:
    d = _as_complex(p)
    return np.argsort(np.angle(d - d.mean()), kind="stable")


def _grid_nodes(p: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    key = np.floor((p - p.min(axis=0)) / cell).astype(np.int64)
    flat = key[:, 0] * (key[:, 1].max() + 1) + key[:, 1]
    _, inv = np.unique(flat, return_inverse=True)
    inv = inv.ravel()
    cnt = np.bincount(inv)
    nodes = np.stack([np.bincount(inv, p[:, 0]), np.bincount(inv, p[:, 1])], 1) / cnt[:, None]
    return nodes, inv


def _bfs_far(tree: csr_matrix, start: int) -> tuple[int, np.ndarray]:
    order, pred = breadth_first_order(tree, start, directed=True, return_predecessors=True)
    return int(order[-1]), pred


def _spine(nodes: np.ndarray, link: float) -> tuple[np.ndarray, np.ndarray]:
    """Longest path of the Euclidean minimum spanning tree of ``nodes``.

    Returns the path (node indices) and, for every node, the path node its
    branch hangs from (itself for path nodes).
    """
    n = len(nodes)
    pairs = cKDTree(nodes, balanced_tree=False, compact_nodes=False).query_pairs(
        link, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    w = np.sqrt(((nodes[i] - nodes[j]) ** 2).sum(1)) + 1e-300   # 0 would read as "no edge"
    mst = minimum_spanning_tree(_csr(n, i, j, w)).tocoo()
    if mst.nnz < n - 1:
        # link graph disconnected (a gap in the band wider than the link): all pairs
        full = np.sqrt(((nodes[:, None, :] - nodes[None, :, :]) ** 2).sum(-1)) + 1e-300
        np.fill_diagonal(full, 0.0)
        mst = minimum_spanning_tree(full).tocoo()
    r, c = mst.row.astype(np.int64), mst.col.astype(np.int64)
    tree = _csr(n, np.r_[r, c], np.r_[c, r], np.ones(2 * len(r)))
    # double sweep: the farthest node from anywhere ends a longest path (hops)
    a, _ = _bfs_far(tree, 0)
    b, pred = _bfs_far(tree, a)
    path = [b]
    pl = pred.tolist()
    while pl[path[-1]] >= 0:
        path.append(pl[path[-1]])
    path = np.asarray(path[::-1], dtype=np.int64)
    # branch attachment: climb the BFS tree (rooted at a, on the path) to the path
    on = np.zeros(n, bool)
    on[path] = True
    att = np.where(on, np.arange(n), pred)
    while True:
        nxt = np.where(on[att], att, att[att])
        if np.array_equal(nxt, att):
            return path, att
        att = nxt


# Marching squares on a binary image, corners b0 = (i, j), b1 = (i, j+1),
# b2 = (i+1, j+1), b3 = (i+1, j); edges 0 top (b0-b1), 1 right (b1-b2),
# 2 bottom (b3-b2), 3 left (b0-b3). Segments run A -> B with the foreground
# on the same side, so every boundary edge has one successor. Saddles (5, 10)
# join the foreground diagonally (8-connected foreground, 4-connected
# background, as the exterior is flooded).
_MS_A = np.array([-1, 3, 0, 3, 1, 1, 0, 3, 2, 2, 0, 2, 1, 1, 0, -1])
_MS_B = np.array([-1, 0, 1, 1, 2, 0, 2, 2, 3, 0, 3, 1, 3, 0, 3, -1])
_MS_C = np.array([-1, -1, -1, -1, -1, 3, -1, -1, -1, -1, 2, -1, -1, -1, -1, -1])
_MS_D = np.array([-1, -1, -1, -1, -1, 2, -1, -1, -1, -1, 1, -1, -1, -1, -1, -1])


def _boundary(filled: np.ndarray) -> np.ndarray | None:
    """Longest closed boundary of a binary image, as (B, 2) coordinates in
    pixel units (pixel (i, j) at (i, j))."""
    h, w = filled.shape
    f = filled.astype(np.int8)
    case = f[:-1, :-1] | (f[:-1, 1:] << 1) | (f[1:, 1:] << 2) | (f[1:, :-1] << 3)
    ci, cj = np.nonzero((case > 0) & (case < 15))
    if len(ci) == 0:
        return None
    c = case[ci, cj]
    nh = h * (w - 1)
    # global edge ids: horizontal (i, j)-(i, j+1) -> i*(w-1)+j ; vertical -> nh + i*w + j
    eid = np.stack([ci * (w - 1) + cj, nh + ci * w + cj + 1,
                    (ci + 1) * (w - 1) + cj, nh + ci * w + cj])          # (4, n)
    col = np.arange(len(c))
    a, b = eid[_MS_A[c], col], eid[_MS_B[c], col]
    sad = _MS_C[c] >= 0
    if sad.any():
        cs, cols = c[sad], col[sad]
        a = np.concatenate([a, eid[_MS_C[cs], cols]])
        b = np.concatenate([b, eid[_MS_D[cs], cols]])
    # successor permutation on the boundary edges (each is one segment's start)
    order = np.argsort(a)
    a_sorted = a[order]
    nxt = order[np.searchsorted(a_sorted, b)].tolist()       # segment -> next segment
    n = len(nxt)
    best = []
    seen = np.zeros(n, dtype=bool)
    start = 0
    while True:                                 # one cycle per boundary; keep the longest
        cyc = [start]
        k = nxt[start]
        while k != start and len(cyc) <= n:
            cyc.append(k)
            k = nxt[k]
        if len(cyc) > len(best):
            best = cyc
        seen[cyc] = True
        if len(best) * 2 >= n or seen.all():
            break
        start = int(np.argmin(seen))
    e = a[np.asarray(best)]
    horiz = e < nh
    ev = np.where(horiz, e, e - nh)
    ww = np.where(horiz, w - 1, w)
    i, j = ev // ww, ev % ww
    return np.stack([i + np.where(horiz, 0.0, 0.5), j + np.where(horiz, 0.5, 0.0)], 1)


def _raster_spine(p: np.ndarray, links: np.ndarray, gap: float) -> np.ndarray | None:
    """Outer boundary of the filled link graph of a loop, or None if the loop
    encloses nothing (an open arc or a patch).

    The points and the midpoints of their links (<= ``gap``) are drawn into a
    grid of cell ``gap / 2``, so linked points fall in 8-adjacent cells and
    the drawn band is a barrier to a 4-connected flood of the exterior; the
    rest is the region the loop encloses, whose boundary is a simple closed
    curve even where the band has blobs (the slab grazing the surface at an
    armpit or under the chin) or junctions.
    """
    cell = 0.5 * gap
    lo = p.min(axis=0) - 1.5 * cell             # >= 1 empty pixel all around
    q = (p - lo) / cell
    if len(links):
        q = np.concatenate([q, 0.5 * (q[links[:, 0]] + q[links[:, 1]])])
    ij = q.astype(np.int64)
    img = np.zeros(ij.max(axis=0) + 2, dtype=bool)
    img[ij[:, 0], ij[:, 1]] = True
    lab, _ = label(~img)                        # 4-connected background pieces
    filled = lab != lab[0, 0]                   # all but the exterior
    if np.count_nonzero(filled) - np.count_nonzero(img) < 4:      # encloses nothing
        return None
    bnd = _boundary(filled)
    if bnd is None or len(bnd) < 8:
        return None
    return lo + (bnd + 0.5) * cell              # pixel (i, j) is centred at (i + 0.5, j + 0.5)


def _project_order(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Sort points by their parameter along the closed polyline ``s`` (S, 2).

    The parameter is the nearest vertex's index plus the offset along the
    vertex's central tangent, in vertex steps: unlike closest-point
    projection onto the segments it has no ties in the wedges outside convex
    corners, so the points come out monotone along the contour.
    """
    # smooth the spine (the raster boundary is a staircase)
    for _ in range(2):
        s = 0.25 * (np.roll(s, 1, 0) + 2.0 * s + np.roll(s, -1, 0))
    tang = np.roll(s, -1, 0) - np.roll(s, 1, 0)
    step2 = np.maximum((tang * tang).sum(1), 1e-300)
    _, j = cKDTree(s, balanced_tree=False, compact_nodes=False).query(p)
    t = j + 2.0 * ((p - s[j]) * tang[j]).sum(1) / step2[j]
    return np.argsort(t, kind="stable")


def _seg_project(p, a, b):
    ab = b - a
    ab2 = (ab * ab).sum(1)
    t = np.clip(((p - a) * ab).sum(1) / np.where(ab2 > 0, ab2, 1.0), 0.0, 1.0)
    r = p - a - t[:, None] * ab
    return t, (r * r).sum(1)


def _spine_order(p: np.ndarray, spacing: float) -> np.ndarray:
    """Open arcs and patches: points averaged per cell into nodes, sorted by
    their projection on the longest path of the nodes' minimum spanning tree
    (a sampled arc's spanning tree is the arc plus short spurs across the
    band; a spur's points take the parameter of the path node it hangs from,
    refined on the two path segments there)."""
    nodes, inv = _grid_nodes(p, CELL_FACTOR * spacing)
    if len(nodes) < 5:
        return _angular_order(p)
    path, att = _spine(nodes, 2.5 * CELL_FACTOR * spacing)
    if len(path) < 4:
        return _angular_order(p)
    pos = np.full(len(nodes), -1, dtype=np.int64)
    pos[path] = np.arange(len(path))
    # closed spine, lightly smoothed (the longest path zig-zags across the band)
    s = nodes[path]
    s = (np.roll(s, 1, 0) + 2.0 * s + np.roll(s, -1, 0)) / 4.0
    ns = len(s)
    j = pos[att[inv]]
    here, nxt, prv = s[j], s[(j + 1) % ns], s[(j - 1) % ns]
    t_f, d_f = _seg_project(p, here, nxt)
    t_b, d_b = _seg_project(p, here, prv)
    t = np.where(d_f <= d_b, j + t_f, j - t_b)
    return np.argsort(t, kind="stable")


def _star_boundary(s: np.ndarray, c: complex, spacing: float) -> bool:
    """Whether the closed curve ``s`` (S, 2) winds monotonically about ``c``
    (backtracking by less than a spacing of arc), i.e. is star-shaped about it."""
    d = _as_complex(s) - c
    r = np.abs(d)
    if r.min() < spacing:
        return False
    step = np.angle(np.concatenate((d[1:], d[:1])) / d)          # signed turn per edge
    total = step.sum()
    if abs(abs(total) - 2 * np.pi) > 0.5:                        # c outside the curve
        return False
    theta = np.cumsum(step * np.sign(total))
    back = (np.maximum.accumulate(theta) - theta) * r
    return bool(back.max() < spacing)


def _order(p: np.ndarray, spacing: float,
           links: np.ndarray | None = None) -> tuple[np.ndarray, str]:
    """Order band points along their loop; also how: 'angle', 'boundary' or
    'tree'.

    1. star-shaped band (cheap test): by angle about the mean;
    2. else, if the loop encloses a region (raster fill): by angle if that
       region's boundary is star-shaped about the mean (a wide or sparse band
       fails test 1 but not this one), else by projection onto the boundary;
    3. else (an open arc, a patch): along the longest path of the MST.
    """
    if len(p) < 4:
        return _angular_order(p), "angle"
    order = _star_order(p, spacing)
    if order is not None:
        return order, "angle"
    gap = GAP_FACTOR * spacing
    if links is None:
        links = cKDTree(p).query_pairs(gap, output_type="ndarray")
    s = _raster_spine(p, links, gap)
    if s is None:
        return _spine_order(p, spacing), "tree"
    if _star_boundary(s, complex(*p.mean(axis=0)), spacing):
        return _angular_order(p), "boundary"
    return _project_order(p, s), "boundary"


def _ordered(p: np.ndarray, spacing: float, links: np.ndarray | None):
    """Order, rotated to start after the hole if the loop is an open arc,
    the ordered points (complex) and whether the loop is closed.

    A hole in the data (e.g. a scanner shadow) splits no component but
    leaves an arc: a loop ordered along a tree (it encloses nothing) ends
    where the last step is longer than the link distance; an angularly
    ordered one has an empty sector wider than twice the link distance at
    its mean radius. A loop that encloses a region is closed.
    """
    order, how = _order(p, spacing, links)
    z = _as_complex(p[order])
    gap = GAP_FACTOR * spacing
    if how == "boundary":
        return order, z, True
    nxt = np.concatenate((z[1:], z[:1]))
    if how == "tree":
        steps = np.abs(nxt - z)
        k = int(np.argmax(steps))
        hole = steps[k] > gap
    else:
        d = z - z.mean()
        turn = np.angle(np.concatenate((d[1:], d[:1])) / d) % (2 * np.pi)
        k = int(np.argmax(turn))
        hole = turn[k] * np.abs(d).mean() > 2.0 * gap
    if not hole:
        return order, z, True
    return np.roll(order, -(k + 1)), np.roll(z, -(k + 1)), False


def order_loop(points2d, spacing: float | None = None) -> np.ndarray:
    """Order the points of one loop into a closed contour.

    Works on the band of slab points of a noisy scan (1-2 spacings wide) and
    on non-star-shaped loops (a torso with the arms joined, the crotch, a
    U-shape, a bean):

    1. Star-shaped about the points' mean: sorted by angle. The cheap test
       bins the points by angle (about two spacings of arc per bin) and asks
       for one radial cluster per bin (no radial gap wider than the link
       distance ``GAP_FACTOR * spacing``, no spread beyond the band width).
    2. Otherwise the points and the midpoints of their links are drawn into a
       grid of cell ``GAP_FACTOR * spacing / 2`` and the exterior is flooded;
       if the loop encloses a region, its boundary (marching squares) is a
       simple closed curve even through blobs and junctions (the slab grazing
       the surface at an armpit, under the chin). If that boundary winds
       monotonically about the mean (a wide or sparse band that failed the
       cheap test) the points are sorted by angle, else by their parameter
       along the boundary (nearest boundary vertex plus the offset along its
       tangent).
    3. A loop that encloses nothing (an open arc: a hole in the data; a
       patch): points averaged per grid cell of ``CELL_FACTOR * spacing``,
       sorted along the longest path of the cells' Euclidean minimum spanning
       tree. An open arc starts after its hole.

    Parameters
    ----------
    points2d : (M, 2) float array
        One component (see :func:`split_loops`).
    spacing : float, optional
        Working point spacing; default: estimated from the points (twice the
        median nearest-neighbour distance in the plane).

    Returns
    -------
    (M,) int64 array
        Permutation of ``range(M)``, counter-clockwise (positive signed area).

    Notes
    -----
    Notches (e.g. between an arm and the torso) narrower than about the link
    distance are bridged; a loop with a hole in the data is closed across the
    hole by a straight edge. The raw ordered polygon zig-zags across the
    band: smooth it (:func:`smooth_contour`) before measuring it.
    """
    p = np.asarray(points2d, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points2d must have shape (M, 2), got {p.shape}")
    if len(p) < 3:
        return np.arange(len(p), dtype=np.int64)
    if spacing is None:
        spacing = 2.0 * float(np.median(cKDTree(p).query(p, 2)[0][:, 1]))
    if not (np.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be finite and > 0, got {spacing!r}")
    order, z, _ = _ordered(p, float(spacing), None)
    if _zprops(z)[0] < 0:
        order = order[::-1]
    return order.astype(np.int64)


_KERNELS: dict = {}


def _kernel(sigma: float) -> np.ndarray:
    """Twiced Gaussian ``2 g - g * g`` (odd length), sigma in samples (cached
    on a 1/8 sample grid)."""
    key = round(sigma * 8)
    ker = _KERNELS.get(key)
    if ker is None:
        s = key / 8.0
        h = int(np.ceil(3.0 * s))
        k = np.arange(-h, h + 1, dtype=np.float64)
        g = np.exp(-0.5 * (k / s) ** 2)
        g /= g.sum()
        ker = -np.convolve(g, g)
        ker[h:3 * h + 1] += 2.0 * g
        if len(_KERNELS) < 4096:
            _KERNELS[key] = ker
    return ker


def _pad(x: np.ndarray, h: int, closed: bool, odd: bool) -> np.ndarray:
    """Pad a sequence by ``h`` at both ends: circularly for a closed contour,
    by reflection for an open one (odd reflection keeps the ends' position
    and slope; even for weights)."""
    if closed:
        return np.concatenate((x[len(x) - h:], x, x[:h]))
    if odd:
        return np.concatenate((2 * x[0] - x[h:0:-1], x, 2 * x[-1] - x[-2:-h - 2:-1]))
    return np.concatenate((x[h:0:-1], x, x[-2:-h - 2:-1]))


def _zsmooth(z: np.ndarray, sigma: float, closed: bool = True,
             w: np.ndarray | None = None) -> np.ndarray:
    """Twiced-Gaussian smoothing of complex samples ``z`` (M,), sigma in
    samples (capped at M / 8).

    Unweighted: one convolution with ``2 g - g * g``. With weights ``w``
    (M,): Tukey's twicing ``S(z) + S(z - S(z))`` of the normalized
    convolution ``S(x) = g * (w x) / g * w``. Complex samples filter u and v
    in one call; the kernels are symmetric, so convolution is correlation.
    """
    m = len(z)
    sigma = min(float(sigma), m / 8.0)
    if sigma < 0.5 or m < 5:
        return z.copy()
    if w is None:
        ker = _kernel(sigma)
        h = len(ker) // 2
        if h >= m - 1:                      # too short to pad (a speck of 5-7 points)
            return z.copy()
        return np.convolve(_pad(z, h, closed, True), ker, mode="valid")
    h = int(np.ceil(3.0 * sigma))
    g = np.exp(-0.5 * (np.arange(-h, h + 1) / sigma) ** 2)
    wp = _pad(w, h, closed, False)
    den = np.convolve(wp, g, mode="valid")
    den = np.maximum(den, 1e-12 * den.max())
    s1 = np.convolve(_pad(z, h, closed, True) * wp, g, mode="valid") / den
    return s1 + np.convolve(_pad(z - s1, h, closed, False) * wp, g, mode="valid") / den


def smooth_contour(points2d, sigma: float) -> np.ndarray:
    """Shrink-free low-pass smoothing of a closed contour.

    Circular convolution with a *twiced* Gaussian, ``2 G - G * G`` (Tukey's
    twicing: smooth, then add back the smoothed residual). A plain Gaussian
    of arc width ``s`` shrinks a circle of radius ``R`` by ``s**2 / (2 R**2)``
    (2 % on a 25 mm wrist with ``s`` = 5 mm); the twiced one passes low
    frequencies to fourth order (gain ``1 - (s / R)**4 / 4``: 0.04 %) while
    it still removes the zig-zag across the band that would otherwise
    inflate the perimeter.

    Parameters
    ----------
    points2d : (M, 2) float array
        Ordered closed contour.
    sigma : float
        Gaussian width in samples (points), capped at ``M / 8``; below 0.5
        nothing is done.

    Returns
    -------
    (M, 2) float64 array
    """
    p = np.asarray(points2d, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points2d must have shape (M, 2), got {p.shape}")
    return _as_real(_zsmooth(_as_complex(p), sigma)).copy()


def _zresidual(z: np.ndarray, zs: np.ndarray) -> tuple[float, float]:
    """RMS distance of raw samples ``z`` from the smooth closed contour
    ``zs``, along its normal (tangential jitter along the contour is
    harmless), and the length of ``zs``."""
    dz = np.concatenate((zs[1:], zs[:1])) - zs               # edge i -> i+1
    t = dz + np.concatenate((dz[-1:], dz[:-1]))              # central tangent
    num = (t.conj() * (z - zs)).imag
    t2 = (t * t.conj()).real
    return (float(np.sqrt(np.mean(num * num / np.maximum(t2, 1e-300)))),
            float(np.abs(dz).sum()))


def _make_loop(indices: np.ndarray, z: np.ndarray, residual: float,
               origin: np.ndarray, basis: np.ndarray) -> Loop | None:
    if len(indices) < 3:
        return None
    area, perimeter, c, max_gap = _zprops(z)
    if perimeter <= 0:
        return None
    if area < 0:                              # counter-clockwise in (u, v)
        indices, z = indices[::-1], z[::-1]
    p2 = _as_real(z)
    c2 = np.array([c.real, c.imag])
    return Loop(indices=np.ascontiguousarray(indices, dtype=np.int64), points2d=p2,
                points3d=origin + p2 @ basis, centre=origin + c2 @ basis, centre2d=c2,
                perimeter=perimeter, area=abs(area), max_gap=max_gap, residual=residual)


def _point_loop(p2: np.ndarray, comp: np.ndarray, spacing: float, origin, basis,
                links: np.ndarray | None = None, weights: np.ndarray | None = None) -> Loop | None:
    pc = p2[comp]
    order, z, closed = _ordered(pc, spacing, links)
    m = len(z)
    # a light first smoothing gives the band's noise across the contour and
    # the contour length (samples per unit of arc)
    noise, length = _zresidual(z, _zsmooth(z, 1.5, closed))
    per_len = m / max(length, 1e-300)
    # the perimeter inflation of a residual of RMS e smoothed over L falls
    # fast with L / e, so L follows the noise: SMOOTH_FACTOR * e, never below
    # one spacing (no noise: the voxel grid's jitter) and never above a
    # quarter of the loop's equivalent radius (the twiced kernel then shrinks
    # a circle by < 0.1 %)
    s_len = min(max(SMOOTH_FACTOR * noise, spacing), length / (2.0 * np.pi * 4.0))
    zs = _zsmooth(z, s_len * per_len, closed, None if weights is None else weights[comp[order]])
    return _make_loop(comp[order], zs, _zresidual(z, zs)[0], origin, basis)


# --------------------------------------------------------------------------- point slicer


def _region_indices(region, n: int) -> np.ndarray | None:
    if region is None:
        return None
    r = np.asarray(region)
    if r.dtype == bool:
        if r.shape != (n,):
            raise ValueError(f"region as a mask must have shape ({n},), got {r.shape}")
        return np.flatnonzero(r)
    if r.ndim != 1 or (r.size and not np.issubdtype(r.dtype, np.integer)):
        raise ValueError("region must be an (N,) bool mask or a 1-D integer index array")
    r = r.astype(np.int64)
    if r.size and (r.min() < 0 or r.max() >= n):
        raise ValueError(f"region indices must lie in [0, {n}), got [{r.min()}, {r.max()}]")
    return r


class PointSlicer:
    """Sections of one point cloud.

    Parameters
    ----------
    points : (N, 3) float array
        The cloud (internal frame; any unit works, every tolerance derives
        from ``spacing``).
    normals : (N, 3) float array, optional
        Unit-normalized and carried into :attr:`Section.normals`; with
        ``tilt_correction`` they also sharpen the loops (see below).
    spacing : float, optional
        Working point spacing. Default :func:`estimate_spacing`: ``1 /
        sqrt(surface density)`` from the 12th-neighbour distance (about 0.8
        voxel on a voxel-averaged cloud, ~4 mm at the 5 mm working voxel; the
        median nearest-neighbour distance would halve on random samples).
    thickness : float, optional
        Default slab thickness, ``THICKNESS_FACTOR * spacing`` (2 spacings:
        2-3 points per spacing of contour, enough that loops do not break
        and that smoothing can average the noise).
    gap : float, optional
        Loop link distance, ``GAP_FACTOR * spacing`` (2.5 spacings): loops
        closer than this merge (an arm touching the torso, thighs touching).
    min_points : int
        Smaller components are noise, not loops.
    tilt_correction : bool
        With normals, move each slab point within the plane to where its
        tangent plane crosses the cutting plane before building the loops
        (:attr:`Section.crossings2d`): the band an oblique surface leaves in
        a slab (``thickness * cot(angle)`` wide) collapses onto the contour.

    Attributes
    ----------
    points, normals, spacing, thickness, gap, min_points, tilt_correction
    tree : cKDTree
        Of ``points``, built once, on first use (the default spacing uses it).

    Notes
    -----
    Slabs are selected with one dot product over float32 coordinate columns
    (~0.1 ms for 70k points, faster than any KD-tree query for a plane);
    many parallel planes share one sorted dot product (:meth:`stack`).
    """

    def __init__(self, points, normals=None, spacing: float | None = None, *,
                 thickness: float | None = None, gap: float | None = None,
                 min_points: int = MIN_LOOP_POINTS, tilt_correction: bool = True):
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points must have shape (N, 3), got {p.shape}")
        if not np.isfinite(p).all():
            raise ValueError("points must be finite (no NaN/inf)")
        if normals is not None:
            normals = np.array(normals, dtype=np.float64)
            if normals.shape != p.shape:
                raise ValueError(f"normals must have the shape of points {p.shape}, "
                                 f"got {normals.shape}")
            if not np.isfinite(normals).all():
                raise ValueError("normals must be finite (no NaN/inf)")
            length = np.sqrt((normals * normals).sum(1))
            normals /= np.where(length > 0, length, 1.0)[:, None]      # zero normals stay zero
        self.points = p
        self.normals = normals
        self._tree = None
        # slab selection runs on float32 columns: half the memory traffic of
        # float64 (relative error 1e-7 of the coordinates, far below any slab)
        self._cols = np.ascontiguousarray(p.T, dtype=np.float32)
        if spacing is None:
            spacing = estimate_spacing(p, tree=self.tree)
        if not (np.isfinite(spacing) and spacing > 0):
            raise ValueError(f"spacing must be finite and > 0, got {spacing!r}")
        self.spacing = float(spacing)
        self.thickness = float(THICKNESS_FACTOR * self.spacing if thickness is None else thickness)
        self.gap = float(GAP_FACTOR * self.spacing if gap is None else gap)
        if not self.thickness > 0:
            raise ValueError(f"thickness must be > 0, got {thickness!r}")
        if not self.gap > 0:
            raise ValueError(f"gap must be > 0, got {gap!r}")
        self.min_points = int(min_points)
        self.tilt_correction = bool(tilt_correction)

    @property
    def tree(self) -> cKDTree:
        if self._tree is None:
            self._tree = cKDTree(self.points)
        return self._tree

    def _thickness(self, thickness) -> float:
        t = self.thickness if thickness is None else float(thickness)
        if not (np.isfinite(t) and t > 0):
            raise ValueError(f"thickness must be finite and > 0, got {thickness!r}")
        return t

    def section(self, origin, normal, thickness: float | None = None, region=None) -> Section:
        """The points within ``|(p - origin) . n| <= thickness / 2``, with loops.

        One dot product over the (region's) points: for a single plane it is
        faster than any KD-tree query (~0.1 ms for 70k points).

        Parameters
        ----------
        origin : (3,) array_like
        normal : (3,) array_like
            Non-zero; normalized.
        thickness : float, optional
            Default :attr:`thickness` (``THICKNESS_FACTOR * spacing``).
        region : (N,) bool array or (R,) int array, optional
            Only these source points are sliced (a body part).

        Returns
        -------
        Section
        """
        o = _point3(origin)
        n, u, v = section_basis(normal)
        t = self._thickness(thickness)
        idx = _region_indices(region, len(self.points))
        d = self._distances(n, idx)
        lo, hi = self._bounds(float(o @ n), t)
        sel = np.flatnonzero((d >= lo) & (d <= hi))
        if idx is not None:
            sel = idx[sel]
        return self._build(o, n, u, v, sel, t)

    def _distances(self, n: np.ndarray, idx: np.ndarray | None) -> np.ndarray:
        """float32 ``points @ n`` of the region (:func:`plane_distances`)."""
        return plane_distances(self._cols if idx is None else self._cols[:, idx], n)

    @staticmethod
    def _bounds(c: float, thickness: float) -> tuple[np.float32, np.float32]:
        # the same float32 bounds for section() and SectionStack.slab(): one
        # plane selects the same points either way
        return np.float32(c - 0.5 * thickness), np.float32(c + 0.5 * thickness)

    def stack(self, normal, region=None, thickness: float | None = None) -> "SectionStack":
        """A :class:`SectionStack`: cheap sections on many planes ``x . n = c``.

        Sorting ``points @ normal`` costs one ``argsort`` (~5 ms for 100k
        points); each section's slab is then two ``searchsorted`` calls.
        """
        return SectionStack(self, normal, region, thickness)

    def sections_parallel(self, normal, offsets, thickness: float | None = None,
                          region=None) -> list[Section]:
        """Sections on the parallel planes ``{x : x . n = offsets[i]}``.

        Reuses one dot product and one sort for all planes (see
        :meth:`stack`); each section equals ``section(offsets[i] * n, n, ...)``.

        Parameters
        ----------
        normal : (3,) array_like
        offsets : (S,) array_like
            Signed distances of the planes from the coordinate origin along
            the unit normal.
        thickness : float, optional
        region : (N,) bool array or (R,) int array, optional

        Returns
        -------
        list of S Section, origins ``offsets[i] * n``
        """
        st = self.stack(normal, region, thickness)
        return [st.section(c) for c in np.asarray(offsets, dtype=np.float64).reshape(-1)]

    def _build(self, o, n, u, v, sel: np.ndarray, thickness: float) -> Section:
        basis = np.stack([u, v])
        pts = self.points[sel]
        p2 = (pts - o) @ basis.T
        nrm = None if self.normals is None else self.normals[sel]
        cross2 = None
        work = p2
        d = (pts - o) @ n
        if nrm is not None and self.tilt_correction and len(sel):
            cross2 = work = p2 + tilt_shift(d, nrm, n, basis, thickness)
        # the contour is where d = 0 on the surface, so points near the plane
        # sit nearest it: weight them up in the smoothing (Epanechnikov in d);
        # that matters where the slab grazes the surface and leaves a patch
        wts = np.maximum(1.0 - (2.0 * d / thickness) ** 2, 0.05)
        loops = []
        for comp, links in _split(work, self.gap, self.min_points):
            lp = _point_loop(work, comp, self.spacing, o, basis, links, wts)
            if lp is not None:
                loops.append(lp)
        loops.sort(key=lambda lp: -lp.area)
        return Section(origin=o, normal=n, u=u, v=v, points2d=p2, points3d=o + p2 @ basis,
                       indices=sel.astype(np.int64), normals=nrm, loops=tuple(loops),
                       thickness=thickness, crossings2d=cross2)


def tilt_shift(d: np.ndarray, nrm: np.ndarray, n: np.ndarray, basis: np.ndarray,
               limit: float) -> np.ndarray:
    """In-plane shift from each slab point's projection to where its tangent
    plane meets the cutting plane.

    A point at signed distance ``d`` whose unit surface normal ``m`` makes
    ``c = m . n`` with the plane normal has its tangent plane crossing the
    cutting plane at ``d c / |g|**2 * g`` from its projection, ``g`` being the
    in-plane part of ``m`` (``|g|**2 = 1 - c**2``). That collapses the band a
    tilted surface leaves in a thick slab (``thickness * cot`` wide) onto the
    contour; grazing points (``|g| -> 0``) are clipped to a shift of
    ``limit``.

    Parameters
    ----------
    d : (K,) float array
        Signed distances of the points from the plane.
    nrm : (K, 3) float array
        Their unit normals.
    n : (3,) unit plane normal
    basis : (2, 3) float array
        The plane's ``u, v``.
    limit : float
        Largest shift.

    Returns
    -------
    (K, 2) float64 array
    """
    c = nrm @ n
    g = nrm @ basis.T
    g2 = np.add.reduce(g * g, axis=1)              # (g * g).sum(1), without its wrapper
    f = d * c / np.maximum(g2, 1e-12)
    # |shift| = |d c| / |g| <= limit
    f *= np.minimum(1.0, limit / np.maximum(np.abs(f) * np.sqrt(g2), 1e-300))
    return f[:, None] * g


def plane_distances(cols: np.ndarray, n: np.ndarray) -> np.ndarray:
    """float32 ``points @ n`` from float32 coordinate columns (3, N).

    Computed element-wise, so a point gets the same value whichever subset of
    columns it is computed in: slabs of the same plane select the same points
    however they were reached. float32 halves the memory traffic of a slab
    test (relative error 1e-7 of the coordinates, far below any slab).
    """
    n32 = np.asarray(n).astype(np.float32)
    d = cols[0] * n32[0]
    d += cols[1] * n32[1]
    d += cols[2] * n32[2]
    return d


class SortedCoordinate:
    """Points' coordinate along one direction, sorted once, so that every
    slab across it is a contiguous range (two ``searchsorted`` calls).

    Parameters
    ----------
    t : (N,) float array
        The coordinate (a height, ``points @ axis`` ...).

    Attributes
    ----------
    order : (N,) int64 array
        Point indices by increasing ``t`` (stable: ties keep index order).
    values : (N,) float array
        ``t[order]``.
    """

    def __init__(self, t: np.ndarray):
        self.order = np.argsort(t, kind="stable")
        self.values = t[self.order]

    def bounds(self, lo: float, hi: float, closed: bool = True) -> tuple[int, int]:
        """Positions ``[a, b)`` in :attr:`order` of the points with ``lo <= t
        <= hi`` (``< hi`` unless ``closed``)."""
        a = int(np.searchsorted(self.values, lo, side="left"))
        b = int(np.searchsorted(self.values, hi, side="right" if closed else "left"))
        return a, b

    def slab(self, lo: float, hi: float, closed: bool = True) -> np.ndarray:
        """Indices of the points with ``lo <= t <= hi`` (``< hi`` unless
        ``closed``), by increasing ``t``."""
        a, b = self.bounds(lo, hi, closed)
        return self.order[a:b]


class SectionStack:
    """Sections of one cloud on planes sharing a normal, from one sorted dot
    product (see :meth:`PointSlicer.stack`).

    Parameters
    ----------
    slicer : PointSlicer
    normal : (3,) array_like
    region : (N,) bool array or (R,) int array, optional
    thickness : float, optional

    Attributes
    ----------
    normal : (3,) unit normal
    range : (2,) float array
        Min and max of ``points . n`` over the region (empty region: nan).
    """

    def __init__(self, slicer: PointSlicer, normal, region=None, thickness: float | None = None):
        self.slicer = slicer
        self.normal, self._u, self._v = section_basis(normal)
        self.thickness = slicer._thickness(thickness)
        idx = _region_indices(region, len(slicer.points))
        d = slicer._distances(self.normal, idx)
        self._sorted = SortedCoordinate(d)
        self._d = self._sorted.values
        self._src = self._sorted.order if idx is None else idx[self._sorted.order]
        self.range = (np.array([self._d[0], self._d[-1]], dtype=np.float64) if len(d)
                      else np.array([np.nan, np.nan]))

    def slab(self, offset: float, thickness: float | None = None) -> np.ndarray:
        """Ascending source indices of the points with ``|p . n - offset| <= t / 2``."""
        t = self.thickness if thickness is None else self.slicer._thickness(thickness)
        lo, hi = self.slicer._bounds(float(offset), t)
        a, b = self._sorted.bounds(lo, hi)
        return np.sort(self._src[a:b])

    def section(self, offset: float, thickness: float | None = None) -> Section:
        """The section on the plane ``x . n = offset`` (origin ``offset * n``)."""
        offset = float(offset)
        t = self.thickness if thickness is None else self.slicer._thickness(thickness)
        return self.slicer._build(offset * self.normal, self.normal, self._u, self._v,
                                  self.slab(offset, t), t)


# --------------------------------------------------------------------------- exact mesh sections


def _check_mesh(vertices, triangles) -> tuple[np.ndarray, np.ndarray]:
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    t = np.ascontiguousarray(triangles, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"triangles must have shape (F, 3), got {t.shape}")
    if t.size and (t.min() < 0 or t.max() >= len(v)):
        raise ValueError(f"triangles must index vertices in [0, {len(v)})")
    return v, t


def _mesh_tol(v: np.ndarray) -> float:
    """On-plane tolerance: 1e-9 of the mesh's size (unit-agnostic)."""
    return 1e-9 * max(float(np.ptp(v, axis=0).max()) if len(v) else 0.0, 1e-300)


def _cut(v: np.ndarray, tri: np.ndarray, dtri: np.ndarray, tol: float):
    """Intersection segments of triangles ``tri`` (F, 3) whose corner
    distances to the plane are ``dtri`` (F, 3).

    Returns points (K, 3), segments (S, 2) into them and per-point normals.
    """
    neg = dtri < -tol                                 # on-plane corners count as positive
    nneg = neg.sum(1)
    cut = (nneg == 1) | (nneg == 2)
    tri, dtri, neg = tri[cut], dtri[cut], neg[cut]
    if len(tri) == 0:
        return np.zeros((0, 3)), np.zeros((0, 2), np.int64), np.zeros((0, 3))
    nxt = [1, 2, 0]
    crosses = neg != neg[:, nxt]                      # exactly two edges per cut triangle
    rows, e = np.nonzero(crosses)                     # row-major: pairs are consecutive
    ia, ib = tri[rows, e], tri[rows, np.take(nxt, e)]
    da, db = dtri[rows, e], dtri[rows, np.take(nxt, e)]
    a_neg = neg[rows, e]
    i_neg, i_pos = np.where(a_neg, ia, ib), np.where(a_neg, ib, ia)
    d_neg, d_pos = np.where(a_neg, da, db), np.where(a_neg, db, da)
    on = d_pos <= tol                                 # the positive end lies on the plane
    nv = len(v)
    # one key per crossing edge, or per on-plane vertex (shared by all its edges)
    key = np.where(on, i_pos, nv + i_neg * nv + i_pos)
    uniq, first, inv = np.unique(key, return_index=True, return_inverse=True)
    t = np.where(on, 1.0, d_neg / np.where(on, -1.0, d_neg - d_pos))
    fi = first
    pts = v[i_neg[fi]] + t[fi, None] * (v[i_pos[fi]] - v[i_neg[fi]])
    seg = inv.ravel().reshape(-1, 2)
    # face normals, spread to the points (each point is cut by <= 2 triangles)
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    fn = np.cross(b - a, c - a)
    pn = np.zeros((len(uniq), 3))
    for col in range(3):
        pn[:, col] = np.bincount(seg.ravel(), np.repeat(fn[:, col], 2), minlength=len(uniq))
    pn /= np.maximum(np.linalg.norm(pn, axis=1, keepdims=True), 1e-300)
    # a triangle touching the plane at one vertex gives a zero-length segment;
    # an on-plane edge between two cut triangles of the same side comes twice
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0)
    return pts, seg, pn


def _chain(seg: np.ndarray, k: int) -> list[np.ndarray]:
    """Closed (or, on open meshes, open) chains of a segment graph."""
    if len(seg) == 0:
        return []
    graph = coo_matrix((np.ones(len(seg)), (seg[:, 0], seg[:, 1])), shape=(k, k)).tocsr()
    graph = graph + graph.T
    labels = sparse_components(graph)
    ncomp = int(labels.max()) + 1
    deg = np.bincount(seg.ravel(), minlength=k)
    chains = []
    for c in range(ncomp):
        members = np.flatnonzero(labels == c)
        if len(members) < 3:
            continue
        ends = members[deg[members] == 1]
        start = int(ends[0]) if len(ends) else int(members[0])
        # on a cycle (or a path from one end) depth-first order is the chain order
        chains.append(depth_first_order(graph, start, directed=False,
                                        return_predecessors=False).astype(np.int64))
    return chains


def _mesh_build(v, tri, dtri, tol, o, n, u, v_) -> Section:
    pts, seg, pn = _cut(v, tri, dtri, tol)
    basis = np.stack([u, v_])
    p2 = (pts - o) @ basis.T
    loops = []
    for chain in _chain(seg, len(pts)):
        lp = _make_loop(chain, _as_complex(p2[chain]), 0.0, o, basis)
        if lp is not None and lp.area > tol * tol:
            loops.append(lp)
    loops.sort(key=lambda lp: -lp.area)
    return Section(origin=o, normal=n, u=u, v=v_, points2d=p2, points3d=o + p2 @ basis,
                   indices=np.full(len(pts), -1, dtype=np.int64), normals=pn,
                   loops=tuple(loops), thickness=0.0)


def mesh_section(vertices, triangles, origin, normal, tol: float | None = None) -> Section:
    """Exact section of a triangle mesh by the plane through ``origin``.

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array
    origin : (3,) array_like
    normal : (3,) array_like
        Non-zero; normalized.
    tol : float, optional
        Vertices closer to the plane are on it; default 1e-9 of the mesh size.

    Returns
    -------
    Section
        ``points2d`` are the intersection points (one per crossing edge or
        on-plane vertex), ``indices`` all -1, ``normals`` the mean face normal
        of the cut triangles at each point (mesh winding), ``loops`` the
        chained contours (no smoothing), degenerate ones (area <= tol**2)
        dropped. On an open mesh a boundary-to-boundary chain is closed by a
        straight edge.
    """
    v, t = _check_mesh(vertices, triangles)
    o = _point3(origin)
    n, u, w = section_basis(normal)
    tol = _mesh_tol(v) if tol is None else float(tol)
    d = v @ n - o @ n
    return _mesh_build(v, t, d[t], tol, o, n, u, w)


def mesh_segments(vertices, triangles, origin, normal, tol: float | None = None) -> np.ndarray:
    """The segments where a plane cuts a triangle mesh, unchained.

    The same cut as :func:`mesh_section` (one point per crossing edge or
    on-plane vertex, shared by the triangles meeting there, so the segments
    of a closed mesh form closed loops with bit-identical shared ends).

    Returns
    -------
    (S, 2, 3) float64 array
        Segment end points, on the plane.
    """
    v, t = _check_mesh(vertices, triangles)
    o = _point3(origin)
    n = as_unit(normal)
    tol = _mesh_tol(v) if tol is None else float(tol)
    d = v @ n - o @ n
    pts, seg, _ = _cut(v, t, d[t], tol)
    return pts[seg]


def mesh_sections_parallel(vertices, triangles, normal, offsets,
                           tol: float | None = None) -> list[Section]:
    """Exact sections on the parallel planes ``{x : x . n = offsets[i]}``.

    One dot product for all planes; the triangles are sorted by their lowest
    corner distance, so each plane only visits the triangles whose distance
    range can contain it.

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array
    normal : (3,) array_like
    offsets : (S,) array_like
    tol : float, optional

    Returns
    -------
    list of S Section
        Each equal to ``mesh_section(vertices, triangles, offsets[i] * n, n)``.
    """
    v, t = _check_mesh(vertices, triangles)
    n, u, w = section_basis(normal)
    tol = _mesh_tol(v) if tol is None else float(tol)
    d = v @ n
    dt = d[t]
    lo, hi = dt.min(1), dt.max(1)
    order = np.argsort(lo, kind="stable")
    lo_s = lo[order]
    span = float((hi - lo).max()) if len(t) else 0.0
    out = []
    for c in np.asarray(offsets, dtype=np.float64).reshape(-1):
        a = np.searchsorted(lo_s, c - span - 2 * tol, side="left")
        b = np.searchsorted(lo_s, c + 2 * tol, side="right")
        cand = order[a:b]
        cand = cand[hi[cand] >= c - 2 * tol]
        out.append(_mesh_build(v, t[cand], dt[cand] - c, tol, c * n, n, u, w))
    return out
