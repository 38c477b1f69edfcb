"""The command line's contract: exit codes, one-line errors, atomic output."""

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

from o3dbody.cli import main
from o3dbody.errors import EXIT_CODES

from .conftest import write_cloud, write_mesh


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def assert_one_line_error(err: str):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("o3dbody: ")


def test_version_and_module_entry():
    out = subprocess.run([sys.executable, "-m", "o3dbody", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip().startswith("o3dbody ")


def test_help_lists_exit_codes(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for code in EXIT_CODES:
        assert f"  {code}  " in out


@pytest.mark.parametrize("argv", [["run"], ["run", "x.ply", "--up", "w"],
                                  ["run", "x.ply", "--resolution", "10"], ["bogus"]])
def test_usage_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert_one_line_error(capsys.readouterr().err)


def _garbage(tmp_path: Path, kind: str) -> tuple[Path, int]:
    p = tmp_path / "in"
    if kind == "missing":
        return tmp_path / "nope.ply", 3
    if kind == "empty":
        p = tmp_path / "empty.ply"
        p.write_bytes(b"")
        return p, 3
    if kind == "text_as_ply":
        p = tmp_path / "garbage.ply"
        p.write_bytes(os.urandom(3000))
        return p, 3
    if kind == "wrong_ext":
        p = tmp_path / "scan.docx"
        p.write_bytes(b"hello")
        return p, 3
    if kind == "directory":
        p = tmp_path / "adir.ply"
        p.mkdir()
        return p, 3
    if kind == "truncated":
        sphere = o3d.geometry.TriangleMesh.create_sphere(1.0, 40)
        full = tmp_path / "full.ply"
        o3d.io.write_triangle_mesh(str(full), sphere)
        p = tmp_path / "trunc.ply"
        data = full.read_bytes()
        p.write_bytes(data[: len(data) // 2])
        return p, 3
    if kind == "nan":
        pts = np.random.default_rng(0).normal(size=(2000, 3))
        pts[5] = np.nan
        p = tmp_path / "nan.xyz"
        np.savetxt(p, pts)
        return p, 4
    if kind == "too_few":
        p = tmp_path / "few.xyz"
        np.savetxt(p, np.random.default_rng(0).normal(size=(20, 3)))
        return p, 4
    if kind == "sphere":
        s = o3d.geometry.TriangleMesh.create_sphere(0.9, 60)
        return write_mesh(tmp_path / "sphere.ply", np.asarray(s.vertices),
                          np.asarray(s.triangles)), 5
    if kind == "cube":
        s = o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 1.0).subdivide_midpoint(5)
        return write_mesh(tmp_path / "cube.obj", np.asarray(s.vertices),
                          np.asarray(s.triangles)), 5
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["missing", "empty", "text_as_ply", "wrong_ext", "directory",
                                  "truncated", "nan", "too_few", "sphere", "cube"])
def test_bad_input_one_line_code_no_output(tmp_path, capsys, kind):
    path, code = _garbage(tmp_path, kind)
    before = path.read_bytes() if path.is_file() else None
    out = tmp_path / "out"
    got, _, err = run_cli(capsys, "run", path, "--out", out)
    assert got == code, err
    assert_one_line_error(err)
    assert not (out / "body.json").exists()
    assert not any(out.glob("*")) if out.exists() else True
    if before is not None:
        assert path.read_bytes() == before


def test_unreadable_permissions(tmp_path, capsys, body_mesh_path):
    locked = tmp_path / "locked.ply"
    shutil.copy(body_mesh_path, locked)
    locked.chmod(0)
    if os.geteuid() != 0:
        got, _, err = run_cli(capsys, "run", locked, "--out", tmp_path / "o")
    else:
        # root reads anything: run the CLI as 'nobody' on a world-traversable copy.
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root without setpriv: cannot drop privileges")
        import tempfile

        tmp_path = Path(tempfile.mkdtemp(prefix="o3dbody-perm-", dir="/tmp"))
        tmp_path.chmod(0o777)
        locked = Path(shutil.copy(body_mesh_path, tmp_path / "locked.ply"))
        locked.chmod(0)
        try:
            proc = subprocess.run([setpriv, "--reuid=65534", "--regid=65534", "--clear-groups",
                                   sys.executable, "-m", "o3dbody", "run", str(locked), "--out",
                                   str(tmp_path / "o")], capture_output=True, text=True,
                                  env={**os.environ, "HOME": str(tmp_path)})
            got, err = proc.returncode, proc.stderr
            made_output = (tmp_path / "o").exists()
        finally:
            shutil.rmtree(tmp_path)
        assert not made_output
    assert got == 3, err
    assert_one_line_error(err)
    assert "permission" in err
    assert not (tmp_path / "o").exists()


def test_failed_run_removes_stale_body_json(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "body.json").write_text("{}")
    path, code = _garbage(tmp_path, "sphere")
    got, _, _ = run_cli(capsys, "run", path, "--out", out)
    assert got == code
    assert not (out / "body.json").exists()


def test_run_on_body_writes_schema_valid_json(tmp_path, capsys, body_mesh_path):
    src = tmp_path / body_mesh_path.name
    shutil.copy(body_mesh_path, src)
    before = src.read_bytes()
    out = tmp_path / "out"
    got, stdout, err = run_cli(capsys, "run", src, "--out", out)
    assert got == 0, err
    assert str(out / "body.json") in stdout
    doc = json.loads((out / "body.json").read_text())
    assert doc["schema"] == "o3dbody.body/1"
    assert doc["input"] == src.name
    assert doc["units"] == "m"
    for k in ("up", "front", "left"):
        v = np.array(doc["frame"][k])
        assert abs(np.linalg.norm(v) - 1) < 1e-4
    assert np.allclose(np.cross(doc["frame"]["up"], doc["frame"]["front"]), doc["frame"]["left"],
                       atol=1e-4)
    assert doc["frame"]["up"][1] > 0.98 and doc["frame"]["front"][2] > 0.95
    assert 0.5 < doc["measurements"]["stature"] < 2.5
    for name, rel in doc["files"].items():
        assert (out / rel).is_file(), name
    assert {"clean", "skeleton", "sweep", "wireframe"} <= set(doc["files"])
    sweep = o3d.io.read_triangle_mesh(str(out / doc["files"]["sweep"]))
    assert len(sweep.vertices) == doc["sweep"]["vertices"]
    assert len(sweep.triangles) == doc["sweep"]["triangles"]
    assert doc["sweep"]["resolution"] == 32
    assert sweep.is_edge_manifold() and sweep.is_vertex_manifold()
    # The sweep is in the input's frame: its extent along up is the stature.
    h = np.ptp(np.asarray(sweep.vertices) @ np.array(doc["frame"]["up"]))
    assert abs(h - doc["measurements"]["stature"]) < 0.03
    assert len(doc["joints"]) == 21 and not doc["missing"]
    assert not list(out.glob(".*tmp*"))
    assert src.read_bytes() == before


def test_run_default_out_dir_and_quiet(tmp_path, capsys, body_mesh_path, monkeypatch):
    src = tmp_path / "subject.ply"
    shutil.copy(body_mesh_path, src)
    monkeypatch.chdir(tmp_path)
    got, stdout, err = run_cli(capsys, "run", src, "--quiet")
    assert got == 0, err
    assert stdout == ""
    assert (tmp_path / "subject.o3dbody" / "body.json").is_file()


def test_point_cloud_ply_is_detected(tmp_path, capsys, body_mesh_path):
    from o3dbody.geometry.sampling import sample_surface

    mesh = o3d.io.read_triangle_mesh(str(body_mesh_path))
    pts, _ = sample_surface(np.asarray(mesh.vertices), np.asarray(mesh.triangles), 60000, seed=1)
    src = write_cloud(tmp_path / "cloud.ply", pts)
    got, _, err = run_cli(capsys, "run", src, "--out", tmp_path / "o")
    assert got == 0, err
    doc = json.loads((tmp_path / "o" / "body.json").read_text())
    assert doc["kind"] == "points"
