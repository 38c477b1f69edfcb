"""Real scans go through: the bodies and scan variants real booths deliver
(data/README.md, "As real people stand"), each failure class kept fixed:
near-straight arms with fused hands, touching thighs, floorless tilted scans
with outliers, a hair bun, heavy noise, one missing joint, a camera that
cut the legs off. Tolerances are the issue's targets or a little above the
measured errors; the full figures come from benchmarks/bench_realscans.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import o3dbody
from o3dbody.cli import main
from o3dbody.io.read import geometry_from_arrays
from o3dbody.landmarks import BodySlabs, find_class_one, segment_parts
from o3dbody.pipeline import intake
from o3dbody.skeleton import estimate_joints
from o3dbody.testing.simulate import (ScanConfig, random_config, simulate_scan, variant_config,
                                      write_scan)
from tools.makehuman import load_body

FAST = dict(resolution=(160, 220))


def _mm(result, truth_pos, p):
    return 1000.0 * float(np.linalg.norm(result.frame.to_input(p) - np.asarray(truth_pos)))


def _scan(name, cfg):
    v, t, truth = load_body(name)
    sc = simulate_scan(v, t, cfg)
    return sc, sc.transform_truth(truth)


@pytest.fixture(scope="module")
def straight():
    v, t, truth = load_body("f_avg_abd20_elb3_booth")
    return o3dbody.process((v, t)), truth


def test_straight_arms_elbow_and_wrist_at_their_joints(straight):
    """Elbows bent 3 degrees, mittens (fused fingers), holes at the finger
    tips: the elbow is not put at the hand's bend."""
    r, truth = straight
    for side in ("left", "right"):
        for j in ("elbow", "wrist"):
            err = _mm(r, truth["joints"][f"{j}_{side}"], r.joints[f"{j}_{side}"])
            assert err < 25.0, f"{j}_{side}: {err:.0f} mm"
    assert not r.estimated and "sweep" not in r.missing


def test_limb_landmarks_on_their_joints_sections(straight):
    """Each class II/III limb point is a surface point of its own joint's
    section (perpendicular to the limb there), not a point up the arm."""
    r, _ = straight
    J = r.joints
    for side in ("left", "right"):
        e1 = J[f"elbow_{side}"] - J[f"shoulder_{side}"]
        e2 = J[f"wrist_{side}"] - J[f"elbow_{side}"]
        for name, c, axis in (("elbow", J[f"elbow_{side}"], e1 / np.linalg.norm(e1)
                               + e2 / np.linalg.norm(e2)),
                              ("wrist", J[f"wrist_{side}"], e2)):
            p = r.landmarks[f"{name}_{side}"].position
            axis = axis / np.linalg.norm(axis)
            assert abs((p - c) @ axis) < 0.012, f"{name}_{side} off its section"
            assert 0.01 < np.linalg.norm(p - c) < 0.07, f"{name}_{side} not on the surface"


def test_touching_thighs_crotch_height():
    """Thighs in contact from the crotch to near the knees: the crotch is
    where the grooves between the legs meet the pelvis, not at the knees."""
    v, t, truth = load_body("f_heavy_thighs_abd30_elb6_booth")
    r = o3dbody.process((v, t))
    got = r.frame.to_input(r.landmarks["crotch"].position)[1]
    assert abs(got - truth["landmarks"]["crotch"][1]) < 0.025
    knee = r.frame.to_input(r.joints["knee_left"])
    assert np.linalg.norm(knee - truth["joints"]["knee_left"]) < 0.03


