"""`o3dbody batch` on a real Dask LocalCluster, and `o3dbody run A B C`.

One LocalCluster of two worker processes (module fixture) runs every batch
here: two bundled bodies and a broken file; then --resume; then a body past
its timeout and a body whose worker is killed under it (SIGKILL, twice).
The batch's outputs are compared with `o3dbody run` of the same inputs.
A real `dask scheduler` and two `dask worker` processes: tests/test_batch_cluster.py.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody.batch import engine
from o3dbody.batch.inputs import collect_inputs, unique_stems
from o3dbody.batch.manifest import (COLUMNS, MANIFEST, Row, append_row, options_key,
                                    read_manifest)
from o3dbody.batch.report import failure_groups, thumb_path
from o3dbody.batch.results import (CONTRACT_JOINTS, CONTRACT_LANDMARKS, columns_for,
                                   read_results, table_of_folders, write_results)
from o3dbody.cli import main
from o3dbody.errors import InputError
from o3dbody.sweep.layout import DEFAULT_RESOLUTION

ROOT = Path(__file__).resolve().parent.parent
BODIES = ("c_boy_9y", "c_girl_8y")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("scans")
    for b in BODIES:
        src = ROOT / "data" / "bodies" / f"{b}.ply"
        if not src.is_file():
            pytest.skip(f"{src} missing")
        shutil.copy(src, d / src.name)
    (d / "broken.ply").write_bytes(b"this is not a PLY file\n")
    (d / "notes.txt").write_text("not a body: no body extension, not picked from a folder\n")
    return d


@pytest.fixture(scope="module")
def client():
    from distributed import Client

    cluster = engine.local_cluster(2)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def first(inputs, client, tmp_path_factory):
    """The first batch: the folder, with the report; the run's starts."""
    out = tmp_path_factory.mktemp("batch") / "out"
    starts = []
    summary = engine.run_batch([inputs], out, client=client, report=True,
                               on_start=lambda *a: starts.append(a))
    return out, summary, starts


@pytest.fixture(scope="module")
def runs(inputs, tmp_path_factory):
    """`o3dbody run A B C --out DIR` of the same inputs, in one process."""
    out = tmp_path_factory.mktemp("runs")
    args = [str(inputs / f"{BODIES[0]}.ply"), str(inputs / "broken.ply")]
    code = main(["run", *args, "--out", str(out), "--quiet"])
    return out, code


# --------------------------------------------------------------------------
# inputs, stems, manifest, table: the pieces


def test_stems_are_unique_and_stable():
    paths = [Path("/s/a/scan.ply"), Path("/s/a/scan.obj"), Path("/s/b/scan.ply"),
             Path("/s/c/body.ply")]
    got = unique_stems(paths)
    assert got == ["a_scan_ply", "a_scan_obj", "b_scan", "body"]
    assert unique_stems(paths[::-1]) == got[::-1]  # order-independent
    assert unique_stems([Path("/x/a/s.ply"), Path("/y/a/s.ply")]) == ["x_a_s", "y_a_s"]


def test_inputs_from_folders_globs_and_files(inputs, tmp_path):
    got = collect_inputs([inputs])
    assert [p.name for p in got] == ["broken.ply", "c_boy_9y.ply", "c_girl_8y.ply"]
    assert collect_inputs([str(inputs / "c_*.ply"), inputs / "c_boy_9y.ply"]) == got[1:]
    assert collect_inputs([inputs / "notes.txt"]) == [(inputs / "notes.txt").resolve()]
    with pytest.raises(InputError, match="does not exist"):
        collect_inputs([tmp_path / "nope.ply"])
    with pytest.raises(InputError, match="matches no body"):
        collect_inputs([str(tmp_path / "*.ply")])
    with pytest.raises(InputError, match="holds no body"):
        collect_inputs([tmp_path])


