"""Read stage: any supported mesh or point-cloud file into arrays.

The reader is strict: every problem with the file becomes a :class:`ReadError`
or :class:`GeometryError` with a one-line message, never a silently empty or
silently partial geometry. Open3D's readers print a warning and return
nothing (or, for a truncated ASCII PLY or OFF, whatever they got) on
failure, and its C libraries write to the process's stderr; so before
Open3D sees a file its size is checked against what its header promises
(PLY, PCD, OFF, STL, GLB, PTS) and its last line for completeness (text
formats), and Open3D's own messages are captured, never printed.

Formats: meshes PLY, OBJ, STL, OFF, glTF/GLB; point clouds PLY, PCD, XYZ,
XYZN, PTS (with or without the leading point count; extra columns such as
intensity and colour are ignored). All through Open3D; comma- or
semicolon-separated XYZ/PTS text, which Open3D cannot read, through
``numpy.loadtxt``. Meshes whose vertices are split per triangle (STL,
most glTF exporters) are welded so that they stay one connected surface.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import GeometryError, ReadError

__all__ = [
    "MESH_SUFFIXES",
    "POINT_SUFFIXES",
    "MAX_POINTS",
    "InputGeometry",
    "read_geometry",
    "geometry_from_arrays",
    "weld_vertices",
]

MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".gltf", ".glb")
POINT_SUFFIXES = (".ply", ".pcd", ".xyz", ".xyzn", ".pts")
#: Beyond this many vertices we refuse instead of exhausting memory. Intake
#: needs about 140 MB plus 60 bytes per raw point at its peak (10 M points
#: from a PLY: 0.76 GB), so this bounds it near 4 GB; counts are checked from the file's
#: header (or, for text, estimated from its size) before reading.
MAX_POINTS = 60_000_000
MIN_POINTS = 500
#: Fewest vertices of a mesh (it is sampled, not used as points).
MIN_MESH_VERTICES = 100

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


def _o3d():
    import open3d as o3d

    return o3d


class _CapturedStderr:
    """Redirect the process's stderr (fd 2) to a temporary file: Open3D's C
    libraries (RPly, tinyobj, assimp) print there directly."""

    def __enter__(self):
        import tempfile

        self.text = ""
        try:
            sys.stderr.flush()
            self._saved = os.dup(2)
        except (OSError, ValueError):
            self._saved = None
            return self
        self._tmp = tempfile.TemporaryFile()
        os.dup2(self._tmp.fileno(), 2)
        return self

    def __exit__(self, *exc):
        if self._saved is None:
            return False
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._tmp.seek(0)
        self.text = self._tmp.read(4096).decode("utf-8", "replace")
        self._tmp.close()
        return False

    def error(self) -> str:
        """The first captured line reporting an error, or ''."""
        for line in self.text.splitlines():
            low = line.lower()
            if "error" in low or "unexpected end" in low:
                return self._clean(line)
        return ""

    @staticmethod
    def _clean(line: str) -> str:
        import re

        line = re.sub(r"\x1b\[[0-9;]*m", "", line).strip()
        return line.replace("[Open3D WARNING] ", "").replace("[Open3D ERROR] ", "")[:160]

    def first_line(self) -> str:
        import re

        for line in self.text.splitlines():
            line = re.sub(r"\x1b\[[0-9;]*m", "", line).strip()
            line = line.replace("[Open3D WARNING] ", "").replace("[Open3D ERROR] ", "")
            if line:
                return line[:160]
        return ""


def _obj_index(tok: str, n: int, lineno: int, path: Path) -> int:
    """A face corner's vertex index ('7', '7/2', '7//3', '-1'), 0-based."""
    try:
        i = int(tok.split("/", 1)[0])
    except ValueError:
        raise ReadError(f"input '{path.name}' line {lineno}: face corner '{tok}' is not a "
                        "vertex index; re-export the OBJ") from None
    j = i - 1 if i > 0 else n + i  # negative: relative to the vertices so far
    if i == 0 or not 0 <= j < n:
        raise ReadError(f"input '{path.name}' line {lineno}: face corner {i} names no "
                        f"vertex (the file has {n} so far); re-export the OBJ")
    return j


