"""Parametric wire frame: key and assistant sections along the skeleton
(paper section 3.1) with the displacement/orientation constraints of
equation (1).

Layout (internal frame: X = subject's left, Y = up, Z = front, metres)
---------------------------------------------------------------------
Every body gets the same sections, in the same order (their number depends
only on the ``density`` parameter, see :func:`section_plan`), so the sweep
surface built on them has one triangle list for every body.

``torso`` + ``head`` (one tube, planes of normal ~+Y, bottom to top)
    key ``crotch`` (just above the crotch), ``pelvis``, ``waist``,
    ``chest``, ``armpit`` (plane through both armpits), clipped levels,
    ``shoulder`` (plane through both shoulder points), ``neck``, then the
    head rings up to ``head`` (the head cap's base), capped at the calvaria.
    Between the armpit and the shoulder planes the rings are *clipped* by
    the sagittal planes through the armpits (normal X, as the paper splits
    the arms from the torso): their lateral vertex is split in two, the ends
    of the front and back arcs on the clip plane. Those ends, the armpit
    ring's and the shoulder ring's lateral points form each side's opening
    loop Ln (fig. 11b).
``arm_left`` / ``arm_right`` (normals interpolated from the armhole
    plane's X to the bones through elbow and wrist)
    key ``armhole`` (Sa: parallel to Ln, a little outwards), ``elbow``,
    ``wrist``, ``hand`` (the hand cap's base), capped at the finger tip.
``leg_left`` / ``leg_right`` (normal ~-Y, top to bottom)
    key ``thigh`` (just below the crotch), ``knee``, ``ankle_top``, clipped
    levels with key ``ankle`` among them, ``sole`` (the lowest ring), capped
    under the heel. From ``ankle_top`` down the rings are clipped in front
    by a plane across the instep (normal = the foot's axis): the opening
    loop Lf where the foot joins.
``foot_left`` / ``foot_right`` (vertical planes, normal = foot axis)
    key ``instep`` (parallel to Lf, a little forwards), ``toe`` (the toe
    cap's base), capped at the toe tip.

Contours
--------
Each section's contour is a radial function ``r(theta)`` about the
section's centre (the contour's centroid) at :data:`ANGLES` fixed angles in
the plane basis ``u = normalize(n x Az)`` (the paper's principal axis
``Dp = N x Az``; ``u = normalize(Y x n)`` on the feet, whose normals are
nearly parallel to Z), ``v = n x u``. It is estimated from the points in a
slab around the plane (restricted to the section's body parts and to a
radius), each moved to where its tangent plane crosses the cutting plane,
taking the outermost consistent crossing per angle (scan noise, stray
points and the gaps between fingers or toes are ignored), smoothed over
about a point spacing, and filled where the scan saw nothing (across
angles; downwards on the feet, the floor plane; a section seeing too little
is interpolated from its neighbours in the part).

Equation (1)
------------
Per region (two consecutive key sections ``Ss``, ``Se`` of a part and the
assistant sections between them, ``t`` = 0 ... 1) the wire frame stores
``R(t)``, the rotation from ``Ss``'s frame to the section's, and ``d(t)``,
the translation of the centre from ``Cs`` (so ``R(0) = I``, ``d(0) = 0``,
``|d(1)| = |CsCe|``), plus each section's residuals from the interpolation
of the two key sections (frame and radial contour). :func:`region_frames`
rebuilds every section from the key sections and those residuals, and
:func:`apply_edit` moves or reshapes a key section and updates its regions.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from .errors import FeatureError
from .slicing import GAP_FACTOR, split_loops

__all__ = [
    "ANGLES",
    "WireSection",
    "Region",
    "WireFrame",
    "PART_NAMES",
    "section_plan",
    "build_wireframe",
    "apply_edit",
    "region_frames",
    "wireframe_lines",
    "contour_points",
    "default_density",
]

#: Radial samples per contour (a multiple of 4: the quadrant axes are samples).
ANGLES = 128

#: Part names of the wire frame, and the label of :data:`o3dbody.features.PARTS`
#: each one's vertices carry (the feet belong to the legs).
PART_NAMES = ("torso", "head", "arm_left", "arm_right", "leg_left", "leg_right",
              "foot_left", "foot_right")
PART_LABEL = {"torso": 1, "head": 0, "arm_left": 2, "arm_right": 3, "leg_left": 4,
              "leg_right": 5, "foot_left": 4, "foot_right": 5}

_SIDES = (("left", 1.0), ("right", -1.0))
#: The hand cap's base, as a fraction of the wrist -> finger tip length from the tip.
HAND_CAP = 0.3
#: The head cap's base, as a fraction of the neck -> calvaria height.
HEAD_CAP = 0.72
#: The thighs' top rings below the crotch and the trunk's bottom ring above
#: it, as fractions of the stature.
LEG_TOP = 0.01
TRUNK_BOTTOM = 0.01
_X = np.array([1.0, 0.0, 0.0])
_Y = np.array([0.0, 1.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])
_TH = np.arange(ANGLES) * (2.0 * np.pi / ANGLES)
_COS, _SIN = np.cos(_TH), np.sin(_TH)
#: Quadrant axes of an ordinary section (see :attr:`WireSection.axes`).
_AXES0 = np.tile((np.arange(4) * (np.pi / 2))[:, None], (1, 2))
#: Smallest half-angle of a split axis's opening (the clipped part), radians:
#: the two ends of a split stay apart even where the clip barely cuts.
_MIN_SPLIT = 2.0 * np.pi / ANGLES

# Assistant-section intervals per region at density 1 (tuned so that at the
# default resolution the spacing between sections is about the spacing of
# the vertices along them on an adult).
_BASE = {
    "torso": (("crotch", "pelvis", 2), ("pelvis", "waist", 4), ("waist", "chest", 3),
              ("chest", "armpit", 1), ("armpit", "shoulder", 3), ("shoulder", "neck", 2)),
    "head": (("neck", "head", 7),),
    "arm": (("armhole", "arm_root", 4), ("arm_root", "elbow", 8), ("elbow", "wrist", 14),
            ("wrist", "hand", 10)),
    "leg": (("thigh", "knee", 9), ("knee", "ankle_top", 18), ("ankle_top", "ankle", 2),
            ("ankle", "sole", 3)),
    "foot": (("instep", "toe", 6),),
}


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class WireSection:
    """One planar section of the wire frame.

    Attributes
    ----------
    name : str
        ``part/index`` plus ``:label`` for key sections.
    part : str
        One of :data:`PART_NAMES`.
    key : bool
        Key section (at a feature point) or assistant section.
    label : str or None
        Feature name of a key section (``'elbow'``, ...).
    origin : (3,) float64
        The plane's point on the skeleton.
    normal, u, v : (3,) float64
        Unit normal (pointing along the part, distally) and in-plane basis;
        ``u`` is the principal axis ``Dp``.
    centre : (3,) float64
        Centroid of the contour (on the plane).
    radius : (ANGLES,) float64
        Contour ``centre + r_k (cos t_k u + sin t_k v)``, ``t_k = 2 pi k / ANGLES``.
    axes : (4, 2) float64
        For each quadrant axis q (directions u, v, -u, -v): the angle where
        the arc before it ends and the one after it starts. Equal (``q pi / 2``)
        on an ordinary axis; different on a split axis (the contour's clipped
        part between them is the opening); one moved angle on a pinned axis.
    split : tuple of int
        The split axes (0..3).
    support : float
        Fraction of the contour the data saw (1 on a closed mesh).
    """

    name: str
    part: str
    key: bool
    label: str | None
    origin: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    axes: np.ndarray
    split: tuple = ()
    support: float = 1.0

    @property
    def frame(self) -> np.ndarray:
        """(3, 3) rotation, columns ``u, v, normal``."""
        return np.stack([self.u, self.v, self.normal], axis=1)


@dataclass(frozen=True)
class Region:
    """Equation (1) between two key sections of one part.

    Attributes
    ----------
    part : str
    start, end : int
        Indices (into :attr:`WireFrame.sections`) of ``Ss`` and ``Se``.
    members : (K,) int array
        Indices of all sections of the region, ``Ss`` first, ``Se`` last.
    t : (K,) float64
        Parameter of each, 0 ... 1 (evenly spaced).
    R : (K, 3, 3) float64
        ``R(t)``: rotation from ``Ss``'s frame to the section's frame.
    d : (K, 3) float64
        ``d(t)``: translation of the centre from ``Cs``.
    frame_residual : (K, 3, 3) float64
        Section frame relative to the frame interpolated between ``Ss`` and
        ``Se`` (slerp): ``F = slerp(Fs, Fe, t) @ residual``.
    centre_residual : (K, 3) float64
        Centre minus the interpolated centre, in the interpolated frame.
    radius_residual : (K, ANGLES) float64
        Radius minus the interpolated radius.
    axes_residual : (K, 4, 2) float64
    """

    part: str
    start: int
    end: int
    members: np.ndarray
    t: np.ndarray
    R: np.ndarray
    d: np.ndarray
    frame_residual: np.ndarray
    centre_residual: np.ndarray
    radius_residual: np.ndarray
    axes_residual: np.ndarray

    def step(self, i: int, cs) -> tuple[np.ndarray, np.ndarray]:
        """``R, d`` of equation (1) between members ``i`` and ``i + 1``:
        ``P[i+1] = R P[i] + d`` maps section ``i``'s plane (world points) onto
        section ``i + 1``'s; ``cs`` is the centre of ``Ss``."""
        Ri = self.R[i + 1] @ self.R[i].T
        ci = np.asarray(cs, float) + self.d[i]
        return Ri, np.asarray(cs, float) + self.d[i + 1] - Ri @ ci


