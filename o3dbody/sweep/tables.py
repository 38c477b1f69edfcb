"""The sweep's body-independent tables: the transition strips' angle maps
and the tubes' diagonal flips, measured once on the bundled bodies by
``tools/calibrate_sweep.py`` and stored in ``tables.json`` next to this
module (so the triangle list stays one fixed list, a function of
``(resolution, density)`` only).

Transition strips' angle maps (:func:`strip_table`): the first loop's
nominal angles -> positions among the second loop's, from the triangulation
with the fewest triangles under 20 degrees over the bundled bodies
(resolution 32, density 2). Strips not listed merge by their nominal angles.

Quads whose diagonal is flipped (``a1-b0`` instead of ``a0-b1``), per tube
(the trunk + head tube, each arm, leg and foot): ``DIAG_TB`` bins of the
position along the tube (rows, 4 hex digits each) x ``DIAG_CB`` bins of the
column angle (bit ``k`` = columns ``k N/DIAG_CB ... (k+1) N/DIAG_CB``), the
diagonal that leaves fewer triangles under 20 degrees, summed over the
bodies, at resolution 32.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["TABLES_FILE", "STRIP_MAP", "DIAG_FLIP", "DIAG_TB", "DIAG_CB", "strip_table",
           "map_angles", "diag_flips", "write_tables"]

#: The data file.
TABLES_FILE = Path(__file__).with_name("tables.json")


def _load(path: Path = TABLES_FILE):
    doc = json.loads(path.read_text())
    strips = {k: (v[0], v[1]) for k, v in doc["strip_map"].items()}
    return strips, tuple(doc["diag_bins"]), dict(doc["diag_flip"])


STRIP_MAP, (DIAG_TB, DIAG_CB), DIAG_FLIP = _load()


def write_tables(strip_map: dict, diag_flip: dict, path: Path = TABLES_FILE) -> None:
    """Write new tables (the calibration tool's output) in the data file's
    format: ``strip_map`` name -> (x, y) lists rounded to 4 decimals,
    ``diag_flip`` tube -> hex string of ``DIAG_TB`` rows."""
    doc = json.loads(path.read_text())
    doc["strip_map"] = {k: [[round(float(a), 4) for a in x], [round(float(b), 4) for b in y]]
                        for k, (x, y) in strip_map.items()}
    doc["diag_flip"] = dict(diag_flip)
    path.write_text(_dumps(doc))


def _dumps(doc: dict) -> str:
    """JSON with one line per table row (readable diffs when recalibrated)."""
    rows = [f'  "about": {json.dumps(doc["about"])},', '  "strip_map": {']
    strips = list(doc["strip_map"].items())
    for i, (k, (x, y)) in enumerate(strips):
        rows.append(f'    {json.dumps(k)}: [{json.dumps(x)},')
        rows.append(f'      {json.dumps(y)}]' + ("," if i < len(strips) - 1 else ""))
    rows += ["  },", f'  "diag_bins": {json.dumps(doc["diag_bins"])},', '  "diag_flip": {']
    flips = list(doc["diag_flip"].items())
    for i, (k, v) in enumerate(flips):
        rows.append(f"    {json.dumps(k)}: {json.dumps(v)}" + ("," if i < len(flips) - 1 else ""))
    rows.append("  }")
    return "{\n" + "\n".join(rows) + "\n}\n"


def strip_table(aa, eff) -> tuple[np.ndarray, np.ndarray]:
    """A loop's nominal angles ``aa`` and their mapped angles ``eff`` as a
    monotone periodic table (x in [0, 2 pi) ascending, y unwrapped)."""
    x = np.mod(np.asarray(aa, float), 2 * np.pi)
    o = np.argsort(x)
    x, y = x[o], np.unwrap(np.asarray(eff, float)[o])
    return x, y


def map_angles(aa, table) -> np.ndarray:
    """Apply a :func:`strip_table` to nominal angles (any resolution)."""
    x, y = (np.asarray(t, float) for t in table)
    xe = np.r_[x[-1] - 2 * np.pi, x, x[0] + 2 * np.pi]
    ye = np.r_[y[-1] - 2 * np.pi, y, y[0] + 2 * np.pi]
    return np.interp(np.mod(np.asarray(aa, float), 2 * np.pi), xe, ye)


def diag_flips(tube: str, n_pairs: int, n: int) -> np.ndarray:
    """Flip mask (n_pairs, N) of the quads between the tube's consecutive
    sections k and k+1."""
    hx = DIAG_FLIP[tube]
    words = np.array([int(hx[4 * t:4 * t + 4], 16) for t in range(DIAG_TB)])
    tb = np.minimum(DIAG_TB - 1, ((np.arange(n_pairs) + 0.5) / n_pairs * DIAG_TB).astype(int))
    cb = (np.arange(n) * DIAG_CB) // n
    return ((words[tb][:, None] >> cb) & 1).astype(bool)
