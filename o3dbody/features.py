"""Feature-point stage: the paper's section 2.1-2.2, point-cloud first.

Hierarchy as in the paper:

- class I on the whole body: calvaria; armpits and crotch (horizontal cuts
  until the section splits, then the noise-robust ray-pair scan parallel to
  Z over the gap); shoulders (sagittal cut through each armpit, highest
  point); neck (horizontal cuts upwards from the shoulders until the
  perimeter stops changing); finger and toe tips (extreme points of their
  parts);
- the six parts (head, torso, two arms, two legs) from planes through the
  armpits (normal X), the neck and the crotch (normal Y); below the armpits
  the arms are told from the torso by following the horizontal sections'
  loops down (see :func:`_segment`);
- class II inside each part on sections perpendicular to the initial
  skeleton: chest, waist, elbows, wrists, thighs, knees, ankles;
- class III inside the class II sub-regions: under-breast, pelvis,
  mid-upper-arms, mid-thighs, calves, forearms.

Horizontal sections as a graph
------------------------------
All horizontal work shares one set of slabs: levels ``y_k = y0 + k * s``
(``s`` the working spacing), each ``2 s`` thick, so consecutive slabs share
half their points. The loops of a slab are its connected components (link
distance ``GAP_FACTOR * s``, as :func:`o3dbody.slicing.split_loops`); two
loops of consecutive levels are *the same branch* when they share points.
That is the body's Reeb graph under the height function: an arm loop
separating from the torso loop (armpit), two leg loops merging (crotch), a
hand loop touching a thigh loop, all read off shared points, with no
distance threshold between levels. Scans add holes: a torso ring opened
under the arms is several arcs spanning the centre line (all torso), a leg
branch broken by a shadow is continued by box overlap (:meth:`_Body.follow`),
inner thighs touching below the crotch are recognised when the joined loop
splits again higher up.

Gap points (the contract's definition)
--------------------------------------
The paper's section and ray pair give the level and the x range of the gap
under each arm and between the legs. The reported armpit and crotch are the
apex of that gap in the coronal plane through the shoulder (hip) joints, as
CONTRACT.md defines them: the highest downward-facing surface point over the
gap, or the top of a closed crease where arm and torso touch
(:func:`_apex`); where a scan never saw the apex, the ray-pair point moved
onto that plane. The paper's ray-pair points stay in ``centres``
(``armpit_*_raypair``, ``crotch_raypair``).

Joints
------
Joint positions (``centres``, used by :mod:`o3dbody.skeleton`) are read off
sections: the elbow at the bend of the arm's centreline (two straight
segments fitted to slab centres), the wrist at the distal end of the
forearm's thinnest plateau (convex-hull girth of slabs perpendicular to the
forearm), the ankle where the shin section starts to run forward into the
foot, on the shin's axis; the rest, and every proportion used, in
:data:`RULES` (values measured on the MakeHuman bodies by
``scripts/calibrate.py`` are marked so; they are proportions of the body's
own sections, not per-body fits).

Everything here is in the internal frame: X = subject's left, Y = up, Z =
front, metres, and every tolerance derives from the working ``spacing``.
A point that cannot be found is reported in ``missing`` with the reason,
never replaced by a guess.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from .errors import FeatureError
from .result import Landmark
from .slicing import GAP_FACTOR, _components, split_loops

__all__ = ["PARTS", "RULES", "FeatureResult", "find_features"]

#: Part labels of :attr:`FeatureResult.parts`.
PARTS = {"unassigned": -1, "head": 0, "torso": 1, "arm_left": 2, "arm_right": 3,
         "leg_left": 4, "leg_right": 5}

SIDES = (("left", 1.0), ("right", -1.0))
_PENDING = -2

#: Smallest loop that counts as a limb in a horizontal slab, in points.
MIN_BLOB = 12

#: The proportions and section rules behind the joints. Fractions marked
#: "MakeHuman" were measured on the bundled MakeHuman bodies (mean over the
#: bodies, see scripts/calibrate.py); they are proportions of the body's own
#: sections, not per-body fits.
RULES = {
    # Neck: horizontal cuts upwards from the shoulder points; once the
    # perimeter has fallen below NECK_DROP of the shoulder-level perimeter,
    # the first cut whose perimeter falls by less than NECK_SETTLE per unit
    # of height is the neck section (the paper's "difference of perimeter
    # smaller than a threshold").
    "neck_drop": 0.6,
    "neck_settle": 5.5,
    # Neck joint depth inside that section, back (0) to front (1): the
    # cervical spine lies behind the section's centre (MakeHuman).
    "neck_depth": 0.33,
    # Ankle: walking down the shin, the first horizontal section whose
    # front-back depth reaches ANKLE_DEPTH times the shin's smallest depth
    # (the section starts to run forward into the foot) is the ankle level.
    "ankle_depth": 1.5,
    # Elbow: the bend of the arm's centreline, moved back along the bend's
    # bisector by ELBOW_BACK of the stature (MakeHuman 0.004).
    "elbow_back": 0.004,
    # Wrist: the distal end of the forearm's plateau of near-minimal girth
    # (girth within WRIST_PLATEAU of the minimum) before the hand widens.
    "wrist_plateau": 1.06,
    # Knee: height between the hip and ankle joints (MakeHuman 0.49).
    "knee_fraction": 0.49,
    # ... and in depth at KNEE_DEPTH of that section from its back
    # (MakeHuman 0.52: the joint is in front of the section's centroid).
    "knee_depth": 0.52,
    # Hip (femoral head): above the crotch by HIP_UP of the stature; laterally
    # halfway between the centre of the thigh section just below the crotch
    # (HIP_THIGH_DROP of the stature below it) and the leg's mechanical axis
    # (ankle-knee line) at that height; in depth at HIP_DEPTH of that thigh
    # section from its back (MakeHuman: 0.053, 0.285).
    "hip_up": 0.053,
    "hip_thigh_drop": 0.03,
    "hip_depth": 0.285,
    # Shoulder (gleno-humeral): at SHOULDER_HEIGHT of the way from the
    # armpit up to the shoulder point; laterally on the upper arm's axis (the
    # line through its section centres) at that height; in depth at
    # SHOULDER_DEPTH of the sagittal section through the armpit, from its
    # back (MakeHuman: 0.57, 0.54).
    "shoulder_height": 0.57,
    "shoulder_depth": 0.54,
    # Spine joints on horizontal torso sections at the body's centre line:
    # chest (upper thoracic) at the armpit level; waist (lumbar) at
    # WAIST_LEVEL of the way from the crotch up to the armpits; depths from
    # the back (MakeHuman: 0.526; 0.22, 0.19).
    "chest_depth": 0.22,
    "waist_level": 0.526,
    "waist_depth": 0.19,
    # Pelvis: between the hip joints, raised by PELVIS_UP of the stature
    # (MakeHuman 0.006).
    "pelvis_up": 0.006,
    # Toe joint (ball of the foot): TOE_FRACTION of the way from the ankle
    # joint to the toe tip (horizontally), TOE_HEIGHT of the stature above
    # the sole (MakeHuman 0.33, 0.023).
    "toe_fraction": 0.33,
    "toe_height": 0.023,
}


@dataclass(frozen=True)
class Blob:
    """One loop (connected component) of a horizontal slab.

    Attributes
    ----------
    label : int
        Its label in the slab.
    idx : (M,) int64 array
        Indices into the cloud.
    centre : (3,) float64 array
        Mean of its points.
    xmin, xmax, zmin, zmax : float
    """

    label: int
    idx: np.ndarray
    centre: np.ndarray
    xmin: float
    xmax: float
    zmin: float
    zmax: float

    @property
    def n(self) -> int:
        return len(self.idx)


@dataclass
class _Level:
    """A horizontal slab: sorted positions [lo, hi) and its loops."""

    y: float
    lo: int
    hi: int
    lab: np.ndarray        # (hi - lo,) loop label per position, -1 = noise
    blobs: list            # Blob per label


@dataclass(frozen=True)
class FeatureResult:
    """Feature points, parts and the geometry later stages build on.

    Attributes
    ----------
    landmarks : dict of str -> Landmark
    missing : dict of str -> str
        Landmarks that could not be found, with the reason.
    parts : (K,) int8 array
        Part label per cloud point (see :data:`PARTS`).
    levels : dict of str -> float
        Heights (internal y, metres) of the horizontal key sections: armpit
        sections per side, crotch, neck, chest, waist, pelvis, under-breast,
        knees, ankles.
    centres : dict of str -> (3,) array
        Joint positions read from the sections at the feature points
        (see :data:`RULES`).
    axes : dict of str -> (3,) array
        Local axis direction of each limb segment (unit): ``upper_arm_*``,
        ``forearm_*``, ``thigh_*``, ``shin_*``.
    """

    landmarks: dict
    missing: dict
    parts: np.ndarray
    levels: dict = field(default_factory=dict)
    centres: dict = field(default_factory=dict)
    axes: dict = field(default_factory=dict)


def _ray_pairs(p2: np.ndarray, width: float, lo: float, hi: float,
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


def _loop_labels(q2: np.ndarray, gap: float, min_points: int) -> np.ndarray:
    """Connected components of planar points with link distance `gap` (as
    :func:`o3dbody.slicing.split_loops`): labels 0, 1, ... by decreasing
    size, -1 for components of fewer than `min_points` points.

    Links from ``cKDTree.query_pairs``; components by the vectorized
    union-find of :mod:`o3dbody.slicing`.
    """
    n = len(q2)
    pr = cKDTree(q2, balanced_tree=False, compact_nodes=False).query_pairs(
        gap, output_type="ndarray")
    lab = _components(n, pr[:, 0], pr[:, 1])   # each component's smallest index
    cnt = np.bincount(lab, minlength=n)
    roots = np.flatnonzero(cnt)
    cnt = cnt[roots]
    rank = np.argsort(-cnt, kind="stable")           # biggest first
    new = np.full(n, -1, np.int64)
    big = rank[cnt[rank] >= min_points]
    new[roots[big]] = np.arange(len(big))
    return new[lab]


def _hull_perimeter(q2: np.ndarray) -> float:
    """Perimeter of the convex hull of planar points (a girth that ignores
    noise and small notches)."""
    if len(q2) < 4:
        return float("nan")
    try:
        return float(ConvexHull(q2).area)
    except Exception:  # degenerate (collinear) slab
        return float("nan")


class _Body:
    """Shared state of one feature search: the cloud and its horizontal
    slabs (see the module docstring)."""

    def __init__(self, points: np.ndarray, normals: np.ndarray, spacing: float):
        self.p = points
        self.n = normals
        self.s = spacing
        self.gap = GAP_FACTOR * spacing
        self.order = np.argsort(points[:, 1], kind="stable")
        self.ysort = points[self.order, 1]
        self.y0 = float(self.ysort[0])
        self.top = float(self.ysort[-1])
        self.H = self.top - self.y0
        # Body centre line: the middle of the widest loop of the waist
        # slabs (sampling-density independent: a scan with one side seen
        # better does not pull it); the median x if those slabs are empty.
        self.xc = float(np.median(points[:, 0]))
        self.xc = self._centre_line()
        # A body leaning sideways (an up axis a few degrees off): the centre
        # line runs from the waist's centre to the calvaria.
        self.y_xc = self.h(0.61)
        top = points[points[:, 1] > self.top - 1.5 * spacing]
        lean = (float(top[:, 0].mean()) - self.xc) / max(self.top - self.y_xc, 1e-9)
        self.lean = float(np.clip(lean, -0.2, 0.2))
        self.step = spacing
        self._levels: dict[int, _Level] = {}
        self._tree = None

    def cx(self, y: float) -> float:
        """x of the body's centre line at height y."""
        return self.xc + self.lean * (y - self.y_xc)

    def _centre_line(self) -> float:
        xs = []
        for frac in (0.58, 0.6, 0.62, 0.64):
            lv = self.make_level(self.h(frac))
            if lv.blobs:
                b = max(lv.blobs, key=lambda b: b.n)
                if b.xmin <= self.xc <= b.xmax:
                    xs.append(0.5 * (b.xmin + b.xmax))
        return float(np.median(xs)) if xs else self.xc

    @property
    def tree(self) -> cKDTree:
        if self._tree is None:
            self._tree = cKDTree(self.p)
        return self._tree

    def h(self, frac: float) -> float:
        return self.y0 + frac * self.H

    def k_of(self, y: float) -> int:
        return int(round((y - self.y0) / self.step))

    def y_of(self, k: int) -> float:
        return self.y0 + k * self.step

    def make_level(self, y: float, thickness: float | None = None, mask=None) -> _Level:
        """The slab at height y with its loops (optionally only the points
        where ``mask`` is true)."""
        h = 0.5 * (2.0 * self.s if thickness is None else thickness)
        lo = int(np.searchsorted(self.ysort, y - h, side="left"))
        hi = int(np.searchsorted(self.ysort, y + h, side="right"))
        idx = self.order[lo:hi]
        lab = np.full(hi - lo, -1, np.int64)
        blobs = []
        if mask is not None:
            keep = np.flatnonzero(mask[idx])
        else:
            keep = np.arange(hi - lo)
        if len(keep) >= 4:
            q = self.p[idx[keep]]
            comp = _loop_labels(q[:, [0, 2]], self.gap, 4)
            nb = int(comp.max()) + 1
            if nb > 0:
                ok = comp >= 0
                lab[keep[ok]] = comp[ok]
                c, qq = comp[ok], q[ok]
                cnt = np.bincount(c, minlength=nb)
                mean = np.stack([np.bincount(c, qq[:, i], minlength=nb) for i in range(3)], 1)
                mean /= cnt[:, None]
                order = np.argsort(c, kind="stable")
                bounds = np.cumsum(cnt)[:-1]
                # x and z ranges per loop over the grouped points (every loop
                # has points: reduceat needs no empty groups).
                xz = qq[order][:, [0, 2]]
                starts = np.concatenate(([0], bounds))
                mn = np.minimum.reduceat(xz, starts, axis=0).tolist()
                mx = np.maximum.reduceat(xz, starts, axis=0).tolist()
                members = np.split(keep[ok][order], bounds)
                for b in range(nb):
                    blobs.append(Blob(b, idx[members[b]], mean[b], mn[b][0], mx[b][0],
                                      mn[b][1], mx[b][1]))
        return _Level(y, lo, hi, lab, blobs)

    def level(self, k: int) -> _Level:
        lv = self._levels.get(k)
        if lv is None:
            lv = self.make_level(self.y_of(k))
            self._levels[k] = lv
        return lv

    @staticmethod
    def shared(a: _Level, labels, b: _Level) -> set:
        """Labels of b's loops that share points with a's loops `labels`."""
        r0, r1 = max(a.lo, b.lo), min(a.hi, b.hi)
        if r0 >= r1 or not labels:
            return set()
        la = a.lab[r0 - a.lo:r1 - a.lo]
        lb = b.lab[r0 - b.lo:r1 - b.lo]
        want = np.fromiter(labels, np.int64, len(labels))
        lut = np.zeros(max(len(a.blobs), int(want.max()) + 1) + 1, bool)  # index label + 1
        lut[want + 1] = True
        m = lut[la + 1] & (lb >= 0)
        return set(np.unique(lb[m]).tolist())

    def follow(self, a: _Level, labels, b: _Level) -> set:
        """The branch `labels` of level a continued in level b: the loops
        sharing points with it or, across a scan's hole, the loops
        overlapping its box (x and z ranges widened by a few link
        distances)."""
        got = self.shared(a, labels, b)
        if got or not labels:
            return got
        bl = [a.blobs[i] for i in labels]
        w = 3.0 * self.gap
        x0, x1 = min(c.xmin for c in bl) - w, max(c.xmax for c in bl) + w
        z0, z1 = min(c.zmin for c in bl) - w, max(c.zmax for c in bl) + w
        return {c.label for c in b.blobs if c.n >= MIN_BLOB and c.xmax >= x0
                and c.xmin <= x1 and c.zmax >= z0 and c.zmin <= z1}

    def torso_blob(self, lv: _Level) -> Blob | None:
        """The biggest loop spanning the body's centre line."""
        tol = 2.0 * self.s
        xc = self.cx(lv.y)
        cands = [b for b in lv.blobs if b.xmin - tol <= xc <= b.xmax + tol]
        return max(cands, key=lambda b: b.n) if cands else None

    def torso_pieces(self, lv: _Level) -> list:
        """All loops spanning the centre line: the torso ring, or its front
        and back arcs where a scan left holes at the sides."""
        tol = 2.0 * self.s
        big = self.torso_blob(lv)
        if big is None:
            return []
        xc = self.cx(lv.y)
        return [b for b in lv.blobs if b.xmin - tol <= xc <= b.xmax + tol
                and (b is big or b.n >= MIN_BLOB)]


