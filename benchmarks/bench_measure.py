#!/usr/bin/env python
"""Body measurements against truth: per measurement median / p90 / max error,
scan-versus-mesh agreement, posed bodies, and the measurement stage's time.

    python -m benchmarks.bench_measure [--set cal|held|all] [--bodies NAMES]
        [--variants mm,m,mm_nofloor,m_nofloor] [--per-body 2] [--jobs 2]
        [--seed0 S] [--json OUT] [--markdown] [--from-json IN]
        [--write-accuracy [PATH]]

Truth: each bundled body's measurements by o3dbody's own definitions taken
on its ground-truth mesh at the rig's levels
(:func:`o3dbody.testing.evaluate.truth_measurements`). Runs per body: the
mesh itself, and raw scans simulated from it (``o3dbody.testing.simulate``:
a booth with a floor in mm and in m, and without a floor in mm and in m;
``--per-body`` of these per body, rotating so that every variant is run
about equally often; each body and variant its own seed). Printed:

- per measurement, median / p90 / max |error| (mm; % for area and volume)
  against truth, for the mesh runs and the scan runs, with the issue's
  target (heights and small girths 4 mm, large girths 9 mm, lengths 5 mm
  median, p90 twice that), calibration bodies and held-out bodies apart;
- |scan - mesh| per measurement (the same body as mesh and as scan);
- the noise correction's fit: first the calibration bodies (``CAL``) are
  scanned (variants mm and m_nofloor, their own seeds) with no correction,
  and ``k`` of ``girth = hull - 2 pi k band`` is the median over their
  girths of (scan - mesh) / (2 pi band); then every body's table scans
  (``--per-body`` variants each, rotating, other seeds) run with that
  ``k``. The held-out bodies never enter the fit
  (``o3dbody.measure.surface.NOISE_K`` ships the fitted value);
- posed bodies (arms 20-70 degrees, legs apart): trunk girths minus those of
  the same body at rest, o3dbody and truth;
- seconds of the measurement stage per run (``timings.measure``).

``--write-accuracy`` stores the held-out bodies' median / p90 |error| per
measurement, meshes and scans apart, as the package's accuracy table
(``o3dbody/measure/accuracy.json``, default path), which every run's
body.json quotes in ``measurement_details.<name>.accuracy``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

#: Bodies whose scans calibrate the noise correction; all others are held out.
CAL = ("f_avg", "m_avg", "f_heavy", "m_muscular", "c_boy_9y",
       "f_avg_abd20_elb3_booth", "f_heavy_thighs_abd30_elb6_booth", "m_muscular_abd15_elb8_remesh")
VARIANTS = ("mesh", "mm", "m", "mm_nofloor", "m_nofloor")
#: Table scans use seed0 + body index + SEED_STRIDE * variant index.
SEED_STRIDE = 50
#: Where --write-accuracy puts the table body.json quotes.
ACCURACY_PATH = "o3dbody/measure/accuracy.json"
TRUNK = ("chest_girth", "bust_girth", "underbust_girth", "waist_girth", "hip_girth")


def bodies(which: str) -> list[str]:
    from tools.makehuman import list_bodies

    allb = list_bodies()
    return {"cal": [b for b in allb if b in CAL], "held": [b for b in allb if b not in CAL],
            "all": allb}[which]


def run_case(body: str, variant: str, seed: int, noise_k: float | None = None) -> dict:
    import o3dbody
    import o3dbody.measure.surface as msurf
    from o3dbody.testing import evaluate as ev
    from o3dbody.testing.simulate import random_config, simulate_scan
    from tools.makehuman import load_body

    if noise_k is not None:  # the fit's k, for this run's scans
        msurf.NOISE_K = float(noise_k)
    v, t, truth = load_body(body)
    rec = {"body": body, "variant": variant, "seed": seed, "noise_k": msurf.NOISE_K}
    if variant == "mesh":
        rec["truth"] = ev.truth_measurements(v, t, truth)
        source = (v, t)
    else:
        units = variant.split("_")[0]
        cfg = random_config(seed, units=units, floor="nofloor" not in variant)
        source = o3dbody.io.read.geometry_from_arrays(simulate_scan(v, t, cfg).points)
    t0 = time.perf_counter()
    try:
        r = o3dbody.process(source)
    except o3dbody.O3dBodyError as exc:
        rec["error"] = f"{type(exc).__name__} (exit {exc.exit_code}): {exc}"
        return rec
    rec["seconds"] = time.perf_counter() - t0
    doc = r.to_json()
    mm = ev.MM_PER_UNIT[doc["units"]]
    from o3dbody.measure.definitions import DEFINITIONS

    rec["values"] = {k: float(x) * mm ** DEFINITIONS[k].power
                     for k, x in doc["measurements"].items()}
    rec["band_mm"] = {k: d["band_mm"] for k, d in doc["measurement_details"].items()
                      if "band_mm" in d}
    rec["missing"] = {k[len("measurement:"):]: s for k, s in doc["missing"].items()
                      if k.startswith("measurement:")}
    rec["measure_s"] = doc["timings"].get("measure")
    return rec


def _err(vals: dict, ref: dict) -> dict:
    from o3dbody.measure.definitions import DEFINITIONS

    out = {}
    for k, t in ref.items():
        if k not in vals:
            out[k] = None
        elif DEFINITIONS[k].power > 1:
            out[k] = 100.0 * (vals[k] - t) / t
        else:
            out[k] = vals[k] - t
    return out


def noise_fit(recs: list[dict]) -> dict:
    """``k`` from the calibration bodies' fit scans (``fit`` records):
    scan girth - mesh girth = -2 pi (k - k_run) band, as the median of the
    girths' ratios (robust: a least-squares fit follows the few girths a
    fused arm spoils), and the least-squares value for comparison."""
    from o3dbody.measure.definitions import DEFINITIONS

    mesh = {r["body"]: r["values"] for r in recs if r["variant"] == "mesh" and "values" in r}
    num = den = 0.0
    ks, n, ratios = set(), 0, []
    for r in recs:
        if not r.get("fit") or "values" not in r or r["body"] not in mesh:
            continue
        ks.add(r["noise_k"])
        for k, b in r["band_mm"].items():
            if DEFINITIONS[k].kind == "girth" and k in mesh[r["body"]] and k in r["values"]:
                e = r["values"][k] - mesh[r["body"]][k]
                x = 2 * np.pi * b
                num += e * x
                den += x * x
                n += 1
                if x > 0:
                    ratios.append(e / x)
    k_run = ks.pop() if len(ks) == 1 else float("nan")
    return {"k_run": k_run, "k_fit": k_run + (float(np.median(ratios)) if ratios else 0.0),
            "k_least_squares": k_run + (num / den if den else 0.0), "girths": n}


def analyse(recs: list[dict]) -> dict:
    """Errors against truth, scan - mesh, the noise fit, posed deltas."""
    from o3dbody.testing import evaluate as ev

    truth = {r["body"]: r["truth"] for r in recs if "truth" in r}
    mesh = {r["body"]: r["values"] for r in recs if r["variant"] == "mesh" and "values" in r}
    ok = [r for r in recs if "values" in r and r["body"] in truth and not r.get("fit")]
    out = {"errors": [f"{r['body']} {r['variant']}: {r['error']}" for r in recs if "error" in r]}
    for split, keep in (("cal", lambda b: b in CAL), ("held", lambda b: b not in CAL)):
        mrec = [_err(r["values"], truth[r["body"]]) for r in ok
                if r["variant"] == "mesh" and keep(r["body"])]
        srec = [_err(r["values"], truth[r["body"]]) for r in ok
                if r["variant"] != "mesh" and keep(r["body"])]
        drec = [_err(r["values"], mesh[r["body"]]) for r in ok
                if r["variant"] != "mesh" and keep(r["body"]) and r["body"] in mesh]
        out[split] = {"mesh": ev.summarize_measurements(mrec),
                      "scan": ev.summarize_measurements(srec),
                      "scan-mesh": ev.summarize_measurements(drec),
                      "runs": {"mesh": len(mrec), "scan": len(srec)}}
    out["noise_fit"] = noise_fit(recs)
    # posed bodies against their rest body
    from tools.makehuman import load_body

    posed = []
    for b in sorted(truth):
        rest = (load_body(b)[2].get("pose") or {}).get("rest_body")
        if rest and rest in truth and b in mesh and rest in mesh:
            row = {"body": b, "rest": rest}
            for k in TRUNK:
                if all(k in d for d in (mesh[b], mesh[rest], truth[b], truth[rest])):
                    row[k] = (mesh[b][k] - mesh[rest][k], truth[b][k] - truth[rest][k])
            posed.append(row)
    out["posed"] = posed
    secs = [r["measure_s"] for r in ok if r.get("measure_s") is not None]
    out["measure_s"] = {v: ev.describe([r["measure_s"] for r in ok if r["variant"] == v])
                        for v in VARIANTS}
    out["measure_s"]["all"] = ev.describe(secs)
    return out


def accuracy_table(a: dict, command: str) -> dict:
    """The package's accuracy table from an analysis: per measurement, the
    held-out bodies' median / p90 |error| against truth (mm; % for area and
    volume) and the run count, for meshes (``mesh``) and raw scans
    (``points``, the surface a scan is measured on)."""
    from o3dbody.measure.definitions import DEFINITIONS

    held = a["held"]
    out = {}
    for name in DEFINITIONS:
        e = {}
        for surface, key in (("mesh", "mesh"), ("points", "scan")):
            s = held[key].get(name)
            if s and s["count"]:
                e[surface] = {"median": round(float(s["median"]), 1),
                              "p90": round(float(s["p90"]), 1), "runs": int(s["count"])}
        if e:
            out[name] = e
    return {"schema": "o3dbody.accuracy/1",
            "basis": (f"held-out MakeHuman bodies never used in a calibration: "
                      f"{held['runs']['mesh']} meshes and {held['runs']['scan']} simulated raw "
                      "scans (mm and m, with and without floor), |o3dbody - truth| by the same "
                      "definitions at the rig's levels"),
            "units": "mm (percent for body_surface_area and body_volume)",
            "command": command,
            "measurements": out}


def report(a: dict, markdown: bool = False) -> str:
    from o3dbody.testing.evaluate import format_measurement_table

    lines = []
    for split, title in (("cal", "calibration bodies"), ("held", "held-out bodies")):
        s = a[split]
        lines.append(f"\n## {title}: {s['runs']['mesh']} mesh runs, {s['runs']['scan']} scan runs"
                     " (|error| mm, area/volume %)\n")
        lines.append(format_measurement_table({"mesh vs truth": s["mesh"],
                                               "scan vs truth": s["scan"],
                                               "|scan - mesh|": s["scan-mesh"]},
                                              markdown=markdown))
    nf = a["noise_fit"]
    lines.append(f"\nnoise correction: fitted on the calibration bodies' fit scans "
                 f"(run with k = {nf['k_run']:.3f}, {nf['girths']} girths): k = {nf['k_fit']:.3f} "
                 f"(median of the ratios; least squares {nf['k_least_squares']:.3f});"
                 f" the tables' scans ran with k = {a.get('k_tables', float('nan')):.3f}")
    lines.append("\nposed bodies: trunk girth minus the rest body's, mm (o3dbody / truth)")
    for row in a["posed"]:
        cells = [f"{k.replace('_girth', '')} {row[k][0]:+.1f}/{row[k][1]:+.1f}"
                 for k in TRUNK if k in row]
        lines.append(f"  {row['body']:32s} " + "  ".join(cells))
    lines.append("\nmeasurement stage seconds (median / p90 / max):")
    for v, s in a["measure_s"].items():
        if s["count"]:
            lines.append(f"  {v:12s} {s['median']:.3f} / {s['p90']:.3f} / {s['max']:.3f} "
                         f"(n {s['count']})")
    if a["errors"]:
        lines.append(f"\nfailed runs ({len(a['errors'])}):")
        lines += [f"  {e[:200]}" for e in a["errors"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", default="all", choices=("cal", "held", "all"))
    ap.add_argument("--bodies", help="comma-separated names (instead of --set)")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--seed0", type=int, default=300)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--per-body", type=int, default=2,
                    help="scan variants per body in the tables, rotating over the bodies")
    ap.add_argument("--json", help="write the records and the analysis here")
    ap.add_argument("--from-json", help="re-analyse the records of an earlier --json")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--write-accuracy", nargs="?", const=ACCURACY_PATH, metavar="PATH",
                    help="write the held-out accuracy table the package ships "
                         f"(default {ACCURACY_PATH}); needs --set all or held")
    a = ap.parse_args(argv)
    if a.from_json:
        recs = json.load(open(a.from_json))["records"]
    else:
        names = a.bodies.split(",") if a.bodies else bodies(a.set)
        scans = [v for v in a.variants.split(",") if v != "mesh"]
        # 1. fit: the calibration bodies' mesh runs and scans (variants
        #    mm and m_nofloor, seeds apart from the tables'), k = 0
        fit_scans = [v for v in ("mm", "m_nofloor") if v in scans] or scans[:1]
        cal = [b for b in names if b in CAL]
        cases = [(b, "mesh", 0, None) for b in names]
        cases += [(b, v, a.seed0 + 1000 + i, 0.0) for i, b in enumerate(cal) for v in fit_scans]
        with ProcessPoolExecutor(max_workers=a.jobs) as ex:
            recs = list(ex.map(run_case, *zip(*cases)))
        for r in recs:
            r["fit"] = r["variant"] != "mesh"
        k = noise_fit(recs)["k_fit"] if cal else None
        if a.json:
            with open(a.json + ".fit", "w") as f:
                json.dump({"records": recs, "k_fit": k}, f, default=float)
        # 2. the tables: every body's scans with the fitted k (held-out
        #    bodies never entered the fit); --per-body variants each
        k = None if k is None or not np.isfinite(k) else round(k, 3)
        # a seed per body and variant: mm and m of one seed are the same
        # scan in other units (the same errors twice)
        cases = [(b, v, a.seed0 + i + SEED_STRIDE * j, k) for i, b in enumerate(names)
                 for j, v in enumerate(scans) if a.per_body >= len(scans)
                 or (j - i) % len(scans) < a.per_body]
        with ProcessPoolExecutor(max_workers=a.jobs) as ex:
            recs += list(ex.map(run_case, *zip(*cases)))
    if a.json:  # the records first: an analysis that fails loses no run
        with open(a.json, "w") as f:
            json.dump({"records": recs}, f)
    an = analyse(recs)
    ks = {r["noise_k"] for r in recs if not r.get("fit") and r["variant"] != "mesh"}
    an["k_tables"] = ks.pop() if len(ks) == 1 else float("nan")
    print(report(an, a.markdown))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"records": recs, "analysis": an}, f, indent=1, default=float)
    if a.write_accuracy:
        if not an["held"]["runs"]["mesh"]:
            print("--write-accuracy: no held-out body in this run", file=sys.stderr)
            return 2
        # what reproduces the table (output paths left out)
        cmd = ("python -m benchmarks.bench_measure "
               + (f"--from-json {a.from_json}" if a.from_json else
                  (f"--bodies {a.bodies}" if a.bodies else f"--set {a.set}")
                  + f" --variants {a.variants} --seed0 {a.seed0} --per-body {a.per_body}")
               + " --write-accuracy")
        with open(a.write_accuracy, "w") as f:
            json.dump(accuracy_table(an, cmd), f, indent=1)
            f.write("\n")
        print(f"accuracy table written to {a.write_accuracy}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
