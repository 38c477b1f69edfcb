"""Feature points and skeleton against the MakeHuman truth (data/bodies).

Fast: two bodies through ``o3dbody.process`` (one of them rotated into a
millimetre, z-up scanner frame), plus synthetic stick bodies for the
"missing with a reason" paths. Tolerances are a few times the measured
errors (see :mod:`o3dbody.landmarks` and :mod:`o3dbody.skeleton`), loose enough
for platform noise, tight enough to catch a wrong part or a broken rule.
"""

from __future__ import annotations

import numpy as np
import pytest

import o3dbody
from tools import makehuman as mh
from o3dbody.errors import FeatureError
from o3dbody.io.read import geometry_from_arrays
from o3dbody.landmarks import PARTS
from o3dbody.pipeline import find_points
from o3dbody.skeleton import BONES, JOINTS, build_skeleton
from o3dbody.tolerances import RULES

SIDES = ("left", "right")
#: per-joint tolerance (mm) on the bundled meshes
TOL = {"elbow": 40, "wrist": 25, "knee": 35, "ankle": 30, "shoulder": 40, "hip": 45,
       "neck": 30, "armpit": 30, "crotch": 30}


def _group(name: str) -> str:
    return name.split("_")[0]


def _errors(result, truth, scale=1000.0):
    """mm errors of the contract joints and the armpit/crotch landmarks, in
    the input frame."""
    fr = result.frame
    out = {}
    for k, v in truth["joints"].items():
        if _group(k) in TOL and k in result.joints:
            out[k] = float(np.linalg.norm(fr.to_input(result.joints[k]) - np.asarray(v))) * scale
    for k in ("armpit_left", "armpit_right", "crotch"):
        if k in result.landmarks:
            out[k] = float(np.linalg.norm(fr.to_input(result.landmarks[k].position)
                                          - np.asarray(truth["landmarks"][k]))) * scale
    return out


@pytest.fixture(scope="module", params=["m_avg", "f_heavy_abd50_leg8"])
def processed(request):
    v, t, truth = mh.load_body(request.param)
    return request.param, o3dbody.process(geometry_from_arrays(v, t)), truth


def test_every_joint_and_class_one_point(processed):
    name, r, truth = processed
    assert set(JOINTS) <= set(r.joints), f"{name}: missing {set(JOINTS) - set(r.joints)}"
    for k in ("calvaria", "neck", "crotch") + tuple(
            f"{p}_{s}" for p in ("armpit", "shoulder", "finger_tip", "toe_tip") for s in SIDES):
        assert k in r.landmarks, f"{name}: no {k} ({r.missing.get(k)})"
    # one tree rooted at the pelvis
    children = [c for _, c in r.bones]
    assert len(children) == len(set(children)) == len(JOINTS) - 1
    assert "pelvis" not in children


def test_the_wrist_is_the_rigs_not_the_plateaus_end(processed):
    """The forearm's plateau of near-minimal girth ends 3.5-6 mm beyond the
    rig's wrist on every bundled body (m_avg +5.8, f_heavy_abd50_leg8 +3.5
    mm along the forearm): the wrist is moved back by RULES['wrist_back']."""
    name, r, truth = processed
    fr = r.frame
    for s in SIDES:
        e, w = (np.asarray(truth["joints"][f"{k}_{s}"]) for k in ("elbow", "wrist"))
        ax = (w - e) / np.linalg.norm(w - e)
        along = float((fr.to_input(r.joints[f"wrist_{s}"]) - w) @ ax) * 1000.0
        assert abs(along) < 2.5, (name, s, along)

