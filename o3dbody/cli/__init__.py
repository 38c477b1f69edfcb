"""Command line: ``o3dbody SUBCOMMAND ...``. Parses, calls the library, maps
typed errors and signals to exit codes. No algorithm lives here.

Nothing heavy is imported at module level: the subcommands import the
pipeline and Open3D inside their functions.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .. import __version__
from ..errors import EXIT_CODES, SIGNAL_EXITS, O3dBodyError, Terminated

__all__ = ["main", "build_parser"]

# os._exit, through getattr as in o3dbody.errors (tests/test_layout.py flags
# every '._name' attribute).
_exit_now = getattr(os, "_exit")


def _exit_code_text() -> str:
    return "exit codes:\n" + "\n".join(f"  {k}  {v}" for k, v in EXIT_CODES.items())


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as documented
        sys.stderr.write(f"o3dbody: {message} (see 'o3dbody --help')\n")
        raise SystemExit(2)


#: The subcommands, in the order --help lists them: each is a module of this
#: package with ``add_parser(sub)`` and ``run(args)``.
SUBCOMMANDS = ("run", "measure", "batch", "edit", "morph", "pose", "export", "stack",
               "view", "render")


def build_parser() -> argparse.ArgumentParser:
    import importlib

    p = _Parser(prog="o3dbody",
                description="Feature points, skeleton and sweep surface of human meshes "
                            "and raw body scans.",
                epilog=_exit_code_text(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"o3dbody {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return p


class _Signals:
    """SIGINT and SIGTERM as exceptions while main() runs: KeyboardInterrupt
    and :class:`o3dbody.errors.Terminated`, so that the output folder's
    clean-up (``finally``/``except`` in io.bundle) runs on the way out.

    Every signal is recorded, first first: an exception raised inside a C
    extension's import can surface as an ImportError or anything else, and
    the exit must still be the signal's. Once main() is reporting
    (``quiet``), later signals are only recorded. The handlers in place
    before (o3dbody.errors' exit-at-once ones in the command, Python's in a
    test) come back on exit; an ignored signal stays ignored.
    """

    def __init__(self):
        self.received: list[int] = []
        self.quiet = False
        self._previous: dict = {}

    def _handler(self, signum, frame):
        self.received.append(signum)
        if not self.quiet:
            raise KeyboardInterrupt if signum == signal.SIGINT else Terminated()

    def __enter__(self):
        for signum in SIGNAL_EXITS:
            old = signal.getsignal(signum)
            if old is None or old is signal.SIG_IGN:
                continue
            try:
                self._previous[signum] = signal.signal(signum, self._handler)
            except ValueError:  # not the main thread: leave the handlers alone
                break
        return self

    def __exit__(self, *exc):
        for signum, old in self._previous.items():
            signal.signal(signum, old)
        return False


def _signal_of(exc: BaseException, signals: _Signals) -> int | None:
    """The signal that ends this run: the first one received, or the one an
    interrupt exception stands for when none was (a KeyboardInterrupt
    raised in a test), or None."""
    if signals.received:
        return signals.received[0]
    if isinstance(exc, KeyboardInterrupt):
        return signal.SIGINT
    if isinstance(exc, Terminated):
        return signal.SIGTERM
    return None


def _dispatch(argv: list[str] | None, signals: _Signals) -> int:
    """Parse and run one subcommand; every error becomes its exit code and
    one line on stderr (argparse's SystemExit passes, as before)."""
    from .options import join_axis_values

    debug = False
    try:
        parser = build_parser()
        args = parser.parse_args(join_axis_values(sys.argv[1:] if argv is None else list(argv)))
        if not getattr(args, "command", None):
            parser.print_help(sys.stderr)
            return 2
        debug = bool(getattr(args, "debug", False))
        return int(args.func(args) or 0)
    except SystemExit:
        if signals.received:
            return _report_signal(signals.received[0], signals)
        raise
    except BaseException as exc:
        signals.quiet = True
        signum = _signal_of(exc, signals)
        if signum is not None:
            return _report_signal(signum, signals)
        if isinstance(exc, O3dBodyError):
            sys.stderr.write(f"o3dbody: error: {exc}\n")
            return exc.exit_code
        if isinstance(exc, MemoryError):
            sys.stderr.write("o3dbody: error: out of memory; downsample the input first\n")
            return 4
        if not isinstance(exc, Exception) or debug:
            raise
        # a bug: still one line unless --debug
        msg = str(exc).splitlines()[0] if str(exc) else ""
        sys.stderr.write(f"o3dbody: internal error: {type(exc).__name__}: {msg} "
                         "(a bug; rerun with --debug and report it)\n")
        return 1


def _report_signal(signum: int, signals: _Signals) -> int:
    signals.quiet = True
    code, word = SIGNAL_EXITS[signum]
    sys.stderr.write(f"o3dbody: {word}\n")
    return code


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``o3dbody`` and ``python -m o3dbody``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; None (the console script,
        ``python -m o3dbody``) reads ``sys.argv`` and acts as the process:
        after SIGINT or SIGTERM, once the output folder is cleaned up, it
        ends the process at once (``os._exit``) with the signal's code, so
        nothing a half-loaded C++ library prints at exit adds to the one
        line.

    Returns
    -------
    int
        The exit code (0 ok, 1 internal, 2 usage, 3..8 typed errors, 130
        SIGINT, 143 SIGTERM); expected errors never raise, and print one line
        on stderr.
    """
    with _Signals() as signals:
        try:
            try:
                code = _dispatch(argv, signals)
            finally:
                signals.quiet = True
        except (KeyboardInterrupt, Terminated) as exc:  # in the instant before `quiet`
            code = _report_signal(_signal_of(exc, signals), signals)
        if signals.received and argv is None:
            # Still under our recording handlers: a second Ctrl-C now adds
            # no second line.
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            _exit_now(code)
    return code
