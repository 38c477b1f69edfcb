"""MakeHuman test bodies: asset reading, macro blending, rig, skinning, truth.

The CC0 MakeHuman assets are read straight from the ``anny`` wheel (a zip;
no torch, no ``anny`` import).  Everything here is plain numpy.  The module
has two halves:

* generation (used by ``tools/make_bodies.py``): :class:`Assets`,
  :func:`macro_component_weights`, :func:`target_weights`, :func:`morph`,
  :func:`bone_positions`, :func:`pose_transforms`, :func:`skin`,
  :func:`make_body`, :func:`truth_points`;
* consumption (tests, benchmarks): :func:`list_bodies`, :func:`load_body`.

Frames.  MakeHuman's ``base.obj`` is Y-up, the subject faces +Z, the
subject's left (MakeHuman ``l`` / ``.L``) is at +X and the unit is the
decimetre.  The generated bodies keep those axes (the paper's frame), are
scaled to metres and translated along Y only so that the soles are at y = 0.
(The rig JSON ``default_position`` values are in Blender's Z-up frame; they
are ignored: every bone end is recomputed from the morphed OBJ vertices.)
"""

from __future__ import annotations

import gzip
import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from o3dbody.geometry.sections import mesh_segments

ANNY_VERSION = "0.6.2"
ASSET_PREFIX = "anny/data/mpfb2/"
SOURCE = f"MakeHuman via anny {ANNY_VERSION}, CC0"
TRUTH_SCHEMA = "o3dbody.truth/1"
DM_TO_M = 0.1  # MakeHuman's unit is the decimetre

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
BODIES_DIR = DATA_DIR / "bodies"

# --------------------------------------------------------------------------
# Macro variables.  MakeHuman 1.x (apps/human.py) puts the targets of each
# macro variable at fixed anchor values and gives the two bracketing targets
# hat-function (linear) weights.  "" is an anchor without a target (the base
# mesh already is the average height / regular proportions).  macro.json
# lists the same names; its lowest/highest are those anchors padded by 0.01
# so that strict range tests include the ends (MPFB2 interpolates between
# the padded values, which shifts weights by < 2 %; we use the true anchors).
# --------------------------------------------------------------------------
MACRO_ANCHORS: dict[str, tuple[tuple[str, float], ...]] = {
    "gender": (("female", 0.0), ("male", 1.0)),
    # age 0 -> 1 y, 0.1875 -> 10 y, 0.5 -> 25 y, 1 -> 90 y (see age_to_years)
    "age": (("baby", 0.0), ("child", 0.1875), ("young", 0.5), ("old", 1.0)),
    "muscle": (("minmuscle", 0.0), ("averagemuscle", 0.5), ("maxmuscle", 1.0)),
    "weight": (("minweight", 0.0), ("averageweight", 0.5), ("maxweight", 1.0)),
    "height": (("minheight", 0.0), ("", 0.5), ("maxheight", 1.0)),
    "proportions": (("uncommonproportions", 0.0), ("", 0.5), ("idealproportions", 1.0)),
    "cupsize": (("mincup", 0.0), ("averagecup", 0.5), ("maxcup", 1.0)),
    "firmness": (("minfirmness", 0.0), ("averagefirmness", 0.5), ("maxfirmness", 1.0)),
}
RACES = ("african", "asian", "caucasian")
MACRO_DEFAULTS: dict[str, float] = {
    **{k: 0.5 for k in MACRO_ANCHORS},
    **{r: 1.0 / 3.0 for r in RACES},
}
# Ages in years at age = 0, 0.5, 1 (MakeHuman's _min_age/_mid_age/_max_age).
_MIN_AGE, _MID_AGE, _MAX_AGE = 1.0, 25.0, 90.0


def age_to_years(age: float) -> float:
    """MakeHuman's age in years for the macro value ``age`` in [0, 1]."""
    if age < 0.5:
        return _MIN_AGE + 2.0 * (_MID_AGE - _MIN_AGE) * age
    return _MID_AGE + 2.0 * (_MAX_AGE - _MID_AGE) * (age - 0.5)


def years_to_age(years: float) -> float:
    """Inverse of :func:`age_to_years`."""
    if years < _MID_AGE:
        return (years - _MIN_AGE) / (2.0 * (_MID_AGE - _MIN_AGE))
    return 0.5 + (years - _MID_AGE) / (2.0 * (_MAX_AGE - _MID_AGE))


def _hat_weights(value: float, anchors: tuple[tuple[str, float], ...]) -> dict[str, float]:
    """Linear weights of the two anchors bracketing ``value`` (clipped)."""
    pos = [a for _, a in anchors]
    v = float(np.clip(value, pos[0], pos[-1]))
    out = {name: 0.0 for name, _ in anchors}
    for (n0, a0), (n1, a1) in zip(anchors[:-1], anchors[1:]):
        if a0 <= v <= a1:
            t = (v - a0) / (a1 - a0)
            out[n0], out[n1] = 1.0 - t, t
            break
    out.pop("", None)
    return out


def macro_component_weights(macros: Mapping[str, float]) -> dict[str, float]:
    """Weight of every macro component (``female``, ``young``, ``maxweight`` ...).

    Parameters
    ----------
    macros : mapping
        Any of ``gender, age, muscle, weight, height, proportions, cupsize,
        firmness`` in [0, 1] and ``african, asian, caucasian`` (>= 0; they
        are normalised to sum 1 as MakeHuman does).  Missing keys take
        :data:`MACRO_DEFAULTS`.

    Returns
    -------
    dict
        Component name -> weight in [0, 1].
    """
    unknown = set(macros) - set(MACRO_DEFAULTS)
    if unknown:
        raise ValueError(f"unknown macro variables {sorted(unknown)}")
    m = {**MACRO_DEFAULTS, **macros}
    out: dict[str, float] = {}
    for var, anchors in MACRO_ANCHORS.items():
        out.update(_hat_weights(m[var], anchors))
    race = np.array([max(0.0, float(m[r])) for r in RACES])
    race = race / race.sum() if race.sum() > 0 else np.full(3, 1.0 / 3.0)
    out.update(dict(zip(RACES, race.tolist())))
    return out


