"""The output bundle: the folder ``o3dbody run`` writes (body.json and the
files it lists), written and read back in one place.

Writing goes through a registry of writers (:data:`WRITERS`): each has a
role (its key in body.json's ``files``), a file name and a function that
writes it from a :class:`o3dbody.result.BodyResult`; exporters join it with
:func:`register_writer`. Every file is written atomically (a temporary file
in the same folder, then a rename) and body.json last.

Everything in the bundle is in the input's frame and units.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import OutputError, ReadError

__all__ = ["BODY_JSON", "Writer", "WRITERS", "register_writer", "atomic_write", "write_bundle",
           "Bundle", "read_doc", "read_bundle"]

#: The bundle's index file: a folder is a bundle when it holds one.
BODY_JSON = "body.json"


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Write through a temporary file in the same folder, then rename, so a
    reader never sees a partial file. ``write(tmp_path)`` produces it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        # mkstemp makes 0600 files; outputs get the usual umask-based mode.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@dataclass(frozen=True)
class Writer:
    """One file of the bundle.

    Attributes
    ----------
    role : str
        Its key in body.json's ``files``.
    filename : str
    write : callable ``(result, path) -> None``
        Writes the file at ``path`` (a temporary name; Open3D's writers pick
        the format from the suffix, which the temporary name keeps).
    wanted : callable ``(result) -> bool``
        Whether this result has anything to write.
    """

    role: str
    filename: str
    write: Callable
    wanted: Callable = field(default=lambda result: True)


#: role -> Writer, in writing order.
WRITERS: dict[str, Writer] = {}


def register_writer(role: str, filename: str, wanted: Callable | None = None):
    """Decorator adding ``write(result, path)`` to :data:`WRITERS`."""
    def deco(fn):
        WRITERS[role] = Writer(role, filename, fn, wanted or (lambda result: True))
        return fn
    return deco


@register_writer("clean", "clean.ply")
def _write_clean(result, path: Path) -> None:
    """Cleaned body: xyz, outward normals and the per-point part label
    (:data:`o3dbody.landmarks.PARTS`) as an int property 'part'."""
    import open3d as o3d

    parts = result.parts if result.parts is not None else np.full(len(result.points), -1)
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(np.asarray(result.clean.points, np.float64)))
    pcd.point.normals = o3d.core.Tensor(np.asarray(
        result.frame.directions_to_input(result.normals), np.float64))
    pcd.point.part = o3d.core.Tensor(np.asarray(parts, np.int32)[:, None])
    if not o3d.t.io.write_point_cloud(str(path), pcd, write_ascii=False):
        raise OutputError(f"cannot write {path}")


def _write_lines(path: Path, points, edges) -> None:
    """Points as vertices, edges as PLY 'edge' elements (a line set)."""
    import open3d as o3d

    ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(points, float)),
                              o3d.utility.Vector2iVector(np.asarray(edges, np.int32)))
    if not o3d.io.write_line_set(str(path), ls, write_ascii=True):
        raise OutputError(f"cannot write {path}")


@register_writer("skeleton", "skeleton.ply", wanted=lambda r: bool(r.joints))
def _write_skeleton(result, path: Path) -> None:
    """Joints as vertices, bones as edges."""
    names = list(result.joints)
    pts = result.frame.to_input(np.array([result.joints[n] for n in names]))
    edges = [(names.index(a), names.index(b)) for a, b in result.bones]
    _write_lines(path, pts, edges if edges else np.zeros((0, 2), int))


@register_writer("sweep", "sweep.ply", wanted=lambda r: r.sweep is not None)
def _write_sweep(result, path: Path) -> None:
    """The sweep surface with vertex normals."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.asarray(result.frame.to_input(result.sweep.vertices), float)),
        o3d.utility.Vector3iVector(np.asarray(result.sweep.triangles, np.int32)))
    m.compute_vertex_normals()
    if not o3d.io.write_triangle_mesh(str(path), m, write_ascii=False):
        raise OutputError(f"cannot write {path}")


@register_writer("wireframe", "wireframe.ply", wanted=lambda r: r.wireframe is not None)
def _write_wireframe(result, path: Path) -> None:
    """The sections as closed polylines and the parts' centre lines."""
    pts, edges = result.wireframe.lines()
    _write_lines(path, result.frame.to_input(pts), edges)


