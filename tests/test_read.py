"""Reading every supported format, and refusing every broken file, at the
library level (typed exceptions; the CLI's exit codes are in test_cli.py)."""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody.io import read as R
from o3dbody.errors import GeometryError, ReadError
from o3dbody.pipeline import intake
from o3dbody.io.read import geometry_from_arrays, read_geometry
from o3dbody.geometry.sampling import sample_surface

from .conftest import body_paths

ROOT = Path(__file__).resolve().parent.parent


def _pick_body() -> Path:
    paths = body_paths() or ([Path(os.environ["O3DBODY_TEST_BODY"])]
                             if "O3DBODY_TEST_BODY" in os.environ else [])
    assert paths, "data/bodies/*.ply missing: run python -m tools.make_bodies"
    return next((p for p in paths if p.stem == "m_avg"), paths[0])


@pytest.fixture(scope="module")
def body():
    m = o3d.io.read_triangle_mesh(str(_pick_body()))
    v, t = np.asarray(m.vertices).copy(), np.asarray(m.triangles).copy()
    pts, nrm = sample_surface(v, t, 60_000, seed=3)
    return v, t, pts, nrm


def write_glb(path: Path, vertices, triangles, translation=None) -> Path:
    """A minimal binary glTF 2.0 with a BIN chunk. (Open3D's GLB writer puts
    the buffer in the JSON chunk as a data URI, which its own assimp reader
    rejects, so the test writes GLB itself.)"""
    vb = np.asarray(vertices, np.float32).tobytes()
    ib = np.asarray(triangles, np.uint32).tobytes()

    def pad(b, c=b"\0"):
        return b + c * ((4 - len(b) % 4) % 4)

    binary = pad(vb) + pad(ib)
    node = {"mesh": 0}
    if translation is not None:
        node["translation"] = [float(x) for x in translation]
    v = np.asarray(vertices, np.float32)
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(vb)},
                        {"buffer": 0, "byteOffset": len(pad(vb)), "byteLength": len(ib)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3",
                       "min": v.min(axis=0).tolist(), "max": v.max(axis=0).tolist()},
                      {"bufferView": 1, "componentType": 5125,
                       "count": int(np.asarray(triangles).size), "type": "SCALAR"}],
    }
    js = pad(json.dumps(doc).encode(), b" ")
    data = (struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(binary))
            + struct.pack("<II", len(js), 0x4E4F534A) + js
            + struct.pack("<II", len(binary), 0x004E4942) + binary)
    path.write_bytes(data)
    return path


def write_ascii_stl(path: Path, vertices, triangles) -> Path:
    """ASCII STL (Open3D writes binary STL only)."""
    v, t = np.asarray(vertices, float), np.asarray(triangles)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    with open(path, "w") as fh:
        fh.write("solid body\n")
        for i in range(len(t)):
            fh.write(f"facet normal {n[i, 0]:e} {n[i, 1]:e} {n[i, 2]:e}\n outer loop\n")
            for p in (a[i], b[i], c[i]):
                fh.write(f"  vertex {p[0]:.7e} {p[1]:.7e} {p[2]:.7e}\n")
            fh.write(" endloop\nendfacet\n")
        fh.write("endsolid body\n")
    return path


def _write_mesh(path: Path, v, t, ascii_=False) -> Path:
    if path.suffix == ".glb":
        return write_glb(path, v, t)
    if path.suffix == ".stl" and ascii_:
        return write_ascii_stl(path, v, t)
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(t))
    if path.suffix == ".stl":
        m.compute_triangle_normals()
    assert o3d.io.write_triangle_mesh(str(path), m, write_ascii=ascii_)
    return path


def _write_cloud(path: Path, pts, nrm, variant="") -> Path:
    if variant == "nocount":  # plain x y z lines, no leading count
        np.savetxt(path, pts, fmt="%.6f")
        return path
    if variant == "count7":  # Leica style: count line, x y z intensity r g b
        with open(path, "w") as fh:
            fh.write(f"{len(pts)}\n")
            for p in pts:
                fh.write(f"{p[0]:.6f} {p[1]:.6f} {p[2]:.6f} -1200 120 110 100\n")
        return path
    if variant == "comma":
        np.savetxt(path, pts, fmt="%.6f", delimiter=",")
        return path
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.normals = o3d.utility.Vector3dVector(nrm)
    assert o3d.io.write_point_cloud(str(path), pcd, write_ascii=(variant == "ascii"))
    return path


MESH_CASES = [("body.ply", False), ("body_ascii.ply", True), ("body.obj", False),
              ("body.stl", False), ("body_ascii.stl", True), ("body.off", False),
              ("body.gltf", False), ("body.glb", False)]
CLOUD_CASES = [("cloud.ply", ""), ("cloud_ascii.ply", "ascii"), ("cloud.pcd", ""),
               ("cloud_ascii.pcd", "ascii"), ("cloud.xyz", ""), ("cloud.xyzn", ""),
               ("cloud.pts", ""), ("cloud_nocount.pts", "nocount"),
               ("cloud_leica.pts", "count7"), ("cloud_comma.xyz", "comma")]


