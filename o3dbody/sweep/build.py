"""The sweep surface of one body: its vertices over the fixed layout
(:mod:`.layout`): section rings (:mod:`.sample`), the crotch point and seam,
the caps (rays from inside each cap to the body's surface, then a
tangential relaxation)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..errors import FeatureError
from ..geometry.vectors import unit_rows
from ..wireframe.model import PLAIN_AXES, WireFrame, WireSection, from_section_frame, \
    to_section_frame
from .layout import DEFAULT_RESOLUTION, SweepLayout, check_resolution, seam_count, sweep_layout
from .sample import sample_plain, sample_section

__all__ = ["SweepSurface", "SweepShapes", "build_sweep", "sweep_shapes", "to_section_frame",
           "from_section_frame", "relax_operators", "RELAX_ITERATIONS", "RELAX_STEP",
           "RELAX_REACH"]

@dataclass(frozen=True)
class SweepSurface:
    """The sweep surface of one body.

    Attributes
    ----------
    vertices : (V, 3) float64
        Internal frame, metres.
    triangles : (F, 3) int64
        Outward-facing (counter-clockwise seen from outside); the same for
        every body at this resolution and density.
    resolution : int
    n_sections : int
    vertex_section, vertex_column : (V,) int64
        Where each vertex comes from (see :class:`SweepLayout`).
    vertex_part : (V,) int8
        Part label of each vertex.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    resolution: int
    n_sections: int
    vertex_section: np.ndarray
    vertex_column: np.ndarray
    vertex_part: np.ndarray

    def to_json(self, file: str = "sweep.ply") -> dict:
        """The ``sweep`` entry of body.json."""
        return {"file": file, "resolution": int(self.resolution),
                "sections": int(self.n_sections), "vertices": int(len(self.vertices)),
                "triangles": int(len(self.triangles))}


@dataclass(frozen=True)
class SweepShapes:
    """The vertices of a sweep that lie off its sections (caps, crotch point
    and seam), in parameters of the sections they hang on: parametric caps.

    :func:`build_sweep` given these places those vertices from the (edited,
    morphed) wire frame instead of casting rays at body points, so a cap
    moves, turns and scales with its base section, the last section of its
    part.

    Attributes
    ----------
    resolution : int
    density : float
    caps : dict of str -> (M, 3) float64
        Per cap, its ring vertices then its pole (layout order) in its base
        section's frame (:func:`to_section_frame`).
    crotch : (3,) float64
        The crotch point in the torso's first section's frame.
    seam : (2, ks) float64
        The crotch seam's offsets from its chords (towards the surface),
        over the chord's length; back half first.
    reference : dict
        ``sections`` (index -> WireSection) and ``vertices`` (V, 3) the
        shapes were taken from: a base section that is still bit-identical
        keeps those vertices exactly. Empty for interpolated shapes.
    """

    resolution: int
    density: float
    caps: dict
    crotch: np.ndarray
    seam: np.ndarray
    reference: dict = field(default_factory=dict)


def _cap_ids(info: dict) -> np.ndarray:
    """A cap's ring vertex ids, then its pole."""
    return np.concatenate([np.arange(a, a + m) for a, m in info["rings"]] + [[info["pole"]]])


def _seam_chords(wf: WireFrame, lay: SweepLayout, V: np.ndarray):
    """The crotch seam's two chords: per half (back, front) the first seam
    vertex id, the chord, its points before the push-out (ks, 3) and the
    push-out direction (in the mid-sagittal plane)."""
    N = lay.resolution
    k4 = N // 4
    ks = seam_count(N)
    a = lay.ring_start[wf.parts["torso"][0]]
    C = V[lay.crotch]
    out = []
    for end, first in ((V[a + k4], lay.crotch + 1), (V[a + 3 * k4], lay.crotch + 1 + ks)):
        ch = end - C
        f = np.arange(1, ks + 1) / (ks + 1)
        P = C + f[:, None] * ch
        d = np.array([0.0, -ch[2], ch[1]])                  # perpendicular in the YZ plane
        d = d if d[1] < 0 else -d
        d = d / max(np.linalg.norm(d), 1e-12)
        out.append((first, ch, P, d))
    return out


