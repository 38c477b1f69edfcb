#!/usr/bin/env python
"""Accuracy, speed and memory of the pipeline on bodies with ground truth.

    python -m tools.evaluate [--bodies NAMES|all] [--scans N] [--seed S]
        [--mesh-frames] [--no-mesh] [--camera WxH] [--resolution N]
        [--tolerance MM] [--isolate] [--json OUT] [--markdown] [--quiet]

For each body (``data/bodies/<name>.ply`` + ``<name>.truth.json``; NAMES is
``all`` or a comma-separated list of names or ``.ply`` paths with the truth
next to them) the pipeline runs

* on the mesh itself (paper frame, metres) -- unless ``--no-mesh``;
* on N simulated raw scans, ``random_config(seed + k)`` for k = 0..N-1
  (random up axis, yaw, units, offset, noise, sometimes a dead sensor),
  scored against ``scan.transform_truth(truth)``;
* with ``--mesh-frames``, also on the mesh moved into each scan's frame and
  units (``scan.transform_points``), scored against the same truth.

Each run's body measurements are scored against the body's measurements by
the same definitions on the truth mesh at the rig's levels
(:func:`o3dbody.testing.evaluate.truth_measurements`): a table per input
kind of median / p90 / max |error| per measurement, with the targets
(docs/measurements.md).

Every run is scored by :func:`o3dbody.testing.evaluate.compare`; the runs are
summarised (:func:`o3dbody.testing.evaluate.summarize`) and printed as a table
(:func:`o3dbody.testing.evaluate.format_table`, ``--markdown`` for Markdown).
``--json OUT`` writes settings, summary and per-run records.

Timing is the whole ``process()`` call plus body.json's per-stage timings.
Memory is the RSS high-water mark (``getrusage(RUSAGE_SELF).ru_maxrss``):
without ``--isolate`` that is the evaluating process's so far (it only grows
from run to run); with ``--isolate`` each run gets a fresh interpreter and
the figure is that run's own peak (interpreter, libraries and input
included).

Exit status: 0 when the evaluation ran (whatever the accuracy; failed runs
are reported, not fatal), 1 when the tool itself cannot work (no bodies,
unreadable truth, output not writable), 2 on bad usage, 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from o3dbody.testing import evaluate as ev

ROOT = Path(__file__).resolve().parents[1]
BODIES_DIR = ROOT / "data" / "bodies"
SCHEMA = "o3dbody.eval/1"


class ToolError(Exception):
    """The evaluation itself cannot proceed (exit 1)."""


# --------------------------------------------------------------------------
# bodies

def _makehuman():
    try:
        from tools import makehuman
    except ImportError:
        return None
    if not (hasattr(makehuman, "load_body") and hasattr(makehuman, "list_bodies")):
        return None
    return makehuman


def list_bodies(bodies_dir: Path) -> list[str]:
    """Names with both ``<name>.ply`` and ``<name>.truth.json`` in the dir."""
    mh = _makehuman()
    if mh is not None:
        return list(mh.list_bodies(bodies_dir))
    return sorted(p.name[: -len(".truth.json")] for p in bodies_dir.glob("*.truth.json")
                  if (bodies_dir / (p.name[: -len(".truth.json")] + ".ply")).exists())


def resolve_body(spec: str, bodies_dir: Path) -> tuple[str, Path, Path]:
    """(name, ply path, truth path) of a body name or ``.ply`` path."""
    p = Path(spec)
    if p.suffix == ".ply" or len(p.parts) > 1:
        ply = p if p.suffix == ".ply" else p.with_suffix(".ply")
    else:
        ply = bodies_dir / f"{spec}.ply"
    truth = ply.with_name(ply.stem + ".truth.json")
    if not ply.exists() or not truth.exists():
        known = ", ".join(list_bodies(bodies_dir)) if bodies_dir.is_dir() else ""
        raise ToolError(f"body {spec!r}: need {ply} and {truth}"
                        + (f"; known bodies: {known}" if known else ""))
    return ply.stem, ply, truth


def load_body(ply: Path, truth_path: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(vertices (N, 3) m, triangles (M, 3), truth dict) of one body."""
    mh = _makehuman()
    try:
        v = None
        if mh is not None:
            try:
                v, t, truth = mh.load_body(ply)
            except ValueError:  # not a PLY makehuman wrote: read it generally
                v = None
        if v is None:
            import open3d as o3d

            mesh = o3d.io.read_triangle_mesh(str(ply))
            v = np.asarray(mesh.vertices, dtype=np.float64)
            t = np.asarray(mesh.triangles, dtype=np.int64)
            truth = json.loads(truth_path.read_text())
    except (OSError, ValueError) as exc:
        raise ToolError(f"cannot load body {ply}: {exc}") from exc
    if len(v) == 0 or len(t) == 0:
        raise ToolError(f"{ply}: no triangles")
    if not isinstance(truth, dict):
        raise ToolError(f"{truth_path}: truth is not a JSON object")
    return np.asarray(v, dtype=np.float64), np.asarray(t), truth


# --------------------------------------------------------------------------
# one run

