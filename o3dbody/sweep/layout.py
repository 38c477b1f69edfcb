"""Multi-resolution sweep surface (paper section 3.2): one closed triangle
mesh over the wire frame, whose vertex count and triangle list depend only
on the resolution and the section density, never on the body.

Contours
    Every section gets exactly ``resolution`` vertices (a multiple of 4):
    four quadrants around the section centre, bounded by the principal axis
    ``Dp = N x Az`` and the second in-plane axis, each split into
    ``resolution / 4`` equal arc lengths (fig. 8). Vertex ``q * N/4`` lies on
    an axis, so linking the ``Dp`` vertices (0 and N/2) of all sections
    draws the front-view silhouette (fig. 9). A split axis (the clipped
    rings at the openings) gets two vertices, the ends of its two arcs.

Surfaces
    Consecutive sections of a part are tiled regularly (quad strips; each
    quad's diagonal comes from a fixed map over the position along the tube
    and the column angle, :data:`o3dbody.sweep.tables.DIAG_FLIP`, chosen once
    on the bundled bodies).
    Parts are joined by transition strips between loops of different vertex
    counts, matched by polar angle (fig. 11c):

    * shoulder: the trunk's opening loop Ln (armpit, the front and back ends
      of the clipped rings, shoulder point) and the arm's armhole section;
    * crotch: the trunk's bottom section with one extra vertex, the crotch
      point, between its front and back turning points, which splits it into
      two loops (fig. 12); each is joined to its thigh's top section;
    * ankle: the leg's opening loop Lf (the clipped rings' ends across the
      instep) and the foot's first section.

    Caps (head top, hands, heels, toes) reduce the ring size towards a pole
    (N, then about N sin(psi) for polar angles psi = 90 ... 0 degrees in
    N/4 steps, multiples of 4) so no fan has thin apex angles; their
    vertices are where rays from inside the cap meet the body's surface.

Fixed combinatorics
    The paper matches vertices by their measured polar angles and improves
    the strip by edge exchange. Doing either per body would give each body
    its own triangle list and break the vertex correspondence between
    bodies, so both are done once, on the vertices' *nominal* polar angles
    (their parameter positions: ``2 pi i / N`` on a section, known fractions
    on the opening loops): :func:`sweep_topology` is a function of
    ``(resolution, density)`` only.

Everything is in the internal frame (metres); the caller maps the vertices
to the input's frame (``Frame.to_input``).

This module holds the layout (vertex numbering and triangles); the
vertices of one body: :mod:`o3dbody.sweep.build`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..wireframe.model import PART_LABEL, PART_NAMES
from ..wireframe.plan import section_plan
from .tables import STRIP_MAP, diag_flips, map_angles

__all__ = ["DEFAULT_RESOLUTION", "check_resolution", "SweepLayout", "sweep_layout",
           "sweep_topology", "merge_loops", "seam_count"]

#: Vertices per section by default.
DEFAULT_RESOLUTION = 32


def check_resolution(resolution) -> int:
    """Validate a resolution: a multiple of 4, at least 8 (at most 256)."""
    try:
        n = int(resolution)
    except (TypeError, ValueError):
        raise ValueError(f"resolution must be an integer multiple of 4, got {resolution!r}")
    if n != resolution or n < 8 or n % 4 or n > 256:
        raise ValueError(f"resolution must be a multiple of 4 between 8 and 256, got {resolution!r}")
    return n


@dataclass(frozen=True)
class SweepLayout:
    """Vertex numbering and triangles of the sweep surface (body independent).

    Attributes
    ----------
    resolution : int
    density : float
    n_sections : int
        Planar sections (rings) of the wire frame.
    ring_start : (S,) int64
        First vertex id of each section's ring; its columns ``0..N-1`` follow,
        then one extra vertex per split axis (the end of the arc before it).
    ring_split : tuple of tuple of int
        Split axes of each section.
    crotch : int
        Vertex id of the crotch point.
    caps : dict of str -> dict
        ``base`` (section), ``rings`` (list of (start id, count)), ``pole`` id.
    n_vertices : int
    triangles : (F, 3) int64
    vertex_section : (V,) int64
        Section of each vertex (-1 for cap vertices and the crotch point).
    vertex_column : (V,) int64
        Column on its section (split ends: the axis column; caps: ring index
        within the cap times 1000 + position).
    vertex_part : (V,) int8
        Part label (``o3dbody.landmarks.PARTS``) of each vertex.
    part_of_section : tuple of str
    strips : dict of str -> dict
        Per transition strip (``crotch_left``, ``shoulder_left``,
        ``ankle_left`` ...): its loops ``A``, ``B`` (vertex ids), their
        nominal angles ``aa``, ``bb`` and its ``triangles`` (first, end) range
        in :attr:`triangles` (``tools/calibrate_sweep.py`` re-triangulates
        them).
    """

    resolution: int
    density: float
    n_sections: int
    ring_start: np.ndarray
    ring_split: tuple
    crotch: int
    caps: dict
    n_vertices: int
    triangles: np.ndarray
    vertex_section: np.ndarray
    vertex_column: np.ndarray
    vertex_part: np.ndarray
    part_of_section: tuple
    strips: dict = field(default_factory=dict)


def _plan_sections(density: float):
    """Flattened plan: list of (part, label, kind) in wire-frame order."""
    out = []
    for part, secs in section_plan(density):
        for label, ri, kind in secs:
            if part == "head" and label == "neck":
                continue                                  # shared with the torso
            out.append((part, label, kind))
    return out


def _split_axes(part: str, kind: str) -> tuple:
    if kind != "clip":
        return ()
    return (0, 2) if part == "torso" else (3,)


def seam_count(n: int) -> int:
    """Vertices on each half of the crotch seam (between the crotch point and
    a turning point of the crotch section)."""
    return max(1, n // 8)


def _cap_rings(n: int) -> list[int]:
    L = max(2, int(round(n / 4)))
    out = []
    for l in range(1, L):
        psi = 0.5 * np.pi * (1 - l / L)
        out.append(max(4, 4 * int(round(n * np.sin(psi) / 4))))
    return out


def merge_loops(A, aa, B, bb) -> np.ndarray:
    """Closed triangle strip between loops A (before) and B (after) along a
    common direction, both counter-clockwise about it, matched by angle.

    Parameters
    ----------
    A, B : (na,), (nb,) int
        Vertex ids of the loops.
    aa, bb : (na,), (nb,) float
        Their nominal angles (radians).

    Returns
    -------
    (na + nb, 3) int64
        Walking both loops from their smallest angle, the next triangle
        advances along A (``A[i], A[i+1], B[j]``) when A's next angle is no
        larger than B's, else along B (``A[i], B[j+1], B[j]``).
    """
    A, B = np.asarray(A, np.int64), np.asarray(B, np.int64)
    aa = np.mod(np.asarray(aa, float), 2 * np.pi)
    bb = np.mod(np.asarray(bb, float), 2 * np.pi)
    ia, ib = int(np.argmin(aa)), int(np.argmin(bb))
    A, B = np.concatenate((A[ia:], A[:ia])), np.concatenate((B[ib:], B[:ib]))
    aa = np.unwrap(np.concatenate((aa[ia:], aa[:ia])))
    bb = np.unwrap(np.concatenate((bb[ib:], bb[:ib])))
    na, nb = len(A), len(B)
    nxt_a = np.append(aa[1:], aa[0] + 2 * np.pi)             # A's next angle at each step
    nxt_b = np.append(bb[1:], bb[0] + 2 * np.pi)
    if (np.diff(nxt_a) >= 0).all() and (np.diff(nxt_b) >= 0).all():
        # both sorted: the walk is a stable merge of the next angles, A first on ties
        alongA = np.argsort(np.r_[nxt_a, nxt_b], kind="stable") < na
    else:
        alongA = np.zeros(na + nb, bool)
        i = j = 0
        for s in range(na + nb):
            alongA[s] = j >= nb or (i < na and nxt_a[i] <= nxt_b[j])
            i, j = i + alongA[s], j + (not alongA[s])
    i = np.cumsum(alongA) - alongA                             # A, B steps before each one
    j = np.cumsum(~alongA) - ~alongA
    ai, bj = A[i % na], B[j % nb]
    return np.where(alongA[:, None],
                    np.stack([ai, A[(i + 1) % na], bj], 1),
                    np.stack([ai, B[(j + 1) % nb], bj], 1))


def _quad_strips(A_start, A_end, B_start, B_end, flip) -> np.ndarray:
    """Triangles of the quad strips between rings A[k] and B[k] (k = 0 ... K-1).

    Parameters
    ----------
    A_start, A_end, B_start, B_end : (K, N) int
        Per ring and column, the vertex starting its arc after the column
        and the vertex ending its arc before it (different on a split axis).
    flip : (K, N) bool
        Quads taking the ``a1-b0`` diagonal instead of ``a0-b1``.

    Returns
    -------
    (2 K N, 3) int64
        Per strip, per column ``c``, the quad's two triangles.
    """
    c1 = (np.arange(A_start.shape[1]) + 1) % A_start.shape[1]
    a0, a1 = A_start, A_end[:, c1]
    b0, b1 = B_start, B_end[:, c1]
    t1 = np.where(flip[..., None], np.stack([a0, a1, b0], -1), np.stack([a0, a1, b1], -1))
    t2 = np.where(flip[..., None], np.stack([a1, b1, b0], -1), np.stack([a0, b1, b0], -1))
    return np.stack([t1, t2], 2).reshape(-1, 3)


@lru_cache(maxsize=32)
def sweep_layout(resolution: int = DEFAULT_RESOLUTION, density: float = 1.0) -> SweepLayout:
    """The sweep surface's vertex numbering and triangle list.

    Parameters
    ----------
    resolution : int
        Vertices per section: a multiple of 4, 8 ... 256.
    density : float
        Section density of the wire frame (see
        :func:`o3dbody.wireframe.plan.section_plan`).

    Returns
    -------
    SweepLayout
    """
    N = check_resolution(resolution)
    plan = _plan_sections(float(density))
    S = len(plan)
    k4 = N // 4
    ring_start = np.zeros(S, np.int64)
    splits = []
    nid = 0
    starts, ends = [], []
    vsec, vcol, vpart = [], [], []
    for i, (part, label, kind) in enumerate(plan):
        sp = _split_axes(part, kind)
        splits.append(sp)
        ring_start[i] = nid
        st = np.arange(N) + nid
        en = st.copy()
        for j, q in enumerate(sp):
            en[q * k4] = nid + N + j
        starts.append(st)
        ends.append(en)
        vsec += [i] * (N + len(sp))
        vcol += list(range(N)) + [q * k4 for q in sp]
        vpart += [PART_LABEL[part]] * (N + len(sp))
        nid += N + len(sp)
    crotch = nid
    ks = seam_count(N)
    seam_b = list(range(nid + 1, nid + 1 + ks))            # C -> back turning point
    seam_f = list(range(nid + 1 + ks, nid + 1 + 2 * ks))   # C -> front turning point
    vsec += [-1] * (1 + 2 * ks)
    vcol += [0] + [-(j + 1) for j in range(ks)] + [j + 1 for j in range(ks)]
    vpart += [1] * (1 + 2 * ks)
    nid += 1 + 2 * ks
    # section index ranges per part
    pidx: dict[str, list[int]] = {p: [] for p in PART_NAMES}
    for i, (part, label, kind) in enumerate(plan):
        pidx[part].append(i)
    label_of = {i: plan[i][1] for i in range(S)}
    tris: list = []
    strips = {}

    def strip(name, A, aa, B, bb):
        """A transition strip, merged by its calibrated angle map if any;
        its loops and nominal angles are kept (``tools/calibrate_sweep.py``)."""
        a_eff = map_angles(aa, STRIP_MAP[name]) if name in STRIP_MAP else aa
        t = np.asarray(merge_loops(A, a_eff, B, bb))
        first = sum(len(x) for x in tris)
        strips[name] = {"A": np.asarray(A), "aa": np.asarray(aa, float), "B": np.asarray(B),
                        "bb": np.asarray(bb, float), "triangles": (first, first + len(t))}
        tris.append(t)

    St, En = np.array(starts), np.array(ends)

    def tube(seq, name):
        a, b = seq[:-1], seq[1:]
        tris.append(_quad_strips(St[a], En[a], St[b], En[b], diag_flips(name, len(a), N)))

    tube(pidx["torso"] + pidx["head"], "trunk")
    for side in ("left", "right"):
        tube(pidx[f"arm_{side}"], f"arm_{side}")
        tube(pidx[f"leg_{side}"], f"leg_{side}")
        tube(pidx[f"foot_{side}"], f"foot_{side}")
    nominal = 2 * np.pi * np.arange(N) / N
    # --- crotch: the trunk's bottom ring + crotch vertex -> two leg loops
    bot = pidx["torso"][0]
    T = starts[bot]
    b4, f4, r2 = k4, 3 * k4, 2 * k4
    phiT = nominal
    ex, ez = np.cos(phiT), -0.7 * np.sin(phiT)           # canonical trunk ellipse (x, z)
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        xc = 0.5 * sgn
        fz = 0.7 * np.arange(1, ks + 1) / (ks + 1)
        sb = [(0.0, -z) for z in fz]                            # canonical seam (x, z)
        sf = [(0.0, z) for z in fz]
        if side == "left":
            cols = [b4 - j for j in range(0, b4 + 1)] + [(N - j) % N for j in range(1, k4 + 1)]
            ids = [crotch] + seam_b + [T[c] for c in cols] + seam_f[::-1]
            pos = [(0.0, 0.0)] + sb + [(ex[c], ez[c]) for c in cols] + sf[::-1]
        else:
            cols1 = [r2 - j for j in range(0, k4 + 1)]          # N/2 ... N/4
            cols2 = [f4 - j for j in range(0, k4)]              # 3N/4 ... N/2+1
            ids = [T[c] for c in cols1] + seam_b[::-1] + [crotch] + seam_f + \
                [T[c] for c in cols2]
            pos = [(ex[c], ez[c]) for c in cols1] + sb[::-1] + [(0.0, 0.0)] + sf + \
                [(ex[c], ez[c]) for c in cols2]
        pos = np.array(pos)
        ang = np.arctan2(-pos[:, 1], -(pos[:, 0] - xc))       # leg frame u=-X, v=-Z
        leg0 = pidx[f"leg_{side}"][0]
        strip(f"crotch_{side}", ids, ang, list(starts[leg0]), nominal)
    # --- shoulders: Ln (trunk opening) -> armhole ring
    tor = pidx["torso"]
    pit = [i for i in tor if label_of[i] == "armpit"][0]
    sho = [i for i in tor if label_of[i] == "shoulder"][0]
    clipped = [i for i in tor if pit < i < sho]
    J = len(clipped)
    h = -1.0 + 2.0 * np.arange(1, J + 1) / (J + 1)
    side_ang = np.arctan2(np.sqrt(1 - h * h), -h)             # left: back ends
    for side in ("left", "right"):
        arm0 = pidx[f"arm_{side}"][0]
        if side == "left":
            c = 0
            ids = [starts[pit][c]] + [starts[i][c] for i in clipped] + [starts[sho][c]] + \
                  [ends[i][c] for i in clipped[::-1]]
            ang = np.r_[0.0, side_ang, np.pi, 2 * np.pi - side_ang[::-1]]
        else:
            c = 2 * k4
            ang_b = np.arctan2(np.sqrt(1 - h * h), h)          # right: back ends, by height
            ids = [starts[sho][c]] + [ends[i][c] for i in clipped[::-1]] + [starts[pit][c]] + \
                  [starts[i][c] for i in clipped]
            ang = np.r_[0.0, ang_b[::-1], np.pi, 2 * np.pi - ang_b]
        strip(f"shoulder_{side}", ids, ang, list(starts[arm0]), nominal)
    # --- ankles: Lf (leg opening across the instep) -> foot's first ring
    for side in ("left", "right"):
        leg = pidx[f"leg_{side}"]
        top = [i for i in leg if label_of[i] == "ankle_top"][0]
        low = [i for i in leg if i > top]
        Jc = len(low)
        c = 3 * k4
        hh = 1.0 - 2.0 * np.arange(1, Jc + 1) / (Jc + 0.5)
        w = np.sqrt(np.maximum(1 - hh * hh, 0.0))
        ids = [starts[top][c]] + [starts[i][c] for i in low] + [ends[i][c] for i in low[::-1]]
        ang = np.r_[np.pi / 2, np.arctan2(hh, -w), np.arctan2(hh[::-1], w[::-1])]
        foot0 = pidx[f"foot_{side}"][0]
        # Lf comes before the foot along the foot's direction
        strip(f"ankle_{side}", ids, ang, list(starts[foot0]), nominal)
    # --- caps
    caps = {}
    counts = _cap_rings(N)

    def cap(name, base_sec, pole_at_end=True):
        nonlocal nid
        ids = list(starts[base_sec])
        ang = list(nominal)
        sp = splits[base_sec]
        for q in sp:                   # cycle ... c-1, b, a, c+1 ...
            cq = q * k4
            pos = ids.index(starts[base_sec][cq])
            ids.insert(pos, ends[base_sec][cq])
            ang.insert(pos, 2 * np.pi * (cq - 0.35) / N)
            ang[pos + 1] = 2 * np.pi * (cq + 0.35) / N
        rings = []
        prev_ids, prev_ang = ids, ang
        for li, m in enumerate(counts):
            rid = list(range(nid, nid + m))
            rang = 2 * np.pi * np.arange(m) / m
            rings.append((nid, m))
            vsec.extend([-1] * m)
            vcol.extend([1000 * (li + 1) + k for k in range(m)])
            vpart.extend([PART_LABEL[plan[base_sec][0]]] * m)
            nid += m
            tris.append(np.asarray(merge_loops(prev_ids, prev_ang, rid, rang)))
            prev_ids, prev_ang = rid, rang
        pole = nid
        vsec.append(-1)
        vcol.append(1000 * (len(counts) + 1))
        vpart.append(PART_LABEL[plan[base_sec][0]])
        nid += 1
        pi_ = np.asarray(prev_ids)
        tris.append(np.stack([pi_, np.roll(pi_, -1), np.full(len(pi_), pole)], 1))
        caps[name] = {"base": base_sec, "rings": rings, "pole": pole,
                      "base_ids": ids, "base_angles": np.asarray(ang)}

    cap("head", pidx["head"][-1])
    for side in ("left", "right"):
        cap(f"hand_{side}", pidx[f"arm_{side}"][-1])
        cap(f"heel_{side}", pidx[f"leg_{side}"][-1])
        cap(f"toe_{side}", pidx[f"foot_{side}"][-1])
    tri = np.concatenate(tris).astype(np.int64)
    tri.setflags(write=False)
    return SweepLayout(resolution=N, density=float(density), n_sections=S,
                       ring_start=ring_start, ring_split=tuple(splits), crotch=crotch,
                       caps=caps, n_vertices=nid, triangles=tri,
                       vertex_section=np.asarray(vsec, np.int64),
                       vertex_column=np.asarray(vcol, np.int64),
                       vertex_part=np.asarray(vpart, np.int8),
                       part_of_section=tuple(p for p, _, _ in plan), strips=strips)


def sweep_topology(resolution: int = DEFAULT_RESOLUTION, density: float = 1.0) -> np.ndarray:
    """The triangle list (F, 3) of every sweep surface of this resolution and
    density (the same for every body)."""
    return sweep_layout(resolution, density).triangles.copy()
