"""Output folders from output folders: ``o3dbody export`` adds the rig's
files to a folder, ``o3dbody pose`` writes a posed one.

Both commit as ``o3dbody run`` does, through
:func:`o3dbody.io.bundle.commit_files`: every file is first written to a
temporary in the target folder, and only when all are complete are they
renamed into place, body.json last; on any error the temporaries go and the
folder is as it was (``pose``: no body.json, which it removed first, as
``run`` does).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError, OutputError
from ..io.bundle import commit_files, prepare_output, read_bundle

__all__ = ["export_folder", "pose_folder", "posed_doc"]


def _r6(p) -> list:
    return [round(float(x), 6) + 0.0 for x in p]


def export_folder(folder) -> Path:
    """Add ``body.glb`` and ``skeleton.bvh`` to an output folder (and list them
    in its body.json).

    Raises
    ------
    InputError
        The folder cannot be rigged (:func:`o3dbody.rig.rig_from_bundle`).
    OutputError
    """
    from .files import BVH_FILE, GLB_FILE, write_bvh, write_glb
    from .model import rig_from_bundle

    b = read_bundle(folder)
    rig = rig_from_bundle(b)
    doc = dict(b.doc)
    doc["files"] = {**(doc.get("files") or {}), "glb": GLB_FILE, "bvh": BVH_FILE}
    return commit_files(folder, {GLB_FILE: lambda p: write_glb(p, rig),
                                 BVH_FILE: lambda p: write_bvh(p, rig)}, doc)


def posed_doc(doc: dict, rig, pose, landmarks_in: dict, source: str) -> dict:
    """body.json of a posed body: the joints and landmarks posed, the pose
    recorded under ``pose``; everything else the source's."""
    out = {k: v for k, v in doc.items() if k not in ("input_path",)}
    J = rig.frame.to_input(pose.joints)
    out["joints"] = {n: _r6(J[i]) for i, n in enumerate(rig.names)}
    for n, v in (doc.get("joints") or {}).items():
        if n not in out["joints"]:
            out["joints"][n] = v
    lms = {}
    for n, lm in (doc.get("landmarks") or {}).items():
        lms[n] = {**lm, "position": _r6(landmarks_in[n])} if n in landmarks_in else lm
    out["landmarks"] = lms
    out["pose"] = {"source": source,
                   "angles": {f"{j}.{m}": float(d) for (j, m), d in sorted(pose.angles.items())},
                   "skinning": pose.method,
                   "note": "joints, landmarks and files posed; measurements are the "
                           "source body's (unposed)"}
    return out


