"""The wire frame's data (paper section 3.1): sections, the regions of
equation (1) between key sections, and what can be done with them (rebuild a
region, edit a key section, draw the sections).

Every body gets the same sections, in the same order (their number depends
only on the ``density`` parameter, see :func:`o3dbody.wireframe.plan.section_plan`).

Contours are radial functions ``r(theta)`` about the section's centre at
:data:`ANGLES` fixed angles in the plane basis ``u, v`` (``u`` the paper's
principal axis ``Dp = N x Az``).

Equation (1)
------------
Per region (two consecutive key sections ``Ss``, ``Se`` of a part and the
assistant sections between them, ``t`` = 0 ... 1) the wire frame stores
``R(t)``, the rotation from ``Ss``'s frame to the section's, and ``d(t)``,
the translation of the centre from ``Cs`` (so ``R(0) = I``, ``d(0) = 0``,
``|d(1)| = |CsCe|``), plus each section's residuals from the interpolation
of the two key sections (frame and radial contour). :func:`region_frames`
rebuilds every section from the key sections and those residuals, and
:func:`apply_edit` moves or reshapes a key section and updates its regions.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..geometry.vectors import slerp_frame
from ..landmarks.model import PARTS

__all__ = ["ANGLES", "THETA", "COS", "SIN", "PLAIN_AXES", "PART_NAMES", "PART_LABEL",
           "WireSection", "Region", "WireFrame", "contour_points", "to_section_frame",
           "from_section_frame", "region_frames", "fit_region", "follow_caps", "apply_edit",
           "wireframe_lines"]

#: Radial samples per contour (a multiple of 4: the quadrant axes are samples).
ANGLES = 128
#: The contours' fixed angles, their cosines and sines.
THETA = np.arange(ANGLES) * (2.0 * np.pi / ANGLES)
COS, SIN = np.cos(THETA), np.sin(THETA)
#: Quadrant axes of an ordinary section (see :attr:`WireSection.axes`).
PLAIN_AXES = np.tile((np.arange(4) * (np.pi / 2))[:, None], (1, 2))

#: Part names of the wire frame.
PART_NAMES = ("torso", "head", "arm_left", "arm_right", "leg_left", "leg_right",
              "foot_left", "foot_right")
#: The :data:`o3dbody.landmarks.PARTS` label each part's vertices carry (the
#: feet belong to the legs).
PART_LABEL = {p: PARTS[p.replace("foot", "leg")] for p in PART_NAMES}


@dataclass(frozen=True)
class WireSection:
    """One planar section of the wire frame.

    Attributes
    ----------
    name : str
        ``part/index`` plus ``:label`` for key sections.
    part : str
        One of :data:`PART_NAMES`.
    key : bool
        Key section (at a feature point) or assistant section.
    label : str or None
        Feature name of a key section (``'elbow'``, ...).
    origin : (3,) float64
        The plane's point on the skeleton.
    normal, u, v : (3,) float64
        Unit normal (pointing along the part, distally) and in-plane basis;
        ``u`` is the principal axis ``Dp``.
    centre : (3,) float64
        Centroid of the contour (on the plane).
    radius : (ANGLES,) float64
        Contour ``centre + r_k (cos t_k u + sin t_k v)``, ``t_k = 2 pi k / ANGLES``.
    axes : (4, 2) float64
        For each quadrant axis q (directions u, v, -u, -v): the angle where
        the arc before it ends and the one after it starts. Equal (``q pi / 2``)
        on an ordinary axis; different on a split axis (the contour's clipped
        part between them is the opening); one moved angle on a pinned axis.
    split : tuple of int
        The split axes (0..3).
    support : float
        Fraction of the contour the data saw (1 on a closed mesh).
    """

    name: str
    part: str
    key: bool
    label: str | None
    origin: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    axes: np.ndarray
    split: tuple = ()
    support: float = 1.0

    @property
    def frame(self) -> np.ndarray:
        """(3, 3) rotation, columns ``u, v, normal``."""
        return np.stack([self.u, self.v, self.normal], axis=1)


@dataclass(frozen=True)
class Region:
    """Equation (1) between two key sections of one part.

    Attributes
    ----------
    part : str
    start, end : int
        Indices (into :attr:`WireFrame.sections`) of ``Ss`` and ``Se``.
    members : (K,) int array
        Indices of all sections of the region, ``Ss`` first, ``Se`` last.
    t : (K,) float64
        Parameter of each, 0 ... 1 (evenly spaced).
    R : (K, 3, 3) float64
        ``R(t)``: rotation from ``Ss``'s frame to the section's frame.
    d : (K, 3) float64
        ``d(t)``: translation of the centre from ``Cs``.
    frame_residual : (K, 3, 3) float64
        Section frame relative to the frame interpolated between ``Ss`` and
        ``Se`` (slerp): ``F = slerp(Fs, Fe, t) @ residual``.
    centre_residual : (K, 3) float64
        Centre minus the interpolated centre, in the interpolated frame.
    radius_residual : (K, ANGLES) float64
        Radius minus the interpolated radius.
    axes_residual : (K, 4, 2) float64
    """

    part: str
    start: int
    end: int
    members: np.ndarray
    t: np.ndarray
    R: np.ndarray
    d: np.ndarray
    frame_residual: np.ndarray
    centre_residual: np.ndarray
    radius_residual: np.ndarray
    axes_residual: np.ndarray

    def step(self, i: int, cs) -> tuple[np.ndarray, np.ndarray]:
        """``R, d`` of equation (1) between members ``i`` and ``i + 1``:
        ``P[i+1] = R P[i] + d`` maps section ``i``'s plane (world points) onto
        section ``i + 1``'s; ``cs`` is the centre of ``Ss``."""
        Ri = self.R[i + 1] @ self.R[i].T
        ci = np.asarray(cs, float) + self.d[i]
        return Ri, np.asarray(cs, float) + self.d[i + 1] - Ri @ ci


