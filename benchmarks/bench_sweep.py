"""Quality and speed of the wire frame + sweep surface per resolution.

For every bundled body (meshes) and a few simulated raw scans, runs the
pipeline once, then builds the wire frame and the sweep surface at each
resolution (section density ``resolution / 16`` unless ``--density``) and
reports, against the true surface (the MakeHuman mesh):

- vertex distance to the true surface: mean and p95 (mm);
- coverage: % of the true surface within 5 mm of the sweep, of all of it and
  of its *visible* part (the meshes include closed eye sockets and the mouth
  cavity, ~2.5 % of their area, that no outside surface can reach; a sample
  is visible if a ray from it along or near its normal escapes the mesh);
- % watertight / edge-manifold / vertex-manifold / self-intersection-free /
  one component, outward (positive volume);
- % of triangles whose smallest angle is >= 20 degrees;
- wire frame and sweep time (s).

Usage::

    python benchmarks/bench_sweep.py                       # all bodies, 3 scans
    python benchmarks/bench_sweep.py --bodies f_avg m_avg --scans 1 -r 16 32
    python benchmarks/bench_sweep.py --markdown
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def _truth_map(r, inv):
    def f(X):
        Y = r.frame.to_input(X)
        if inv is not None:
            Y = Y @ inv[:3, :3].T + inv[:3, 3]
        return Y
    return f


def evaluate(S, to_truth, tV, tT, samples, vis, o3d, closed_checks: bool = True) -> dict:
    """Quality of one surface (``S.vertices`` internal frame, ``S.triangles``)
    against the true mesh; ``closed_checks=False`` skips the (slow on big
    meshes) self-intersection and watertightness tests."""
    from o3dbody.sweep import min_angles

    V = to_truth(S.vertices)
    T = S.triangles
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(T))
    out = {"edge_manifold": m.is_edge_manifold(allow_boundary_edges=False),
           "vertex_manifold": m.is_vertex_manifold(),
           "self_intersecting": m.is_self_intersecting() if closed_checks else None}
    out["watertight"] = m.is_watertight() if closed_checks else None
    _, cnt, _ = m.cluster_connected_triangles()
    out["one_component"] = len(cnt) == 1
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    out["outward"] = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) > 0
    sc = o3d.t.geometry.RaycastingScene()
    sc.add_triangles(o3d.core.Tensor(tV.astype(np.float32)), o3d.core.Tensor(tT.astype(np.uint32)))
    d = sc.compute_distance(o3d.core.Tensor(V.astype(np.float32))).numpy()
    out["mean_mm"] = 1000 * float(d.mean())
    out["p95_mm"] = 1000 * float(np.percentile(d, 95))
    s2 = o3d.t.geometry.RaycastingScene()
    s2.add_triangles(o3d.core.Tensor(V.astype(np.float32)), o3d.core.Tensor(T.astype(np.uint32)))
    dc = s2.compute_distance(o3d.core.Tensor(samples.astype(np.float32))).numpy()
    out["cover_all"] = 100 * float((dc < 0.005).mean())
    out["cover_vis"] = 100 * float((dc[vis] < 0.005).mean())
    out["minangle20"] = 100 * float((min_angles(V[T]) >= 20).mean())
    return out


def visible_samples(tV, tT, n, o3d, seed=0):
    from o3dbody.geometry.sampling import sample_surface
    pts, nrm = sample_surface(tV, tT, n, seed=seed)
    sc = o3d.t.geometry.RaycastingScene()
    sc.add_triangles(o3d.core.Tensor(tV.astype(np.float32)), o3d.core.Tensor(tT.astype(np.uint32)))
    rng = np.random.default_rng(seed)
    vis = np.zeros(len(pts), bool)
    for k in range(5):
        dd = nrm if k == 0 else nrm + 0.6 * rng.normal(size=nrm.shape)
        dd = dd / np.linalg.norm(dd, axis=1)[:, None]
        dd[(dd * nrm).sum(1) < 0] *= -1
        rays = np.hstack([pts + 1e-4 * nrm, dd]).astype(np.float32)
        vis |= np.isinf(sc.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy())
    return pts, vis


def print_table(head: list, rows: list, markdown: bool) -> None:
    """Rows of strings as a Markdown table or right-aligned columns."""
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r_ in rows:
            print("| " + " | ".join(r_) + " |")
        return
    w = [max(len(h), *(len(r_[i]) for r_ in rows)) for i, h in enumerate(head)]
    print("  ".join(h.rjust(x) for h, x in zip(head, w)))
    for r_ in rows:
        print("  ".join(c.rjust(x) for c, x in zip(r_, w)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bodies", nargs="*", default=None, help="bundled body names (default all)")
    ap.add_argument("--scans", type=int, default=3, help="raw scans simulated (default 3)")
    ap.add_argument("-r", "--resolutions", nargs="*", type=int, default=[8, 16, 28, 32, 64])
    ap.add_argument("--density", type=float, default=None,
                    help="fixed section density (default resolution / 16)")
    ap.add_argument("--samples", type=int, default=100_000, help="true-surface samples")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args(argv)

    import open3d as o3d

    import o3dbody
    from tools.makehuman import list_bodies, load_body
    from o3dbody.sweep import build_sweep
    from o3dbody.testing.simulate import random_config, simulate_scan
    from o3dbody.wireframe import build_wireframe, default_density

    names = a.bodies if a.bodies is not None else list_bodies()
    cases = []
    for nm in names:
        V, T, _ = load_body(nm)
        t = time.perf_counter()
        r = o3dbody.process((V, T))
        cases.append((nm, r, None, V, T, time.perf_counter() - t))
    scan_bodies = ["m_avg", "f_heavy", "c_girl_8y", "m_slim_tall", "f_avg"]
    for k in range(a.scans):
        nm = scan_bodies[k % len(scan_bodies)]
        V, T, _ = load_body(nm)
        sc = simulate_scan(V, T, random_config(100 + k))
        t = time.perf_counter()
        r = o3dbody.process(sc.points)
        cases.append((f"{nm}@scan{100 + k}", r, np.linalg.inv(sc.to_scan), V, T,
                      time.perf_counter() - t))
    prepared = []
    for nm, r, inv, V, T, tp in cases:
        pts, vis = visible_samples(V, T, a.samples, o3d)
        prepared.append((nm, r, inv, V, T, pts, vis, tp))
        print(f"# {nm}: pipeline {tp:.2f} s, {len(r.points)} points, "
              f"visible {100 * vis.mean():.1f} % of the true surface", file=sys.stderr)

    rows = []
    for res in a.resolutions:
        dens = a.density if a.density is not None else default_density(res)
        recs = []
        for nm, r, inv, V, T, pts, vis, _ in prepared:
            spacing = r.clean.link * r.frame.scale
            t0 = time.perf_counter()
            try:
                wf = build_wireframe(r.points, r.normals, r.landmarks, r.parts, r.joints, spacing,
                                     density=dens)
                t1 = time.perf_counter()
                S = build_sweep(wf, res)
                t2 = time.perf_counter()
            except Exception as e:  # a failure is a row, not a crash
                print(f"# {nm} r={res}: {type(e).__name__}: {e}", file=sys.stderr)
                continue
            q = evaluate(S, _truth_map(r, inv), V, T, pts, vis, o3d)
            q.update(t_wf=t1 - t0, t_sweep=t2 - t1, V=len(S.vertices), F=len(S.triangles),
                     sections=S.n_sections, name=nm)
            recs.append(q)
            print(f"# r={res} {nm}: " + ", ".join(
                f"{k}={v:.2f}" if isinstance(v, float) else f"{k}={v}" for k, v in q.items()
                if k != "name"), file=sys.stderr)
        if not recs:
            continue
        ok = [all(q[k] for k in ("watertight", "edge_manifold", "vertex_manifold",
                                 "one_component", "outward")) and not q["self_intersecting"]
              for q in recs]
        rows.append([
            str(res), f"{dens:g}", str(recs[0]["sections"]), str(recs[0]["V"]), str(recs[0]["F"]),
            f"{np.mean([q['mean_mm'] for q in recs]):.2f}",
            f"{max(q['mean_mm'] for q in recs):.2f}",
            f"{np.mean([q['p95_mm'] for q in recs]):.2f}",
            f"{max(q['p95_mm'] for q in recs):.2f}",
            f"{np.mean([q['cover_all'] for q in recs]):.1f}",
            f"{np.mean([q['cover_vis'] for q in recs]):.1f}",
            f"{min(q['cover_vis'] for q in recs):.1f}",
            f"{100 * np.mean(ok):.0f}",
            f"{np.mean([q['minangle20'] for q in recs]):.1f}",
            f"{min(q['minangle20'] for q in recs):.1f}",
            f"{np.mean([q['t_wf'] + q['t_sweep'] for q in recs]):.3f}",
            f"{len(recs)}/{len(prepared)}"])
    head = ["res", "density", "sections", "V", "F", "mean mm", "max mean", "p95 mm", "max p95",
            "cover all %", "cover vis %", "min cover vis", "closed ok %", "angle>=20 %",
            "min angle>=20", "time s", "bodies"]
    print_table(head, rows, a.markdown)
    print("targets (default resolution): mean <= 2 mm, p95 <= 6 mm, cover >= 97 %, "
          "closed 100 %, angle>=20 >= 99 %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
