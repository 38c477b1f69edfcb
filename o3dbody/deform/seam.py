"""The crotch seam re-spaced after an edit (issue 13, item 1).

The seam's vertices (between the crotch point and the trunk's bottom ring's
back and front turning points, :func:`o3dbody.sweep.build_sweep`) sit at
fixed fractions of their chords, whatever the thighs' top rings do. On the
touching-thigh bodies the last of them is a few millimetres from the
turning point, and the crotch-strip triangle between them and a thigh's
inner column is barely 10 degrees in the unedited sweep (m_heavy_thighs:
10.01 and 10.07): growing a thigh, or turning the other one a degree clear
of it, takes that column a few millimetres outwards and the triangle under
10 degrees. After an edit, a seam vertex of such a triangle slides along
its chord (keeping its offset from it) to where its triangles' smallest
angle is largest. The seam is no section: every section's vertices stay
as the edit left them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..sweep import min_angles, sweep_layout
from ..sweep.layout import seam_count
from ..wireframe import WireFrame

__all__ = ["ease_seam", "crotch_strip_triangles", "THIN_DEG", "STEPS", "PASSES"]

#: Triangles of at least this smallest angle (degrees) should keep it.
THIN_DEG = 10.0
#: Positions tried for a seam vertex between its two neighbours on the chord.
STEPS = 24
#: Sweeps over the seam vertices.
PASSES = 6


def crotch_strip_triangles(lay) -> np.ndarray:
    """Both crotch strips' triangles (they share the crotch point and seam)
    of a sweep layout, (F, 3) vertex ids."""
    return np.concatenate([np.asarray(lay.triangles[slice(*lay.strips[f"crotch_{s}"]["triangles"])])
                           for s in ("left", "right")])


def ease_seam(wf: WireFrame, sweep, base):
    """``sweep`` with its crotch seam re-spaced where the edit thinned a
    crotch-strip triangle.

    Parameters
    ----------
    wf : WireFrame
        The edited wire frame ``sweep`` was built on.
    sweep : SweepSurface
        The edited sweep.
    base : SweepSurface
        The unedited sweep (same layout): its strip triangles of
        :data:`THIN_DEG` or more are the ones that should stay so.

    Returns
    -------
    SweepSurface
        ``sweep`` itself when no crotch-strip triangle with a seam corner
        went under :data:`THIN_DEG`; else a copy whose seam vertices on the
        half-seams of such triangles moved along their chords, each to
        the position (of :data:`STEPS` between its neighbours) that keeps
        the smallest angle of its strip triangles largest, only where that
        improves on where it was (:data:`PASSES` sweeps).
    """
    lay = sweep_layout(sweep.resolution, float(wf.density))
    tri = crotch_strip_triangles(lay)
    V = np.asarray(sweep.vertices, float)
    keep = min_angles(np.asarray(base.vertices, float)[tri]) >= THIN_DEG
    a1 = min_angles(V[tri])
    ks = seam_count(lay.resolution)
    c = lay.crotch
    chains = [np.arange(c + 1, c + 1 + ks), np.arange(c + 1 + ks, c + 1 + 2 * ks)]
    seam = np.concatenate(chains)
    bad = keep & (a1 < THIN_DEG) & np.isin(tri, seam).any(axis=1)
    if not bad.any():
        return sweep
    V = V.copy()
    k4 = lay.resolution // 4
    a = lay.ring_start[wf.parts["torso"][0]]
    C = V[c]
    ends = (V[a + k4], V[a + 3 * k4])
    # the vertices to move: the half-seams (chords) with a corner of a
    # thinned triangle
    hit = set(int(v) for v in tri[bad].ravel())
    hot = {int(v) for ids in chains if hit & set(ids.tolist()) for v in ids}
    for _ in range(PASSES):
        moved = False
        for ids, end in zip(chains, ends):
            ch = end - C
            L2 = float(ch @ ch)
            if L2 <= 0:
                continue
            f = (V[ids] - C) @ ch / L2                                  # along the chord
            off = V[ids] - (C + f[:, None] * ch)                        # off it
            for j, v in enumerate(ids):
                if int(v) not in hot:
                    continue
                lo = f[j - 1] if j > 0 else 0.0
                hi = f[j + 1] if j + 1 < len(ids) else 1.0
                if not hi > lo:
                    continue
                inc = np.flatnonzero((tri == v).any(axis=1))
                inc = inc[keep[inc]]
                if not len(inc):
                    continue
                F = np.linspace(lo, hi, STEPS + 2)[1:-1]
                X = C + F[:, None] * ch + off[j]                          # (STEPS, 3)
                P = np.broadcast_to(V[tri[inc]], (len(F), len(inc), 3, 3)).copy()
                P[np.broadcast_to((tri[inc] == v)[None, :, :], P.shape[:3])] = \
                    np.repeat(X, len(inc), axis=0)
                score = min_angles(P.reshape(-1, 3, 3)).reshape(len(F), -1).min(axis=1)
                now = float(min_angles(V[tri[inc]]).min())
                k = int(np.argmax(score))
                if score[k] > now + 1e-6:
                    V[v] = X[k]
                    f[j] = F[k]
                    moved = True
        if not moved:
            break
    return replace(sweep, vertices=V)
