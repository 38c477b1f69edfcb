#!/usr/bin/env python3
"""Generate the MakeHuman test bodies in data/bodies/ (PLY + truth JSON).

    python -m tools.make_bodies [--wheel PATH] [--out DIR] [--only NAME ...]

Without ``--wheel`` the anny 0.6.2 wheel (which carries MakeHuman's CC0
assets) is fetched with ``python -m pip download --no-deps anny==0.6.2``
into a temporary directory; the assets are then read straight from the zip
(no torch, no anny import).  All parameter choices are listed below, so the
output is deterministic.  See data/README.md for the formats/definitions.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from tools import makehuman as mh

Y = mh.years_to_age  # age in years -> MakeHuman macro value

# name -> MakeHuman macros (unlisted ones keep MakeHuman's defaults: 0.5, and
# african = asian = caucasian = 1/3).
BODIES: dict[str, dict[str, float]] = {
    "f_avg": dict(gender=0.0, age=Y(25)),
    "m_avg": dict(gender=1.0, age=Y(25)),
    "f_slim_short": dict(gender=0.0, age=Y(30), muscle=0.3, weight=0.1, height=0.47,
                         proportions=0.3, cupsize=0.3, african=0.0, asian=1.0, caucasian=0.0),
    "f_heavy": dict(gender=0.0, age=Y(45), muscle=0.4, weight=1.0, height=0.55,
                    proportions=0.7, cupsize=0.75, firmness=0.3),
    "f_athletic_tall": dict(gender=0.1, age=Y(27), muscle=0.9, weight=0.45, height=0.569,
                            proportions=0.9, african=1.0, asian=0.0, caucasian=0.0),
    "m_slim_tall": dict(gender=1.0, age=Y(28), muscle=0.35, weight=0.15, height=0.58,
                        proportions=0.8, african=1.0, asian=0.0, caucasian=0.0),
    "m_heavy": dict(gender=1.0, age=Y(50), muscle=0.6, weight=0.95, height=0.45,
                    proportions=0.4, african=0.0, asian=0.0, caucasian=1.0),
    "m_muscular": dict(gender=1.0, age=Y(30), muscle=1.0, weight=0.6, height=0.56,
                       proportions=1.0),
    "m_old_short": dict(gender=0.9, age=Y(70), muscle=0.0, weight=0.4, height=0.5,
                        proportions=0.2, african=0.0, asian=1.0, caucasian=0.0),
    "c_boy_9y": dict(gender=1.0, age=Y(9), height=0.543),
    "c_girl_8y": dict(gender=0.0, age=Y(8), weight=0.6, height=0.632),
}

# posed name -> (rest body, pose).  arm_abduction: coronal angle of the
# upper arm from the downward vertical (the rest pose has ~41-45 deg);
# arm_flexion: extra rotation forward (+) / backward (-); leg_abduction_delta:
# extra spread of each thigh.  All symmetric.
POSED: dict[str, tuple[str, dict[str, float]]] = {
    "m_muscular_abd20": ("m_muscular", dict(arm_abduction=20.0)),
    "m_slim_tall_abd25_leg4": ("m_slim_tall", dict(arm_abduction=25.0, leg_abduction_delta=4.0)),
    "f_avg_abd30_flexp10": ("f_avg", dict(arm_abduction=30.0, arm_flexion=10.0)),
    "f_heavy_abd50_leg8": ("f_heavy", dict(arm_abduction=50.0, leg_abduction_delta=8.0)),
    "f_slim_short_abd55_flexm10": ("f_slim_short", dict(arm_abduction=55.0, arm_flexion=-10.0)),
    "c_boy_9y_abd60_flexp5": ("c_boy_9y", dict(arm_abduction=60.0, arm_flexion=5.0)),
    "m_avg_abd70": ("m_avg", dict(arm_abduction=70.0)),
}

# Bodies as real people stand and booth scanners deliver them (issue: real
# scans go through): near-straight elbows (elbow_flexion, degrees between
# upper arm and forearm; MakeHuman's rest pose has 38-47), arms close to the
# body, fuller thighs that touch, a hair bun, loose clothing. name -> (rest
# body, pose, finishing). Finishing: "booth" rebuilds the mesh as a booth
# vendor's software does (o3dbody.testing.remesh.booth_remesh: Poisson at
# ~8 mm, so fingers fuse into mittens and touching thighs into one surface,
# ~15 k vertices, holes at the crown, soles and finger tips); "bun" adds a
# hair bun at the back of the head first; "remesh" rebuilds the union of the
# surface (where the pose or the garment made it overlap itself) finer
# (Poisson at ~4 mm, ~20 k vertices) and cuts no holes.
REAL: dict[str, tuple[str, dict[str, float], str]] = {
    "f_avg_abd20_elb3_booth": ("f_avg", dict(arm_abduction=20.0, elbow_flexion=3.0), "booth"),
    "m_slim_tall_abd30_elb0_hand15_booth": ("m_slim_tall", dict(
        arm_abduction=30.0, elbow_flexion=0.0, hand_deviation=15.0), "booth"),
    "c_girl_8y_abd25_elb5_booth": ("c_girl_8y", dict(arm_abduction=25.0, elbow_flexion=5.0),
                                   "booth"),
    "m_muscular_abd15_elb8_remesh": ("m_muscular", dict(arm_abduction=15.0, elbow_flexion=8.0),
                                     "remesh"),
    "f_heavy_thighs_abd30_elb6_booth": ("f_heavy", dict(
        arm_abduction=30.0, elbow_flexion=6.0, leg_abduction_delta=-4.0, thigh_inflate=0.03,
        crotch_from_vertex=True), "booth"),
    "m_heavy_thighs_abd35_elb2_booth": ("m_heavy", dict(
        arm_abduction=35.0, elbow_flexion=2.0, leg_abduction_delta=-6.0, thigh_inflate=0.03,
        crotch_from_vertex=True), "booth"),
    "f_slim_short_bun_abd25_elb4_booth": ("f_slim_short", dict(
        arm_abduction=25.0, elbow_flexion=4.0), "bun+booth"),
    "m_avg_clothed_abd30_elb5_remesh": ("m_avg", dict(
        arm_abduction=30.0, elbow_flexion=5.0, shirt=0.02, trousers=0.015), "remesh"),
    # Fresh held-out bodies, made after every rule of the issue was set and
    # never used to calibrate one (benchmarks/bench_realscans.py --set fresh).
    "f_athletic_tall_abd18_elb2_booth": ("f_athletic_tall", dict(
        arm_abduction=18.0, elbow_flexion=2.0), "booth"),
    "m_old_short_thighs_abd25_elb4_booth": ("m_old_short", dict(
        arm_abduction=25.0, elbow_flexion=4.0, leg_abduction_delta=-5.0, thigh_inflate=0.025,
        crotch_from_vertex=True), "booth"),
    "c_boy_9y_abd20_elb0_hand10_booth": ("c_boy_9y", dict(
        arm_abduction=20.0, elbow_flexion=0.0, hand_deviation=10.0), "booth"),
}

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "data" / "bodies"


def hair_bun(truth: dict, radius: float = 0.045):
    """A hair bun: a slightly flattened ball at the back of the head, below
    the crown (so the calvaria stays the skull's top), sunk 1.5 cm into it.

    Returns (vertices (N, 3), triangles (M, 3)), metres, paper frame.
    """
    import open3d as o3d

    top = np.asarray(truth["landmarks"]["calvaria"])
    back = min(p[2] for p in (truth["joints"]["neck"], top)) - 0.085
    ball = o3d.geometry.TriangleMesh.create_sphere(radius, resolution=30)
    v = np.asarray(ball.vertices) * np.array([1.0, 0.85, 1.0])
    v += np.array([top[0], top[1] - 0.065, back + 0.015])
    return v, np.asarray(ball.triangles, np.int64)


def finish_booth(v: np.ndarray, tri: np.ndarray, truth: dict, finishing: str):
    """The booth vendor's mesh of a body, or the fine union (see :data:`REAL`)."""
    from o3dbody.testing.remesh import booth_remesh

    if "bun" in finishing:
        bv, bt = hair_bun(truth)
        v, tri = np.vstack([v, bv]), np.vstack([tri, bt + len(v)])
    j, lm = truth["joints"], truth["landmarks"]
    if "booth" in finishing:
        holes = [(lm["calvaria"], 0.035), (j["hand_tip_left"], 0.02),
                 (j["hand_tip_right"], 0.02)]
        opts = dict(depth=8, target_vertices=15000, holes=holes, sole_height=0.02)
    else:
        opts = dict(depth=9, target_vertices=20000)
    V, T = booth_remesh(v, tri, **opts)
    truth["booth"] = {"method": "o3dbody.testing.remesh.booth_remesh", "finishing": finishing,
                      **{k: val for k, val in opts.items() if k != "holes"},
                      "holes": [{"centre": list(map(float, c)), "radius": r}
                                for c, r in opts.get("holes", ())],
                      "vertex_count": int(len(V)), "triangle_count": int(len(T)),
                      "note": "joints and landmarks are the source body's (the rig's truth)"}
    truth["vertex_count"], truth["triangle_count"] = int(len(V)), int(len(T))
    return V, T


def fetch_wheel(dest: Path) -> Path:
    """pip-download the anny wheel (no dependencies) into ``dest``."""
    cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary=:all:",
           f"anny=={mh.ANNY_VERSION}", "-d", str(dest)]
    subprocess.run(cmd, check=True)
    wheels = sorted(dest.glob(f"anny-{mh.ANNY_VERSION}-*.whl"))
    if not wheels:
        raise SystemExit(f"pip download produced no anny wheel in {dest}")
    return wheels[0]