@pytest.mark.parametrize("seed", [7, 8])
def test_floorless_tilted_scan_with_outliers(seed):
    """No platform, 2 % stray outliers, the camera tilted 12 degrees: up
    within 2 degrees, nothing refused."""
    cfg = random_config(seed, floor=False, outlier_fraction=0.02, tilt_deg=12.0,
                        tilt_azimuth_deg=40.0 * seed, **FAST)
    sc, tr = _scan("m_avg", cfg)
    r = o3dbody.process(geometry_from_arrays(sc.points))
    up = r.frame.up / np.linalg.norm(r.frame.up)
    assert np.degrees(np.arccos(np.clip(up @ tr["frame"]["up"], -1, 1))) < 2.0
    assert r.clean.floor_plane is None, "a false floor was found"
    assert "sweep" not in r.missing


def test_hair_bun_and_heavy_noise():
    """A hair bun at the back of the head, three times the range noise, 3 %
    outliers, one sensor dead: the neck is found."""
    base = random_config(3)
    cfg = random_config(3, noise_a=3 * base.noise_a, noise_b=3 * base.noise_b,
                        outlier_fraction=0.03, missing_sensors=(2,), **FAST)
    sc, tr = _scan("f_slim_short_bun_abd25_elb4_booth", cfg)
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    neck = r.frame.to_input(r.joints["neck"])
    assert np.linalg.norm(neck - tr["joints"]["neck"]) * mm < 30.0


def test_missing_joints_are_estimated_with_the_rule():
    """A joint its rule could not place is estimated from the found points,
    near where it belongs, with the rule stated."""
    v, t, truth = load_body("f_avg")
    it = intake((v, t))
    B = BodySlabs(it.points, it.normals, it.clean.link * it.frame.scale)
    c1 = find_class_one(B)
    parts = segment_parts(B, c1)
    r = o3dbody.process((v, t))
    found = {k: p for k, p in r.joints.items()
             if not k.startswith(("elbow_left", "wrist_left", "hip_right", "ankle_right",
                                  "knee_right"))}
    lm = {**r.landmarks}
    est, how = estimate_joints(B, lm, c1.levels, parts, found)
    assert {"elbow_left", "wrist_left", "hip_right", "ankle_right", "knee_right"} <= set(est)
    for k, p in est.items():
        err = np.linalg.norm(it.frame.to_input(p) - truth["joints"][k]) * 1000.0
        assert err < 60.0, f"{k}: {err:.0f} mm"
        assert how[k]


def test_legs_cut_off_below_the_knee(tmp_path):
    """A turntable depth camera: one height, legs cut off below the knee,
    no floor, tilted. The body is a person, its landmarks and joints are
    reported, what is out of view is missing with the reason, the stature is
    estimated; with --strict the run fails instead of leaving the sweep out."""
    cfg = ScanConfig(seed=5, n_columns=24, heights=(1.0,), distance=2.0, pitch_deg=-8.0,
                     resolution=(200, 260), floor=False, crop_below=0.45, tilt_deg=8.0,
                     tilt_azimuth_deg=30.0, yaw_deg=70.0)
    sc, tr = _scan("m_avg", cfg)
    inp = tmp_path / "partial.ply"
    write_scan(inp, sc, sidecar=False)
    assert main(["run", str(inp), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "out" / "body.json").read_text())
    assert "out of view" in doc["missing"]["joint:ankle_left"]
    assert "sweep" in doc["missing"] and "sweep" not in doc["files"]
    assert "measurement:stature" in doc["estimated"]
    assert abs(doc["measurements"]["stature"] - tr["stature"]) < 0.08
    for k in ("neck", "shoulder_left", "elbow_right", "hip_left"):
        assert np.linalg.norm(np.asarray(doc["joints"][k]) - tr["joints"][k]) < 0.04, k
    assert main(["run", str(inp), "--out", str(tmp_path / "strict"), "--strict",
                 "--quiet"]) == 7
    assert not (tmp_path / "strict" / "body.json").exists()


