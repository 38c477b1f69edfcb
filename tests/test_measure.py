"""Body measurements (o3dbody.measure): hull girths, area and volume on
exact geometry; one bundled body against its truth by the same definitions
at the rig's levels; body.json, measurements.csv and ``o3dbody measure``."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest

from o3dbody.measure import DEFINITIONS, NAMES, BodySurface, anchors_from_points, measure_body
from o3dbody.measure.surface import band_depth, hull_girth, mesh_pieces
from o3dbody.measure.table import COLUMNS
from o3dbody.measure.volume import area_volume, is_closed

from .conftest import DATA


def _cylinder(r=0.1, h=0.4, n=96, rings=9, x0=0.0):
    """A closed cylinder along Y (outward winding)."""
    a = 2 * np.pi * np.arange(n) / n
    ys = np.linspace(0.0, h, rings)
    v = [[x0 + r * np.cos(t), y, r * np.sin(t)] for y in ys for t in a]
    v += [[x0, 0.0, 0.0], [x0, h, 0.0]]
    v = np.array(v)
    tri = []
    for i in range(rings - 1):
        for j in range(n):
            p, q = i * n + j, i * n + (j + 1) % n
            tri += [[p, p + n, q], [q, p + n, q + n]]
    b, t = len(v) - 2, len(v) - 1
    for j in range(n):
        tri.append([b, j, (j + 1) % n])
        top = (rings - 1) * n
        tri.append([t, top + (j + 1) % n, top + j])
    return v, np.array(tri)


def test_hull_girth_of_an_exact_section_is_the_polygon_perimeter():
    v, t = _cylinder()
    S = BodySurface(v, t)
    pieces = S.horizontal([0.13])[0]
    assert len(pieces) == 1
    g, _ = hull_girth(pieces[0].points2d)
    n = 96
    assert g == pytest.approx(2 * n * 0.1 * math.sin(math.pi / n), rel=1e-9)


def test_mesh_pieces_split_two_bodies():
    v1, t1 = _cylinder(x0=-0.3)
    v2, t2 = _cylinder(r=0.05, x0=0.3)
    v = np.vstack([v1, v2])
    t = np.vstack([t1, t2 + len(v1)])
    pcs = mesh_pieces(v, t, v[:, 1] - 0.2)
    assert len(pcs) == 2
    assert [round(float(np.ptp(p[:, 0])), 3) for p in pcs] == [0.2, 0.1]


def test_noise_correction_recovers_a_noisy_circle():
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 2 * np.pi, 600)
    r = 0.15 + rng.normal(0, 0.0015, len(a))   # 1.5 mm radial noise
    p = np.c_[r * np.cos(a), r * np.sin(a)]
    raw, band = hull_girth(p)
    corr, band = hull_girth(p, 1.0)          # the model on raw points: k = 1
    true = 2 * np.pi * 0.15
    assert raw - true > 5e-3                   # the hull runs over the outermost points
    assert abs(corr - true) < 0.4 * (raw - true)
    assert band > 0
    assert band_depth(np.c_[np.cos(a), np.sin(a)]) < 1e-9


def test_cached_horizontal_sections_are_the_sections_cut_alone():
    """The surface caches its horizontal sections (the trunk's searches
    share planes): a batch, a repeat and a plane cut on its own give the
    same pieces, on a mesh and on a noisy point surface."""
    rng = np.random.default_rng(5)
    v1, t1 = _cylinder(x0=-0.3)
    v2, t2 = _cylinder(r=0.05, x0=0.3)
    v, t = np.vstack([v1, v2]), np.vstack([t1, t2 + len(v1)])
    a = rng.uniform(0, 2 * np.pi, 20000)
    y = rng.uniform(0.0, 0.4, len(a))
    pts = np.c_[0.1 * np.cos(a), y, 0.1 * np.sin(a)] + rng.normal(0, 0.001, (len(a), 3))
    nrm = np.c_[np.cos(a), np.zeros(len(a)), np.sin(a)]
    for make in (lambda: BodySurface(v, t),
                 lambda: BodySurface(pts, normals=nrm, spacing=0.004)):
        ys = [0.11, 0.2, 0.27]
        S = make()
        batch = S.horizontal(ys)
        again = S.horizontal([0.2, 0.11])
        for y0, got in zip(ys, batch):
            alone = make().parallel([0.0, 1.0, 0.0], [y0])[0]
            assert len(got) == len(alone) > 0
            for p, q in zip(got, alone):
                assert np.array_equal(p.points, q.points)
        assert again[0] is batch[1] and again[1] is batch[0]


def test_the_band_median_is_numpys():
    from o3dbody.measure.surface import median

    rng = np.random.default_rng(2)
    for n in (1, 2, 3, 10, 11, 1000, 1001):
        x = rng.normal(size=n)
        x0 = x.copy()
        assert median(x) == float(np.median(x0))
        assert np.array_equal(x, x0)                          # x left as it was


def test_the_lower_quartile_is_numpys():
    from o3dbody.measure.surface import lower_quartile

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 4, 5, 8, 9, 10, 11, 257, 1000, 1001):
        x = rng.normal(size=n)
        assert lower_quartile(x.copy()) == float(np.percentile(x, 25))


def test_oblique_planes_of_a_mesh_are_its_exact_sections():
    """A limb's planes take their triangles by distance masks: each gives
    the pieces the cut of the whole mesh gives."""
    v, t = _cylinder()
    n = np.array([0.3, 1.0, -0.2])
    n /= np.linalg.norm(n)
    S = BodySurface(v, t)
    cs = [0.12, 0.2, 0.26]
    for c, got in zip(cs, S.region([-1, 0.05, -1], [1, 0.35, 1]).parallel(n, cs)):
        want = mesh_pieces(v, t, v @ n - c, S.tol)
        assert len(got) == len(want) == 1
        assert np.array_equal(got[0].points, want[0])


def test_a_given_height_order_is_the_sort_it_saves():
    """The landmark stage's height order gives the cloud's sections bit for
    bit; an order that is not one is ignored."""
    rng = np.random.default_rng(6)
    a = rng.uniform(0, 2 * np.pi, 20000)
    pts = np.c_[0.1 * np.cos(a), rng.uniform(0.0, 0.4, len(a)), 0.1 * np.sin(a)]
    nrm = np.c_[np.cos(a), np.zeros(len(a)), np.sin(a)]
    ys = [0.05, 0.2, 0.33]
    ref = BodySurface(pts, normals=nrm, spacing=0.004).horizontal(ys)
    order = np.argsort(pts[:, 1], kind="stable")
    for given in (order, order[::-1], order[:-1]):
        got = BodySurface(pts, normals=nrm, spacing=0.004, height_order=given).horizontal(ys)
        for p, q in zip(ref, got):
            assert len(p) == len(q) == 1
            assert np.array_equal(p[0].points, q[0].points)


def test_area_and_volume_of_a_closed_cylinder():
    v, t = _cylinder(n=256)
    assert is_closed(t) and not is_closed(t[:-1])
    area, vol = area_volume(v, t)
    assert vol == pytest.approx(np.pi * 0.01 * 0.4, rel=1e-3)
    assert area == pytest.approx(2 * np.pi * 0.1 * 0.4 + 2 * np.pi * 0.01, rel=1e-3)


def test_the_table_is_data_with_a_clause_and_a_method_per_measurement():
    assert len(set(NAMES)) == len(NAMES) > 50
    for d in DEFINITIONS.values():
        assert d.clause and d.wording and d.rule and d.iso
        assert d.method in ("section", "surface path", "skeleton", "surface")
    for base in ("thigh_girth", "arm_length", "knee_height"):
        assert f"{base}_left" in NAMES and f"{base}_right" in NAMES
    assert COLUMNS[:4] == ("input", "exit_code", "message", "units")


@pytest.fixture(scope="module")
def f_avg():
    """f_avg as o3dbody runs it and its truth by the same definitions."""
    import o3dbody
    from o3dbody.testing.evaluate import truth_measurements
    from tools.makehuman import load_body

    v, t, truth = load_body(DATA / "bodies" / "f_avg.ply")
    return o3dbody.process(DATA / "bodies" / "f_avg.ply"), truth_measurements(v, t, truth), (
        v, t, truth)


def test_a_mesh_body_against_its_truth(f_avg):
    from o3dbody.testing.evaluate import compare_measurements, measure_target

    result, truth_mm, _ = f_avg
    doc = result.to_json()
    err = compare_measurements(doc, truth_mm)
    assert len(err) > 50 and all(e is not None for e in err.values())
    # the allowances, per measurement, on this body (lengths along
    # the skeleton depend on o3dbody's joints, which are not that close)
    for k in ("chest_girth", "waist_girth", "hip_girth", "thigh_girth_left", "neck_girth",
              "wrist_girth_left", "ankle_girth_right", "knee_girth_left", "upper_arm_girth_left",
              "calf_girth_right", "crotch_height", "waist_height", "total_crotch_length",
              "back_neck_to_waist_length", "waist_breadth", "hip_depth"):
        _, target = measure_target(k)
        assert abs(err[k]) <= target, (k, err[k])
    assert abs(err["body_volume"]) < 0.1       # percent: the same closed mesh


def test_body_json_keeps_the_contract_and_details_each_measurement(f_avg):
    from o3dbody.io.schema import validate

    result, _, _ = f_avg
    doc = result.to_json()
    validate(doc)
    m, det = doc["measurements"], doc["measurement_details"]
    assert all(isinstance(x, float) for x in m.values())
    assert set(det) == set(m)
    w = det["waist_girth"]
    assert w["value"] == m["waist_girth"] and w["units"] == "m"
    assert w["method"] == "section" and w["definition"]["clause"]
    assert det["body_volume"]["units"] == "m^3"
    assert 0.5 < m["waist_girth"] / m["hip_girth"] < 0.9


def test_each_measurement_quotes_its_benchmark_accuracy(f_avg):
    """measurement_details.<name>.accuracy: the benchmark's held-out |error|
    for the input's kind (a mesh here), in the input's units (this body is
    in metres; the table in mm), percent for volumes; the table covers every
    measurement for meshes and scans."""
    from o3dbody.measure.definitions import ACCURACY, ACCURACY_BASIS

    assert "held-out" in ACCURACY_BASIS
    assert set(ACCURACY) == set(NAMES)
    for name, e in ACCURACY.items():
        assert set(e) == {"mesh", "points"}, name
        for s in e.values():
            assert 0 <= s["median"] <= s["p90"] and s["runs"] >= 1, name
    result, _, _ = f_avg
    det = result.to_json()["measurement_details"]
    for name, d in det.items():
        acc, ref = d["accuracy"], ACCURACY[name]["mesh"]
        if DEFINITIONS[name].power == 1:
            assert acc["units"] == "m"
            assert acc["median_error"] == pytest.approx(ref["median"] / 1000.0, rel=1e-2)
            assert acc["p90_error"] == pytest.approx(ref["p90"] / 1000.0, rel=1e-2)
        else:
            assert acc["units"] == "%" and acc["median_error"] == pytest.approx(ref["median"])
        assert acc["runs"] == ref["runs"]


def test_a_missing_landmark_leaves_its_measurements_missing(f_avg):
    _, _, (v, t, truth) = f_avg
    pts = {**truth["joints"], **truth["landmarks"]}
    del pts["knee_left"]
    y = v[np.unique(t), 1]
    ms = measure_body(BodySurface(v, t), anchors_from_points(pts, y.min(), y.max()))
    for k in ("knee_girth_left", "knee_height_left", "mid_thigh_girth_left", "calf_girth_left"):
        assert k not in ms.values
        assert "knee left" in ms.missing[k]
    assert "knee_girth_right" in ms.values


def test_bundle_writes_measurements_csv(f_avg, tmp_path):
    from o3dbody.io.bundle import write_bundle

    result, _, _ = f_avg
    write_bundle(result, tmp_path)
    doc = json.loads((tmp_path / "body.json").read_text())
    assert doc["files"]["measurements"] == "measurements.csv"
    rows = list(csv.DictReader(io.StringIO((tmp_path / "measurements.csv").read_text())))
    assert len(rows) == 1 and tuple(rows[0]) == COLUMNS
    assert float(rows[0]["hip_girth"]) == doc["measurements"]["hip_girth"]


def test_measure_cli_rows_for_good_and_bad_inputs(tmp_path, capsys):
    from o3dbody.cli import main

    d = tmp_path / "in"
    d.mkdir()
    (d / "broken.ply").write_text("not a ply\n")
    (d / "f_avg.ply").write_bytes((DATA / "bodies" / "f_avg.ply").read_bytes())
    out = tmp_path / "m.csv"
    code = main(["measure", str(d), str(tmp_path / "absent.obj"), "--csv", str(out)])
    assert code == 3
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [r["exit_code"] for r in rows] == ["3", "0", "3"]
    assert rows[0]["waist_girth"] == "" and rows[0]["message"]
    assert 0.5 < float(rows[1]["waist_girth"]) < 1.0 and rows[1]["units"] == "m"
    assert "2 of 3 inputs failed" in capsys.readouterr().err


def test_a_raw_scan_agrees_with_its_mesh(f_avg):
    """The same body as a raw booth scan (mm, floor): point-slab girths with
    the noise correction against the exact mesh sections."""
    from o3dbody.testing.evaluate import measure_target

    result = f_avg[0]
    r, _ = _scan_run("f_avg", 1)
    doc = r.to_json()
    assert doc["units"] == "mm" and doc["measurement_details"]["waist_girth"]["surface"].startswith(
        "point slabs")
    mesh = result.measurement_set.values
    scan = r.measurement_set.values
    for k in ("chest_girth", "waist_girth", "hip_girth", "knee_girth_left", "calf_girth_right",
              "ankle_girth_left", "upper_arm_girth_right", "elbow_girth_left", "waist_breadth"):
        _, target = measure_target(k)
        assert abs(scan[k].value - mesh[k].value) * 1000 <= target, (k, scan[k].value,
                                                                     mesh[k].value)
        if k.endswith("_girth") or "_girth_" in k:
            assert doc["measurement_details"][k]["band_mm"] > 0
    # a scan quotes the scans' accuracy (in mm, this scan's units)
    from o3dbody.measure.definitions import ACCURACY

    acc = doc["measurement_details"]["waist_girth"]["accuracy"]
    assert acc["units"] == "mm" and acc["median_error"] == ACCURACY["waist_girth"]["points"]["median"]



def _scan_run(body: str, seed: int, floor: bool = True):
    """o3dbody's run on a simulated booth scan (mm) of a bundled body, and
    the body's (vertices, triangles, truth)."""
    import o3dbody
    from o3dbody.testing.simulate import random_config, simulate_scan
    from tools.makehuman import load_body

    v, t, truth = load_body(body)
    sc = simulate_scan(v, t, random_config(seed, units="mm", floor=floor))
    return o3dbody.process(o3dbody.io.read.geometry_from_arrays(sc.points)), (v, t, truth)


