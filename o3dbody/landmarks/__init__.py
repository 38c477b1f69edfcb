"""Feature-point stage: the paper's section 2.1-2.2, point-cloud first.

Hierarchy as in the paper, each step a call with a typed result (the
pipeline chains them, :func:`o3dbody.pipeline.find_points`):

1. class I on the whole body (:func:`find_class_one`): calvaria; armpits and
   crotch (horizontal cuts until the section splits, then the noise-robust
   ray-pair scan parallel to Z over the gap); shoulders; neck;
2. the six parts (:func:`segment_parts`) from planes through the armpits
   (normal X), the neck and the crotch (normal Y), and below the armpits by
   following the horizontal sections' loops down; then the finger and toe
   tips (:func:`find_tips`);
3. the trunk's joints (:func:`o3dbody.skeleton.trunk_joints`) place the
   contract's armpits and crotch, the apex of each gap
   (:func:`gap_apexes`);
4. class II / III inside each part: the torso's on its horizontal sections
   (:func:`torso_points`), the limbs' at their joints' sections
   (:func:`limb_points`, after :func:`o3dbody.skeleton.limb_joints`).

Every tolerance derives from the working ``spacing`` or the stature
(:mod:`o3dbody.tolerances`). A point that cannot be found is reported in
``missing`` with the reason, never replaced by a guess.
"""

from .class_one import find_class_one, find_tips, gap_apexes, ray_pairs
from .class_two import limb_points, torso_points
from .model import PARTS, SIDES, ClassOne, Gap, Landmark, LandmarkSet
from .segment import segment_parts
from .slabs import BodySlabs

__all__ = ["PARTS", "SIDES", "Landmark", "LandmarkSet", "ClassOne", "Gap", "BodySlabs",
           "find_class_one", "segment_parts", "find_tips", "gap_apexes", "torso_points",
           "limb_points", "ray_pairs"]