def sweep_shapes(wf: WireFrame, sweep: "SweepSurface") -> SweepShapes:
    """The parametric caps and crotch of a sweep built on ``wf``.

    Parameters
    ----------
    wf : WireFrame
    sweep : SweepSurface
        Built on ``wf`` (same density; any resolution).

    Returns
    -------
    SweepShapes
    """
    lay = sweep_layout(sweep.resolution, float(wf.density))
    V = np.asarray(sweep.vertices, float)
    if len(V) != lay.n_vertices:
        raise ValueError(f"sweep has {len(V)} vertices, the layout expects {lay.n_vertices}")
    caps = {name: to_section_frame(wf.sections[info["base"]], V[_cap_ids(info)])
            for name, info in lay.caps.items()}
    t0 = wf.parts["torso"][0]
    seam = []
    for first, ch, P, d in _seam_chords(wf, lay, V):
        ks = len(P)
        seam.append(((V[first:first + ks] - P) @ d) / max(float(np.linalg.norm(ch)), 1e-12))
    ref = {"sections": {i: wf.sections[i] for i in
                        [info["base"] for info in lay.caps.values()] + [t0]},
           "vertices": V.copy()}
    return SweepShapes(resolution=lay.resolution, density=float(wf.density), caps=caps,
                       crotch=to_section_frame(wf.sections[t0], V[lay.crotch])[0],
                       seam=np.array(seam), reference=ref)


def _same_section(a: WireSection, b: WireSection | None) -> bool:
    return b is not None and all(np.array_equal(getattr(a, k), getattr(b, k))
                                 for k in ("centre", "u", "v", "normal", "radius", "axes"))


def _place_shapes(wf: WireFrame, lay: SweepLayout, V: np.ndarray, shapes: SweepShapes) -> None:
    """Crotch point, seam and caps from parametric shapes (in place); what
    hangs on a section that is bit-identical to the shapes' reference keeps
    its reference vertices exactly."""
    ref = shapes.reference.get("sections", {})
    RV = shapes.reference.get("vertices")
    N = lay.resolution
    t0 = wf.parts["torso"][0]
    legs = [lay.ring_start[wf.parts[f"leg_{s}"][0]] for s in ("left", "right")]
    a = lay.ring_start[t0]
    rings = np.concatenate([np.arange(b, b + N) for b in [a] + legs])
    if RV is not None and _same_section(wf.sections[t0], ref.get(t0)) \
            and np.array_equal(V[rings], RV[rings]):
        V[lay.crotch] = RV[lay.crotch]
    else:
        V[lay.crotch] = _crotch_point(wf, lay, V, from_section_frame(wf.sections[t0],
                                                                     shapes.crotch)[0])
    ks = seam_count(N)
    for (first, ch, P, d), off in zip(_seam_chords(wf, lay, V), shapes.seam):
        ids = np.arange(first, first + ks)
        if RV is not None and np.array_equal(V[lay.crotch], RV[lay.crotch]) and \
                np.array_equal(V[rings], RV[rings]):
            V[ids] = RV[ids]
        else:
            V[ids] = P + (off * float(np.linalg.norm(ch)))[:, None] * d
    for name, info in lay.caps.items():
        ids = _cap_ids(info)
        base = wf.sections[info["base"]]
        if RV is not None and _same_section(base, ref.get(info["base"])):
            V[ids] = RV[ids]
        else:
            V[ids] = from_section_frame(base, shapes.caps[name])


def _ray_band(dirs: np.ndarray, q: np.ndarray, rho_ref: np.ndarray, sp: float,
              min_deg: float, max_deg: float):
    """Cap rays: for each ray, the points in its cone and the outermost band.

    Parameters
    ----------
    dirs : (R, 3) unit ray directions from the cap centre
    q : (P, 3) points relative to the cap centre
    rho_ref : (R,) expected radius along each ray; the cone spans about
        1.6 spacings there, clipped to [min_deg, max_deg] degrees
    sp : float
        Point spacing.

    Returns
    -------
    inside : (R, P) bool, points within the ray's cone
    along : (R, P) float, their distance along the ray (-inf outside)
    band : (R, P) bool, the points within 2.5 spacings of the outermost one
    cnt : (R,) int, points in the band
    """
    dq = np.linalg.norm(q, axis=1)
    cosang = dirs @ (q / np.maximum(dq, 1e-12)[:, None]).T
    win = np.clip(1.6 * sp / np.maximum(rho_ref, 1e-3), np.radians(min_deg), np.radians(max_deg))
    inside = cosang >= np.cos(win)[:, None]
    along = np.where(inside, dq[None, :] * cosang, -np.inf)
    band = inside & (along > along.max(axis=1)[:, None] - 2.5 * sp)
    return inside, along, band, band.sum(axis=1)


