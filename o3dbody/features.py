"""Feature-point stage: the paper's section 2.1-2.2, point-cloud first.

Hierarchy as in the paper:

- class I on the whole body: calvaria, armpits and crotch (horizontal cuts
  until the section splits, then the noise-robust ray-pair scan parallel to
  Z), shoulders (sagittal cut through each armpit, highest point), neck
  (horizontal cuts upwards from the shoulders until the perimeter stops
  changing), finger and toe tips (extreme points of their parts);
- the six parts (head, torso, two arms, two legs) from planes through the
  armpits (normal X), the neck and the crotch (normal Y), with the arms'
  connectivity deciding what lies beyond an armpit plane;
- class II inside each part on sections perpendicular to the initial
  skeleton: chest, waist, elbows, wrists, thighs, knees, ankles;
- class III inside the class II sub-regions: under-breast, pelvis,
  mid-upper-arms, mid-thighs, calves, forearms.

Everything here is in the internal frame: X = subject's left, Y = up, Z =
front, metres, and every tolerance derives from the working ``spacing``.
A point that cannot be found is reported in ``missing`` with the reason,
never replaced by a guess.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .clean import cluster_labels
from .errors import FeatureError
from .result import Landmark
from .slicing import PointSlicer, split_loops

__all__ = ["PARTS", "FeatureResult", "find_features"]

#: Part labels of :attr:`FeatureResult.parts`.
PARTS = {"unassigned": -1, "head": 0, "torso": 1, "arm_left": 2, "arm_right": 3,
         "leg_left": 4, "leg_right": 5}

SIDES = (("left", 1.0), ("right", -1.0))


@dataclass(frozen=True)
class Blob:
    """One connected component of a slab, in the horizontal plane.

    Attributes
    ----------
    idx : (M,) int64 array
        Indices into the cloud.
    centre : (3,) float64 array
        Mean of its points.
    xmin, xmax : float
    """

    idx: np.ndarray
    centre: np.ndarray
    xmin: float
    xmax: float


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
        sections per side, crotch, neck, chest, waist, pelvis, under-breast.
    centres : dict of str -> (3,) array
        Centres of the key sections at the feature points (joint candidates).
    axes : dict of str -> (3,) array
        Local axis direction of each limb section centre (unit).
    """

    landmarks: dict
    missing: dict
    parts: np.ndarray
    levels: dict = field(default_factory=dict)
    centres: dict = field(default_factory=dict)
    axes: dict = field(default_factory=dict)


def _blobs(points: np.ndarray, idx: np.ndarray, gap: float, min_points: int = 4) -> list[Blob]:
    """Connected components of a horizontal slab, largest first."""
    if len(idx) < min_points:
        return []
    comps = split_loops(points[idx][:, [0, 2]], gap, min_points=min_points)
    out = []
    for c in comps:
        sel = idx[c]
        p = points[sel]
        out.append(Blob(sel, p.mean(axis=0), float(p[:, 0].min()), float(p[:, 0].max())))
    out.sort(key=lambda b: -len(b.idx))
    return out


def _ray_pairs(p2: np.ndarray, width: float, lo: float, hi: float):
    """The paper's ray scan: rays parallel to Z at x in [lo, hi], one per
    column of `width`; each gives its front and back sample (max and min z).

    Parameters
    ----------
    p2 : (M, 2) float array
        (x, z) of the section's points.

    Returns
    -------
    xs, zback, zfront : (C,) float arrays, for the columns hit twice
    """
    if hi < lo:
        lo, hi = hi, lo
    edges = np.arange(lo, hi + width, width)
    col = np.digitize(p2[:, 0], edges) - 1
    ok = (col >= 0) & (col < len(edges) - 1)
    xs, zb, zf = [], [], []
    for c in np.unique(col[ok]):
        z = p2[col == c, 1]
        if len(z) < 2:
            continue
        xs.append(0.5 * (edges[c] + edges[c + 1]))
        zb.append(z.min())
        zf.append(z.max())
    return np.array(xs), np.array(zb), np.array(zf)


