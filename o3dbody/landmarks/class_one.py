"""Class I feature points (the paper's section 2.2), point-cloud first.

- calvaria: the highest point;
- armpits and crotch: horizontal cuts until the section splits (the body's
  horizontal slabs as a graph, :mod:`o3dbody.landmarks.slabs`), then the
  noise-robust ray-pair scan parallel to Z over the gap (:func:`ray_pairs`);
- shoulders: the sagittal cut through each armpit, its highest point;
- neck: horizontal cuts upwards from the shoulders until the perimeter stops
  changing;
- finger and toe tips: extreme points of their parts (after segmentation,
  :func:`find_tips`).

The paper's ray-pair midpoint gives each gap's level and its x range; the
reported armpit and crotch are the apex of that gap in the coronal plane
through the shoulder (hip) joints, as docs/body-json.md defines them
(:func:`gap_apexes`, run once those joints exist): the highest
downward-facing surface point over the gap, or the top of a closed crease
where arm and torso touch, or, where a scan saw no ceiling, the top of the
gap followed up its two walls in a wider band (with a half-circle vault over
its last width; :func:`_vault_top`); where a scan saw no wall either, the
ray-pair point moved onto that plane.

Internal frame: X = subject's left, Y = up, Z = front, metres.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..errors import FeatureError
from ..geometry.graphs import cluster_labels
from ..geometry.sections import hull_perimeter
from ..geometry.vectors import dome_vertex
from ..tolerances import (APEX_ABOVE, APEX_BELOW, APEX_CEILING_NORMAL, APEX_CHORD_GAP,
                          APEX_CREASE_SPACINGS,
                          APEX_VAULT_BAND, APEX_VAULT_FIT, APEX_VAULT_MISS, APEX_VAULT_PAD,
                          APEX_VAULT_REACH, APEX_VAULT_STEP,
                          APEX_WALL_BAND, APEX_WALL_LINK, ARMPIT_HIGHEST, ARMPIT_JOIN_CUTS,
                          ARMPIT_LOWEST, ARMPIT_RETRY_CUTS, ARM_APART_CUTS, CALVARIA_BAND,
                          CALVARIA_CAP, CALVARIA_HOLE, CONFIDENCE, CONTACT_ABOVE, CONTACT_DEPTH,
                          CONTACT_FLAT, CONTACT_GAP, CONTACT_JUMP, CONTACT_MEDIAN, CONTACT_SLOPE,
                          CONTACT_SPARSE, CONTACT_TOP, CONTACT_TOP_WINDOW, CONTACT_WINDOW,
                          CROTCH_CUT_ABOVE, CROTCH_HIGHEST, CROTCH_RESPLIT_SHARE,
                          CROTCH_RESPLIT_WINDOW, CROTCH_START_LEVELS, CROTCH_UNSEEN_CUTS,
                          FINGER_REACH, FOOT_HEIGHT, GAP_BISECTIONS, GAP_MARGIN_SPACINGS,
                          MIN_BLOB,
                          NECK_MIN_TOL, NECK_REACH, NECK_RISE, NECK_TOP_MARGIN,
                          RAYPAIR_CONFIDENCE_SCALE,
                          RULES, SHOULDER_CUT_DEPTH, SHOULDER_CUT_HEIGHT)
from .model import PARTS, SIDES, ClassOne, Gap, Landmark
from .slabs import BodySlabs, lateral_blob, lies_beside

__all__ = ["ray_pairs", "find_class_one", "find_tips", "gap_apexes"]


def ray_pairs(p2: np.ndarray, width: float, lo: float, hi: float,
              nz: np.ndarray | None = None):
    """The paper's ray scan: rays parallel to Z at x in [lo, hi], one per
    column of `width`; each gives its front and back sample (max and min z).

    Parameters
    ----------
    p2 : (M, 2) float array
        (x, z) of the section's points.
    nz : (M,) float array, optional
        Z component of their normals. When given, the back sample is taken
        among the points facing back (``nz < 0``, the paper's back part)
        and the front sample among those facing front, so a column where a
        scan saw only one side yields no pair.

    Returns
    -------
    xs, zback, zfront : (C,) float arrays, for the columns hit at least twice
    """
    if hi < lo:
        lo, hi = hi, lo
    edges = np.arange(lo, hi + width, width)
    nc = len(edges) - 1
    if nc < 1:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    col = np.floor((p2[:, 0] - lo) / width).astype(np.int64)
    ok = (col >= 0) & (col < nc)
    zb = np.full(nc, np.inf)
    zf = np.full(nc, -np.inf)
    if nz is None:
        back = front = ok
    else:
        back, front = ok & (nz < 0), ok & (nz > 0)
    np.minimum.at(zb, col[back], p2[back, 1])
    np.maximum.at(zf, col[front], p2[front, 1])
    cnt = np.bincount(col[ok], minlength=nc)
    hit = (cnt >= 2) & np.isfinite(zb) & np.isfinite(zf) & (zf > zb)
    xs = 0.5 * (edges[:-1] + edges[1:])
    return xs[hit], zb[hit], zf[hit]


def _raypair_confidence(B: BodySlabs, thick: float) -> float:
    return float(np.clip(1.0 - thick / (RAYPAIR_CONFIDENCE_SCALE * B.H),
                         CONFIDENCE["cut_off"], 1.0))


def _calvaria(B: BodySlabs) -> Landmark:
    """The highest point; where a scan left the crown open (a booth's hole
    at the top of the head), the vertex of the paraboloid through the cap
    around the hole (the highest points are then the hole's rim, to one
    side of the crown)."""
    top = B.p[B.p[:, 1] > B.top - CALVARIA_BAND * B.s]
    here = np.array([top[:, 0].mean(), B.top, top[:, 2].mean()])
    cap = B.p[B.p[:, 1] > B.top - CALVARIA_CAP * B.H]
    if len(cap) < 20:
        return Landmark(here, "I", CONFIDENCE["extreme"])
    x, z = cap[:, 0] - here[0], cap[:, 2] - here[2]
    dome = dome_vertex(x, z, cap[:, 1])
    if dome is None:
        return Landmark(here, "I", CONFIDENCE["extreme"])
    u, yv = dome                                      # the cap's highest (x, z)
    gap = float(np.min(np.hypot(x - u[0], z - u[1])))
    if gap < CALVARIA_HOLE * B.s or np.hypot(*u) > CALVARIA_CAP * B.H:
        return Landmark(here, "I", CONFIDENCE["extreme"])    # the crown is there
    return Landmark(np.array([here[0] + u[0], max(yv, B.top), here[2] + u[1]]), "I",
                    CONFIDENCE["weak"])


def _apart_below(B: BodySlabs, k: int, arm) -> bool:
    """Whether the arm loop ``arm`` of level ``k`` stays apart from the
    torso for the next :data:`ARM_APART_CUTS` cuts down."""
    labels, prev = {arm.label}, B.level(k)
    for j in range(1, ARM_APART_CUTS + 1):
        nxt = B.level(k - j)
        labels = B.shared(prev, labels, nxt)
        if not labels or labels & {b.label for b in B.torso_pieces(nxt)}:
            return False
        prev = nxt
    return True


def _outer(b, s: float) -> float:
    """A loop's edge on side ``s`` (+1: the subject's left, its xmax)."""
    return b.xmax if s > 0 else b.xmin


def _shred_edge(B: BodySlabs, sep, labels: set, joined, jlab: int, edge: float,
                inner: float, s: float) -> float | None:
    """The outer edge of the outermost loop of the separated level ``sep``
    other than ``labels`` (its arm and torso loops) that reaches beyond the
    torso's edge but ends before the arm's inner edge and joins the joined
    loop ``jlab`` of level ``joined``; None without one."""
    out = [_outer(b, s) for b in sep.blobs if b.label not in labels and b.n >= MIN_BLOB
           and s * edge < s * _outer(b, s) < s * inner
           and jlab in B.shared(sep, {b.label}, joined)]
    return max(out, key=lambda x: s * x) if out else None


def _took_shred(B: BodySlabs, sep, A: set, T: set, cur, A2: set, s: float) -> bool:
    """Whether the arm loops ``A2`` of level ``cur`` hold points of a loop of
    the level ``sep`` below that is neither its arm ``A`` nor its torso
    ``T`` and lies wholly medial of the arm."""
    inner = (min(sep.blobs[i].xmin for i in A) if s > 0
             else max(sep.blobs[i].xmax for i in A))
    other = B.shared(cur, A2, sep) - A - T
    return any(sep.blobs[i].n >= MIN_BLOB and s * _outer(sep.blobs[i], s) < s * inner
               for i in other)


def _join_above(B: BodySlabs, k: int, arm, torso: list, s: float):
    """Follow the arm and torso branches of level ``k`` up to the first cut
    holding both (a scan's torso ring may open at the sides under the arm:
    an arm loop reaching the centre line has joined the torso too).

    Returns
    -------
    (sep, A, T, ksep, joined) or None
        The last separated level, its arm and torso labels and index, and
        the joined level; None when a branch ends first.
    """
    sep, A, T, ksep = B.level(k), {arm.label}, {b.label for b in torso}, k
    for j in range(1, ARMPIT_JOIN_CUTS + 1):
        cur = B.level(k + j)
        A2, T2 = B.shared(sep, A, cur), B.shared(sep, T, cur)
        if not A2 or not T2:
            return None
        # (an arm loop that has taken in an arc of the torso's ring, a
        # scan's hole at the back, or a shred of the torso's side that a
        # shadow cut off the torso's loop below, has joined it too)
        if A2 & T2 or any(cur.blobs[i].xmin <= B.cx(cur.y) <= cur.blobs[i].xmax
                          or not lies_beside(cur.blobs[i], [cur.blobs[j] for j in T2], s)
                          for i in A2) or _took_shred(B, sep, A, T, cur, A2, s):
            return sep, A, T, ksep, cur
        sep, A, T, ksep = cur, A2, T2, k + j
    return None


def _armpits(B: BodySlabs, lm: dict, missing: dict, levels: dict, gaps: dict,
             roots: dict) -> None:
    """Horizontal cuts from the head downwards; on each side the first cut
    where an arm loop lies beside the torso loop (and stays apart for the
    next cuts) is below the armpit, the cut above it is the last joined
    section (refined by bisection). In that section the thinnest
    front/back ray pair over the gap between torso and arm is the armpit.
    Where the arm's branch ends before it joins the torso (the first loop
    beside the torso was a shred of the arm's outer side that a scan's
    shadow cut off, and it ends a cut higher), the search starts again
    from the cuts below, up to :data:`ARMPIT_RETRY_CUTS` of them.
    """
    k_hi, k_lo = B.k_of(B.h(ARMPIT_HIGHEST)), B.k_of(B.h(ARMPIT_LOWEST))
    found: dict[str, tuple] = {}
    for k in range(k_hi, k_lo, -1):
        lv = B.level(k)
        torso = B.torso_pieces(lv)
        if not torso:
            continue
        for name, s in SIDES:
            if name in found:
                continue
            arm = lateral_blob(lv, torso, s)
            # It must stay apart from the torso for the next few cuts down.
            if arm is not None and _apart_below(B, k, arm):
                found[name] = (k, arm, torso)
        if len(found) == 2:
            break
    for name, s in SIDES:
        key = f"armpit_{name}"
        if name not in found:
            missing[key] = ("the arm never separates from the torso in horizontal cuts "
                            "(arm touching the torso, or no arm/shoulder found)")
            continue
        k, arm, torso = found[name]
        joined = _join_above(B, k, arm, torso, s)
        for k2 in range(k - 1, max(k - 1 - ARMPIT_RETRY_CUTS, k_lo), -1):
            if joined is not None:
                break
            lv2 = B.level(k2)
            torso2 = B.torso_pieces(lv2)
            arm2 = lateral_blob(lv2, torso2, s) if torso2 else None
            if arm2 is not None and _apart_below(B, k2, arm2):
                joined = _join_above(B, k2, arm2, torso2, s)
        if joined is None:
            missing[key] = "the arm loop never joins the torso loop above the armpit"
            continue
        sep, A, T, ksep, joined_lv = joined
        arm_sep = max((sep.blobs[i] for i in A), key=lambda b: b.n)
        torso_sep = [sep.blobs[i] for i in T]
        # Bisect between the separated cut and the joined one above.
        lo, hi = sep.y, joined_lv.y
        for _ in range(GAP_BISECTIONS):
            mid = 0.5 * (lo + hi)
            lv = B.make_level(mid)
            a_lab = B.shared(sep, A, lv)
            if a_lab & B.shared(sep, T, lv) or any(
                    lv.blobs[i].xmin <= B.cx(mid) <= lv.blobs[i].xmax for i in a_lab):
                hi, joined_lv = mid, lv
            else:
                lo = mid
        # The joined loop: the one holding both the arm and the torso.
        labs = B.shared(sep, A, joined_lv)
        arm, torso = arm_sep, torso_sep
        jb = max((joined_lv.blobs[i] for i in labs), key=lambda b: b.n)
        p2 = B.p[jb.idx][:, [0, 2]]
        edge = max(b.xmax for b in torso) if s > 0 else min(b.xmin for b in torso)
        inner = arm.xmin if s > 0 else arm.xmax
        # A shred of the torso's side that a scan's shadow cut off the torso
        # loop (the back seen, the front not) joins the same loop above: the
        # gap begins at its edge, not at the torso loop's.
        shred = _shred_edge(B, sep, A | T, joined_lv, jb.label, edge, inner, s)
        if shred is not None:
            edge = shred
        m = GAP_MARGIN_SPACINGS * B.s
        if s * (inner - edge) < 0:      # apart in depth only: around the midpoint
            edge = inner = 0.5 * (edge + inner)
        # Over the gap (torso edge to the arm's inner edge); columns where a
        # scan saw only one side are skipped (normals), then relaxed.
        nz = B.n[jb.idx][:, 2]
        for hi_x, use_n in ((inner, True), (inner, False), (inner + s * m, False)):
            xs, zb, zf = ray_pairs(p2, B.s, edge - s * m, hi_x, nz if use_n else None)
            if len(xs):
                break
        if len(xs) == 0:
            missing[key] = "no front/back ray pairs between torso and arm"
            continue
        kk = int(np.argmin(zf - zb))
        y = joined_lv.y
        x, z = _thinnest(xs, zb, zf, kk)
        lm[key] = Landmark(np.array([x, y, z]), "I",
                           _raypair_confidence(B, float(zf[kk] - zb[kk])))
        levels[key] = y
        roots[name] = (ksep, arm.label)
        gaps[key] = Gap(edge - s * m, inner + s * m, sep.y)


def _loop_crotch(B: BodySlabs, lm: dict, missing: dict, levels: dict, gaps: dict,
                 relaxed: bool = False) -> None:
    """The two leg loops of the lower shins, followed upwards section by
    section (a hand beside a thigh is another branch and never joins the
    leg branch unless it touches it); the first section where both legs are
    one loop is just above the crotch (refined by bisection); there the
    thinnest ray pair over the gap between the legs is the crotch. Inner
    thighs touching below the crotch are recognised when the joined loop
    splits again higher up. The loops are picked up at the first of
    CROTCH_START_LEVELS that shows two, or, where the floor was estimated
    under legs a camera cut off, just over the cut. ``relaxed``: where no
    column over the gap has a sample facing back and one facing front (the
    sensors saw neither side of the perineum), any two samples of a column
    make its pair, at the join's cut (half the confidence), as for the
    armpits."""
    start = None
    levels_tried = [B.k_of(B.h(frac)) for frac in CROTCH_START_LEVELS]
    if float(B.ysort[0]) > B.y0:
        # the floor estimated under legs a camera cut off: the cut may lie
        # above every share of the stature tried (a child's, at 0.45 m),
        # and its legs just over it are the lowest seen
        levels_tried.append(B.k_of(float(B.ysort[0]) + CROTCH_CUT_ABOVE * B.s))
    for k0 in levels_tried:
        lv = B.level(k0)
        big = [b for b in lv.blobs if b.n >= MIN_BLOB]
        left = [b for b in big if b.centre[0] > B.cx(lv.y)]
        right = [b for b in big if b.centre[0] < B.cx(lv.y)]
        if left and right:
            start = (k0, {max(left, key=lambda b: b.n).label},
                      {max(right, key=lambda b: b.n).label})
            break
    if start is None:
        missing["crotch"] = "no two separate legs at shin height (legs together or missing)"
        return
    k, L, R = start
    prev = B.level(k)
    k_end = B.k_of(B.h(CROTCH_HIGHEST))
    joined = None
    while k < k_end:
        k += 1
        cur = B.level(k)
        L2, R2 = B.follow(prev, L, cur), B.follow(prev, R, cur)
        if not L2 or not R2:
            missing["crotch"] = "a leg is lost in the horizontal sections below the crotch"
            return
        if L2 & R2:
            joined = (k, prev, L, R)
            # Inner thighs may touch below the crotch: if the joined loop
            # splits again into a left and a right loop a little higher up,
            # the legs were not yet one; follow them on from there.
            J, pj, resplit = L2 | R2, cur, None
            for kk in range(k + 1, min(k_end, k + 1 + int(CROTCH_RESPLIT_WINDOW * B.H / B.step))):
                cj = B.level(kk)
                J2 = B.shared(pj, J, cj)
                bl = [cj.blobs[i] for i in J2 if cj.blobs[i].n >= MIN_BLOB]
                xc = B.cx(cj.y)
                lft = [b for b in bl if b.xmin > xc - B.gap and b.centre[0] > xc]
                rgt = [b for b in bl if b.xmax < xc + B.gap and b.centre[0] < xc]
                spans = any(b.xmin < xc < b.xmax for b in bl)
                big = sum(b.n for b in bl)
                if (lft and rgt and not spans
                        and max(b.n for b in lft) > CROTCH_RESPLIT_SHARE * big
                        and max(b.n for b in rgt) > CROTCH_RESPLIT_SHARE * big):
                    resplit = (kk, cj, {max(lft, key=lambda b: b.n).label},
                               {max(rgt, key=lambda b: b.n).label})
                    break
                if not J2:
                    break
                J, pj = J2, cj
            if resplit is None:
                break
            k, prev, L, R = resplit
            continue
        prev, L, R = cur, L2, R2
    if joined is None:
        missing["crotch"] = "the legs never join into one section"
        return
    k, sep, L, R = joined
    lo, hi = sep.y, sep.y + B.step
    jl = B.level(k)
    for _ in range(GAP_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lv = B.make_level(mid)
        if B.shared(sep, L, lv) & B.shared(sep, R, lv):
            hi, jl = mid, lv
        else:
            lo = mid
    labs = B.shared(sep, L, jl) & B.shared(sep, R, jl)
    jb = max((jl.blobs[i] for i in labs), key=lambda b: b.n)
    inner_l = min(sep.blobs[i].xmin for i in L)
    inner_r = max(sep.blobs[i].xmax for i in R)
    m = GAP_MARGIN_SPACINGS * B.s
    p2 = B.p[jb.idx][:, [0, 2]]
    xs, zb, zf = ray_pairs(p2, B.s, inner_r - m, inner_l + m, B.n[jb.idx][:, 2])
    shrink = 1.0
    # a booth that did not see the front (or back) of the perineum leaves
    # the joined loop one-sided there: take the thinnest column from the
    # first cut above that has both sides, the height from the join
    for i in range(1, CROTCH_UNSEEN_CUTS + 1):
        if len(xs):
            break
        lv = B.make_level(jl.y + i * B.step)
        labs = B.shared(sep, L, lv) & B.shared(sep, R, lv)
        if not labs:
            continue
        jb = max((lv.blobs[j] for j in labs), key=lambda b: b.n)
        xs, zb, zf = ray_pairs(B.p[jb.idx][:, [0, 2]], B.s, inner_r - m, inner_l + m,
                               B.n[jb.idx][:, 2])
        shrink = 0.5
    if len(xs) == 0 and relaxed:    # the join's own loop, p2, without normals
        xs, zb, zf = ray_pairs(p2, B.s, inner_r - m, inner_l + m)
        shrink = 0.5
    if len(xs) == 0:
        missing["crotch"] = "no front/back ray pairs at the crotch"
        return
    kk = int(np.argmin(zf - zb))
    x, z = _thinnest(xs, zb, zf, kk)
    lm["crotch"] = Landmark(np.array([x, jl.y, z]), "I",
                            shrink * _raypair_confidence(B, float(zf[kk] - zb[kk])))
    levels["crotch"] = jl.y
    gaps["crotch"] = Gap(inner_r - m, inner_l + m, sep.y)


def _midline_pairs(B: BodySlabs, y_hi: float, y_lo: float):
    """The paper's ray pair in the mid-sagittal plane: level by level (one
    spacing apart) from ``y_hi`` down to ``y_lo``, the body's back and front
    at its centre line (the points within a spacing of it, back- and
    front-facing; the second extreme of each, so one stray point is not the
    surface).

    Returns
    -------
    ys, zback, zfront : (L,) float arrays (NaN where a side is not seen)
    """
    ys = np.arange(y_hi, y_lo, -B.s)
    zb, zf = np.full(len(ys), np.nan), np.full(len(ys), np.nan)
    for i, y in enumerate(ys):
        idx = B.slab(y, B.s)
        q, nz = B.p[idx], B.n[idx][:, 2]
        mid = np.abs(q[:, 0] - B.cx(y)) < B.s
        b, f = q[mid & (nz < 0), 2], q[mid & (nz > 0), 2]
        if len(b) >= 2 and len(f) >= 2:
            zb[i], zf[i] = np.sort(b)[1], np.sort(f)[-2]
    return ys, zb, zf


def _plausible(t: np.ndarray, ok: np.ndarray, ys: np.ndarray, H: float) -> np.ndarray:
    """The seen levels whose depth follows from the last plausible one
    above: a body's depth changes by at most CONTACT_JUMP of the stature, or
    CONTACT_SLOPE per unit of height across a hole (a sensor that missed the
    front leaves pairs of back points, a few millimetres "thick").

    Parameters
    ----------
    t : (L,) float array
    ok : (L,) bool array
    ys : (L,) float array, the levels' heights
    H : float, the stature

    Returns
    -------
    (L,) bool array
    """
    out = ok.copy()
    last = None
    for i in np.flatnonzero(ok):
        if last is not None and abs(t[i] - t[last]) > max(
                CONTACT_JUMP * H, CONTACT_SLOPE * abs(ys[last] - ys[i])):
            out[i] = False
            continue
        last = i
    return out


def _running_median(t: np.ndarray, ok: np.ndarray, half: int = 2) -> np.ndarray:
    """Each seen level's value as the median of it and its ``half`` seen
    neighbours on each side (a run of up to ``half`` stray pairs, a scan's
    spikes into a hole, is not the depth; a monotone profile is unchanged).

    Parameters
    ----------
    t : (L,) float array
    ok : (L,) bool array, the levels seen
    half : int

    Returns
    -------
    (L,) float array, unseen levels unchanged (NaN)
    """
    out = t.copy()
    v = np.flatnonzero(ok)
    for a in range(len(v)):
        w = v[max(0, a - half):a + half + 1]
        out[v[a]] = float(np.median(t[w]))
    return out


def _contact_crotch(B: BodySlabs, y_lo: float, unseen: bool = False):
    """The crotch of thighs that touch below it: going down the mid-line's
    ray pairs from the hips, the pelvis's depth falls (front and back
    converge on the perineum); where thighs are apart the pairs then stop (a
    gap, no pair over CONTACT_GAP of the stature and none below: None, the
    horizontal sections found it; shorter runs, or runs with pairs below
    them, are a scan's holes), where they touch the depth
    stops falling at the depth of their contact (the front and back grooves
    between the legs): the first level, below CONTACT_DEPTH of the pelvis's
    depth and under a level above it (the fall comes from the pelvis),
    after which it changes by less than CONTACT_FLAT per unit of height over
    CONTACT_WINDOW, or grows (its window: the next seen levels below, or,
    where no level has them all, at least CONTACT_SPARSE seen levels within
    the same reach). The depth profile is a running median
    (CONTACT_MEDIAN levels either side): stray pairs in a scan's hole at the
    mid-line are not the perineum. ``unseen`` (the horizontal sections
    found no crotch, mostly for want of a ray pair at the legs' join: the
    sensors missed the perineum): that level moves up to the top of the run
    of levels whose depth is level with its own (:func:`_plateau_top`), as
    its window may lie past a hole.

    Returns
    -------
    (3,) float array or None
        The ray pair's midpoint at that level.
    """
    ys, zb, zf = _midline_pairs(B, B.h(CONTACT_TOP), y_lo)
    t = zf - zb
    t[~(t > 0)] = np.nan              # a front behind its back: not a pair (a scan's hole)
    ok = np.isfinite(t)
    if ok.sum() < 5 or not ok[:3].any():
        return None
    ok = _plausible(t, ok, ys, B.H)
    t[~ok] = np.nan
    t = _running_median(t, ok, CONTACT_MEDIAN)
    top = float(np.nanmax(t[:max(3, int(CONTACT_TOP_WINDOW * B.H / B.s))]))
    w = max(2, int(round(CONTACT_WINDOW * B.H / B.s)))
    reach = 2.0 * CONTACT_WINDOW * B.H
    valid = np.flatnonzero(ok)
    # the window below a level: its next w seen levels within reach; where
    # none has them (a scan that saw the grooves at one level in three),
    # the seen levels within reach, CONTACT_SPARSE of them at least
    for sparse in (False, True):
        run, deep = 0, False
        for i in range(len(ys)):
            if not ok[i]:
                run += 1
                if run * B.s >= CONTACT_GAP * B.H and not (valid > i).any():
                    break          # a gap between the legs: not in contact
                continue           # (pairs below it: a hole the scan left)
            run = 0
            if t[i] > CONTACT_DEPTH * top:
                deep = True
                continue
            if not deep:           # a fall needs the pelvis's depth above it
                continue
            below = valid[valid > i]
            if sparse:
                below = below[ys[i] - ys[below] <= reach]
                if len(below) < CONTACT_SPARSE:
                    continue
            else:
                below = below[:w]
                if len(below) < w or ys[i] - ys[below[-1]] > reach:
                    continue
            fall = (t[i] - float(np.median(t[below]))) / (ys[i] - float(np.median(ys[below])))
            # the fall has ended: the depth levels off, or turns (the grooves
            # pinch at the perineum and widen again below it)
            if abs(fall) < CONTACT_FLAT or t[i] <= float(t[below].min()):
                if unseen:
                    i = _plateau_top(t, ok, ys, i, CONTACT_DEPTH * top)
                return np.array([B.cx(ys[i]), ys[i], 0.5 * (zb[i] + zf[i])]), float(t[i])
    return None


def _plateau_top(t: np.ndarray, ok: np.ndarray, ys: np.ndarray, i: int, deep: float) -> int:
    """The highest seen level above level ``i``, below the pelvis's depth
    ``deep``, whose depth is level with ``i``'s (within CONTACT_FLAT per unit
    of height): a window complete only lower down, past a scan's hole, does
    not move the top of the grooves' plateau down to it."""
    j = i
    for k in range(i - 1, -1, -1):
        if not ok[k]:
            continue
        if t[k] > deep or abs(t[k] - t[i]) > CONTACT_FLAT * (ys[k] - ys[i]):
            break
        j = k
    return j


