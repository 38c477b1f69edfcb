"""Example-based modelling (issue 13, item 6): ``o3dbody stack`` stacks the
same-topology sweeps, joints and measurements of many bodies; the example
computes the mean body and the first modes of the bundled set (PCA)."""

from __future__ import annotations

import numpy as np
import pytest

from o3dbody.io.bundle import read_bundle
from o3dbody.rig.stack import load_stack, pca

from .conftest import body_paths
from .test_rig import bundle_of

#: The bundled rest-pose bodies (the posed variants would add pose modes).
REST = [p.stem for p in body_paths() if "_abd" not in p.stem]


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    from o3dbody.cli import main

    out = tmp_path_factory.mktemp("stack") / "shapes.npz"
    folders = [str(bundle_of(n)) for n in REST]
    assert main(["stack", *folders, "--out", str(out), "--quiet"]) == 0
    return load_stack(out)


def test_stack_holds_every_body_in_one_layout(shapes):
    B = len(REST)
    assert B >= 10
    st = shapes
    V = st.vertices.shape[1]
    assert st.vertices.shape == (B, V, 3) and st.joints.shape == (B, 21, 3)
    assert list(st.names) == [f"{n}-default" for n in REST]
    for b, name in enumerate(REST):
        bundle = read_bundle(bundle_of(name))
        sv, st_tri, _ = bundle.sweep
        assert np.array_equal(st_tri, st.triangles)
        # rig frame back to the input frame: p / s @ R + origin
        s = {"m": 1.0, "cm": 0.01, "mm": 0.001}[str(st.units[b])]
        back = st.vertices[b] / s @ st.rotations[b] + st.origins[b]
        assert np.abs(back - sv).max() < 1e-9
        # metres, Y up, floor at 0: the head is the stature above the floor
        assert abs(st.vertices[b][:, 1].min()) < 1e-12
        k = list(st.measurement_names).index("stature")
        assert abs(st.vertices[b][:, 1].max() - st.measurements[b, k]) < 0.02
        assert abs(st.measurements[b, k] - bundle.doc["measurements"]["stature"]) < 1e-9
        # NaN exactly where the body has no such measurement
        have = [n in bundle.doc["measurements"] for n in st.measurement_names]
        assert (np.isfinite(st.measurements[b]) == np.array(have)).all()
    assert np.isfinite(st.measurements).mean() > 0.9


def test_pca_example_mean_body_and_first_modes(shapes):
    """The documented example (docs/rig.md): the mean body and the first
    modes of the bundled set."""
    import open3d as o3d

    st = shapes
    mean, modes, sigma, scores = pca(st.vertices, k=3)
    B, V, _ = st.vertices.shape
    assert mean.shape == (V, 3) and modes.shape == (3, V, 3) and scores.shape == (B, 3)
    # the mean body is a body: closed, between the shortest and the tallest
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(mean),
                                  o3d.utility.Vector3iVector(st.triangles.astype(np.int32)))
    assert m.is_watertight()
    h = st.vertices[:, :, 1].max(axis=1)
    assert h.min() < mean[:, 1].max() < h.max()
    # orthonormal modes, decreasing spread; all modes rebuild every body exactly
    flat = modes.reshape(3, -1)
    assert np.allclose(flat @ flat.T, np.eye(3), atol=1e-9)
    assert np.all(np.diff(sigma) <= 0)
    mean_all, modes_all, sigma_all, scores_all = pca(st.vertices)
    rebuilt = mean_all + np.einsum("bk,kvj->bvj", scores_all, modes_all)
    assert np.abs(rebuilt - st.vertices).max() < 1e-9
    # the first mode is size: it explains most of the variance and its
    # scores follow stature (children at one end, tall adults at the other)
    share = sigma_all ** 2 / (sigma_all ** 2).sum()
    assert share[0] > 0.5
    stature = st.measurements[:, list(st.measurement_names).index("stature")]
    assert abs(np.corrcoef(scores[:, 0], stature)[0, 1]) > 0.9
    # moving along mode 1 by one sigma changes the stature by centimetres
    taller = mean + sigma[0] * modes[0]
    assert abs(taller[:, 1].max() - mean[:, 1].max()) > 0.03


def test_stack_errors(tmp_path, capsys):
    from o3dbody.cli import main

    a, b = bundle_of("f_avg"), bundle_of("m_avg", 16)
    out = tmp_path / "s.npz"
    assert main(["stack", str(a), str(b), "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "different resolutions" in err
    assert main(["stack", str(a), str(tmp_path / "nope"), "--out", str(out)]) == 3
    assert capsys.readouterr().err.count("\n") == 1
    assert main(["stack", str(a), "--out", str(tmp_path / "no" / "s.npz")]) == 8
    assert capsys.readouterr().err.count("\n") == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []
