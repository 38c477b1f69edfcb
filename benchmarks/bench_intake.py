#!/usr/bin/env python
"""Speed, memory and accuracy of the intake stage (read -> clean -> orient).

    python benchmarks/bench_intake.py               # timing + memory (250 k, 1 M)
    python benchmarks/bench_intake.py --sweep       # acceptance sweep, all bodies
    python benchmarks/bench_intake.py --sweep --bodies 2 --frames 6 --resolution 120 160

Timing: a simulated raw booth scan of about 250 k and 1 M points (an adult
body) is written to a binary PLY; a fresh child process reads, cleans and
orients it and reports wall time per stage and its peak resident memory
(``VmHWM``),
together with its resident memory right after importing o3dbody and Open3D
(the floor no intake can go below).

Sweep: every bundled body (data/bodies/*.ply) in N random frames (frame i
takes up axis i mod 6 and units (i div 6) mod 3, so 18 frames cover every
up axis in every unit; yaw, translation, booth and noise from
``random_config``). For each: a raw scan (booth noise, floor, outliers,
flying pixels) and the mesh itself in the same frame and units. Prints the
acceptance figures with min / median / max and the failures.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

UP_NAMES = ("x", "-x", "y", "-y", "z", "-z")
UNIT_NAMES = ("m", "cm", "mm")


def _rss_mb() -> float:
    """Peak resident memory of this process image (VmHWM; unlike ru_maxrss
    it does not inherit the parent's peak across fork + exec)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _current_rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


# --------------------------------------------------------------------------
# intake as the pipeline runs it

def intake(source, *, up=None, front=None, units=None, seed=0):
    """:func:`o3dbody.pipeline.intake`, as a dict with a total time.

    Returns
    -------
    dict with geom, clean, frame, internal, stature (m), timings (s)
    """
    from o3dbody.pipeline import intake as run

    t0 = time.perf_counter()
    it = run(source, up=up, front=front, units=units, seed=seed)
    timings = {**it.timings, "total": time.perf_counter() - t0}
    return {"geom": it.geom, "clean": it.clean, "frame": it.frame, "internal": it.points,
            "stature": it.stature, "tri": it.triangles, "timings": timings}


# --------------------------------------------------------------------------
# timing and memory

def _child(path: str) -> None:
    import open3d  # noqa: F401

    import o3dbody.intake.clean  # noqa: F401
    import o3dbody.intake.orient  # noqa: F401

    base = _current_rss_mb()
    r = intake(path)
    out = {"baseline_mb": base, "peak_mb": _rss_mb(), "n": r["geom"].n_points,
           "working": len(r["clean"].points), **r["timings"]}
    print(json.dumps(out))


def _body_paths():
    paths = sorted((ROOT / "data" / "bodies").glob("*.ply"))
    if not paths and "O3DBODY_TEST_BODY" in os.environ:
        paths = [Path(os.environ["O3DBODY_TEST_BODY"])]
    if not paths:
        raise SystemExit("no bodies: run python -m tools.make_bodies or set O3DBODY_TEST_BODY")
    return paths


def load_mesh(path):
    import open3d as o3d

    m = o3d.io.read_triangle_mesh(str(path))
    return np.asarray(m.vertices).copy(), np.asarray(m.triangles).copy()


def _timing_body():
    paths = _body_paths()
    for p in paths:
        if p.stem == "m_avg":
            return p
    return paths[0]


def scan_of_size(v, t, target: int):
    """Booth 1 of ``random_config`` with the sensor resolution scaled until
    the scan holds about `target` points. Returns the scan and (H, W)."""
    from o3dbody.testing.simulate import random_config, simulate_scan

    res = (240, 320)
    for _ in range(3):
        n = len(simulate_scan(v, t, random_config(1, resolution=res,
                                                  with_surface_distance=False)).points)
        f = np.sqrt(target / n)
        if abs(f - 1) < 0.03:
            break
        res = (int(round(res[0] * f)), int(round(res[1] * f)))
    return simulate_scan(v, t, random_config(1, resolution=res, with_surface_distance=False)), res


def timing(repeat: int) -> None:
    import open3d as o3d

    body = _timing_body()
    v, t = load_mesh(body)
    print(f"machine: {os.cpu_count()} cores; body {body.name}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, target in (("250k", 250_000), ("1M", 1_000_000)):
            scan, res = scan_of_size(v, t, target)
            path = Path(tmp) / f"scan_{name}.ply"
            pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scan.points))
            o3d.io.write_point_cloud(str(path), pcd)
            del scan, pcd
            runs = []
            for _ in range(repeat):
                proc = subprocess.run([sys.executable, __file__, "--child", str(path)],
                                      capture_output=True, text=True, check=True)
                runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            best = min(runs, key=lambda r: r["total"])
            med = float(np.median([r["total"] for r in runs]))
            print(f"{name:>5}: {best['n']} points (sensors {res[0]}x{res[1]}) -> "
                  f"{best['working']} working; intake best {best['total']:.2f} s / median "
                  f"{med:.2f} s (read {best['read']:.2f}, clean {best['clean']:.2f}, "
                  f"orient {best['orient']:.2f}); peak RSS {max(r['peak_mb'] for r in runs):.0f} MB "
                  f"(after imports {best['baseline_mb']:.0f} MB)", flush=True)


