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
    and the column angle, ``_DIAG_FLIP``, chosen once on the bundled bodies).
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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .errors import FeatureError
from .wireframe import ANGLES, PART_LABEL, PART_NAMES, WireFrame, WireSection, section_plan

__all__ = [
    "DEFAULT_RESOLUTION",
    "SweepSurface",
    "SweepLayout",
    "sweep_layout",
    "sweep_topology",
    "build_sweep",
    "sample_section",
    "check_resolution",
    "min_angles",
    "sweep_from_result",
]

#: Vertices per section by default.
DEFAULT_RESOLUTION = 32

_TH = np.arange(ANGLES) * (2.0 * np.pi / ANGLES)
_THG = np.concatenate((_TH, [2.0 * np.pi]))


def check_resolution(resolution) -> int:
    """Validate a resolution: a multiple of 4, at least 8 (at most 256)."""
    try:
        n = int(resolution)
    except (TypeError, ValueError):
        raise ValueError(f"resolution must be an integer multiple of 4, got {resolution!r}")
    if n != resolution or n < 8 or n % 4 or n > 256:
        raise ValueError(f"resolution must be a multiple of 4 between 8 and 256, got {resolution!r}")
    return n


def min_angles(P: np.ndarray) -> np.ndarray:
    """Smallest angle of each triangle, degrees (the sweep's quality measure).

    Parameters
    ----------
    P : (..., 3, 3) float array
        Triangle corners, e.g. ``V[T]`` or ``Vs[:, T]`` for several bodies.

    Returns
    -------
    (...) float64
    """
    P = np.asarray(P, float)
    ang = []
    for i in range(3):
        u = P[..., (i + 1) % 3, :] - P[..., i, :]
        w = P[..., (i + 2) % 3, :] - P[..., i, :]
        c = (u * w).sum(axis=-1) / np.maximum(
            np.linalg.norm(u, axis=-1) * np.linalg.norm(w, axis=-1), 1e-30)
        ang.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.min(ang, axis=0)