class _Body:
    """Shared state of one feature search: the cloud, its tree and slicer."""

    def __init__(self, points: np.ndarray, normals: np.ndarray, spacing: float):
        self.p = points
        self.n = normals
        self.s = spacing
        self.slicer = PointSlicer(points, normals, spacing=spacing)
        self.horiz = self.slicer.stack([0.0, 1.0, 0.0])
        self.y0 = float(points[:, 1].min())
        self.top = float(points[:, 1].max())
        self.H = self.top - self.y0
        self.gap = 2.5 * spacing
        self.xc = float(np.median(points[:, 0]))
        self.tree = cKDTree(points)

    def slab(self, y: float, t: float | None = None) -> np.ndarray:
        return self.horiz.slab(y, t if t is not None else 2.0 * self.s)

    def blobs(self, y: float, mask: np.ndarray | None = None) -> list[Blob]:
        idx = self.slab(y)
        if mask is not None:
            idx = idx[mask[idx]]
        return _blobs(self.p, idx, self.gap)

    def h(self, frac: float) -> float:
        return self.y0 + frac * self.H


def _torso_blob(blobs: list[Blob], xc: float, H: float) -> Blob | None:
    """The biggest blob spanning the body's centre line."""
    cands = [b for b in blobs if b.xmin - 0.02 * H <= xc <= b.xmax + 0.02 * H]
    return max(cands, key=lambda b: len(b.idx)) if cands else None


def _arm_separated(blobs: list[Blob], torso: Blob | None, side: float, xc: float) -> Blob | None:
    """A blob on this side of the torso, not touching it: the arm, cut below
    the armpit."""
    if torso is None:
        return None
    out = [b for b in blobs if b is not torso and side * (b.centre[0] - xc) > 0
           and len(b.idx) >= 6
           and (b.xmin > torso.xmax if side > 0 else b.xmax < torso.xmin)]
    return max(out, key=lambda b: len(b.idx)) if out else None


def _find_armpits(B: _Body, lm: dict, missing: dict, levels: dict, info: dict) -> None:
    """Horizontal cuts from high on the torso downwards until each arm's loop
    separates from the torso; in the last joined section, the thinnest
    front/back ray pair between the torso and the arm is the armpit."""
    step = B.s
    ys = np.arange(B.h(0.86), B.h(0.55), -step)
    state = {"left": None, "right": None}   # last joined y
    arm_blob: dict[str, Blob] = {}
    joined_seen = False
    for y in ys:
        blobs = B.blobs(y)
        torso = _torso_blob(blobs, B.xc, B.H)
        if torso is None:
            continue
        width = torso.xmax - torso.xmin
        if not joined_seen:
            # Start once the section is the shoulders: wide and in one piece.
            if width > 0.2 * B.H and all(_arm_separated(blobs, torso, s, B.xc) is None
                                         for _, s in SIDES):
                joined_seen = True
            else:
                continue
        for name, s in SIDES:
            if name in arm_blob:
                continue
            arm = _arm_separated(blobs, torso, s, B.xc)
            if arm is None:
                state[name] = y
            else:
                arm_blob[name] = arm
        if len(arm_blob) == 2:
            break
    for name, s in SIDES:
        key = f"armpit_{name}"
        if name not in arm_blob or state[name] is None:
            missing[key] = ("the arm never separates from the torso in horizontal cuts "
                            "(arm touching the torso, or no arm/shoulder found)")
            continue
        # Refine between the last joined and the first separated cut.
        lo, hi = state[name] - step, state[name]
        for _ in range(3):
            mid = 0.5 * (lo + hi)
            blobs = B.blobs(mid)
            torso = _torso_blob(blobs, B.xc, B.H)
            if torso is not None and _arm_separated(blobs, torso, s, B.xc) is None:
                hi = mid
            else:
                lo = mid
        y = hi
        blobs = B.blobs(y)
        torso = _torso_blob(blobs, B.xc, B.H)
        arm = arm_blob[name]
        p2 = B.p[torso.idx][:, [0, 2]]
        x_arm = arm.centre[0]
        # Rays from well inside the torso (60% of its half-width just below
        # the armpit) out to the arm's centre: the thinnest pair between is
        # the bridge above the arm-torso gap.
        x_in = B.xc
        torso_below = _torso_blob(B.blobs(y - 2 * step), B.xc, B.H)
        if torso_below is not None:
            edge = torso_below.xmax if s > 0 else torso_below.xmin
            x_in = B.xc + 0.6 * (edge - B.xc)
        xs, zb, zf = _ray_pairs(p2, B.s, x_in, x_arm)
        if len(xs) == 0:
            missing[key] = "no front/back ray pairs between torso and arm"
            continue
        k = int(np.argmin(zf - zb))
        thick = float(zf[k] - zb[k])
        conf = float(np.clip(1.0 - thick / (0.1 * B.H), 0.3, 1.0))
        lm[key] = Landmark(np.array([xs[k], y, 0.5 * (zf[k] + zb[k])]), "I", conf)
        levels[key] = y
        info[f"arm_blob_{name}"] = arm