def _peak_rss_mb() -> float:
    # Linux reports kilobytes, macOS bytes.
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / (1024.0 * 1024.0) if sys.platform == "darwin" else r / 1024.0


def run_case(source, resolution: int) -> dict:
    """Run ``process()`` on one input; never raises for a pipeline failure.

    Returns
    -------
    dict
        ``body_json`` (None on failure), ``error``, ``seconds``,
        ``peak_rss_mb``.
    """
    from o3dbody.pipeline import process

    t0 = time.perf_counter()
    try:
        result = process(source, resolution=resolution)
        seconds = time.perf_counter() - t0
        doc, error = result.to_json(), None
    except Exception as exc:  # a failed run is data, not a tool failure
        seconds = time.perf_counter() - t0
        doc, error = None, f"{type(exc).__name__}: {exc}"
    return {"body_json": doc, "error": error, "seconds": seconds,
            "peak_rss_mb": _peak_rss_mb()}


class Runner:
    """Runs cases in this process or, isolated, one fresh process each."""

    def __init__(self, isolate: bool):
        self.pool = None
        if isolate:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"),
                                            max_tasks_per_child=1)

    def __call__(self, source, resolution: int) -> dict:
        if self.pool is None:
            return run_case(source, resolution)
        return self.pool.submit(run_case, source, resolution).result()

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)


def _config_summary(cfg) -> dict:
    return {"seed": cfg.seed, "units": cfg.units, "up": cfg.up,
            "yaw_deg": round(cfg.yaw_deg, 2), "n_columns": cfg.n_columns,
            "heights": list(cfg.heights), "resolution": list(cfg.resolution),
            "missing_sensors": list(cfg.missing_sensors),
            "translation": [round(x, 3) for x in cfg.translation]}


def _record(body: str, kind: str, case: str, run: dict, truth: dict, extra: dict) -> dict:
    rec = ev.compare(run["body_json"], truth, error=run["error"])
    doc = run["body_json"] or {}
    rec.update(body=body, kind=kind, case=case, seconds=run["seconds"],
               timings=doc.get("timings", {}), peak_rss_mb=run["peak_rss_mb"], **extra)
    rec["result"] = doc or None
    return rec


def _json_safe(x):
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.ndarray):
        return _json_safe(x.tolist())
    return x


# --------------------------------------------------------------------------
# main

def parse_args(argv):
    ap = argparse.ArgumentParser(
        description="Evaluate the o3dbody pipeline against ground truth "
                    "(meshes and simulated raw scans).",
        epilog="Exit 0 when the evaluation ran (accuracy does not change it); "
               "1 when the tool cannot work; 2 on bad usage.")
    ap.add_argument("--bodies", default="all",
                    help="'all' (default) or comma-separated body names / .ply paths "
                         "(truth: <stem>.truth.json next to the .ply)")
    ap.add_argument("--bodies-dir", type=Path, default=BODIES_DIR,
                    help=f"where named bodies live (default {BODIES_DIR})")
    ap.add_argument("--scans", type=int, default=2, metavar="N",
                    help="simulated raw scans per body (default 2)")
    ap.add_argument("--seed", type=int, default=0,
                    help="scan k uses random_config(seed + k) (default 0)")
    ap.add_argument("--mesh-frames", action="store_true",
                    help="also run the mesh moved into each scan's frame and units")
    ap.add_argument("--no-mesh", action="store_true",
                    help="skip the run on the mesh in its own frame")
    ap.add_argument("--camera", default=None, metavar="WxH",
                    help="depth-image size of the simulated sensors, e.g. 96x128 "
                         "(default: ScanConfig's 240x320)")
    ap.add_argument("--resolution", type=int, default=16, metavar="N",
                    help="pipeline sweep resolution, as 'o3dbody run --resolution' "
                         "(default 16)")
    ap.add_argument("--tolerance", type=float, default=ev.DEFAULT_TOLERANCE_MM, metavar="MM",
                    help=f"error counted as correct in the ok rate "
                         f"(default {ev.DEFAULT_TOLERANCE_MM:g} mm)")
    ap.add_argument("--isolate", action="store_true",
                    help="run every case in a fresh process: honest per-run peak memory")
    ap.add_argument("--json", type=Path, default=None, metavar="OUT",
                    help="write settings, summary and per-run records as JSON")
    ap.add_argument("--markdown", action="store_true", help="Markdown tables")
    ap.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = ap.parse_args(argv)
    if args.scans < 0:
        ap.error("--scans must be >= 0")
    if args.resolution < 8 or args.resolution % 4:
        ap.error("--resolution must be a multiple of 4, at least 8")
    if args.tolerance < 0:
        ap.error("--tolerance must be >= 0")
    if args.camera is not None:
        try:
            w, h = (int(x) for x in args.camera.lower().split("x"))
            if w < 2 or h < 2:
                raise ValueError
        except ValueError:
            ap.error(f"--camera must be WxH with W, H >= 2, e.g. 96x128; got {args.camera!r}")
        args.camera = (w, h)
    if args.no_mesh and args.scans == 0:
        ap.error("nothing to run: --no-mesh with --scans 0")
    return args