@dataclass(frozen=True)
class WireFrame:
    """Sections of one body, their regions and the transition data.

    Attributes
    ----------
    sections : tuple of WireSection
        In plan order (see :func:`section_plan`).
    regions : tuple of Region
    parts : dict of str -> (int, int)
        Each part's section index range ``[first, last]`` (inclusive).
    density : float
    points : dict of str -> (3,) array
        Fixed points of the transitions and caps: ``crotch`` (the extra
        vertex of the crotch section), ``tip:<part>`` (cap poles).
    caps : dict of str -> dict
        Per cap (``head``, ``hand_left``, ``heel_left``, ``toe_left`` ...):
        ``base`` section index, ``tip`` (3,), ``axis`` (3,), ``centre`` (3,)
        the rays' origin, ``points`` (P, 3) the body points beyond the base,
        ``floor`` (y of the floor under the feet, or None), ``depth`` and
        ``radius`` (cap length and base radius); :mod:`o3dbody.sweep` places
        the cap vertices from them.
    spacing : float
    """

    sections: tuple
    regions: tuple
    parts: dict
    density: float
    points: dict = field(default_factory=dict)
    caps: dict = field(default_factory=dict)
    spacing: float = 0.0

    def index(self, name: str) -> int:
        """Index of the section named ``part:label`` (key) or ``part/i``."""
        for i, s in enumerate(self.sections):
            if s.name == name or (s.label and f"{s.part}:{s.label}" == name):
                return i
        raise KeyError(name)

    def of_part(self, part: str) -> list[WireSection]:
        a, b = self.parts[part]
        return list(self.sections[a:b + 1])


# --------------------------------------------------------------------------- plan


def default_density(resolution: int) -> float:
    """Section density matching a sweep resolution: sections about as far
    apart along the body as the resolution's vertices are along them
    (``resolution / 16``)."""
    return float(resolution) / 16.0


def _count(n: int, density: float) -> int:
    return max(1, int(round(n * float(density))))


def section_plan(density: float = 1.0) -> list[tuple[str, list[tuple[str | None, int, str]]]]:
    """The sections of every wire frame, independent of the body.

    Parameters
    ----------
    density : float
        Multiplies the number of assistant sections of every region (> 0).

    Returns
    -------
    list of (part, [(label or None, region, kind)])
        Per part in :data:`PART_NAMES` order, its sections in order: the key
        label (None for assistants), the index of the region it is in (a key
        section between two regions counts for the later one) and its kind,
        ``'full'``, ``'clip'`` (split axis), ``'pin'`` (pinned axis).
    """
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a finite number > 0, got {density!r}")
    out = []
    for part in PART_NAMES:
        base = _BASE[part.split("_")[0]]
        secs: list[tuple[str | None, int, str]] = []
        for ri, (a, b, n) in enumerate(base):
            k = _count(n, density)
            if ri == 0:
                secs.append((a, 0, _kind(part, a, None)))
            for j in range(1, k):
                secs.append((None, ri, _kind(part, None, (a, b))))
            secs.append((b, ri, _kind(part, b, None)))
        out.append((part, secs))
    return out


def _kind(part: str, label, region) -> str:
    if part == "torso":
        if label in ("armpit", "shoulder"):
            return "pin"
        if label is None and region == ("armpit", "shoulder"):
            return "clip"
    if part.startswith("leg"):
        if label == "ankle_top":
            return "pin"
        if label in ("ankle", "sole") or (label is None and region in (("ankle_top", "ankle"),
                                                                         ("ankle", "sole"))):
            return "clip"
    return "full"


# --------------------------------------------------------------------------- small geometry


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    n = np.sqrt(v @ v)
    return v / n if n > 0 else v