def _find_crotch(B: _Body, lm: dict, missing: dict, levels: dict, arms: np.ndarray) -> None:
    """Horizontal cuts upwards from the knees until the two leg loops merge;
    in the first joined section the thinnest ray pair near the centre line
    is the crotch. The arms (hands hang beside the thighs) are left out."""
    pits = [lm[f"armpit_{n}"].position[0] for n, _ in SIDES if f"armpit_{n}" in lm]
    reach = 0.8 * max(abs(x - B.xc) for x in pits) if pits else 0.12 * B.H
    central = ~arms
    step = B.s
    ys = np.arange(B.h(0.30), B.h(0.62), step)
    sep_y = None
    for y in ys:
        blobs = B.blobs(y, central)
        big = [b for b in blobs if len(b.idx) >= 0.25 * len(blobs[0].idx)] if blobs else []
        legs = [b for b in big if abs(b.centre[0] - B.xc) < reach]
        if len(legs) >= 2 and (legs[0].centre[0] - B.xc) * (legs[1].centre[0] - B.xc) < 0:
            sep_y = y
        elif sep_y is not None:
            break
    if sep_y is None:
        missing["crotch"] = ("the legs never show as two separate loops (legs together "
                             "or missing)")
        return
    lo, hi = sep_y, sep_y + step
    for _ in range(3):
        mid = 0.5 * (lo + hi)
        blobs = B.blobs(mid, central)
        big = [b for b in blobs if len(b.idx) >= 0.25 * len(blobs[0].idx)] if blobs else []
        if len(big) >= 2 and (big[0].centre[0] - B.xc) * (big[1].centre[0] - B.xc) < 0:
            lo = mid
        else:
            hi = mid
    y = hi
    blobs = B.blobs(y, central)
    if not blobs:
        missing["crotch"] = "empty section at the crotch"
        return
    torso = _torso_blob(blobs, B.xc, B.H) or blobs[0]
    p2 = B.p[torso.idx][:, [0, 2]]
    half = 0.25 * (torso.xmax - torso.xmin)
    xs, zb, zf = _ray_pairs(p2, B.s, B.xc - half, B.xc + half)
    if len(xs) == 0:
        missing["crotch"] = "no front/back ray pairs at the crotch"
        return
    k = int(np.argmin(zf - zb))
    thick = float(zf[k] - zb[k])
    conf = float(np.clip(1.0 - thick / (0.1 * B.H), 0.3, 1.0))
    lm["crotch"] = Landmark(np.array([xs[k], y, 0.5 * (zf[k] + zb[k])]), "I", conf)
    levels["crotch"] = y


