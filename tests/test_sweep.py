"""Sweep surface: fixed topology, closed manifold mesh, accuracy, silhouette.

Real geometry: bundled MakeHuman bodies (meshes) and one simulated raw scan,
each run through the whole pipeline once (module fixtures).
"""

from __future__ import annotations

import numpy as np
import pytest

import o3dbody
from tools.makehuman import load_body
from o3dbody.sweep import (DEFAULT_RESOLUTION, build_sweep, check_resolution, min_angles,
                           sample_section, sweep_layout, sweep_topology)
from o3dbody.wireframe import build_wireframe, default_density

o3d = pytest.importorskip("open3d")

BODIES = ["f_avg", "m_avg_abd70", "c_girl_8y", "c_boy_9y_abd60_flexp5"]


def _edges_ok(T: np.ndarray, nv: int) -> dict:
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    key = e[:, 0] * nv + e[:, 1]
    rkey = e[:, 1] * nv + e[:, 0]
    und = np.sort(e, 1)
    _, cnt = np.unique(und[:, 0] * nv + und[:, 1], return_counts=True)
    return {"directed_unique": len(np.unique(key)) == len(key),
            "all_paired": bool(np.isin(rkey, key).all()),
            "two_faces_per_edge": bool((cnt == 2).all()),
            "euler": nv - len(cnt) + len(T),
            "degenerate": int(((T[:, 0] == T[:, 1]) | (T[:, 1] == T[:, 2])
                               | (T[:, 0] == T[:, 2])).sum()),
            "unused": nv - len(np.unique(T))}


# --------------------------------------------------------------------------- topology only


@pytest.mark.parametrize("n", [8, 12, 16, 28, 32, 64])
@pytest.mark.parametrize("density", [0.5, 1.0, 2.0])
def test_layout_is_a_closed_oriented_sphere(n, density):
    lay = sweep_layout(n, density)
    r = _edges_ok(lay.triangles, lay.n_vertices)
    assert r == {"directed_unique": True, "all_paired": True, "two_faces_per_edge": True,
                 "euler": 2, "degenerate": 0, "unused": 0}
    assert len(lay.vertex_section) == len(lay.vertex_part) == lay.n_vertices


def test_topology_depends_only_on_resolution_and_density():
    a = sweep_topology(16, 1.0)
    b = sweep_topology(16, 1.0)
    assert np.array_equal(a, b)
    assert not np.array_equal(sweep_topology(16, 1.0).shape, sweep_topology(20, 1.0).shape)
    # more sections with more density, N vertices per section
    l1, l2 = sweep_layout(16, 1.0), sweep_layout(16, 2.0)
    assert l2.n_sections > l1.n_sections
    ring = np.diff(l1.ring_start)
    assert set(ring.tolist()) <= {16, 17, 18}


def test_flipped_diagonals_are_fixed_and_split_whole_quads():
    from o3dbody.sweep.tables import DIAG_CB, DIAG_FLIP, DIAG_TB
    for hx in DIAG_FLIP.values():
        assert len(hx) == 4 * DIAG_TB and int(hx, 16) >= 0
    assert DIAG_CB == 16
    # some quads use the other diagonal; the list is still the same every call
    lay = sweep_layout(32, 2.0)
    T = lay.triangles
    assert np.array_equal(T, sweep_topology(32, 2.0))
    n = 32
    s0, s1 = lay.ring_start[0], lay.ring_start[1]
    tri0 = T[:2 * n].reshape(n, 2, 3)
    for c in range(n):
        quad = {s0 + c, s0 + (c + 1) % n, s1 + c, s1 + (c + 1) % n}
        assert set(tri0[c].ravel()) == quad


@pytest.mark.parametrize("bad", [0, 6, 10, 7.5, "x", 260, None])
def test_resolution_validation(bad):
    with pytest.raises(ValueError, match="resolution"):
        check_resolution(bad)


# --------------------------------------------------------------------------- on bodies


def _run(src):
    r = o3dbody.process(src)
    spacing = r.clean.link * r.frame.scale
    wf = build_wireframe(r.points, r.normals, r.landmarks, r.parts, r.joints, spacing,
                         density=default_density(DEFAULT_RESOLUTION))
    return r, wf


@pytest.fixture(scope="module")
def bodies():
    out = {}
    for name in BODIES:
        V, T, _ = load_body(name)
        r, wf = _run((V, T))
        out[name] = (r, wf, V, T, None)
    return out


@pytest.fixture(scope="module")
def scan():
    from o3dbody.testing.simulate import random_config, simulate_scan
    V, T, _ = load_body("m_avg")
    sc = simulate_scan(V, T, random_config(3))
    r, wf = _run(sc.points)
    return r, wf, V, T, np.linalg.inv(sc.to_scan)