# --------------------------------------------------------------------------
# acceptance sweep

def _angle(a, b) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def frame_config(i: int, **overrides):
    """Frame i of the sweep: up axis i mod 6, units (i div 6) mod 3."""
    from o3dbody.testing.simulate import random_config

    return random_config(i, up=UP_NAMES[i % 6], units=UNIT_NAMES[(i // 6) % 3], **overrides)


class TrueNormals:
    """Nearest-sample face normals of a mesh (paper frame)."""

    def __init__(self, v, t, n=400_000):
        from scipy.spatial import cKDTree

        from o3dbody.geometry.sampling import sample_surface

        p, self.normals = sample_surface(v, t, n, seed=12345)
        self.tree = cKDTree(p)

    def rate(self, points_paper, normals_paper) -> float:
        _, i = self.tree.query(points_paper, workers=-1)
        return float(np.mean(np.einsum("ij,ij->i", normals_paper, self.normals[i]) > 0))


def evaluate_scan(v, t, truth, cfg, normals: TrueNormals | None = None) -> dict:
    """Intake on one simulated raw scan, scored against the simulator."""
    from o3dbody.io.read import geometry_from_arrays
    from o3dbody.testing.simulate import LABEL_BODY, LABEL_FLOOR, LABEL_FLYING, LABEL_OUTLIER, simulate_scan

    scan = simulate_scan(v, t, cfg)
    rec = {"kind": "scan", "up_axis": cfg.up, "units_true": cfg.units, "n": len(scan.points)}
    try:
        r = intake(geometry_from_arrays(scan.points))
    except Exception as exc:  # noqa: BLE001 - reported as a failure
        rec["error"] = f"{type(exc).__name__}: {exc}"
        return rec
    fr, clean = r["frame"], r["clean"]
    kept = np.zeros(len(scan.points), bool)
    kept[clean.kept] = True
    lab = scan.labels
    near = (lab == LABEL_BODY) & (scan.surface_distance < 0.005 * scan.scale)
    rec.update(
        up_err=_angle(fr.up, scan.up), front_err=_angle(fr.front, scan.front),
        left_ok=bool(fr.left @ scan.left > 0.5), units=fr.units,
        units_ok=fr.units == cfg.units,
        keep_body=float(kept[near].mean()),
        rm_floor=float((~kept[lab == LABEL_FLOOR]).mean()) if (lab == LABEL_FLOOR).any() else 1.0,
        rm_outliers=float((~kept[lab == LABEL_OUTLIER]).mean()) if (lab == LABEL_OUTLIER).any() else 1.0,
        rm_flying=float((~kept[lab == LABEL_FLYING]).mean()) if (lab == LABEL_FLYING).any() else 1.0,
        stature_err_mm=(r["stature"] - truth["stature"]) * 1000.0,
        conf=dict(fr.confidence), **{f"t_{k}": v_ for k, v_ in r["timings"].items()})
    if normals is not None:
        rot = scan.to_scan[:3, :3] / scan.scale
        p = scan.inverse_transform_points(clean.points)
        rec["normals_ok"] = normals.rate(p, clean.normals @ rot)
    return rec


def evaluate_mesh(v, t, truth, cfg) -> dict:
    """Intake on the body mesh itself, moved to the configuration's frame/units."""
    from o3dbody.io.read import geometry_from_arrays
    from o3dbody.testing.simulate import scan_transform

    m = scan_transform(cfg)
    rec = {"kind": "mesh", "up_axis": cfg.up, "units_true": cfg.units}
    try:
        r = intake(geometry_from_arrays(v @ m[:3, :3].T + m[:3, 3], t))
    except Exception as exc:  # noqa: BLE001
        rec["error"] = f"{type(exc).__name__}: {exc}"
        return rec
    fr = r["frame"]
    s = m[:3, :3] / np.linalg.norm(m[:3, 0])
    up, front, left = s[:, 1], s[:, 2], s[:, 0]
    stature_exact = float(np.ptp(v[np.unique(t), 1]))
    rec.update(up_err=_angle(fr.up, up), front_err=_angle(fr.front, front),
               left_ok=bool(fr.left @ left > 0.5), units=fr.units,
               units_ok=fr.units == cfg.units,
               stature_err_mm=(r["stature"] - stature_exact) * 1000.0,
               conf=dict(fr.confidence), **{f"t_{k}": v_ for k, v_ in r["timings"].items()})
    return rec


def _stats(xs) -> str:
    xs = np.asarray([x for x in xs if x is not None], float)
    if len(xs) == 0:
        return "n/a"
    return f"min {xs.min():8.3f}  median {np.median(xs):8.3f}  max {xs.max():8.3f}  (n={len(xs)})"


def summarize(records) -> bool:
    """Print the acceptance figures; return whether every criterion holds."""
    ok = True
    errors = [r for r in records if "error" in r]
    good = [r for r in records if "error" not in r]
    for kind in ("scan", "mesh"):
        rs = [r for r in good if r["kind"] == kind]
        if not rs:
            continue
        print(f"\n== {kind}s: {len(rs)} cases, "
              f"{sum(1 for r in errors if r['kind'] == kind)} errors")
        rows = [("up error (deg)", "up_err"), ("front error (deg)", "front_err"),
                ("stature error (mm)", "stature_err_mm"),
                ("|stature error| (mm)", None)]
        if kind == "scan":
            rows += [("body kept (%)", "keep_body"), ("floor removed (%)", "rm_floor"),
                     ("outliers removed (%)", "rm_outliers"), ("flying removed (%)", "rm_flying"),
                     ("normals outward (%)", "normals_ok")]
        rows += [("clean time (s)", "t_clean"), ("orient time (s)", "t_orient"),
                 ("confidence up", "c_up"), ("confidence front", "c_front")]
        for label, key in rows:
            if key is None:
                vals = [abs(r["stature_err_mm"]) for r in rs]
            elif key.startswith("c_"):
                vals = [r["conf"].get(key[2:]) for r in rs]
            else:
                vals = [r.get(key) for r in rs]
                if key in ("keep_body", "rm_floor", "rm_outliers", "rm_flying", "normals_ok"):
                    vals = [None if x is None else 100 * x for x in vals]
            print(f"  {label:22s} {_stats(vals)}")
        print(f"  left correct           {sum(r['left_ok'] for r in rs)}/{len(rs)}")
        print(f"  units correct          {sum(r['units_ok'] for r in rs)}/{len(rs)}")
        bad_up = [r for r in rs if r["up_err"] > 10]
        bad_front = [r for r in rs if r["front_err"] > 30]
        med_stat = float(np.median([abs(r["stature_err_mm"]) for r in rs]))
        crit = {
            "up within 10 deg": not bad_up,
            "front within 30 deg": not bad_front,
            "left correct": all(r["left_ok"] for r in rs),
            "units right": all(r["units_ok"] for r in rs),
            f"median |stature error| <= {10 if kind == 'scan' else 4} mm":
                med_stat <= (10 if kind == "scan" else 4),
        }
        if kind == "scan":
            crit["body kept >= 99 %"] = all(r["keep_body"] >= 0.99 for r in rs)
            crit["outliers removed >= 95 %"] = all(r["rm_outliers"] >= 0.95 for r in rs)
            crit["floor removed >= 95 %"] = all(r["rm_floor"] >= 0.95 for r in rs)
        for name, good_ in crit.items():
            print(f"  [{'ok' if good_ else 'FAIL'}] {name}")
            ok &= good_
    for r in errors:
        print(f"  ERROR {r['body']} frame {r['frame']} ({r['kind']}, up {r['up_axis']}, "
              f"{r['units_true']}): {r['error']}")
    ok &= not errors
    return ok


def sweep(n_bodies: int | None, n_frames: int, resolution, with_normals: bool,
          out: str | None, mesh_frames: int | None = None) -> int:
    paths = _body_paths()[:n_bodies] if n_bodies else _body_paths()
    records = []
    t0 = time.perf_counter()
    for path in paths:
        v, t = load_mesh(path)
        truth_path = path.with_suffix(".truth.json")
        truth = (json.loads(truth_path.read_text()) if truth_path.exists()
                 else {"stature": float(np.ptp(v[:, 1]))})
        normals = TrueNormals(v, t) if with_normals else None
        for i in range(n_frames):
            over = {"resolution": tuple(resolution)} if resolution else {}
            cfg = frame_config(i, **over)
            todo = [evaluate_scan(v, t, truth, cfg, normals)]
            if mesh_frames is None or i < mesh_frames:
                todo.append(evaluate_mesh(v, t, truth, cfg))
            for rec in todo:
                rec.update(body=path.stem, frame=i)
                records.append(rec)
                flag = "" if "error" not in rec else "  <-- " + rec["error"]
                if "error" not in rec and (rec["up_err"] > 10 or rec["front_err"] > 30
                                           or not rec["left_ok"] or not rec["units_ok"]):
                    flag = "  <-- frame wrong"
                if "error" not in rec:
                    print(f"{path.stem:28s} {i:2d} {rec['kind']:4s} up {cfg.up:>2} {cfg.units:>2} "
                          f"up {rec['up_err']:5.2f} front {rec['front_err']:5.2f} "
                          f"stature {rec['stature_err_mm']:+6.1f} mm"
                          + (f" kept {100 * rec['keep_body']:.2f} out {100 * rec['rm_outliers']:.1f}"
                             f" fly {100 * rec['rm_flying']:.1f} floor {100 * rec['rm_floor']:.1f}"
                             if rec["kind"] == "scan" else "")
                          + (f" nrm {100 * rec['normals_ok']:.2f}" if "normals_ok" in rec else "")
                          + f" t {rec['t_total']:.2f}s" + flag, flush=True)
                else:
                    print(f"{path.stem:28s} {i:2d} {rec['kind']:4s}{flag}", flush=True)
    print(f"\n{len(paths)} bodies x {n_frames} frames in {time.perf_counter() - t0:.0f} s")
    ok = summarize(records)
    if out:
        Path(out).write_text(json.dumps(records, indent=1, default=float))
    return 0 if ok else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", action="store_true", help="run the acceptance sweep")
    ap.add_argument("--bodies", type=int, help="only the first N bodies")
    ap.add_argument("--frames", type=int, default=40, help="random frames per body (40)")
    ap.add_argument("--resolution", type=int, nargs=2, metavar=("W", "H"),
                    help="depth image size of the simulated sensors (default 240 320)")
    ap.add_argument("--mesh-frames", type=int,
                    help="evaluate the mesh itself in only the first N frames (default: all)")
    ap.add_argument("--no-normals", action="store_true", help="skip the normal-orientation check")
    ap.add_argument("--json", help="write every case's figures to this file")
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions (3)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child)
        return 0
    if args.sweep:
        return sweep(args.bodies, args.frames, args.resolution, not args.no_normals, args.json,
                     args.mesh_frames)
    timing(args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
