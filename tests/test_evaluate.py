"""The evaluation tool: compare / summarize / format_table and the CLI."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from o3dbody.testing import evaluate as ev

ROOT = Path(__file__).resolve().parent.parent

PAPER = {"up": [0.0, 1.0, 0.0], "front": [0.0, 0.0, 1.0], "left": [1.0, 0.0, 0.0]}

# A plausible paper-frame truth (metres).
TRUTH_M = {
    "schema": "o3dbody.truth/1",
    "units": "m",
    "frame": PAPER,
    "stature": 1.70,
    "joints": {
        "neck": [0.0, 1.45, -0.02],
        "shoulder_left": [0.18, 1.40, -0.01], "shoulder_right": [-0.18, 1.40, -0.01],
        "elbow_left": [0.30, 1.12, -0.03], "elbow_right": [-0.30, 1.12, -0.03],
        "knee_left": [0.10, 0.48, 0.01], "knee_right": [-0.10, 0.48, 0.01],
    },
    "landmarks": {
        "calvaria": [0.0, 1.70, 0.02],
        "armpit_left": [0.15, 1.26, 0.0], "armpit_right": [-0.15, 1.26, 0.0],
        "crotch": [0.0, 0.80, 0.0],
        "no_such_gap": None,  # absent on this body: never scored
    },
}


def rotation(seed: int) -> np.ndarray:
    """A random proper rotation (3, 3)."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def to_frame(truth: dict, rot: np.ndarray, scale: float, offset, units: str) -> dict:
    """Truth expressed in another frame and unit: p' = scale R p + offset."""
    off = np.asarray(offset, float)
    out = copy.deepcopy(truth)
    out["units"] = units
    out["frame"] = {k: (rot @ np.asarray(v)).tolist() for k, v in truth["frame"].items()}
    out["stature"] = truth["stature"] * scale
    for sec in ("joints", "landmarks"):
        out[sec] = {n: None if p is None else (scale * rot @ np.asarray(p) + off).tolist()
                    for n, p in truth[sec].items()}
    return out


def body_json_from(truth: dict) -> dict:
    """A perfect body.json for a truth (same frame, units, points)."""
    return {
        "schema": "o3dbody.body/1",
        "units": truth["units"],
        "frame": copy.deepcopy(truth["frame"]),
        "landmarks": {n: {"position": list(p), "class": "I", "confidence": 0.9}
                      for n, p in truth["landmarks"].items() if p is not None},
        "joints": {n: list(p) for n, p in truth["joints"].items()},
        "measurements": {"stature": truth["stature"]},
        "missing": {},
        "timings": {"read": 0.1, "clean": 0.2},
    }


@pytest.fixture()
def truth_mm():
    # millimetres, a tilted frame, a large offset: nothing axis-aligned
    return to_frame(TRUTH_M, rotation(7), 1000.0, [1234.5, -876.0, 432.1], "mm")


# --------------------------------------------------------------------------
# compare

def test_perfect_result_scores_zero(truth_mm):
    rec = ev.compare(body_json_from(truth_mm), truth_mm)
    assert not rec["failed"] and rec["missing"] == []
    assert rec["units"] == {"result": "mm", "truth": "mm", "ok": True}
    assert rec["frame"]["up_deg"] == pytest.approx(0.0, abs=1e-5)
    assert rec["frame"]["front_deg"] == pytest.approx(0.0, abs=1e-5)
    assert rec["frame"]["left_ok"] is True
    assert rec["stature"]["error_mm"] == pytest.approx(0.0, abs=1e-9)
    assert rec["stature"]["truth_mm"] == pytest.approx(1700.0)
    assert set(rec["joints"]) == set(TRUTH_M["joints"])
    assert set(rec["landmarks"]) == {"calvaria", "armpit_left", "armpit_right", "crotch"}
    assert max(rec["joints"].values()) == pytest.approx(0.0, abs=1e-6)


def test_joint_moved_12mm_in_rotated_mm_frame(truth_mm):
    doc = body_json_from(truth_mm)
    d = np.random.default_rng(3).normal(size=3)
    d *= 12.0 / np.linalg.norm(d)
    doc["joints"]["elbow_left"] = (np.asarray(doc["joints"]["elbow_left"]) + d).tolist()
    rec = ev.compare(doc, truth_mm)
    assert rec["joints"]["elbow_left"] == pytest.approx(12.0, abs=1e-6)
    others = [e for n, e in rec["joints"].items() if n != "elbow_left"]
    assert max(others) == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("units, scale", [("m", 1.0), ("cm", 100.0), ("mm", 1000.0)])