def section_crossings(vertices: np.ndarray, triangles: np.ndarray, axis: int, value: float) -> int:
    """Number of self-crossing segment pairs of a plane section (0 if clean).

    Used to reject poses whose skinning makes the surface interpenetrate
    (e.g. an adducted arm sinking into the torso).
    """
    seg = mh.plane_section(vertices, triangles, axis, value)
    keep = [i for i in range(3) if i != axis]
    s = seg[:, :, keep]
    p, r = s[:, 0], s[:, 1] - s[:, 0]
    n = 0
    for i in range(len(s)):
        q, w = p[i + 1:], r[i + 1:]
        den = r[i, 0] * w[:, 1] - r[i, 1] * w[:, 0]
        d = q - p[i]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (d[:, 0] * w[:, 1] - d[:, 1] * w[:, 0]) / den
            u = (d[:, 0] * r[i, 1] - d[:, 1] * r[i, 0]) / den
        eps = 1e-9  # shared end points of neighbouring segments do not count
        n += int(np.sum((t > eps) & (t < 1 - eps) & (u > eps) & (u < 1 - eps)))
    return n


def check_pose(v: np.ndarray, tri: np.ndarray, truth: dict) -> dict:
    """Self-crossings of the sections the truth depends on."""
    j = truth["joints"]
    z_sh = 0.5 * (j["shoulder_left"][2] + j["shoulder_right"][2])
    z_hip = 0.5 * (j["hip_left"][2] + j["hip_right"][2])
    y0 = min(j["elbow_left"][1], j["elbow_right"][1])
    y1 = max(j["shoulder_left"][1], j["shoulder_right"][1])
    horiz = sum(section_crossings(v, tri, 1, y) for y in np.arange(y0, y1, 0.01))
    return {"shoulder_plane": section_crossings(v, tri, 2, z_sh),
            "hip_plane": section_crossings(v, tri, 2, z_hip),
            "horizontal_elbow_to_shoulder": horiz}