# --------------------------------------------------------------------------- layout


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
        Part label (``o3dbody.features.PARTS``) of each vertex.
    part_of_section : tuple of str
    strips : dict of str -> dict
        Per transition strip (``crotch_left``, ``shoulder_left``,
        ``ankle_left`` ...): its loops ``A``, ``B`` (vertex ids), their
        nominal angles ``aa``, ``bb`` and its ``triangles`` (first, end) range
        in :attr:`triangles` (``scripts/calibrate_sweep.py`` re-triangulates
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


def _seam_count(n: int) -> int:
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


def _merge(A, aa, B, bb) -> np.ndarray:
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


def _strip_table(aa, eff) -> tuple[np.ndarray, np.ndarray]:
    """A loop's nominal angles ``aa`` and their mapped angles ``eff`` as a
    monotone periodic table (x in [0, 2 pi) ascending, y unwrapped)."""
    x = np.mod(np.asarray(aa, float), 2 * np.pi)
    o = np.argsort(x)
    x, y = x[o], np.unwrap(np.asarray(eff, float)[o])
    return x, y


def _map_angles(aa, table) -> np.ndarray:
    """Apply a :func:`_strip_table` to nominal angles (any resolution)."""
    x, y = (np.asarray(t, float) for t in table)
    xe = np.r_[x[-1] - 2 * np.pi, x, x[0] + 2 * np.pi]
    ye = np.r_[y[-1] - 2 * np.pi, y, y[0] + 2 * np.pi]
    return np.interp(np.mod(np.asarray(aa, float), 2 * np.pi), xe, ye)


#: Transition strips' angle maps (:func:`_strip_table`): the first loop's
#: nominal angles -> positions among the second loop's, from the triangulation
#: with the fewest triangles under 20 degrees over the bundled bodies
#: (``scripts/calibrate_sweep.py``, resolution 32, density 2). Strips not
#: listed merge by their nominal angles.
_STRIP_MAP: dict = {
    'crotch_left': (
        [0.0, 0.273, 0.5105, 0.6987, 0.8419, 0.9505, 1.1528, 1.3913, 1.666, 1.9671, 2.2766,
         2.578, 2.8648, 3.1416, 3.4183, 3.7052, 4.0065, 4.3161, 4.6172, 4.8918, 5.1303, 5.3326,
         5.4412, 5.5845, 5.7727, 6.0102],
        [6.5777, 6.7413, 6.8068, 6.9377, 7.0031, 7.134, 7.1995, 7.3631, 7.5595, 7.7558, 8.1485,
         8.5412, 8.7376, 9.1303, 9.523, 9.9157, 10.3084, 10.701, 11.0937, 11.4864, 11.8791,
         12.0428, 12.1082, 12.2718, 12.4682, 12.6645]),
    'crotch_right': (
        [0.0, 0.2768, 0.5636, 0.865, 1.1745, 1.4756, 1.7502, 1.9887, 2.191, 2.2997, 2.4429,
         2.6311, 2.8686, 3.1416, 3.4146, 3.6521, 3.8403, 3.9835, 4.0921, 4.2944, 4.5329,
         4.8076, 5.1087, 5.4182, 5.7196, 6.0064],
        [6.3814, 6.7741, 7.1668, 7.3631, 7.7558, 8.1485, 8.3449, 8.5412, 8.7048, 8.7703,
         8.9012, 8.9666, 9.0975, 9.163, 9.3266, 9.523, 9.7193, 9.9157, 10.0793, 10.1447,
         10.3084, 10.701, 11.0937, 11.4864, 11.8791, 12.2718]),
    'shoulder_left': (
        [0.0, 0.8411, 1.231, 1.5708, 1.9106, 2.3005, 3.1416, 3.9827, 4.3726, 4.7124, 5.0522,
         5.4421],
        [5.596, 6.9704, 7.7558, 7.9522, 8.3449, 8.7376, 9.1303, 9.7193, 10.3084, 10.701,
         11.0937, 11.2901]),
    'shoulder_right': (
        [0.0, 0.8411, 1.231, 1.5708, 1.9106, 2.3005, 3.1416, 3.9827, 4.3726, 4.7124, 5.0522,
         5.4421],
        [6.185, 6.7741, 7.1668, 7.5595, 7.9522, 8.1485, 8.9339, 10.3084, 10.8974, 11.0937,
         11.4864, 11.8791]),
    'ankle_left': (
        [0.0476, 0.2404, 0.4429, 0.6675, 0.9433, 1.5708, 2.1983, 2.4741, 2.6987, 2.9012, 3.094,
         3.2849, 3.4814, 3.6929, 3.9372, 4.2724, 5.1524, 5.4876, 5.7319, 5.9433, 6.1398],
        [6.9704, 7.3631, 7.5595, 7.7558, 7.9522, 8.1485, 8.3449, 8.5085, 8.5739, 8.7376,
         8.9339, 9.1303, 9.3266, 9.523, 9.9157, 10.3084, 11.2901, 12.0755, 12.4682, 12.6645,
         13.0572]),
    'ankle_right': (
        [0.0476, 0.2404, 0.4429, 0.6675, 0.9433, 1.5708, 2.1983, 2.4741, 2.6987, 2.9012, 3.094,
         3.2849, 3.4814, 3.6929, 3.9372, 4.2724, 5.1524, 5.4876, 5.7319, 5.9433, 6.1398],
        [6.7741, 6.9704, 7.1668, 7.3304, 7.3958, 7.5595, 7.7558, 7.9522, 8.1485, 8.3449,
         8.5412, 8.9339, 9.1303, 9.523, 9.7193, 10.112, 10.8974, 11.8791, 12.2718, 12.6645,
         12.8609]),
}


#: Quads whose diagonal is flipped (``a1-b0`` instead of ``a0-b1``), per tube
#: (the trunk + head tube, each arm, leg and foot): 32 bins of the position
#: along the tube (rows, 4 hex digits each) x 16 bins of the column angle
#: (bit ``k`` = columns ``k N/16 ... (k+1) N/16``). Measured once on the 18
#: bundled bodies at resolution 32 (the diagonal that leaves fewer triangles
#: under 20 degrees, summed over the bodies), so the triangle list stays one
#: fixed list, a function of (resolution, density) only.
_DIAG_TB, _DIAG_CB = 32, 16
_DIAG_FLIP = {
    "trunk": (
        "0000000000000000000000000000000000000000000002000000f83171370000"
        "0000000080800f0f0f8607800fc00fe00fe00000000000000000000000000000"
    ),
    "arm_left": (
        "fe00ff006e000000000000000000000000000000000000000000000000000000"
        "00000000000000000000000000000000000000000000c00dc01f0000e003e033"
    ),
    "arm_right": (
        "00ff00ff01f603e0000000000000000000000000000000000000000000000000"
        "00000000000000000000000000000000000000000000108078000000f001f0f0"
    ),
    "leg_left": (
        "0000000000000000000000000000000000060000000000000000000000000000"
        "00000000000000000000000000000000000000001f0070000000000000005000"
    ),
    "leg_right": (
        "0000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000000000070000000000000000000"
    ),
    "foot_left": (
        "0000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000000000000000000700000000001f0000000f070000"
    ),
    "foot_right": (
        "000000f000000000000000000000000000000000000000000000000000000000"
        "000000000000000000000000000000000000001000000000071f0000070e0000"
    ),
}


def _diag_flips(tube: str, n_pairs: int, n: int) -> np.ndarray:
    """Flip mask (n_pairs, N) of the quads between the tube's consecutive
    sections k and k+1."""
    hx = _DIAG_FLIP[tube]
    words = np.array([int(hx[4 * t:4 * t + 4], 16) for t in range(_DIAG_TB)])
    tb = np.minimum(_DIAG_TB - 1, ((np.arange(n_pairs) + 0.5) / n_pairs * _DIAG_TB).astype(int))
    cb = (np.arange(n) * _DIAG_CB) // n
    return ((words[tb][:, None] >> cb) & 1).astype(bool)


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
        :func:`o3dbody.wireframe.section_plan`).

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
    ks = _seam_count(N)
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
        its loops and nominal angles are kept (``scripts/calibrate_sweep.py``)."""
        a_eff = _map_angles(aa, _STRIP_MAP[name]) if name in _STRIP_MAP else aa
        t = np.asarray(_merge(A, a_eff, B, bb))
        first = sum(len(x) for x in tris)
        strips[name] = {"A": np.asarray(A), "aa": np.asarray(aa, float), "B": np.asarray(B),
                        "bb": np.asarray(bb, float), "triangles": (first, first + len(t))}
        tris.append(t)

    St, En = np.array(starts), np.array(ends)

    def tube(seq, name):
        a, b = seq[:-1], seq[1:]
        tris.append(_quad_strips(St[a], En[a], St[b], En[b], _diag_flips(name, len(a), N)))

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
            tris.append(np.asarray(_merge(prev_ids, prev_ang, rid, rang)))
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


# --------------------------------------------------------------------------- sampling


def sample_section(s: WireSection, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrant / arc-length sampling of one section (fig. 8).

    Parameters
    ----------
    s : WireSection
    n : int
        Multiple of 4.

    Returns
    -------
    ring : (n, 3) float64
        Vertex ``q * n/4 + i`` is at arc fraction ``i / (n/4)`` of quadrant q
        (from axis q towards axis q+1).
    ends : (len(s.split), 3) float64
        For each split axis, the end of the arc before it.
    """
    k = n // 4
    r = s.radius
    rr = np.concatenate((r, r[:1]))
    thg = _THG
    out = np.empty((n, 2))
    ends = {}
    for q in range(4):
        t0 = float(s.axes[q, 1])
        t1 = float(s.axes[(q + 1) % 4, 0])
        while t1 <= t0:
            t1 += 2 * np.pi
        g0 = int(np.floor(t0 / (2 * np.pi / ANGLES))) + 1
        g1 = int(np.ceil(t1 / (2 * np.pi / ANGLES))) - 1
        grid = np.arange(g0, g1 + 1) * (2 * np.pi / ANGLES)
        th = np.concatenate(([t0], grid[(grid > t0) & (grid < t1)], [t1]))
        rad = np.interp(np.mod(th, 2 * np.pi), thg, rr)
        x, y = rad * np.cos(th), rad * np.sin(th)
        seg = np.hypot(np.diff(x), np.diff(y))
        cum = np.concatenate(([0.0], np.cumsum(seg)))
        tgt = cum[-1] * np.arange(k) / k
        out[q * k:(q + 1) * k, 0] = np.interp(tgt, cum, x)
        out[q * k:(q + 1) * k, 1] = np.interp(tgt, cum, y)
        nq = (q + 1) % 4
        if nq in s.split:
            ends[nq] = (x[-1], y[-1])
    ring = s.centre + out[:, :1] * s.u + out[:, 1:] * s.v
    e = np.array([ends[q] for q in s.split]).reshape(-1, 2)
    end3 = s.centre + e[:, :1] * s.u + e[:, 1:] * s.v
    return ring, end3


