"""Skeleton stage: joints at the centres of the sections at the feature
points (paper section 2.3), bones linking them in one tree rooted at the
pelvis.

The joint positions are read off the sections by :mod:`o3dbody.features`
(``FeatureResult.centres``); the rule behind each, and the proportions
calibrated on the MakeHuman bodies, are listed in
:data:`o3dbody.features.RULES`:

- ``elbow_*``: where the two straight segments fitted to the arm's
  centreline (section centres) meet — the bend of the arm;
- ``wrist_*``: centre of the section perpendicular to the forearm at the
  distal end of its thinnest stretch, where the hand widens;
- ``knee_*``: in the leg's horizontal section at a fraction of the
  hip-to-ankle height (its centre across, a fraction of its depth);
- ``ankle_*``: on the shin's axis where the section starts to run forward
  into the foot;
- ``shoulder_*`` (gleno-humeral centre of rotation): on the upper arm's
  axis, between the armpit and shoulder points in height, at a fraction of
  the sagittal section's depth;
- ``hip_*`` (femoral head): above the crotch, over the centre of the thigh
  section, at a fraction of its depth;
- ``neck``: in the section where the perimeter settles (base of the neck);
- ``chest``, ``waist``: on the torso's centre line at the armpit level and
  at a fraction of the crotch-to-armpit height; ``pelvis`` between the hips;
- ``toe_*`` (ball of the foot): a fraction of the way from the ankle joint
  to the toe tip; ``head_top``, ``hand_tip_*``: the calvaria and finger
  tip points.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .features import SIDES, FeatureResult

__all__ = ["Skeleton", "build_skeleton", "initial_skeleton", "BONES", "JOINTS"]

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
    for k, src in (("neck", "neck"), ("chest", "chest_joint"), ("waist", "waist_joint"),
                   ("pelvis", "pelvis_joint")):
        if src in c:
            j[k] = np.asarray(c[src], float).copy()
    for n, _ in SIDES:
        for k in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "toe"):
            if f"{k}_{n}" in c:
                j[f"{k}_{n}"] = np.asarray(c[f"{k}_{n}"], float).copy()
        if f"finger_tip_{n}" in lm:
            j[f"hand_tip_{n}"] = lm[f"finger_tip_{n}"].position.copy()
    for name in JOINTS:
        if name not in j:
            missing[name] = "its feature point or section was not found"
    bones = [b for b in BONES if b[0] in j and b[1] in j]
    return Skeleton(j, bones, missing)
