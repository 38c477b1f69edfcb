"""``o3dbody run INPUT``: the whole pipeline on one body, outputs to a folder."""

from __future__ import annotations

from pathlib import Path

from .options import add_frame_options, add_resolution


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="feature points, skeleton and sweep surface of one body",
                       description="Run the pipeline on a human mesh or raw scan.")
    p.add_argument("input", metavar="INPUT", nargs="+",
                   help="mesh (PLY OBJ STL OFF glTF GLB) or point cloud (PLY PCD XYZ XYZN PTS); "
                        "several run one after the other in this process (docs/batch.md)")
    p.add_argument("--out", metavar="DIR", help="output folder (default ./<input stem>.o3dbody/); "
                                               "with several inputs DIR/<stem>/ each")
    add_frame_options(p)
    add_resolution(p)
    p.add_argument("--strict", action="store_true",
                   help="all or nothing: estimate no joint a rule cannot find, and fail (exit 7) "
                        "when the wire frame or sweep cannot be built")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    if len(args.input) > 1:
        from .batch import run_several

        return run_several(args)
    from ..batch.progress import StageLine, show_progress
    from ..io.bundle import prepare_output, write_bundle
    from ..pipeline import process

    src = Path(args.input[0])
    out = Path(args.out) if args.out else Path.cwd() / f"{src.stem}.o3dbody"
    stages = StageLine(src.name) if show_progress(quiet=args.quiet) else None
    # Before the pipeline: an unwritable target fails in a second, not after
    # the whole run, and a stale body.json goes now, so that a run that
    # fails or is killed at any later point leaves none to be taken for its
    # result (write_bundle puts the new one in place last).
    prepare_output(out)
    try:
        result = process(src, up=args.up, front=args.front, units=args.units,
                         resolution=args.resolution, strict=args.strict, progress=stages)
        if stages:
            stages("write")
        body_json = write_bundle(result, out, input_path=str(src.resolve()))
    finally:
        if stages:
            stages.clear()
    if not args.quiet:
        print(f"o3dbody: wrote {body_json}")
    return 0