def _cross3(a, b) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _basis(n: np.ndarray, foot: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``u = normalize(n x Az)`` (``normalize(Y x n)`` on the feet), ``v = n x u``."""
    if foot:
        u = _cross3(_Y, n)
    else:
        u = _cross3(n, _Z)
    if u @ u < 1e-10:
        u = _cross3(n, _X)
    u = _unit(u)
    return u, _cross3(n, u)


def _slerp_dirs(a: np.ndarray, b: np.ndarray, ts) -> list[np.ndarray]:
    """Unit directions slerped from ``a`` to ``b`` at each parameter of ``ts``
    (the angle between them computed once)."""
    a, b = _unit(a), _unit(b)
    c = float(np.clip(a @ b, -1.0, 1.0))
    w = np.arccos(c)
    if w < 1e-8:
        return [_unit((1 - t) * a + t * b) for t in ts]
    sw = np.sin(w)
    return [_unit((np.sin((1 - t) * w) * a + np.sin(t * w) * b) / sw) for t in ts]


def _rot_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    w = np.arccos(c)
    if w < 1e-9:
        return np.zeros(3)
    if np.pi - w < 1e-6:                       # 180 degrees: axis from R + I
        M = (R + np.eye(3)) / 2.0
        ax = _unit(M[:, int(np.argmax(np.diag(M)))])
        return ax * w
    ax = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * np.sin(w))
    return ax * w


def _rot_exp(r: np.ndarray) -> np.ndarray:
    w = float(np.sqrt(r @ r))
    if w < 1e-12:
        return np.eye(3)
    k = r / w
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(w) * K + (1 - np.cos(w)) * (K @ K)


def _slerp_frame(Fa: np.ndarray, Fb: np.ndarray, t: float) -> np.ndarray:
    return Fa @ _rot_exp(t * _rot_log(Fa.T @ Fb))


def contour_points(s: WireSection, theta=None) -> np.ndarray:
    """3-D contour points of a section at angles ``theta`` (default the
    :data:`ANGLES` samples), (K, 3)."""
    if theta is None:
        r, c, sn = s.radius, _COS, _SIN
    else:
        th = np.mod(np.asarray(theta, float), 2 * np.pi)
        r = np.interp(th, np.r_[_TH, 2 * np.pi], np.r_[s.radius, s.radius[0]])
        c, sn = np.cos(th), np.sin(th)
    return s.centre + (r * c)[:, None] * s.u + (r * sn)[:, None] * s.v


# --------------------------------------------------------------------------- contour estimation


class _Cloud:
    """Points of a set of part labels, with float32 columns for fast slabs."""

    def __init__(self, points: np.ndarray, normals: np.ndarray, mask: np.ndarray):
        idx = np.flatnonzero(mask)
        self.p = np.take(points, idx, axis=0)
        self.n = np.take(normals, idx, axis=0) if normals is not None else None
        self.c = np.ascontiguousarray(self.p.T.astype(np.float32))
        self._ysort = None

    def slab(self, o: np.ndarray, n: np.ndarray, half: float, rlim: float):
        n32 = n.astype(np.float32)
        off = np.float32(o @ n)
        if n32[0] == 0 and n32[2] == 0 and abs(n32[1]) == 1:
            # horizontal sections (trunk, legs): a range of the points sorted
            # by height, then the same test on it (same points, same order)
            if self._ysort is None:
                o_ = np.argsort(self.c[1], kind="stable")
                self._ysort = (o_, self.c[1][o_])
            perm, ys = self._ysort
            lo, hi = np.searchsorted(ys, [abs(off) - half - 1e-3, abs(off) + half + 1e-3])
            cand = np.sort(perm[lo:hi])
            d = self.c[1][cand] * n32[1]
            sel = cand[np.abs(d - off) <= half]
        else:
            d = self.c[0] * n32[0]
            d += self.c[1] * n32[1]
            d += self.c[2] * n32[2]
            sel = np.flatnonzero(np.abs(d - off) <= half)
        q = np.take(self.p, sel, axis=0) - o             # (np.take: fast row gathers)
        dist = q @ n
        inpl = q - dist[:, None] * n
        keep = np.flatnonzero((inpl * inpl).sum(1) <= rlim * rlim)
        sel = sel[keep]
        return (np.take(self.p, sel, axis=0),
                np.take(self.n, sel, axis=0) if self.n is not None else None, dist[keep])


def _tilt(d: np.ndarray, m: np.ndarray, n: np.ndarray, B: np.ndarray, half: float) -> np.ndarray:
    """In-plane shift (K, 2) from each slab point's projection to where its
    tangent plane meets the cutting plane (clipped to the slab half-width)."""
    c = m @ n
    g = m @ B.T
    g2 = (g * g).sum(1)
    f = d * c / np.maximum(g2, 1e-12)
    lim = half / np.maximum(np.abs(f) * np.sqrt(g2), 1e-300)
    f *= np.minimum(1.0, lim)
    return f[:, None] * g


def _fill_circular(r: np.ndarray) -> np.ndarray:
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
        pa = r[a] * np.array([_COS[a], _SIN[a]])
        pb = r[b] * np.array([_COS[b], _SIN[b]])
        k = (s0 + np.arange(ln)) % ANGLES
        d = np.stack([_COS[k], _SIN[k]], 1)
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


def _radial_profiles(bands: list, spacing: float) -> list:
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
    :data:`_TH`. Bit for bit what ``np.interp`` gives per section on the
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
    x = np.broadcast_to(_TH, (ns, ANGLES))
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


def _ray_polygon(poly: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Farthest crossing of the rays from ``c`` at the fixed angles with a
    closed polygon (M, 2); (ANGLES,) distances (0 where none)."""
    a = poly - c
    ang = np.arctan2(a[:, 1], a[:, 0])
    d = np.diff(np.concatenate([ang, ang[:1]]))
    d = np.mod(d + np.pi, 2 * np.pi) - np.pi
    if (d > 0).all() and abs(d.sum() - 2 * np.pi) < 1e-6:
        # star-shaped about c, vertices in angular order: interpolate the
        # polygon's radius between its vertices (exact along the edges'
        # chords up to second order)
        un = ang[0] + np.concatenate([[0.0], np.cumsum(d[:-1])])
        rad = np.hypot(a[:, 0], a[:, 1])
        x = np.concatenate([un - 2 * np.pi, un, un + 2 * np.pi])
        y = np.concatenate([rad, rad, rad])
        return np.interp(_TH, x, y)
    return _ray_polygon_slow(a)


def _ray_polygon_slow(a: np.ndarray) -> np.ndarray:
    b = np.roll(a, -1, axis=0)
    e = b - a                                              # (M, 2)
    dx, dy = _COS[:, None], _SIN[:, None]                  # (A, 1)
    den = dx * e[None, :, 1] - dy * e[None, :, 0]          # cross(dir, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (dx * a[None, :, 1] - dy * a[None, :, 0]) / -den   # along edge
        tt = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / -den
    tt = -tt
    ok = (s >= 0) & (s < 1) & (tt > 0) & np.isfinite(tt)
    return np.where(ok, tt, 0.0).max(axis=1)


def _polygon_centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))
    cr = x * yn - xn * y
    a = cr.sum() / 2.0
    if abs(a) < 1e-12:
        return poly.mean(0)
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6.0 * a)


def _plain_contours(profiles: list, c2: np.ndarray, o: np.ndarray, u: np.ndarray,
                    v: np.ndarray) -> list:
    """:func:`_cut_contour` of many sections without clips or floor at once.

    Parameters
    ----------
    profiles : list of (r (ANGLES,) float, seen (ANGLES,) bool)
        From :func:`_radial_profiles`.
    c2 : (S, 2) float
        The profiles' centres (in-plane).
    o, u, v : (S, 3) float
        The planes' origins and bases.

    Returns
    -------
    list of (centre (3,), radius (ANGLES,), axes (4, 2), support) or None
        The same values as :func:`_cut_contour`, section by section.
    """
    R = np.stack([r for r, _ in profiles])
    support = np.stack([s for _, s in profiles]).mean(axis=1)
    for k in np.flatnonzero(~np.isfinite(R).all(axis=1)):
        R[k] = _fill_circular(R[k])
    # the profile's polygon (S, ANGLES, 2), laid out as _cut_contour's
    poly = np.empty(R.shape + (2,))
    poly[..., 0] = c2[:, :1] + R * _COS
    poly[..., 1] = c2[:, 1:] + R * _SIN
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
            rk = _fill_circular(rk)
        out.append((o[k] + g[k, 0] * u[k] + g[k, 1] * v[k], rk, _AXES0.copy(),
                    float(support[k])))
    return out


