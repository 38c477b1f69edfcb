"""``o3dbody edit OUTDIR --section NAME [--scale S] [--offset X Y Z]
[--rotate DEG [--axis u|v|n]] ... --out NEWDIR``: section edits carried
through equation (1) (docs/deform.md)."""

from __future__ import annotations

import argparse


class _EditAction(argparse.Action):
    """--section starts an edit; --scale/--offset/--rotate/--axis set the
    latest one (several edits in one call, applied in order)."""

    def __call__(self, parser, namespace, values, option_string=None):
        edits = getattr(namespace, "edits", None)
        if edits is None:
            edits = []
            setattr(namespace, "edits", edits)
        if self.dest == "section":
            edits.append({"section": values})
            return
        if not edits:
            parser.error(f"{option_string} must follow a --section")
        if self.dest in edits[-1]:
            parser.error(f"{option_string} given twice for --section {edits[-1]['section']}")
        edits[-1][self.dest] = values


def _number(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if x != x or x in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return x


def add_parser(sub) -> None:
    p = sub.add_parser(
        "edit", help="scale, move or turn key sections of a body; neighbours follow eq. (1)",
        description="Edit key sections of a body written by 'o3dbody run' (or edit/morph): "
                    "each --section starts an edit that --scale, --offset, --rotate and --axis "
                    "after it describe; the assistant sections between the key section and "
                    "its neighbouring key sections follow by equation (1), caps follow, the "
                    "rest stays bit-identical. Writes a new output folder.")
    p.add_argument("input", metavar="OUTDIR", help="a folder written by 'o3dbody run'")
    p.add_argument("--section", action=_EditAction, metavar="NAME", dest="section",
                   help="key section: part:label (torso:waist, arm_left:elbow), a unique "
                        "label (waist, chest) or label_side (elbow_left, knee_right)")
    p.add_argument("--scale", action=_EditAction, type=_number, metavar="S", dest="scale",
                   help="multiply the section's girth (its contour about its centre) by S")
    p.add_argument("--offset", action=_EditAction, type=_number, nargs=3,
                   metavar=("X", "Y", "Z"), dest="offset",
                   help="move the section by X Y Z, in the input's frame and units")
    p.add_argument("--rotate", action=_EditAction, type=_number, metavar="DEG", dest="rotate",
                   help="turn the section about its centre by DEG degrees (-90..90)")
    p.add_argument("--axis", action=_EditAction, choices=("u", "v", "n"), dest="axis",
                   help="axis of --rotate: the section's principal axis u (default), v, or "
                        "its normal n")
    p.add_argument("--out", metavar="NEWDIR", required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    p.set_defaults(func=run, edits=None)


def run(args) -> int:
    from ..deform.edit import Edit, edit_structure
    from ..deform.output import write_structure
    import numpy as np

    from ..deform.structure import read_structure
    from ..errors import InputError
    from ..io.bundle import check_targets

    if not args.edits:
        raise InputError("no edit given: say --section NAME and --scale, --offset or --rotate")
    check_targets(args.out, ())
    st = read_structure(args.input)
    edits = [Edit.from_input(st.frame, e["section"], e.get("scale", 1.0), e.get("offset"),
                             e.get("rotate", 0.0), e.get("axis", "u")) for e in args.edits]
    new = edit_structure(st, edits)
    derived = {"from": [str(args.input)],
               "edits": [e.to_json(st.frame) for e in edits],
               # limbs the edit turned clear of the edited part (input frame)
               "carried": [{"limb": c["limb"], "angle_deg": c["angle"],
                            "pivot": [round(float(x), 6) for x in
                                      st.frame.to_input(np.asarray(c["pivot"], float))]}
                           for c in new.doc.get("carried", [])]}
    body = write_structure(new, args.out, derived)
    if not args.quiet:
        print(f"o3dbody: wrote {body}")
    return 0
