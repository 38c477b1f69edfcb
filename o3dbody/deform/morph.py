"""Morphing between two bodies section by section (paper section 4, fig. 14).

Every body has the same sections in the same order, so body A turns into
body B by interpolating each section's parameters, never the vertices in
world space:

- frames ``(u, v, n)`` by slerp;
- centres along the structure: each section's centre is its parent
  section's centre plus an offset kept in the parent's (slerped) frame,
  interpolated linearly (the parent is the previous section of its part;
  the arms hang on the torso's shoulder section, the legs on its crotch
  section, the head on the neck, the feet on the legs' ankle section).
  An arm 20 degrees out in A and 70 degrees out in B swings about the
  shoulder through 45 degrees instead of cutting through the torso;
- contours (radial functions in the section frames) and quadrant axes
  linearly; equation (1)'s regions refitted on the result;
- caps, crotch point and seam by their parametric coordinates
  (:class:`o3dbody.sweep.SweepShapes`), joints and landmarks by theirs in
  their nearest section of A.

``t = 0`` and ``t = 1`` give A and B themselves.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..frame import Frame
from ..geometry.vectors import matrix_to_rotvec, rotvec_to_matrix
from ..sweep import SweepShapes, build_sweep
from ..wireframe import WireFrame
from ..wireframe.model import fit_region, follow_caps, from_section_frame, to_section_frame
from .structure import BodyStructure

__all__ = ["section_parents", "morph_wireframes", "morph_shapes", "morph_frame",
           "morph_structures", "check_compatible"]


def section_parents(wf: WireFrame) -> np.ndarray:
    """Each section's parent along the structure (-1 for the root, the
    torso's first section); parents come before their children.

    Returns
    -------
    (S,) int64
    """
    par = np.arange(len(wf.sections)) - 1
    tor = wf.parts["torso"]
    par[tor[0]] = -1

    def key(part, label):
        a, b = wf.parts[part]
        return next(i for i in range(a, b + 1) if wf.sections[i].label == label)

    par[wf.parts["head"][0]] = tor[1]
    for side in ("left", "right"):
        par[wf.parts[f"arm_{side}"][0]] = key("torso", "shoulder")
        par[wf.parts[f"leg_{side}"][0]] = tor[0]
        par[wf.parts[f"foot_{side}"][0]] = key(f"leg_{side}", "ankle")
    assert (par < np.arange(len(par))).all()
    return par


def check_compatible(A: WireFrame, B: WireFrame) -> None:
    """Two wire frames can be morphed: same plan (density, section names)."""
    if float(A.density) != float(B.density) or len(A.sections) != len(B.sections) or \
            any(a.name != b.name for a, b in zip(A.sections, B.sections)):
        raise InputError(f"the two bodies' wire frames differ (density {A.density} with "
                         f"{len(A.sections)} sections, {B.density} with {len(B.sections)}): "
                         "run both at the same --resolution")


def _lerp(a, b, t):
    return (1.0 - t) * np.asarray(a, float) + t * np.asarray(b, float)


def morph_wireframes(A: WireFrame, B: WireFrame, t: float) -> WireFrame:
    """The wire frame a fraction ``t`` of the way from A to B.

    Parameters
    ----------
    A, B : WireFrame
        Same plan (:func:`check_compatible`).
    t : float
        0 gives A, 1 gives B (the same objects).

    Returns
    -------
    WireFrame
    """
    check_compatible(A, B)
    t = float(t)
    if t == 0.0:
        return A
    if t == 1.0:
        return B
    par = section_parents(A)
    S = len(A.sections)
    FA, FB = _frames(A.sections), _frames(B.sections)
    CA = np.stack([s.centre for s in A.sections])
    CB = np.stack([s.centre for s in B.sections])
    F = FA @ rotvec_to_matrix(t * matrix_to_rotvec(FA.transpose(0, 2, 1) @ FB))
    C = np.zeros((S, 3))
    for i in range(S):
        p = par[i]
        if p < 0:
            C[i] = _lerp(CA[i], CB[i], t)
        else:
            la = FA[p].T @ (CA[i] - CA[p])
            lb = FB[p].T @ (CB[i] - CB[p])
            C[i] = C[p] + F[p] @ _lerp(la, lb, t)
    secs = []
    for i, (a, b) in enumerate(zip(A.sections, B.sections)):
        oa = FA[i].T @ (a.origin - a.centre)
        ob = FB[i].T @ (b.origin - b.centre)
        secs.append(replace(a, centre=C[i], u=F[i][:, 0], v=F[i][:, 1], normal=F[i][:, 2],
                            origin=C[i] + F[i] @ _lerp(oa, ob, t),
                            radius=_lerp(a.radius, b.radius, t), axes=_lerp(a.axes, b.axes, t),
                            support=min(a.support, b.support)))
    regions = tuple(fit_region(r.part, secs, r.members) for r in A.regions)
    # cap data and fixed points: the nearer body's, carried to the new sections
    src = A if t < 0.5 else B
    caps, points = dict(src.caps), dict(src.points)
    bases = sorted({int(c["base"]) for c in src.caps.values()} | {src.parts["torso"][0]})
    for i in bases:
        caps, points = follow_caps(replace(src, caps=caps, points=points), i, src.sections[i],
                                   secs[i])
    t0 = A.parts["torso"][0]
    if "crotch" in A.points and "crotch" in B.points:
        la = to_section_frame(A.sections[t0], A.points["crotch"])
        lb = to_section_frame(B.sections[t0], B.points["crotch"])
        points["crotch"] = from_section_frame(secs[t0], _lerp(la, lb, t))[0]
    return replace(A, sections=tuple(secs), regions=regions, caps=caps, points=points,
                   spacing=float(_lerp(A.spacing, B.spacing, t)))


def morph_shapes(a: SweepShapes, b: SweepShapes, t: float) -> SweepShapes:
    """Parametric caps, crotch and seam a fraction ``t`` of the way from a to b."""
    if a.resolution != b.resolution or float(a.density) != float(b.density):
        raise InputError("the two bodies' sweeps differ in resolution or density")
    return SweepShapes(resolution=a.resolution, density=a.density,
                       caps={k: _lerp(a.caps[k], b.caps[k], t) for k in a.caps},
                       crotch=_lerp(a.crotch, b.crotch, t), seam=_lerp(a.seam, b.seam, t))


def _frames(secs) -> np.ndarray:
    """(S, 3, 3) frames (columns u, v, n) of sections."""
    return np.array([(s.u, s.v, s.normal) for s in secs]).transpose(0, 2, 1)


def _in_frames(secs, idx, P) -> np.ndarray:
    """:func:`to_section_frame` of points ``P`` (K, 3) each in its own
    section ``secs[idx[k]]`` at once."""
    sub = [secs[i] for i in idx]
    C, F = np.array([s.centre for s in sub]), _frames(sub)
    R = np.array([s.radius for s in sub])
    q = np.einsum("kij,ki->kj", F, P - C)
    r = _radius_rows(R, np.arctan2(q[:, 1], q[:, 0]))
    return np.column_stack([q[:, 0] / r, q[:, 1] / r, q[:, 2] / R.mean(axis=1)])


def _from_frames(secs, idx, L) -> np.ndarray:
    """Inverse of :func:`_in_frames`."""
    sub = [secs[i] for i in idx]
    C, F = np.array([s.centre for s in sub]), _frames(sub)
    R = np.array([s.radius for s in sub])
    r = _radius_rows(R, np.arctan2(L[:, 1], L[:, 0]))
    q = np.column_stack([L[:, 0] * r, L[:, 1] * r, L[:, 2] * R.mean(axis=1)])
    return C + np.einsum("kij,kj->ki", F, q)


def _radius_rows(R, theta) -> np.ndarray:
    """Row k of ``R`` (K, ANGLES) interpolated at angle ``theta[k]``."""
    n = R.shape[1]
    x = np.mod(theta, 2 * np.pi) / (2 * np.pi) * n
    i0 = np.floor(x).astype(np.int64) % n
    w = x - np.floor(x)
    k = np.arange(len(R))
    return (1 - w) * R[k, i0] + w * R[k, (i0 + 1) % n]


def _morph_points(pa: dict, pb: dict, A: WireFrame, B: WireFrame, W: WireFrame, t: float) -> dict:
    """Points of both bodies (joints, landmarks) in the parametric frame of
    their nearest section in A, interpolated there and placed on W."""
    names = [k for k in pa if k in pb and pa[k] is not None and pb[k] is not None]
    if not names:
        return {}
    PA = np.array([pa[k] for k in names], float)
    PB = np.array([pb[k] for k in names], float)
    C = np.stack([s.centre for s in A.sections])
    idx = np.argmin(np.linalg.norm(C[None, :, :] - PA[:, None, :], axis=2), axis=1)
    L = _lerp(_in_frames(A.sections, idx, PA), _in_frames(B.sections, idx, PB), t)
    return dict(zip(names, _from_frames(W.sections, idx, L)))


def morph_frame(fa: Frame, fb: Frame, t: float) -> Frame:
    """The input frame a fraction ``t`` of the way from A's to B's: axes by
    slerp, origin linearly, in A's units (B's origin converted); ``t = 0``
    is A's frame and ``t = 1`` B's (when their units agree), so the ends'
    files are A's and B's own."""
    if t == 0.0:
        return fa
    if t == 1.0 and fa.units == fb.units:
        return fb
    Ra, Rb = fa.rotation, fb.rotation                         # rows left, up, front
    R = (Ra.T @ rotvec_to_matrix(t * matrix_to_rotvec(Ra @ Rb.T))).T
    ob = np.asarray(fb.origin, float) * (fb.scale / fa.scale)
    conf = {k: min(float(fa.confidence.get(k, 1.0)), float(fb.confidence.get(k, 1.0)))
            for k in set(fa.confidence) | set(fb.confidence)}
    return Frame(up=R[1], front=R[2], left=R[0], units=fa.units,
                 origin=_lerp(fa.origin, ob, t), confidence=conf)


def morph_structures(A: BodyStructure, B: BodyStructure, t: float) -> BodyStructure:
    """The body a fraction ``t`` of the way from A to B.

    Parameters
    ----------
    A, B : BodyStructure
        Sweeps at a common resolution (A's first resolution must be B's too).
    t : float
        In [0, 1]; 0 and 1 return A's and B's sweeps exactly.

    Returns
    -------
    BodyStructure
        In the input frame :func:`morph_frame` (A's at 0, B's at 1) and A's
        units; the resolutions both have, A's order. Its
        ``doc['timings']['morph']`` holds the seconds taken.

    Raises
    ------
    InputError
        ``t`` outside [0, 1], or the bodies' structures differ (run both at
        the same resolution).
    """
    t = float(t)
    if not (0.0 <= t <= 1.0):
        raise InputError(f"--t must be in 0 .. 1, got {t}")
    res = tuple(n for n in A.resolutions if n in B.resolutions)
    if not res or res[0] != A.primary:
        raise InputError(f"the bodies have no sweep resolution in common with the first's "
                         f"({A.primary}; the second has {', '.join(map(str, B.resolutions))}): "
                         "run both at the same --resolution")
    start = time.perf_counter()
    wfs, sweeps, shapes = {}, {}, {}
    for n in res:
        wa, wb = A.wireframe_of(n), B.wireframe_of(n)
        check_compatible(wa, wb)
        d = float(wa.density)
        if d not in wfs:
            wfs[d] = morph_wireframes(wa, wb, t)
        if t == 0.0:
            sweeps[n], shapes[n] = A.sweeps[n], A.shapes_of(n)
        elif t == 1.0:
            sweeps[n], shapes[n] = B.sweeps[n], B.shapes_of(n)
        else:
            sweeps[n] = build_sweep(wfs[d], n, shapes=morph_shapes(A.shapes_of(n),
                                                                   B.shapes_of(n), t))
    wa, wb = A.wireframe_of(A.primary), B.wireframe_of(A.primary)
    W = wfs[float(wa.density)]
    if t in (0.0, 1.0):
        src = A if t == 0.0 else B
        joints, landmarks = dict(src.joints), dict(src.landmarks)
    else:
        joints = _morph_points(A.joints, B.joints, wa, wb, W, t)
        landmarks = _morph_points(A.landmarks, B.landmarks, wa, wb, W, t)
    bones = tuple(b for b in A.bones if b[0] in joints and b[1] in joints)
    doc = dict(A.doc)
    doc["timings"] = {"morph": time.perf_counter() - start}
    return BodyStructure(frame=morph_frame(A.frame, B.frame, t), resolutions=res,
                         wireframes=wfs, sweeps=sweeps,
                         joints=joints, bones=bones, landmarks=landmarks, doc=doc,
                         shapes=shapes)