def _to_truth(r, inv, X):
    Y = r.frame.to_input(X)
    if inv is not None:
        Y = Y @ inv[:3, :3].T + inv[:3, 3]
    return Y


def _mesh(V, T):
    return o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(T))


def _check_mesh(V, T):
    m = _mesh(V, T)
    assert m.is_edge_manifold(allow_boundary_edges=False)
    assert m.is_vertex_manifold()
    assert m.is_watertight()
    assert not m.is_self_intersecting()
    _, counts, _ = m.cluster_connected_triangles()
    assert len(counts) == 1
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    assert np.einsum("ij,ij->i", a, np.cross(b, c)).sum() > 0      # outward normals


def _distances(V, T, tV, tT):
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(tV.astype(np.float32)),
                        o3d.core.Tensor(tT.astype(np.uint32)))
    return scene.compute_distance(o3d.core.Tensor(V.astype(np.float32))).numpy()


def _min_angles(V, T):
    return min_angles(V[T])


@pytest.mark.parametrize("name", BODIES)
def test_sweep_is_one_closed_manifold_mesh(bodies, name):
    r, wf, tV, tT, _ = bodies[name]
    S = build_sweep(wf)
    V = _to_truth(r, None, S.vertices)
    _check_mesh(V, S.triangles)


def test_sweep_on_raw_scan(scan):
    r, wf, tV, tT, inv = scan
    S = build_sweep(wf)
    V = _to_truth(r, inv, S.vertices)
    _check_mesh(V, S.triangles)
    d = _distances(V, S.triangles, tV, tT)
    assert d.mean() < 0.0025 and np.percentile(d, 95) < 0.008


def test_same_triangles_and_vertex_count_on_every_body(bodies, scan):
    ref = None
    for r, wf, *_ in list(bodies.values()) + [scan]:
        S = build_sweep(wf)
        if ref is None:
            ref = S
        assert np.array_equal(S.triangles, ref.triangles)
        assert len(S.vertices) == len(ref.vertices)
        assert np.array_equal(S.vertex_section, ref.vertex_section)
    assert np.array_equal(ref.triangles, sweep_topology(DEFAULT_RESOLUTION,
                                                        default_density(DEFAULT_RESOLUTION)))


@pytest.mark.parametrize("name", BODIES)
def test_vertices_lie_on_the_true_surface(bodies, name):
    r, wf, tV, tT, _ = bodies[name]
    S = build_sweep(wf)
    d = _distances(_to_truth(r, None, S.vertices), S.triangles, tV, tT)
    assert d.mean() <= 0.002
    assert np.percentile(d, 95) <= 0.006


def test_coverage_and_triangle_quality(bodies):
    from o3dbody.geometry.sampling import sample_surface
    r, wf, tV, tT, _ = bodies["f_avg"]
    S = build_sweep(wf)
    V = _to_truth(r, None, S.vertices)
    pts, _ = sample_surface(tV, tT, 60000, seed=1)
    d = _distances(pts, None, V, S.triangles)
    # the true mesh includes closed eye sockets and the mouth cavity that no
    # outside surface reaches (2.5 % of its area): 95 % within 5 mm overall
    assert (d < 0.005).mean() >= 0.95
    assert (_min_angles(V, S.triangles) >= 20).mean() >= 0.985


def test_strip_maps_beat_nominal_angle_matching(bodies):
    """The calibrated strips (tools/calibrate_sweep.py) leave fewer thin
    triangles than merging the same loops by their nominal angles."""
    from o3dbody.sweep import merge_loops
    from o3dbody.sweep.tables import STRIP_MAP, map_angles
    lay = sweep_layout(DEFAULT_RESOLUTION, default_density(DEFAULT_RESOLUTION))
    assert set(lay.strips) == set(STRIP_MAP)
    for tab in STRIP_MAP.values():                       # monotone, one turn
        y = map_angles(np.linspace(0, 2 * np.pi, 400, endpoint=False), tab)
        assert (np.diff(y) >= 0).all() and y[-1] - y[0] < 2 * np.pi
    n_map = n_nom = 0
    for name in ("f_avg", "c_girl_8y"):
        r, wf, *_ = bodies[name]
        V = build_sweep(wf).vertices
        for st in lay.strips.values():
            a, b = st["triangles"]
            T = lay.triangles[a:b]
            nominal = np.asarray(merge_loops(st["A"], st["aa"], st["B"], st["bb"]))
            assert len(nominal) == len(T)                  # same vertices, re-paired
            n_map += int((_min_angles(V, T) < 20).sum())
            n_nom += int((_min_angles(V, nominal) < 20).sum())
    assert n_map < 0.6 * n_nom


