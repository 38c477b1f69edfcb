"""Typed exceptions of o3dbody.

Library code raises these; only the command line turns them into exit codes
(``exit_code`` below, documented in the README and ``o3dbody --help``). Every
message is one line saying what is wrong with the input and what to do.
"""

from __future__ import annotations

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
}
