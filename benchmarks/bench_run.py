#!/usr/bin/env python
"""Whole-process speed of ``o3dbody run``: a bundled mesh and a raw scan.

    python benchmarks/bench_run.py [-n 5] [--mesh data/bodies/m_avg.ply]
        [--scan-points 250000] [--no-scan]

Each case runs ``python -m o3dbody run INPUT --out DIR --quiet`` in a fresh
process N times and reports, best of N (and the median) of:

- wall: the whole process, interpreter start to exit, as the parent sees it;
- pipeline: the sum of body.json's stage timings (read, clean, orient,
  features, skeleton, wireframe, sweep), i.e. without imports and without
  writing the outputs;
- the stages themselves (from the run with the best wall time).

Import cost is measured separately, in fresh processes (best of N):
``import open3d`` alone, and ``o3dbody.cli`` + ``o3dbody.pipeline`` (with
their scipy imports) on top of it. wall - imports - pipeline is the rest:
interpreter start-up, argument parsing and writing the five output files.

The scan is simulated from the mesh (``o3dbody.testing.simulate``, booth 1 of
``random_config``: floor, noise, flying pixels, outliers, a random frame and
units) with the sensor resolution scaled to about ``--scan-points`` points,
and written as a binary PLY, as ``tools/simulate_scan.py`` would.

Timings on a shared machine are noisy: use best-of-N, N >= 5.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

STAGES = ("read", "clean", "orient", "features", "skeleton", "wireframe", "sweep")

_IMPORT_CHILD = """
import json, time
t0 = time.perf_counter()
import open3d
t1 = time.perf_counter()
import o3dbody.cli, o3dbody.cli.run, o3dbody.pipeline
t2 = time.perf_counter()
print(json.dumps({"open3d": t1 - t0, "o3dbody": t2 - t1}))
"""


def import_cost(n: int) -> dict:
    """Best-of-n seconds of ``import open3d`` and of o3dbody on top of it."""
    runs = [json.loads(subprocess.run([sys.executable, "-c", _IMPORT_CHILD], check=True,
                                      capture_output=True, text=True, cwd=ROOT).stdout)
            for _ in range(n)]
    return {k: min(r[k] for r in runs) for k in runs[0]}


def run_case(path: Path, n: int) -> dict:
    """n fresh ``o3dbody run`` processes on one input."""
    walls, docs = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(n):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "o3dbody", "run", str(path), "--out", out,
                            "--quiet"], check=True, cwd=ROOT)
            walls.append(time.perf_counter() - t)
            docs.append(json.loads((Path(out) / "body.json").read_text()))
    pipe = [sum(d["timings"].get(s, 0.0) for s in STAGES) for d in docs]
    best = int(np.argmin(walls))
    return {"wall": min(walls), "wall_median": float(np.median(walls)),
            "pipeline": min(pipe), "pipeline_median": float(np.median(pipe)),
            "stages": docs[best]["timings"], "working": docs[best]["cleaning"]["working_points"]}


def make_scan(mesh: Path, target: int, out: Path) -> int:
    """Simulate a raw scan of `mesh` with about `target` points into `out`."""
    import open3d as o3d

    from benchmarks.bench_intake import load_mesh, scan_of_size

    scan, _ = scan_of_size(*load_mesh(mesh), target)
    o3d.io.write_point_cloud(str(out), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(scan.points)))
    return len(scan.points)


def _report(name: str, r: dict, imports: dict) -> None:
    imp = imports["open3d"] + imports["o3dbody"]
    stages = ", ".join(f"{s} {r['stages'].get(s, 0.0):.3f}" for s in STAGES)
    print(f"{name}: wall best {r['wall']:.2f} s / median {r['wall_median']:.2f} s; "
          f"pipeline best {r['pipeline']:.3f} s / median {r['pipeline_median']:.3f} s; "
          f"rest (start-up, parsing, writing) ~{r['wall'] - imp - r['pipeline']:.2f} s; "
          f"{r['working']} working points", flush=True)
    print(f"    stages of the best run (s): {stages}", flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-n", type=int, default=5, help="runs per case (best of N; default 5)")
    p.add_argument("--mesh", type=Path, default=ROOT / "data" / "bodies" / "m_avg.ply")
    p.add_argument("--scan-points", type=int, default=250_000)
    p.add_argument("--no-scan", action="store_true", help="only the mesh")
    args = p.parse_args(argv)
    if not args.mesh.is_file():
        p.error(f"no mesh at {args.mesh}")
    n_tri = None
    try:
        with open(args.mesh, "rb") as fh:  # PLY header: the face count
            for line in fh:
                if line.startswith(b"element face"):
                    n_tri = int(line.split()[2])
                if line.strip() == b"end_header":
                    break
    except (OSError, ValueError):
        pass
    print(f"machine: {os.cpu_count()} cores; best of {args.n} fresh processes each")
    imports = import_cost(args.n)
    print(f"imports: open3d {imports['open3d']:.2f} s, o3dbody (+ scipy) on top "
          f"{imports['o3dbody']:.2f} s", flush=True)
    _report(f"mesh {args.mesh.name} ({n_tri} triangles)", run_case(args.mesh, args.n), imports)
    if not args.no_scan:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "scan.ply"
            n = make_scan(args.mesh, args.scan_points, path)
            _report(f"scan ({n} points, binary PLY)", run_case(path, args.n), imports)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