def _polygon_centroids(poly: np.ndarray) -> np.ndarray:
    """:func:`_polygon_centroid` of S closed polygons (S, M, 2) -> (S, 2)."""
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
    """:func:`_ray_polygon` of S polygons (S, M, 2) about centres (S, 2) ->
    (S, ANGLES)."""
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
        out[k] = np.interp(_TH, x3[k], y3[k]) if star[k] else _ray_polygon_slow(a[k])
    return out


@dataclass
class _Clip:
    """Half-space ``(p - point) . normal <= 0`` kept; ``axis`` = which quadrant
    axis the opening sits on; ``mode`` 'split' (two ends), 'pin' (the axis
    vertex at the middle of the clipped part) or 'cut' (clip only)."""

    point: np.ndarray
    normal: np.ndarray
    axis: int
    mode: str


def _clip_r(c2, o, u, v, n, clip: _Clip) -> np.ndarray:
    """Distance along each fixed-angle ray from in-plane ``c2`` to the clip
    plane (inf where the ray does not reach it)."""
    base = o + c2[0] * u + c2[1] * v
    a = np.array([u @ clip.normal, v @ clip.normal])
    b = float((clip.point - base) @ clip.normal)
    ae = a[0] * _COS + a[1] * _SIN
    with np.errstate(divide="ignore"):
        t = np.where(ae > 1e-9, b / ae, np.inf)
    return np.where(t > 0, t, np.inf) if b > 0 else np.where(ae > 1e-9, 0.0, np.inf)


def _floor_r(c2, o, u, v, y0: float) -> np.ndarray:
    base = o + c2[0] * u + c2[1] * v
    ay = u[1] * _COS + v[1] * _SIN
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


def _cut_band(cloud: _Cloud, o, n, u, v, spacing, rlim, clips=(), main_only=False):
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
        p2 = p2 + _tilt(dist, m, n, B, half)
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


