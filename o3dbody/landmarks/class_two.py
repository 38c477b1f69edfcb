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

from ..tolerances import (CHEST_SPAN, CONFIDENCE, SHORT_HAND, SURFACE_RADIUS,
                          TORSO_MIDLINE_BAND, WAIST_FLOOR)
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


def _surface(pts: np.ndarray, c: np.ndarray, dirn: np.ndarray, radius: float) -> np.ndarray:
    """The point of ``pts`` within ``radius`` of ``c`` farthest along
    ``dirn`` (``c`` itself when there is none)."""
    near = pts[np.linalg.norm(pts - c, axis=1) < radius]
    if len(near) == 0:
        return c.copy()
    return near[np.argmax((near - c) @ dirn)].copy()


def _arm_points(B: BodySlabs, arm, s: float, name: str, lm: dict) -> None:
    """Wrist, elbow, mid-upper-arm and forearm points at the arm's joint
    sections; the finger tip refined as the hand point furthest from the
    wrist (the middle finger continues the hand's axis; seen from the
    armpit the outer fingers of an abducted arm can reach further)."""
    pts, elbow, wrist = arm.points, arm.elbow, arm.wrist
    e1, e2 = arm.upper_arm, arm.forearm
    r = SURFACE_RADIUS * B.H
    lateral = np.array([s, 0.0, 0.0])
    lm[f"wrist_{name}"] = Landmark(_surface(pts, wrist, lateral, r), "II",
                                   CONFIDENCE["joint_boundary"])
    hand = pts[(pts - wrist) @ e2 > 0]
    if len(hand) >= 10:
        d = np.linalg.norm(hand - wrist, axis=1)
        # a hand much shorter than the usual 0.7-0.85 of the forearm lost
        # its fingers (a scan's field of view): the tip is the data's end
        short = d.max() < SHORT_HAND * np.linalg.norm(wrist - elbow)
        lm[f"finger_tip_{name}"] = Landmark(hand[np.argmax(d)].copy(), "I",
                                            CONFIDENCE["cut_off" if short else "part_extreme"])
    back = -e1 - e2 if np.linalg.norm(e1 - e2) > 0.1 else np.array([0, 0, -1.0])
    lm[f"elbow_{name}"] = Landmark(_surface(pts, elbow, back, r), "II", CONFIDENCE["profile"])
    mid = arm.root + 0.5 * ((elbow - arm.root) @ e1) * e1
    lm[f"mid_upper_arm_{name}"] = Landmark(_surface(pts, mid, lateral, r), "III",
                                           CONFIDENCE["profile"])
    lm[f"forearm_{name}"] = Landmark(_surface(pts, 0.5 * (elbow + wrist), lateral, r), "III",
                                     CONFIDENCE["between"])


def _leg_points(B: BodySlabs, leg, s: float, name: str, region: np.ndarray, lm: dict,
                levels: dict) -> None:
    """Thigh, ankle, knee, mid-thigh and calf points on the leg's sections."""
    ys, cen, zmin, zmax, ok = leg.ys, leg.centres, leg.zmin, leg.zmax, leg.ok
    if leg.thigh is None:
        return
    i0 = leg.thigh
    lm[f"thigh_{name}"] = Landmark(np.array([cen[i0, 0], ys[i0], zmax[i0]]), "II",
                                   CONFIDENCE["joint_boundary"])
    if leg.ankle is None:
        return
    ya = leg.ankle_level
    levels[f"ankle_{name}"] = ya
    pa = B.p[region & (np.abs(B.p[:, 1] - ya) < B.s)]
    if len(pa):
        lm[f"ankle_{name}"] = Landmark(pa[np.argmax(s * pa[:, 0])].copy(), "II",
                                       CONFIDENCE["profile"])
    if leg.knee is None:
        return
    yk, ik = leg.knee_level, leg.knee_index
    levels[f"knee_{name}"] = yk
    lm[f"knee_{name}"] = Landmark(np.array([leg.knee[0], yk, zmax[ik]]), "II",
                                  CONFIDENCE["profile"])
    im = int(np.argmin(np.abs(ys - 0.5 * (leg.crotch_level + yk))))
    if ok[im]:
        lm[f"mid_thigh_{name}"] = Landmark(np.array([cen[im, 0], ys[im], zmax[im]]), "III",
                                           CONFIDENCE["between"])
    calf = np.flatnonzero(ok & (ys > ya + 2 * B.s) & (ys < yk - 2 * B.s))
    if len(calf):
        ic = calf[np.argmax(leg.depth[calf])]
        lm[f"calf_{name}"] = Landmark(np.array([cen[ic, 0], ys[ic], zmin[ic]]), "III",
                                      CONFIDENCE["between"])


_ARM_POINTS = ("wrist", "elbow", "mid_upper_arm", "forearm")
_LEG_POINTS = ("thigh", "ankle", "knee", "mid_thigh", "calf")
#: The joints whose sections each limb point is read at (their reasons
#: explain a missing point).
_AT_JOINTS = {"wrist": ("elbow", "wrist"), "elbow": ("elbow", "wrist"),
              "mid_upper_arm": ("elbow", "wrist"), "forearm": ("elbow", "wrist"),
              "thigh": ("ankle",), "ankle": ("ankle",), "knee": ("ankle", "knee"),
              "mid_thigh": ("ankle", "knee"), "calf": ("ankle", "knee")}


def limb_points(B: BodySlabs, joints, parts: np.ndarray) -> tuple[dict, dict, dict]:
    """The limbs' class II / III points at their joints' sections.

    Parameters
    ----------
    B : BodySlabs
    joints : o3dbody.skeleton.joints.Joints
    parts : (K,) int8 array

    Returns
    -------
    landmarks, missing, levels : dict, dict, dict
        ``levels`` holds the ``knee_*`` and ``ankle_*`` section heights. A
        limb point that is missing gets its joint's reason.
    """
    lm, missing, levels = {}, {}, {}
    for name, s in SIDES:
        arm = joints.arms.get(name)
        if arm is not None and arm.wrist is not None:
            _arm_points(B, arm, s, name, lm)
    for name, s in SIDES:
        leg = joints.legs.get(name)
        if leg is not None:
            _leg_points(B, leg, s, name, parts == PARTS[f"leg_{name}"], lm, levels)
    for name, _ in SIDES:
        for k in _ARM_POINTS + _LEG_POINTS:
            key = f"{k}_{name}"
            if key not in lm:
                why = [joints.missing[f"{j}_{name}"] for j in _AT_JOINTS[k]
                       if f"{j}_{name}" in joints.missing]
                missing[key] = why[0] if why else "no surface point at its section"
    return lm, missing, levels