def _scan_errors(body: str, seed: int, names, floor: bool = True) -> dict:
    """The errors (mm) of some measurements of :func:`_scan_run`'s run
    against the body's truth by the same definitions at the rig's levels."""
    from o3dbody.testing.evaluate import truth_measurements

    r, (v, t, truth) = _scan_run(body, seed, floor)
    want = truth_measurements(v, t, truth)
    return {k: r.measurement_set.values[k].value * 1000.0 - want[k] for k in names}


def test_a_flat_hip_maximum_takes_the_middle_of_its_plateau():
    """m_slim_tall's hip girth stays within 1 mm of its maximum for 30 mm
    down to the search's lower end: a raw scan's noise picked any level on
    that plateau (22 mm from the truth's); the middle of the heights within
    0.3 % of the maximum is the same on both."""
    err = _scan_errors("m_slim_tall_abd30_elb0_hand15_booth", 301, ["hip_height"])
    assert abs(err["hip_height"]) < 12.0


def test_a_back_fused_with_the_arms_stays_in_the_chest():
    """The clothed remesh's booth scan (no floor): at the chest level the
    back is one piece with each arm, nearer the arms' chains, and the chest
    section kept the front alone (depth 145 mm for 268, girth 234 mm
    short); its torso-labelled points between the armpits count now."""
    err = _scan_errors("m_avg_clothed_abd30_elb5_remesh", 318, ["chest_depth"], floor=False)
    assert abs(err["chest_depth"]) < 20.0


