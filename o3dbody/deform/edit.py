"""Section edits (paper section 4, fig. 15): scale, move or turn a key
section; equation (1) carries the change through the assistant sections of
its two regions (:func:`o3dbody.wireframe.apply_edit`), the caps and the
crotch hanging on it follow in its parametric frame
(:class:`o3dbody.sweep.SweepShapes`), everything else stays bit-identical.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..geometry.vectors import rotvec_to_matrix
from ..sweep import build_sweep
from ..wireframe import WireFrame, apply_edit
from ..wireframe.model import contour_points, from_section_frame, to_section_frame
from .carry import LIMBS, ON_LIMB, carry_limbs, move_parts
from .seam import THIN_DEG, crotch_strip_triangles, ease_seam
from .structure import BodyStructure

__all__ = ["Edit", "AXES", "key_sections", "resolve_section", "edit_matrix", "edit_wireframe",
           "edit_structure", "edit_region", "scale_pivot", "thigh_pivot"]

#: Axes a section turns about: its principal axis ``u`` (Dp), ``v``, or its normal.
AXES = ("u", "v", "n")

#: The joints and landmarks that sit on a key section (they follow its edit):
#: ``label -> names`` (``{side}`` for the limbs' side).
ON_SECTION = {
    "torso": {"pelvis": ("pelvis",), "waist": ("waist",), "chest": ("chest",),
              "neck": ("neck",)},
    "arm": {"elbow": ("elbow_{side}",), "wrist": ("wrist_{side}",)},
    "leg": {"knee": ("knee_{side}",), "ankle": ("ankle_{side}",)},
}
#: Points on a cap, following its base section: ``part -> names``.
ON_CAP = {"head": ("head_top", "calvaria"), "arm": ("hand_tip_{side}", "finger_tip_{side}"),
          "foot": ("toe_{side}", "toe_tip_{side}")}


@dataclass(frozen=True)
class Edit:
    """One key section's edit, internal frame.

    Attributes
    ----------
    section : str
        ``part:label`` (``torso:waist``), a unique label (``waist``) or
        ``label_side`` (``elbow_left``): see :func:`resolve_section`.
    scale : float
        Multiplies the contour's radius (its girth) about its centre (a
        thigh's top section: about its point facing the crotch,
        :func:`scale_pivot`).
    offset : (3,) float64
        Moves the section, metres (internal frame: X left, Y up, Z front).
    rotate : float
        Turns the section about its centre, degrees, about ``axis``.
    axis : {'u', 'v', 'n'}
        The section's principal axis ``u`` (Dp), its ``v`` or its normal.
    """

    section: str
    scale: float = 1.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotate: float = 0.0
    axis: str = "u"

    @classmethod
    def from_input(cls, frame, section: str, scale: float = 1.0, offset=None,
                   rotate: float = 0.0, axis: str = "u") -> "Edit":
        """An edit whose offset is in the input's frame and units."""
        off = np.zeros(3) if offset is None else \
            frame.rotation @ np.asarray(offset, float) * frame.scale
        return cls(section=section, scale=float(scale), offset=off, rotate=float(rotate),
                   axis=axis)

    def to_json(self, frame=None) -> dict:
        off = self.offset if frame is None else \
            np.asarray(self.offset, float) @ frame.rotation / frame.scale
        return {"section": self.section, "scale": float(self.scale),
                "offset": [round(float(x), 6) + 0.0 for x in off], "rotate": float(self.rotate),
                "axis": self.axis}


def key_sections(wf: WireFrame) -> list[str]:
    """Names (``part:label``) of the wire frame's key sections."""
    return [f"{s.part}:{s.label}" for s in wf.sections if s.key and s.label]


def resolve_section(wf: WireFrame, name: str) -> int:
    """Index of the key section a name means.

    Parameters
    ----------
    wf : WireFrame
    name : str
        ``part:label`` (``arm_left:elbow``), a label that names one key
        section (``waist``), or ``label_side`` (``elbow_left``, ``knee_right``).

    Raises
    ------
    InputError
        No key section, or several, have that name.
    """
    keys = key_sections(wf)
    if name in keys:
        return wf.index(name)
    hits = [k for k in keys if k.split(":")[1] == name]
    for side in ("left", "right"):
        if name.endswith("_" + side):
            lab = name[:-len(side) - 1]
            hits += [k for k in keys if k.split(":")[1] == lab and k.split(":")[0].endswith(side)]
    hits = list(dict.fromkeys(hits))
    if len(hits) == 1:
        return wf.index(hits[0])
    if hits:
        raise InputError(f"section '{name}' is ambiguous: say one of {', '.join(hits)}")
    raise InputError(f"no key section '{name}'; key sections: {', '.join(keys)}")


