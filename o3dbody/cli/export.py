"""``o3dbody export OUTDIR``: add the rigged model (body.glb, skeleton.bvh)
to an output folder (docs/rig.md)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser(
        "export", help="write body.glb and skeleton.bvh into an output folder",
        description="Write the rigged sweep as glTF (body.glb: metres, Y up, facing +Z, "
                    "skin with the contract's joints) and the skeleton as BVH "
                    "(skeleton.bvh, the input's units) into a folder written by 'o3dbody run' "
                    "(which already writes both; this is for folders from elsewhere, e.g. "
                    "'o3dbody edit' or older runs).")
    p.add_argument("folder", metavar="OUTDIR", help="a folder written by 'o3dbody run'")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..rig.folder import export_folder

    body = export_folder(args.folder)
    if not args.quiet:
        print(f"o3dbody: wrote body.glb and skeleton.bvh in {body.parent}")
    return 0