@dataclass(frozen=True)
class WireFrame:
    """Sections of one body, their regions and the transition data.

    Attributes
    ----------
    sections : tuple of WireSection
        In plan order (see :func:`section_plan`).
    regions : tuple of Region
    parts : dict of str -> (int, int)
        Each part's section index range ``[first, last]`` (inclusive).
    density : float
    points : dict of str -> (3,) array
        Fixed points of the transitions and caps: ``crotch`` (the extra
        vertex of the crotch section), ``tip:<part>`` (cap poles).
    caps : dict of str -> dict
        Per cap (``head``, ``hand_left``, ``heel_left``, ``toe_left`` ...):
        ``base`` section index, ``tip`` (3,), ``axis`` (3,), ``centre`` (3,)
        the rays' origin, ``points`` (P, 3) the body points beyond the base,
        ``floor`` (y of the floor under the feet, or None), ``depth`` and
        ``radius`` (cap length and base radius); :mod:`o3dbody.sweep` places
        the cap vertices from them.
    spacing : float
    """

    sections: tuple
    regions: tuple
    parts: dict
    density: float
    points: dict = field(default_factory=dict)
    caps: dict = field(default_factory=dict)
    spacing: float = 0.0

    def index(self, name: str) -> int:
        """Index of the section named ``part:label`` (key) or ``part/i``."""
        for i, s in enumerate(self.sections):
            if s.name == name or (s.label and f"{s.part}:{s.label}" == name):
                return i
        raise KeyError(name)

    def of_part(self, part: str) -> list[WireSection]:
        a, b = self.parts[part]
        return list(self.sections[a:b + 1])

    def lines(self, samples: int = 32) -> tuple[np.ndarray, np.ndarray]:
        """:func:`wireframe_lines` of this wire frame."""
        return wireframe_lines(self, samples)


def contour_points(s: WireSection, theta=None) -> np.ndarray:
    """3-D contour points of a section at angles ``theta`` (default the
    :data:`ANGLES` samples), (K, 3)."""
    if theta is None:
        r, c, sn = s.radius, COS, SIN
    else:
        th = np.mod(np.asarray(theta, float), 2 * np.pi)
        r = np.interp(th, np.r_[THETA, 2 * np.pi], np.r_[s.radius, s.radius[0]])
        c, sn = np.cos(th), np.sin(th)
    return s.centre + (r * c)[:, None] * s.u + (r * sn)[:, None] * s.v


def _radius_at(s: WireSection, theta) -> np.ndarray:
    """A section's contour radius at angles ``theta`` (K,) (periodic linear
    interpolation of its :data:`ANGLES` samples)."""
    th = np.mod(np.asarray(theta, float), 2 * np.pi)
    return np.interp(th, np.r_[THETA, 2 * np.pi], np.r_[s.radius, s.radius[0]])


def to_section_frame(s: WireSection, points) -> np.ndarray:
    """Points in a section's parametric frame.

    Parameters
    ----------
    s : WireSection
    points : (P, 3) float array
        Internal frame, metres.

    Returns
    -------
    (P, 3) float64
        ``(x / r, y / r, h / rbar)``: ``x, y, h`` the point's coordinates
        along ``u, v, normal`` from the section's centre, ``r`` the contour's
        radius in the point's direction, ``rbar`` its mean radius. These
        follow the section when it moves, turns or changes its contour
        (:func:`from_section_frame`); a uniform scale of the contour scales
        the points about the centre by the same factor.
    """
    q = (np.asarray(points, float).reshape(-1, 3) - s.centre) @ s.frame
    r = _radius_at(s, np.arctan2(q[:, 1], q[:, 0]))
    rbar = float(np.mean(s.radius))
    return np.column_stack([q[:, 0] / r, q[:, 1] / r, q[:, 2] / rbar])


