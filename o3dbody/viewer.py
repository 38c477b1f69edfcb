"""The scene of one body as named layers, shown in the Open3D visualiser or
rendered to an image without a display.

The scene is pure data: :func:`load_scene` builds a frozen :class:`Scene`
of seven named layers (raw input, cleaned points coloured by body part,
landmark spheres coloured by class, green joint spheres, bone lines, the
sweep's wire frame and the sweep surface), every geometry in the input's
own frame and units, sizes derived from the body's height. Two front ends
draw it:

- :func:`show`: an interactive window (``o3dbody view``), keys 1..7 toggle
  the layers (:data:`KEYS`); it refuses, with :class:`RenderError`, where no
  display exists.
- :func:`render_image`: an RGB array (``o3dbody render --png``), drawn
  offscreen on the CPU: Open3D's legacy visualiser in an EGL pbuffer
  (Mesa's software rasteriser, surfaceless platform), falling back to the
  Filament ``OffscreenRenderer``. Joints and bones inside the body are shown
  through it ("x-ray"): the body and the skeleton are drawn in two passes and
  composited by depth.

Colours are fixed (:data:`PART_COLOURS`, :data:`CLASS_COLOURS`,
:data:`JOINT_COLOUR` ...) so images of different bodies compare directly.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import OutputError, ReadError

__all__ = [
    "LAYERS", "KEYS", "DEFAULT_LAYERS", "VIEWS", "PART_COLOURS", "CLASS_COLOURS",
    "JOINT_COLOUR", "BONE_COLOUR", "BACKGROUND", "RenderError", "Layer", "Scene",
    "load_scene", "scene_from_result", "scene_from_outputs", "parse_layers",
    "display_problem", "check_display", "key_map_text", "camera", "render_image", "show",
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

#: RGB in [0, 1] per part label (o3dbody.features.PARTS).
PART_COLOURS = {
    -1: (0.62, 0.62, 0.62),  # unassigned
    0: (0.97, 0.90, 0.45),   # head
    1: (0.55, 0.70, 0.92),   # torso
    2: (0.95, 0.55, 0.45),   # arm_left
    3: (0.98, 0.62, 0.20),   # arm_right
    4: (0.62, 0.50, 0.88),   # leg_left
    5: (0.40, 0.78, 0.74),   # leg_right
}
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
#: Layers drawn in the second (x-ray) pass of :func:`render_image`.
_OVERLAY = ("landmarks", "joints", "bones")
#: How much of a hidden skeleton pixel shows through the body.
_XRAY = 0.6


class RenderError(OutputError):
    """No display for the viewer window, or no way to render offscreen.

    Exit code 8 (output cannot be produced), like :class:`OutputError`.
    """

    exit_code = 8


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


# --------------------------------------------------------------------------
# geometry builders: numpy arrays in, legacy Open3D geometries out
# --------------------------------------------------------------------------

def _o3d():
    import open3d as o3d

    return o3d


def _vec3(a):
    return _o3d().utility.Vector3dVector(np.ascontiguousarray(a, np.float64).reshape(-1, 3))


def _spheres(centres: np.ndarray, radius: float, colours: np.ndarray, resolution: int = 10):
    """All spheres as one triangle mesh.

    Parameters
    ----------
    centres : (M, 3) float array
    radius : float
    colours : (M, 3) float array in [0, 1]
    """
    o3d = _o3d()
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
    o3d = _o3d()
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
    o3d = _o3d()
    ls = o3d.geometry.LineSet(_vec3(points), o3d.utility.Vector2iVector(
        np.asarray(edges, np.int32).reshape(-1, 2)))
    if len(ls.lines):
        ls.paint_uniform_color(list(colour))
    return ls


def _cloud(points: np.ndarray, normals: np.ndarray | None, colours: np.ndarray):
    o3d = _o3d()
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


# --------------------------------------------------------------------------
# layers
# --------------------------------------------------------------------------

def _layer(name: str, geometries=(), count: int = 0, visible: bool | None = None) -> Layer:
    geometries = tuple(g for g in geometries if not _is_empty(g))
    if visible is None:
        visible = name in DEFAULT_LAYERS
    return Layer(name=name, key=str(LAYERS.index(name) + 1), title=TITLES[name],
                 geometries=geometries, count=int(count) if geometries else 0, visible=visible)


def _is_empty(g) -> bool:
    o3d = _o3d()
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
    o3d = _o3d()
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
    o3d = _o3d()
    mesh = o3d.geometry.TriangleMesh(_vec3(vertices), o3d.utility.Vector3iVector(
        np.asarray(triangles, np.int32).reshape(-1, 3)))
    mesh.compute_vertex_normals()
    if colours is not None and len(colours) == len(vertices):
        mesh.vertex_colors = _vec3(colours)
    else:
        mesh.paint_uniform_color(list(SWEEP_COLOUR))
    return _layer("sweep", (mesh,), len(mesh.triangles))


# --------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------

def _unit(v, default) -> np.ndarray:
    try:
        a = np.asarray(v, float).reshape(3)
        n = np.linalg.norm(a)
        if np.isfinite(n) and n > 0:
            return a / n
    except (TypeError, ValueError):
        pass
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
    up = _unit(frame.get("up"), (0, 0, 1))
    front = _unit(frame.get("front"), (0, -1, 0))
    left = _unit(frame.get("left"), np.cross(up, front))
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
    from .read import read_geometry

    try:
        g = read_geometry(path)
    except (ReadError, OSError, ValueError) as exc:
        notes.append(f"raw input not shown: {exc}")
        return None
    return g.vertices, g.triangles, g.normals


def scene_from_outputs(out_dir, *, with_raw: bool = True) -> Scene:
    """Scene of an ``o3dbody run`` output folder (body.json and its files).

    Files that are absent (wireframe.ply and sweep.ply before those stages
    exist, the raw input when it has moved) leave their layer empty.
    """
    o3d = _o3d()
    out = Path(out_dir)
    body = out / "body.json"
    try:
        doc = json.loads(body.read_text())
    except OSError as exc:
        raise ReadError(f"cannot read '{body}': {exc.strerror or exc}; "
                        "pass an input file or a folder written by 'o3dbody run'") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReadError(f"'{body}' is not valid JSON ({exc}); rerun 'o3dbody run'") from None
    if not isinstance(doc, dict) or not str(doc.get("schema", "")).startswith("o3dbody.body/"):
        raise ReadError(f"'{body}' is not an o3dbody body.json (schema o3dbody.body/1); "
                        "rerun 'o3dbody run'")
    files = doc.get("files") or {}
    notes: list[str] = []

    def file_of(role: str, default: str) -> Path | None:
        p = out / str(files.get(role, default))
        return p if p.is_file() else None

    clean = None
    p = file_of("clean", "clean.ply")
    if p is not None:
        pc = o3d.t.io.read_point_cloud(str(p))
        if "positions" in pc.point and len(pc.point.positions):
            pts = pc.point.positions.numpy().astype(float)
            nrm = pc.point.normals.numpy().astype(float) if "normals" in pc.point else None
            parts = pc.point.part.numpy().reshape(-1) if "part" in pc.point else None
            clean = (pts, nrm, parts)
        else:
            notes.append(f"'{p.name}' holds no points")

    if not doc.get("joints"):
        p = file_of("skeleton", "skeleton.ply")
        if p is not None:  # body.json without joint names: number them
            ls = o3d.io.read_line_set(str(p))
            pts = np.asarray(ls.points)
            doc = {**doc, "joints": {f"j{i}": list(q) for i, q in enumerate(pts)},
                   "bones": [[f"j{a}", f"j{b}"] for a, b in np.asarray(ls.lines)]}

    wire = None
    p = file_of("wireframe", "wireframe.ply")
    if p is not None:
        ls = o3d.io.read_line_set(str(p))
        if len(ls.lines):
            wire = (np.asarray(ls.points), np.asarray(ls.lines))

    sweep = None
    p = file_of("sweep", "sweep.ply")
    if p is not None:
        m = o3d.io.read_triangle_mesh(str(p))
        if len(m.triangles):
            sweep = (np.asarray(m.vertices), np.asarray(m.triangles),
                     np.asarray(m.vertex_colors) if m.has_vertex_colors() else None)

    raw = None
    if with_raw:
        ip = doc.get("input_path")
        if ip and Path(ip).is_file():
            raw = _read_raw(ip, notes)
        elif ip:
            notes.append(f"raw input '{ip}' not found; raw layer empty")
    return _assemble(doc, clean=clean, raw=raw, wire=wire, sweep=sweep, source=str(out),
                     notes=notes)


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
    parts = getattr(result.features, "parts", None) if result.features is not None else None
    clean = (np.asarray(result.clean.points), np.asarray(result.clean.normals), parts)
    frame = result.frame
    wire = sweep = None
    # Later stages (wire frame, sweep) keep internal-frame geometry like the
    # joints; accept an open3d geometry or anything with the arrays.
    w = getattr(result, "wireframe", None)
    if w is not None and hasattr(w, "sections"):  # o3dbody.wireframe.WireFrame
        try:
            from .wireframe import wireframe_lines

            w = wireframe_lines(w)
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
        if not (p / "body.json").is_file():
            raise ReadError(f"'{p}' is a folder without body.json; pass an input file or a "
                            "folder written by 'o3dbody run'")
        return scene_from_outputs(p, with_raw=with_raw)
    if p.name == "body.json" and p.is_file():
        return scene_from_outputs(p.parent, with_raw=with_raw)
    from .pipeline import process
    from .read import read_geometry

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


# --------------------------------------------------------------------------
# camera
# --------------------------------------------------------------------------

def _view_axes(scene: Scene, view: str):
    """(forward, image-up) of a view preset; forward points from the camera
    into the scene."""
    if view == "front":     # facing the subject: its left on the image's right
        return -scene.front, scene.up
    if view == "back":
        return scene.front, scene.up
    if view == "side":      # from the subject's left
        return -scene.left, scene.up
    if view == "top":       # from above, the subject's front at the image top
        return -scene.up, scene.front
    raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")


def _scene_points(scene: Scene, names) -> np.ndarray:
    pts = []
    for name in names:
        for g in scene.layer(name).geometries:
            a = np.asarray(g.vertices if hasattr(g, "vertices") else g.points)
            if len(a):
                pts.append(a[:: max(1, len(a) // 20000)])
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def _fit_layers(scene: Scene, layers) -> list:
    """Layers the camera frames: the body, not the raw scan's floor and stray
    outliers (the raw layer is framed only when nothing else is there)."""
    avail = [n for n in (layers or scene.available or LAYERS)]
    if not scene.layer("clean").empty:
        return ["clean"] + [n for n in avail if n not in ("raw", "clean")]
    body = [n for n in avail if n != "raw" and not scene.layer(n).empty]
    return body or avail


def camera(scene: Scene, view: str = "front", width: int = 1024, height: int = 1280,
           layers=None, fov_deg: float = FOV_DEG):
    """Pinhole camera looking at the shown layers from a preset direction,
    the whole subject in the picture.

    Returns
    -------
    intrinsic : (3, 3) float64 array
    extrinsic : (4, 4) float64 array
        World (input frame) to camera: x right, y down, z forward (Open3D's
        convention).
    """
    fwd, img_up = _view_axes(scene, view)
    fwd = fwd / np.linalg.norm(fwd)
    img_up = img_up - fwd * (img_up @ fwd)
    img_up /= np.linalg.norm(img_up)
    right = np.cross(fwd, img_up)
    rot = np.stack([right, -img_up, fwd])
    pts = _scene_points(scene, _fit_layers(scene, layers))
    if len(pts) == 0:
        pts = np.array([scene.centre - scene.height / 2 * scene.up,
                        scene.centre + scene.height / 2 * scene.up])
    q = pts @ rot.T
    lo, hi = np.percentile(q, 0.05, axis=0), np.percentile(q, 99.95, axis=0)
    half = np.maximum((hi - lo) / 2, 1e-9)
    look = ((lo + hi) / 2) @ rot  # back to world coordinates
    fy = (height / 2) / np.tan(np.radians(fov_deg) / 2)
    tan_x, tan_y = (width / 2) / fy, (height / 2) / fy
    dist = half[2] + 1.08 * max(half[0] / tan_x, half[1] / tan_y)
    eye = look - fwd * dist
    ext = np.eye(4)
    ext[:3, :3] = rot
    ext[:3, 3] = -rot @ eye
    intr = np.array([[fy, 0, width / 2 - 0.5], [0, fy, height / 2 - 0.5], [0, 0, 1]])
    return intr, ext


def _pinhole(intr, ext, width, height):
    o3d = _o3d()
    p = o3d.camera.PinholeCameraParameters()
    p.intrinsic = o3d.camera.PinholeCameraIntrinsic(int(width), int(height), intr)
    p.extrinsic = ext
    return p


def _point_size(scene: Scene, intr, ext, names) -> float:
    """Point size in pixels so the cleaned/raw points close into a surface."""
    o3d = _o3d()
    for name in ("clean", "raw"):
        if name not in names:
            continue
        for g in scene.layer(name).geometries:
            if isinstance(g, o3d.geometry.PointCloud) and len(g.points) > 10:
                sub = g if len(g.points) <= 60000 else g.uniform_down_sample(len(g.points) // 60000 + 1)
                spacing = float(np.median(np.asarray(sub.compute_nearest_neighbor_distance())))
                spacing *= np.sqrt(len(sub.points) / len(g.points))  # back to full density
                depth = float((ext[:3, :3] @ scene.centre + ext[:3, 3])[2])
                px = spacing * intr[1, 1] / max(depth, 1e-9)
                return float(np.clip(1.7 * px, 1.0, 12.0))
    return 3.0


# --------------------------------------------------------------------------
# headless rendering
# --------------------------------------------------------------------------

@contextlib.contextmanager
def _quiet_native(box: list):
    """Silence the C libraries' own stderr/stdout chatter (Mesa, GLFW,
    Open3D's logger) and keep it in ``box`` for error messages."""
    o3d = _o3d()
    level = o3d.utility.get_verbosity_level()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    for s in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            s.flush()
    saved = {}
    tmp = tempfile.TemporaryFile()
    try:
        for fd in (1, 2):
            try:
                saved[fd] = os.dup(fd)
                os.dup2(tmp.fileno(), fd)
            except OSError:
                pass
        yield box
    finally:
        for fd, dup in saved.items():
            os.dup2(dup, fd)
            os.close(dup)
        tmp.seek(0)
        box.append(tmp.read().decode(errors="replace"))
        tmp.close()
        o3d.utility.set_verbosity_level(level)


