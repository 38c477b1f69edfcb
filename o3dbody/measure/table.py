"""The measurement table as CSV rows: one body per row, stable columns
(``input, exit_code, message, units`` then every measurement of
:data:`o3dbody.measure.definitions.NAMES`, in the input's units; areas in
units^2, volumes in units^3; empty where a measurement is missing)."""

from __future__ import annotations

import csv
import io

from .definitions import NAMES

__all__ = ["COLUMNS", "row_of_doc", "error_row", "csv_text"]

#: The CSV's columns, in order.
COLUMNS = ("input", "exit_code", "message", "units") + NAMES


def row_of_doc(doc: dict) -> dict:
    """A row from a body.json document."""
    m = doc.get("measurements") or {}
    row = {"input": doc.get("input") or "", "exit_code": 0, "message": "",
           "units": doc.get("units", "")}
    lost = [k for k in NAMES if k not in m]
    if lost:
        row["message"] = f"{len(lost)} not taken: " + ", ".join(lost)
    for k in NAMES:
        row[k] = "" if k not in m else repr(float(m[k]))
    return row


def error_row(name: str, exit_code: int, message: str) -> dict:
    """The row of an input that failed."""
    row = {k: "" for k in COLUMNS}
    row.update({"input": name, "exit_code": int(exit_code), "message": message})
    return row


def csv_text(rows) -> str:
    """CSV text (header and rows)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r.get(k, "") for k in COLUMNS})
    return buf.getvalue()