def test_errors_are_millimetres_whatever_the_units(units, scale):
    truth = to_frame(TRUTH_M, rotation(11), scale, [0.5 * scale, 0.0, -2.0 * scale], units)
    doc = body_json_from(truth)
    # 12 mm along the frame's up, in the truth's units
    up = np.asarray(truth["frame"]["up"])
    doc["landmarks"]["crotch"]["position"] = (
        np.asarray(doc["landmarks"]["crotch"]["position"]) + up * 0.012 * scale).tolist()
    doc["measurements"]["stature"] = truth["stature"] - 0.005 * scale
    rec = ev.compare(doc, truth)
    assert rec["landmarks"]["crotch"] == pytest.approx(12.0, abs=1e-6)
    assert rec["stature"]["error_mm"] == pytest.approx(-5.0, abs=1e-6)


def test_flipped_front_is_180_degrees_and_left_swapped(truth_mm):
    doc = body_json_from(truth_mm)
    doc["frame"]["front"] = [-x for x in doc["frame"]["front"]]
    doc["frame"]["left"] = [-x for x in doc["frame"]["left"]]
    rec = ev.compare(doc, truth_mm)
    assert rec["frame"]["front_deg"] == pytest.approx(180.0, abs=1e-4)
    assert rec["frame"]["left_deg"] == pytest.approx(180.0, abs=1e-4)
    assert rec["frame"]["up_deg"] == pytest.approx(0.0, abs=1e-4)
    assert rec["frame"]["left_ok"] is False


def test_small_tilt_angle(truth_mm):
    doc = body_json_from(truth_mm)
    up, front = np.asarray(doc["frame"]["up"]), np.asarray(doc["frame"]["front"])
    a = math.radians(3.0)
    doc["frame"]["up"] = (math.cos(a) * up + math.sin(a) * front).tolist()
    rec = ev.compare(doc, truth_mm)
    assert rec["frame"]["up_deg"] == pytest.approx(3.0, abs=1e-6)


def test_wrong_units_flagged_geometry_still_scored(truth_mm):
    doc = body_json_from(truth_mm)
    doc["units"] = "cm"
    rec = ev.compare(doc, truth_mm)
    assert rec["units"]["ok"] is False and rec["units"]["result"] == "cm"
    assert max(rec["joints"].values()) == pytest.approx(0.0, abs=1e-6)


def test_missing_points_listed_with_reasons(truth_mm):
    doc = body_json_from(truth_mm)
    del doc["landmarks"]["armpit_left"]
    del doc["joints"]["neck"]
    doc["missing"] = {"armpit_left": "no gap between arm and torso",
                      "joint:neck": "its section was not found"}
    rec = ev.compare(doc, truth_mm)
    assert rec["missing"] == ["joints/neck", "landmarks/armpit_left"]
    assert rec["landmarks"]["armpit_left"] is None and rec["joints"]["neck"] is None
    assert rec["missing_reasons"] == {"landmarks/armpit_left": "no gap between arm and torso",
                                      "joints/neck": "its section was not found"}
    # a truth landmark that does not exist on the body is not "missing"
    assert "no_such_gap" not in rec["landmarks"]


def test_unfound_position_none_counts_missing(truth_mm):
    doc = body_json_from(truth_mm)
    doc["landmarks"]["crotch"]["position"] = None
    assert ev.compare(doc, truth_mm)["missing"] == ["landmarks/crotch"]


def test_failed_run_everything_missing(truth_mm):
    rec = ev.compare(None, truth_mm, error="NotHumanError: nope")
    assert rec["failed"] and rec["error"] == "NotHumanError: nope"
    assert len(rec["missing"]) == len(TRUTH_M["joints"]) + 4
    assert rec["units"]["ok"] is None and rec["frame"]["up_deg"] is None
    assert rec["stature"]["error_mm"] is None


def test_bad_truth_units_raise(truth_mm):
    truth_mm["units"] = "inch"
    with pytest.raises(ValueError, match="units"):
        ev.compare(body_json_from(truth_mm), truth_mm)


# --------------------------------------------------------------------------
# summarize

def test_describe_known_numbers():
    s = ev.describe(range(1, 11), missing=2, tolerance=5.0)
    assert s["count"] == 10 and s["missing"] == 2
    assert s["median"] == pytest.approx(5.5)
    assert s["p90"] == pytest.approx(9.1)
    assert s["max"] == pytest.approx(10.0)
    assert s["ok_rate"] == pytest.approx(5 / 12)  # missing ones are failures
    empty = ev.describe([], missing=3, tolerance=5.0)
    assert empty["median"] is None and empty["ok_rate"] == 0.0