def _cap_vertices(wf: WireFrame, name: str, lay: SweepLayout, V: np.ndarray) -> None:
    """Place one cap's ring and pole vertices in ``V`` (in place): the rays
    follow the base ring's directions, slerped towards the cap axis ring by
    ring."""
    info = lay.caps[name]
    cap = wf.caps[name]
    if cap["depth"] > 1.2 * cap["radius"] and cap.get("floor") is None:
        return _cap_vertices_long(wf, name, lay, V)
    c0, axis = np.asarray(cap["centre"]), np.asarray(cap["axis"])
    pts = np.asarray(cap["points"])
    base = V[np.asarray(info["base_ids"])]
    bang = np.asarray(info["base_angles"])
    o = np.argsort(bang)
    bang, base = bang[o], base[o]
    bb = np.r_[bang - 2 * np.pi, bang, bang + 2 * np.pi]
    bp = np.vstack([base, base, base])
    L = len(info["rings"]) + 1
    tip = np.asarray(cap["tip"])
    rt = float(np.linalg.norm(tip - c0))
    bd_all, s_all, where = [], [], []
    for li, (start, m) in enumerate(info["rings"]):
        phi = 2 * np.pi * np.arange(m) / m
        bd_all.append(np.stack([np.interp(phi, bb, bp[:, j]) for j in range(3)], 1) - c0)
        s_all.append(np.full(m, 1.0 - (li + 1) / L))
        where.append(np.arange(start, start + m))
    bd = np.vstack(bd_all)
    sv = np.concatenate(s_all)
    rb = np.linalg.norm(bd, axis=1)
    bu = bd / np.maximum(rb, 1e-12)[:, None]
    om = np.arccos(np.clip(bu @ axis, -1.0, 1.0))               # slerp(axis, bu, s)
    so = np.sin(om)
    safe = so > 1e-8
    wa = np.where(safe, np.sin((1 - sv) * om) / np.where(safe, so, 1), 1 - sv)
    wb = np.where(safe, np.sin(sv * om) / np.where(safe, so, 1), sv)
    dirs = wa[:, None] * axis + wb[:, None] * bu
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    dirs = np.vstack([dirs, axis])
    rho0 = np.concatenate([sv * rb + (1 - sv) * rt, [rt]])
    where = np.concatenate(where + [np.array([info["pole"]])])
    D = dirs
    rho = rho0.copy()
    sp = wf.spacing
    if len(pts):
        inside, along, band, cnt = _ray_band(D, pts - c0, rho0, sp, 2.5, 25.0)
        # a lone outermost point with others inside the cone: a stray, drop it
        lone = (cnt < 2) & (inside.sum(axis=1) > 3)
        if lone.any():
            al2 = np.where(band, -np.inf, along)
            top2 = al2.max(axis=1)
            band2 = inside & ~band & (al2 > top2[:, None] - 2.5 * sp)
            band = np.where(lone[:, None], band2, band)
            cnt = band.sum(axis=1)
        has = cnt > 0
        mean = np.where(band, along, 0.0).sum(axis=1) / np.maximum(cnt, 1)
        rho = np.where(has, mean, rho)
    fl = cap.get("floor")
    if fl is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            tf = np.where(D[:, 1] < -1e-6, (fl - c0[1]) / D[:, 1], np.inf)
        tf = np.where(tf > 0, tf, np.inf)
        rho = np.minimum(rho, tf)
    # keep the cap monotone enough: no vertex inside the rays' centre region
    rho = np.maximum(rho, 0.15 * rho0)
    V[np.asarray(where)] = c0 + D * rho[:, None]


