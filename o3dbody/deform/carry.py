"""Carrying a limb clear of an edit (issue 13, item 1).

A torso section grown 20 % runs into an arm that hangs a few centimetres
from it; a thigh grown 20 % runs into the other thigh. Equation (1) does
what was asked inside the edited regions; what it cannot know is that a
neighbouring limb is in the way. Here, after the edit, the limbs' sections
are tested against the edited tube in the section planes (cheap: contour
samples against radial functions), and a limb that would be entered is
turned rigidly about its root joint (shoulder, hip), away from the body's
mid-plane about the front axis (an abduction), by the least angle that
clears it with a margin. Its sections keep their contours in their own
frames, its caps and regions move with it; every section of every other
part stays bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..geometry.vectors import rotvec_to_matrix
from ..sweep import min_angles
from ..wireframe import WireFrame
from ..wireframe.model import contour_points

__all__ = ["Carry", "LIMBS", "ON_LIMB", "MARGIN", "MAX_ANGLE", "tube_clearance",
           "changed_runs", "limb_points", "carry_limbs", "move_parts"]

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
#: Smallest angle (degrees) a strip triangle should keep when its limb turns.
THIN_DEG = 10.0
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


def tube_clearance(sections, points) -> np.ndarray:
    """Signed distance of points to a tube of consecutive sections, in the
    section planes.

    Parameters
    ----------
    sections : sequence of WireSection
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
    if len(sections) < 2 or not len(P):
        return out
    from ..wireframe.model import ANGLES, THETA

    C = np.stack([s.centre for s in sections])
    N = np.stack([s.normal for s in sections])
    U = np.stack([s.u for s in sections])
    W = np.stack([s.v for s in sections])
    R = np.stack([s.radius for s in sections])
    R = np.concatenate([R, R[:, :1]], axis=1)
    thg = np.r_[THETA, 2 * np.pi]
    Q = P[None, :, :] - C[:, None, :]                                # (S, P, 3)
    h = np.einsum("spk,sk->sp", Q, N)
    x = np.einsum("spk,sk->sp", Q, U)
    y = np.einsum("spk,sk->sp", Q, W)
    rho = np.hypot(x, y)
    th = np.mod(np.arctan2(y, x), 2 * np.pi)
    k = np.minimum((th / (2 * np.pi / ANGLES)).astype(np.int64), ANGLES - 1)
    w = (th - thg[k]) / (2 * np.pi / ANGLES)
    s_ = np.arange(len(sections))[:, None]
    r = (1 - w) * R[s_, k] + w * R[s_, k + 1]
    gap = rho - r                                                     # (S, P)
    between = (h[:-1] >= 0) & (h[1:] <= 0)
    f = np.where(between, h[:-1] / np.where(between, h[:-1] - h[1:], 1.0), 0.0)
    g = np.where(between, (1 - f) * gap[:-1] + f * gap[1:], np.inf)
    return g.min(axis=0)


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
    """Contour samples of a limb's sections (its parts'), (P, 3)."""
    th = np.arange(SAMPLES) * (2 * np.pi / SAMPLES)
    return np.vstack([contour_points(s, th) for p in LIMBS[limb][0] for s in wf.of_part(p)])


#: The transition strip that joins each limb to the trunk.
STRIP = {"arm_left": "shoulder_left", "arm_right": "shoulder_right",
         "leg_left": "crotch_left", "leg_right": "crotch_right"}
#: Barycentric samples of a strip triangle (its corners are on sections).
_BARY = np.array([[1, 1, 1], [4, 1, 1], [1, 4, 1], [1, 1, 4]], float) / \
    np.array([[3.0], [6.0], [6.0], [6.0]])


def strip_samples(wf: WireFrame, sweep, limb: str):
    """Points on the strip joining a limb to the trunk, (M, 3) for each of its
    triangles' samples, and (M, 3, 3) their barycentric weights on (M, 3)
    corner ids with (M, 3) bool: which corners are on the limb (they turn
    with it; the others stay)."""
    from ..sweep import sweep_layout

    lay = sweep_layout(sweep.resolution, float(wf.density))
    a, b = lay.strips[STRIP[limb]]["triangles"]
    tri = np.asarray(lay.triangles[a:b])
    secs = np.concatenate([np.arange(wf.parts[p][0], wf.parts[p][1] + 1)
                           for p in LIMBS[limb][0]])
    on = np.isin(np.asarray(lay.vertex_section)[tri], secs)
    return tri, on


