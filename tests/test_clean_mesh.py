"""The light clean path for mesh samples (clean.clean_mesh_samples): the
same working cloud as clean_cloud, exact face normals oriented by the
winding (checked), a floor found when the mesh has one, none invented."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from o3dbody.intake.clean import clean_cloud, clean_mesh_samples
from o3dbody.pipeline import MESH_SAMPLES
from o3dbody.geometry.sampling import sample_surface
from o3dbody.intake.clean import largest_mesh_component

from .conftest import body_paths


@pytest.fixture(scope="module")
def body():
    paths = body_paths()
    assert paths, "data/bodies/*.ply missing: run python -m tools.make_bodies"
    path = next((p for p in paths if p.stem == "m_avg"), paths[0])
    m = o3d.io.read_triangle_mesh(str(path))
    return np.asarray(m.vertices).copy(), np.asarray(m.triangles).copy()


def _true_normals(v, t, pts):
    from scipy.spatial import cKDTree

    ref, nrm = sample_surface(v, t, 400_000, seed=99)
    return nrm[cKDTree(ref).query(pts, workers=-1)[1]]


def _outward(c, v, t) -> float:
    return float(np.mean(np.einsum("ij,ij->i", c.normals, _true_normals(v, t, c.points)) > 0))


def test_same_working_cloud_as_the_full_clean(body):
    v, t = body
    pts, nrm = sample_surface(v, t, MESH_SAMPLES, seed=0)
    light, full = clean_mesh_samples(pts, nrm), clean_cloud(pts, nrm)
    # Exact samples of one surface: the full path removes nothing either.
    assert full.removed == {"outliers": 0, "stray_clusters": 0}
    assert light.removed == full.removed and light.floor_plane is None
    assert np.array_equal(light.points, full.points)
    assert light.voxel == full.voxel and np.array_equal(light.kept, full.kept)
    assert abs(light.link / full.link - 1) < 0.01
    # Face normals agree with the PCA normals almost everywhere.
    assert np.median(np.einsum("ij,ij->i", light.normals, full.normals)) > 0.99
    assert light.tree is not None and light.tree.n == len(light.points)
    assert light.normal_confidence.shape == (len(light.points),)
    assert np.all((light.normal_confidence >= 0) & (light.normal_confidence <= 1 + 1e-6))


def test_deterministic(body):
    v, t = body
    pts, nrm = sample_surface(v, t, MESH_SAMPLES, seed=0)
    a, b = clean_mesh_samples(pts, nrm, seed=3), clean_mesh_samples(pts, nrm, seed=3)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.normals, b.normals)
    assert a.spacing == b.spacing


@pytest.mark.parametrize("inside_out", [False, True])
def test_normals_follow_the_winding_unless_inside_out(body, inside_out):
    v, t = body
    pts, nrm = sample_surface(v, t[:, ::-1] if inside_out else t, MESH_SAMPLES, seed=0)
    c = clean_mesh_samples(pts, nrm)
    assert _outward(c, v, t) > 0.995


def test_mixed_winding_falls_back_to_the_visibility_vote(body, monkeypatch):
    import o3dbody.intake.clean as clean

    v, t = body
    # Every other triangle flipped: the face normals cancel in the voxels.
    tt = t.copy()
    tt[::2] = tt[::2, ::-1]
    pts, nrm = sample_surface(v, tt, MESH_SAMPLES, seed=0)
    calls = []
    full = clean.clean_cloud
    monkeypatch.setattr(clean, "clean_cloud", lambda *a, **k: calls.append(a[1]) or full(*a, **k))
    c = clean.clean_mesh_samples(pts, nrm)
    assert calls == [None]               # the full clean, without the face normals
    assert _outward(c, v, t) > 0.97      # as on a cloud with no normals (docs/intake.md)


def test_a_platform_under_a_mesh_is_found(body):
    v, t = body
    # A 1 m x 1 m x 4 cm box platform the body stands on, sampled with it.
    box = o3d.geometry.TriangleMesh.create_box(1.0, 0.04, 1.0)
    bv = np.asarray(box.vertices) + [v[:, 0].mean() - 0.5, v[:, 1].min() - 0.04,
                                     v[:, 2].mean() - 0.5]
    vv = np.r_[v, bv]
    tt = np.r_[t, np.asarray(box.triangles) + len(v)]
    pts, nrm = sample_surface(vv, tt, MESH_SAMPLES + 60_000, seed=0)
    c = clean_mesh_samples(pts, nrm)
    assert c.floor_plane is not None
    assert abs(c.floor_plane[1]) > 0.99 and c.floor_plane[1] > 0     # normal up, to the body
    assert c.removed["floor"] > 0
    # What is left is the body: nothing below the platform's top.
    assert c.points[:, 1].min() > v[:, 1].min() - 0.005
    assert c.points[:, 1].max() == pytest.approx(v[:, 1].max(), abs=0.01)


def test_no_floor_is_invented_on_tilted_meshes(body):
    v, t = body
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        pts, nrm = sample_surface(v @ q.T * 1000.0, t, MESH_SAMPLES, seed=1)
        assert clean_mesh_samples(pts, nrm).floor_plane is None


def test_largest_component_pieces_share_vertices():
    # Two triangles touching at one vertex are one piece; a third apart is not.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0],
                  [5, 5, 5], [5.1, 5, 5], [5, 5.1, 5]], float)
    t = np.array([[0, 1, 2], [0, 3, 4], [5, 6, 7]])
    assert np.array_equal(largest_mesh_component(v, t), t[:2])


def test_voxel_neighbour_sums_do_not_wrap_rows():
    from o3dbody.intake.clean import add_voxel_neighbours

    # Voxels (0,0,0), (0,0,1), (0,1,0) and (0,0,3), plus (1,0,0); (0,0,3)
    # is nobody's face neighbour (the last voxel of a row never links to
    # the first of the next).
    ijk = np.array([[0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 0, 3], [1, 0, 0]])
    work = (ijk + 0.5) * 0.1
    # Normal sums; (0,1,0) faces away from (0,0,0): the other side of a
    # thin part, left out.
    vals = np.array([[1.0, 0.2, 0], [0.5, 1.0, 0], [-1.0, 0, 0.3], [10.0, 0, 0], [1.0, 10.0, 0]])
    out = add_voxel_neighbours(vals, work, np.zeros(3), 0.1)
    assert np.allclose(out[0], vals[0] + vals[1] + vals[4])
    assert np.allclose(out[1], vals[1] + vals[0])
    assert np.allclose(out[2], vals[2])
    assert np.allclose(out[3], vals[3])
    assert np.allclose(out[4], vals[4] + vals[0])
