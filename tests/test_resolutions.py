"""Several resolutions in one run (issue 13, item 3): ``--resolution 8,16,32``
writes sweep_8.ply, sweep_16.ply, sweep_32.ply (sweep.ply the first), each
the same as a run at that resolution alone, sharing everything up to the
skeleton."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

import o3dbody
import o3dbody.deform.files  # noqa: F401  (the sweep_<N>.ply writers)
from o3dbody.cli import main
from o3dbody.cli.options import resolution
from o3dbody.io.bundle import write_bundle
from o3dbody.sweep import sweep_layout

ROOT = Path(__file__).resolve().parent.parent
BODY = ROOT / "data" / "bodies" / "c_girl_8y.ply"


@pytest.fixture(scope="module")
def several(tmp_path_factory):
    out = tmp_path_factory.mktemp("several") / "out"
    assert main(["run", str(BODY), "--resolution", "16,8,32", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def alone(tmp_path_factory):
    out = tmp_path_factory.mktemp("alone") / "out"
    r = o3dbody.process(str(BODY), resolution=16)
    write_bundle(r, out)
    return r, out


def test_one_file_per_resolution(several, alone):
    doc = json.loads((several / "body.json").read_text())
    from o3dbody.io.schema import validate
    validate(doc)
    sw = doc["sweep"]
    assert (sw["file"], sw["resolution"]) == ("sweep.ply", 16)
    assert [e["resolution"] for e in sw["resolutions"]] == [16, 8, 32]
    for e in sw["resolutions"]:
        n = e["resolution"]
        assert e["file"] == f"sweep_{n}.ply" and doc["files"][f"sweep_{n}"] == e["file"]
        lay = sweep_layout(n, n / 16)
        assert (e["vertices"], e["triangles"]) == (lay.n_vertices, len(lay.triangles))
        import open3d as o3d
        m = o3d.io.read_triangle_mesh(str(several / e["file"]))
        assert len(m.vertices) == lay.n_vertices
        assert m.is_edge_manifold(allow_boundary_edges=False) and m.is_vertex_manifold()
        assert np.array_equal(np.asarray(m.triangles), lay.triangles)
    # the first resolution's sweep is the contract's sweep.ply, and the same
    # as a run at that resolution alone, byte for byte
    r, out = alone
    assert (several / "sweep.ply").read_bytes() == (several / "sweep_16.ply").read_bytes()
    assert (several / "sweep.ply").read_bytes() == (out / "sweep.ply").read_bytes()
    a = json.loads((out / "body.json").read_text())
    assert a["landmarks"] == doc["landmarks"] and a["joints"] == doc["joints"]
    assert "sweeps" in doc["timings"]


def test_edit_keeps_every_resolution(several, tmp_path):
    out = tmp_path / "edited"
    assert main(["edit", str(several), "--section", "waist", "--scale", "1.1", "--out", str(out),
                 "--quiet"]) == 0
    doc = json.loads((out / "body.json").read_text())
    assert [e["resolution"] for e in doc["sweep"]["resolutions"]] == [16, 8, 32]
    for n in (8, 16, 32):
        assert (out / f"sweep_{n}.ply").is_file()


@pytest.mark.parametrize("text, value", [("16", 16), ("8,16,32", (8, 16, 32)),
                                         (" 32 , 8", (32, 8))])
def test_parser(text, value):
    assert resolution(text) == value


@pytest.mark.parametrize("text", ["8,8", "8,10", "x", "8,,16", "300"])
def test_parser_errors(text):
    with pytest.raises(argparse.ArgumentTypeError):
        resolution(text)


def test_cli_bad_list(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["run", str(BODY), "--resolution", "8,12,10", "--out", str(tmp_path / "o")])
    assert e.value.code == 2 and "resolution" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