def _find_shoulders(B: _Body, lm: dict, missing: dict) -> None:
    """Sagittal cut (normal X) through each armpit: its highest point."""
    for name, s in SIDES:
        pit = lm.get(f"armpit_{name}")
        if pit is None:
            missing[f"shoulder_{name}"] = "needs the armpit"
            continue
        sec = B.slicer.section(pit.position, [1.0, 0.0, 0.0], thickness=2.0 * B.s)
        p = sec.points3d
        p = p[(p[:, 1] > pit.position[1]) & (np.abs(p[:, 2] - pit.position[2]) < 0.1 * B.H)]
        if len(p) < 5:
            missing[f"shoulder_{name}"] = "sagittal section through the armpit is empty"
            continue
        top = p[np.argmax(p[:, 1])]
        near = p[p[:, 1] > top[1] - B.s]
        pos = np.array([pit.position[0], near[:, 1].max(), near[:, 2].mean()])
        lm[f"shoulder_{name}"] = Landmark(pos, "I", 0.9)


def _find_neck(B: _Body, lm: dict, missing: dict, levels: dict, centres: dict) -> None:
    """Horizontal cuts upwards from the shoulders; stop when the perimeter
    changes less than a threshold between consecutive cuts."""
    sh = [lm[f"shoulder_{n}"].position[1] for n, _ in SIDES if f"shoulder_{n}" in lm]
    if not sh:
        missing["neck"] = "needs the shoulders"
        return
    y = float(np.mean(sh))
    step = 2.0 * B.s
    prev = None
    small = 0
    xc = B.xc
    found = None
    while y < B.top - 0.06 * B.H:
        sec = B.horiz.section(y)
        loops = [lp for lp in sec.loops if abs(lp.centre[0] - xc) < 0.05 * B.H]
        if loops:
            per = loops[0].perimeter
            if prev is not None and abs(per - prev) < 0.004 * B.H:
                small += 1
                if small >= 2:
                    found = (y, loops[0])
                    break
            else:
                small = 0
            prev = per
        y += step
    if found is None:
        missing["neck"] = "the perimeter never settles above the shoulders"
        return
    y, loop = found
    c = loop.centre
    pts = loop.points3d
    near = pts[np.abs(pts[:, 0] - c[0]) < 2.0 * B.s]
    front = near[np.argmax(near[:, 2])] if len(near) else pts[np.argmax(pts[:, 2])]
    lm["neck"] = Landmark(front.copy(), "I", 0.85)
    levels["neck"] = y
    centres["neck"] = c.copy()


def _find_calvaria(B: _Body, lm: dict) -> None:
    top = B.p[B.p[:, 1] > B.top - 1.5 * B.s]
    lm["calvaria"] = Landmark(np.array([top[:, 0].mean(), B.top, top[:, 2].mean()]), "I", 1.0)


def _arm_parts(B: _Body, lm: dict, info: dict) -> np.ndarray:
    """Arm labels: beyond each armpit plane (normal X), the piece connected
    to the arm's loop below the armpit (a wide hip or a foot stays out).

    Returns
    -------
    (K,) int8 array: PARTS['arm_left'], PARTS['arm_right'] or -1
    """
    p = B.p
    arms = np.full(len(p), -1, np.int8)
    for name, s in SIDES:
        pit = lm.get(f"armpit_{name}")
        blob = info.get(f"arm_blob_{name}")
        if pit is None or blob is None:
            continue
        beyond = np.flatnonzero(s * (p[:, 0] - pit.position[0]) > 0)
        lab = cluster_labels(p[beyond], B.gap)
        pos = np.searchsorted(beyond, blob.idx)
        pos = pos[(pos < len(beyond)) & (beyond[np.minimum(pos, len(beyond) - 1)] == blob.idx)]
        if len(pos) == 0:
            continue
        arm_label = np.bincount(lab[pos]).argmax()
        arms[beyond[lab == arm_label]] = PARTS[f"arm_{name}"]
    return arms