def test_the_neck_does_not_snap_to_the_cut_grid(processed):
    """The neck's height is where the perimeter's fall rate crosses
    RULES['neck_settle'] between two cuts, not the first cut past it:
    moving the cut grid by a quarter, half and three quarters of a spacing
    moves it by at most 1.5 mm (0.8-0.9 on these bodies; snapped to the
    first cut it moved 3.4-3.6 mm, a cut's spacing being 4.6-4.8)."""
    from o3dbody.landmarks import BodySlabs, find_class_one

    name, r, _ = processed
    s = r.clean.link * r.frame.scale
    B = BodySlabs(r.points, r.normals, s)
    ys = [find_class_one(BodySlabs(r.points, r.normals, s, floor=B.y0 - f * s)).levels["neck"]
          for f in (0.0, 0.25, 0.5, 0.75)]
    assert np.ptp(ys) * 1000.0 < 1.5, (name, np.round((np.array(ys) - ys[0]) * 1000.0, 2))


def test_the_ankle_height_does_not_follow_the_sex(processed):
    """The ankle joint stands ANKLE_HEIGHT of the stature above the sole: the
    foot's rise (where its section runs forward) lies 5-14 mm above the
    rig's ankle on the men, up to 10 mm below on the women (m_avg +5.9 and
    +4.7, f_heavy_abd50_leg8 -4.9 and -9.7 mm in ankle height); now +1.2 and
    -6.3 on both sides."""
    name, r, truth = processed
    v, _, _ = mh.load_body(name)
    got = r.to_json()["measurements"]          # heights above the sole, the input's metres
    for s in SIDES:
        dy = (got[f"ankle_height_{s}"] - (truth["joints"][f"ankle_{s}"][1] - v[:, 1].min())) * 1e3
        assert abs(dy) < 7.0, (name, s, round(dy, 1))


def test_a_foot_off_the_sole_keeps_its_rise():
    """A foot that does not reach the sole (its lowest 3.5 % of the stature
    cut away here) has its ankle where its section runs forward, not at the
    stature fraction above a sole it does not stand on."""
    from o3dbody.tolerances import ANKLE_HEIGHT

    v, t, _ = mh.load_body("m_avg")
    H = float(np.ptp(v[:, 1]))
    low = v[:, 1] < v[:, 1].min() + 0.035 * H
    cut = (v[:, 0] > 0) & low                       # the left foot's sole and heel
    keep = ~cut[t].any(axis=1)
    r = o3dbody.process(geometry_from_arrays(v, t[keep]))
    sole = float(v[:, 1].min())
    up = {s: float(r.frame.to_input(r.joints[f"ankle_{s}"])[1]) - sole for s in SIDES}
    assert abs(up["right"] - ANKLE_HEIGHT * H) < 1e-3, up
    assert abs(up["left"] - ANKLE_HEIGHT * H) > 2e-3, up


def test_joints_near_truth(processed):
    name, r, truth = processed
    err = _errors(r, truth)
    bad = {k: round(e) for k, e in err.items() if e > TOL[_group(k)]}
    assert not bad, f"{name}: joints beyond tolerance (mm): {bad}"
    assert np.median(list(err.values())) < 15.0, f"{name}: median {np.median(list(err.values()))}"


def test_parts_are_plausible(processed):
    name, r, truth = processed
    parts = r.parts
    p = r.points
    for s, sign in (("left", 1), ("right", -1)):
        arm = p[parts == PARTS[f"arm_{s}"]]
        leg = p[parts == PARTS[f"leg_{s}"]]
        assert len(arm) > 1000 and len(leg) > 3000
        assert np.all(sign * arm[:, 0] > 0), f"{name}: {s} arm crosses the centre line"
        assert leg[:, 1].max() < r.landmarks["calvaria"].position[1] * 0.6
        tip = r.landmarks[f"finger_tip_{s}"].position
        assert np.linalg.norm(tip - r.joints[f"wrist_{s}"]) < 0.3


