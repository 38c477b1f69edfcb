"""Command line: ``o3dbody SUBCOMMAND ...``. Parses, calls the library, maps
typed errors to exit codes. No algorithm lives here."""

from __future__ import annotations

import argparse
import sys

from .. import __version__
from ..errors import EXIT_CODES, O3dBodyError

__all__ = ["main", "build_parser"]


def _exit_code_text() -> str:
    return "exit codes:\n" + "\n".join(f"  {k}  {v}" for k, v in EXIT_CODES.items())


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as documented
        sys.stderr.write(f"o3dbody: {message} (see 'o3dbody --help')\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    from . import render as render_cmd
    from . import run as run_cmd
    from . import view as view_cmd

    p = _Parser(prog="o3dbody",
                description="Feature points, skeleton and sweep surface of human meshes "
                            "and raw body scans.",
                epilog=_exit_code_text(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"o3dbody {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run_cmd.add_parser(sub)
    view_cmd.add_parser(sub)
    render_cmd.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (never raises for expected errors)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    debug = bool(getattr(args, "debug", False))
    try:
        return int(args.func(args) or 0)
    except O3dBodyError as exc:
        sys.stderr.write(f"o3dbody: error: {exc}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("o3dbody: interrupted\n")
        return 130
    except MemoryError:
        sys.stderr.write("o3dbody: error: out of memory; downsample the input first\n")
        return 4
    except Exception as exc:  # a bug: still one line unless --debug
        if debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        sys.stderr.write(f"o3dbody: internal error: {type(exc).__name__}: {msg} "
                         "(a bug; rerun with --debug and report it)\n")
        return 1
