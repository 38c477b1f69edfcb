"""Multi-resolution sweep surface (paper section 3.2): one closed triangle
mesh over the wire frame whose triangle list depends only on the resolution
and section density.

- :mod:`.layout`: vertex numbering and triangles (body independent);
- :mod:`.tables`: the calibrated strip maps and diagonal flips (data file);
- :mod:`.sample`: quadrant / arc-length contour sampling;
- :mod:`.build`: the vertices of one body;
- :mod:`.quality`: triangle quality.
"""

from .build import (SweepShapes, SweepSurface, build_sweep, from_section_frame, sweep_shapes,
                    to_section_frame)
from .layout import (DEFAULT_RESOLUTION, SweepLayout, check_resolution, merge_loops, sweep_layout,
                     sweep_topology)
from .quality import min_angles
from .sample import sample_section

__all__ = ["DEFAULT_RESOLUTION", "SweepSurface", "SweepShapes", "sweep_shapes",
           "to_section_frame", "from_section_frame", "SweepLayout", "sweep_layout",
           "sweep_topology", "build_sweep", "sample_section", "check_resolution", "min_angles", "merge_loops"]
