#!/usr/bin/env python
"""Real scans go through: refusals and accuracy on the bodies and scan
variants real booths deliver.

    python -m benchmarks.bench_realscans [--set dev|held|fresh|orig|real|all] [--seeds N]
        [--variants mesh,booth,nofloor,tilted,noisy,kinect] [--jobs 2] [--json OUT]

Every body of the set runs as its mesh and as simulated raw scans
(``o3dbody.testing.simulate``), each variant with its own seeds:

- ``booth``: ``random_config(seed)`` (any up axis, yaw, units, a floor);
- ``nofloor``: no platform, metres, Y up, 0.5-3 % stray outliers;
- ``tilted``: no platform, any up axis tilted 3-20 degrees, 0.5-3 % outliers;
- ``noisy``: three times the range noise, 3 % outliers, one sensor dead;
- ``kinect``: a turntable depth camera (one height, 30 views, 2 m away, no
  floor, legs cut off below the knee, tilted 8 degrees, twice the noise).

Printed per variant: runs, refusals (with the reasons), and the errors in mm
(median / p90 / max) of the limb joints, trunk joints, armpits and crotch,
the elbows and wrists, the crotch's height, and the up axis's error in
degrees. ``--set held`` is the first held-out set (its failures were looked
at once and fixed, data/README.md), ``--set fresh`` the bodies made after
that and never looked at before their figures; report each apart from
``dev``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

HELD = ("m_slim_tall_abd30_elb0_hand15_booth", "c_girl_8y_abd25_elb5_booth",
        "m_heavy_thighs_abd35_elb2_booth", "f_slim_short_bun_abd25_elb4_booth",
        "m_avg_clothed_abd30_elb5_remesh")
FRESH = ("f_athletic_tall_abd18_elb2_booth", "m_old_short_thighs_abd25_elb4_booth",
         "c_boy_9y_abd20_elb0_hand10_booth")
DEV = ("f_avg_abd20_elb3_booth", "f_heavy_thighs_abd30_elb6_booth",
       "m_muscular_abd15_elb8_remesh")
TOUCHING = ("f_heavy_thighs_abd30_elb6_booth", "m_heavy_thighs_abd35_elb2_booth",
            "m_old_short_thighs_abd25_elb4_booth")
VARIANTS = ("mesh", "booth", "nofloor", "tilted", "noisy", "kinect")


def bodies(which: str) -> list[str]:
    from tools.makehuman import list_bodies

    real = DEV + HELD + FRESH
    orig = [b for b in list_bodies() if b not in real]
    return {"dev": list(DEV), "held": list(HELD), "fresh": list(FRESH), "real": list(real),
            "orig": orig, "all": orig + list(real)}[which]


def scan_config(variant: str, seed: int):
    from o3dbody.testing.simulate import variant_config

    return variant_config(variant, seed)


def run_case(body: str, variant: str, seed: int) -> dict:
    import o3dbody
    from o3dbody.testing import evaluate as ev
    from o3dbody.testing.simulate import simulate_scan
    from tools.makehuman import load_body

    v, t, truth = load_body(body)
    t0 = time.perf_counter()
    if variant == "mesh":
        source, tr = (v, t), truth
    else:
        sc = simulate_scan(v, t, scan_config(variant, seed))
        source, tr = o3dbody.io.read.geometry_from_arrays(sc.points), sc.transform_truth(truth)
    try:
        doc, err = o3dbody.process(source).to_json(), None
    except o3dbody.O3dBodyError as exc:
        doc, err = None, f"{type(exc).__name__} (exit {exc.exit_code}): {exc}"
    rec = ev.compare(doc, tr, error=err)
    rec.update(body=body, variant=variant, seed=seed, seconds=time.perf_counter() - t0)
    if doc is not None:
        mm = ev.MM_PER_UNIT[tr["units"]]
        cr, tcr = doc["landmarks"].get("crotch"), tr["landmarks"].get("crotch")
        if cr and tcr:
            up = np.asarray(tr["frame"]["up"], float) if "frame" in tr else np.array([0, 1, 0.])
            p = np.asarray(tcr["position"] if isinstance(tcr, dict) else tcr, float)
            rec["crotch_height_mm"] = abs(float((np.asarray(cr["position"]) - p) @ up)) * mm
        rec["estimated"] = sorted(doc.get("estimated", {}))
    return rec


def _stats(x) -> str:
    x = np.asarray([e for e in x if e is not None and np.isfinite(e)], float)
    if not len(x):
        return "      -"
    return f"{np.median(x):5.1f} / {np.percentile(x, 90):5.1f} / {x.max():5.1f} (n {len(x)})"


def report(recs: list[dict]) -> str:
    from o3dbody.testing.evaluate import GROUPS

    lines = []
    for variant in VARIANTS:
        rs = [r for r in recs if r["variant"] == variant]
        if not rs:
            continue
        bad = [r for r in rs if r["failed"]]
        lines.append(f"== {variant}: {len(rs)} runs, {len(bad)} refused")
        for r in bad:
            lines.append(f"   refused {r['body']} seed {r['seed']}: {r['error'][:150]}")
        ok = [r for r in rs if not r["failed"]]

        def pool(keys):
            out = []
            for r in ok:
                for k in keys:
                    section, name = k.split("/")
                    if r[section].get(name) is not None:
                        out.append(r[section][name])
            return out

        for g, (_, keys) in GROUPS.items():
            lines.append(f"   {g:14s} {_stats(pool(keys))}")
        ew = [f"joints/{j}_{s}" for j in ("elbow", "wrist") for s in ("left", "right")]
        lines.append(f"   {'elbow+wrist':14s} {_stats(pool(ew))}")
        lines.append(f"   {'crotch height':14s} "
                     f"{_stats([r.get('crotch_height_mm') for r in ok if r['body'] in TOUCHING])}"
                     "  (touching thighs)")
        ups = [r["frame"]["up_deg"] for r in ok if r.get("frame")]
        lines.append(f"   {'up deg':14s} {_stats(ups)}")
        missing = sum(len(r["missing"]) for r in ok)
        est = sum(len(r.get("estimated", [])) for r in ok)
        lines.append(f"   missing points {missing}, estimated {est}; "
                     f"{np.mean([r['seconds'] for r in rs]):.1f} s per run")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", default="dev", choices=("dev", "held", "fresh", "orig", "real", "all"))
    ap.add_argument("--bodies", help="comma-separated names (instead of --set)")
    ap.add_argument("--seeds", type=int, default=2, help="scans per variant and body")
    ap.add_argument("--seed0", type=int, default=100)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", help="write the records here")
    a = ap.parse_args(argv)
    names = a.bodies.split(",") if a.bodies else bodies(a.set)
    variants = a.variants.split(",")
    cases = [(b, v, a.seed0 + k) for b in names for v in variants
             for k in (range(1) if v == "mesh" else range(a.seeds))]
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        recs = list(ex.map(run_case, *zip(*cases)))
    print(f"bodies: {', '.join(names)}")
    print(report(recs))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(recs, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