def test_manifest_survives_a_torn_last_line(tmp_path):
    path = tmp_path / MANIFEST
    row = Row(input="/a b/x.ply", sha256="ab" * 32, stem="x", status="failed", exit_code=5,
              message="two\nlines, \"quoted\"", seconds=1.23456, cpu_seconds=1.0, peak_mb=321.0,
              version="0.1.0",
              options=options_key({"up": "auto", "resolution": 32}))
    append_row(path, row)
    append_row(path, row)
    with open(path, "a") as fh:
        fh.write("/c.ply,deadbeef,c,ok,0,,1.0")  # a kill in mid-write
    rows = read_manifest(path)
    assert len(rows) == 2
    assert rows[0].message == 'two lines, "quoted"' and rows[0].exit_code == 5
    assert rows[0].options == "resolution=32;up=auto"
    assert path.read_text().splitlines()[0] == ",".join(COLUMNS)


def test_column_order_rule(tmp_path):
    a = {"units": "mm", "frame": {"up": [0, 0, 1], "front": [0, -1, 0], "left": [1, 0, 0]},
         "landmarks": {"zz_extra": {"position": [1, 2, 3], "confidence": 0.5},
                       "crotch": {"position": [4, 5, 6], "confidence": 0.9}},
         "joints": {"pelvis": [7, 8, 9]},
         "measurements": {"stature": 1700.0, "waist_girth": 800.5, "arm": {"left": 600.0}}}
    b = {"units": "mm", "landmarks": {}, "joints": {},
         "measurements": {"stature": 1600.0, "ankle_girth": 200.0}}
    cols = columns_for([a, b, None])
    assert cols == columns_for([b, a])  # the bodies' order does not matter
    lm = [c for c in cols if c.startswith("landmark_")]
    assert lm[:4] == [f"landmark_{CONTRACT_LANDMARKS[0]}_{c}" for c in ("x", "y", "z",
                                                                         "confidence")]
    assert lm[-4] == "landmark_zz_extra_x"  # other names after the contract's
    jt = [c for c in cols if c.startswith("joint_")]
    assert len(jt) == 3 * len(CONTRACT_JOINTS)
    assert cols.index("stature") < cols.index(lm[0])
    assert cols[-3:] == ["ankle_girth", "arm.left", "waist_girth"]  # sorted, nested flattened
    write_results(tmp_path, [({"stem": "a", "input": "/a", "status": "ok", "exit_code": 0}, a),
                             ({"stem": "f", "input": "/f", "status": "failed",
                               "exit_code": 5}, None)])
    rows = read_results(tmp_path / "results.csv")
    assert rows[0]["landmark_crotch_y"] == "5" and rows[0]["arm.left"] == "600.0"
    assert rows[0]["missing"] == "" and rows[0]["min_confidence"] == "0.5"
    assert rows[1]["status"] == "failed" and rows[1]["stature"] == ""


# --------------------------------------------------------------------------
# a batch on a LocalCluster


def test_batch_writes_each_body_and_one_row_each(first, inputs):
    out, summary, starts = first
    rows = {r.stem: r for r in read_manifest(out / MANIFEST)}
    assert set(rows) == {"broken", *BODIES}
    assert rows["broken"].status == "failed" and rows["broken"].exit_code == 3
    assert "not a PLY file" in rows["broken"].message
    for b in BODIES:
        r = rows[b]
        assert (r.status, r.exit_code, r.attempts) == ("ok", 0, 1), r
        assert 0 < r.seconds < 60 and 0 < r.cpu_seconds < 60 and 100 < r.peak_mb < 2000
        assert r.input == str((inputs / f"{b}.ply").resolve())
        doc = json.loads((out / b / "body.json").read_text())
        for name in doc["files"].values():
            assert (out / b / name).is_file()
        assert doc["input_path"] == r.input
    # both workers took part (one thread each: two bodies ran side by side)
    assert len({w for _, w, _, _ in starts}) == 2
    assert not summary.all_ok and summary.count("ok") == 2
    assert "2 ok, 1 failed" in summary.line()