def test_slim_body_turned_sideways_mirrors_left_to_right():
    """A tall slim man with his arms 30 degrees out in the coronal plane,
    turned 90 degrees, no floor: he mirrors front to back almost as well as
    left to right; his width decides (he was refused as 0.38 m wide and
    1.23 m deep; the benchmark's draw of its scan, exactly)."""
    cfg = random_config(101, floor=False, units="m", up="y", outlier_fraction=0.007860046941888505)
    sc, tr = _scan("m_slim_tall_abd30_elb0_hand15_booth", cfg)
    r = o3dbody.process(geometry_from_arrays(sc.points))
    left = r.frame.left / np.linalg.norm(r.frame.left)
    assert abs(left @ tr["frame"]["left"]) > 0.99
    tip = r.frame.to_input(r.joints["hand_tip_left"])
    assert np.linalg.norm(tip - tr["joints"]["hand_tip_left"]) < 0.05


def test_cut_scan_with_a_bun_finds_up_from_the_head():
    """A turntable capture cut below the knees of a short woman with a hair
    bun: the ends' areas hardly differ (two open thigh rings, a head), the
    end with a head on shoulders is the top (all three seeds were refused
    upside down)."""
    cfg = ScanConfig(seed=100, n_columns=30, heights=(1.0,), distance=2.0, pitch_deg=-8.0,
                     resolution=(240, 320), fov_deg=55.0, noise_a=0.001, noise_b=0.001,
                     floor=False, crop_below=0.45, tilt_deg=8.0, tilt_azimuth_deg=200.0,
                     yaw_deg=120.0, outlier_fraction=0.005)
    sc, tr = _scan("f_slim_short_bun_abd25_elb4_booth", cfg)
    r = o3dbody.process(geometry_from_arrays(sc.points))
    up = r.frame.up / np.linalg.norm(r.frame.up)
    assert up @ tr["frame"]["up"] > np.cos(np.radians(3.0))
    neck = r.frame.to_input(r.joints["neck"])
    assert np.linalg.norm(neck - tr["joints"]["neck"]) < 0.04


def test_open_crown_calvaria():
    """A booth's hole at the crown (3.5 cm): the calvaria is the vertex of
    the cap around it, not a point of the hole's rim (it was 45 mm forward)."""
    v, t, truth = load_body("m_heavy_thighs_abd35_elb2_booth")
    hole = np.asarray(truth["booth"]["holes"][0]["centre"])
    assert np.linalg.norm(v - hole, axis=1).min() > 0.02
    r = o3dbody.process((v, t))
    got = r.frame.to_input(r.landmarks["calvaria"].position)
    assert np.linalg.norm(got - truth["landmarks"]["calvaria"]) < 0.03


def test_touching_thighs_with_the_perineum_unseen():
    """The booth saw no pair at the mid-line for 6 cm around the perineum
    (more than a gap between the legs would leave), but pairs at the
    thighs' contact depth go on below it: a hole, not a gap (the crotch was
    put 222 mm low, at the knees)."""
    sc, tr = _scan("m_heavy_thighs_abd35_elb2_booth", variant_config("booth", 202))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    up = np.asarray(tr["frame"]["up"], float)
    got = r.frame.to_input(r.landmarks["crotch"].position)
    assert abs((got - tr["landmarks"]["crotch"]) @ up) * mm < 25.0


def test_crotch_whose_front_the_booth_did_not_see():
    """Apart legs join into a loop whose points at the crotch are all on the
    buttocks (the booth saw no front there): the ray pairs come from the
    first cut above with both sides (the run was refused, exit 7)."""
    sc, tr = _scan("m_muscular", random_config(500, units="mm", floor=True))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    assert tr["units"] == "mm"
    up = np.asarray(tr["frame"]["up"], float)
    d = r.frame.to_input(r.landmarks["crotch"].position) - np.asarray(tr["landmarks"]["crotch"])
    assert abs(d @ up) < 10.0 and np.linalg.norm(d) < 30.0


