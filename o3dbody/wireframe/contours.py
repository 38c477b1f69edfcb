"""Section contours from the points of a slab: the radial profile of each
section about its centre, clipped where the parts open (armholes, instep),
closed where a scan saw nothing.

Each section's contour is estimated from the points in a slab around the
plane (restricted to the section's body parts and to a radius), each moved
to where its tangent plane crosses the cutting plane, taking the outermost
consistent crossing per angle (scan noise, stray points and the gaps between
fingers or toes are ignored), smoothed over about a point spacing, and
filled where the scan saw nothing (across angles; downwards on the feet, the
floor plane).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..geometry.sections import SortedCoordinate, plane_distances, split_loops, tilt_shift
from ..tolerances import GAP_FACTOR
from .model import ANGLES, COS, PLAIN_AXES, SIN, THETA

__all__ = ["PartCloud", "Clip", "fill_circular", "radial_profiles", "plain_contours",
           "cut_band", "cut_contour"]

#: Smallest half-angle of a split axis's opening (the clipped part), radians:
#: the two ends of a split stay apart even where the clip barely cuts.
_MIN_SPLIT = 2.0 * np.pi / ANGLES


class PartCloud:
    """Points of a set of part labels, with float32 columns for fast slabs.

    Parameters
    ----------
    points, normals : (K, 3) float arrays (normals may be None)
    mask : (K,) bool array
        The points of the parts.
    """

    def __init__(self, points: np.ndarray, normals: np.ndarray, mask: np.ndarray):
        idx = np.flatnonzero(mask)
        self.p = np.take(points, idx, axis=0)
        self.n = np.take(normals, idx, axis=0) if normals is not None else None
        self.c = np.ascontiguousarray(self.p.T.astype(np.float32))
        self._heights = None

    def slab(self, o: np.ndarray, n: np.ndarray, half: float, rlim: float):
        """The points within ``half`` of the plane through ``o`` (unit
        normal ``n``) and within ``rlim`` of ``o`` in it.

        Returns
        -------
        points : (M, 3) float64 array
        normals : (M, 3) float64 array or None
        dist : (M,) float64 array
            Their signed distances from the plane.
        """
        n32 = n.astype(np.float32)
        off = np.float32(o @ n)
        if n32[0] == 0 and n32[2] == 0 and abs(n32[1]) == 1:
            # horizontal sections (trunk, legs): a range of the points sorted
            # by height, then the same test on it (same points, same order)
            if self._heights is None:
                self._heights = SortedCoordinate(self.c[1])
            cand = np.sort(self._heights.slab(abs(off) - half - 1e-3, abs(off) + half + 1e-3,
                                              closed=False))
            sel = cand[np.abs(plane_distances(self.c[:, cand], n) - off) <= half]
        else:
            sel = np.flatnonzero(np.abs(plane_distances(self.c, n) - off) <= half)
        q = np.take(self.p, sel, axis=0) - o             # (np.take: fast row gathers)
        dist = q @ n
        inpl = q - dist[:, None] * n
        keep = np.flatnonzero((inpl * inpl).sum(1) <= rlim * rlim)
        sel = sel[keep]
        return (np.take(self.p, sel, axis=0),
                np.take(self.n, sel, axis=0) if self.n is not None else None, dist[keep])


def fill_circular(r: np.ndarray) -> np.ndarray:
    ok = np.isfinite(r)
    if ok.all() or not ok.any():
        return r if ok.any() else np.zeros_like(r)
    m = len(r)
    x = np.flatnonzero(ok)
    xp = np.concatenate((x - m, x, x + m))
    fp = np.concatenate((r[x], r[x], r[x]))
    out = r.copy()
    miss = np.flatnonzero(~ok)
    out[miss] = np.interp(miss, xp, fp)
    return out


def _fill_chords(r: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Close each unseen run of a radial profile with the straight chord
    between its two seen ends (radius along each ray to the chord)."""
    out = r.copy()
    if seen.all() or not seen.any():
        return out
    for s0, ln in _runs(~seen):
        a, b = (s0 - 1) % ANGLES, (s0 + ln) % ANGLES
        pa = r[a] * np.array([COS[a], SIN[a]])
        pb = r[b] * np.array([COS[b], SIN[b]])
        k = (s0 + np.arange(ln)) % ANGLES
        d = np.stack([COS[k], SIN[k]], 1)
        e = pb - pa
        den = d[:, 0] * e[1] - d[:, 1] * e[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (pa[0] * e[1] - pa[1] * e[0]) / den
        out[k] = np.where(np.isfinite(t) & (t > 0), t, np.nan)
    return out


#: Gaussian smoothing of the radial profiles across angle bins: sigma 0.8
#: bins, truncated at 3 bins (3 sigma; at most half of a section's >= 12 bins).
_SMOOTH_SIGMA, _SMOOTH_H = 0.8, 3


_SMOOTH_K = np.exp(-0.5 * (np.arange(-_SMOOTH_H, _SMOOTH_H + 1) / _SMOOTH_SIGMA) ** 2)


def radial_profiles(bands: list, spacing: float) -> list:
    """Outer radial profiles of many sections' planar band points, in one pass.

    Per section, about its centre ``c``: the points are binned by angle into
    ``m`` bins of about 1.2 spacings of arc; per bin the outermost cluster of
    radii (gaps over 2.5 spacings split clusters) with enough points
    (stray points, the gaps between fingers are skipped); a circular
    median-of-3 spike filter; Gaussian smoothing over 0.8 bins; linear
    interpolation to the fixed :data:`ANGLES`. The bins of all sections are
    numbered consecutively (section offsets), so the sorting, clustering and
    smoothing run once for all of them (per-section small numpy calls were
    the cost).

    Parameters
    ----------
    bands : list of (p2 (K_i, 2) float, c (2,) float)
        Each section's in-plane points and centre.
    spacing : float

    Returns
    -------
    list of (r (ANGLES,) float, NaN where no data; seen (ANGLES,) bool)
    """
    out = [(np.full(ANGLES, np.nan), np.zeros(ANGLES, bool))] * len(bands)
    use = [i for i, (p2, _) in enumerate(bands) if len(p2) >= 3]
    if not use:
        return out
    cnt = np.array([len(bands[i][0]) for i in use])
    P = np.concatenate([bands[i][0] for i in use])
    d = P - np.repeat(np.array([bands[i][1] for i in use], float), cnt, axis=0)
    r = np.hypot(d[:, 0], d[:, 1])
    th = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    pstart = np.concatenate(([0], np.cumsum(cnt)))
    # estimation bins of ~1.2 spacings of arc (the mean radius per section)
    rm = np.array([r[a:b].mean() for a, b in zip(pstart[:-1], pstart[1:])])
    ms = np.clip(2 * np.pi * np.maximum(rm, spacing) / (1.2 * spacing), 12, ANGLES).astype(np.int64)
    boff = np.concatenate(([0], np.cumsum(ms)))           # first global bin of each section
    M = int(boff[-1])
    mp = np.repeat(ms, cnt)
    b = (th * np.repeat(ms / (2 * np.pi), cnt)).astype(np.int64) % mp + np.repeat(boff[:-1], cnt)
    # clusters along each bin, outermost first: by radius, then a stable
    # (radix) sort by bin (as np.lexsort((-r, b)) up to equal radii, which
    # are interchangeable, at a fraction of its cost)
    order = np.argsort(-r)
    order = order[np.argsort(b[order].astype(np.uint16 if M <= 1 << 16 else np.int64),
                             kind="stable")]
    rs, bs = r[order], b[order]
    newbin = np.concatenate(([True], bs[1:] != bs[:-1]))
    gap = np.concatenate(([0.0], rs[:-1] - rs[1:]))
    brk = newbin | (gap > 2.5 * spacing)
    cid = np.cumsum(brk) - 1
    ccount = np.bincount(cid)
    csum = np.bincount(cid, rs)
    cbin = bs[brk]
    bcount = np.bincount(bs, minlength=M)
    need = np.maximum(1, np.minimum(2, np.ceil(0.25 * bcount[cbin])))
    # the first (outermost) good cluster of each bin
    gi = np.flatnonzero(ccount >= need)
    cg = cbin[gi]
    fst = np.concatenate(([True], cg[1:] != cg[:-1])) if len(cg) else np.zeros(0, bool)
    first = np.full(M, -1)
    first[cg[fst]] = gi[fst]
    val = np.full(M, np.nan)
    w = np.zeros(M)
    ok = first >= 0
    val[ok] = csum[first[ok]] / ccount[first[ok]]
    w[ok] = ccount[first[ok]]
    # spike removal: circular median of 3 (sections with >= 3 seen bins)
    sec = np.repeat(np.arange(len(use)), ms)                  # section of each bin
    j = np.arange(M)
    prv, nxt = j - 1, j + 1
    prv[boff[:-1]] = boff[1:] - 1
    nxt[boff[1:] - 1] = boff[:-1]
    vf = np.where(ok, val, np.nan)
    lo_, hi_ = vf[prv], vf[nxt]
    lo_ = np.where(np.isfinite(lo_), lo_, vf)
    hi_ = np.where(np.isfinite(hi_), hi_, vf)
    med = np.maximum(np.minimum(lo_, vf), np.minimum(np.maximum(lo_, vf), hi_))
    spike = (ok & np.isfinite(med) & (np.abs(val - med) > 3.0 * spacing)
             & (np.bincount(sec, ok, len(use)) >= 3)[sec])
    w[spike] = 0.0
    val[spike] = np.nan
    # weighted circular Gaussian smoothing: one convolution over the
    # sections' circularly padded bins laid end to end (each output only
    # sees its own section's window)
    h = _SMOOTH_H
    rw = np.where(w > 0, np.where(ok, val, 0.0) * w, 0.0)
    ns = len(use)
    ps = np.repeat(np.arange(ns), ms + 2 * h)                  # section of each padded slot
    t = np.arange(len(ps)) - (boff[:-1] + 2 * h * np.arange(ns))[ps] - h
    pad = t % ms[ps] + boff[ps]
    valid = np.arange(M) + 2 * h * sec
    num = np.convolve(rw[pad], _SMOOTH_K, mode="valid")[valid]
    den = np.convolve(w[pad], _SMOOTH_K, mode="valid")[valid]
    sm = np.where(den > 0, num / np.maximum(den, 1e-300), np.nan)
    r_out, seen = _bins_to_angles(sm, den > 0.05, ms, boff)
    for k, i in enumerate(use):
        out[i] = (r_out[k], seen[k])
    return out


@lru_cache(maxsize=None)
def _bin_centres(m: int) -> np.ndarray:
    """Centres of ``m`` equal angle bins, repeated over three turns, (3 m,)."""
    x = (np.arange(m) + 0.5) * (2 * np.pi / m)
    return np.concatenate((x - 2 * np.pi, x, x + 2 * np.pi))


def _bins_to_angles(val: np.ndarray, seen: np.ndarray, ms: np.ndarray, boff: np.ndarray):
    """Periodic linear interpolation of binned profiles to the fixed angles.

    For every section ``s`` (bins ``boff[s] ... boff[s+1] - 1``, ``ms[s]`` of
    them, centred at ``(i + 1/2) 2 pi / m``): the profile interpolated
    between its seen bins, and whether the nearer bins were seen, at
    :data:`THETA`. Bit for bit what ``np.interp`` gives per section on the
    bin centres over three turns (same bracketing, same formula
    ``slope * (x - xp[j]) + fp[j]``), for all sections at once.

    Parameters
    ----------
    val : (M,) float
        Bin values (finite where ``seen``).
    seen : (M,) bool
    ms : (S,) int
        Bins per section (>= 1).
    boff : (S + 1,) int
        First bin of each section, and ``M``.

    Returns
    -------
    r : (S, ANGLES) float
        NaN where not seen.
    seen : (S, ANGLES) bool
    """
    ns = len(ms)
    # the bins over three turns, section after section
    sec3 = np.repeat(np.arange(ns), 3 * ms)
    o3 = 3 * boff[:-1]
    t = np.arange(3 * boff[-1]) - o3[sec3]
    b3 = t % ms[sec3] + boff[sec3]
    X = np.concatenate([_bin_centres(int(m)) for m in ms])
    S = seen[b3]
    # bracket each angle: the last bin centre <= x (a first guess from the
    # bin width, then exact comparisons)
    x = np.broadcast_to(THETA, (ns, ANGLES))
    mm = ms[:, None]
    i = np.clip(np.floor(x * (mm / (2 * np.pi)) - 0.5).astype(np.int64) + mm, 0, 3 * mm - 2)
    i = i + o3[:, None]
    for _ in range(2):
        i += X[i + 1] <= x
        i -= X[i] > x
    # fraction seen: interpolation of the 0/1 flags over all bins
    s0, s1 = S[i].astype(float), S[i + 1].astype(float)
    f = (s1 - s0) / (X[i + 1] - X[i]) * (x - X[i]) + s0
    vis = np.where(X[i] == x, s0, f) > 0.5
    # values: interpolation between the seen bins only
    cs = np.cumsum(S)
    j = cs[i] - 1                                         # last seen bin centre <= x
    XP, FP = X[S], val[b3[S]]
    has = (cs[o3 + 3 * ms - 1] - np.concatenate(([0], cs[o3[1:] - 1]))) > 0
    j = np.clip(j, 0, max(len(XP) - 2, 0))
    if len(XP) >= 2:
        xp0, xp1, fp0, fp1 = XP[j], XP[j + 1], FP[j], FP[j + 1]
        r = np.where(xp0 == x, fp0, (fp1 - fp0) / (xp1 - xp0) * (x - xp0) + fp0)
    else:
        r = np.full((ns, ANGLES), np.nan)
    r = np.where(has[:, None] & vis, r, np.nan)
    return r, vis & has[:, None]


def _ray_polygon_slow(a: np.ndarray) -> np.ndarray:
    b = np.roll(a, -1, axis=0)
    e = b - a                                              # (M, 2)
    dx, dy = COS[:, None], SIN[:, None]                  # (A, 1)
    den = dx * e[None, :, 1] - dy * e[None, :, 0]          # cross(dir, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (dx * a[None, :, 1] - dy * a[None, :, 0]) / -den   # along edge
        tt = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / -den
    tt = -tt
    ok = (s >= 0) & (s < 1) & (tt > 0) & np.isfinite(tt)
    return np.where(ok, tt, 0.0).max(axis=1)


def plain_contours(profiles: list, c2: np.ndarray, o: np.ndarray, u: np.ndarray,
                    v: np.ndarray) -> list:
    """:func:`cut_contour` of many sections without clips or floor at once.

    Parameters
    ----------
    profiles : list of (r (ANGLES,) float, seen (ANGLES,) bool)
        From :func:`radial_profiles`.
    c2 : (S, 2) float
        The profiles' centres (in-plane).
    o, u, v : (S, 3) float
        The planes' origins and bases.

    Returns
    -------
    list of (centre (3,), radius (ANGLES,), axes (4, 2), support) or None
        The same values as :func:`cut_contour`, section by section.
    """
    R = np.stack([r for r, _ in profiles])
    support = np.stack([s for _, s in profiles]).mean(axis=1)
    for k in np.flatnonzero(~np.isfinite(R).all(axis=1)):
        R[k] = fill_circular(R[k])
    # the profile's polygon (S, ANGLES, 2), laid out as cut_contour's
    poly = np.empty(R.shape + (2,))
    poly[..., 0] = c2[:, :1] + R * COS
    poly[..., 1] = c2[:, 1:] + R * SIN
    g = _polygon_centroids(poly)
    ru = _ray_polygons(poly, g)
    out = []
    for k in range(len(R)):
        if support[k] < 0.15:
            out.append(None)
            continue
        rk = ru[k]
        if (rk <= 0).any():
            rk[rk <= 0] = np.nan
            rk = fill_circular(rk)
        out.append((o[k] + g[k, 0] * u[k] + g[k, 1] * v[k], rk, PLAIN_AXES.copy(),
                    float(support[k])))
    return out


def _polygon_centroids(poly: np.ndarray) -> np.ndarray:
    """Area centroids (S, 2) of S closed polygons (S, M, 2) (the vertex mean
    where the area is near zero)."""
    x, y = poly[..., 0], poly[..., 1]
    xn = np.concatenate((x[:, 1:], x[:, :1]), axis=1)
    yn = np.concatenate((y[:, 1:], y[:, :1]), axis=1)
    cr = x * yn - xn * y
    a = cr.sum(axis=1) / 2.0
    g = np.stack([((x + xn) * cr).sum(axis=1), ((y + yn) * cr).sum(axis=1)], 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        g /= (6.0 * a)[:, None]
    for k in np.flatnonzero(np.abs(a) < 1e-12):
        g[k] = poly[k].mean(0)
    return g


def _ray_polygons(poly: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Farthest crossing of the rays from each centre (S, 2) at the fixed
    angles with its closed polygon (S, M, 2): (S, ANGLES) distances (0 where
    none). Star-shaped polygons with vertices in angular order interpolate
    the radius between their vertices (exact along the edges' chords up to
    second order)."""
    a = poly - c[:, None, :]
    ang = np.arctan2(a[..., 1], a[..., 0])
    d = np.diff(np.concatenate([ang, ang[:, :1]], axis=1), axis=1)
    d = np.mod(d + np.pi, 2 * np.pi) - np.pi
    star = (d > 0).all(axis=1) & (np.abs(d.sum(axis=1) - 2 * np.pi) < 1e-6)
    un = ang[:, :1] + np.concatenate([np.zeros((len(a), 1)), np.cumsum(d[:, :-1], axis=1)], axis=1)
    rad = np.hypot(a[..., 0], a[..., 1])
    x3 = np.concatenate([un - 2 * np.pi, un, un + 2 * np.pi], axis=1)
    y3 = np.concatenate([rad, rad, rad], axis=1)
    out = np.empty((len(a), ANGLES))
    for k in range(len(a)):
        out[k] = np.interp(THETA, x3[k], y3[k]) if star[k] else _ray_polygon_slow(a[k])
    return out


@dataclass
class Clip:
    """Half-space ``(p - point) . normal <= 0`` kept; ``axis`` = which quadrant
    axis the opening sits on; ``mode`` 'split' (two ends), 'pin' (the axis
    vertex at the middle of the clipped part) or 'cut' (clip only)."""

    point: np.ndarray
    normal: np.ndarray
    axis: int
    mode: str


def _clip_r(c2, o, u, v, n, clip: Clip) -> np.ndarray:
    """Distance along each fixed-angle ray from in-plane ``c2`` to the clip
    plane (inf where the ray does not reach it)."""
    base = o + c2[0] * u + c2[1] * v
    a = np.array([u @ clip.normal, v @ clip.normal])
    b = float((clip.point - base) @ clip.normal)
    ae = a[0] * COS + a[1] * SIN
    with np.errstate(divide="ignore"):
        t = np.where(ae > 1e-9, b / ae, np.inf)
    return np.where(t > 0, t, np.inf) if b > 0 else np.where(ae > 1e-9, 0.0, np.inf)


def _floor_r(c2, o, u, v, y0: float) -> np.ndarray:
    base = o + c2[0] * u + c2[1] * v
    ay = u[1] * COS + v[1] * SIN
    with np.errstate(divide="ignore"):
        t = np.where(ay < -1e-6, (y0 - base[1]) / ay, np.inf)
    return np.where(t > 0, t, np.inf)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Circular runs of True: (start, length)."""
    m = len(mask)
    if mask.all():
        return [(0, m)]
    if not mask.any():
        return []
    s = int(np.flatnonzero(~mask)[0])
    rolled = np.roll(mask, -s)
    out = []
    i = 0
    while i < m:
        if rolled[i]:
            j = i
            while j < m and rolled[j]:
                j += 1
            out.append(((i + s) % m, j - i))
            i = j
        else:
            i += 1
    return out


def cut_band(cloud: PartCloud, o, n, u, v, spacing, rlim, clips=(), main_only=False):
    """A section's band points in its plane, the first half of a cut.

    Returns
    -------
    (p2 (K, 2) float, c2 (2,) float) or None
        The slab points (two spacings thick), moved along their tangent
        planes into the cutting plane, in the ``u, v`` basis (the main loop
        only with ``main_only``), and the centre of their bounding box
        within the clip half-spaces; None with fewer than 8 points.
    """
    half = spacing                                     # slab 2 spacings thick
    p, m, dist = cloud.slab(o, n, half, rlim)
    if len(p) < 8:
        return None
    B = np.array([u, v])
    p2 = (p - o) @ B.T
    if m is not None:
        p2 = p2 + tilt_shift(dist, m, n, B, half)
    if main_only:
        comps = split_loops(p2, GAP_FACTOR * spacing, 4)
        if comps:
            keep = comps[0]
            p, p2 = p[keep], p2[keep]
    # the centre of the points inside the clip half-spaces (a little beyond,
    # for the ends)
    pk = p2
    if clips:
        keep = np.ones(len(p2), bool)
        for cl in clips:
            keep &= (p - cl.point) @ cl.normal <= 3 * spacing
        pk = p2[keep] if keep.sum() >= 8 else p2
    return p2, 0.5 * (pk.min(0) + pk.max(0))


def cut_contour(r, seen, c2, o, n, u, v, spacing, clips=(), floor=None):
    """A section's contour from its radial profile, the second half of a cut
    (:func:`cut_band`, then :func:`radial_profiles`).

    Returns (centre (3,), radius (ANGLES,), axes (4, 2), support) or None
    when the profile saw under 15 % of the contour."""
    support = float(seen.mean())
    if support < 0.15:
        return None
    if floor is not None:
        # the soles on the floor are hidden from a scanner: close the
        # unseen arc straight across (then clip at the floor), not down
        # to the floor, which would widen the foot under its rounded edges
        r = _fill_chords(r, seen)
    r = fill_circular(r)
    if floor is not None:
        r = np.minimum(r, _floor_r(c2, o, u, v, floor))
    rc = r.copy()
    for cl in clips:
        rc = np.minimum(rc, _clip_r(c2, o, u, v, n, cl))
    poly = c2 + np.stack([rc * COS, rc * SIN], 1)
    g = _polygon_centroids(poly[None])[0]
    # resample the unclipped profile about the centroid, clip again
    poly_u = c2 + np.stack([r * COS, r * SIN], 1)
    ru = _ray_polygons(poly_u[None], g[None])[0]
    if (ru <= 0).any():
        ru[ru <= 0] = np.nan
        ru = fill_circular(ru)
    rcl = ru.copy()
    axes = PLAIN_AXES.copy()
    for cl in clips:
        rk = _clip_r(g, o, u, v, n, cl)
        active = rk < ru
        rcl = np.minimum(rcl, rk)
        if cl.mode == "cut":
            continue
        runs = _runs(active)
        if not runs:
            if cl.mode == "split":       # keep the two ends apart
                q = cl.axis
                axes[q] = (q * np.pi / 2 - _MIN_SPLIT, q * np.pi / 2 + _MIN_SPLIT)
            continue
        # the run nearest the clip's axis direction
        q = cl.axis
        qa = q * ANGLES // 4
        best = min(runs, key=lambda sl: min(
            (abs(((sl[0] + k) - qa + ANGLES / 2) % ANGLES - ANGLES / 2) for k in range(sl[1]))))
        s0, ln = best
        # refine the ends by interpolation of (ru - rk)
        diff = ru - np.minimum(rk, 1e9)
        e0 = s0                                       # first active sample
        e1 = (s0 + ln - 1) % ANGLES                   # last active sample
        pb, nb = (e0 - 1) % ANGLES, e0
        fb = diff[pb] / (diff[pb] - diff[nb]) if diff[pb] != diff[nb] else 0.5
        th_b = (pb + np.clip(fb, 0, 1)) * (2 * np.pi / ANGLES)
        pa, na = e1, (e1 + 1) % ANGLES
        fa = diff[pa] / (diff[pa] - diff[na]) if diff[pa] != diff[na] else 0.5
        th_a = (pa + np.clip(fa, 0, 1)) * (2 * np.pi / ANGLES)
        # express around the axis angle
        ax = q * np.pi / 2
        tb = ax + (((th_b - ax) + np.pi) % (2 * np.pi) - np.pi)
        ta = ax + (((th_a - ax) + np.pi) % (2 * np.pi) - np.pi)
        lim = np.pi / 2 * 0.8
        tb = float(np.clip(tb, ax - lim, ax - _MIN_SPLIT))
        ta = float(np.clip(ta, ax + _MIN_SPLIT, ax + lim))
        if cl.mode == "split":
            axes[q] = (tb, ta)
        else:
            mid = 0.5 * (tb + ta)
            axes[q] = (mid, mid)
    centre = o + g[0] * u + g[1] * v
    return centre, rcl, axes, support
