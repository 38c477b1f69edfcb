#!/usr/bin/env python
"""``o3dbody batch`` against one ``o3dbody run`` process per body.

    python -m benchmarks.bench_batch [--n 40] [--jobs 2] [--work DIR] [--scans DIR] [--json OUT]

1. simulates ``--n`` raw booth scans (``o3dbody.testing.simulate``, variant
   ``booth``, the adult bodies of data/bodies in turn, seeds 1000 + i; about
   250 k points each) and writes them as binary PLY (float64 xyz, as a scanner
   export);
2. times the import alone (``python -c "import o3dbody, open3d"``);
3. runs ``o3dbody run SCAN --out seq/<stem>`` once per scan, one process
   after the other: wall time and peak resident memory of each (``wait4``);
4. runs ``o3dbody batch scans --out b<J> --jobs J`` for J = ``--jobs`` and 1:
   wall time of the whole command (cluster start included), the workers'
   per-body seconds and peak MB (manifest.csv);
5. compares batch's results.csv with the table made the same way from the
   ``run`` folders (stem, input, status, exit code from each process), and
   every body.json less its timings;
6. prints the figures and a paper estimate for 10 000 bodies on 32 workers.

Everything is measured on this machine as it is (shared: the load average
is printed before and after).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def simulate(n: int, folder: Path) -> list[Path]:
    from o3dbody.testing.simulate import simulate_scan, variant_config, write_scan
    from tools.makehuman import list_bodies, load_body

    names = [b for b in list_bodies() if not b.startswith("c_")]  # adults: 230-300 k points
    folder.mkdir(parents=True, exist_ok=True)
    paths, counts, cache = [], [], {}
    for i in range(n):
        body = names[i % len(names)]
        if body not in cache:
            cache = {body: load_body(body)}
        v, t, _ = cache[body]
        scan = simulate_scan(v, t, variant_config("booth", 1000 + i))
        p = folder / f"scan{i:03d}_{body}.ply"
        write_scan(p, scan, sidecar=False)
        paths.append(p)
        counts.append(len(scan.points))
    print(f"scans: {n}, points {min(counts)}..{max(counts)} "
          f"(mean {statistics.mean(counts):.0f})", flush=True)
    return paths


CPU = {}


def timed(cmd: list[str]) -> tuple[float, float, int]:
    """(wall seconds, peak RSS MB of its largest process, exit code) of a
    command; its CPU seconds (its processes' user + system) in CPU[cmd]."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    CPU[tuple(cmd)] = usage.ru_utime + usage.ru_stime
    return wall, usage.ru_maxrss / 1024.0, p.returncode


def load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def run_table(seq: Path, paths: list[Path], codes: dict) -> Path:
    """results.csv of the ``run`` folders, as the batch writes its own."""
    from o3dbody.batch.inputs import unique_stems
    from o3dbody.batch.results import write_results

    entries = []
    for p, stem in zip(paths, unique_stems(paths)):
        body = seq / stem / "body.json"
        doc = json.loads(body.read_text()) if body.is_file() else None
        code = codes[stem]
        entries.append(({"stem": stem, "input": str(p.resolve()),
                         "status": "ok" if code == 0 else "failed", "exit_code": code}, doc))
    write_results(seq, entries)
    return seq / "results.csv"


def compare_docs(a: Path, b: Path, stems) -> list[str]:
    bad = []
    for s in stems:
        fa, fb = a / s / "body.json", b / s / "body.json"
        if fa.is_file() != fb.is_file():
            bad.append(f"{s}: body.json in one only")
            continue
        if fa.is_file():
            da, db = json.loads(fa.read_text()), json.loads(fb.read_text())
            da.pop("timings", None), db.pop("timings", None)
            if da != db:
                bad.append(f"{s}: body.json differs")
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=40, help="scans (default 40)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work", help="working folder (default: a temporary one, removed)")
    ap.add_argument("--scans", help="take the first N scans of this folder (an earlier run's "
                                    "WORK/scans) instead of simulating them")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args(argv)
    from o3dbody.batch.inputs import unique_stems
    from o3dbody.batch.manifest import read_manifest

    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="bench_batch-"))
    py = sys.executable
    fig = {"n": a.n, "jobs": a.jobs, "load_before": load()}
    print(f"load average before: {fig['load_before']}", flush=True)
    try:
        t0 = time.perf_counter()
        if a.scans:
            (work / "scans").mkdir(parents=True, exist_ok=True)
            paths = []
            for p in sorted(Path(a.scans).glob("*.ply"))[:a.n]:
                shutil.copy(p, work / "scans" / p.name)
                paths.append(work / "scans" / p.name)
            assert len(paths) == a.n, f"{a.scans} holds fewer than {a.n} scans"
        else:
            paths = simulate(a.n, work / "scans")
        fig["simulate_s"] = time.perf_counter() - t0
        stems = unique_stems(paths)

        imp = [timed([py, "-c", "import o3dbody, open3d, o3dbody.pipeline"])[0]
               for _ in range(3)]
        fig["import_s"] = statistics.median(imp)
        print(f"import o3dbody + open3d: {fig['import_s']:.2f} s (median of 3)", flush=True)

        seq = work / "seq"
        walls, peaks, codes, cpus = [], [], {}, []
        for p, stem in zip(paths, stems):
            cmd = [py, "-m", "o3dbody", "run", str(p), "--out", str(seq / stem), "--quiet"]
            w, m, c = timed(cmd)
            cpus.append(CPU[tuple(cmd)])
            walls.append(w)
            peaks.append(m)
            codes[stem] = c
        fig.update(seq_sum_s=sum(walls), seq_mean_s=statistics.mean(walls),
                   seq_cpu_sum_s=sum(cpus), seq_cpu_mean_s=statistics.mean(cpus),
                   seq_peak_mb=max(peaks), seq_failed=sum(c != 0 for c in codes.values()))
        print(f"sequential run: {a.n} processes, sum {sum(walls):.1f} s, "
              f"{statistics.mean(walls):.2f} s per body (CPU {statistics.mean(cpus):.2f} s), "
              f"peak {max(peaks):.0f} MB, "
              f"{fig['seq_failed']} failed", flush=True)

        for jobs in dict.fromkeys((a.jobs, 1)):
            out = work / f"batch{jobs}"
            cmd = [py, "-m", "o3dbody", "batch", str(work / "scans"), "--out", str(out),
                   "--jobs", str(jobs), "--quiet"]
            w, m, c = timed(cmd)
            rows = read_manifest(out / "manifest.csv")
            secs = [r.seconds for r in rows if r.status == "ok"]
            cpu_body = [r.cpu_seconds for r in rows if r.status == "ok"]
            by_worker = {}
            for r in rows:
                by_worker.setdefault(r.worker, []).append(r.peak_mb)
            fig[f"batch{jobs}"] = {
                "wall_s": w, "exit": c, "tree_peak_mb": m,
                "body_mean_s": statistics.mean(secs) if secs else None,
                "body_cpu_mean_s": statistics.mean(cpu_body) if cpu_body else None,
                "command_cpu_s": CPU[tuple(cmd)],
                "body_sum_s": sum(r.seconds for r in rows),
                "worker_peak_mb": {k: max(v) for k, v in by_worker.items()},
                "failed": sum(r.status != "ok" for r in rows)}
            f = fig[f"batch{jobs}"]
            print(f"batch --jobs {jobs}: {w:.1f} s wall (CPU {f['command_cpu_s']:.1f} s), "
                  f"{f['body_mean_s']:.2f} s per body on a worker (CPU "
                  f"{f['body_cpu_mean_s']:.2f} s), peak per worker "
                  f"{', '.join(f'{v:.0f}' for v in f['worker_peak_mb'].values())} MB, "
                  f"largest process of the command {m:.0f} MB, {f['failed']} failed", flush=True)

        b = fig[f"batch{a.jobs}"]
        fig["ratio"] = b["wall_s"] / fig["seq_sum_s"]
        mine = (work / f"batch{a.jobs}" / "results.csv").read_bytes()
        theirs = run_table(seq, paths, codes).read_bytes()
        fig["results_identical"] = mine == theirs
        fig["body_json_differences"] = compare_docs(work / f"batch{a.jobs}", seq, stems)
        if a.jobs != 1:
            fig["speedup_1_to_jobs"] = fig["batch1"]["wall_s"] / b["wall_s"]
        fig["load_after"] = load()

        t_body = fig["batch1"]["body_mean_s"]
        c_body = fig["batch1"]["body_cpu_mean_s"]
        est = 10_000 * t_body / 32
        fig["estimate_10k_32_h"] = est / 3600
        print()
        print(f"batch --jobs {a.jobs} / sum of sequential runs: {fig['ratio']:.3f} "
              f"(target <= 0.45); CPU: {b['command_cpu_s']:.1f} s / {fig['seq_cpu_sum_s']:.1f} s "
              f"= {b['command_cpu_s'] / fig['seq_cpu_sum_s']:.3f}")
        print(f"per body: {fig['seq_mean_s']:.2f} s as its own process (import included), "
              f"{t_body:.2f} s on a warm worker (--jobs 1), import alone {fig['import_s']:.2f} s; "
              f"CPU {fig['seq_cpu_mean_s']:.2f} s vs {c_body:.2f} s")
        if "speedup_1_to_jobs" in fig:
            print(f"1 -> {a.jobs} workers: {fig['batch1']['wall_s']:.1f} s -> {b['wall_s']:.1f} s "
                  f"(x{fig['speedup_1_to_jobs']:.2f})")
        print(f"results.csv identical to the runs': {fig['results_identical']}; body.json "
              f"differences (timings aside): {len(fig['body_json_differences'])}")
        for d in fig["body_json_differences"][:10]:
            print(f"   {d}")
        print(f"10 000 bodies on 32 workers (paper): 10000 x {c_body:.2f} s CPU / 32 = "
              f"{10_000 * c_body / 32 / 3600:.2f} h on 32 free cores (at this machine's wall "
              f"per body, {t_body:.2f} s: {est / 3600:.2f} h), plus worker start-up "
              f"({fig['import_s']:.1f} s once per worker) and the scheduler's few ms per task")
        print(f"load average after: {fig['load_after']}")
        if a.json:
            Path(a.json).write_text(json.dumps(fig, indent=1, default=str))
    finally:
        if not a.work:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
