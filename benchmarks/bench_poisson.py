"""The sweep surface against Open3D's screened Poisson reconstruction on the
same simulated raw scans.

For each scan (bundled bodies through ``o3dbody.testing.simulate.random_config``,
the scans of ``bench_sweep.py``), both surfaces are made from the same
cleaned, oriented points (``o3dbody.process``): Poisson (octree depth 9 by
default) on the cleaned points and their outward normals, then the usual
trim of the vertices with the lowest 2 % density; the sweep at the default
resolution. Reported per surface, against the true surface (the MakeHuman
mesh the scan was simulated from): vertex distance mean / p95 (mm),
coverage (% of the true surface within 5 mm, of its visible part; see
``bench_sweep.py``), watertight, connected components, vertex and triangle
counts, and the seconds it took (Poisson: reconstruction + trim; sweep:
wire frame + sweep; the whole pipeline for context).

Usage::

    python benchmarks/bench_poisson.py [--scans 3] [--depth 9] [--markdown]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from benchmarks.bench_sweep import evaluate, print_table, visible_samples


def poisson(points, normals, depth: int, o3d):
    """Screened Poisson + density trim; returns (V, T, seconds)."""
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pc.normals = o3d.utility.Vector3dVector(normals)
    t = time.perf_counter()
    mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pc, depth=depth)
    dens = np.asarray(dens)
    mesh.remove_vertices_by_mask(dens < np.quantile(dens, 0.02))
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles), time.perf_counter() - t


def _boundary_edges(T: np.ndarray) -> int:
    e = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    _, cnt = np.unique(e, axis=0, return_counts=True)
    return int((cnt == 1).sum())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scans", type=int, default=3)
    ap.add_argument("--depth", type=int, default=9)
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args(argv)

    import open3d as o3d

    import o3dbody
    from tools.makehuman import load_body
    from o3dbody.testing.simulate import random_config, simulate_scan

    names = ["m_avg", "f_heavy", "c_girl_8y", "m_slim_tall", "f_avg"]
    rows = []
    for k in range(a.scans):
        nm = names[k % len(names)]
        V, T, _ = load_body(nm)
        sc = simulate_scan(V, T, random_config(100 + k))
        inv = np.linalg.inv(sc.to_scan)
        t = time.perf_counter()
        r = o3dbody.process(sc.points)
        t_pipe = time.perf_counter() - t
        pts, vis = visible_samples(V, T, 100_000, o3d)

        def to_truth(X, r=r, inv=inv):
            Y = r.frame.to_input(X)
            return Y @ inv[:3, :3].T + inv[:3, 3]

        # Poisson in the internal frame (metres), on the same cleaned points
        PV, PT, t_p = poisson(r.points, r.normals, a.depth, o3d)

        class _S:                                           # evaluate() wants .vertices/.triangles
            vertices, triangles = PV, PT

        # not closed after the trim: skip the slow self-intersection test,
        # count its boundary edges instead
        qp = evaluate(_S, to_truth, V, T, pts, vis, o3d, closed_checks=False)
        qp["watertight"] = _boundary_edges(PT) == 0 and qp["edge_manifold"]
        qs = evaluate(r.sweep, to_truth, V, T, pts, vis, o3d)
        t_s = r.timings["wireframe"] + r.timings["sweep"]
        for kind, q, S, ts in (("poisson", qp, _S, t_p), ("sweep", qs, r.sweep, t_s)):
            m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(S.vertices),
                                          o3d.utility.Vector3iVector(S.triangles))
            _, cnt, _ = m.cluster_connected_triangles()
            rows.append([f"{nm}@scan{100 + k}", kind, f"{q['mean_mm']:.2f}", f"{q['p95_mm']:.2f}",
                         f"{q['cover_vis']:.1f}", f"{q['cover_all']:.1f}",
                         "yes" if q["watertight"] else "no", str(len(cnt)),
                         str(len(S.vertices)), str(len(S.triangles)), f"{ts:.2f}",
                         f"{t_pipe:.2f}"])
            print("# " + " ".join(rows[-1]), file=sys.stderr)
    head = ["scan", "surface", "mean mm", "p95 mm", "cover vis %", "cover all %", "watertight",
            "components", "V", "F", "surface s", "pipeline s"]
    print_table(head, rows, a.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
