"""Tests of the MakeHuman test bodies (data/bodies) and tools.makehuman.

Fast and offline.  The regeneration test needs the anny 0.6.2 wheel locally
($O3DBODY_ANNY_WHEEL or /tmp/anny/anny-0.6.2-py3-none-any.whl) and is
skipped otherwise.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from tools import makehuman as mh

ROOT = Path(__file__).resolve().parent.parent
BODIES = mh.list_bodies()
SIDES = ("left", "right")
# joints that are surface points by definition (not strictly inside)
SURFACE_JOINTS = {"head_top", "hand_tip_left", "hand_tip_right"}
CONTRACT_JOINTS = ["head_top", "neck", "chest", "waist", "pelvis"] + [
    f"{j}_{s}" for j in ("shoulder", "elbow", "wrist", "hand_tip", "hip", "knee", "ankle", "toe")
    for s in SIDES]


# bodies finished as a booth scanner delivers them (tools/make_bodies.py
# REAL): remeshed, open (holes at the crown, soles, hand tips), a few stray
# shells; their truth is the source body's (the rig's), so the tests of a
# closed MakeHuman mesh and of landmarks on its own surface do not apply
FINISHED = {n for n in BODIES if "booth" in mh.load_body(n)[2]}


@pytest.fixture(scope="module", params=BODIES)
def body(request):
    v, t, truth = mh.load_body(request.param)
    return request.param, v, t, truth


def _closed_only(name):
    if name in FINISHED:
        pytest.skip("a booth-finished body is open and remeshed (test_booth_finish)")


def _inside(vertices, triangles, point, direction=(0.31, 0.93, 0.17)):
    """Ray-parity point-in-mesh test (Moller-Trumbore), independent of the module."""
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    a = vertices[triangles[:, 0]]
    e1 = vertices[triangles[:, 1]] - a
    e2 = vertices[triangles[:, 2]] - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = 1.0 / det
        s = point - a
        u = f * np.einsum("ij,ij->i", s, h)
        q = np.cross(s, e1)
        w = f * (q @ d)
        t = f * np.einsum("ij,ij->i", e2, q)
    hits = (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
    return int(hits.sum()) % 2 == 1


# ---------------------------------------------------------------- collection
def test_collection():
    truths = [mh.load_body(n)[2] for n in BODIES]
    rest = [t for t in truths if t["pose"] is None]
    posed = [t for t in truths if t["pose"] is not None]
    adults = [t for t in rest if t["age_years"] >= 18]
    children = [t for t in rest if t["age_years"] <= 12]
    assert len(adults) >= 8 and len(children) >= 1 and len(posed) >= 6
    assert {t["macros_resolved"]["gender"] for t in adults} >= {0.0, 1.0}
    w = [t["macros_resolved"]["weight"] for t in adults]
    m = [t["macros_resolved"]["muscle"] for t in adults]
    assert min(w) <= 0.15 and max(w) >= 0.9 and min(m) <= 0.1 and max(m) >= 0.9
    assert all(8 <= t["age_years"] <= 10 for t in children)
    total = sum(p.stat().st_size for p in mh.DATA_DIR.rglob("*") if p.is_file())
    assert total < 20e6, f"data/ is {total / 1e6:.1f} MB"


# ---------------------------------------------------------------- per body
def test_format(body):
    name, v, t, truth = body
    assert truth["schema"] == mh.TRUTH_SCHEMA and truth["name"] == name
    assert truth["units"] == "m" and truth["source"].startswith("MakeHuman via anny 0.6.2")
    assert truth["frame"] == {"up": [0, 1, 0], "front": [0, 0, 1], "left": [1, 0, 0]}
    assert v.shape == (truth["vertex_count"], 3) and t.shape == (truth["triangle_count"], 3)
    assert t.min() == 0 and t.max() == len(v) - 1
    if name not in FINISHED:
        assert len(mh.base_vertex_ids(truth)) == len(v)
    assert set(CONTRACT_JOINTS) <= set(truth["joints"])
    assert set(truth["landmarks"]) >= {"calvaria", "armpit_left", "armpit_right", "crotch"}
    for k, b in truth["rig_mapping"].items():
        assert b.split(":")[0] in truth["bones"], k


def test_closed_single_component(body):
    name, v, t, _ = body
    _closed_only(name)
    rep = mh.mesh_topology_report(t)
    assert rep["components"] == 1 and rep["boundary_edges"] == 0 and rep["nonmanifold_edges"] == 0
    # outward orientation: positive signed volume, roughly a human's
    vol = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
    assert 0.015 < vol < 0.2


def test_frame_and_stature(body):
    name, v, _, truth = body
    if name in FINISHED:   # remeshed: soles and crown within a voxel of the source's
        assert abs(v[:, 1].min()) < 0.01
        assert truth["stature"] == pytest.approx(v[:, 1].max() - v[:, 1].min(), abs=0.015)
    else:
        assert abs(v[:, 1].min()) < 1e-6  # soles on y = 0
        assert truth["stature"] == pytest.approx(v[:, 1].max() - v[:, 1].min(), abs=2e-6)
    if truth["age_years"] >= 18:
        assert 1.40 < truth["stature"] < 2.10
    else:
        assert 1.0 < truth["stature"] < 1.45
    j = truth["joints"]
    # faces +Z: toes ahead of the ankles; left at +X
    for s, sign in (("left", 1), ("right", -1)):
        assert j[f"toe_{s}"][2] > j[f"ankle_{s}"][2] + 0.02
        for k in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "hand_tip", "toe"):
            assert sign * j[f"{k}_{s}"][0] > 0.03, (k, s)
        assert sign * truth["landmarks"][f"armpit_{s}"][0] > 0.05


def test_surface_faces_plus_z_left_plus_x(body):
    _, v, _, truth = body
    j = truth["joints"]
    head = v[v[:, 1] > j["neck"][1] + 0.05]
    cz = 0.5 * (head[:, 2].max() + head[:, 2].min())
    nose = head[np.argmax(head[:, 2])]
    assert abs(nose[0]) < 0.01 and nose[1] < head[:, 1].max() - 0.05  # the nose, not the crown
    feet = v[v[:, 1] < 0.03]
    az = 0.5 * (j["ankle_left"][2] + j["ankle_right"][2])
    assert feet[:, 2].max() - az > 2 * (az - feet[:, 2].min())  # toes forward, heels short
    assert head[:, 2].max() - cz > 0.05
    # the left-side limb joints are nearest to left-side (x > 0) vertices
    hand = v[np.argmin(np.linalg.norm(v - j["wrist_left"], axis=1))]
    assert hand[0] > 0.1


def test_children_shorter_than_adults():
    st = {n: mh.load_body(n)[2] for n in BODIES}
    kids = [t["stature"] for t in st.values() if t["age_years"] < 18]
    adults = [t["stature"] for t in st.values() if t["age_years"] >= 18]
    assert max(kids) < min(adults)


def test_joints_in_bbox_and_inside(body):
    name, v, t, truth = body
    tol = 0.015 if name in FINISHED else 1e-6     # crown and hand tips cut open
    lo, hi = v.min(0) - tol, v.max(0) + tol
    for k, p in truth["joints"].items():
        p = np.asarray(p)
        assert np.all(p >= lo) and np.all(p <= hi), k
        if k not in SURFACE_JOINTS and name not in FINISHED:   # parity needs a closed mesh
            assert _inside(v, t, p), f"{k} not inside the surface"


def test_anatomical_order(body):
    _, v, _, truth = body
    j = {k: np.asarray(p) for k, p in truth["joints"].items()}
    lm = {k: np.asarray(p) for k, p in truth["landmarks"].items()}
    y = lambda k: j[k][1]  # noqa: E731
    assert y("head_top") > y("neck") > y("chest") > y("waist") > y("pelvis")
    for s in SIDES:
        assert y(f"neck") > y(f"shoulder_{s}") > y(f"elbow_{s}") > y(f"wrist_{s}") > y(f"hand_tip_{s}")
        assert y(f"pelvis") > y(f"knee_{s}")
        assert y(f"hip_{s}") > y(f"knee_{s}") > y(f"ankle_{s}") > y(f"toe_{s}") > 0
        se = np.linalg.norm(j[f"elbow_{s}"] - j[f"shoulder_{s}"])
        sw = np.linalg.norm(j[f"wrist_{s}"] - j[f"shoulder_{s}"])
        ew = np.linalg.norm(j[f"wrist_{s}"] - j[f"elbow_{s}"])
        assert se < sw and ew < sw  # elbow between shoulder and wrist
        # hip joint above and lateral of the crotch
        assert y(f"hip_{s}") > lm["crotch"][1] + 0.03
        assert abs(j[f"hip_{s}"][0]) > abs(lm["crotch"][0]) + 0.05
        # armpit below the shoulder joint, above the elbow, near the shoulder in x
        a = lm[f"armpit_{s}"]
        assert y(f"elbow_{s}") < a[1] < y(f"shoulder_{s}") - 0.02
        assert abs(a[0] - j[f"shoulder_{s}"][0]) < 0.06
    assert lm["crotch"][1] < y("pelvis") and lm["crotch"][1] > max(y("knee_left"), y("knee_right"))


def test_landmark_definitions(body):
    name, v, t, truth = body
    _closed_only(name)
    lm, j = truth["landmarks"], truth["joints"]
    top = v[np.argmax(v[:, 1])]
    np.testing.assert_allclose(lm["calvaria"], top, atol=2e-6)
    np.testing.assert_allclose(j["head_top"], lm["calvaria"], atol=0)
    planes = {"armpit_left": ("shoulder", lm["armpit_left"]),
              "armpit_right": ("shoulder", lm["armpit_right"]), "crotch": ("hip", lm["crotch"])}
    for name, (joint, p) in planes.items():
        z0 = 0.5 * (j[f"{joint}_left"][2] + j[f"{joint}_right"][2])
        assert p[2] == pytest.approx(z0, abs=2e-6), name
        # on the surface: on a segment of the section contour
        seg = mh.plane_section(v, t, 2, z0)[:, :, :2]
        a, b = seg[:, 0], seg[:, 1]
        ab = b - a
        s = np.clip(np.einsum("ij,ij->i", np.asarray(p[:2]) - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        d = np.linalg.norm(a + s[:, None] * ab - np.asarray(p[:2]), axis=1)
        assert d.min() < 3e-6, name
        # apex of a gap: just below it (between the walls) is outside the body
        below = np.array([p[0], p[1] - 5e-4, p[2]])
        assert not _inside(v, t, below), name


def test_symmetric_bodies_are_mirror_symmetric(body):
    _, _, _, truth = body
    j = truth["joints"]
    for k in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "toe", "hand_tip"):
        l, r = np.asarray(j[f"{k}_left"]), np.asarray(j[f"{k}_right"])
        np.testing.assert_allclose(l, r * [-1, 1, 1], atol=1e-5, err_msg=k)
    a, b = truth["landmarks"]["armpit_left"], truth["landmarks"]["armpit_right"]
    np.testing.assert_allclose(a, np.asarray(b) * [-1, 1, 1], atol=1.5e-3)


def test_pose_angles(body):
    _, _, _, truth = body
    ang = truth["limb_angles_deg"]
    pose = truth["pose"]
    if pose is None:
        assert 35 < ang["arm_abduction_left"] < 50  # MakeHuman's A pose
        return
    req = pose["requested"]
    for s in SIDES:
        if "arm_abduction" in req:
            assert ang[f"arm_abduction_{s}"] == pytest.approx(req["arm_abduction"], abs=1.0)
        flex = req.get("arm_flexion", 0.0)
        rest = pose["rest_angles_deg"]
        assert ang[f"arm_flexion_{s}"] - rest[f"arm_flexion_{s}"] == pytest.approx(flex, abs=1.5)
        assert ang[f"leg_abduction_{s}"] - rest[f"leg_abduction_{s}"] == pytest.approx(
            req.get("leg_abduction_delta", 0.0), abs=0.01)
    if "booth" not in truth:   # touching thighs and near-straight arms do cross
        assert not any(pose["self_crossings"].values())
    # bones are rigid: posed segment lengths equal the rest body's
    rest = mh.load_body(pose["rest_body"])[2]["joints"]
    for a, b in (("shoulder", "elbow"), ("elbow", "wrist"), ("hip", "knee"), ("knee", "ankle")):
        for s in SIDES:
            L = np.linalg.norm(np.subtract(truth["joints"][f"{b}_{s}"], truth["joints"][f"{a}_{s}"]))
            L0 = np.linalg.norm(np.subtract(rest[f"{b}_{s}"], rest[f"{a}_{s}"]))
            assert L == pytest.approx(L0, abs=3e-6)


@pytest.mark.parametrize("name", sorted(FINISHED))
def test_booth_finish(name):
    """What a booth's software delivers: 15-20 k vertices, open at the stated
    holes (crown, hand tips; soles cut), one body shell with at most a few
    stray shells, and the truth of the source body beside it."""
    v, t, truth = mh.load_body(name)
    b = truth["booth"]
    assert b["vertex_count"] == len(v) and b["triangle_count"] == len(t)
    assert 10_000 < len(v) < 25_000
    rep = mh.mesh_topology_report(t)
    assert rep["boundary_edges"] > 100 and rep["components"] <= 4
    for h in b["holes"]:
        d = np.linalg.norm(v - np.asarray(h["centre"]), axis=1)
        assert d.min() > 0.5 * h["radius"], h
    # the source body's landmarks lie on or near this surface (a remesh
    # fills the narrow top of a wedge: the armpit of arms 15 deg out)
    for k in ("armpit_left", "armpit_right", "crotch"):
        d = np.linalg.norm(v - np.asarray(truth["landmarks"][k]), axis=1).min()
        assert d < 0.04, (k, d)


# ---------------------------------------------------------------- pure functions
def test_macro_weights():
    w = mh.macro_component_weights({"age": mh.years_to_age(9), "gender": 0.25, "height": 0.5})
    assert w["baby"] == pytest.approx(1 / 9) and w["child"] == pytest.approx(8 / 9)
    assert w["young"] == 0 and w["old"] == 0
    assert w["female"] == 0.75 and w["male"] == 0.25
    assert w["minheight"] == 0 and w["maxheight"] == 0  # 0.5 = the base's height
    assert w["african"] == pytest.approx(1 / 3)
    w = mh.macro_component_weights({"weight": 0.8, "proportions": 0.2, "african": 2, "asian": 0, "caucasian": 2})
    assert w["maxweight"] == pytest.approx(0.6) and w["averageweight"] == pytest.approx(0.4)
    assert w["uncommonproportions"] == pytest.approx(0.6) and w["idealproportions"] == 0
    assert w["african"] == 0.5 and w["asian"] == 0
    assert mh.age_to_years(0.1875) == 10 and mh.age_to_years(0.5) == 25 and mh.age_to_years(1) == 90
    with pytest.raises(ValueError):
        mh.macro_component_weights({"wieght": 0.3})


def test_target_weights_are_products():
    names = ["x/targets/macrodetails/universal-female-young-maxmuscle-minweight.target.gz",
             "x/targets/macrodetails/height/male-young-averagemuscle-averageweight-maxheight.target.gz",
             "x/targets/macrodetails/asian-female-young.target.gz",
             "x/targets/breast/breast-dist-decr.target.gz"]
    m = {"gender": 0.3, "muscle": 0.9, "weight": 0.2, "height": 0.75, "african": 1, "asian": 1, "caucasian": 2}
    tw = mh.target_weights(m, names)
    assert tw[names[0]] == pytest.approx(0.7 * 1.0 * 0.8 * 0.6)
    assert tw[names[1]] == pytest.approx(0.3 * 1.0 * 0.2 * 0.4 * 0.5)  # avgmuscle 0.2, avgweight 0.4
    assert tw[names[2]] == pytest.approx(0.25 * 0.7)
    assert names[3] not in tw


def test_pose_transforms_and_skin():
    parents = np.array([-1, 0, 1])
    heads = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0]])
    R90 = mh.rotation_matrix([0, 0, 1], 90)
    R, t = mh.pose_transforms(parents, heads, {1: R90})
    np.testing.assert_allclose(R[2] @ heads[2] + t[2], [-1, 1, 0], atol=1e-12)
    np.testing.assert_allclose(R[0], np.eye(3))
    verts = np.array([[0, 3, 0], [0, 1, 0], [0.0, 1.5, 0]])
    coo = (np.array([0, 1, 2, 2]), np.array([2, 0, 1, 0]), np.array([1, 1, 0.5, 0.5]))
    out = mh.skin(verts, coo, R, t)
    np.testing.assert_allclose(out[0], [-2, 1, 0], atol=1e-12)
    np.testing.assert_allclose(out[1], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(out[2], 0.5 * (np.array([-0.5, 1, 0]) + [0, 1.5, 0]), atol=1e-12)
    # rotation sense used for abduction: +z turns "down" towards +x (left arm)
    np.testing.assert_allclose(mh.rotation_matrix([0, 0, 1], 30) @ [0, -1, 0],
                               [np.sin(np.radians(30)), -np.cos(np.radians(30)), 0], atol=1e-12)


def _prism(poly, z=(-1.0, 1.0)):
    """Side walls of a polygon extruded along z (sections at |z|<1 are the polygon)."""
    n = len(poly)
    v = np.array([[x, y, z[0]] for x, y in poly] + [[x, y, z[1]] for x, y in poly])
    tri = []
    for i in range(n):
        j = (i + 1) % n
        tri += [(i, j, n + j), (i, n + j, n + i)]
    return v, np.array(tri)


def test_gap_apex_exact_on_synthetic_section():
    # an inverted U: two "legs" joined above a gap whose ceiling peaks at (0.1, 2)
    poly = [(-2, 0), (-0.5, 0), (-0.5, 1.5), (0.1, 2.0), (0.5, 1.5), (0.5, 0), (2, 0), (2, 4), (-2, 4)]
    v, t = _prism(poly)
    apex = mh.gap_apex(v, t, 0.0, y_seed=0.5, x_seed=0.0)
    np.testing.assert_allclose(apex, [0.1, 2.0, 0.0], atol=1e-3)
    assert apex[1] <= 2.0 + 1e-12
    # no gap (seed inside) and an open gap give None
    assert mh.gap_apex(v, t, 0.0, y_seed=0.5, x_seed=-1.0) is None
    v2, t2 = _prism([(-2, 0), (-0.5, 0), (-0.5, 4), (0.5, 4), (0.5, 0), (2, 0), (2, 5), (-2, 5)][::1])
    assert mh.gap_apex(v2, t2, 0.0, y_seed=0.5, x_seed=0.0)[1] == pytest.approx(4.0)


def test_ply_roundtrip(tmp_path):
    v = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32).astype(float)
    t = np.array([[0, 1, 2], [2, 3, 4]])
    mh.write_ply(tmp_path / "a.ply", v, t)
    v2, t2 = mh.read_ply(tmp_path / "a.ply")
    np.testing.assert_array_equal(v, v2)
    np.testing.assert_array_equal(t, t2)


def test_load_body_by_path_and_errors():
    name = BODIES[0]
    v1, _, t1 = mh.load_body(name)
    v2, _, t2 = mh.load_body(mh.BODIES_DIR / f"{name}.ply")
    np.testing.assert_array_equal(v1, v2)
    assert t1 == t2
    with pytest.raises(FileNotFoundError):
        mh.load_body("no_such_body")


# ---------------------------------------------------------------- regeneration
def _wheel() -> Path | None:
    for p in (os.environ.get("O3DBODY_ANNY_WHEEL"), "/tmp/anny/anny-0.6.2-py3-none-any.whl"):
        if p and Path(p).is_file():
            return Path(p)
    return None


@pytest.mark.parametrize("name", ["f_heavy_abd50_leg8"])
def test_regenerate_reproduces_committed(name):
    wheel = _wheel()
    if wheel is None:
        pytest.skip("anny 0.6.2 wheel not available locally (set O3DBODY_ANNY_WHEEL "
                    "or put it at /tmp/anny/anny-0.6.2-py3-none-any.whl)")
    v0, t0, truth0 = mh.load_body(name)
    from tools import make_bodies
    # the committed truth must record exactly the script's parameters
    if truth0["pose"] is None:
        macros, pose = make_bodies.BODIES[name], None
    else:
        rest, pose = make_bodies.POSED[name]
        macros = make_bodies.BODIES[rest]
        assert truth0["pose"]["requested"] == pose and truth0["pose"]["rest_body"] == rest
    assert truth0["macros"] == {k: float(v) for k, v in sorted(macros.items())}
    v, t, truth = mh.make_body(mh.Assets.from_wheel(wheel), name, truth0["macros"],
                               truth0["pose"] and truth0["pose"]["requested"])
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_allclose(v, v0, atol=1e-6)
    assert truth["stature"] == pytest.approx(truth0["stature"], abs=2e-6)
    for group in ("joints", "landmarks"):
        assert truth[group].keys() == truth0[group].keys()
        for k in truth[group]:
            np.testing.assert_allclose(truth[group][k], truth0[group][k], atol=2e-6, err_msg=k)
    roundtrip = json.loads(json.dumps(truth))
    for k in ("rig_mapping", "base_vertex_index", "target_weights", "macros_resolved",
              "vertex_count", "triangle_count"):
        assert roundtrip[k] == truth0[k], k
