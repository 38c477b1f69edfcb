#!/usr/bin/env python3
"""Choose the sweep surface's transition-strip triangulations once, on the
bundled bodies (the paper's edge exchange, done for the population).

The paper joins two loops of different vertex counts by matching their
vertices' polar angles and then exchanging edges for triangle quality. Done
per body that would give each body its own triangle list, so o3dbody does it
once: for each transition strip (crotch, shoulders, ankles) this script
finds, by dynamic programming over all closed strip triangulations between
the two loops, the one with the fewest triangles under 20 degrees summed
over the bundled bodies (ties: the larger smallest angles), and turns it
into a monotone map from the first loop's nominal angles to positions among
the second loop's (``o3dbody.sweep.tables.STRIP_MAP``). ``sweep_layout``
merges by those mapped angles at every resolution; at the resolution and
density calibrated here it reproduces the optimal triangulation exactly.

    .venv/bin/python -m tools.calibrate_sweep [--resolution 32] [--write] [NAME ...]

Prints the per-strip counts (current layout, calibrated); ``--write`` stores
the new maps in ``o3dbody/sweep/tables.json`` (the diagonal flips are kept).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import o3dbody
from o3dbody.sweep import merge_loops, min_angles, sweep_layout
from o3dbody.sweep.tables import DIAG_FLIP, map_angles, strip_table, write_tables
from o3dbody.wireframe import default_density
from tools import makehuman as mh


def _cost(m):
    # one bad triangle outweighs any amount of angle below 30 degrees elsewhere
    return (m < 20).astype(float) * 1000.0 + np.maximum(0.0, 30.0 - m)


def best_strip(VA, VB):
    """Optimal closed strip between loops A (bodies, na, 3) and B (bodies, nb, 3).

    Triangles are (A i, A i+1, B j) ("A step") and (A i, B j+1, B j) ("B
    step"), as :func:`o3dbody.sweep.merge_loops` makes them. Returns the B index
    offset of A[0]'s partner and, for each A vertex i = 1..na (na = A[0]
    again), the B index j (0..nb, before the offset) when the strip stepped
    onto it.
    """
    na, nb = VA.shape[1], VB.shape[1]
    best = (np.inf, None, None)
    I, J = np.meshgrid(np.arange(na + 1), np.arange(nb + 1), indexing="ij")
    for off in range(nb):
        B = np.roll(VB, -off, axis=1)
        a0, a1 = VA[:, I % na], VA[:, (I + 1) % na]
        b0, b1 = B[:, J % nb], B[:, (J + 1) % nb]
        cA = _cost(min_angles(np.stack([a0, a1, b0], -2))).sum(0)
        cB = _cost(min_angles(np.stack([a0, b1, b0], -2))).sum(0)
        D = np.full((na + 1, nb + 1), np.inf)
        W = np.zeros((na + 1, nb + 1), np.int8)             # 1: came by an A step
        D[0, 0] = 0.0
        for i in range(na + 1):
            for j in range(nb + 1):
                if i == 0 and j == 0:
                    continue
                a = D[i - 1, j] + cA[i - 1, j] if i > 0 else np.inf
                b = D[i, j - 1] + cB[i, j - 1] if j > 0 else np.inf
                D[i, j], W[i, j] = (a, 1) if a <= b else (b, 0)
        if D[na, nb] < best[0]:
            steps = np.zeros(na + 1, np.int64)
            i, j = na, nb
            while i or j:
                if W[i, j]:
                    steps[i] = j
                    i -= 1
                else:
                    j -= 1
            best = (D[na, nb], off, steps[1:])
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help="bundled bodies (default all)")
    ap.add_argument("--resolution", type=int, default=32)
    ap.add_argument("--write", action="store_true",
                    help="store the maps in o3dbody/sweep/tables.json")
    a = ap.parse_args(argv)
    res = a.resolution
    lay = sweep_layout(res, default_density(res))
    names = a.names or mh.list_bodies()
    Vs = []
    for nm in names:
        v, t, _ = mh.load_body(nm)
        Vs.append(o3dbody.process((v, t), resolution=res).sweep.vertices)
        print(f"# {nm}", file=sys.stderr)
    Vs = np.stack(Vs)
    out = {}
    for name, st in lay.strips.items():
        A, aa, B, bb = st["A"], st["aa"], st["B"], st["bb"]
        t0, t1 = st["triangles"]
        T = lay.triangles[t0:t1]
        cur = (min_angles(Vs[:, T]) < 20).sum()
        # A in merge_loops' order: from its smallest angle, counter-clockwise
        ia = int(np.argmin(np.mod(aa, 2 * np.pi)))
        order = np.r_[np.arange(ia, len(A)), np.arange(ia)]
        cost, off, steps = best_strip(Vs[:, A[order]], Vs[:, B])
        # A vertex order[k] (k = 1..na; na is order[0]) lies in the gap after
        # B[(off + steps[k-1]) % nb]; spread the vertices sharing a gap evenly
        nb = len(B)
        bbu = np.mod(np.asarray(bb, float), 2 * np.pi)
        gap = off + steps
        eff = np.empty(len(A))
        for g in np.unique(gap):
            ks = np.flatnonzero(gap == g)
            lo = bbu[g % nb] + 2 * np.pi * (g // nb)
            hi = bbu[(g + 1) % nb] + 2 * np.pi * ((g + 1) // nb)
            if hi <= lo:
                hi += 2 * np.pi
            for r, k in enumerate(ks):
                eff[order[(k + 1) % len(A)]] = lo + (r + 1) / (len(ks) + 1) * (hi - lo)
        tab = strip_table(aa, eff)
        new = np.asarray(merge_loops(A, map_angles(aa, tab), B, bb))
        got = (min_angles(Vs[:, new]) < 20).sum()
        print(f"{name}: {cur / len(Vs):.1f} -> {got / len(Vs):.1f} triangles under 20 degrees "
              f"per body (optimum {int(cost // 1000) / len(Vs):.1f})", file=sys.stderr)
        out[name] = tab
    if a.write:
        write_tables(out, DIAG_FLIP)
        print("wrote o3dbody/sweep/tables.json", file=sys.stderr)
    else:
        for name, (x, y) in out.items():
            print(f"{name}: {np.round(x, 4).tolist()} -> {np.round(y, 4).tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