def test_band_depth_ignores_a_concave_stretch():
    """A section's concave stretch (the gluteal cleft, between the breasts)
    lies deep inside the hull for want of shape, not of noise: the trimmed
    band is the noisy ring's alone, where the plain median of all depths
    read it 1.8 times too deep and the trunk girths 6-7 mm short."""
    rng = np.random.default_rng(5)
    a = rng.uniform(0, 2 * np.pi, 1100)
    r = 0.15 - rng.uniform(0, 0.002, len(a))    # a band 2 mm deep inside the hull
    ring = np.c_[r * np.cos(a), r * np.sin(a)]
    b = rng.uniform(-0.4, 0.4, 900)              # a groove 12-30 mm deep
    groove = np.c_[(0.15 - 0.012 - 0.018 * np.cos(b * np.pi / 0.8)) * np.cos(b),
                   (0.15 - 0.012 - 0.018 * np.cos(b * np.pi / 0.8)) * np.sin(b)]
    pts = np.r_[ring, groove]
    alone = band_depth(ring)
    assert 0.0005 < alone < 0.0011
    assert abs(band_depth(pts) - alone) < 0.1 * alone
    from scipy.spatial import ConvexHull

    eq = ConvexHull(pts).equations                 # the plain median of all depths
    plain = np.median((-(pts @ eq[:, :2].T + eq[:, 2])).min(axis=1))
    assert plain > 1.8 * alone


