"""The rigged body: the sweep surface, the contract's skeleton and the skin
weights, in one frame that glTF and BVH can use.

The rig's frame is the subject's (X the subject's left, Y up, Z front) in
metres, with its origin on the floor (the sweep's lowest point) below the
pelvis joint: glTF's frame (Y up, facing +Z, metres). :attr:`Rig.frame` maps
it to the input's frame and units and back (``to_input``, ``to_internal``),
so every output besides the GLB is reported in the input's frame.

A rig is built the same way from a run's result (:func:`rig_from_result`,
the writers of ``o3dbody run``) and from an output folder
(:func:`rig_from_bundle`: ``o3dbody export``, ``pose``, ``stack``): from the
input-frame sweep vertices and joints with body.json's frame and units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..frame import Frame
from ..sweep.layout import SweepLayout, sweep_layout
from ..wireframe.plan import default_density
from .skin import JOINT_ORDER, Skin, joint_parents, skin_weights

__all__ = ["Rig", "build_rig", "rig_from_bundle", "rig_from_result", "find_layout",
           "subject_frame"]


@dataclass(frozen=True)
class Rig:
    """A rigged sweep surface at rest.

    Attributes
    ----------
    names : tuple of str
        Joints, parents first (:data:`o3dbody.rig.skin.JOINT_ORDER`).
    parents : (J,) int64
        Parent index of each joint, -1 for the root (pelvis).
    joints : (J, 3) float64
        Rest joint positions, rig frame (metres).
    vertices : (V, 3) float64
        Rest sweep vertices, rig frame.
    triangles : (F, 3) int64
    layout : SweepLayout
    skin : Skin
    frame : Frame
        Rig frame <-> input frame: ``frame.to_input`` maps rig points to the
        input's frame and units.
    """

    names: tuple
    parents: np.ndarray
    joints: np.ndarray
    vertices: np.ndarray
    triangles: np.ndarray
    layout: SweepLayout
    skin: Skin
    frame: Frame

    def joint(self, name: str) -> np.ndarray:
        return self.joints[self.names.index(name)]

    @property
    def offsets(self) -> np.ndarray:
        """(J, 3) each joint minus its parent (the root: its position)."""
        par = np.where(self.parents < 0, 0, self.parents)
        return self.joints - np.where(self.parents[:, None] < 0, 0.0, self.joints[par])


def _orthonormal(rows: np.ndarray) -> np.ndarray:
    """The rotation nearest to body.json's rounded frame rows."""
    U, _, Vt = np.linalg.svd(rows)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        raise InputError("body.json's frame is not right-handed (left = up x front); "
                         "rerun 'o3dbody run'")
    return R


def subject_frame(frame_doc: dict, units: str, points_in: np.ndarray,
                  pelvis_in: np.ndarray) -> Frame:
    """The rig frame of a body: body.json's axes and units, origin on the floor
    (lowest of ``points_in``) below the pelvis joint.

    Parameters
    ----------
    frame_doc : dict
        body.json's ``frame`` (``up``, ``front``, ``left``).
    units : str
    points_in : (V, 3) input-frame points (the sweep)
    pelvis_in : (3,)
    """
    try:
        rows = np.array([frame_doc["left"], frame_doc["up"], frame_doc["front"]], float)
        if rows.shape != (3, 3) or not np.isfinite(rows).all():
            raise ValueError
    except (KeyError, TypeError, ValueError):
        raise InputError("body.json has no usable 'frame' (up, front, left); "
                         "rerun 'o3dbody run'") from None
    R = _orthonormal(rows)
    base = Frame(up=R[1], front=R[2], left=R[0], units=units, origin=np.zeros(3))
    q = base.to_internal(points_in)
    p = base.to_internal(np.asarray(pelvis_in, float)[None])[0]
    o_s = np.array([p[0], q[:, 1].min(), p[2]])
    return Frame(up=R[1], front=R[2], left=R[0], units=units, origin=o_s / base.scale @ R)


def find_layout(n_vertices: int, resolution: int, n_sections: int | None = None) -> SweepLayout:
    """The sweep layout of a sweep file (its resolution at the default section
    density), checked against the file's vertex count.

    Raises
    ------
    InputError
        The sweep was not built with that layout.
    """
    lay = sweep_layout(int(resolution), default_density(int(resolution)))
    if lay.n_vertices != n_vertices or (n_sections is not None and lay.n_sections != n_sections):
        raise InputError(f"the sweep has {n_vertices} vertices, not the {lay.n_vertices} of a "
                         f"resolution-{resolution} sweep; rerun 'o3dbody run'")
    return lay


def build_rig(vertices_in: np.ndarray, triangles: np.ndarray, joints_in: dict,
              frame_doc: dict, units: str, layout: SweepLayout) -> Rig:
    """A rig from input-frame sweep vertices and joints.

    Parameters
    ----------
    vertices_in : (V, 3) float
        Sweep vertices, input frame and units.
    triangles : (F, 3) int
    joints_in : dict of str -> (3,)
        Every joint of :data:`JOINT_ORDER`, input frame.
    frame_doc, units
        body.json's ``frame`` and ``units``.
    layout : SweepLayout

    Raises
    ------
    InputError
        A joint is missing or the sweep does not match the layout.
    """
    missing = [n for n in JOINT_ORDER if n not in joints_in]
    if missing:
        raise InputError(f"cannot rig this body: joints {', '.join(missing)} are missing "
                         "from body.json")
    Vin = np.asarray(vertices_in, float)
    if len(Vin) != layout.n_vertices:
        raise InputError(f"the sweep has {len(Vin)} vertices, its layout {layout.n_vertices}")
    frame = subject_frame(frame_doc, units, Vin, joints_in["pelvis"])
    J = frame.to_internal(np.array([joints_in[n] for n in JOINT_ORDER], float))
    V = frame.to_internal(Vin)
    parents = joint_parents()
    skin = skin_weights(V, layout, dict(zip(JOINT_ORDER, J)))
    return Rig(names=JOINT_ORDER, parents=parents, joints=J, vertices=V,
               triangles=np.asarray(triangles, np.int64), layout=layout, skin=skin, frame=frame)


def rig_from_bundle(bundle) -> Rig:
    """The rig of an output folder read by :func:`o3dbody.io.bundle.read_bundle`.

    Raises
    ------
    InputError
        No sweep, missing joints, or a sweep of an unknown layout.
    """
    doc = bundle.doc
    if bundle.sweep is None or "sweep" not in doc:
        raise InputError(f"'{bundle.path}' has no sweep surface to rig (body.json 'missing' "
                         "says why); rerun 'o3dbody run' on a whole body")
    V, T, _ = bundle.sweep
    lay = find_layout(len(V), doc["sweep"].get("resolution", 0), doc["sweep"].get("sections"))
    if not np.array_equal(np.asarray(T), lay.triangles):
        raise InputError(f"'{bundle.path}': the sweep's triangles are not its layout's; "
                         "rerun 'o3dbody run'")
    return build_rig(V, T, doc.get("joints") or {}, doc.get("frame") or {},
                     doc.get("units", "m"), lay)


def rig_from_result(result) -> Rig:
    """The rig of a run's result (as :func:`rig_from_bundle` would read it back)."""
    f = result.frame
    V = f.to_input(result.sweep.vertices)
    joints = {n: f.to_input(np.asarray(p, float)) for n, p in result.joints.items()}
    lay = find_layout(len(V), result.sweep.resolution, result.sweep.n_sections)
    return build_rig(V, result.sweep.triangles, joints, f.to_json(), f.units, lay)
