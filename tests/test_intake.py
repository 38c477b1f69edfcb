"""Intake acceptance in CI size: read -> clean -> orient on simulated raw scans
and on the body meshes, in frames covering all six up axes and all three
units; overrides; the inputs o3dbody must refuse. The full sweep (every
bundled body x 40 frames) is ``benchmarks/bench_intake.py --sweep``."""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody.intake.clean import REASONS, clean_cloud
from o3dbody.errors import FrameError, GeometryError, NotHumanError
from o3dbody.frame import axis_vector
from o3dbody.pipeline import intake
from o3dbody.io.read import geometry_from_arrays
from o3dbody.geometry.sampling import sample_surface
from o3dbody.testing.simulate import (LABEL_BODY, LABEL_FLOOR, LABEL_FLYING, LABEL_OUTLIER, ScanConfig,
                               random_config, scan_transform, simulate_scan)

from .conftest import body_paths

UP_NAMES = ("x", "-x", "y", "-y", "z", "-z")
UNIT_NAMES = ("m", "cm", "mm")
#: Small sensors keep the sample fast (about 65 k raw points per scan).
RES = (120, 160)


def _bodies() -> list[Path]:
    paths = body_paths() or ([Path(os.environ["O3DBODY_TEST_BODY"])]
                             if "O3DBODY_TEST_BODY" in os.environ else [])
    assert paths, "data/bodies/*.ply missing: run python -m tools.make_bodies"
    want = ["m_avg", "f_avg_abd30_flexp10"]
    chosen = [p for w in want for p in paths if p.stem == w]
    return chosen if len(chosen) == 2 else paths[:2]


BODIES = [p.stem for p in _bodies()]
BODY_PATHS = {p.stem: p for p in _bodies()}


@functools.lru_cache(maxsize=None)
def load_body(name: str):
    m = o3d.io.read_triangle_mesh(str(BODY_PATHS[name]))
    v, t = np.asarray(m.vertices).copy(), np.asarray(m.triangles).copy()
    v.setflags(write=False)
    t.setflags(write=False)
    return v, t


def frame_config(i: int, **over) -> ScanConfig:
    """Frame i of the CI sample: up axis i, units i mod 3 (all six up axes,
    every unit twice), random yaw/booth/noise from random_config."""
    return random_config(100 + i, up=UP_NAMES[i], units=UNIT_NAMES[i % 3],
                         resolution=RES, **over)


def _angle(a, b) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


@functools.lru_cache(maxsize=None)
def scan_case(name: str, i: int) -> dict:
    v, t = load_body(name)
    scan = simulate_scan(v, t, frame_config(i))
    it = intake(geometry_from_arrays(scan.points))
    kept = np.zeros(len(scan.points), bool)
    kept[it.clean.kept] = True
    lab = scan.labels
    near = (lab == LABEL_BODY) & (scan.surface_distance < 0.005 * scan.scale)
    return {
        "up_err": _angle(it.frame.up, scan.up), "front_err": _angle(it.frame.front, scan.front),
        "left_dot": float(it.frame.left @ scan.left), "units": it.frame.units,
        "units_true": scan.units,
        "keep_body": float(kept[near].mean()),
        "rm_floor": float((~kept[lab == LABEL_FLOOR]).mean()),
        "rm_outliers": float((~kept[lab == LABEL_OUTLIER]).mean()),
        "rm_flying": float((~kept[lab == LABEL_FLYING]).mean()),
        "stature_err_mm": (it.stature - float(np.ptp(v[:, 1]))) * 1000.0,
        "n_raw": len(scan.points), "clean": it.clean,
    }


@functools.lru_cache(maxsize=None)
def mesh_case(name: str, i: int) -> dict:
    v, t = load_body(name)
    m = scan_transform(frame_config(i))
    it = intake(geometry_from_arrays(v @ m[:3, :3].T + m[:3, 3], t))
    r = m[:3, :3] / np.linalg.norm(m[:3, 0])
    return {"up_err": _angle(it.frame.up, r[:, 1]), "front_err": _angle(it.frame.front, r[:, 2]),
            "left_dot": float(it.frame.left @ r[:, 0]), "units": it.frame.units,
            "units_true": frame_config(i).units,
            "stature_err_mm": (it.stature - float(np.ptp(v[np.unique(t), 1]))) * 1000.0}


CASES = [(b, i) for b in BODIES for i in range(6)]


