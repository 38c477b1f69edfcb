#!/usr/bin/env python
"""Simulate a raw body-scanner scan of a body mesh (thin CLI over
:mod:`o3dbody.testing.simulate`).

    python -m tools.simulate_scan data/bodies/f_avg.ply /tmp/scan.ply \\
        --units mm --up z --yaw 30 --translation 1200 -300 850

writes ``/tmp/scan.ply`` (binary PLY, float64 xyz), ``/tmp/scan.labels.npz``
(per-point labels etc.) and, when the mesh has a ``<stem>.truth.json`` next
to it (or ``--truth`` is given), ``/tmp/scan.truth.json`` in the scan's frame
and units. ``--random SEED`` draws booth and frame from
:func:`o3dbody.testing.simulate.random_config`; explicit options override the draw.

The mesh must be in the paper's frame (Y up, facing +Z, left +X) in metres;
``--scale`` and ``--drop-to-floor`` fix units and height, ``--group`` picks
one group of an OBJ (MakeHuman's base.obj: ``--group body --scale 0.1
--drop-to-floor``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from o3dbody.frame import UNITS_PER_METRE
from o3dbody.testing import simulate as synthetic


def _read_obj_group(path: Path, group: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) and fan-triangulated faces (M, 3) of one OBJ group."""
    verts, faces, current = [], [], None
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("g "):
                current = line.split(maxsplit=1)[1].strip() if len(line.split()) > 1 else ""
            elif line.startswith("f ") and current == group:
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    if not faces:
        raise ValueError(f"{path}: no faces in OBJ group {group!r}")
    v, t = np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    used = np.unique(t)  # drop the other groups' vertices
    remap = np.full(len(v), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[t]


def _read_mesh(path: Path, group: str | None) -> tuple[np.ndarray, np.ndarray]:
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    if group is not None:
        return _read_obj_group(path, group)
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(str(path))
    if len(mesh.triangles) == 0:
        raise ValueError(f"{path}: no triangles (not a mesh, or unreadable)")
    return np.asarray(mesh.vertices).copy(), np.asarray(mesh.triangles).copy()


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(",") if x.strip())


def _ints(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in text.split(",") if x.strip())


def _resolution(text: str) -> tuple[int, int]:
    w, h = text.lower().split("x")
    return int(w), int(h)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="simulate_scan.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", type=Path, help="body mesh (PLY/OBJ/...), paper frame")
    p.add_argument("out", type=Path, help="output point cloud (.ply)")
    p.add_argument("--truth", type=Path, help="truth JSON to transform "
                   "(default: <mesh stem>.truth.json if present)")
    p.add_argument("--random", type=int, metavar="SEED",
                   help="start from random_config(SEED) (up, yaw, units, offset, booth)")
    g = p.add_argument_group("booth (defaults: ScanConfig)")
    g.add_argument("--seed", type=int)
    g.add_argument("--columns", type=int, dest="n_columns")
    g.add_argument("--heights", type=_floats, help="comma-separated sensor heights (m)")
    g.add_argument("--pitch", type=_floats, dest="pitch_deg",
                   help="one elevation (deg) or one per height, comma-separated")
    g.add_argument("--distance", type=float, help="sensor distance from the axis (m)")
    g.add_argument("--resolution", type=_resolution, help="WxH pixels, e.g. 240x320")
    g.add_argument("--fov", type=float, dest="fov_deg", help="vertical field of view (deg)")
    g.add_argument("--noise", type=float, nargs=2, metavar=("A", "B"),
                   help="range noise sigma = A + B * d^2 (m)")
    g.add_argument("--flying-prob", type=float, dest="flying_prob")
    g.add_argument("--outliers", type=float, dest="outlier_fraction")
    g.add_argument("--registration-error", type=float, dest="registration_error")
    g.add_argument("--no-floor", action="store_const", const=False, dest="floor")
    g.add_argument("--missing", type=_ints, dest="missing_sensors",
                   help="comma-separated sensor indices (column * n_heights + row)")
    f = p.add_argument_group("output frame")
    f.add_argument("--units", choices=sorted(UNITS_PER_METRE))
    f.add_argument("--up", choices=list(synthetic.UP_AXES),
                   help="output up axis; write negative ones as --up=-z")
    f.add_argument("--yaw", type=float, dest="yaw_deg")
    f.add_argument("--translation", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help="origin offset in output units")
    f.add_argument("--normals", action="store_const", const=True, dest="with_normals")
    m = p.add_argument_group("mesh fix-ups")
    m.add_argument("--group", help="use only this OBJ group (e.g. 'body')")
    m.add_argument("--scale", type=float, default=1.0, help="multiply vertices (0.1: dm -> m)")
    m.add_argument("--drop-to-floor", action="store_true", help="translate so min y = 0")
    p.add_argument("--no-sidecar", action="store_true", help="do not write <out>.labels.npz")
    p.add_argument("--quiet", action="store_true")
    return p


_CONFIG_FIELDS = ("seed", "n_columns", "heights", "pitch_deg", "distance", "resolution",
                  "fov_deg", "flying_prob", "outlier_fraction", "registration_error", "floor",
                  "missing_sensors", "units", "up", "yaw_deg", "with_normals")


def config_from_args(args: argparse.Namespace) -> synthetic.ScanConfig:
    base = (synthetic.random_config(args.random) if args.random is not None
            else synthetic.ScanConfig())
    over = {k: getattr(args, k) for k in _CONFIG_FIELDS if getattr(args, k) is not None}
    if "pitch_deg" in over and len(over["pitch_deg"]) == 1:
        over["pitch_deg"] = over["pitch_deg"][0]
    if args.noise is not None:
        over["noise_a"], over["noise_b"] = args.noise
    if args.translation is not None:
        over["translation"] = tuple(args.translation)
    return dataclasses.replace(base, **over)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        cfg = config_from_args(args)
        v, t = _read_mesh(args.mesh, args.group)
        v = v * args.scale
        if args.drop_to_floor:
            v[:, 1] -= v[:, 1].min()
        t0 = time.perf_counter()
        scan = synthetic.simulate_scan(v, t, cfg)
        elapsed = time.perf_counter() - t0
        args.out.parent.mkdir(parents=True, exist_ok=True)
        written = synthetic.write_scan(args.out, scan, sidecar=not args.no_sidecar)
        truth_path = args.truth
        if truth_path is None:
            guess = args.mesh.with_name(args.mesh.stem + ".truth.json")
            truth_path = guess if guess.exists() else None
        if truth_path is not None:
            truth = json.loads(Path(truth_path).read_text())
            out_truth = args.out.with_name(args.out.stem + ".truth.json")
            out_truth.write_text(json.dumps(scan.transform_truth(truth), indent=1))
            written.append(out_truth)
    except (OSError, ValueError) as exc:
        print(f"simulate_scan: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        counts = np.bincount(scan.labels, minlength=4)
        names = ", ".join(f"{synthetic.LABEL_NAMES[i]} {counts[i]}" for i in range(4))
        print(f"{len(scan.points)} points ({names}) in {elapsed:.2f} s; "
              f"units {scan.units}, up {scan.up_axis}, front {np.round(scan.front, 4).tolist()}")
        for path in written:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
