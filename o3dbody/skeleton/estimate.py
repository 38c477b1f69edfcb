"""Joints the section rules could not place, estimated from what was found.

One missing joint must not sink a run: where a limb's or the spine's joint
cannot be read off its sections (a hole in a scan, an arm too close to the
body), it is placed from the body's own found points by a proportion
(:data:`o3dbody.tolerances.ESTIMATES`, MakeHuman means over the 11 rest
bodies), listed under ``estimated`` in body.json with the rule used. The
frame points (neck, armpits, crotch) are never estimated: without them the
body has no frame to estimate in.

Nothing is extrapolated beyond the data: an ankle is estimated only where the
leg's points reach down to the floor (feet out of view stay missing).
"""

from __future__ import annotations

import numpy as np

from ..landmarks.model import PARTS, SIDES, Landmark
from ..landmarks.slabs import BodySlabs
from ..tolerances import ARM_REACH_MIN, CONFIDENCE, ESTIMATES, RULES
from .joints import ankle_on_sole, toe_height

__all__ = ["estimate_joints", "mirror_short_arms"]


def _section_centre(B: BodySlabs, mask: np.ndarray, y: float) -> np.ndarray | None:
    """Centre (x, z middle of the extent) of the points of ``mask`` in the
    horizontal slab at height y, or None when it is empty."""
    idx = B.slab(y, B.s)
    q = B.p[idx[mask[idx]]]
    if len(q) < 4:
        return None
    return np.array([0.5 * (q[:, 0].min() + q[:, 0].max()), y, 0.5 * (q[:, 2].min() + q[:, 2].max())])