def pose_folder(src, out, angles, method: str = "sections") -> tuple[Path, dict]:
    """Pose an output folder into a new one.

    Parameters
    ----------
    src : path
        An ``o3dbody run`` output folder.
    out : path
        The new folder: body.json, sweep.ply, skeleton.ply, wireframe.ply,
        clean.ply (each as ``run`` writes it, posed), body.glb (the rest rig
        with the pose as its animation ``pose``) and skeleton.bvh (rest and
        pose frames).
    angles : list of str or dict
        See :func:`o3dbody.rig.pose.parse_angles`.
    method : {'sections', 'lbs'}

    Returns
    -------
    body.json path, timings (s) of ``rig``, ``pose``, ``write``.

    Raises
    ------
    InputError, OutputError
    """
    import time

    import open3d as o3d
    from scipy.spatial import cKDTree

    from .files import BVH_FILE, GLB_FILE, write_bvh, write_glb
    from .model import rig_from_bundle
    from .pose import parse_angles, pose_rig

    src, out = Path(src), Path(out)
    ang = parse_angles(angles)
    if not ang:
        raise InputError("nothing to pose: give at least one --set JOINT[.MOTION]=DEGREES")
    if src.resolve() == out.resolve():
        raise OutputError(f"--out '{out}' is the folder being posed; choose another --out folder")
    b = read_bundle(src)
    t0 = time.perf_counter()
    rig = rig_from_bundle(b)
    t1 = time.perf_counter()
    prepare_output(out)
    pose = pose_rig(rig, ang, method)
    t2 = time.perf_counter()
    tree = cKDTree(rig.vertices)
    fr = rig.frame

    def move(points_in: np.ndarray) -> np.ndarray:
        p = fr.to_internal(np.asarray(points_in, float))
        _, nearest = tree.query(p)
        return fr.to_input(pose.move(rig, p, nearest))

    lm_in = {n: np.asarray(lm["position"], float) for n, lm in (b.doc.get("landmarks") or {}).items()
             if isinstance(lm, dict) and lm.get("position") is not None}
    names = list(lm_in)
    moved = move(np.array([lm_in[n] for n in names])) if names else np.zeros((0, 3))
    doc = posed_doc(b.doc, rig, pose, dict(zip(names, moved)), str(src))
    V_in = fr.to_input(pose.vertices)

    def write_sweep(path):
        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V_in),
                                      o3d.utility.Vector3iVector(rig.triangles.astype(np.int32)))
        m.compute_vertex_normals()
        if not o3d.io.write_triangle_mesh(str(path), m, write_ascii=False):
            raise OutputError(f"cannot write {path}")

    def write_lines(path, pts, edges):
        ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(pts, float)),
                                  o3d.utility.Vector2iVector(np.asarray(edges, np.int32)))
        if not o3d.io.write_line_set(str(path), ls, write_ascii=True):
            raise OutputError(f"cannot write {path}")

    files = doc.get("files") or {}
    writers = {}
    roles = {}
    sweep_name = files.get("sweep", "sweep.ply")
    writers[sweep_name] = write_sweep
    roles["sweep"] = sweep_name
    jn = list(doc["joints"])
    jp = np.array([doc["joints"][n] for n in jn], float)
    bones = [(jn.index(a), jn.index(b_)) for a, b_ in doc.get("bones", []) if a in jn and b_ in jn]
    writers["skeleton.ply"] = lambda p: write_lines(p, jp, np.array(bones).reshape(-1, 2))
    roles["skeleton"] = "skeleton.ply"
    if b.wireframe is not None:
        wp, we = b.wireframe
        wmoved = move(wp)
        writers["wireframe.ply"] = lambda p: write_lines(p, wmoved, we)
        roles["wireframe"] = "wireframe.ply"
    if b.clean is not None:
        cp, cn, parts = b.clean
        c_int = fr.to_internal(cp)
        _, near = tree.query(c_int)
        c_rig = pose.move(rig, c_int, near)
        c_moved = fr.to_input(c_rig)
        n_moved = None
        if cn is not None:       # a normal turns as a millimetre step along it
            tip = pose.move(rig, c_int + 1e-3 * (cn @ fr.rotation.T), near)
            d = (tip - c_rig) @ fr.rotation
            n_moved = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)

        def write_clean(path):
            pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(np.asarray(c_moved, np.float64)))
            if n_moved is not None:
                pcd.point.normals = o3d.core.Tensor(np.asarray(n_moved, np.float64))
            if parts is not None:
                pcd.point.part = o3d.core.Tensor(np.asarray(parts, np.int32).reshape(-1, 1))
            if not o3d.t.io.write_point_cloud(str(path), pcd, write_ascii=False):
                raise OutputError(f"cannot write {path}")
        writers["clean.ply"] = write_clean
        roles["clean"] = "clean.ply"
    writers[GLB_FILE] = lambda p: write_glb(p, rig, pose)
    roles["glb"] = GLB_FILE
    writers[BVH_FILE] = lambda p: write_bvh(p, rig, pose)
    roles["bvh"] = BVH_FILE
    doc["files"] = roles
    t3 = time.perf_counter()
    body = commit_files(out, writers, doc)
    return body, {"rig": t1 - t0, "pose": t2 - t1, "write": time.perf_counter() - t3}
