"""``DIR/manifest.csv``: one row per finished attempt at a body, appended as
results arrive, read back by ``--resume``.

A row is written and flushed (``fsync``) the moment its body is done, so a
batch killed at any point leaves a manifest of everything it finished; a
torn last line (the process killed mid-write) is skipped on reading. The
latest row of an input wins.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from ..errors import OutputError

__all__ = ["MANIFEST", "COLUMNS", "Row", "options_key", "append_row", "read_manifest",
           "latest_rows"]

#: The manifest's file name in the batch's output folder.
MANIFEST = "manifest.csv"


@dataclass(frozen=True)
class Row:
    """One body's outcome.

    Attributes
    ----------
    input : str
        Absolute path of the input as the client saw it.
    sha256 : str
        Of the input's bytes.
    stem : str
        Its output folder ``DIR/<stem>/``.
    status : {'ok', 'failed', 'timeout', 'died'}
        ``failed``: the pipeline refused it (exit code and message say why);
        ``timeout``: abandoned after ``--timeout`` seconds; ``died``: its
        worker died twice running it (killed, out of memory).
    exit_code : int
        0, a typed error's code (:data:`o3dbody.errors.EXIT_CODES`),
        :data:`o3dbody.batch.engine.TIMEOUT_EXIT` or
        :data:`o3dbody.batch.engine.DIED_EXIT`.
    message : str
        One line ('' when ok).
    seconds : float
        Wall time of the body on its worker (for a timeout: the time waited).
    cpu_seconds : float
        CPU time (user + system) of the worker process while it ran the
        body: what the body costs when the machine is shared.
    peak_mb : float
        The worker's peak resident memory while it ran this body (MB, 2**20
        bytes; 0 when not measured).
    version : str
        o3dbody's version on the worker.
    options : str
        :func:`options_key` of the options it ran with.
    attempts : int
        Times the body was started (2 after a worker died once).
    worker : str
        The worker's address.
    finished : str
        UTC time the client recorded the row (ISO 8601).
    """

    input: str
    sha256: str
    stem: str
    status: str
    exit_code: int
    message: str
    seconds: float
    cpu_seconds: float
    peak_mb: float
    version: str
    options: str
    attempts: int = 1
    worker: str = ""
    finished: str = ""


#: Column order of manifest.csv.
COLUMNS = tuple(f.name for f in fields(Row))


def options_key(options: dict) -> str:
    """The options that change a body's outputs as one canonical string
    (``key=value`` pairs sorted by key, ``;``-joined): two runs with equal
    keys and equal input bytes give the same outputs."""
    return ";".join(f"{k}={options[k]}" for k in sorted(options))


def append_row(path, row: Row) -> None:
    """Append one row (the header first when the file is new or empty),
    flushed to disk before returning.

    Raises
    ------
    OutputError
        The manifest cannot be written.
    """
    path = Path(path)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    try:
        new = not path.exists() or path.stat().st_size == 0
        if new:
            w.writerow(COLUMNS)
        w.writerow([_cell(v) for v in asdict(row).values()])
        with open(path, "a", newline="", encoding="utf-8") as fh:
            fh.write(buf.getvalue())
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise OutputError(f"cannot write '{path}': {exc.strerror or exc}; "
                          "choose another --out folder") from None


def _cell(v):
    if isinstance(v, float):
        return f"{v:.3f}"
    return " ".join(str(v).split()) if isinstance(v, str) else v


def read_manifest(path) -> list[Row]:
    """Every complete row of a manifest, in file order ([] when missing).

    Rows that do not parse (a line torn by a kill, a hand edit) are skipped.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise OutputError(f"cannot read '{path}': {exc.strerror or exc}") from None
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]  # the torn last line
    rows = []
    for rec in csv.DictReader(io.StringIO(text)):
        try:
            rows.append(Row(
                input=rec["input"], sha256=rec["sha256"], stem=rec["stem"],
                status=rec["status"], exit_code=int(rec["exit_code"]), message=rec["message"],
                seconds=float(rec["seconds"]), cpu_seconds=float(rec.get("cpu_seconds") or 0),
                peak_mb=float(rec["peak_mb"]),
                version=rec["version"], options=rec["options"],
                attempts=int(rec.get("attempts") or 1), worker=rec.get("worker") or "",
                finished=rec.get("finished") or ""))
        except (KeyError, TypeError, ValueError):
            continue
    return rows


def latest_rows(rows) -> dict[tuple[str, str, str], Row]:
    """(stem, sha256, options) -> the latest row with that key."""
    out: dict[tuple[str, str, str], Row] = {}
    for r in rows:
        out[(r.stem, r.sha256, r.options)] = r
    return out