def _crotch(B: BodySlabs, lm: dict, missing: dict, levels: dict, gaps: dict) -> None:
    """The crotch: the paper's horizontal sections (:func:`_loop_crotch`),
    unless the mid-line's ray pairs show thighs touching below a crotch
    higher up (:func:`_contact_crotch`): then the legs' loops join far below
    the perineum (near the knees) and the crotch is where the front and back
    grooves between the legs meet the pelvis."""
    _loop_crotch(B, lm, missing, levels, gaps)
    y_loop = levels.get("crotch", B.h(CROTCH_START_LEVELS[0]))
    # no crotch from the sections (mostly no ray pair at the join: the
    # sensors missed the perineum): touching thighs' grooves may then be
    # seen only past a hole
    found = _contact_crotch(B, y_loop, unseen="crotch" not in lm)
    if found is None:
        if "crotch" not in lm:  # the last resort before a refusal
            _loop_crotch(B, lm, missing, levels, gaps, relaxed=True)
        return
    c, depth = found
    if c[1] < y_loop + CONTACT_ABOVE * B.H and "crotch" in lm:
        return
    missing.pop("crotch", None)
    lm["crotch"] = Landmark(c, "I", _raypair_confidence(B, depth))
    levels["crotch"] = float(c[1])
    m = GAP_MARGIN_SPACINGS * B.s
    gaps["crotch"] = Gap(float(c[0]) - m, float(c[0]) + m, float(c[1]), contact=True)