def _read_obj(path: Path):
    """Vertices and triangles of a Wavefront OBJ, quads and n-gons cut into
    triangle fans (Open3D's reader drops every face that is not a triangle,
    which splits a quad mesh into pieces).

    Returns
    -------
    v : (N, 3) float64, t : (M, 3) int64, why : str
        ``why`` is '' (kept for the other readers' shape).

    Raises
    ------
    ReadError
        A malformed ``v`` or ``f`` line (its number in the message).
    """
    verts: list[tuple[float, float, float]] = []
    tris: list[tuple[int, int, int]] = []
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            tok = raw.split()
            if not tok:
                continue
            key = tok[0]
            if key == b"v":
                try:
                    verts.append((float(tok[1]), float(tok[2]), float(tok[3])))
                except (IndexError, ValueError):
                    raise ReadError(f"input '{path.name}' line {lineno}: a vertex needs three "
                                    "numbers; re-export the OBJ") from None
            elif key == b"f":
                n = len(verts)
                corners = [_obj_index(c.decode("ascii", "replace"), n, lineno, path)
                           for c in tok[1:]]
                if len(corners) < 3:
                    raise ReadError(f"input '{path.name}' line {lineno}: a face needs at "
                                    "least three corners; re-export the OBJ")
                a = corners[0]
                tris.extend((a, corners[k], corners[k + 1]) for k in range(1, len(corners) - 1))
    v = np.array(verts, dtype=np.float64).reshape(-1, 3)
    t = np.array(tris, dtype=np.int64).reshape(-1, 3)
    return v, t, ""


def _read_mesh(path: Path):
    if _suffix(path) == ".obj":
        return _read_obj(path)
    o3d = _o3d()
    with _CapturedStderr() as cap, o3d.utility.VerbosityContextManager(
            o3d.utility.VerbosityLevel.Error):
        mesh = o3d.io.read_triangle_mesh(str(path), enable_post_processing=False)
    if cap.error():
        raise ReadError(f"input '{path.name}' is corrupt ({cap.error()}); re-export it")
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    return v, t, cap.first_line()


def _read_cloud(path: Path):
    suffix = _suffix(path)
    if suffix in TEXT_POINT_SUFFIXES:
        v, n = _read_text_points(path)
        return v, n, ""
    o3d = _o3d()
    with _CapturedStderr() as cap, o3d.utility.VerbosityContextManager(
            o3d.utility.VerbosityLevel.Error):
        pcd = o3d.io.read_point_cloud(str(path), format="auto", remove_nan_points=False,
                                      remove_infinite_points=False)
    if cap.error():
        raise ReadError(f"input '{path.name}' is corrupt ({cap.error()}); re-export it")
    v = np.asarray(pcd.points, dtype=np.float64)
    n = np.asarray(pcd.normals, dtype=np.float64) if pcd.has_normals() else None
    return v, n, cap.first_line()


#: Text point formats: one point per line, ``x y z`` first (XYZN: then the
#: normal; PTS: intensity and colour may follow, a Leica count line may lead).
TEXT_POINT_SUFFIXES = (".xyz", ".xyzn", ".pts")
_COMMENTS = ("#", "//")


def _numbers(line: str, delim: str | None) -> list[float] | None:
    try:
        return [float(x) for x in line.split(delim)]
    except ValueError:
        return None