def test_a_flat_waist_minimum_takes_the_middle_of_its_plateau():
    """The waist's minimum is flat (a few tenths of a mm of girth over 10 mm
    of height): a raw scan's noise moved the lowest girth 5.8 mm from the
    truth's on this scan; the middle of the heights within 0.3 % of the
    minimum is the same on both."""
    err = _scan_errors("m_slim_tall_abd25_leg4", 359, ["waist_height"])
    assert abs(err["waist_height"]) < 4.5


def test_a_floorless_scan_stands_on_the_sole_its_floor_shows():
    """The same booth scan with and without its floor: the hidden soles'
    allowance (SOLE_HIDDEN) puts the floorless stature where the floor puts
    it (it read 3.1 mm higher at the earlier 1.6 spacings)."""
    got = []
    for floor in (True, False):
        r, _ = _scan_run("m_avg", 406, floor=floor)
        assert (r.clean.floor_plane is not None) == floor
        got.append(r.measurement_set.values["stature"].value * 1000.0)
    assert abs(got[1] - got[0]) < 1.5, got


def test_a_scans_acromion_is_not_its_noisiest_point():
    """The highest point of a noisy band lies further out than the hull's
    mean offset that corrects the girths: this scan's acromions (one of
    TOP_GAIN's calibration scans) read 3.3 / 3.6 mm high with the girths'
    correction; TOP_GAIN times it brings them within 0.4 mm. (The booth
    scan this test used first, c_boy_9y_abd20's at seed 356, read 7.7 / 8.6
    high only against a truth that measured from its soles' holes' rim: 2.1
    / 3.0 from the person's sole, and -4.2 / -3.1 with TOP_GAIN.)"""
    err = _scan_errors("c_boy_9y", 1404, ["acromion_height_left", "acromion_height_right"])
    for k, e in err.items():
        assert abs(e) < 2.0, (k, e)


