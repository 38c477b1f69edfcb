"""``skeleton.bvh``: the contract's skeleton as Biovision hierarchy.

The hierarchy is the contract's (ROOT pelvis; every joint a JOINT, the
leaves head_top, hand_tip_*, toe_* with an ``End Site`` at zero offset),
offsets in the INPUT's units along the subject's axes (X left, Y up,
Z front: BVH readers take Y as up), the root's offset its rest position
above the floor origin of :mod:`o3dbody.rig.model`. The root has
``Xposition Yposition Zposition Zrotation Xrotation Yrotation`` channels, the
others ``Zrotation Xrotation Yrotation`` (intrinsic Z, then X, then Y, in
degrees: a joint's local rotation is ``Rz @ Rx @ Ry``). The motion has one
frame (the rest pose, all zeros) or two (rest, then a pose).

:func:`read_bvh` reads such a file back (and ordinary BVH files with the
same channel layout).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import ReadError

__all__ = ["Bvh", "bvh_of_rig", "bvh_text", "read_bvh", "ROT_ORDER"]

#: Channel order of the rotations (intrinsic, as BVH means it).
ROT_ORDER = "ZXY"


@dataclass(frozen=True)
class Bvh:
    """A BVH skeleton and motion.

    Attributes
    ----------
    names : tuple of str
        Joints in file order (parents first).
    parents : (J,) int64
        -1 for the root.
    offsets : (J, 3) float64
        Each joint's offset from its parent (the root: its position).
    frames : (K, 3 + 3 J) float64
        Channel values per frame: the root's position, then each joint's
        Z, X, Y rotation in degrees.
    frame_time : float
        Seconds per frame.
    """

    names: tuple
    parents: np.ndarray
    offsets: np.ndarray
    frames: np.ndarray
    frame_time: float = 1.0 / 30.0

    def rotations(self, k: int) -> np.ndarray:
        """(J, 3, 3) local rotations of frame ``k``."""
        deg = self.frames[k, 3:].reshape(-1, 3)
        return Rotation.from_euler(ROT_ORDER, deg, degrees=True).as_matrix()

    def positions(self, k: int = 0) -> np.ndarray:
        """(J, 3) joint positions of frame ``k`` (forward kinematics)."""
        R = self.rotations(k)
        G = np.zeros((len(self.names), 3, 3))
        P = np.zeros((len(self.names), 3))
        for j, p in enumerate(self.parents):
            if p < 0:
                P[j] = self.frames[k, :3]
                G[j] = R[j]
            else:
                P[j] = P[p] + G[p] @ self.offsets[j]
                G[j] = G[p] @ R[j]
        return P


def bvh_of_rig(rig, pose=None) -> Bvh:
    """A rig's skeleton in the input's units (and the pose as frame 2).

    Parameters
    ----------
    rig : o3dbody.rig.Rig
    pose : o3dbody.rig.Pose, optional
    """
    scale = 1.0 / rig.frame.scale                      # metres -> input units
    off = rig.offsets * scale
    rest = np.zeros(3 + 3 * len(rig.names))
    rest[:3] = off[0]
    frames = [rest]
    if pose is not None:
        f = rest.copy()
        f[3:] = Rotation.from_matrix(pose.local).as_euler(ROT_ORDER, degrees=True).reshape(-1)
        frames.append(f)
    return Bvh(names=tuple(rig.names), parents=np.asarray(rig.parents), offsets=off,
               frames=np.array(frames))


def bvh_text(b: Bvh) -> str:
    """The BVH file's text."""
    kids: dict[int, list[int]] = {}
    for j, p in enumerate(b.parents):
        kids.setdefault(int(p), []).append(j)
    lines: list[str] = ["HIERARCHY"]
    def fmt(v) -> str:
        return " ".join(f"{x:.6f}" for x in v).replace("-0.000000", "0.000000")

    def emit(j: int, depth: int) -> None:
        pad = "\t" * depth
        head = "ROOT" if b.parents[j] < 0 else "JOINT"
        lines.append(f"{pad}{head} {b.names[j]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {fmt(b.offsets[j])}")
        ch = ("6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
              if b.parents[j] < 0 else "3 Zrotation Xrotation Yrotation")
        lines.append(f"{pad}\tCHANNELS {ch}")
        if j in kids:
            for c in kids[j]:
                emit(c, depth + 1)
        else:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET 0.000000 0.000000 0.000000",
                          f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    roots = kids.get(-1, [])
    if len(roots) != 1:
        raise ValueError("a BVH skeleton has one root")
    # file order must be the depth-first order of the hierarchy
    order = []

    def walk(j):
        order.append(j)
        for c in kids.get(j, []):
            walk(c)
    walk(roots[0])
    if order != list(range(len(b.names))):
        raise ValueError("joints must be listed in depth-first order")
    emit(roots[0], 0)
    lines += ["MOTION", f"Frames: {len(b.frames)}", f"Frame Time: {b.frame_time:.6f}"]
    lines += [fmt(f) for f in b.frames]
    return "\n".join(lines) + "\n"


def read_bvh(path) -> Bvh:
    """Read a BVH file whose root has 6 channels (position, then rotations in
    :data:`ROT_ORDER`) and every other joint 3 rotations.

    Raises
    ------
    ReadError
        Not such a BVH file.
    """
    try:
        text = open(path).read()
    except OSError as exc:
        raise ReadError(f"cannot read '{path}': {exc.strerror or exc}") from None
    tok = text.split()
    names, parents, offsets = [], [], []
    stack: list[int] = []
    i = 0
    try:
        if tok[i] != "HIERARCHY":
            raise ValueError("no HIERARCHY")
        i += 1
        end_site = 0
        while tok[i] != "MOTION":
            t = tok[i]
            if t in ("ROOT", "JOINT"):
                names.append(tok[i + 1])
                parents.append(stack[-1] if stack else -1)
                i += 2
            elif t == "End":
                end_site += 1
                i += 2
            elif t == "{":
                stack.append(len(names) - 1 if end_site == 0 else -2)
                i += 1
            elif t == "}":
                if stack.pop() == -2:
                    end_site -= 1
                i += 1
            elif t == "OFFSET":
                v = [float(x) for x in tok[i + 1:i + 4]]
                if end_site == 0:
                    offsets.append(v)
                i += 4
            elif t == "CHANNELS":
                n = int(tok[i + 1])
                ch = tok[i + 2:i + 2 + n]
                want = (["Xposition", "Yposition", "Zposition"] if len(names) == 1 else []) + \
                    [f"{a}rotation" for a in ROT_ORDER]
                if ch != want:
                    raise ValueError(f"channels {' '.join(ch)} of {names[-1]}")
                i += 2 + n
            else:
                raise ValueError(f"unexpected '{t}'")
        nf = int(tok[i + 2])
        ft = float(tok[i + 5])
        vals = np.array(tok[i + 6:], float)
        nc = 3 + 3 * len(names)
        if vals.size != nf * nc:
            raise ValueError(f"{vals.size} motion values, expected {nf} x {nc}")
    except (IndexError, ValueError) as exc:
        raise ReadError(f"'{path}' is not a BVH file o3dbody can read: {exc}") from None
    return Bvh(names=tuple(names), parents=np.array(parents, np.int64),
               offsets=np.array(offsets, float), frames=vals.reshape(nf, nc), frame_time=ft)