def _cut_contour(r, seen, c2, o, n, u, v, spacing, clips=(), floor=None):
    """A section's contour from its radial profile, the second half of a cut
    (:func:`_cut_band`, then :func:`_radial_profiles`).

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
    r = _fill_circular(r)
    if floor is not None:
        r = np.minimum(r, _floor_r(c2, o, u, v, floor))
    rc = r.copy()
    for cl in clips:
        rc = np.minimum(rc, _clip_r(c2, o, u, v, n, cl))
    poly = c2 + np.stack([rc * _COS, rc * _SIN], 1)
    g = _polygon_centroid(poly)
    # resample the unclipped profile about the centroid, clip again
    poly_u = c2 + np.stack([r * _COS, r * _SIN], 1)
    ru = _ray_polygon(poly_u, g)
    if (ru <= 0).any():
        ru[ru <= 0] = np.nan
        ru = _fill_circular(ru)
    rcl = ru.copy()
    axes = _AXES0.copy()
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


# --------------------------------------------------------------------------- building


def _need(lm: dict, joints: dict, names) -> None:
    for nm in names:
        src, key = nm.split(":")
        d = lm if src == "lm" else joints
        if key not in d or d[key] is None:
            what = "feature point" if src == "lm" else "joint"
            raise FeatureError(f"cannot build the wire frame: the {what} '{key}' was not found "
                               "on this body")


def _pos(x) -> np.ndarray:
    return np.asarray(getattr(x, "position", x), float)


def build_wireframe(points, normals, features, joints, spacing: float,
                    density: float = 1.0) -> WireFrame:
    """Key and assistant sections of a body, with the constraints of eq. (1).

    Parameters
    ----------
    points : (K, 3) float array
        Cleaned body cloud, internal frame (X left, Y up, Z front), metres.
    normals : (K, 3) float array or None
        Outward unit normals.
    features : o3dbody.features.FeatureResult
        Landmarks, part labels (``parts``) and key-section heights.
    joints : dict of str -> (3,) array
        Skeleton joints.
    spacing : float
        Working point spacing (metres).
    density : float
        Assistant-section multiplier (see :func:`section_plan`).

    Returns
    -------
    WireFrame

    Raises
    ------
    FeatureError
        A feature point or joint the wire frame needs is missing, or a part
        has too few points to cut.
    """
    P = np.asarray(points, float)
    N = None if normals is None else np.asarray(normals, float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 100:
        raise ValueError(f"points must have shape (K, 3) with K >= 100, got {P.shape}")
    if not (np.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be finite and > 0, got {spacing!r}")
    lm = dict(getattr(features, "landmarks", {}) or {})
    parts = np.asarray(features.parts)
    J = {k: np.asarray(v, float) for k, v in (joints or {}).items() if v is not None}
    _need(lm, J, ["lm:calvaria", "lm:crotch", "lm:armpit_left", "lm:armpit_right",
                  "lm:shoulder_left", "lm:shoulder_right", "lm:finger_tip_left",
                  "lm:finger_tip_right", "lm:toe_tip_left", "lm:toe_tip_right",
                  "joint:neck", "joint:elbow_left", "joint:elbow_right", "joint:wrist_left",
                  "joint:wrist_right", "joint:knee_left", "joint:knee_right",
                  "joint:ankle_left", "joint:ankle_right", "joint:shoulder_left",
                  "joint:shoulder_right", "joint:hip_left", "joint:hip_right"])
    plan = dict(section_plan(density))
    b = _Builder(P, N, parts, lm, J, float(spacing), plan, float(density))
    return b.build()


class _Builder:
    def __init__(self, P, N, parts, lm, J, spacing, plan, density):
        self.P, self.N, self.parts, self.lm, self.J = P, N, parts, lm, J
        self.s = spacing
        self.plan = plan
        self.density = density
        self.sections: list[WireSection] = []
        self.partrange: dict = {}
        self.points: dict = {}
        self.caps: dict = {}
        self.top = float(_pos(lm["calvaria"])[1])
        self.bottom = float(np.percentile(P[:, 1], 0.05))
        self.H = self.top - self.bottom
        if not self.H > 0.3:
            raise FeatureError("cannot build the wire frame: the body is too short")
        self.sole = min(0.0, self.bottom) if self.bottom < 0.02 * self.H else self.bottom
        self._clouds = {}

    # clouds by label set
    def cloud(self, labels: tuple) -> _Cloud:
        if labels not in self._clouds:
            m = np.isin(self.parts, labels)
            if m.sum() < 50:
                raise FeatureError(f"cannot build the wire frame: too few points labelled "
                                   f"{labels} on this body")
            self._clouds[labels] = _Cloud(self.P, self.N, m)
        return self._clouds[labels]

    def lmp(self, k):
        return _pos(self.lm[k])

    # ------------------------------------------------------------------ main
    def build(self) -> WireFrame:
        self._torso_head()
        for side, s in _SIDES:
            self._arm(side, s)
        info = {side: self._leg(side, s) for side, s in _SIDES}
        for side, s in _SIDES:
            self._foot(side, s, info[side])
        self._repair()
        self._smooth_hands()
        regions = self._regions()
        return WireFrame(sections=tuple(self.sections), regions=tuple(regions),
                         parts=dict(self.partrange), density=self.density,
                         points=dict(self.points), caps=dict(self.caps), spacing=self.s)

    def _add_part(self, part, specs, cloud_for, rlim, foot=False, floor=None, main_from=None):
        """specs: list of (label, origin, normal, clips) in plan order;
        sections from index ``main_from`` on keep only their main loop."""
        first = len(self.sections)
        frames, bands = [], []
        for i, (label, o, n, clips, key) in enumerate(specs):
            n = _unit(n)
            u, v = _basis(n, foot)
            frames.append((n, u, v))
            bands.append(_cut_band(cloud_for(i), o, n, u, v, self.s, rlim, clips,
                                   main_only=main_from is not None and i >= main_from))
        # the radial profiles of all the part's sections at once, and the
        # contours of those without clips or floor
        got = [i for i, bd in enumerate(bands) if bd is not None]
        profiles = dict(zip(got, _radial_profiles([bands[i] for i in got], self.s)))
        plain = [i for i in got if not specs[i][3] and floor is None]
        contours = {}
        if plain:
            contours = dict(zip(plain, _plain_contours(
                [profiles[i] for i in plain], np.array([bands[i][1] for i in plain]),
                np.array([specs[i][1] for i in plain], float),
                np.array([frames[i][1] for i in plain]), np.array([frames[i][2] for i in plain]))))
        for i, (label, o, n, clips, key) in enumerate(specs):
            n, u, v = frames[i]
            res = contours.get(i)
            if i in profiles and i not in contours:
                res = _cut_contour(*profiles[i], bands[i][1], o, n, u, v, self.s, clips, floor)
            if res is None:
                centre, radius, axes, sup = o.copy(), np.full(ANGLES, np.nan), _AXES0.copy(), 0.0
            else:
                centre, radius, axes, sup = res
            split = tuple(sorted(c.axis for c in clips if c.mode == "split"))
            name = f"{part}/{i}" + (f":{label}" if label else "")
            self.sections.append(WireSection(name=name, part=part, key=key, label=label,
                                             origin=np.asarray(o, float), normal=n, u=u, v=v,
                                             centre=centre, radius=radius, axes=axes,
                                             split=split, support=sup))
        self.partrange[part] = (first, len(self.sections) - 1)

    def _interp_specs(self, part, keys: dict):
        """Origins/normals of a part's sections: keys maps label -> (origin,
        normal); assistants interpolate between the region's keys."""
        plan = self.plan[part]
        base = _BASE[part.split("_")[0]]
        idx = 0
        out = []
        for ri, (a, b, n) in enumerate(base):
            k = _count(n, self.density)
            oa, na = keys[a]
            ob, nb = keys[b]
            rng = range(0, k + 1) if ri == 0 else range(1, k + 1)
            normals = _slerp_dirs(na, nb, [j / k for j in rng])
            for j, nn in zip(rng, normals):
                t = j / k
                o = (1 - t) * oa + t * ob
                label = a if j == 0 else (b if j == k else None)
                kind = plan[idx][2]
                out.append((label, o, nn, kind, label is not None))
                idx += 1
        return out

    # ------------------------------------------------------------------ torso + head
    def _trunk_point(self, y: float) -> np.ndarray:
        """Skeleton point of the trunk at height y (x, z interpolated)."""
        names = [n for n in ("pelvis", "waist", "chest", "neck") if n in self.J]
        pts = np.array([self.J[n] for n in names])
        c = self.lmp("crotch")
        pts = np.vstack([[c[0], c[1], c[2]], pts, [self.lmp("calvaria")]])
        o = np.argsort(pts[:, 1])
        pts = pts[o]
        x = np.interp(y, pts[:, 1], pts[:, 0])
        z = np.interp(y, pts[:, 1], pts[:, 2])
        return np.array([x, y, z])

    def _torso_head(self):
        H, lm, J = self.H, self.lm, self.J
        yc = float(self.lmp("crotch")[1])
        pitL, pitR = self.lmp("armpit_left"), self.lmp("armpit_right")
        shL, shR = self.lmp("shoulder_left"), self.lmp("shoulder_right")
        ypit = 0.5 * (pitL[1] + pitR[1])
        ysh = 0.5 * (shL[1] + shR[1])
        yneck = float(J["neck"][1])
        g = 0.012 * H
        yb = yc + TRUNK_BOTTOM * H
        if not (yb + 4 * g < ypit < ysh - 2 * g and ysh + g < yneck + 0.5 * g < self.top - 0.08 * H):
            raise FeatureError("cannot build the wire frame: the crotch, armpit, shoulder and "
                               "neck heights are out of order on this body")
        yneck = max(yneck, ysh + g)

        def lvl(name, lo, hi, frac):
            y = float(J[name][1]) if name in J else lo + frac * (hi - lo)
            return float(np.clip(y, lo + g, hi - g))

        ychest = lvl("chest", yb + 2 * g, ypit, 0.8)
        ywaist = lvl("waist", yb + g, ychest, 0.6)
        ypelvis = lvl("pelvis", yb, ywaist, 0.35)
        # every region keeps at least half its share of the crotch-armpit
        # height (section spacing, hence triangle shapes, stay sane when a
        # class II point is off)
        ys = [yb, ypelvis, ywaist, ychest, ypit]
        share = np.array([n for _, _, n in _BASE["torso"][:4]], float)
        gmin = 0.5 * share / share.sum() * (ypit - yb)
        for k in range(1, 4):
            ys[k] = max(ys[k], ys[k - 1] + gmin[k - 1])
        for k in range(3, 0, -1):
            ys[k] = min(ys[k], ys[k + 1] - gmin[k])
        ypelvis, ywaist, ychest = ys[1], ys[2], ys[3]
        yhead = yneck + HEAD_CAP * (self.top - yneck)

        def horiz(y):
            return (self._trunk_point(y), _Y.copy())

        def through(a, b):
            e = _unit(a - b)
            n = _unit(_Y - (_Y @ e) * e)
            mid = 0.5 * (a + b)
            o = self._trunk_point(float(mid[1]))
            # origin on the plane through a and b
            o = o - ((o - mid) @ n) * n
            return (o, n)

        keys = {"crotch": horiz(yb), "pelvis": horiz(ypelvis), "waist": horiz(ywaist),
                "chest": horiz(ychest), "armpit": through(pitL, pitR),
                "shoulder": through(shL, shR), "neck": horiz(yneck)}
        specs = self._interp_specs("torso", keys)
        tor = self.cloud((1,))
        both = self.cloud((1, 2, 3))
        clipL = (pitL, _X)
        clipR = (pitR, -_X)
        rows = []
        for label, o, n, kind, key in specs:
            clips = ()
            if kind in ("clip", "pin"):
                mode = "split" if kind == "clip" else "pin"
                clips = (_Clip(clipL[0], clipL[1], 0, mode), _Clip(clipR[0], clipR[1], 2, mode))
            elif o[1] >= ychest - 1e-9:
                # just below the armpits: arm points labelled torso are cut off
                clips = (_Clip(clipL[0], clipL[1], 0, "cut"), _Clip(clipR[0], clipR[1], 2, "cut"))
            rows.append((label, o, n, clips, key, kind))
        self._add_part("torso", [r[:5] for r in rows],
                       lambda i: both if rows[i][5] in ("clip", "pin") else tor, 0.45)
        # head
        hkeys = {"neck": keys["neck"], "head": horiz(yhead)}
        hspecs = self._interp_specs("head", hkeys)[1:]       # the neck ring is the torso's
        head = self.cloud((0,))
        headneck = self.cloud((0, 1))
        self._add_part("head", [(l, o, n, (), k) for l, o, n, kind, k in hspecs],
                       lambda i: headneck if i == 0 else head, 0.25)
        self.points["crotch"] = self.lmp("crotch").copy()
        c = self.lmp("crotch")
        m = ((np.abs(self.P[:, 0] - c[0]) < 2.0 * self.s) & (self.P[:, 1] < yb + 0.01)
             & (self.P[:, 1] > c[1] - 0.03) & np.isin(self.parts, (1, 4, 5)))
        self.points["crotch_band"] = self.P[m].copy()
        self._cap("head", self.partrange["head"][1], self.lmp("calvaria"), (0,))

    # ------------------------------------------------------------------ arms
    def _opening_centre(self, side: str) -> np.ndarray:
        """Centre of the trunk's opening loop Ln of a side."""
        a, b = self.partrange["torso"]
        q = 0 if side == "left" else 2
        pts = []
        for s in self.sections[a:b + 1]:
            if s.label in ("armpit", "shoulder") or q in s.split:
                th = np.unique(s.axes[q])
                pts.append(contour_points(s, th))
        pts = np.vstack(pts)
        return pts.mean(0)

    def _hinge(self, side, s, pit):
        """A point in the gap between arm and torso just below the armpit:
        the arm-root sections turn about a line through it (parallel to Z),
        outside the body, so they cannot cross each other inside it."""
        h = 0.04 * self.H
        y = pit[1] - h
        xh = pit[0]
        try:
            tor, _, _ = self.cloud((1,)).slab(np.array([pit[0], y, pit[2]]), _Y, self.s, 0.12)
            arm, _, _ = self.cloud((PART_LABEL[f"arm_{side}"],)).slab(
                np.array([pit[0], y, pit[2]]), _Y, self.s, 0.12)
        except FeatureError:
            tor = arm = np.zeros((0, 3))
        tor = tor[np.abs(tor[:, 2] - pit[2]) < 0.03]
        arm = arm[np.abs(arm[:, 2] - pit[2]) < 0.03]
        if len(tor) and len(arm):
            xt = s * np.max(s * tor[:, 0])
            xa = s * np.min(s * arm[:, 0])
            if s * (xa - xt) > 0:
                xh = 0.5 * (xt + xa)
        return np.array([xh, y, pit[2]])

    def _arm(self, side, s):
        J, H = self.J, self.H
        part = f"arm_{side}"
        cL = self._opening_centre(side)
        pit = self.lmp(f"armpit_{side}")
        sh, el, wr = J[f"shoulder_{side}"], J[f"elbow_{side}"], J[f"wrist_{side}"]
        tip = self.lmp(f"finger_tip_{side}")
        ua, fa = _unit(el - sh), _unit(wr - el)
        ha = _unit(tip - wr)
        hand_len = float(np.linalg.norm(tip - wr))
        # arm root: sections turning about the hinge from the sagittal plane
        # (Ln's) to the upper arm's direction (its front-view part)
        Hp = self._hinge(side, s, pit)
        n0 = s * _X
        n1 = ua.copy()
        n1[2] = 0.0
        n1 = _unit(n1)
        if not np.isfinite(n1).all() or n1 @ n0 < 0.05:
            raise FeatureError(f"cannot build the wire frame: the {side} upper arm points "
                               "inwards")
        axis = np.cross(n0, n1)
        tot = float(np.arcsin(np.clip(np.linalg.norm(axis), 0, 1)))
        axis = _unit(axis) if tot > 1e-6 else _Z.copy()
        q = cL - Hp
        rc = float(np.linalg.norm(q))
        gap = 0.012 * H                                # armhole outside Ln's centre

        def plane(alpha, e):
            n = _rot_exp(axis * alpha) @ n0
            p0 = Hp + n1 * e
            return sh - ((sh - p0) @ n) * n, n

        # first angle putting the Ln centre `gap` behind the plane
        alphas = np.linspace(0.0, tot, 64)
        w = _cross3(axis, n0)
        offs = -(np.cos(alphas) * (q @ n0) + np.sin(alphas) * (q @ w))
        ok = np.flatnonzero(offs >= gap)
        if len(ok):
            a0, e0 = float(alphas[ok[0]]), 0.0
        else:
            a0, e0 = tot, float(gap - offs[-1])
        span = 0.04 * H                                # arc covered by the root region
        e1 = e0 + max(0.0, span - rc * (tot - a0))
        k = _count(_BASE["arm"][0][2], self.density)
        root = [plane(a0 + (tot - a0) * j / k, e0 + (e1 - e0) * j / k) for j in range(k + 1)]
        keys = {"armhole": root[0], "arm_root": root[-1], "elbow": (el, _unit(ua + fa)),
                "wrist": (wr, _unit(fa + ha)), "hand": (tip - ha * HAND_CAP * hand_len, ha)}
        specs = self._interp_specs(part, keys)
        for j in range(1, k):                            # the fan's own assistants
            lab, o, n, kind, key = specs[j]
            specs[j] = (lab, root[j][0], root[j][1], kind, key)
        cl = self.cloud((PART_LABEL[part],))
        wrist_at = [j for j, sp in enumerate(specs) if sp[0] == "wrist"][0]
        self._add_part(part, [(l, o, n, (), k_) for l, o, n, kind, k_ in specs], lambda i: cl,
                       0.16, main_from=wrist_at + 1)
        self._cap(f"hand_{side}", self.partrange[part][1], tip, (PART_LABEL[part],))

    # ------------------------------------------------------------------ legs + feet
    def _leg(self, side, s):
        J, H = self.J, self.H
        part, fpart = f"leg_{side}", f"foot_{side}"
        lab = PART_LABEL[part]
        cl = self.cloud((lab,))
        yc = float(self.lmp("crotch")[1])
        hip, knee, ank = J[f"hip_{side}"], J[f"knee_{side}"], J[f"ankle_{side}"]
        toe = self.lmp(f"toe_tip_{side}")
        f = toe - ank
        f[1] = 0.0
        f = _unit(f)
        if not np.isfinite(f).all() or f @ f < 0.5:
            raise FeatureError(f"cannot build the wire frame: the {side} foot's direction "
                               "is undefined")
        # the thigh's top ring just below the crotch (the crotch strip stays
        # short, so its triangles stay well shaped)
        ytop = yc - LEG_TOP * H
        # the instep clip plane, in front of the shin above the ankle
        yref = float(ank[1]) + 0.02 * H
        p, _, _ = cl.slab(np.array([ank[0], yref, ank[2]]), _Y, 1.5 * self.s, 0.15)
        if len(p) < 10:
            raise FeatureError(f"cannot build the wire frame: no {side} shin points above "
                               "the ankle")
        s_cut = float(np.percentile(p @ f, 99)) + 0.004 * H
        # top of the foot in the clip plane: the highest level whose section
        # reaches it (front extent along f, second-largest per 2 mm level)
        q = cl.p[(cl.p[:, 1] < yref) & (cl.p[:, 1] > self.sole)
                 & (np.abs(cl.p[:, 0] - ank[0]) < 0.15)]
        yt = yref
        if len(q) > 20:
            step = 0.002
            b = ((yref - q[:, 1]) / step).astype(np.int64)
            nb = int(b.max()) + 1
            qf = q @ f
            o = np.lexsort((-qf, b))
            bs = b[o]
            first = np.r_[True, bs[1:] != bs[:-1]]
            pos = np.flatnonzero(first)
            second = np.minimum(pos + 1, len(o) - 1)
            ext = np.full(nb, -np.inf)
            same = bs[second] == bs[pos]
            ext[bs[pos]] = np.where(same, qf[o][second], qf[o][pos])
            hit = np.flatnonzero(ext >= s_cut)
            if len(hit):
                yt = yref - (hit[0] + 1.5) * step
        ylow = self.sole + 0.008 * H
        yt = float(np.clip(yt, ylow + 0.03 * H, yref))
        yank = float(np.clip(ank[1], ylow + 0.012 * H, yt - 0.01 * H))
        kn_n = _unit(_unit(knee - hip) + _unit(ank - knee))
        keys = {"thigh": (np.array([hip[0], ytop, hip[2]]), -_Y), "knee": (knee, kn_n),
                "ankle_top": (np.array([ank[0], yt, ank[2]]), -_Y),
                "ankle": (np.array([ank[0], yank, ank[2]]), -_Y),
                "sole": (np.array([ank[0], ylow, ank[2]]), -_Y)}
        specs = self._interp_specs(part, keys)
        ank0 = np.array([ank[0], 0.0, ank[2]])
        cpt = ank0 + (s_cut - ank0 @ f) * f
        rows = []
        for label, o, n, kind, key in specs:
            clips = ()
            if kind in ("clip", "pin"):
                clips = (_Clip(cpt, f, 3, "split" if kind == "clip" else "pin"),)
            rows.append((label, o, n, clips, key))
        self._add_part(part, rows, lambda i: cl, 0.25, floor=None)
        last = self.partrange[part][1]
        self._cap(f"heel_{side}", last, None, (lab,), clip=(cpt, f))
        return {"cpt": cpt, "f": f, "yt": yt, "ank": ank, "toe": toe, "cl": cl, "lab": lab}

    def _foot(self, side, s, info):
        H = self.H
        fpart = f"foot_{side}"
        cpt, f, yt, ank, toe, cl, lab = (info[k] for k in ("cpt", "f", "yt", "ank", "toe", "cl",
                                                            "lab"))
        o0 = np.array([ank[0], 0.5 * (yt + self.sole), ank[2]])
        o0 = o0 + ((cpt - o0) @ f + 0.006 * H) * f
        toe_len = float((toe - o0) @ f)
        if toe_len < 0.04 * H * 0.5:
            raise FeatureError(f"cannot build the wire frame: the {side} foot is too short")
        o1 = o0 + f * (toe_len - 0.12 * toe_len - 0.01 * H)
        o1[1] = o0[1] * 0.8
        fkeys = {"instep": (o0, f), "toe": (o1, f)}
        fspecs = self._interp_specs(fpart, fkeys)
        self._add_part(fpart, [(l, o, n, (), k) for l, o, n, kind, k in fspecs],
                       lambda i: cl, 0.14, foot=True, floor=self.sole)
        self._cap(f"toe_{side}", self.partrange[fpart][1], toe, (lab,), floor=self.sole)

    # ------------------------------------------------------------------ caps
    def _cap(self, name, base_index, tip, labels, clip=None, floor=None):
        """Cap data: the rays' centre and the points beyond the base plane,
        sampled as a spherical radial function by :mod:`o3dbody.sweep`."""
        base = self.sections[base_index]
        n = base.normal
        rmean = float(np.nanmean(base.radius)) if np.isfinite(base.radius).any() else 0.05
        cl = self.cloud(labels)
        d = (cl.p - base.centre) @ n
        sel = (d > -self.s) & (np.linalg.norm(cl.p - base.centre, axis=1) < 3.0 * rmean + 0.1)
        if clip is not None:
            sel &= (cl.p - clip[0]) @ clip[1] <= self.s
        pts = cl.p[sel]
        if tip is None:                                  # the heel: the bottom
            tipp = base.centre.copy()
            tipp[1] = self.sole
            depth = max(float(base.centre[1] - self.sole), 0.2 * self.s)
            axis = n.copy()
        else:
            tipp = np.asarray(tip, float)
            axis = _unit(tipp - base.centre)
            if axis @ n < 0.3:
                axis = n.copy()
            depth = float((tipp - base.centre) @ axis)
        depth = max(depth, 0.3 * self.s)
        back = max(0.0, 0.8 * rmean - depth)
        c0 = base.centre - axis * back
        self.caps[name] = {"base": int(base_index), "tip": tipp, "axis": axis, "centre": c0,
                           "points": pts, "floor": floor if floor is not None else
                           (self.sole if tip is None else None), "depth": depth,
                           "radius": rmean, "clip": clip}
        self.points[f"tip:{name}"] = tipp

    # ------------------------------------------------------------------ hands
    def _smooth_hands(self, passes: int = 2):
        """Hand sections (after the wrist): the thumb and the finger tips make
        their contours jump from one section to the next; a [1 2 1] filter
        along the hand keeps the tiling regular."""
        for side, _ in _SIDES:
            a, b = self.partrange[f"arm_{side}"]
            w = [i for i in range(a, b + 1) if self.sections[i].label == "wrist"][0]
            idx = list(range(w, b + 1))
            if len(idx) < 3:
                continue
            R = np.stack([self.sections[i].radius for i in idx])
            C = np.stack([self.sections[i].centre for i in idx])
            for _ in range(passes):
                R[1:-1], R[-1] = (0.25 * R[:-2] + 0.5 * R[1:-1] + 0.25 * R[2:],
                                  0.5 * R[-2] + 0.5 * R[-1])
                C[1:-1], C[-1] = (0.25 * C[:-2] + 0.5 * C[1:-1] + 0.25 * C[2:],
                                  0.5 * C[-2] + 0.5 * C[-1])
            for j, i in enumerate(idx[1:], start=1):
                s = self.sections[i]
                c = C[j] - ((C[j] - s.origin) @ s.normal) * s.normal
                self.sections[i] = replace(s, radius=R[j], centre=c)

    # ------------------------------------------------------------------ repair
    def _repair(self):
        """Sections that saw too little of their contour: interpolate the
        radius (and centre offset) from the part's neighbours."""
        for part, (a, b) in self.partrange.items():
            secs = self.sections[a:b + 1]
            good = np.array([s.support >= 0.5 and np.isfinite(s.radius).all() for s in secs])
            if good.all():
                continue
            if not good.any():
                raise FeatureError(f"cannot build the wire frame: the {part} could not be cut "
                                   "(too few points)")
            gi = np.flatnonzero(good)
            for i in np.flatnonzero(~good):
                lo = gi[gi < i]
                hi = gi[gi > i]
                if len(lo) and len(hi):
                    j0, j1 = lo[-1], hi[0]
                    t = (i - j0) / (j1 - j0)
                elif len(lo):
                    j0 = j1 = lo[-1]
                    t = 0.0
                else:
                    j0 = j1 = hi[0]
                    t = 0.0
                s0, s1, si = secs[j0], secs[j1], secs[i]
                r = (1 - t) * s0.radius + t * s1.radius
                off0 = s0.centre - s0.origin
                off1 = s1.centre - s1.origin
                off = (1 - t) * off0 + t * off1
                off = off - (off @ si.normal) * si.normal
                ax = si.axes if si.support > 0 else (1 - t) * s0.axes + t * s1.axes
                self.sections[a + i] = replace(si, radius=r, centre=si.origin + off, axes=ax)

    # ------------------------------------------------------------------ eq. (1)
    def _regions(self) -> list[Region]:
        out = []
        for part, (a, b) in self.partrange.items():
            keys = [i for i in range(a, b + 1) if self.sections[i].key]
            if part == "head":
                keys = [self.partrange["torso"][1]] + keys
            for s0, s1 in zip(keys[:-1], keys[1:]):
                if part == "head" and s0 == keys[0]:
                    members = np.array([s0] + list(range(a, s1 + 1)))
                else:
                    members = np.arange(s0, s1 + 1)
                out.append(_make_region(part, self.sections, members))
        return out