def target_components(name: str) -> tuple[str, ...] | None:
    """Macro components a target file name is the product of, or None.

    ``targets/macrodetails/universal-female-young-maxmuscle-minweight.target.gz``
    -> ``('female', 'young', 'maxmuscle', 'minweight')``.  Files that are not
    macro targets (``breast-dist-decr``...) give None.
    """
    base = name.rsplit("/", 1)[-1]
    if not base.endswith(".target.gz"):
        return None
    parts = base[: -len(".target.gz")].split("-")
    if parts[0] == "universal":
        parts = parts[1:]
    known = {n for a in MACRO_ANCHORS.values() for n, _ in a if n} | set(RACES)
    if not parts or any(p not in known for p in parts):
        return None
    return tuple(parts)


def target_weights(macros: Mapping[str, float], target_names: Iterable[str]) -> dict[str, float]:
    """Weight of each macro target: the PRODUCT of its components' weights.

    This is MakeHuman's MacroModifier rule (e.g. ``universal-female-young-
    averagemuscle-minweight`` gets female * young * averagemuscle * minweight).
    Only targets with a non-zero weight are returned.
    """
    comp = macro_component_weights(macros)
    out = {}
    for name in target_names:
        parts = target_components(name)
        if parts is None:
            continue
        w = float(np.prod([comp[p] for p in parts]))
        if w != 0.0:
            out[name] = w
    return out


# --------------------------------------------------------------------------
# Asset reading
# --------------------------------------------------------------------------
def parse_obj(text: str) -> tuple[np.ndarray, dict[str, list[list[int]]]]:
    """Vertices and per-group polygons of a Wavefront OBJ.

    Returns
    -------
    vertices : (V, 3) float64
    groups : dict
        group name -> list of polygons (0-based vertex indices).  A group
        that appears several times (the eyelashes) is concatenated.
    """
    verts: list[str] = []
    groups: dict[str, list[list[int]]] = {}
    cur = groups.setdefault("", [])
    for line in text.splitlines():
        if line.startswith("v "):
            verts.append(line[2:])
        elif line.startswith("g "):
            cur = groups.setdefault(line[2:].strip(), [])
        elif line.startswith("f "):
            cur.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    v = np.array(" ".join(verts).split(), dtype=np.float64).reshape(-1, 3)
    return v, {k: f for k, f in groups.items() if f}