def _lateral_blob(B: _Body, lv: _Level, pieces: list, side: float) -> Blob | None:
    """The biggest loop lying beside the torso loops on one side."""
    labs = {b.label for b in pieces}
    xmax = max(b.xmax for b in pieces)
    xmin = min(b.xmin for b in pieces)
    out = [b for b in lv.blobs if b.label not in labs and b.n >= MIN_BLOB
           and (b.centre[0] > xmax if side > 0 else b.centre[0] < xmin)]
    return max(out, key=lambda b: b.n) if out else None


# --------------------------------------------------------------------------- class I


def _find_calvaria(B: _Body, lm: dict) -> None:
    top = B.p[B.p[:, 1] > B.top - 1.5 * B.s]
    lm["calvaria"] = Landmark(np.array([top[:, 0].mean(), B.top, top[:, 2].mean()]), "I", 1.0)


def _find_armpits(B: _Body, lm: dict, missing: dict, levels: dict, info: dict) -> None:
    """Horizontal cuts from the head downwards; on each side the first cut
    where an arm loop lies beside the torso loop (and stays apart for the
    next cuts) is below the armpit, the cut above it is the last joined
    section (refined by bisection). In that section the thinnest
    front/back ray pair over the gap between torso and arm is the armpit.
    """
    k_hi, k_lo = B.k_of(B.h(0.93)), B.k_of(B.h(0.50))
    found: dict[str, tuple] = {}
    for k in range(k_hi, k_lo, -1):
        lv = B.level(k)
        torso = B.torso_pieces(lv)
        if not torso:
            continue
        for name, s in SIDES:
            if name in found:
                continue
            arm = _lateral_blob(B, lv, torso, s)
            if arm is None:
                continue
            # It must stay apart from the torso for the next few cuts down.
            labels, ok = {arm.label}, True
            prev = lv
            for j in range(1, 4):
                nxt = B.level(k - j)
                labels = B.shared(prev, labels, nxt)
                t2 = {b.label for b in B.torso_pieces(nxt)}
                if not labels or labels & t2:
                    ok = False
                    break
                prev = nxt
            if ok:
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
        # Follow the arm and torso branches up to the first cut holding both.
        # (A scan's torso ring may open at the sides under the arm: an arm
        # loop reaching the centre line has joined the torso too.)
        sep, A, T, ksep = B.level(k), {arm.label}, {b.label for b in torso}, k
        joined_lv = None
        for j in range(1, 12):
            cur = B.level(k + j)
            A2, T2 = B.shared(sep, A, cur), B.shared(sep, T, cur)
            if not A2 or not T2:
                break
            if A2 & T2 or any(cur.blobs[i].xmin <= B.cx(cur.y) <= cur.blobs[i].xmax
                              for i in A2):
                joined_lv = cur
                break
            sep, A, T, ksep = cur, A2, T2, k + j
        if joined_lv is None:
            missing[key] = "the arm loop never joins the torso loop above the armpit"
            continue
        arm_sep = max((sep.blobs[i] for i in A), key=lambda b: b.n)
        torso_sep = [sep.blobs[i] for i in T]
        # Bisect between the separated cut and the joined one above.
        lo, hi = sep.y, joined_lv.y
        for _ in range(3):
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
        m = 3.0 * B.s
        if s * (inner - edge) < 0:      # apart in depth only: around the midpoint
            edge = inner = 0.5 * (edge + inner)
        # Over the gap (torso edge to the arm's inner edge); columns where a
        # scan saw only one side are skipped (normals), then relaxed.
        nz = B.n[jb.idx][:, 2]
        for hi_x, use_n in ((inner, True), (inner, False), (inner + s * m, False)):
            xs, zb, zf = _ray_pairs(p2, B.s, edge - s * m, hi_x, nz if use_n else None)
            if len(xs):
                break
        if len(xs) == 0:
            missing[key] = "no front/back ray pairs between torso and arm"
            continue
        kk = int(np.argmin(zf - zb))
        thick = float(zf[kk] - zb[kk])
        conf = float(np.clip(1.0 - thick / (0.1 * B.H), 0.3, 1.0))
        y = joined_lv.y
        lm[key] = Landmark(np.array([xs[kk], y, 0.5 * (zf[kk] + zb[kk])]), "I", conf)
        levels[key] = y
        info[f"arm_sep_{name}"] = (ksep, arm.label)
        info[f"pit_gap_{name}"] = (edge - s * m, inner + s * m, sep.y)


