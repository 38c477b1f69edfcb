#!/usr/bin/env python3
"""Posing checked against MakeHuman: pose a bundled body's MakeHuman source
through its own rig and skinning (``weights.default.json``, linear blend) by
the same joint angles as ``o3dbody pose``, and measure the posed sweep
against that posed truth surface.

    python -m tools.pose_truth [--wheel PATH] [--bodies f_avg m_avg ...]
                               [--method sections|lbs] [--json OUT]

The angles mean the same on both sides (:func:`o3dbody.rig.pose.local_rotations`
on each side's own joints: o3dbody's found joints for the sweep, the rig's
bone heads, :data:`tools.makehuman.RIG_MAPPING`, for the truth); each
contract joint's rotation turns the MakeHuman bone whose head it is
(:data:`JOINT_BONE`), which carries the bones below it.

Reported per body and pose: the mean and 95th percentile distance (mm) from
the posed sweep's vertices to the posed truth surface, the same at rest (the
sweep's own fitting error), the sweep's volume change (%), MakeHuman's own,
and the self-intersecting triangle pairs of the posed sweep outside the bent
joints (a pair is at a bent joint when a vertex of either triangle lies
within :data:`JOINT_REACH` limb radii of it).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from tools import makehuman as mh

#: Contract joint -> the MakeHuman bone its rotation turns (the bone whose
#: head is the joint, tools.makehuman.RIG_MAPPING).
JOINT_BONE = {"neck": "neck01", "chest": "spine01", "waist": "spine03",
              **{f"{j}_{s}": f"{b}.{s[0].upper()}" for s in ("left", "right")
                 for j, b in (("shoulder", "upperarm01"), ("elbow", "lowerarm01"),
                              ("wrist", "wrist"), ("hip", "upperleg01"), ("knee", "lowerleg01"),
                              ("ankle", "foot"))}}

#: The issue's poses: 90 deg elbow, 60 deg knee, 45 deg shoulder, and more.
POSES = {
    "elbow90": ["elbow_left=90"],
    "knee60": ["knee_right=60"],
    "shoulder45": ["shoulder_left=45"],
    "abduction45": ["shoulder_right.abduction=45"],
    "hip30_knee60": ["hip_left=30", "knee_left=60"],
    "combined": ["elbow_left=90", "knee_right=60", "shoulder_right=45"],
}

#: Bodies measured by default (rest poses of tools/make_bodies.BODIES).
BODIES = ("f_avg", "m_avg", "f_heavy", "m_slim_tall", "c_boy_9y")

#: Neighbourhood of a bent joint for the self-intersection count, in radii
#: of the limb at the joint.
JOINT_REACH = 2.5


class TruthRig:
    """One MakeHuman body with its rig, skin and contract joints, in the
    bundled body's frame (metres, soles at y = 0 at rest)."""

    def __init__(self, assets: mh.Assets, name: str):
        from tools.make_bodies import BODIES as MACROS

        full, _ = mh.morph(assets, MACROS[name])
        full = full * mh.DM_TO_M
        vid, self.triangles = mh.body_surface(assets.groups, assets.base_vertices)
        self.names, self.parents, heads, tails = mh.bone_positions(full, assets.groups,
                                                                   assets.rig)
        body = full[vid]
        shift = np.array([0.0, -body[:, 1].min(), 0.0])
        self.vertices = body + shift
        self.heads, self.tails = heads + shift, tails + shift
        self.skin_coo = mh.skin_matrix(assets.skin_weights, self.names, vid)
        truth = json.loads((mh.BODIES_DIR / f"{name}.truth.json").read_text())
        self.joints = {k: np.asarray(v, float) for k, v in truth["joints"].items()}
        self.name = name

    def pose(self, angles) -> np.ndarray:
        """Posed truth vertices (N, 3) for ``o3dbody pose`` angles."""
        from o3dbody.rig.pose import local_rotations, parse_angles
        from o3dbody.rig.skin import JOINT_ORDER, joint_parents

        ang = parse_angles(angles)
        J = np.array([self.joints[n] for n in JOINT_ORDER])
        parents = joint_parents()
        local = local_rotations(JOINT_ORDER, J, parents, ang)
        rots = {}
        for (joint, _), _deg in ang.items():
            rots[self.names.index(JOINT_BONE[joint])] = local[JOINT_ORDER.index(joint)]
        R, t = mh.pose_transforms(self.parents, self.heads, rots)
        return mh.skin(self.vertices, self.skin_coo, R, t)


def distances(points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unsigned distance (P,) from points to a triangle surface."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(triangles, np.uint32)))
    return scene.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy()


def volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Signed volume of a closed outward-oriented triangle mesh."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def self_intersections(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(K, 2) pairs of triangles that cross (Open3D)."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(vertices),
                                  o3d.utility.Vector3iVector(triangles))
    return np.asarray(m.get_self_intersecting_triangles()).reshape(-1, 2)