def _records(truth):
    """10 mesh runs with elbow_left error 1..10 mm and knee_left error 2x that,
    2 scan runs missing elbow_left, 1 failed scan run."""
    recs = []
    up = np.asarray(truth["frame"]["up"])
    for i in range(1, 11):
        doc = body_json_from(truth)
        for name, err in (("elbow_left", i), ("knee_left", 2 * i)):
            doc["joints"][name] = (np.asarray(doc["joints"][name]) + up * err).tolist()
        doc["measurements"]["stature"] = truth["stature"] + (i if i % 2 else -i)
        r = ev.compare(doc, truth)
        r.update(kind="mesh", body="b1", case=f"mesh{i}", seconds=float(i),
                 timings={"read": 0.1 * i}, peak_rss_mb=100.0 + i)
        recs.append(r)
    for i in range(2):
        doc = body_json_from(truth)
        del doc["joints"]["elbow_left"]
        doc["units"] = "m"
        r = ev.compare(doc, truth)
        r.update(kind="scan", body="b2", case=f"scan{i}", seconds=1.0, timings={},
                 peak_rss_mb=300.0)
        recs.append(r)
    r = ev.compare(None, truth, error="FrameError: no up axis")
    r.update(kind="scan", body="b2", case="scan2", seconds=0.5, timings={}, peak_rss_mb=310.0)
    recs.append(r)
    return recs


def test_summarize_known_numbers(truth_mm):
    summ = ev.summarize(_records(truth_mm), tolerance_mm=5.5)
    assert summ["kinds"] == ["mesh", "scan"]
    mesh, scan, allsp = (summ["splits"][k] for k in ("mesh", "scan", "all"))
    e = mesh["points"]["joints/elbow_left"]
    assert (e["count"], e["missing"]) == (10, 0)
    assert e["median"] == pytest.approx(5.5) and e["p90"] == pytest.approx(9.1)
    assert e["max"] == pytest.approx(10.0) and e["ok_rate"] == pytest.approx(0.5)
    # scan: 2 runs without the elbow, 1 failed run: 3 missing, rate 0
    e = scan["points"]["joints/elbow_left"]
    assert (e["count"], e["missing"], e["ok_rate"]) == (0, 3, 0.0)
    e = allsp["points"]["joints/elbow_left"]
    assert (e["count"], e["missing"]) == (10, 3)
    assert e["ok_rate"] == pytest.approx(5 / 13)
    # group pools elbows, wrists, knees, ankles present in the truth
    g = mesh["groups"]["limb joints"]
    assert g["count"] == 40 and g["missing"] == 0  # 4 limb joints x 10 runs
    assert g["max"] == pytest.approx(20.0)
    assert "gap landmarks" in mesh["groups"]
    # stature: |errors| 1..10
    st = mesh["stature_abs_error_mm"]
    assert st["median"] == pytest.approx(5.5) and st["max"] == pytest.approx(10.0)
    # frame / units tallies; the failed run is not rated, it is missing
    assert scan["runs"] == 3 and scan["failed"] == 1
    assert scan["units_ok"] == {"ok": 0, "n": 2, "missing": 1}
    assert mesh["units_ok"] == {"ok": 10, "n": 10, "missing": 0}
    assert scan["frame"]["up_deg"]["missing"] == 1
    # cost
    assert mesh["seconds"]["median"] == pytest.approx(5.5)
    assert mesh["stage_seconds"]["read"]["max"] == pytest.approx(1.0)
    assert allsp["peak_rss_mb"]["max"] == pytest.approx(310.0)
    assert summ["errors"] == [{"body": "b2", "kind": "scan", "case": "scan2",
                               "error": "FrameError: no up axis"}]
    json.dumps(summ)  # JSON-ready


def test_format_table_text_and_markdown(truth_mm):
    summ = ev.summarize(_records(truth_mm), tolerance_mm=5.5)
    text = ev.format_table(summ)
    assert "Frame, units, stature" in text and "Errors by point (mm)" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("elbow_left"))
    cells = row.split()
    assert cells[1:7] == ["5.5", "9.1", "10.0", "10", "0", "50%"]
    assert cells[7:] == ["-", "-", "-", "0", "3", "0%"]
    assert "armpit_left (lm)" in text
    assert "FrameError: no up axis" in text
    units_row = next(ln for ln in text.splitlines() if ln.startswith("units correct"))
    assert "10/10" in units_row and "0/2 (1 n/a)" in units_row
    md = ev.format_table(summ, markdown=True)
    lines = md.splitlines()
    assert any(ln.startswith("| elbow_left | 5.5 | 9.1 | 10.0 | 10 | 0 | 50% |") for ln in lines)
    assert any(ln.startswith("|:---|---:|") for ln in lines)
    # every table row has the header's column count
    for i, ln in enumerate(lines):
        if ln.startswith("|:---"):
            n = lines[i - 1].count(" | ")
            j = i + 1
            while j < len(lines) and lines[j].startswith("|"):
                assert lines[j].count(" | ") == n, lines[j]
                j += 1