def edit_matrix(centre, frame, e: Edit) -> np.ndarray:
    """(4, 4) rigid motion of an edit: the turn about the section's centre,
    then the offset."""
    if e.axis not in AXES:
        raise InputError(f"rotation axis must be one of {' '.join(AXES)}, got {e.axis!r}")
    ax = np.asarray(frame, float)[:, AXES.index(e.axis)]
    R = rotvec_to_matrix(ax * np.radians(float(e.rotate)))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(centre, float) - R @ np.asarray(centre, float) + \
        np.asarray(e.offset, float)
    return T


def _check(e: Edit) -> None:
    if not (np.isfinite(e.scale) and 0.2 <= e.scale <= 5.0):
        raise InputError(f"--scale must be in 0.2 .. 5, got {e.scale}")
    off = np.asarray(e.offset, float)
    if off.shape != (3,) or not np.isfinite(off).all():
        raise InputError("--offset takes three finite numbers X Y Z")
    if not (np.isfinite(e.rotate) and abs(e.rotate) <= 90):
        raise InputError(f"--rotate must be within -90 .. 90 degrees, got {e.rotate}")


def edit_region(wf: WireFrame, index: int) -> np.ndarray:
    """Indices of the sections an edit of key section ``index`` changes:
    the members of the regions it bounds."""
    return np.unique(np.concatenate([r.members for r in wf.regions
                                     if index in (r.start, r.end)] + [[index]]))


def edit_wireframe(wf: WireFrame, edits, pivots=None) -> WireFrame:
    """Apply edits in order (each through :func:`o3dbody.wireframe.apply_edit`).

    Parameters
    ----------
    wf : WireFrame
    edits : sequence of Edit
    pivots : dict of int -> (3,) float, optional
        Per edit (its position in ``edits``), the point its --scale keeps,
        in the edited section's parametric frame (:func:`thigh_pivot`);
        default :func:`scale_pivot`.

    Returns
    -------
    WireFrame
    """
    for k, e in enumerate(edits):
        _check(e)
        i = resolve_section(wf, e.section)
        S = wf.sections[i]
        T = None
        if e.rotate or np.any(e.offset):
            T = edit_matrix(S.centre, S.frame, e)
        p = scale_pivot(wf, i)
        if pivots and k in pivots and p is not None:
            p = from_section_frame(S, pivots[k])[0]
        if e.scale != 1.0 and p is not None:
            # a uniform scale about the pivot: girth x scale, the pivot stays
            Sc = np.eye(4)
            Sc[:3, :3] *= float(e.scale)
            Sc[:3, 3] = (1.0 - float(e.scale)) * p
            wf = apply_edit(wf, i, Sc if T is None else T @ Sc)
        else:
            wf = apply_edit(wf, i, T, radius_scale=None if e.scale == 1.0 else float(e.scale))
    return wf


def scale_pivot(wf: WireFrame, index: int):
    """Where a key section's --scale is centred: None (its centre) except on
    the thighs' top sections, which bound the crotch transition: there the
    point of the contour facing the crotch point stays, so the strip between
    the thigh and the crotch keeps its shape (scaled about its centre by 0.8,
    f_avg's strip got a 9.1 deg triangle, 12.2 before; about this point its
    smallest angle stays 11.3 deg)."""
    S = wf.sections[index]
    if not (S.part.startswith("leg_") and S.label == "thigh" and "crotch" in wf.points):
        return None
    d = np.asarray(wf.points["crotch"], float) - S.centre
    d = d - (d @ S.normal) * S.normal
    return contour_points(S, [np.arctan2(d @ S.v, d @ S.u)])[0]


#: Heights of the pivots a thigh's --scale may take, in mean radii along
#: the section's normal (negative: above it, towards the trunk).
_HEIGHTS = (0.0, -0.5, -1.0, -1.5, -2.0)
#: The pivots a shrinking thigh may take, in its parametric frame
#: (x / r, y / r, h / rbar): a grid over the contour's inside, in its
#: plane and up to two mean radii above it (towards the trunk).
_PIVOTS = np.array([(a, b, h) for h in _HEIGHTS
                    for a in np.linspace(-1, 1, 9) for b in np.linspace(-1, 1, 9)
                    if a * a + b * b <= 1.0 + 1e-9])
#: A growing thigh's pivots: contour points (parametric radius 1) at this
#: many angles, those on its side facing the other thigh (within
#: :data:`FACING` working spacings of its innermost point), at
#: :data:`_HEIGHTS`.
GROW_ANGLES = 32
FACING = 0.5


#: How many candidate pivots :func:`thigh_pivot` builds the sweep for.
VERIFY = 4


