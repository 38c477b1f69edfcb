"""``o3dbody view INPUT_OR_OUTDIR``: the body's layers in the Open3D viewer."""

from __future__ import annotations

from .options import add_view_input, image_size


def add_parser(sub) -> None:
    from ..viz.scene import DEFAULT_LAYERS, KEYS, TITLES

    keys = "\n".join(f"  {k}  {TITLES[n]}" + ("" if n in DEFAULT_LAYERS else " (starts hidden)")
                     for k, n in KEYS.items())
    import argparse

    p = sub.add_parser(
        "view", help="show the layers of a body in the Open3D viewer (needs a display)",
        description="Open the Open3D viewer on a body: raw input, cleaned points coloured\n"
                    "by part, landmarks by class, joints (green), bones, wire frame, sweep.\n"
                    "Keys:\n" + keys + "\n  0  next view (front, side, back, top)\n"
                    "Without a display it exits with code 8; use 'o3dbody render --png'.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_view_input(p)
    p.add_argument("--view", default="front", choices=("front", "side", "back", "top"),
                   help="initial camera (default front)")
    p.add_argument("--width", type=image_size, default=960, help="window width (default 960)")
    p.add_argument("--height", type=image_size, default=1080, help="window height (default 1080)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..viz import check_display, load_scene, show

    check_display()  # before any work: fail fast, one line, exit 8
    scene = load_scene(args.input, up=args.up, front=args.front, units=args.units,
                       with_raw=not args.no_raw)
    show(scene, width=args.width, height=args.height, view=args.view)
    return 0