def _find_crotch(B: _Body, lm: dict, missing: dict, levels: dict, info: dict) -> None:
    """The two leg loops of the lower shins, followed upwards section by
    section (a hand beside a thigh is another branch and never joins the
    leg branch unless it touches it); the first section where both legs are
    one loop is just above the crotch (refined by bisection); there the
    thinnest ray pair over the gap between the legs is the crotch."""
    start = None
    for frac in (0.25, 0.2, 0.15, 0.12, 0.3):
        k0 = B.k_of(B.h(frac))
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
    k_end = B.k_of(B.h(0.7))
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
            for kk in range(k + 1, min(k_end, k + 1 + int(0.05 * B.H / B.step))):
                cj = B.level(kk)
                J2 = B.shared(pj, J, cj)
                bl = [cj.blobs[i] for i in J2 if cj.blobs[i].n >= MIN_BLOB]
                xc = B.cx(cj.y)
                lft = [b for b in bl if b.xmin > xc - B.gap and b.centre[0] > xc]
                rgt = [b for b in bl if b.xmax < xc + B.gap and b.centre[0] < xc]
                spans = any(b.xmin < xc < b.xmax for b in bl)
                big = sum(b.n for b in bl)
                if (lft and rgt and not spans and max(b.n for b in lft) > 0.25 * big
                        and max(b.n for b in rgt) > 0.25 * big):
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
    info["leg_sep"] = (k - 1, L, R)
    lo, hi = sep.y, sep.y + B.step
    jl = B.level(k)
    for _ in range(3):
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
    m = 3.0 * B.s
    p2 = B.p[jb.idx][:, [0, 2]]
    xs, zb, zf = _ray_pairs(p2, B.s, inner_r - m, inner_l + m, B.n[jb.idx][:, 2])
    if len(xs) == 0:
        missing["crotch"] = "no front/back ray pairs at the crotch"
        return
    kk = int(np.argmin(zf - zb))
    thick = float(zf[kk] - zb[kk])
    conf = float(np.clip(1.0 - thick / (0.1 * B.H), 0.3, 1.0))
    lm["crotch"] = Landmark(np.array([xs[kk], jl.y, 0.5 * (zf[kk] + zb[kk])]), "I", conf)
    levels["crotch"] = jl.y
    info["crotch_gap"] = (inner_r - m, inner_l + m, sep.y)


