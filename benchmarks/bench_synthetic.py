#!/usr/bin/env python
"""Speed and output statistics of the raw-scan simulator.

    python benchmarks/bench_synthetic.py [MESH.ply] [--repeat 3]

Uses the first data/bodies/*.ply when no mesh is given (or
$O3DBODY_TEST_BODY). Prints per-config wall time, point counts per label
and how far flying pixels and outliers sit from the true surface.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import open3d as o3d

ROOT = Path(__file__).resolve().parents[1]

from o3dbody.testing.simulate import LABEL_NAMES, ScanConfig, random_config, simulate_scan


def _mesh(path: str | None):
    if path is None:
        plys = sorted((ROOT / "data" / "bodies").glob("*.ply"))
        path = str(plys[0]) if plys else os.environ.get("O3DBODY_TEST_BODY")
    if path is None:
        raise SystemExit("no mesh: pass one, or add data/bodies/*.ply, or set O3DBODY_TEST_BODY")
    m = o3d.io.read_triangle_mesh(path)
    v = np.asarray(m.vertices).copy()
    v[:, 1] -= v[:, 1].min()
    return path, v, np.asarray(m.triangles).copy()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh", nargs="?")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    path, v, t = _mesh(args.mesh)
    print(f"mesh {path}: {len(v)} vertices, {len(t)} triangles, "
          f"height {v[:, 1].max():.3f} m")
    configs = {
        "default": ScanConfig(),
        "default, no surface distance": ScanConfig(with_surface_distance=False),
        "8 columns x 3, 320x480": ScanConfig(n_columns=8, resolution=(320, 480)),
        "test size 64x96": ScanConfig(resolution=(64, 96)),
        "random_config(0)": random_config(0),
    }
    simulate_scan(v, t, ScanConfig(resolution=(16, 16)))  # warm up Open3D
    for name, cfg in configs.items():
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            scan = simulate_scan(v, t, cfg)
            times.append(time.perf_counter() - t0)
        counts = np.bincount(scan.labels, minlength=4)
        share = ", ".join(f"{LABEL_NAMES[i]} {counts[i]} ({100 * counts[i] / counts.sum():.1f}%)"
                          for i in range(4))
        print(f"\n{name}: {len(scan.points)} points in {min(times):.2f} s "
              f"(best of {args.repeat}; {cfg.n_sensors - len(cfg.missing_sensors)} sensors)")
        print(f"  {share}")
        if scan.surface_distance is not None:
            d = scan.surface_distance / scan.scale * 1000.0  # mm
            for lab in (0, 2, 3):
                m = scan.labels == lab
                if m.any():
                    q = np.percentile(d[m], [50, 90, 99])
                    print(f"  {LABEL_NAMES[lab]:8s} distance to body surface mm: "
                          f"median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}")
            fly = d[scan.labels == 2]
            if len(fly):
                print(f"  flying within 1 cm of the body: {np.mean(fly < 10):.1%}, "
                      f"within 5 cm: {np.mean(fly < 50):.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