def _grow_pivots(S, spacing: float, mid_x: float) -> np.ndarray:
    """A growing thigh's candidate pivots (parametric frame): the contour
    points facing the mid-sagittal plane at ``mid_x``; growing about such a
    point moves no ring point towards the other thigh by more than
    ``(scale - 1) FACING`` spacings."""
    t = np.arange(GROW_ANGLES) * (2 * np.pi / GROW_ANGLES)
    Q = contour_points(S, t)
    side = np.sign(S.centre[0] - mid_x) or 1.0
    inner = side * (Q[:, 0] - mid_x)
    keep = t[inner <= inner.min() + FACING * spacing]
    return np.array([(np.cos(a), np.sin(a), h) for h in _HEIGHTS for a in keep])


def thigh_pivot(wf: WireFrame, index: int, scale: float, sweep, shapes=None):
    """The point a thigh's top section scales about, so that the crotch strip
    between it and the trunk keeps its triangles' angles.

    Candidates: the point of the contour facing the crotch
    (:func:`scale_pivot`) first; then, shrinking, the points of
    :data:`_PIVOTS`; growing, the contour points facing the other thigh
    (:func:`_grow_pivots`: another pivot drives the ring into that thigh),
    in the section's plane and above it. First on the strips alone (the
    sweep's other vertices where they are: the ring scales exactly about
    the pivot, arc-length sampling is scale-invariant) a candidate passes
    when every strip triangle of ``THIN_DEG`` or more keeps ``min(its
    angle, THIN_DEG + 0.5)``; of those, the one nearest the section's
    plane, then nearest the crotch-side point (else the ones making the
    fewest thinner, then keeping the smallest angle largest). Scaled about
    the crotch-side point by 0.8, m_avg's strip went from 11.9 to 9.4 deg;
    by 1.2, f_heavy_thighs' from 16.3 to 2.2 (the thigh's flat inner side
    slid along the seam).

    Parameters
    ----------
    wf : WireFrame
    index : int
        A leg's thigh section.
    scale : float
    sweep : SweepSurface
        The unedited sweep on ``wf``.
    shapes : SweepShapes, optional
        Its parametric caps and crotch: the first :data:`VERIFY` pivots
        are then built (the crotch point and seam move with the ring) and
        the first that makes no strip triangle thinner than 10 deg is taken
        (else the one that makes fewest).

    Returns
    -------
    (3,) float64 or None
        The pivot in the section's parametric frame (None: not a thigh).
    """
    from ..sweep import min_angles, sweep_layout

    p0 = scale_pivot(wf, index)
    if p0 is None or scale == 1.0:
        return None
    S = wf.sections[index]
    lay = sweep_layout(sweep.resolution, float(wf.density))
    tri = crotch_strip_triangles(lay)
    V = np.asarray(sweep.vertices, float)
    ring = np.asarray(lay.vertex_section) == index
    c0 = to_section_frame(S, p0)[0]
    more = _PIVOTS if scale < 1.0 else \
        _grow_pivots(S, float(wf.spacing), float(np.asarray(wf.points["crotch"])[0]))
    cands = np.vstack([c0, more])
    P = from_section_frame(S, cands)                                  # (K, 3)
    C = V[tri]                                                        # (F, 3, 3)
    on = ring[tri][None, :, :, None]
    W = np.where(on, P[:, None, None, :] + scale * (C[None] - P[:, None, None, :]), C[None])
    a0 = min_angles(C)
    keep = a0 >= THIN_DEG                         # what is thin already does not count
    # on the strip alone, a margin: a triangle keeps min(its angle, 10.5 deg)
    need = np.minimum(a0, THIN_DEG + 0.5)
    A = min_angles(W.reshape(-1, 3, 3)).reshape(len(P), -1)
    bad = ((A < need - 1e-9) & keep).sum(axis=1)
    low = np.where(keep, A - need, np.inf).min(axis=1)
    # the least change first: nearest the plane, then nearest the crotch-side point
    cost = np.abs(cands[:, 2]) + 0.25 * np.linalg.norm(cands[:, :2] - c0[:2], axis=1)
    order = [int(k) for k in np.argsort(cost, kind="stable") if bad[k] == 0]
    if shapes is None:
        return cands[order[0]] if order else cands[int(np.lexsort((-low, bad))[0])]
    # confirmed on the sweep itself (the crotch point and seam are placed
    # again from the thighs' top rings)
    trials = order[:VERIFY] or [int(k) for k in np.lexsort((-low, bad))[:VERIFY]]
    best, fewest = None, None
    for k in trials:
        e = Edit(f"{S.part}:{S.label}", scale=scale)
        w = edit_wireframe(wf, [e], {0: cands[k]})
        sw = ease_seam(w, build_sweep(w, sweep.resolution, shapes=shapes), sweep)
        thin = int(((min_angles(sw.vertices[tri]) < THIN_DEG) & keep).sum())
        if fewest is None or thin < fewest:
            best, fewest = k, thin
        if thin == 0:
            break
    return cands[best]


