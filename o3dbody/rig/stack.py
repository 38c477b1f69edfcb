"""Example-based modelling: the same-topology sweeps of many bodies stacked
into arrays ready for PCA (``o3dbody stack``), and the PCA itself.

Every sweep of one resolution has the same vertex numbering and triangles
(:mod:`o3dbody.sweep.layout`), so vertex ``i`` is the same place on every
body: a body is one vector of ``3 V`` coordinates. Each is taken in its rig
frame (:mod:`o3dbody.rig.model`: X the subject's left, Y up, Z front,
metres, origin on the floor below the pelvis), which removes the scanner's
frame, units and placement; nothing else (no scaling: stature is a mode).

``shapes.npz`` holds:

=====================  ==============  =========================================
key                    shape           what
=====================  ==============  =========================================
``names``              (B,)            each folder's name
``folders``            (B,)            each folder's path
``vertices``           (B, V, 3)       sweep vertices, rig frame, metres
``triangles``          (F, 3)          the shared triangle list
``joints``             (B, J, 3)       joints, rig frame, metres
``joint_names``        (J,)
``measurements``       (B, M)          body.json measurements in SI units (m,
                                       m2, m3; NaN where a body has none)
``measurement_names``  (M,)
``rotations``          (B, 3, 3)       rows left, up, front in each input frame
``origins``            (B, 3)          the rig origin in each input frame
``units``              (B,)            each input's units
``resolution``         ()
=====================  ==============  =========================================

A rig-frame point ``p`` of body ``b`` is ``p / s @ rotations[b] + origins[b]``
in its input frame (``s`` metres per unit of ``units[b]``).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..frame import METRES_PER_UNIT

__all__ = ["Stack", "stack_folders", "stack_bytes", "load_stack", "pca"]


@dataclass(frozen=True)
class Stack:
    """Bodies of one sweep layout (see the module docstring for the fields)."""

    names: np.ndarray
    folders: np.ndarray
    vertices: np.ndarray
    triangles: np.ndarray
    joints: np.ndarray
    joint_names: np.ndarray
    measurements: np.ndarray
    measurement_names: np.ndarray
    rotations: np.ndarray
    origins: np.ndarray
    units: np.ndarray
    resolution: int


def _si(value: float, unit: str | None, body_units: str) -> float:
    """A measurement in SI units: ``unit`` like 'mm', 'cm2', 'm3' (or None:
    a length in the body's units)."""
    u = unit or body_units
    power = 1
    if u and u[-1] in "23":
        u, power = u[:-1], int(u[-1])
    if u not in METRES_PER_UNIT:
        return float(value)                      # not a length (a ratio, an angle)
    return float(value) * METRES_PER_UNIT[u] ** power


def stack_folders(folders) -> Stack:
    """Stack the rigged sweeps of output folders.

    Parameters
    ----------
    folders : sequence of path
        Folders written by ``o3dbody run`` (or edit, morph, pose), all of
        one sweep resolution.

    Returns
    -------
    Stack

    Raises
    ------
    InputError
        Fewer than one folder, a folder without a usable sweep or joints,
        or sweeps of different resolutions.
    """
    from ..io.bundle import read_bundle
    from .model import rig_from_bundle

    folders = [Path(f) for f in folders]
    if not folders:
        raise InputError("nothing to stack: give one or more output folders")
    rigs, docs = [], []
    for f in folders:
        b = read_bundle(f)
        rigs.append(rig_from_bundle(b))
        docs.append(b.doc)
    res = {r.layout.resolution for r in rigs}
    if len(res) > 1:
        by = ", ".join(f"{f.name}: {r.layout.resolution}" for f, r in zip(folders, rigs))
        raise InputError(f"sweeps of different resolutions cannot be stacked ({by}); rerun "
                         "'o3dbody run --resolution N' with one N")
    mnames = sorted({k for d in docs for k in (d.get("measurements") or {})})
    M = np.full((len(docs), len(mnames)), np.nan)
    for i, d in enumerate(docs):
        det = d.get("measurement_details") or {}
        for j, k in enumerate(mnames):
            v = (d.get("measurements") or {}).get(k)
            if isinstance(v, (int, float)):
                unit = det.get(k, {}).get("units") if isinstance(det.get(k), dict) else None
                M[i, j] = _si(v, unit, d.get("units", "m"))
    return Stack(names=np.array([f.name for f in folders]),
                 folders=np.array([str(f) for f in folders]),
                 vertices=np.stack([r.vertices for r in rigs]),
                 triangles=rigs[0].triangles.copy(),
                 joints=np.stack([r.joints for r in rigs]),
                 joint_names=np.array(rigs[0].names),
                 measurements=M, measurement_names=np.array(mnames, dtype=str),
                 rotations=np.stack([r.frame.rotation for r in rigs]),
                 origins=np.stack([r.frame.origin for r in rigs]),
                 units=np.array([r.frame.units for r in rigs]),
                 resolution=int(res.pop()))


def stack_bytes(stack: Stack) -> bytes:
    """``shapes.npz``'s bytes (compressed)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(getattr(stack, k)) for k in Stack.__dataclass_fields__})
    return buf.getvalue()


def load_stack(path) -> Stack:
    """Read a ``shapes.npz``."""
    with np.load(path, allow_pickle=False) as z:
        kw = {k: z[k] for k in Stack.__dataclass_fields__}
    kw["resolution"] = int(kw["resolution"])
    return Stack(**kw)


def pca(vertices: np.ndarray, k: int | None = None):
    """Principal components of stacked bodies.

    Parameters
    ----------
    vertices : (B, V, 3)
    k : int, optional
        Modes to keep (default all, at most B - 1).

    Returns
    -------
    mean : (V, 3)
        The mean body.
    modes : (k, V, 3)
        Unit-norm modes (as 3 V vectors), by decreasing variance.
    sigma : (k,)
        Standard deviation of the bodies' scores along each mode (metres, as
        a norm over all 3 V coordinates: the RMS displacement of a vertex at
        one sigma is ``sigma / sqrt(V)``).
    scores : (B, k)
        Each body's coordinates: ``body = mean + sum_j scores[b, j] modes[j]``
        over all modes.
    """
    X = np.asarray(vertices, float)
    B = len(X)
    mean = X.mean(axis=0)
    D = (X - mean).reshape(B, -1)
    U, S, Vt = np.linalg.svd(D, full_matrices=False)
    kk = max(B - 1, 1) if k is None else min(int(k), max(B - 1, 1))
    # a mode's sign is arbitrary: make each mode's largest body score positive
    sgn = np.sign(U[np.argmax(np.abs(U), axis=0), np.arange(U.shape[1])])
    sgn[sgn == 0] = 1.0
    U, Vt = U * sgn, Vt * sgn[:, None]
    sigma = S / np.sqrt(max(B - 1, 1))
    return mean, Vt[:kk].reshape(kk, *X.shape[1:]), sigma[:kk], (U * S)[:, :kk]