_AXES0 = np.tile((np.arange(4) * (np.pi / 2))[:, None], (1, 2))


def _sample_plain(secs: list, n: int) -> np.ndarray:
    """:func:`sample_section` for many sections with ordinary axes at once
    (their quadrant arcs are fixed runs of the radial samples)."""
    k = n // 4
    q4 = ANGLES // 4
    R = np.stack([s.radius for s in secs])                     # (S, A)
    R = np.concatenate([R, R[:, :1]], axis=1)                  # (S, A+1)
    x = R * np.cos(_THG)
    y = R * np.sin(_THG)
    out = np.empty((len(secs), n, 2))
    frac = np.arange(k) / k
    for q in range(4):
        xs, ys = x[:, q * q4:(q + 1) * q4 + 1], y[:, q * q4:(q + 1) * q4 + 1]
        seg = np.hypot(np.diff(xs, axis=1), np.diff(ys, axis=1))
        cum = np.concatenate([np.zeros((len(secs), 1)), np.cumsum(seg, axis=1)], axis=1)
        tgt = cum[:, -1:] * frac[None, :]                      # (S, k)
        j = (cum[:, None, :] <= tgt[:, :, None]).sum(-1) - 1   # (S, k)
        j = np.clip(j, 0, q4 - 1)
        r_ = np.arange(len(secs))[:, None]
        c0, c1 = cum[r_, j], cum[r_, j + 1]
        w = np.where(c1 > c0, (tgt - c0) / np.maximum(c1 - c0, 1e-300), 0.0)
        out[:, q * k:(q + 1) * k, 0] = xs[r_, j] + w * (xs[r_, j + 1] - xs[r_, j])
        out[:, q * k:(q + 1) * k, 1] = ys[r_, j] + w * (ys[r_, j + 1] - ys[r_, j])
    C = np.stack([s.centre for s in secs])[:, None, :]
    U = np.stack([s.u for s in secs])[:, None, :]
    W = np.stack([s.v for s in secs])[:, None, :]
    return C + out[:, :, :1] * U + out[:, :, 1:] * W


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