def test_a_raised_arms_unseen_shoulder_top_is_bridged():
    """m_avg_abd70's booth scan (seed 332) saw its raised arms' tops only at
    grazing angles: no surface right above the shoulder joints, and the
    acromion with the five measurements that hang on it (shoulder breadth,
    arm and upper arm lengths, upper arm girth) went missing. The top is now
    bridged over the gap (the section's hull raised to the parabola of its
    upper corners: 0.9 / 1.3 mm from the truth; the chord alone 2.4 / 2.8
    low), flagged, with half the confidence."""
    from o3dbody.testing.evaluate import truth_measurements

    r, (v, t, truth) = _scan_run("m_avg_abd70", 332)
    want = truth_measurements(v, t, truth)
    vals = r.measurement_set.values
    for side in ("left", "right"):
        a = vals[f"acromion_height_{side}"]
        assert "bridged" in a.extra.get("note", ""), side
        assert a.confidence <= 0.5
        assert abs(a.value * 1000.0 - want[f"acromion_height_{side}"]) < 3.0, (side, a.value)
        assert vals[f"arm_length_{side}"].confidence <= 0.5
    assert "shoulder_breadth" in vals


def test_an_upper_arm_seen_on_three_sides_is_measured_and_flagged():
    """f_avg_abd20_elb3_booth's booth scan (seed 303) did not see the inner
    side of its upper arms, which hang by the torso (75 % and 81 % of the
    directions about the axis): the girths went missing. At one level (no
    search for an extremum a one-sided section could fake) the hull bridges
    the unseen side: 4.7 / 3.4 mm short of the truth, flagged, half the
    confidence. A mesh's section never is: short coverage there means a
    limb fused to the torso."""
    from o3dbody.testing.evaluate import truth_measurements

    r, (v, t, truth) = _scan_run("f_avg_abd20_elb3_booth", 303)
    want = truth_measurements(v, t, truth)
    for side in ("left", "right"):
        g = r.measurement_set.values[f"upper_arm_girth_{side}"]
        assert "bridges" in g.extra.get("note", "") and g.confidence <= 0.5, side
        assert abs(g.value * 1000.0 - want[f"upper_arm_girth_{side}"]) < 8.0, (side, g.value)


