"""The output bundle: the folder ``o3dbody run`` writes (body.json and the
files it lists), written and read back in one place.

Writing goes through a registry of writers (:data:`WRITERS`): each has a
role (its key in body.json's ``files``), a file name and a function that
writes it from a :class:`o3dbody.result.BodyResult`; exporters join it with
:func:`register_writer`.

The folder commits as a whole, body.json being the commit mark: every target
is checked before anything is written (:func:`check_targets`), every file is
first written to a temporary in the folder (named ``.o3dbody-tmp-<pid>-...``
so that a later run removes those a killed run left, :func:`remove_temporaries`),
and only when all are complete does the commit drop the old body.json, rename
the files into place and rename body.json last, with SIGINT and SIGTERM held
for those few renames. A reader that trusts a folder only with a body.json
sees one complete set or none.

Everything in the bundle is in the input's frame and units.
"""

from __future__ import annotations

import json
import os
import signal
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import OutputError, ReadError

__all__ = ["BODY_JSON", "TMP_PREFIX", "Writer", "WRITERS", "register_writer", "atomic_write",
           "check_targets", "remove_temporaries", "EXPORTER_MODULES", "load_exporters",
           "prepare_output", "write_bundle", "commit_files", "Bundle", "read_doc", "read_bundle"]

#: The bundle's index file: a folder is a bundle when it holds one.
BODY_JSON = "body.json"

#: Start of every temporary file's name: ``.o3dbody-tmp-<pid>-<random>-<name>``.
TMP_PREFIX = ".o3dbody-tmp-"


@contextmanager
def _signals_held():
    """SIGINT and SIGTERM wait until the block is done, then are delivered to
    the handlers that were in place: a commit's renames or a clean-up are
    never cut half way. Only the main thread can change handlers; elsewhere
    this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(signum)
        if handler is not None and handler is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, lambda n, f: held.append(n))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)


def _temporary(path: Path) -> Path:
    """A new empty temporary file next to ``path``: it names this process
    (so :func:`remove_temporaries` can tell a live run's from an orphan) and
    ends with ``path``'s name (Open3D's writers pick the format from the
    suffix)."""
    fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", suffix=f"-{path.name}",
                               dir=path.parent)
    os.close(fd)
    return Path(tmp)


def _owner(name: str) -> int | None:
    """The process id in a temporary's name, None if there is none."""
    pid = name[len(TMP_PREFIX):].split("-", 1)[0]
    return int(pid) if pid.isdigit() else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:
        return False
    return True


def remove_temporaries(folder, *, mine_only: bool = False) -> list[Path]:
    """Remove o3dbody's temporary files from a folder.

    Parameters
    ----------
    folder : path
    mine_only : bool
        Only this process's (its clean-up after a failure); otherwise also
        every one whose process no longer runs (orphans of a killed run).
        A live process's temporaries are left alone, so that a second run
        into the same folder does not break the first one's writing.

    Returns
    -------
    list of Path
        The files removed (none for a missing folder).
    """
    folder = Path(folder)
    try:
        names = [n for n in os.listdir(folder) if n.startswith(TMP_PREFIX)]
    except OSError:
        return []
    me = os.getpid()
    removed = []
    for name in names:
        pid = _owner(name)
        if pid == me or (not mine_only and (pid is None or not _alive(pid))):
            p = folder / name
            try:
                if not p.is_dir():
                    p.unlink()
                    removed.append(p)
            except OSError:
                pass
    return removed


def _public_mode(path: Path) -> None:
    """mkstemp makes 0600 files; outputs get the usual umask-based mode."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Write through a temporary file in the same folder, then rename, so a
    reader never sees a partial file. ``write(tmp_path)`` produces it; on any
    failure or signal the temporary is removed and ``path`` is untouched."""
    path = Path(path)
    tmp = None
    try:
        tmp = _temporary(path)
        write(tmp)
        _public_mode(tmp)
        os.replace(tmp, path)
    except BaseException:
        with _signals_held():
            if tmp is not None and tmp.exists():
                tmp.unlink()
            remove_temporaries(path.parent, mine_only=True)
        raise