def test_cut_scan_of_a_child_faces_the_way_the_neck_leans():
    """A turntable camera, legs cut below the knee, an 8-year-old: the nose
    alone read her back to front (left and right swapped: shoulders 220 mm
    off); the neck's forward lean outvotes it."""
    sc, tr = _scan("c_girl_8y_abd25_elb5_booth", variant_config("kinect", 200))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    front = r.frame.front / np.linalg.norm(r.frame.front)
    assert front @ tr["frame"]["front"] > 0.99
    sh = r.frame.to_input(r.joints["shoulder_left"])
    assert np.linalg.norm(sh - tr["joints"]["shoulder_left"]) < 0.04


def test_arm_joined_to_an_arc_of_a_broken_torso_ring():
    """A booth left a hole in the back below the right armpit: the torso's
    ring opened and its back arc joined the arm's loop. That loop reaches
    over the torso: it is not yet the arm, the armpit is found where the arm
    lies beside the torso (the right arm took in the leg, its wrist 0.8 m
    off)."""
    sc, tr = _scan("m_heavy_thighs_abd35_elb2_booth", variant_config("booth", 300))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    for k in ("shoulder_right", "elbow_right", "wrist_right"):
        got = r.frame.to_input(r.joints[k])
        assert np.linalg.norm(got - tr["joints"][k]) * mm < 30.0, k


def test_armpit_and_crotch_vaults_the_booth_did_not_see():
    """The sensors saw neither vault (no downward-facing point in the
    coronal plane): the armpits were the torso wall's top in a thin band,
    9-15 mm low, the crotch 10 mm low. Now the gap is followed up both walls
    in a wider band to where it closes, a half-circle vault over its last
    width."""
    def up_errors(name, variant, seed, names):
        sc, tr = _scan(name, variant_config(variant, seed))
        r = o3dbody.process(geometry_from_arrays(sc.points))
        mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
        up = np.asarray(tr["frame"]["up"], float)
        return [float((r.frame.to_input(r.landmarks[n].position)
                       - np.asarray(tr["landmarks"][n])) @ up) * mm for n in names]

    assert np.abs(up_errors("f_heavy", "nofloor", 310, ["armpit_left", "armpit_right"])).max() < 6.0
    assert abs(up_errors("f_avg", "booth", 310, ["crotch"])[0]) < 5.0


@pytest.mark.parametrize("name, seed, floor", [("m_muscular", 371, True),
                                               ("m_heavy", 469, False),
                                               ("c_boy_9y", 350, True)])
def test_an_unseen_crotch_vault_takes_the_perineums_chord(name, seed, floor):
    """Three scans whose crotch vault no sensor saw in the coronal plane:
    the half circle over the walls' last width put the crotch 11 mm high
    on m_muscular's (the perineum is flatter) and 10 mm low on m_heavy's and
    c_boy's (the walls stopped well short of the apex). The mid-sagittal
    section saw the perineum in front of and behind the plane; the chord
    between the two stretches lands within 7 mm of the rig's crotch."""
    sc, tr = _scan(name, random_config(seed, units="m", floor=floor))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    up = np.asarray(tr["frame"]["up"], float)
    got = r.frame.to_input(r.landmarks["crotch"].position)
    assert abs((got - np.asarray(tr["landmarks"]["crotch"])) @ up) * 1000.0 < 7.0


def test_legs_cut_above_every_start_level_still_give_the_crotch():
    """c_girl_8y_abd25's depth-camera scan (seed 1413) starts 0.45 m up, 130
    mm under her crotch. With the floor estimated under the cut (0.55 m
    under it: the armpits' share of a stature read 7 % tall), every share
    of the stature the leg loops are sought at lay under the scan or above
    the crotch, and the run was refused (exit 7). The cut itself is now
    tried last, where the floor is estimated: the legs just over it."""
    sc, tr = _scan("c_girl_8y_abd25_elb5_booth", variant_config("kinect", 1413))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    assert _mm(r, tr["landmarks"]["crotch"], r.landmarks["crotch"].position) < 25.0
    for k in ("hip_left", "hip_right"):
        assert _mm(r, tr["joints"][k], r.joints[k]) < 30.0, k


