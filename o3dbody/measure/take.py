"""Taking the measurements of :mod:`o3dbody.measure.definitions` on a
:class:`~o3dbody.measure.surface.BodySurface` at the levels its
:class:`~o3dbody.measure.anchors.Anchors` give.

The same functions take o3dbody's measurements (anchors from its landmarks
and joints) and the truth's (anchors from the rig, on the ground-truth
mesh), so the two differ only by where the levels are and by the surface.

Levels in fractions of ``T`` (armpits above crotch) and ``h`` (head top
above the neck joint). A maximum or minimum girth is searched over its
interval: 7 planes, then twice the vertex of the parabola through the best
and its neighbours (the hip's flat maximum and the waist's flat minimum: the
middle of the plateau).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry.sections import section_basis
from .anchors import SIDES, Anchors
from .surface import (BodySurface, Piece, band_depth, crossings, hull, hull_crossings,
                      hull_girth, lower_quartile, median)

__all__ = ["Value", "take_all", "PARTS_OF"]

#: Part labels (:data:`o3dbody.landmarks.PARTS`) a chain's scan points may have.
PARTS_OF = {"head": (0, 1), "trunk": (0, 1, 4, 5, -1), "arm_left": (2,), "arm_right": (3,),
            "leg_left": (4, 1, -1), "leg_right": (5, 1, -1)}

#: Search planes: the grid, then parabola refinements (trunk; limbs, whose
#: girth profiles are shorter and smoother).
COARSE, REFINE = 7, 2
#: The hip girth's maximum is often a plateau (down to the interval's end):
#: its level is the middle of the heights within this share of the maximum.
HIP_PLATEAU = 0.003
#: The waist's minimum is as flat (m_old_short: 9 mm of height within
#: 0.6 mm of girth), where a scan's noise moved the lowest girth's height
#: by 5-10 mm: the middle of the heights within this share of the minimum.
WAIST_PLATEAU = 0.003
LIMB_COARSE, LIMB_REFINE = 5, 1

#: A limb section whose points reach beyond FUSED_REACH times the lower
#: quartile of their distances from the axis point holds more than the limb
#: (a torso fused to the arm); it keeps those within LIMB_REACH times it.
FUSED_REACH, LIMB_REACH = 3.0, 2.2
#: ... and of those, the limb's own outline (``_limb_outline``): within
#: FUSED_MARGIN times the reach of a round limb of the outline's median
#: radius R (an arm's section is an ellipse, not a circle) and within
#: FUSED_SHEET x R of the nearest point in its direction.
FUSED_MARGIN, FUSED_SHEET = 1.4, 0.15
#: A piece beside a limb's completes it (``_fragments``) only where at most
#: this share of its directions about the axis are the limb's piece's too.
FRAGMENT_OVERLAP = 0.5

#: Trunk girths above the waist keep the points within this (m) beyond the
#: armpits' left-right positions.
ARMPIT_MARGIN = 0.005

#: Share of directions about its axis a limb section must cover. On a
#: scan, a girth at one level (no search whose extremum a one-sided section
#: would fake) is still taken down to PARTIAL_COVERAGE, where the hull
#: bridges the unseen side (an arm hanging by the torso hides its inner
#: side), with PARTIAL_CONFIDENCE times the confidence and a note; not
#: where the limb's piece was cut out of one fused with the torso (then it
#: is a sliver of the limb, not an arc about its axis). A mesh section short
#: of MIN_COVERAGE is a fused limb, never an unseen side.
MIN_COVERAGE = 0.875
PARTIAL_COVERAGE = 0.75
PARTIAL_CONFIDENCE = 0.5

#: Scan points whose normal is this close to the mid-sagittal plane's
#: (|cos|) are not on its contour: the inner thighs beside the crotch.
GRAZING = 0.7

#: A surface path's end is the hull corner nearest its level, within this
#: (m) of it, on the path's side of the section.
END_BAND = 0.02

#: A scan's surface path ends where the hull of the section's points
#: within LEVEL_BAND spacings of its level crosses it.
LEVEL_BAND = 3.0

#: The crotch path keeps to the section above this (m) below the crotch
#: point.
CROTCH_FLOOR = 0.01

#: A scan's single highest point (the acromion) lies this many times the
#: girths' noise offset (NOISE_K band) above the surface: the hull's
#: vertices are its most outlying points, its edges sag back between them.
#: Fitted on the calibration bodies' scans (seeds 1400-1407, mm with a floor
#: and m without): acromion scan - mesh median +1.7 mm at 1, +0.9 at 2,
#: -0.2 / +0.4 (left / right) at 3. Held-out scans (seeds 356-376): |error|
#: median / p90 2.9-5.0 / 6.7-10.1 mm at 1, 1.4-3.4 / 4.4-7.9 at 3; the
#: band of the shoulder's sagittal section can hold some shape, and a few
#: scans now read 5-14 mm low. Rechecked once booth meshes stood on their
#: sole plane (2026-12-24; the same 16 scans, whose booth meshes' heights
#: had stood on their soles' holes' rim): scan - mesh median -1.0 / -0.7
#: (mm, floor) and -0.2 / +0.1 (m, floorless); against the person's truth
#: mean +2.0 mm at 1, -0.2 at 3.
TOP_GAIN = 3.0

#: Confidence factor of an acromion taken over an unseen gap, and how far
#: (m) from the joint's vertical the seen surface must reach on both sides.
BRIDGED_CONFIDENCE = 0.5
BRIDGE_REACH = 0.04

#: The lateral shoulder point (biacromial breadth) is sought along the
#: chord from the neck joint to the elbow joint between the points half-way
#: from the neck to the shoulder joint and half-way from the shoulder joint
#: to the elbow, and at most SHOULDER_ABOVE (m) above the neck joint (the
#: head and neck lie medial and above, the forearm beyond).
SHOULDER_FROM, SHOULDER_TO, SHOULDER_ABOVE = 0.5, 0.5, 0.02
#: The corner is the vertex of the parabola fitted (distance outside the
#: chord against position along it) to the outline points within this (m)
#: of the farthest: a broad shoulder's outline is flat for 20 mm within 1
#: mm of its farthest, where the farthest point alone jumps along it.
SHOULDER_FIT = 0.008
#: An outline whose parabola bends less than this (1/m: distance over
#: squared position) has no corner: an arm raised 70 degrees carries the
#: shoulder's top straight on into its own (0.5-0.7 there; hanging and
#: A-pose arms 2.8-7.5 on the bundled meshes). The breadth is then taken
#: between the acromion points above the joints, with NO_CORNER_CONFIDENCE
#: times the confidence and a note.
SHOULDER_CURVE = 1.5
NO_CORNER_CONFIDENCE = 0.5
#: Spacing (m) of the hull outline a scan's corner falls back to.
SHOULDER_STEP = 0.002

#: Height bins (m) of the front profile the under-bust fold is sought in.
PROFILE_BIN = 0.004

#: The breast's apex, the front profile's plane, is the mean of the bust
#: section's points within this (m) of its most frontal one on that side:
#: a scan's most frontal point alone lies anywhere across a flat front,
#: and the fold's height changes with the plane (0 to 8 mm per 10 mm).
APEX_DEPTH = 0.01

#: Under the fold, the girth changes about 1 mm per mm of height; over it,
#: on the breasts' undersides, 3 to 20. From a fold found too high (a scan
#: that did not see a bin's part of the underside, a stray point behind it)
#: the level steps down UNDERBUST_STEP (m) at a time, at most UNDERBUST_STEPS
#: times, while the girth falls by more than UNDERBUST_SLOPE per unit of
#: height.
UNDERBUST_STEP, UNDERBUST_STEPS, UNDERBUST_SLOPE = 0.003, 4, 3.0

#: Least depth (m) of the front profile's dip under the bust for an
#: under-bust girth: a flatter chest has none (bust and under-bust agree).
UNDERBUST_FOLD = 0.004


@dataclass(frozen=True)
class Value:
    """One measurement taken (metres, or m^2 / m^3).

    Attributes
    ----------
    value : float
    confidence : float
        The least confidence of the points its level depends on.
    level : float or None
        Height (internal y) of its section, when it has one.
    extra : dict
        Method details for body.json (band depth, section count ...).
    """

    value: float
    confidence: float = 1.0
    level: float | None = None
    extra: dict = field(default_factory=dict)


class Missing(Exception):
    """A measurement cannot be taken; the message says why."""


class NotApplicable(Missing):
    """A measurement this body does not have (an under-bust where bust and
    under-bust do not differ): not a failure, so not in ``missing``."""


#: Scan part label (:data:`o3dbody.landmarks.PARTS`) -> its chain.
CHAIN_OF_LABEL = {0: "head", 1: "trunk", 2: "arm_left", 3: "arm_right", 4: "leg_left",
                  5: "leg_right"}


# ---------------------------------------------------------------- selection
def _chain(pc: Piece, A: Anchors, ch: str | None = None) -> str | None:
    """The chain a piece belongs to: the nearest skeleton chain (``ch``
    when known), unless most of its scan points carry a part label that
    chain cannot have (a breast the scan saw apart from the back lies nearer
    an arm's chain than the spine; its points are labelled torso)."""
    if ch is None:
        ch = A.chain_of(pc.centre)
    if pc.labels is None or not len(pc.labels):
        return ch
    cnt = np.bincount(np.asarray(pc.labels, np.int64) + 1, minlength=7)   # -1 .. 5
    i = int(cnt.argmax())
    top = i - 1
    if 2 * cnt[i] > len(pc.labels) and top in CHAIN_OF_LABEL and (
            ch is None or top not in PARTS_OF[ch]):
        return CHAIN_OF_LABEL[top]
    return ch


def _in_parts(labels: np.ndarray, parts) -> np.ndarray:
    """``np.isin(labels, parts)`` for part labels (-1 .. 5) by a lookup
    table: a run asks it of a few hundred small pieces."""
    lut = np.zeros(8, bool)
    lut[np.asarray(parts, np.int64) + 1] = True
    return lut[np.asarray(labels, np.int64) + 1]


def _points_of(pieces: list[Piece], A: Anchors, chains: tuple, side_half: float | None = None,
               within_armpits: bool = False):
    """2-D points of the pieces whose nearest chain is one of ``chains``
    (scan points whose part label belongs to none of them dropped); with
    ``side_half`` (+1 left / -1 right) all pieces but the arms', cut at the
    mid-sagittal plane to that side; ``within_armpits``: only the points
    between the armpits' left-right positions (an arm a remeshed model or a
    scan fused to the chest lies outside them), and on a scan those of any
    piece there whose labels are the chains' (the back fused with an arm)."""
    keep = []
    lim = None
    if within_armpits and A.has("armpit_left", "armpit_right"):
        lim = (float(A.p("armpit_right")[0]) - ARMPIT_MARGIN,
               float(A.p("armpit_left")[0]) + ARMPIT_MARGIN)
    near = A.chains_of([pc.centre for pc in pieces]) if pieces else []
    allowed = tuple(sorted({q for c in chains for q in PARTS_OF[c]}))  # any chain's labels
    for pc, ch in zip(pieces, near):
        ch = _chain(pc, A, ch)
        if side_half is not None:
            if ch is None or ch.startswith("arm"):
                continue
            m = (pc.points[:, 0] - A.mid_x) * side_half > 0
        else:
            # a scan's piece that fused the back with an arm lies nearer the
            # arm's chain; between the armpits its labels tell the torso's
            # points apart
            if ch not in chains and not (lim is not None and pc.labels is not None):
                continue
            m = np.ones(len(pc.points), bool)
        if pc.labels is not None:
            m &= _in_parts(pc.labels, allowed)
        if lim is not None:
            m &= (pc.points[:, 0] >= lim[0]) & (pc.points[:, 0] <= lim[1])
        if m.any():
            keep.append((pc.points2d[m], pc.points[m]))
    if not keep:
        return np.zeros((0, 2)), np.zeros((0, 3))
    return np.concatenate([k[0] for k in keep]), np.concatenate([k[1] for k in keep])


def _nearest_piece(pieces: list[Piece], origin: np.ndarray, parts: tuple,
                   basis) -> tuple[Piece | None, bool]:
    """The piece nearest the limb's axis point (its labelled points only,
    and the pieces of the same limb a scan's gap split off,
    :func:`_fragments`), and whether it was cut out of a fused one
    (FUSED_REACH). ``basis``: ``section_basis`` of the section's normal."""
    best, out, sq = np.inf, None, None
    for pc in pieces:
        q = pc.points - origin
        s2 = np.add.reduce(q * q, axis=1)    # squared norms (np.linalg.norm's sum)
        # the root of the least square: sqrt is monotone, so this is the
        # least of the norms, bit for bit, at one root
        d = float(np.sqrt(s2.min()))
        qc = pc.centre - origin
        dc = math.sqrt(qc.dot(qc))           # np.linalg.norm's own dot and root
        if min(d, dc) < best:
            best, out, sq = min(d, dc), pc, s2
    if out is None:
        return None, False
    m = np.ones(len(out.points), bool)
    if out.labels is not None:
        m = _in_parts(out.labels, parts)
    # a limb fused to the torso (a remeshed model, a scan) makes one piece
    # of both: keep what lies within LIMB_REACH x the limb's own radius (its
    # points' lower-quartile distance from the axis point)
    r = np.sqrt(sq)                           # np.linalg.norm(out.points - origin, axis=1)
    fused = False
    if np.count_nonzero(m) >= 8:
        rm = r[m]
        q = lower_quartile(rm)
        extra = _fragments(pieces, out, out.points[m] - origin, origin, parts,
                           LIMB_REACH * q, basis)
        if extra is not None:
            # one limb, two arcs: a scan's slab with a gap on either side
            out = Piece(np.concatenate([out.points, extra.points]),
                        np.concatenate([out.points2d, extra.points2d]), out.centre,
                        None if out.labels is None else
                        np.concatenate([out.labels, extra.labels]))
            r = np.concatenate([r, np.linalg.norm(extra.points - origin, axis=1)])
            m = np.concatenate([m, np.ones(len(extra.points), bool)])
            rm = r[m]
            q = lower_quartile(rm)
        if rm.max() > FUSED_REACH * q:        # a limb alone never reaches that far
            m &= r <= LIMB_REACH * q
            m[m] = _limb_outline(out.points[m] - origin, r[m], basis)
            fused = True
        elif r.max() > FUSED_REACH * q:
            # a scan's limb and torso in one piece, the limb's points by
            # their labels: where the segmentation's edge is not the
            # contact, the torso's outline past the notch came with the limb
            # (m_muscular_abd15_elb8_remesh's upper arms, +22 to +44 mm)
            m[m] = _limb_outline(out.points[m] - origin, rm, basis)
    if np.count_nonzero(m) < 8:
        return None, fused
    p3 = out.points[m]
    return Piece(p3, out.points2d[m], np.add.reduce(p3, axis=0) / len(p3),  # its mean
                 None if out.labels is None else out.labels[m]), fused


def _fragments(pieces: list[Piece], out: Piece, q_out: np.ndarray, origin: np.ndarray,
               parts: tuple, reach: float, basis) -> Piece | None:
    """The pieces other than ``out`` that complete it (the rest of a limb
    whose section a scan's gap cut in two), as one piece, all their points;
    None when there are none. ``q_out`` (M, 3): ``out``'s limb points less
    the axis point.

    A piece completes the limb when it holds some of the limb's parts, lies
    wholly within ``reach`` of the axis point (a piece any of whose points
    lie farther is the torso or the other leg) and lies mostly in
    directions about the axis that ``out`` does not cover (at most
    FRAGMENT_OVERLAP of its 16 directions): a hand beside a thigh lies
    behind the thigh's own outline. All its points: the segmentation gives
    the upper arm's top near the armpit to the torso (m_muscular, 33 of 54
    points), but a missing arc of the limb is the limb's."""
    def dirs(q):
        return np.unique(_directions(q, basis, 16))

    covered = None
    keep = []
    for pc in pieces:
        if pc is out or len(pc.points) < 3:
            continue
        qc = pc.centre - origin      # its farthest point is no nearer than its centre
        if math.sqrt(qc.dot(qc)) > reach:
            continue
        if pc.labels is not None and np.count_nonzero(_in_parts(pc.labels, parts)) < 3:
            continue
        q = pc.points - origin
        if float(np.sqrt(np.add.reduce(q * q, axis=1).max())) > reach:
            continue
        if covered is None:
            covered = dirs(q_out)
        own = dirs(q)
        if np.isin(own, covered).sum() > FRAGMENT_OVERLAP * len(own):
            continue
        keep.append(pc)
    if not keep:
        return None
    p3 = np.concatenate([k.points for k in keep])
    labels = None if out.labels is None else np.concatenate([k.labels for k in keep])
    return Piece(p3, np.concatenate([k.points2d for k in keep]), p3.mean(axis=0), labels)


def _directions(q: np.ndarray, basis, k: int) -> np.ndarray:
    """Which of ``k`` equal sectors about the axis (in the section's plane,
    ``basis`` = ``section_basis`` of its normal) each of the points ``q``
    (M, 3, less the axis point) lies in: (M,) ints in [0, k)."""
    _, u, v = basis
    ang = np.arctan2(q @ v, q @ u)
    return (np.floor(ang / (np.pi / (k // 2))).astype(np.int64) + k) % k


def _limb_outline(q: np.ndarray, r: np.ndarray, basis) -> np.ndarray:
    """Which points of a section fused to the torso are the limb's own
    outline: ``q`` (M, 3) the points less the axis point, ``r`` (M,) their
    distances; returns an (M,) bool mask. The nearest point in each of 32
    directions about the axis is the limb's outline where the limb is seen
    and the contact's notch where the torso presses on it, so their median
    is the limb's radius R while the limb holds most directions. A point
    is the limb's when it lies within FUSED_SHEET x R of its direction's
    nearest (the torso's outline behind the limb's is farther) and within
    FUSED_MARGIN x the reach of a round limb of radius R whose nearest
    point lies ``r.min()`` away, 2 R - r.min() (the torso's outline
    beyond the notch)."""
    bins = _directions(q, basis, 32)
    near = np.full(32, np.inf)
    np.minimum.at(near, bins, r)
    R = float(np.median(near[np.isfinite(near)]))
    reach = FUSED_MARGIN * (2.0 * R - float(r.min()))
    return (r <= reach) & (r <= near[bins] + FUSED_SHEET * R)


def _coverage(p3: np.ndarray, o: np.ndarray, n: np.ndarray, side: tuple | None = None,
              basis=None) -> float:
    """Share of 16 directions about the axis point ``o`` (in the plane of
    normal ``n``) that a limb section's points cover: a scan that saw only
    one side of a wrist has a short hull, a false minimum. With ``side``
    (a leg cut at the mid-sagittal plane), a direction whose ray meets that
    plane within 1.5 times the points' median reach counts as covered: the
    contact of touching thighs, which no sensor sees, is where the tape
    crosses. ``basis``: ``section_basis(n)`` when the caller has it."""
    basis = section_basis(n) if basis is None else basis
    _, u, v = basis
    q = p3 - o
    bins = _directions(q, basis, 16)
    seen = np.zeros(16, bool)
    seen[bins] = True
    if side is not None and len(q):
        mid_x, sgn = side
        reach = 1.5 * median(np.linalg.norm(q, axis=1))
        c = (np.arange(16) + 0.5) * (np.pi / 8)
        dx = np.cos(c) * u[0] + np.sin(c) * v[0]       # X rate along each direction
        gap = (mid_x - o[0]) * sgn                      # < 0: o on the leg's side
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (mid_x - o[0]) / dx
        seen |= (dx * -sgn > 0) & (t > 0) & (t <= reach) & (gap < 0)
    return np.count_nonzero(seen) / 16.0    # seen.mean(), exactly


def _leg_side(pcs: list, mid_x: float, sgn: float) -> list:
    """A leg section's pieces cut to the leg's side of the mid-sagittal
    plane; the pieces that cross that plane (touching thighs: a mesh whose
    thighs interpenetrate, or a scan that did not see between them, leaves
    a front and a back arc across both legs) made one."""
    cross, rest = [], []
    for pc in pcs:
        h = _half(pc, mid_x, sgn)
        if h is None:
            continue
        (cross if h is not pc else rest).append(h)
    if len(cross) < 2:
        return cross + rest
    p3 = np.concatenate([pc.points for pc in cross])
    lab = None if cross[0].labels is None else np.concatenate([pc.labels for pc in cross])
    return [Piece(p3, np.concatenate([pc.points2d for pc in cross]), p3.mean(axis=0), lab)] + rest


def _girth(S: BodySurface, p2: np.ndarray) -> tuple[float, float]:
    """Hull girth of a section's 2-D points on ``S``, noise-corrected on a
    scan, and its band depth (measured on every scan, reported in the
    measurement's details)."""
    return hull_girth(p2, S.noise_k, band=S.kind == "points")


# ---------------------------------------------------------------- searches
def _search(f, lo: float, hi: float, mode: str, first=None, coarse: int = COARSE,
            refine: int = REFINE, plateau: float = 0.0):
    """Best ``f(x)`` (max or min) for x in [lo, hi]: a grid of
    :data:`COARSE`, then the vertex of the parabola through the best and its
    neighbours, twice (the girth profile is smooth near its extremum).
    ``f`` returns (girth, payload), NaN girth for none; ``first`` the
    grid's values when they come cheaper in one go. With ``plateau`` (a
    share of the best girth) the answer is taken at the middle of the run
    of heights, around the best, whose girth (linear between the planes
    evaluated) is within that share of the best: on a flat extremum noise
    would otherwise pick any height of it."""
    sgn = 1.0 if mode == "max" else -1.0
    xs = np.linspace(lo, hi, coarse)
    vals = first if first is not None else [f(x) for x in xs]
    pts = [(float(x), g, pay) for x, (g, pay) in zip(xs, vals) if np.isfinite(g)]
    if not pts:
        return None
    step = (hi - lo) / (coarse - 1)
    for _ in range(refine):
        pts.sort(key=lambda q: q[0])
        i = max(range(len(pts)), key=lambda j: sgn * pts[j][1])
        if 0 < i < len(pts) - 1:
            (x0, g0, _), (x1, g1, _), (x2, g2, _) = pts[i - 1], pts[i], pts[i + 1]
            den = (x0 - x1) * (x0 - x2) * (x1 - x2)
            a = (x2 * (g1 - g0) + x1 * (g0 - g2) + x0 * (g2 - g1)) / den if den else 0.0
            b = (x2 * x2 * (g0 - g1) + x1 * x1 * (g2 - g0) + x0 * x0 * (g1 - g2)) / den \
                if den else 0.0
            x = -b / (2 * a) if sgn * a < 0 else x1
            x = float(np.clip(x, x0, x2))
        else:  # at an end: halfway to its neighbour
            x = pts[i][0] + (0.5 * step if i == 0 else -0.5 * step)
            x = float(np.clip(x, lo, hi))
        if any(abs(x - q[0]) < 1e-9 for q in pts):
            break
        g, pay = f(x)
        if np.isfinite(g):
            pts.append((x, g, pay))
    best = max(pts, key=lambda q: sgn * q[1])
    if plateau > 0 and len(pts) >= 3:
        # a flat extremum: the middle of the run of heights whose girth
        # (linear between the planes) is within `plateau` of the best
        pts.sort(key=lambda q: q[0])
        x = np.array([q[0] for q in pts])
        g = sgn * np.array([q[1] for q in pts])
        fx = np.linspace(x[0], x[-1], 8 * len(x))
        fg = np.interp(fx, x, g)
        inside = fg >= sgn * best[1] - plateau * abs(best[1])
        i = int(np.argmin(np.abs(fx - best[0])))
        a = i
        while a > 0 and inside[a - 1]:
            a -= 1
        b = i
        while b < len(fx) - 1 and inside[b + 1]:
            b += 1
        xc = float(0.5 * (fx[a] + fx[b]))
        if abs(xc - best[0]) > 1e-9:
            gc, pay = f(xc)
            if np.isfinite(gc):
                return gc, xc, pay
    return best[1], best[0], best[2]


def _hsearch(S: BodySurface, A: Anchors, lo: float, hi: float, mode: str, chains: tuple,
             side_half: float | None = None, within_armpits: bool = False,
             plateau: float = 0.0):
    """Max / min horizontal hull girth of the selected pieces over heights
    (the surface caches its horizontal sections: searches over the same
    planes share them)."""
    pieces = S.horizontal

    def girth(pcs):
        p2, p3 = _points_of(pcs, A, chains, side_half, within_armpits)
        g, band = _girth(S, p2)
        return g, (p2, p3, band)

    first = [girth(pcs) for pcs in pieces([float(y) for y in np.linspace(lo, hi, COARSE)])]
    return _search(lambda y: girth(pieces([float(y)])[0]), lo, hi, mode, first,
                   plateau=plateau)


def _half(pc: Piece, mid_x: float, sgn: float) -> Piece | None:
    """The part of a piece on one side (``sgn``) of the mid-sagittal plane."""
    m = (pc.points[:, 0] - mid_x) * sgn > 0
    if m.sum() < 8:
        return None
    if m.all():
        return pc
    return Piece(pc.points[m], pc.points2d[m], pc.points[m].mean(axis=0),
                 None if pc.labels is None else pc.labels[m])


def _limb_search(S: BodySurface, a: np.ndarray, b: np.ndarray, f0: float, f1: float,
                 mode: str | None, parts: tuple, normal: np.ndarray | None = None,
                 side: tuple | None = None):
    """Hull girth perpendicular to the segment a -> b at fractions [f0, f1]
    of it (``mode`` None: at f0 alone); the piece nearest the axis.
    ``side`` (mid-sagittal X, +1 left / -1 right): only the points on that
    side of the mid-sagittal plane (touching thighs make one section of
    both legs; the tape goes round one, through the contact)."""
    d = b - a
    L = float(np.linalg.norm(d))
    if L < 1e-6:
        return None
    n = d / L if normal is None else np.asarray(normal, float)
    pad = 0.12 + 0.25 * L
    # the whole segment's box: the searches along one segment (calf and
    # ankle, forearm, wrist and elbow) share it and its distances (cached)
    sub = S.region(np.minimum(a, b) - pad, np.maximum(a, b) + pad)

    basis = section_basis(n)
    partial = []    # the coverage each section without a girth needed
    # a one-level girth on a scan may bridge an unseen side (PARTIAL_COVERAGE)
    one_level = mode is None and S.kind == "points"

    def girth(f, pcs):
        o = a + f * d
        if side is not None:
            pcs = _leg_side(pcs, *side)
        pc, fused = _nearest_piece(pcs, o, parts, basis)
        if pc is None:
            return float("nan"), None
        cov = _coverage(pc.points, o, n, side, basis)
        # a partial section of a limb fused to the torso is a sliver of it,
        # not an arc with an unseen side
        need = PARTIAL_COVERAGE if one_level and not fused else MIN_COVERAGE
        if cov < need:
            partial.append(need)          # the share this section fell short of
            return float("nan"), None
        g, band = _girth(S, pc.points2d)
        return g, (pc.points2d, pc.points, band, o, cov)

    def at(f):
        return girth(f, sub.parallel(n, [float((a + f * d) @ n)])[0])

    if mode is None:
        g, pay = at(f0)
        best = None if not np.isfinite(g) else (g, f0, pay)
    else:
        fs = np.linspace(f0, f1, LIMB_COARSE)
        first = [girth(f, pcs) for f, pcs in zip(fs, sub.parallel(n, (a + fs[:, None] * d) @ n))]
        best = _search(at, f0, f1, mode, first, LIMB_COARSE, LIMB_REFINE)
    if best is None and partial:
        raise Missing("the scan did not see all around the limb there "
                      f"(less than {max(partial):.0%} of the directions about its axis)")
    return best


# ---------------------------------------------------------------- helpers
def _extent(p3: np.ndarray, axis: int, band: float, k: float) -> float:
    return float(np.ptp(p3[:, axis])) - 2.0 * k * (band if np.isfinite(band) else 0.0)


def _chain_length(P: np.ndarray, start: int, end: int, via: int, h,
                  avoid: bool = False) -> float:
    """Length of the hull boundary from vertex ``start`` to ``end`` (indices
    into P, hull vertices) along the arc that passes ``via`` (``avoid``:
    the arc that does not)."""
    vs = list(h.vertices)
    i, j = vs.index(start), vs.index(end)
    n = len(vs)

    def arc(i0, i1):
        idx = [vs[(i0 + s) % n] for s in range(((i1 - i0) % n) + 1)]
        return idx

    a1 = arc(i, j)
    if avoid:
        idx = arc(j, i) if via in a1[1:-1] else a1
    else:
        idx = a1 if via in a1 else arc(j, i)
    pts = P[idx]
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), _turning(pts)


def _turning(pts: np.ndarray) -> float:
    """Total turning angle (radians) of an open convex polyline: a path
    offset outward by ``b`` is ``b`` times this longer."""
    e = np.diff(pts, axis=0)
    e = e[np.linalg.norm(e, axis=1) > 0]
    if len(e) < 2:
        return 0.0
    a = np.arctan2(e[:, 1], e[:, 0])
    return float(np.abs(np.angle(np.exp(1j * np.diff(a)))).sum())


def _taut(S: BodySurface, P: np.ndarray, h, length: float, turn: float,
          band: float | None = None) -> float:
    """A hull path's length less its noise bias on a scan: ``NOISE_K`` times
    the band times the path's turning angle. ``band``: the scan's noise
    band from its girths (a mid-sagittal section's own band holds shape:
    the groin, the gluteal cleft and the small of the back lie inside its
    hull, and the crotch path read 7.7 mm under the mesh's, median, with
    it); without one, the section's own."""
    if S.noise_k == 0.0:
        return length
    b = band_depth(P, h) if band is None or not np.isfinite(band) else band
    return length - S.noise_k * b * turn


def _sagittal(S: BodySurface, A: Anchors, ylo: float, yhi: float, ends=None):
    """The mid-sagittal section's main piece as (z, y) points, plus its
    crossings of ``ylo``/``yhi`` when ordered (a mesh); on a scan, where the
    hull crosses the path's end levels ``ends`` (default both)."""
    # 0.1 mm off the crotch's X: a symmetric model has a row of vertices on
    # its mid-line, which would cut its section into many pieces
    x = A.mid_x + 1e-4
    if S.kind == "mesh":
        # ordered loops of the whole mesh (a box's cut would close them with
        # straight edges): their crossings of the end levels are exact
        pcs = [Piece(lp.points3d, lp.points2d, lp.points3d.mean(axis=0))
               for lp in S.loops([x, 0.0, 0.0], [1.0, 0.0, 0.0])]
    else:
        sub = S.region([x - 0.05, ylo - 0.05, -2.0], [x + 0.05, yhi + 0.05, 2.0])
        pcs = sub.section([x, 0.0, 0.0], [1.0, 0.0, 0.0], grazing=GRAZING)
    # every piece but the arms': a scan that did not see the perineum or the
    # cleavage leaves the section in several pieces, which the hull bridges
    keep = []
    for pc in pcs:
        ch = _chain(pc, A)
        if ch is None or ch.startswith("arm"):
            continue
        zy = pc.points[:, [2, 1]]
        body = np.ones(len(zy), bool) if pc.labels is None else ~_in_parts(pc.labels, (2, 3))
        keep.append(zy[body & (zy[:, 1] >= ylo) & (zy[:, 1] <= yhi)])
        if S.kind == "mesh":
            keep.extend(crossings(zy, 1, c) for c in (ylo, yhi))
        else:
            keep.extend(hull_crossings(zy[body], c, LEVEL_BAND * S.spacing)
                        for c in ((ylo, yhi) if ends is None else ends))
    inside = np.concatenate(keep) if keep else np.zeros((0, 2))
    if len(inside) < 8:
        raise Missing("the mid-sagittal section holds too few points")
    return inside


def _end_near(S: BodySurface, P: np.ndarray, V: np.ndarray, side: float, top: bool):
    """A surface path's end: of the hull corners ``V`` on the front (side
    +1) or back (-1) half of the section, the one nearest the top (or
    bottom) level within END_BAND of it, the outermost of equals; None
    without one (a mesh whose mid-line section is broken, a scan's slab, may
    have no point at the level itself on that side)."""
    zmid = 0.5 * (P[V, 0].min() + P[V, 0].max())
    s = 1.0 if top else -1.0
    lev = s * P[V, 1].max() if top else s * P[V, 1].min()
    W = V[(side * (P[V, 0] - zmid) > 0) & (s * P[V, 1] >= lev - END_BAND)]
    if not len(W):
        return None
    eps = 1e-6 if S.kind == "mesh" else S.spacing
    W = W[s * P[W, 1] >= (s * P[W, 1]).max() - eps]
    return int(W[np.argmax(side * P[W, 0])])


def _front_profile(S: BodySurface, bust3: np.ndarray, ylo: float, yhi: float):
    """The torso's front profile between two heights in the vertical plane
    through the bust's apex (APEX_DEPTH): the section's
    front points, highest per PROFILE_BIN of height (the fold under the bust
    is a feature of the surface, found at its own height whatever the
    levels of the anchors: a grid of horizontal sections put it up to a
    grid step off, where the girth changes 3 mm per mm).

    Returns
    -------
    ys, zs : (B,) float arrays
        Bin heights from ``yhi`` down to ``ylo`` and the front there; bins
        without a point are left out.
    """
    if len(bust3) == 0:
        return np.zeros(0), np.zeros(0)
    apex = bust3[int(np.argmax(bust3[:, 2]))]
    zc = float(np.median(bust3[:, 2]))
    xm = float(np.median(bust3[:, 0]))
    # the apex's own breast (the points on its side of the section's middle)
    near = bust3[(bust3[:, 2] > apex[2] - APEX_DEPTH) & ((bust3[:, 0] - xm) * (apex[0] - xm) >= 0)]
    apex = np.array([float(near[:, 0].mean()), apex[1], apex[2]])
    if S.kind == "points":
        S = S.region([apex[0] - 0.05, ylo - 0.01, zc - 0.01], [apex[0] + 0.05, yhi + 0.01, 2.0])
    pts = [pc.points for pc in S.section(apex, [1.0, 0.0, 0.0])
           if pc.labels is None or 2 * _in_parts(pc.labels, PARTS_OF["trunk"]).sum() > len(pc.labels)]
    if not pts:
        return np.zeros(0), np.zeros(0)
    q = np.concatenate(pts)
    q = q[(q[:, 1] >= ylo) & (q[:, 1] <= yhi) & (q[:, 2] > zc)]
    nb = max(int(np.ceil((yhi - ylo) / PROFILE_BIN)), 1)
    b = np.clip(((yhi - q[:, 1]) / (yhi - ylo) * nb).astype(np.int64), 0, nb - 1)
    zs = np.full(nb, -np.inf)
    np.maximum.at(zs, b, q[:, 2])
    ok = np.isfinite(zs)
    ys = yhi - (np.arange(nb) + 0.5) * (yhi - ylo) / nb
    return ys[ok], zs[ok]


def _profile_length(S: BodySurface, A: Anchors, ylo: float, yhi: float, side: float,
                    band: float | None = None) -> float:
    """Taut path down the front (side +1) or back (-1) of the mid-sagittal
    section between two heights."""
    P = _sagittal(S, A, ylo, yhi)
    h = hull(P)
    if h is None:
        raise Missing("degenerate mid-sagittal section")
    V = h.vertices
    start, end = (_end_near(S, P, V, side, top=t) for t in (True, False))
    if start is None or end is None:
        raise Missing("the mid-sagittal section has no "
                      + ("front" if side > 0 else "back") + " between the levels")
    # the arc that keeps off the other side's extreme (the most frontal
    # vertex may be an end itself: a child's belly at the waist)
    away = int(V[np.argmin(side * P[V, 0])])
    return _taut(S, P, h, *_chain_length(P, start, end, away, h, avoid=True), band=band)


def _crotch_length(S: BodySurface, A: Anchors, yw: float, band: float | None = None) -> float:
    """Taut path from the front at the waist under the crotch to the back,
    over the mid-sagittal section above CROTCH_FLOOR below the crotch point
    (touching thighs put their contact, down to the knees, in that plane)."""
    # no level crossings on a scan: at the waist they lengthened the
    # calibration scans' path (against the truth 5.4 / 12.8 -> 6.3 / 15.4
    # mm), which a bias elsewhere on the path (the unseen perineum, bridged)
    # seems to offset; the neck-to-waist paths do take them
    P = _sagittal(S, A, A.crotch_y - CROTCH_FLOOR, yw, ends=())
    # the crotch point itself (the gap's apex, on the surface): a scan does
    # not see the perineum, and its hull would bridge the section's lowest
    # seen points front to back, above it
    c = A.p("crotch")
    P = np.vstack([P, [[float(c[2]), float(c[1])]]])
    h = hull(P)
    if h is None:
        raise Missing("degenerate mid-sagittal section")
    V = h.vertices
    front, back = (_end_near(S, P, V, side, top=True) for side in (1.0, -1.0))
    low = int(V[np.argmin(P[V, 1])])
    if front is None or back is None or P[front, 0] - P[back, 0] < END_BAND:
        raise Missing("the mid-sagittal section has no front and back at the waist")
    return _taut(S, P, h, *_chain_length(P, front, back, low, h), band=band)


def _acromion(S: BodySurface, A: Anchors, side: str) -> tuple[np.ndarray, bool]:
    """Highest surface point on the vertical through the shoulder joint, and
    whether it was bridged (:func:`_bridged_top`: the scan saw no surface
    right above the joint)."""
    s = A.p(f"shoulder_{side}")
    top = A.top
    sub = S.region([s[0] - 0.03, s[1] - 0.02, s[2] - 0.2], [s[0] + 0.03, top, s[2] + 0.2])
    pcs = sub.section(s, [1.0, 0.0, 0.0])
    r = 0.012
    best = None
    above = []      # (z, y) of every piece's points above the joint, head aside
    for pc in pcs:  # of the pieces' tops, the lowest: the shoulder's, not the head's
        up = pc.points[:, 1] > s[1]
        if pc.labels is not None:
            up &= ~_in_parts(pc.labels, (0,))
        above.append(pc.points[up][:, [2, 1]])
        m = up & (np.abs(pc.points[:, 2] - s[2]) < r)
        if m.any():
            q = pc.points[m]
            y = float(q[:, 1].max())
            if S.noise_k:  # the highest of a noisy band lies outside the surface
                y -= S.noise_k * TOP_GAIN * band_depth(pc.points2d)
            if best is None or y < best:
                best = y
    bridged = best is None
    if bridged:
        best = _bridged_top(np.concatenate(above) if above else np.zeros((0, 2)), s)
    if best is None:
        raise Missing(f"no surface above the {side} shoulder joint")
    return np.array([s[0], best, s[2]]), bridged


def _shoulder_point(S: BodySurface, A: Anchors, side: str) -> np.ndarray | None:
    """The lateral shoulder point (ISO's lateral edge of the acromion): in
    the coronal section through the shoulder joint, the corner where the
    shoulder's top turns down into the arm's side, as the farthest point
    outside the chord from the neck joint to the elbow joint (the vertex of
    :func:`_corner`'s parabola). The joints only set the chord and the
    window: the corner is the surface's, so it moves far less than they do
    (a joint a few mm off tilts the chord by a degree or two). On a scan
    the parabola runs through the noisy band's middle, not its outer edge;
    where a hole leaves no corner, the hull of the window's points bridges
    it, less the band's outward reach.

    Returns
    -------
    (3,) float array, or None where the outline has no corner
    (:data:`SHOULDER_CURVE`)
    """
    a, s, e = A.p("neck"), A.p(f"shoulder_{side}"), A.p(f"elbow_{side}")
    sgn = 1.0 if side == "left" else -1.0
    # (X, Y) in the coronal plane about the neck joint (the internal frame's
    # front is the body's: a line through two joints is less sure)

    def xy(p):
        return (np.atleast_2d(p) - a)[:, :2]

    se = xy(np.stack([s, e]))
    c = se[1]
    L2 = float(c @ c)
    if not L2 > 1e-6:  # 1 mm: the elbow on the neck
        raise Missing(f"the {side} elbow joint coincides with the neck joint")
    ts = float(se[0] @ c) / L2
    t0, t1 = SHOULDER_FROM * ts, ts + SHOULDER_TO * (1.0 - ts)
    d = c / np.sqrt(L2)
    box = np.stack([a, s, e])
    hi = box.max(0) + 0.12
    hi[1] = a[1] + SHOULDER_ABOVE
    sub = S.region(box.min(0) - [0.12, 0.05, 0.12], hi)
    best = None
    for pc in sub.section(s, [0.0, 0.0, 1.0]):
        q = xy(pc.points)
        t = (q @ c) / L2
        m = (t >= t0) & (t <= t1) & (q[:, 1] <= SHOULDER_ABOVE) & (sgn * q[:, 0] > 0)
        if pc.labels is not None:
            m &= ~_in_parts(pc.labels, (0,))
        if not m.any():
            continue
        out = sgn * (d[0] * q[:, 1] - d[1] * q[:, 0])
        i = int(np.flatnonzero(m)[np.argmax(out[m])])
        if best is None or out[i] > best[0]:
            best = (out[i], pc, q[m])
    if best is None:
        raise Missing(f"no surface beside the {side} shoulder")
    _, pc, qm = best
    nrm = sgn * np.array([-d[1], d[0]])
    frame = np.stack([d, nrm])                   # (along the chord, outside it)
    uo = qm @ frame.T
    vertex = _corner(uo)
    hulled = False
    if vertex is None and S.kind == "points":
        # a scan's hole at the shoulder's top: the outline bridged by the
        # hull of the window's points, as a tape would
        h = hull(uo)
        if h is not None:
            vertex = _corner(_resample(uo[h.vertices], SHOULDER_STEP))
            hulled = vertex is not None
    if vertex is None:
        return None
    X, Y = vertex @ frame
    if hulled and S.noise_k:  # the hull's corners are the band's outermost points
        X, Y = np.array([X, Y]) - S.noise_k * TOP_GAIN * band_depth(pc.points2d) * nrm
    return np.array([a[0] + X, a[1] + Y, s[2]])


def _corner(uo: np.ndarray) -> np.ndarray | None:
    """Vertex (u, o) of the parabola o(u) fitted to the points within
    SHOULDER_FIT of the farthest (largest o); None where it bends less than
    SHOULDER_CURVE or its vertex lies outside them."""
    if len(uo) < 5:
        return None
    w = uo[:, 1] >= uo[:, 1].max() - SHOULDER_FIT
    u, o = uo[w, 0], uo[w, 1]
    if len(u) < 5 or not np.ptp(u) > 0:
        return None
    um = float(u.mean())
    k2, k1, k0 = np.polyfit(u - um, o, 2)
    if not k2 < -SHOULDER_CURVE:
        return None
    uv = -k1 / (2 * k2)
    if abs(uv) > 0.5 * np.ptp(u):
        return None
    return np.array([uv + um, k0 - k1 * k1 / (4 * k2)])


def _resample(V: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along the closed polygon ``V`` ((K, 2), in
    order)."""
    W = np.vstack([V, V[:1]])
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.arange(0.0, cum[-1], step)
    return np.column_stack([np.interp(t, cum, W[:, 0]), np.interp(t, cum, W[:, 1])])


def _bridged_top(P: np.ndarray, s: np.ndarray) -> float | None:
    """The shoulder's top height over a gap in a scan (a raised arm's top
    seen at grazing angles leaves the sagittal section as a front and a back
    arc): where the hull of the section's points above the joint ``P``
    ((K, 2) as (z, y)), as a tape would, crosses the vertical through the
    joint ``s``, raised to the parabola through the hull's upper corners on
    both sides (the top's curvature); None when they do not come within
    BRIDGE_REACH of it on both sides."""
    dz = P[:, 0] - s[2]
    before, after = -dz[dz < 0], dz[dz > 0]
    if not (len(before) and len(after) and before.min() < BRIDGE_REACH
            and after.min() < BRIDGE_REACH):
        return None
    h = hull(P)
    if h is None:
        return None
    ys = crossings(P[h.vertices], 0, s[2])[:, 1]  # the hull crossing z = s_z
    if not len(ys):
        return None
    y = float(ys.max())
    # the top's curvature over the gap: a parabola through the hull's upper
    # corners near it (the chord alone lies under the top: 2-6 mm on
    # m_avg_abd70's scans, 0.1-1.3 with the parabola), at most 10 mm above
    V = P[h.vertices]
    up = V[(np.abs(V[:, 0] - s[2]) < 2 * BRIDGE_REACH) & (V[:, 1] >= y - 0.03)]
    if len(up) >= 3 and (up[:, 0] < s[2]).any() and (up[:, 0] > s[2]).any():
        c = np.polyfit(up[:, 0] - s[2], up[:, 1], 2)
        if c[0] < 0:
            y = float(np.clip(c[2], y, y + 0.01))
    return float(y)


# ---------------------------------------------------------------- all
def take_all(S: BodySurface, A: Anchors, stature: float | None = None,
             closed_surfaces=()) -> tuple[dict, dict]:
    """Every measurement of the table that this body allows.

    Parameters
    ----------
    S : BodySurface
    A : Anchors
    stature : float, optional
        The run's stature (default head top minus floor).
    closed_surfaces : sequence of (label, vertices (V, 3), triangles (F, 3))
        Closed surfaces for area and volume, the preferred first.

    Returns
    -------
    values : dict of str -> Value
    missing : dict of str -> str
        Reason per measurement not taken.
    not_applicable : dict of str -> str
        Measurements this body does not have (no under-bust fold), why.
    """
    from .definitions import DEFINITIONS
    from .volume import area_volume, is_closed

    V: dict[str, Value] = {}
    miss: dict[str, str] = {}
    na: dict[str, str] = {}
    k = S.noise_k

    def need(*names):
        lost = [n for n in names if n not in A.points]
        if lost:
            why = [A.reasons[n] for n in lost if A.reasons.get(n)]
            raise Missing("needs " + ", ".join(n.replace("_", " ") for n in lost)
                          + ", which was not found" + (f" ({why[0]})" if why else ""))

    def run(name, fn):
        try:
            out = fn()
        except NotApplicable as exc:
            na[name] = str(exc)
            return None
        except Missing as exc:
            miss[name] = str(exc)
            return None
        if out is None:
            miss[name] = "its section holds too few points"
            return None
        if isinstance(out, dict):
            V.update(out)
        else:
            V[name] = out
        return out

    def band_of(band):
        return {"band_mm": round(1000 * float(band), 2)} if S.kind == "points" else {}

    def limb_value(best, conf, level):
        """A one-level limb girth; a section the scan saw partly (down to
        PARTIAL_COVERAGE) gets PARTIAL_CONFIDENCE times ``conf`` and a note."""
        pay = best[2]
        extra = band_of(pay[2])
        if pay[4] < MIN_COVERAGE:
            conf *= PARTIAL_CONFIDENCE
            extra["note"] = (f"the scan saw {pay[4]:.0%} of the directions about the limb's "
                             "axis there: the hull bridges the rest")
        return Value(best[0], conf, level, extra)

    fl = A.floor
    # an estimated floor (feet out of view) makes an estimated stature
    V["stature"] = Value(float(stature if stature is not None else A.top - fl), A.conf("floor"),
                         A.top)

    def height(name, joint):
        def f():
            need(joint)
            y = float(A.p(joint)[1])
            return Value(y - fl, A.conf(joint, "floor"), y)
        run(name, f)

    def joint_girth(name, prox, joint, dist, parts, side=None):
        """The girth at a bending joint, perpendicular to the bisector of
        its two segments."""
        def f():
            need(prox, joint, dist)
            a, b, c = A.p(prox), A.p(joint), A.p(dist)
            n = (b - a) / np.linalg.norm(b - a) + (c - b) / np.linalg.norm(c - b)
            best = _limb_search(S, b, c, 0.0, 0.0, None, parts, n / np.linalg.norm(n), side)
            if best is None:
                return None
            return limb_value(best, A.conf(joint), float(b[1]))
        run(name, f)

    height("cervicale_height", "neck")
    height("crotch_height", "crotch")
    acro, acro_c = {}, {}     # acromion points; their confidence factor (bridged)
    for side, _ in SIDES:
        def f(side=side):
            need(f"shoulder_{side}")
            p, bridged = _acromion(S, A, side)
            acro[side] = p
            acro_c[side] = BRIDGED_CONFIDENCE if bridged else 1.0
            c = A.conf(f"shoulder_{side}", "floor")
            if bridged:
                return Value(float(p[1] - fl), BRIDGED_CONFIDENCE * c, float(p[1]),
                             {"note": "no surface seen right above the shoulder joint: "
                                      "the top bridged over the gap"})
            return Value(float(p[1] - fl), c, float(p[1]))
        run(f"acromion_height_{side}", f)

    # ---------------- trunk, horizontal
    trunk = {}

    def trunk_at(kind):
        need("armpit_left", "armpit_right", "crotch")
        T = A.trunk_span
        if not T > 0:
            raise Missing("the armpits are not above the crotch")
        c = A.conf("armpit_left", "armpit_right", "crotch")
        ay, cy = A.armpit_y, A.crotch_y
        if kind == "chest":
            y = ay - 0.04 * T
            p2, p3 = _points_of(S.horizontal([y])[0], A, ("trunk",), within_armpits=True)
            g, band = _girth(S, p2)
            best = None if not np.isfinite(g) else (g, y, (p2, p3, band))
        elif kind == "bust":
            best = _hsearch(S, A, ay - 0.35 * T, ay - 0.04 * T, "max", ("trunk",),
                            within_armpits=True)
        elif kind == "waist":
            best = _hsearch(S, A, cy + 0.45 * T, cy + 0.80 * T, "min", ("trunk",),
                            within_armpits=True, plateau=WAIST_PLATEAU)
        else:
            best = _hsearch(S, A, cy + 0.02 * T, cy + 0.40 * T, "max",
                            ("trunk", "leg_left", "leg_right"), plateau=HIP_PLATEAU)
        if best is None:
            raise Missing(f"no torso section at the {kind} level")
        g, y, (p2, p3, band) = best
        trunk[kind] = (y, p3, band)
        return Value(g, c, y, band_of(band))

    for kind, gname in (("chest", "chest_girth"), ("bust", "bust_girth"),
                        ("waist", "waist_girth"), ("hip", "hip_girth")):
        run(gname, lambda kind=kind: trunk_at(kind))
    for kind in ("chest", "bust", "waist", "hip"):
        hname = f"{kind}_height"
        if kind in trunk:
            V[hname] = Value(trunk[kind][0] - fl, min(V[f"{kind}_girth"].confidence,
                                                     A.conf("floor")), trunk[kind][0])
        else:
            miss[hname] = miss.get(f"{kind}_girth", "no section")
    for kind in ("chest", "waist", "hip"):
        for what, axis in (("breadth", 0), ("depth", 2)):
            nm = f"{kind}_{what}"
            if kind in trunk:
                y, p3, band = trunk[kind]
                V[nm] = Value(_extent(p3, axis, band, k), V[f"{kind}_girth"].confidence, y)
            else:
                miss[nm] = miss.get(f"{kind}_girth", "no section")

    def underbust():
        if "bust" not in trunk or "waist" not in trunk:
            raise Missing("needs the bust and waist levels")
        yb, yw = trunk["bust"][0], trunk["waist"][0]
        ys, fz = _front_profile(S, trunk["bust"][1], yw, yb)
        if len(ys) < 3:
            raise Missing("the torso's front is not seen between bust and waist")
        # depth behind the chord from the bust's front to the waist's front
        chord = fz[-1] + (fz[0] - fz[-1]) * (ys - ys[-1]) / (ys[0] - ys[-1])
        i = int(np.argmax(chord - fz))
        if chord[i] - fz[i] < UNDERBUST_FOLD:
            raise NotApplicable(f"no fold under the bust (the front profile lies within "
                          f"{1000 * UNDERBUST_FOLD:.0f} mm of the bust-to-waist line): "
                          "under-bust and bust do not differ")
        y = float(ys[i])

        def at(y):
            p2, _ = _points_of(S.horizontal([y])[0], A, ("trunk",), within_armpits=True)
            return _girth(S, p2)

        g, band = at(y)
        if not np.isfinite(g):
            return None
        for _ in range(UNDERBUST_STEPS):
            g2, band2 = at(y - UNDERBUST_STEP)
            if not (np.isfinite(g2) and g - g2 > UNDERBUST_SLOPE * UNDERBUST_STEP):
                break
            y, g, band = y - UNDERBUST_STEP, g2, band2
        return Value(g, V["bust_girth"].confidence, y, band_of(band))

    run("underbust_girth", underbust)

    # ---------------- head and neck
    def head_neck(kind):
        need("neck", "head_top")
        ny = float(A.p("neck")[1])
        h = A.top - ny
        c = A.conf("neck")
        if kind == "head":
            best = _hsearch(S, A, ny + 0.45 * h, A.top - 0.12 * h, "max", ("head",))
        elif kind == "neck":
            # wide enough to hold the whole neck whatever the neck joint's
            # error: the shoulders below and the jaw above are wider
            best = _hsearch(S, A, ny + 0.02 * h, ny + 0.50 * h, "min", ("head",))
        else:
            # the neck's piece, and of a piece the shoulders join (raised
            # arms lift them), the points within 1.5 neck radii of its axis
            if "neck_girth" not in V:
                raise Missing("needs the neck girth")
            y = ny + 0.03 * h
            p2, p3 = _points_of(S.horizontal([y])[0], A, ("head", "trunk"))
            nk, top = A.p("neck"), A.p("head_top")
            axis = nk + (top - nk) * (y - nk[1]) / max(top[1] - nk[1], 1e-6)
            r = 1.5 * V["neck_girth"].value / (2 * np.pi)
            m = np.hypot(p3[:, 0] - axis[0], p3[:, 2] - axis[2]) < r
            g, band = _girth(S, p2[m])
            best = None if not np.isfinite(g) else (g, y, (p2[m], None, band))
        if best is None:
            return None
        return Value(best[0], c, best[1], band_of(best[2][2]))

    for kind in ("head", "neck", "neck_base"):
        run(f"{kind}_girth", lambda kind=kind: head_neck(kind))

    # ---------------- legs
    for side, sgn in SIDES:
        leg_parts = (4 if side == "left" else 5, 1, -1)
        # touching legs: the side of the mid-sagittal plane (the crotch's X)
        leg_side = (A.mid_x, sgn) if A.has("crotch") else None

        def thigh(side=side, sgn=sgn):
            need("armpit_left", "armpit_right", "crotch")
            T = A.trunk_span
            best = _hsearch(S, A, A.crotch_y - 0.15 * T, A.crotch_y - 0.04 * T, "max",
                            (f"leg_{side}", "trunk"), side_half=sgn)
            if best is None:
                return None
            return Value(best[0], A.conf("crotch"), best[1], band_of(best[2][2]))

        run(f"thigh_girth_{side}", thigh)

        def mid_thigh(side=side):
            need("crotch", f"hip_{side}", f"knee_{side}")
            hp, kn = A.p(f"hip_{side}"), A.p(f"knee_{side}")
            y = 0.5 * (A.crotch_y + kn[1])
            f = (hp[1] - y) / max(hp[1] - kn[1], 1e-6)
            best = _limb_search(S, hp, kn, f, f, None, leg_parts, side=leg_side)
            if best is None:
                return None
            return limb_value(best, A.conf("crotch", f"hip_{side}", f"knee_{side}"), y)

        run(f"mid_thigh_girth_{side}", mid_thigh)

        joint_girth(f"knee_girth_{side}", f"hip_{side}", f"knee_{side}", f"ankle_{side}",
                    leg_parts, leg_side)
        height(f"knee_height_{side}", f"knee_{side}")

        def shank(kind, side=side):
            need(f"knee_{side}", f"ankle_{side}")
            kn, an = A.p(f"knee_{side}"), A.p(f"ankle_{side}")
            f0, f1, mode = (0.15, 0.55, "max") if kind == "calf" else (0.70, 0.95, "min")
            best = _limb_search(S, kn, an, f0, f1, mode, leg_parts, side=leg_side)
            if best is None:
                return None
            g, f, pay = best
            c = A.conf(f"knee_{side}", f"ankle_{side}")
            return {f"{kind}_girth_{side}": Value(g, c, float(pay[1][:, 1].mean()),
                                                  band_of(pay[2]))}

        run(f"calf_girth_{side}", lambda side=side: shank("calf", side))
        run(f"ankle_girth_{side}", lambda side=side: shank("ankle", side))
        # the minimum girth's level is ill-defined (a flat profile): the joint's
        height(f"ankle_height_{side}", f"ankle_{side}")

    # ---------------- arms
    for side, _ in SIDES:
        arm_parts = (2 if side == "left" else 3,)

        def upper(side=side):
            need(f"shoulder_{side}", f"elbow_{side}")
            if side not in acro:
                raise Missing(f"needs the {side} acromion")
            sh, el = A.p(f"shoulder_{side}"), A.p(f"elbow_{side}")
            mid = 0.5 * (acro[side] + el)
            d = el - sh
            n = d / np.linalg.norm(d)
            f = float((mid - sh) @ n) / float(np.linalg.norm(d))
            best = _limb_search(S, sh, el, f, f, None, arm_parts)
            if best is None:
                return None
            return limb_value(best, acro_c[side] * A.conf(f"shoulder_{side}", f"elbow_{side}"),
                              float(mid[1]))

        run(f"upper_arm_girth_{side}", upper)

        joint_girth(f"elbow_girth_{side}", f"shoulder_{side}", f"elbow_{side}", f"wrist_{side}",
                    arm_parts)

        def forearm(kind, side=side):
            need(f"elbow_{side}", f"wrist_{side}")
            el, wr = A.p(f"elbow_{side}"), A.p(f"wrist_{side}")
            f0, f1, mode = (0.10, 0.50, "max") if kind == "forearm" else (0.80, 1.0, "min")
            best = _limb_search(S, el, wr, f0, f1, mode, arm_parts)
            if best is None:
                return None
            return Value(best[0], A.conf(f"elbow_{side}", f"wrist_{side}"),
                         float(best[2][3][1]), band_of(best[2][2]))

        run(f"forearm_girth_{side}", lambda side=side: forearm("forearm", side))
        run(f"wrist_girth_{side}", lambda side=side: forearm("wrist", side))

        def lengths(side=side):
            need(f"shoulder_{side}", f"elbow_{side}", f"wrist_{side}")
            if side not in acro:
                raise Missing(f"needs the {side} acromion")
            el, wr = A.p(f"elbow_{side}"), A.p(f"wrist_{side}")
            up = float(np.linalg.norm(el - acro[side]))
            c = acro_c[side] * A.conf(f"shoulder_{side}", f"elbow_{side}", f"wrist_{side}")
            return {f"upper_arm_length_{side}": Value(up, c),
                    f"arm_length_{side}": Value(up + float(np.linalg.norm(wr - el)), c)}

        if run(f"arm_length_{side}", lengths) is None:
            miss[f"upper_arm_length_{side}"] = miss.pop(f"arm_length_{side}")
            miss[f"arm_length_{side}"] = miss[f"upper_arm_length_{side}"]

    def breadth():
        need("shoulder_left", "shoulder_right")
        joints = ("neck", "shoulder_left", "shoulder_right", "elbow_left", "elbow_right")
        why = None
        try:
            need(*joints)
            pts = [_shoulder_point(S, A, side) for side, _ in SIDES]
            if all(p is not None for p in pts):
                return Value(float(np.linalg.norm(pts[0] - pts[1])), A.conf(*joints))
            why = "the shoulder's outline has no corner (a raised arm)"
        except Missing as exc:
            why = f"no shoulder corner ({exc})"
        # the acromion points above the joints, flagged
        if "left" not in acro or "right" not in acro:
            raise Missing(f"{why}, and no acromion point on both sides")
        return Value(float(np.linalg.norm(acro["left"] - acro["right"])),
                     NO_CORNER_CONFIDENCE * min(acro_c.values())
                     * A.conf("shoulder_left", "shoulder_right"),
                     extra={"note": f"{why}: between the acromion points above the "
                                    "shoulder joints"})

    run("shoulder_breadth", breadth)

    # ---------------- surface paths
    # the scan's noise band for the paths: the median of its girths' bands
    bands = [v.extra["band_mm"] for k_, v in V.items()
             if DEFINITIONS[k_].kind == "girth" and "band_mm" in v.extra]
    path_band = 0.001 * float(np.median(bands)) if bands else None

    def paths(name):
        if "waist" not in trunk:
            raise Missing("needs the waist level")
        yw = trunk["waist"][0]
        c = V["waist_girth"].confidence
        extra = band_of(path_band) if path_band is not None else {}
        if name == "total_crotch_length":
            return Value(_crotch_length(S, A, yw, path_band), min(c, A.conf("crotch")),
                         extra=extra)
        need("neck")
        yn = float(A.p("neck")[1])
        side = 1.0 if name.startswith("front") else -1.0
        return Value(_profile_length(S, A, yw, yn, side, path_band), min(c, A.conf("neck")),
                     extra=extra)

    for name in ("back_neck_to_waist_length", "front_neck_to_waist_length",
                 "total_crotch_length"):
        run(name, lambda name=name: paths(name))

    # ---------------- whole body
    for label, verts, tris in closed_surfaces:
        if tris is None or not is_closed(tris):
            continue
        area, vol = area_volume(verts, tris)
        if vol <= 0:
            continue
        V["body_surface_area"] = Value(area, 1.0, None, {"surface": label})
        V["body_volume"] = Value(vol, 1.0, None, {"surface": label})
        break
    else:
        for nm in ("body_surface_area", "body_volume"):
            miss[nm] = "no closed surface (the sweep was not built and the input is not closed)"

    # the table's order
    V = {n: V[n] for n in DEFINITIONS if n in V}
    miss = {n: miss[n] for n in DEFINITIONS if n in miss and n not in V}
    na = {n: na[n] for n in DEFINITIONS if n in na and n not in V}
    return V, miss, na
