"""``o3dbody morph OUT_A OUT_B (--t T | --steps N) --out DIR``: section-by-
section morphing between two bodies (docs/deform.md)."""

from __future__ import annotations

import argparse


def _fraction(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--t must be a number in 0..1, got {text!r}") from None
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"--t must be in 0..1, got {text!r}")
    return x


def _steps(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--steps must be an integer, got {text!r}") from None
    if not 2 <= n <= 1000:
        raise argparse.ArgumentTypeError(f"--steps must be in 2..1000, got {n}")
    return n


def add_parser(sub) -> None:
    p = sub.add_parser(
        "morph", help="interpolate two bodies section by section",
        description="Morph body A into body B (two folders written by 'o3dbody run' at the "
                    "same --resolution): frames by slerp, centres along the structure, "
                    "contours in their section frames, joints along. --t T writes the body "
                    "at T (0 = A, 1 = B) to DIR; --steps N writes N bodies at T = 0, "
                    "1/(N-1) ... 1 to DIR/step_000 ... Every output is a normal folder "
                    "('o3dbody view DIR'), with the same sweep triangle list.")
    p.add_argument("a", metavar="OUT_A", help="first body's folder")
    p.add_argument("b", metavar="OUT_B", help="second body's folder")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--t", type=_fraction, metavar="T", help="one body at T in 0..1")
    g.add_argument("--steps", type=_steps, metavar="N", help="N bodies from A to B")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..deform.morph import morph_structures
    from ..deform.output import write_structure
    from ..deform.structure import read_structure
    from ..io.bundle import check_targets

    out = Path(args.out)
    check_targets(out, ())
    A = read_structure(args.a)
    B = read_structure(args.b)
    if args.t is not None:
        jobs = [(args.t, out)]
    else:
        n = args.steps
        jobs = [(i / (n - 1), out / f"step_{i:03d}") for i in range(n)]
    # every step's structure first: a bad pair fails before anything is written
    first = morph_structures(A, B, jobs[0][0])
    for k, (t, folder) in enumerate(jobs):
        st = first if k == 0 else morph_structures(A, B, t)
        derived = {"from": [str(args.a), str(args.b)], "morph": {"t": float(t)}}
        body = write_structure(st, folder, derived)
        if not args.quiet and args.t is not None:
            print(f"o3dbody: wrote {body}")
    if not args.quiet and args.t is None:
        print(f"o3dbody: wrote {len(jobs)} bodies to {out}/step_000 ... step_{len(jobs) - 1:03d}")
    return 0
