"""The body's horizontal slabs as a graph: what the class I rules walk on.

All horizontal work shares one set of slabs: levels ``y_k = y0 + k s`` (``s``
the working spacing), each ``2 s`` thick, so consecutive slabs share half
their points. The loops of a slab are its connected components (link
distance ``GAP_FACTOR * s``, as :func:`o3dbody.geometry.sections.split_loops`);
two loops of consecutive levels are *the same branch* when they share points.
That is the body's Reeb graph under the height function: an arm loop
separating from the torso loop (armpit), two leg loops merging (crotch), a
hand loop touching a thigh loop, all read off shared points, with no
distance threshold between levels. Scans add holes: a torso ring opened
under the arms is several arcs spanning the centre line (all torso), a leg
branch broken by a shadow is continued by box overlap
(:meth:`BodySlabs.follow`).

Internal frame: X = subject's left, Y = up, Z = front, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.sections import SortedCoordinate, loop_labels
from ..tolerances import (CENTRE_LINE_LEVELS, GAP_FACTOR, LATERAL_OVERLAP, LEAN_LIMIT,
                          LEAN_LEVEL, MIN_BLOB)

__all__ = ["Blob", "Level", "BodySlabs", "lateral_blob", "lies_beside"]


@dataclass(frozen=True)
class Blob:
    """One loop (connected component) of a horizontal slab.

    Attributes
    ----------
    label : int
        Its label in the slab.
    idx : (M,) int64 array
        Indices into the cloud.
    centre : (3,) float64 array
        Mean of its points.
    xmin, xmax, zmin, zmax : float
    """

    label: int
    idx: np.ndarray
    centre: np.ndarray
    xmin: float
    xmax: float
    zmin: float
    zmax: float

    @property
    def n(self) -> int:
        return len(self.idx)


@dataclass(frozen=True)
class Level:
    """A horizontal slab.

    Attributes
    ----------
    y : float
        Its height.
    lo, hi : int
        Its points are positions ``lo ... hi - 1`` of :attr:`BodySlabs.order`.
    lab : (hi - lo,) int64 array
        Loop label per position, -1 = noise.
    blobs : list of Blob
        One per label.
    """

    y: float
    lo: int
    hi: int
    lab: np.ndarray
    blobs: list


class BodySlabs:
    """A cleaned body and its horizontal slabs (built on demand, cached).

    Parameters
    ----------
    points : (K, 3) float array
        Internal frame, metres.
    normals : (K, 3) float array
        Outward unit normals.
    spacing : float
        Working point spacing (metres).
    floor : float, optional
        Height of the floor under the body when its feet are out of view
        (estimated): every stature fraction is then measured from it.

    Attributes
    ----------
    p, n : the points and normals
    s : float
        The spacing; every tolerance of the landmark and joint rules derives
        from it or from the stature :attr:`H`.
    gap : float
        Loop link distance ``GAP_FACTOR * s``.
    heights : SortedCoordinate
        The points by height.
    y0, top, H : float
        The floor (the lowest point unless given) and the highest point, their
        difference (the stature).
    """

    def __init__(self, points: np.ndarray, normals: np.ndarray, spacing: float,
                 floor: float | None = None):
        self.p = points
        self.n = normals
        self.s = spacing
        self.gap = GAP_FACTOR * spacing
        self.heights = SortedCoordinate(points[:, 1])
        self.y0 = float(self.ysort[0]) if floor is None else float(floor)
        self.top = float(self.ysort[-1])
        self.H = self.top - self.y0
        self.step = spacing
        self._levels: dict[int, Level] = {}
        # Body centre line: the middle of the widest loop of the waist
        # slabs (sampling-density independent: a scan with one side seen
        # better does not pull it); the median x if those slabs are empty.
        self.xc = float(np.median(points[:, 0]))
        self.xc = self._centre_line()
        # A body leaning sideways (an up axis a few degrees off): the centre
        # line runs from the waist's centre to the calvaria.
        self.y_xc = self.h(LEAN_LEVEL)
        top = points[points[:, 1] > self.top - 1.5 * spacing]
        lean = (float(top[:, 0].mean()) - self.xc) / max(self.top - self.y_xc, 1e-9)
        self.lean = float(np.clip(lean, -LEAN_LIMIT, LEAN_LIMIT))

    @property
    def order(self) -> np.ndarray:
        """Point indices by increasing height."""
        return self.heights.order

    @property
    def ysort(self) -> np.ndarray:
        """The heights in that order."""
        return self.heights.values

    def cx(self, y: float) -> float:
        """x of the body's centre line at height y."""
        return self.xc + self.lean * (y - self.y_xc)

    def _centre_line(self) -> float:
        xs = []
        for frac in CENTRE_LINE_LEVELS:
            lv = self.make_level(self.h(frac))
            if lv.blobs:
                b = max(lv.blobs, key=lambda b: b.n)
                if b.xmin <= self.xc <= b.xmax:
                    xs.append(0.5 * (b.xmin + b.xmax))
        return float(np.median(xs)) if xs else self.xc

    def h(self, frac: float) -> float:
        """The height at ``frac`` of the stature above the lowest point."""
        return self.y0 + frac * self.H

    def k_of(self, y: float) -> int:
        """Index of the level nearest height y."""
        return int(round((y - self.y0) / self.step))

    def y_of(self, k: int) -> float:
        """Height of level k."""
        return self.y0 + k * self.step

    def slab(self, y: float, half: float) -> np.ndarray:
        """Indices of the points with ``|height - y| <= half``, by height."""
        return self.heights.slab(y - half, y + half)

    def make_level(self, y: float, thickness: float | None = None, mask=None) -> Level:
        """The slab at height y with its loops (optionally only the points
        where ``mask`` is true)."""
        h = 0.5 * (2.0 * self.s if thickness is None else thickness)
        lo, hi = self.heights.bounds(y - h, y + h)
        idx = self.order[lo:hi]
        lab = np.full(hi - lo, -1, np.int64)
        blobs = []
        if mask is not None:
            keep = np.flatnonzero(mask[idx])
        else:
            keep = np.arange(hi - lo)
        if len(keep) >= 4:
            q = self.p[idx[keep]]
            comp = loop_labels(q[:, [0, 2]], self.gap, 4)
            nb = int(comp.max()) + 1
            if nb > 0:
                ok = comp >= 0
                lab[keep[ok]] = comp[ok]
                c, qq = comp[ok], q[ok]
                cnt = np.bincount(c, minlength=nb)
                mean = np.stack([np.bincount(c, qq[:, i], minlength=nb) for i in range(3)], 1)
                mean /= cnt[:, None]
                order = np.argsort(c, kind="stable")
                bounds = np.cumsum(cnt)[:-1]
                # x and z ranges per loop over the grouped points (every loop
                # has points: reduceat needs no empty groups).
                xz = qq[order][:, [0, 2]]
                starts = np.concatenate(([0], bounds))
                mn = np.minimum.reduceat(xz, starts, axis=0).tolist()
                mx = np.maximum.reduceat(xz, starts, axis=0).tolist()
                members = np.split(keep[ok][order], bounds)
                for b in range(nb):
                    blobs.append(Blob(b, idx[members[b]], mean[b], mn[b][0], mx[b][0],
                                      mn[b][1], mx[b][1]))
        return Level(y, lo, hi, lab, blobs)

    def level(self, k: int) -> Level:
        """Level k (cached)."""
        lv = self._levels.get(k)
        if lv is None:
            lv = self.make_level(self.y_of(k))
            self._levels[k] = lv
        return lv

    @staticmethod
    def shared(a: Level, labels, b: Level) -> set:
        """Labels of b's loops that share points with a's loops `labels`."""
        r0, r1 = max(a.lo, b.lo), min(a.hi, b.hi)
        if r0 >= r1 or not labels:
            return set()
        la = a.lab[r0 - a.lo:r1 - a.lo]
        lb = b.lab[r0 - b.lo:r1 - b.lo]
        want = np.fromiter(labels, np.int64, len(labels))
        lut = np.zeros(max(len(a.blobs), int(want.max()) + 1) + 1, bool)  # index label + 1
        lut[want + 1] = True
        m = lut[la + 1] & (lb >= 0)
        return set(np.unique(lb[m]).tolist())

    def follow(self, a: Level, labels, b: Level) -> set:
        """The branch `labels` of level a continued in level b: the loops
        sharing points with it or, across a scan's hole, the loops
        overlapping its box (x and z ranges widened by a few link
        distances)."""
        got = self.shared(a, labels, b)
        if got or not labels:
            return got
        bl = [a.blobs[i] for i in labels]
        w = 3.0 * self.gap
        x0, x1 = min(c.xmin for c in bl) - w, max(c.xmax for c in bl) + w
        z0, z1 = min(c.zmin for c in bl) - w, max(c.zmax for c in bl) + w
        return {c.label for c in b.blobs if c.n >= MIN_BLOB and c.xmax >= x0
                and c.xmin <= x1 and c.zmax >= z0 and c.zmin <= z1}

    def torso_blob(self, lv: Level) -> Blob | None:
        """The biggest loop spanning the body's centre line."""
        tol = 2.0 * self.s
        xc = self.cx(lv.y)
        cands = [b for b in lv.blobs if b.xmin - tol <= xc <= b.xmax + tol]
        return max(cands, key=lambda b: b.n) if cands else None

    def torso_pieces(self, lv: Level) -> list:
        """All loops spanning the centre line: the torso ring, or its front
        and back arcs where a scan left holes at the sides."""
        tol = 2.0 * self.s
        big = self.torso_blob(lv)
        if big is None:
            return []
        xc = self.cx(lv.y)
        return [b for b in lv.blobs if b.xmin - tol <= xc <= b.xmax + tol
                and (b is big or b.n >= MIN_BLOB)]


def lies_beside(b: Blob, pieces: list, side: float) -> bool:
    """Whether loop ``b`` lies beside the torso loops ``pieces`` on one side:
    it reaches over their width by at most LATERAL_OVERLAP of its own."""
    over = (max(t.xmax for t in pieces) - b.xmin) if side > 0 else \
        (b.xmax - min(t.xmin for t in pieces))
    return over <= LATERAL_OVERLAP * (b.xmax - b.xmin)


def lateral_blob(lv: Level, pieces: list, side: float) -> Blob | None:
    """The biggest loop lying beside the torso loops ``pieces`` on one side
    (``side`` +1: the subject's left, -1 right), reaching over the torso's
    width by at most LATERAL_OVERLAP of its own (an arm joined to an arc of
    a torso ring a scan's hole broke open is not an arm loop yet)."""
    labs = {b.label for b in pieces}
    xmax = max(b.xmax for b in pieces)
    xmin = min(b.xmin for b in pieces)
    out = [b for b in lv.blobs if b.label not in labs and b.n >= MIN_BLOB
           and (b.centre[0] > xmax if side > 0 else b.centre[0] < xmin)
           and lies_beside(b, pieces, side)]
    return max(out, key=lambda b: b.n) if out else None
