"""The rigged model (issue 13, item 4): skin weights from the sections,
body.glb checked by the Khronos glTF validator on every bundled body and
read back by trimesh and Open3D, skeleton.bvh written and read back.

``bundle_of`` (one ``o3dbody run`` output folder per body, cached for the
session) is shared with tests/test_pose.py and tests/test_stack.py."""

from __future__ import annotations

import atexit
import functools
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import o3dbody
from o3dbody.io.bundle import read_bundle, write_bundle
from o3dbody.rig import JOINT_ORDER, pose_rig, rig_from_bundle
from o3dbody.rig.bvh import bvh_of_rig, bvh_text, read_bvh
from o3dbody.rig.gltf import glb_bytes
from o3dbody.rig.skin import PARENT, ring_centres, section_labels

from .conftest import body_paths

ROOT = Path(__file__).resolve().parent.parent
DEMO = ROOT / "data" / "demo" / "scan.ply"
VALIDATOR = ROOT / "tools" / "gltf_validate.js"
_CACHE = Path(tempfile.mkdtemp(prefix="o3dbody-rig-tests-"))
atexit.register(shutil.rmtree, _CACHE, True)


def bundle_of(source: str, resolution: int | None = None) -> Path:
    """The output folder of ``o3dbody run`` on a bundled body (by name) or a
    file, written once per session."""
    src = Path(source) if "/" in source else ROOT / "data" / "bodies" / f"{source}.ply"
    return _bundle(str(src.resolve()), resolution)


@functools.lru_cache(maxsize=None)
def _bundle(src: str, resolution: int | None) -> Path:
    src = Path(src)
    out = _CACHE / f"{src.stem}-{resolution or 'default'}"
    kw = {} if resolution is None else {"resolution": resolution}
    write_bundle(o3dbody.process(src, **kw), out, input_path=str(src))
    return out