def _segment(B: _Body, lm: dict, levels: dict, arms: np.ndarray) -> np.ndarray:
    """Part labels: planes through the armpits (normal X), the neck and the
    crotch (normal Y); beyond an armpit plane only what connects to the
    arm is arm (see :func:`_arm_parts`)."""
    p = B.p
    parts = np.full(len(p), PARTS["torso"], np.int8)
    y_crotch = levels.get("crotch", B.h(0.47))
    y_neck = levels.get("neck", B.h(0.84))
    legs = p[:, 1] < y_crotch
    cx = lm["crotch"].position[0] if "crotch" in lm else B.xc
    parts[legs & (p[:, 0] >= cx)] = PARTS["leg_left"]
    parts[legs & (p[:, 0] < cx)] = PARTS["leg_right"]
    parts[arms >= 0] = arms[arms >= 0]
    parts[(p[:, 1] > y_neck) & (parts == PARTS["torso"])] = PARTS["head"]
    return parts


def _tips(B: _Body, lm: dict, missing: dict, parts: np.ndarray) -> None:
    """Finger tips: the arm point furthest from the armpit; toe tips: the
    most forward point of each foot."""
    for name, s in SIDES:
        arm = np.flatnonzero(parts == PARTS[f"arm_{name}"])
        pit = lm.get(f"armpit_{name}")
        if len(arm) < 20 or pit is None:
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


def _limb_profile(B: _Body, region: np.ndarray, start: np.ndarray, end: np.ndarray,
                  ts: np.ndarray):
    """Sections perpendicular to the initial bone start->end.

    Returns
    -------
    centres : (T, 3) float array (nan where no loop)
    perims : (T,) float array
    loops : list of Loop or None
    """
    axis = end - start
    L = np.linalg.norm(axis)
    n = axis / L
    stack = B.slicer.stack(n, region=region, thickness=2.0 * B.s)
    centres = np.full((len(ts), 3), np.nan)
    perims = np.full(len(ts), np.nan)
    loops = []
    for i, t in enumerate(ts):
        o = start + t * axis
        sec = stack.section(float(o @ n))
        best = None
        for lp in sec.loops:
            # The limb's loop: the one nearest the bone line.
            d = np.linalg.norm(lp.centre - o)
            if d < 0.08 * B.H and (best is None or d < best[0]):
                best = (d, lp)
        loops.append(best[1] if best else None)
        if best:
            centres[i] = best[1].centre
            perims[i] = best[1].perimeter
    return centres, perims, loops


def _surface_point(loop, direction: np.ndarray) -> np.ndarray:
    """The contour point furthest along a direction from the loop centre."""
    q = loop.points3d
    return q[np.argmax((q - loop.centre) @ direction)].copy()


# Anthropometric rules, as fractions along the limbs (Drillis & Contini
# segment lengths, checked against the MakeHuman rig): where on the
# shoulder-to-wrist centreline the elbow lies, where on the hip-to-ankle
# centreline the knee lies.
ELBOW_FRACTION = 0.56
KNEE_FRACTION = 0.50