def from_section_frame(s: WireSection, local) -> np.ndarray:
    """Inverse of :func:`to_section_frame`: (P, 3) parametric coordinates in
    section ``s`` -> (P, 3) internal points."""
    L = np.asarray(local, float).reshape(-1, 3)
    r = _radius_at(s, np.arctan2(L[:, 1], L[:, 0]))
    q = np.column_stack([L[:, 0] * r, L[:, 1] * r, L[:, 2] * float(np.mean(s.radius))])
    return s.centre + q @ s.frame.T


def region_frames(region: Region, Ss: WireSection, Se: WireSection) -> list[dict]:
    """Rebuild a region's sections from its two key sections and the stored
    residuals.

    Returns
    -------
    list of dict with ``centre``, ``frame`` (3x3, columns u, v, n),
    ``radius``, ``axes`` per member (``Ss`` and ``Se`` included).
    """
    Fs, Fe = Ss.frame, Se.frame
    out = []
    for j, t in enumerate(region.t):
        Fi = slerp_frame(Fs, Fe, t)
        F = Fi @ region.frame_residual[j]
        c = (1 - t) * Ss.centre + t * Se.centre + Fi @ region.centre_residual[j]
        r = (1 - t) * Ss.radius + t * Se.radius + region.radius_residual[j]
        ax = (1 - t) * Ss.axes + t * Se.axes + region.axes_residual[j]
        out.append({"centre": c, "frame": F, "radius": r, "axes": ax})
    return out


def fit_region(part: str, sections, members) -> Region:
    """Equation (1) and the residuals of one region's sections (see
    :class:`Region`).

    Parameters
    ----------
    part : str
    sections : sequence of WireSection
        The whole wire frame's sections.
    members : (K,) int array
        The region's section indices, ``Ss`` first, ``Se`` last.
    """
    from ..geometry.vectors import matrix_to_rotvec, rotvec_to_matrix

    k = len(members)
    t = np.linspace(0.0, 1.0, k)
    Ss, Se = sections[members[0]], sections[members[-1]]
    Fs, Fe = Ss.frame, Se.frame
    secs = [sections[i] for i in members]
    F = np.array([(s.u, s.v, s.normal) for s in secs]).transpose(0, 2, 1)   # (k, 3, 3) frames
    C = np.stack([s.centre for s in secs])
    rl = matrix_to_rotvec(Fs.T @ Fe)                 # the slerp's rotation, once per region
    # slerp(Fs, Fe, t) per member, as slerp_frame (one batched call)
    Fi = Fs @ rotvec_to_matrix(t[:, None] * rl)
    FiT = Fi.transpose(0, 2, 1)
    ci = (1 - t)[:, None] * Ss.centre + t[:, None] * Se.centre
    rres = np.stack([s.radius for s in secs]) - ((1 - t)[:, None] * Ss.radius
                                                 + t[:, None] * Se.radius)
    ares = np.stack([s.axes for s in secs]) - ((1 - t)[:, None, None] * Ss.axes
                                               + t[:, None, None] * Se.axes)
    return Region(part=part, start=int(members[0]), end=int(members[-1]),
                  members=np.asarray(members), t=t, R=F @ Fs.T, d=C - Ss.centre,
                  frame_residual=FiT @ F, centre_residual=(FiT @ (C - ci)[:, :, None])[:, :, 0],
                  radius_residual=rres, axes_residual=ares)


def _follow(S: WireSection, new: WireSection, points) -> np.ndarray:
    """Points hanging on section ``S`` (P, 3), where they go when ``S``
    becomes ``new``: the same coordinates in its parametric frame."""
    P = np.asarray(points, float).reshape(-1, 3)
    if not len(P):
        return P.copy()
    return from_section_frame(new, to_section_frame(S, P))


