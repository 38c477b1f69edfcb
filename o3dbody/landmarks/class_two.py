"""Class II and III feature points (the paper's section 2.2), each inside
its part: on the torso's horizontal sections (chest, waist, pelvis,
under-breast) and at the limbs' joint sections (elbow, wrist, thigh, knee,
ankle; mid-upper-arm, forearm, mid-thigh, calf).

The torso's points come from the back and front profiles of its sections
along the body's mid-line, as the paper finds the waist ("the section with
maximal Z value on its back part"). The limbs' points are surface points at
the sections of their joints (:mod:`o3dbody.skeleton.joints`), so they
follow the joints' rules.

Internal frame: X = subject's left, Y = up, Z = front, metres.
"""

from __future__ import annotations

import numpy as np

from ..tolerances import (CHEST_SPAN, CONFIDENCE, LEG_SURFACE_RADIUS, SHORT_HAND,
                          SURFACE_RADIUS, THIGH_DROP, TORSO_MIDLINE_BAND, WAIST_FLOOR)
from .model import PARTS, SIDES, Landmark
from .slabs import BodySlabs

__all__ = ["torso_points", "limb_points"]

_TORSO = ("chest", "waist", "pelvis", "under_breast")


def torso_points(B: BodySlabs, levels: dict, parts: np.ndarray) -> tuple[dict, dict, dict]:
    """Chest, waist, pelvis, under-breast on horizontal torso sections.

    Between the crotch and the armpits: the chest is the section reaching
    furthest forward (front profile) in the upper part, the waist the one
    reaching furthest back (back profile, the paper's rule) below it, the
    pelvis the one least far back below the waist, the under-breast where
    the front profile falls fastest between chest and waist.

    Parameters
    ----------
    B : BodySlabs
    levels : dict of str -> float
        The class I sections' heights (``armpit_*``, ``crotch``).
    parts : (K,) int8 array

    Returns
    -------
    landmarks, missing, levels : dict, dict, dict
    """
    lm, missing, out_levels = {}, {}, {}
    if "crotch" not in levels or not any(f"armpit_{n}" in levels for n, _ in SIDES):
        for k in _TORSO:
            missing[k] = "needs the armpits and the crotch"
        return lm, missing, out_levels
    torso = parts == PARTS["torso"]
    y_pit = min(levels[f"armpit_{n}"] for n, _ in SIDES if f"armpit_{n}" in levels)
    y_cr = levels["crotch"]
    ys = np.arange(y_cr + 2 * B.s, y_pit, B.s)
    prof = []
    for y in ys:
        # the torso part's points of the cut (arms are already other parts)
        idx = B.slab(y, B.s)
        idx = idx[torso[idx]]
        if len(idx) < 8:
            prof.append(None)
            continue
        q = B.p[idx]
        nz = B.n[idx][:, 2]
        mid = np.abs(q[:, 0] - B.cx(y)) < TORSO_MIDLINE_BAND * B.H
        prof.append((q[mid & (nz < 0)], q[mid & (nz > 0)]))
    valid = [i for i, pr in enumerate(prof) if pr is not None and len(pr[0]) and len(pr[1])]
    if len(valid) < 10:
        for k in _TORSO:
            missing[k] = "too few torso sections"
        return lm, missing, out_levels
    yv = ys[valid]
    back_z = np.array([prof[i][0][:, 2].max() for i in valid])
    front_z = np.array([prof[i][1][:, 2].max() for i in valid])
    span = y_pit - y_cr
    up = yv > y_pit - CHEST_SPAN * span
    ic = int(np.flatnonzero(up)[np.argmax(front_z[up])])
    mid = (yv < yv[ic]) & (yv > y_cr + WAIST_FLOOR * span)
    if not mid.any():
        missing["waist"] = "no torso sections between chest and crotch"
        return lm, missing, out_levels
    iw = int(np.flatnonzero(mid)[np.argmax(back_z[mid])])
    low = (yv < yv[iw]) & (yv > y_cr)
    ip = int(np.flatnonzero(low)[np.argmin(back_z[low])]) if low.any() else None
    ub = (yv < yv[ic]) & (yv > yv[iw])
    for key, i, cls in (("chest", ic, "II"), ("waist", iw, "II"), ("pelvis", ip, "III")):
        if i is None:
            missing[key] = "no section found"
            continue
        back, frnt = prof[valid[i]]
        pt = frnt[np.argmax(frnt[:, 2])] if key == "chest" else (
            back[np.argmax(back[:, 2])] if key == "waist" else back[np.argmin(back[:, 2])])
        lm[key] = Landmark(pt.copy(), cls, CONFIDENCE["profile"])
        out_levels[key] = float(yv[i])
    if ub.sum() >= 3:
        idx = np.flatnonzero(ub)
        slope = np.gradient(front_z[idx], yv[idx])
        iu = idx[int(np.argmax(slope))]
        frnt = prof[valid[iu]][1]
        lm["under_breast"] = Landmark(frnt[np.argmax(frnt[:, 2])].copy(), "III",
                                      CONFIDENCE["weak"])
        out_levels["under_breast"] = float(yv[iu])
    else:
        missing["under_breast"] = "chest and waist too close"
    return lm, missing, out_levels