def _text_layout(path: Path) -> tuple[int, str | None, int]:
    """(lines to skip, delimiter, columns) of a text point file, from its
    first lines: a leading line that is not three numbers is a header or a
    PTS count line; ',' or ';' or white space separate the numbers."""
    with open(path, "rb") as fh:
        head = fh.read(65536).decode("ascii", "replace").splitlines()
    if len(head) > 1:
        head = head[:-1]  # possibly cut by the 64 KB read
    data = [(i, ln.strip()) for i, ln in enumerate(head)
            if ln.strip() and not ln.strip().startswith(_COMMENTS)]
    if not data:
        return 0, None, 0
    skip = 0
    first_i, first = data[0]
    delim = next((d for d in (",", ";") if d in first), None)
    nums = _numbers(first, delim)
    if nums is None or len(nums) < 3:
        skip = first_i + 1
        if len(data) < 2:
            return skip, delim, 0
        first = data[1][1]
        delim = next((d for d in (",", ";") if d in first), None)
        nums = _numbers(first, delim)
    return skip, delim, len(nums) if nums else 0


def _first_bad_line(path: Path, skip: int, delim: str | None, ncol: int) -> tuple[int, str, int]:
    """(number, text, count of bad lines) of the lines after ``skip`` that
    are not ``ncol`` numbers; for the error message only."""
    first, text, bad = 0, "", 0
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            if lineno <= skip:
                continue
            ln = raw.decode("ascii", "replace").strip()
            if not ln or ln.startswith(_COMMENTS):
                continue
            nums = _numbers(ln, delim)
            if nums is None or len(nums) < ncol:
                bad += 1
                if not first:
                    first, text = lineno, ln
    return first, text, bad


def _read_text_points(path: Path):
    """Points (and XYZN normals) of a text point file.

    Every line after an optional header must be a point: a line that is not
    (o3dbody never skips data silently, and a scan with corrupt lines is
    usually a broken export) is refused with its number.

    Returns
    -------
    v : (N, 3) float64, n : (N, 3) float64 or None

    Raises
    ------
    ReadError
        A line that is not a point, or columns that change.
    """
    skip, delim, ncol = _text_layout(path)
    if ncol < 3:
        return np.zeros((0, 3)), None
    use = min(ncol, 6) if _suffix(path) == ".xyzn" else 3
    try:
        data = np.loadtxt(path, delimiter=delim, skiprows=skip, ndmin=2, usecols=range(use),
                          comments=_COMMENTS, dtype=np.float64, encoding="latin-1")
    except ValueError:
        lineno, text, bad = _first_bad_line(path, skip, delim, use)
        if not lineno:
            raise ReadError(f"input '{path.name}' could not be parsed as points; check the "
                            "file") from None
        more = f" (and {bad - 1} more)" if bad > 1 else ""
        raise ReadError(f"input '{path.name}' line {lineno} is not a point "
                        f"('{text[:40]}'){more}; fix or delete the corrupt lines "
                        "(o3dbody does not skip data silently)") from None
    n = data[:, 3:6] if use >= 6 else None
    return data[:, :3], n


def _pts_has_count_line(path: Path) -> bool:
    """Leica-style PTS files start with a point count; plain ones do not."""
    with open(path, "rb") as fh:
        first = fh.readline().split()
    return len(first) == 1