def _apex(B: _Body, z0: float, xlo: float, xhi: float, ylo: float, yhi: float,
          side: float):
    """Apex of a gap in the coronal section ``|z - z0| < s``, over the gap's
    x range: the highest point of its ceiling (a downward-facing surface
    point, normal's y below -0.5) or, where the gap closes into a crease
    (surfaces closer than the link distance), the highest pair of facing
    walls (normals along +-X pointing at each other, less than 3 spacings
    apart). `side` is +1 when the outer wall (arm, left leg) lies at larger
    x. None when the section holds neither."""
    p, n = B.p, B.n
    sel = np.flatnonzero((np.abs(p[:, 2] - z0) < B.s) & (p[:, 0] >= min(xlo, xhi))
                         & (p[:, 0] <= max(xlo, xhi)) & (p[:, 1] >= ylo) & (p[:, 1] <= yhi))
    if len(sel) < 3:
        return None
    q, nq = p[sel], n[sel]
    cands = []
    down = q[nq[:, 1] < -0.5]
    if len(down) >= 2:
        top = np.sort(down[:, 1])[-2]          # one stray point is not the apex
        near = down[down[:, 1] >= top - B.s]
        cands.append((float(top), float(near[:, 0].mean())))
    inner = q[side * nq[:, 0] > 0.5]           # wall facing outwards (torso, right leg)
    outer = q[side * nq[:, 0] < -0.5]          # wall facing back at it (arm, left leg)
    if len(inner) and len(outer):
        d, j = cKDTree(outer[:, :2]).query(inner[:, :2], distance_upper_bound=3.0 * B.s)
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
    if not cands:
        return None
    y, x = max(cands)
    return np.array([x, y, z0])


def _refine_gap_points(B: _Body, lm: dict, levels: dict, centres: dict, info: dict) -> None:
    """The contract's armpit and crotch: the apex of the gap in the coronal
    plane through the shoulder (hip) joints. The paper's section and ray
    pair give the gap's level and its x range; the apex is searched just
    around them (see :func:`_apex`); the paper's ray-pair points stay in
    ``centres`` as ``armpit_*_raypair`` and ``crotch_raypair``."""
    for name, s in SIDES:
        key = f"armpit_{name}"
        z0 = centres.get(f"shoulder_depth_{name}")
        if key not in lm or z0 is None or f"pit_gap_{name}" not in info:
            continue
        x0, x1, ysep = info[f"pit_gap_{name}"]
        a = _apex(B, z0, x0, x1, ysep - 0.01 * B.H, ysep + 0.06 * B.H, s)
        raw = lm[key].position.copy()
        centres[f"{key}_raypair"] = raw
        conf = lm[key].confidence
        if a is None:       # apex unseen (a scan's shadow): the ray pair on that plane
            a = np.array([raw[0], raw[1], z0])
            conf = min(conf, 0.5)
        lm[key] = Landmark(a, "I", conf)
    if "crotch" in lm and "crotch_gap" in info and all(
            f"hip_{n}" in centres for n, _ in SIDES):
        z0 = 0.5 * (centres["hip_left"][2] + centres["hip_right"][2])
        x0, x1, ysep = info["crotch_gap"]
        a = _apex(B, z0, x0, x1, ysep - 0.01 * B.H, ysep + 0.06 * B.H, 1.0)
        raw = lm["crotch"].position.copy()
        centres["crotch_raypair"] = raw
        conf = lm["crotch"].confidence
        if a is None:
            a = np.array([raw[0], raw[1], z0])
            conf = min(conf, 0.5)
        lm["crotch"] = Landmark(a, "I", conf)


def _find_shoulders(B: _Body, lm: dict, missing: dict, centres: dict) -> None:
    """Sagittal cut (normal X) through each armpit: its highest point."""
    for name, s in SIDES:
        pit = lm.get(f"armpit_{name}")
        if pit is None:
            missing[f"shoulder_{name}"] = "needs the armpit"
            continue
        sel = ((np.abs(B.p[:, 0] - pit.position[0]) < B.s) & (B.p[:, 1] > pit.position[1])
               & (np.abs(B.p[:, 2] - pit.position[2]) < 0.1 * B.H)
               & (B.p[:, 1] < pit.position[1] + 0.15 * B.H))
        p = B.p[sel]
        if len(p) < 5:
            missing[f"shoulder_{name}"] = "sagittal section through the armpit is empty"
            continue
        top = p[np.argmax(p[:, 1])]
        near = p[p[:, 1] > top[1] - B.s]
        pos = np.array([pit.position[0], near[:, 1].max(), near[:, 2].mean()])
        lm[f"shoulder_{name}"] = Landmark(pos, "I", 0.9)
        # depth of the gleno-humeral centre: the sagittal section at its height
        y = pit.position[1] + RULES["shoulder_height"] * (pos[1] - pit.position[1])
        for w in (1.0, 2.0, 4.0):      # a scan's hole: widen the cut
            q = B.p[(np.abs(B.p[:, 0] - pit.position[0]) < w * B.s)
                    & (np.abs(B.p[:, 1] - y) < 2.0 * B.s)
                    & (np.abs(B.p[:, 2] - pit.position[2]) < 0.1 * B.H)]
            if len(q) >= 2 and np.ptp(q[:, 2]) > 0.04 * B.H:
                zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
                centres[f"shoulder_depth_{name}"] = zb + RULES["shoulder_depth"] * (zf - zb)
                centres[f"shoulder_height_{name}"] = y
                break


def _find_neck(B: _Body, lm: dict, missing: dict, levels: dict, centres: dict) -> None:
    """Horizontal cuts upwards from the shoulder points; once the perimeter
    has dropped (shoulders to neck), stop at the first cut where it changes
    less than a threshold per unit height (see :data:`RULES`)."""
    sh = [lm[f"shoulder_{n}"].position[1] for n, _ in SIDES if f"shoulder_{n}" in lm]
    if not sh:
        missing["neck"] = "needs the shoulders"
        return
    k = B.k_of(float(np.mean(sh)))
    k_end = B.k_of(B.top - 0.04 * B.H)
    ys, per, blobs = [], [], []
    found = None
    p0 = None
    while k < k_end:
        lv = B.level(k)
        b = B.torso_blob(lv)
        k += 1
        if b is None:
            continue
        P = _hull_perimeter(B.p[b.idx][:, [0, 2]])
        if not np.isfinite(P):
            continue
        ys.append(lv.y)
        per.append(P)
        blobs.append(b)
        if p0 is None:
            p0 = P
        n = len(per)
        # slope at n-3 over +-2 cuts (one bumpy cut does not settle it)
        if n >= 5 and per[n - 3] < RULES["neck_drop"] * p0:
            slope = (per[n - 1] - per[n - 5]) / (ys[n - 1] - ys[n - 5])
            if -slope < RULES["neck_settle"]:
                found = n - 3
                break
    if found is None:
        missing["neck"] = "the perimeter never settles above the shoulders"
        return
    b = blobs[found]
    y = ys[found]
    q = B.p[b.idx]
    c = q.mean(axis=0)
    near = q[np.abs(q[:, 0] - c[0]) < 2.0 * B.s]
    front = near[np.argmax(near[:, 2])] if len(near) else q[np.argmax(q[:, 2])]
    lm["neck"] = Landmark(np.array([front[0], y, front[2]]), "I", 0.85)
    levels["neck"] = y
    zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
    centres["neck"] = np.array([c[0], y, zb + RULES["neck_depth"] * (zf - zb)])


