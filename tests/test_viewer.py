"""Viewer scene, headless PNG rendering and the no-display refusal.

One pipeline run on the demo scan (module fixture) feeds every test; the
renders are small so the whole file stays fast.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody import viz as viewer
from o3dbody.viz.scene import JOINT_RADIUS
from o3dbody.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCAN = ROOT / "data" / "demo" / "scan.ply"
W, H = 256, 320


@pytest.fixture(scope="module")
def run_out(tmp_path_factory):
    """(output folder written like `o3dbody run`, the in-memory result)."""
    from o3dbody import process, write_bundle

    if not SCAN.is_file():
        pytest.skip("data/demo/scan.ply missing")
    out = tmp_path_factory.mktemp("demo")
    result = process(SCAN)
    write_bundle(result, out, input_path=str(SCAN.resolve()))
    return out, result


@pytest.fixture(scope="module")
def scene(run_out):
    return viewer.load_scene(run_out[0])


@pytest.fixture(scope="module")
def bare_out(run_out, tmp_path_factory):
    """The run's output folder without the wire frame and sweep files."""
    import shutil

    src, _ = run_out
    dst = tmp_path_factory.mktemp("bare") / "out"
    shutil.copytree(src, dst)
    doc = json.loads((dst / "body.json").read_text())
    for role in ("wireframe", "sweep"):
        (dst / doc["files"].pop(role)).unlink()
    doc.pop("sweep")
    (dst / "body.json").write_text(json.dumps(doc))
    return dst


def _clean_rows(path: Path) -> int:
    return len(o3d.t.io.read_point_cloud(str(path)).point.positions)


def _run_subprocess(args, env_update=None, drop=("DISPLAY", "WAYLAND_DISPLAY")):
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(env_update or {})
    return subprocess.run([sys.executable, "-m", "o3dbody", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=120)


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("o3dbody: ")
    return lines[0]


# ---------------------------------------------------------------- the scene

def test_scene_layers_counts_from_outputs(run_out, scene):
    out, _ = run_out
    doc = json.loads((out / "body.json").read_text())
    assert [lay.name for lay in scene.layers] == list(viewer.LAYERS)
    assert [lay.key for lay in scene.layers] == [str(i) for i in range(1, 8)]
    assert scene.layer("clean").count == _clean_rows(out / "clean.ply")
    assert scene.layer("landmarks").count == len(doc["landmarks"]) > 20
    assert scene.layer("joints").count == len(doc["joints"]) > 15
    assert scene.layer("bones").count == len(doc["bones"]) == len(doc["joints"]) - 1
    assert scene.layer("raw").count > scene.layer("clean").count  # raw scan: floor, outliers
    # the wire frame and the sweep surface the run wrote
    assert not scene.layer("wireframe").empty
    (sw,) = scene.layer("sweep").geometries
    assert len(sw.triangles) == doc["sweep"]["triangles"]
    assert scene.notes == ()
    # one sphere per landmark / joint, coloured as documented
    sphere = len(o3d.geometry.TriangleMesh.create_sphere(1.0, 10).vertices)
    (lm,) = scene.layer("landmarks").geometries
    assert len(lm.vertices) == sphere * len(doc["landmarks"])
    (jt,) = scene.layer("joints").geometries
    assert np.allclose(np.asarray(jt.vertex_colors), viewer.JOINT_COLOUR)
    cls = {v["class"] for v in doc["landmarks"].values()}
    got = {tuple(np.round(c, 3)) for c in np.asarray(lm.vertex_colors)}
    assert got == {tuple(np.round(viewer.CLASS_COLOURS[c], 3)) for c in cls}
    # parts coloured per label
    (pc,) = scene.layer("clean").geometries
    parts = o3d.t.io.read_point_cloud(str(out / "clean.ply")).point.part.numpy().reshape(-1)
    assert np.allclose(np.asarray(pc.colors), viewer.part_colours(parts))
    assert len(set(parts.tolist()) - {-1}) == 6


def test_scene_in_memory_matches_outputs(run_out, scene):
    _, result = run_out
    mem = viewer.scene_from_result(result)
    for name in ("clean", "landmarks", "joints", "bones", "sweep"):
        assert mem.layer(name).count == scene.layer(name).count, name
    assert mem.height == pytest.approx(scene.height, rel=1e-3)
    assert np.allclose(mem.up, scene.up, atol=1e-5)


def test_scene_sizes_follow_units_and_height(scene):
    # the demo is in mm, a person ~1.7 m tall
    assert scene.units == "mm" and 1400 < scene.height < 2100
    (jt,) = scene.layer("joints").geometries
    v = np.asarray(jt.vertices)[: len(o3d.geometry.TriangleMesh.create_sphere(1.0, 10).vertices)]
    radius = np.linalg.norm(v - v.mean(0), axis=1).max()
    assert radius == pytest.approx(JOINT_RADIUS * scene.height, rel=1e-6)


def test_scene_reads_wireframe_and_sweep_when_present(run_out, tmp_path):
    out, _ = run_out
    for f in ("body.json", "clean.ply", "skeleton.ply"):
        shutil.copy(out / f, tmp_path / f)
    doc = json.loads((tmp_path / "body.json").read_text())
    del doc["input_path"]  # also: no raw input -> empty raw layer, no error
    doc["files"].update(wireframe="wireframe.ply", sweep="sweep.ply")
    (tmp_path / "body.json").write_text(json.dumps(doc))
    # 3 sections of 8 vertices each: 24 edges
    ring = np.stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4),
                     np.zeros(8)], 1) * 100
    pts = np.concatenate([ring + [0, 0, z] for z in (800, 1000, 1200)])
    edges = np.array([(k * 8 + i, k * 8 + (i + 1) % 8) for k in range(3) for i in range(8)])
    o3d.io.write_line_set(str(tmp_path / "wireframe.ply"), o3d.geometry.LineSet(
        o3d.utility.Vector3dVector(pts), o3d.utility.Vector2iVector(edges)))
    mesh = o3d.geometry.TriangleMesh.create_cylinder(100, 400, 16, 4)
    o3d.io.write_triangle_mesh(str(tmp_path / "sweep.ply"), mesh)
    s = viewer.load_scene(tmp_path)
    assert s.layer("wireframe").count == 24
    assert s.layer("sweep").count == len(mesh.triangles)
    assert s.layer("raw").empty


