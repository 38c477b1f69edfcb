"""Geometry every stage shares: vectors and rotations (:mod:`.vectors`),
connected components (:mod:`.graphs`), planar sections and slabs
(:mod:`.sections`), mesh sampling (:mod:`.sampling`)."""
