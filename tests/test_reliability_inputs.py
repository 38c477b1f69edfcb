"""Issue 11's input rows: every good input is accepted in any pose of the
axes, every bad one told, and the outputs do not move under rigid motion,
scaling or reordering. (The command line's rows, --up -x, the atomic output
folder and the signals, are in test_cli_reliability.py.)"""

from __future__ import annotations

import itertools
import json

import numpy as np
import open3d as o3d
import pytest
from scipy.spatial.transform import Rotation

import o3dbody
from o3dbody.cli import main
from o3dbody.errors import NotHumanError, ReadError
from o3dbody.io.read import geometry_from_arrays, read_geometry
from o3dbody.pipeline import intake
from o3dbody.testing.simulate import ScanConfig, simulate_scan, variant_config

from .conftest import DATA, write_cloud, write_mesh

BODY = "f_avg"


@pytest.fixture(scope="module")
def body():
    from tools.makehuman import read_ply

    return read_ply(DATA / "bodies" / f"{BODY}.ply")  # metres, Y up, facing +Z


@pytest.fixture(scope="module")
def scan(body):
    return simulate_scan(*body, ScanConfig(seed=7, up="y", units="m", resolution=(160, 210)))


def _angle(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b),
                                              -1, 1))))


def _run(capsys, *argv):
    rc = main(["run", *map(str, argv), "--quiet"])
    return rc, capsys.readouterr().err.strip()


# ----------------------------------------------------------------------------- OBJ faces

def _quads(t: np.ndarray) -> list[list[int]]:
    """The triangles paired into quads across shared edges where they can be
    (greedy), the rest left as triangles."""
    by_edge: dict = {}
    for i, tri in enumerate(t):
        for k in range(3):
            by_edge.setdefault(frozenset((tri[k], tri[(k + 1) % 3])), []).append(i)
    used = np.zeros(len(t), bool)
    faces = []
    for i, tri in enumerate(t):
        if used[i]:
            continue
        used[i] = True
        for k in range(3):
            a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
            j = next((j for j in by_edge[frozenset((a, b))] if not used[j]), None)
            if j is not None:
                used[j] = True
                o = next(x for x in t[j] if x not in (a, b))
                faces.append([a, o, b, c])
                break
        else:
            faces.append(list(tri))
    return faces


def _write_obj(path, v, faces, style="plain"):
    with open(path, "w") as fh:
        for p in v:
            fh.write(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n")
        fh.write("vn 0 0 1\nvt 0 0\n")
        for f in faces:
            corner = {"plain": "{}", "slashes": "{}/1/1", "normal": "{}//1"}[style]
            fh.write("f " + " ".join(corner.format(i + 1) for i in f) + "\n")
    return path


def test_a_quad_mesh_obj_reads_whole_and_runs(tmp_path, body, capsys):
    v, t = body
    faces = _quads(t)
    assert sum(len(f) == 4 for f in faces) > len(faces) // 2
    path = _write_obj(tmp_path / "quads.obj", v, faces, "slashes")
    g = read_geometry(path)
    assert len(g.triangles) == len(t)  # two triangles per quad
    area = lambda vv, tt: np.linalg.norm(np.cross(vv[tt[:, 1]] - vv[tt[:, 0]],  # noqa: E731
                                                  vv[tt[:, 2]] - vv[tt[:, 0]]), axis=1).sum()
    assert area(g.vertices, g.triangles) == pytest.approx(area(v, t), rel=0.02)
    rc, err = _run(capsys, path, "--out", tmp_path / "out")
    assert rc == 0, err
    doc = json.loads((tmp_path / "out" / "body.json").read_text())
    assert {"knee_left", "elbow_right", "neck"} <= set(doc["joints"])


def test_obj_ngons_negative_indices_and_corner_forms(tmp_path):
    # A 60-sided prism: two 60-gons (the top one by relative indices) and
    # 60 quads, in three corner forms.
    n = 60
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.c_[np.cos(a), np.sin(a)]
    lines = [f"v {x:.6f} {y:.6f} 0" for x, y in ring] + [f"v {x:.6f} {y:.6f} 2" for x, y in ring]
    lines += ["vt 0 0", "vn 0 0 1", "f " + " ".join(str(n - i) for i in range(n)),
              "f " + " ".join(f"{i - n}/1/1" for i in range(n))]
    lines += [f"f {i + 1}//1 {(i + 1) % n + 1}//1 {(i + 1) % n + n + 1}//1 {i + n + 1}//1"
              for i in range(n)]
    path = tmp_path / "prism.obj"
    path.write_text("\n".join(lines) + "\n")
    g = read_geometry(path)
    assert g.vertices.shape == (2 * n, 3)
    assert len(g.triangles) == 2 * (n - 2) + 2 * n  # fans of n - 2, quads of 2
    top = g.triangles[n - 2:2 * (n - 2)]
    assert top.min() == n and top.max() == 2 * n - 1
    # Closed and consistently wound: every edge used twice, once each way.
    e = np.r_[g.triangles[:, [0, 1]], g.triangles[:, [1, 2]], g.triangles[:, [2, 0]]]
    assert len({tuple(x) for x in e}) == len(e)
    assert {tuple(x) for x in e} == {(b, a) for a, b in e}


@pytest.mark.parametrize("line, says", [("f 1 2", "at least three"), ("f 1 2 999", "names no"),
                                        ("f 1 x 3", "not a vertex index"), ("v 1 2", "three numbers")])
def test_a_malformed_obj_line_is_refused_with_its_number(tmp_path, body, line, says):
    v, t = body
    path = _write_obj(tmp_path / "bad.obj", v[:600], [f for f in t if max(f) < 600][:50])
    lines = path.read_text().splitlines()
    lines.insert(650, line)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ReadError, match=f"line 651: .*{says}"):
        read_geometry(path)


