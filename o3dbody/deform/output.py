"""A derived body (edited, morphed) written as an ordinary output folder:
body.json, sweep.ply (and sweep_<N>.ply for several resolutions),
wireframe.ply, skeleton.ply and structure.npz, so that ``o3dbody view``
shows it and ``o3dbody edit`` / ``morph`` take it again.

Only files that describe the new body are written: the source's cleaned
cloud, raw input, measurements and any exporter's files (GLB ...) belong to
the source and are not carried over. The stale body.json goes first
(:func:`o3dbody.io.bundle.prepare_output`), then the files and body.json are
one commit (:func:`o3dbody.io.bundle.commit_files`: temporaries, renames
with signals held, body.json last), so a failed write leaves no bundle
behind.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.bundle import commit_files, prepare_output
from .files import sweep_file, write_sweep_ply
from .structure import STRUCTURE_FILE, BodyStructure, structure_to_bytes

__all__ = ["structure_doc", "write_structure"]


def _write_lines(path: Path, points, edges) -> None:
    import open3d as o3d

    from ..errors import OutputError

    E = np.asarray(edges, np.int32).reshape(-1, 2)
    ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(points, float)),
                              o3d.utility.Vector2iVector(E))
    if not o3d.io.write_line_set(str(path), ls, write_ascii=True):
        raise OutputError(f"cannot write {path}")


def structure_doc(st: BodyStructure, derived: dict) -> dict:
    """body.json of a derived body.

    Parameters
    ----------
    st : BodyStructure
        Its ``doc`` (the source's body.json) gives the frame, units and
        landmark classes; joints, landmarks, sweep and files are its own.
    derived : dict
        What it was derived from and how (body.json's ``derived``).
    """
    f = st.frame

    def pos(p):
        return [round(float(x), 6) for x in f.to_input(np.asarray(p, float))]

    src = st.doc
    sw = st.sweeps[st.primary]
    V = np.asarray(sw.vertices)
    lms = {}
    for k, p in st.landmarks.items():
        e = dict((src.get("landmarks") or {}).get(k) or {"class": "I", "confidence": 0.0})
        e["position"] = pos(p)
        lms[k] = e
    files = {"sweep": "sweep.ply", "wireframe": "wireframe.ply", "structure": STRUCTURE_FILE}
    if st.joints:
        files["skeleton"] = "skeleton.ply"
    several = len(st.resolutions) > 1
    if several:
        files.update({f"sweep_{n}": sweep_file(n) for n in st.resolutions})
    entry = {"file": "sweep.ply", "resolution": int(sw.resolution),
             "sections": int(sw.n_sections), "vertices": int(len(V)),
             "triangles": int(len(sw.triangles))}
    if several:
        entry["resolutions"] = [
            {"file": sweep_file(n), "resolution": int(n),
             "sections": int(st.sweeps[n].n_sections),
             "vertices": int(len(st.sweeps[n].vertices)),
             "triangles": int(len(st.sweeps[n].triangles))} for n in st.resolutions]
    doc = {
        "schema": src.get("schema", "o3dbody.body/1"),
        "input": None,
        "units": f.units,
        "frame": f.to_json(),
        "frame_confidence": dict(src.get("frame_confidence") or {}),
        "landmarks": lms,
        "joints": {k: pos(p) for k, p in st.joints.items()},
        "bones": [list(b) for b in st.bones],
        # the sweep's own height: the source's measurements are not this body's
        "measurements": {"stature": round(f.length_to_input(float(V[:, 1].max() - V[:, 1].min())),
                                          4)},
        "missing": {},
        "estimated": {"measurement:stature": "the derived sweep surface's height"},
        "timings": {k: round(float(v), 4) for k, v in (src.get("timings") or {}).items()},
        "files": files,
        "sweep": entry,
        "derived": derived,
    }
    return doc


def write_structure(st: BodyStructure, out, derived: dict) -> Path:
    """Write a derived body's output folder.

    Parameters
    ----------
    st : BodyStructure
    out : path
        Created if missing; a stale body.json in it is removed first.
    derived : dict
        body.json's ``derived`` entry.

    Returns
    -------
    Path
        body.json.

    Raises
    ------
    OutputError
        The folder or a file in it cannot be written.
    """
    out = Path(out)
    prepare_output(out)
    doc = structure_doc(st, derived)
    f = st.frame
    wf = st.wireframe_of(st.primary)
    jobs = {}
    for n in st.resolutions:
        sw = st.sweeps[n]
        V = f.to_input(sw.vertices)
        if n == st.primary:
            jobs["sweep.ply"] = lambda p, V=V, T=sw.triangles: write_sweep_ply(p, V, T)
        if len(st.resolutions) > 1:
            jobs[sweep_file(n)] = lambda p, V=V, T=sw.triangles: write_sweep_ply(p, V, T)
    pts, edges = wf.lines()
    jobs["wireframe.ply"] = lambda p: _write_lines(p, f.to_input(pts), edges)
    if st.joints:
        names = list(st.joints)
        J = f.to_input(np.array([st.joints[k] for k in names]))
        E = [(names.index(a), names.index(b)) for a, b in st.bones
             if a in st.joints and b in st.joints]
        jobs["skeleton.ply"] = lambda p: _write_lines(p, J, E)
    data = structure_to_bytes(st)
    jobs[STRUCTURE_FILE] = lambda p: Path(p).write_bytes(data)
    return commit_files(out, jobs, doc)
