"""The subject's frame and units, and the maps between input and internal frame.

Internally everything works in the paper's frame: X = subject's left, Y = up
(head-wards), Z = front (the way the subject faces), in metres. A
:class:`Frame` holds where those axes point in the input's coordinates, the
input's units and an origin, so results can be reported back in the input's
own frame and units.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["METRES_PER_UNIT", "UNITS_PER_METRE", "AXES", "Frame", "axis_vector"]

#: Metres per input unit.
METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001}
#: Input units per metre (exact reciprocals: 1, 100, 1000).
UNITS_PER_METRE = {k: 1.0 / v for k, v in METRES_PER_UNIT.items()}
AXES = ("x", "-x", "y", "-y", "z", "-z")


def axis_vector(name: str) -> np.ndarray:
    """Unit vector of an axis name such as ``'-z'``.

    Returns
    -------
    (3,) float64 array
    """
    if name not in AXES:
        raise ValueError(f"axis must be one of {' '.join(AXES)}, got {name!r}")
    v = np.zeros(3)
    v["xyz".index(name[-1])] = -1.0 if name.startswith("-") else 1.0
    return v


@dataclass(frozen=True)
class Frame:
    """Subject frame in input coordinates.

    Attributes
    ----------
    up, front, left : (3,) float64 arrays
        Orthonormal, right-handed: ``left = up x front`` (the paper's
        X = Y x Z).
    units : {'m', 'cm', 'mm'}
    origin : (3,) float64 array
        Input-frame point that maps to the internal origin (on the floor
        below the body, so internal y is height above the soles).
    confidence : dict
        Confidence in [0, 1] of each detected quantity ('up', 'front', 'units').
    """

    up: np.ndarray
    front: np.ndarray
    left: np.ndarray
    units: str
    origin: np.ndarray
    confidence: dict = field(default_factory=dict)

    @property
    def scale(self) -> float:
        """Metres per input unit."""
        return METRES_PER_UNIT[self.units]

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) rows [left, up, front]: input direction -> internal axes."""
        return np.stack([self.left, self.up, self.front])

    def to_internal(self, points: np.ndarray) -> np.ndarray:
        """Input-frame points (N, 3) -> internal paper frame in metres (N, 3)."""
        return (np.asarray(points, float) - self.origin) @ self.rotation.T * self.scale

    def to_input(self, points: np.ndarray) -> np.ndarray:
        """Internal points (N, 3) or (3,) in metres -> input frame and units."""
        p = np.asarray(points, float)
        return p / self.scale @ self.rotation + self.origin

    def directions_to_input(self, vectors: np.ndarray) -> np.ndarray:
        """Internal direction vectors (N, 3) -> input frame (unit length kept)."""
        return np.asarray(vectors, float) @ self.rotation

    def length_to_input(self, metres: float) -> float:
        """A length in metres -> input units."""
        return float(metres) / self.scale

    def to_json(self) -> dict:
        r = lambda v: [round(float(x), 6) for x in v]  # noqa: E731
        return {"up": r(self.up), "front": r(self.front), "left": r(self.left)}