def _native_hint(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    keep = [ln for ln in lines if ("MESA" in ln or "EGL" in ln or "GLX" in ln
                                   or "vulkan" in ln.lower()) and "XDG_RUNTIME_DIR" not in ln]
    text = (keep or ["no OpenGL/EGL context could be made"])[0]
    return text if len(text) <= 110 else text[:107] + "..."



def _render_setup_env():
    # Mesa's EGL picks its platform when the context is made (not at import):
    # without a display the only one that works is 'surfaceless'.
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("EGL_PLATFORM", "surfaceless")


def _composite(base, base_depth, over, over_depth) -> np.ndarray:
    """Skeleton pass over body pass: in front -> as is, hidden -> blended."""
    out = base.copy()
    mask = over_depth > 0
    front = mask & ((base_depth <= 0) | (over_depth <= base_depth * (1 + 1e-4)))
    behind = mask & ~front
    out[front] = over[front]
    out[behind] = (1 - _XRAY) * base[behind] + _XRAY * over[behind]
    return out


def _render_legacy(scene, passes, intr, ext, width, height, point_size):
    """Open3D's legacy visualiser with an invisible window: EGL pbuffer
    offscreen (0.20) or a hidden GLFW window where a display exists."""
    o3d = _o3d()
    log: list[str] = []
    with _quiet_native(log):
        vis = o3d.visualization.Visualizer()
        ok = vis.create_window(window_name="o3dbody", width=width, height=height, visible=False)
    if not ok:
        raise RenderError("legacy: " + _native_hint("".join(log)))
    try:
        with _quiet_native(log):
            opt = vis.get_render_option()
            opt.background_color = np.asarray(BACKGROUND)
            opt.point_size = point_size
            opt.mesh_show_back_face = True
            opt.light_on = True
            out = []
            params = _pinhole(intr, ext, width, height)
            for geoms in passes:
                vis.clear_geometries()
                for g in geoms:
                    vis.add_geometry(g, reset_bounding_box=True)
                vis.get_view_control().convert_from_pinhole_camera_parameters(
                    params, allow_arbitrary=True)
                vis.poll_events()
                vis.update_renderer()
                col = np.asarray(vis.capture_screen_float_buffer(do_render=True), np.float32)
                dep = np.asarray(vis.capture_depth_float_buffer(do_render=True), np.float32)
                out.append((col[..., :3].copy(), dep.copy()))
            vis.clear_geometries()
    finally:
        with _quiet_native(log):
            vis.destroy_window()
    if out and out[0][0].shape[:2] != (height, width):
        raise RenderError(f"legacy: framebuffer is {out[0][0].shape[1]}x{out[0][0].shape[0]}, "
                          f"not {width}x{height}")
    return out


def _render_filament(scene, passes, intr, ext, width, height, point_size):
    """Filament OffscreenRenderer (EGL in 0.19, Vulkan in 0.20)."""
    o3d = _o3d()
    rendering = o3d.visualization.rendering
    log: list[str] = []
    try:
        with _quiet_native(log):
            ren = rendering.OffscreenRenderer(width, height)
    except Exception as exc:  # RuntimeError: no EGL / no Vulkan
        raise RenderError("filament: " + (str(exc).splitlines() or [""])[0]) from None
    out = []
    with _quiet_native(log):
        ren.scene.set_background(list(BACKGROUND) + [1.0])
        # the sun shines from behind the camera and a little from above
        sun = np.asarray(ext[2, :3]) + 0.5 * np.asarray(ext[1, :3])
        ren.scene.scene.set_sun_light(list(sun / np.linalg.norm(sun)), [1, 1, 1], 60000)
        ren.scene.scene.enable_sun_light(True)
        for geoms in passes:
            ren.scene.clear_geometry()
            for i, g in enumerate(geoms):
                m = rendering.MaterialRecord()
                if isinstance(g, o3d.geometry.LineSet):
                    m.shader = "unlitLine"
                    m.line_width = 1.5
                elif isinstance(g, o3d.geometry.PointCloud):
                    m.shader = "defaultLit" if g.has_normals() else "defaultUnlit"
                    m.point_size = point_size
                else:
                    m.shader = "defaultLit"
                ren.scene.add_geometry(f"g{i}", g, m)
            ren.setup_camera(intr, ext, width, height)
            col = np.asarray(ren.render_to_image()).astype(np.float32) / 255.0
            dep = np.asarray(ren.render_to_depth_image(z_in_view_space=True), np.float32)
            dep = np.where(np.isfinite(dep), dep, 0.0)
            col = col[..., :3].copy()
            col[dep <= 0] = BACKGROUND  # tone mapping tints the background
            out.append((col, dep))
    del ren
    return out


def render_image(scene: Scene, *, width: int = 1024, height: int = 1280, view: str = "front",
                 layers=None, xray: bool = True, backend: str = "auto") -> np.ndarray:
    """Draw the scene offscreen, without a display.

    Parameters
    ----------
    scene : Scene
    width, height : int
        Image size in pixels.
    view : {'front', 'side', 'back', 'top'}
    layers : sequence of str or None
        Layer names to draw (None: the layers visible at start).
    xray : bool
        Show joints and bones through the body (two passes composited by
        depth) instead of hiding them inside it.
    backend : {'auto', 'legacy', 'filament'}
        'auto' tries the legacy visualiser (EGL) first, then Filament; the
        environment variable ``O3DBODY_RENDER_BACKEND`` overrides 'auto'.
        (Once Filament has run in a process, the legacy visualiser cannot
        make a context there any more.)

    Returns
    -------
    (height, width, 3) uint8 array

    Raises
    ------
    RenderError
        No way to render here (no EGL/OpenGL driver), or the image came out
        blank although there was something to draw.
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    names = [n for n in (layers if layers is not None else
                         [lay.name for lay in scene.layers if lay.visible]) if n in LAYERS]
    shown = [n for n in names if not scene.layer(n).empty]
    if names and not shown:
        raise RenderError(f"nothing to draw: layer(s) {', '.join(names)} are empty for this body; "
                          f"available: {', '.join(scene.available) or 'none'}")
    width, height = int(width), int(height)
    intr, ext = camera(scene, view, width, height, layers=shown or None)
    if xray:
        base = [g for n in shown if n not in _OVERLAY for g in scene.layer(n).geometries]
        over = [g for n in shown if n in _OVERLAY for g in scene.layer(n).geometries]
        passes = [p for p in (base, over) if p] or [[]]
    else:
        passes = [[g for n in shown for g in scene.layer(n).geometries]]
    point_size = _point_size(scene, intr, ext, shown)
    _render_setup_env()
    backends = {"legacy": _render_legacy, "filament": _render_filament}
    if backend == "auto":
        backend = os.environ.get("O3DBODY_RENDER_BACKEND", "auto").strip().lower() or "auto"
    if backend not in ("auto", *backends):
        raise ValueError(f"backend must be auto, legacy or filament, got {backend!r}")
    order = ["legacy", "filament"] if backend == "auto" else [backend]
    errors = []
    for b in order:
        try:
            images = backends[b](scene, passes, intr, ext, width, height, point_size)
            break
        except RenderError as exc:
            errors.append(str(exc))
    else:
        raise RenderError("cannot render offscreen (" + "; ".join(errors) + "); install Mesa's "
                          "EGL/OpenGL drivers (Debian: apt-get install libegl1 libegl-mesa0 "
                          "libgl1-mesa-dri, or run scripts/bootstrap.sh)")
    if len(images) == 2:
        img = _composite(images[0][0], images[0][1], images[1][0], images[1][1])
    else:
        img = images[0][0]
    img = np.clip(np.rint(img * 255), 0, 255).astype(np.uint8)
    if shown and not (img != np.round(np.asarray(BACKGROUND) * 255).astype(np.uint8)).any():
        raise RenderError("offscreen rendering produced a blank image (broken OpenGL driver?); "
                          "try LIBGL_ALWAYS_SOFTWARE=1")
    return img


def write_png(image: np.ndarray, path) -> None:
    """Write an (H, W, 3) uint8 array as PNG to ``path`` (the caller makes
    it atomic)."""
    o3d = _o3d()
    img = o3d.geometry.Image(np.ascontiguousarray(image, np.uint8))
    if not o3d.io.write_image(str(path), img):
        raise OutputError(f"cannot write PNG '{path}'")


# --------------------------------------------------------------------------
# interactive viewer
# --------------------------------------------------------------------------

def display_problem() -> str | None:
    """Why no window can be opened here, or None when a display is there."""
    disp = os.environ.get("DISPLAY", "")
    way = os.environ.get("WAYLAND_DISPLAY", "")
    if not disp and not way:
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    if disp:
        ok = _x11_reachable(disp)
        if ok or ok is None:
            return None
        if not way:
            return f"cannot connect to X display '{disp}'"
    sock = Path(way) if way.startswith("/") else Path(os.environ.get("XDG_RUNTIME_DIR", "/nonexistent")) / way
    if sock.exists():
        return None
    return f"no Wayland display socket '{sock}'"


def _x11_reachable(disp: str) -> bool | None:
    """True/False when libX11 can tell, None when it is not there to ask."""
    import ctypes

    try:
        lib = ctypes.CDLL("libX11.so.6")
    except OSError:
        return None
    lib.XOpenDisplay.restype = ctypes.c_void_p
    lib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    lib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    d = lib.XOpenDisplay(disp.encode())
    if not d:
        return False
    lib.XCloseDisplay(d)
    return True


def check_display() -> None:
    """Raise :class:`RenderError` (one line) when no window can be opened."""
    why = display_problem()
    if why:
        raise RenderError(f"{why}: the viewer needs a screen; render to an image instead "
                          "with 'o3dbody render INPUT --png FILE'")


def key_map_text(scene: Scene) -> str:
    """The key map printed when the viewer starts."""
    rows = ["o3dbody view: keys (press in the window)"]
    for lay in scene.layers:
        state = "n/a" if lay.empty else ("on " if lay.visible else "off")
        count = "" if lay.empty else f"  [{lay.count}]"
        rows.append(f"  {lay.key}  {state}  {lay.title}{count}")
    rows.append("  0       next view (front, side, back, top)")
    rows.append("  +/-     point size    H  Open3D's help    Q/Esc  quit")
    rows.append("  (joints lie inside the body: press 2 to hide the points and see them)")
    return "\n".join(rows)


def show(scene: Scene, *, width: int = 960, height: int = 1080, view: str = "front",
         out=None) -> None:
    """Open the interactive viewer (blocks until the window is closed).

    Raises
    ------
    RenderError
        No display, or the window cannot be created.
    """
    check_display()
    o3d = _o3d()
    out = out or sys.stdout
    title = f"o3dbody - {Path(scene.source).name or scene.source}"
    vis = o3d.visualization.VisualizerWithKeyCallback()
    log: list[str] = []
    with _quiet_native(log):
        ok = vis.create_window(window_name=title, width=width, height=height, visible=True)
    if not ok:
        raise RenderError("cannot open a window on this display (" + _native_hint("".join(log))
                          + "); render to an image instead with 'o3dbody render INPUT --png FILE'")
    print(key_map_text(scene), file=out, flush=True)
    for note in scene.notes:
        print(f"  note: {note}", file=out, flush=True)
    state = {lay.name: (lay.visible and not lay.empty) for lay in scene.layers}
    for lay in scene.layers:
        if state[lay.name]:
            for g in lay.geometries:
                vis.add_geometry(g, reset_bounding_box=True)
    views = {"i": VIEWS.index(view)}

    def set_camera(v: str):
        ctr = vis.get_view_control()
        cur = ctr.convert_to_pinhole_camera_parameters()
        w, h = cur.intrinsic.width, cur.intrinsic.height
        intr, ext = camera(scene, v, w, h, layers=[n for n, on in state.items() if on] or None)
        ctr.convert_from_pinhole_camera_parameters(_pinhole(intr, ext, w, h), allow_arbitrary=True)
        return intr, ext

    intr, ext = set_camera(view)
    opt = vis.get_render_option()
    opt.background_color = np.asarray(BACKGROUND)
    opt.point_size = _point_size(scene, intr, ext, [n for n, on in state.items() if on] or LAYERS)
    opt.mesh_show_back_face = True

    def toggle(name):
        def cb(v):
            lay = scene.layer(name)
            if lay.empty:
                print(f"o3dbody view: {name}: not available", file=out, flush=True)
                return False
            state[name] = not state[name]
            for g in lay.geometries:
                if state[name]:
                    v.add_geometry(g, reset_bounding_box=False)
                else:
                    v.remove_geometry(g, reset_bounding_box=False)
            print(f"o3dbody view: {name} {'on' if state[name] else 'off'}", file=out, flush=True)
            return True
        return cb

    def next_view(v):
        views["i"] = (views["i"] + 1) % len(VIEWS)
        set_camera(VIEWS[views["i"]])
        print(f"o3dbody view: {VIEWS[views['i']]} view", file=out, flush=True)
        return True

    for key, name in KEYS.items():
        vis.register_key_callback(ord(key), toggle(name))
    vis.register_key_callback(ord("0"), next_view)
    try:
        vis.run()
    finally:
        vis.destroy_window()