def test_format_table_without_point_truth():
    truth = {"units": "m", "frame": PAPER, "stature": 1.66589}
    doc = {"units": "m", "frame": PAPER, "measurements": {"stature": 1.6668}}
    rec = dict(ev.compare(doc, truth), kind="mesh", body="base", seconds=1.0)
    text = ev.format_table(ev.summarize([rec]))
    assert "(no joint or landmark truth)" in text
    assert "0.9 / 0.9 / 0.9" in text  # stature |error| 0.91 mm


# --------------------------------------------------------------------------
# command line

@pytest.fixture(scope="module")
def cli_body(tmp_path_factory):
    """A body .ply with its truth next to it (data/bodies when there)."""
    from tests.conftest import body_paths

    paths = [p for p in body_paths() if p.with_name(p.stem + ".truth.json").exists()]
    if paths:
        return paths[0]
    import os

    if "O3DBODY_TEST_BODY" not in os.environ:
        pytest.fail("data/bodies/*.ply + .truth.json missing: run python -m tools.make_bodies")
    import shutil

    import open3d as o3d

    src = Path(os.environ["O3DBODY_TEST_BODY"])
    d = tmp_path_factory.mktemp("body")
    ply = d / "body.ply"
    shutil.copy(src, ply)
    v = np.asarray(o3d.io.read_triangle_mesh(str(src)).vertices)
    truth = {"schema": "o3dbody.truth/1", "units": "m", "frame": PAPER,
             "stature": float(v[:, 1].max() - v[:, 1].min()), "joints": {}, "landmarks": {}}
    (d / "body.truth.json").write_text(json.dumps(truth))
    return ply


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "tools.evaluate", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)


def test_cli_end_to_end(cli_body, tmp_path):
    out = tmp_path / "eval.json"
    p = run_cli("--bodies", cli_body, "--scans", 1, "--seed", 4, "--camera", "96x128",
                "--json", out, "--markdown", "--quiet")
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
    assert "| metric |" in p.stdout and "Cost per run" in p.stdout
    doc = json.loads(out.read_text())
    assert doc["schema"] == "o3dbody.eval/1"
    recs = doc["records"]
    assert [r["kind"] for r in recs] == ["mesh", "scan"]
    truth = json.loads(cli_body.with_name(cli_body.stem + ".truth.json").read_text())
    mesh, scan = recs
    # truth scaled to mm for both; the scan's truth is in its own units
    assert mesh["stature"]["truth_mm"] == pytest.approx(truth["stature"] * 1000.0, rel=1e-9)
    assert scan["stature"]["truth_mm"] == pytest.approx(truth["stature"] * 1000.0, rel=1e-9)
    assert scan["units"]["truth"] == scan["config"]["units"]
    assert scan["config"]["resolution"] == [96, 128]
    for r in recs:
        assert r["seconds"] > 0 and r["peak_rss_mb"] > 10
        assert r["failed"] or r["frame"]["up_deg"] is not None
        n_truth = sum(p is not None for p in truth.get("landmarks", {}).values())
        assert len(r["joints"]) + len(r["landmarks"]) == len(truth.get("joints", {})) + n_truth
    s = doc["summary"]["splits"]
    assert s["mesh"]["runs"] == 1 and s["scan"]["runs"] == 1


def test_cli_unknown_body_is_a_tool_error(tmp_path):
    p = run_cli("--bodies", tmp_path / "nobody.ply", "--scans", 0, "--quiet")
    assert p.returncode == 1
    assert p.stderr.count("\n") == 1 and "nobody" in p.stderr
    assert "Traceback" not in p.stderr


def test_cli_bad_usage():
    p = run_cli("--camera", "big", "--quiet")
    assert p.returncode == 2


def test_measurement_truth_stands_on_the_persons_sole():
    """The truth's heights are the person's, from the sole they stood on:
    a booth mesh's soles are cut open and its lowest vertex, the holes'
    rim, lies 5.6 mm above it on c_boy_9y_abd20's, where the truth's
    stature read 1314.7 mm for the person's 1320.3 (and every height as
    much short). The floor is now the truth's stature under the head top."""
    from tools.makehuman import load_body

    for name in ("c_boy_9y", "c_boy_9y_abd20_elb0_hand10_booth"):
        v, t, truth = load_body(name)
        got = ev.truth_measurements(v, t, truth)
        assert got["stature"] == pytest.approx(1000.0 * truth["stature"], abs=0.01), name
        assert got["ankle_height_left"] == pytest.approx(
            1000.0 * truth["joints"]["ankle_left"][1], abs=0.01), name