def test_an_upper_arm_fused_to_the_torso_is_cut_at_the_contact():
    """m_muscular_abd15_elb8_remesh's upper arms press on the torso and the
    remesh makes one outline of both: the cut at 2.2 x the arm's radius kept
    a chunk of the chest in the hull (532 / 515 mm against 364 for the same
    arm at rest). The arm's own outline, the nearest point in each
    direction about the axis, stops at the contact's notch: within 8 mm of
    the rest pose's girth on both sides."""
    rest, _ = _truth_anchored("m_muscular")
    posed, _ = _truth_anchored("m_muscular_abd15_elb8_remesh")
    for side in ("left", "right"):
        k = f"upper_arm_girth_{side}"
        assert abs(posed[k].value - rest[k].value) < 0.008, (side, posed[k].value, rest[k].value)


def test_a_limb_section_a_scan_cut_in_two_is_one_girth():
    """m_muscular's booth scan (seed 1306) has a gap on both sides of the
    right upper arm's section: its slab makes two arcs, and the nearer one
    alone gave 300 mm against the truth's 364. The other arc lies wholly
    within the limb's reach of the axis, though the segmentation gives most
    of it to the torso: one section, within 8 mm of the truth (m_muscular
    is a calibration body, this scan one of bench_measure's noise fit)."""
    err = _scan_errors("m_muscular", 1306, ["upper_arm_girth_right"])
    assert abs(err["upper_arm_girth_right"]) < 8.0, err