def _arms(B: _Body, lm, missing, parts, centres, axes) -> None:
    for name, s in SIDES:
        pit, sh, tip = (lm.get(f"{k}_{name}") for k in ("armpit", "shoulder", "finger_tip"))
        if pit is None or sh is None or tip is None:
            for k in ("elbow", "wrist", "mid_upper_arm", "forearm"):
                missing[f"{k}_{name}"] = "needs the armpit, shoulder and finger tip"
            continue
        region = parts == PARTS[f"arm_{name}"]
        root = 0.5 * (pit.position + sh.position)
        ts = np.linspace(0.12, 0.97, 60)
        cen, per, loops = _limb_profile(B, region, root, tip.position, ts)
        ok = np.isfinite(per)
        if ok.sum() < 20:
            for k in ("elbow", "wrist", "mid_upper_arm", "forearm"):
                missing[f"{k}_{name}"] = "too few arm sections"
            continue
        # Wrist: the narrowest section before the hand widens.
        win = ok & (ts > 0.55) & (ts < 0.85)
        if not win.any():
            missing[f"wrist_{name}"] = "no sections where the wrist should be"
            continue
        iw = int(np.flatnonzero(win)[np.argmin(per[win])])
        wrist_c = cen[iw]
        centres[f"wrist_{name}"] = wrist_c
        lateral = np.array([s, 0.0, 0.0])
        lm[f"wrist_{name}"] = Landmark(_surface_point(loops[iw], lateral), "II", 0.8)
        # Elbow: fraction of the centreline from the arm root to the wrist.
        good = np.flatnonzero(ok[: iw + 1])
        line = np.vstack([root, cen[good]])
        seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        target = ELBOW_FRACTION * arc[-1]
        j = int(np.clip(np.searchsorted(arc, target), 1, len(arc) - 1))
        ie = good[j - 1]
        centres[f"elbow_{name}"] = cen[ie]
        axes[f"arm_{name}"] = (tip.position - root) / np.linalg.norm(tip.position - root)
        lm[f"elbow_{name}"] = Landmark(_surface_point(loops[ie], np.array([0, 0, -1.0])), "II",
                                       0.7)
        im = good[max(0, int(np.searchsorted(arc, 0.5 * target)) - 1)]
        lm[f"mid_upper_arm_{name}"] = Landmark(_surface_point(loops[im], lateral), "III", 0.7)
        iff = int(0.5 * (ie + iw))
        if loops[iff] is not None:
            lm[f"forearm_{name}"] = Landmark(_surface_point(loops[iff], lateral), "III", 0.6)
        centres[f"arm_root_{name}"] = root


def _legs(B: _Body, lm, missing, parts, centres, levels) -> None:
    crotch = lm.get("crotch")
    for name, s in SIDES:
        keys = ("thigh", "knee", "ankle", "mid_thigh", "calf")
        if crotch is None:
            for k in keys:
                missing[f"{k}_{name}"] = "needs the crotch"
            continue
        region = parts == PARTS[f"leg_{name}"]
        leg = B.p[region]
        if len(leg) < 50:
            for k in keys:
                missing[f"{k}_{name}"] = "no leg part"
            continue
        yc = crotch.position[1]
        # Initial leg bone: centre of the thigh just below the crotch to the
        # centre of the lower shin.
        top_sel = np.abs(leg[:, 1] - (yc - 0.03 * B.H)) < B.s
        low_sel = np.abs(leg[:, 1] - B.h(0.10)) < B.s
        if top_sel.sum() < 5 or low_sel.sum() < 5:
            for k in keys:
                missing[f"{k}_{name}"] = "leg sections empty"
            continue
        start = leg[top_sel].mean(axis=0)
        end = leg[low_sel].mean(axis=0)
        ts = np.linspace(0.0, 1.0, 50)
        cen, per, loops = _limb_profile(B, region, start, end, ts)
        ok = np.isfinite(per)
        if ok.sum() < 15:
            for k in keys:
                missing[f"{k}_{name}"] = "too few leg sections"
            continue
        front = np.array([0, 0, 1.0])
        i0 = int(np.flatnonzero(ok)[0])
        lm[f"thigh_{name}"] = Landmark(_surface_point(loops[i0], front), "II", 0.8)
        centres[f"thigh_{name}"] = cen[i0]
        # Ankle: narrowest horizontal section of the lower leg, above the foot.
        ys = np.arange(B.h(0.035), B.h(0.12), B.s)
        best = None
        for y in ys:
            blobs = [b for b in B.blobs(y, region)]
            if not blobs:
                continue
            b = blobs[0]
            w = np.ptp(B.p[b.idx][:, 2]) + np.ptp(B.p[b.idx][:, 0])
            if best is None or w < best[0]:
                best = (w, y, b)
        if best is None:
            missing[f"ankle_{name}"] = "no lower-leg sections"
            continue
        _, ya, blob = best
        ankle_c = B.p[blob.idx].mean(axis=0)
        centres[f"ankle_{name}"] = ankle_c
        pa = B.p[blob.idx]
        lm[f"ankle_{name}"] = Landmark(pa[np.argmax(s * pa[:, 0])].copy(), "II", 0.7)
        # Knee: fraction of the way from the hip level to the ankle.
        hip_y = yc
        yk = hip_y + KNEE_FRACTION * (ankle_c[1] - hip_y)
        kb = B.blobs(yk, region)
        if not kb:
            missing[f"knee_{name}"] = "empty section at the knee"
            continue
        pk = B.p[kb[0].idx]
        centres[f"knee_{name}"] = pk.mean(axis=0)
        lm[f"knee_{name}"] = Landmark(pk[np.argmax(pk[:, 2])].copy(), "II", 0.7)
        ym = 0.5 * (yc + yk)
        mb = B.blobs(ym, region)
        if mb:
            pm = B.p[mb[0].idx]
            lm[f"mid_thigh_{name}"] = Landmark(pm[np.argmax(pm[:, 2])].copy(), "III", 0.6)
        # Calf: the widest lower-leg section between knee and ankle (back point).
        best = None
        for y in np.arange(ya + 2 * B.s, yk - 2 * B.s, B.s):
            cb = B.blobs(y, region)
            if cb:
                w = np.ptp(B.p[cb[0].idx][:, 2])
                if best is None or w > best[0]:
                    best = (w, cb[0])
        if best is not None:
            pc = B.p[best[1].idx]
            lm[f"calf_{name}"] = Landmark(pc[np.argmin(pc[:, 2])].copy(), "III", 0.6)