def _thinnest(xs: np.ndarray, zb: np.ndarray, zf: np.ndarray, kk: int) -> tuple[float, float]:
    """(x, mid-depth) of the thinnest ray pair, ``kk``, moved to the vertex
    of the parabola through its neighbours' thicknesses (at most half a
    column): where two columns are almost as thin, a rounding of the input
    must not move the point a whole column.

    Parameters
    ----------
    xs, zb, zf : (K,) float arrays
        Ray columns' x and their back and front depths.
    kk : int
        The thinnest column.
    """
    x, z = float(xs[kk]), 0.5 * float(zf[kk] + zb[kk])
    if not 0 < kk < len(xs) - 1:
        return x, z
    d = zf - zb
    dx = 0.5 * float(xs[kk + 1] - xs[kk - 1])
    curve = float(d[kk - 1] - 2.0 * d[kk] + d[kk + 1])
    if curve <= 0 or dx == 0:
        return x, z
    f = float(np.clip(0.5 * (d[kk - 1] - d[kk + 1]) / curve, -0.5, 0.5))
    j = kk + (1 if f > 0 else -1)
    return x + f * dx, z + abs(f) * (0.5 * float(zf[j] + zb[j]) - z)


def _shoulders(B: BodySlabs, lm: dict, missing: dict) -> None:
    """Sagittal cut (normal X) through each armpit: its highest point."""
    for name, s in SIDES:
        pit = lm.get(f"armpit_{name}")
        if pit is None:
            missing[f"shoulder_{name}"] = "needs the armpit"
            continue
        sel = ((np.abs(B.p[:, 0] - pit.position[0]) < B.s) & (B.p[:, 1] > pit.position[1])
               & (np.abs(B.p[:, 2] - pit.position[2]) < SHOULDER_CUT_DEPTH * B.H)
               & (B.p[:, 1] < pit.position[1] + SHOULDER_CUT_HEIGHT * B.H))
        p = B.p[sel]
        if len(p) < 5:
            missing[f"shoulder_{name}"] = "sagittal section through the armpit is empty"
            continue
        top = p[np.argmax(p[:, 1])]
        near = p[p[:, 1] > top[1] - B.s]
        pos = np.array([pit.position[0], near[:, 1].max(), near[:, 2].mean()])
        lm[f"shoulder_{name}"] = Landmark(pos, "I", CONFIDENCE["part_extreme"])


