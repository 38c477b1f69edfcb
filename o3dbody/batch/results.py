"""``DIR/results.csv``: one row per body, flattened from its body.json.

Column order (stable: the same for every batch, whatever its bodies hold):

1. ``stem``, ``input``, ``status``, ``exit_code`` (the manifest's), then the
   confidence flags ``n_missing``, ``n_estimated``, ``min_confidence`` (the
   lowest landmark confidence), ``missing`` and ``estimated`` (their names,
   sorted, ``;``-joined);
2. ``units``, ``frame_up_x`` ... ``frame_left_z`` (``up``, ``front``,
   ``left`` unit vectors in input coordinates);
3. ``stature``;
4. every landmark as ``landmark_<name>_x``, ``_y``, ``_z``, ``_confidence``:
   first :data:`CONTRACT_LANDMARKS` in the contract's order (always
   present, empty where a body lacks one), then any other name found in the
   batch, sorted;
5. every joint as ``joint_<name>_x``, ``_y``, ``_z``: :data:`CONTRACT_JOINTS`
   then any other, sorted;
6. every other measurement of body.json (``measurements``, a name -> number
   map; nested maps become ``outer.inner``), named as there, sorted by
   name: the union over the batch's bodies, empty where a body lacks one.

Positions and lengths are body.json's own numbers (the input's frame and
units, as rounded there), written as JSON writes them: the table of a batch
equals, cell for cell, the table made from ``o3dbody run`` folders of the
same inputs (:func:`table_of_folders`). No timings are in it (they are in
the manifest). A body that failed has its status and exit code and empty
cells.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from ..errors import OutputError

__all__ = ["RESULTS", "RESULTS_PARQUET", "CONTRACT_LANDMARKS", "CONTRACT_JOINTS",
           "flatten_measurements", "columns_for", "row_of", "write_results",
           "table_of_folders", "read_results"]

RESULTS = "results.csv"
RESULTS_PARQUET = "results.parquet"

_SIDES = ("left", "right")

#: The contract's landmarks (shared/CONTRACT.md), classes I, II, III in its order.
CONTRACT_LANDMARKS = (
    "calvaria", "neck", *(f"armpit_{s}" for s in _SIDES), "crotch",
    *(f"shoulder_{s}" for s in _SIDES), *(f"finger_tip_{s}" for s in _SIDES),
    *(f"toe_tip_{s}" for s in _SIDES),
    "chest", "waist", *(f"{j}_{s}" for j in ("elbow", "wrist", "thigh", "knee", "ankle")
                        for s in _SIDES),
    "under_breast", "pelvis", *(f"mid_upper_arm_{s}" for s in _SIDES),
)

#: The contract's joints, in its order.
CONTRACT_JOINTS = (
    "head_top", "neck", "chest", "waist", "pelvis",
    *(f"{j}_{s}" for j in ("shoulder", "elbow", "wrist", "hand_tip", "hip", "knee", "ankle",
                           "toe") for s in _SIDES),
)

_HEAD = ("stem", "input", "status", "exit_code", "n_missing", "n_estimated", "min_confidence",
         "missing", "estimated", "units",
         *(f"frame_{a}_{c}" for a in ("up", "front", "left") for c in "xyz"), "stature")


def flatten_measurements(m, prefix: str = "") -> dict:
    """``{'a': 1, 'b': {'c': 2}}`` -> ``{'a': 1, 'b.c': 2}`` (a measurement
    that is a map, such as one with its value and its method, keeps every
    number)."""
    out = {}
    for k, v in (m or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten_measurements(v, key + "."))
        else:
            out[key] = v
    return out


def columns_for(docs) -> list[str]:
    """The column order (module docstring) for these body.json documents.

    Parameters
    ----------
    docs : iterable of dict or None
        None for a body without body.json.
    """
    docs = [d for d in docs if d]
    lms = [n for n in CONTRACT_LANDMARKS]
    lms += sorted({n for d in docs for n in (d.get("landmarks") or {})} - set(lms))
    jts = [n for n in CONTRACT_JOINTS]
    jts += sorted({n for d in docs for n in (d.get("joints") or {})} - set(jts))
    meas = sorted({k for d in docs for k in flatten_measurements(d.get("measurements"))}
                  - {"stature"})
    cols = list(_HEAD)
    cols += [f"landmark_{n}_{c}" for n in lms for c in ("x", "y", "z", "confidence")]
    cols += [f"joint_{n}_{c}" for n in jts for c in "xyz"]
    return cols + meas


def row_of(doc: dict | None, **head) -> dict:
    """One body's cells (column -> value); ``head`` gives stem, input,
    status and exit_code."""
    row = dict(head)
    if not doc:
        return row
    lms = doc.get("landmarks") or {}
    conf = [v.get("confidence") for v in lms.values() if isinstance(v, dict)]
    conf = [c for c in conf if isinstance(c, (int, float))]
    row.update(n_missing=len(doc.get("missing") or {}), n_estimated=len(doc.get("estimated") or {}),
               min_confidence=min(conf) if conf else "",
               missing=";".join(sorted(doc.get("missing") or {})),
               estimated=";".join(sorted(doc.get("estimated") or {})),
               units=doc.get("units", ""))
    for a in ("up", "front", "left"):
        vec = (doc.get("frame") or {}).get(a) or ()
        for c, x in zip("xyz", vec):
            row[f"frame_{a}_{c}"] = x
    for n, lm in lms.items():
        pos = lm.get("position") if isinstance(lm, dict) else lm
        for c, x in zip("xyz", pos or ()):
            row[f"landmark_{n}_{c}"] = x
        if isinstance(lm, dict) and "confidence" in lm:
            row[f"landmark_{n}_confidence"] = lm["confidence"]
    for n, pos in (doc.get("joints") or {}).items():
        for c, x in zip("xyz", pos or ()):
            row[f"joint_{n}_{c}"] = x
    row.update(flatten_measurements(doc.get("measurements")))
    return row


def _text(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        return json.dumps(v) if math.isfinite(v) else ""
    return str(v)


def write_results(out_dir, entries) -> list[Path]:
    """Write ``results.csv`` (and ``results.parquet`` when pyarrow is
    installed) atomically.

    Parameters
    ----------
    out_dir : path
    entries : iterable of (head dict, body.json dict or None)
        In row order; head holds stem, input, status, exit_code.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    OutputError
        A file cannot be written.
    """
    from ..io.bundle import atomic_write

    entries = list(entries)
    cols = columns_for(d for _, d in entries)
    rows = [row_of(d, **h) for h, d in entries]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_text(r.get(c)) for c in cols])
    out_dir = Path(out_dir)
    written = [out_dir / RESULTS]
    try:
        atomic_write(written[0], lambda tmp: tmp.write_text(buf.getvalue(), encoding="utf-8"))
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return written
        table = pa.table({c: _arrow_column([r.get(c) for r in rows]) for c in cols})
        written.append(out_dir / RESULTS_PARQUET)
        atomic_write(written[1], lambda tmp: pq.write_table(table, str(tmp)))
    except OSError as exc:
        raise OutputError(f"cannot write results in '{out_dir}': {exc.strerror or exc}") from None
    return written


def _arrow_column(values):
    """Numbers as float64 (None where empty), anything else as text."""
    if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
           for v in values):
        return [None if v is None else float(v) for v in values]
    return [None if v is None else _text(v) for v in values]


def table_of_folders(folders) -> list[tuple[dict, dict | None]]:
    """``write_results`` entries of ``o3dbody run`` output folders (stem =
    folder name, input = body.json's ``input_path``), for comparing a batch
    with separate runs.

    Parameters
    ----------
    folders : iterable of path
    """
    from ..io.bundle import read_doc

    out = []
    for f in folders:
        f = Path(f)
        try:
            doc = read_doc(f)
        except Exception:  # noqa: BLE001 - no body.json: a failed run
            out.append(({"stem": f.name, "input": "", "status": "failed", "exit_code": ""}, None))
            continue
        out.append(({"stem": f.name, "input": doc.get("input_path", ""), "status": "ok",
                     "exit_code": 0}, doc))
    return out


def read_results(path) -> list[dict]:
    """results.csv as a list of column -> text dicts (for reports and tests)."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))