def _section_point(pts: np.ndarray, c: np.ndarray, axis: np.ndarray, direction: np.ndarray,
                   half: float, radius: float) -> np.ndarray | None:
    """The surface point of a joint's section farthest in a direction.

    Parameters
    ----------
    pts : (N, 3) float array
        The part's points.
    c : (3,) float array
        The joint (the section's centre).
    axis : (3,) unit array
        The limb's axis there (the section's normal).
    direction : (3,) array
        Projected into the section's plane.
    half : float
        Half the slab's thickness.
    radius : float
        Only points this close to ``c`` (another limb segment stays out).

    Returns
    -------
    (3,) float64 array or None when the section is empty
    """
    q = pts - c
    along = q @ axis
    sel = (np.abs(along) <= half) & ((q * q).sum(axis=1) <= radius * radius)
    if not sel.any():
        return None
    dirn = direction - (direction @ axis) * axis
    return pts[sel][np.argmax(q[sel] @ dirn)].copy()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


_Y, _Z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
#: class, confidence grade and which joints it is read at, per limb point
_LIMB = {"wrist": ("II", "joint_boundary"), "elbow": ("II", "profile"),
         "mid_upper_arm": ("III", "profile"), "forearm": ("III", "between"),
         "thigh": ("II", "joint_boundary"), "knee": ("II", "profile"),
         "ankle": ("II", "profile"), "mid_thigh": ("III", "between"), "calf": ("III", "between")}


def _arm_points(B: BodySlabs, pts: np.ndarray, J: dict, landmarks: dict, name: str,
                s: float) -> dict:
    """Wrist, elbow, mid-upper-arm and forearm points on the surface of their
    joints' sections (perpendicular to the limb there): the wrist's and the
    mid-points' lateral points, the elbow's back (the olecranon, on the
    outside of its bend). The finger tip refined: the hand point furthest
    from the wrist (the middle finger continues the hand's axis; seen from
    the armpit the outer fingers of an abducted arm can reach further)."""
    out = {}
    sh = J.get(f"shoulder_{name}")
    root = landmarks[f"armpit_{name}"].position if f"armpit_{name}" in landmarks else sh
    elbow, wrist = J.get(f"elbow_{name}"), J.get(f"wrist_{name}")
    if elbow is None or wrist is None or (sh is None and root is None) or len(pts) < 10:
        return out
    e1 = _unit(elbow - (sh if sh is not None else root))
    e2 = _unit(wrist - elbow)
    half, r = B.s, SURFACE_RADIUS * B.H
    lateral = np.array([s, 0.0, 0.0])
    out["wrist"] = _section_point(pts, wrist, e2, lateral, half, r)
    hand = pts[(pts - wrist) @ e2 > 0]
    if len(hand) >= 10:
        d = np.linalg.norm(hand - wrist, axis=1)
        # a hand much shorter than the usual 0.7-0.85 of the forearm lost
        # its fingers (a scan's field of view): the tip is the data's end
        short = d.max() < SHORT_HAND * np.linalg.norm(wrist - elbow)
        out["finger_tip"] = Landmark(hand[np.argmax(d)].copy(), "I",
                                     CONFIDENCE["cut_off" if short else "part_extreme"])
    back = (e1 - e2) if np.linalg.norm(e1 - e2) > 0.1 else -_Z
    out["elbow"] = _section_point(pts, elbow, _unit(e1 + e2), back, half, r)
    if root is not None:
        mid = root + 0.5 * ((elbow - root) @ e1) * e1
        out["mid_upper_arm"] = _section_point(pts, mid, e1, lateral, half, r)
    out["forearm"] = _section_point(pts, 0.5 * (elbow + wrist), e2, lateral, half, r)
    return out