def check_targets(out, names=None) -> None:
    """Check, before anything is written, that a run can write its files.

    Reads the file system and changes nothing.

    Parameters
    ----------
    out : path
        The output folder; it may be missing (then the nearest existing
        folder above it must be writable, as the run will create it).
    names : iterable of str, optional
        The files to write in it (default: every registered writer's and
        body.json); ``()`` checks the folder alone.

    Raises
    ------
    OutputError
        The folder is a file or cannot be written or created, or a target is
        a folder or read-only.
    """
    out = Path(out)
    if names is None:
        load_exporters()
        names = [w.filename for w in WRITERS.values()] + [BODY_JSON]
    if out.is_dir():
        if not os.access(out, os.W_OK | os.X_OK):
            raise OutputError(f"cannot write to '{out}': permission denied; "
                              "choose another --out folder")
    elif out.exists() or out.is_symlink():
        raise OutputError(f"'{out}' is a file, not a folder; choose another --out folder")
    else:
        above = out.absolute().parent
        while not above.exists() and above != above.parent:
            above = above.parent
        if not above.is_dir():
            raise OutputError(f"cannot create '{out}': '{above}' is a file; "
                              "choose another --out folder")
        if not os.access(above, os.W_OK | os.X_OK):
            raise OutputError(f"cannot create '{out}': permission denied in '{above}'; "
                              "choose another --out folder")
        return
    for name in names:
        p = out / name
        if p.is_dir():
            raise OutputError(f"'{p}' is a folder, not a file; remove it or choose another "
                              "--out folder")
        if p.exists() and not os.access(p, os.W_OK):
            raise OutputError(f"'{p}' is read-only; make it writable or choose another "
                              "--out folder")


def prepare_output(out) -> None:
    """Ready an output folder for a run, before the pipeline: fail fast when
    it cannot be written, and leave nothing a script could take for this
    run's result.

    Checks the folder, removes the temporaries of runs that no longer run
    and a stale body.json (a failed run must not leave an older result
    looking like its own), then checks every target. Creates nothing.

    Raises
    ------
    OutputError
        As :func:`check_targets`, or the stale body.json cannot be removed.
    """
    out = Path(out)
    check_targets(out, ())
    if out.is_dir():
        remove_temporaries(out)
        body = out / BODY_JSON
        if not body.is_dir():
            try:
                body.unlink(missing_ok=True)
            except OSError as exc:
                raise OutputError(f"cannot remove the stale '{body}': {exc.strerror or exc}; "
                                  "choose another --out folder") from None
    check_targets(out)


@dataclass(frozen=True)
class Writer:
    """One file of the bundle.

    Attributes
    ----------
    role : str
        Its key in body.json's ``files``.
    filename : str
    write : callable ``(result, path) -> None``
        Writes the file at ``path`` (a temporary name; Open3D's writers pick
        the format from the suffix, which the temporary name keeps).
    wanted : callable ``(result) -> bool``
        Whether this result has anything to write.
    """

    role: str
    filename: str
    write: Callable
    wanted: Callable = field(default=lambda result: True)


#: role -> Writer, in writing order.
WRITERS: dict[str, Writer] = {}


def register_writer(role: str, filename: str, wanted: Callable | None = None):
    """Decorator adding ``write(result, path)`` to :data:`WRITERS`."""
    def deco(fn):
        WRITERS[role] = Writer(role, filename, fn, wanted or (lambda result: True))
        return fn
    return deco


@register_writer("clean", "clean.ply")
def _write_clean(result, path: Path) -> None:
    """Cleaned body: xyz, outward normals and the per-point part label
    (:data:`o3dbody.landmarks.PARTS`) as an int property 'part'."""
    import open3d as o3d

    parts = result.parts if result.parts is not None else np.full(len(result.points), -1)
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(np.asarray(result.clean.points, np.float64)))
    pcd.point.normals = o3d.core.Tensor(np.asarray(
        result.frame.directions_to_input(result.normals), np.float64))
    pcd.point.part = o3d.core.Tensor(np.asarray(parts, np.int32)[:, None])
    if not o3d.t.io.write_point_cloud(str(path), pcd, write_ascii=False):
        raise OutputError(f"cannot write {path}")