def test_load_scene_errors(tmp_path):
    from o3dbody.errors import ReadError

    with pytest.raises(ReadError, match="body.json"):
        viewer.load_scene(tmp_path)
    (tmp_path / "body.json").write_text("{not json")
    with pytest.raises(ReadError, match="not valid JSON"):
        viewer.load_scene(tmp_path)
    (tmp_path / "body.json").write_text('{"schema": "other"}')
    with pytest.raises(ReadError, match="not an o3dbody body.json"):
        viewer.load_scene(tmp_path)


def test_parse_layers():
    assert viewer.parse_layers(None) == viewer.DEFAULT_LAYERS
    assert viewer.parse_layers("all") == viewer.LAYERS
    assert viewer.parse_layers("clean, 4,joints") == ("clean", "joints")
    with pytest.raises(ValueError, match="unknown layer 'skin'"):
        viewer.parse_layers("clean,skin")


def test_camera_front_view_faces_the_subject(scene):
    intr, ext = viewer.camera(scene, "front", W, H)

    def pixel(p):
        c = ext[:3, :3] @ p + ext[:3, 3]
        assert c[2] > 0  # in front of the camera
        return (intr @ (c / c[2]))[:2]

    centre = pixel(scene.centre)
    assert np.allclose(centre, [W / 2, H / 2], atol=0.12 * H)
    left = pixel(scene.centre + 0.2 * scene.height * scene.left)
    top = pixel(scene.centre + 0.4 * scene.height * scene.up)
    assert left[0] > centre[0]  # the subject's left on the image's right
    assert top[1] < centre[1] and top[1] > 0  # head up, inside the image
    # the camera sits on the subject's front side
    eye = -ext[:3, :3].T @ ext[:3, 3]
    assert (eye - scene.centre) @ scene.front > 0


# ---------------------------------------------------------------- rendering

def _near(img, colour, tol=40.0):
    return np.linalg.norm(img.astype(float) - np.asarray(colour) * 255, axis=2) < tol