def test_a_head_cut_that_caught_part_of_the_section_is_not_the_neck():
    """c_girl_8y_abd25's booth scan (seed 354): the child's neck perimeter
    never fell to 0.6 of the shoulders', so the cuts went on up the head,
    where one cut caught only part of the section (0.133 m) and passed the
    drop test: the neck sat 112 mm above the rig's, in the head, and every
    neck measurement with it (the same body's tilted scan, seed 344: 150 mm
    off). The cuts now stop once the perimeter (median of 3) has risen 15 %
    above its lowest (the jaw), and the short neck's rule finds it."""
    for cfg in (random_config(354, units="m"), variant_config("tilted", 344, units="m")):
        sc, tr = _scan("c_girl_8y_abd25_elb5_booth", cfg)     # 137 and 150 mm before
        r = o3dbody.process(geometry_from_arrays(sc.points))
        assert _mm(r, tr["joints"]["neck"], r.joints["neck"]) < 25.0, cfg.seed


def test_armpit_whose_first_arm_loop_was_a_shred_of_the_arm():
    """c_boy_9y_abd20_elb0_hand10's floorless scan (seed 340): the first cut
    with a loop beside the torso held only a 15-point shred of the arm's
    outer side (the torso's loop already took in the rest), and its branch
    ended a cut higher, never joining the torso: the run was refused. The
    join is now sought again from the cuts below, where the arm's whole loop
    lies beside the torso; the armpit lands 10 mm from the rig's."""
    sc, tr = _scan("c_boy_9y_abd20_elb0_hand10_booth", variant_config("nofloor", 340))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    for k in ("armpit_left", "armpit_right"):
        assert _mm(r, tr["landmarks"][k], r.landmarks[k].position) < 20.0, k
    assert _mm(r, tr["joints"]["elbow_left"], r.joints["elbow_left"]) < 25.0


def test_crotch_whose_perineum_no_sensor_saw_from_either_side():
    """Two floorless and tilted scans (seed 1400) whose joined loop at the
    crotch has no column with a sample facing back and one facing front:
    both were refused. As a last resort before a refusal, any two samples of
    a column make its pair, at half the confidence: m_muscular_abd15's
    crotch lands 13 mm from the rig's; m_old_short_thighs' (thighs touching,
    the mid-line's pairs too sparse for the contact rule) goes through 59 mm
    low, and says so by its confidence."""
    for name, variant, tol in (("m_muscular_abd15_elb8_remesh", "tilted", 25.0),
                               ("m_old_short_thighs_abd25_elb4_booth", "nofloor", 80.0)):
        sc, tr = _scan(name, variant_config(variant, 1400))
        r = o3dbody.process(geometry_from_arrays(sc.points))
        mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
        got = r.frame.to_input(r.landmarks["crotch"].position)
        assert np.linalg.norm(got - tr["landmarks"]["crotch"]) * mm < tol, name
        assert r.landmarks["crotch"].confidence <= 0.5, name


def test_a_dead_sensor_does_not_turn_the_body_sideways():
    """m_slim_tall's heavy-noise scan (seed 1401, one sensor dead): the
    missing side spoilt the left-right mirror, the front-back one won by
    1.26x, and the body, read 0.43 m wide and 1.11 m deep over its upper
    half, was refused as not a standing person. A clear mirror whose normal
    spans less than half the other axis is now overruled by the width."""
    sc, tr = _scan("m_slim_tall", variant_config("noisy", 1401))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    left = r.frame.left / np.linalg.norm(r.frame.left)
    assert abs(left @ tr["frame"]["left"]) > 0.99
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    for k in ("armpit_left", "armpit_right", "crotch"):
        got = r.frame.to_input(r.landmarks[k].position)
        assert np.linalg.norm(got - tr["landmarks"][k]) * mm < 30.0, k


