"""The wire frame's plan: which sections every body gets, in which order,
at a given density (independent of the body, so the sweep surface built on
them has one triangle list for every body)."""

from __future__ import annotations

import numpy as np

from .model import PART_NAMES

__all__ = ["BASE_INTERVALS", "default_density", "count_sections", "section_plan"]

# Assistant-section intervals per region at density 1 (tuned so that at the
# default resolution the spacing between sections is about the spacing of
# the vertices along them on an adult).
BASE_INTERVALS = {
    "torso": (("crotch", "pelvis", 2), ("pelvis", "waist", 4), ("waist", "chest", 3),
              ("chest", "armpit", 1), ("armpit", "shoulder", 3), ("shoulder", "neck", 2)),
    "head": (("neck", "head", 7),),
    "arm": (("armhole", "arm_root", 4), ("arm_root", "elbow", 8), ("elbow", "wrist", 14),
            ("wrist", "hand", 10)),
    "leg": (("thigh", "knee", 9), ("knee", "ankle_top", 18), ("ankle_top", "ankle", 2),
            ("ankle", "sole", 3)),
    "foot": (("instep", "toe", 6),),
}


def default_density(resolution: int) -> float:
    """Section density matching a sweep resolution: sections about as far
    apart along the body as the resolution's vertices are along them
    (``resolution / 16``)."""
    return float(resolution) / 16.0


def count_sections(n: int, density: float) -> int:
    return max(1, int(round(n * float(density))))


def section_plan(density: float = 1.0) -> list[tuple[str, list[tuple[str | None, int, str]]]]:
    """The sections of every wire frame, independent of the body.

    Parameters
    ----------
    density : float
        Multiplies the number of assistant sections of every region (> 0).

    Returns
    -------
    list of (part, [(label or None, region, kind)])
        Per part in :data:`PART_NAMES` order, its sections in order: the key
        label (None for assistants), the index of the region it is in (a key
        section between two regions counts for the later one) and its kind,
        ``'full'``, ``'clip'`` (split axis), ``'pin'`` (pinned axis).
    """
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a finite number > 0, got {density!r}")
    out = []
    for part in PART_NAMES:
        base = BASE_INTERVALS[part.split("_")[0]]
        secs: list[tuple[str | None, int, str]] = []
        for ri, (a, b, n) in enumerate(base):
            k = count_sections(n, density)
            if ri == 0:
                secs.append((a, 0, _kind(part, a, None)))
            for j in range(1, k):
                secs.append((None, ri, _kind(part, None, (a, b))))
            secs.append((b, ri, _kind(part, b, None)))
        out.append((part, secs))
    return out


def _kind(part: str, label, region) -> str:
    if part == "torso":
        if label in ("armpit", "shoulder"):
            return "pin"
        if label is None and region == ("armpit", "shoulder"):
            return "clip"
    if part.startswith("leg"):
        if label == "ankle_top":
            return "pin"
        if label in ("ankle", "sole") or (label is None and region in (("ankle_top", "ankle"),
                                                                         ("ankle", "sole"))):
            return "clip"
    return "full"