def test_sample_covers_every_up_axis_and_unit():
    cfgs = [frame_config(i) for i in range(6)]
    assert {c.up for c in cfgs} == set(UP_NAMES)
    assert {c.units for c in cfgs} == set(UNIT_NAMES)


@pytest.mark.parametrize("name,i", CASES)
def test_raw_scan_frame_units_and_cleaning(name, i):
    r = scan_case(name, i)
    assert r["up_err"] <= 10.0
    assert r["front_err"] <= 30.0
    assert r["left_dot"] > 0.85  # the subject's left, not the mirror image
    assert r["units"] == r["units_true"]
    # The acceptance figures, against the simulator's labels.
    assert r["keep_body"] >= 0.99, r["keep_body"]
    assert r["rm_outliers"] >= 0.95, r["rm_outliers"]
    assert r["rm_floor"] >= 0.95, r["rm_floor"]
    assert r["rm_flying"] >= 0.85, r["rm_flying"]
    assert abs(r["stature_err_mm"]) < 25.0


@pytest.mark.parametrize("name,i", CASES)
def test_mesh_frame_units(name, i):
    r = mesh_case(name, i)
    assert r["up_err"] <= 10.0 and r["front_err"] <= 30.0
    assert r["left_dot"] > 0.85
    assert r["units"] == r["units_true"]


def test_stature_medians():
    scans = [abs(scan_case(*c)["stature_err_mm"]) for c in CASES]
    meshes = [abs(mesh_case(*c)["stature_err_mm"]) for c in CASES]
    assert np.median(scans) <= 10.0, scans
    assert np.median(meshes) <= 4.0, meshes


def test_mesh_stature_is_not_biased_by_the_up_estimate():
    """Mesh stature is the vertex extent along up: with the exact frame it is
    exact, and the detected up (tilted by under a degree or two) changes it
    by well under the 4 mm budget."""
    name = BODIES[0]
    v, t = load_body(name)
    exact = float(np.ptp(v[np.unique(t), 1]))
    given = intake(geometry_from_arrays(v, t), up="y", front="z")
    assert given.stature == pytest.approx(exact, abs=1e-9)
    auto = intake(geometry_from_arrays(v, t))
    tilt = _angle(auto.frame.up, [0, 1, 0])
    assert tilt < 3.0
    assert abs(auto.stature - exact) < 0.004
    # Tilting up by the detected error changes an extent by at most
    # height * (1 - cos) + width * sin: bounded, and small.
    assert abs(auto.stature - exact) <= exact * (1 - np.cos(np.radians(tilt))) + \
        0.5 * np.sin(np.radians(tilt)) + 1e-4


def test_cleaning_reports_what_it_removed():
    c = scan_case(BODIES[0], 0)["clean"]
    assert c.n_raw == scan_case(BODIES[0], 0)["n_raw"]
    assert len(c.reason) == c.n_raw
    assert np.array_equal(c.kept, np.flatnonzero(c.reason == 0))
    counts = np.bincount(c.reason, minlength=len(REASONS))
    assert c.removed["floor"] == counts[1] > 0
    assert c.removed["outliers"] == counts[2] > 0
    assert c.removed["stray_clusters"] == counts[3]
    assert len(c.kept) + sum(c.removed.values()) == c.n_raw
    assert c.normals.shape == c.points.shape
    assert np.allclose(np.linalg.norm(c.normals, axis=1), 1.0)


def test_intake_is_deterministic():
    v, t = load_body(BODIES[0])
    scan = simulate_scan(v, t, frame_config(2))
    a = intake(geometry_from_arrays(scan.points))
    b = intake(geometry_from_arrays(scan.points.copy()))
    assert np.array_equal(a.clean.kept, b.clean.kept)
    assert np.array_equal(a.clean.points, b.clean.points)
    assert np.array_equal(a.clean.normals, b.clean.normals)
    assert np.array_equal(a.frame.up, b.frame.up) and a.stature == b.stature


def test_small_platform_and_no_platform():
    v, t = load_body(BODIES[0])
    for size in (0.5, 2.5):
        scan = simulate_scan(v, t, frame_config(3, floor_size=size))
        c = clean_cloud(scan.points)
        kept = np.zeros(len(scan.points), bool)
        kept[c.kept] = True
        assert c.floor_plane is not None
        assert (~kept[scan.labels == LABEL_FLOOR]).mean() >= 0.95
    scan = simulate_scan(v, t, frame_config(4, floor=False))
    it = intake(geometry_from_arrays(scan.points))
    assert it.clean.floor_plane is None
    assert _angle(it.frame.up, scan.up) < 10 and _angle(it.frame.front, scan.front) < 30
    assert it.frame.units == scan.units


