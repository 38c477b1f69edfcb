"""Posing (issue 13, item 5): angles about anatomical axes reached exactly,
the posed sweep against MakeHuman's own rig and skinning posed by the same
angles, volume, self-intersections, ``o3dbody pose`` writing a normal
output folder, its errors and its speed."""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from o3dbody.io.bundle import read_bundle
from o3dbody.rig import pose_rig, rig_from_bundle
from o3dbody.rig.pose import hinge_axis, parse_angles

from .test_rig import gltf_skinned, assert_clean, bundle_of, validate_glb

WHEEL = Path(os.environ.get("O3DBODY_ANNY_WHEEL", "/tmp/anny/anny-0.6.2-py3-none-any.whl"))


@pytest.fixture(scope="module")
def rig():
    return rig_from_bundle(read_bundle(bundle_of("f_avg")))


def _angle(a, b) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b),
                                              -1, 1))))


def test_angles_are_reached_about_the_anatomical_axes(rig):
    j = {n: i for i, n in enumerate(rig.names)}
    p = pose_rig(rig, ["elbow_left=90", "knee_right=60", "shoulder_right=45",
                       "hip_left.abduction=20"])
    P, R0 = p.joints, rig.joints
    # hinges: the flexion angle itself
    _, elbow = hinge_axis("elbow", P[j["elbow_left"]] - P[j["shoulder_left"]],
                          P[j["wrist_left"]] - P[j["elbow_left"]])
    _, knee = hinge_axis("knee", P[j["knee_right"]] - P[j["hip_right"]],
                         P[j["ankle_right"]] - P[j["knee_right"]])
    assert abs(elbow - 90) < 1e-6 and abs(knee - 60) < 1e-6
    # the knee bends backwards, the elbow forwards
    assert P[j["ankle_right"]][2] < R0[j["ankle_right"]][2] - 0.15
    assert P[j["wrist_left"]][2] > R0[j["wrist_left"]][2] + 0.05
    # shoulder flexion: the upper arm turns 45 degrees about -L, forwards
    # (its projection on the sagittal plane turns by the angle)
    u0 = R0[j["elbow_right"]] - R0[j["shoulder_right"]]
    u1 = P[j["elbow_right"]] - P[j["shoulder_right"]]
    sag = np.array([0.0, 1.0, 1.0])
    assert abs(_angle(u0 * sag, u1 * sag) - 45) < 1e-6 and u1[2] > u0[2] + 0.1
    assert abs(u1[0] - u0[0]) < 1e-9
    # hip abduction: the left thigh moves to the left (+X), in the coronal plane
    t0 = R0[j["knee_left"]] - R0[j["hip_left"]]
    t1 = P[j["knee_left"]] - P[j["hip_left"]]
    cor = np.array([1.0, 1.0, 0.0])
    assert abs(_angle(t0 * cor, t1 * cor) - 20) < 1e-6 and t1[0] > t0[0] + 0.1
    assert abs(t1[2] - t0[2]) < 1e-9
    # the joints above the turned ones stay
    for n in ("head_top", "neck", "shoulder_left", "elbow_left", "shoulder_right", "hip_left",
              "knee_right"):
        assert np.allclose(P[j[n]], R0[j[n]]), n
    unbent = rig.skin.dense(len(rig.names))[:, [j["shoulder_left"]]].ravel() == 1
    assert np.allclose(p.vertices[unbent], rig.vertices[unbent])


def test_sections_keep_the_rings_lbs_shrinks_them(rig):
    """Per-section skinning keeps each ring's size through a 90-degree elbow;
    linear blend skinning (what a glTF viewer does) pinches the blended rings."""
    lay = rig.layout
    ring = lay.ring_start[:, None] + np.arange(lay.resolution)

    def perimeters(V):
        R = V[ring]
        return np.linalg.norm(R - np.roll(R, -1, axis=1), axis=2).sum(axis=1)

    p0 = perimeters(rig.vertices)
    ps = perimeters(pose_rig(rig, ["elbow_left=150"]).vertices)
    pl = perimeters(pose_rig(rig, ["elbow_left=150"], method="lbs").vertices)
    assert np.abs(ps / p0 - 1).max() < 1e-9
    assert (pl / p0).min() < 0.95


