"""The inputs of a batch: files, folders and globs resolved to a sorted list
of files, each with a stem unique in the batch (its output folder's name).
"""

from __future__ import annotations

import glob
import hashlib
from pathlib import Path

from ..errors import InputError
from ..io.read import MESH_SUFFIXES, POINT_SUFFIXES

__all__ = ["SUFFIXES", "collect_inputs", "unique_stems", "file_sha256"]

#: Extensions a folder is searched for (case-insensitive).
SUFFIXES = tuple(sorted(set(MESH_SUFFIXES + POINT_SUFFIXES)))

#: Files beside the bodies that are never bodies themselves, though their
#: extension could say so (the simulator's and the rig's sidecars).
_NOT_BODIES = (".labels.npz", ".truth.json")


def _wanted(path: Path) -> bool:
    return path.is_file() and path.suffix.lower() in SUFFIXES


def collect_inputs(specs) -> list[Path]:
    """Files named by ``specs``, absolute, without duplicates, sorted.

    Parameters
    ----------
    specs : iterable of str or Path
        A file (taken whatever its extension: the reader says what is
        wrong with it), a folder (searched recursively for
        :data:`SUFFIXES`, hidden entries skipped) or a glob pattern
        (``scans/*.ply``, ``**`` recursive).

    Returns
    -------
    list of Path

    Raises
    ------
    InputError
        A spec matches nothing, or there is no input at all.
    """
    found: dict[Path, None] = {}
    for spec in specs:
        s = str(spec)
        p = Path(s)
        if p.is_dir():
            hits = sorted(q for q in p.rglob("*") if _wanted(q)
                          and not any(part.startswith(".") for part in q.relative_to(p).parts))
            if not hits:
                raise InputError(f"folder '{p}' holds no body file "
                                 f"({' '.join(SUFFIXES)}); check the path")
        elif p.exists():
            hits = [p]
        elif glob.has_magic(s):
            hits = sorted(Path(q) for q in glob.glob(s, recursive=True) if _wanted(Path(q)))
            if not hits:
                raise InputError(f"pattern '{s}' matches no body file; check the pattern")
        else:
            raise InputError(f"input '{s}' does not exist; pass files, folders or globs")
        for q in hits:
            found[q.resolve()] = None
    if not found:
        raise InputError("no inputs given; pass files, folders or globs")
    return sorted(found)


def unique_stems(paths) -> list[str]:
    """One output-folder name per input, unique in the batch, stable (it
    depends only on the set of paths, not on their order).

    The file's stem (``scan.ply`` -> ``scan``), as ``o3dbody run`` names its
    default folder. Stems that clash get their parent folders' names in
    front, one level at a time, until they differ (``a/scan.ply`` ->
    ``a_scan``, ``b/scan.ply`` -> ``b_scan``); files of one folder that
    differ only by extension get it at the end (``scan_ply``,
    ``scan_obj``); a name still taken gets ``-2``, ``-3`` ... in path order.

    Parameters
    ----------
    paths : sequence of Path

    Returns
    -------
    list of str
        In the order of ``paths``.
    """
    paths = [Path(p) for p in paths]
    depth = {p: 0 for p in paths}
    ext = {p: False for p in paths}

    def name(p: Path) -> str:
        folders = [q.name for q in p.parents if q.name][:depth[p]][::-1]
        s = "_".join([*folders, p.stem])
        return f"{s}_{p.suffix.lstrip('.').lower()}" if ext[p] else s

    for _ in range(4 * len(paths) + 4):
        groups: dict[str, list[Path]] = {}
        for p in paths:
            groups.setdefault(name(p), []).append(p)
        changed = False
        for group in (g for g in groups.values() if len(g) > 1):
            if len({p.parent for p in group}) == 1 or any(
                    depth[p] >= len([q for q in p.parents if q.name]) for p in group):
                for p in group:
                    changed |= not ext[p]
                    ext[p] = True
            else:
                for p in group:
                    depth[p] += 1
                changed = True
        if not changed:
            break
    names, taken = {}, {}
    for p in sorted(paths):
        n = name(p)
        taken[n] = taken.get(n, 0) + 1
        names[p] = n if taken[n] == 1 else f"{n}-{taken[n]}"
    return [names[p] for p in paths]


def file_sha256(path, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's bytes (the manifest's identity of an input).

    Raises
    ------
    OSError
        The file cannot be read.
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(chunk):
            h.update(block)
    return h.hexdigest()
