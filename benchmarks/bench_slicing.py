#!/usr/bin/env python
"""Speed and accuracy of o3dbody.geometry.sections on a body-sized cloud.

    python benchmarks/bench_slicing.py                  # ~100 k points, 200 sections
    python benchmarks/bench_slicing.py --points 70000 --sections 400 --noise 0.002
    python benchmarks/bench_slicing.py --json out.json

A MakeHuman body (data/bodies/f_avg.ply, else the first body there, else two
cylinders under a box) is sampled and voxel-averaged into a working cloud of
about ``--points`` points (as the clean stage hands it on), with ``--noise``
metres of Gaussian noise and the sampled faces' normals. Reported (best of
``--repeat`` runs, wall clock):

* PointSlicer construction (spacing estimate, float32 columns);
* ``sections_parallel``: ``--sections`` horizontal planes sole to crown, in
  total and per section, and the slab selection alone;
* single ``section`` calls: horizontal at the waist (torso and forearms),
  oblique through a shoulder (one big loop of ~1200 points) and a region
  (one leg);
* the exact mesh path: ``mesh_sections_parallel`` and ``mesh_section``;
* accuracy of the point path against the exact one over the parallel
  sections: loops (perimeter > 10 cm) matched by centre, perimeter and centre
  errors (median, 90th percentile, max) and how often the loop counts differ
  (hands, ears and shoulders have loops closer than the link distance).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from o3dbody.geometry.sections import (PointSlicer, mesh_section,
                             mesh_sections_parallel)


def _load_body():
    import open3d as o3d

    paths = sorted((ROOT / "data" / "bodies").glob("*.ply"))
    paths = [p for p in paths if p.stem == "f_avg"] or paths
    if paths:
        m = o3d.io.read_triangle_mesh(str(paths[0]))
        return paths[0].stem, np.asarray(m.vertices, float), np.asarray(m.triangles, np.int64)
    parts = []
    for x in (-0.1, 0.1):
        leg = o3d.geometry.TriangleMesh.create_cylinder(0.07, 0.8, 64, 8)
        leg.rotate(o3d.geometry.get_rotation_matrix_from_xyz((-np.pi / 2, 0, 0)), center=(0, 0, 0))
        parts.append(leg.translate((x, 0.4, 0.0)))
    torso = o3d.geometry.TriangleMesh.create_box(0.36, 0.6, 0.22)
    parts.append(torso.translate((-0.18, 0.8, -0.11)))
    m = parts[0] + parts[1] + parts[2]
    return "primitive", np.asarray(m.vertices, float), np.asarray(m.triangles, np.int64)


def _working_cloud(v, t, voxel, noise, seed=0):
    rng = np.random.default_rng(seed)
    a, b, c = (v[t[:, i]] for i in range(3))
    fn = np.cross(b - a, c - a)
    area = np.linalg.norm(fn, axis=1)
    n = int(0.5 * area.sum() / (voxel / 3) ** 2)
    face = rng.choice(len(t), n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    p = (1 - s)[:, None] * a[face] + (s * (1 - r2))[:, None] * b[face] + (s * r2)[:, None] * c[face]
    p += rng.normal(0.0, noise, p.shape)
    key = np.floor((p - p.min(0)) / voxel).astype(np.int64)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    cnt = np.bincount(inv)[:, None]
    pts = np.stack([np.bincount(inv, p[:, k]) for k in range(3)], 1) / cnt
    nrm = np.stack([np.bincount(inv, fn[face, k] / area[face]) for k in range(3)], 1)
    return pts, nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)


def _best(fn, repeat):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _accuracy(exact, approx, min_perimeter=0.1):
    dp, dc, mismatched = [], [], 0
    for ex, ap in zip(exact, approx):
        e = [lp for lp in ex.loops if lp.perimeter > min_perimeter]
        a = [lp for lp in ap.loops if lp.perimeter > min_perimeter]
        if len(e) != len(a):
            mismatched += 1
            continue
        free = list(range(len(a)))
        for lp in e:
            k = min(free, key=lambda i: np.linalg.norm(a[i].centre - lp.centre))
            free.remove(k)
            dp.append(abs(a[k].perimeter / lp.perimeter - 1))
            dc.append(np.linalg.norm(a[k].centre - lp.centre))
    dp, dc = np.array(dp), np.array(dc)
    q = lambda x: {"median": float(np.median(x)), "p90": float(np.percentile(x, 90)),  # noqa: E731
                   "max": float(x.max())}
    return {"loops": int(len(dp)), "sections_with_other_loop_count": mismatched,
            "sections": len(exact), "perimeter_rel_error": q(dp), "centre_error_m": q(dc)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=100_000, help="working cloud size (about)")
    ap.add_argument("--sections", type=int, default=200)
    ap.add_argument("--noise", type=float, default=0.002, help="Gaussian noise, metres")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)

    name, v, t = _load_body()
    stature = float(v[:, 1].max())
    # pick the voxel giving about --points points (points ~ 1 / voxel^2)
    voxel = 0.005
    pts, nrm = _working_cloud(v, t, voxel, args.noise)
    voxel *= np.sqrt(len(pts) / args.points)
    pts, nrm = _working_cloud(v, t, voxel, args.noise)

    res = {"body": name, "points": len(pts), "voxel_m": voxel, "noise_m": args.noise}
    t_init, slicer = _best(lambda: PointSlicer(pts, nrm), args.repeat)
    res["spacing_m"] = slicer.spacing
    res["init_ms"] = 1e3 * t_init

    offsets = np.linspace(0.01, 0.99, args.sections) * stature
    normal = np.array([0.0, 1.0, 0.0])
    t_par, secs = _best(lambda: slicer.sections_parallel(normal, offsets), args.repeat)
    stack = slicer.stack(normal)
    t_slab, _ = _best(lambda: [stack.slab(c) for c in offsets], args.repeat)
    res["parallel_total_ms"] = 1e3 * t_par
    res["parallel_per_section_ms"] = 1e3 * t_par / args.sections
    res["parallel_slab_only_per_section_ms"] = 1e3 * t_slab / args.sections
    res["mean_slab_points"] = float(np.mean([len(s.indices) for s in secs]))
    res["mean_loops"] = float(np.mean([len(s.loops) for s in secs]))

    n_single = 50
    singles = {
        "torso (horizontal)": ([0, 0.62 * stature, 0], [0, 1, 0], None),
        "shoulder+arm (oblique)": ([0.3, 0.7 * stature, 0], [0.7, 0.7, 0.1], None),
        "leg (region)": ([0, 0.3 * stature, 0], [0, 1, 0], pts[:, 0] > 0),
    }
    res["single_ms"] = {}
    for key, (o, n, region) in singles.items():
        t1, _ = _best(lambda: [slicer.section(o, n, region=region) for _ in range(n_single)],
                      args.repeat)
        res["single_ms"][key] = 1e3 * t1 / n_single

    t_mpar, exact = _best(lambda: mesh_sections_parallel(v, t, normal, offsets), args.repeat)
    t_m1, _ = _best(lambda: [mesh_section(v, t, [0, 0.62 * stature, 0], normal)
                             for _ in range(10)], args.repeat)
    res["mesh_triangles"] = len(t)
    res["mesh_parallel_per_section_ms"] = 1e3 * t_mpar / args.sections
    res["mesh_single_ms"] = 1e3 * t_m1 / 10
    res["accuracy"] = _accuracy(exact, secs)

    acc = res["accuracy"]
    print(f"body {name}: {len(pts)} points (voxel {voxel * 1e3:.2f} mm, "
          f"noise {args.noise * 1e3:.1f} mm, spacing {slicer.spacing * 1e3:.2f} mm), "
          f"mesh {len(t)} triangles")
    print(f"  PointSlicer()                {res['init_ms']:8.2f} ms")
    print(f"  sections_parallel x{args.sections}      {res['parallel_total_ms']:8.1f} ms total, "
          f"{res['parallel_per_section_ms']:.3f} ms/section "
          f"(slab only {res['parallel_slab_only_per_section_ms']:.4f} ms; "
          f"{res['mean_slab_points']:.0f} points, {res['mean_loops']:.1f} loops per section)")
    for key, ms in res["single_ms"].items():
        print(f"  section() {key:22s} {ms:6.3f} ms")
    print(f"  mesh_sections_parallel       {res['mesh_parallel_per_section_ms']:8.3f} ms/section")
    print(f"  mesh_section                 {res['mesh_single_ms']:8.3f} ms")
    pe, ce = acc["perimeter_rel_error"], acc["centre_error_m"]
    print(f"  points vs exact, {acc['loops']} loops > 10 cm: perimeter error median "
          f"{pe['median'] * 100:.2f} % p90 {pe['p90'] * 100:.2f} % max {pe['max'] * 100:.1f} %; "
          f"centre median {ce['median'] * 1e3:.2f} mm p90 {ce['p90'] * 1e3:.2f} mm; "
          f"{acc['sections_with_other_loop_count']}/{acc['sections']} sections with another "
          f"loop count")
    if args.json:
        args.json.write_text(json.dumps(res, indent=2))
    return res


if __name__ == "__main__":
    main()
