"""``o3dbody run INPUT``: the whole pipeline on one body, outputs to a folder."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

from ..errors import OutputError

AXIS_CHOICES = ("auto", "x", "-x", "y", "-y", "z", "-z")


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="feature points, skeleton and sweep surface of one body",
                       description="Run the pipeline on a human mesh or raw scan.")
    p.add_argument("input", metavar="INPUT",
                   help="mesh (PLY OBJ STL OFF glTF GLB) or point cloud (PLY PCD XYZ XYZN PTS)")
    p.add_argument("--out", metavar="DIR", help="output folder (default ./<input stem>.o3dbody/)")
    p.add_argument("--up", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help="head-wards axis: auto (default) or x -x y -y z -z")
    p.add_argument("--front", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help="axis the subject faces: auto (default) or x -x y -y z -z")
    p.add_argument("--units", default="auto", choices=("auto", "m", "cm", "mm"),
                   help="input units (default auto, from the body's size)")
    p.add_argument("--resolution", type=_resolution, default=16, metavar="N",
                   help="vertices per sweep section, a multiple of 4 >= 8 (default 16)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def _resolution(text: str) -> int:
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--resolution must be an integer, got {text!r}") from None
    if n < 8 or n % 4 or n > 256:
        raise argparse.ArgumentTypeError(f"--resolution must be a multiple of 4 in 8..256, got {n}")
    return n


def atomic_write(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename, so a
    reader never sees a partial file. ``write(tmp_path)`` produces it."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _write_json(doc):
    def w(tmp: Path):
        tmp.write_text(json.dumps(doc, indent=2) + "\n")
    return w


def _write_cloud(points, normals):
    def w(tmp: Path):
        import open3d as o3d

        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        pcd.normals = o3d.utility.Vector3dVector(normals)
        if not o3d.io.write_point_cloud(str(tmp), pcd, write_ascii=False):
            raise OutputError(f"cannot write {tmp}")
    return w


def run(args) -> int:
    from ..pipeline import process

    src = Path(args.input)
    out = Path(args.out) if args.out else Path.cwd() / f"{src.stem}.o3dbody"
    body_json = out / "body.json"
    try:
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
        files = {"clean": "clean.ply"}
        clean = result.clean
        atomic_write(out / "clean.ply", _write_cloud(clean.points, result.frame.directions_to_input(
            result.normals)))
        result.files.update(files)
        atomic_write(body_json, _write_json(result.to_json()))
    except OSError as exc:
        raise OutputError(f"cannot write to '{out}': {exc.strerror or exc}; "
                          "choose another --out folder") from None
    if not args.quiet:
        print(f"o3dbody: wrote {body_json}")
    return 0
