"""The six parts (the paper's figure 1): head, torso, two arms, two legs."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..tolerances import SEGMENT_ADOPT, SEGMENT_BELOW_HANDS
from .model import PARTS, SIDES, ClassOne
from .slabs import BodySlabs

__all__ = ["segment_parts"]

_PENDING = -2


def segment_parts(B: BodySlabs, c1: ClassOne) -> np.ndarray:
    """Part label of every point.

    Above the armpits the paper's planes: beyond an armpit plane (normal X)
    is arm, above the neck plane head. Below, each horizontal loop inherits
    the part of the loops it shares points with in the section above,
    starting from the arm loops just below the armpits; a loop that
    inherits two parts (a hand touching a thigh) is split point by point by
    the nearer part of the section above. Below the crotch plane the torso
    part is the legs, left and right of the crotch.

    Parameters
    ----------
    B : BodySlabs
    c1 : ClassOne

    Returns
    -------
    (K,) int8 array
        :data:`PARTS` labels.
    """
    p = B.p
    lm, levels = c1.landmarks, c1.levels
    parts = np.full(len(p), PARTS["torso"], np.int8)
    y_neck = levels.get("neck")
    seps = dict(c1.arm_roots)
    # Above the highest armpit cut: planes.
    for name, s in SIDES:
        if f"armpit_{name}" not in lm:
            continue
        x_pit = lm[f"armpit_{name}"].position[0]
        parts[(s * (p[:, 0] - x_pit) > 0) & (p[:, 1] >= levels[f"armpit_{name}"] - B.s)] = \
            PARTS[f"arm_{name}"]
    if seps:
        k_top = max(k for k, _ in seps.values())
        y_lim = B.y_of(k_top) + 0.5 * B.step
        cur = None     # per-position part of the previous (upper) level
        prev_lv = None
        arm_ids = [PARTS["arm_left"], PARTS["arm_right"]]
        y_arm = B.y_of(k_top)
        for k in range(k_top, -1, -1):
            lv = B.level(k) if k >= 0 else None
            if lv is None or lv.hi <= lv.lo:
                break
            part_pos = np.full(lv.hi - lv.lo, _PENDING, np.int8)   # noise points too
            lab_part = {}
            if prev_lv is not None:
                r0, r1 = max(prev_lv.lo, lv.lo), min(prev_lv.hi, lv.hi)
                la = lv.lab[r0 - lv.lo:r1 - lv.lo]
                pa = cur[r0 - prev_lv.lo:r1 - prev_lv.lo]
                for b in lv.blobs:
                    got = np.unique(pa[la == b.label])
                    lab_part[b.label] = got[got != _PENDING]
            for b in lv.blobs:
                sel = lv.lab == b.label
                got = lab_part.get(b.label)
                if got is None:
                    part_pos[sel] = PARTS["torso"]
                elif len(got) == 0:
                    part_pos[sel] = _PENDING      # a new piece: decided below
                elif len(got) == 1:
                    part_pos[sel] = got[0]
                else:
                    # split by the nearest point of the level above
                    up_pos = np.flatnonzero(np.isin(cur, got))
                    up_pts = p[B.order[prev_lv.lo + up_pos]][:, [0, 2]]
                    tree = cKDTree(up_pts)
                    _, j = tree.query(p[b.idx][:, [0, 2]])
                    part_pos[sel] = cur[up_pos[j]]
            for name, _ in SIDES:
                if name in seps and seps[name][0] == k:
                    part_pos[lv.lab == seps[name][1]] = PARTS[f"arm_{name}"]
            # write the central half of the slab
            ys = B.ysort[lv.lo:lv.hi]
            core = (ys >= lv.y - 0.5 * B.step) & (ys < min(lv.y + 0.5 * B.step, y_lim))
            parts[B.order[lv.lo:lv.hi][core]] = part_pos[core]
            cur, prev_lv = part_pos, lv
            # Below the hands nothing is left to follow.
            if np.isin(part_pos, arm_ids).any():
                y_arm = lv.y
            elif lv.y < y_arm - SEGMENT_BELOW_HANDS * B.H:
                break
        # Pieces that appear from nowhere going down (a finger the scan cut
        # off, the lower rim of a hole) take the part of the nearest point.
        pend = np.flatnonzero(parts == _PENDING)
        if len(pend):
            done = np.flatnonzero(parts != _PENDING)
            d, j = cKDTree(p[done]).query(p[pend], distance_upper_bound=SEGMENT_ADOPT * B.H)
            ok = np.isfinite(d)
            parts[pend[ok]] = parts[done[j[ok]]]
            parts[pend[~ok]] = PARTS["torso"]
    y_crotch = levels.get("crotch")
    if y_crotch is not None:
        cx = lm["crotch"].position[0]
        legs = (p[:, 1] < y_crotch) & (parts == PARTS["torso"])
        parts[legs & (p[:, 0] >= cx)] = PARTS["leg_left"]
        parts[legs & (p[:, 0] < cx)] = PARTS["leg_right"]
    if y_neck is not None:
        parts[(p[:, 1] > y_neck) & (parts == PARTS["torso"])] = PARTS["head"]
    return parts