@pytest.fixture(scope="module")
def reference(body):
    """Frame and stature from the in-memory arrays: every file must agree."""
    v, t, pts, _ = body
    return intake(geometry_from_arrays(v, t)), intake(geometry_from_arrays(pts))


@pytest.mark.parametrize("name,ascii_", MESH_CASES)
def test_mesh_formats_read_the_same_body(tmp_path, body, reference, name, ascii_):
    v, t, _, _ = body
    path = _write_mesh(tmp_path / name, v, t, ascii_)
    g = read_geometry(path)
    assert g.kind == "mesh"
    # Split vertices (STL, glTF) are welded back: one connected surface.
    assert g.n_points == len(v)
    assert len(g.triangles) == len(t)
    assert np.allclose(np.sort(g.vertices, axis=0), np.sort(v, axis=0), atol=1e-5)
    it, ref = intake(g), reference[0]
    assert it.frame.units == "m"
    # Text formats round the coordinates (1e-6): the frame search's last
    # step is 0.5 deg, and a rounding can move it by that step.
    for axis in ("up", "front", "left"):
        assert getattr(it.frame, axis) @ getattr(ref.frame, axis) > np.cos(np.radians(0.75))
    assert it.stature == pytest.approx(ref.stature, abs=2e-3)


@pytest.mark.parametrize("name,variant", CLOUD_CASES)
def test_cloud_formats_read_the_same_body(tmp_path, body, reference, name, variant):
    _, _, pts, nrm = body
    path = _write_cloud(tmp_path / name, pts, nrm, variant)
    g = read_geometry(path)
    assert g.kind == "points"
    assert g.n_points == len(pts)
    assert np.allclose(g.vertices, pts, atol=2e-6)
    if name.endswith((".xyzn", ".pcd")) or name in ("cloud.ply", "cloud_ascii.ply"):
        assert g.normals is not None and np.allclose(g.normals, nrm, atol=1e-5)
    it, ref = intake(g), reference[1]
    for axis in ("up", "front", "left"):
        assert getattr(it.frame, axis) @ getattr(ref.frame, axis) > np.cos(np.radians(1.0))
    assert it.stature == pytest.approx(ref.stature, abs=1e-3)


def test_ply_kind_is_detected_from_its_elements(tmp_path, body):
    v, t, pts, nrm = body
    assert read_geometry(_write_mesh(tmp_path / "m.ply", v, t)).kind == "mesh"
    assert read_geometry(_write_cloud(tmp_path / "c.ply", pts, nrm)).kind == "points"


def test_glb_node_transform_is_applied(tmp_path, body):
    v, t, _, _ = body
    g = read_geometry(write_glb(tmp_path / "moved.glb", v, t, translation=(1.0, 2.0, 3.0)))
    assert np.allclose(g.vertices.min(axis=0), v.min(axis=0) + [1, 2, 3], atol=1e-5)


def test_reading_is_deterministic_and_leaves_the_file_alone(tmp_path, body):
    v, t, _, _ = body
    path = _write_mesh(tmp_path / "b.stl", v, t)
    before = path.read_bytes()
    a, b = read_geometry(path), read_geometry(path)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
    assert path.read_bytes() == before


# --------------------------------------------------------------------------
# broken files: one typed error each, nothing on stderr

def _full_file(tmp_path: Path, body, name: str) -> Path:
    v, t, pts, nrm = body
    if name.startswith("body"):
        return _write_mesh(tmp_path / name, v, t, "ascii" in name)
    variant = "ascii" if "ascii" in name else ""
    return _write_cloud(tmp_path / name, pts, nrm, variant)


TRUNCATABLE = ["body.ply", "body_ascii.ply", "body.obj", "body.stl", "body_ascii.stl",
               "body.off", "body.glb", "body.gltf", "cloud.ply", "cloud_ascii.ply",
               "cloud.pcd", "cloud_ascii.pcd", "cloud.xyz", "cloud.xyzn", "cloud.pts"]


@pytest.mark.parametrize("name", TRUNCATABLE)
@pytest.mark.parametrize("frac", [0.5, 0.93])
def test_truncated_files_are_refused(tmp_path, body, capfd, name, frac):
    full = _full_file(tmp_path, body, name)
    data = full.read_bytes()
    cut = tmp_path / ("cut_" + name)
    cut.write_bytes(data[: int(len(data) * frac)])
    capfd.readouterr()
    with pytest.raises(ReadError) as e:
        read_geometry(cut)
    msg = str(e.value)
    assert "\n" not in msg and cut.name in msg
    assert "truncated" in msg or "corrupt" in msg, msg
    # Open3D's C readers print to the process's stderr: it must stay clean.
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize("suffix", sorted(set(R.MESH_SUFFIXES + R.POINT_SUFFIXES)))
def test_empty_and_garbage_files_are_refused(tmp_path, capfd, suffix):
    empty = tmp_path / f"empty{suffix}"
    empty.write_bytes(b"")
    with pytest.raises(ReadError, match="empty"):
        read_geometry(empty)
    junk = tmp_path / f"junk{suffix}"
    junk.write_bytes(np.random.default_rng(1).bytes(5000))
    capfd.readouterr()
    with pytest.raises((ReadError, GeometryError)):
        read_geometry(junk)
    assert capfd.readouterr().err == ""


