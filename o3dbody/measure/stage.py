"""The measurement stage: a run's result (or a truth) -> its measurements."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .anchors import Anchors
from .definitions import ACCURACY, DEFINITIONS
from .surface import BodySurface
from .take import Value, take_all

__all__ = ["MeasurementSet", "measure_body", "anchors_from_points", "ESTIMATED_CONFIDENCE"]

#: Confidence of a measurement whose level hangs on an estimated joint.
ESTIMATED_CONFIDENCE = 0.2


@dataclass(frozen=True)
class MeasurementSet:
    """A body's measurements.

    Attributes
    ----------
    values : dict of str -> Value
        Metres (m^2, m^3), internal frame, in the table's order.
    missing : dict of str -> str
        Measurements not taken and why.
    surface : {'mesh', 'points'}
        What the sections were cut from.
    seconds : float
    floor : float
        The sole plane's height (internal y): section levels are reported
        above it.
    not_applicable : dict of str -> str
        Measurements this body does not have, and why (not failures: they
        stay out of body.json's ``missing``; the CSV's message names them).
    """

    values: dict
    missing: dict
    surface: str
    seconds: float = 0.0
    floor: float = 0.0
    not_applicable: dict = field(default_factory=dict)

    def in_units(self, scale: float) -> dict:
        """name -> value in input units (``scale`` input units per metre;
        areas and volumes in its square and cube), 7 significant digits."""
        return {k: _sig(float(v.value) * scale ** DEFINITIONS[k].power)
                for k, v in self.values.items()}

    def details_json(self, scale: float, units: str) -> dict:
        """body.json's ``measurement_details``: one object per measurement."""
        out = {}
        for k, v in self.values.items():
            d = DEFINITIONS[k]
            p = d.power
            method = d.method
            e = {"value": _sig(float(v.value) * scale ** p),
                 "units": units if p == 1 else f"{units}^{p}",
                 "definition": d.to_json(),
                 "confidence": round(float(v.confidence), 3),
                 "method": method,
                 "surface": ("exact mesh section" if self.surface == "mesh"
                             else "point slabs of the cleaned cloud")}
            if d.method == "surface":
                e["surface"] = v.extra.get("surface", "")
            if v.level is not None and d.kind != "height":
                e["level_height"] = _sig(float(v.level - self.floor) * scale)
            acc = ACCURACY.get(k, {}).get(self.surface)
            if acc:  # the benchmark's |error| on held-out bodies, in these units
                f = 1.0 if p > 1 else scale / 1000.0
                e["accuracy"] = {"median_error": _sig(acc["median"] * f, 3),
                                 "p90_error": _sig(acc["p90"] * f, 3),
                                 "units": "%" if p > 1 else units, "runs": acc["runs"]}
            for kk, vv in v.extra.items():
                if kk != "surface":
                    e[kk] = vv
            out[k] = e
        return out


def _sig(x: float, digits: int = 7) -> float:
    """``x`` rounded to ``digits`` significant digits (a volume in m^3 and a
    height in mm keep the same relative precision)."""
    return float(f"{x:.{digits}g}")


def anchors_from_points(points: dict, floor: float, top: float,
                        confidence: dict | None = None, reasons: dict | None = None) -> Anchors:
    """Anchors from named points (internal frame, metres)."""
    return Anchors(points={k: np.asarray(v, float) for k, v in points.items()},
                   floor=float(floor), top=float(top), confidence=dict(confidence or {}),
                   reasons=dict(reasons or {}))


def measure_body(surface: BodySurface, anchors: Anchors, stature: float | None = None,
                 closed_surfaces=()) -> MeasurementSet:
    """Every measurement of :data:`o3dbody.measure.definitions.DEFINITIONS`.

    Parameters
    ----------
    surface : BodySurface
    anchors : Anchors
    stature : float, optional
    closed_surfaces : sequence of (label, vertices, triangles)

    Returns
    -------
    MeasurementSet
    """
    t = time.perf_counter()
    values, missing, na = take_all(surface, anchors, stature, closed_surfaces)
    return MeasurementSet(values=values, missing=missing, surface=surface.kind,
                          seconds=time.perf_counter() - t, floor=anchors.floor,
                          not_applicable=na)
