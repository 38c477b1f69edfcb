"""Rig, posing and export speed and sizes (issue 13 items 4-6).

    python -m benchmarks.bench_pose [--bodies f_avg m_avg ...] [--repeat 5]

Per body (after ``o3dbody run``, which is not timed): building the rig from
the output folder (reading excluded), posing (sections and LBS skinning),
the GLB and BVH in memory, the writers as ``o3dbody run`` calls them, the
whole ``o3dbody pose`` folder write, the files' sizes. Then the stack of the
bodies and its PCA. Medians of ``--repeat`` runs, seconds.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ANGLES = ["elbow_left=90", "knee_right=60", "shoulder_right=45"]


def _median(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main(argv=None) -> int:
    import o3dbody
    from o3dbody.io.bundle import WRITERS, load_exporters, read_bundle, write_bundle
    from o3dbody.rig import pose_rig, rig_from_bundle
    from o3dbody.rig.bvh import bvh_of_rig, bvh_text
    from o3dbody.rig.folder import pose_folder
    from o3dbody.rig.gltf import glb_bytes
    from o3dbody.rig.stack import pca, stack_folders

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bodies", nargs="*", default=["f_avg", "m_avg", "f_heavy", "m_slim_tall",
                                                     "c_boy_9y", "m_heavy_thighs_abd35_elb2_booth"])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    load_exporters()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folders = []
        for name in args.bodies:
            src = ROOT / "data" / "bodies" / f"{name}.ply"
            out = Path(tmp) / name
            result = o3dbody.process(src)
            write_bundle(result, out)
            folders.append(out)
            b = read_bundle(out)
            rig = rig_from_bundle(b)
            glb_bytes(rig)                                           # imports
            r = {"body": name}
            r["rig_s"] = _median(lambda: rig_from_bundle(b), args.repeat)
            r["pose_s"] = _median(lambda: pose_rig(rig, ANGLES), args.repeat)
            r["pose_lbs_s"] = _median(lambda: pose_rig(rig, ANGLES, method="lbs"), args.repeat)
            r["glb_s"] = _median(lambda: glb_bytes(rig), args.repeat)
            r["bvh_s"] = _median(lambda: bvh_text(bvh_of_rig(rig)), args.repeat)
            wr = Path(tmp) / "w"
            wr.mkdir(exist_ok=True)

            def writers():
                WRITERS["glb"].write(result, wr / "body.glb")
                WRITERS["bvh"].write(result, wr / "skeleton.bvh")
            r["run_writers_s"] = _median(writers, args.repeat)
            k = [0]

            def command():
                k[0] += 1
                pose_folder(out, Path(tmp) / f"{name}-posed-{k[0]}", ANGLES)
            r["pose_folder_s"] = _median(command, args.repeat)
            r["glb_MB"] = (out / "body.glb").stat().st_size / 1e6
            r["bvh_kB"] = (out / "skeleton.bvh").stat().st_size / 1e3
            rows.append(r)
            print(" ".join(f"{k_}={v:.4f}" if isinstance(v, float) else f"{k_}={v}"
                           for k_, v in r.items()), flush=True)
        t = time.perf_counter()
        st = stack_folders(folders)
        t_stack = time.perf_counter() - t
        t = time.perf_counter()
        mean, modes, sigma, scores = pca(st.vertices)
        t_pca = time.perf_counter() - t
        share = sigma ** 2 / (sigma ** 2).sum()
        print(f"stack of {len(folders)}: {t_stack:.3f} s, PCA {t_pca:.3f} s, variance share of "
              f"modes 1-3: {', '.join(f'{s:.3f}' for s in share[:3])}")
    keys = [k for k in rows[0] if k != "body"]
    print("median over bodies: " + " ".join(f"{k}={np.median([r[k] for r in rows]):.4f}"
                                            for k in keys))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