def test_rotated_millimetre_input():
    """A z-up, yawed, millimetre copy of a body gives the same joints."""
    v, t, truth = mh.load_body("c_girl_8y")
    a = np.radians(37.0)
    # paper frame (Y up) -> z up, then a yaw about z, metres -> mm, shifted
    to_zup = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    yaw = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    R = yaw @ to_zup
    off = np.array([1200.0, -400.0, 35.0])
    vm = v @ R.T * 1000.0 + off
    r = o3dbody.process(geometry_from_arrays(vm, t))
    assert r.frame.units == "mm"
    assert set(JOINTS) <= set(r.joints)
    moved = {"joints": {k: (np.asarray(p) @ R.T * 1000.0 + off).tolist()
                        for k, p in truth["joints"].items()},
             "landmarks": {k: (np.asarray(p) @ R.T * 1000.0 + off).tolist()
                           for k, p in truth["landmarks"].items() if p is not None}}
    err = _errors(r, moved, scale=1.0)
    bad = {k: round(e) for k, e in err.items() if e > TOL[_group(k)]}
    assert not bad, f"rotated mm input: beyond tolerance (mm): {bad}"


def test_simulated_raw_scan():
    """A raw booth scan (noise, holes, flying pixels, any frame and units)."""
    from o3dbody.testing.simulate import random_config, simulate_scan

    v, t, truth = mh.load_body("f_avg")
    cfg = random_config(7)
    sc = simulate_scan(v, t, cfg)
    r = o3dbody.process(geometry_from_arrays(sc.points))
    assert set(JOINTS) <= set(r.joints)
    moved = sc.transform_truth(truth)
    moved["landmarks"] = {k: (p["position"] if isinstance(p, dict) else p)
                          for k, p in moved["landmarks"].items() if p is not None}
    per_mm = {"m": 1000.0, "cm": 10.0, "mm": 1.0}[cfg.units]
    err = _errors(r, moved, scale=per_mm)
    bad = {k: round(e) for k, e in err.items() if e > TOL[_group(k)]}
    assert not bad, f"scan: beyond tolerance (mm): {bad}"
    assert np.median(list(err.values())) < 20.0


# --------------------------------------------------------------------------- synthetic


