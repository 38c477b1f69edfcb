"""``o3dbody run INPUT``: the whole pipeline on one body, outputs to a folder."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

from ..errors import OutputError
from ..sweep import DEFAULT_RESOLUTION

AXIS_CHOICES = ("auto", "x", "-x", "y", "-y", "z", "-z")


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="feature points, skeleton and sweep surface of one body",
                       description="Run the pipeline on a human mesh or raw scan.")
    p.add_argument("input", metavar="INPUT",
                   help="mesh (PLY OBJ STL OFF glTF GLB) or point cloud (PLY PCD XYZ XYZN PTS)")
    p.add_argument("--out", metavar="DIR", help="output folder (default ./<input stem>.o3dbody/)")
    add_frame_options(p)
    p.add_argument("--resolution", type=_resolution, default=DEFAULT_RESOLUTION, metavar="N",
                   help="vertices per sweep section, a multiple of 4 in 8..256 "
                        f"(default {DEFAULT_RESOLUTION})")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def add_frame_options(p, note: str = "") -> None:
    """--up, --front, --units: the overrides of the subject's frame and units
    (shared by run, view and render); `note` prefixes their help."""
    p.add_argument("--up", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help=f"{note}head-wards axis: auto (default) or x -x y -y z -z")
    p.add_argument("--front", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help=f"{note}axis the subject faces: auto (default) or x -x y -y z -z")
    p.add_argument("--units", default="auto", choices=("auto", "m", "cm", "mm"),
                   help=f"{note}input units (default auto, from the body's size)")


def _resolution(text: str) -> int:
    import argparse

    from ..sweep import check_resolution

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--resolution must be an integer, got {text!r}") from None
    try:
        return check_resolution(n)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--{exc}") from None


def atomic_write(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename, so a
    reader never sees a partial file. ``write(tmp_path)`` produces it."""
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


def _write_json(doc):
    def w(tmp: Path):
        tmp.write_text(json.dumps(doc, indent=2) + "\n")
    return w


def _write_cloud(points, normals, parts):
    """Cleaned body: xyz, outward normals and the per-point part label
    (o3dbody.features.PARTS) as an int property 'part'."""
    def w(tmp: Path):
        import numpy as np
        import open3d as o3d

        pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(np.asarray(points, np.float64)))
        pcd.point.normals = o3d.core.Tensor(np.asarray(normals, np.float64))
        pcd.point.part = o3d.core.Tensor(np.asarray(parts, np.int32)[:, None])
        if not o3d.t.io.write_point_cloud(str(tmp), pcd, write_ascii=False):
            raise OutputError(f"cannot write {tmp}")
    return w


def _write_lines(points, edges):
    """Joints as vertices, bones as edges (PLY 'edge' elements)."""
    def w(tmp: Path):
        import numpy as np
        import open3d as o3d

        ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(points, float)),
                                  o3d.utility.Vector2iVector(np.asarray(edges, np.int32)))
        if not o3d.io.write_line_set(str(tmp), ls, write_ascii=True):
            raise OutputError(f"cannot write {tmp}")
    return w


def _write_mesh(vertices, triangles):
    def w(tmp: Path):
        import numpy as np
        import open3d as o3d

        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, float)),
                                      o3d.utility.Vector3iVector(np.asarray(triangles, np.int32)))
        m.compute_vertex_normals()
        if not o3d.io.write_triangle_mesh(str(tmp), m, write_ascii=False):
            raise OutputError(f"cannot write {tmp}")
    return w


def write_outputs(result, out: Path) -> dict:
    """Every output file of a run, atomically, in the input's frame and units.

    Returns
    -------
    dict of file role -> file name (body.json's ``files``)
    """
    import numpy as np

    files = {}
    frame = result.frame
    parts = (result.features.parts if result.features is not None
             else np.full(len(result.points), -1))
    atomic_write(out / "clean.ply", _write_cloud(result.clean.points,
                                                 frame.directions_to_input(result.normals),
                                                 parts))
    files["clean"] = "clean.ply"
    if result.joints:
        names = list(result.joints)
        pts = frame.to_input(np.array([result.joints[n] for n in names]))
        edges = [(names.index(a), names.index(b)) for a, b in result.bones]
        atomic_write(out / "skeleton.ply", _write_lines(pts, edges if edges else
                                                        np.zeros((0, 2), int)))
        files["skeleton"] = "skeleton.ply"
    if result.sweep is not None:
        atomic_write(out / "sweep.ply", _write_mesh(frame.to_input(result.sweep.vertices),
                                                    result.sweep.triangles))
        files["sweep"] = "sweep.ply"
    if result.wireframe is not None:
        from ..wireframe import wireframe_lines

        pts, edges = wireframe_lines(result.wireframe)
        atomic_write(out / "wireframe.ply", _write_lines(frame.to_input(pts), edges))
        files["wireframe"] = "wireframe.ply"
    return files


def _one_blas_thread():
    """BLAS limited to one thread while the pipeline runs: its matrix
    products are (N, 3) x (3, 3), where threads never pay, and on a busy
    machine each product can wait milliseconds for a second thread to be
    scheduled. (threadpoolctl comes with scikit-learn; without it, no limit.)"""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def run(args) -> int:
    from ..pipeline import process

    src = Path(args.input)
    out = Path(args.out) if args.out else Path.cwd() / f"{src.stem}.o3dbody"
    body_json = out / "body.json"
    try:
        with _one_blas_thread():
            result = process(src, up=args.up, front=args.front, units=args.units,
                             resolution=args.resolution)
    except BaseException:
        # A failed run must not leave an older body.json looking like its result.
        try:
            body_json.unlink()
        except OSError:
            pass
        raise
    try:
        out.mkdir(parents=True, exist_ok=True)
        result.files.update(write_outputs(result, out))
        doc = result.to_json()
        doc["input_path"] = str(src.resolve())
        atomic_write(body_json, _write_json(doc))
    except OSError as exc:
        raise OutputError(f"cannot write to '{out}': {exc.strerror or exc}; "
                          "choose another --out folder") from None
    if not args.quiet:
        print(f"o3dbody: wrote {body_json}")
    return 0
