"""The points a measurement's level hangs on, from o3dbody's own result or
from a ground truth (the same definitions then give the truth's values).

Internal frame (X left, Y up, Z front), metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Anchors", "CHAINS", "SIDES"]

SIDES = (("left", 1.0), ("right", -1.0))

#: Skeleton chains a section's piece is told apart by (the nearest one).
CHAINS = {
    "head": ("neck", "head_top"),
    "trunk": ("neck", "chest", "waist", "pelvis"),
    "arm_left": ("shoulder_left", "elbow_left", "wrist_left", "hand_tip_left"),
    "arm_right": ("shoulder_right", "elbow_right", "wrist_right", "hand_tip_right"),
    "leg_left": ("pelvis", "hip_left", "knee_left", "ankle_left", "toe_left"),
    "leg_right": ("pelvis", "hip_right", "knee_right", "ankle_right", "toe_right"),
}


@dataclass(frozen=True)
class Anchors:
    """Named points and the floor of one body.

    Attributes
    ----------
    points : dict of str -> (3,) float array
        Joints (contract names) and the landmarks ``armpit_left/right``,
        ``crotch``.
    floor : float
        Height of the sole plane.
    top : float
        Height of the head top.
    confidence : dict of str -> float
        Per point (1 when not given); an estimated joint has 0.2; ``floor``
        is the sole plane's (0.2 when estimated: feet out of view).
    reasons : dict of str -> str
        Why a point is absent (the run's ``missing``), for the measurements
        that need it.
    """

    points: dict
    floor: float
    top: float
    confidence: dict = field(default_factory=dict)
    reasons: dict = field(default_factory=dict)

    def has(self, *names) -> bool:
        return all(n in self.points for n in names)

    def p(self, name: str) -> np.ndarray:
        return np.asarray(self.points[name], float)

    def conf(self, *names) -> float:
        return float(min([self.confidence.get(n, 1.0) for n in names] or [1.0]))

    @property
    def armpit_y(self) -> float:
        return 0.5 * (self.p("armpit_left")[1] + self.p("armpit_right")[1])

    @property
    def crotch_y(self) -> float:
        return float(self.p("crotch")[1])

    @property
    def trunk_span(self) -> float:
        """T: armpits' mean height above the crotch."""
        return self.armpit_y - self.crotch_y

    @property
    def mid_x(self) -> float:
        """The mid-sagittal plane's X: the crotch's."""
        return float(self.p("crotch")[0])

    def chain_of(self, centre: np.ndarray) -> str | None:
        """The skeleton chain (:data:`CHAINS`) nearest a point (None
        without any)."""
        return self.chains_of(np.asarray(centre, float)[None])[0]

    def chains_of(self, centres: np.ndarray) -> list:
        """The chain nearest each of several points ((P, 3)) in one go (a
        section's pieces): of every chain segment, the one at the least
        distance."""
        a, ab, ab2, names = self._segments()
        c = np.asarray(centres, float).reshape(-1, 3)
        if not len(names):
            return [None] * len(c)
        q = c[:, None, :] - a                                  # (P, S, 3)
        # np.clip's result by its two ufuncs, without its wrapper's cost
        t = np.minimum(np.maximum(np.einsum("psj,sj->ps", q, ab) / ab2, 0.0), 1.0)
        e = q - t[:, :, None] * ab
        return [names[i] for i in np.argmin(np.einsum("psj,psj->ps", e, e), axis=1)]

    def _segments(self):
        if "_seg" not in self.__dict__:
            a, b, names = [], [], []
            for k, chain in CHAINS.items():
                pts = [self.p(n) for n in chain if n in self.points]
                for p, q in zip(pts[:-1], pts[1:]):
                    a.append(p)
                    b.append(q)
                    names.append(k)
            a, b = np.array(a).reshape(-1, 3), np.array(b).reshape(-1, 3)
            ab = b - a    # a run asks for hundreds of pieces' chains: once
            object.__setattr__(self, "_seg", (a, ab, np.maximum(
                np.einsum("ij,ij->i", ab, ab), 1e-18), names))
        return self.__dict__["_seg"]