def build_sweep(wf: WireFrame, resolution: int = DEFAULT_RESOLUTION) -> SweepSurface:
    """The sweep surface over a wire frame.

    Parameters
    ----------
    wf : WireFrame
        From :func:`o3dbody.wireframe.build_wireframe` (or edited).
    resolution : int
        Vertices per section (multiple of 4, 8 ... 256).

    Returns
    -------
    SweepSurface
    """
    lay = sweep_layout(check_resolution(resolution), float(wf.density))
    if lay.n_sections != len(wf.sections):
        raise ValueError(f"wire frame has {len(wf.sections)} sections, the layout for density "
                         f"{wf.density} expects {lay.n_sections}")
    N = lay.resolution
    V = np.zeros((lay.n_vertices, 3))
    plain = [i for i, s in enumerate(wf.sections) if not s.split
             and float(np.abs(s.axes - _AXES0).max()) <= 1e-12]
    if plain:
        rings = _sample_plain([wf.sections[i] for i in plain], N)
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
def _relax_operators(resolution: int, density: float):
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
    free, sub, mean, inc, cap_of, pos, e, tcap = _relax_operators(lay.resolution, lay.density)
    if not len(free):
        return
    n0 = _unit_rows(np.cross(V[sub[:, 1]] - V[sub[:, 0]], V[sub[:, 2]] - V[sub[:, 0]]))
    moving = np.ones(len(free), bool)

    def guard(Xn, Xo):
        """Undo the moves that turn a triangle by more than 30 degrees (a
        fold in the making) and stop those vertices."""
        for _ in range(4):
            fn = _unit_rows(np.cross(Xn[sub[:, 1]] - Xn[sub[:, 0]], Xn[sub[:, 2]] - Xn[sub[:, 0]]))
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
        n = _unit_rows(inc @ np.cross(X[sub[:, 1]] - X[sub[:, 0]], X[sub[:, 2]] - X[sub[:, 0]]))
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