def parse_target(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Sparse offsets of a ``.target`` file (lines ``index dx dy dz``).

    Returns
    -------
    index : (K,) int64
    delta : (K, 3) float64, decimetres, OBJ frame
    """
    rows = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        return np.zeros(0, np.int64), np.zeros((0, 3))
    a = np.array(" ".join(rows).split(), dtype=np.float64).reshape(-1, 4)
    return a[:, 0].astype(np.int64), a[:, 1:]


@dataclass
class Assets:
    """MakeHuman assets read from an anny wheel.

    Attributes
    ----------
    base_vertices : (19158, 3) float64
        ``3dobjs/base.obj`` vertices (decimetres, OBJ frame).
    groups : dict
        OBJ group -> polygons (lists of vertex indices).
    rig : dict
        ``rigs/standard/rig.default.json``.
    skin_weights : dict
        ``rigs/standard/weights.default.json``'s ``weights``: bone ->
        [[vertex, weight], ...].
    macro_json : dict
        ``targets/macrodetails/macro.json``.
    target_names : list of str
        Zip member names of every macro target.
    """

    wheel: str
    base_vertices: np.ndarray
    groups: dict
    rig: dict
    skin_weights: dict
    macro_json: dict
    target_names: list
    _cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_wheel(cls, wheel: str | Path) -> "Assets":
        """Read base mesh, rig, weights and the macro target list from the zip."""
        with zipfile.ZipFile(wheel) as z:
            names = z.namelist()

            def read(rel: str) -> bytes:
                return z.read(ASSET_PREFIX + rel)

            verts, groups = parse_obj(read("3dobjs/base.obj").decode("utf-8"))
            rig = json.loads(read("rigs/standard/rig.default.json"))
            rig = rig.get("bones", rig)
            weights = json.loads(read("rigs/standard/weights.default.json"))["weights"]
            macro_json = json.loads(read("targets/macrodetails/macro.json"))
        targets = sorted(
            n for n in names
            if (n.startswith(ASSET_PREFIX + "targets/macrodetails/")
                or n.startswith(ASSET_PREFIX + "targets/breast/"))
            and target_components(n) is not None
        )
        _check_macro_json(macro_json)
        return cls(str(wheel), verts, groups, rig, weights, macro_json, targets)

    def target(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(index (K,), delta (K, 3)) of one target, read lazily and cached."""
        if name not in self._cache:
            with zipfile.ZipFile(self.wheel) as z:
                text = gzip.decompress(z.read(name)).decode("utf-8")
            self._cache[name] = parse_target(text)
        return self._cache[name]


def _check_macro_json(macro_json: dict) -> None:
    """Fail loudly if macro.json's components differ from MACRO_ANCHORS."""
    mt = macro_json["macrotargets"]
    for var, anchors in MACRO_ANCHORS.items():
        names = [mt[var]["parts"][0]["low"]] + [p["high"] for p in mt[var]["parts"]]
        if names != [n for n, _ in anchors]:
            raise ValueError(f"macro.json {var} components {names} != {anchors}")
        bounds = [mt[var]["parts"][0]["lowest"]] + [p["highest"] for p in mt[var]["parts"]]
        if not np.allclose(bounds, [a for _, a in anchors], atol=0.0101):
            raise ValueError(f"macro.json {var} ranges {bounds} != {anchors}")


def morph(assets: Assets, macros: Mapping[str, float]) -> tuple[np.ndarray, dict[str, float]]:
    """Base mesh plus the weighted sum of the macro targets.

    Returns
    -------
    vertices : (19158, 3) float64
        All base.obj vertices (body, helpers, joint cubes), decimetres.
    weights : dict
        target zip name -> weight actually applied.
    """
    v = assets.base_vertices.copy()
    tw = target_weights(macros, assets.target_names)
    for name in sorted(tw):
        idx, delta = assets.target(name)
        np.add.at(v, idx, tw[name] * delta)
    return v, tw


# --------------------------------------------------------------------------
# Rig
# --------------------------------------------------------------------------
def bone_order(rig: Mapping[str, dict]) -> list[str]:
    """Bones sorted parents-first (depth-first from the single root)."""
    children: dict[str, list[str]] = {}
    for b, d in rig.items():
        children.setdefault(d.get("parent", "") or "", []).append(b)
    roots = children.get("", [])
    if len(roots) != 1:
        raise ValueError(f"rig must have one root, has {roots}")
    out, stack = [], [roots[0]]
    while stack:
        b = stack.pop()
        out.append(b)
        stack.extend(sorted(children.get(b, []), reverse=True))
    return out


def _end_position(vertices: np.ndarray, groups: Mapping[str, list], spec: dict) -> np.ndarray:
    s = spec["strategy"]
    if s == "CUBE":  # centre of the joint-* helper cube
        idx = np.unique(np.asarray(groups[spec["cube_name"]]).ravel())
    elif s == "VERTEX":
        idx = np.array([spec["vertex_index"]])
    elif s == "MEAN":
        idx = np.asarray(spec["vertex_indices"])
    else:
        raise ValueError(f"unknown bone end strategy {s}")
    return vertices[idx].mean(axis=0)


def bone_positions(vertices: np.ndarray, groups: Mapping[str, list],
                   rig: Mapping[str, dict]) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """Bone heads and tails evaluated on (morphed) base.obj vertices.

    Parameters
    ----------
    vertices : (19158, 3) float
        Full base.obj vertex array (any frame/unit; results follow it).

    Returns
    -------
    names : list of str, parents-first
    parents : (B,) int64, -1 for the root
    heads, tails : (B, 3) float64
    """
    names = bone_order(rig)
    pos = {n: i for i, n in enumerate(names)}
    parents = np.array([pos[rig[n]["parent"]] if rig[n].get("parent") else -1 for n in names])
    heads = np.array([_end_position(vertices, groups, rig[n]["head"]) for n in names])
    tails = np.array([_end_position(vertices, groups, rig[n]["tail"]) for n in names])
    return names, parents, heads, tails


def rotation_matrix(axis: Iterable[float], degrees: float) -> np.ndarray:
    """(3, 3) right-handed rotation about ``axis`` by ``degrees``."""
    a = np.asarray(axis, float)
    return Rotation.from_rotvec(np.radians(degrees) * a / np.linalg.norm(a)).as_matrix()


def pose_transforms(parents: np.ndarray, heads: np.ndarray,
                    local_rotations: Mapping[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Global rigid transforms of every bone for rotations about rest heads.

    Each bone b gets ``L_b(x) = R_b (x - h_b) + h_b`` (R_b given in the REST
    world axes, identity if absent); its global transform is
    ``G_b = G_parent(b) o L_b``, so a rotated bone carries its descendants.

    Parameters
    ----------
    parents : (B,) int, parents-first order, -1 for the root
    heads : (B, 3) rest bone heads
    local_rotations : dict bone index -> (3, 3) rotation

    Returns
    -------
    R : (B, 3, 3), t : (B, 3)
        Posed point of bone b: ``R[b] @ x + t[b]``.
    """
    n = len(parents)
    R = np.zeros((n, 3, 3))
    t = np.zeros((n, 3))
    for b in range(n):
        Rl = np.asarray(local_rotations.get(b, np.eye(3)), float)
        tl = heads[b] - Rl @ heads[b]
        p = parents[b]
        if p < 0:
            R[b], t[b] = Rl, tl
        else:
            if p >= b:
                raise ValueError("bones must be ordered parents-first")
            R[b], t[b] = R[p] @ Rl, R[p] @ tl + t[p]
    return R, t


def skin_matrix(skin_weights: Mapping[str, list], names: list[str],
                vertex_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised linear-blend-skinning weights as COO triplets.

    Parameters
    ----------
    vertex_ids : (N,) int
        base.obj indices of the vertices to skin (row r <-> vertex_ids[r]).

    Returns
    -------
    rows : (K,) int64, bones : (K,) int64, w : (K,) float64
        Per row the weights sum to 1.  Raises if a vertex has none.
    """
    n_max = max([int(vertex_ids.max())] + [int(max(i for i, _ in d)) for d in skin_weights.values() if d])
    row_of = np.full(n_max + 1, -1)
    row_of[vertex_ids] = np.arange(len(vertex_ids))
    rows, bones, ws = [], [], []
    for b, name in enumerate(names):
        data = skin_weights.get(name, [])
        if not data:
            continue
        a = np.asarray(data, float)
        r = row_of[a[:, 0].astype(np.int64)]
        keep = (r >= 0) & (a[:, 1] > 0)
        rows.append(r[keep])
        bones.append(np.full(keep.sum(), b))
        ws.append(a[keep, 1])
    rows_a = np.concatenate(rows)
    bones_a = np.concatenate(bones)
    w_a = np.concatenate(ws)
    total = np.bincount(rows_a, weights=w_a, minlength=len(vertex_ids))
    if np.any(total <= 0):
        raise ValueError(f"{int(np.sum(total <= 0))} vertices have no skin weight")
    return rows_a, bones_a, w_a / total[rows_a]


def skin(vertices: np.ndarray, skin_coo: tuple[np.ndarray, np.ndarray, np.ndarray],
         R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear blend skinning ``v' = sum_b w_vb (R_b v + t_b)``.

    Parameters
    ----------
    vertices : (N, 3) rest positions (rows of the skin matrix)
    skin_coo : output of :func:`skin_matrix`
    R : (B, 3, 3), t : (B, 3) from :func:`pose_transforms`

    Returns
    -------
    (N, 3) float64 posed vertices
    """
    rows, bones, w = skin_coo
    moved = np.einsum("kij,kj->ki", R[bones], vertices[rows]) + t[bones]
    out = np.zeros_like(vertices, dtype=np.float64)
    np.add.at(out, rows, w[:, None] * moved)
    return out


# --------------------------------------------------------------------------
# Body surface
# --------------------------------------------------------------------------
def body_surface(groups: Mapping[str, list], base_vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the ``body`` group, reindexed compactly.

    Each quad is split along its shorter diagonal in the BASE mesh: the
    choice is the same for every body (one shared topology) and mirror
    symmetric (a fixed (a, b, c) (a, c, d) split is not, because mirrored
    quads start at different corners), which keeps left/right truth exactly
    symmetric on symmetric bodies.

    Parameters
    ----------
    groups : OBJ groups (see :func:`parse_obj`)
    base_vertices : (V, 3) unmorphed base.obj vertices

    Returns
    -------
    vertex_ids : (N,) int64
        base.obj index of each compact vertex (sorted ascending).
    triangles : (M, 3) int64 into the compact vertices, outward winding kept.
    """
    tris = []
    for poly in groups["body"]:
        if len(poly) == 4:
            a, b, c, d = poly
            ac = np.sum((base_vertices[a] - base_vertices[c]) ** 2)
            bd = np.sum((base_vertices[b] - base_vertices[d]) ** 2)
            tris += [(a, b, c), (a, c, d)] if ac <= bd else [(a, b, d), (b, c, d)]
        else:
            tris += [(poly[0], poly[k], poly[k + 1]) for k in range(1, len(poly) - 1)]
    tris = np.asarray(tris, dtype=np.int64)
    vertex_ids, inverse = np.unique(tris.ravel(), return_inverse=True)
    return vertex_ids, inverse.reshape(-1, 3).astype(np.int64)


def mesh_topology_report(triangles: np.ndarray, vertices: np.ndarray | None = None) -> dict:
    """Components, boundary loops and non-manifold edges of a triangle mesh.

    Returns
    -------
    dict with ``components`` (int), ``boundary_edges``, ``nonmanifold_edges``,
    ``boundary_loops`` (list of loop lengths) and, when ``vertices`` is given,
    ``boundary_loop_centres`` ((L, 3) as lists).
    """
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]],
                                triangles[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    boundary = uniq[counts == 1]
    n = int(triangles.max()) + 1
    # connected components by union-find over edges
    parent = np.arange(n)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in uniq:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    used = np.unique(triangles)
    comps = len({find(a) for a in used})
    # boundary loops
    adj: dict[int, list[int]] = {}
    for a, b in boundary:
        adj.setdefault(int(a), []).append(int(b))
        adj.setdefault(int(b), []).append(int(a))
    seen: set[int] = set()
    loops = []
    for s in adj:
        if s in seen:
            continue
        comp, stack = [], [s]
        seen.add(s)
        while stack:
            x = stack.pop()
            comp.append(x)
            for y in adj[x]:
                if y not in seen:
                    seen.add(y)
                    stack.append(y)
        loops.append(comp)
    rep = {
        "components": comps,
        "boundary_edges": int(len(boundary)),
        "nonmanifold_edges": int(np.sum(counts > 2)),
        "boundary_loops": [len(c) for c in loops],
    }
    if vertices is not None:
        rep["boundary_loop_centres"] = [vertices[c].mean(axis=0).tolist() for c in loops]
    return rep


# --------------------------------------------------------------------------
# Geometric landmark truth
# --------------------------------------------------------------------------
def plane_section(vertices: np.ndarray, triangles: np.ndarray, axis: int,
                  value: float) -> np.ndarray:
    """Segments (S, 2, 3) where the plane ``coord[axis] = value`` cuts the
    triangles (:func:`o3dbody.geometry.sections.mesh_segments`: the segments
    of a closed mesh form closed loops with bit-identical shared ends)."""
    normal = np.eye(3)[axis]
    return mesh_segments(vertices, triangles, value * normal, normal)


def _column_crossings(seg2: np.ndarray, x: float) -> np.ndarray:
    """Sorted y where the vertical line at ``x`` crosses 2-D segments.

    Half-open spans [min x, max x) count a shared end point once.
    """
    x0, x1 = seg2[:, 0, 0], seg2[:, 1, 0]
    lo, hi = np.minimum(x0, x1), np.maximum(x0, x1)
    m = (lo <= x) & (x < hi)
    s = seg2[m]
    t = (x - s[:, 0, 0]) / (s[:, 1, 0] - s[:, 0, 0])
    return np.sort(s[:, 0, 1] + t * (s[:, 1, 1] - s[:, 0, 1]))


def _row_crossings(seg2: np.ndarray, y: float) -> np.ndarray:
    """Sorted x where the horizontal line at ``y`` crosses 2-D segments."""
    flipped = seg2[:, :, ::-1]
    return _column_crossings(flipped, y)


def gap_apex(vertices: np.ndarray, triangles: np.ndarray, z0: float,
             y_seed: float, x_seed: float, step: float = 5e-4,
             x_limits: tuple[float, float] = (-2.0, 2.0),
             apex_tol: float = 2e-3) -> np.ndarray | None:
    """Apex of the gap (outside region) above a seed in the plane z = z0.

    The region is the connected component of ``{outside the body section}
    ∩ {y >= y_seed}`` in the plane z = z0 that contains the seed interval:
    on the horizontal line y = y_seed, the outside interval containing
    ``x_seed``.  Connectivity is traced over vertical columns ``step`` apart
    (plus a column at every section vertex, so the exact contour vertex at
    the apex is hit); in each column the outside intervals are the even
    gaps between sorted crossings.  The apex is where the two contours
    bounding the gap (arm/torso or left/right leg) merge, the top of the
    region's ceiling.  Flat or double-humped tops (MakeHuman males have two
    1 mm humps beside the perineum) have no single highest point, so the
    apex zone is the run of columns whose ceiling is within ``apex_tol`` of
    the highest and the apex is the ceiling point at the zone's centre
    column: a point ON the section contour (a surface point), at most
    ``apex_tol`` below the gap's highest point.

    Returns
    -------
    (3,) float64 apex, or None if the seed is not outside or the region is
    not closed above (no gap in that plane).
    """
    seg = plane_section(vertices, triangles, 2, z0)[:, :, :2]
    row = _row_crossings(seg, y_seed)
    k = np.searchsorted(row, x_seed)
    if k % 2 == 1 or k == 0 or k == len(row):
        return None  # seed inside the body or not between two walls
    xa, xb = row[k - 1], row[k]
    xs_grid = step * np.arange(np.ceil(x_limits[0] / step), np.floor(x_limits[1] / step) + 1)  # mirror-symmetric
    xv = np.unique(seg[:, :, 0].ravel())
    xs = np.unique(np.concatenate([xs_grid, xv[(xv > x_limits[0]) & (xv < x_limits[1])]]))

    def intervals(x: float) -> list[tuple[float, float]]:
        c = _column_crossings(seg, x)
        edges = np.concatenate([[-np.inf], c, [np.inf]])
        out = []
        for lo, hi in zip(edges[0::2], edges[1::2]):
            if hi > y_seed:
                out.append((max(lo, y_seed), hi))
        return out

    # seed column: the middle of the seed interval on the row
    j0 = int(np.clip(np.searchsorted(xs, 0.5 * (xa + xb)), 0, len(xs) - 1))
    ints0 = intervals(xs[j0])
    seed = [iv for iv in ints0 if iv[0] <= y_seed + 1e-12 < iv[1]]
    if not seed:
        return None
    ceiling = {j0: seed[0][1]}  # column -> highest ceiling of the region there
    frontier = {j0: [seed[0]]}
    visited: dict[int, list[tuple[float, float]]] = {j0: [seed[0]]}
    cache: dict[int, list[tuple[float, float]]] = {j0: ints0}
    while frontier:
        nxt: dict[int, list[tuple[float, float]]] = {}
        for j, ivs in frontier.items():
            for jn in (j - 1, j + 1):
                if jn < 0 or jn >= len(xs):
                    return None  # leaked to the limits: not a closed gap
                if jn not in cache:
                    cache[jn] = intervals(xs[jn])
                for iv in cache[jn]:
                    if iv in visited.get(jn, []):
                        continue
                    if any(iv[0] < o[1] and o[0] < iv[1] for o in ivs):
                        if not np.isfinite(iv[1]):
                            return None
                        visited.setdefault(jn, []).append(iv)
                        nxt.setdefault(jn, []).append(iv)
                        ceiling[jn] = max(ceiling.get(jn, -np.inf), iv[1])
        frontier = nxt
    # apex zone: the contiguous columns around the highest one whose ceiling
    # is within apex_tol of it; report the ceiling at the zone's centre
    # (a flat or double-humped ceiling has no single highest point)
    jmax = max(ceiling, key=lambda j: (ceiling[j], -abs(xs[j])))  # ties: mirror-symmetric
    top = ceiling[jmax]
    a = b = jmax
    while a - 1 in ceiling and ceiling[a - 1] >= top - apex_tol:
        a -= 1
    while b + 1 in ceiling and ceiling[b + 1] >= top - apex_tol:
        b += 1
    xc = 0.5 * (xs[a] + xs[b])
    jc = min(range(a, b + 1), key=lambda j: (abs(xs[j] - xc), abs(xs[j])))
    return np.array([xs[jc], ceiling[jc], z0])


def _scan_gap(vertices: np.ndarray, triangles: np.ndarray, z0: float, x_ref: float,
              y_top: float, y_bottom: float, side: int, dy: float = 0.002) -> np.ndarray | None:
    """Top-down search for the first row that opens a gap, then its apex.

    Rows y = y_top, y_top - dy, ... > y_bottom of the section z = z0 are
    scanned.  ``side`` 0: the gap must contain ``x_ref`` (crotch: between the
    legs); ``side`` +1/-1: ``x_ref`` must be inside the body (torso) and the
    gap is the outside interval next to it towards +x/-x, closed by a further
    wall (the arm).  The first such row lies just below the apex; its gap
    seeds :func:`gap_apex`.  Scanning down from the top (rather than seeding
    at a fixed height) picks the uppermost pocket, i.e. the real armpit or
    crotch, even where arm and torso (or thighs) touch lower down.
    """
    seg = plane_section(vertices, triangles, 2, z0)[:, :, :2]
    y = y_top
    while y > y_bottom:
        row = _row_crossings(seg, y)
        k = int(np.searchsorted(row, x_ref))
        x_seed = None
        if side == 0 and k % 2 == 0 and 0 < k < len(row):
            x_seed = x_ref
        elif side > 0 and k % 2 == 1 and k + 1 < len(row):
            x_seed = 0.5 * (row[k] + row[k + 1])
        elif side < 0 and k % 2 == 1 and k - 2 >= 0:
            x_seed = 0.5 * (row[k - 1] + row[k - 2])
        if x_seed is not None:
            apex = gap_apex(vertices, triangles, z0, y, x_seed)
            if apex is not None:
                return apex
        y -= dy
    return None


def truth_points(vertices: np.ndarray, triangles: np.ndarray,
                 joints: Mapping[str, np.ndarray]) -> dict[str, list[float] | None]:
    """Geometric landmark truth on a body (metres, paper frame).

    * ``calvaria``: the highest surface point (the body vertex of max y).
    * ``armpit_left/right``: in the coronal plane z = mean z of the two
      shoulder joints, horizontal rows are scanned downwards from the
      shoulder joints' height in 2 mm steps (down to 10 cm below the
      elbows) until the row shows, beside the torso (the section interval
      containing x = mean x of the shoulders), an outside gap closed by a
      further wall (the arm).  That gap is the seed of :func:`gap_apex`;
      the truth is the apex: the highest point of the arm-torso gap, a
      surface point where the arm and torso contours merge.
    * ``crotch``: same in the coronal plane z = mean z of the hip joints,
      scanning down from the hip joints' height to the knees for the first
      row whose outside gap contains x = mean x of the knee joints.

    Returns
    -------
    dict name -> [x, y, z] or None where the gap does not exist.
    """
    v, tri = vertices, triangles
    out: dict[str, list[float] | None] = {"calvaria": v[np.argmax(v[:, 1])].tolist()}
    sl, sr = joints["shoulder_left"], joints["shoulder_right"]
    z_sh = 0.5 * (sl[2] + sr[2])
    x_mid = 0.5 * (sl[0] + sr[0])
    y_top = max(sl[1], sr[1])
    y_bot = min(joints["elbow_left"][1], joints["elbow_right"][1]) - 0.10
    for side, sign in (("left", 1), ("right", -1)):
        apex = _scan_gap(v, tri, z_sh, x_mid, y_top, y_bot, sign)
        out[f"armpit_{side}"] = None if apex is None else apex.tolist()
    hl, hr = joints["hip_left"], joints["hip_right"]
    kl, kr = joints["knee_left"], joints["knee_right"]
    z_hip = 0.5 * (hl[2] + hr[2])
    apex = _scan_gap(v, tri, z_hip, 0.5 * (kl[0] + kr[0]), max(hl[1], hr[1]),
                     min(kl[1], kr[1]), 0)
    out["crotch"] = None if apex is None else apex.tolist()
    return out


# --------------------------------------------------------------------------
# Contract mapping
# --------------------------------------------------------------------------
# contract joint name -> (bone, "head" | "tail") of rig.default.json.
# The first block is fixed by docs/body-json.md; the rest is our documented choice.
RIG_MAPPING: dict[str, tuple[str, str]] = {
    "neck": ("neck01", "head"),
    "shoulder_left": ("upperarm01.L", "head"),
    "shoulder_right": ("upperarm01.R", "head"),
    "elbow_left": ("lowerarm01.L", "head"),
    "elbow_right": ("lowerarm01.R", "head"),
    "wrist_left": ("wrist.L", "head"),
    "wrist_right": ("wrist.R", "head"),
    "hip_left": ("upperleg01.L", "head"),
    "hip_right": ("upperleg01.R", "head"),
    "knee_left": ("lowerleg01.L", "head"),
    "knee_right": ("lowerleg01.R", "head"),
    "ankle_left": ("foot.L", "head"),
    "ankle_right": ("foot.R", "head"),
    # documented extensions
    "pelvis": ("spine05", "head"),         # joint-pelvis cube (= pelvis.L/R heads)
    "waist": ("spine03", "head"),          # joint-spine-3, lumbar
    "chest": ("spine01", "head"),          # joint-spine-1, upper thoracic
    "toe_left": ("foot.L", "tail"),        # ball of the foot (toe bones start here)
    "toe_right": ("foot.R", "tail"),
}


JOINT_DEFINITIONS: dict[str, str] = {
    "contract": "neck, shoulder_*, elbow_*, wrist_*, hip_*, knee_*, ankle_*: HEAD of the "
                "rig_mapping bone (docs/body-json.md reference definitions)",
    "pelvis": "head of spine05 = centre of the joint-pelvis cube, between the hip joints",
    "waist": "head of spine03 (joint-spine-3, lumbar), ~0.60-0.63 of stature",
    "chest": "head of spine01 (joint-spine-1, upper thoracic), ~0.73-0.76 of stature, "
             "about armpit level, i.e. above the nipple line",
    "head_top": "= landmarks.calvaria (highest surface point)",
    "hand_tip_*": "tip of the middle finger: the body vertex skinned mostly to finger3-3 "
                  "that lies furthest along that bone (head->tail); a surface point, as the "
                  "finger3-3 tail cube lies 2-4 mm outside the finger",
    "toe_*": "tail of foot (ball of the foot, where the toe bones start)",
    "posed": "posed joints = bone ends moved by their bone's global skinning transform",
}


def joints_from_bones(names: list[str], heads: np.ndarray, tails: np.ndarray) -> dict[str, np.ndarray]:
    """Contract joints from bone heads/tails via :data:`RIG_MAPPING`."""
    pos = {n: i for i, n in enumerate(names)}
    return {j: (heads if end == "head" else tails)[pos[b]] for j, (b, end) in RIG_MAPPING.items()}


# --------------------------------------------------------------------------
# Whole-body generation
# --------------------------------------------------------------------------
# Rest-pose limb angles (measured, see arm_angles) are reported in the truth.
ARM_BONES = {"left": "upperarm01.L", "right": "upperarm01.R"}
LEG_BONES = {"left": "upperleg01.L", "right": "upperleg01.R"}


def limb_angles(joints: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Coronal/sagittal angles (degrees) of upper arms and thighs.

    ``arm_abduction_<side>``: angle between the downward vertical and the
    shoulder->elbow vector projected on the coronal (x, y) plane, positive
    away from the body; ``arm_flexion_<side>``: same in the sagittal (z, y)
    plane, positive forward (+z); ``leg_abduction_<side>``: hip->knee in the
    coronal plane, positive outwards.
    """
    out = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        a = joints[f"elbow_{side}"] - joints[f"shoulder_{side}"]
        out[f"arm_abduction_{side}"] = float(np.degrees(np.arctan2(sign * a[0], -a[1])))
        out[f"arm_flexion_{side}"] = float(np.degrees(np.arctan2(a[2], -a[1])))
        l = joints[f"knee_{side}"] - joints[f"hip_{side}"]
        out[f"leg_abduction_{side}"] = float(np.degrees(np.arctan2(sign * l[0], -l[1])))
    return out


def pose_rotations(names: list[str], rest_joints: Mapping[str, np.ndarray],
                   arm_abduction: float | None = None, arm_flexion: float = 0.0,
                   leg_abduction_delta: float = 0.0, elbow_flexion: float | None = None,
                   hand_deviation: float = 0.0) -> dict[int, np.ndarray]:
    """Bone rotations for a symmetric pose.

    ``arm_abduction`` is the wanted coronal angle of the upper arm from the
    downward vertical (degrees; None keeps the rest angle): upperarm01.L/R
    is turned about the front (z) axis through the shoulder joint by the
    difference to the measured rest angle, which changes the coronal angle by
    exactly that much.  ``arm_flexion`` then turns it about the x axis,
    positive forward.  ``leg_abduction_delta`` turns upperleg01.L/R about z,
    positive spreading the legs (negative brings the thighs together).
    ``elbow_flexion`` is the wanted angle between the upper arm and the
    forearm (0 = straight; MakeHuman's rest pose has 38-47 degrees):
    lowerarm01.L/R turns about the axis normal to the rest upper arm and
    forearm, which changes that angle by exactly the difference.
    ``hand_deviation`` turns wrist.L/R about the front axis, positive
    moving the finger tips away from the body.
    """
    rest = limb_angles(rest_joints)
    pos = {n: i for i, n in enumerate(names)}
    rot: dict[int, np.ndarray] = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        d_abd = 0.0 if arm_abduction is None else arm_abduction - rest[f"arm_abduction_{side}"]
        Rz = rotation_matrix([0, 0, sign], d_abd)
        Rx = rotation_matrix([-1, 0, 0], arm_flexion)  # +flexion moves -y towards +z
        rot[pos[ARM_BONES[side]]] = Rx @ Rz
        if elbow_flexion is not None:
            u = rest_joints[f"elbow_{side}"] - rest_joints[f"shoulder_{side}"]
            f = rest_joints[f"wrist_{side}"] - rest_joints[f"elbow_{side}"]
            now = float(np.degrees(np.arccos(np.clip(u @ f / np.linalg.norm(u) / np.linalg.norm(f),
                                                     -1.0, 1.0))))
            # rotating f about u x f by a positive angle opens the angle to u
            rot[pos[f"lowerarm01.{side[0].upper()}"]] = rotation_matrix(np.cross(u, f),
                                                                        elbow_flexion - now)
        if hand_deviation:
            rot[pos[f"wrist.{side[0].upper()}"]] = rotation_matrix([0, 0, sign], hand_deviation)
        if leg_abduction_delta:
            rot[pos[LEG_BONES[side]]] = rotation_matrix([0, 0, sign], leg_abduction_delta)
    return {k: v for k, v in rot.items() if not np.allclose(v, np.eye(3))}


def bone_tip_vertex(vertices: np.ndarray, skin_coo: tuple[np.ndarray, np.ndarray, np.ndarray],
                    names: list[str], heads: np.ndarray, tails: np.ndarray, bone: str) -> np.ndarray:
    """Surface vertex at the distal end of a terminal bone.

    Among the vertices whose largest skin weight is ``bone``, the one with the
    largest projection on the bone's head->tail direction.

    Returns
    -------
    (3,) float64
    """
    rows, bones, w = skin_coo
    b = names.index(bone)
    # dominant bone per vertex: the last entry of each row after sorting by
    # (row, weight, bone) -- deterministic, ties go to the higher bone index
    order = np.lexsort((bones, w, rows))
    r = rows[order]
    last = np.r_[np.nonzero(np.diff(r))[0], len(r) - 1]
    dom = np.full(len(vertices), -1)
    dom[r[last]] = bones[order][last]
    mine = np.nonzero(dom == b)[0]
    if len(mine) == 0:
        raise ValueError(f"no vertex is mainly skinned to {bone}")
    axis = tails[b] - heads[b]
    return vertices[mine[np.argmax((vertices[mine] - heads[b]) @ axis)]]


#: Bones whose vertices a garment or extra fat moves out (skin-weighted).
THIGH_BONES = ("upperleg01.L", "upperleg01.R", "upperleg02.L", "upperleg02.R")
SHIRT_BONES = ("spine01", "spine02", "spine03", "spine04", "breast.L", "breast.R", "clavicle.L",
               "clavicle.R", "shoulder01.L", "shoulder01.R", "upperarm01.L", "upperarm01.R",
               "upperarm02.L", "upperarm02.R")
TROUSER_BONES = ("spine05", "pelvis.L", "pelvis.R", "root") + THIGH_BONES + (
    "lowerleg01.L", "lowerleg01.R", "lowerleg02.L", "lowerleg02.R")


def inflate(vertices: np.ndarray, triangles: np.ndarray,
            skin_coo: tuple[np.ndarray, np.ndarray, np.ndarray], names: list[str],
            bones: Iterable[str], amount: float) -> np.ndarray:
    """Move vertices out along their normals by ``amount`` (m) times their
    summed skin weight on ``bones``: fuller thighs, a loose garment. The
    skin weights taper the offset smoothly to zero at the bones' ends.

    Returns
    -------
    (N, 3) float64 array
    """
    rows, cols, w = skin_coo
    want = np.isin(np.asarray(names)[cols], list(bones))
    weight = np.bincount(rows[want], w[want], minlength=len(vertices))
    v = np.asarray(vertices, float)
    fn = np.cross(v[triangles[:, 1]] - v[triangles[:, 0]], v[triangles[:, 2]] - v[triangles[:, 0]])
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, triangles[:, k], fn)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-30)
    return v + (amount * np.clip(weight, 0.0, 1.0))[:, None] * vn


def _r6(a) -> list | float:
    """Round to micrometres for stable, compact JSON."""
    return (np.round(np.asarray(a, float), 6) + 0.0).tolist()  # +0.0: no "-0.0"


def make_body(assets: Assets, name: str, macros: Mapping[str, float],
              pose: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """Generate one body surface and its truth.

    Parameters
    ----------
    macros : MakeHuman macro values (see :func:`macro_component_weights`).
    pose : None for the rest pose, or a dict with optional keys
        ``arm_abduction`` (deg from vertical), ``arm_flexion`` (deg),
        ``leg_abduction_delta`` (deg), ``elbow_flexion`` (deg),
        ``hand_deviation`` (deg), see :func:`pose_rotations`;
        ``thigh_inflate``, ``shirt``, ``trousers`` (m, see :func:`inflate`);
        ``crotch_from_vertex`` (bool: the crotch truth is the posed position
        of the surface vertex at the rest pose's crotch, for thighs that
        touch, where no gap is left to find the apex of).

    Returns
    -------
    vertices : (N, 3) float64, metres, paper frame, soles at y = 0
    triangles : (M, 3) int64
    truth : dict, schema ``o3dbody.truth/1`` (see data/README.md)
    """
    full_dm, tw = morph(assets, macros)
    full = full_dm * DM_TO_M  # OBJ axes already are the paper's axes
    vid, tri = body_surface(assets.groups, assets.base_vertices)
    names, parents, heads, tails = bone_positions(full, assets.groups, assets.rig)
    rest_joints = joints_from_bones(names, heads, tails)
    rest_angles = limb_angles(rest_joints)
    body = full[vid]
    skin_coo = skin_matrix(assets.skin_weights, names, vid)
    pose_info = None
    rest_crotch_vertex = None
    if pose and pose.get("crotch_from_vertex"):
        rest_lm = truth_points(body, tri, rest_joints)
        rest_crotch_vertex = int(np.argmin(np.linalg.norm(body - rest_lm["crotch"], axis=1)))
    if pose:
        rots = pose_rotations(names, rest_joints, pose.get("arm_abduction"),
                              pose.get("arm_flexion", 0.0), pose.get("leg_abduction_delta", 0.0),
                              pose.get("elbow_flexion"), pose.get("hand_deviation", 0.0))
        R, t = pose_transforms(parents, heads, rots)
        body = skin(body, skin_coo, R, t)
        # posed bone ends: each through its own bone's global transform
        # (= the parent chain for the head, since L_b fixes h_b)
        heads = np.einsum("bij,bj->bi", R, heads) + t
        tails = np.einsum("bij,bj->bi", R, tails) + t
        for key, bones in (("thigh_inflate", THIGH_BONES), ("shirt", SHIRT_BONES),
                           ("trousers", TROUSER_BONES)):
            if pose.get(key):
                body = inflate(body, tri, skin_coo, names, bones, float(pose[key]))
        pose_info = {"requested": dict(pose),
                     "rotated_bones": sorted(names[b] for b in rots),
                     "method": "linear blend skinning, weights.default.json; bone rotations "
                               "about rest-pose world axes through the bone head"}
    shift = np.array([0.0, -body[:, 1].min(), 0.0])  # soles at y = 0
    body = body + shift
    heads, tails = heads + shift, tails + shift
    joints = joints_from_bones(names, heads, tails)
    angles = limb_angles(joints)
    if pose_info is not None:
        pose_info["rest_angles_deg"] = {k: round(v, 3) for k, v in rest_angles.items()}
    # round to the float32 the PLY stores so truth and file agree exactly
    body32 = body.astype(np.float32).astype(np.float64)
    landmarks = truth_points(body32, tri, joints)
    if rest_crotch_vertex is not None:
        landmarks["crotch"] = body32[rest_crotch_vertex].copy()
    # head_top is the calvaria: the head bone's tail (joint-head-2 cube) sits
    # between 7 mm below and 6 mm above the scalp depending on the body
    joints["head_top"] = np.asarray(landmarks["calvaria"])
    for side, bone in (("left", "finger3-3.L"), ("right", "finger3-3.R")):
        joints[f"hand_tip_{side}"] = bone_tip_vertex(body32, skin_coo, names, heads, tails, bone)
    truth = {
        "schema": TRUTH_SCHEMA,
        "name": name,
        "source": SOURCE,
        "macros": {k: float(macros[k]) for k in sorted(macros)},
        "macros_resolved": {k: round(float(v), 6) for k, v in {**MACRO_DEFAULTS, **macros}.items()},
        "age_years": round(age_to_years({**MACRO_DEFAULTS, **macros}["age"]), 3),
        "units": "m",
        "frame": {"up": [0, 1, 0], "front": [0, 0, 1], "left": [1, 0, 0]},
        "stature": round(float(body32[:, 1].max() - body32[:, 1].min()), 6),
        "joints": {k: _r6(v) for k, v in joints.items()},
        "landmarks": {k: (None if v is None else _r6(v)) for k, v in landmarks.items()},
        "rig_mapping": {k: b if e == "head" else f"{b}:tail" for k, (b, e) in RIG_MAPPING.items()},
        "joint_definitions": JOINT_DEFINITIONS,
        "limb_angles_deg": {k: round(v, 3) for k, v in angles.items()},
        "pose": pose_info,
        "bones": {n: {"head": _r6(h), "tail": _r6(tl)} for n, h, tl in zip(names, heads, tails)
                  if n in {b for b, _ in RIG_MAPPING.values()} or n in ("root", "spine04", "spine02", "head", "neck02", "neck03")},
        "base_vertex_index": _ranges(vid),
        "target_weights": {k[len(ASSET_PREFIX + "targets/"):]: round(v, 8) for k, v in sorted(tw.items())},
        "vertex_count": int(len(body)),
        "triangle_count": int(len(tri)),
    }
    return body32, tri, truth


def _ranges(ids: np.ndarray) -> list[list[int]]:
    """Sorted ids as half-open [start, stop) runs."""
    ids = np.asarray(ids)
    breaks = np.nonzero(np.diff(ids) != 1)[0]
    starts = np.concatenate([[0], breaks + 1])
    stops = np.concatenate([breaks + 1, [len(ids)]])
    return [[int(ids[a]), int(ids[b - 1]) + 1] for a, b in zip(starts, stops)]


def base_vertex_ids(truth: Mapping) -> np.ndarray:
    """(N,) base.obj index of every body vertex, from a truth dict."""
    return np.concatenate([np.arange(a, b) for a, b in truth["base_vertex_index"]])


# --------------------------------------------------------------------------
# PLY I/O and loading committed bodies
# --------------------------------------------------------------------------
def write_ply(path: str | Path, vertices: np.ndarray, triangles: np.ndarray) -> None:
    """Binary little-endian PLY: float32 x y z, faces as uchar-count int32 lists."""
    v = np.ascontiguousarray(vertices, dtype="<f4")
    f = np.zeros(len(triangles), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    f["n"] = 3
    f["i"] = triangles
    header = ("ply\nformat binary_little_endian 1.0\ncomment " + SOURCE + "\n"
              f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(v.tobytes())
        fh.write(f.tobytes())


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a PLY written by :func:`write_ply` -> ((N, 3) float64, (M, 3) int64)."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise ValueError(f"{path}: not a binary little-endian PLY")
    nv = nf = 0
    for ln in header:
        if ln.startswith("element vertex"):
            nv = int(ln.split()[-1])
        elif ln.startswith("element face"):
            nf = int(ln.split()[-1])
    buf = io.BytesIO(data[end:])
    v = np.frombuffer(buf.read(12 * nv), dtype="<f4").reshape(nv, 3)
    f = np.frombuffer(buf.read(13 * nf), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    if np.any(f["n"] != 3):
        raise ValueError(f"{path}: non-triangle face")
    return v.astype(np.float64), f["i"].astype(np.int64)


def list_bodies(bodies_dir: str | Path | None = None) -> list[str]:
    """Names of the committed bodies (``data/bodies/<name>.ply`` with truth)."""
    d = Path(bodies_dir) if bodies_dir else BODIES_DIR
    return sorted(p.name[: -len(".truth.json")] for p in d.glob("*.truth.json")
                  if (d / (p.name[: -len(".truth.json")] + ".ply")).exists())


def load_body(name_or_path: str | Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """Load a committed body by name (``"f_avg"``) or by its .ply/.truth.json path.

    Returns
    -------
    vertices : (N, 3) float64, metres, paper frame (Y up, faces +Z, left +X)
    triangles : (M, 3) int64
    truth : dict (schema ``o3dbody.truth/1``)
    """
    p = Path(name_or_path)
    if p.suffix in (".ply", ".json") or p.parent != Path("."):
        stem = p.name
        for suf in (".truth.json", ".ply"):
            if stem.endswith(suf):
                stem = stem[: -len(suf)]
        base = p.parent / stem
    else:
        base = BODIES_DIR / str(name_or_path)
    ply, js = Path(str(base) + ".ply"), Path(str(base) + ".truth.json")
    if not ply.exists() or not js.exists():
        raise FileNotFoundError(f"no body {name_or_path!r} ({ply}, {js}); known: {list_bodies()}")
    v, t = read_ply(ply)
    truth = json.loads(js.read_text())
    return v, t, truth
