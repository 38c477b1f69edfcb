"""The scene of one body as named layers (:mod:`.scene`), its camera
(:mod:`.camera`), drawn offscreen to an image (:mod:`.offscreen`) or in the
Open3D window (:mod:`.window`)."""

from ..errors import RenderError
from .camera import camera
from .offscreen import render_image, write_png
from .scene import (BACKGROUND, BONE_COLOUR, CLASS_COLOURS, DEFAULT_LAYERS, JOINT_COLOUR, KEYS,
                    LAYERS, PART_COLOURS, TITLES, VIEWS, Layer, Scene, load_scene, parse_layers,
                    part_colours, scene_from_outputs, scene_from_result)
from .window import check_display, display_problem, key_map_text, show

__all__ = [
    "LAYERS", "KEYS", "TITLES", "DEFAULT_LAYERS", "VIEWS", "PART_COLOURS", "CLASS_COLOURS",
    "JOINT_COLOUR", "BONE_COLOUR", "BACKGROUND", "RenderError", "Layer", "Scene",
    "load_scene", "scene_from_result", "scene_from_outputs", "parse_layers", "part_colours",
    "display_problem", "check_display", "key_map_text", "camera", "render_image", "write_png",
    "show",
]