def _leg_points(B: BodySlabs, pts: np.ndarray, J: dict, landmarks: dict, name: str,
                s: float, levels: dict) -> dict:
    """Thigh, knee, ankle, mid-thigh and calf points on the surface of the
    leg's horizontal sections at their joints: the thigh's (just below the
    crotch), the knee's and the mid-thigh's front, the ankle's lateral point,
    the back of the calf's deepest section."""
    out = {}
    half, r = B.s, LEG_SURFACE_RADIUS * B.H
    crotch = landmarks.get("crotch")
    knee, ankle = J.get(f"knee_{name}"), J.get(f"ankle_{name}")
    if len(pts) < 10:
        return out

    def at(y, dirn):
        q = pts[np.abs(pts[:, 1] - y) <= half]
        if len(q) < 4:
            return None
        c = np.array([0.5 * (q[:, 0].min() + q[:, 0].max()), y,
                      0.5 * (q[:, 2].min() + q[:, 2].max())])
        return _section_point(pts, c, _Y, dirn, half, r)

    if crotch is not None:
        out["thigh"] = at(crotch.position[1] - THIGH_DROP * B.H, _Z)
    lateral = np.array([s, 0.0, 0.0])
    if ankle is not None:
        levels[f"ankle_{name}"] = float(ankle[1])
        out["ankle"] = _section_point(pts, ankle, _Y, lateral, half, r)
    if knee is not None:
        levels[f"knee_{name}"] = float(knee[1])
        out["knee"] = _section_point(pts, knee, _Y, _Z, half, r)
        if crotch is not None:
            out["mid_thigh"] = at(0.5 * (crotch.position[1] + knee[1]), _Z)
        if ankle is not None:
            ys = np.arange(ankle[1] + 2 * B.s, knee[1] - 2 * B.s, B.s)
            depth = [np.ptp(q[:, 2]) if len(q := pts[np.abs(pts[:, 1] - y) <= half]) >= 4 else -1
                     for y in ys]
            if len(ys) and max(depth) > 0:
                out["calf"] = at(ys[int(np.argmax(depth))], -_Z)
    return out


_ARM_POINTS = ("wrist", "elbow", "mid_upper_arm", "forearm")
_LEG_POINTS = ("thigh", "ankle", "knee", "mid_thigh", "calf")
#: The joints whose sections each limb point is read at (their reasons
#: explain a missing point).
_AT_JOINTS = {"wrist": ("elbow", "wrist"), "elbow": ("elbow", "wrist"),
              "mid_upper_arm": ("elbow", "wrist"), "forearm": ("elbow", "wrist"),
              "thigh": ("ankle",), "ankle": ("ankle",), "knee": ("ankle", "knee"),
              "mid_thigh": ("ankle", "knee"), "calf": ("ankle", "knee")}


def limb_points(B: BodySlabs, joints: dict, parts: np.ndarray, landmarks: dict,
                missing_joints: dict, estimated: dict) -> tuple[dict, dict, dict, dict]:
    """The limbs' class II / III points, each on the surface of its joint's
    section (the joint found by its rule, or estimated).

    Parameters
    ----------
    B : BodySlabs
    joints : dict of str -> (3,) array
        Every joint found or estimated.
    parts : (K,) int8 array
    landmarks : dict of str -> Landmark
        Class I (for the armpits, the crotch and the finger tips).
    missing_joints : dict of str -> str
        Why joints could not be placed.
    estimated : dict of str -> str
        Joints that were estimated, and how.

    Returns
    -------
    landmarks, missing, estimated, levels : dict, dict, dict, dict
        ``estimated`` names the points read at an estimated joint;
        ``levels`` holds the ``knee_*`` and ``ankle_*`` section heights.
    """
    lm, missing, est, levels = {}, {}, {}, {}
    for name, s in SIDES:
        pts = B.p[parts == PARTS[f"arm_{name}"]]
        got = _arm_points(B, pts, joints, landmarks, name, s)
        if "finger_tip" in got:
            lm[f"finger_tip_{name}"] = got.pop("finger_tip")
        for k in ("wrist", "elbow", "mid_upper_arm", "forearm"):
            if got.get(k) is not None:
                cls, grade = _LIMB[k]
                lm[f"{k}_{name}"] = Landmark(got[k], cls, CONFIDENCE[grade])
    for name, s in SIDES:
        pts = B.p[parts == PARTS[f"leg_{name}"]]
        got = _leg_points(B, pts, joints, landmarks, name, s, levels)
        for k in _LEG_POINTS:
            if got.get(k) is not None:
                cls, grade = _LIMB[k]
                lm[f"{k}_{name}"] = Landmark(got[k], cls, CONFIDENCE[grade])
    for name, _ in SIDES:
        for k in _ARM_POINTS + _LEG_POINTS:
            key = f"{k}_{name}"
            at = [f"{j}_{name}" for j in _AT_JOINTS[k]]
            if key not in lm:
                why = [missing_joints[j] for j in at if j in missing_joints]
                missing[key] = why[0] if why else "no surface point at its section"
            elif any(j in estimated for j in at):
                lm[key] = Landmark(lm[key].position, lm[key].cls, CONFIDENCE["estimated"])
                est[key] = "at the estimated " + ", ".join(
                    j.replace("_", " ") for j in at if j in estimated)
    return lm, missing, est, levels