# ----------------------------------------------------------------------------- two bodies, text

def test_two_bodies_side_by_side_in_one_mesh_exit_5(tmp_path, body, capsys):
    v, t = body
    # 0.75 m apart, arms out: their boxes overlap.
    two = np.r_[v, v + [0.75, 0, 0]], np.r_[t, t + len(v)]
    assert np.ptp(v[:, 0]) > 0.75
    path = write_mesh(tmp_path / "two.ply", *two)
    rc, err = _run(capsys, path, "--out", tmp_path / "out")
    assert rc == 5 and "keep one person" in err and "\n" not in err
    assert not (tmp_path / "out" / "body.json").exists()


def test_a_garment_shell_is_not_a_second_person(body):
    from o3dbody.intake.clean import largest_mesh_component

    v, t = body
    # A loose shell 15 mm outside the body over the trunk: a separate
    # piece of a third of the body's area, lying on it.
    n = np.zeros_like(v)
    np.add.at(n, t.ravel(), np.repeat(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]),
                                      3, axis=0))
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
    trunk = (v[:, 1] > 0.8) & (v[:, 1] < 1.4)
    keep = trunk[t].all(axis=1)
    shell_t = t[keep] + len(v)
    tri = largest_mesh_component(np.r_[v, v + 0.015 * n], np.r_[t, shell_t])
    assert len(tri) == len(t)


def test_corrupt_xyz_lines_are_refused_with_the_first_line_number(tmp_path, scan, capsys):
    pts = scan.points[::4]
    lines = [f"{a:.5f} {b:.5f} {c:.5f}" for a, b, c in pts]
    rng = np.random.default_rng(3)
    bad = np.sort(rng.choice(len(lines), 25, replace=False))
    for k in bad:
        lines[k] = "12.5 abc 7"
    path = tmp_path / "scan.xyz"
    path.write_text("\n".join(lines) + "\n")
    before = path.read_bytes()
    rc, err = _run(capsys, path, "--out", tmp_path / "out")
    assert rc == 3
    assert f"line {bad[0] + 1} is not a point" in err and "24 more" in err and "\n" not in err
    assert not (tmp_path / "out").exists() and path.read_bytes() == before
    # A header line is not data.
    (tmp_path / "hdr.xyz").write_text("X Y Z\n" + "\n".join(f"{a:.5f} {b:.5f} {c:.5f}"
                                                             for a, b, c in pts) + "\n")
    assert read_geometry(tmp_path / "hdr.xyz").n_points == len(pts)


# ----------------------------------------------------------------------------- frames and poses

def _axis_frames() -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            R = np.zeros((3, 3))
            R[range(3), perm] = signs
            if np.linalg.det(R) > 0:
                out.append(R)
    return out


