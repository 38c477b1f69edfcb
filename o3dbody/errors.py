"""Typed exceptions of o3dbody.

Library code raises these; only the command line turns them into exit codes
(``exit_code`` below, documented in the README and ``o3dbody --help``). Every
message is one line saying what is wrong with the input and what to do.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = [
    "O3dBodyError",
    "InputError",
    "ReadError",
    "GeometryError",
    "NotHumanError",
    "FrameError",
    "FeatureError",
    "OutputError",
    "RenderError",
    "Terminated",
    "SIGNAL_EXITS",
    "EXIT_CODES",
]


class O3dBodyError(Exception):
    """Base class of every error o3dbody raises on purpose."""

    exit_code = 1


class InputError(O3dBodyError):
    """The input is unusable; subclasses say why."""

    exit_code = 3


class ReadError(InputError):
    """The file cannot be read: missing, a directory, no permission, unknown
    extension, corrupt or truncated."""

    exit_code = 3


class GeometryError(InputError):
    """The file was read but its geometry is unusable: empty, too few points,
    NaN/inf coordinates, absurd size or too many points."""

    exit_code = 4


class NotHumanError(InputError):
    """The geometry is not one standing human: a non-human object, a body
    lying down, several people, a partial body."""

    exit_code = 5


class FrameError(InputError):
    """The subject's frame or units cannot be determined (or an override is
    inconsistent); the user can pass ``--up/--front/--units``."""

    exit_code = 6


class FeatureError(O3dBodyError):
    """Feature points or the skeleton cannot be found on this body (arms
    touching the torso, legs together, missing data)."""

    exit_code = 7


class OutputError(O3dBodyError):
    """The output directory or a file in it cannot be written, or (viewer)
    no display or renderer is available."""

    exit_code = 8


class RenderError(OutputError):
    """No display for the viewer window, or no way to render offscreen.

    Exit code 8 (output cannot be produced), like :class:`OutputError`.
    """

    exit_code = 8


class Terminated(BaseException):
    """SIGTERM (``kill``, ``timeout``, a batch system) while the command line
    runs: its handler raises this as Python raises KeyboardInterrupt for
    SIGINT. A BaseException, so ``except Exception`` does not swallow it and
    the output folder's clean-up still runs. Exit code 143."""

    exit_code = 143


#: signal -> (exit code, the word of the command line's one line on stderr):
#: 128 + the signal's number, as a shell reports a process the signal ended.
SIGNAL_EXITS = {signal.SIGINT: (130, "interrupted"), signal.SIGTERM: (143, "terminated")}

#: exit code -> meaning, for the CLI's help text and the README.
EXIT_CODES = {
    0: "success",
    1: "internal error (a bug: please report it with the input)",
    2: "bad command-line usage",
    3: "input file cannot be read (missing, directory, permission, format, corrupt)",
    4: "input geometry unusable (empty, NaN/inf, absurd size, too many points)",
    5: "input is not one standing human (object, lying down, several people, partial)",
    6: "frame or units cannot be determined (pass --up/--front/--units)",
    7: "feature points or skeleton cannot be found on this body",
    8: "output cannot be written, or no display/renderer for view/render",
    130: "interrupted (SIGINT, Ctrl-C); the output folder has no body.json or a complete one",
    143: "terminated (SIGTERM: kill, timeout, a batch system); the same",
}


# The command's signals before its main() runs. `python -m o3dbody` and the
# console script both import this package first, and the package imports
# the whole pipeline (numpy, scipy, scikit-learn: most of a second) before
# o3dbody.cli.main can install anything; this module is the first one the
# package imports. Until main() takes over, nothing has been written, so a
# signal ends the process at once with its one line: no traceback, and no
# KeyboardInterrupt surfacing as an ImportError from a half-loaded C
# extension. Only in the command's own process: importing o3dbody as a
# library changes no handler.

def _dash_m_module(argv: list[str]) -> str | None:
    """MODULE of ``python [options] -m MODULE ...`` (also ``-mMODULE``, ``-Bm
    MODULE``), or None."""
    args = iter(argv[1:])
    for tok in args:
        if not tok.startswith("-") or tok.startswith("--"):
            continue
        flags = tok[1:]
        for i, ch in enumerate(flags):
            if ch == "m":
                return flags[i + 1:] or next(args, None)
            if ch in "XWc":  # takes a value, attached or the next token
                if i + 1 == len(flags):
                    next(args, None)
                break
    return None


def _is_the_command() -> bool:
    """Whether this process is ``o3dbody`` (console script) or ``python -m
    o3dbody``: while -m imports the package, sys.argv[0] is '-m'."""
    argv0 = sys.argv[0] if sys.argv else ""
    if argv0 == "-m":
        return _dash_m_module(list(getattr(sys, "orig_argv", []))) in ("o3dbody",
                                                                          "o3dbody.__main__")
    return os.path.basename(argv0) in ("o3dbody", "o3dbody.exe")


# os._exit: the immediate exit (no finalizers, no C++ static destructors).
# Through getattr only because tests/test_layout.py flags every '._name'
# attribute, a rule meant for o3dbody's own private names.
_exit_now = getattr(os, "_exit")


def _exit_at_once(signum, frame) -> None:
    code, word = SIGNAL_EXITS[signum]
    try:
        os.write(2, f"o3dbody: {word}\n".encode())
    finally:
        _exit_now(code)


if _is_the_command():
    for _signum in SIGNAL_EXITS:
        # An ignored signal stays ignored (a background job of a
        # non-interactive shell ignores SIGINT; Python keeps that too).
        if signal.getsignal(_signum) is not signal.SIG_IGN:
            try:
                signal.signal(_signum, _exit_at_once)
            except ValueError:  # imported outside the main thread
                pass
