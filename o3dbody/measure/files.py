"""``measurements.csv`` in the output folder: the run's one row (see
:mod:`o3dbody.measure.table`), written with the bundle."""

from __future__ import annotations

from pathlib import Path

from ..io.bundle import register_writer
from .table import csv_text, row_of_doc

__all__ = []


@register_writer("measurements", "measurements.csv",
                 wanted=lambda r: getattr(r, "measurement_set", None) is not None)
def _write_measurements(result, path: Path) -> None:
    """One header line and the body's row."""
    doc = result.to_json()
    Path(path).write_text(csv_text([row_of_doc(doc)]))
