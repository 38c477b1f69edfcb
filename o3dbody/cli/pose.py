"""``o3dbody pose OUTDIR --set JOINT[.MOTION]=DEG ... --out NEWDIR``: pose a
body by joint angles (docs/rig.md)."""

from __future__ import annotations


def add_parser(sub) -> None:
    import argparse

    p = sub.add_parser(
        "pose", help="pose a body by joint angles about anatomical axes",
        description="Pose the rigged sweep of an 'o3dbody run' output folder and write a new\n"
                    "folder: the posed sweep.ply, skeleton, wire frame, cleaned points,\n"
                    "body.glb (the rig with the pose as its animation) and skeleton.bvh.\n\n"
                    "Angles (degrees): elbow_*, knee_*: flexion, the angle between the\n"
                    "bones (0 = straight). shoulder_*, hip_*: flexion (forwards),\n"
                    ".abduction (away from the body), .rotation (outwards); wrist_*:\n"
                    "flexion, .deviation; ankle_*: flexion (toes up); waist, chest, neck:\n"
                    "flexion (forwards), .lateral (to the left), .rotation (to the left):\n"
                    "rotations from the scanned pose. E.g. --set elbow_left=90\n"
                    "--set shoulder_right.abduction=30. See docs/rig.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", metavar="OUTDIR", help="a folder written by 'o3dbody run'")
    p.add_argument("--set", dest="angles", action="append", default=[], metavar="JOINT=DEG",
                   help="a joint angle, JOINT[.MOTION]=DEGREES (repeat for more)")
    p.add_argument("--out", required=True, metavar="NEWDIR", help="the posed body's folder")
    p.add_argument("--skinning", default="sections", choices=("sections", "lbs"),
                   help="sections (default): each section moves rigidly, turned by its share "
                        "of the joint's angle; lbs: linear blend skinning as glTF viewers do")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..rig.folder import pose_folder

    body, times = pose_folder(args.folder, args.out, args.angles, method=args.skinning)
    if not args.quiet:
        print(f"o3dbody: wrote {body} (posed in {times['pose']:.3f} s)")
    return 0