def test_render_png_not_blank(run_out, tmp_path, capsys):
    out, _ = run_out
    png = tmp_path / "body.png"
    code = main(["render", str(out), "--png", str(png), "--width", str(W), "--height", str(H)])
    assert code == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["body.png"]  # no temp files left
    img = np.asarray(o3d.io.read_image(str(png)))
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    fg = (img != 255).any(axis=2)
    assert 0.05 < fg.mean() < 0.5, fg.mean()
    # green joints, landmarks of all three classes, every body part
    assert _near(img, viewer.JOINT_COLOUR).sum() > 40
    for c in ("I", "II", "III"):
        assert _near(img, viewer.CLASS_COLOURS[c]).sum() > 15, c
    for label in range(6):
        assert _near(img, viewer.PART_COLOURS[label]).sum() > 50, label
    # facing the subject: its left arm and leg on the image's right
    cols = np.nonzero(_near(img, viewer.PART_COLOURS[2]))[1]
    assert cols.mean() > W / 2
    cols = np.nonzero(_near(img, viewer.PART_COLOURS[3]))[1]
    assert cols.mean() < W / 2
    assert len(np.unique(img[fg] // 32, axis=0)) > 30


def test_render_views_and_layers(scene):
    front = viewer.render_image(scene, width=128, height=160)
    side = viewer.render_image(scene, width=128, height=160, view="side")
    joints = viewer.render_image(scene, width=128, height=160, layers=["joints", "bones"])
    for img in (front, side, joints):
        assert (img != 255).any(axis=2).mean() > 0.005
    # from the side the body is narrower than from the front
    assert (side != 255).any(axis=2).sum() < (front != 255).any(axis=2).sum()
    # only the skeleton: no part colours, but green joints
    assert _near(joints, viewer.PART_COLOURS[1]).sum() == 0
    assert _near(joints, viewer.JOINT_COLOUR).sum() > 5


def test_render_cli_errors(run_out, bare_out, tmp_path, capsys):
    out, _ = run_out
    code = main(["render", str(out), "--png", str(tmp_path / "no" / "x.png")])
    assert code == 8 and "does not exist" in _one_line(capsys.readouterr().err)
    with pytest.raises(SystemExit) as e:
        main(["render", str(out), "--png", str(tmp_path / "x.png"), "--layers", "skin"])
    assert e.value.code == 2 and "unknown layer" in _one_line(capsys.readouterr().err)
    code = main(["render", str(bare_out), "--png", str(tmp_path / "x.png"), "--layers", "sweep"])
    assert code == 8 and "nothing to draw" in _one_line(capsys.readouterr().err)
    code = main(["render", str(tmp_path), "--png", str(tmp_path / "x.png")])
    assert code == 3 and "body.json" in _one_line(capsys.readouterr().err)
    assert not (tmp_path / "x.png").exists()


def test_render_without_any_driver_fails_cleanly(run_out, tmp_path):
    out, _ = run_out
    png = tmp_path / "x.png"
    r = _run_subprocess(["render", out, "--png", png, "--width", "64", "--height", "80"],
                        {"O3DBODY_RENDER_BACKEND": "legacy", "LIBGL_DRIVERS_PATH": "/nonexistent",
                         "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"})
    assert r.returncode == 8, r.stderr
    assert "cannot render offscreen" in _one_line(r.stderr)
    assert not png.exists() and list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- the viewer

def test_view_without_display_fails_with_one_line(run_out):
    out, _ = run_out
    r = _run_subprocess(["view", out])
    assert r.returncode == 8, r.stderr
    line = _one_line(r.stderr)
    assert "no display" in line and "o3dbody render" in line
    assert r.stdout == ""
    # a DISPLAY that points nowhere is no display either
    r = _run_subprocess(["view", out], {"DISPLAY": ":93"})
    assert r.returncode == 8 and "cannot connect to X display ':93'" in _one_line(r.stderr)


def test_key_map_lists_every_layer(scene, bare_out):
    text = viewer.key_map_text(scene)
    for i, name in enumerate(viewer.LAYERS, 1):
        assert f"  {i}  " in text and viewer.TITLES[name] in text
    assert "n/a" not in text
    # layers without files are listed as not available
    assert "n/a" in viewer.key_map_text(viewer.load_scene(bare_out))
