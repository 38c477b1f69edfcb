"""``o3dbody stack OUTDIR... --out shapes.npz``: the same-topology sweeps,
joints and measurements of many bodies as arrays ready for PCA (docs/rig.md)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser(
        "stack", help="stack many bodies' sweeps, joints and measurements for PCA",
        description="Stack the sweeps (same vertex numbering on every body of one "
                    "resolution), joints and measurements of output folders into one .npz: "
                    "vertices (B, V, 3) and joints (B, J, 3) in each body's rig frame "
                    "(metres, X left, Y up, Z front, origin on the floor below the pelvis), "
                    "triangles (F, 3), measurements (B, M) in SI units. See docs/rig.md.")
    p.add_argument("folders", nargs="+", metavar="OUTDIR", help="folders written by 'o3dbody run'")
    p.add_argument("--out", required=True, metavar="FILE", help="the .npz to write")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..errors import OutputError
    from ..io.bundle import atomic_write
    from ..rig.stack import stack_bytes, stack_folders

    out = Path(args.out)
    if out.is_dir():
        raise OutputError(f"'{out}' is a folder; --out takes a file name such as shapes.npz")
    if not out.parent.exists():
        raise OutputError(f"cannot write '{out}': folder '{out.parent}' does not exist")
    st = stack_folders(args.folders)
    data = stack_bytes(st)
    try:
        atomic_write(out, lambda p: p.write_bytes(data))
    except OSError as exc:
        raise OutputError(f"cannot write '{out}': {exc.strerror or exc}") from None
    if not args.quiet:
        B, V, _ = st.vertices.shape
        print(f"o3dbody: wrote {out} ({B} bodies x {V} vertices, {st.joints.shape[1]} joints, "
              f"{st.measurements.shape[1]} measurements)")
    return 0