def test_a_hand_beside_a_thigh_stays_out_of_its_girth():
    """A thigh (a cylinder of radius 80 mm) with a hand (25 mm) 20 mm beside
    it: the hand lies wholly within the thigh's reach, where a scan's
    missing arc of the limb would, but behind the thigh's own outline (in
    directions the thigh's piece covers), so it is not the thigh's."""
    v1, t1 = _cylinder(r=0.08, h=0.4, x0=0.15)
    v2, t2 = _cylinder(r=0.025, h=0.4, x0=0.275)
    S = BodySurface(np.vstack([v1, v2]), np.vstack([t1, t2 + len(v1)]))
    # the left thigh's axis along the cylinder's, the crotch's mid-line at x = 0
    A = anchors_from_points({"crotch": [0.0, 0.4, 0.0], "hip_left": [0.15, 0.38, 0.0],
                             "knee_left": [0.15, 0.02, 0.0]}, 0.0, 1.0)
    g = measure_body(S, A).values["mid_thigh_girth_left"].value
    assert g == pytest.approx(2 * 96 * 0.08 * math.sin(math.pi / 96), rel=1e-6)


def test_a_scanned_arm_on_the_torso_stops_at_the_contact():
    """m_muscular_abd15_elb8_remesh's booth scan (seed 1307): the upper arm
    and the torso it presses on make one slab piece, and the segmentation's
    edge between them is not the contact; the arm's labelled points took
    the torso's outline past the notch (+33 mm on the left). The arm's own
    outline, as on a mesh: within 8 mm of the truth on both sides."""
    err = _scan_errors("m_muscular_abd15_elb8_remesh", 1307,
                       ["upper_arm_girth_left", "upper_arm_girth_right"])
    for k, e in err.items():
        assert abs(e) < 8.0, (k, e)


def test_the_under_bust_fold_is_sought_through_the_breasts_apex():
    """f_heavy_thighs_abd30_elb6_booth's booth scan (seed 312): the bust
    section's most frontal point alone lay off the breast's apex across its
    flat front, and the front profile in that plane put the fold 7 mm high,
    where the breasts' undersides add 66 mm to the girth. The plane through
    the mean of the points within APEX_DEPTH of the front: within 9 mm."""
    err = _scan_errors("f_heavy_thighs_abd30_elb6_booth", 312, ["underbust_girth"])
    assert abs(err["underbust_girth"]) < 9.0, err


def test_an_under_bust_fold_found_too_high_steps_down_off_the_breasts():
    """f_heavy_thighs_abd30_elb6_booth's booth scan (seed 362): a bin of the
    front profile whose part of the breast's underside the scan did not see
    held a stray point behind it, a false fold 4 mm above the true one,
    where the undersides add 27 mm to the girth. Stepping down while the
    girth falls faster than UNDERBUST_SLOPE: within 5 mm of the truth."""
    err = _scan_errors("f_heavy_thighs_abd30_elb6_booth", 362, ["underbust_girth"])
    assert abs(err["underbust_girth"]) < 5.0, err


def _truth_anchored(body: str, moved: dict | None = None):
    """measure_body on a bundled body's truth mesh at its rig's points,
    some of them moved (name -> (3,) offset, m), and those points."""
    from o3dbody.testing.evaluate import truth_anchors
    from tools.makehuman import load_body

    v, t, truth = load_body(body)
    A = truth_anchors(v, t, truth, moved)
    return measure_body(BodySurface(v, t), A).values, A