def _settle_height(ys: list, fall: dict, i: int, limit: float) -> float:
    """Where the perimeter's fall rate crosses ``limit`` between cut
    ``i - 1`` (still falling faster) and cut ``i`` (the first slower one),
    linearly between their heights: the first cut past the crossing is up to
    a cut (a spacing) above it, half a spacing on average, and where the
    perimeter still falls 3-5 mm per mm that half spacing is a girth's worth
    of error (the neck base girth and the cervicale height hang on it).
    ``ys[i]`` where cut ``i - 1`` has no fall rate or did not fall faster;
    ``ys[i - 1]`` where it fell more slowly than ``limit`` already (only the
    drop below RULES['neck_drop'] held it back: 13 of the 116 scans at seeds
    300-301 in the rule's check, all 13 nearer the rig's neck than cut ``i``)."""
    f0, f1 = fall.get(i - 1), fall[i]
    if f0 is None or not f0 > f1:
        return ys[i]
    t = min(max((f0 - limit) / (f0 - f1), 0.0), 1.0)
    return ys[i - 1] + t * (ys[i] - ys[i - 1])


def _neck(B: BodySlabs, lm: dict, missing: dict, levels: dict):
    """Horizontal cuts upwards from the shoulder points; once the perimeter
    has dropped (shoulders to neck), stop at the first cut where it changes
    less than a threshold per unit height (see :data:`RULES`), the neck's
    height where that rate crosses the threshold between this cut and the
    one below (:func:`_settle_height`); where it never
    drops that far (a short thick neck, a hair bun, noise), the first cut
    near the perimeter's minimum above the shoulders. The neck point is the
    section's central front point.

    Returns the neck section's loop (cloud indices), or None.
    """
    sh = [lm[f"shoulder_{n}"].position[1] for n, _ in SIDES if f"shoulder_{n}" in lm]
    if not sh:
        missing["neck"] = "needs the shoulders"
        return None
    k = B.k_of(float(np.mean(sh)))
    k_end = B.k_of(B.top - NECK_TOP_MARGIN * B.H)
    ys, per, blobs, med = [], [], [], []
    found = None
    p0 = None
    fall = {}       # each cut's fall rate (-slope), once it has 2 cuts either side
    while k < k_end:
        lv = B.level(k)
        b = B.torso_blob(lv)
        k += 1
        if b is None:
            continue
        P = hull_perimeter(B.p[b.idx][:, [0, 2]])
        if not np.isfinite(P):
            continue
        ys.append(lv.y)
        per.append(P)
        blobs.append(b)
        if p0 is None:
            p0 = P
        n = len(per)
        # past the neck, into the head (medians of 3 cuts: one cut that
        # caught a part of the section is not a rise, nor the lowest)
        if n >= 3:
            med.append(float(np.median(per[n - 3:n])))
            if med[-1] > (1.0 + NECK_RISE) * min(med):
                break
        # slope at n-3 over +-2 cuts (one bumpy cut does not settle it)
        if n >= 5:
            fall[n - 3] = -(per[n - 1] - per[n - 5]) / (ys[n - 1] - ys[n - 5])
        if n >= 5 and per[n - 3] < RULES["neck_drop"] * p0 and fall[n - 3] < RULES["neck_settle"]:
            found = n - 3
            y = _settle_height(ys, fall, found, RULES["neck_settle"])
            break
    conf = CONFIDENCE["settled"]
    if found is None:
        # A short thick neck (or a noisy scan) never falls to NECK_DROP of the
        # shoulders' perimeter: the first cut whose perimeter has completed
        # all but NECK_MIN_TOL of its fall from the shoulders to its minimum
        # within NECK_REACH of the stature above them.
        ysh = float(np.mean(sh))
        near_sh = [i for i, y in enumerate(ys) if y <= ysh + NECK_REACH * B.H]
        if len(near_sh) < 3:
            missing["neck"] = "the perimeter never settles above the shoulders"
            return None
        P = np.array([np.median(per[max(0, i - 1):i + 2]) for i in near_sh])
        i0 = int(np.argmin(P))
        thr = P[i0] + NECK_MIN_TOL * (P[0] - P[i0])
        found = near_sh[int(np.flatnonzero(P[:i0 + 1] <= thr)[0])]
        conf = CONFIDENCE["profile"]
        y = ys[found]
    b = blobs[found]
    q = B.p[b.idx]
    c = q.mean(axis=0)
    near = q[np.abs(q[:, 0] - c[0]) < 2.0 * B.s]
    front = near[np.argmax(near[:, 2])] if len(near) else q[np.argmax(q[:, 2])]
    lm["neck"] = Landmark(np.array([front[0], y, front[2]]), "I", conf)
    levels["neck"] = y
    return b.idx