def test_no_floor_is_invented_on_meshes():
    for name in BODIES:
        v, t = load_body(name)
        for i in (0, 5):
            m = scan_transform(frame_config(i))
            pts, nrm = sample_surface(v @ m[:3, :3].T + m[:3, 3], t, 160_000, seed=0)
            assert clean_cloud(pts, nrm).floor_plane is None


# --------------------------------------------------------------------------
# overrides

@pytest.fixture(scope="module")
def zup_scan():
    """A millimetre scan standing on -z, facing +y (yaw 0)."""
    v, t = load_body(BODIES[0])
    scan = simulate_scan(v, t, random_config(7, up="-z", units="mm", yaw_deg=0.0,
                                             resolution=RES))
    assert np.allclose(scan.up, [0, 0, -1]) and np.allclose(scan.front, [0, 1, 0])
    return geometry_from_arrays(scan.points), scan


def test_up_front_units_overrides_are_honoured(zup_scan):
    g, scan = zup_scan
    it = intake(g, up="-z", front="y", units="mm")
    assert np.array_equal(it.frame.up, axis_vector("-z"))
    assert np.array_equal(it.frame.front, axis_vector("y"))
    assert np.allclose(it.frame.left, scan.left)
    assert it.frame.units == "mm"
    assert it.frame.confidence["up"] == it.frame.confidence["front"] == 1.0
    up_only = intake(g, up="-z")
    assert np.array_equal(up_only.frame.up, axis_vector("-z"))
    assert _angle(up_only.frame.front, scan.front) < 5
    front_only = intake(g, front="y")
    assert np.array_equal(front_only.frame.front, axis_vector("y"))
    assert _angle(front_only.frame.up, scan.up) < 5


@pytest.mark.parametrize("up,front", [("z", "z"), ("-z", "z"), ("x", "-x")])
def test_parallel_up_and_front_are_refused(zup_scan, up, front):
    with pytest.raises(FrameError, match="perpendicular"):
        intake(zup_scan[0], up=up, front=front)


@pytest.mark.parametrize("units", ["m", "cm"])
def test_units_contradicting_the_body_are_refused(zup_scan, units):
    with pytest.raises(FrameError, match=r"--units .* tall.*looks like mm"):
        intake(zup_scan[0], units=units)


def test_up_override_along_the_floor_is_refused(zup_scan):
    with pytest.raises(NotHumanError, match="lies down|not shaped like a standing"):
        intake(zup_scan[0], up="x")


# --------------------------------------------------------------------------
# inputs that are not one whole standing human

def _lying(v):
    """Lying on its back on the floor y = 0: front -> +y, head -> -z."""
    w = np.c_[v[:, 0], v[:, 2], -v[:, 1]]
    w[:, 1] -= w[:, 1].min()
    w[:, 2] -= w[:, 2].mean()
    return w


def test_lying_body_on_a_floor_is_refused():
    v, t = load_body(BODIES[0])
    for size in (1.0, 2.4):
        scan = simulate_scan(_lying(v), t, ScanConfig(seed=1, floor_size=size, resolution=RES,
                                                      units="cm", up="z"))
        with pytest.raises(NotHumanError, match="lies down"):
            intake(geometry_from_arrays(scan.points))


def test_lying_body_without_floor_needs_up():
    """Without a floor a lying body is a standing body in a rotated frame
    (documented): it is oriented along its own length. Given --up, it is
    refused as lying."""
    v, t = load_body(BODIES[0])
    scan = simulate_scan(_lying(v), t, ScanConfig(seed=2, floor=False, resolution=RES))
    it = intake(geometry_from_arrays(scan.points))
    assert _angle(it.frame.up, [0, 0, -1]) < 10
    with pytest.raises(NotHumanError, match="lies down"):
        intake(geometry_from_arrays(scan.points), up="y")
    with pytest.raises(NotHumanError, match="lies down"):
        intake(geometry_from_arrays(_lying(v), t), up="y")


def _two(v, t, gap=0.4):
    dx = np.ptp(v[:, 0]) / 2 + gap / 2
    return np.r_[v - [dx, 0, 0], v + [dx, 0, 0]], np.r_[t, t + len(v)]