def test_touching_thighs_whose_grooves_the_scan_saw_sparsely():
    """Touching thighs whose grooves the mid-line's ray pairs caught at one
    level in three: no level had the contact rule's window of seen levels
    below it, so the legs' loops' join near the knees was the crotch
    (f_heavy_thighs floorless, seed 1401: 169 mm low, the hips 161 mm off;
    m_old_short_thighs' booth scan, seed 1400: 50 mm). The seen levels
    within the window's reach now make it where no level has the full
    window."""
    for name, variant, seed, tol in (("f_heavy_thighs_abd30_elb6_booth", "nofloor", 1401, 10.0),
                                     ("m_old_short_thighs_abd25_elb4_booth", "booth", 1400, 20.0)):
        sc, tr = _scan(name, variant_config(variant, seed))
        r = o3dbody.process(geometry_from_arrays(sc.points))
        mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
        up = np.asarray(tr["frame"]["up"], float)
        got = r.frame.to_input(r.landmarks["crotch"].position)
        assert abs(float((got - np.asarray(tr["landmarks"]["crotch"])) @ up)) * mm < tol, name


def test_an_arm_part_that_ran_into_a_leg_gives_no_finger_tip():
    """m_avg_clothed_abd30's heavy-noise scan (seed 1401, one sensor dead):
    a back-only shred of the torso and arm, 90 mm above the armpit, stayed
    apart from the torso long enough to pass for the left arm, whose part
    then ran on into the leg, and the finger tip, elbow and wrist were read
    at the foot and the knee. No arm reaches 2.2 times the armpit's height
    above the crotch from its armpit: the tip is missing with that reason,
    and the elbow and wrist with it, rather than made up; the run goes
    through with the right arm's joints where they belong."""
    sc, tr = _scan("m_avg_clothed_abd30_elb5_remesh", variant_config("noisy", 1401))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    assert "finger_tip_left" not in r.landmarks
    assert "ran on into the body" in r.missing["finger_tip_left"]
    assert "elbow_left" not in r.joints and "wrist_left" not in r.joints
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    got = r.frame.to_input(r.joints["wrist_right"])
    assert np.linalg.norm(got - tr["joints"]["wrist_right"]) * mm < 25.0


def test_arm_loop_that_took_in_a_shred_of_the_torso_has_joined_it():
    """m_muscular_abd15's heavy-noise scan (seed 1401, one sensor dead): the
    torso's loop lost the back of its left side to the shadow, and the arm's
    loop, followed up, took in that shred one cut higher. That cut passed
    for the last separated one, so the armpit sat between the torso's loop
    and the shred (92 mm off), the arm's part ran on into the leg, and the
    left finger tip, elbow and wrist were dropped as out of reach. An arm
    loop that takes in a loop medial of it has joined the torso, and the
    armpit's gap starts at the shred's edge: armpit 13 mm from the rig's,
    the left arm and leg joints within 25 mm."""
    sc, tr = _scan("m_muscular_abd15_elb8_remesh", variant_config("noisy", 1401))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    got = r.frame.to_input(r.landmarks["armpit_left"].position)
    assert np.linalg.norm(got - tr["landmarks"]["armpit_left"]) * mm < 20.0
    for k in ("shoulder_left", "elbow_left", "wrist_left", "hip_left", "knee_left",
              "ankle_left"):
        got = r.frame.to_input(r.joints[k])
        assert np.linalg.norm(got - tr["joints"][k]) * mm < 25.0, k