# --------------------------------------------------------------------------- parts


def _segment(B: _Body, lm: dict, levels: dict, info: dict) -> np.ndarray:
    """Part labels.

    Above the armpits the paper's planes: beyond an armpit plane (normal X)
    is arm, above the neck plane head. Below, each horizontal loop inherits
    the part of the loops it shares points with in the section above,
    starting from the arm loops just below the armpits; a loop that
    inherits two parts (a hand touching a thigh) is split point by point by
    the nearer part of the section above. Below the crotch plane the torso
    part is the legs, left and right of the crotch.
    """
    p = B.p
    parts = np.full(len(p), PARTS["torso"], np.int8)
    y_neck = levels.get("neck")
    seps = {name: info[f"arm_sep_{name}"] for name, _ in SIDES if f"arm_sep_{name}" in info}
    # Above the highest armpit cut: planes.
    for name, s in SIDES:
        if f"armpit_{name}" not in lm:
            continue
        x_pit = lm[f"armpit_{name}"].position[0]
        parts[(s * (p[:, 0] - x_pit) > 0) & (p[:, 1] >= levels[f"armpit_{name}"] - B.s)] = \
            PARTS[f"arm_{name}"]
    if seps:
        k_top = max(k for k, _ in seps.values())
        y_lim = B.y_of(k_top) + 0.5 * B.step
        cur = None     # per-position part of the previous (upper) level
        prev_lv = None
        arm_ids = [PARTS["arm_left"], PARTS["arm_right"]]
        y_arm = B.y_of(k_top)
        for k in range(k_top, -1, -1):
            lv = B.level(k) if k >= 0 else None
            if lv is None or lv.hi <= lv.lo:
                break
            part_pos = np.full(lv.hi - lv.lo, _PENDING, np.int8)   # noise points too
            lab_part = {}
            if prev_lv is not None:
                r0, r1 = max(prev_lv.lo, lv.lo), min(prev_lv.hi, lv.hi)
                la = lv.lab[r0 - lv.lo:r1 - lv.lo]
                pa = cur[r0 - prev_lv.lo:r1 - prev_lv.lo]
                for b in lv.blobs:
                    got = np.unique(pa[la == b.label])
                    lab_part[b.label] = got[got != _PENDING]
            for b in lv.blobs:
                sel = lv.lab == b.label
                got = lab_part.get(b.label)
                if got is None:
                    part_pos[sel] = PARTS["torso"]
                elif len(got) == 0:
                    part_pos[sel] = _PENDING      # a new piece: decided below
                elif len(got) == 1:
                    part_pos[sel] = got[0]
                else:
                    # split by the nearest point of the level above
                    up_pos = np.flatnonzero(np.isin(cur, got))
                    up_pts = p[B.order[prev_lv.lo + up_pos]][:, [0, 2]]
                    tree = cKDTree(up_pts)
                    _, j = tree.query(p[b.idx][:, [0, 2]])
                    part_pos[sel] = cur[up_pos[j]]
            for name, _ in SIDES:
                if name in seps and seps[name][0] == k:
                    part_pos[lv.lab == seps[name][1]] = PARTS[f"arm_{name}"]
            # write the central half of the slab
            ys = B.ysort[lv.lo:lv.hi]
            core = (ys >= lv.y - 0.5 * B.step) & (ys < min(lv.y + 0.5 * B.step, y_lim))
            parts[B.order[lv.lo:lv.hi][core]] = part_pos[core]
            cur, prev_lv = part_pos, lv
            # Below the hands nothing is left to follow.
            if np.isin(part_pos, arm_ids).any():
                y_arm = lv.y
            elif lv.y < y_arm - 0.05 * B.H:
                break
        # Pieces that appear from nowhere going down (a finger the scan cut
        # off, the lower rim of a hole) take the part of the nearest point.
        pend = np.flatnonzero(parts == _PENDING)
        if len(pend):
            done = np.flatnonzero(parts != _PENDING)
            d, j = cKDTree(p[done]).query(p[pend], distance_upper_bound=0.05 * B.H)
            ok = np.isfinite(d)
            parts[pend[ok]] = parts[done[j[ok]]]
            parts[pend[~ok]] = PARTS["torso"]
    y_crotch = levels.get("crotch")
    if y_crotch is not None:
        cx = lm["crotch"].position[0]
        legs = (p[:, 1] < y_crotch) & (parts == PARTS["torso"])
        parts[legs & (p[:, 0] >= cx)] = PARTS["leg_left"]
        parts[legs & (p[:, 0] < cx)] = PARTS["leg_right"]
    if y_neck is not None:
        parts[(p[:, 1] > y_neck) & (parts == PARTS["torso"])] = PARTS["head"]
    return parts


def _tips(B: _Body, lm: dict, missing: dict, parts: np.ndarray) -> None:
    """Finger tips: the arm point furthest from the armpit; toe tips: the
    most forward point of each foot."""
    for name, s in SIDES:
        arm = np.flatnonzero(parts == PARTS[f"arm_{name}"])
        pit = lm.get(f"armpit_{name}")
        if len(arm) < 50 or pit is None:
            missing[f"finger_tip_{name}"] = "no arm part"
        else:
            d = np.linalg.norm(B.p[arm] - pit.position, axis=1)
            lm[f"finger_tip_{name}"] = Landmark(B.p[arm[np.argmax(d)]].copy(), "I", 0.9)
        leg = np.flatnonzero((parts == PARTS[f"leg_{name}"])
                             & (B.p[:, 1] < B.y0 + 0.06 * B.H))
        if len(leg) < 10:
            missing[f"toe_tip_{name}"] = "no foot points"
        else:
            lm[f"toe_tip_{name}"] = Landmark(B.p[leg[np.argmax(B.p[leg, 2])]].copy(), "I", 0.9)


# --------------------------------------------------------------------------- class II / III


def _line_fit(c: np.ndarray):
    """Least-squares line through points: (point, unit direction, SSE)."""
    m = c.mean(axis=0)
    u, sv, vt = np.linalg.svd(c - m, full_matrices=False)
    d = vt[0]
    sse = float((sv[1:] ** 2).sum())
    return m, d, sse


def _closest_between(p1, d1, p2, d2) -> np.ndarray:
    """Midpoint of the shortest segment between two lines."""
    w = p1 - p2
    a, b, c = d1 @ d1, d1 @ d2, d2 @ d2
    d, e = d1 @ w, d2 @ w
    den = a * c - b * b
    if abs(den) < 1e-12:
        return 0.5 * (p1 + p2)
    t1 = (b * e - c * d) / den
    t2 = (a * e - b * d) / den
    return 0.5 * ((p1 + t1 * d1) + (p2 + t2 * d2))


def _centreline(pts: np.ndarray, origin: np.ndarray, d: np.ndarray, t0: float, t1: float,
                width: float, min_pts: int = 8):
    """Centroids of the slabs perpendicular to d along [t0, t1] (metres
    from origin). Returns (T,) t and (T, 3) centroids of non-empty slabs."""
    t = (pts - origin) @ d
    sel = (t >= t0) & (t < t1)
    if not sel.any():
        return np.zeros(0), np.zeros((0, 3))
    b = np.floor((t[sel] - t0) / width).astype(np.int64)
    nb = int(b.max()) + 1
    cnt = np.bincount(b, minlength=nb)
    sums = np.stack([np.bincount(b, pts[sel, i], minlength=nb) for i in range(3)], axis=1)
    ok = cnt >= min_pts
    tc = t0 + (np.arange(nb) + 0.5) * width
    cen = sums / np.maximum(cnt, 1)[:, None]
    # Across the slab, the middle of the extent rather than the mean: a
    # scan samples the side facing its sensors more densely.
    u, v = _perp_basis(d)
    q = pts[sel] - origin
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