def test_batch_equals_run_of_each_body(first, runs):
    out, _, _ = first
    run_out, code = runs
    assert code == 3  # the broken input's exit code; the others were written
    for b in BODIES[:1]:
        mine = json.loads((out / b / "body.json").read_text())
        theirs = json.loads((run_out / b / "body.json").read_text())
        mine.pop("timings"), theirs.pop("timings")
        assert mine == theirs, b
        for name in ("skeleton.ply", "sweep.ply"):
            assert (out / b / name).read_bytes() == (run_out / b / name).read_bytes()
    # results.csv: the batch's rows equal the table made from the run folders
    batch = {r["stem"]: r for r in read_results(out / "results.csv")}
    write_results(run_out, table_of_folders([run_out / BODIES[0]]))
    (r,) = read_results(run_out / "results.csv")
    assert list(r) == [c for c in batch[r["stem"]] if c in r]
    assert {k: v for k, v in batch[r["stem"]].items() if k in r} == r
    assert not any(batch[r["stem"]][k] for k in set(batch[r["stem"]]) - set(r))
    assert batch["broken"]["status"] == "failed" and batch["broken"]["exit_code"] == "3"
    assert float(batch["c_boy_9y"]["stature"]) > 1.0


def test_report_has_table_thumbnails_histograms_and_failures(first):
    out, summary, _ = first
    index = out / "report" / "index.html"
    text = index.read_text()
    assert "sortable" in text and "<script>" in text
    for b in BODIES:
        for view in ("front", "side"):
            p = thumb_path(out, b, view)
            img = np.asarray(o3d.io.read_image(str(p)))
            assert img.shape == (260, 200, 3)
            assert (img != 255).any(axis=2).mean() > 0.03  # a body was drawn
            assert f"thumbs/{p.name}" in text
    assert (out / "report" / "plots" / "stature.png").is_file()
    assert (out / "report" / "plots" / "seconds.png").is_file()
    groups = failure_groups(summary.rows)
    assert [(s, c, stems) for s, c, _, stems in groups] == [("failed", 3, ["broken"])]
    assert "not a PLY file" in text


def test_resume_skips_done_bodies_and_reruns_changed_ones(first, inputs, client):
    out, _, _ = first
    started = []
    s = engine.run_batch([inputs], out, client=client, resume=True,
                         on_start=lambda stem, *a: started.append(stem))
    assert started == ["broken"]  # failures rerun, ok bodies skipped
    assert set(s.skipped) == set(BODIES)
    assert s.count("ok") == 2  # the skipped ones' rows come from the manifest
    assert "2 skipped" in s.line()
    # other options: nothing is done with them; without --resume: everything runs
    paths = collect_inputs([inputs])
    opts = {"up": "auto", "front": "auto", "units": "auto", "resolution": DEFAULT_RESOLUTION,
            "strict": False}
    assert len(engine.plan(paths, out, opts, resume=True)[1]) == 1
    assert len(engine.plan(paths, out, {**opts, "resolution": 8}, resume=True)[1]) == 3
    assert len(engine.plan(paths, out, opts, resume=False)[1]) == 3
    # same geometry, other bytes (ASCII PLY): it runs again
    m = o3d.io.read_triangle_mesh(str(inputs / "c_boy_9y.ply"))
    o3d.io.write_triangle_mesh(str(inputs / "c_boy_9y.ply"), m, write_ascii=True)
    started.clear()
    s = engine.run_batch([inputs], out, client=client, resume=True,
                         on_start=lambda stem, *a: started.append(stem))
    assert sorted(started) == ["broken", "c_boy_9y"]
    assert s.skipped == ("c_girl_8y",) and s.count("ok") == 2
    rows = list(csv.DictReader(open(out / MANIFEST)))
    assert len(rows) == 3 + 1 + 2  # appended, never rewritten


