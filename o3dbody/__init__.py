"""o3dbody: anatomical feature points, skeleton and multi-resolution sweep
surface from polygonal human models and raw whole-body scans."""

__version__ = "0.1.0"

from .errors import (EXIT_CODES, FeatureError, FrameError, GeometryError, InputError,  # noqa: F401
                     NotHumanError, O3dBodyError, OutputError, ReadError, RenderError)
from .io.bundle import read_bundle, write_bundle  # noqa: F401
from .pipeline import process  # noqa: F401
