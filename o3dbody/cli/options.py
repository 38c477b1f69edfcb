"""Options shared by the subcommands (frame overrides, resolution, image
size, the input of view/render) and their argparse types."""

from __future__ import annotations

import argparse

from ..sweep.layout import DEFAULT_RESOLUTION, check_resolution

__all__ = ["AXIS_CHOICES", "join_axis_values", "add_frame_options",
           "add_resolution", "add_view_input", "resolution", "image_size"]

AXIS_CHOICES = ("auto", "x", "-x", "y", "-y", "z", "-z")


def _axis_option(token: str) -> bool:
    """``token`` names --up or --front, in full or (as argparse accepts) by
    an unambiguous prefix; '--u' is also --units, so --up only in full."""
    return token == "--up" or (len(token) >= 3 and "--front".startswith(token))


def join_axis_values(argv: list[str]) -> list[str]:
    """``--up -x`` as ``--up=-x``: argparse reads a value that starts with '-'
    as the next option ("expected one argument"), but users type the space
    form. Joins --up/--front with a following ``-x -y -z`` (any case; a wrong
    one is then reported as an invalid choice), nothing after ``--``.

    Parameters
    ----------
    argv : list of str

    Returns
    -------
    list of str
        A new list; other tokens unchanged.
    """
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok == "--":
            return out + list(argv[i:])
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if (_axis_option(tok) and nxt is not None and len(nxt) == 2 and nxt[0] == "-"
                and nxt[1] in "xyzXYZ"):
            out.append(f"{tok}={nxt}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def add_frame_options(p, note: str = "") -> None:
    """--up, --front, --units: the overrides of the subject's frame and units;
    `note` prefixes their help."""
    p.add_argument("--up", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help=f"{note}head-wards axis: auto (default) or x -x y -y z -z "
                        "('--up -x' or '--up=-x')")
    p.add_argument("--front", default="auto", choices=AXIS_CHOICES, metavar="AXIS",
                   help=f"{note}axis the subject faces: auto (default) or x -x y -y z -z")
    p.add_argument("--units", default="auto", choices=("auto", "m", "cm", "mm"),
                   help=f"{note}input units (default auto, from the body's size)")


def resolution(text: str):
    """argparse type of --resolution: ``N`` (an int) or ``N,M,...`` (a tuple
    of distinct ints: one sweep per resolution, the first the main one)."""
    items = [t.strip() for t in text.split(",")]
    out = []
    for t in items:
        try:
            n = int(t)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--resolution must be an integer or a comma-separated list of them, "
                f"got {text!r}") from None
        try:
            out.append(check_resolution(n))
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"--{exc}") from None
    if len(out) != len(set(out)):
        raise argparse.ArgumentTypeError(f"--resolution lists a value twice: {text!r}")
    return out[0] if len(out) == 1 else tuple(out)


def add_resolution(p) -> None:
    """--resolution N or N,M,..."""
    p.add_argument("--resolution", type=resolution, default=DEFAULT_RESOLUTION, metavar="N",
                   help="vertices per sweep section, a multiple of 4 in 8..256 "
                        f"(default {DEFAULT_RESOLUTION}); several, comma-separated "
                        "(8,16,32), write one sweep_<N>.ply each, sweep.ply being the first")


def image_size(text: str) -> int:
    """argparse type of --width/--height."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"image size must be an integer, got {text!r}") from None
    if not 16 <= n <= 8192:
        raise argparse.ArgumentTypeError(f"image size must be in 16..8192 pixels, got {n}")
    return n


def add_view_input(p) -> None:
    """The input of ``view`` and ``render``: an output folder or an input file."""
    p.add_argument("input", metavar="INPUT_OR_OUTDIR",
                   help="a folder written by 'o3dbody run' (with body.json), or an input mesh/"
                        "scan (then the pipeline runs in memory; nothing is written)")
    add_frame_options(p, note="input files only: ")
    p.add_argument("--no-raw", action="store_true",
                   help="do not read the raw input (faster for big scans)")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
