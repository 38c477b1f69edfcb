"""The pipeline's measurement stage: what a run found -> a MeasurementSet.

Meshes are measured on their exact sections (the input's largest piece, in
the internal frame), scans on point slabs of the cleaned cloud.
"""

from __future__ import annotations

import time

import numpy as np

from .definitions import DEFINITIONS
from .stage import ESTIMATED_CONFIDENCE, MeasurementSet, anchors_from_points, measure_body
from .surface import BodySurface

__all__ = ["measure_run", "ANCHOR_LANDMARKS"]

#: Landmarks the levels use besides the joints.
ANCHOR_LANDMARKS = ("armpit_left", "armpit_right", "crotch")


def measure_run(*, mesh, points, normals, spacing, parts, landmarks, joints, estimated,
                stature, floor, sweep=None, missing=None,
                floor_estimated: bool = False, floor_unseen: str | None = None,
                height_order=None) -> MeasurementSet:
    """Measure one body from the pipeline's stages.

    Parameters
    ----------
    mesh : ((V, 3) float array, (F, 3) int array) or None
        The input mesh's largest piece, internal frame, metres (None: a scan).
    points, normals : (K, 3) float arrays
        The cleaned cloud, internal frame.
    spacing : float
        Its working spacing (metres).
    parts : (K,) int array or None
    landmarks : dict of str -> Landmark
    joints : dict of str -> (3,) array
    estimated : dict
        The run's estimated points (``joint:<name>`` for joints).
    stature : float
        Metres.
    floor : float
        Height of the sole plane (internal y).
    sweep : SweepSurface or None
        Its closed surface gives area and volume where the mesh is not closed.
    missing : dict, optional
        The run's missing points and why (``joint:<name>`` for joints): a
        measurement that needs one says why it is missing.
    floor_estimated : bool
        The sole plane was estimated (feet out of view): heights get the
        estimated confidence.
    floor_unseen : str, optional
        Why there is no sole plane at all (feet and head top out of view):
        every height but the stature (a lower bound, estimated) is missing
        with this reason.
    height_order : (K,) int array, optional
        The cloud's indices by increasing height (stable), when the caller
        sorted them already (the landmark stage's slabs).

    Returns
    -------
    MeasurementSet
    """
    t = time.perf_counter()
    pts = {k: np.asarray(v, float) for k, v in joints.items()}
    conf = {k: (ESTIMATED_CONFIDENCE if f"joint:{k}" in estimated else 1.0) for k in pts}
    for k in ANCHOR_LANDMARKS:
        if k in landmarks:
            pts[k] = np.asarray(landmarks[k].position, float)
            conf[k] = (ESTIMATED_CONFIDENCE if k in estimated
                       else float(landmarks[k].confidence))
    closed = []
    if mesh is not None:
        v, tri = mesh
        S = BodySurface(v, tri)
        closed.append(("input mesh", v, tri))
    else:
        S = BodySurface(points, normals=normals, spacing=spacing, parts=parts,
                        height_order=height_order)
    if sweep is not None:
        closed.append(("sweep surface", sweep.vertices, sweep.triangles))
    conf["floor"] = ESTIMATED_CONFIDENCE if floor_estimated or floor_unseen else 1.0
    reasons = {k.split(":", 1)[-1]: v for k, v in (missing or {}).items()}
    top = floor + float(stature)
    A = anchors_from_points(pts, floor, top, conf, reasons)
    ms = measure_body(S, A, stature=stature, closed_surfaces=closed)
    values, lost = ms.values, dict(ms.missing)
    if floor_unseen:
        # a height above the scan's lowest point is no height: missing, not
        # made up (the stature stays, a lower bound listed as estimated)
        lost.update({k: f"no floor: {floor_unseen}" for k in values
                     if k != "stature" and DEFINITIONS[k].kind == "height"})
        values = {k: v for k, v in values.items() if k not in lost}
        lost = {k: lost[k] for k in DEFINITIONS if k in lost}
    return MeasurementSet(values=values, missing=lost, surface=ms.surface,
                          seconds=time.perf_counter() - t, floor=ms.floor,
                          not_applicable=ms.not_applicable)