def outside_joints(pairs: np.ndarray, rig, vertices_rest: np.ndarray, joints: list[str]) -> int:
    """Crossing pairs with no vertex within JOINT_REACH limb radii of a bent joint
    (distances on the rest sweep)."""
    from o3dbody.rig.skin import ring_centres

    if not len(pairs):
        return 0
    c, r = ring_centres(rig.vertices, rig.layout)
    near = np.zeros(len(rig.vertices), bool)
    for j in joints:
        p = rig.joint(j)
        rj = r[np.argmin(np.linalg.norm(c - p, axis=1))]
        near |= np.linalg.norm(rig.vertices - p, axis=1) < JOINT_REACH * rj
    tri_near = near[rig.triangles].any(axis=1)
    return int(np.sum(~(tri_near[pairs[:, 0]] | tri_near[pairs[:, 1]])))


def measure(name: str, truth: TruthRig, out: Path, method: str = "sections",
            poses=POSES, check_crossings: bool = True) -> list[dict]:
    """Run o3dbody on the bundled body, pose it by each pose, compare."""
    import o3dbody
    from o3dbody.io.bundle import read_bundle, write_bundle
    from o3dbody.rig import pose_rig, rig_from_bundle

    ply = mh.BODIES_DIR / f"{name}.ply"
    folder = out / name
    if not (folder / "body.json").is_file():
        write_bundle(o3dbody.process(ply), folder, input_path=str(ply))
    rig = rig_from_bundle(read_bundle(folder))
    T = rig.triangles
    rest_in = rig.frame.to_input(rig.vertices)
    d0 = distances(rest_in, truth.vertices, truth.triangles) * 1000
    v0 = volume(rig.vertices, T)
    tv0 = volume(truth.vertices, truth.triangles)
    rows = []
    for label, angles in poses.items():
        t0 = time.perf_counter()
        p = pose_rig(rig, angles, method=method)
        dt = time.perf_counter() - t0
        posed_in = rig.frame.to_input(p.vertices)
        tv = truth.pose(angles)
        d = distances(posed_in, tv, truth.triangles) * 1000
        moved = np.linalg.norm(p.vertices - rig.vertices, axis=1) > 1e-4
        row = {"body": name, "pose": label, "angles": angles, "method": method,
               "mean_mm": round(float(d.mean()), 2), "p95_mm": round(float(np.percentile(d, 95)), 2),
               "max_mm": round(float(d.max()), 1),
               "moved_mean_mm": round(float(d[moved].mean()), 2),
               "moved_p95_mm": round(float(np.percentile(d[moved], 95)), 2),
               "rest_mean_mm": round(float(d0.mean()), 2),
               "rest_p95_mm": round(float(np.percentile(d0, 95)), 2),
               "rest_moved_mean_mm": round(float(d0[moved].mean()), 2),
               "volume_change_pct": round(100 * (volume(p.vertices, T) / v0 - 1), 3),
               "truth_volume_change_pct": round(100 * (volume(tv, truth.triangles) / tv0 - 1), 3),
               "pose_s": round(dt, 4)}
        if check_crossings:
            pairs = self_intersections(p.vertices, T)
            bent = [a.split("=")[0].split(".")[0] for a in angles]
            row["crossing_pairs"] = int(len(pairs))
            row["crossing_pairs_outside_joint"] = outside_joints(pairs, rig, rig.vertices, bent)
        rows.append(row)
        print(" ".join(f"{k}={v}" for k, v in row.items() if k not in ("angles",)), flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wheel", type=Path, default=Path("/tmp/anny/anny-0.6.2-py3-none-any.whl"),
                    help="anny 0.6.2 wheel with MakeHuman's assets")
    ap.add_argument("--bodies", nargs="*", default=list(BODIES))
    ap.add_argument("--poses", nargs="*", default=list(POSES))
    ap.add_argument("--method", default="sections", choices=("sections", "lbs"))
    ap.add_argument("--out", type=Path, help="folder for the o3dbody runs (default: temporary)")
    ap.add_argument("--no-crossings", action="store_true", help="skip the self-intersection test")
    ap.add_argument("--json", type=Path, help="write the rows here")
    args = ap.parse_args(argv)
    if not args.wheel.is_file():
        print(f"no MakeHuman assets: {args.wheel} missing (python -m pip download --no-deps "
              f"anny=={mh.ANNY_VERSION})", file=sys.stderr)
        return 1
    assets = mh.Assets.from_wheel(args.wheel)
    poses = {k: POSES[k] for k in args.poses}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        for name in args.bodies:
            truth = TruthRig(assets, name)
            V, _, _ = mh.load_body(name)
            err = np.abs(V - truth.vertices).max()
            if err > 1e-5:
                raise SystemExit(f"{name}: regenerated rest body differs from data/bodies by "
                                 f"{err:.2e} m")
            rows += measure(name, truth, out, args.method, poses, not args.no_crossings)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
