"""Posing a rigged body by joint angles about anatomical axes.

Angles
------
``JOINT[.MOTION]=DEGREES``, the joint one of the contract's (its rotation
turns the bones below it), the motion one of :data:`MOTIONS` (the first
is the default). The axes are the subject's: L (left), U (up), F (front).

* ``elbow_*``, ``knee_*`` ``flexion``: the joint's flexion angle, as a
  goniometer reads it: the angle between the two bones in the plane through
  the upper bone and F, 0 = straight (the elbow bends forwards, the knee
  backwards). An absolute angle: the lower bone turns about the axis square
  to that plane (the joint's medio-lateral axis) until the angle is reached.
* every other motion is a rotation from the pose the body was scanned in:

  - ``shoulder_*``, ``hip_*``: ``flexion`` (about -L: the limb swings
    forwards), ``abduction`` (about +F on the left, -F on the right: away
    from the body), ``rotation`` (about the bone: its front turns outwards);
    applied as rotation, then abduction, then flexion;
  - ``wrist_*``: ``flexion`` (about -L: the fingers swing forwards),
    ``deviation`` (about +-F: the fingers move away from the body);
  - ``ankle_*``: ``flexion`` (about -L: the toes rise);
  - ``waist``, ``chest``, ``neck``: ``flexion`` (about +L: bending forwards),
    ``lateral`` (about -F: bending to the subject's left), ``rotation``
    (about +U: the front turns to the left).

Every rotation is about the joint's rest position, expressed in the rest
frame, and carries the bones below it (``G_b = G_parent(b) o L_b``, as
MakeHuman's rig and glTF's node hierarchy compose them).

Skinning
--------
``sections`` (default): each section moves rigidly: a vertex with weight
``w`` between bone ``a`` and its child ``b`` takes ``G_a o L_b^w``, the
child's rotation by the fraction ``w`` of its angle about the joint, so a
ring keeps its shape and size through a bend (rings inside the bend may
cross each other there). ``lbs``: linear blend skinning with the same
weights, ``(1 - w) G_a + w G_b``, what a glTF viewer does with the GLB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError

__all__ = ["MOTIONS", "ABSOLUTE", "METHODS", "Pose", "parse_angles", "local_rotations",
           "pose_transforms", "pose_points", "pose_rig"]

_L, _U, _F = np.eye(3)

#: Motions of each joint kind (the first one is the default).
MOTIONS = {
    "elbow": ("flexion",), "knee": ("flexion",),
    "shoulder": ("flexion", "abduction", "rotation"), "hip": ("flexion", "abduction", "rotation"),
    "wrist": ("flexion", "deviation"), "ankle": ("flexion",),
    "waist": ("flexion", "lateral", "rotation"), "chest": ("flexion", "lateral", "rotation"),
    "neck": ("flexion", "lateral", "rotation"),
}
#: Motions given as absolute angles (the rest are rotations from the scan).
ABSOLUTE = {("elbow", "flexion"), ("knee", "flexion")}
#: Skinning methods.
METHODS = ("sections", "lbs")
#: Largest absolute flexion of a hinge (degrees).
MAX_FLEXION = 160.0


def _kind(joint: str) -> str:
    return joint.rsplit("_", 1)[0] if joint.endswith(("_left", "_right")) else joint


def parse_angles(items) -> dict[tuple[str, str], float]:
    """``["elbow_left=90", "shoulder_right.abduction=30"]`` (or a dict of
    such keys) -> ``{(joint, motion): degrees}``.

    Raises
    ------
    InputError
        Unknown joint or motion, a value that is not a finite number, a hinge
        angle outside 0 ... 160, or the same motion twice.
    """
    pairs = list(items.items()) if isinstance(items, dict) else []
    if not isinstance(items, dict):
        for it in items:
            key, sep, val = str(it).partition("=")
            if not sep:
                raise InputError(f"--set '{it}': expected JOINT[.MOTION]=DEGREES, "
                                 "e.g. elbow_left=90")
            pairs.append((key.strip(), val.strip()))
    out: dict[tuple[str, str], float] = {}
    for key, val in pairs:
        joint, _, motion = str(key).partition(".")
        kind = _kind(joint)
        side_ok = (joint.endswith(("_left", "_right")) == (kind not in ("waist", "chest", "neck")))
        if kind not in MOTIONS or not side_ok:
            names = ", ".join(f"{k}_left/right" if k not in ("waist", "chest", "neck") else k
                              for k in MOTIONS)
            raise InputError(f"--set '{key}': no joint '{joint}' to pose; joints: {names}")
        motion = motion or MOTIONS[kind][0]
        if motion not in MOTIONS[kind]:
            raise InputError(f"--set '{key}': {kind} has no motion '{motion}'; "
                             f"it has {', '.join(MOTIONS[kind])}")
        try:
            deg = float(val)
        except (TypeError, ValueError):
            raise InputError(f"--set '{key}={val}': the angle must be a number of degrees") from None
        if not np.isfinite(deg):
            raise InputError(f"--set '{key}={val}': the angle must be finite")
        if (kind, motion) in ABSOLUTE and not 0.0 <= deg <= MAX_FLEXION:
            raise InputError(f"--set '{key}={val}': {kind} flexion is the angle between the bones, "
                             f"0 (straight) to {MAX_FLEXION:g} degrees")
        if (joint, motion) in out:
            raise InputError(f"--set '{joint}.{motion}' is given twice")
        out[(joint, motion)] = deg
    return out


def _rot(axis, degrees: float) -> np.ndarray:
    a = np.asarray(axis, float)
    return Rotation.from_rotvec(np.radians(degrees) * a / np.linalg.norm(a)).as_matrix()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def hinge_axis(kind: str, upper: np.ndarray, lower: np.ndarray) -> tuple[np.ndarray, float]:
    """Flexion axis and current flexion angle (degrees) of an elbow or knee.

    Parameters
    ----------
    kind : {'elbow', 'knee'}
    upper, lower : (3,)
        Directions of the bone above (towards the joint) and below it, in
        the subject frame (X left, Y up, Z front).

    Returns
    -------
    axis : (3,) unit
        Turning the lower bone about it by a positive angle bends the joint.
    angle : float
        Current flexion, degrees.
    """
    u, f = _unit(np.asarray(upper, float)), _unit(np.asarray(lower, float))
    # the medio-lateral axis square to the upper bone: robust to a few mm of
    # joint error, which tilts the plane of a 40-degree bend by degrees
    n = _unit(np.cross(u, _F if kind == "elbow" else -_F))
    # signed angle from u to f about n (f's part along n, a carrying angle, stays)
    g = f - (f @ n) * n
    return n, float(np.degrees(np.arctan2(np.cross(u, g) @ n, u @ g)))


def local_rotations(names, joints: np.ndarray, parents: np.ndarray,
                    angles: dict[tuple[str, str], float]) -> np.ndarray:
    """Each joint's rotation ``L_b`` (rest frame) for a set of angles.

    Parameters
    ----------
    names : sequence of str
        Joint names (contract names).
    joints : (J, 3)
        Rest joint positions, subject frame (X left, Y up, Z front).
    parents : (J,) int
    angles : dict
        :func:`parse_angles` output.

    Returns
    -------
    (J, 3, 3) float64
    """
    names = list(names)
    J = np.asarray(joints, float)
    R = np.tile(np.eye(3), (len(names), 1, 1))
    child = {}
    for i, p in enumerate(parents):
        if p >= 0:
            child.setdefault(int(p), i)
    by_joint: dict[str, dict[str, float]] = {}
    for (joint, motion), deg in angles.items():
        by_joint.setdefault(joint, {})[motion] = deg
    for joint, motions in by_joint.items():
        b = names.index(joint)
        kind = _kind(joint)
        sign = -1.0 if joint.endswith("_right") else 1.0
        bone = _unit(J[child[b]] - J[b])
        if kind in ("elbow", "knee"):
            axis, now = hinge_axis(kind, J[b] - J[parents[b]], bone)
            R[b] = _rot(axis, motions["flexion"] - now)
            continue
        m = motions.get
        if kind in ("shoulder", "hip"):
            Rb = _rot(-sign * bone, m("rotation", 0.0))
            Rb = _rot(sign * _F, m("abduction", 0.0)) @ Rb
            Rb = _rot(-_L, m("flexion", 0.0)) @ Rb
        elif kind == "wrist":
            Rb = _rot(-_L, m("flexion", 0.0)) @ _rot(sign * _F, m("deviation", 0.0))
        elif kind == "ankle":
            Rb = _rot(-_L, m("flexion", 0.0))
        else:
            Rb = _rot(_U, m("rotation", 0.0))
            Rb = _rot(-_F, m("lateral", 0.0)) @ Rb
            Rb = _rot(_L, m("flexion", 0.0)) @ Rb
        R[b] = Rb
    return R


def pose_transforms(parents: np.ndarray, joints: np.ndarray,
                    local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Global transforms ``G_b = G_parent o L_b``, ``L_b(x) = R_b (x - h_b) + h_b``.

    Returns
    -------
    R : (J, 3, 3), t : (J, 3)
        Posed point of bone b: ``R[b] @ x + t[b]``.
    """
    n = len(parents)
    R = np.zeros((n, 3, 3))
    t = np.zeros((n, 3))
    for b in range(n):
        Rl = local[b]
        tl = joints[b] - Rl @ joints[b]
        p = parents[b]
        if p < 0:
            R[b], t[b] = Rl, tl
        else:
            R[b], t[b] = R[p] @ Rl, R[p] @ tl + t[p]
    return R, t


