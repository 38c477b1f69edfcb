"""Skeleton stage: joints at the centres of the sections at the feature
points (paper section 2.3), bones linking them in one tree rooted at the
pelvis."""

from .estimate import estimate_joints, mirror_short_arms
from .joints import (ArmJoints, Joints, LegJoints, TrunkJoints, hips_at, limb_joints,
                     trunk_joints)
from .tree import BONES, JOINTS, Skeleton, build_skeleton, initial_skeleton

__all__ = ["BONES", "JOINTS", "Skeleton", "build_skeleton", "initial_skeleton", "Joints",
           "TrunkJoints", "ArmJoints", "LegJoints", "trunk_joints", "hips_at", "limb_joints",
           "estimate_joints", "mirror_short_arms"]