def evaluate(args, log=lambda msg: None) -> dict:
    """Run every case; returns the JSON document (settings, summary, records)."""
    from o3dbody.testing.simulate import random_config, simulate_scan

    if args.bodies.strip() == "all":
        names = list_bodies(args.bodies_dir) if args.bodies_dir.is_dir() else []
        if not names:
            raise ToolError(f"no bodies in {args.bodies_dir} (need <name>.ply and "
                            "<name>.truth.json; run python -m tools.make_bodies)")
    else:
        names = [s.strip() for s in args.bodies.split(",") if s.strip()]
        if not names:
            raise ToolError("--bodies is empty")
    bodies = [resolve_body(s, args.bodies_dir) for s in names]
    overrides = {"resolution": args.camera} if args.camera else {}

    records: list[dict] = []
    runner = Runner(args.isolate)
    t_start = time.perf_counter()
    try:
        for name, ply, truth_path in bodies:
            v, t, truth = load_body(ply, truth_path)
            # measurement truth: o3dbody's definitions on the truth mesh at
            # the rig's levels (lengths, so any scan frame compares to it)
            truth_mm = ev.truth_measurements(v, t, truth)
            n_cases = (0 if args.no_mesh else 1) + args.scans * (2 if args.mesh_frames else 1)
            done = 0

            def add(kind, case, source, tr, extra):
                nonlocal done
                run = runner(source, args.resolution)
                rec = _record(name, kind, case, run, tr, extra)
                rec["measurement_errors"] = (ev.compare_measurements(run["body_json"], truth_mm)
                                             if run["body_json"] else {})
                records.append(rec)
                done += 1
                log(_progress(name, case, done, n_cases, rec))

            if not args.no_mesh:
                add("mesh", "mesh", str(ply), truth, {})
            for k in range(args.scans):
                cfg = random_config(args.seed + k, **overrides)
                t0 = time.perf_counter()
                scan = simulate_scan(v, t, cfg)
                sim = time.perf_counter() - t0
                tr = scan.transform_truth(truth)
                extra = {"config": _config_summary(cfg)}
                add("scan", f"scan{k}", scan.points,
                    tr, dict(extra, n_points=int(len(scan.points)), simulate_seconds=sim))
                if args.mesh_frames:
                    add("mesh", f"mesh@scan{k}", (scan.transform_points(v), t), tr, extra)
    finally:
        runner.close()

    summary = ev.summarize(records, tolerance_mm=args.tolerance)
    summary["measurements"] = {
        kind: ev.summarize_measurements([r["measurement_errors"] for r in records
                                         if r["kind"] == kind and r["measurement_errors"]])
        for kind in dict.fromkeys(r["kind"] for r in records)}
    settings = {"bodies": [b[0] for b in bodies], "scans": args.scans, "seed": args.seed,
                "mesh": not args.no_mesh, "mesh_frames": args.mesh_frames,
                "camera": list(args.camera) if args.camera else None,
                "resolution": args.resolution, "tolerance_mm": args.tolerance,
                "isolate": args.isolate,
                "wall_seconds": time.perf_counter() - t_start}
    return {"schema": SCHEMA, "settings": settings, "summary": summary, "records": records}


def _progress(name, case, done, total, rec) -> str:
    if rec["failed"]:
        return f"[{name} {done}/{total}] {case}: FAILED {rec['error']}"
    errs = [e for s in ("joints", "landmarks") for e in rec[s].values() if e is not None]
    pts = f", points median {np.median(errs):.1f} mm" if errs else ""
    st = rec["stature"]["error_mm"]
    return (f"[{name} {done}/{total}] {case}: {rec['seconds']:.2f} s, "
            f"up {_g(rec['frame']['up_deg'])} deg, front {_g(rec['frame']['front_deg'])} deg, "
            f"units {'ok' if rec['units']['ok'] else 'WRONG'}, "
            f"stature {_g(st)} mm{pts}, {len(rec['missing'])} missing")


def _g(x) -> str:
    return "-" if x is None else f"{x:.1f}"


def main(argv=None) -> int:
    args = parse_args(argv)
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    try:
        doc = evaluate(args, log)
        text = ev.format_table(doc["summary"], markdown=args.markdown)
        if any(doc["summary"]["measurements"].values()):
            text += ("\nMeasurements against truth (|error| mm; area and volume %)\n\n"
                     + ev.format_measurement_table(doc["summary"]["measurements"],
                                                   markdown=args.markdown) + "\n")
        if args.json is not None:
            tmp = args.json.with_name(args.json.name + ".tmp")
            tmp.write_text(json.dumps(_json_safe(doc), indent=1))
            tmp.replace(args.json)
    except ToolError as exc:
        print(f"evaluate: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("evaluate: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"evaluate: {exc}", file=sys.stderr)
        return 1
    except Exception:  # a bug in the tool itself
        traceback.print_exc()
        print("evaluate: internal error (traceback above)", file=sys.stderr)
        return 1
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
