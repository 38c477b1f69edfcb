"""Same input, same answer: body.json byte-identical apart from `timings`
over repeated runs, with one and with two threads (Open3D's OpenMP and BLAS
threads), for a mesh and a heavy-noise raw scan."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from o3dbody.testing.simulate import random_config, simulate_scan, write_scan
from tools.makehuman import load_body

from .conftest import ROOT


def _run(inp, out, threads: int) -> str:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS=str(threads))
    r = subprocess.run([sys.executable, "-m", "o3dbody", "run", str(inp), "--out", str(out),
                        "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "body.json").read_text())
    doc.pop("timings")
    return json.dumps(doc)


@pytest.fixture(scope="module")
def noisy_scan(tmp_path_factory):
    v, t, _ = load_body("f_avg")
    base = random_config(31)
    cfg = random_config(31, noise_a=3 * base.noise_a, noise_b=3 * base.noise_b,
                        outlier_fraction=0.03, missing_sensors=(1,))
    path = tmp_path_factory.mktemp("noisy") / "noisy.ply"
    write_scan(path, simulate_scan(v, t, cfg), sidecar=False)
    return path


@pytest.mark.parametrize("kind", ["mesh", "noisy scan"])
def test_same_answer_every_run_any_thread_count(kind, noisy_scan, tmp_path):
    inp = ROOT / "data" / "bodies" / "m_avg.ply" if kind == "mesh" else noisy_scan
    docs = {_run(inp, tmp_path / f"r{i}", threads) for i, threads in enumerate((1, 2, 2))}
    assert len(docs) == 1