@pytest.mark.parametrize("gap", [0.25, 0.6])
def test_two_people_in_one_scan_are_refused(gap):
    v, t = load_body(BODIES[0])
    v2, t2 = _two(v, t, gap)
    scan = simulate_scan(v2, t2, ScanConfig(seed=3, floor_size=2.6, distance=2.2, resolution=RES))
    with pytest.raises(NotHumanError, match="two or more"):
        intake(geometry_from_arrays(scan.points))
    pts, _ = sample_surface(v2, t2, 200_000, seed=0)
    with pytest.raises(NotHumanError, match="two or more"):
        intake(geometry_from_arrays(pts))


def test_two_people_in_one_mesh_are_refused_by_the_component_filter():
    from o3dbody.intake.clean import largest_mesh_component

    v, t = load_body(BODIES[0])
    with pytest.raises(NotHumanError, match="two or more"):
        largest_mesh_component(*_two(v, t))
    # One body plus a small detached prop (a 10 cm cube beside it) is fine.
    box = o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.1)
    bv = np.asarray(box.vertices) + [1.5, 0, 0]
    tri = largest_mesh_component(np.r_[v, bv], np.r_[t, np.asarray(box.triangles) + len(v)])
    assert np.array_equal(tri, t)


def test_two_people_in_one_mesh_are_refused():
    v, t = load_body(BODIES[0])
    with pytest.raises(NotHumanError):
        intake(geometry_from_arrays(*_two(v, t)))


def _upper_body(v, t):
    hip = 0.5 * np.ptp(v[:, 1])
    keep = (v[t][:, :, 1] > hip).all(axis=1)
    used = np.unique(t[keep])
    remap = np.full(len(v), -1)
    remap[used] = np.arange(len(used))
    return v[used], remap[t[keep]]


def test_partial_scan_upper_body_only_is_refused():
    v, t = load_body(BODIES[0])
    vp, tp = _upper_body(v, t)
    with pytest.raises(NotHumanError):
        intake(geometry_from_arrays(vp, tp))
    for floor, lift in ((False, vp[:, 1].min()), (True, 0.0)):
        scan = simulate_scan(vp - [0, lift, 0], tp, ScanConfig(seed=4, floor=floor,
                                                               resolution=RES, units="mm"))
        with pytest.raises(NotHumanError):
            intake(geometry_from_arrays(scan.points))


@pytest.mark.parametrize("shape", ["sphere", "cube", "tall box", "cylinder"])
def test_objects_are_refused(shape):
    if shape == "sphere":
        m = o3d.geometry.TriangleMesh.create_sphere(0.9, 60)
    elif shape == "cube":
        m = o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 1.0).subdivide_midpoint(5)
    elif shape == "tall box":  # person-sized, but no legs
        m = o3d.geometry.TriangleMesh.create_box(0.45, 1.75, 0.3).subdivide_midpoint(5)
    else:
        m = o3d.geometry.TriangleMesh.create_cylinder(0.2, 1.7, 60, 30)
    with pytest.raises(NotHumanError):
        intake(geometry_from_arrays(np.asarray(m.vertices), np.asarray(m.triangles)))
    pts, _ = sample_surface(np.asarray(m.vertices), np.asarray(m.triangles), 50_000)
    with pytest.raises(NotHumanError):
        intake(geometry_from_arrays(pts * 1000.0))


def test_empty_and_degenerate_arrays_are_refused():
    with pytest.raises(GeometryError):
        intake(geometry_from_arrays(np.zeros((0, 3))))
    with pytest.raises(GeometryError):
        intake(geometry_from_arrays(np.zeros((5000, 3))))
    line = np.c_[np.linspace(0, 1.7, 5000), np.zeros(5000), np.zeros(5000)]
    with pytest.raises((GeometryError, NotHumanError)):
        intake(geometry_from_arrays(line))