def test_armpit_gap_starts_at_the_torso_shred_beside_the_torso_loop():
    """m_avg_clothed_abd30's booth scan (seed 1400): at the last separated
    cut under the right armpit, a 61-point loop of the torso's side reached
    14 mm further out than the torso's loop and joined the same loop above.
    The gap between torso and arm was taken from the torso's loop, so the
    thinnest ray pair lay on that shred and the armpit 100 mm off (the
    shoulder 96 mm). The gap starts at the shred's edge now: armpit 19 mm,
    shoulder 10 mm from the rig's."""
    sc, tr = _scan("m_avg_clothed_abd30_elb5_remesh", variant_config("booth", 1400))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    got = r.frame.to_input(r.landmarks["armpit_right"].position)
    assert np.linalg.norm(got - tr["landmarks"]["armpit_right"]) * mm < 30.0
    got = r.frame.to_input(r.joints["shoulder_right"])
    assert np.linalg.norm(got - tr["joints"]["shoulder_right"]) * mm < 25.0


def test_touching_thighs_whose_grooves_begin_past_a_hole():
    """f_heavy_thighs' floorless scan (seed 1406): the sensors missed the
    perineum (no ray pair at the legs' join) and the mid-line's grooves are
    seen just under it and again 93 mm lower, past a hole, where the contact
    rule's window was first complete: that level was the crotch, 88 mm low.
    The crotch is now the top of the run of levels whose depth is level
    with it: 5 mm from the rig's."""
    sc, tr = _scan("f_heavy_thighs_abd30_elb6_booth", variant_config("nofloor", 1406))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    up = np.asarray(tr["frame"]["up"], float)
    got = r.frame.to_input(r.landmarks["crotch"].position)
    assert abs(float((got - np.asarray(tr["landmarks"]["crotch"])) @ up)) * mm < 15.0



def test_stray_points_behind_a_cut_scans_head_are_not_its_nose():
    """m_avg's depth-camera scan (seed 1406: legs cut off, no feet to say
    where the front is): three sections of the head had 3-4 stray points
    behind it, which read as the narrowest protrusion, a nose at the back,
    and outvoted the neck's lean; the body was turned back to front (its
    left and right swapped, hands 1.1 m off). A protrusion needs
    FACE_MIN_POINTS points now: the front is right."""
    sc, tr = _scan("m_avg", variant_config("kinect", 1406))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    assert float(np.dot(r.frame.front, tr["frame"]["front"])) > np.cos(np.radians(10.0))


def test_an_arm_part_that_stops_at_the_hip_is_mirrored_from_the_other():
    """f_slim_short_bun's Kinect scan (seed 1410): the camera, at one height,
    never saw between the left forearm and the hip, so the left arm part
    stopped at their join (its tip 0.51 of the armpit's height above the
    crotch from the armpit, every arm 1.13-1.51) and its elbow, wrist and
    tip, read on the upper arm, lay 93, 162 and 323 mm off. They are now the
    right arm's, mirrored across the plane midway between the armpits,
    listed as estimated: 14, 4 and 32 mm."""
    sc, tr = _scan("f_slim_short_bun_abd25_elb4_booth", variant_config("kinect", 1410))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[tr["units"]]
    for k, lim in (("elbow_left", 30.0), ("wrist_left", 30.0), ("hand_tip_left", 45.0)):
        got = r.frame.to_input(r.joints[k])
        assert np.linalg.norm(got - tr["joints"][k]) * mm < lim, k
    assert "mirrored from the right arm" in r.estimated["joint:wrist_left"]
    assert "mirrored from the right arm" in r.estimated["finger_tip_left"]
    assert "joint:wrist_right" not in r.estimated


