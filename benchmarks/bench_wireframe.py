#!/usr/bin/env python
"""Speed of the wire frame and sweep stages on one bundled body.

    python benchmarks/bench_wireframe.py [--body m_avg] [-r 32] [-n 7]

Runs the pipeline once on the body (a MakeHuman mesh, about 27k triangles
for m_avg), then reports best of N (and the median), in ms:

- ``build_wireframe`` at density ``resolution / 16``;
- ``build_sweep`` with its layout already cached;
- in fresh processes (best of N): ``sweep_layout(resolution, density)`` and
  the cap relaxation's ``relax_operators``, the body-independent parts the
  first ``build_sweep`` of every ``o3dbody run`` pays for (both lru_cached).

Timings on a shared machine are noisy: use best-of-N, N >= 5.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

_FRESH = """
import time, scipy.sparse, open3d
from o3dbody.sweep.build import relax_operators
from o3dbody.sweep import sweep_layout
t = time.perf_counter(); sweep_layout({res}, {dens}); t1 = time.perf_counter()
relax_operators({res}, {dens}); t2 = time.perf_counter()
print(t1 - t, t2 - t1)
"""


def _stats(ts) -> str:
    return f"best {1e3 * min(ts):6.1f}  median {1e3 * float(np.median(ts)):6.1f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="m_avg", help="bundled body name")
    ap.add_argument("-r", "--resolution", type=int, default=32)
    ap.add_argument("-n", "--repeat", type=int, default=7)
    a = ap.parse_args(argv)

    import o3dbody
    from tools.makehuman import load_body
    from o3dbody.sweep import build_sweep
    from o3dbody.wireframe import build_wireframe, default_density

    V, T, _ = load_body(a.body)
    r = o3dbody.process((V, T))
    dens = default_density(a.resolution)
    spacing = float(r.clean.link) * float(r.frame.scale)

    def wire():
        return build_wireframe(r.points, r.normals, r.landmarks, r.parts, r.joints, spacing, density=dens)

    wf = wire()
    build_sweep(wf, a.resolution)                    # layout and operators cached
    tw, ts = [], []
    for _ in range(a.repeat):
        t = time.perf_counter()
        wf = wire()
        t1 = time.perf_counter()
        build_sweep(wf, a.resolution)
        tw.append(t1 - t)
        ts.append(time.perf_counter() - t1)
    tl, to = [], []
    for _ in range(a.repeat):
        out = subprocess.run([sys.executable, "-c", _FRESH.format(res=a.resolution, dens=dens)],
                             capture_output=True, text=True, check=True).stdout.split()
        tl.append(float(out[0]))
        to.append(float(out[1]))
    print(f"{a.body}, resolution {a.resolution}, density {dens:g}, {len(wf.sections)} sections "
          f"(ms, best of {a.repeat})")
    print(f"  build_wireframe           {_stats(tw)}")
    print(f"  build_sweep (cached)      {_stats(ts)}")
    print(f"  sweep_layout (fresh)      {_stats(tl)}")
    print(f"  relax_operators (fresh)   {_stats(to)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