def _cap_vertices_long(wf: WireFrame, name: str, lay: SweepLayout, V: np.ndarray) -> None:
    """An elongated cap (hands): ring l of L - 1 is the section at axial
    height ``depth * l / L`` beyond the base, sampled by rays in that plane
    from the axis (drifting towards the tip) in the base vertices'
    directions; the pole is the tip."""
    info = lay.caps[name]
    cap = wf.caps[name]
    sec = wf.sections[cap["base"]]
    cB = sec.centre
    axis = sec.normal
    tip = np.asarray(cap["tip"], float)
    depth = float((tip - cB) @ axis)
    pts = np.asarray(cap["points"])
    base = V[np.asarray(info["base_ids"])]
    bang = np.asarray(info["base_angles"])
    o = np.argsort(bang)
    bang, base = bang[o], base[o]
    bb = np.concatenate([bang - 2 * np.pi, bang, bang + 2 * np.pi])
    bp = np.vstack([base, base, base])
    L = len(info["rings"]) + 1
    tip_axis = cB + axis * depth
    tip_off = tip - tip_axis                                  # the tip's offset from the axis
    sp = wf.spacing
    q = pts - cB
    ax_h = q @ axis
    inpl = q - ax_h[:, None] * axis
    for li, (start, m) in enumerate(info["rings"]):
        sv = 1.0 - (li + 1) / L
        h = depth * (1.0 - sv)
        phi = 2 * np.pi * np.arange(m) / m
        bpt = np.stack([np.interp(phi, bb, bp[:, j]) for j in range(3)], 1) - cB
        bpt = bpt - (bpt @ axis)[:, None] * axis
        rb = np.linalg.norm(bpt, axis=1)
        d = bpt / np.maximum(rb, 1e-12)[:, None]
        oc = (1 - sv) * tip_off                                # drift of the axis to the tip
        guess = sv * rb
        rho = guess.copy()
        if len(pts):
            sl = np.abs(ax_h - h) < 1.5 * sp
            if sl.any():
                _, along, band, cnt = _ray_band(d, inpl[sl] - oc, guess, sp, 4.0, 30.0)
                mean = np.where(band, along, 0.0).sum(axis=1) / np.maximum(cnt, 1)
                rho = np.where(cnt > 0, mean, guess)
        # stay within the dome's reach of the guess (no spikes across gaps)
        rho = np.clip(rho, 0.3 * guess, 1.5 * guess + sp)
        V[start:start + m] = cB + axis * h + oc + d * rho[:, None]
    V[info["pole"]] = tip


def build_sweep(wf: WireFrame, resolution: int = DEFAULT_RESOLUTION,
                shapes: SweepShapes | None = None) -> SweepSurface:
    """The sweep surface over a wire frame.

    Parameters
    ----------
    wf : WireFrame
        From :func:`o3dbody.wireframe.build_wireframe` (or edited).
    resolution : int
        Vertices per section (multiple of 4, 8 ... 256).
    shapes : SweepShapes, optional
        Parametric caps and crotch (:func:`sweep_shapes` of a sweep at this
        resolution and density): the vertices off the sections follow their
        sections instead of being cast onto the wire frame's body points
        (edits, morphs).

    Returns
    -------
    SweepSurface
    """
    lay = sweep_layout(check_resolution(resolution), float(wf.density))
    if lay.n_sections != len(wf.sections):
        raise ValueError(f"wire frame has {len(wf.sections)} sections, the layout for density "
                         f"{wf.density} expects {lay.n_sections}")
    if shapes is not None and (shapes.resolution != lay.resolution
                               or float(shapes.density) != float(wf.density)):
        raise ValueError(f"shapes are for resolution {shapes.resolution}, density "
                         f"{shapes.density}; the sweep is {lay.resolution}, {wf.density}")
    N = lay.resolution
    V = np.zeros((lay.n_vertices, 3))
    plain = [i for i, s in enumerate(wf.sections) if not s.split
             and float(np.abs(s.axes - PLAIN_AXES).max()) <= 1e-12]
    if plain:
        rings = sample_plain([wf.sections[i] for i in plain], N)
        for i, ring in zip(plain, rings):
            a = lay.ring_start[i]
            V[a:a + N] = ring
    done = set(plain)
    for i, s in enumerate(wf.sections):
        if i in done:
            continue
        ring, ends = sample_section(s, N)
        a = lay.ring_start[i]
        V[a:a + N] = ring
        V[a + N:a + N + len(ends)] = ends
    if shapes is not None:
        _place_shapes(wf, lay, V, shapes)
    else:
        V[lay.crotch] = _crotch_point(wf, lay, V)
        _seam_points(wf, lay, V)
        for name in lay.caps:
            _cap_vertices(wf, name, lay, V)
        if np.isfinite(V).all():
            _relax_caps(wf, lay, V)
    if not np.isfinite(V).all():
        bad = sorted({wf.sections[i].part if i >= 0 else "a cap"
                      for i in lay.vertex_section[~np.isfinite(V).all(axis=1)]})
        raise FeatureError("cannot build the sweep surface: no contour for "
                           + ", ".join(bad) + " on this body")
    return SweepSurface(vertices=V, triangles=lay.triangles, resolution=N,
                        n_sections=lay.n_sections, vertex_section=lay.vertex_section,
                        vertex_column=lay.vertex_column, vertex_part=lay.vertex_part)