def test_cap_relaxation(bodies, monkeypatch):
    """Relaxing the cap vertices thins out the bad triangles, keeps the base
    rings and poles, and keeps the caps on the body."""
    import o3dbody.sweep.build as sw
    r, wf, tV, tT, _ = bodies["m_avg_abd70"]
    S1 = build_sweep(wf)
    monkeypatch.setattr(sw, "RELAX_ITERATIONS", 0)
    S0 = build_sweep(wf)
    lay = sweep_layout(DEFAULT_RESOLUTION, wf.density)
    cap = np.zeros(len(S1.vertices), bool)
    for info in lay.caps.values():
        for start, m in info["rings"]:
            cap[start:start + m] = True
    assert np.array_equal(S0.vertices[~cap], S1.vertices[~cap])
    assert not np.array_equal(S0.vertices[cap], S1.vertices[cap])
    in_cap = cap[S1.triangles].any(axis=1)
    bad0 = (_min_angles(S0.vertices, S1.triangles)[in_cap] < 20).sum()
    bad1 = (_min_angles(S1.vertices, S1.triangles)[in_cap] < 20).sum()
    assert bad1 < 0.5 * bad0
    d0 = _distances(_to_truth(r, None, S0.vertices[cap]), None, tV, tT)
    d1 = _distances(_to_truth(r, None, S1.vertices[cap]), None, tV, tT)
    assert d1.mean() < d0.mean() + 0.0005
    _check_mesh(_to_truth(r, None, S1.vertices), S1.triangles)


@pytest.mark.parametrize("n", [8, 16, 32])
def test_every_resolution_is_closed(bodies, n):
    r, wf, *_ = bodies["f_avg"]
    S = build_sweep(wf, n)
    assert len(S.vertices) == sweep_layout(n, wf.density).n_vertices
    _check_mesh(_to_truth(r, None, S.vertices), S.triangles)


def test_silhouette_from_principal_axis(bodies):
    """Linking the Dp intersections (vertices 0 and N/2) of the sections draws
    the front-view silhouette (paper fig. 9): they lie on the boundary of
    their part's front-view (XY) projection."""
    from scipy.ndimage import binary_dilation, binary_erosion
    from scipy.spatial import cKDTree

    r, wf, *_ = bodies["f_avg"]
    n = 16
    parts = r.parts
    px = 0.004
    for part, lab in (("torso", 1), ("leg_left", 4), ("leg_right", 5), ("arm_left", 2)):
        a, b = wf.parts[part]
        secs = [s for s in wf.sections[a:b + 1] if not s.split and abs(s.normal[2]) < 0.5]
        P = r.points[parts == lab][:, :2]
        lo = P.min(0) - 0.02
        ij = np.floor((P - lo) / px).astype(int)
        img = np.zeros(ij.max(0) + 3, bool)
        img[ij[:, 0], ij[:, 1]] = True
        img = binary_dilation(img, iterations=2)
        img = binary_erosion(img, iterations=1)
        edge = img & ~binary_erosion(img)
        tree = cKDTree((np.argwhere(edge) + 0.5) * px + lo)
        q = np.array([sample_section(s, n)[0][[0, n // 2], :2] for s in secs]).reshape(-1, 2)
        d, _ = tree.query(q)
        assert np.median(d) < 0.006, part
        assert (d < 0.015).mean() > 0.85, part


def test_to_json_entry(bodies):
    r, wf, *_ = bodies["f_avg"]
    S = build_sweep(wf)
    j = S.to_json()
    assert j == {"file": "sweep.ply", "resolution": DEFAULT_RESOLUTION,
                 "sections": len(wf.sections), "vertices": len(S.vertices),
                 "triangles": len(S.triangles)}


def test_without_normals(bodies):
    """Normals only sharpen the contours (tilt correction); without them the
    surface is still closed and close to the body."""
    r, _, tV, tT, _ = bodies["f_avg"]
    wf = build_wireframe(r.points, None, r.landmarks, r.parts, r.joints, r.clean.link * r.frame.scale,
                         density=default_density(DEFAULT_RESOLUTION))
    S = build_sweep(wf)
    V = _to_truth(r, None, S.vertices)
    _check_mesh(V, S.triangles)
    assert _distances(V, S.triangles, tV, tT).mean() < 0.0025


def test_sweep_at_another_resolution(bodies):
    from o3dbody.pipeline import sweep_at

    r, wf, *_ = bodies["f_avg"]
    wf2, S = sweep_at(r, 16)
    assert S.resolution == 16 and len(S.vertices) == sweep_layout(16, 1.0).n_vertices
    # the same sections as the run's at its own resolution
    wf3, S3 = sweep_at(r, r.sweep.resolution)
    assert np.array_equal(S3.vertices, r.sweep.vertices)
    with pytest.raises(ValueError, match="resolution"):
        sweep_at(r, 18)
