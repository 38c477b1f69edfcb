"""Joints: centres of the sections at the feature points (paper section
2.3), and the centres of rotation an animator expects (docs/body-json.md).

Each joint is read off sections through its feature points; the
proportions used are in :data:`o3dbody.tolerances.RULES`:

- ``neck``: in the section where the perimeter settles (base of the neck),
  at a fraction of its depth;
- ``shoulder_*`` (gleno-humeral centre of rotation): on the upper arm's
  axis, between the armpit and shoulder points in height, at a fraction of
  the sagittal section's depth;
- ``hip_*`` (femoral head): above the crotch, over the centre of the thigh
  section, at a fraction of its depth; then moved half-way to the leg's
  mechanical axis;
- ``chest``, ``waist``: on the torso's centre line at the armpit level and
  at a fraction of the crotch-to-armpit height; ``pelvis`` between the hips;
- ``elbow_*``: where the two straight segments fitted to the arm's
  centreline (section centres) meet, the bend of the arm;
- ``wrist_*``: centre of the section perpendicular to the forearm at the
  distal end of its thinnest stretch, where the hand widens;
- ``knee_*``: in the leg's horizontal section at a fraction of the way
  from the hip down to the foot's rise (its centre across, a fraction of
  its depth);
- ``ankle_*``: on the shin's axis, a fraction of the stature above the
  sole (where the section starts to run forward into the foot on a foot
  off the sole);
- ``toe_*`` (ball of the foot): a fraction of the way from the ankle joint
  to the toe tip.

The paper's dependency is explicit: :func:`trunk_joints` needs only class I
points and the parts (its shoulder depths and hips place the contract's
armpit and crotch, :func:`o3dbody.landmarks.gap_apexes`);
:func:`limb_joints` needs those; the class II / III points are read at the
joints' sections afterwards (:mod:`o3dbody.landmarks.class_two`).

Internal frame: X = subject's left, Y = up, Z = front, metres.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..geometry.sections import SortedCoordinate, slab_centroids, slab_girths, split_loops
from ..geometry.vectors import closest_between_lines, line_fit
from ..landmarks.model import PARTS, SIDES, ClassOne
from ..landmarks.slabs import BodySlabs
from ..tolerances import (ANKLE_HEIGHT, ARM_FROM, ARM_SLAB_SPACINGS, ARM_TO, BENT_ARM_DEG,
                          BENT_ELBOW_FROM, BENT_ELBOW_TO, ESTIMATES, FOREARM_FIT,
                          FOREARM_RADIUS, HAND_WIDENS, MECHANICAL_AXIS_MIN, RULES,
                          SECTION_COVERAGE, SHIN_AXIS_ABOVE, SHIN_AXIS_BELOW, SHIN_HIGH,
                          SHIN_LOW, SHOULDER_MIN_DEPTH, SPINE_BAND, STRAIGHT_AXIS,
                          STRAIGHT_WRIST, THIGH_DROP, UPPER_ARM_FIT, UPPER_ARM_MIN_RISE,
                          WRIST_FROM, WRIST_HAND_LIMIT, WRIST_TO)

__all__ = ["TrunkJoints", "ArmJoints", "LegJoints", "Joints", "trunk_joints", "hips_at",
           "limb_joints"]


@dataclass(frozen=True)
class TrunkJoints:
    """What the trunk's sections give before the limbs are followed.

    Attributes
    ----------
    neck : (3,) float64 array or None
    shoulder_depth, shoulder_height : dict of side -> float
        Depth (z) and height (y) of each gleno-humeral centre, from the
        sagittal section through the armpit.
    hips : dict of side -> (3,) float64 array
        Femoral heads from the thigh section below the crotch.
    missing : dict of str -> str
        Joint name -> why it could not be placed.
    """

    neck: np.ndarray | None
    shoulder_depth: dict
    shoulder_height: dict
    hips: dict
    missing: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ArmJoints:
    """One arm's joints and the axes they were found on.

    Attributes
    ----------
    root : (3,) array
        The armpit the arm's sections start from.
    elbow : (3,) array
    upper_arm, forearm : (3,) unit arrays
        Axes of the two segments (towards the hand).
    shoulder, wrist : (3,) array or None
    points : (M, 3) array
        The arm part's points.
    """

    root: np.ndarray
    elbow: np.ndarray
    upper_arm: np.ndarray
    forearm: np.ndarray
    shoulder: np.ndarray | None
    wrist: np.ndarray | None
    points: np.ndarray


@dataclass(frozen=True)
class LegJoints:
    """One leg's horizontal sections and the joints on them.

    Attributes
    ----------
    ys : (S,) heights of the sections (from the sole to just below the crotch)
    centres : (S, 3) their centres (NaN where empty)
    zmin, zmax : (S,) their back and front
    depth : (S,) front-back depth, 3-cut running median
    ok : (S,) bool, non-empty sections
    thigh : int or None
        Index of the thigh section (just below the crotch).
    ankle, knee, toe, hip : (3,) arrays or None
        ``hip`` moved half-way to the mechanical axis once the knee is known.
    ankle_level, knee_level : float or None
    knee_index : int or None
    shin, thigh_axis : (3,) unit arrays or None
    crotch_level : float
    """

    ys: np.ndarray
    centres: np.ndarray
    zmin: np.ndarray
    zmax: np.ndarray
    depth: np.ndarray
    ok: np.ndarray
    crotch_level: float
    thigh: int | None = None
    ankle: np.ndarray | None = None
    ankle_level: float | None = None
    shin: np.ndarray | None = None
    toe: np.ndarray | None = None
    knee: np.ndarray | None = None
    knee_level: float | None = None
    knee_index: int | None = None
    hip: np.ndarray | None = None
    thigh_axis: np.ndarray | None = None


@dataclass(frozen=True)
class Joints:
    """Every joint the sections give (the skeleton's tree adds the tips).

    Attributes
    ----------
    joints : dict of str -> (3,) float64 array
        body.json joint names: ``neck``, ``chest``, ``waist``, ``pelvis``,
        ``shoulder_*``, ``elbow_*``, ``wrist_*``, ``hip_*``, ``knee_*``,
        ``ankle_*``, ``toe_*``.
    axes : dict of str -> (3,) unit array
        ``upper_arm_*``, ``forearm_*``, ``thigh_*``, ``shin_*``.
    arms, legs : dict of side -> ArmJoints / LegJoints
    missing : dict of str -> str
        Joint (or landmark) name -> why it could not be placed.
    estimated : dict of str -> str
        Joints placed by :func:`o3dbody.skeleton.estimate_joints` (in
        ``joints`` too), and how.
    """

    joints: dict
    axes: dict
    arms: dict
    legs: dict
    missing: dict = field(default_factory=dict)
    estimated: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- trunk


def _shoulder_section(B: BodySlabs, pit: np.ndarray, top: np.ndarray):
    """Depth and height of the gleno-humeral centre from the sagittal
    section through the armpit (None when a scan's hole leaves it empty)."""
    y = pit[1] + RULES["shoulder_height"] * (top[1] - pit[1])
    for w in (1.0, 2.0, 4.0):      # a scan's hole: widen the cut
        q = B.p[(np.abs(B.p[:, 0] - pit[0]) < w * B.s)
                & (np.abs(B.p[:, 1] - y) < 2.0 * B.s)
                & (np.abs(B.p[:, 2] - pit[2]) < 0.1 * B.H)]
        if len(q) >= 2 and np.ptp(q[:, 2]) > SHOULDER_MIN_DEPTH * B.H:
            zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
            return zb + RULES["shoulder_depth"] * (zf - zb), y
    return None


def _thigh_section(q: np.ndarray, comps: list) -> np.ndarray:
    """The thigh's loop in a leg's section: the largest loop and the loops
    over the same x range (a scan or a fused remesh of touching thighs
    leaves the front and back arcs apart, with no inner surface between
    them), not what lies beside it (a hand against the thigh).

    Parameters
    ----------
    q : (M, 3) float array
    comps : list of int arrays, largest first (:func:`split_loops`)

    Returns
    -------
    (M', 3) float array
    """
    if not comps:
        return q
    x0, x1 = q[comps[0], 0].min(), q[comps[0], 0].max()
    keep = [comps[0]]
    for c in comps[1:]:
        a, b = q[c, 0].min(), q[c, 0].max()
        if min(b, x1) - max(a, x0) >= 0.5 * (b - a):
            keep.append(c)
    return q[np.concatenate(keep)]


def hips_at(B: BodySlabs, parts: np.ndarray, y_crotch: float) -> tuple[dict, dict]:
    """The hip joints (femoral heads) from the crotch's height: HIP_UP of
    the stature above it, laterally at the centre of each thigh's section
    HIP_THIGH_DROP below it, in depth at HIP_DEPTH of that section from its
    back (see :data:`RULES`).

    Parameters
    ----------
    B : BodySlabs
    parts : (K,) int8 array
    y_crotch : float

    Returns
    -------
    hips : dict of side -> (3,) float array
    missing : dict of str -> str
    """
    hips, missing = {}, {}
    for name, _ in SIDES:
        region = parts == PARTS[f"leg_{name}"]
        q = B.p[region & (np.abs(B.p[:, 1] - (y_crotch - RULES["hip_thigh_drop"] * B.H)) < B.s)]
        if len(q) < 8:
            missing[f"hip_{name}"] = "no thigh section below the crotch"
            continue
        q = _thigh_section(q, split_loops(q[:, [0, 2]], B.gap, min_points=4))
        c = q.mean(axis=0)
        zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
        hips[name] = np.array([c[0], y_crotch + RULES["hip_up"] * B.H,
                               zb + RULES["hip_depth"] * (zf - zb)])
    return hips, missing


def trunk_joints(B: BodySlabs, c1: ClassOne, parts: np.ndarray) -> TrunkJoints:
    """Neck joint, shoulder depths and hips from the class I sections.

    Parameters
    ----------
    B : BodySlabs
    c1 : ClassOne
        The paper's class I points (ray-pair armpits and crotch).
    parts : (K,) int8 array

    Returns
    -------
    TrunkJoints
    """
    lm = c1.landmarks
    missing: dict[str, str] = {}
    depth, height = {}, {}
    for name, _ in SIDES:
        pit, top = lm.get(f"armpit_{name}"), lm.get(f"shoulder_{name}")
        if pit is None or top is None:
            continue
        sec = _shoulder_section(B, pit.position, top.position)
        if sec is not None:
            depth[name], height[name] = sec
    neck = None
    if c1.neck_loop is not None:
        q = B.p[c1.neck_loop]
        c = q.mean(axis=0)
        zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
        neck = np.array([c[0], c1.levels["neck"], zb + RULES["neck_depth"] * (zf - zb)])
    hips = {}
    if "crotch" in lm:
        hips, hips_missing = hips_at(B, parts, float(lm["crotch"].position[1]))
        missing.update(hips_missing)
    return TrunkJoints(neck=neck, shoulder_depth=depth, shoulder_height=height, hips=hips,
                       missing=missing)


def _spine(B: BodySlabs, landmarks: dict, levels: dict, parts: np.ndarray,
           hips: dict) -> dict:
    """Chest, waist and pelvis joints (see :data:`RULES`). The armpits'
    height is their apexes' (on near-straight arms the slabs part well
    below the apex, where the narrow wedge opens wider than their link)."""
    out = {}
    pits = [landmarks[f"armpit_{n}"].position[1] if f"armpit_{n}" in landmarks
            else levels[f"armpit_{n}"] for n, _ in SIDES if f"armpit_{n}" in levels]
    if not pits or "crotch" not in levels:
        return out
    y_pit, y_cr = float(np.mean(pits)), levels["crotch"]
    body = (parts != PARTS["arm_left"]) & (parts != PARTS["arm_right"])
    for key, y, f in (("chest", y_pit - RULES["chest_drop"] * B.H, RULES["chest_depth"]),
                      ("waist", y_cr + RULES["waist_level"] * (y_pit - y_cr),
                       RULES["waist_depth"])):
        q = B.p[body & (np.abs(B.p[:, 1] - y) < B.s)
                & (np.abs(B.p[:, 0] - B.cx(y)) < SPINE_BAND * B.H)]
        if len(q) < 4:
            continue
        zb, zf = float(q[:, 2].min()), float(q[:, 2].max())
        out[key] = np.array([float(np.median(q[:, 0])), y, zb + f * (zf - zb)])
    if "left" in hips and "right" in hips:
        m = 0.5 * (hips["left"] + hips["right"])
        out["pelvis"] = m + np.array([0.0, RULES["pelvis_up"] * B.H, 0.0])
    return out


# --------------------------------------------------------------------------- arms


def _wrist_on(pts, origin, axis, ts, B: BodySlabs):
    """The wrist on a profile of sections perpendicular to ``axis`` at ``ts``
    (from ``origin``): the forearm tapers into a plateau of near-minimal girth
    that ends where the hand widens; the wrist is the plateau's distal end (a
    noisy cut inside the plateau does not end it: the hand begins where the
    girth passes HAND_WIDENS of the minimum). Sections a scan saw only part
    of (SECTION_COVERAGE) do not count. The centre of that section moved
    back along ``axis`` by ``RULES['wrist_back']`` of the stature (the rig's
    wrist lies a few mm short of the plateau's end), or None with fewer than
    5 sections."""
    g, cen = slab_girths(pts, origin, axis, ts, 2.0 * B.s, FOREARM_RADIUS * B.H,
                         min_coverage=SECTION_COVERAGE)
    ok = np.isfinite(g)
    if ok.sum() < 5:
        return None
    # a running median of 3 (over the sections seen): one noisy cut sets
    # neither the minimum nor the plateau's end
    fi = np.flatnonzero(ok)
    gs = g.copy()
    gs[fi[1:-1]] = np.median(np.stack([g[fi[:-2]], g[fi[1:-1]], g[fi[2:]]]), axis=0)
    g = gs
    iw = int(fi[np.argmin(g[fi])])
    gmin = g[iw]
    for i in range(iw + 1, len(g)):
        if not ok[i]:
            continue
        if g[i] > HAND_WIDENS * gmin:
            break
        if g[i] <= RULES["wrist_plateau"] * gmin:
            iw = i
    wrist = cen[iw] if np.all(np.isfinite(cen[iw])) else origin + ts[iw] * axis
    # Between the plateau's last section and the next one, where the girth
    # crosses the plateau's bound: a rounding of the input must not move the
    # wrist a whole section.
    nxt = np.flatnonzero(ok[iw + 1:])
    if len(nxt):
        j = iw + 1 + int(nxt[0])
        rise = g[j] - g[iw]
        if rise > 0 and np.all(np.isfinite(cen[j])) and np.all(np.isfinite(cen[iw])):
            f = float(np.clip((RULES["wrist_plateau"] * gmin - g[iw]) / rise, 0.0, 1.0))
            wrist = cen[iw] + f * (cen[j] - cen[iw])
    return wrist - RULES["wrist_back"] * B.H * axis


def _shoulder_on(shoulder: tuple | None, m: np.ndarray, e: np.ndarray, raypair: np.ndarray):
    """The gleno-humeral centre: height and depth from the sagittal section
    through the armpit (``shoulder`` = (z, y)), x on the upper arm's axis
    (the line ``m + t e``) at that height."""
    if shoulder is None:
        return None
    z, y = shoulder
    x = m[0] + (y - m[1]) / e[1] * e[0] if abs(e[1]) > UPPER_ARM_MIN_RISE else raypair[0]
    return np.array([x, y, z])


def _arm(B: BodySlabs, pit: np.ndarray, tip: np.ndarray, pts: np.ndarray,
         shoulder: tuple | None, raypair: np.ndarray, missing: dict, name: str):
    """An arm's joints from its sections.

    The centreline (centroids of slabs perpendicular to the armpit-to-finger
    line) is fitted with two straight segments, upper arm and forearm. Where
    they meet at a clear bend (BENT_ARM_DEG or more, within the arm's upper
    half) the bend is the elbow and the wrist is the thinnest section
    perpendicular to the forearm before the hand widens.

    A near-straight arm has no bend at its elbow (the sharpest kink is then
    the hand's, at the wrist): the wrist is the narrowest section along the
    arm's axis before the hand widens, and the elbow lies at
    ``RULES['elbow_fraction']`` of the way from the shoulder joint to the
    wrist (the upper arm's share of the arm, a proportion of the body's own
    arm), at the centre of its section.

    Returns
    -------
    ArmJoints or None (reasons in ``missing``)
    """
    root = pit
    ax = tip - root
    L = float(np.linalg.norm(ax))
    d0 = ax / L
    tc, cl = slab_centroids(pts, root, d0, ARM_FROM * L, ARM_TO * L, ARM_SLAB_SPACINGS * B.s)
    if len(cl) < 10:
        for k in ("elbow", "wrist"):
            missing[f"{k}_{name}"] = "too few arm sections"
        return None
    best = None
    for j in range(3, len(cl) - 3):
        m1, e1, s1 = line_fit(cl[:j + 1])
        m2, e2, s2 = line_fit(cl[j:])
        if best is None or s1 + s2 < best[0]:
            best = (s1 + s2, j, m1, e1, m2, e2)
    _, j, m1, e1, m2, e2 = best
    if e1 @ d0 < 0:
        e1 = -e1
    if e2 @ d0 < 0:
        e2 = -e2
    elbow = closest_between_lines(m1, e1, m2, e2)
    bend = float(np.degrees(np.arccos(np.clip(e1 @ e2, -1.0, 1.0))))
    at = float((elbow - root) @ d0 / L)
    if bend < BENT_ARM_DEG or not BENT_ELBOW_FROM <= at <= BENT_ELBOW_TO:
        return _straight_arm(B, root, tip, pts, shoulder, raypair, missing, name)
    # Refine: centroids along each segment with slabs perpendicular to it.
    w = ARM_SLAB_SPACINGS * B.s
    for _ in range(2):
        tu = (elbow - root) @ e1
        t_u, c_u = slab_centroids(pts, root, e1, UPPER_ARM_FIT[0] * tu, UPPER_ARM_FIT[1] * tu, w)
        tf = (tip - elbow) @ e2
        t_f, c_f = slab_centroids(pts, elbow, e2, FOREARM_FIT[0] * tf, FOREARM_FIT[1] * tf, w)
        if len(c_u) < 4 or len(c_f) < 4:
            break
        m1, e1n, _ = line_fit(c_u)
        m2, e2n, _ = line_fit(c_f)
        e1 = e1n if e1n @ e1 > 0 else -e1n
        e2 = e2n if e2n @ e2 > 0 else -e2n
        elbow = closest_between_lines(m1, e1, m2, e2)
    # The centreline's bend lies a little distal of the joint's axis
    # (the forearm's muscle mass starts above the joint): back along the
    # bisector by ELBOW_BACK of the stature.
    bis = e1 + e2
    elbow = elbow - RULES["elbow_back"] * B.H * bis / np.linalg.norm(bis)
    sh = _shoulder_on(shoulder, m1, e1, raypair)
    # Wrist: searched from WRIST_FROM to WRIST_TO upper-arm lengths beyond
    # the elbow, along the forearm.
    tf = float((tip - elbow) @ e2)
    lua = float(np.linalg.norm(elbow - (sh if sh is not None else root)))
    ts = np.arange(WRIST_FROM * lua, min(WRIST_TO * lua, WRIST_HAND_LIMIT * tf), B.s)
    wrist = _wrist_on(pts, elbow, e2, ts, B)
    if wrist is None:
        missing[f"wrist_{name}"] = "no forearm sections"
    return ArmJoints(root=root, elbow=elbow, upper_arm=e1, forearm=e2, shoulder=sh, wrist=wrist,
                     points=pts)


def _straight_arm(B: BodySlabs, root, tip, pts, shoulder, raypair, missing, name):
    """:func:`_arm` for a near-straight arm (see there)."""
    L = float(np.linalg.norm(tip - root))
    d0 = (tip - root) / L
    w = ARM_SLAB_SPACINGS * B.s
    tc, cl = slab_centroids(pts, root, d0, STRAIGHT_AXIS[0] * L, STRAIGHT_AXIS[1] * L, w)
    if len(cl) < 4:
        for k in ("elbow", "wrist"):
            missing[f"{k}_{name}"] = "too few arm sections"
        return None
    m, d, _ = line_fit(cl)
    if d @ d0 < 0:
        d = -d
    sh = _shoulder_on(shoulder, m, d, raypair)
    wrist = _wrist_on(pts, root, d, np.arange(STRAIGHT_WRIST[0] * L, STRAIGHT_WRIST[1] * L, B.s), B)
    if wrist is None:
        for k in ("elbow", "wrist"):
            missing[f"{k}_{name}"] = "no forearm sections"
        return None
    start = sh if sh is not None else root
    t = float((start + RULES["elbow_fraction"] * (wrist - start) - root) @ d)
    _, cen = slab_girths(pts, root, d, np.array([t]), 2.0 * B.s, FOREARM_RADIUS * B.H)
    elbow = cen[0] if np.all(np.isfinite(cen[0])) else root + t * d
    e1, e2 = elbow - start, wrist - elbow
    return ArmJoints(root=root, elbow=elbow, upper_arm=e1 / np.linalg.norm(e1),
                     forearm=e2 / np.linalg.norm(e2), shoulder=sh, wrist=wrist, points=pts)


# --------------------------------------------------------------------------- legs


def _leg_profile(B: BodySlabs, region: np.ndarray, y_from: float, y_to: float):
    """Horizontal sections of one leg: y, centre, back and front per cut."""
    ys = np.arange(y_from, y_to, B.s)
    pts = B.p[region]
    heights = SortedCoordinate(pts[:, 1])
    out_c = np.full((len(ys), 3), np.nan)
    zmin = np.full(len(ys), np.nan)
    zmax = np.full(len(ys), np.nan)
    for i, y in enumerate(ys):
        sel = heights.slab(y - B.s, y + B.s, closed=False)
        if len(sel) < 8:
            continue
        q = pts[sel]
        out_c[i] = q.mean(axis=0)
        zmin[i], zmax[i] = q[:, 2].min(), q[:, 2].max()
    return ys, out_c, zmin, zmax


def sole_stature(B: BodySlabs, sole: float | None = None) -> tuple[float, float]:
    """The sole plane's height (``sole``, or ``B``'s floor where None) and
    the stature above it."""
    y0 = B.y0 if sole is None else float(sole)
    return y0, B.top - y0


def ankle_on_sole(B: BodySlabs, leg: np.ndarray, sole: float | None = None) -> float | None:
    """The height of an ankle joint whose foot stands on the sole plane:
    :data:`~o3dbody.tolerances.ANKLE_HEIGHT` of the stature above it, where
    the leg's points (``leg``, a non-empty mask) come within
    ``ESTIMATES['feet_in_view']`` of it; None for a foot off the sole."""
    y0, H = sole_stature(B, sole)
    if B.p[leg, 1].min() < y0 + ESTIMATES["feet_in_view"] * H:
        return y0 + ANKLE_HEIGHT * H
    return None


def toe_height(B: BodySlabs, sole: float | None = None) -> float:
    """The toe joint's height: ``RULES['toe_height']`` of the stature above
    the sole plane."""
    y0, H = sole_stature(B, sole)
    return y0 + RULES["toe_height"] * H


def _leg(B: BodySlabs, name: str, yc: float, region: np.ndarray, hip: np.ndarray | None,
         toe_tip: np.ndarray | None, missing: dict, sole: float | None = None
         ) -> LegJoints | None:
    """A leg's joints on its horizontal sections.

    The foot's rise: walking down the shin, where the section's front-back
    depth grows past ``RULES['ankle_depth']`` times the shin's smallest
    depth (the foot begins). Ankle: on the shin's axis (line through the
    shin section centres) :data:`~o3dbody.tolerances.ANKLE_HEIGHT` of the
    stature above the sole, at the rise where the foot does not reach the
    sole (``sole``, the sole plane's height; None: ``B``'s floor). Knee:
    the section at ``RULES['knee_fraction']`` of the way from the hip joint
    down to the rise; its centre. The hip moves half-way to the leg's mechanical
    axis (an abducted leg moves the thigh section out, not the hip).
    """
    ys, cen, zmin, zmax = _leg_profile(B, region, B.h(0.01), yc - 2 * B.s)
    ok = np.isfinite(zmin)
    depth = zmax - zmin
    # 3-cut running median: one cut grazing a hole does not make a shin
    dpad = np.concatenate([[depth[0]], depth, [depth[-1]]])
    with warnings.catch_warnings():      # all-empty windows stay nan
        warnings.simplefilter("ignore", RuntimeWarning)
        depth = np.nanmedian(np.stack([dpad[:-2], dpad[1:-1], dpad[2:]]), axis=0)
    leg = dict(ys=ys, centres=cen, zmin=zmin, zmax=zmax, depth=depth, ok=ok, crotch_level=yc)
    # Thigh section just below the crotch.
    it = np.flatnonzero(ok & (ys < yc - THIGH_DROP * B.H))
    if len(it) == 0:
        for k in ("ankle", "knee"):
            missing[f"{k}_{name}"] = "no thigh sections"
        return LegJoints(**leg)
    leg["thigh"] = int(it[-1])
    # Shin: the thinnest (front-back) sections of the lower leg.
    shin = ok & (ys > B.h(SHIN_LOW)) & (ys < B.h(SHIN_HIGH))
    if shin.sum() < 5:
        missing[f"ankle_{name}"] = "no shin sections"
        return LegJoints(**leg)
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
        return LegJoints(**leg)
    # interpolate the crossing height between ia and the cut above
    i1 = ia + 1
    target = RULES["ankle_depth"] * dmin
    if i1 < len(ys) and ok[i1] and depth[ia] != depth[i1]:
        f = (target - depth[i1]) / (depth[ia] - depth[i1])
        ya = ys[i1] + f * (ys[ia] - ys[i1])
    else:
        ya = ys[ia]
    sax = ok & (ys >= ys[imin] - SHIN_AXIS_BELOW * B.H) & (ys <= ys[imin] + SHIN_AXIS_ABOVE * B.H)
    if sax.sum() >= 3:
        m, dline, _ = line_fit(cen[sax])
    else:
        m, dline = cen[imin], np.array([0.0, 1.0, 0.0])
    if dline[1] < 0:
        dline = -dline
    # the joint: ANKLE_HEIGHT above the sole where the foot stands on it
    # (the rise's height relative to the rig's ankle follows the foot's
    # shape, and the sex); a raised foot keeps the rise
    yj = ankle_on_sole(B, region, sole)
    if yj is None:
        yj = ya
    ankle = m + (yj - m[1]) / dline[1] * dline
    leg.update(ankle=ankle, shin=dline, ankle_level=float(yj))
    if toe_tip is not None:
        toe = ankle + RULES["toe_fraction"] * (toe_tip - ankle)
        toe[1] = toe_height(B, sole)
        leg["toe"] = toe
    # Knee at a fraction between the hip and the foot's rise.
    if hip is None:
        missing[f"knee_{name}"] = "needs the hip"
        return LegJoints(**leg)
    yk = hip[1] + RULES["knee_fraction"] * (ya - hip[1])
    ik = int(np.argmin(np.abs(ys - yk)))
    if not ok[ik]:
        missing[f"knee_{name}"] = "empty section at the knee"
        return LegJoints(**leg)
    # average the cuts around yk (smooths the centre)
    win = ok & (np.abs(ys - yk) <= 1.5 * B.s)
    kc = cen[win].mean(axis=0)
    qk = B.p[region & (np.abs(B.p[:, 1] - yk) < B.s)]
    kz = (qk[:, 2].min() + RULES["knee_depth"] * np.ptp(qk[:, 2])) if len(qk) >= 4 else kc[2]
    kn = np.array([kc[0], yk, kz])
    # Hip laterally: halfway between the thigh section's centre and the
    # leg's mechanical axis (ankle-to-knee line) carried up to the hip's
    # height (an abducted leg moves the thigh section out, not the hip).
    if kn[1] - ankle[1] > MECHANICAL_AXIS_MIN * B.H:
        x_mech = kn[0] + (kn[0] - ankle[0]) * (hip[1] - kn[1]) / (kn[1] - ankle[1])
        hip = hip.copy()
        hip[0] = 0.5 * (hip[0] + x_mech)
    thigh_ax = hip - kn
    leg.update(knee=kn, knee_level=float(yk), knee_index=ik, hip=hip,
               thigh_axis=thigh_ax / np.linalg.norm(thigh_ax))
    return LegJoints(**leg)


def limb_joints(B: BodySlabs, landmarks: dict, levels: dict, parts: np.ndarray,
                trunk: TrunkJoints, raypairs: dict, sole: float | None = None) -> Joints:
    """The spine's, arms' and legs' joints.

    Parameters
    ----------
    B : BodySlabs
    landmarks : dict of str -> Landmark
        Class I points, the armpits and crotch as the gaps' apexes
        (:func:`o3dbody.landmarks.gap_apexes`), and the tips.
    levels : dict of str -> float
        The class I sections' heights (``armpit_*``, ``crotch``).
    parts : (K,) int8 array
    trunk : TrunkJoints
    raypairs : dict of str -> (3,) array
        The paper's ray-pair armpits (where the shoulder's x falls back to).
    sole : float, optional
        The sole plane's height (internal y) where it is not ``B``'s floor:
        a scan's floor plane, or the soles hidden under its lowest point
        (:func:`o3dbody.pipeline.sole_height`); the ankles stand on it.

    Returns
    -------
    Joints
    """
    missing = dict(trunk.missing)
    joints: dict[str, np.ndarray] = {}
    if trunk.neck is not None:
        joints["neck"] = trunk.neck
    joints.update(_spine(B, landmarks, levels, parts, trunk.hips))
    axes: dict[str, np.ndarray] = {}
    arms: dict[str, ArmJoints] = {}
    for name, _ in SIDES:
        pit, tip = landmarks.get(f"armpit_{name}"), landmarks.get(f"finger_tip_{name}")
        if pit is None or tip is None:
            for k in ("elbow", "wrist"):
                missing[f"{k}_{name}"] = "needs the armpit and finger tip"
            continue
        sh = trunk.shoulder_depth.get(name)
        shoulder = None if sh is None else (sh, trunk.shoulder_height[name])
        arm = _arm(B, pit.position, tip.position, B.p[parts == PARTS[f"arm_{name}"]], shoulder,
                   raypairs.get(f"armpit_{name}", pit.position), missing, name)
        if arm is None:
            continue
        arms[name] = arm
        joints[f"elbow_{name}"] = arm.elbow
        axes[f"upper_arm_{name}"] = arm.upper_arm
        axes[f"forearm_{name}"] = arm.forearm
        if arm.shoulder is not None:
            joints[f"shoulder_{name}"] = arm.shoulder
        if arm.wrist is not None:
            joints[f"wrist_{name}"] = arm.wrist
    legs: dict[str, LegJoints] = {}
    crotch = landmarks.get("crotch")
    for name, _ in SIDES:
        hip = trunk.hips.get(name)
        if crotch is None:
            for k in ("ankle", "knee"):
                missing[f"{k}_{name}"] = "needs the crotch"
            continue
        region = parts == PARTS[f"leg_{name}"]
        if region.sum() < 100:
            for k in ("ankle", "knee"):
                missing[f"{k}_{name}"] = "no leg part"
            continue
        tip = landmarks.get(f"toe_tip_{name}")
        leg = _leg(B, name, crotch.position[1], region, hip,
                   None if tip is None else tip.position, missing, sole)
        legs[name] = leg
        for key, val in (("hip", leg.hip if leg.hip is not None else hip),
                         ("knee", leg.knee), ("ankle", leg.ankle), ("toe", leg.toe)):
            if val is not None:
                joints[f"{key}_{name}"] = val
        if leg.shin is not None:
            axes[f"shin_{name}"] = leg.shin
        if leg.thigh_axis is not None:
            axes[f"thigh_{name}"] = leg.thigh_axis
    for name, hip in trunk.hips.items():      # a hip without its leg's sections
        joints.setdefault(f"hip_{name}", hip)
    return Joints(joints=joints, axes=axes, arms=arms, legs=legs, missing=missing)