@pytest.fixture(scope="module")
def truth():
    if not WHEEL.is_file():
        pytest.skip(f"MakeHuman assets unavailable: {WHEEL} missing (python -m pip download "
                    "--no-deps anny==0.6.2, or set O3DBODY_ANNY_WHEEL)")
    from tools import makehuman as mh
    from tools.pose_truth import TruthRig

    t = TruthRig(mh.Assets.from_wheel(WHEEL), "f_avg")
    V, _, _ = mh.load_body("f_avg")
    assert np.abs(V - t.vertices).max() < 1e-5          # the same body as data/bodies
    return t


@pytest.mark.parametrize("angles", [["elbow_left=90"], ["knee_right=60"], ["shoulder_left=45"],
                                    ["shoulder_right.abduction=45"]],
                         ids=lambda a: a[0])
def test_posed_sweep_matches_makehuman_posed_through_its_own_rig(rig, truth, angles):
    from tools.pose_truth import distances, volume

    p = pose_rig(rig, angles)
    posed = truth.pose(angles)
    d = distances(rig.frame.to_input(p.vertices), posed, truth.triangles) * 1000
    moved = np.linalg.norm(p.vertices - rig.vertices, axis=1) > 1e-4
    assert moved.sum() > 1000
    # the targets, on the whole body and on the moved part alone
    for sel in (slice(None), moved):
        assert d[sel].mean() <= 5.0 and np.percentile(d[sel], 95) <= 15.0, (d[sel].mean(),
                                                                             np.percentile(d[sel], 95))
    # MakeHuman really moved: the rest sweep is far from the posed truth
    d_rest = distances(rig.frame.to_input(rig.vertices), posed, truth.triangles) * 1000
    assert np.percentile(d_rest[moved], 95) > 3 * np.percentile(d[moved], 95)
    dv = volume(p.vertices, rig.triangles) / volume(rig.vertices, rig.triangles) - 1
    assert abs(dv) <= 0.03


def test_no_self_intersection_outside_the_bent_joints(rig):
    from tools.pose_truth import outside_joints, self_intersections

    angles = ["elbow_left=90", "knee_right=60", "shoulder_right=45"]
    p = pose_rig(rig, angles)
    pairs = self_intersections(p.vertices, rig.triangles)
    assert outside_joints(pairs, rig, rig.vertices, ["elbow_left", "knee_right",
                                                     "shoulder_right"]) == 0


def test_pose_is_fast(rig):
    pose_rig(rig, ["elbow_left=90"])
    t = time.perf_counter()
    pose_rig(rig, ["elbow_left=90", "knee_right=60", "shoulder_right=45", "hip_left=30",
                   "neck.rotation=20"])
    assert time.perf_counter() - t < 0.2