def validate_glb(paths) -> dict:
    """The Khronos glTF validator's report per file (tools/gltf_validate.js)."""
    if shutil.which("node") is None:
        pytest.skip("node is not installed: the Khronos glTF validator (npm gltf-validator) "
                    "runs on node; install node and run 'npm ci --prefix tools'")
    assert (ROOT / "tools" / "node_modules" / "gltf-validator").is_dir(), \
        "the glTF validator is missing: run 'npm ci --prefix tools' (tools/bootstrap.sh does)"
    r = subprocess.run(["node", str(VALIDATOR), *map(str, paths)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def assert_clean(report: dict) -> None:
    for f, rep in report.items():
        bad = [m for m in rep["messages"] if m["severity"] <= 1]
        assert rep["numErrors"] == 0 and rep["numWarnings"] == 0, (f, bad[:5])


# ----------------------------------------------------------------------------- every body

@pytest.fixture(scope="module")
def every_folder():
    return {p.stem: bundle_of(str(p)) for p in body_paths() + [DEMO]}


def test_every_bundled_glb_validates_and_loads(every_folder):
    import open3d as o3d
    import trimesh

    glbs = {n: f / "body.glb" for n, f in every_folder.items()}
    assert all(p.is_file() for p in glbs.values()), [n for n, p in glbs.items() if not p.is_file()]
    report = validate_glb(glbs.values())
    assert len(report) == len(glbs) >= 30
    assert_clean(report)
    for name, p in glbs.items():
        doc = json.loads((every_folder[name] / "body.json").read_text())
        assert doc["files"]["glb"] == "body.glb" and doc["files"]["bvh"] == "skeleton.bvh"
        n = doc["sweep"]["vertices"]
        scene = trimesh.load(p)
        assert [len(g.vertices) for g in scene.geometry.values()] == [n], name
        m = o3d.io.read_triangle_mesh(str(p))
        assert len(m.vertices) == n and len(m.triangles) == doc["sweep"]["triangles"], name
        assert report[str(p)]["info"]["maxInfluences"] == 4


# ----------------------------------------------------------------------------- one body

@pytest.fixture(scope="module")
def rig():
    return rig_from_bundle(read_bundle(bundle_of("f_avg")))


def test_skin_weights_follow_the_sections(rig):
    sk = rig.skin
    W = sk.dense(len(rig.names))
    assert np.allclose(W.sum(axis=1), 1.0) and (W >= 0).all()
    assert ((W > 0).sum(axis=1) <= 2).all()
    # the second bone is the first's child, never an arbitrary one
    two = sk.w > 0
    assert (rig.parents[sk.b[two]] == sk.a[two]).all()
    # every vertex of a ring takes its section's weights
    lay = rig.layout
    ring = lay.ring_start[:, None] + np.arange(lay.resolution)
    assert (W[ring] == W[ring[:, :1]]).all()
    # along the left arm: chest -> shoulder -> elbow -> wrist, blended only near joints
    labels = section_labels(lay)
    arm = [i for i, (p, _) in enumerate(labels) if p == "arm_left"]
    c, r = ring_centres(rig.vertices, lay)
    idx = {n: i for i, n in enumerate(rig.names)}
    w_elbow = W[lay.ring_start[arm], idx["elbow_left"]]
    w_wrist = W[lay.ring_start[arm], idx["wrist_left"]]
    d_elbow = np.linalg.norm(c[arm] - rig.joint("elbow_left"), axis=1)
    assert np.all(np.diff(w_elbow[: int(np.argmax(w_elbow)) + 1]) >= -1e-12)   # rises to 1
    blended = (w_elbow > 0) & (w_elbow < 1) & (w_wrist == 0)
    assert blended.sum() >= 4
    r_elbow = r[arm][np.argmin(d_elbow)]
    assert d_elbow[blended].max() < 1.6 * r_elbow          # the neighbourhood: about one radius
    mid = np.argmin(np.abs(np.linalg.norm(c[arm] - 0.5 * (rig.joint("elbow_left") +
                                                         rig.joint("wrist_left")), axis=1)))
    assert w_elbow[mid] == 1.0
    # caps take their base section's weights: the hand's pole moves with the wrist
    assert W[lay.caps["hand_left"]["pole"], idx["wrist_left"]] == 1.0
    assert W[lay.caps["head"]["pole"], idx["neck"]] == 1.0


def gltf_skinned(path, t: float):
    """Vertices of a GLB's skin at animation time t (0 or 1), computed from
    the file alone as a glTF viewer does: joint matrix = global node matrix
    x inverse bind matrix, v' = sum_k w_k J_k v."""
    import pygltflib
    from scipy.spatial.transform import Rotation

    g = pygltflib.GLTF2.load(str(path))
    blob = g.binary_blob()

    def arr(i, dtype, width):
        a, v = g.accessors[i], g.bufferViews[g.accessors[i].bufferView]
        return np.frombuffer(blob, dtype, a.count * width, v.byteOffset).reshape(a.count, width)

    prim = g.meshes[0].primitives[0]
    V = arr(prim.attributes.POSITION, np.float32, 3).astype(float)
    Jt = arr(prim.attributes.JOINTS_0, np.uint8, 4)
    Wt = arr(prim.attributes.WEIGHTS_0, np.float32, 4).astype(float)
    skin = g.skins[0]
    ibm = arr(skin.inverseBindMatrices, np.float32, 16).reshape(-1, 4, 4).transpose(0, 2, 1)
    rot = {}
    if t and g.animations:
        an = g.animations[0]
        for ch in an.channels:
            q = arr(an.samplers[ch.sampler].output, np.float32, 4)[1]
            rot[ch.target.node] = Rotation.from_quat(q).as_matrix()
    parent = {c: i for i, n in enumerate(g.nodes) for c in (n.children or [])}
    glob = {}

    def world(i):
        if i not in glob:
            M = np.eye(4)
            M[:3, 3] = g.nodes[i].translation or [0, 0, 0]
            M[:3, :3] = rot.get(i, np.eye(3))
            glob[i] = (world(parent[i]) if i in parent else np.eye(4)) @ M
        return glob[i]

    Jm = np.array([world(j) @ ibm[k] for k, j in enumerate(skin.joints)])
    Vh = np.c_[V, np.ones(len(V))]
    out = np.zeros_like(V)
    for k in range(4):
        out += Wt[:, k:k + 1] * np.einsum("vij,vj->vi", Jm[Jt[:, k]], Vh)[:, :3]
    return V, out, g


def test_glb_is_the_rig_in_metres_y_up_facing_z(rig, tmp_path):
    p = tmp_path / "posed.glb"
    pose = pose_rig(rig, ["elbow_left=90", "knee_right=60", "shoulder_right=45"], method="lbs")
    p.write_bytes(glb_bytes(rig, pose))
    assert_clean(validate_glb([p]))
    V, rest, g = gltf_skinned(p, 0.0)
    assert np.allclose(V, rig.vertices, atol=1e-6)          # float32 metres
    assert np.allclose(rest, rig.vertices, atol=1e-5)        # the bind pose is the rest pose
    _, posed, _ = gltf_skinned(p, 1.0)
    assert np.abs(posed - pose.vertices).max() < 1e-5        # the animation is the pose (LBS)
    # Y up, facing +Z, metres: the head 1.5-1.7 m above the floor, toes ahead of ankles
    y = V[:, 1]
    assert abs(y.min()) < 1e-6 and 1.5 < y.max() < 1.7
    assert (rig.joint("toe_left")[2] > rig.joint("ankle_left")[2] + 0.03)
    nose = V[np.argmax(np.where(y > rig.joint("neck")[1] + 0.1, V[:, 2], -np.inf))]
    assert nose[2] > rig.joint("neck")[2] + 0.05
    # normals: unit and outward
    import pygltflib  # noqa: F401
    names = [n.name for n in g.nodes]
    kids = {names[i]: [names[c] for c in (n.children or [])] for i, n in enumerate(g.nodes)}
    for j, par in PARENT.items():
        if par is not None:
            assert j in kids[par], (j, par)
    assert [names[j] for j in g.skins[0].joints] == list(JOINT_ORDER)
    assert g.scenes[0].nodes == [0, 1] and g.nodes[0].skin == 0 and not g.nodes[0].translation


def test_glb_normals_point_outwards(rig):
    from o3dbody.rig.gltf import vertex_normals

    N = vertex_normals(rig.vertices, rig.triangles)
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)
    # outward: a short step along the normal leaves the closed surface
    import open3d as o3d
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(rig.vertices.astype(np.float32)),
                        o3d.core.Tensor(rig.triangles.astype(np.uint32)))
    q = (rig.vertices + 2e-3 * N).astype(np.float32)
    occ = scene.compute_occupancy(o3d.core.Tensor(q)).numpy()
    assert occ.mean() < 0.02


