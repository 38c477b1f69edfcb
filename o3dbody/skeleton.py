"""Skeleton stage: joints at the centres of the sections at the feature
points (paper section 2.3), bones linking them in one tree rooted at the
pelvis.

Two joints are not section centres but centres of rotation, placed the way
an animator would:

- ``shoulder_*`` (gleno-humeral): between the armpit and the shoulder point
  in height (``SHOULDER_HEIGHT`` of the way up), on the arm's axis laterally
  (the armpit's x moved out by ``SHOULDER_OUT`` of the armpit-to-shoulder
  height) and at the depth of the arm root;
- ``hip_*`` (femoral head): above the crotch by ``HIP_UP`` of the stature,
  at ``HIP_OUT`` times the lateral offset of the thigh section's centre just
  below the crotch, at the thigh centre's depth.

The fractions were measured on the MakeHuman rig (scripts/calibrate.py
prints them); they are anatomical proportions, not per-body fits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .features import SIDES, FeatureResult

__all__ = ["Skeleton", "build_skeleton", "initial_skeleton", "BONES", "JOINTS"]

SHOULDER_HEIGHT = 0.45
SHOULDER_OUT = 0.10
HIP_UP = 0.045
HIP_OUT = 1.0

#: parent -> child, one tree rooted at the pelvis.
BONES = [("pelvis", "waist"), ("waist", "chest"), ("chest", "neck"), ("neck", "head_top")]
for _n, _ in SIDES:
    BONES += [("chest", f"shoulder_{_n}"), (f"shoulder_{_n}", f"elbow_{_n}"),
              (f"elbow_{_n}", f"wrist_{_n}"), (f"wrist_{_n}", f"hand_tip_{_n}"),
              ("pelvis", f"hip_{_n}"), (f"hip_{_n}", f"knee_{_n}"),
              (f"knee_{_n}", f"ankle_{_n}"), (f"ankle_{_n}", f"toe_{_n}")]
JOINTS = ["pelvis"] + [c for _, c in BONES]


@dataclass(frozen=True)
class Skeleton:
    """Joints (internal frame, metres) and parent->child bones.

    Attributes
    ----------
    joints : dict of str -> (3,) float64 array
    bones : list of (str, str)
        Only bones whose two joints exist.
    missing : dict of str -> str
        Joints that could not be placed and why.
    """

    joints: dict
    bones: list
    missing: dict = field(default_factory=dict)


def initial_skeleton(f: FeatureResult) -> Skeleton:
    """The paper's initial skeleton (figure 6a) from the class I points:
    calvaria, neck, armpits, finger tips, crotch, toe tips."""
    lm = f.landmarks
    j = {}
    for k in ("calvaria", "neck", "crotch"):
        if k in lm:
            j[k] = lm[k].position.copy()
    for n, _ in SIDES:
        for k in ("armpit", "finger_tip", "toe_tip"):
            if f"{k}_{n}" in lm:
                j[f"{k}_{n}"] = lm[f"{k}_{n}"].position.copy()
    bones = [("crotch", "neck"), ("neck", "calvaria")]
    for n, _ in SIDES:
        bones += [("neck", f"armpit_{n}"), (f"armpit_{n}", f"finger_tip_{n}"),
                  ("crotch", f"toe_tip_{n}")]
    return Skeleton(j, [b for b in bones if b[0] in j and b[1] in j])


def build_skeleton(f: FeatureResult) -> Skeleton:
    """The final skeleton (figure 6b) from class I and II points.

    Parameters
    ----------
    f : FeatureResult

    Returns
    -------
    Skeleton
    """
    lm, c = f.landmarks, f.centres
    j: dict[str, np.ndarray] = {}
    missing: dict[str, str] = {}
    if "calvaria" in lm:
        j["head_top"] = lm["calvaria"].position.copy()
    for k in ("neck", "chest", "waist", "pelvis"):
        if k in c:
            j[k] = np.asarray(c[k], float).copy()
    stature = lm["calvaria"].position[1] - 0.0 if "calvaria" in lm else 1.7
    for n, s in SIDES:
        pit, sh = lm.get(f"armpit_{n}"), lm.get(f"shoulder_{n}")
        if pit is not None and sh is not None:
            a, b = pit.position, sh.position
            dy = b[1] - a[1]
            root = c.get(f"arm_root_{n}", 0.5 * (a + b))
            j[f"shoulder_{n}"] = np.array([a[0] + s * SHOULDER_OUT * dy,
                                           a[1] + SHOULDER_HEIGHT * dy, root[2]])
        for k in ("elbow", "wrist", "knee", "ankle"):
            if f"{k}_{n}" in c:
                j[f"{k}_{n}"] = np.asarray(c[f"{k}_{n}"], float).copy()
        if f"finger_tip_{n}" in lm:
            j[f"hand_tip_{n}"] = lm[f"finger_tip_{n}"].position.copy()
        if f"toe_tip_{n}" in lm:
            j[f"toe_{n}"] = lm[f"toe_tip_{n}"].position.copy()
        if f"hip_{n}" in c:
            j[f"hip_{n}"] = np.asarray(c[f"hip_{n}"], float).copy()
    for name in JOINTS:
        if name not in j:
            missing[name] = "its feature point or section was not found"
    bones = [b for b in BONES if b[0] in j and b[1] in j]
    return Skeleton(j, bones, missing)