def weld_vertices(v: np.ndarray, t: np.ndarray):
    """Merge vertices with identical coordinates (first occurrence order).

    Parameters
    ----------
    v : (N, 3) float array
    t : (M, 3) int array

    Returns
    -------
    vertices : (K, 3) float array
    triangles : (M, 3) int array

    STL stores three vertices per triangle and glTF exporters split at
    normal/UV seams: without welding the surface falls apart into
    triangles. Meshes without duplicates are returned unchanged.
    """
    if len(v) == 0 or len(t) == 0:
        return v, t
    rows = np.ascontiguousarray(v).view(np.dtype((np.void, v.dtype.itemsize * 3))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    if len(first) == len(v):
        return v, t
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return v[first[order]], rank[inverse.ravel()][t]


# --------------------------------------------------------------------------
# completeness and size checks before any reader runs

_BUFFER = 1 << 24


def _count_newlines(path: Path, offset: int = 0) -> int:
    n = 0
    with open(path, "rb") as fh:
        fh.seek(offset)
        while True:
            chunk = fh.read(_BUFFER)
            if not chunk:
                return n
            n += chunk.count(b"\n")


def _tail(path: Path, size: int = 4096) -> bytes:
    with open(path, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        end = fh.tell()
        fh.seek(max(0, end - size))
        return fh.read()


def _truncated(path: Path, detail: str) -> ReadError:
    return ReadError(f"input '{path.name}' is truncated ({detail}); copy or export it again")


def _check_text_lines(path: Path, offset: int, need: int, what: str) -> None:
    lines = _count_newlines(path, offset)
    if not _tail(path, 1).endswith(b"\n"):
        lines += 1
    if lines < need:
        raise _truncated(path, f"{lines} of {need} {what} lines")


def _check_last_line(path: Path) -> None:
    """A text file cut mid-line ends in a line shorter than the one before."""
    tail = _tail(path)
    if not tail or tail.endswith(b"\n") or tail.endswith(b"\r"):
        return
    lines = tail.splitlines()
    if len(lines) < 2:
        return
    last = lines[-1].replace(b",", b" ").replace(b";", b" ").split()
    prev = lines[-2].replace(b",", b" ").replace(b";", b" ").split()
    if _suffix(path) == ".obj":
        need = {b"v": 4, b"vn": 4, b"vt": 3, b"f": 4}.get(last[0] if last else b"", 0)
        if len(last) < need or (last and last[0] == b"f" and last[-1].endswith(b"/")):
            raise _truncated(path, "its last line is cut off")
        return
    if last and prev and prev[0] != b"#":
        if len(last) < len(prev):
            raise _truncated(path, "its last line is cut off")
        # Fixed-precision writers: a number cut short is shorter than every
        # number of its column in the lines before.
        before = [ln.replace(b",", b" ").replace(b";", b" ").split() for ln in lines[-6:-1]]
        col = [len(tok[len(last) - 1].lstrip(b"-")) for tok in before if len(tok) >= len(last)]
        if len(col) >= 3 and len(set(col)) == 1 and len(last[-1].lstrip(b"-")) < col[0]:
            raise _truncated(path, "its last line is cut off")


def _estimate_text_count(path: Path) -> int:
    """Lines in a text file, estimated from its size and its first 64 KB."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(65536)
    lines = max(1, head.count(b"\n"))
    return int(size / (len(head) / lines)) if len(head) >= 65536 else lines


def _check_ply(path: Path) -> tuple[str, int]:
    """Tell whether a PLY holds a mesh or a point cloud; refuse truncated or
    oversized ones. Returns (kind, vertex count)."""
    fmt, elements, header_bytes = _ply_header(path)
    counts = {name: count for name, count, _ in elements}
    n_vertex = counts.get("vertex", 0)
    if n_vertex == 0:
        raise GeometryError(f"input '{path.name}' has no vertices; re-export it with its geometry")
    _check_count(n_vertex, path)
    if fmt != "ascii":
        body = path.stat().st_size - header_bytes
        need = _ply_min_bytes(elements)
        if body < need:
            raise _truncated(path, f"{body} of at least {need} data bytes")
    else:
        _check_text_lines(path, header_bytes, sum(c for _, c, _ in elements), "data")
    return ("mesh" if counts.get("face", 0) > 0 else "points"), n_vertex


def _check_pcd(path: Path) -> None:
    with open(path, "rb") as fh:
        head = fh.read(65536)
    fields: dict[str, list[str]] = {}
    offset = None
    pos = 0
    for raw in head.split(b"\n"):
        pos += len(raw) + 1
        tok = raw.decode("ascii", "replace").split()
        if not tok or tok[0].startswith("#"):
            continue
        fields[tok[0].upper()] = tok[1:]
        if tok[0].upper() == "DATA":
            offset = pos
            break
    if offset is None or "DATA" not in fields or not fields["DATA"]:
        raise ReadError(f"input '{path.name}' has no valid PCD header; check the file or its "
                        "extension")
    try:
        points = int(fields.get("POINTS", [0])[0]) or (int(fields.get("WIDTH", [0])[0])
                                                        * int(fields.get("HEIGHT", [1])[0]))
        sizes = [int(x) for x in fields.get("SIZE", [])]
        counts = [int(x) for x in fields.get("COUNT", ["1"] * len(sizes))]
    except ValueError:
        raise ReadError(f"input '{path.name}' has a corrupt PCD header; re-export it") from None
    _check_count(points, path)
    data = fields["DATA"][0].lower()
    if data == "binary":
        need = points * sum(s * c for s, c in zip(sizes, counts))
        body = path.stat().st_size - offset
        if body < need:
            raise _truncated(path, f"{body} of {need} data bytes")
    elif data == "ascii":
        _check_text_lines(path, offset, points, "point")


def _check_off(path: Path) -> None:
    with open(path, "rb") as fh:
        head = fh.read(65536)
    tokens: list[str] = []
    pos = 0
    for raw in head.split(b"\n"):
        pos += len(raw) + 1
        line = raw.split(b"#")[0].decode("ascii", "replace").split()
        if not line:
            continue
        tokens += line
        if tokens and tokens[0].upper().endswith("OFF"):
            if len(tokens) >= 3:
                break
        else:
            raise ReadError(f"input '{path.name}' is not an OFF file (no 'OFF' header); check the "
                            "file or its extension")
    try:
        nv, nf = int(tokens[1]), int(tokens[2])
    except (IndexError, ValueError):
        raise ReadError(f"input '{path.name}' has a corrupt OFF header; re-export it") from None
    _check_count(nv, path)
    _check_text_lines(path, pos, nv + nf, "vertex and face")


def _check_stl(path: Path) -> None:
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(84)
    if size >= 84:
        n = int.from_bytes(head[80:84], "little")
        if size == 84 + 50 * n:
            _check_count(3 * n, path)
            return
    if head.lstrip().lower().startswith(b"solid"):
        if b"endsolid" not in _tail(path, 1024).lower():
            raise _truncated(path, "no 'endsolid' at the end")
        return
    if size >= 84 and size < 84 + 50 * n:
        raise _truncated(path, f"{size} of {84 + 50 * n} bytes")


def _check_glb(path: Path) -> None:
    with open(path, "rb") as fh:
        head = fh.read(12)
    if len(head) < 12 or head[:4] != b"glTF":
        raise ReadError(f"input '{path.name}' is not a GLB file (no 'glTF' magic); check the "
                        "file or its extension")
    length = int.from_bytes(head[8:12], "little")
    if path.stat().st_size < length:
        raise _truncated(path, f"{path.stat().st_size} of {length} bytes")


def _check_gltf(path: Path) -> None:
    import json

    try:
        with open(path, "rb") as fh:
            json.load(fh)
    except (ValueError, UnicodeDecodeError) as exc:
        raise ReadError(f"input '{path.name}' is not valid glTF JSON ({exc}); the file is "
                        "corrupt or truncated") from None


def _check_complete(path: Path, suffix: str) -> None:
    """Refuse truncated or oversized files of the other formats."""
    if suffix == ".pcd":
        _check_pcd(path)
    elif suffix == ".off":
        _check_off(path)
    elif suffix == ".stl":
        _check_stl(path)
    elif suffix == ".glb":
        _check_glb(path)
    elif suffix == ".gltf":
        _check_gltf(path)
    elif suffix in (".xyz", ".xyzn", ".pts", ".obj"):
        _check_count(_estimate_text_count(path), path)
        if suffix == ".pts" and _pts_has_count_line(path):
            with open(path, "rb") as fh:
                first = fh.readline()
            try:
                count = int(float(first.split()[0]))
            except (ValueError, IndexError):
                count = 0
            _check_count(count, path)
            _check_text_lines(path, len(first), count, "point")
        _check_last_line(path)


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
    try:
        if suffix == ".ply":
            kind, _ = _check_ply(p)
        else:
            kind = "mesh" if suffix in MESH_SUFFIXES else "points"
            _check_complete(p, suffix)
    except PermissionError:
        raise ReadError(f"input '{p}' cannot be read (permission denied); fix its "
                        "permissions") from None
    except OSError as exc:
        raise ReadError(f"input '{p.name}' cannot be read ({exc.strerror or exc})") from None
    why = ""
    try:
        if kind == "mesh":
            v, t, why = _read_mesh(p)
            n = None
            if len(t) == 0 and suffix != ".ply":
                if len(v) == 0:
                    raise ReadError(f"input '{p.name}' could not be parsed as a "
                                    f"{suffix[1:].upper()} mesh{_because(why)}; check the file "
                                    "or its extension")
                kind, t = "points", None
        else:
            v, n, why = _read_cloud(p)
            t = None
    except (RuntimeError, UnicodeDecodeError, ValueError) as exc:  # Open3D parse failures
        raise ReadError(f"input '{p.name}' could not be parsed ({exc}); check the file") from None
    if len(v) == 0:
        raise ReadError(f"input '{p.name}' could not be parsed or holds no points"
                        f"{_because(why)}; check the file or its extension")
    return geometry_from_arrays(v, t, n, path=str(p), kind=kind)


def _because(why: str) -> str:
    return f" ({why})" if why else ""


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
    # C-contiguous and writeable (Open3D's vectors refuse read-only arrays,
    # such as memory-mapped files): copied only when needed.
    v = np.require(np.asarray(vertices, dtype=np.float64), requirements=["C", "W"])
    if v.ndim != 2 or v.shape[1] != 3:
        raise GeometryError(f"{name} vertices must have shape (N, 3), got {v.shape}")
    _check_count(len(v), Path(path) if path else None)
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        raise GeometryError(f"{name} has {int(bad.sum())} points with NaN/inf coordinates; "
                            "remove them (or re-export without invalid pixels)")
    has_faces = triangles is not None and len(triangles) > 0
    # A mesh is sampled densely over its surface, so a coarse one that still
    # has the body's shape runs; a cloud is all there is.
    least = MIN_MESH_VERTICES if has_faces else MIN_POINTS
    if len(v) < least:
        what = "vertices; a whole-body mesh" if has_faces else "points; a whole body"
        raise GeometryError(f"{name} has only {len(v)} {what} needs at least {least}")
    t = None
    if triangles is not None and len(triangles) > 0:
        t = np.require(np.asarray(triangles, dtype=np.int64), requirements=["C", "W"])
        if t.ndim != 2 or t.shape[1] != 3 or t.min() < 0 or t.max() >= len(v):
            raise GeometryError(f"{name} has invalid triangle indices; re-export the mesh")
        # Vertices split per triangle (STL, glTF, game exports) are welded
        # so that the surface stays one connected piece.
        v, t = weld_vertices(v, t)
        if normals is not None and len(normals) != len(v):
            normals = None
    nrm = None
    if normals is not None and len(normals) == len(v):
        nrm = np.require(np.asarray(normals, dtype=np.float64), requirements=["C", "W"])
        if not np.isfinite(nrm).all():
            nrm = None
    extent = float(np.ptp(v, axis=0).max())
    if not (1e-3 < extent < 1e5):
        raise GeometryError(f"{name} spans {extent:g} units, not a body in m, cm or mm; "
                            "check the export scale")
    return InputGeometry(path=path, kind=kind or ("mesh" if t is not None else "points"),
                         vertices=v, triangles=t, normals=nrm)
