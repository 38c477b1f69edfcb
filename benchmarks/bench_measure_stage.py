"""CPU time of the measurement stage alone (issue 12's target: all
measurements add at most 0.1 s to a run).

    python -m benchmarks.bench_measure_stage              # 4 meshes, 3 scans, min of 10
    python -m benchmarks.bench_measure_stage --repeat 20 --json out.json

Each case runs through ``o3dbody.process`` once with the stage's inputs
captured (the keyword arguments the pipeline hands
:func:`o3dbody.measure.run.measure_run`, the landmark stage's height order
included); then ``measure_run`` alone is timed ``--repeat`` times with
``time.process_time`` (CPU time: another process's load counts less than in
wall time, which ``bench_measure`` and ``tools.evaluate`` report). Reported
per case: min and median ms, and whether the min is within the target.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

#: (body, kind, scan seed, floor): bundled bodies, a mesh or a simulated
#: scan in mm or m.
CASES = (("f_avg", "mesh", 0, None), ("m_avg", "mesh", 0, None),
         ("c_boy_9y_abd60_flexp5", "mesh", 0, None),
         ("m_heavy_thighs_abd35_elb2_booth", "mesh", 0, None),
         ("f_avg", "mm", 311, True), ("m_avg", "m", 312, False), ("f_heavy", "mm", 313, True))
TARGET_S = 0.1


def _captured(body: str, kind: str, seed: int, floor) -> dict:
    """``measure_run``'s keyword arguments in one run of the case."""
    import o3dbody
    import o3dbody.pipeline as pl
    from o3dbody.testing.simulate import random_config, simulate_scan
    from tools.makehuman import load_body

    v, t, _ = load_body(body)
    if kind == "mesh":
        source = (v, t)
    else:
        pts = simulate_scan(v, t, random_config(seed, units=kind, floor=floor)).points
        source = o3dbody.io.read.geometry_from_arrays(pts)
    got = {}
    run = pl.measure_run

    def capture(**kw):
        got.update(kw)
        return run(**kw)

    pl.measure_run = capture
    try:
        o3dbody.process(source)
    finally:
        pl.measure_run = run
    return got


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=10, help="timed calls per case (10)")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args(argv)
    from o3dbody.measure.run import measure_run

    rows = []
    for body, kind, seed, floor in CASES:
        kw = _captured(body, kind, seed, floor)
        measure_run(**kw)                                   # warm: first-call costs
        ts = []
        for _ in range(max(1, a.repeat)):
            t0 = time.process_time()
            measure_run(**kw)
            ts.append(time.process_time() - t0)
        label = f"{body} {kind}" + ("" if kind == "mesh" else
                                    f" seed {seed}{'' if floor else ' no floor'}")
        rows.append({"case": label, "kind": "mesh" if kind == "mesh" else "scan",
                     "min_s": round(min(ts), 4), "median_s": round(float(np.median(ts)), 4)})
        r = rows[-1]
        print(f"{label:48s} min {1000 * r['min_s']:6.1f} ms  median {1000 * r['median_s']:6.1f} ms"
              f"  {'within' if r['min_s'] <= TARGET_S else 'over'} {TARGET_S:g} s", flush=True)
    for k in ("mesh", "scan"):
        m = [r["min_s"] for r in rows if r["kind"] == k]
        print(f"{k}: min {1000 * min(m):.0f}-{1000 * max(m):.0f} ms over {len(m)} cases")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"target_s": TARGET_S, "repeat": a.repeat, "cases": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