def find_class_one(B: BodySlabs) -> ClassOne:
    """The class I points found on the whole body: calvaria, armpits,
    crotch, shoulders, neck (the tips need the parts: :func:`find_tips`).

    Parameters
    ----------
    B : BodySlabs

    Returns
    -------
    ClassOne

    Raises
    ------
    FeatureError
        When no key point of the segmentation (armpits, crotch) is found at
        all.
    """
    lm: dict[str, Landmark] = {"calvaria": _calvaria(B)}
    missing: dict[str, str] = {}
    levels: dict[str, float] = {}
    gaps: dict[str, Gap] = {}
    roots: dict = {}
    _armpits(B, lm, missing, levels, gaps, roots)
    _crotch(B, lm, missing, levels, gaps)
    if "crotch" not in lm and not any(k.startswith("armpit") for k in lm):
        raise FeatureError("neither armpits nor crotch found: the arms touch the torso and "
                           "the legs are together, or the body is incomplete; scan in an "
                           "A-pose with feet apart")
    _shoulders(B, lm, missing)
    neck = _neck(B, lm, missing, levels)
    return ClassOne(landmarks=lm, missing=missing, levels=levels, gaps=gaps, arm_roots=roots,
                    neck_loop=neck)


def find_tips(B: BodySlabs, c1: ClassOne, parts: np.ndarray) -> tuple[dict, dict]:
    """Finger tips: the arm point furthest from the armpit; toe tips: the
    most forward point of each foot.

    Returns
    -------
    landmarks, missing : dict, dict
    """
    lm, missing = {}, {}
    for name, s in SIDES:
        arm = np.flatnonzero(parts == PARTS[f"arm_{name}"])
        pit = c1.landmarks.get(f"armpit_{name}")
        if len(arm) < 50 or pit is None:
            missing[f"finger_tip_{name}"] = "no arm part"
        else:
            d = np.linalg.norm(B.p[arm] - pit.position, axis=1)
            i = int(np.argmax(d))
            crotch = c1.landmarks.get("crotch")
            # the trunk's span, not the stature: a cut scan's stature is a guess
            span = None if crotch is None else pit.position[1] - crotch.position[1]
            if span is not None and span > 0 and d[i] > FINGER_REACH * span:
                # no arm reaches that far: the part ran on into a leg (a
                # hand on a thigh the scan saw only in part); better no
                # tip (and no elbow and wrist) than one at the foot
                missing[f"finger_tip_{name}"] = (
                    f"the arm part reaches {d[i] / span:.1f} times the armpit's height above "
                    f"the crotch from the armpit, beyond any arm ({FINGER_REACH}): it ran on "
                    "into the body")
            else:
                lm[f"finger_tip_{name}"] = Landmark(B.p[arm[i]].copy(), "I",
                                                    CONFIDENCE["part_extreme"])
        leg = np.flatnonzero((parts == PARTS[f"leg_{name}"])
                             & (B.p[:, 1] < B.y0 + FOOT_HEIGHT * B.H))
        if len(leg) < 10:
            missing[f"toe_tip_{name}"] = "no foot points"
        else:
            lm[f"toe_tip_{name}"] = Landmark(B.p[leg[np.argmax(B.p[leg, 2])]].copy(), "I",
                                             CONFIDENCE["part_extreme"])
    return lm, missing