#: Tangential smoothing of the cap vertices: iterations, step, and how far
#: (in mean edge lengths) a vertex may move.
RELAX_ITERATIONS, RELAX_STEP, RELAX_REACH = 10, 0.5, 0.35


@lru_cache(maxsize=32)
def relax_operators(resolution: int, density: float):
    """Sparse operators of the cap relaxation (body independent).

    Returns
    -------
    free : (K,) int64, the cap ring vertices (not the base rings, not the poles)
    sub : (G, 3) int64, the triangles touching them
    mean : (K, V) sparse, the mean of each free vertex's neighbours
    inc : (K, G) sparse, free vertex x incident triangle (normal sums)
    cap_of : (K,) int64, index of each free vertex's cap in ``lay.caps`` order
    pos : (V,) int64, each vertex's index in ``free`` (-1 if not free)
    edges : (3G, 2) int64, the triangles' edges (vertex ids)
    tri_cap : (G,) int64, the cap of each triangle of ``sub``
    """
    from scipy.sparse import csr_matrix

    lay = sweep_layout(resolution, density)
    T = lay.triangles
    nv = lay.n_vertices
    cap_of = np.full(nv, -1)
    for ci, info in enumerate(lay.caps.values()):
        for start, m in info["rings"]:
            cap_of[start:start + m] = ci
    free = np.flatnonzero(cap_of >= 0)
    pos = np.full(nv, -1)
    pos[free] = np.arange(len(free))
    sub = T[(cap_of[T] >= 0).any(axis=1)]
    e = np.concatenate([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])
    e = e[pos[e[:, 0]] >= 0]
    key = np.unique(e[:, 0] * nv + e[:, 1])      # as np.unique(e, axis=0), without its slow row sort
    e = np.stack([key // nv, key % nv], 1)
    adj = csr_matrix((np.ones(len(e)), (pos[e[:, 0]], e[:, 1])), shape=(len(free), nv))
    deg = np.asarray(adj.sum(axis=1)).ravel()
    mean = csr_matrix(adj.multiply(1.0 / deg[:, None]))
    rows, cols = np.nonzero(pos[sub] >= 0)
    inc = csr_matrix((np.ones(len(rows)), (pos[sub[rows, cols]], rows)),
                     shape=(len(free), len(sub)))
    edges = np.concatenate([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]])
    return free, sub, mean, inc, cap_of[free], pos, edges, cap_of[sub].max(axis=1)


def _relax_caps(wf: WireFrame, lay: SweepLayout, V: np.ndarray) -> None:
    """Even out the cap triangles without changing the triangle list.

    The rays that place the cap vertices keep the base ring's directions,
    which on flat or bent caps (hands, toes, heels) crowd some vertices and
    stretch others. Each cap ring vertex moves ``RELAX_STEP`` of the way to
    its neighbours' mean, within its tangent plane, ``RELAX_ITERATIONS``
    times, never further than ``RELAX_REACH`` times its mean edge length
    from where it started; then back onto the cap as first sampled (the
    closest point of its first triangles) and above the floor under the
    feet. A move that turns a triangle by more than 30 degrees is undone;
    a cap whose relaxed triangles still cross each other keeps its first
    vertices. The base rings (sections) and the poles stay put.
    """
    free, sub, mean, inc, cap_of, pos, e, tcap = relax_operators(lay.resolution, lay.density)
    if not len(free):
        return
    n0 = unit_rows(np.cross(V[sub[:, 1]] - V[sub[:, 0]], V[sub[:, 2]] - V[sub[:, 0]]))
    moving = np.ones(len(free), bool)

    def guard(Xn, Xo):
        """Undo the moves that turn a triangle by more than 30 degrees (a
        fold in the making) and stop those vertices."""
        for _ in range(4):
            fn = unit_rows(np.cross(Xn[sub[:, 1]] - Xn[sub[:, 0]], Xn[sub[:, 2]] - Xn[sub[:, 0]]))
            bad = (fn * n0).sum(axis=1) < 0.85
            if not bad.any():
                break
            k = pos[sub[bad]].ravel()
            k = k[k >= 0]
            moving[k] = False
            Xn[free[k]] = Xo[free[k]]
        return Xn

    el = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)
    ends = pos[e]
    tot = np.bincount(ends[ends[:, 0] >= 0, 0], el[ends[:, 0] >= 0], len(free)) + \
        np.bincount(ends[ends[:, 1] >= 0, 1], el[ends[:, 1] >= 0], len(free))
    cnt = np.bincount(ends[ends[:, 0] >= 0, 0], minlength=len(free)) + \
        np.bincount(ends[ends[:, 1] >= 0, 1], minlength=len(free))
    reach = RELAX_REACH * tot / np.maximum(cnt, 1)
    X = V.copy()
    for _ in range(RELAX_ITERATIONS):
        n = unit_rows(inc @ np.cross(X[sub[:, 1]] - X[sub[:, 0]], X[sub[:, 2]] - X[sub[:, 0]]))
        d = mean @ X - X[free]
        d -= (d * n).sum(axis=1)[:, None] * n
        Xn = X.copy()
        Xn[free] += RELAX_STEP * d * moving[:, None]
        # no vertex wanders further than RELAX_REACH of its mean edge
        # (thin caps: a long slide could cross the other side)
        off = Xn[free] - V[free]
        ln = np.linalg.norm(off, axis=1)
        Xn[free] = V[free] + off * np.minimum(1.0, reach / np.maximum(ln, 1e-300))[:, None]
        X = guard(Xn, X)
    # back onto the caps as sampled: the closest points of their first
    # triangles (tangential smoothing alone would shrink convex caps)
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(V.astype(np.float32)),
                        o3d.core.Tensor(sub.astype(np.uint32)))
    P = scene.compute_closest_points(o3d.core.Tensor(X[free].astype(np.float32)))["points"]
    P = P.numpy().astype(np.float64)
    for ci, name in enumerate(lay.caps):
        fl = wf.caps[name].get("floor")
        if fl is not None:
            sel = cap_of == ci
            P[sel, 1] = np.maximum(P[sel, 1], float(fl))
    Xp = X.copy()
    Xp[free] = P
    X = guard(Xp, X)
    # last resort: a cap whose relaxed triangles cross each other (thin,
    # bent hands) keeps its vertices as first sampled
    for ci in range(len(lay.caps)):
        tri = sub[tcap == ci]
        ids, loc = np.unique(tri, return_inverse=True)
        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(X[ids]),
                                      o3d.utility.Vector3iVector(loc.reshape(-1, 3)))
        if len(tri) and m.is_self_intersecting():
            k = free[cap_of == ci]
            X[k] = V[k]
    V[free] = X[free]


