"""Intake stages: clean (:mod:`.clean`: floor, outliers, stray parts,
outward normals) and orient (:mod:`.orient`: the subject's frame and
units)."""