def _make_region(part, sections, members) -> Region:
    """Equation (1) and the residuals of one region's sections (see :class:`Region`)."""
    k = len(members)
    t = np.linspace(0.0, 1.0, k)
    Ss, Se = sections[members[0]], sections[members[-1]]
    Fs, Fe = Ss.frame, Se.frame
    secs = [sections[i] for i in members]
    F = np.stack([s.frame for s in secs])                       # (k, 3, 3)
    C = np.stack([s.centre for s in secs])
    rl = _rot_log(Fs.T @ Fe)                 # the slerp's rotation, once per region
    # slerp(Fs, Fe, t) per member (scalar trigonometry, as _slerp_frame)
    Fi = np.stack([Fs @ _rot_exp(tj * rl) for tj in t])
    FiT = Fi.transpose(0, 2, 1)
    ci = (1 - t)[:, None] * Ss.centre + t[:, None] * Se.centre
    rres = np.stack([s.radius for s in secs]) - ((1 - t)[:, None] * Ss.radius
                                                 + t[:, None] * Se.radius)
    ares = np.stack([s.axes for s in secs]) - ((1 - t)[:, None, None] * Ss.axes
                                               + t[:, None, None] * Se.axes)
    return Region(part=part, start=int(members[0]), end=int(members[-1]),
                  members=np.asarray(members), t=t, R=F @ Fs.T, d=C - Ss.centre,
                  frame_residual=FiT @ F, centre_residual=(FiT @ (C - ci)[:, :, None])[:, :, 0],
                  radius_residual=rres, axes_residual=ares)