def _perp_basis(d: np.ndarray):
    a = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(d, a)
    u /= np.linalg.norm(u)
    return u, np.cross(d, u)


def _girths(pts: np.ndarray, origin: np.ndarray, d: np.ndarray, ts: np.ndarray,
            thick: float, radius: float):
    """Convex-hull girth and centroid of the slabs perpendicular to d at ts
    (points within `radius` of the axis line)."""
    u, v = _perp_basis(d)
    rel = pts - origin
    t = rel @ d
    q2 = np.stack([rel @ u, rel @ v], axis=1)
    g = np.full(len(ts), np.nan)
    cen = np.full((len(ts), 3), np.nan)
    order = np.argsort(t)
    ts_sorted = t[order]
    for i, tt in enumerate(ts):
        lo = np.searchsorted(ts_sorted, tt - 0.5 * thick)
        hi = np.searchsorted(ts_sorted, tt + 0.5 * thick)
        sel = order[lo:hi]
        if len(sel) < 8:
            continue
        q = q2[sel]
        axis_pt = np.array([0.0, 0.0])
        # points near the axis only (the other limb segment or the body stay out)
        mid = np.median(q, axis=0)
        keep = np.linalg.norm(q - mid, axis=1) < radius
        if keep.sum() < 8:
            continue
        del axis_pt
        g[i] = _hull_perimeter(q[keep])
        cen[i] = pts[sel[keep]].mean(axis=0)
    return g, cen


def _arms(B: _Body, lm, missing, parts, centres, axes) -> None:
    """Arm joints from the arm's centreline.

    The centreline (centroids of slabs perpendicular to the armpit-to-finger
    line) is fitted with two straight segments, upper arm and forearm; the
    elbow is where they meet (the bend of the centreline). The wrist is the
    thinnest section (convex-hull girth) perpendicular to the forearm
    before the hand widens.
    """
    keys = ("elbow", "wrist", "mid_upper_arm", "forearm")
    for name, s in SIDES:
        pit, tip = lm.get(f"armpit_{name}"), lm.get(f"finger_tip_{name}")
        if pit is None or tip is None:
            for k in keys:
                missing[f"{k}_{name}"] = "needs the armpit and finger tip"
            continue
        pts = B.p[parts == PARTS[f"arm_{name}"]]
        root = pit.position
        ax = tip.position - root
        L = float(np.linalg.norm(ax))
        d0 = ax / L
        tc, cl = _centreline(pts, root, d0, 0.06 * L, 0.74 * L, 3.0 * B.s)
        if len(cl) < 10:
            for k in keys:
                missing[f"{k}_{name}"] = "too few arm sections"
            continue
        best = None
        for j in range(3, len(cl) - 3):
            m1, e1, s1 = _line_fit(cl[:j + 1])
            m2, e2, s2 = _line_fit(cl[j:])
            if best is None or s1 + s2 < best[0]:
                best = (s1 + s2, j, m1, e1, m2, e2)
        _, j, m1, e1, m2, e2 = best
        if e1 @ d0 < 0:
            e1 = -e1
        if e2 @ d0 < 0:
            e2 = -e2
        elbow = _closest_between(m1, e1, m2, e2)
        # Refine: centroids along each segment with slabs perpendicular to it.
        for _ in range(2):
            tu = (elbow - root) @ e1
            t_u, c_u = _centreline(pts, root, e1, 0.15 * tu, 0.85 * tu, 3.0 * B.s)
            tf = (tip.position - elbow) @ e2
            t_f, c_f = _centreline(pts, elbow, e2, 0.15 * tf, 0.5 * tf, 3.0 * B.s)
            if len(c_u) < 4 or len(c_f) < 4:
                break
            m1, e1n, _ = _line_fit(c_u)
            m2, e2n, _ = _line_fit(c_f)
            e1 = e1n if e1n @ e1 > 0 else -e1n
            e2 = e2n if e2n @ e2 > 0 else -e2n
            elbow = _closest_between(m1, e1, m2, e2)
        # The centreline's bend lies a little distal of the joint's axis
        # (the forearm's muscle mass starts above the joint): back along the
        # bisector by ELBOW_BACK of the stature.
        bis = e1 + e2
        elbow = elbow - RULES["elbow_back"] * B.H * bis / np.linalg.norm(bis)
        centres[f"elbow_{name}"] = elbow
        axes[f"upper_arm_{name}"] = e1
        axes[f"forearm_{name}"] = e2
        centres[f"upper_arm_line_{name}"] = m1
        sh = _shoulder_joint(B, lm, centres, name, m1, e1)
        if sh is not None:
            centres[f"shoulder_{name}"] = sh
        # Wrist: thinnest section perpendicular to the forearm.
        # Searched from 0.6 to 1.3 upper-arm lengths beyond the elbow (the
        # forearm is 0.9-1.1 of it), and never past the hand's end (a scan
        # may have lost the fingers).
        tf = float((tip.position - elbow) @ e2)
        lua = float(np.linalg.norm(elbow - centres.get(f"shoulder_{name}", root)))
        ts = np.arange(0.6 * lua, min(1.3 * lua, 0.9 * tf), B.s)
        g, cen = _girths(pts, elbow, e2, ts, 2.0 * B.s, 0.06 * B.H)
        ok = np.isfinite(g)
        if ok.sum() < 5:
            missing[f"wrist_{name}"] = "no forearm sections"
            continue
        # The forearm tapers into a plateau of near-minimal girth that ends
        # where the hand widens: the wrist is the plateau's distal end.
        # (A noisy cut inside the plateau does not end it: the hand begins
        # where the girth passes 1.15 of the minimum.)
        iw = int(np.flatnonzero(ok)[np.argmin(g[ok])])
        gmin = g[iw]
        for i in range(iw + 1, len(g)):
            if not ok[i]:
                continue
            if g[i] > 1.15 * gmin:
                break
            if g[i] <= RULES["wrist_plateau"] * gmin:
                iw = i
        wrist = elbow + ts[iw] * e2
        wrist = cen[iw] if np.all(np.isfinite(cen[iw])) else wrist
        centres[f"wrist_{name}"] = wrist
        lateral = np.array([s, 0.0, 0.0])

        def surf(c, dirn):
            near = pts[np.linalg.norm(pts - c, axis=1) < 0.06 * B.H]
            if len(near) == 0:
                return c.copy()
            return near[np.argmax((near - c) @ dirn)].copy()

        lm[f"wrist_{name}"] = Landmark(surf(wrist, lateral), "II", 0.8)
        # The finger tip, refined: the hand point furthest from the wrist
        # (the middle finger continues the hand's axis; seen from the armpit
        # the outer fingers of an abducted arm can reach further).
        hand = pts[(pts - wrist) @ e2 > 0]
        if len(hand) >= 10:
            d = np.linalg.norm(hand - wrist, axis=1)
            # a hand much shorter than the usual 0.7-0.85 of the forearm lost
            # its fingers (a scan's field of view): the tip is the data's end
            short = d.max() < 0.6 * np.linalg.norm(wrist - elbow)
            lm[f"finger_tip_{name}"] = Landmark(hand[np.argmax(d)].copy(), "I",
                                                0.3 if short else 0.9)
        lm[f"elbow_{name}"] = Landmark(surf(elbow, -e1 - e2 if np.linalg.norm(e1 - e2) > 0.1
                                            else np.array([0, 0, -1.0])), "II", 0.7)
        mid = root + 0.5 * ((elbow - root) @ e1) * e1
        lm[f"mid_upper_arm_{name}"] = Landmark(surf(mid, lateral), "III", 0.7)
        lm[f"forearm_{name}"] = Landmark(surf(0.5 * (elbow + wrist), lateral), "III", 0.6)