def _write_lines(path: Path, points, edges) -> None:
    """Points as vertices, edges as PLY 'edge' elements (a line set)."""
    import open3d as o3d

    ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(points, float)),
                              o3d.utility.Vector2iVector(np.asarray(edges, np.int32)))
    if not o3d.io.write_line_set(str(path), ls, write_ascii=True):
        raise OutputError(f"cannot write {path}")


@register_writer("skeleton", "skeleton.ply", wanted=lambda r: bool(r.joints))
def _write_skeleton(result, path: Path) -> None:
    """Joints as vertices, bones as edges."""
    names = list(result.joints)
    pts = result.frame.to_input(np.array([result.joints[n] for n in names]))
    edges = [(names.index(a), names.index(b)) for a, b in result.bones]
    _write_lines(path, pts, edges if edges else np.zeros((0, 2), int))


@register_writer("sweep", "sweep.ply", wanted=lambda r: r.sweep is not None)
def _write_sweep(result, path: Path) -> None:
    """The sweep surface with vertex normals."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.asarray(result.frame.to_input(result.sweep.vertices), float)),
        o3d.utility.Vector3iVector(np.asarray(result.sweep.triangles, np.int32)))
    m.compute_vertex_normals()
    if not o3d.io.write_triangle_mesh(str(path), m, write_ascii=False):
        raise OutputError(f"cannot write {path}")


@register_writer("wireframe", "wireframe.ply", wanted=lambda r: r.wireframe is not None)
def _write_wireframe(result, path: Path) -> None:
    """The sections as closed polylines and the parts' centre lines."""
    pts, edges = result.wireframe.lines()
    _write_lines(path, result.frame.to_input(pts), edges)


#: Modules outside o3dbody.io that register writers of their own (imported
#: on the first write, so that reading a bundle does not pay for them).
EXPORTER_MODULES = ("o3dbody.measure.files", "o3dbody.rig.files", "o3dbody.deform.files")


def load_exporters() -> None:
    """Import :data:`EXPORTER_MODULES`, whose writers join :data:`WRITERS`."""
    import importlib

    for name in EXPORTER_MODULES:
        importlib.import_module(name)


def _commit(staged: list[tuple[Path, Path]], body: Path) -> None:
    """Rename the complete temporaries into place, body.json (the last pair)
    last, after dropping the old body.json: until the new one is in place
    the folder has none, so a reader never takes a mix for a set."""
    with _signals_held():
        body.unlink(missing_ok=True)
        for tmp, final in staged:
            os.replace(tmp, final)


def write_bundle(result, out, input_path: str | None = None) -> Path:
    """Write every file of a result's bundle, then its body.json, as one
    commit: the folder ends with the complete new set, or (on any error or
    signal) as it was, less its own temporaries.

    Parameters
    ----------
    result : o3dbody.result.BodyResult
    out : path
        The folder (created if missing).
    input_path : str, optional
        Recorded as body.json's ``input_path`` (the viewer's raw layer).

    Returns
    -------
    Path
        body.json.

    Raises
    ------
    OutputError
        The folder or a file in it cannot be written (checked before
        anything is written: :func:`check_targets`).
    """
    out = Path(out)
    load_exporters()
    writers = [w for w in WRITERS.values() if w.wanted(result)]
    # Roles are listed in body.json's files as they are staged, so that
    # body.json (built last) names exactly the files of this commit.
    jobs: dict[str, Callable[[Path], None]] = {}
    for w in writers:
        def job(tmp, w=w):
            w.write(result, tmp)
            result.files[w.role] = w.filename
        jobs[w.filename] = job

    def document() -> dict:
        doc = result.to_json()
        if input_path is not None:
            doc["input_path"] = input_path
        return doc

    return commit_files(out, jobs, document)