def region_frames(region: Region, Ss: WireSection, Se: WireSection) -> list[dict]:
    """Rebuild a region's sections from its two key sections and the stored
    residuals.

    Returns
    -------
    list of dict with ``centre``, ``frame`` (3x3, columns u, v, n),
    ``radius``, ``axes`` per member (``Ss`` and ``Se`` included).
    """
    Fs, Fe = Ss.frame, Se.frame
    out = []
    for j, t in enumerate(region.t):
        Fi = _slerp_frame(Fs, Fe, t)
        F = Fi @ region.frame_residual[j]
        c = (1 - t) * Ss.centre + t * Se.centre + Fi @ region.centre_residual[j]
        r = (1 - t) * Ss.radius + t * Se.radius + region.radius_residual[j]
        ax = (1 - t) * Ss.axes + t * Se.axes + region.axes_residual[j]
        out.append({"centre": c, "frame": F, "radius": r, "axes": ax})
    return out


def apply_edit(wf: WireFrame, section_index: int, transform=None, *, radius_scale=None) -> WireFrame:
    """Move, rotate or reshape one key section; the assistant sections of its
    regions follow through equation (1), other regions stay put.

    Parameters
    ----------
    wf : WireFrame
    section_index : int
        A key section (see :meth:`WireFrame.index`).
    transform : (4, 4) array_like, optional
        Rigid motion applied to the section (about the world origin); a
        uniform scale in its upper 3x3 scales the contour.
    radius_scale : float or (ANGLES,) array_like, optional
        Multiplies the contour's radius (reshaping it), after ``transform``.

    Returns
    -------
    WireFrame
        A new wire frame; the regions' residuals are kept, so editing back
        restores the original.
    """
    S = wf.sections[section_index]
    if not S.key:
        raise ValueError(f"section {section_index} ({S.name}) is not a key section")
    T = np.eye(4) if transform is None else np.asarray(transform, float)
    if T.shape != (4, 4):
        raise ValueError(f"transform must be a 4x4 matrix, got shape {T.shape}")
    A = T[:3, :3]
    sc = float(np.cbrt(np.linalg.det(A)))
    if not sc > 0:
        raise ValueError("transform must preserve orientation")
    Rm = A / sc
    U, _, Vt = np.linalg.svd(Rm)
    Rm = U @ Vt
    centre = A @ S.centre + T[:3, 3]
    origin = A @ S.origin + T[:3, 3]
    F = Rm @ S.frame
    radius = S.radius * sc
    if radius_scale is not None:
        radius = radius * np.asarray(radius_scale, float)
    new = replace(S, centre=centre, origin=origin, u=F[:, 0], v=F[:, 1], normal=F[:, 2],
                  radius=radius)
    secs = list(wf.sections)
    secs[section_index] = new
    for reg in wf.regions:
        if section_index not in (reg.start, reg.end):
            continue
        rebuilt = region_frames(reg, secs[reg.start], secs[reg.end])
        for j, i in enumerate(reg.members):
            if i in (reg.start, reg.end):
                continue
            o = rebuilt[j]
            old = secs[i]
            shift = old.origin - old.centre
            Fi = o["frame"]
            secs[i] = replace(old, centre=o["centre"], u=Fi[:, 0], v=Fi[:, 1], normal=Fi[:, 2],
                              radius=o["radius"], axes=o["axes"],
                              origin=o["centre"] + Fi @ (old.frame.T @ shift))
    return replace(wf, sections=tuple(secs))


def wireframe_lines(wf: WireFrame, samples: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """The sections as closed polylines plus the skeleton-like centre line of
    each part, for a line-set file.

    Returns
    -------
    points : (P, 3) float64
    edges : (E, 2) int64
    """
    pts, edges = [], []
    n0 = 0
    th = np.arange(samples) * (2 * np.pi / samples)
    for s in wf.sections:
        p = contour_points(s, th)
        pts.append(p)
        k = np.arange(samples)
        edges.append(np.stack([n0 + k, n0 + (k + 1) % samples], 1))
        n0 += samples
    for part, (a, b) in wf.parts.items():
        c = np.array([wf.sections[i].centre for i in range(a, b + 1)])
        pts.append(c)
        k = np.arange(len(c) - 1)
        edges.append(np.stack([n0 + k, n0 + k + 1], 1))
        n0 += len(c)
    return np.vstack(pts), np.vstack(edges).astype(np.int64)