def _cylinder(c, r, y0, y1, spacing, rz=None):
    """Points and outward normals on a vertical (elliptic) tube."""
    rz = r if rz is None else rz
    n_a = max(8, int(2 * np.pi * max(r, rz) / spacing))
    ys = np.arange(y0, y1, spacing)
    a = np.linspace(0, 2 * np.pi, n_a, endpoint=False)
    A, Y = np.meshgrid(a, ys)
    x = c[0] + r * np.cos(A)
    z = c[1] + rz * np.sin(A)
    n = np.stack([np.cos(A) / r, np.zeros_like(A), np.sin(A) / rz], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    pts, nrm = [np.stack([x, Y, z], -1).reshape(-1, 3)], [n.reshape(-1, 3)]
    # end caps (discs), normals along -Y / +Y
    g = np.arange(-max(r, rz), max(r, rz) + spacing, spacing)
    gx, gz = np.meshgrid(g, g)
    disc = (gx / r) ** 2 + (gz / rz) ** 2 < 1.0
    for yy, sign in ((y0, -1.0), (y1, 1.0)):
        q = np.stack([c[0] + gx[disc], np.full(disc.sum(), yy), c[1] + gz[disc]], -1)
        pts.append(q)
        nrm.append(np.tile([0.0, sign, 0.0], (len(q), 1)))
    return np.vstack(pts), np.vstack(nrm)


def _stick_body(arm_gap: float, leg_gap: float | None, spacing: float = 0.005):
    """A crude standing body of tubes: torso, neck, head, vertical arms at
    `arm_gap` from the torso, legs `leg_gap` apart (None: no legs, the torso
    goes down to the floor). Points inside another tube are dropped, so the
    surface is one closed skin where tubes touch."""
    tubes = [((0.0, 0.0), 0.16, 0.80, 1.42, 0.10),      # torso
             ((0.0, 0.0), 0.06, 1.40, 1.52, 0.06),      # neck
             ((0.0, 0.02), 0.09, 1.50, 1.72, 0.10)]     # head
    ax = 0.16 + arm_gap + 0.045
    tubes += [((s * ax, 0.0), 0.045, 0.72, 1.40, 0.045) for s in (1, -1)]
    if leg_gap is None:
        tubes += [((0.0, 0.0), 0.16, 0.02, 0.84, 0.10)]
    else:
        lx = 0.5 * leg_gap + 0.075
        tubes += [((s * lx, 0.0), 0.075, 0.02, 0.84, 0.075) for s in (1, -1)]
    # shoulders: a box of tube joining torso top and arms
    tubes += [((0.0, 0.0), ax + 0.045, 1.38, 1.44, 0.10)]
    pts, nrm = [], []
    for c, r, y0, y1, rz in tubes:
        p, n = _cylinder(c, r, y0, y1, spacing, rz)
        pts.append(p)
        nrm.append(n)
    p, n = np.vstack(pts), np.vstack(nrm)
    inside = np.zeros(len(p), bool)
    for c, r, y0, y1, rz in tubes:
        d = ((p[:, 0] - c[0]) / r) ** 2 + ((p[:, 2] - c[1]) / rz) ** 2
        inside |= (d < 0.97) & (p[:, 1] > y0 + 0.25 * spacing) & (p[:, 1] < y1 - 0.25 * spacing)
    return p[~inside], n[~inside], spacing


def test_arms_glued_to_torso_fail_with_the_reason():
    """The armpits are frame points: without them the parts cannot be told
    apart, nothing is estimated, the run fails naming the point and why."""
    p, n, s = _stick_body(arm_gap=0.0, leg_gap=0.06)
    with pytest.raises(FeatureError, match="armpit left was not found.*never separates"):
        find_points(p, n, s)


def test_a_skeleton_without_some_joints_keeps_only_whole_bones():
    p, n, s = _stick_body(arm_gap=0.05, leg_gap=0.06)
    f, j = find_points(p, n, s, strict=True)
    joints = {k: v for k, v in j.joints.items() if not k.startswith(("shoulder", "elbow"))}
    sk = build_skeleton(f.landmarks, joints)
    assert "shoulder_left" in sk.missing and "shoulder_left" not in sk.joints
    assert all(b[0] in sk.joints and b[1] in sk.joints for b in sk.bones)


def test_separated_stick_body_finds_class_one():
    p, n, s = _stick_body(arm_gap=0.05, leg_gap=0.06)
    f, _ = find_points(p, n, s)
    for side, sign in (("left", 1), ("right", -1)):
        pit = f.landmarks[f"armpit_{side}"].position
        # the gap's apex: between torso (0.16) and arm (0.21), under the shoulder block
        assert 0.155 < sign * pit[0] < 0.215
        assert 1.33 < pit[1] < 1.40
    cr = f.landmarks["crotch"].position
    assert abs(cr[0]) < 0.02 and 0.78 < cr[1] < 0.86


def test_legs_together_crotch_from_the_midline():
    """Legs pressed together from the crotch down: no gap to see, the crotch
    is where the mid-line's front and back meet the legs."""
    p, n, s = _stick_body(arm_gap=0.05, leg_gap=0.0)
    f, _ = find_points(p, n, s)
    cr = f.landmarks["crotch"].position
    assert abs(cr[0]) < 0.02 and 0.80 < cr[1] < 0.88


def test_no_key_points_raises():
    p, n, s = _stick_body(arm_gap=0.0, leg_gap=None)
    with pytest.raises(FeatureError):
        find_points(p, n, s)


def test_deterministic():
    p, n, s = _stick_body(arm_gap=0.05, leg_gap=0.06)
    (a, ja), (b, jb) = find_points(p, n, s), find_points(p, n, s)
    assert a.landmarks.keys() == b.landmarks.keys()
    for k in a.landmarks:
        assert np.array_equal(a.landmarks[k].position, b.landmarks[k].position)
    assert np.array_equal(a.parts, b.parts)
    assert ja.joints.keys() == jb.joints.keys()
    assert all(np.array_equal(ja.joints[k], jb.joints[k]) for k in ja.joints)


def test_rules_are_proportions():
    assert all(isinstance(v, float) and 0.0 < v < 10.0 for v in RULES.values())
    assert {("pelvis", "hip_left"), ("shoulder_left", "elbow_left")} <= set(BONES)