def commit_files(out, writers: dict, doc) -> Path:
    """Write files and then body.json into a folder as one commit: the
    folder ends with the complete new set, or (on any error or signal) as it
    was, less its own temporaries.

    Every target is checked first (:func:`check_targets`); every file is
    written to a temporary in the folder; then the old body.json is dropped,
    the files are renamed into place and body.json last, with SIGINT and
    SIGTERM held for those renames.

    Parameters
    ----------
    out : path
        The folder (created if missing).
    writers : dict of file name -> ``write(path)``
        Each writes its file at the temporary path it is given.
    doc : dict or callable returning a dict
        body.json (a callable is called after every file is written).

    Returns
    -------
    Path
        body.json.

    Raises
    ------
    OutputError
        The folder or a file in it cannot be written.
    """
    out = Path(out)
    check_targets(out, list(writers) + [BODY_JSON])
    body = out / BODY_JSON
    staged: list[tuple[Path, Path]] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        remove_temporaries(out)
        for name, write in writers.items():
            tmp = _temporary(out / name)
            staged.append((tmp, out / name))
            write(tmp)
            _public_mode(tmp)
        document = doc() if callable(doc) else doc
        tmp = _temporary(body)
        staged.append((tmp, body))
        tmp.write_text(json.dumps(document, indent=2) + "\n")
        _public_mode(tmp)
        _commit(staged, body)
    except BaseException as exc:
        with _signals_held():
            for tmp, _ in staged:
                if tmp.exists():
                    tmp.unlink()
            remove_temporaries(out, mine_only=True)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write to '{out}': {exc.strerror or exc}; "
                              "choose another --out folder") from None
        raise
    return body


@dataclass(frozen=True)
class Bundle:
    """An output folder read back.

    Attributes
    ----------
    path : Path
        The folder.
    doc : dict
        body.json (its ``joints`` numbered ``j0 ...`` from skeleton.ply when
        body.json has none).
    clean : (points (N, 3), normals (N, 3) or None, parts (N,) or None) or None
    wireframe : (points (P, 3), edges (E, 2)) or None
    sweep : (vertices (V, 3), triangles (F, 3), colours (V, 3) or None) or None
    notes : tuple of str
        Files that were listed but unusable.
    """

    path: Path
    doc: dict
    clean: tuple | None = None
    wireframe: tuple | None = None
    sweep: tuple | None = None
    notes: tuple = ()


def read_doc(out) -> dict:
    """body.json of an output folder, checked to be one.

    Raises
    ------
    ReadError
        Missing, not JSON, or not an o3dbody body.json.
    """
    body = Path(out) / BODY_JSON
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
    return doc


def read_bundle(out) -> Bundle:
    """Read an ``o3dbody run`` output folder (body.json and its files).

    Files that are absent (wireframe.ply and sweep.ply before those stages
    exist) leave their entry None.

    Raises
    ------
    ReadError
        body.json is missing or not an o3dbody body.json.
    """
    import open3d as o3d

    out = Path(out)
    doc = read_doc(out)
    files = doc.get("files") or {}
    notes: list[str] = []

    def file_of(role: str) -> Path | None:
        p = out / str(files.get(role, WRITERS[role].filename))
        return p if p.is_file() else None

    clean = None
    p = file_of("clean")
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
        p = file_of("skeleton")
        if p is not None:  # body.json without joint names: number them
            ls = o3d.io.read_line_set(str(p))
            pts = np.asarray(ls.points)
            doc = {**doc, "joints": {f"j{i}": list(q) for i, q in enumerate(pts)},
                   "bones": [[f"j{a}", f"j{b}"] for a, b in np.asarray(ls.lines)]}

    wire = None
    p = file_of("wireframe")
    if p is not None:
        ls = o3d.io.read_line_set(str(p))
        if len(ls.lines):
            wire = (np.asarray(ls.points), np.asarray(ls.lines))

    sweep = None
    p = file_of("sweep")
    if p is not None:
        m = o3d.io.read_triangle_mesh(str(p))
        if len(m.triangles):
            sweep = (np.asarray(m.vertices), np.asarray(m.triangles),
                     np.asarray(m.vertex_colors) if m.has_vertex_colors() else None)
    return Bundle(path=out, doc=doc, clean=clean, wireframe=wire, sweep=sweep, notes=tuple(notes))