def _seam_points(wf: WireFrame, lay: SweepLayout, V: np.ndarray) -> None:
    """The crotch seam: vertices between the crotch point and the crotch
    section's back and front turning points, on the chords, pushed out to
    the surface in the mid-sagittal plane (kept on the chord where the scan
    saw nothing)."""
    ks = seam_count(lay.resolution)
    band = np.asarray(wf.points.get("crotch_band", np.zeros((0, 3))))
    sp = wf.spacing
    for first, ch, P, d in _seam_chords(wf, lay, V):
        if len(band):
            for j in range(ks):
                q = band - P[j]
                t = q @ d
                rr = np.linalg.norm(q - t[:, None] * d, axis=1)
                sel = (rr < 1.5 * sp) & (t > -0.5 * np.linalg.norm(ch)) & (t < 0.05)
                if sel.sum() >= 2:
                    tt = np.sort(t[sel])[::-1]
                    P[j] = P[j] + d * float(np.mean(tt[:3]))
        V[first:first + ks] = P


def _crotch_point(wf: WireFrame, lay: SweepLayout, V: np.ndarray, point=None) -> np.ndarray:
    """The extra vertex of the crotch section: the crotch point (``point``,
    default the wire frame's), kept between the trunk's bottom ring and the
    thighs' top rings."""
    N = lay.resolution
    k4 = N // 4
    a = lay.ring_start[wf.parts["torso"][0]]
    back, front = V[a + k4], V[a + 3 * k4]
    if point is None:
        point = wf.points.get("crotch", 0.5 * (back + front))
    p = np.asarray(point, float).copy()
    ybot = min(back[1], front[1])
    legs = [lay.ring_start[wf.parts[f"leg_{s}"][0]] for s in ("left", "right")]
    ytop = max(V[b:b + N, 1].max() for b in legs)
    lo, hi = ytop + 0.15 * (ybot - ytop), ybot - 0.15 * (ybot - ytop)
    p[1] = float(np.clip(p[1], min(lo, hi), max(lo, hi)))
    p[2] = float(np.clip(p[2], min(back[2], front[2]) + 0.2 * abs(front[2] - back[2]),
                         max(back[2], front[2]) - 0.2 * abs(front[2] - back[2])))
    p[0] = 0.5 * (back[0] + front[0])
    return p