def _torso(B: _Body, lm, missing, parts, centres, levels) -> None:
    """Chest, waist, pelvis, under-breast on horizontal torso sections."""
    if "crotch" not in levels or not any(f"armpit_{n}" in levels for n, _ in SIDES):
        for k in ("chest", "waist", "pelvis", "under_breast"):
            missing[k] = "needs the armpits and the crotch"
        return
    torso = parts == PARTS["torso"]
    y_pit = min(levels[f"armpit_{n}"] for n, _ in SIDES if f"armpit_{n}" in levels)
    y_cr = levels["crotch"]
    ys = np.arange(y_cr + 2 * B.s, y_pit - B.s, B.s)
    prof = []
    for y in ys:
        blobs = B.blobs(y, torso)
        tb = _torso_blob(blobs, B.xc, B.H)
        if tb is None:
            prof.append(None)
            continue
        q = B.p[tb.idx]
        nz = B.n[tb.idx][:, 2]
        mid = np.abs(q[:, 0] - B.xc) < 0.03 * B.H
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
    # Chest: most forward front point in the upper third of the torso.
    up = yv > y_pit - 0.35 * span
    ic = int(np.flatnonzero(up)[np.argmax(front_z[up])])
    # Waist: back part's maximal Z (the small of the back) between chest and crotch.
    mid = (yv < yv[ic]) & (yv > y_cr + 0.25 * span)
    if not mid.any():
        missing["waist"] = "no torso sections between chest and crotch"
        return
    iw = int(np.flatnonzero(mid)[np.argmax(back_z[mid])])
    # Pelvis: back part's minimal Z (the buttocks) between waist and crotch.
    low = (yv < yv[iw]) & (yv > y_cr)
    ip = int(np.flatnonzero(low)[np.argmin(back_z[low])]) if low.any() else None
    # Under-breast: steepest fall of the front profile below the chest.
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
    arms = _arm_parts(B, lm, info)
    _find_crotch(B, lm, missing, levels, arms >= 0)
    if "crotch" not in lm and not any(k.startswith("armpit") for k in lm):
        raise FeatureError("neither armpits nor crotch found: the arms touch the torso and "
                           "the legs are together, or the body is incomplete; scan in an "
                           "A-pose with feet apart")
    _find_shoulders(B, lm, missing)
    _find_neck(B, lm, missing, levels, centres)
    parts = _segment(B, lm, levels, arms)
    _tips(B, lm, missing, parts)
    _torso(B, lm, missing, parts, centres, levels)
    _arms(B, lm, missing, parts, centres, axes)
    _legs(B, lm, missing, parts, centres, levels)
    return FeatureResult(landmarks=lm, missing=missing, parts=parts, levels=levels,
                         centres=centres, axes=axes)