def _names(table: dict, part: str, label: str | None) -> tuple:
    kind, _, side = part.partition("_")
    names = table.get(kind, {})
    if label is not None:
        names = names.get(label, ())
    return tuple(n.format(side=side) for n in names)


def _follow_points(points: dict, old: WireFrame, new: WireFrame) -> dict:
    """Joints or landmarks that sit on an edited key section (or its cap)
    moved with it, in its parametric frame; the others unchanged."""
    out = dict(points)
    for i, (a, b) in enumerate(zip(old.sections, new.sections)):
        if a is b or not a.key:
            continue
        names = list(_names(ON_SECTION, a.part, a.label))
        if i == a_last(old, a.part) and a.part.split("_")[0] in ON_CAP:
            names += list(_names(ON_CAP, a.part, None))
        for n in names:
            if n in out and out[n] is not None:
                out[n] = from_section_frame(b, to_section_frame(a, out[n]))[0]
    return out


def _carry_points(points: dict, c) -> dict:
    """Joints or landmarks on a carried limb, turned with it."""
    kind, _, side = c.limb.partition("_")
    out = dict(points)
    for n in ON_LIMB[kind]:
        n = n.format(s=side)
        if n in out and out[n] is not None:
            out[n] = c.transform[:3, :3] @ np.asarray(out[n], float) + c.transform[:3, 3]
    return out


def a_last(wf: WireFrame, part: str) -> int:
    """The last section of a part (its cap's base)."""
    return wf.parts[part][1]


def edit_structure(st: BodyStructure, edits, carry: bool = True) -> BodyStructure:
    """A body's structure with its key sections edited.

    Every wire frame of the structure (one per section density) gets the
    edits; every sweep is rebuilt on its edited wire frame with its
    parametric caps and crotch (:func:`o3dbody.sweep.build_sweep` with
    ``shapes``), so the vertices of every section outside the edited
    regions, and of every cap whose base was not edited, are bit-identical;
    the crotch seam is re-spaced where the edit thinned a crotch-strip
    triangle (:func:`o3dbody.deform.seam.ease_seam`). Joints and landmarks
    on an edited key section (``elbow_left`` on ``arm_left:elbow`` ...) or
    its cap move with it.

    Parameters
    ----------
    st : BodyStructure
    edits : sequence of Edit
    carry : bool
        Turn a limb the edit runs into (an arm beside a grown chest, the
        other thigh) out of its way about its root joint
        (:func:`o3dbody.deform.carry.carry_limbs`); False leaves every
        section outside the edited regions bit-identical, crossings or not.

    Returns
    -------
    BodyStructure
        ``doc['timings']['edit']`` holds the seconds taken,
        ``doc['carried']`` the limbs turned (``limb``, ``angle`` degrees).

    Raises
    ------
    InputError
        An edit names no key section or has an out-of-range value.
    """
    edits = list(edits)
    if not edits:
        raise InputError("no edit given: say --section NAME and --scale, --offset or --rotate")
    t = time.perf_counter()
    main = float(st.wireframe_of(st.primary).density)
    w0 = st.wireframes[main]
    pivots = {}
    for k, e in enumerate(edits):
        _check(e)
        if e.scale != 1.0:
            q = thigh_pivot(w0, resolve_section(w0, e.section), float(e.scale),
                            st.sweeps[st.primary], st.shapes_of(st.primary))
            if q is not None:
                pivots[k] = q
    wfs = {d: edit_wireframe(wf, edits, pivots) for d, wf in st.wireframes.items()}
    old, new = st.wireframes[main], wfs[main]
    joints = _follow_points(st.joints, old, new)
    landmarks = _follow_points(st.landmarks, old, new)
    carries = []
    if carry:
        # limbs the edit runs into turn out of its way (on the primary wire
        # frame; every density turns them by the same motion)
        _, carries = carry_limbs(old, new, st.joints, st.sweeps[st.primary],
                                  st.shapes_of(st.primary))
        for c in carries:
            wfs = {d: move_parts(w, LIMBS[c.limb][0], c.transform) for d, w in wfs.items()}
            joints = _carry_points(joints, c)
            landmarks = _carry_points(landmarks, c)
    sweeps, shapes = {}, {}
    for n in st.resolutions:
        d = float(st.wireframe_of(n).density)
        # the crotch seam re-spaced where the edit thinned a strip triangle
        sweeps[n] = ease_seam(wfs[d], build_sweep(wfs[d], n, shapes=st.shapes_of(n)),
                              st.sweeps[n])
    doc = dict(st.doc)
    doc["timings"] = {"edit": time.perf_counter() - t}
    doc["carried"] = [{"limb": c.limb, "angle": round(c.angle, 3),
                       "pivot": [round(float(x), 6) for x in c.pivot]} for c in carries]
    return replace(st, wireframes=wfs, sweeps=sweeps, shapes=shapes, joints=joints,
                   landmarks=landmarks, doc=doc)