TEN_M = textwrap.dedent(r"""
    import json, sys, time
    import numpy as np, open3d as o3d
    from o3dbody.pipeline import intake
    from o3dbody.io.read import geometry_from_arrays
    from o3dbody.geometry.sampling import sample_surface

    def hwm_mb():
        for line in open("/proc/self/status"):
            if line.startswith(("VmHWM:", "VmRSS:")):
                yield line.split()[0], int(line.split()[1]) / 1024

    m = o3d.io.read_triangle_mesh(sys.argv[1])
    v, t = np.asarray(m.vertices), np.asarray(m.triangles)
    base, _ = sample_surface(v, t, 500_000, seed=0)
    rng = np.random.default_rng(0)
    pts = np.empty((10_000_000, 3))
    for k in range(20):  # a dense resampling: 20 jittered copies
        pts[k * 500_000:(k + 1) * 500_000] = base + rng.normal(scale=5e-4, size=base.shape)
    del base
    g = geometry_from_arrays(pts)
    del pts
    with open("/proc/self/clear_refs", "w") as fh:  # reset VmHWM
        fh.write("5")
    before = dict(hwm_mb())["VmRSS:"]
    t0 = time.perf_counter()
    it = intake(g)
    print(json.dumps({"seconds": time.perf_counter() - t0, "rss_before": before,
                      "peak": dict(hwm_mb())["VmHWM:"], "stature": it.stature,
                      "up": it.frame.up.tolist(), "working": len(it.clean.points),
                      "kept": len(it.clean.kept)}))
""")


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="needs Linux /proc")
def test_ten_million_points_work_in_bounded_memory(tmp_path):
    body = BODY_PATHS[BODIES[0]]
    proc = subprocess.run([sys.executable, "-c", TEN_M, str(body)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    v, _ = load_body(BODIES[0])
    assert r["kept"] > 9_500_000
    assert abs(r["stature"] - np.ptp(v[:, 1])) < 0.015
    assert r["up"][1] > 0.99
    # Intake's own peak on top of the 240 MB input: bounded (measured ~0.5 GB).
    assert r["peak"] - r["rss_before"] < 1200, r
    assert r["seconds"] < 120, r


# --------------------------------------------------------------------------
# normals

def _visible_from_outside(v, t, pts, n_dirs=48):
    """Points some ray from far outside reaches (not the mouth cavity, eye
    sockets and other modelled interior surfaces a scanner never sees)."""
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(v.astype(np.float32), t.astype(np.uint32))
    i = np.arange(n_dirs) + 0.5
    phi, th = np.arccos(1 - 2 * i / n_dirs), np.pi * (1 + 5 ** 0.5) * i
    dirs = np.c_[np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)]
    vis = np.zeros(len(pts), bool)
    for d in dirs:
        rays = np.c_[pts + 3.0 * d, np.tile(-d, (len(pts), 1))].astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
        vis |= np.abs(hit - 3.0) < 0.004
    return vis


def _true_normals(v, t, pts):
    from scipy.spatial import cKDTree

    ref, nrm = sample_surface(v, t, 400_000, seed=99)
    return nrm[cKDTree(ref).query(pts, workers=-1)[1]]


def test_normals_point_outwards_on_a_mesh_derived_cloud():
    v, t = load_body(BODIES[0])
    pts, _ = sample_surface(v, t, 160_000, seed=0)
    c = clean_cloud(pts)  # no normals given: estimated and oriented
    ok = np.einsum("ij,ij->i", c.normals, _true_normals(v, t, c.points)) > 0
    vis = _visible_from_outside(v, t, c.points)
    assert vis.mean() > 0.97
    assert ok[vis].mean() > 0.99, ok[vis].mean()
    assert ok.mean() > 0.97, ok.mean()
    assert c.normal_confidence is not None and c.normal_confidence.shape == (len(c.points),)


def test_normals_point_outwards_on_a_raw_scan():
    v, t = load_body(BODIES[1])
    scan = simulate_scan(v, t, frame_config(1))
    c = clean_cloud(scan.points)
    p = scan.inverse_transform_points(c.points)
    n = c.normals @ (scan.to_scan[:3, :3] / scan.scale)
    ok = np.einsum("ij,ij->i", n, _true_normals(v, t, p)) > 0
    assert ok.mean() > 0.99, ok.mean()


@pytest.mark.parametrize("inside_out", [False, True])
def test_mesh_normals_follow_the_winding_unless_inside_out(inside_out):
    v, t = load_body(BODIES[0])
    tt = t[:, ::-1] if inside_out else t
    it = intake(geometry_from_arrays(v, tt))
    ok = np.einsum("ij,ij->i", it.clean.normals, _true_normals(v, t, it.clean.points)) > 0
    assert ok.mean() > 0.995


@pytest.mark.parametrize("name", ["m_slim_tall", "m_muscular"])
def test_scan_stature_from_an_edge_on_crown(name):
    """A booth whose top sensors stand at 1.5 m sees a tall body's crown
    edge-on: its highest points lie under the vertex (the three highest
    read 11.4-11.5 mm low on m_slim_tall). The paraboloid through the cap
    finds the vertex (0.3-2.4 mm high on both bodies)."""
    from o3dbody.testing.simulate import random_config

    path = next((p for p in body_paths() if p.stem == name), None)
    if path is None:
        pytest.skip(f"{name} not bundled")
    m = o3d.io.read_triangle_mesh(str(path))
    v, t = np.asarray(m.vertices), np.asarray(m.triangles)
    truth = float(np.ptp(v[:, 1]))
    errs = []
    for seed in (1410, 1411):
        cfg = random_config(seed, heights=(0.5, 1.5), missing_sensors=())
        it = intake(geometry_from_arrays(simulate_scan(v, t, cfg).points))
        errs.append((it.stature - truth) * 1000.0)
    assert max(abs(e) for e in errs) <= 4.0, errs


def test_mesh_stature_bridges_an_open_crown():
    """A booth mesh's hole at the crown leaves its highest vertex on the
    rim, 6.7 mm under the source body's calvaria on f_avg_abd20_elb3_booth:
    the head top is the paraboloid's vertex through the rim instead; a
    closed mesh keeps its highest vertex (exact)."""
    from o3dbody.intake.clean import largest_mesh_component
    from tools.makehuman import load_body as load_truth

    v, t, truth = load_truth("f_avg_abd20_elb3_booth")
    y = v[np.unique(largest_mesh_component(v, t)), 1]    # the run's body (a stray triangle off)
    crown = truth["landmarks"]["calvaria"][1]
    assert crown - y.max() > 0.005       # the rim lies under the crown
    it = intake(geometry_from_arrays(v, t), up="y", front="z")
    # the head top, above the sole plane whatever that is (the soles are
    # open too, test_a_mesh_that_shows_no_sole_stands_under_its_lowest_vertex)
    top = it.frame.to_internal(np.array([[0.0, crown, 0.0]]))[0, 1]
    assert abs(it.sole + it.stature - top) < 0.002, (it.sole + it.stature - top) * 1000
    v, t, _ = load_truth("f_avg")
    it = intake(geometry_from_arrays(v, t), up="y", front="z")
    assert it.stature == pytest.approx(float(np.ptp(v[np.unique(t), 1])), abs=1e-9)


def test_a_mesh_that_shows_no_sole_stands_under_its_lowest_vertex():
    """A booth mesh's soles are cut open (its sensors saw none): its lowest
    vertex is the holes' rim, 5-7 mm above the sole the person stood on on
    these three, whose statures read 6.8-8.2 mm short of the person's. A
    mesh with no face lying flat near its lowest vertex stands, as a
    floorless scan does, a working spacing under it; a mesh that shows its
    soles keeps its lowest vertex, a hole or not (the clothed remesh's
    density trim opens a few there)."""
    from o3dbody.intake.clean import largest_mesh_component
    from tools.makehuman import load_body as load_truth

    for name in ("c_boy_9y_abd20_elb0_hand10_booth", "f_avg_abd20_elb3_booth",
                 "m_old_short_thighs_abd25_elb4_booth"):
        v, t, truth = load_truth(name)
        it = intake(geometry_from_arrays(v, t), up="y", front="z")
        assert it.soles_unseen, name
        assert abs(it.stature - truth["stature"]) < 0.006, (name, it.stature - truth["stature"])
    for name in ("f_avg", "m_avg_clothed_abd30_elb5_remesh"):
        v, t, truth = load_truth(name)
        it = intake(geometry_from_arrays(v, t), up="y", front="z")
        lo = it.frame.to_internal(v[np.unique(largest_mesh_component(v, t))])[:, 1].min()
        assert not it.soles_unseen and it.sole == lo, name


def test_body_json_says_when_the_sole_is_estimated():
    """``cleaning.sole_estimated``: the heights stand on a sole plane placed
    under the lowest point, on a booth mesh that shows no sole and on a
    scan without a floor; not on a closed mesh nor a scan with its floor."""
    import o3dbody
    from tools.makehuman import load_body as load_truth

    for name, want in (("c_boy_9y_abd20_elb0_hand10_booth", True), ("c_boy_9y", False)):
        v, t, _ = load_truth(name)
        doc = o3dbody.process(geometry_from_arrays(v, t)).to_json()
        assert doc["cleaning"]["sole_estimated"] is want, name
    v, t, _ = load_truth("c_boy_9y")
    for floor in (True, False):
        pts = simulate_scan(v, t, random_config(300, units="mm", floor=floor)).points
        doc = o3dbody.process(geometry_from_arrays(pts)).to_json()
        assert doc["cleaning"]["floor_found"] is floor
        assert doc["cleaning"]["sole_estimated"] is (not floor)
