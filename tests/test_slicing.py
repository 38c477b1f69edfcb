"""Tests of o3dbody.geometry.sections: exact mesh sections against analytic answers,
point sections against exact ones (clean and noisy clouds, primitives and a
MakeHuman body), parallel == individual, regions, ordering of non-convex
loops, on-plane vertices/edges/faces, unit independence, input errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody.geometry.sections import (Loop, PointSlicer, Section, estimate_spacing,
                                       mesh_section, mesh_sections_parallel, order_loop,
                                       polygon_properties, section_basis, smooth_contour,
                                       split_loops)
from o3dbody.tolerances import GAP_FACTOR, THICKNESS_FACTOR

ROOT = Path(__file__).resolve().parents[1]
SPACING = 0.005                      # working spacing of the test clouds (m)


# --------------------------------------------------------------------------- helpers


def _arrays(mesh: o3d.geometry.TriangleMesh):
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.triangles, np.int64)


def _sample(v, t, n, seed, noise=0.0):
    """Area-uniform surface samples with their face normals, plus Gaussian noise."""
    rng = np.random.default_rng(seed)
    a, b, c = (v[t[:, i]] for i in range(3))
    fn = np.cross(b - a, c - a)
    area = np.linalg.norm(fn, axis=1)
    face = rng.choice(len(t), n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    p = (1 - s)[:, None] * a[face] + (s * (1 - r2))[:, None] * b[face] + (s * r2)[:, None] * c[face]
    return p + rng.normal(0.0, noise, p.shape), fn[face] / area[face, None]


def _working_cloud(v, t, seed=0, noise=0.0, spacing=SPACING):
    """What the clean stage hands on: dense samples averaged per voxel."""
    area = 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]),
                                axis=1).sum()
    p, nrm = _sample(v, t, int(area / (spacing / 3) ** 2), seed, noise)
    key = np.floor((p - p.min(0)) / spacing).astype(np.int64)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    cnt = np.bincount(inv)[:, None]
    pts = np.stack([np.bincount(inv, p[:, k]) for k in range(3)], 1) / cnt
    nv = np.stack([np.bincount(inv, nrm[:, k]) for k in range(3)], 1)
    return pts, nv / np.maximum(np.linalg.norm(nv, axis=1, keepdims=True), 1e-12)


def _match(exact: Section, approx: Section, min_perimeter: float):
    """Pair the big loops of two sections by nearest centre."""
    ex = [lp for lp in exact.loops if lp.perimeter > min_perimeter]
    ap = [lp for lp in approx.loops if lp.perimeter > min_perimeter]
    pairs = []
    free = list(range(len(ap)))
    for a in ex:
        if not free:
            break
        k = min(free, key=lambda i: np.linalg.norm(ap[i].centre - a.centre))
        free.remove(k)
        pairs.append((a, ap[k]))
    return ex, ap, pairs


def _assert_agree(exact, approx, perimeter_tol, centre_tol, min_perimeter=0.1, where=""):
    ex, ap, pairs = _match(exact, approx, min_perimeter)
    assert len(ex) == len(ap), f"{where}: {len(ex)} exact loops, {len(ap)} from points"
    for a, b in pairs:
        dp = b.perimeter / a.perimeter - 1
        dc = np.linalg.norm(b.centre - a.centre)
        assert abs(dp) < perimeter_tol, f"{where}: perimeter {b.perimeter:.4f} vs {a.perimeter:.4f}"
        assert dc < centre_tol, f"{where}: centre off by {dc * 1e3:.2f} mm"


def _self_intersects(p: np.ndarray) -> bool:
    """Whether a closed polygon (M, 2) has two non-adjacent edges crossing."""
    a, b = p, np.roll(p, -1, 0)
    m = len(p)

    def orient(p0, p1, q):
        return np.sign((p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1])
                       - (p1[..., 1] - p0[..., 1]) * (q[..., 0] - p0[..., 0]))

    A, B = a[:, None], b[:, None]
    C, D = a[None], b[None]
    cross = ((orient(A, B, C) * orient(A, B, D) < 0) & (orient(C, D, A) * orient(C, D, B) < 0))
    i, j = np.nonzero(cross)
    adjacent = (np.abs(i - j) <= 1) | (np.abs(i - j) == m - 1)
    return bool((~adjacent).any())


def _band(curve: np.ndarray, n: int, noise: float, seed: int) -> np.ndarray:
    """n points uniformly along a closed polyline, with 2-D Gaussian noise."""
    rng = np.random.default_rng(seed)
    w = np.vstack([curve, curve[:1]])
    seg = np.diff(w, axis=0)
    length = np.linalg.norm(seg, axis=1)
    cum = np.r_[0.0, np.cumsum(length)]
    s = rng.random(n) * cum[-1]
    k = np.searchsorted(cum, s, side="right") - 1
    pts = w[k] + seg[k] * ((s - cum[k]) / length[k])[:, None]
    return pts + rng.normal(0.0, noise, pts.shape)


def _u_shape(width, height, arm):
    """A U (outer width x height, arms `arm` thick): the slot is width - 2 arm."""
    w, h, a = width, height, arm
    return np.array([(0, 0), (w, 0), (w, h), (w - a, h), (w - a, a), (a, a), (a, h), (0, h)],
                    dtype=float)


def _bean(n=400):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.1 * (1 + 0.25 * np.cos(2 * t))
    return np.c_[r * np.cos(t), 0.8 * r * np.sin(t) - 0.09 * np.exp(-((t - np.pi / 2) / 0.45) ** 2)]


def _body_path() -> Path | None:
    paths = sorted((ROOT / "data" / "bodies").glob("*.ply"))
    preferred = [p for p in paths if p.stem == "f_avg"]
    return (preferred or paths or [None])[0]


def _primitive_body():
    """Two cylinder legs under a box torso (metres, Y up): two loops at leg
    height, one at torso height."""
    parts = []
    for x in (-0.1, 0.1):
        leg = o3d.geometry.TriangleMesh.create_cylinder(0.07, 0.8, 64, 8)
        leg.rotate(o3d.geometry.get_rotation_matrix_from_xyz((-np.pi / 2, 0, 0)), center=(0, 0, 0))
        leg.translate((x, 0.4, 0.0))
        parts.append(leg)
    torso = o3d.geometry.TriangleMesh.create_box(0.36, 0.6, 0.22)
    torso.translate((-0.18, 0.8, -0.11))
    parts.append(torso.subdivide_midpoint(3))
    mesh = parts[0] + parts[1] + parts[2]
    return _arrays(mesh)


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def body():
    """(vertices, triangles, stature) of a MakeHuman body, or the primitive
    stand-in when data/bodies is missing."""
    path = _body_path()
    if path is None:
        v, t = _primitive_body()
    else:
        v, t = _arrays(o3d.io.read_triangle_mesh(str(path)))
        assert len(t) > 1000, f"{path} read as {len(t)} triangles"
    return v, t, float(v[:, 1].max())


@pytest.fixture(scope="module")
def body_cloud(body):
    v, t, _ = body
    return _working_cloud(v, t, seed=1)


@pytest.fixture(scope="module")
def noisy_body_cloud(body):
    v, t, _ = body
    return _working_cloud(v, t, seed=2, noise=0.002)


# Heights (fraction of stature) where the body's loops are well separated:
# shank, knee, thigh (two legs), chest and upper chest (torso + two arms),
# head. Hands (0.5-0.65), shoulders, neck and ears (0.8-0.9) have loops
# closer than the link distance or grazed by the plane.
BODY_FRACTIONS = (0.2, 0.3, 0.42, 0.72, 0.78, 0.95)


# --------------------------------------------------------------------------- exact mesh path


def test_sphere_section_is_a_circle_of_known_radius():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_sphere(1.0, 100))
    s = mesh_section(v, t, [0, 0.3, 0], [0, 1, 0])
    assert len(s.loops) == 1
    lp = s.loops[0]
    r = np.sqrt(1 - 0.3 ** 2)
    assert lp.perimeter == pytest.approx(2 * np.pi * r, rel=1e-3)
    assert lp.area == pytest.approx(np.pi * r * r, rel=2e-3)
    np.testing.assert_allclose(lp.centre, [0, 0.3, 0], atol=1e-6)
    # the contour is on the plane and on the sphere (up to the mesh's chord error)
    np.testing.assert_allclose(lp.points3d[:, 1], 0.3, atol=1e-12)
    assert np.abs(np.linalg.norm(lp.points3d, axis=1) - 1).max() < 1e-3
    np.testing.assert_array_equal(s.indices, -1)
    np.testing.assert_allclose(s.points2d[lp.indices], lp.points2d)
    # the cut faces' normals are the sphere's outward normals
    outward = s.points3d / np.linalg.norm(s.points3d, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", s.normals, outward) > 0.999).all()


def test_torus_through_its_axis_gives_two_circles():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_torus(1.0, 0.3, 120, 60))
    s = mesh_section(v, t, [0, 0, 0], [1, 0, 0])      # the plane x = 0 contains the Z axis
    assert len(s.loops) == 2
    for lp in s.loops:
        assert lp.perimeter == pytest.approx(2 * np.pi * 0.3, rel=1e-3)
        assert lp.area == pytest.approx(np.pi * 0.09, rel=3e-3)
    ys = sorted(lp.centre[1] for lp in s.loops)
    np.testing.assert_allclose(ys, [-1.0, 1.0], atol=1e-3)
    # across the axis: the outer and the inner contour, as two loops
    s = mesh_section(v, t, [0, 0, 0], [0, 0, 1])
    assert len(s.loops) == 2
    assert s.loops[0].area == pytest.approx(np.pi * 1.3 ** 2, rel=3e-3)
    assert s.loops[1].area == pytest.approx(np.pi * 0.7 ** 2, rel=3e-3)


def test_cylinder_cut_through_a_vertex_ring_equals_a_cut_between_rings():
    # create_cylinder(split=4) puts vertex rings at z = -1, -0.5, 0, 0.5, 1
    v, t = _arrays(o3d.geometry.TriangleMesh.create_cylinder(0.5, 2.0, 64, 4))
    on = mesh_section(v, t, [0, 0, 0.5], [0, 0, 1])
    off = mesh_section(v, t, [0, 0, 0.3], [0, 0, 1])
    assert len(on.loops) == len(off.loops) == 1
    assert on.loops[0].perimeter == pytest.approx(off.loops[0].perimeter, rel=1e-12)
    assert on.loops[0].area == pytest.approx(off.loops[0].area, rel=1e-12)
    # each on-plane vertex gives one point, no zero-length edges
    assert len(on.loops[0]) == 64
    edges = np.linalg.norm(np.diff(np.vstack([on.loops[0].points2d, on.loops[0].points2d[:1]]),
                                   axis=0), axis=1)
    assert edges.min() > 1e-6
    # a cap lying in the plane: its rim, when the mesh continues on the negative side
    top = mesh_section(v, t, [0, 0, 1.0], [0, 0, 1])
    assert len(top.loops) == 1 and len(top.loops[0]) == 64
    assert top.loops[0].area == pytest.approx(on.loops[0].area, rel=1e-12)
    assert mesh_section(v, t, [0, 0, -1.0], [0, 0, 1]).loops == ()
    assert len(mesh_section(v, t, [0, 0, -1.0], [0, 0, -1]).loops) == 1


def test_box_cut_along_two_edges_is_the_diagonal_rectangle():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 1.0))
    # the plane x = y contains the box's vertical edges (0,0,z) and (1,1,z)
    s = mesh_section(v, t, [0, 0, 0], [1, -1, 0])
    assert len(s.loops) == 1
    lp = s.loops[0]
    assert lp.perimeter == pytest.approx(2 * (np.sqrt(2) + 1), rel=1e-12)
    assert lp.area == pytest.approx(np.sqrt(2), rel=1e-12)
    np.testing.assert_allclose(lp.centre, [0.5, 0.5, 0.5], atol=1e-12)


def test_mesh_sections_parallel_equal_individual_sections():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_torus(0.3, 0.1, 60, 30))
    n = np.array([0.2, 0.3, 1.0])
    n /= np.linalg.norm(n)
    offsets = np.linspace(-0.12, 0.12, 9)
    for c, par in zip(offsets, mesh_sections_parallel(v, t, n, offsets)):
        one = mesh_section(v, t, c * n, n)
        assert len(par.loops) == len(one.loops)
        for a, b in zip(par.loops, one.loops):
            assert a.perimeter == pytest.approx(b.perimeter, rel=1e-9)
            np.testing.assert_allclose(a.centre, b.centre, atol=1e-9)
    assert mesh_sections_parallel(v, t, n, [1.0])[0].loops == ()


# --------------------------------------------------------------------------- points vs exact


@pytest.mark.parametrize("noise", [0.0, 0.002])
@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 0, 0), (0.3, 0.2, 1)])
def test_points_match_exact_sections_of_a_sphere(noise, normal):
    v, t = _arrays(o3d.geometry.TriangleMesh.create_sphere(0.15, 80))
    pts, nrm = _working_cloud(v, t, seed=3, noise=noise)
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    exact = mesh_section(v, t, 0.04 * n, n)
    for normals in (None, nrm):
        approx = PointSlicer(pts, normals).section(0.04 * n, n)
        _assert_agree(exact, approx, perimeter_tol=0.01 if noise == 0 else 0.02,
                      centre_tol=0.5e-3 if noise == 0 else 1e-3, min_perimeter=0.0,
                      where=f"sphere noise={noise}")
        assert approx.loops[0].area == pytest.approx(exact.loops[0].area, rel=0.02)


def test_points_match_exact_sections_of_a_torus():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_torus(0.3, 0.06, 120, 60))
    pts, nrm = _working_cloud(v, t, seed=4, noise=0.002)
    slicer = PointSlicer(pts, nrm)
    for normal in ([1, 0, 0], [0, 0, 1]):
        exact = mesh_section(v, t, [0, 0, 0], normal)
        assert len(exact.loops) == 2
        _assert_agree(exact, slicer.section([0, 0, 0], normal), 0.02, 2e-3, 0.0, f"torus {normal}")


@pytest.mark.parametrize("frac", BODY_FRACTIONS)
def test_body_points_match_exact_sections(body, body_cloud, frac):
    v, t, stature = body
    pts, nrm = body_cloud
    y = frac * stature
    exact = mesh_section(v, t, [0, y, 0], [0, 1, 0])
    for normals in (None, nrm):
        approx = PointSlicer(pts, normals).section([0, y, 0], [0, 1, 0])
        _assert_agree(exact, approx, 0.02, 2e-3, where=f"body y={y:.3f}")


@pytest.mark.parametrize("frac", BODY_FRACTIONS)
def test_noisy_body_points_match_exact_sections(body, noisy_body_cloud, frac):
    """2 mm of scanner noise: loops, centres within 2 mm, perimeters within 2 %."""
    v, t, stature = body
    pts, nrm = noisy_body_cloud
    y = frac * stature
    exact = mesh_section(v, t, [0, y, 0], [0, 1, 0])
    approx = PointSlicer(pts, nrm).section([0, y, 0], [0, 1, 0])
    _assert_agree(exact, approx, 0.02, 2e-3, where=f"noisy body y={y:.3f}")


def test_primitive_body_legs_and_torso():
    v, t = _primitive_body()
    pts, nrm = _working_cloud(v, t, seed=5, noise=0.002)
    slicer = PointSlicer(pts, nrm)
    legs, torso = slicer.sections_parallel([0, 1, 0], [0.4, 1.1])
    assert len(legs.loops) == 2 and len(torso.loops) == 1
    for lp in legs.loops:
        assert lp.perimeter == pytest.approx(2 * np.pi * 0.07, rel=0.02)
        assert abs(abs(lp.centre[0]) - 0.1) < 2e-3
    assert torso.loops[0].area == pytest.approx(0.36 * 0.22, rel=0.02)
    _assert_agree(mesh_section(v, t, [0, 1.1, 0], [0, 1, 0]), torso, 0.02, 2e-3, 0.0, "torso")


def test_tilt_correction_narrows_the_band_of_an_oblique_cut():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_cylinder(0.05, 0.6, 96, 12))
    pts, nrm = _working_cloud(v, t, seed=6)
    n = np.array([0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])       # 45 degrees to the axis
    exact = mesh_section(v, t, [0, 0, 0], n)
    plain = PointSlicer(pts).section([0, 0, 0], n)
    tilted = PointSlicer(pts, nrm).section([0, 0, 0], n)
    assert tilted.loops[0].residual < 0.5 * plain.loops[0].residual
    assert tilted.crossings2d is not None and plain.crossings2d is None
    for s in (plain, tilted):
        _assert_agree(exact, s, 0.01, 1e-3, 0.0, "oblique cylinder")


# ------------------------------------------------------------------------- parallel, region, units


def test_sections_parallel_equal_individual_sections(body_cloud, body):
    pts, nrm = body_cloud
    stature = body[2]
    slicer = PointSlicer(pts, nrm)
    offsets = np.linspace(0.05, 0.95, 7) * stature
    normal = np.array([0.1, 1.0, 0.05])
    normal /= np.linalg.norm(normal)
    for c, par in zip(offsets, slicer.sections_parallel(normal, offsets)):
        one = slicer.section(c * normal, normal)
        np.testing.assert_array_equal(par.indices, one.indices)
        assert len(par.indices) > 0
        assert [lp.perimeter for lp in par.loops] == pytest.approx(
            [lp.perimeter for lp in one.loops], rel=1e-12)


def test_region_restricts_the_slab(body_cloud, body):
    pts, nrm = body_cloud
    y = 0.3 * body[2]
    slicer = PointSlicer(pts, nrm)
    full = slicer.section([0, y, 0], [0, 1, 0])
    assert len(full.loops) == 2
    left = pts[:, 0] > 0
    part = slicer.section([0, y, 0], [0, 1, 0], region=left)
    assert len(part.loops) == 1
    assert (pts[part.indices, 0] > 0).all()
    ref = max(full.loops, key=lambda lp: lp.centre[0])          # the left leg
    assert part.loops[0].perimeter == pytest.approx(ref.perimeter, rel=1e-12)
    np.testing.assert_array_equal(np.sort(part.indices[part.loops[0].indices]),
                                  np.sort(full.indices[ref.indices]))
    # an index array is the same region as the mask
    same = slicer.section([0, y, 0], [0, 1, 0], region=np.flatnonzero(left))
    np.testing.assert_array_equal(same.indices, part.indices)
    stack = slicer.sections_parallel([0, 1, 0], [y], region=left)[0]
    np.testing.assert_array_equal(stack.indices, part.indices)
    # an empty region gives an empty section
    empty = slicer.section([0, y, 0], [0, 1, 0], region=np.zeros(len(pts), bool))
    assert empty.loops == () and len(empty.indices) == 0


def test_results_do_not_depend_on_units():
    v, t = _arrays(o3d.geometry.TriangleMesh.create_sphere(0.15, 60))
    pts, nrm = _working_cloud(v, t, seed=7, noise=0.002)
    m = PointSlicer(pts, nrm).section([0, 0.05, 0], [0, 1, 0])
    mm = PointSlicer(pts * 1000.0, nrm).section([0, 50.0, 0], [0, 1, 0])
    assert len(m.loops) == len(mm.loops) == 1
    assert mm.loops[0].perimeter == pytest.approx(1000 * m.loops[0].perimeter, rel=1e-6)
    assert mm.loops[0].area == pytest.approx(1e6 * m.loops[0].area, rel=1e-6)
    ex_m, ex_mm = (mesh_section(v * s, t, [0, 0.05 * s, 0], [0, 1, 0]) for s in (1.0, 1000.0))
    assert ex_mm.loops[0].perimeter == pytest.approx(1000 * ex_m.loops[0].perimeter, rel=1e-9)


def test_default_parameters_follow_the_spacing(body_cloud):
    pts, _ = body_cloud
    slicer = PointSlicer(pts)
    # a voxel-averaged cloud's surface spacing 1/sqrt(density) is about 0.8 voxel
    assert 0.6 * SPACING < slicer.spacing < 1.0 * SPACING
    assert slicer.thickness == pytest.approx(THICKNESS_FACTOR * slicer.spacing)
    assert slicer.gap == pytest.approx(GAP_FACTOR * slicer.spacing)
    # random (Poisson) samples of the same density give the same estimate
    rng = np.random.default_rng(0)
    plane = np.c_[rng.random((40000, 2)), np.zeros(40000)]         # 1 m^2: spacing 5 mm
    assert estimate_spacing(plane) == pytest.approx(0.005, rel=0.1)


# --------------------------------------------------------------------------- ordering, loops


@pytest.mark.parametrize("noise", [0.0, 0.0015])
def test_u_shape_with_a_narrow_slot_is_ordered_along_its_outline(noise):
    sp = SPACING
    u = _u_shape(0.2, 0.2, 0.09)                        # 20 mm slot = 4 spacings
    area, perimeter, _ = polygon_properties(u)
    pts = _band(u, int(perimeter / (0.5 * sp)), noise, seed=8)
    order = order_loop(pts, sp)
    assert sorted(order.tolist()) == list(range(len(pts)))
    contour = smooth_contour(pts[order], 2.0)
    a, per, _ = polygon_properties(contour)
    assert a > 0                                         # counter-clockwise
    assert a == pytest.approx(area, rel=0.03)
    assert per == pytest.approx(perimeter, rel=0.03)
    assert not _self_intersects(contour)
    # an angular sort fails this shape: the test can tell
    ang = np.argsort(np.arctan2(*(pts - pts.mean(0)).T[::-1]))
    assert abs(polygon_properties(pts[ang])[0] / area - 1) > 0.1


@pytest.mark.parametrize("noise", [0.0, 0.0015, 0.003])
def test_bean_is_ordered_into_a_simple_polygon(noise):
    bean = _bean()
    area, perimeter, _ = polygon_properties(bean)
    pts = _band(bean, int(perimeter / 0.0025), noise, seed=9)
    slicer_like = PointSlicer(np.c_[pts, np.zeros(len(pts))], spacing=SPACING)
    s = slicer_like.section([0, 0, 0], [0, 0, 1], thickness=1.0)
    assert len(s.loops) == 1
    lp = s.loops[0]
    assert lp.area == pytest.approx(abs(area), rel=0.02)
    assert lp.perimeter == pytest.approx(perimeter, rel=0.02)
    assert not _self_intersects(lp.points2d)
    # an angular sort cuts the bean's dent (10-15 % of the area)
    ang = np.argsort(np.arctan2(*(pts - pts.mean(0)).T[::-1]))
    assert abs(abs(polygon_properties(pts[ang])[0]) / abs(area) - 1) > 0.05


def test_open_arc_is_closed_across_its_hole():
    th = np.linspace(np.pi / 6, 2 * np.pi - np.pi / 6, 400)
    arc = np.c_[0.1 * np.cos(th), 0.1 * np.sin(th)]
    pts = np.c_[arc + np.random.default_rng(10).normal(0, 0.001, arc.shape), np.zeros(len(arc))]
    s = PointSlicer(pts, spacing=SPACING).section([0, 0, 0], [0, 0, 1], thickness=1.0)
    assert len(s.loops) == 1
    lp = s.loops[0]
    assert lp.max_gap == pytest.approx(0.1, rel=0.05)          # the closing chord
    assert lp.area == pytest.approx(abs(polygon_properties(arc)[0]), rel=0.02)
    assert not _self_intersects(lp.points2d)


def test_split_loops_links_within_gap_and_drops_specks():
    th = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    ring = np.c_[np.cos(th), np.sin(th)] * 0.1                  # 3.1 mm steps
    far = np.vstack([ring, ring + [0.2 + 0.02, 0.0], [[0.5, 0.5], [0.5, 0.501]]])
    comps = split_loops(far, gap=0.01)
    assert [len(c) for c in comps] == [200, 200]                # the speck of 2 is dropped
    assert comps[0].dtype == np.int64 and (np.diff(comps[0]) > 0).all()
    near = np.vstack([ring, ring + [0.2 + 0.005, 0.0]])         # 5 mm apart: one loop
    assert len(split_loops(near, gap=0.01)) == 1
    assert len(split_loops(far, gap=0.01, min_points=1)) == 3


def test_loops_are_counter_clockwise_and_sorted_by_area(body_cloud, body):
    pts, nrm = body_cloud
    s = PointSlicer(pts, nrm).section([0, 0.75 * body[2], 0], [0, 1, 0])
    areas = [lp.area for lp in s.loops]
    assert areas == sorted(areas, reverse=True) and len(areas) >= 3
    for lp in s.loops:
        assert isinstance(lp, Loop)
        assert polygon_properties(lp.points2d)[0] > 0
        assert len(np.unique(lp.indices)) == len(lp.indices)
        np.testing.assert_allclose(s.to_3d(lp.points2d), lp.points3d, atol=1e-12)
        np.testing.assert_allclose(s.to_3d(lp.centre2d), lp.centre, atol=1e-12)
    # slab points lie within half the thickness of the plane
    d = (pts[s.indices] - s.origin) @ s.normal
    assert np.abs(d).max() <= 0.5 * s.thickness * (1 + 1e-6)
    np.testing.assert_allclose(s.to_plane(pts[s.indices]), s.points2d, atol=1e-12)
    np.testing.assert_allclose(s.normals, nrm[s.indices])


# --------------------------------------------------------------------------- basis, smoothing


def test_plane_basis_is_the_papers_principal_axis():
    n, u, v = section_basis([0, 2, 0])
    np.testing.assert_allclose(n, [0, 1, 0])
    np.testing.assert_allclose(u, [1, 0, 0], atol=1e-15)          # Dp = N x Az = X
    np.testing.assert_allclose(v, [0, 0, -1], atol=1e-15)
    rng = np.random.default_rng(11)
    for normal in rng.normal(size=(20, 3)):
        n, u, v = section_basis(normal)
        dp = np.cross(n, [0, 0, 1])
        np.testing.assert_allclose(u, dp / np.linalg.norm(dp), atol=1e-12)
        np.testing.assert_allclose(np.cross(u, v), n, atol=1e-12)
        np.testing.assert_allclose(np.cross(n, u), v, atol=1e-12)
    n, u, v = section_basis([0, 0, -3])                               # Dp undefined: n x X
    np.testing.assert_allclose(u, np.cross([0, 0, -1], [1, 0, 0]), atol=1e-15)
    np.testing.assert_allclose(np.cross(u, v), n, atol=1e-15)


def test_smoothing_does_not_shrink_a_circle_but_removes_zigzag():
    th = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    circle = np.c_[np.cos(th), np.sin(th)] * 0.05
    sm = smooth_contour(circle, 6.0)
    assert polygon_properties(sm)[0] == pytest.approx(np.pi * 0.05 ** 2, rel=2e-3)
    zigzag = circle * (1 + 0.06 * (-1) ** np.arange(300))[:, None]
    assert polygon_properties(zigzag)[1] > 1.2 * 2 * np.pi * 0.05
    assert polygon_properties(smooth_contour(zigzag, 3.0))[1] == pytest.approx(
        2 * np.pi * 0.05, rel=3e-3)


# --------------------------------------------------------------------------- errors


def test_every_input_error_names_the_argument():
    pts = np.random.default_rng(12).random((100, 3))
    with pytest.raises(ValueError, match="points"):
        PointSlicer(pts[:, :2])
    with pytest.raises(ValueError, match="finite"):
        PointSlicer(np.vstack([pts, [np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="normals"):
        PointSlicer(pts, normals=pts[:10])
    with pytest.raises(ValueError, match="spacing"):
        PointSlicer(pts, spacing=0.0)
    with pytest.raises(ValueError, match="thickness"):
        PointSlicer(pts, spacing=0.1, thickness=-1.0)
    with pytest.raises(ValueError, match="gap"):
        PointSlicer(pts, spacing=0.1, gap=0.0)
    slicer = PointSlicer(pts, spacing=0.1)
    with pytest.raises(ValueError, match="normal"):
        slicer.section([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="origin"):
        slicer.section([0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="thickness"):
        slicer.section([0, 0, 0], [0, 0, 1], thickness=0.0)
    with pytest.raises(ValueError, match="region"):
        slicer.section([0, 0, 0], [0, 0, 1], region=np.ones(5, bool))
    with pytest.raises(ValueError, match="region"):
        slicer.section([0, 0, 0], [0, 0, 1], region=np.array([0, 100]))
    with pytest.raises(ValueError, match="region"):
        slicer.section([0, 0, 0], [0, 0, 1], region=np.array([0.5]))
    with pytest.raises(ValueError, match="points2d"):
        split_loops(pts, 0.1)
    with pytest.raises(ValueError, match="gap"):
        split_loops(pts[:, :2], 0.0)
    with pytest.raises(ValueError, match="points2d"):
        order_loop(pts)
    with pytest.raises(ValueError, match="spacing"):
        order_loop(pts[:, :2], spacing=-1.0)
    with pytest.raises(ValueError, match="points2d"):
        smooth_contour(pts, 2.0)
    with pytest.raises(ValueError, match="points2d"):
        polygon_properties(pts)
    with pytest.raises(ValueError, match="points"):
        estimate_spacing(pts[:5])
    v, t = _arrays(o3d.geometry.TriangleMesh.create_box())
    with pytest.raises(ValueError, match="triangles"):
        mesh_section(v, t + 100, [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="vertices"):
        mesh_section(v[:, :2], t, [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="normal"):
        mesh_sections_parallel(v, t, [0, 0, 0], [0.5])
