"""The skeleton's tree: joints linked by bones, one tree rooted at the
pelvis (the paper's figure 6); the joints themselves come from
:mod:`o3dbody.skeleton.joints`, the head top and hand tips are the calvaria
and finger tip points."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..landmarks.model import SIDES

__all__ = ["Skeleton", "build_skeleton", "initial_skeleton", "BONES", "JOINTS"]

#: parent -> child, one tree rooted at the pelvis.
BONES = [("pelvis", "waist"), ("waist", "chest"), ("chest", "neck"), ("neck", "head_top")]
for _n, _ in SIDES:
    BONES += [("chest", f"shoulder_{_n}"), (f"shoulder_{_n}", f"elbow_{_n}"),
              (f"elbow_{_n}", f"wrist_{_n}"), (f"wrist_{_n}", f"hand_tip_{_n}"),
              ("pelvis", f"hip_{_n}"), (f"hip_{_n}", f"knee_{_n}"),
              (f"knee_{_n}", f"ankle_{_n}"), (f"ankle_{_n}", f"toe_{_n}")]
#: Every joint name, the root first.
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


def initial_skeleton(landmarks: dict) -> Skeleton:
    """The paper's initial skeleton (figure 6a) from the class I points:
    calvaria, neck, armpits, finger tips, crotch, toe tips."""
    lm = landmarks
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


def build_skeleton(landmarks: dict, joints: dict) -> Skeleton:
    """The final skeleton (figure 6b).

    Parameters
    ----------
    landmarks : dict of str -> Landmark
        For the head top (calvaria) and the hand tips (finger tips).
    joints : dict of str -> (3,) array
        The section joints (:attr:`o3dbody.skeleton.joints.Joints.joints`).

    Returns
    -------
    Skeleton
        Joints in a fixed order: the trunk's, then per side the arm's and
        leg's.
    """
    lm = landmarks
    j: dict[str, np.ndarray] = {}
    if "calvaria" in lm:
        j["head_top"] = lm["calvaria"].position.copy()
    for k in ("neck", "chest", "waist", "pelvis"):
        if k in joints:
            j[k] = np.asarray(joints[k], float).copy()
    for n, _ in SIDES:
        for k in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "toe"):
            if f"{k}_{n}" in joints:
                j[f"{k}_{n}"] = np.asarray(joints[f"{k}_{n}"], float).copy()
        if f"finger_tip_{n}" in lm:
            j[f"hand_tip_{n}"] = lm[f"finger_tip_{n}"].position.copy()
    missing = {name: "its feature point or section was not found"
               for name in JOINTS if name not in j}
    bones = [b for b in BONES if b[0] in j and b[1] in j]
    return Skeleton(j, bones, missing)