def follow_caps(wf: WireFrame, index: int, S: WireSection, new: WireSection):
    """The caps' data and fixed points (``tip:<cap>``, the crotch point and
    band) of the caps based on section ``index`` (and the crotch, on the
    torso's first section), moved with it from ``S`` to ``new``."""
    caps, points = dict(wf.caps), dict(wf.points)
    rot = new.frame @ S.frame.T
    k = float(np.mean(new.radius)) / float(np.mean(S.radius))
    for name, cap in wf.caps.items():
        if cap["base"] != index:
            continue
        c = dict(cap)
        for key in ("tip", "centre"):
            c[key] = _follow(S, new, cap[key])[0]
        c["points"] = _follow(S, new, cap["points"])
        c["axis"] = rot @ np.asarray(cap["axis"], float)
        c["depth"], c["radius"] = cap["depth"] * k, cap["radius"] * k
        if cap.get("floor") is not None:
            c["floor"] = float(_follow(S, new, [S.centre[0], cap["floor"], S.centre[2]])[0, 1])
        if cap.get("clip") is not None:
            cp, cn = cap["clip"]
            c["clip"] = (_follow(S, new, cp)[0], rot @ np.asarray(cn, float))
        caps[name] = c
        if f"tip:{name}" in points:
            points[f"tip:{name}"] = c["tip"]
    if index == wf.parts["torso"][0]:
        for key in ("crotch", "crotch_band"):
            if key in points:
                q = _follow(S, new, points[key])
                points[key] = q[0] if np.ndim(wf.points[key]) == 1 else q
    return caps, points


def apply_edit(wf: WireFrame, section_index: int, transform=None, *, radius_scale=None) -> WireFrame:
    """Move, rotate or reshape one key section; the assistant sections of its
    regions follow through equation (1), other regions stay put, and so do
    the caps and the crotch hanging on it (their data keep their coordinates
    in its parametric frame, :func:`to_section_frame`).

    Parameters
    ----------
    wf : WireFrame
    section_index : int
        A key section (see :meth:`WireFrame.index`).
    transform : (4, 4) array_like, optional
        Rigid motion applied to the section (about the world origin); a
        uniform scale in its upper 3x3 scales the contour.
    radius_scale : float or (ANGLES,) array_like, optional
        Multiplies the contour's radius (reshaping it), after ``transform``.

    Returns
    -------
    WireFrame
        A new wire frame; the regions' residuals are kept, so editing back
        restores the original. Every section outside the edited section's
        regions is the same object as before.
    """
    S = wf.sections[section_index]
    if not S.key:
        raise ValueError(f"section {section_index} ({S.name}) is not a key section")
    T = np.eye(4) if transform is None else np.asarray(transform, float)
    if T.shape != (4, 4):
        raise ValueError(f"transform must be a 4x4 matrix, got shape {T.shape}")
    A = T[:3, :3]
    sc = float(np.cbrt(np.linalg.det(A)))
    if not sc > 0:
        raise ValueError("transform must preserve orientation")
    Rm = A / sc
    U, _, Vt = np.linalg.svd(Rm)
    Rm = U @ Vt
    centre = A @ S.centre + T[:3, 3]
    origin = A @ S.origin + T[:3, 3]
    F = Rm @ S.frame
    radius = S.radius * sc
    if radius_scale is not None:
        radius = radius * np.asarray(radius_scale, float)
    if not (np.isfinite(radius).all() and (radius > 0).all()):
        raise ValueError("the edited contour's radius must stay finite and positive")
    new = replace(S, centre=centre, origin=origin, u=F[:, 0], v=F[:, 1], normal=F[:, 2],
                  radius=radius)
    secs = list(wf.sections)
    secs[section_index] = new
    for reg in wf.regions:
        if section_index not in (reg.start, reg.end):
            continue
        rebuilt = region_frames(reg, secs[reg.start], secs[reg.end])
        for j, i in enumerate(reg.members):
            if i in (reg.start, reg.end):
                continue
            o = rebuilt[j]
            old = secs[i]
            shift = old.origin - old.centre
            Fi = o["frame"]
            secs[i] = replace(old, centre=o["centre"], u=Fi[:, 0], v=Fi[:, 1], normal=Fi[:, 2],
                              radius=o["radius"], axes=o["axes"],
                              origin=o["centre"] + Fi @ (old.frame.T @ shift))
    caps, points = follow_caps(wf, section_index, S, new)
    return replace(wf, sections=tuple(secs), caps=caps, points=points)


def wireframe_lines(wf: WireFrame, samples: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """The sections as closed polylines plus the skeleton-like centre line of
    each part, for a line-set file.

    Returns
    -------
    points : (P, 3) float64
    edges : (E, 2) int64
    """
    pts, edges = [], []
    n0 = 0
    th = np.arange(samples) * (2 * np.pi / samples)
    for s in wf.sections:
        p = contour_points(s, th)
        pts.append(p)
        k = np.arange(samples)
        edges.append(np.stack([n0 + k, n0 + (k + 1) % samples], 1))
        n0 += samples
    for part, (a, b) in wf.parts.items():
        c = np.array([wf.sections[i].centre for i in range(a, b + 1)])
        pts.append(c)
        k = np.arange(len(c) - 1)
        edges.append(np.stack([n0 + k, n0 + k + 1], 1))
        n0 += len(c)
    return np.vstack(pts), np.vstack(edges).astype(np.int64)