def test_all_24_axis_frames_of_a_mesh_and_a_scan(body, scan):
    v, t = body
    frames = _axis_frames()
    assert len(frames) == 24
    for R in frames:
        it = intake(geometry_from_arrays(v @ R.T * 1000.0, t))
        assert _angle(it.frame.up, R @ [0, 1, 0]) <= 2.0
        assert _angle(it.frame.front, R @ [0, 0, 1]) <= 5.0
    for R in frames[::4]:
        it = intake(geometry_from_arrays(scan.points @ R.T))
        assert _angle(it.frame.up, R @ scan.up) <= 2.0
        assert _angle(it.frame.front, R @ scan.front) <= 5.0


def test_lying_mesh_runs_along_its_length_with_and_without_up(tmp_path, body, capsys):
    v, t = body
    R = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # on its back: head +Z, face +Y
    path = write_mesh(tmp_path / "lying.ply", v @ R.T, t)
    for extra in ([], ["--up", "z"]):
        out = tmp_path / f"out{len(extra)}"
        rc, err = _run(capsys, path, "--out", out, *extra)
        assert rc == 0, err
        doc = json.loads((out / "body.json").read_text())
        assert _angle(doc["frame"]["up"], [0, 0, 1]) <= 2.0
        assert {"knee_left", "knee_right"} <= set(doc["joints"])


def test_a_scan_whose_floor_was_cropped_10mm_above_runs(tmp_path, body, capsys):
    v, t = body
    sc = simulate_scan(v, t, variant_config("booth", 2))
    paper = sc.inverse_transform_points(sc.points)
    path = write_cloud(tmp_path / "cropped.ply", sc.points[paper[:, 1] > 0.010])
    rc, err = _run(capsys, path, "--out", tmp_path / "out")
    assert rc == 0, err
    doc = json.loads((tmp_path / "out" / "body.json").read_text())
    assert _angle(doc["frame"]["up"], sc.up) <= 2.0
    assert {"ankle_left", "ankle_right", "knee_left"} <= set(doc["joints"])


def test_a_400_vertex_mesh_runs(tmp_path, body, capsys):
    v, t = body
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(t))
    coarse = m.simplify_quadric_decimation(790)
    assert 350 <= len(coarse.vertices) <= 450
    path = tmp_path / "coarse.ply"
    o3d.io.write_triangle_mesh(str(path), coarse)
    rc, err = _run(capsys, path, "--out", tmp_path / "out")
    assert rc == 0, err
    # A cloud of as few points is still too little.
    with pytest.raises(o3dbody.GeometryError, match="at least 500"):
        geometry_from_arrays(np.asarray(coarse.vertices))


# ----------------------------------------------------------------------------- stability

def _outputs(res):
    doc = res.to_json()
    pts = {f"landmark {k}": np.array(x["position"]) for k, x in doc["landmarks"].items()}
    pts.update({f"joint {k}": np.array(x) for k, x in doc["joints"].items()})
    return pts, res.frame.to_input(res.sweep.vertices)


def _moved_back(res, R, t, s):
    pts, sweep = _outputs(res)
    back = lambda q: (np.asarray(q) / s - t) @ R  # noqa: E731
    return {k: back(p) for k, p in pts.items()}, back(sweep)


def _compare(base, moved, tol_mm):
    p0, s0 = base
    p1, s1 = moved
    assert set(p1) == set(p0)
    worst = max(np.linalg.norm(p1[k] - p0[k]) for k in p0)
    assert 1000 * worst <= tol_mm, f"a point moved {1000 * worst:.2f} mm"
    assert s1.shape == s0.shape
    assert 1000 * np.linalg.norm(s1 - s0, axis=1).max() <= tol_mm


def test_a_mesh_moved_scaled_and_reordered_gives_the_same_body(body):
    v, t = body
    base = _outputs(o3dbody.process(geometry_from_arrays(v, t)))
    rng = np.random.default_rng(11)
    R = Rotation.random(random_state=12).as_matrix()
    shift, s = rng.uniform(-2, 2, 3), 1000.0
    perm = rng.permutation(len(v))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    res = o3dbody.process(geometry_from_arrays((v[perm] @ R.T + shift) * s, inv[t]))
    _compare(base, _moved_back(res, R, shift, s), 5.0)


def test_a_scan_moved_and_reordered_gives_the_same_body(scan):
    P = scan.points
    base = _outputs(o3dbody.process(geometry_from_arrays(P)))
    rng = np.random.default_rng(5)
    R = Rotation.random(random_state=6).as_matrix()
    shift = rng.uniform(-2, 2, 3)
    res = o3dbody.process(geometry_from_arrays(P[rng.permutation(len(P))] @ R.T + shift))
    _compare(base, _moved_back(res, R, shift, 1.0), 10.0)