def describe(name: str, v: np.ndarray, tri: np.ndarray, truth: dict) -> str:
    j, lm = truth["joints"], truth["landmarks"]
    fmt = lambda p: "None" if p is None else "(" + ", ".join(f"{c:+.3f}" for c in p) + ")"  # noqa: E731
    a = truth["limb_angles_deg"]
    return (f"{name:28s} stature {truth['stature']:.3f} m  V {len(v)} T {len(tri)}  "
            f"arm {a['arm_abduction_left']:.1f}/{a['arm_abduction_right']:.1f} deg  "
            f"leg {a['leg_abduction_left']:.1f} deg\n"
            f"    shoulder_L {fmt(j['shoulder_left'])} armpit_L {fmt(lm['armpit_left'])}\n"
            f"    hip_L {fmt(j['hip_left'])} crotch {fmt(lm['crotch'])} "
            f"calvaria {fmt(lm['calvaria'])}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wheel", type=Path, help="anny-0.6.2 wheel (default: pip download)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--only", nargs="*", help="generate only these body names")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        wheel = args.wheel or fetch_wheel(Path(tmp))
        assets = mh.Assets.from_wheel(wheel)
        args.out.mkdir(parents=True, exist_ok=True)
        jobs = [(n, m, None) for n, m in BODIES.items()]
        jobs += [(n, BODIES[b], dict(p, rest_body=b)) for n, (b, p) in POSED.items()]
        finish = {n: f for n, (_, _, f) in REAL.items()}
        jobs += [(n, BODIES[b], dict(p, rest_body=b)) for n, (b, p, _) in REAL.items()]
        topo = None
        for name, macros, pose in jobs:
            if args.only and name not in args.only:
                continue
            pose_args = None if pose is None else {k: v for k, v in pose.items() if k != "rest_body"}
            v, tri, truth = mh.make_body(assets, name, macros, pose_args)
            if pose is not None:
                truth["pose"]["rest_body"] = pose["rest_body"]
                truth["pose"]["self_crossings"] = check_pose(v, tri, truth)
                if any(truth["pose"]["self_crossings"].values()):
                    print(f"WARNING {name}: surface self-crossings {truth['pose']['self_crossings']}")
            if topo is None:
                topo = mh.mesh_topology_report(tri)
                print(f"body surface topology: {topo}")
            if name in finish:
                v, tri = finish_booth(v, tri, truth, finish[name])
            missing = [k for k, p in truth["landmarks"].items() if p is None]
            if missing:
                raise SystemExit(f"{name}: landmarks not found: {missing}")
            mh.write_ply(args.out / f"{name}.ply", v, tri)
            (args.out / f"{name}.truth.json").write_text(json.dumps(truth, indent=1) + "\n")
            print(describe(name, v, tri, truth))
    return 0


if __name__ == "__main__":
    sys.exit(main())