def _shoulder_joint(B: _Body, lm, centres, name, m1, e1):
    """Gleno-humeral centre (see :data:`RULES`): height and depth from the
    sagittal section through the armpit, x on the upper arm's axis."""
    z, y = centres.get(f"shoulder_depth_{name}"), centres.get(f"shoulder_height_{name}")
    if z is None:
        return None
    pit = centres.get(f"armpit_{name}_raypair", lm[f"armpit_{name}"].position)
    x = m1[0] + (y - m1[1]) / e1[1] * e1[0] if abs(e1[1]) > 0.3 else pit[0]
    return np.array([x, y, z])


def _leg_profile(B: _Body, region: np.ndarray, y_from: float, y_to: float):
    """Horizontal sections of one leg: y, centre, depth (z extent) per cut."""
    ys = np.arange(y_from, y_to, B.s)
    pts = B.p[region]
    order = np.argsort(pts[:, 1])
    py = pts[order, 1]
    out_c = np.full((len(ys), 3), np.nan)
    zmin = np.full(len(ys), np.nan)
    zmax = np.full(len(ys), np.nan)
    for i, y in enumerate(ys):
        lo, hi = np.searchsorted(py, y - B.s), np.searchsorted(py, y + B.s)
        if hi - lo < 8:
            continue
        q = pts[order[lo:hi]]
        out_c[i] = q.mean(axis=0)
        zmin[i], zmax[i] = q[:, 2].min(), q[:, 2].max()
    return ys, out_c, zmin, zmax


def _legs(B: _Body, lm, missing, parts, centres, levels, axes) -> None:
    """Leg joints on horizontal sections of each leg.

    Ankle: walking down the shin, where the section's front-back depth
    grows past ``RULES['ankle_depth']`` times the shin's smallest depth (the
    foot begins); the joint is on the shin's axis (line through the shin
    section centres) at that height. Knee: the section at
    ``RULES['knee_fraction']`` of the way from the hip joint down to the
    ankle joint; its centre. Thigh: the section just below the crotch.
    """
    crotch = lm.get("crotch")
    keys = ("thigh", "knee", "ankle", "mid_thigh", "calf")
    for name, s in SIDES:
        if crotch is None:
            for k in keys:
                missing[f"{k}_{name}"] = "needs the crotch"
            continue
        region = parts == PARTS[f"leg_{name}"]
        if region.sum() < 100:
            for k in keys:
                missing[f"{k}_{name}"] = "no leg part"
            continue
        yc = crotch.position[1]
        ys, cen, zmin, zmax = _leg_profile(B, region, B.h(0.01), yc - 2 * B.s)
        ok = np.isfinite(zmin)
        depth = zmax - zmin
        # 3-cut running median: one cut grazing a hole does not make a shin
        dpad = np.concatenate([[depth[0]], depth, [depth[-1]]])
        with warnings.catch_warnings():      # all-empty windows stay nan
            warnings.simplefilter("ignore", RuntimeWarning)
            depth = np.nanmedian(np.stack([dpad[:-2], dpad[1:-1], dpad[2:]]), axis=0)
        # Thigh point and section just below the crotch.
        it = np.flatnonzero(ok & (ys < yc - 0.02 * B.H))
        if len(it) == 0:
            for k in keys:
                missing[f"{k}_{name}"] = "no thigh sections"
            continue
        i0 = it[-1]
        centres[f"thigh_{name}"] = cen[i0]
        lm[f"thigh_{name}"] = Landmark(np.array([cen[i0, 0], ys[i0], zmax[i0]]), "II", 0.8)
        # Shin: the thinnest (front-back) sections of the lower leg.
        shin = ok & (ys > B.h(0.05)) & (ys < B.h(0.16))
        if shin.sum() < 5:
            missing[f"ankle_{name}"] = "no shin sections"
            continue
        ishin = np.flatnonzero(shin)
        imin = ishin[np.argmin(depth[ishin])]
        dmin = depth[imin]
        below = np.flatnonzero(ok & (ys < ys[imin]))[::-1]
        ia = None
        for i in below:
            if depth[i] >= RULES["ankle_depth"] * dmin:
                ia = i
                break
        if ia is None:
            missing[f"ankle_{name}"] = "the shin section never runs forward into a foot"
            continue
        # interpolate the crossing height between ia and the cut above
        i1 = ia + 1
        target = RULES["ankle_depth"] * dmin
        if i1 < len(ys) and ok[i1] and depth[ia] != depth[i1]:
            f = (target - depth[i1]) / (depth[ia] - depth[i1])
            ya = ys[i1] + f * (ys[ia] - ys[i1])
        else:
            ya = ys[ia]
        sax = ok & (ys >= ys[imin] - 0.02 * B.H) & (ys <= ys[imin] + 0.05 * B.H)
        if sax.sum() >= 3:
            m, dline, _ = _line_fit(cen[sax])
        else:
            m, dline = cen[imin], np.array([0.0, 1.0, 0.0])
        if dline[1] < 0:
            dline = -dline
        ankle = m + (ya - m[1]) / dline[1] * dline
        centres[f"ankle_{name}"] = ankle
        axes[f"shin_{name}"] = dline
        levels[f"ankle_{name}"] = float(ya)
        pa = B.p[region & (np.abs(B.p[:, 1] - ya) < B.s)]
        if len(pa):
            lm[f"ankle_{name}"] = Landmark(pa[np.argmax(s * pa[:, 0])].copy(), "II", 0.7)
        tip = lm.get(f"toe_tip_{name}")
        if tip is not None:
            toe = ankle + RULES["toe_fraction"] * (tip.position - ankle)
            toe[1] = B.y0 + RULES["toe_height"] * B.H
            centres[f"toe_{name}"] = toe
        # Knee at a fraction between the hip and the ankle.
        hip = centres.get(f"hip_{name}")
        if hip is None:
            missing[f"knee_{name}"] = "needs the hip"
            continue
        yk = hip[1] + RULES["knee_fraction"] * (ya - hip[1])
        ik = int(np.argmin(np.abs(ys - yk)))
        if not ok[ik]:
            missing[f"knee_{name}"] = "empty section at the knee"
            continue
        # average the cuts around yk (smooths the centre)
        win = ok & (np.abs(ys - yk) <= 1.5 * B.s)
        kc = cen[win].mean(axis=0)
        qk = B.p[region & (np.abs(B.p[:, 1] - yk) < B.s)]
        kz = (qk[:, 2].min() + RULES["knee_depth"] * np.ptp(qk[:, 2])) if len(qk) >= 4 else kc[2]
        centres[f"knee_{name}"] = np.array([kc[0], yk, kz])
        levels[f"knee_{name}"] = float(yk)
        lm[f"knee_{name}"] = Landmark(np.array([kc[0], yk, zmax[ik]]), "II", 0.7)
        # Hip laterally: halfway between the thigh section's centre and the
        # leg's mechanical axis (ankle-to-knee line) carried up to the hip's
        # height (an abducted leg moves the thigh section out, not the hip).
        kn = centres[f"knee_{name}"]
        if kn[1] - ankle[1] > 0.05 * B.H:
            x_mech = kn[0] + (kn[0] - ankle[0]) * (hip[1] - kn[1]) / (kn[1] - ankle[1])
            hip = hip.copy()
            hip[0] = 0.5 * (hip[0] + x_mech)
            centres[f"hip_{name}"] = hip
        thigh_ax = hip - centres[f"knee_{name}"]
        axes[f"thigh_{name}"] = thigh_ax / np.linalg.norm(thigh_ax)
        im = int(np.argmin(np.abs(ys - 0.5 * (yc + yk))))
        if ok[im]:
            lm[f"mid_thigh_{name}"] = Landmark(np.array([cen[im, 0], ys[im], zmax[im]]),
                                               "III", 0.6)
        calf = np.flatnonzero(ok & (ys > ya + 2 * B.s) & (ys < yk - 2 * B.s))
        if len(calf):
            ic = calf[np.argmax(depth[calf])]
            lm[f"calf_{name}"] = Landmark(np.array([cen[ic, 0], ys[ic], zmin[ic]]), "III", 0.6)


