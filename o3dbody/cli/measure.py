"""``o3dbody measure INPUT... --csv OUT.csv``: the measurement table of many
bodies, one CSV row each (docs/measurements.md).

Every input runs through the same pipeline as ``o3dbody run``; a folder
stands for the mesh and point-cloud files in it. An input that fails gets
its row with the exit code and the one-line message, and the others go on;
the command exits non-zero at the end when any failed (the first failure's
code).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .options import add_frame_options


def add_parser(sub) -> None:
    p = sub.add_parser("measure", help="ISO 8559-1 body measurements of many bodies as CSV",
                       description="Measure bodies (meshes or raw scans): one CSV row per "
                                   "input, failures included with their exit code.")
    p.add_argument("inputs", metavar="INPUT", nargs="+",
                   help="mesh or point-cloud files, or folders of them")
    p.add_argument("--csv", metavar="OUT.csv", required=True,
                   help="the table to write ('-' for standard output)")
    add_frame_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def _expand(inputs) -> list[Path]:
    """Files as given; a folder's mesh / point-cloud files, sorted."""
    from ..io.read import MESH_SUFFIXES, POINT_SUFFIXES

    known = set(MESH_SUFFIXES + POINT_SUFFIXES)
    out = []
    for s in inputs:
        p = Path(s)
        if p.is_dir():
            out.extend(sorted(q for q in p.iterdir()
                              if q.suffix.lower() in known and not q.name.startswith(".")))
        else:
            out.append(p)
    return out


def run(args) -> int:
    from ..errors import O3dBodyError, OutputError
    from ..io.bundle import atomic_write
    from ..measure.table import csv_text, error_row, row_of_doc
    from ..pipeline import process

    files = _expand(args.inputs)
    out = None if args.csv == "-" else Path(args.csv)
    if out is not None and (out.is_dir() or not out.absolute().parent.is_dir()):
        raise OutputError(f"cannot write '{out}': not a file in an existing folder; "
                          "choose another --csv")
    rows, first_error = [], 0
    for i, f in enumerate(files):
        try:
            doc = process(f, up=args.up, front=args.front, units=args.units).to_json()
            row = row_of_doc(doc)
            row["input"] = str(f)
        except O3dBodyError as exc:
            row = error_row(str(f), exc.exit_code, str(exc))
        except MemoryError:
            row = error_row(str(f), 4, "out of memory; downsample the input first")
        except Exception as exc:  # a bug on one input must not stop the others
            msg = str(exc).splitlines()[0] if str(exc) else ""
            row = error_row(str(f), 1, f"internal error: {type(exc).__name__}: {msg}")
        rows.append(row)
        if row["exit_code"] and not first_error:
            first_error = int(row["exit_code"])
        if not args.quiet:
            state = "ok" if not row["exit_code"] else f"exit {row['exit_code']}: {row['message']}"
            sys.stderr.write(f"o3dbody: [{i + 1}/{len(files)}] {f}: {state}\n")
    text = csv_text(rows)
    if out is None:
        sys.stdout.write(text)
    else:
        try:
            atomic_write(out, lambda tmp: Path(tmp).write_text(text))
        except OSError as exc:
            raise OutputError(f"cannot write '{out}': {exc.strerror or exc}; "
                              "choose another --csv") from None
    failed = sum(1 for r in rows if r["exit_code"])
    if failed:
        sys.stderr.write(f"o3dbody: {failed} of {len(rows)} inputs failed; their rows say why\n")
    return first_error
