"""Read stage: any supported mesh or point-cloud file into arrays.

The reader is strict: every problem with the file becomes a :class:`ReadError`
or :class:`GeometryError` with a one-line message, never a silently empty
geometry (Open3D's readers print a warning and return nothing on failure).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import GeometryError, ReadError

__all__ = [
    "MESH_SUFFIXES",
    "POINT_SUFFIXES",
    "MAX_POINTS",
    "InputGeometry",
    "read_geometry",
    "geometry_from_arrays",
    "sample_surface",
]

MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".gltf", ".glb")
POINT_SUFFIXES = (".ply", ".pcd", ".xyz", ".xyzn", ".pts")
#: Beyond this many vertices we refuse instead of exhausting memory; 10 M
#: point booth scans work (they are voxel-downsampled right after reading).
MAX_POINTS = 60_000_000
MIN_POINTS = 500

_PLY_SIZES = {
    "char": 1, "int8": 1, "uchar": 1, "uint8": 1,
    "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
    "int": 4, "int32": 4, "uint": 4, "uint32": 4,
    "float": 4, "float32": 4, "double": 8, "float64": 8,
}


@dataclass(frozen=True)
class InputGeometry:
    """What was read from the input, in the input's own frame and units.

    Attributes
    ----------
    path : str or None
        The file it came from (None for in-memory arrays).
    kind : {'mesh', 'points'}
        Whether triangles were present.
    vertices : (N, 3) float64 array
        Mesh vertices or cloud points.
    triangles : (M, 3) int64 array or None
        Vertex indices per triangle, for meshes.
    normals : (N, 3) float64 array or None
        Per-point normals when the file carried them.
    """

    path: str | None
    kind: str
    vertices: np.ndarray
    triangles: np.ndarray | None = None
    normals: np.ndarray | None = None

    @property
    def n_points(self) -> int:
        return int(self.vertices.shape[0])


def _suffix(path: Path) -> str:
    return path.suffix.lower()


def _check_file(path: Path) -> None:
    try:
        _check_file_stat(path)
    except PermissionError:
        raise ReadError(f"input '{path}' cannot be accessed (permission denied); "
                        "fix the permissions of the file or its folders") from None


def _check_file_stat(path: Path) -> None:
    if not path.exists():
        raise ReadError(f"input '{path}' does not exist; check the path")
    if path.is_dir():
        raise ReadError(f"input '{path}' is a directory; give a mesh or point-cloud file")
    if not path.is_file():
        raise ReadError(f"input '{path}' is not a regular file; give a mesh or point-cloud file")
    if not os.access(path, os.R_OK):
        raise ReadError(f"input '{path}' is not readable (permission denied); fix its permissions")
    suffix = _suffix(path)
    if suffix not in MESH_SUFFIXES + POINT_SUFFIXES:
        known = " ".join(sorted(set(MESH_SUFFIXES + POINT_SUFFIXES)))
        raise ReadError(f"input '{path.name}' has unsupported extension '{suffix or '(none)'}'; "
                        f"supported: {known}")
    if path.stat().st_size == 0:
        raise ReadError(f"input '{path.name}' is an empty file; re-export it from the scanner")


def _ply_header(path: Path) -> tuple[str, list[tuple[str, int, list[tuple[str, ...]]]], int]:
    """Parse a PLY header.

    Returns
    -------
    fmt : str
        'ascii', 'binary_little_endian' or 'binary_big_endian'.
    elements : list of (name, count, properties)
        Each property is ('scalar', type) or ('list', count_type, item_type).
    header_bytes : int
        Offset of the body.
    """
    with open(path, "rb") as fh:
        head = fh.read(65536)
    if not head.startswith(b"ply"):
        raise ReadError(f"input '{path.name}' is not a PLY file (no 'ply' magic); "
                        "check the file or its extension")
    end = head.find(b"end_header")
    if end < 0:
        raise ReadError(f"input '{path.name}' has a truncated or corrupt PLY header; re-export it")
    nl = head.find(b"\n", end)
    header_bytes = (nl + 1) if nl >= 0 else len(head)
    fmt = None
    elements: list[tuple[str, int, list[tuple[str, ...]]]] = []
    for raw in head[:end].decode("ascii", "replace").splitlines():
        tok = raw.split()
        if not tok:
            continue
        if tok[0] == "format" and len(tok) >= 2:
            fmt = tok[1]
        elif tok[0] == "element" and len(tok) >= 3:
            try:
                elements.append((tok[1], int(tok[2]), []))
            except ValueError:
                raise ReadError(f"input '{path.name}' has a corrupt PLY header "
                                f"('{raw.strip()}'); re-export it") from None
        elif tok[0] == "property" and elements:
            if len(tok) >= 5 and tok[1] == "list":
                elements[-1][2].append(("list", tok[2], tok[3]))
            elif len(tok) >= 3:
                elements[-1][2].append(("scalar", tok[1]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise ReadError(f"input '{path.name}' has an unknown PLY format '{fmt}'; re-export it")
    return fmt, elements, header_bytes


def _ply_min_bytes(elements) -> int:
    """Smallest body size a binary PLY with these elements can have."""
    total = 0
    for _name, count, props in elements:
        per = 0
        for p in props:
            if p[0] == "scalar":
                per += _PLY_SIZES.get(p[1], 4)
            else:
                # A list holds at least its count; faces hold >= 3 items.
                per += _PLY_SIZES.get(p[1], 1) + 3 * _PLY_SIZES.get(p[2], 4)
        total += per * count
    return total


def _inspect_ply(path: Path) -> str:
    """Tell whether a PLY holds a mesh or a point cloud, checking truncation."""
    fmt, elements, header_bytes = _ply_header(path)
    counts = {name: count for name, count, _ in elements}
    if counts.get("vertex", 0) == 0:
        raise GeometryError(f"input '{path.name}' has no vertices; re-export it with its geometry")
    if fmt != "ascii":
        body = path.stat().st_size - header_bytes
        need = _ply_min_bytes(elements)
        if body < need:
            raise ReadError(f"input '{path.name}' is truncated ({body} of at least {need} data "
                            "bytes); copy or export it again")
    return "mesh" if counts.get("face", 0) > 0 else "points"


def _o3d():
    import open3d as o3d

    return o3d


def _read_mesh(path: Path):
    o3d = _o3d()
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        mesh = o3d.io.read_triangle_mesh(str(path), enable_post_processing=False)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    return v, t


def _read_cloud(path: Path):
    o3d = _o3d()
    # Open3D's PTS reader wants a leading count line; plain x y z [i r g b]
    # PTS files without one read fine as XYZ.
    fmt = "xyz" if _suffix(path) == ".pts" and not _pts_has_count_line(path) else "auto"
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        pcd = o3d.io.read_point_cloud(str(path), format=fmt, remove_nan_points=False,
                                      remove_infinite_points=False)
    v = np.asarray(pcd.points, dtype=np.float64)
    n = np.asarray(pcd.normals, dtype=np.float64) if pcd.has_normals() else None
    return v, n


def _pts_has_count_line(path: Path) -> bool:
    """Leica-style PTS files start with a point count; plain ones do not."""
    with open(path, "rb") as fh:
        first = fh.readline().split()
    return len(first) == 1


def read_geometry(path: str | os.PathLike) -> InputGeometry:
    """Read a mesh or point cloud file.

    Parameters
    ----------
    path : str or path-like
        PLY, OBJ, STL, OFF, glTF/GLB (meshes) or PLY, PCD, XYZ, XYZN, PTS
        (point clouds). A PLY is a mesh when it has faces.

    Returns
    -------
    InputGeometry
        Arrays in the file's own frame and units. The file is only read.

    Raises
    ------
    ReadError
        Missing, directory, unreadable, unsupported extension, not parseable,
        truncated.
    GeometryError
        Empty, too few or too many points, NaN/inf coordinates.
    """
    p = Path(path)
    _check_file(p)
    suffix = _suffix(p)
    kind = _inspect_ply(p) if suffix == ".ply" else ("mesh" if suffix in MESH_SUFFIXES else "points")
    if suffix == ".ply":
        _, elements, _ = _ply_header(p)
        n_vertex = next(c for name, c, _ in elements if name == "vertex")
        _check_count(n_vertex, p)
    try:
        if kind == "mesh":
            v, t = _read_mesh(p)
            n = None
            if len(t) == 0 and suffix != ".ply":
                if len(v) == 0:
                    raise ReadError(f"input '{p.name}' could not be parsed as a "
                                    f"{suffix[1:].upper()} mesh; check the file or its extension")
                kind, t = "points", None
        else:
            v, n = _read_cloud(p)
            t = None
    except (RuntimeError, UnicodeDecodeError, ValueError) as exc:  # Open3D parse failures
        raise ReadError(f"input '{p.name}' could not be parsed ({exc}); check the file") from None
    if len(v) == 0:
        raise ReadError(f"input '{p.name}' could not be parsed or holds no points; "
                        "check the file or its extension")
    return geometry_from_arrays(v, t, n, path=str(p), kind=kind)


def _check_count(n: int, p: Path | None) -> None:
    name = f"input '{p.name}'" if p is not None else "input"
    if n > MAX_POINTS:
        raise GeometryError(f"{name} has {n} points, more than the {MAX_POINTS} o3dbody handles "
                            "in bounded memory; downsample it first")


def geometry_from_arrays(vertices, triangles=None, normals=None, *, path=None,
                         kind=None) -> InputGeometry:
    """Validate in-memory arrays and wrap them as :class:`InputGeometry`.

    Parameters
    ----------
    vertices : (N, 3) array_like
    triangles : (M, 3) array_like of int, optional
    normals : (N, 3) array_like, optional
    """
    name = f"input '{Path(path).name}'" if path else "input"
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise GeometryError(f"{name} vertices must have shape (N, 3), got {v.shape}")
    _check_count(len(v), Path(path) if path else None)
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        raise GeometryError(f"{name} has {int(bad.sum())} points with NaN/inf coordinates; "
                            "remove them (or re-export without invalid pixels)")
    if len(v) < MIN_POINTS:
        raise GeometryError(f"{name} has only {len(v)} points; a whole body needs at least "
                            f"{MIN_POINTS}")
    t = None
    if triangles is not None and len(triangles) > 0:
        t = np.asarray(triangles, dtype=np.int64)
        if t.ndim != 2 or t.shape[1] != 3 or t.min() < 0 or t.max() >= len(v):
            raise GeometryError(f"{name} has invalid triangle indices; re-export the mesh")
    nrm = None
    if normals is not None and len(normals) == len(v):
        nrm = np.asarray(normals, dtype=np.float64)
        if not np.isfinite(nrm).all():
            nrm = None
    extent = float(np.ptp(v, axis=0).max())
    if not (1e-3 < extent < 1e5):
        raise GeometryError(f"{name} spans {extent:g} units, not a body in m, cm or mm; "
                            "check the export scale")
    return InputGeometry(path=path, kind=kind or ("mesh" if t is not None else "points"),
                         vertices=v, triangles=t, normals=nrm)


def sample_surface(vertices: np.ndarray, triangles: np.ndarray, n: int, seed: int = 0):
    """Sample points uniformly by area on a triangle mesh (deterministic).

    Parameters
    ----------
    vertices : (N, 3) float array
    triangles : (M, 3) int array
    n : int
        Number of samples.
    seed : int

    Returns
    -------
    points : (n, 3) float64 array
    normals : (n, 3) float64 array
        Unit face normals of the sampled triangles (winding order).
    """
    rng = np.random.default_rng(seed)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    area2 = np.linalg.norm(cross, axis=1)
    keep = area2 > 0
    if not keep.any():
        raise GeometryError("mesh has only degenerate (zero-area) triangles")
    cdf = np.cumsum(area2 * keep)
    face = np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right")
    face = np.minimum(face, len(triangles) - 1)
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    u, w = 1.0 - s, s * r2
    pts = u[:, None] * a[face] + (s * (1 - r2))[:, None] * b[face] + w[:, None] * c[face]
    nrm = cross[face] / np.maximum(area2[face], 1e-300)[:, None]
    return pts, nrm