def _unit_rows(a: np.ndarray) -> np.ndarray:
    return a / np.maximum(np.linalg.norm(a, axis=1), 1e-300)[:, None]


def _seam_points(wf: WireFrame, lay: SweepLayout, V: np.ndarray) -> None:
    """The crotch seam: vertices between the crotch point and the crotch
    section's back and front turning points, on the chords, pushed out to
    the surface in the mid-sagittal plane (kept on the chord where the scan
    saw nothing)."""
    N = lay.resolution
    k4 = N // 4
    ks = _seam_count(N)
    a = lay.ring_start[wf.parts["torso"][0]]
    C = V[lay.crotch]
    band = np.asarray(wf.points.get("crotch_band", np.zeros((0, 3))))
    sp = wf.spacing
    for side, end, first in ((-1, V[a + k4], lay.crotch + 1),
                             (1, V[a + 3 * k4], lay.crotch + 1 + ks)):
        ch = end - C
        f = np.arange(1, ks + 1) / (ks + 1)
        P = C + f[:, None] * ch
        d = np.array([0.0, -ch[2], ch[1]])                  # perpendicular in the YZ plane
        d = d if d[1] < 0 else -d
        d = d / max(np.linalg.norm(d), 1e-12)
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


def _crotch_point(wf: WireFrame, lay: SweepLayout, V: np.ndarray) -> np.ndarray:
    """The extra vertex of the crotch section: the crotch point, kept between
    the trunk's bottom ring and the thighs' top rings."""
    N = lay.resolution
    k4 = N // 4
    a = lay.ring_start[wf.parts["torso"][0]]
    back, front = V[a + k4], V[a + 3 * k4]
    p = np.asarray(wf.points.get("crotch", 0.5 * (back + front)), float).copy()
    ybot = min(back[1], front[1])
    legs = [lay.ring_start[wf.parts[f"leg_{s}"][0]] for s in ("left", "right")]
    ytop = max(V[b:b + N, 1].max() for b in legs)
    lo, hi = ytop + 0.15 * (ybot - ytop), ybot - 0.15 * (ybot - ytop)
    p[1] = float(np.clip(p[1], min(lo, hi), max(lo, hi)))
    p[2] = float(np.clip(p[2], min(back[2], front[2]) + 0.2 * abs(front[2] - back[2]),
                         max(back[2], front[2]) - 0.2 * abs(front[2] - back[2])))
    p[0] = 0.5 * (back[0] + front[0])
    return p


def sweep_from_result(result, resolution: int = DEFAULT_RESOLUTION, density: float | None = None):
    """Wire frame and sweep surface of a :class:`o3dbody.result.BodyResult`
    (after the skeleton stage).

    Parameters
    ----------
    result : BodyResult
        Needs ``points``, ``normals``, ``features``, ``joints``, ``clean`` and
        ``frame``.
    resolution : int
    density : float, optional
        Default :func:`o3dbody.wireframe.default_density` of the resolution.

    Returns
    -------
    wireframe : WireFrame
    sweep : SweepSurface
        Internal frame; ``result.frame.to_input(sweep.vertices)`` gives the
        input's frame and units (the triangles keep their outward winding:
        the frame map is a rotation and a positive scale).

    Raises
    ------
    FeatureError
        A feature point or joint the wire frame needs is missing.
    """
    from .wireframe import build_wireframe, default_density

    n = check_resolution(resolution)
    dens = default_density(n) if density is None else float(density)
    spacing = float(result.clean.voxel) * float(result.frame.scale)
    wf = build_wireframe(result.points, result.normals, result.features, result.joints,
                         spacing, density=dens)
    return wf, build_sweep(wf, n)