def test_timeout_and_killed_worker_do_not_stop_the_batch(inputs, client, tmp_path):
    """A body past --timeout is abandoned (its worker restarted); a body
    whose worker is SIGKILLed each time it starts is retried once, then
    reported; the broken file still gets its own row; the cluster is whole
    afterwards."""
    # Slow for certain: a dense cloud (1.5 M points) takes several seconds
    # to clean even on an idle machine; a body mesh can finish inside the
    # 0.8 s before its start message has been read.
    from o3dbody.geometry.sampling import sample_surface
    from tools.makehuman import read_ply

    pts, _ = sample_surface(*read_ply(inputs / "c_girl_8y.ply"), 1_500_000, seed=1)
    slow = tmp_path / "slow.ply"
    assert o3d.io.write_point_cloud(str(slow), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(pts)))
    victim = tmp_path / "victim.ply"
    shutil.copy(inputs / "c_boy_9y.ply", victim)
    shutil.copy(inputs / "broken.ply", tmp_path / "broken.ply")
    killed = []

    def on_start(stem, worker, pid, attempt):
        if stem == "victim":
            killed.append((worker, attempt))
            os.kill(pid, signal.SIGKILL)

    out = tmp_path / "out"
    s = engine.run_batch([tmp_path / "*.ply"], out, client=client, timeout=0.8,
                         on_start=on_start)
    rows = {r.stem: r for r in s.rows}
    assert rows["broken"].status == "failed" and rows["broken"].exit_code == 3
    assert rows["slow"].status == "timeout" and rows["slow"].exit_code == engine.TIMEOUT_EXIT
    assert "abandoned after 0.8 s" in rows["slow"].message
    assert not (out / "slow" / "body.json").exists()
    assert rows["victim"].status == "died" and rows["victim"].exit_code == engine.DIED_EXIT
    assert rows["victim"].attempts == 2 and len(killed) == 2
    assert killed[0][0] != killed[1][0]  # the retry ran on another (restarted) worker
    assert not (out / "slow" / "body.json").exists()
    assert not (out / "victim" / "body.json").exists()
    assert "1 timeout, 1 died" in s.line()
    client.wait_for_workers(2, timeout=180)  # restarts import o3dbody: slow on a busy machine
    assert len(client.scheduler_info()["workers"]) == 2


def test_cli_errors_are_one_line(tmp_path, capsys):
    for argv, code, text in [
            (["batch", tmp_path / "nope.ply", "--out", tmp_path / "o"], 3, "does not exist"),
            (["batch", tmp_path, "--out", tmp_path / "o", "--memory-limit", "lots"], 2,
             "--memory-limit")]:
        if code == 2:  # usage: argparse's exit
            with pytest.raises(SystemExit) as exc:
                main([str(a) for a in argv])
            assert exc.value.code == 2
        else:
            assert main([str(a) for a in argv]) == code
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and text in lines[0] and "Traceback" not in err, err
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        engine.run_batch([ROOT / "data" / "demo"], tmp_path / "o", scheduler="tcp://127.0.0.1:9",
                         connect_timeout=1)


def test_run_shows_its_stage_on_a_terminal_line():
    """process(progress=...) names each stage as it starts; StageLine
    rewrites one terminal line with it and wipes it at the end."""
    import io

    from o3dbody import process
    from o3dbody.batch.progress import StageLine

    seen = []
    process(ROOT / "data" / "bodies" / f"{BODIES[0]}.ply", progress=seen.append)
    assert seen == ["intake", "features", "wireframe", "sweep", "measure"]
    buf = io.StringIO()
    line = StageLine("x.ply", buf)
    for s in seen:
        line(s)
    line.clear()
    text = buf.getvalue()
    assert text.count("\r\x1b[K") == len(seen) + 1 and "\n" not in text
    assert "o3dbody: x.ply: feature points and joints ..." in text
