"""Tests of the raw-scan simulator (o3dbody.testing.simulate)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from o3dbody.testing.simulate import (
    LABEL_BODY,
    LABEL_FLOOR,
    LABEL_FLYING,
    LABEL_OUTLIER,
    UP_AXES,
    ScanConfig,
    random_config,
    read_scan_sidecar,
    scan_transform,
    simulate_scan,
    write_scan,
)
from o3dbody.frame import UNITS_PER_METRE as UNIT_SCALE

# Small images keep every test well under a second or two.
FAST = dict(resolution=(64, 96))

ROOT = Path(__file__).resolve().parents[1]


def _primitive_body():
    """A closed, body-sized stand-in: legs, torso, arms, head (metres, paper
    frame, soles at y = 0, stature 1.7 m)."""

    def cyl(radius, y0, y1, x):
        m = o3d.geometry.TriangleMesh.create_cylinder(radius, y1 - y0, 32, 4)
        v = np.asarray(m.vertices)
        # Z-aligned and centred -> Y-aligned from y0 to y1 (a proper rotation).
        m.vertices = o3d.utility.Vector3dVector(
            np.column_stack([v[:, 0] + x, v[:, 2] + (y0 + y1) / 2, -v[:, 1]]))
        return m

    head = o3d.geometry.TriangleMesh.create_sphere(0.1, 24)
    head.translate((0.0, 1.6, 0.0))
    mesh = (cyl(0.07, 0.0, 0.85, -0.1) + cyl(0.07, 0.0, 0.85, 0.1)
            + cyl(0.16, 0.8, 1.45, 0.0) + cyl(0.045, 0.85, 1.4, -0.24)
            + cyl(0.045, 0.85, 1.4, 0.24) + head)
    return np.asarray(mesh.vertices).copy(), np.asarray(mesh.triangles).copy()


@pytest.fixture(scope="module")
def body():
    """A real body from data/bodies if one is there, else the primitive."""
    plys = sorted((ROOT / "data" / "bodies").glob("*.ply"))
    if not plys and "O3DBODY_TEST_BODY" in os.environ:
        plys = [Path(os.environ["O3DBODY_TEST_BODY"])]
    if plys:
        mesh = o3d.io.read_triangle_mesh(str(plys[0]))
        v, t = np.asarray(mesh.vertices), np.asarray(mesh.triangles)
        if len(t):
            v = v - [0.0, v[:, 1].min(), 0.0]
            return v.astype(np.float64), t
    return _primitive_body()


def _scene(v, t):
    s = o3d.t.geometry.RaycastingScene()
    s.add_triangles(o3d.core.Tensor(v.astype(np.float32)),
                    o3d.core.Tensor(t.astype(np.uint32)))
    return s


def _along_ray_error(scan, v, t):
    """Exact signed range error of body points: |p - o| minus the true range
    along the same ray (paper frame, metres). Returns (error, range)."""
    m = scan.labels == LABEL_BODY
    p = scan.inverse_transform_points(scan.points[m])
    o = scan.inverse_transform_points(scan.sensor_origins)[scan.sensor[m]]
    rng = np.linalg.norm(p - o, axis=1)
    d = (p - o) / rng[:, None]
    hit = _scene(v, t).cast_rays(o3d.core.Tensor(
        np.hstack([o, d]).astype(np.float32)))["t_hit"].numpy()
    return rng - hit, rng


# ----------------------------------------------------------------------------
# determinism

def test_same_seed_bit_identical_other_seed_differs(body):
    v, t = body
    cfg = ScanConfig(seed=7, **FAST, units="mm", up="z", yaw_deg=33.0,
                     translation=(1500.0, -200.0, 40.0), with_normals=True)
    a, b = simulate_scan(v, t, cfg), simulate_scan(v, t, cfg)
    for name in ("points", "normals", "labels", "sensor", "surface_distance"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = simulate_scan(v, t, dataclasses.replace(cfg, seed=8))
    assert c.points.shape != a.points.shape or not np.array_equal(c.points, a.points)


def test_frame_does_not_change_the_draws(body):
    # The same seed in another frame is the same scan, only re-expressed.
    v, t = body
    base = simulate_scan(v, t, ScanConfig(seed=2, **FAST))
    other = simulate_scan(v, t, ScanConfig(seed=2, **FAST, units="cm", up="-x",
                                           yaw_deg=211.0, translation=(5.0, 6.0, 7.0)))
    assert np.array_equal(base.labels, other.labels)
    np.testing.assert_allclose(other.inverse_transform_points(other.points),
                               base.points, atol=1e-9)


# ----------------------------------------------------------------------------
# noise

def test_range_noise_matches_model(body):
    v, t = body
    cfg = ScanConfig(seed=1, **FAST, floor=False, flying_prob=0.0, outlier_fraction=0.0,
                     noise_a=0.001, noise_b=0.002)
    scan = simulate_scan(v, t, cfg)
    assert set(np.unique(scan.labels)) == {LABEL_BODY}
    err, rng = _along_ray_error(scan, v, t)
    z = err / (cfg.noise_a + cfg.noise_b * rng ** 2)
    assert abs(z.mean()) < 0.05
    assert 0.93 < z.std() < 1.07
    # The distance to the surface is the along-ray error times cos(incidence).
    d = scan.surface_distance[scan.labels == LABEL_BODY]
    assert np.all(d <= np.abs(err) + 1e-5)
    assert np.sqrt(np.mean(d ** 2)) > 0.3 * np.sqrt(np.mean(err ** 2))


def test_noise_grows_with_distance(body):
    v, t = body
    stds = []
    for dist in (1.0, 2.0):
        cfg = ScanConfig(seed=3, **FAST, distance=dist, floor=False, flying_prob=0.0,
                         outlier_fraction=0.0, max_range=4.0)
        scan = simulate_scan(v, t, cfg)
        err, rng = _along_ray_error(scan, v, t)
        stds.append(err.std())
        expect = np.sqrt(np.mean((cfg.noise_a + cfg.noise_b * rng ** 2) ** 2))
        assert 0.9 * expect < err.std() < 1.1 * expect
        # ~1 mm at 1 m, a few mm at 2 m: the structured-light/ToF regime.
        assert 0.0007 < err.std() < 0.004
    assert stds[1] > 1.8 * stds[0]


# ----------------------------------------------------------------------------
# labels

def test_floor_points_on_platform(body):
    v, t = body
    cfg = ScanConfig(seed=4, **FAST)
    scan = simulate_scan(v, t, cfg)
    f = scan.points[scan.labels == LABEL_FLOOR]
    assert len(f) > 500
    sig = cfg.noise_a + cfg.noise_b * cfg.max_range ** 2
    assert np.all(f[:, 1] < 5 * sig)
    assert np.all(f[:, 1] > -cfg.floor_thickness - 5 * sig)
    assert np.mean(np.abs(f[:, 1]) < 5 * sig) > 0.9  # mostly the top face
    centre = np.array([(v[:, 0].min() + v[:, 0].max()) / 2, (v[:, 2].min() + v[:, 2].max()) / 2])
    assert np.all(np.hypot(f[:, 0] - centre[0], f[:, 2] - centre[1])
                  < cfg.floor_size / 2 + 5 * sig)
    none = simulate_scan(v, t, dataclasses.replace(cfg, floor=False))
    assert not np.any(none.labels == LABEL_FLOOR)


@pytest.mark.parametrize("fraction", [0.0, 0.01, 0.05])
def test_outlier_fraction(body, fraction):
    v, t = body
    cfg = ScanConfig(seed=5, **FAST, outlier_fraction=fraction)
    scan = simulate_scan(v, t, cfg)
    n_out = np.count_nonzero(scan.labels == LABEL_OUTLIER)
    assert abs(n_out / len(scan.labels) - fraction) < 1e-3
    assert np.all(scan.sensor[scan.labels == LABEL_OUTLIER] == -1)
    assert np.all(scan.sensor[scan.labels != LABEL_OUTLIER] >= 0)
    if n_out:
        # Uniform in the booth box, so mostly far from the body.
        assert np.median(scan.surface_distance[scan.labels == LABEL_OUTLIER]) > 0.1


def test_flying_pixels_exist_and_float_off_the_surface(body):
    v, t = body
    cfg = ScanConfig(seed=6, **FAST, flying_prob=0.5)
    scan = simulate_scan(v, t, cfg)
    fly = scan.labels == LABEL_FLYING
    assert fly.sum() > 100
    d = scan.surface_distance
    sig = cfg.noise_a + cfg.noise_b * cfg.distance ** 2
    assert np.median(d[fly]) > 0.05
    assert np.mean(d[fly] > 3 * sig) > 0.8
    assert np.percentile(d[scan.labels == LABEL_BODY], 99) < 4 * sig
    none = simulate_scan(v, t, dataclasses.replace(cfg, flying_prob=0.0))
    assert not np.any(none.labels == LABEL_FLYING)


def test_labels_dtype_and_shapes(body):
    v, t = body
    scan = simulate_scan(v, t, ScanConfig(seed=0, **FAST))
    k = len(scan.points)
    assert scan.points.shape == (k, 3) and scan.points.dtype == np.float64
    assert scan.labels.shape == (k,) and scan.labels.dtype == np.int8
    assert scan.sensor.shape == (k,) and scan.surface_distance.shape == (k,)
    assert scan.normals is None
    assert set(np.unique(scan.labels)) <= {0, 1, 2, 3}
    assert scan.sensor_origins.shape == (scan.config.n_sensors, 3)


def test_normals_face_the_sensor(body):
    v, t = body
    scan = simulate_scan(v, t, ScanConfig(seed=0, **FAST, with_normals=True, up="-z",
                                          units="mm", yaw_deg=70.0))
    n = scan.normals
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
    m = scan.labels == LABEL_BODY
    to_sensor = scan.sensor_origins[scan.sensor[m]] - scan.points[m]
    assert np.all(np.einsum("ij,ij->i", n[m], to_sensor) > 0)


def test_registration_error_offsets_whole_views(body):
    v, t = body
    cfg = ScanConfig(seed=12, **FAST, floor=False, flying_prob=0.0, outlier_fraction=0.0)
    clean = simulate_scan(v, t, cfg)
    bad = simulate_scan(v, t, dataclasses.replace(cfg, registration_error=0.01))
    d0, d1 = clean.surface_distance, bad.surface_distance
    assert np.median(d1) > 3 * np.median(d0)
    # Each sensor moves rigidly: its per-view offsets are coherent, not noise.
    s = bad.sensor == bad.sensor[0]
    assert np.median(d1[s]) > 2e-3


# ----------------------------------------------------------------------------
# sensors

def test_missing_sensor_reduces_count_and_keeps_the_rest(body):
    v, t = body
    cfg = ScanConfig(seed=9, **FAST, outlier_fraction=0.0)
    full = simulate_scan(v, t, cfg)
    part = simulate_scan(v, t, dataclasses.replace(cfg, missing_sensors=(4,)))
    assert len(part.points) < len(full.points)
    assert not np.any(part.sensor == 4) and np.any(full.sensor == 4)
    keep = full.sensor != 4
    assert np.array_equal(part.points, full.points[keep])


def test_booth_sees_the_whole_subject(body):
    v, t = body
    scan = simulate_scan(v, t, ScanConfig(seed=0, **FAST))
    p = scan.points[scan.labels == LABEL_BODY]
    # Points from head to toe and all around.
    assert p[:, 1].max() > v[:, 1].max() - 0.02
    assert p[:, 1].min() < 0.03
    assert p[:, 0].min() < v[:, 0].min() + 0.02 and p[:, 0].max() > v[:, 0].max() - 0.02
    assert p[:, 2].min() < v[:, 2].min() + 0.02 and p[:, 2].max() > v[:, 2].max() - 0.02


# ----------------------------------------------------------------------------
# frames and units

@pytest.mark.parametrize("up", list(UP_AXES))
def test_frame_for_every_up_axis(body, up):
    v, t = body
    yaw = float(np.random.default_rng(abs(hash(up)) % 1000).uniform(0, 360))
    cfg = ScanConfig(seed=0, **FAST, up=up, yaw_deg=yaw, units="mm",
                     translation=(120.0, -3400.0, 950.0))
    scan = simulate_scan(v, t, cfg)
    r = scan.to_scan[:3, :3] / 1000.0
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(scan.up, UP_AXES[up], atol=1e-12)
    np.testing.assert_allclose(scan.left, np.cross(scan.up, scan.front), atol=1e-12)
    assert abs(scan.front @ scan.up) < 1e-12
    np.testing.assert_array_equal(scan.to_scan, scan_transform(cfg))

    stature = float(v[:, 1].max())
    truth = {"units": "m", "frame": {"up": [0, 1, 0], "front": [0, 0, 1], "left": [1, 0, 0]},
             "stature": stature,
             "joints": {"head_top": [0.0, stature, 0.0], "sole": [0.0, 0.0, 0.0]},
             "landmarks": {"calvaria": {"position": [0.0, stature, 0.0], "class": "I"}}}
    out = scan.transform_truth(truth)
    assert out["units"] == "mm"
    assert out["stature"] == pytest.approx(1000.0 * stature)
    span = np.subtract(out["joints"]["head_top"], out["joints"]["sole"])
    np.testing.assert_allclose(span, out["stature"] * np.asarray(UP_AXES[up]), atol=1e-9)
    np.testing.assert_allclose(out["frame"]["up"], scan.up, atol=1e-12)
    np.testing.assert_allclose(out["frame"]["front"], scan.front, atol=1e-12)
    np.testing.assert_allclose(out["frame"]["left"], scan.left, atol=1e-12)
    assert out["landmarks"]["calvaria"]["class"] == "I"
    # The scan's highest body point along up is the head top.
    h = scan.points[scan.labels == LABEL_BODY] @ scan.up
    top = np.asarray(out["joints"]["head_top"]) @ scan.up
    assert abs(h.max() - top) < 20.0  # mm


def test_units_scale_coordinates(body):
    v, t = body
    pts = {}
    for units in UNIT_SCALE:
        cfg = ScanConfig(seed=11, **FAST, units=units, up="z", yaw_deg=40.0)
        scan = simulate_scan(v, t, cfg)
        pts[units] = scan
    m, mm, cm = pts["m"], pts["mm"], pts["cm"]
    np.testing.assert_allclose(mm.points, 1000.0 * m.points, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(cm.points, 100.0 * m.points, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(mm.surface_distance, 1000.0 * m.surface_distance, atol=1e-9)
    assert np.ptp(mm.points @ mm.up) > 1000.0 * 1.5


def test_transform_truth_round_trips_and_copies_the_rest(body):
    v, t = body
    scan = simulate_scan(v, t, random_config(3, **FAST))
    truth = {"units": "m", "frame": {"up": [0, 1, 0], "front": [0, 0, 1], "left": [1, 0, 0]},
             "stature": 1.71, "source": "makehuman",
             "joints": {"pelvis": [0.01, 0.95, 0.02], "hip_left": [0.09, 0.9, 0.0]},
             "landmarks": {"crotch": [0.0, 0.78, 0.01],
                           "waist": {"position": [0.0, 1.05, 0.0], "class": "II"}},
             "measurements": {"waist_girth": 0.72}, "limb_angles_deg": {"knee_left": 178.0},
             "bones": {"neck01": {"head": [0.0, 1.45, 0.0], "tail": [0.0, 1.5, 0.0]}}}
    truth["landmarks"]["toe_tip_left"] = None
    out = scan.transform_truth(truth)
    assert out["limb_angles_deg"] == {"knee_left": 178.0}
    assert out["landmarks"]["toe_tip_left"] is None
    np.testing.assert_allclose(out["bones"]["neck01"]["tail"], scan.transform_points([0, 1.5, 0]))
    s = scan.scale
    assert out["measurements"]["waist_girth"] == pytest.approx(0.72 * s)
    assert out["source"] == "makehuman"
    np.testing.assert_allclose(out["joints"]["pelvis"],
                               scan.transform_points([0.01, 0.95, 0.02]))
    back = scan.inverse_transform_truth(out)
    assert back["units"] == "m" and back["stature"] == pytest.approx(1.71)
    np.testing.assert_allclose(back["joints"]["hip_left"], truth["joints"]["hip_left"], atol=1e-9)
    np.testing.assert_allclose(back["landmarks"]["waist"]["position"], [0.0, 1.05, 0.0],
                               atol=1e-9)
    np.testing.assert_allclose(back["frame"]["left"], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(back["bones"]["neck01"]["head"], [0.0, 1.45, 0.0], atol=1e-9)
    # A body.json-style bone list is copied.
    pairs = scan.transform_truth({"bones": [["pelvis", "hip_left"]]})["bones"]
    assert pairs == [["pelvis", "hip_left"]]
    # The input is untouched.
    assert truth["joints"]["pelvis"] == [0.01, 0.95, 0.02]
    # A truth given in cm is converted on the way.
    cm = dict(truth, units="cm", stature=171.0, joints={"pelvis": [1.0, 95.0, 2.0]})
    out_cm = scan.transform_truth(cm)
    np.testing.assert_allclose(out_cm["joints"]["pelvis"], out["joints"]["pelvis"], atol=1e-9)
    assert out_cm["stature"] == pytest.approx(out["stature"])


def test_transform_truth_rejects_foreign_frames_and_units(body):
    v, t = body
    scan = simulate_scan(v, t, ScanConfig(**FAST))
    with pytest.raises(ValueError, match="frame"):
        scan.transform_truth({"frame": {"up": [0, 0, 1]}})
    with pytest.raises(ValueError, match="units"):
        scan.transform_truth({"units": "inch"})


# ----------------------------------------------------------------------------
# random configurations

def test_random_config_is_deterministic_and_varied():
    cfgs = [random_config(i) for i in range(40)]
    assert random_config(5) == cfgs[5]
    assert {c.up for c in cfgs} == set(UP_AXES)
    assert {c.units for c in cfgs} == set(UNIT_SCALE)
    assert any(c.missing_sensors for c in cfgs) and any(not c.missing_sensors for c in cfgs)
    assert len({c.yaw_deg for c in cfgs}) == 40
    assert all(4 <= c.n_columns <= 8 and 1.2 <= c.distance <= 1.6 for c in cfgs)
    assert random_config(1, resolution=(32, 48)).resolution == (32, 48)


def test_random_configs_simulate(body):
    v, t = body
    for seed in range(3):
        cfg = random_config(seed, resolution=(40, 60))
        scan = simulate_scan(v, t, cfg)
        assert len(scan.points) > 1000
        back = scan.inverse_transform_points(scan.points[scan.labels == LABEL_BODY])
        assert back[:, 1].max() == pytest.approx(v[:, 1].max(), abs=0.03)


# ----------------------------------------------------------------------------
# output

def test_write_scan_keeps_double_precision(tmp_path, body):
    v, t = body
    cfg = ScanConfig(seed=0, **FAST, units="mm", up="z", translation=(123456.789, -98765.4, 5e4),
                     with_normals=True)
    scan = simulate_scan(v, t, cfg)
    files = write_scan(tmp_path / "scan.ply", scan)
    assert [f.name for f in files] == ["scan.ply", "scan.labels.npz"]
    pc = o3d.t.io.read_point_cloud(str(files[0]))
    assert pc.point.positions.dtype == o3d.core.float64
    assert np.array_equal(pc.point.positions.numpy(), scan.points)
    assert pc.point.normals.numpy().shape == scan.points.shape
    side = read_scan_sidecar(files[0])
    assert np.array_equal(side["labels"], scan.labels)
    assert side["units"] == "mm" and side["up_axis"] == "z"
    assert side["config"] == cfg
    np.testing.assert_array_equal(side["to_scan"], scan.to_scan)


def _load_cli():
    from tools import simulate_scan

    return simulate_scan


def test_cli_writes_scan_sidecar_and_truth(tmp_path, capsys):
    import json

    v, t = _primitive_body()
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(t))
    assert o3d.io.write_triangle_mesh(str(tmp_path / "b.ply"), mesh)
    truth = {"units": "m", "stature": 1.7, "joints": {"neck": [0.0, 1.45, 0.0]}}
    (tmp_path / "b.truth.json").write_text(json.dumps(truth))
    cli = _load_cli()
    rc = cli.main([str(tmp_path / "b.ply"), str(tmp_path / "out" / "s.ply"), "--units", "mm",
                   "--up=-x", "--yaw", "15", "--resolution", "48x64", "--missing", "0,3",
                   "--translation", "10", "20", "30", "--seed", "5"])
    assert rc == 0
    side = read_scan_sidecar(tmp_path / "out" / "s.ply")
    cfg = side["config"]
    assert (cfg.units, cfg.up, cfg.yaw_deg, cfg.missing_sensors) == ("mm", "-x", 15.0, (0, 3))
    out = json.loads((tmp_path / "out" / "s.truth.json").read_text())
    assert out["units"] == "mm" and out["stature"] == pytest.approx(1700.0)
    np.testing.assert_allclose(out["joints"]["neck"],
                               _apply_h(side["to_scan"], [0.0, 1.45, 0.0]), atol=1e-9)
    assert "points" in capsys.readouterr().out
    assert cli.main([str(tmp_path / "missing.ply"), str(tmp_path / "x.ply")]) == 2
    assert "no such file" in capsys.readouterr().err


def _apply_h(m, p):
    return np.asarray(m)[:3, :3] @ np.asarray(p, dtype=float) + np.asarray(m)[:3, 3]


# ----------------------------------------------------------------------------
# errors

@pytest.mark.parametrize("bad", [
    dict(units="inch"), dict(up="w"), dict(translation=(1.0, 2.0)), dict(n_columns=0),
    dict(heights=()), dict(pitch_deg=(0.0, 1.0)), dict(distance=0.0), dict(resolution=(1, 5)),
    dict(fov_deg=180.0), dict(noise_a=-1.0), dict(flying_prob=1.5), dict(flying_jump=0.0),
    dict(outlier_fraction=1.0), dict(max_range=0.0), dict(floor_size=0.0),
    dict(missing_sensors=(99,)), dict(max_incidence_deg=95.0), dict(noise_incidence=-1.0),
    dict(registration_error=-0.1),
])
def test_bad_config_raises_naming_the_field(body, bad):
    v, t = body
    name = next(iter(bad))
    key = {"floor_size": "floor_size", "heights": "heights"}.get(name, name)
    with pytest.raises(ValueError, match=key):
        dataclasses.replace(ScanConfig(**FAST), **bad)


def test_config_normalises_sequences():
    cfg = ScanConfig(heights=[0.5, 1], resolution=[32, 48], missing_sensors=[1],
                     translation=[1, 2, 3], pitch_deg=[0, -5])
    assert cfg.heights == (0.5, 1.0) and cfg.resolution == (32, 48)
    assert cfg.missing_sensors == (1,) and cfg.translation == (1.0, 2.0, 3.0)
    assert cfg.pitch_deg == (0.0, -5.0)
    hash(cfg)


def test_bad_mesh_raises():
    with pytest.raises(ValueError, match="vertices"):
        simulate_scan(np.zeros((4, 2)), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="triangles"):
        simulate_scan(np.zeros((4, 3)), np.array([[0, 1, 7]]))