def test_shoulder_breadth_is_the_shoulders_corner_not_the_joints():
    """The biacromial breadth is taken between the corners of the shoulders'
    coronal outline: moving both shoulder joints 8 mm outwards and the
    elbows 6 mm (16 mm more between the joints, which the breadth between
    the shoulder tops above them followed one for one) moves it by under
    2 mm. m_heavy is not in any calibration."""
    base, A = _truth_anchored("m_heavy")
    x = np.array([1.0, 0.0, 0.0])
    moved, _ = _truth_anchored("m_heavy", {"shoulder_left": 0.008 * x, "shoulder_right": -0.008 * x,
                                        "elbow_left": 0.006 * x, "elbow_right": -0.006 * x})
    b0, b1 = base["shoulder_breadth"].value, moved["shoulder_breadth"].value
    assert abs(b1 - b0) < 0.002, (b0, b1)
    assert "note" not in base["shoulder_breadth"].extra
    # the shoulder points lie outside the joints and above them, as the
    # acromion does: a breadth 60-100 mm more than the joints'
    joints = np.linalg.norm(A.p("shoulder_left") - A.p("shoulder_right"))
    assert 0.06 < b0 - joints < 0.10, (b0, joints)


def test_a_raised_arms_shoulder_has_no_corner_and_says_so():
    """m_avg_abd70's arms are raised 70 degrees: the shoulder's top runs on
    into the arm's with no corner, so the breadth falls back to the
    acromion points above the joints, flagged, with half the confidence."""
    vals, A = _truth_anchored("m_avg_abd70")
    sb = vals["shoulder_breadth"]
    assert "no corner" in sb.extra.get("note", "") and sb.confidence <= 0.5
    # the shoulder tops stand over the joints: the joints' breadth
    d = A.p("shoulder_left") - A.p("shoulder_right")
    assert abs(sb.value - np.hypot(d[0], d[2])) < 0.003, (sb.value, d)


def test_a_scans_surface_paths_take_the_noise_band_of_its_girths():
    """A surface path's noise correction uses the scan's band from its
    girths (their median), not the mid-sagittal section's own, whose hull
    holds the groin, the gluteal cleft and the small of the back: with that,
    f_heavy's booth scan (seed 810) read its total crotch length 15.7 mm
    under its mesh's; now 6.8."""
    from o3dbody.testing.evaluate import truth_measurements

    r, (v, t, truth) = _scan_run("f_heavy", 810)
    doc = r.to_json()
    det = doc["measurement_details"]
    girths = [d["band_mm"] for k, d in det.items()
              if DEFINITIONS[k].kind == "girth" and "band_mm" in d]
    for k in ("total_crotch_length", "back_neck_to_waist_length", "front_neck_to_waist_length"):
        assert det[k]["band_mm"] == pytest.approx(float(np.median(girths)), abs=0.006), k
    want = truth_measurements(v, t, truth)["total_crotch_length"]
    got = doc["measurements"]["total_crotch_length"]     # mm: the scan's units
    assert abs(got - want) < 9.0, (got, want)


def test_a_scan_path_ends_where_the_hull_crosses_its_level():
    """A slab's points stop up to a spacing short of a path's end level (here
    the nearest lies 2.5 mm off it): the path ends where the hull of the points
    near the level crosses it, on the surface (the back of a circle of
    radius 0.15 m, a 3 mm thick band of points every 5 mm of height)."""
    from o3dbody.measure.surface import hull_crossings

    y = np.arange(-0.1, 0.1001, 0.005)
    zy = np.concatenate([np.column_stack([-np.sqrt(r * r - y * y), y]) for r in (0.150, 0.153)])
    c = 0.0725
    assert np.abs(zy[:, 1] - c).min() > 0.002
    x = hull_crossings(zy, c, 0.015)
    back = x[np.argmin(x[:, 0])]
    assert back[1] == c
    assert abs(back[0] + np.sqrt(0.153 ** 2 - c ** 2)) < 5e-4, back
    assert len(hull_crossings(zy, 0.3, 0.015)) == 0     # no point above the level