def pose_points(points: np.ndarray, a: np.ndarray, b: np.ndarray, w: np.ndarray,
                joints: np.ndarray, local: np.ndarray, R: np.ndarray, t: np.ndarray,
                method: str = "sections") -> np.ndarray:
    """Posed points (P, 3) of points bound to bones ``a``/``b`` with weight ``w``
    of ``b`` (``b`` is ``a`` or its child; see :class:`o3dbody.rig.skin.Skin`)."""
    X = np.asarray(points, float)
    if method == "lbs":
        pa = np.einsum("pij,pj->pi", R[a], X) + t[a]
        pb = np.einsum("pij,pj->pi", R[b], X) + t[b]
        return (1.0 - w)[:, None] * pa + w[:, None] * pb
    if method != "sections":
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    Y = X.copy()
    part = w > 0                      # only blended points turn by a fraction
    if part.any():
        rv = Rotation.from_matrix(local).as_rotvec()[b[part]] * w[part, None]
        Rw = Rotation.from_rotvec(rv).as_matrix()
        h = joints[b[part]]
        Y[part] = np.einsum("pij,pj->pi", Rw, X[part] - h) + h
    return np.einsum("pij,pj->pi", R[a], Y) + t[a]


@dataclass(frozen=True)
class Pose:
    """A posed rig.

    Attributes
    ----------
    angles : dict
        :func:`parse_angles` output.
    local : (J, 3, 3)
        Each joint's rotation (rest frame, rig axes).
    R, t : (J, 3, 3), (J, 3)
        Global bone transforms.
    vertices : (V, 3)
        Posed sweep vertices, rig frame.
    joints : (J, 3)
        Posed joints.
    method : str
    """

    angles: dict
    local: np.ndarray
    R: np.ndarray
    t: np.ndarray
    vertices: np.ndarray
    joints: np.ndarray
    method: str

    def move(self, rig, points: np.ndarray, nearest: np.ndarray) -> np.ndarray:
        """Pose other rig-frame points (P, 3) as the sweep vertices ``nearest``
        (P,) that they are nearest to."""
        sk = rig.skin
        return pose_points(points, sk.a[nearest], sk.b[nearest], sk.w[nearest], rig.joints,
                           self.local, self.R, self.t, self.method)


def pose_rig(rig, angles, method: str = "sections") -> Pose:
    """Pose a rig.

    Parameters
    ----------
    rig : o3dbody.rig.Rig
    angles : dict or list of str
        ``JOINT[.MOTION]`` -> degrees (see :func:`parse_angles`).
    method : {'sections', 'lbs'}

    Returns
    -------
    Pose
    """
    if not isinstance(angles, dict) or any(not isinstance(k, tuple) for k in angles):
        angles = parse_angles(angles)
    local = local_rotations(rig.names, rig.joints, rig.parents, angles)
    R, t = pose_transforms(rig.parents, rig.joints, local)
    sk = rig.skin
    V = pose_points(rig.vertices, sk.a, sk.b, sk.w, rig.joints, local, R, t, method)
    # a joint sits at its bone's head: it moves with its parent's transform
    par = np.where(rig.parents < 0, np.arange(len(rig.parents)), rig.parents)
    Jp = np.einsum("jik,jk->ji", R[par], rig.joints) + t[par]
    return Pose(angles=dict(angles), local=local, R=R, t=t, vertices=V, joints=Jp, method=method)