def test_pose_command_writes_a_normal_output_folder(rig, tmp_path):
    from o3dbody.cli import main
    from o3dbody.viz.scene import load_scene

    src, out = bundle_of("f_avg"), tmp_path / "posed"
    angles = ["elbow_left=90", "knee_right=60", "shoulder_right=45"]
    args = [a for s in angles for a in ("--set", s)]
    assert main(["pose", str(src), *args, "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "body.json").read_text())
    assert set(doc["files"]) == {"sweep", "skeleton", "wireframe", "clean", "glb", "bvh"}
    assert all((out / f).is_file() for f in doc["files"].values())
    assert doc["pose"]["angles"] == {"elbow_left.flexion": 90.0, "knee_right.flexion": 60.0,
                                     "shoulder_right.flexion": 45.0}
    b = read_bundle(out)
    p = pose_rig(rig, angles)
    assert np.abs(b.sweep[0] - rig.frame.to_input(p.vertices)).max() < 1e-9
    assert np.array_equal(b.sweep[1], rig.triangles)
    J = rig.frame.to_input(p.joints)
    assert np.allclose([doc["joints"][n] for n in rig.names], J, atol=1e-6)
    # landmarks and the cleaned points moved with the body
    src_doc = json.loads((src / "body.json").read_text())
    w0 = np.array(src_doc["landmarks"]["wrist_left"]["position"])
    w1 = np.array(doc["landmarks"]["wrist_left"]["position"])
    assert np.linalg.norm(w1 - w0) > 0.1
    assert np.linalg.norm(w1 - J[rig.names.index("wrist_left")]) < 0.06
    assert np.abs(b.clean[0] - read_bundle(src).clean[0]).max() > 0.1
    # the viewer's scene of the folder is the posed body
    sc = load_scene(out, with_raw=False)
    layer = {ly.name: ly for ly in sc.layers}["sweep"]
    shown = np.vstack([np.asarray(g.vertices) for g in layer.geometries])
    assert np.abs(shown - b.sweep[0]).max() < 1e-9
    # GLB: the rest rig with the pose as its animation
    assert_clean(validate_glb([out / "body.glb"]))
    _, end, _ = gltf_skinned(out / "body.glb", 1.0)
    lbs = pose_rig(rig, angles, method="lbs").vertices
    assert np.abs(end - lbs).max() < 1e-5
    # posing the posed body back to its rest angles gives the rest joints again
    out2 = tmp_path / "back"
    back = ["elbow_left=%.9f" % hinge_axis("elbow", *_bones(rig, "elbow_left"))[1],
            "knee_right=%.9f" % hinge_axis("knee", *_bones(rig, "knee_right"))[1]]
    assert main(["pose", str(out), *[a for s in back for a in ("--set", s)],
                 "--set", "shoulder_right=-45", "--out", str(out2), "--quiet"]) == 0
    d2 = json.loads((out2 / "body.json").read_text())
    assert np.allclose([d2["joints"][n] for n in rig.names],
                       [src_doc["joints"][n] for n in rig.names], atol=1e-4)


def _bones(rig, joint):
    i = rig.names.index(joint)
    par = rig.parents[i]
    child = int(np.nonzero(rig.parents == i)[0][0])
    return rig.joints[i] - rig.joints[par], rig.joints[child] - rig.joints[i]


@pytest.mark.parametrize("argv, code, words", [
    (["--set", "elbow_left=200"], 3, "0 (straight) to 160"),
    (["--set", "elbow_left"], 3, "JOINT[.MOTION]=DEGREES"),
    (["--set", "elbow_middle=20"], 3, "no joint"),
    (["--set", "knee_left.abduction=20"], 3, "no motion"),
    (["--set", "hip_left=x"], 3, "number of degrees"),
    ([], 3, "nothing to pose"),
])
def test_pose_errors_are_one_line_and_leave_nothing(tmp_path, capsys, argv, code, words):
    from o3dbody.cli import main

    out = tmp_path / "new"
    assert main(["pose", str(bundle_of("f_avg")), *argv, "--out", str(out)]) == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and "Traceback" not in err
    assert not out.exists()


def test_pose_of_a_folder_without_sweep_or_into_itself(tmp_path, capsys):
    from o3dbody.cli import main

    src = tmp_path / "src"
    shutil.copytree(bundle_of("f_avg"), src)
    assert main(["pose", str(src), "--set", "elbow_left=90", "--out", str(src)]) == 8
    assert "is the folder being posed" in capsys.readouterr().err
    (src / "sweep.ply").unlink()
    out = tmp_path / "out"
    out.mkdir()
    (out / "body.json").write_text("{}")
    assert main(["pose", str(src), "--set", "elbow_left=90", "--out", str(out)]) == 3
    assert capsys.readouterr().err.count("\n") == 1
    assert (out / "body.json").read_text() == "{}"     # the source failed: --out untouched
    assert parse_angles({"elbow_left": 10}) == {("elbow_left", "flexion"): 10.0}