def _apex(B: BodySlabs, z0: float, xlo: float, xhi: float, ylo: float, yhi: float,
          side: float, vault: float | None = APEX_VAULT_BAND, chord: bool = False):
    """Apex of a gap in the coronal section ``|z - z0| < s``, over the gap's
    x range: the highest point of its ceiling (a downward-facing surface
    point) or, where the gap closes into a crease (surfaces closer than the
    link distance), the highest pair of facing walls (normals along +-X
    pointing at each other, a few spacings apart), or the hollow's walls'
    top; with ``vault`` (a band's half-depth in spacings, or None), where
    no ceiling was seen, also the top of the gap followed up its walls
    (:func:`_vault_top`); with ``chord`` (the crotch), where that vault is
    the apex, the mid-sagittal section's chord across it instead, where
    seen (:func:`_sagittal_chord`). `side` is +1 when the outer wall (arm,
    left leg) lies at larger x. None when the section holds neither."""
    p, n = B.p, B.n
    sel = np.flatnonzero((np.abs(p[:, 2] - z0) < B.s) & (p[:, 0] >= min(xlo, xhi))
                         & (p[:, 0] <= max(xlo, xhi)) & (p[:, 1] >= ylo) & (p[:, 1] <= yhi))
    cands = []
    ceiling = False
    if len(sel) >= 3:
        q, nq = p[sel], n[sel]
        down = q[nq[:, 1] < -APEX_CEILING_NORMAL]
        if len(down) >= 2:
            top = np.sort(down[:, 1])[-2]          # one stray point is not the apex
            near = down[down[:, 1] >= top - B.s]
            cands.append((float(top), float(near[:, 0].mean())))
            ceiling = True
        inner = q[side * nq[:, 0] > 0.5]           # wall facing outwards (torso, right leg)
        outer = q[side * nq[:, 0] < -0.5]          # wall facing back at it (arm, left leg)
        if len(inner) and len(outer):
            d, j = cKDTree(outer[:, :2]).query(inner[:, :2],
                                               distance_upper_bound=APEX_CREASE_SPACINGS * B.s)
            ok = np.isfinite(d)
            if ok.any():
                a, b = inner[ok], outer[j[ok]]
                facing = side * (b[:, 0] - a[:, 0]) > 0
                if facing.sum() >= 2:
                    a, b = a[facing], b[facing]
                    ys = 0.5 * (a[:, 1] + b[:, 1])
                    order = np.argsort(ys)
                    top = ys[order[-2]]
                    i = order[-2]
                    cands.append((float(top), float(0.5 * (a[i, 0] + b[i, 0]))))
    # The hollow's walls where a scan saw neither its ceiling nor a crease
    # (the vault above a narrow wedge is in the sensors' shadow, and the
    # slabs join where the wedge is narrower than their link, well below
    # it): the highest point of either wall over the gap, facing sideways or
    # down (above the vault the column is the body's inside; a band of
    # APEX_WALL_BAND spacings, as a sparse scan crosses a thin plane rarely),
    # along the walls from the gap's bottom (a stray point inside the body
    # is not on them).
    band = np.flatnonzero((np.abs(p[:, 2] - z0) < APEX_WALL_BAND * B.s)
                          & (p[:, 0] >= min(xlo, xhi)) & (p[:, 0] <= max(xlo, xhi))
                          & (p[:, 1] >= ylo) & (p[:, 1] <= yhi)
                          & (n[:, 1] < APEX_CEILING_NORMAL))
    if len(band) >= 2:
        lab = cluster_labels(p[band], APEX_WALL_LINK * B.s)
        low = np.unique(lab[p[band, 1] <= ylo + APEX_WALL_LINK * B.s])
        band = band[np.isin(lab, low)]
    if len(band) >= 2:
        top = float(np.sort(p[band, 1])[-2])          # one stray point is not the wall
        near = band[p[band, 1] >= top - B.s]
        cands.append((top, float(p[near, 0].mean())))
    w = None
    if vault is not None and not ceiling:
        # The vault unseen: the wall tops alone sit below it by the vault's
        # height, about half the gap's width there.
        w = _vault_top(p, n, z0, xlo, xhi, ylo, yhi, side, B.s, vault)
        if w is not None:
            cands.append(w)
    if not cands:
        return None
    y, x = max(cands)
    if chord and w is not None and (y, x) == w:
        # a half circle is the vault's guess; the perineum seen in front of
        # and behind the plane says how high it is
        c = _sagittal_chord(p, n, z0, x, ylo, yhi, B.s, APEX_CHORD_GAP * B.H)
        if c is not None:
            y = c
    return np.array([x, y, z0])


