"""Accuracy of a ``body.json`` against ground truth: pure functions.

Three steps, each a pure function on plain dicts (JSON-ready in and out):

* :func:`compare` -- one run: a ``body.json`` document (schema
  ``o3dbody.body/1``, see docs/body-json.md) against a truth dict (schema
  ``o3dbody.truth/1``) expressed in the SAME frame and units as the run's
  input (for a simulated scan: ``SimulatedScan.transform_truth(truth)``).
  Gives per-point Euclidean errors in millimetres, frame angle errors,
  the units verdict, the stature error and what is missing.
* :func:`summarize` -- many runs: median, 90th percentile, maximum, count,
  missing count and the rate within a tolerance (a missing point counts as
  a failure) per point, per group of points, per input kind (mesh / scan)
  and over everything; frame, units, stature, timing and memory statistics.
* :func:`format_table` -- a summary as a compact plain-text or Markdown
  table, ready to paste into an issue's closing note.

Millimetres.  ``body.json`` positions and lengths are in the input's own
coordinates, which are the truth's coordinates: errors are converted to
millimetres with the TRUTH's units (``truth["units"]``), so a run that got
the units wrong is still scored on its geometry and flagged separately
(``units.ok``).

Examples
--------
>>> rec = compare(body_json, scan.transform_truth(truth))       # doctest: +SKIP
>>> rec["joints"]["elbow_left"], rec["frame"]["up_deg"]        # doctest: +SKIP
(11.8, 0.4)
>>> print(format_table(summarize([rec, ...])))                  # doctest: +SKIP
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "MM_PER_UNIT",
    "GROUPS",
    "DEFAULT_TOLERANCE_MM",
    "KIND_ORDER",
    "angle_deg",
    "describe",
    "compare",
    "summarize",
    "format_table",
    "MEASURE_GROUPS",
    "measure_target",
    "truth_anchors",
    "truth_measurements",
    "compare_measurements",
    "summarize_measurements",
    "format_measurement_table",
]

#: Millimetres per unit of length.
MM_PER_UNIT = {"m": 1000.0, "cm": 10.0, "mm": 1.0}

#: Groups of points pooled in the summary: name -> (description, point keys).
#: A point key is ``"joints/<name>"`` or ``"landmarks/<name>"``.
GROUPS: dict[str, tuple[str, tuple[str, ...]]] = {
    "limb joints": ("elbows, wrists, knees, ankles", tuple(
        f"joints/{j}_{s}" for j in ("elbow", "wrist", "knee", "ankle")
        for s in ("left", "right"))),
    "trunk joints": ("neck, shoulders, hips", ("joints/neck",) + tuple(
        f"joints/{j}_{s}" for j in ("shoulder", "hip") for s in ("left", "right"))),
    "gap landmarks": ("armpits, crotch", ("landmarks/armpit_left", "landmarks/armpit_right",
                                          "landmarks/crotch")),
}

#: A point within this error (mm) counts as found correctly in ``ok_rate``.
DEFAULT_TOLERANCE_MM = 25.0

#: Order of the input kinds in summaries and tables (others follow, sorted).
KIND_ORDER = ("mesh", "scan")

_POINT_SECTIONS = ("joints", "landmarks")


# --------------------------------------------------------------------------
# small helpers

def angle_deg(a: Sequence[float] | None, b: Sequence[float] | None) -> float | None:
    """Angle between two direction vectors in degrees.

    Parameters
    ----------
    a, b : array_like, shape (3,), or None
        Directions (need not be unit length).

    Returns
    -------
    float or None
        In [0, 180]; None when either vector is None or has zero length.
    """
    if a is None or b is None:
        return None
    u, v = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu == 0.0 or nv == 0.0 or not (math.isfinite(nu) and math.isfinite(nv)):
        return None
    c = float(np.clip(np.dot(u, v) / (nu * nv), -1.0, 1.0))
    return math.degrees(math.acos(c))


def _mm_per_unit(units: Any, what: str) -> float:
    if units not in MM_PER_UNIT:
        raise ValueError(f"{what} units must be one of {sorted(MM_PER_UNIT)}, got {units!r}")
    return MM_PER_UNIT[units]


def _position(value: Any) -> np.ndarray | None:
    """``[x, y, z]``, ``{"position": [x, y, z], ...}`` or None -> (3,) or None."""
    if isinstance(value, Mapping):
        value = value.get("position")
    if value is None:
        return None
    p = np.asarray(value, dtype=np.float64)
    if p.shape != (3,) or not np.isfinite(p).all():
        return None
    return p


def describe(values: Iterable[float], missing: int = 0,
             tolerance: float | None = None) -> dict:
    """Order statistics of a sample.

    Parameters
    ----------
    values : iterable of float
        The observed values (None entries are ignored).
    missing : int
        How many values should have been there but were not.
    tolerance : float, optional
        When given, also ``ok_rate``: the fraction of ``count + missing``
        with a value ``<= tolerance`` (a missing value is a failure).

    Returns
    -------
    dict
        ``count``, ``missing``, ``median``, ``p90``, ``max``, ``mean``
        (None when ``count`` is 0) and, with a tolerance, ``ok_rate`` (None
        when there is nothing to rate) and ``tolerance``. Percentiles use
        linear interpolation (numpy's default), e.g. 1..10 give median 5.5
        and p90 9.1.
    """
    x = np.asarray([float(v) for v in values if v is not None], dtype=np.float64)
    out: dict = {"count": int(len(x)), "missing": int(missing)}
    if len(x):
        out.update(median=float(np.median(x)), p90=float(np.percentile(x, 90)),
                   max=float(np.max(x)), mean=float(np.mean(x)))
    else:
        out.update(median=None, p90=None, max=None, mean=None)
    if tolerance is not None:
        n = len(x) + int(missing)
        out["tolerance"] = float(tolerance)
        out["ok_rate"] = float(np.sum(x <= tolerance) / n) if n else None
    return out


# --------------------------------------------------------------------------
# one run

def compare(body_json: Mapping[str, Any] | None, truth: Mapping[str, Any], *,
            error: str | None = None) -> dict:
    """Score one run against the truth.

    Parameters
    ----------
    body_json : mapping or None
        The run's ``body.json`` document (``BodyResult.to_json()``). None
        for a run that failed: every truth point is then missing and the
        frame, units and stature are not scored.
    truth : mapping
        Truth in the same frame and units as the run's input: ``units``
        (default "m"), ``frame`` ({"up", "front", "left"}), ``stature``,
        ``joints`` ({name: [x, y, z]}) and ``landmarks`` ({name: [x, y, z]
        or {"position": [x, y, z]} or None}); every key optional. A None
        truth landmark (it does not exist on that body) is not scored.
    error : str, optional
        Why the run failed (stored in the record).

    Returns
    -------
    dict
        ``failed`` (bool) and ``error``;
        ``units``: {"result", "truth", "ok"};
        ``frame``: {"up_deg", "front_deg", "left_deg", "left_ok"} -- angles
        between reported and true directions, ``left_ok`` whether
        ``left . true_left > 0`` (the subject's sides not swapped);
        ``stature``: {"result_mm", "truth_mm", "error_mm"} (signed,
        result - truth);
        ``joints`` and ``landmarks``: {name: error in mm, or None when
        missing} for every truth point;
        ``missing``: sorted keys ``"joints/<name>"`` / ``"landmarks/<name>"``
        of truth points the result lacks; ``missing_reasons``: {key:
        reason} where body.json's ``missing`` gives one.
        Values that cannot be scored are None.

    Raises
    ------
    ValueError
        If the truth's units are not m, cm or mm.
    """
    mm = _mm_per_unit(truth.get("units", "m"), "truth")
    doc = body_json if body_json is not None else {}
    failed = body_json is None
    rec: dict = {"failed": failed, "error": error}

    # units
    res_units = doc.get("units")
    rec["units"] = {"result": res_units, "truth": truth.get("units", "m"),
                    "ok": None if failed else bool(res_units == truth.get("units", "m"))}

    # frame
    tf = truth.get("frame") or {}
    rf = doc.get("frame") or {}
    left_dot = None
    if rf.get("left") is not None and tf.get("left") is not None:
        left_dot = float(np.dot(np.asarray(rf["left"], float), np.asarray(tf["left"], float)))
    rec["frame"] = {"up_deg": angle_deg(rf.get("up"), tf.get("up")),
                    "front_deg": angle_deg(rf.get("front"), tf.get("front")),
                    "left_deg": angle_deg(rf.get("left"), tf.get("left")),
                    "left_ok": None if left_dot is None else bool(left_dot > 0)}

    # stature
    t_st = truth.get("stature")
    r_st = (doc.get("measurements") or {}).get("stature")
    t_mm = None if t_st is None else float(t_st) * mm
    r_mm = None if r_st is None else float(r_st) * mm
    rec["stature"] = {"result_mm": r_mm, "truth_mm": t_mm,
                      "error_mm": None if t_mm is None or r_mm is None else r_mm - t_mm}

    # points
    reasons = doc.get("missing") or {}
    missing: list[str] = []
    missing_reasons: dict = {}
    for section in _POINT_SECTIONS:
        found = doc.get(section) or {}
        errs: dict = {}
        for name, tval in (truth.get(section) or {}).items():
            tp = _position(tval)
            if tp is None:
                continue  # no such point on this body
            rp = _position(found.get(name))
            if rp is None:
                errs[name] = None
                key = f"{section}/{name}"
                missing.append(key)
                why = None
                if isinstance(reasons, Mapping):
                    # body.json keys reasons by name, "joint:<name>" or the key itself
                    for k in (key, f"{section[:-1]}:{name}", name):
                        if reasons.get(k) is not None:
                            why = reasons[k]
                            break
                if why is not None:
                    missing_reasons[key] = str(why)
            else:
                errs[name] = float(np.linalg.norm(rp - tp)) * mm
        rec[section] = errs
    rec["missing"] = sorted(missing)
    rec["missing_reasons"] = missing_reasons
    return rec


# --------------------------------------------------------------------------
# many runs

def _kinds(records: Sequence[Mapping]) -> list[str]:
    present = {str(r.get("kind", "all")) for r in records}
    present.discard("all")
    return [k for k in KIND_ORDER if k in present] + sorted(present - set(KIND_ORDER))


def _summarize_split(records: Sequence[Mapping], tolerance: float) -> dict:
    ok_runs = [r for r in records if not r.get("failed")]
    out: dict = {"runs": len(records), "failed": len(records) - len(ok_runs),
                 "bodies": sorted({str(r["body"]) for r in records if r.get("body") is not None})}

    # points: every record contributes its truth points (a failed run's
    # points are all None = missing).
    values: dict[str, list[float]] = {}
    miss: dict[str, int] = {}
    for r in records:
        for section in _POINT_SECTIONS:
            for name, err in (r.get(section) or {}).items():
                key = f"{section}/{name}"
                values.setdefault(key, [])
                miss.setdefault(key, 0)
                if err is None:
                    miss[key] += 1
                else:
                    values[key].append(float(err))
    order = sorted(values, key=lambda k: (_POINT_SECTIONS.index(k.split("/")[0]), k))
    out["points"] = {k: describe(values[k], miss[k], tolerance) for k in order}
    groups = {}
    for g, (desc, keys) in GROUPS.items():
        members = [k for k in keys if k in values]
        if not members:
            continue
        groups[g] = describe([v for k in members for v in values[k]],
                             sum(miss[k] for k in members), tolerance)
        groups[g]["members"] = desc
    out["groups"] = groups

    # frame, units, stature: over the runs that produced a result
    n_failed = out["failed"]

    def col(path: tuple[str, str]):
        return [r.get(path[0], {}).get(path[1]) for r in ok_runs]

    def tally(vals: list) -> dict:
        known = [v for v in vals if v is not None]
        return {"ok": int(sum(bool(v) for v in known)), "n": len(known),
                "missing": len(vals) - len(known) + n_failed}

    frame = {}
    for key in ("up_deg", "front_deg", "left_deg"):
        vals = col(("frame", key))
        frame[key] = describe(vals, sum(v is None for v in vals) + n_failed)
    frame["left_ok"] = tally(col(("frame", "left_ok")))
    out["frame"] = frame
    out["units_ok"] = tally(col(("units", "ok")))
    st = [v for v in col(("stature", "error_mm"))]
    stature = describe([abs(v) for v in st if v is not None],
                       sum(v is None for v in st) + n_failed)
    signed = [v for v in st if v is not None]
    stature["median_signed"] = float(np.median(signed)) if signed else None
    out["stature_abs_error_mm"] = stature

    # cost
    secs = [r.get("seconds") for r in ok_runs]
    stages: dict[str, list[float]] = {}
    for r in ok_runs:
        for s, v in (r.get("timings") or {}).items():
            if v is not None:
                stages.setdefault(str(s), []).append(float(v))
    out["seconds"] = describe(secs)
    out["stage_seconds"] = {s: describe(v) for s, v in stages.items()}
    out["peak_rss_mb"] = describe([r.get("peak_rss_mb") for r in records])
    return out


def summarize(records: Sequence[Mapping[str, Any]], *,
              tolerance_mm: float = DEFAULT_TOLERANCE_MM) -> dict:
    """Statistics over many runs, overall and split by input kind.

    Parameters
    ----------
    records : sequence of mapping
        :func:`compare` results, optionally extended with ``kind`` ("mesh"
        or "scan"; records without one count in "all" only), ``body``,
        ``case``, ``seconds`` (the whole ``process()`` call), ``timings``
        ({stage: seconds}, body.json's) and ``peak_rss_mb``.
    tolerance_mm : float
        Error up to which a point counts as correct in ``ok_rate``.

    Returns
    -------
    dict
        ``{"tolerance_mm", "kinds": [...], "splits": {"all": S, "mesh": S,
        "scan": S, ...}, "errors": [{"body", "kind", "case", "error"}]}``
        where each ``S`` holds ``runs``, ``failed``, ``bodies``,
        ``points`` ({key: stats}), ``groups`` ({group: stats + members}),
        ``frame`` ({"up_deg", "front_deg", "left_deg": stats; "left_ok":
        {"ok", "n", "missing"}}), ``units_ok`` ({"ok", "n", "missing"}),
        ``stature_abs_error_mm`` (stats of |error| + ``median_signed``),
        ``seconds``, ``stage_seconds`` ({stage: stats}) and ``peak_rss_mb``.
        Stats are :func:`describe` dicts; point and group stats carry
        ``ok_rate``. A failed run counts every truth point as missing and
        its frame, units and stature as missing.
    """
    records = list(records)
    kinds = _kinds(records)
    splits = {"all": _summarize_split(records, tolerance_mm)}
    for k in kinds:
        splits[k] = _summarize_split([r for r in records if r.get("kind") == k], tolerance_mm)
    errors = [{"body": r.get("body"), "kind": r.get("kind"), "case": r.get("case"),
               "error": r.get("error")} for r in records if r.get("failed")]
    return {"tolerance_mm": float(tolerance_mm), "kinds": kinds, "splits": splits,
            "errors": errors}


# --------------------------------------------------------------------------
# tables

def _f(v: Any, digits: int) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}"


def _triple(s: Mapping, digits: int) -> str:
    if not s or s.get("count", 0) == 0:
        return "-"
    return " / ".join(_f(s[k], digits) for k in ("median", "p90", "max"))


def _rate(s: Mapping) -> str:
    r = s.get("ok_rate")
    return "-" if r is None else f"{100.0 * r:.0f}%"


def _tally(t: Mapping) -> str:
    if not t or t.get("n", 0) + t.get("missing", 0) == 0:
        return "-"
    txt = f"{t['ok']}/{t['n']}"
    return txt + (f" ({t['missing']} n/a)" if t.get("missing") else "")


def _render(headers: list[str], rows: list[list[str]], markdown: bool,
            spans: list[tuple[str, int]] | None = None) -> str:
    """Rows as an aligned text table (first column left, others right) or a
    Markdown table. ``spans``: optional (label, n columns) header groups
    drawn above the text header (in Markdown they prefix the headers)."""
    if markdown:
        hdr = list(headers)
        if spans:
            i = 0
            for label, n in spans:
                if label:
                    for j in range(i, i + n):
                        hdr[j] = f"{label} {hdr[j]}"
                i += n
        lines = ["| " + " | ".join(hdr) + " |",
                 "|" + "|".join([":---"] + ["---:"] * (len(hdr) - 1)) + "|"]
        for r in rows:
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
        return "\n".join(lines)
    widths = [max(len(headers[i]), *(len(r[i]) for r in rows)) if rows else len(headers[i])
              for i in range(len(headers))]
    if spans:
        # widen the last column of a span when its label needs the room
        i = 0
        for label, n in spans:
            need = len(label) - (sum(widths[i:i + n]) + 2 * (n - 1))
            if label and need > 0:
                widths[i + n - 1] += need
            i += n

    def line(cells):
        return "  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i])
                         for i, c in enumerate(cells)).rstrip()

    out = []
    if spans:
        parts, i = [], 0
        for label, n in spans:
            w = sum(widths[i:i + n]) + 2 * (n - 1)
            parts.append(label.center(w, "-") if label else " " * w)
            i += n
        out.append("  ".join(parts).rstrip())
    out.append(line(headers))
    out.append("  ".join("-" * w for w in widths))
    out.extend(line(r) for r in rows)
    return "\n".join(out)


def _point_label(key: str) -> str:
    section, name = key.split("/", 1)
    return name if section == "joints" else f"{name} (lm)"


def format_table(summary: Mapping[str, Any], *, markdown: bool = False) -> str:
    """A summary as tables for a closing note.

    Parameters
    ----------
    summary : mapping
        A :func:`summarize` result.
    markdown : bool
        Markdown tables instead of aligned plain text.

    Returns
    -------
    str
        A title line, then: frame / units / stature (one column per input
        kind and "all"; cells ``median / p90 / max``, tallies ``ok/n``);
        per-group and per-point errors in mm (per kind: median, p90, max,
        count, missing, ok rate within the tolerance; landmarks marked
        "(lm)"); timing in seconds and peak memory in MB (``median / p90 /
        max``); the failed runs, if any.
    """
    splits = summary["splits"]
    kinds = [k for k in summary.get("kinds", []) if k in splits]
    tol = summary.get("tolerance_mm", DEFAULT_TOLERANCE_MM)
    cols = kinds + (["all"] if len(kinds) != 1 else [])
    allsp = splits["all"]
    parts: list[str] = []
    runs = ", ".join(f"{k} {splits[k]['runs']}" for k in kinds) or "none"
    bodies = allsp.get("bodies", [])
    title = (f"o3dbody evaluation: {len(bodies)} bod{'y' if len(bodies) == 1 else 'ies'}; "
             f"runs: {runs}; failed: {allsp['failed']}; errors in mm, cells median / p90 / "
             f"max; ok = within {tol:g} mm (missing = not ok)")
    parts.append(f"**{title}**" if markdown else title)
    if markdown:
        parts.append("")
    parts.append(f"bodies: {', '.join(bodies) or '-'}")

    def heading(text):
        parts.append("")
        parts.append(f"*{text}*" if markdown else text)

    # frame, units, stature
    heading("Frame, units, stature")
    rows = [
        ["up error (deg)"] + [_triple(splits[c]["frame"]["up_deg"], 2) for c in cols],
        ["front error (deg)"] + [_triple(splits[c]["frame"]["front_deg"], 2) for c in cols],
        ["left side correct"] + [_tally(splits[c]["frame"]["left_ok"]) for c in cols],
        ["units correct"] + [_tally(splits[c]["units_ok"]) for c in cols],
        ["stature |error| (mm)"] + [_triple(splits[c]["stature_abs_error_mm"], 1) for c in cols],
        ["stature bias (mm)"] + [_f(splits[c]["stature_abs_error_mm"].get("median_signed"), 1)
                                 for c in cols],
    ]
    parts.append(_render(["metric"] + [f"{c} (n={splits[c]['runs']})" for c in cols],
                         rows, markdown))

    # points
    sub = ["med", "p90", "max", "n", "miss", "ok"]

    def point_cells(s):
        return [_f(s["median"], 1), _f(s["p90"], 1), _f(s["max"], 1), str(s["count"]),
                str(s["missing"]), _rate(s)]

    blocks = kinds or ["all"]
    spans = [("", 1)] + [(b, len(sub)) for b in blocks]
    heading("Errors by group (mm)")
    gnames = [g for g in GROUPS if any(g in splits[b]["groups"] for b in blocks)]
    if gnames:
        rows = []
        for g in gnames:
            row = [g]
            for b in blocks:
                s = splits[b]["groups"].get(g)
                row += point_cells(s) if s else ["-"] * len(sub)
            rows.append(row)
        parts.append(_render(["group"] + sub * len(blocks), rows, markdown, spans))
        if markdown:
            parts.append("")  # a table ends at a blank line
        parts.append("; ".join(f"{g}: {GROUPS[g][0]}" for g in gnames))
    else:
        parts.append("(no joint or landmark truth)")

    heading("Errors by point (mm)")
    keys: list[str] = []
    for b in blocks:
        keys += [k for k in splits[b]["points"] if k not in keys]
    keys.sort(key=lambda k: (_POINT_SECTIONS.index(k.split("/")[0]), k))
    if keys:
        rows = []
        for k in keys:
            row = [_point_label(k)]
            for b in blocks:
                s = splits[b]["points"].get(k)
                row += point_cells(s) if s else ["-"] * len(sub)
            rows.append(row)
        parts.append(_render(["point"] + sub * len(blocks), rows, markdown, spans))
    else:
        parts.append("(no joint or landmark truth)")

    # cost
    heading("Cost per run")
    stages: list[str] = []
    for c in cols:
        stages += [s for s in splits[c]["stage_seconds"] if s not in stages]
    rows = [["process() (s)"] + [_triple(splits[c]["seconds"], 2) for c in cols]]
    indent = "" if markdown else "  "
    rows += [[f"{indent}{s} (s)"] + [_triple(splits[c]["stage_seconds"].get(s, {}), 2) for c in cols]
             for s in stages]
    rows.append(["peak RSS (MB)"] + [_triple(splits[c]["peak_rss_mb"], 0) for c in cols])
    parts.append(_render(["stage"] + cols, rows, markdown))

    errors = summary.get("errors") or []
    if errors:
        heading(f"Failed runs ({len(errors)})")
        for e in errors[:20]:
            parts.append(f"- {e.get('body')} {e.get('case') or e.get('kind')}: {e.get('error')}")
        if len(errors) > 20:
            parts.append(f"- ... {len(errors) - 20} more")
    return "\n".join(parts) + "\n"


# --------------------------------------------------------------------------
# measurements (docs/measurements.md)

#: Allowance groups of the measurements: (median target mm, names). The
#: targets are ISO 20685-1's maximum allowable errors as issue 12 states
#: them; a group's p90 target is twice its median's. Areas and volumes are
#: scored in percent, without a target.
MEASURE_GROUPS: dict[str, tuple[float, tuple[str, ...]]] = {}


def _measure_groups() -> dict:
    if MEASURE_GROUPS:
        return MEASURE_GROUPS
    from ..measure.definitions import DEFINITIONS

    large = ("chest_girth", "bust_girth", "underbust_girth", "waist_girth", "hip_girth",
             "thigh_girth", "mid_thigh_girth")
    groups = {"heights": (4.0, []), "small girths": (4.0, []), "large girths": (9.0, []),
              "lengths": (5.0, []), "area/volume %": (float("nan"), [])}
    for n, d in DEFINITIONS.items():
        if d.kind == "height":
            groups["heights"][1].append(n)
        elif d.kind == "girth":
            groups["large girths" if d.base in large else "small girths"][1].append(n)
        elif d.kind == "length":
            groups["lengths"][1].append(n)
        else:
            groups["area/volume %"][1].append(n)
    MEASURE_GROUPS.update({k: (t, tuple(v)) for k, (t, v) in groups.items()})
    return MEASURE_GROUPS


def measure_target(name: str) -> tuple[str, float]:
    """(group, median target in mm) of a measurement."""
    for g, (t, names) in _measure_groups().items():
        if name in names:
            return g, t
    return "other", float("nan")


def truth_anchors(vertices: np.ndarray, triangles: np.ndarray, truth: Mapping[str, Any],
                  moved: Mapping[str, np.ndarray] | None = None):
    """The measurement anchors of a MakeHuman body from its truth: the rig's
    joints and landmarks, head top from the mesh or the truth's calvaria
    where that is higher (an open crown), floor the truth's stature below
    it (the standing surface, under a booth mesh's open soles; the mesh's
    lowest point without a stature); ``moved``
    (name -> (3,) offset, the truth's units) shifts some points (how much a
    measurement follows a point).

    Returns
    -------
    o3dbody.measure.Anchors
    """
    from ..measure import anchors_from_points

    pts = {}
    for section in ("joints", "landmarks"):
        for k, v in (truth.get(section) or {}).items():
            p = _position(v)
            if p is not None:
                pts[k] = p + np.asarray((moved or {}).get(k, 0.0), float)
    used = np.unique(np.asarray(triangles))
    y = np.asarray(vertices, float)[used, 1]
    # the head top is the person's: a finished (booth) mesh's crown hole
    # leaves its highest vertex, the hole's rim, 1-7 mm under the source
    # body's calvaria
    top = max(float(y.max()), float(pts["calvaria"][1])) if "calvaria" in pts else float(y.max())
    # ... and so is the floor: the standing surface, the truth's stature
    # under that top (a booth mesh's soles are cut open, its lowest vertex
    # the holes' rim, 2-7 mm above the sole the person stood on)
    floor = top - float(truth["stature"]) if "stature" in truth else float(y.min())
    return anchors_from_points(pts, floor, top)


def truth_measurements(vertices: np.ndarray, triangles: np.ndarray,
                       truth: Mapping[str, Any]) -> dict[str, float]:
    """The measurements of a MakeHuman body by o3dbody's definitions, taken
    on its ground-truth mesh at the rig's levels (its truth joints, armpits
    and crotch; head top from the mesh, or the calvaria over an open crown;
    the floor the truth's stature below it), never from o3dbody's own
    points.

    Parameters
    ----------
    vertices : (V, 3) float array
        The truth mesh in the truth's frame (paper frame, metres).
    triangles : (F, 3) int array
    truth : dict, schema ``o3dbody.truth/1``

    Returns
    -------
    dict of str -> float
        Millimetres (areas mm^2, volumes mm^3); what the definitions cannot
        take on this body is left out.
    """
    from ..measure import BodySurface, measure_body
    from ..measure.definitions import DEFINITIONS

    scale = MM_PER_UNIT[truth.get("units", "m")]
    A = truth_anchors(vertices, triangles, truth)
    ms = measure_body(BodySurface(vertices, triangles), A,
                      closed_surfaces=[("truth mesh", vertices, triangles)])
    return {k: float(v.value) * scale ** DEFINITIONS[k].power for k, v in ms.values.items()}


def compare_measurements(body_json: Mapping[str, Any] | None,
                         truth_mm: Mapping[str, float]) -> dict[str, float | None]:
    """Signed error (mm; percent for areas and volumes) per measurement of
    a body.json against :func:`truth_measurements`; None where the run has
    no value."""
    from ..measure.definitions import DEFINITIONS

    m = (body_json or {}).get("measurements") or {}
    mm = MM_PER_UNIT.get((body_json or {}).get("units"), float("nan"))
    out: dict[str, float | None] = {}
    for k, t in truth_mm.items():
        if k not in m:
            out[k] = None
            continue
        p = DEFINITIONS[k].power
        v = float(m[k]) * mm ** p
        out[k] = 100.0 * (v - t) / t if p > 1 else v - t
    return out


def summarize_measurements(errors: Sequence[Mapping[str, float | None]]) -> dict:
    """Per measurement: median / p90 / max of the absolute errors, count,
    missing count, its group, target and whether median and p90 meet it.

    Parameters
    ----------
    errors : sequence of dicts from :func:`compare_measurements` (or of
        |scan - mesh| differences in the same form)

    Returns
    -------
    dict of name -> dict
    """
    from ..measure.definitions import NAMES

    out = {}
    for k in NAMES:
        vals = [abs(e[k]) for e in errors if k in e and e[k] is not None]
        miss = sum(1 for e in errors if k in e and e[k] is None)
        if not vals and not miss:
            continue
        s = describe(vals, miss)
        g, t = measure_target(k)
        s.update(group=g, target=t,
                 median_ok=(None if not math.isfinite(t) or not vals else s["median"] <= t),
                 p90_ok=(None if not math.isfinite(t) or not vals else s["p90"] <= 2 * t))
        out[k] = s
    return out


def format_measurement_table(summaries: Mapping[str, Mapping], *,
                             markdown: bool = False) -> str:
    """Summaries (label -> :func:`summarize_measurements`) side by side:
    per measurement median / p90 / max (mm; % for area and volume), its
    target and whether each summary meets it ('ok' / 'no')."""
    labels = list(summaries)
    names: list[str] = []
    for lab in labels:
        names += [k for k in summaries[lab] if k not in names]

    def verdict(s):
        if s.get("median_ok") is None:
            return ""
        return " ok" if s["median_ok"] and s["p90_ok"] else " no"

    rows = []
    for k in names:
        g, t = measure_target(k)
        row = [k, "-" if not math.isfinite(t) else f"{t:g}/{2 * t:g}"]
        for lab in labels:
            s = summaries[lab].get(k)
            row.append("-" if not s else _triple(s, 1) + verdict(s)
                       + (f" ({s['missing']} n/a)" if s.get("missing") else ""))
        rows.append(row)
    head = ["measurement", "target"] + [f"{lab} med/p90/max" for lab in labels]
    return _render(head, rows, markdown)