def _outward_axis(wf: WireFrame, limb: str) -> np.ndarray:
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
    regions = tuple(replace(r, R=Rm @ r.R @ Rm.T, d=r.d @ Rm.T) if r.part in parts else r
                    for r in wf.regions)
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
    """What a limb must keep clear of: ``(old tube, new tube, which of its
    points)`` for every changed run on another part (all its points), and,
    when an arm was edited itself, the unchanged torso and legs (the points
    of its changed sections)."""
    own = LIMBS[limb][0]
    runs = changed_runs(old, new)
    n_pts = sum(new.parts[p][1] - new.parts[p][0] + 1 for p in own) * SAMPLES
    allp = np.ones(n_pts, bool)
    out = [([old.sections[i] for i in ix], [new.sections[i] for i in ix], allp)
           for part, ix in runs if part not in own]
    mine = [i for part, ix in runs if part in own for i in ix
            if new.sections[i] is not old.sections[i]]
    if mine and limb.startswith("arm"):
        sec = np.concatenate([np.arange(new.parts[p][0], new.parts[p][1] + 1) for p in own])
        mask = np.repeat(np.isin(sec, mine), SAMPLES)
        for p in ("torso", "leg_left", "leg_right"):
            a, b = new.parts[p]
            if all(new.sections[i] is old.sections[i] for i in range(a, b + 1)):
                S = list(new.sections[a:b + 1])
                out.append((S, S, mask))
    return out


def carry_limbs(old: WireFrame, new: WireFrame, joints: dict, sweep=None,
                margin: float = MARGIN, max_angle: float = MAX_ANGLE,
                check_angles: bool = False):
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
    clear by ``margin``, since the edited surface sweeps through it. The
    least angle is found by steps of 1 degree, then halving.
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
        P0 = limb_points(old, limb)
        P1 = limb_points(new, limb)
        strip = None
        if sweep is not None and STRIP[limb] is not None:
            tri, on = strip_samples(new, sweep, limb)
            C = np.asarray(sweep.vertices, float)[tri]                    # (F, 3, 3)
            S0 = np.einsum("bk,fkd->fbd", _BARY, C).reshape(-1, 3)
            # its triangles keep their smallest angles (or 10.5 deg)
            amin = np.minimum(min_angles(C), THIN_DEG + 0.5)
            strip = (C, on, amin)
        need = []
        for So, Sn, mask in tubes:
            lo = np.min([s.centre - s.radius.max() for s in Sn + So], axis=0) - 0.05
            hi = np.max([s.centre + s.radius.max() for s in Sn + So], axis=0) + 0.05
            near = mask & ((P1 >= lo) & (P1 <= hi)).all(axis=1)
            if near.any():
                g0 = tube_clearance(So, P0[near])
                req = np.where(g0 >= 0, np.minimum(g0, margin), margin)
                need.append(("limb", Sn, near, req))
            if strip is not None and mask is not None and mask.all():
                nearS = ((S0 >= lo) & (S0 <= hi)).all(axis=1)
                if nearS.any():
                    g0 = tube_clearance(So, S0[nearS])
                    # a strip point already inside stays no deeper
                    need.append(("strip", Sn, nearS, np.minimum(g0, margin)))
        if not need:
            continue
        pivot = np.asarray(joints[root], float)
        axis = _outward_axis(wf, limb)

        def ok(deg):
            T = _rigid(pivot, axis, deg)
            Rm, t = T[:3, :3], T[:3, 3]
            Q = P1 @ Rm.T + t
            QS = None
            if strip is not None:
                C, on, amin = strip
                CT = np.where(on[:, :, None], C @ Rm.T + t, C)
                if check_angles and (min_angles(CT) < amin - 1e-9).any():
                    return False
                QS = np.einsum("bk,fkd->fbd", _BARY, CT).reshape(-1, 3)
            for kind, Sn, near, req in need:
                X = Q[near] if kind == "limb" else QS[near]
                if (tube_clearance(Sn, X) < req - 1e-9).any():
                    return False
            return True

        if ok(0.0):
            continue
        lo_a, hi_a = 0.0, None
        for deg in np.arange(1.0, max_angle + 0.5, 1.0):
            if ok(deg):
                hi_a = float(deg)
                break
            lo_a = float(deg)
        if hi_a is None:
            continue
        for _ in range(6):
            mid = 0.5 * (lo_a + hi_a)
            if ok(mid):
                hi_a = mid
            else:
                lo_a = mid
        T = _rigid(pivot, axis, hi_a)
        wf = move_parts(wf, parts, T)
        carries.append(Carry(limb=limb, angle=hi_a, pivot=pivot, axis=axis, transform=T))
    return wf, carries