def _across_centre(B: BodySlabs, mask: np.ndarray, p: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Centre of the points of ``mask`` in the slab through ``p``
    perpendicular to ``axis`` (a limb's section: on the limb even where it
    bends away from the line it was estimated on), ``p`` itself when empty."""
    axis = axis / np.linalg.norm(axis)
    q = B.p[mask]
    sel = q[np.abs((q - p) @ axis) < B.s]
    sel = sel[np.linalg.norm(sel - p, axis=1) < ESTIMATES["limb_reach"] * B.H]
    return sel.mean(axis=0) if len(sel) >= 8 else np.asarray(p, float)


def estimate_joints(B: BodySlabs, landmarks: dict, levels: dict, parts: np.ndarray,
                    joints: dict, floor_known: bool = True,
                    sole: float | None = None) -> tuple[dict, dict]:
    """Estimates of the joints ``joints`` lacks.

    Parameters
    ----------
    B : BodySlabs
    landmarks : dict of str -> Landmark
    levels : dict of str -> float
        The class I sections' heights.
    parts : (K,) int8 array
    joints : dict of str -> (3,) array
        The joints found by their rules.
    floor_known : bool
        False where no floor could be placed (a scan cut at the legs and
        the head): ``B``'s lowest point is then no sole to put an ankle,
        and so a knee or toe, a share of the stature above.
    sole : float, optional
        The sole plane's height where it is not ``B``'s floor
        (:func:`o3dbody.skeleton.limb_joints`).

    Returns
    -------
    estimates : dict of str -> (3,) array
    reasons : dict of str -> str
        How each was estimated.
    """
    H, lm = B.H, landmarks
    J = dict(joints)
    out, why = {}, {}

    def put(name, pos, reason):
        J[name] = out[name] = np.asarray(pos, float)
        why[name] = reason

    crotch = lm.get("crotch")
    for name, s in SIDES:
        if f"hip_{name}" not in J and crotch is not None:
            put(f"hip_{name}", crotch.position + np.array([s * ESTIMATES["hip_lateral"] * H,
                                                           RULES["hip_up"] * H, 0.0]),
                f"{ESTIMATES['hip_lateral']} of the stature beside and {RULES['hip_up']} above "
                "the crotch")
    pits = [lm[f"armpit_{n}"].position[1] if f"armpit_{n}" in lm else levels[f"armpit_{n}"]
            for n, _ in SIDES if f"armpit_{n}" in levels]
    if "chest" not in J and pits:
        c = _section_centre(B, parts == PARTS["torso"],
                            float(np.mean(pits)) - RULES["chest_drop"] * H)
        if c is not None:
            put("chest", c, "the centre of the torso's section at the armpits")
    if "waist" not in J and pits and crotch is not None:
        y = crotch.position[1] + RULES["waist_level"] * (float(np.mean(pits)) - crotch.position[1])
        c = _section_centre(B, parts == PARTS["torso"], y)
        if c is not None:
            put("waist", c, f"the centre of the torso's section {RULES['waist_level']} of the way "
                            "from the crotch to the armpits")
    if "pelvis" not in J and "hip_left" in J and "hip_right" in J:
        put("pelvis", 0.5 * (J["hip_left"] + J["hip_right"]) + np.array(
            [0.0, RULES["pelvis_up"] * H, 0.0]), "between the hips")
    for name, s in SIDES:
        pit, tip = lm.get(f"armpit_{name}"), lm.get(f"finger_tip_{name}")
        if pit is not None and f"shoulder_{name}" not in J:
            top = lm.get(f"shoulder_{name}")
            rise = (top.position[1] - pit.position[1]) if top is not None else \
                ESTIMATES["shoulder_above_armpit"] * H
            put(f"shoulder_{name}", pit.position + np.array([0.0, RULES["shoulder_height"] * rise,
                                                             0.0]),
                f"{RULES['shoulder_height']} of the way from the armpit up to the shoulder point")
        if pit is not None and tip is not None:
            root, d = pit.position, tip.position - pit.position
            arm = parts == PARTS[f"arm_{name}"]
            if f"wrist_{name}" not in J:
                put(f"wrist_{name}", _across_centre(B, arm, root + ESTIMATES["wrist_along_arm"] * d,
                                                    d),
                    f"the arm's section {ESTIMATES['wrist_along_arm']} of the way from the armpit "
                    "to the finger tip")
            if f"elbow_{name}" not in J:
                sh = J[f"shoulder_{name}"]
                put(f"elbow_{name}", _across_centre(
                    B, arm, sh + RULES["elbow_fraction"] * (J[f"wrist_{name}"] - sh),
                    J[f"wrist_{name}"] - sh),
                    f"the arm's section {RULES['elbow_fraction']} of the way from the shoulder to "
                    "the wrist")
        leg = parts == PARTS[f"leg_{name}"]
        hip = J.get(f"hip_{name}")
        if f"ankle_{name}" not in J and leg.any() and floor_known and \
                (ya := ankle_on_sole(B, leg, sole)) is not None:
            c = _section_centre(B, leg, ya)
            if c is not None:
                put(f"ankle_{name}", c, f"the centre of the leg's section {ESTIMATES['ankle_height']} "
                                        "of the stature above the sole")
        if f"knee_{name}" not in J and hip is not None and f"ankle_{name}" in J:
            y = hip[1] + RULES["knee_fraction"] * (J[f"ankle_{name}"][1] - hip[1])
            c = _section_centre(B, leg, y)
            if c is not None:
                put(f"knee_{name}", c, f"the centre of the leg's section {RULES['knee_fraction']} "
                                       "of the way from the hip down to the ankle")
        toe = lm.get(f"toe_tip_{name}")
        if f"toe_{name}" not in J and toe is not None and f"ankle_{name}" in J:
            a = J[f"ankle_{name}"]
            t = a + RULES["toe_fraction"] * (toe.position - a)
            t[1] = toe_height(B, sole)
            put(f"toe_{name}", t, f"{RULES['toe_fraction']} of the way from the ankle to the toe tip")
    return out, why


def mirror_short_arms(landmarks: dict, joints: dict) -> tuple[dict, dict, dict]:
    """A short arm's tip, wrist and elbow, mirrored from the other arm.

    An arm part whose finger tip lies less than :data:`ARM_REACH_MIN` times
    the armpit's height above the crotch from its armpit stopped where the
    scan never saw between forearm and hip: its tip, wrist and elbow lie on
    the upper arm. Where the other arm reaches that far, its tip, wrist and
    elbow are mirrored across the plane midway between the armpits (a scan
    pose is near-symmetric; these are estimates, confidence
    ``CONFIDENCE['estimated']``). Both arms short: nothing changes.

    Parameters
    ----------
    landmarks : dict of str -> Landmark
        With the armpits, the crotch and the finger tips.
    joints : dict of str -> (3,) array
        The joints found (and estimated) so far.

    Returns
    -------
    tips : dict of str -> Landmark
        ``finger_tip_*`` to replace.
    moved : dict of str -> (3,) array
        ``elbow_*``, ``wrist_*`` to replace.
    reasons : dict of str -> str
        How each of those was placed.
    """
    cr = landmarks.get("crotch")
    reach = {}
    for name, _ in SIDES:
        pit, tip = landmarks.get(f"armpit_{name}"), landmarks.get(f"finger_tip_{name}")
        span = None if cr is None or pit is None else pit.position[1] - cr.position[1]
        if tip is not None and span is not None and span > 0:
            reach[name] = float(np.linalg.norm(tip.position - pit.position)) / span
    tips, moved, why = {}, {}, {}
    if len(reach) < 2:
        return tips, moved, why
    mid = 0.5 * (landmarks["armpit_left"].position[0] + landmarks["armpit_right"].position[0])

    def mirror(p):
        q = np.array(p, float)
        q[0] = 2.0 * mid - q[0]
        return q

    for name, other in (("left", "right"), ("right", "left")):
        if reach[name] >= ARM_REACH_MIN or reach[other] < ARM_REACH_MIN:
            continue
        how = (f"mirrored from the {other} arm: the {name} arm part stops "
               f"{reach[name]:.2f} times the armpit's height above the crotch from the "
               f"armpit, short of any arm ({ARM_REACH_MIN}; the forearm joins the torso)")
        tips[f"finger_tip_{name}"] = Landmark(mirror(landmarks[f"finger_tip_{other}"].position),
                                              "I", CONFIDENCE["estimated"])
        why[f"finger_tip_{name}"] = how
        for k in ("elbow", "wrist"):
            if f"{k}_{other}" in joints:
                moved[f"{k}_{name}"] = mirror(joints[f"{k}_{other}"])
                why[f"{k}_{name}"] = how
    return tips, moved, why
