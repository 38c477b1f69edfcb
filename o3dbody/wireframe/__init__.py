"""Parametric wire frame (paper section 3.1): key and assistant sections
along the skeleton with the constraints of equation (1).

- :mod:`.model`: the sections, regions and wire frame; edits and drawing;
- :mod:`.plan`: which sections every body gets;
- :mod:`.contours`: a section's contour from the points of a slab;
- :mod:`.build`: the sections of one body.
"""

from .build import build_wireframe
from .model import (ANGLES, PART_LABEL, PART_NAMES, Region, WireFrame, WireSection, apply_edit,
                    contour_points, region_frames, wireframe_lines)
from .plan import default_density, section_plan

__all__ = ["ANGLES", "PART_NAMES", "PART_LABEL", "WireSection", "Region", "WireFrame",
           "section_plan", "default_density", "build_wireframe", "apply_edit", "region_frames",
           "wireframe_lines", "contour_points"]
