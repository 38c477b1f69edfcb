"""``o3dbody batch INPUTS... --out DIR``: many bodies on Dask (a local
cluster by default, a running one with --scheduler), a manifest, a results
table, an optional HTML report. See docs/batch.md."""

from __future__ import annotations

import argparse
import sys

from .options import add_frame_options, add_resolution


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--jobs must be an integer, got {text!r}") from None
    if not 1 <= n <= 1024:
        raise argparse.ArgumentTypeError(f"--jobs must be in 1..1024, got {n}")
    return n


def _memory(text: str):
    if text == "auto":
        return text
    from dask.utils import parse_bytes

    try:
        n = parse_bytes(text)
    except (ValueError, TypeError):
        raise argparse.ArgumentTypeError(f"--memory-limit must be a size such as 2GB or 1500MB, "
                                         f"got {text!r}") from None
    if n < 2**27:
        raise argparse.ArgumentTypeError(f"--memory-limit {text} is below 128 MB; a worker "
                                         "needs about 300 MB for the libraries alone")
    return n


def add_parser(sub) -> None:
    p = sub.add_parser(
        "batch", help="many bodies on Dask: one output folder each, manifest, results table",
        description="Run the pipeline on many bodies in parallel worker processes (Dask): "
                    "DIR/<stem>/ per body as 'o3dbody run' writes it, DIR/manifest.csv "
                    "(appended as bodies finish), DIR/results.csv, and with --report "
                    "DIR/report/index.html. Exit 0 when every body succeeded, 9 when any "
                    "failed (see the manifest).")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="body files, folders (searched recursively for PLY OBJ STL OFF glTF GLB "
                        "PCD XYZ XYZN PTS) or glob patterns")
    p.add_argument("--out", required=True, metavar="DIR", help="the batch's output folder")
    p.add_argument("--jobs", type=_jobs, default=None, metavar="N",
                   help="worker processes of the local cluster (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:port) whose workers run the bodies "
                        "instead of a local cluster")
    p.add_argument("--transfer", default="path", choices=("path", "bytes"),
                   help="path (default): workers read inputs and write outputs at the same "
                        "paths (this machine or a shared file system); bytes: inputs and "
                        "outputs travel through Dask")
    p.add_argument("--resume", action="store_true",
                   help="skip bodies the manifest lists as done with the same file bytes "
                        "(sha256) and options; rerun failures")
    p.add_argument("--timeout", type=_positive, default=300.0, metavar="SECONDS",
                   help="abandon a body running longer (default 300)")
    p.add_argument("--memory-limit", type=_memory, default="auto", metavar="SIZE",
                   help="per local worker, e.g. 2GB: a worker over it is restarted and its body "
                        "retried once (default auto: the machine's memory / N)")
    p.add_argument("--report", action="store_true",
                   help="also write DIR/report/index.html (table, thumbnails, histograms)")
    add_frame_options(p, note="every input: ")
    add_resolution(p)
    p.add_argument("--strict", action="store_true",
                   help="as 'o3dbody run --strict', for every body")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (there is none when stderr is not a terminal either); "
                        "the final one-line summary is still printed")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..batch.engine import BATCH_FAILED, run_batch
    from ..batch.progress import BatchBar, show_progress

    bar = BatchBar(sys.stderr) if show_progress(sys.stderr, args.quiet) else None
    summary = run_batch(
        args.inputs, args.out,
        options={"up": args.up, "front": args.front, "units": args.units,
                 "resolution": args.resolution, "strict": bool(args.strict)},
        jobs=args.jobs, scheduler=args.scheduler, timeout=args.timeout, resume=args.resume,
        report=args.report, transfer=args.transfer, memory_limit=args.memory_limit,
        progress=bar)
    print(summary.line(), flush=True)
    return 0 if summary.all_ok else BATCH_FAILED


def run_several(args) -> int:
    """``o3dbody run A B C [--out DIR]``: the inputs one after the other in
    this process (no Dask), each as a single ``run`` (output folder checked
    and its stale body.json removed before its pipeline) into ``DIR/<stem>/``
    (stems made unique as in a batch) or, without --out, ``./<stem>.o3dbody/``.

    A failing input prints its one line (``o3dbody: error: INPUT: ...``) and
    the others still run; the exit code is the first failure's (0 when all
    succeeded).
    """
    from pathlib import Path

    from ..batch.inputs import unique_stems
    from ..batch.progress import StageLine, show_progress
    from ..errors import O3dBodyError
    from ..io.bundle import prepare_output, write_bundle
    from ..pipeline import process

    srcs = [Path(a) for a in args.input]
    stems = unique_stems([p.absolute() for p in srcs])
    code = 0
    for src, stem in zip(srcs, stems):
        out = Path(args.out) / stem if args.out else Path.cwd() / f"{stem}.o3dbody"
        stages = StageLine(src.name) if show_progress(quiet=args.quiet) else None
        try:
            prepare_output(out)
            result = process(src, up=args.up, front=args.front, units=args.units,
                             resolution=args.resolution, strict=args.strict, progress=stages)
            if stages:
                stages("write")
            body_json = write_bundle(result, out, input_path=str(src.resolve()))
        except O3dBodyError as exc:
            line, failed = f"error: {src}: {exc}", exc.exit_code
        except MemoryError:
            line, failed = f"error: {src}: out of memory; downsample the input first", 4
        except Exception as exc:
            if args.debug:
                raise
            msg = str(exc).splitlines()[0] if str(exc) else ""
            line, failed = (f"internal error: {src}: {type(exc).__name__}: {msg} "
                            "(a bug; rerun with --debug and report it)"), 1
        else:
            line, failed = None, 0
            if not args.quiet:
                print(f"o3dbody: wrote {body_json}", flush=True)
        finally:
            if stages:
                stages.clear()
        if failed:
            sys.stderr.write(f"o3dbody: {line}\n")
            code = code or failed
    return code