def _sagittal_chord(p: np.ndarray, n: np.ndarray, z0: float, x: float, ylo: float,
                    yhi: float, s: float, gap: float) -> float | None:
    """Height at ``z = z0`` of the chord across a hole in the sagittal
    section within ``s`` of ``x`` (points ``p`` and normals ``n``, (N, 3),
    between heights ``ylo`` and ``yhi``): between the seen surface nearest
    the plane on either side (per side the medians of the 3 points nearest
    it; side walls, ``|n_x| > 0.5``, left out), for a hole less than
    ``gap`` wide; None otherwise, or with fewer than 3 points on a side."""
    sel = ((np.abs(p[:, 0] - x) < s) & (p[:, 1] >= ylo) & (p[:, 1] <= yhi)
           & (np.abs(p[:, 2] - z0) <= gap) & (np.abs(n[:, 0]) <= 0.5))
    q = p[sel]
    ends = []
    for m in (q[:, 2] >= z0, q[:, 2] < z0):
        e = q[m]
        if len(e) < 3:
            return None
        e = e[np.argsort(np.abs(e[:, 2] - z0), kind="stable")[:3]]
        ends.append((float(np.median(e[:, 2])), float(np.median(e[:, 1]))))
    (zf, yf), (zb, yb) = ends
    if not zf - zb < gap or zf <= zb:
        return None
    return yb + (yf - yb) * (z0 - zb) / (zf - zb)


def _climb(valid: np.ndarray, edge: np.ndarray | None = None, step: float = np.inf) -> list:
    """Bins climbed from the first valid one, up to APEX_VAULT_MISS invalid
    bins in a row skipped (a thin band of a sparse scan); with ``edge``, a
    bin whose edge lies more than ``step`` from the last one climbed is not
    on the same wall."""
    first = np.flatnonzero(valid)
    rows, miss = [], 0
    for k in range(int(first[0]) if len(first) else len(valid), len(valid)):
        if valid[k] and (edge is None or not rows or abs(edge[k] - edge[rows[-1]]) <= step):
            rows.append(k)
            miss = 0
        else:
            miss += 1
            if miss > APEX_VAULT_MISS:
                break
    return rows