def test_mirror_short_arms_only_with_one_arm_short():
    from o3dbody.landmarks.model import Landmark
    from o3dbody.skeleton import mirror_short_arms

    def lm(**kw):
        return {k: Landmark(np.array(v, float), "I", 1.0) for k, v in kw.items()}

    base = dict(armpit_left=[0.15, 1.3, 0.0], armpit_right=[-0.13, 1.3, 0.0],
                crotch=[0.01, 0.85, 0.0])
    joints = {"elbow_right": np.array([-0.25, 1.05, 0.01]),
              "wrist_right": np.array([-0.30, 0.82, 0.02])}
    ok = lm(**base, finger_tip_left=[0.32, 0.72, 0.03], finger_tip_right=[-0.33, 0.72, 0.03])
    assert mirror_short_arms(ok, joints) == ({}, {}, {})
    short = lm(**base, finger_tip_left=[0.25, 1.10, 0.0], finger_tip_right=[-0.33, 0.72, 0.03])
    tips, moved, why = mirror_short_arms(short, joints)
    # mirrored across x = 0.01, midway between the armpits
    assert np.allclose(tips["finger_tip_left"].position, [0.35, 0.72, 0.03])
    assert np.allclose(moved["wrist_left"], [0.32, 0.82, 0.02])
    assert np.allclose(moved["elbow_left"], [0.27, 1.05, 0.01])
    assert set(why) == {"finger_tip_left", "wrist_left", "elbow_left"}
    both = lm(**base, finger_tip_left=[0.25, 1.10, 0.0], finger_tip_right=[-0.23, 1.10, 0.0])
    assert mirror_short_arms(both, joints) == ({}, {}, {})


def test_a_tall_subjects_depth_camera_scan_is_not_turned_upside_down():
    """m_slim_tall_abd30's turntable capture (seed 1406): the camera cuts
    the shins off and the top of the head, so the ends' areas hardly differ
    and the head was asked; upside down, the cut shins over the knees (apart
    legs, wider than the knees) passed for a head on a neck between
    shoulders, the body was turned upside down and refused (exit 7). A neck
    is one loop: the ends' areas decide, and it goes through the right way
    up."""
    sc, tr = _scan("m_slim_tall_abd30_elb0_hand15_booth", variant_config("kinect", 1406))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    up = r.frame.up / np.linalg.norm(r.frame.up)
    assert up @ tr["frame"]["up"] > np.cos(np.radians(3.0))
    assert _mm(r, tr["landmarks"]["armpit_left"], r.landmarks["armpit_left"].position) < 40


def test_a_scan_cut_at_both_ends_has_no_heights():
    """m_slim_tall's turntable capture (seed 1406) shows neither the feet
    nor the top of the head: the armpits lie so close under the scan's top
    that a floor under them would lie above the scan's lowest point. The
    cut shins stood in for the sole, and every height (stature 640 mm
    short, the cervicale 640 mm low) came out as if measured, at full
    confidence, and the ankles, knees and toes were estimated a share of
    the stature above the cut. Now the heights are missing with the
    reason, the stature is listed as estimated, a lower bound at low
    confidence, and the leg's end joints are out of view."""
    sc, tr = _scan("m_slim_tall", variant_config("kinect", 1406))
    r = o3dbody.process(geometry_from_arrays(sc.points))
    doc = r.to_json()
    for k in ("cervicale_height", "acromion_height_left", "waist_height", "crotch_height"):
        assert k not in doc["measurements"], k
        assert "top of the head are out of view" in doc["missing"][f"measurement:{k}"]
    assert "at least the scan's height" in doc["estimated"]["measurement:stature"]
    assert doc["measurement_details"]["stature"]["confidence"] < 0.5
    assert doc["measurements"]["stature"] < tr["stature"]      # both in the scan's units
    # girths need no floor: still there
    assert "waist_girth" in doc["measurements"] and "neck_girth" in doc["measurements"]
    # nor is there a sole to put an ankle a share of the stature above it
    # (estimated on the cut shins, 420-445 mm off, the knees 190 mm)
    for s in ("left", "right"):
        for j in ("ankle", "knee", "toe"):
            assert f"{j}_{s}" not in doc["joints"], (j, s)
        assert "out of view" in doc["missing"][f"toe_tip_{s}"]
        assert "out of view" in doc["missing"][f"joint:ankle_{s}"]
