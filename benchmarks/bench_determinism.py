#!/usr/bin/env python
"""Same input, same answer: N runs of ``o3dbody run`` with one and with two
threads on a mesh and on a heavy-noise raw scan; prints how many distinct
body.json documents (minus ``timings``) and exit codes came out.

    python -m benchmarks.bench_determinism [--runs 20] [--jobs 2]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one(inp: Path, out: Path, threads: int) -> str:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS=str(threads))
    r = subprocess.run([sys.executable, "-m", "o3dbody", "run", str(inp), "--out", str(out),
                        "--quiet"], env=env, capture_output=True, text=True)
    if r.returncode:
        return f"exit {r.returncode}: {r.stderr.strip()[:80]}"
    doc = json.loads((out / "body.json").read_text())
    doc.pop("timings", None)
    doc.pop("input_path", None)   # the scan's temporary folder: new every invocation
    return hashlib.sha256(json.dumps(doc).encode()).hexdigest()[:12]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    from o3dbody.testing.simulate import random_config, simulate_scan, write_scan
    from tools.makehuman import load_body

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        v, t, _ = load_body("f_avg")
        base = random_config(31)
        cfg = random_config(31, noise_a=3 * base.noise_a, noise_b=3 * base.noise_b,
                            outlier_fraction=0.03, missing_sensors=(1,))
        write_scan(tmp / "noisy.ply", simulate_scan(v, t, cfg), sidecar=False)
        cases = {"mesh m_avg": ROOT / "data" / "bodies" / "m_avg.ply",
                 "heavy-noise scan": tmp / "noisy.ply"}
        for name, inp in cases.items():
            for threads in (1, 2):
                jobs = [(inp, tmp / f"{name[:4]}{threads}_{k}", threads) for k in range(a.runs)]
                with ThreadPoolExecutor(a.jobs) as ex:
                    got = Counter(ex.map(lambda j: one(*j), jobs))
                print(f"{name:18s} {threads} thread(s): {a.runs} runs, {len(got)} distinct "
                      f"result(s): {dict(got)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
