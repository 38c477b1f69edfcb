"""`o3dbody batch --scheduler` against a real cluster of separate processes:
`dask scheduler` and two `dask worker` (one thread each) on localhost,
driven through the command line as a user would: inputs as bytes through
Dask, then in place with a progress bar on a (pseudo-)terminal."""

from __future__ import annotations

import fcntl
import json
import os
import pty
import shutil
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest

from o3dbody.batch.manifest import MANIFEST, read_manifest
from o3dbody.batch.results import read_results

ROOT = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).parent / "dask"
BODIES = ("c_boy_9y", "c_girl_8y")
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
       "MKL_NUM_THREADS": "1", "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """The address of a scheduler with two workers, all separate processes."""
    if not DASK.is_file():
        pytest.skip(f"{DASK} missing")
    d = tmp_path_factory.mktemp("dask")
    sfile = d / "scheduler.json"
    log = open(d / "cluster.log", "w")
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sfile)],
                              env=ENV, stdout=log, stderr=subprocess.STDOUT)]
    try:
        t0 = time.monotonic()
        while not (sfile.is_file() and sfile.stat().st_size):
            assert time.monotonic() - t0 < 60, (d / "cluster.log").read_text()
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        for i in range(2):
            procs.append(subprocess.Popen(
                [str(DASK), "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{i}",
                 "--local-directory", str(d / f"w{i}")],
                env=ENV, stdout=log, stderr=subprocess.STDOUT))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        yield address
    finally:
        _stop(procs)
        log.close()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("scans")
    for b in BODIES:
        shutil.copy(ROOT / "data" / "bodies" / f"{b}.ply", d / f"{b}.ply")
    return d


def _cli(*args, **kw):
    if "stderr" not in kw:
        kw["capture_output"] = True
    return subprocess.run([sys.executable, "-m", "o3dbody", *map(str, args)], env=ENV,
                          text=True, timeout=300, **kw)


def test_batch_on_a_running_cluster_with_bytes(scheduler, inputs, tmp_path):
    out = tmp_path / "out"
    p = _cli("batch", inputs, "--out", out, "--scheduler", scheduler, "--transfer", "bytes",
             "--report")
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""  # no bar: stderr is not a terminal
    (line,) = p.stdout.splitlines()
    assert line.startswith("o3dbody batch: 2 ok, 0 failed in ") and str(out) in line
    rows = read_manifest(out / MANIFEST)
    assert [r.status for r in rows] == ["ok", "ok"]
    assert len({r.worker for r in rows}) == 2  # both external workers ran one
    for b in BODIES:
        doc = json.loads((out / b / "body.json").read_text())
        assert doc["input_path"] == str((inputs / f"{b}.ply").resolve())
        for name in doc["files"].values():
            assert (out / b / name).stat().st_size > 0
        for view in ("front", "side"):  # rendered on the external workers
            assert (out / "report" / "thumbs" / f"{b}_{view}.png").stat().st_size > 1000
    table = read_results(out / "results.csv")
    assert [r["stem"] for r in table] == list(BODIES)
    # --resume: nothing to do, no cluster needed
    p = _cli("batch", inputs, "--out", out, "--scheduler", "tcp://127.0.0.1:9", "--resume")
    assert p.returncode == 0, p.stderr
    assert "0 failed, 2 skipped (done before)" in p.stdout


def test_progress_bar_on_a_terminal(scheduler, inputs, tmp_path):
    """stderr a terminal: tqdm's bar with the counts; stdout the summary."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    chunks = []
    try:
        p = subprocess.Popen([sys.executable, "-m", "o3dbody", "batch",
                              str(inputs / f"{BODIES[0]}.ply"), "--out", str(tmp_path / "o"),
                              "--scheduler", scheduler], env=ENV, stderr=slave,
                             stdout=subprocess.PIPE, text=True)
        os.close(slave)
        slave = None
        while True:  # read the terminal while the command runs
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the command closed its terminal
                break
            if not data:
                break
            chunks.append(data)
        stdout = p.stdout.read()
        p.wait(timeout=300)
    finally:
        if slave is not None:
            os.close(slave)
        os.close(master)
    screen = b"".join(chunks).decode(errors="replace")
    assert p.returncode == 0, screen
    assert "o3dbody batch" in screen and "1/1" in screen and "ok=1" in screen, screen
    assert "body/s" in screen or "s/body" in screen, screen
    assert stdout.startswith("o3dbody batch: 1 ok, 0 failed")