def test_glb_export_time(rig):
    from o3dbody.rig.model import rig_from_bundle as again

    b = read_bundle(bundle_of("f_avg"))
    glb_bytes(rig)                                            # imports
    t = time.perf_counter()
    data = glb_bytes(again(b))
    dt = time.perf_counter() - t
    assert dt < 0.3, dt
    assert 0.5e6 < len(data) < 2e6


def test_bvh_round_trip(rig, tmp_path):
    pose = pose_rig(rig, ["elbow_left=90", "hip_right=30", "waist.rotation=20"])
    b = bvh_of_rig(rig, pose)
    p = tmp_path / "s.bvh"
    p.write_text(bvh_text(b))
    back = read_bvh(p)
    assert back.names == tuple(JOINT_ORDER) and (back.parents == rig.parents).all()
    assert np.allclose(back.offsets, b.offsets, atol=1e-6)
    assert np.allclose(back.frames, b.frames, atol=1e-6) and len(back.frames) == 2
    s = 1.0 / rig.frame.scale
    assert np.allclose(back.positions(0), rig.joints * s, atol=2e-6)
    assert np.allclose(back.positions(1), pose.joints * s, atol=1e-5)
    assert np.allclose(back.rotations(1), pose.local, atol=1e-6)


def test_bvh_in_the_inputs_units_and_the_run_writes_it(tmp_path):
    """A body in millimetres, Z up, facing -X: skeleton.bvh in mm along the
    subject's axes (Y up), body.glb in metres, Y up, facing +Z."""
    from tools.makehuman import load_body

    V, T, truth = load_body("c_boy_9y")
    R = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])   # y->z, z->-x
    Vm = V @ R.T * 1000.0
    write_bundle(o3dbody.process((Vm, T)), tmp_path)
    doc = json.loads((tmp_path / "body.json").read_text())
    assert doc["units"] == "mm" and np.allclose(doc["frame"]["up"], [0, 0, 1], atol=0.02)
    b = read_bvh(tmp_path / "skeleton.bvh")
    P = b.positions(0)
    head = P[b.names.index("head_top")]
    assert abs(head[1] - truth["stature"] * 1000) < 15                  # mm, Y up
    assert P[b.names.index("toe_left")][2] > P[b.names.index("ankle_left")][2] + 20
    V, _, _ = gltf_skinned(tmp_path / "body.glb", 0.0)
    assert abs(V[:, 1].max() - truth["stature"]) < 0.015
    assert_clean(validate_glb([tmp_path / "body.glb"]))


def test_export_writes_into_a_folder(tmp_path):
    from o3dbody.cli import main

    src = bundle_of("m_avg")
    out = tmp_path / "m"
    shutil.copytree(src, out)
    (out / "body.glb").unlink()
    (out / "skeleton.bvh").unlink()
    doc = json.loads((out / "body.json").read_text())
    for k in ("glb", "bvh"):
        doc["files"].pop(k)
    (out / "body.json").write_text(json.dumps(doc))
    assert main(["export", str(out), "--quiet"]) == 0
    doc = json.loads((out / "body.json").read_text())
    assert doc["files"]["glb"] == "body.glb" and doc["files"]["bvh"] == "skeleton.bvh"
    # the same model as the run wrote, from the folder's rounded numbers
    V0, R0, _ = gltf_skinned(src / "body.glb", 0.0)
    V1, R1, g = gltf_skinned(out / "body.glb", 0.0)
    assert np.abs(V1 - V0).max() < 1e-6 and np.abs(R1 - R0).max() < 1e-5
    assert_clean(validate_glb([out / "body.glb"]))
    b0, b1 = read_bvh(src / "skeleton.bvh"), read_bvh(out / "skeleton.bvh")
    assert b0.names == b1.names and np.abs(b0.offsets - b1.offsets).max() < 2e-6


def test_export_errors_are_one_line_and_leave_nothing(tmp_path, capsys):
    from o3dbody.cli import main

    out = tmp_path / "nosweep"
    shutil.copytree(bundle_of("m_avg"), out)
    for f in ("sweep.ply", "body.glb", "skeleton.bvh"):
        (out / f).unlink()
    before = sorted(p.name for p in out.iterdir())
    assert main(["export", str(out)]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no sweep surface" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == before
    assert main(["export", str(tmp_path / "missing")]) == 3
    assert capsys.readouterr().err.count("\n") == 1