def _hips(B: _Body, lm, missing, parts, centres, levels) -> None:
    """Hip joints (femoral heads) from the thigh section below the crotch
    (see :data:`RULES`)."""
    crotch = lm.get("crotch")
    if crotch is None:
        return
    yc = crotch.position[1]
    for name, s in SIDES:
        region = parts == PARTS[f"leg_{name}"]
        q = B.p[region & (np.abs(B.p[:, 1] - (yc - RULES["hip_thigh_drop"] * B.H)) < B.s)]
        if len(q) < 8:
            missing[f"hip_{name}"] = "no thigh section below the crotch"
            continue
        comps = split_loops(q[:, [0, 2]], B.gap, min_points=4)
        q = q[comps[0]] if comps else q
        c = q.mean(axis=0)
        zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
        centres[f"hip_{name}"] = np.array([c[0], yc + RULES["hip_up"] * B.H,
                                           zb + RULES["hip_depth"] * (zf - zb)])


def _spine(B: _Body, lm, missing, parts, centres, levels) -> None:
    """Chest, waist and pelvis joints (see :data:`RULES`)."""
    pits = [levels[f"armpit_{n}"] for n, _ in SIDES if f"armpit_{n}" in levels]
    if not pits or "crotch" not in levels:
        return
    y_pit, y_cr = float(np.mean(pits)), levels["crotch"]
    body = (parts != PARTS["arm_left"]) & (parts != PARTS["arm_right"])
    for key, y, f in (("chest", y_pit, RULES["chest_depth"]),
                      ("waist", y_cr + RULES["waist_level"] * (y_pit - y_cr),
                       RULES["waist_depth"])):
        q = B.p[body & (np.abs(B.p[:, 1] - y) < B.s)
                & (np.abs(B.p[:, 0] - B.cx(y)) < 0.012 * B.H)]
        if len(q) < 4:
            continue
        zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
        centres[f"{key}_joint"] = np.array([float(np.median(q[:, 0])), y, zb + f * (zf - zb)])
    if "hip_left" in centres and "hip_right" in centres:
        m = 0.5 * (centres["hip_left"] + centres["hip_right"])
        centres["pelvis_joint"] = m + np.array([0.0, RULES["pelvis_up"] * B.H, 0.0])


def _torso(B: _Body, lm, missing, parts, centres, levels) -> None:
    """Chest, waist, pelvis, under-breast on horizontal torso sections."""
    if "crotch" not in levels or not any(f"armpit_{n}" in levels for n, _ in SIDES):
        for k in ("chest", "waist", "pelvis", "under_breast"):
            missing[k] = "needs the armpits and the crotch"
        return
    torso = parts == PARTS["torso"]
    y_pit = min(levels[f"armpit_{n}"] for n, _ in SIDES if f"armpit_{n}" in levels)
    y_cr = levels["crotch"]
    ys = np.arange(y_cr + 2 * B.s, y_pit, B.s)
    prof = []
    for y in ys:
        # the torso part's points of the cut (arms are already other parts)
        lo = int(np.searchsorted(B.ysort, y - B.s))
        hi = int(np.searchsorted(B.ysort, y + B.s, side="right"))
        idx = B.order[lo:hi]
        idx = idx[torso[idx]]
        if len(idx) < 8:
            prof.append(None)
            continue
        q = B.p[idx]
        nz = B.n[idx][:, 2]
        tb = None
        mid = np.abs(q[:, 0] - B.cx(y)) < 0.03 * B.H
        back = q[mid & (nz < 0)]
        frnt = q[mid & (nz > 0)]
        prof.append((q, back, frnt, tb))
    valid = [i for i, pr in enumerate(prof) if pr is not None and len(pr[1]) and len(pr[2])]
    if len(valid) < 10:
        for k in ("chest", "waist", "pelvis", "under_breast"):
            missing[k] = "too few torso sections"
        return
    yv = ys[valid]
    back_z = np.array([prof[i][1][:, 2].max() for i in valid])
    front_z = np.array([prof[i][2][:, 2].max() for i in valid])
    span = y_pit - y_cr
    up = yv > y_pit - 0.35 * span
    ic = int(np.flatnonzero(up)[np.argmax(front_z[up])])
    mid = (yv < yv[ic]) & (yv > y_cr + 0.25 * span)
    if not mid.any():
        missing["waist"] = "no torso sections between chest and crotch"
        return
    iw = int(np.flatnonzero(mid)[np.argmax(back_z[mid])])
    low = (yv < yv[iw]) & (yv > y_cr)
    ip = int(np.flatnonzero(low)[np.argmin(back_z[low])]) if low.any() else None
    ub = (yv < yv[ic]) & (yv > yv[iw])
    for key, i, cls, pick in (("chest", ic, "II", "front"), ("waist", iw, "II", "back"),
                              ("pelvis", ip, "III", "back")):
        if i is None:
            missing[key] = "no section found"
            continue
        q, back, frnt, tb = prof[valid[i]]
        pt = frnt[np.argmax(frnt[:, 2])] if pick == "front" else (
            back[np.argmax(back[:, 2])] if key == "waist" else back[np.argmin(back[:, 2])])
        lm[key] = Landmark(pt.copy(), cls, 0.7)
        levels[key] = float(yv[i])
        centres[key] = q.mean(axis=0)
    if ub.sum() >= 3:
        idx = np.flatnonzero(ub)
        slope = np.gradient(front_z[idx], yv[idx])
        iu = idx[int(np.argmax(slope))]
        lm["under_breast"] = Landmark(prof[valid[iu]][2][np.argmax(prof[valid[iu]][2][:, 2])]
                                      .copy(), "III", 0.5)
        levels["under_breast"] = float(yv[iu])
    else:
        missing["under_breast"] = "chest and waist too close"


def find_features(points: np.ndarray, normals: np.ndarray, spacing: float) -> FeatureResult:
    """Find the feature points of a standing body.

    Parameters
    ----------
    points : (K, 3) float array
        Cleaned body, internal frame (X left, Y up, Z front), metres.
    normals : (K, 3) float array
        Outward unit normals.
    spacing : float
        Working point spacing (metres).

    Returns
    -------
    FeatureResult

    Raises
    ------
    FeatureError
        When no class I key point (armpits, crotch) can be found at all.
    """
    B = _Body(np.asarray(points, float), np.asarray(normals, float), float(spacing))
    lm: dict[str, Landmark] = {}
    missing: dict[str, str] = {}
    levels: dict[str, float] = {}
    centres: dict[str, np.ndarray] = {}
    axes: dict[str, np.ndarray] = {}
    info: dict = {}
    _find_calvaria(B, lm)
    _find_armpits(B, lm, missing, levels, info)
    _find_crotch(B, lm, missing, levels, info)
    if "crotch" not in lm and not any(k.startswith("armpit") for k in lm):
        raise FeatureError("neither armpits nor crotch found: the arms touch the torso and "
                           "the legs are together, or the body is incomplete; scan in an "
                           "A-pose with feet apart")
    _find_shoulders(B, lm, missing, centres)
    _find_neck(B, lm, missing, levels, centres)
    parts = _segment(B, lm, levels, info)
    _tips(B, lm, missing, parts)
    _torso(B, lm, missing, parts, centres, levels)
    _hips(B, lm, missing, parts, centres, levels)
    _refine_gap_points(B, lm, levels, centres, info)
    _spine(B, lm, missing, parts, centres, levels)
    _arms(B, lm, missing, parts, centres, axes)
    _legs(B, lm, missing, parts, centres, levels, axes)
    return FeatureResult(landmarks=lm, missing=missing, parts=parts, levels=levels,
                         centres=centres, axes=axes)
