"""Carrying a limb clear of an edit (issue 13, item 1).

A torso section grown 20 % runs into an arm that hangs a few centimetres
from it; a thigh grown 20 % runs into the other thigh. Equation (1) does
what was asked inside the edited regions; what it cannot know is that a
neighbouring limb is in the way. Here, after the edit, each limb's sections
and the strip that joins it to the trunk are tested against the edited
tubes in the section planes (cheap: contour samples against radial
functions), and a limb that would be entered is turned rigidly away from
the body's mid-plane about the front axis (an abduction), about its root
joint or a point above it, by the least angle that clears it with a
margin. Its sections keep their contours in their own frames, its caps,
regions, joints and landmarks move with it; every section of every other
part stays bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..geometry.vectors import rotvec_to_matrix
from ..sweep import min_angles
from ..wireframe import WireFrame
from .seam import THIN_DEG, ease_seam

__all__ = ["Carry", "Tube", "LIMBS", "ON_LIMB", "MARGIN", "MAX_ANGLE", "tube_clearance",
           "changed_runs", "limb_points", "carry_limbs", "move_parts", "strip_samples"]

#: The limbs that can be carried: chain name -> (parts, root joint).
LIMBS = {
    "arm_left": (("arm_left",), "shoulder_left"),
    "arm_right": (("arm_right",), "shoulder_right"),
    "leg_left": (("leg_left", "foot_left"), "hip_left"),
    "leg_right": (("leg_right", "foot_right"), "hip_right"),
}
#: Joints and landmarks on a limb (they turn with it): kind -> names.
ON_LIMB = {
    "arm": ("elbow_{s}", "wrist_{s}", "hand_tip_{s}", "finger_tip_{s}", "forearm_{s}",
            "mid_upper_arm_{s}"),
    "leg": ("knee_{s}", "ankle_{s}", "toe_{s}", "toe_tip_{s}", "calf_{s}", "mid_thigh_{s}",
            "thigh_{s}"),
}
#: Clearance kept between a carried limb and the edited surface, metres
#: (covers the mesh's chords between contour samples and between rings).
MARGIN = 0.004
#: The largest turn a carry may make, degrees (beyond it the limb is left
#: where it is: the edit is not what a body can take).
MAX_ANGLE = 30.0
#: Contour samples per limb section in the test.
SAMPLES = 64


@dataclass(frozen=True)
class Carry:
    """One carried limb.

    Attributes
    ----------
    limb : str
        ``arm_left`` ... ``leg_right``.
    angle : float
        Degrees turned (about ``axis`` through ``pivot``).
    pivot : (3,) float64
        Its root joint (internal frame).
    axis : (3,) float64
        Unit axis.
    transform : (4, 4) float64
        The rigid motion.
    """

    limb: str
    angle: float
    pivot: np.ndarray
    axis: np.ndarray
    transform: np.ndarray


@dataclass(frozen=True)
class Tube:
    """Consecutive sections of one part stacked for :func:`tube_clearance`:
    centres, normals, ``u``, ``v`` (S, 3) and radii (S, ANGLES + 1), the
    first radius repeated."""

    C: np.ndarray
    N: np.ndarray
    U: np.ndarray
    W: np.ndarray
    R: np.ndarray

    @classmethod
    def of(cls, sections) -> "Tube":
        if isinstance(sections, Tube):
            return sections
        R = np.stack([s.radius for s in sections])
        return cls(C=np.stack([s.centre for s in sections]),
                   N=np.stack([s.normal for s in sections]),
                   U=np.stack([s.u for s in sections]), W=np.stack([s.v for s in sections]),
                   R=np.concatenate([R, R[:, :1]], axis=1))


def tube_clearance(sections, points) -> np.ndarray:
    """Signed distance of points to a tube of consecutive sections, in the
    section planes.

    Parameters
    ----------
    sections : sequence of WireSection, or Tube
        Consecutive sections of one part (normals along the part).
    points : (P, 3) float array

    Returns
    -------
    (P,) float64
        For a point between two consecutive planes: its radial distance from
        the centre line minus the contour's radius in its direction, both
        interpolated between the two planes (negative inside); ``inf`` for a
        point between no two planes.
    """
    P = np.asarray(points, float).reshape(-1, 3)
    out = np.full(len(P), np.inf)
    if len(sections.C if isinstance(sections, Tube) else sections) < 2 or not len(P):
        return out
    t = Tube.of(sections)
    C, N, U, W, R = t.C, t.N, t.U, t.W, t.R
    n_ang = R.shape[1] - 1
    h = N @ P.T - np.einsum("sk,sk->s", N, C)[:, None]              # (S, P) plane heights
    si, pi = np.nonzero((h[:-1] >= 0) & (h[1:] <= 0))                # the pairs a point is in
    if not len(si):
        return out
    step = 2 * np.pi / n_ang

    def gap(k):
        q = P[pi] - C[k]
        x, y = np.einsum("pk,pk->p", q, U[k]), np.einsum("pk,pk->p", q, W[k])
        th = np.mod(np.arctan2(y, x), 2 * np.pi)
        j = np.minimum((th / step).astype(np.int64), n_ang - 1)
        w = th / step - j
        return np.hypot(x, y) - ((1 - w) * R[k, j] + w * R[k, j + 1])

    h0, h1 = h[si, pi], h[si + 1, pi]
    d = h0 - h1
    f = np.where(d > 0, h0 / np.where(d > 0, d, 1.0), 0.0)
    g = (1 - f) * gap(si) + f * gap(si + 1)
    np.minimum.at(out, pi, g)
    return out


def changed_runs(old: WireFrame, new: WireFrame) -> list[tuple[str, list[int]]]:
    """The runs of consecutive sections an edit changed, per part, each with
    one unchanged section either side when the part has it: ``(part,
    indices)``."""
    runs = []
    for part, (a, b) in new.parts.items():
        ch = [i for i in range(a, b + 1) if new.sections[i] is not old.sections[i]]
        if not ch:
            continue
        start = ch[0]
        for j, i in enumerate(ch):
            if j + 1 == len(ch) or ch[j + 1] != i + 1:
                runs.append((part, list(range(max(a, start - 1), min(b, i + 1) + 1))))
                if j + 1 < len(ch):
                    start = ch[j + 1]
    return runs


def limb_points(wf: WireFrame, limb: str) -> np.ndarray:
    """Contour samples of a limb's sections (its parts'), :data:`SAMPLES` per
    section at evenly spaced angles, (P, 3)."""
    S = [s for p in LIMBS[limb][0] for s in wf.of_part(p)]
    step = len(S[0].radius) // SAMPLES
    th = np.arange(SAMPLES) * (2 * np.pi / SAMPLES)
    r = np.stack([s.radius[::step] for s in S])                       # (K, SAMPLES)
    C = np.stack([s.centre for s in S])[:, None, :]
    U = np.stack([s.u for s in S])[:, None, :]
    W = np.stack([s.v for s in S])[:, None, :]
    return (C + (r * np.cos(th))[:, :, None] * U + (r * np.sin(th))[:, :, None] * W).reshape(-1, 3)


#: The transition strip that joins each limb to the trunk.
STRIP = {"arm_left": "shoulder_left", "arm_right": "shoulder_right",
         "leg_left": "crotch_left", "leg_right": "crotch_right"}
#: Barycentric samples of a strip triangle: inside and along its edges (its
#: corners are on sections).
_BARY = np.array([[2, 2, 2], [4, 1, 1], [1, 4, 1], [1, 1, 4], [3, 3, 0], [0, 3, 3], [3, 0, 3],
                  [5, 1, 0], [1, 5, 0], [0, 5, 1], [0, 1, 5], [5, 0, 1], [1, 0, 5]],
                 float) / 6.0


def strip_samples(wf: WireFrame, sweep, limb: str):
    """The strip joining a limb to the trunk: its triangles' corner ids
    (F, 3) in the sweep, and (F, 3) bool, which corners are on the limb's
    sections (they turn with it; the others stay)."""
    from ..sweep import sweep_layout

    lay = sweep_layout(sweep.resolution, float(wf.density))
    a, b = lay.strips[STRIP[limb]]["triangles"]
    tri = np.asarray(lay.triangles[a:b])
    secs = np.concatenate([np.arange(wf.parts[p][0], wf.parts[p][1] + 1)
                           for p in LIMBS[limb][0]])
    on = np.isin(np.asarray(lay.vertex_section)[tri], secs)
    return tri, on


def _outward_axis(limb: str) -> np.ndarray:
    """The abduction axis of a limb: the body's front (internal Z), signed
    so that a positive turn takes the limb's far end away from the mid-plane
    (internal X is left)."""
    return np.array([0.0, 0.0, 1.0 if limb.endswith("left") else -1.0])


def _rigid(pivot, axis, deg) -> np.ndarray:
    T = np.eye(4)
    Rm = rotvec_to_matrix(np.asarray(axis, float) * np.radians(deg))
    T[:3, :3] = Rm
    T[:3, 3] = pivot - Rm @ pivot
    return T


def move_parts(wf: WireFrame, parts, T) -> WireFrame:
    """A wire frame with whole parts moved rigidly by ``T`` (4, 4): their
    sections (contours unchanged in their frames), their regions' world
    rotations and offsets, the caps based on them and their tips."""
    T = np.asarray(T, float)
    Rm, t = T[:3, :3], T[:3, 3]
    secs = list(wf.sections)
    idx = set()
    for p in parts:
        a, b = wf.parts[p]
        for i in range(a, b + 1):
            s = secs[i]
            secs[i] = replace(s, centre=Rm @ s.centre + t, origin=Rm @ s.origin + t,
                              u=Rm @ s.u, v=Rm @ s.v, normal=Rm @ s.normal)
            idx.add(i)
    regions = tuple(replace(r, R=Rm @ r.R @ Rm.T, d=r.d @ Rm.T)
                    if r.part in parts else r for r in wf.regions)
    caps, points = dict(wf.caps), dict(wf.points)
    for name, cap in wf.caps.items():
        if cap["base"] not in idx:
            continue
        c = dict(cap)
        for key in ("tip", "centre"):
            c[key] = Rm @ np.asarray(cap[key], float) + t
        c["points"] = np.asarray(cap["points"], float).reshape(-1, 3) @ Rm.T + t
        c["axis"] = Rm @ np.asarray(cap["axis"], float)
        if cap.get("clip") is not None:
            cp, cn = cap["clip"]
            c["clip"] = (Rm @ np.asarray(cp, float) + t, Rm @ np.asarray(cn, float))
        caps[name] = c
        if f"tip:{name}" in points:
            points[f"tip:{name}"] = c["tip"]
    return replace(wf, sections=tuple(secs), regions=regions, caps=caps, points=points)


def _tubes(old: WireFrame, new: WireFrame, limb: str):
    """What a limb must keep clear of: ``(old tube, new tube)`` of every
    changed run on another part. (An edited arm is not turned away from the
    torso: on the one body where its edit makes crossings, m_muscular_abd20,
    its root already runs through the torso and turning it made 27 crossing
    triangles instead of 5.)"""
    own = LIMBS[limb][0]
    return [([old.sections[i] for i in ix], [new.sections[i] for i in ix])
            for part, ix in changed_runs(old, new) if part not in own]


#: Offsets from the root joint (metres: towards the mid-plane, up) of the
#: points a limb may turn about, nearest first. A point above the joint
#: makes the turn more a shift outwards (a wider shoulder girdle or pelvis),
#: one towards the mid-plane is where the girdle turns (about the
#: sternoclavicular joint, the pubis); both twist the strip less.
PIVOT_OFFSETS = sorted(((m, h) for m in (0.0, 0.05, 0.1) for h in (0.0, 0.1, 0.2)),
                       key=lambda o: (np.hypot(*o), o))


def _pivots(limb: str, root) -> list:
    """The points a limb may turn about, in the order tried: its root joint
    first, then :data:`PIVOT_OFFSETS` from it."""
    root = np.asarray(root, float)
    side = 1.0 if limb.endswith("left") else -1.0          # internal X is left
    return [root + np.array([-side * m, h, 0.0]) for m, h in PIVOT_OFFSETS]


def _strip_turned(strip, T):
    """A strip's triangles' corners (F, 3, 3) with its limb-side ones turned."""
    C, on, _ = strip
    return np.where(on[:, :, None], C @ T[:3, :3].T + T[:3, 3], C)


def _thin(strip, pivot, axis, deg, built=None) -> int:
    """How many of a strip's triangles of 10 deg or more a turn makes
    thinner: on the strip alone, under 10.05 deg (a margin for what the
    build moves too); ``built(T)``, if given, is the strip's corners in the
    sweep built with the limb turned by ``T`` (the crotch point and seam
    follow the thighs' top rings there, the seam re-spaced), and counts
    those under 10 deg."""
    if strip is None:
        return 0
    T = _rigid(pivot, axis, deg)
    if built is None:
        return int((min_angles(_strip_turned(strip, T)) < strip[2]).sum())
    # built, exact: 10 deg itself (the margin covers the strip turned alone)
    return int((min_angles(built(T)) < np.minimum(strip[2], THIN_DEG)).sum())


def _clear(P1, strip, need, pivot, axis, deg) -> bool:
    """Whether a limb (its points ``P1``, its strip) turned by ``deg`` about
    ``pivot`` keeps every clearance asked."""
    T = _rigid(pivot, axis, deg)
    R, t = T[:3, :3], T[:3, 3]
    QS = None
    for kind, Sn, near, req in need:
        if kind == "limb":
            X = P1[near] @ R.T + t
        else:
            if QS is None:
                QS = np.einsum("bk,fkd->fbd", _BARY, _strip_turned(strip, T)).reshape(-1, 3)
            X = QS[near]
        if (tube_clearance(Sn, X) < req - 1e-9).any():
            return False
    return True


def _least_angle(ok, max_angle: float):
    """The least angle in (0, max_angle] that ``ok`` accepts (steps of 3
    degrees, then halving to 1/16 degree), None if none does."""
    lo, hi = 0.0, None
    for deg in np.minimum(np.arange(3.0, max_angle + 2.9, 3.0), max_angle):
        if ok(float(deg)):
            hi = float(deg)
            break
        lo = float(deg)
    if hi is None:
        return None
    while hi - lo > 1.0 / 16:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _choose(P1, strip, need, built, pivots, axis, max_angle):
    """``(thin, angle, pivot)`` of the turn taken (see :func:`carry_limbs`),
    None if no pivot clears within ``max_angle``."""
    best, unbuilt = None, []
    for pivot in pivots:
        deg = _least_angle(lambda d, p=pivot: _clear(P1, strip, need, p, axis, d), max_angle)
        if deg is None:
            continue
        thin = _thin(strip, pivot, axis, deg)
        if thin == 0 and built is not None:       # confirmed on the sweep itself
            thin = _thin(strip, pivot, axis, deg, built)
        elif built is not None:
            unbuilt.append((deg, pivot))
        if best is None or (thin, deg) < best[:2]:
            best = (thin, deg, pivot)
        if thin == 0:
            return best
    # none keeps the strip on its own: built, the crotch seam re-spaced
    # (:func:`o3dbody.deform.seam.ease_seam`) may keep it
    for deg, pivot in unbuilt:
        thin = _thin(strip, pivot, axis, deg, built)
        if (thin, deg) < best[:2]:
            best = (thin, deg, pivot)
        if thin == 0:
            break
    return best


def carry_limbs(old: WireFrame, new: WireFrame, joints: dict, sweep=None, shapes=None,
                margin: float = MARGIN, max_angle: float = MAX_ANGLE):
    """Turn the limbs an edit runs into out of its way.

    Parameters
    ----------
    old, new : WireFrame
        Before and after the edit (``new``'s unchanged sections are the same
        objects as ``old``'s).
    joints : dict
        Internal-frame joints (the limbs' roots: ``shoulder_*``, ``hip_*``).
    sweep : SweepSurface, optional
        The unedited sweep on ``old``: the strips joining the limbs to the
        trunk (shoulders, crotch) are tested too, at samples of their
        triangles (their limb-side corners turn, the others stay).
    shapes : SweepShapes, optional
        ``sweep``'s parametric caps and crotch: a turn's strip angles are
        then those of the sweep built with it (the crotch point and seam
        move with the thighs' top rings).
    margin : float
        Clearance kept, metres.
    max_angle : float
        Largest turn, degrees.

    Returns
    -------
    wf : WireFrame
        ``new`` with the carried limbs turned.
    carries : list of Carry

    Notes
    -----
    A limb point (a contour sample of its sections) that was clear of the
    edited tube by ``g0`` must stay clear by ``min(g0, margin)``; one that
    was inside it (a limb that already touched the body there) must end
    clear by ``margin``, since the edited surface sweeps through it; the
    samples of its strip (:data:`_BARY`) must stay clear by ``min(g0,
    margin)``. Each pivot (:func:`_pivots`) gets its least clearing angle
    (:func:`_least_angle`); the first whose turn leaves every strip triangle
    of 10 deg or more at 10 deg (on the strip turned alone, then on the
    sweep built) is taken; if none does, the pivots the strip alone
    rejected are built in turn (the sweep's crotch seam is re-spaced after
    a turn, :func:`o3dbody.deform.seam.ease_seam`, which may keep the
    strip): the first that keeps it, else the one that makes the fewest
    thinner (then the least angle). A limb no pivot clears within
    ``max_angle`` stays where it is.
    """
    carries = []
    wf = new
    for limb, (parts, root) in LIMBS.items():
        if root not in joints or any(p not in wf.parts for p in parts):
            continue
        # against the edit alone: a limb carried before is no edited tube
        tubes = _tubes(old, new, limb)
        if not tubes:
            continue
        P1 = limb_points(new, limb)
        same = all(new.sections[i] is old.sections[i] for p in parts
                   for i in range(new.parts[p][0], new.parts[p][1] + 1))
        P0 = P1 if same else limb_points(old, limb)
        strip = None
        if sweep is not None:
            tri, on = strip_samples(new, sweep, limb)
            C = np.asarray(sweep.vertices, float)[tri]                    # (F, 3, 3)
            S0 = np.einsum("bk,fkd->fbd", _BARY, C).reshape(-1, 3)
            # samples on the trunk's side alone do not turn: not the carry's
            turns = (np.einsum("bk,fk->fb", _BARY, on.astype(float)) > 0).reshape(-1)
            # its triangles of 10 deg or more keep 10 deg (a little over)
            amin = np.where(min_angles(C) >= THIN_DEG, THIN_DEG + 0.05, -1.0)
            strip = (C, on, amin)
        need = []
        for So, Sn in tubes:
            lo = np.min([s.centre - s.radius.max() for s in Sn + So], axis=0) - 0.05
            hi = np.max([s.centre + s.radius.max() for s in Sn + So], axis=0) + 0.05
            near = ((P1 >= lo) & (P1 <= hi)).all(axis=1)
            if near.any():
                g0 = tube_clearance(So, P0[near])
                req = np.where(g0 >= 0, np.minimum(g0, margin), margin)
                need.append(("limb", Tube.of(Sn), near, req))
            if strip is not None:
                nearS = turns & ((S0 >= lo) & (S0 <= hi)).all(axis=1)
                g0 = tube_clearance(So, S0[nearS])
                # a strip sample already inside the tube (touching thighs)
                # is the trunk's: no turn takes it out
                nearS[np.flatnonzero(nearS)[g0 < 0]] = False
                if nearS.any():
                    need.append(("strip", Tube.of(Sn), nearS,
                                 np.minimum(g0[g0 >= 0], margin)))
        if not need:
            continue
        built = None
        if strip is not None and shapes is not None:
            from ..sweep import build_sweep

            def built(T, parts=parts, tri=tri):
                w = move_parts(new, parts, T)
                return ease_seam(w, build_sweep(w, sweep.resolution, shapes=shapes),
                                 sweep).vertices[tri]
        axis = _outward_axis(limb)
        if _clear(P1, strip, need, joints[root], axis, 0.0):
            continue
        best = _choose(P1, strip, need, built, _pivots(limb, joints[root]), axis,
                       max_angle)
        if best is None:
            continue
        _, deg, pivot = best
        T = _rigid(pivot, axis, deg)
        wf = move_parts(wf, parts, T)
        carries.append(Carry(limb=limb, angle=deg, pivot=pivot, axis=axis, transform=T))
    return wf, carries
