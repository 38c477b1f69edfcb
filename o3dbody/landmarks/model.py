"""What the landmark stage hands on: the part labels, the landmark type and
the typed results of its steps (class I, then class II / III)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["PARTS", "SIDES", "Landmark", "Gap", "ClassOne", "LandmarkSet"]

#: Part labels of the six-part segmentation (the paper's figure 1).
PARTS = {"unassigned": -1, "head": 0, "torso": 1, "arm_left": 2, "arm_right": 3,
         "leg_left": 4, "leg_right": 5}

#: The body's sides and their sign along internal X (the subject's left).
SIDES = (("left", 1.0), ("right", -1.0))


@dataclass(frozen=True)
class Landmark:
    """A feature point.

    Attributes
    ----------
    position : (3,) float64 array
        Internal frame, metres.
    cls : {'I', 'II', 'III'}
        The paper's class.
    confidence : float
        In [0, 1]: how directly its rule reads it off the data
        (:data:`o3dbody.tolerances.CONFIDENCE`).
    """

    position: np.ndarray
    cls: str
    confidence: float


@dataclass(frozen=True)
class Gap:
    """Where a gap was found (under an arm, between the legs): the paper's
    section and ray-pair scan, from which its apex is searched.

    Attributes
    ----------
    x0, x1 : float
        The x range the ray pairs scanned (the gap, widened by a margin).
    y : float
        Height of the last section where its two sides were apart.
    contact : bool
        The two sides touch below it (thighs in contact: the crotch is where
        the grooves between them meet the pelvis, not a vault's top).
    """

    x0: float
    x1: float
    y: float
    contact: bool = False


@dataclass(frozen=True)
class ClassOne:
    """The class I points found on the whole body before any part exists.

    Attributes
    ----------
    landmarks : dict of str -> Landmark
        ``calvaria``, ``armpit_*`` and ``crotch`` (the paper's ray-pair
        midpoints), ``shoulder_*``, ``neck``.
    missing : dict of str -> str
        Those not found, with the reason.
    levels : dict of str -> float
        Heights of their horizontal sections: ``armpit_*`` (the first joined
        section above each arm's gap), ``crotch``, ``neck``.
    gaps : dict of str -> Gap
        ``armpit_*``, ``crotch``.
    arm_roots : dict of str -> (int, int)
        Per side, the first level (index) below the armpit where the arm is a
        loop of its own and that loop's label: the segmentation's seeds.
    neck_loop : (M,) int64 array or None
        Cloud indices of the neck section's loop.
    """

    landmarks: dict
    missing: dict
    levels: dict
    gaps: dict = field(default_factory=dict)
    arm_roots: dict = field(default_factory=dict)
    neck_loop: np.ndarray | None = None


@dataclass(frozen=True)
class LandmarkSet:
    """Every feature point of a body and its six parts.

    Attributes
    ----------
    landmarks : dict of str -> Landmark
        Classes I, II and III (body.json names).
    missing : dict of str -> str
        Landmarks that could not be found, with the reason.
    parts : (K,) int8 array
        Part label per cloud point (:data:`PARTS`).
    levels : dict of str -> float
        Heights (internal y, metres) of the horizontal key sections: armpit
        sections per side, crotch, neck, chest, waist, pelvis, under-breast,
        knees, ankles.
    raypairs : dict of str -> (3,) array
        The paper's ray-pair points ``armpit_*``, ``crotch`` (the landmarks
        are the gaps' apexes, as docs/body-json.md defines them).
    estimated : dict of str -> str
        Landmarks read at an estimated joint (in ``landmarks`` too), and why.
    floor : float or None
        The floor's height, estimated when the feet are out of view (None
        when they are in view: the lowest point is the sole).
    floor_unseen : str or None
        Why the floor could not be estimated either (the feet out of view,
        and the armpits too close under the scan's top: its head's top is
        cut off too); the lowest point then stands in for the sole, and
        nothing measured from it is a height.
    height_order : (K,) int64 array or None
        The cloud's point indices by increasing height (stable), as the
        slabs sorted them: the measurement stage's sections reuse it.
    """

    landmarks: dict
    missing: dict
    parts: np.ndarray
    levels: dict = field(default_factory=dict)
    raypairs: dict = field(default_factory=dict)
    estimated: dict = field(default_factory=dict)
    floor: float | None = None
    floor_unseen: str | None = None
    height_order: np.ndarray | None = field(default=None, repr=False)