def _vault_top(p: np.ndarray, n: np.ndarray, z0: float, xlo: float, xhi: float, ylo: float,
               yhi: float, side: float, s: float, band: float = APEX_VAULT_BAND):
    """The top of a gap whose vault a scan did not see.

    The gap's two walls are the points within ``band`` spacings of the
    coronal plane (APEX_VAULT_BAND under an arm, whose hollow falls to its
    front and back folds; APEX_WALL_BAND at the crotch, a saddle that rises
    to the pubis and the buttocks), over its x range widened by
    APEX_VAULT_PAD spacings, facing each other (inner wall: torso or right
    leg; outer: arm or left leg). Climbing in bins of one spacing from
    APEX_VAULT_FIT spacings below the search (up to APEX_VAULT_MISS empty
    bins in a row skipped), the gap is followed while both walls are seen
    apart; each wall's inner edge is fitted by a line over the last
    APEX_VAULT_FIT bins, and at the top bin the gap is ``w`` wide. Its apex
    is the vault's highest downward-facing point where the band holds some
    (up to 2 APEX_VAULT_REACH spacings above), else, closing it in a half
    circle, ``w / 2`` above (for a gap 0 to 2 APEX_VAULT_REACH spacings
    wide there). The gap also reaches each wall's own top, climbed from the
    bottom with its edge moving at most APEX_VAULT_STEP spacings a bin
    (where one wall is in the sensors' shadow, the other's top is all there
    is).

    Returns
    -------
    (y, x) or None
        The highest of these; None when neither wall is seen.
    """
    pad = APEX_VAULT_PAD * s
    y0 = ylo - APEX_VAULT_FIT * s
    sel = np.flatnonzero((np.abs(p[:, 2] - z0) < band * s)
                         & (p[:, 0] >= min(xlo, xhi) - pad) & (p[:, 0] <= max(xlo, xhi) + pad)
                         & (p[:, 1] >= y0) & (p[:, 1] <= yhi))
    q, nq = p[sel], n[sel]
    nb = max(int(np.ceil((yhi - y0) / s)), 1)
    b = np.clip(((q[:, 1] - y0) / s).astype(np.int64), 0, nb - 1)
    u = side * q[:, 0]                      # across the gap, outwards
    inner = np.full(nb, -np.inf)            # the inner wall's edge facing the gap
    outer = np.full(nb, np.inf)             # the outer wall's
    mi, mo = side * nq[:, 0] > 0.5, side * nq[:, 0] < -0.5
    np.maximum.at(inner, b[mi], u[mi])
    np.minimum.at(outer, b[mo], u[mo])
    # each wall's top, climbed from the bottom: the gap reaches that high
    # (one wall may be in the sensors' shadow)
    cands = []
    for e in (inner, outer):
        r = _climb(np.isfinite(e), e, APEX_VAULT_STEP * s)
        if len(r) >= 4:
            cands.append((y0 + (r[-1] + 0.5) * s, float(side * e[r[-1]])))
    rows = _climb(np.isfinite(inner) & np.isfinite(outer) & (outer > inner))
    if len(rows) >= 4:
        k = np.array(rows[-int(APEX_VAULT_FIT):])
        yk = y0 + (k + 0.5) * s
        top = float(yk[-1])
        ei, eo = (np.polyval(np.polyfit(yk, e[k], 1), top) for e in (inner, outer))
        w = float(eo - ei)
        if 0.0 < w <= 2.0 * APEX_VAULT_REACH * s:
            # the vault's own points, where the band saw some: facing down
            # (not a wall), over the gap, above the top bin
            m = ((nq[:, 1] < -APEX_CEILING_NORMAL) & (np.abs(nq[:, 0]) <= 0.5)
                 & (q[:, 1] > top - s) & (q[:, 1] <= top + 2.0 * APEX_VAULT_REACH * s)
                 & (u > ei - s) & (u < eo + s))
            y = float(q[m, 1].max()) if m.any() else top + 0.5 * w
            cands.append((y, float(side * 0.5 * (ei + eo))))
    if not cands:
        return None
    y, x = max(cands)
    return float(y), float(x)


def _apex_landmark(B: BodySlabs, raw: Landmark, gap: Gap, z0: float, side: float,
                   vault: float | None, chord: bool = False) -> Landmark:
    a = _apex(B, z0, gap.x0, gap.x1, gap.y - APEX_BELOW * B.H, gap.y + APEX_ABOVE * B.H, side,
              vault, chord)
    conf = raw.confidence
    if a is None:       # apex unseen (a scan's shadow): the ray pair on that plane
        a = np.array([raw.position[0], raw.position[1], z0])
        conf = min(conf, CONFIDENCE["weak"])
    return Landmark(a, "I", conf)


def gap_apexes(B: BodySlabs, c1: ClassOne, shoulder_depth: dict, hips: dict) -> dict:
    """The contract's armpits and crotch: the apex of each gap in the
    coronal plane through the shoulder (hip) joints, searched just around
    the paper's section and ray pair (see the module docstring).

    Parameters
    ----------
    B : BodySlabs
    c1 : ClassOne
    shoulder_depth : dict of side -> float
        Depth (z) of each shoulder joint (its sagittal section).
    hips : dict of side -> (3,) array
        The hip joints.

    Returns
    -------
    dict of str -> Landmark
        ``armpit_*`` and ``crotch`` where their gap and plane are known.
    """
    out = {}
    for name, s in SIDES:
        key = f"armpit_{name}"
        z0 = shoulder_depth.get(name)
        if key not in c1.landmarks or z0 is None or key not in c1.gaps:
            continue
        out[key] = _apex_landmark(B, c1.landmarks[key], c1.gaps[key], z0, s, APEX_VAULT_BAND)
    if "crotch" in c1.landmarks and "crotch" in c1.gaps and all(n in hips for n, _ in SIDES):
        z0 = 0.5 * (hips["left"][2] + hips["right"][2])
        # thighs in contact: the crotch is where the grooves between them
        # meet the pelvis, no vault
        gap = c1.gaps["crotch"]
        out["crotch"] = _apex_landmark(B, c1.landmarks["crotch"], gap, z0, 1.0,
                                       None if gap.contact else APEX_WALL_BAND, chord=True)
    return out