def test_corrupt_ascii_ply_body_is_refused_quietly(tmp_path, body, capfd):
    v, t, _, _ = body
    path = _write_mesh(tmp_path / "bad.ply", v, t, ascii_=True)
    text = path.read_text().splitlines()
    text[len(text) // 2] = "not numbers at all"
    path.write_text("\n".join(text) + "\n")
    capfd.readouterr()
    with pytest.raises((ReadError, GeometryError)):
        read_geometry(path)
    assert capfd.readouterr().err == ""


def test_wrong_extension_directory_missing(tmp_path):
    doc = tmp_path / "scan.docx"
    doc.write_bytes(b"PK\x03\x04")
    with pytest.raises(ReadError, match="unsupported extension"):
        read_geometry(doc)
    noext = tmp_path / "scan"
    noext.write_bytes(b"ply\n")
    with pytest.raises(ReadError, match="unsupported extension"):
        read_geometry(noext)
    d = tmp_path / "dir.ply"
    d.mkdir()
    with pytest.raises(ReadError, match="directory"):
        read_geometry(d)
    with pytest.raises(ReadError, match="does not exist"):
        read_geometry(tmp_path / "missing.ply")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file; test_cli covers it with "
                                               "dropped privileges")
def test_unreadable_file(tmp_path, body):
    v, t, _, _ = body
    path = _write_mesh(tmp_path / "locked.ply", v, t)
    path.chmod(0)
    try:
        with pytest.raises(ReadError, match="permission"):
            read_geometry(path)
    finally:
        path.chmod(0o644)


def test_nan_and_inf_are_refused(tmp_path, body):
    v, t, pts, nrm = body
    bad = pts.copy()
    bad[10] = np.nan
    with pytest.raises(GeometryError, match="NaN/inf"):
        read_geometry(_write_cloud(tmp_path / "nan.ply", bad, nrm))
    bad = pts.copy()
    bad[7, 1] = np.inf
    path = tmp_path / "inf.xyz"
    np.savetxt(path, bad)
    with pytest.raises(GeometryError, match="NaN/inf"):
        read_geometry(path)
    vb = v.copy()
    vb[3] = np.nan
    with pytest.raises(GeometryError, match="NaN/inf"):
        read_geometry(_write_mesh(tmp_path / "nan.obj", vb, t))


def test_absurd_sizes_are_refused(body):
    _, _, pts, _ = body
    with pytest.raises(GeometryError, match="spans"):
        geometry_from_arrays(pts * 1e-6)
    with pytest.raises(GeometryError, match="spans"):
        geometry_from_arrays(pts * 1e6)
    with pytest.raises(GeometryError, match="only"):
        geometry_from_arrays(pts[:100])
    with pytest.raises(GeometryError, match="shape"):
        geometry_from_arrays(pts[:, :2])


@pytest.mark.parametrize("name", ["cloud.ply", "cloud_ascii.pcd", "cloud.xyz", "cloud.pts",
                                  "body.off", "body.stl"])
def test_too_many_points_refused_before_reading(tmp_path, body, monkeypatch, name):
    path = _full_file(tmp_path, body, name)
    monkeypatch.setattr(R, "MAX_POINTS", 5_000)
    called = []
    monkeypatch.setattr(R, "_read_cloud", lambda p: called.append(p))
    monkeypatch.setattr(R, "_read_mesh", lambda p: called.append(p))
    with pytest.raises(GeometryError, match="more than the 5000"):
        read_geometry(path)
    assert not called


def test_weld_keeps_order_and_unique_meshes():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    t = np.array([[0, 1, 2], [3, 5, 4]])
    wv, wt = R.weld_vertices(v, t)
    assert np.array_equal(wv, v[[0, 1, 2, 5]])
    assert np.array_equal(wt, [[0, 1, 2], [1, 3, 2]])
    same_v, same_t = R.weld_vertices(v[[0, 1, 2, 5]], np.array([[0, 1, 2], [1, 3, 2]]))
    assert np.array_equal(same_v, v[[0, 1, 2, 5]])


def test_in_memory_split_meshes_are_welded(body):
    v, t, _, _ = body
    split_v = v[t.ravel()]
    split_t = np.arange(len(split_v)).reshape(-1, 3)
    g = geometry_from_arrays(split_v, split_t)
    assert g.n_points == len(np.unique(v[np.unique(t)], axis=0))
    assert len(g.triangles) == len(t)
    assert np.allclose(g.vertices[g.triangles], v[t])