def write_bundle(result, out, input_path: str | None = None) -> Path:
    """Write every file of a result's bundle, then its body.json.

    Parameters
    ----------
    result : o3dbody.result.BodyResult
    out : path
        The folder (created if missing).
    input_path : str, optional
        Recorded as body.json's ``input_path`` (the viewer's raw layer).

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
    try:
        out.mkdir(parents=True, exist_ok=True)
        for w in WRITERS.values():
            if w.wanted(result):
                atomic_write(out / w.filename, lambda tmp, w=w: w.write(result, tmp))
                result.files[w.role] = w.filename
        doc = result.to_json()
        if input_path is not None:
            doc["input_path"] = input_path
        body = out / BODY_JSON
        atomic_write(body, lambda tmp: tmp.write_text(json.dumps(doc, indent=2) + "\n"))
    except OSError as exc:
        raise OutputError(f"cannot write to '{out}': {exc.strerror or exc}; "
                          "choose another --out folder") from None
    return body


@dataclass(frozen=True)
class Bundle:
    """An output folder read back.

    Attributes
    ----------
    path : Path
        The folder.
    doc : dict
        body.json (its ``joints`` numbered ``j0 ...`` from skeleton.ply when
        body.json has none).
    clean : (points (N, 3), normals (N, 3) or None, parts (N,) or None) or None
    wireframe : (points (P, 3), edges (E, 2)) or None
    sweep : (vertices (V, 3), triangles (F, 3), colours (V, 3) or None) or None
    notes : tuple of str
        Files that were listed but unusable.
    """

    path: Path
    doc: dict
    clean: tuple | None = None
    wireframe: tuple | None = None
    sweep: tuple | None = None
    notes: tuple = ()


def read_doc(out) -> dict:
    """body.json of an output folder, checked to be one.

    Raises
    ------
    ReadError
        Missing, not JSON, or not an o3dbody body.json.
    """
    body = Path(out) / BODY_JSON
    try:
        doc = json.loads(body.read_text())
    except OSError as exc:
        raise ReadError(f"cannot read '{body}': {exc.strerror or exc}; "
                        "pass an input file or a folder written by 'o3dbody run'") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReadError(f"'{body}' is not valid JSON ({exc}); rerun 'o3dbody run'") from None
    if not isinstance(doc, dict) or not str(doc.get("schema", "")).startswith("o3dbody.body/"):
        raise ReadError(f"'{body}' is not an o3dbody body.json (schema o3dbody.body/1); "
                        "rerun 'o3dbody run'")
    return doc


def read_bundle(out) -> Bundle:
    """Read an ``o3dbody run`` output folder (body.json and its files).

    Files that are absent (wireframe.ply and sweep.ply before those stages
    exist) leave their entry None.

    Raises
    ------
    ReadError
        body.json is missing or not an o3dbody body.json.
    """
    import open3d as o3d

    out = Path(out)
    doc = read_doc(out)
    files = doc.get("files") or {}
    notes: list[str] = []

    def file_of(role: str) -> Path | None:
        p = out / str(files.get(role, WRITERS[role].filename))
        return p if p.is_file() else None

    clean = None
    p = file_of("clean")
    if p is not None:
        pc = o3d.t.io.read_point_cloud(str(p))
        if "positions" in pc.point and len(pc.point.positions):
            pts = pc.point.positions.numpy().astype(float)
            nrm = pc.point.normals.numpy().astype(float) if "normals" in pc.point else None
            parts = pc.point.part.numpy().reshape(-1) if "part" in pc.point else None
            clean = (pts, nrm, parts)
        else:
            notes.append(f"'{p.name}' holds no points")

    if not doc.get("joints"):
        p = file_of("skeleton")
        if p is not None:  # body.json without joint names: number them
            ls = o3d.io.read_line_set(str(p))
            pts = np.asarray(ls.points)
            doc = {**doc, "joints": {f"j{i}": list(q) for i, q in enumerate(pts)},
                   "bones": [[f"j{a}", f"j{b}"] for a, b in np.asarray(ls.lines)]}

    wire = None
    p = file_of("wireframe")
    if p is not None:
        ls = o3d.io.read_line_set(str(p))
        if len(ls.lines):
            wire = (np.asarray(ls.points), np.asarray(ls.lines))

    sweep = None
    p = file_of("sweep")
    if p is not None:
        m = o3d.io.read_triangle_mesh(str(p))
        if len(m.triangles):
            sweep = (np.asarray(m.vertices), np.asarray(m.triangles),
                     np.asarray(m.vertex_colors) if m.has_vertex_colors() else None)
    return Bundle(path=out, doc=doc, clean=clean, wireframe=wire, sweep=sweep, notes=tuple(notes))
