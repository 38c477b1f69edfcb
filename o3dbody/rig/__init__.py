"""The rigged model: skin weights on the sweep surface, glTF and BVH export,
posing by joint angles, stacks of bodies for example-based modelling
(docs/rig.md)."""

from .model import Rig, build_rig, rig_from_bundle, rig_from_result  # noqa: F401
from .pose import Pose, parse_angles, pose_rig  # noqa: F401
from .skin import JOINT_ORDER, Skin, skin_weights  # noqa: F401
