"""Putting the parametric structure to work (paper section 4).

- :mod:`.structure`: a body's structure (wire frames, sweeps, parametric
  caps, joints) and its file ``structure.npz``;
- :mod:`.edit`: section edits carried through equation (1) (fig. 15);
- :mod:`.morph`: section-by-section morphing between two bodies (fig. 14);
- :mod:`.files`: the writers of structure.npz and sweep_<N>.ply;
- :mod:`.output`: a derived body written as an output folder.
"""

from .edit import Edit, edit_structure, edit_wireframe, key_sections, resolve_section
from .morph import morph_structures, morph_wireframes
from .structure import BodyStructure, read_structure, structure_of

__all__ = ["BodyStructure", "read_structure", "structure_of", "Edit", "edit_structure",
           "edit_wireframe", "key_sections", "resolve_section", "morph_structures",
           "morph_wireframes"]
