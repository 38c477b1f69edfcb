"""``o3dbody render INPUT_OR_OUTDIR --png FILE``: the viewer's scene to a PNG,
offscreen on the CPU (no display needed)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..errors import OutputError
from .options import add_view_input, image_size


def _layers(text: str):
    from ..viz.scene import parse_layers

    try:
        return parse_layers(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_parser(sub) -> None:
    from ..viz.scene import DEFAULT_LAYERS, LAYERS

    p = sub.add_parser(
        "render", help="draw the viewer's scene to a PNG without a display",
        description="Render a body's layers to a PNG offscreen on the CPU (Open3D + Mesa EGL; "
                    "no display needed). Joints and bones show through the body.")
    add_view_input(p)
    p.add_argument("--png", required=True, metavar="FILE", help="PNG file to write")
    p.add_argument("--width", type=image_size, default=1024, help="image width (default 1024)")
    p.add_argument("--height", type=image_size, default=1280, help="image height (default 1280)")
    p.add_argument("--view", default="front", choices=("front", "side", "back", "top"),
                   help="camera: front (default; facing the subject), side (from its left), "
                        "back, top")
    p.add_argument("--layers", type=_layers, default=None, metavar="LIST",
                   help=f"comma-separated layers or keys 1..7 from {','.join(LAYERS)}; 'all'; "
                        f"default {','.join(DEFAULT_LAYERS)}")
    p.add_argument("--no-xray", action="store_true",
                   help="hide joints and bones inside the body instead of showing them through")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..io.bundle import atomic_write, remove_temporaries
    from ..viz import load_scene, render_image, write_png

    png = Path(args.png)
    if png.is_dir():
        raise OutputError(f"--png '{png}' is a folder; give a file name such as body.png")
    if not png.parent.is_dir():
        raise OutputError(f"folder '{png.parent}' of --png does not exist; create it first")
    layers = args.layers
    with_raw = not args.no_raw and (layers is not None and "raw" in layers)
    scene = load_scene(args.input, up=args.up, front=args.front, units=args.units,
                       with_raw=with_raw)
    img = render_image(scene, width=args.width, height=args.height, view=args.view,
                       layers=layers, xray=not args.no_xray)
    def write(tmp: Path):
        # Open3D picks the format from the suffix: write '<tmp>.png', then
        # move it over the temporary file atomic_write renames into place.
        tmp_png = Path(f"{tmp}.png")
        try:
            write_png(img, tmp_png)
            os.replace(tmp_png, tmp)
        finally:
            if tmp_png.exists():
                tmp_png.unlink()

    remove_temporaries(png.parent)  # orphans of a killed render
    try:
        atomic_write(png, write)
    except OSError as exc:
        raise OutputError(f"cannot write '{png}': {exc.strerror or exc}; "
                          "choose another --png path") from None
    if not args.quiet:
        print(f"o3dbody: wrote {png}")
    return 0
