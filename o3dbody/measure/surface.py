"""The body surface a measurement is taken on: the exact input mesh, or the
cleaned cloud's point slabs, behind one interface (sections split into
connected pieces, each piece's points on the plane).

Internal frame (X left, Y up, Z front), metres.

Hull girths
    A tape measure follows the convex hull of a section, not its concave
    outline: :func:`hull_girth` is the hull perimeter of one piece's points.
    On a mesh the points are the exact section; on a scan they are the
    slab's points moved along their tangent planes onto the cutting plane
    (:func:`o3dbody.geometry.sections.tilt_shift`), which removes the band
    ``thickness * cot(angle)`` an oblique surface leaves in the slab.

Noise bias
    What remains is the scanner noise left after voxel averaging: the hull
    runs over the outermost points, about ``c * sigma`` outside the true
    contour, and the perimeter grows by ``2 pi c sigma``. The band's own
    depth tells how much: :func:`band_depth` is the median distance of the
    piece's points inside their hull (0 on an exact section, as the contour
    lies on its hull where it is convex). The girth of a scan is
    ``hull - 2 pi k band_depth`` with ``k`` = :data:`NOISE_K`, calibrated on
    the development scans (``python -m tools.evaluate --measure-calibrate``)
    and checked on held-out bodies (docs/measurements.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from ..geometry.graphs import components, slab_components
from ..geometry.sections import mesh_section, plane_distances, section_basis, tilt_shift
from ..tolerances import GAP_FACTOR, MIN_LOOP_POINTS, THICKNESS_FACTOR

__all__ = ["NOISE_K", "Piece", "BodySurface", "mesh_pieces", "mesh_pieces_many", "hull",
           "crossings", "hull_crossings", "hull_girth", "band_depth", "median", "lower_quartile"]

#: Share of the band depth (trimmed median depth of a scan section's points
#: inside their hull) by which the hull sits outside the true contour, fitted
#: by the median, over the calibration bodies' scans' girths, of (scan hull
#: girth - mesh girth) / (2 pi band) (benchmarks/bench_measure: 16 scans,
#: 395 girths, 1.125; a least-squares fit is dragged to 0.93 by a few
#: girths whose mesh section had an arm fused to the torso).
NOISE_K = 1.125


@dataclass(frozen=True)
class Piece:
    """One connected piece of a section (a torso, an arm, a leg ...).

    Attributes
    ----------
    points : (M, 3) float64 array
        Its points on the cutting plane.
    points2d : (M, 2) float64 array
        The same in the plane's ``(u, v)``.
    centre : (3,) float64 array
        Mean of the points.
    labels : (M,) int array or None
        Part label per point (scans), None on a mesh.
    """

    points: np.ndarray
    points2d: np.ndarray
    centre: np.ndarray
    labels: np.ndarray | None = None


def mesh_pieces(vertices, triangles, dist, tol: float = 0.0):
    """The exact section of a mesh by the plane ``dist = 0``, split into
    connected pieces, unordered (a hull needs no order, and chaining each
    loop costs more than the cut).

    A vertex with ``dist >= -tol`` counts as on the positive side (the
    symbolic perturbation of :func:`o3dbody.geometry.sections.mesh_section`):
    every cut triangle gives one segment between two cut edges, and two
    triangles sharing a cut edge share that point, which links the pieces.

    Parameters
    ----------
    vertices : (V, 3) float array
    triangles : (F, 3) int array
        The candidates (triangles that may straddle the plane).
    dist : (V,) float array
        Signed distance of every vertex from the plane.
    tol : float

    Returns
    -------
    list of (M, 3) float64 arrays
        Each piece's section points, largest first.
    """
    return mesh_pieces_many(vertices, [triangles], np.asarray(dist, float), [0.0], tol)[0]


def mesh_pieces_many(vertices, triangle_sets, dist, offsets, tol: float = 0.0):
    """:func:`mesh_pieces` for several parallel planes ``dist = offsets[k]``
    in one go (one edge table and one labelling for all: the per-plane cost
    of many small array calls is most of a single cut's).

    Parameters
    ----------
    vertices : (V, 3) float array
    triangle_sets : sequence of K (F_k, 3) int arrays
        Each plane's candidate triangles.
    dist : (V,) float array
        Every vertex's distance along the planes' normal.
    offsets : (K,) floats
    tol : float

    Returns
    -------
    list of K lists of (M, 3) float64 arrays
        Per plane, its pieces' points, largest first (exactly what
        :func:`mesh_pieces` gives for ``dist - offsets[k]``).
    """
    K = len(offsets)
    out = [[] for _ in range(K)]
    sets = [np.asarray(t, np.int64).reshape(-1, 3) for t in triangle_sets]
    if K == 0 or not sum(len(t) for t in sets):
        return out
    t = np.concatenate(sets)
    pk = np.repeat(np.arange(K), [len(x) for x in sets])
    c = np.asarray(offsets, float)
    neg = (dist[t] - c[pk][:, None]) < -tol
    nneg = neg.sum(1)
    cut = (nneg == 1) | (nneg == 2)
    t, neg, pk = t[cut], neg[cut], pk[cut]
    if len(t) == 0:
        return out
    nxt = np.array([1, 2, 0])
    crosses = neg != neg[:, nxt]                          # two edges per cut triangle
    rows, e = np.nonzero(crosses)
    ia, ib = t[rows, e], t[rows, nxt[e]]
    lo, hi = np.minimum(ia, ib), np.maximum(ia, ib)
    nv = len(vertices)
    key = (pk[rows] * nv + lo) * nv + hi                 # plane first: planes stay apart
    uniq, first, inv = np.unique(key, return_index=True, return_inverse=True)
    a, b, pa = lo[first], hi[first], pk[rows[first]]
    da, db = dist[a] - c[pa], dist[b] - c[pa]
    w = da / (da - db)
    pts = vertices[a] + w[:, None] * (vertices[b] - vertices[a])
    seg = inv.reshape(-1, 2)
    # union-find labels are each piece's smallest point: dense ranks keep
    # that order (a scipy sparse graph costs more than the cut here)
    root = components(len(uniq), seg[:, 0], seg[:, 1])
    is_root = root == np.arange(len(uniq))
    lab = (np.cumsum(is_root) - 1)[root]
    k = int(is_root.sum())
    sizes = np.bincount(lab, minlength=k)
    plane_of = np.empty(k, np.int64)
    plane_of[lab] = pa
    order = np.argsort(lab, kind="stable")
    starts = np.concatenate([[0], np.cumsum(sizes)])
    # per plane, by decreasing size; ties in the order of smallest point
    for comp in np.lexsort((np.arange(k), -sizes, plane_of)):
        if sizes[comp] >= 3:
            out[plane_of[comp]].append(pts[order[starts[comp]:starts[comp + 1]]])
    return out


def hull(points2d: np.ndarray):
    """scipy ConvexHull of planar points or None (fewer than 4, degenerate)."""
    if len(points2d) < 4:
        return None
    try:
        return ConvexHull(points2d)
    except Exception:  # collinear
        return None


#: The band depth keeps the points within this many times its running
#: value (an iterated trimmed median): the points of a concave stretch (the
#: gluteal cleft, the spine's groove, between the breasts) lie far inside
#: the hull for want of shape, not of noise.
BAND_TRIM = 6.0


def median(a: np.ndarray) -> float:
    """``np.median`` of a non-empty 1-D float array, bit for bit, without its
    generic machinery (the band depth takes a few per section, hundreds per
    run)."""
    n = len(a)
    k = n // 2
    if n % 2:
        return float(np.partition(a, k)[k])
    p = np.partition(a, (k - 1, k))
    return float((p[k - 1] + p[k]) / 2.0)


def lower_quartile(a: np.ndarray) -> float:
    """``np.percentile(a, 25)`` of a non-empty 1-D float array, bit for bit
    (its linear interpolation and the same rounding), without its generic
    machinery (a run asks it of every limb section)."""
    n = len(a)
    vi = (n - 1) * 0.25
    i = int(np.floor(vi))
    j = min(i + 1, n - 1)
    g = vi - i
    p = np.partition(a, (i, j))
    lo, hi = p[i], p[j]
    d = hi - lo
    return float(hi - d * (1 - g) if g >= 0.5 else lo + d * g)


def band_depth(points2d: np.ndarray, h=None) -> float:
    """Trimmed median distance of planar points inside their convex hull
    (0 for points on a convex curve; about the noise's outward reach on a
    noisy band): the median, then the median of the distances within
    :data:`BAND_TRIM` times it, until it settles (a concave stretch's deep
    points do not count). NaN without a hull."""
    h = hull(points2d) if h is None else h
    if h is None:
        return float("nan")
    eq = h.equations                                  # (E, 3): n . x + c <= 0 inside
    # distance to every edge's line, edges by rows: the reduction then runs
    # down columns (a row-wise one over a handful of edges costs twice more)
    d = eq[:, :2] @ points2d.T                        # (E, M)
    d += eq[:, 2:3]
    d = np.negative(d, out=d).min(axis=0)
    m = median(d)
    for _ in range(8):
        keep = d <= BAND_TRIM * m
        nk = np.count_nonzero(keep)           # all() / any(), without their wrappers
        if nk == len(keep) or not nk:
            break
        m2 = median(d[keep])
        if m2 >= m:
            break
        d, m = d[keep], m2
    return m


def crossings(p2: np.ndarray, ycol: int, c: float) -> np.ndarray:
    """Where an ordered closed polyline ((M, 2)) crosses ``p[:, ycol] = c``
    ((K, 2))."""
    q = np.roll(p2, -1, axis=0)
    s0, s1 = p2[:, ycol] - c, q[:, ycol] - c
    m = s0 * s1 < 0
    t = s0[m] / (s0[m] - s1[m])
    return p2[m] + t[:, None] * (q[m] - p2[m])


def hull_crossings(zy: np.ndarray, c: float, half: float) -> np.ndarray:
    """Where the hull of a scan section's points within ``half`` of the
    level ``y = c`` crosses it: a slab's points stop up to a spacing short
    of a level, so a path ending at its last point would run short at both
    ends (a mesh has its exact crossings).

    Parameters
    ----------
    zy : (M, 2) float array
        Section points as (z, y).
    c, half : float

    Returns
    -------
    (K, 2) float array
        The crossings (y = c), none where the points do not straddle it.
    """
    q = zy[np.abs(zy[:, 1] - c) <= half]
    if len(q) < 4 or not (q[:, 1] < c).any() or not (q[:, 1] > c).any():
        return np.zeros((0, 2))
    h = hull(q)
    if h is None:
        return np.zeros((0, 2))
    return crossings(q[h.vertices], 1, c)


def hull_girth(points2d: np.ndarray, noise_k: float = 0.0,
               band: bool = False) -> tuple[float, float]:
    """Hull perimeter of planar points, less ``2 pi noise_k band_depth``.

    Parameters
    ----------
    points2d : (M, 2) float array
    noise_k : float
    band : bool
        Measure the band depth even where ``noise_k`` is 0 (a scan's
        reported band, and the noise fit's runs at k = 0).

    Returns
    -------
    girth, band : float
        NaN for fewer than 4 points or a degenerate set; band 0 when not
        measured.
    """
    h = hull(points2d)
    if h is None:
        return float("nan"), float("nan")
    band = band_depth(points2d, h) if (noise_k or band) else 0.0
    return float(h.area) - 2.0 * np.pi * noise_k * band, band


_Y = np.array([0.0, 1.0, 0.0])


class BodySurface:
    """Sections of the body, exact (mesh) or from point slabs (scan).

    Parameters
    ----------
    points : (N, 3) float array
        Mesh vertices, or the cleaned cloud (internal frame, metres).
    triangles : (F, 3) int array, optional
        Given: a mesh.
    normals : (N, 3) float array, optional
        The cloud's outward normals (tangent-plane shift of slab points).
    spacing : float, optional
        The cloud's working point spacing (slab thickness and link gap).
    parts : (N,) int array, optional
        Part label per cloud point (:data:`o3dbody.landmarks.PARTS`).
    tol : float, optional
        A mesh's on-plane tolerance (default 1e-9 of its size).
    height_order : (N,) int array, optional
        A cloud's indices by increasing height, stable (what the landmark
        stage's slabs sorted): saves the sort; ignored unless it is one.
    """

    def __init__(self, points, triangles=None, normals=None, spacing: float | None = None,
                 parts=None, tol: float | None = None, height_order=None):
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.triangles = None if triangles is None else np.ascontiguousarray(triangles, np.int64)
        self.kind = "mesh" if self.triangles is not None else "points"
        self.normals = None if normals is None else np.asarray(normals, float)
        self.parts = None if parts is None else np.asarray(parts)
        if self.kind == "points":
            if spacing is None:
                raise ValueError("a point surface needs its spacing")
        self.spacing = None if spacing is None else float(spacing)
        self.noise_k = 0.0 if self.kind == "mesh" else NOISE_K
        self._stacks = {}
        self._regions = {}
        self._hcache = {}
        self._loops = {}
        self._dists = {}
        self._ranges = {}
        self._cols = None
        self._bases = {}
        self._by_height = None
        if height_order is not None and self.kind == "points":
            order = np.asarray(height_order, np.int64)
            d = self._dist(_Y)
            if len(order) == len(d):
                ds = d[order]
                if (ds[1:] >= ds[:-1]).all():
                    self._stacks[tuple(np.round(_Y, 12))] = (order, ds, None, 0.0, d)
        if self.kind == "mesh":  # on-plane tolerance, as mesh_section's
            self.tol = (1e-9 * max(float(np.ptp(self.points, axis=0).max()), 1e-300)
                        if tol is None else float(tol))

    def _stack(self, n: np.ndarray):
        """Cached per normal: triangles (mesh) or points sorted by their
        lowest distance along ``n``, their highest distances, the largest
        span."""
        key = tuple(np.round(n, 12))
        if key not in self._stacks:
            if self.kind == "mesh":
                lo, hi, span, d = self._range(n)
                order = np.argsort(lo, kind="stable")
                self._stacks[key] = (order, lo[order], hi, span, d)
            else:
                d = self._dist(n)
                order = np.argsort(d, kind="stable")
                self._stacks[key] = (order, d[order], None, 0.0, d)
        return self._stacks[key]

    def _dist(self, n: np.ndarray) -> np.ndarray:
        """``points @ n``, cached per normal (a limb search's planes share it)."""
        key = tuple(np.round(n, 12))
        if key not in self._dists:
            self._dists[key] = self.points @ n
        return self._dists[key]

    def _range(self, n: np.ndarray):
        """A mesh's triangles' lowest and highest distances along ``n``, the
        largest span, every vertex's distance; cached per normal."""
        key = tuple(np.round(n, 12))
        if key not in self._ranges:
            d = self._dist(n)
            dt = d[self.triangles]
            # column-wise: an axis-1 reduction over 3 values costs more
            lo = np.minimum(np.minimum(dt[:, 0], dt[:, 1]), dt[:, 2])
            hi = np.maximum(np.maximum(dt[:, 0], dt[:, 1]), dt[:, 2])
            self._ranges[key] = (lo, hi, float((hi - lo).max()) if len(lo) else 0.0, d)
        return self._ranges[key]

    def _basis(self, normal):
        """:func:`section_basis` of a plane normal, with ``np.stack([u, v])``
        and whether it is Y, cached per normal (a run cuts hundreds of
        sections along a few dozen normals)."""
        key = np.asarray(normal, float).tobytes()
        b = self._bases.get(key)
        if b is None:
            n, u, v = section_basis(normal)
            b = self._bases[key] = (n, u, v, np.stack([u, v]), bool(np.array_equal(n, _Y)))
        return b

    # ------------------------------------------------------------------ regions
    def region(self, lo, hi) -> "BodySurface":
        """The part of the surface in the box ``lo <= p <= hi`` (a mesh keeps
        the triangles with a corner in it): later sections are cheaper."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        key = (lo.tobytes(), hi.tobytes())
        if key not in self._regions:
            self._regions[key] = self._region(lo, hi)
        return self._regions[key]

    def _region(self, lo: np.ndarray, hi: np.ndarray) -> "BodySurface":
        if self.kind == "mesh":
            # the box test once per vertex (half as many as triangles), then
            # a triangle is in when a corner is (in index order)
            t, p = self.triangles, self.points
            inb = ((p[:, 0] >= lo[0]) & (p[:, 0] <= hi[0]) & (p[:, 1] >= lo[1])
                   & (p[:, 1] <= hi[1]) & (p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2]))
            keep = inb[t[:, 0]] | inb[t[:, 1]] | inb[t[:, 2]]
            return BodySurface(self.points, t[keep], tol=self.tol)
        # a cloud: the box's height range from the sort along Y (cached for
        # the horizontal sections), then the box test on those alone
        order, ds, _, _, _ = self._stack(_Y)
        a = int(np.searchsorted(ds, lo[1], side="left"))
        b = int(np.searchsorted(ds, hi[1], side="right"))
        if self._by_height is None:  # the cloud in height order: a box's rows are one run
            # (a take: a fancy index of rows costs several times more)
            self._by_height = tuple(None if x is None else x.take(order, 0)
                                    for x in (self.points, self.normals, self.parts))
        pts, nrm, par = (None if x is None else x[a:b] for x in self._by_height)
        # the rows' heights are within [lo, hi] by the sort (points @ Y is
        # their Y exactly): X and Z are left to test
        inside = ((pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) & (pts[:, 2] >= lo[2])
                  & (pts[:, 2] <= hi[2]))
        i = np.flatnonzero(inside)      # a take costs half a boolean index on rows
        return BodySurface(pts.take(i, 0), normals=None if nrm is None else nrm.take(i, 0),
                           spacing=self.spacing, parts=None if par is None else par.take(i))

    # ---------------------------------------------------------------- sections
    def section(self, origin, normal, grazing: float | None = None) -> list[Piece]:
        """The connected pieces of the section by the plane through
        ``origin`` with ``normal``, largest first. ``grazing``: on a scan,
        drop slab points whose normal makes a cosine above this with the
        plane's (a surface almost parallel to the plane, such as the inner
        thighs next to a mid-sagittal plane, fills the slab with points
        that are not on the contour)."""
        o = np.asarray(origin, float)
        n, _, _, basis, _ = self._basis(normal)
        if self.kind == "mesh":
            return self.parallel(n, [float(o @ n)])[0]
        if self._cols is None:  # float32 columns, for plane_distances
            self._cols = np.ascontiguousarray(self.points.T, dtype=np.float32)
        d = plane_distances(self._cols, n) - np.float32(o @ n)
        t = THICKNESS_FACTOR * self.spacing
        m = np.abs(d) <= 0.5 * t
        if grazing is not None and self.normals is not None:
            m &= np.abs(self.normals @ n) <= grazing
        return self._point_pieces_many([np.flatnonzero(m)], o[None], n, basis, t)[0]

    def loops(self, origin, normal):
        """A mesh's exact section's ordered loops
        (:func:`o3dbody.geometry.sections.mesh_section` on the whole mesh),
        cached per plane: the surface paths share the mid-sagittal one."""
        key = (np.asarray(origin, float).tobytes(), np.asarray(normal, float).tobytes())
        if key not in self._loops:
            self._loops[key] = mesh_section(self.points, self.triangles, origin, normal,
                                            tol=self.tol).loops
        return self._loops[key]

    def horizontal(self, heights) -> list[list[Piece]]:
        """Sections by the horizontal planes ``y = heights[i]`` (cached per
        height: the trunk's searches share their planes; a slab's pieces do
        not depend on which others are cut with it)."""
        ys = [float(y) for y in np.asarray(heights, float).reshape(-1)]
        new = list(dict.fromkeys(y for y in ys if y not in self._hcache))
        for y, pcs in zip(new, self.parallel(_Y, new) if new else ()):
            self._hcache[y] = pcs
        return [self._hcache[y] for y in ys]

    def parallel(self, normal, offsets) -> list[list[Piece]]:
        """Sections by the planes ``x . n = offsets[i]``. Along Y (the
        horizontal sections' hundred planes) one sort serves them all (cached
        for later calls); a limb's few planes take each plane's triangles, or
        its slab's points in the order the sort would give, by their
        distances (a mesh's pieces do not depend on its triangles' order)."""
        n, u, v, basis, along_y = self._basis(normal)
        cs = np.asarray(offsets, float).reshape(-1)
        if self.kind == "mesh":
            tol = 2 * self.tol
            if along_y:
                order, ds, hi, span, dv = self._stack(n)
                sets = []
                for c in cs:
                    a, b = np.searchsorted(ds, [c - span - tol, c + tol])
                    cand = order[a:b]
                    sets.append(self.triangles[cand[hi[cand] >= c - tol]])
            else:
                lo, hi, span, dv = self._range(n)
                sets = [self.triangles[np.flatnonzero((lo >= c - span - tol) & (lo < c + tol)
                                                      & (hi >= c - tol))] for c in cs]
            return [[self._piece(p, (p - c * n) @ basis.T) for p in pcs] for c, pcs in
                    zip(cs, mesh_pieces_many(self.points, sets, dv, cs, self.tol))]
        t = THICKNESS_FACTOR * self.spacing
        if along_y:
            order, ds, _, _, _ = self._stack(n)
            sels = [order[a:b] for a, b in
                    (np.searchsorted(ds, [c - 0.5 * t, c + 0.5 * t]) for c in cs)]
        else:
            d = self._dist(n)
            sels = []
            for c in cs:
                i = np.flatnonzero((d >= c - 0.5 * t) & (d < c + 0.5 * t))
                sels.append(i[np.argsort(d[i], kind="stable")])
        return self._point_pieces_many(sels, cs[:, None] * n, n, basis, t)

    def _point_pieces_many(self, sels, origins, n, basis, t) -> list[list[Piece]]:
        """The pieces of several parallel slabs (``sels[k]``: the points of
        the slab through ``origins[k]``) from one labelling of their link
        graphs (:func:`o3dbody.geometry.graphs.slab_components`: one grid
        for all, links within a slab), so its per-call cost is paid once.
        ``n``: the unit normal; ``basis``: (2, 3), the plane's ``u, v``."""
        origins = np.asarray(origins, float).reshape(-1, 3)
        out = [[] for _ in range(len(origins))]
        counts = np.array([len(x) for x in sels], np.int64)
        ok = counts >= MIN_LOOP_POINTS
        if not ok.any():
            return out
        sels = [x for x, g in zip(sels, ok) if g]
        ks = np.flatnonzero(ok)
        sel = np.concatenate(sels)
        pk = np.repeat(np.arange(len(ks)), counts[ok])
        rel = self.points.take(sel, 0) - origins[ks].take(pk, 0)
        d = rel @ n
        p2 = rel @ basis.T
        if self.normals is not None:
            p2 = p2 + tilt_shift(d, self.normals.take(sel, 0), n, basis, t)
        root = slab_components(p2, pk, GAP_FACTOR * self.spacing)
        size = np.bincount(root, minlength=len(sel))
        first = np.cumsum(size) - size
        members = np.argsort(root, kind="stable")     # each piece's points, ascending
        roots = np.flatnonzero(size >= MIN_LOOP_POINTS)
        # the points back in 3-D, in piece order, once for all pieces
        p3 = (origins[ks].take(pk, 0) + p2 @ basis).take(members, 0)
        q2s = p2.take(members, 0)
        labs = None if self.parts is None else self.parts.take(sel.take(members))
        # per slab, by decreasing size, ties by smallest point (rank_by_size's order)
        for r in roots[np.lexsort((roots, -size[roots], pk[roots]))]:
            a, b = first[r], first[r] + size[r]
            q3 = p3[a:b]
            # q3.mean(axis=0) bit for bit, without its Python wrapper
            out[int(ks[pk[r]])].append(Piece(points=q3, points2d=q2s[a:b],
                                             centre=np.add.reduce(q3, axis=0) / (b - a),
                                             labels=None if labs is None else labs[a:b]))
        return out

    def _piece(self, p3, p2, labels=None) -> Piece:
        return Piece(points=p3, points2d=p2, centre=p3.mean(axis=0), labels=labels)

    def top(self) -> float:
        """Highest point's height."""
        return float(self.points[:, 1].max()) if self.kind == "points" else float(
            self.points[np.unique(self.triangles), 1].max())
