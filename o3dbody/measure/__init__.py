"""Body measurements: the ISO 8559-1 set from the sections (docs/measurements.md).

``definitions`` (the table, as data), ``surface`` (exact mesh sections and
point slabs, hull girths, the noise correction), ``anchors`` (the points the
levels hang on), ``take`` (every measurement), ``volume`` (area and volume
of a closed surface), ``stage`` / ``run`` (the pipeline's stage), ``table``
(CSV rows) and ``files`` (the bundle's measurements.csv).
"""

from .definitions import DEFINITIONS, NAMES, Definition
from .stage import MeasurementSet, anchors_from_points, measure_body
from .surface import BodySurface

__all__ = ["DEFINITIONS", "NAMES", "Definition", "MeasurementSet", "anchors_from_points",
           "measure_body", "BodySurface"]
