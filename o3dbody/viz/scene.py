"""The scene of one body as named layers, shown in the Open3D visualiser or
rendered to an image without a display.

The scene is pure data: :func:`load_scene` builds a frozen :class:`Scene`
of seven named layers (raw input, cleaned points coloured by body part,
landmark spheres coloured by class, green joint spheres, bone lines, the
sweep's wire frame and the sweep surface), every geometry in the input's
own frame and units, sizes derived from the body's height. Two front ends
draw it:

- :func:`o3dbody.viz.window.show`: an interactive window (``o3dbody
  view``), keys 1..7 toggle the layers (:data:`KEYS`);
- :func:`o3dbody.viz.offscreen.render_image`: an RGB array (``o3dbody
  render --png``), drawn offscreen on the CPU.

Colours are fixed (:data:`PART_COLOURS`, :data:`CLASS_COLOURS`,
:data:`JOINT_COLOUR` ...) so images of different bodies compare directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ReadError
from ..geometry.vectors import as_unit
from ..io.bundle import BODY_JSON, read_bundle
from ..landmarks.model import PARTS

__all__ = [
    "LAYERS", "KEYS", "TITLES", "DEFAULT_LAYERS", "VIEWS", "PART_COLOURS", "CLASS_COLOURS",
    "JOINT_COLOUR", "BONE_COLOUR", "BACKGROUND", "Layer", "Scene", "load_scene",
    "scene_from_result", "scene_from_outputs", "parse_layers", "part_colours",
]

#: Layer names, in key order (key 1 toggles ``raw`` ... key 7 ``sweep``).
LAYERS = ("raw", "clean", "landmarks", "joints", "bones", "wireframe", "sweep")


#: Key -> layer name.
KEYS = {str(i + 1): name for i, name in enumerate(LAYERS)}


#: What a layer shows (for the key map and the docs).
TITLES = {
    "raw": "raw input (grey)",
    "clean": "cleaned points coloured by body part",
    "landmarks": "landmarks (class I red, II blue, III magenta)",
    "joints": "skeleton joints (green spheres)",
    "bones": "bones (dark lines)",
    "wireframe": "wire frame (sweep cross-sections)",
    "sweep": "sweep surface",
}


#: Layers shown at start. The raw input would hide the cleaned points and the
#: sweep surface would hide everything inside it: both start hidden.
DEFAULT_LAYERS = ("clean", "landmarks", "joints", "bones", "wireframe")


#: Camera presets of :func:`camera`.
VIEWS = ("front", "side", "back", "top")


#: RGB in [0, 1] per part label (:data:`o3dbody.landmarks.PARTS`).
PART_COLOURS = {PARTS[name]: rgb for name, rgb in (
    ("unassigned", (0.62, 0.62, 0.62)),
    ("head", (0.97, 0.90, 0.45)),
    ("torso", (0.55, 0.70, 0.92)),
    ("arm_left", (0.95, 0.55, 0.45)),
    ("arm_right", (0.98, 0.62, 0.20)),
    ("leg_left", (0.62, 0.50, 0.88)),
    ("leg_right", (0.40, 0.78, 0.74)),
)}
CLASS_COLOURS = {"I": (0.86, 0.06, 0.06), "II": (0.08, 0.25, 0.95), "III": (0.80, 0.05, 0.80)}


JOINT_COLOUR = (0.05, 0.80, 0.10)


BONE_COLOUR = (0.12, 0.12, 0.12)


RAW_COLOUR = (0.55, 0.55, 0.55)


WIRE_COLOUR = (0.10, 0.35, 0.45)


SWEEP_COLOUR = (0.80, 0.78, 0.74)


BACKGROUND = (1.0, 1.0, 1.0)


#: Sizes as fractions of the body's height (units vary: m, cm, mm).
LANDMARK_RADIUS = 0.010


JOINT_RADIUS = 0.013


BONE_RADIUS = 0.0040


WIRE_RADIUS = 0.0012


#: The raw layer is thinned to at most this many points for display.
MAX_RAW_POINTS = 400_000


#: Vertical field of view of the camera, degrees.
FOV_DEG = 30.0


@dataclass(frozen=True)
class Layer:
    """One toggleable part of the scene.

    Attributes
    ----------
    name : str
        One of :data:`LAYERS`.
    key : str
        The key that toggles it in the viewer ('1' .. '7').
    title : str
        What it shows.
    geometries : tuple of open3d.geometry.Geometry3D
        Legacy Open3D geometries, input frame and units; empty when the layer
        is not available (e.g. no sweep yet).
    count : int
        Items in it: points (raw, clean), spheres (landmarks, joints), lines
        (bones, wireframe), triangles (sweep or raw mesh).
    visible : bool
        Shown at start.
    """

    name: str
    key: str
    title: str
    geometries: tuple = ()
    count: int = 0
    visible: bool = False

    @property
    def empty(self) -> bool:
        return not self.geometries


@dataclass(frozen=True, eq=False)
class Scene:
    """A body's layers and the frame to look at them in.

    Attributes
    ----------
    layers : tuple of Layer
        Always the seven of :data:`LAYERS`, in that order.
    up, front, left : (3,) float64 arrays
        Subject frame in input coordinates (body.json's ``frame``).
    units : str
        Input units ('m', 'cm', 'mm').
    height : float
        The body's extent along ``up``, input units: every size derives from it.
    centre : (3,) float64 array
        Centre of the body's bounding box, input frame.
    source : str
        The output folder or input file the scene came from.
    notes : tuple of str
        Why a layer is missing, when that is not obvious (e.g. the raw input
        file has moved).
    """

    layers: tuple
    up: np.ndarray
    front: np.ndarray
    left: np.ndarray
    units: str
    height: float
    centre: np.ndarray
    source: str
    notes: tuple = field(default_factory=tuple)

    def layer(self, name: str) -> Layer:
        for lay in self.layers:
            if lay.name == name:
                return lay
        raise KeyError(f"no layer {name!r}; layers are {', '.join(LAYERS)}")

    @property
    def available(self) -> tuple:
        """Names of the non-empty layers."""
        return tuple(lay.name for lay in self.layers if not lay.empty)


def o3d_module():
    import open3d as o3d

    return o3d


def _vec3(a):
    return o3d_module().utility.Vector3dVector(np.ascontiguousarray(a, np.float64).reshape(-1, 3))


def _spheres(centres: np.ndarray, radius: float, colours: np.ndarray, resolution: int = 10):
    """All spheres as one triangle mesh.

    Parameters
    ----------
    centres : (M, 3) float array
    radius : float
    colours : (M, 3) float array in [0, 1]
    """
    o3d = o3d_module()
    base = o3d.geometry.TriangleMesh.create_sphere(1.0, resolution)
    v = np.asarray(base.vertices)
    t = np.asarray(base.triangles)
    m = len(centres)
    mesh = o3d.geometry.TriangleMesh()
    if m == 0:
        return mesh
    mesh.vertices = _vec3(np.asarray(centres, float)[:, None, :] + radius * v[None])
    mesh.triangles = o3d.utility.Vector3iVector(
        (t[None] + (np.arange(m) * len(v))[:, None, None]).reshape(-1, 3).astype(np.int32))
    mesh.vertex_normals = _vec3(np.tile(v, (m, 1)))
    mesh.vertex_colors = _vec3(np.repeat(np.asarray(colours, float), len(v), axis=0))
    return mesh


def _tubes(points: np.ndarray, edges: np.ndarray, radius: float, colour, sides: int = 8):
    """Line segments as open cylinders in one triangle mesh, so they stay
    visible at any image size (OpenGL core profiles draw 1-pixel lines).

    Parameters
    ----------
    points : (N, 3) float array
    edges : (E, 2) int array of indices into ``points``
    """
    o3d = o3d_module()
    mesh = o3d.geometry.TriangleMesh()
    points = np.asarray(points, float)
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    if len(edges) == 0:
        return mesh
    a, b = points[edges[:, 0]], points[edges[:, 1]]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    keep = length > 1e-12 * max(1.0, float(np.abs(points).max()))
    a, b, d, length = a[keep], b[keep], d[keep], length[keep]
    if len(a) == 0:
        return mesh
    w = d / length[:, None]
    helper = np.where(np.abs(w[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(w, u)
    ang = 2 * np.pi * np.arange(sides) / sides
    ring = np.cos(ang)[None, :, None] * u[:, None] + np.sin(ang)[None, :, None] * v[:, None]
    verts = np.concatenate([a[:, None] + radius * ring, b[:, None] + radius * ring], axis=1)
    s0 = np.arange(sides)
    s1 = (s0 + 1) % sides
    quad = np.concatenate([np.stack([s0, s1, sides + s1], 1), np.stack([s0, sides + s1, sides + s0], 1)])
    tris = quad[None] + (np.arange(len(a)) * 2 * sides)[:, None, None]
    mesh.vertices = _vec3(verts)
    mesh.triangles = o3d.utility.Vector3iVector(tris.reshape(-1, 3).astype(np.int32))
    mesh.vertex_normals = _vec3(np.concatenate([ring, ring], axis=1))
    mesh.paint_uniform_color(list(colour))
    return mesh


def _line_set(points: np.ndarray, edges: np.ndarray, colour):
    o3d = o3d_module()
    ls = o3d.geometry.LineSet(_vec3(points), o3d.utility.Vector2iVector(
        np.asarray(edges, np.int32).reshape(-1, 2)))
    if len(ls.lines):
        ls.paint_uniform_color(list(colour))
    return ls


def _cloud(points: np.ndarray, normals: np.ndarray | None, colours: np.ndarray):
    o3d = o3d_module()
    pc = o3d.geometry.PointCloud(_vec3(points))
    if normals is not None and len(normals) == len(points):
        pc.normals = _vec3(normals)
    pc.colors = _vec3(colours)
    return pc


def part_colours(parts: np.ndarray) -> np.ndarray:
    """(N,) part labels -> (N, 3) RGB in [0, 1] (:data:`PART_COLOURS`;
    unknown labels are grey)."""
    parts = np.asarray(parts).reshape(-1)
    out = np.tile(np.array(PART_COLOURS[-1]), (len(parts), 1))
    for label, col in PART_COLOURS.items():
        out[parts == label] = col
    return out


def _layer(name: str, geometries=(), count: int = 0, visible: bool | None = None) -> Layer:
    geometries = tuple(g for g in geometries if not _is_empty(g))
    if visible is None:
        visible = name in DEFAULT_LAYERS
    return Layer(name=name, key=str(LAYERS.index(name) + 1), title=TITLES[name],
                 geometries=geometries, count=int(count) if geometries else 0, visible=visible)


def _is_empty(g) -> bool:
    o3d = o3d_module()
    if isinstance(g, o3d.geometry.TriangleMesh):
        return len(g.triangles) == 0
    if isinstance(g, o3d.geometry.LineSet):
        return len(g.lines) == 0
    if isinstance(g, o3d.geometry.PointCloud):
        return len(g.points) == 0
    return g is None


def raw_layer(vertices: np.ndarray, triangles: np.ndarray | None = None,
              normals: np.ndarray | None = None, max_points: int = MAX_RAW_POINTS) -> Layer:
    """The input as read: a grey mesh, or a grey cloud thinned to
    ``max_points`` (every k-th point)."""
    o3d = o3d_module()
    v = np.asarray(vertices, float)
    if triangles is not None and len(triangles):
        mesh = o3d.geometry.TriangleMesh(_vec3(v), o3d.utility.Vector3iVector(
            np.asarray(triangles, np.int32)))
        mesh.compute_vertex_normals()
        mesh.paint_uniform_color(list(RAW_COLOUR))
        return _layer("raw", (mesh,), len(mesh.triangles))
    step = max(1, -(-len(v) // max_points))
    pts = v[::step]
    nrm = None if normals is None else np.asarray(normals, float)[::step]
    return _layer("raw", (_cloud(pts, nrm, np.tile(RAW_COLOUR, (len(pts), 1))),), len(pts))


def clean_layer(points: np.ndarray, normals: np.ndarray | None, parts: np.ndarray | None) -> Layer:
    """Cleaned body points coloured by part label (grey where unassigned)."""
    pts = np.asarray(points, float).reshape(-1, 3)
    labels = np.full(len(pts), -1) if parts is None else np.asarray(parts).reshape(-1)
    if len(labels) != len(pts):
        labels = np.full(len(pts), -1)
    return _layer("clean", (_cloud(pts, normals, part_colours(labels)),), len(pts))


def landmark_layer(landmarks: dict, radius: float) -> Layer:
    """Spheres at the landmarks coloured by class.

    Parameters
    ----------
    landmarks : dict of name -> {"position": (3,), "class": 'I'|'II'|'III'}
        body.json's ``landmarks``.
    """
    pos, col = [], []
    for lm in landmarks.values():
        p = lm.get("position") if isinstance(lm, dict) else None
        if p is None or len(p) != 3 or not np.all(np.isfinite(np.asarray(p, float))):
            continue
        pos.append(p)
        col.append(CLASS_COLOURS.get(str(lm.get("class")), (0.3, 0.3, 0.3)))
    pos = np.asarray(pos, float).reshape(-1, 3)
    return _layer("landmarks", (_spheres(pos, radius, np.asarray(col).reshape(-1, 3)),), len(pos))


def _finite_joints(joints: dict) -> dict:
    return {k: np.asarray(v, float) for k, v in joints.items()
            if v is not None and len(v) == 3 and np.all(np.isfinite(np.asarray(v, float)))}


def joint_layer(joints: dict, radius: float) -> Layer:
    """Green spheres at the joints (body.json's ``joints``: name -> (3,))."""
    pos = np.asarray(list(_finite_joints(joints).values()), float).reshape(-1, 3)
    return _layer("joints", (_spheres(pos, radius, np.tile(JOINT_COLOUR, (len(pos), 1))),),
                  len(pos))


def bone_layer(joints: dict, bones: list, radius: float) -> Layer:
    """Bones (parent, child joint names) as lines, drawn as thin tubes."""
    jts = _finite_joints(joints)
    names = list(jts)
    edges = [(names.index(a), names.index(b)) for a, b in bones if a in jts and b in jts]
    pts = np.asarray([jts[n] for n in names], float).reshape(-1, 3)
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    return _layer("bones", (_line_set(pts, edges, BONE_COLOUR), _tubes(pts, edges, radius, BONE_COLOUR)),
                  len(edges))


def wireframe_layer(points: np.ndarray, edges: np.ndarray, radius: float) -> Layer:
    """The sweep's cross-sections (a line set), drawn as thin tubes."""
    pts = np.asarray(points, float).reshape(-1, 3)
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    return _layer("wireframe", (_line_set(pts, edges, WIRE_COLOUR),
                                _tubes(pts, edges, radius, WIRE_COLOUR, sides=6)), len(edges))


def sweep_layer(vertices: np.ndarray, triangles: np.ndarray,
                colours: np.ndarray | None = None) -> Layer:
    """The sweep surface, shaded (its own vertex colours when it has them)."""
    o3d = o3d_module()
    mesh = o3d.geometry.TriangleMesh(_vec3(vertices), o3d.utility.Vector3iVector(
        np.asarray(triangles, np.int32).reshape(-1, 3)))
    mesh.compute_vertex_normals()
    if colours is not None and len(colours) == len(vertices):
        mesh.vertex_colors = _vec3(colours)
    else:
        mesh.paint_uniform_color(list(SWEEP_COLOUR))
    return _layer("sweep", (mesh,), len(mesh.triangles))


def _direction(v, default) -> np.ndarray:
    """A body.json direction as a unit vector, ``default`` when unusable."""
    try:
        return as_unit(v)
    except (TypeError, ValueError):
        return np.asarray(default, float)


def _extent(points: np.ndarray, up: np.ndarray) -> tuple[float, np.ndarray]:
    """Height along ``up`` and bounding-box centre of (N, 3) points."""
    if len(points) == 0:
        return 0.0, np.zeros(3)
    lo, hi = np.percentile(points, 0.1, axis=0), np.percentile(points, 99.9, axis=0)
    h = points @ up
    return float(h.max() - h.min()), (lo + hi) / 2


def _assemble(doc: dict, *, clean=None, raw=None, wire=None, sweep=None, source: str,
              notes=()) -> Scene:
    """Scene from a body.json document plus the arrays of its files.

    clean : (points, normals, parts) or None; raw : (vertices, triangles,
    normals) or None; wire : (points, edges) or None; sweep : (vertices,
    triangles, colours) or None.
    """
    frame = doc.get("frame") or {}
    up = _direction(frame.get("up"), (0, 0, 1))
    front = _direction(frame.get("front"), (0, -1, 0))
    left = _direction(frame.get("left"), np.cross(up, front))
    landmarks = doc.get("landmarks") or {}
    joints = doc.get("joints") or {}
    bones = [tuple(b) for b in (doc.get("bones") or []) if len(b) == 2]

    # The body's size: from the cleaned points, else whatever else there is.
    for pts in ((clean[0] if clean is not None else None),
                (np.asarray(list(_finite_joints(joints).values())) if joints else None),
                (raw[0] if raw is not None else None),
                (sweep[0] if sweep is not None else None)):
        if pts is not None and len(pts) > 1:
            height, centre = _extent(np.asarray(pts, float).reshape(-1, 3), up)
            if height > 0:
                break
    else:
        height, centre = 1.0, np.zeros(3)

    layers = {
        "raw": raw_layer(*raw) if raw is not None else _layer("raw"),
        "clean": clean_layer(*clean) if clean is not None else _layer("clean"),
        "landmarks": landmark_layer(landmarks, LANDMARK_RADIUS * height),
        "joints": joint_layer(joints, JOINT_RADIUS * height),
        "bones": bone_layer(joints, bones, BONE_RADIUS * height),
        "wireframe": (wireframe_layer(*wire, WIRE_RADIUS * height) if wire is not None
                      else _layer("wireframe")),
        "sweep": sweep_layer(*sweep) if sweep is not None else _layer("sweep"),
    }
    return Scene(layers=tuple(layers[n] for n in LAYERS), up=up, front=front, left=left,
                 units=str(doc.get("units", "")), height=float(height),
                 centre=np.asarray(centre, float), source=source, notes=tuple(notes))


def _read_raw(path, notes: list):
    from ..io.read import read_geometry

    try:
        g = read_geometry(path)
    except (ReadError, OSError, ValueError) as exc:
        notes.append(f"raw input not shown: {exc}")
        return None
    return g.vertices, g.triangles, g.normals


def scene_from_outputs(out_dir, *, with_raw: bool = True) -> Scene:
    """Scene of an ``o3dbody run`` output folder (body.json and its files,
    :func:`o3dbody.io.bundle.read_bundle`).

    Files that are absent (wireframe.ply and sweep.ply before those stages
    exist, the raw input when it has moved) leave their layer empty.
    """
    b = read_bundle(out_dir)
    notes = list(b.notes)
    raw = None
    if with_raw:
        ip = b.doc.get("input_path")
        if ip and Path(ip).is_file():
            raw = _read_raw(ip, notes)
        elif ip:
            notes.append(f"raw input '{ip}' not found; raw layer empty")
    return _assemble(b.doc, clean=b.clean, raw=raw, wire=b.wireframe, sweep=b.sweep,
                     source=str(b.path), notes=notes)


def _arrays_of(obj, a: str, b: str):
    """(obj.a, obj.b) as arrays when obj has them (duck typing for the
    sweep/wireframe results of later stages), else None."""
    if obj is None:
        return None
    if isinstance(obj, tuple) and len(obj) == 2:
        return np.asarray(obj[0]), np.asarray(obj[1])
    x, y = getattr(obj, a, None), getattr(obj, b, None)
    if x is None or y is None:
        return None
    return np.asarray(x), np.asarray(y)


def scene_from_result(result, *, raw=None, source: str = "") -> Scene:
    """Scene of an in-memory :class:`o3dbody.result.BodyResult`.

    Parameters
    ----------
    result : BodyResult
    raw : InputGeometry or None
        The input as read, for the raw layer.
    """
    doc = result.to_json()
    clean = (np.asarray(result.clean.points), np.asarray(result.clean.normals), result.parts)
    frame = result.frame
    wire = sweep = None
    # Later stages (wire frame, sweep) keep internal-frame geometry like the
    # joints; accept an open3d geometry or anything with the arrays.
    w = getattr(result, "wireframe", None)
    if w is not None and hasattr(w, "lines"):  # o3dbody.wireframe.WireFrame
        try:
            w = w.lines()
        except Exception:  # noqa: BLE001 - a layer to show, never a reason to fail
            w = None
    w = _arrays_of(w, "points", "lines") or _arrays_of(w, "points", "edges")
    if w is not None and len(w[1]):
        wire = (frame.to_input(w[0].reshape(-1, 3)), w[1])
    s = _arrays_of(getattr(result, "sweep", None), "vertices", "triangles")
    if s is not None and len(s[1]):
        sweep = (frame.to_input(s[0].reshape(-1, 3)), s[1], None)
    r = None if raw is None else (raw.vertices, raw.triangles, raw.normals)
    return _assemble(doc, clean=clean, raw=r, wire=wire, sweep=sweep,
                     source=source or str(result.input or ""))


def load_scene(path, *, up: str | None = None, front: str | None = None,
               units: str | None = None, with_raw: bool = True) -> Scene:
    """Scene of an output folder (with body.json) or of an input file.

    An input file is run through the pipeline in memory (nothing is
    written). ``up``, ``front``, ``units`` are the pipeline's overrides and
    apply to input files only.

    Raises
    ------
    ReadError
        The path is neither a readable input nor an output folder.
    O3dBodyError
        Whatever the pipeline raises on an unusable input.
    """
    p = Path(path)
    if p.is_dir():
        if not (p / BODY_JSON).is_file():
            raise ReadError(f"'{p}' is a folder without body.json; pass an input file or a "
                            "folder written by 'o3dbody run'")
        return scene_from_outputs(p, with_raw=with_raw)
    if p.name == BODY_JSON and p.is_file():
        return scene_from_outputs(p.parent, with_raw=with_raw)
    from ..io.read import read_geometry
    from ..pipeline import process

    geom = read_geometry(p)
    result = process(geom, up=up, front=front, units=units)
    return scene_from_result(result, raw=geom if with_raw else None, source=str(p))


def parse_layers(text: str | None) -> tuple:
    """``--layers`` text -> layer names.

    Comma-separated names of :data:`LAYERS` or their keys 1..7, ``all``, or
    ``default`` (:data:`DEFAULT_LAYERS`); None means default.
    """
    if text is None or text.strip() in ("", "default"):
        return DEFAULT_LAYERS
    if text.strip() == "all":
        return LAYERS
    out = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        name = KEYS.get(item, item)
        if name not in LAYERS:
            raise ValueError(f"unknown layer {item!r}; choose from {','.join(LAYERS)}, "
                             "all or default")
        if name not in out:
            out.append(name)
    if not out:
        raise ValueError("--layers is empty; choose from " + ",".join(LAYERS))
    return tuple(out)
