"""Skin weights of the sweep surface: every vertex binds to the bone of the
section it lies on, blended across each joint's neighbourhood.

The rule
--------
The skeleton's bones are named by the joint they start at (glTF and BVH
joints: the node ``elbow_left`` carries the forearm). Each part of the wire
frame follows one chain of joints:

========  =====================================  ===========  ==========
part      chain                                   before it    after it
========  =====================================  ===========  ==========
torso     pelvis waist chest neck head_top         pelvis       neck
+ head
arm       shoulder elbow wrist hand_tip            chest        wrist
leg       hip knee ankle                           pelvis       ankle
foot      ankle toe                                ankle        toe
========  =====================================  ===========  ==========

A section's centre (the mean of its ring of sweep vertices) is projected on
its chain (the polyline through the joints, extended past both ends); its
arc length ``x`` there says which bone it is on. Around every joint ``j``
where the bone changes (at arc length ``s_j``) the section's weight moves
from the bone before to the bone after as ``smoothstep((x - s_j) / 2h + 1/2)``
over ``|x - s_j| < h``, with the half width
``h = BLEND * r_j``, ``r_j`` the mean radius of the chain's section nearest
the joint, at most ``BLEND_MAX`` of either bone's length (so two joints'
neighbourhoods never overlap). Every vertex of a ring takes its section's
weights; a cap's vertices those of its base section, the crotch point and
seam the pelvis. So every vertex has one or two influences (a bone and its
parent), normalised; glTF gets them as four with zeros.

Everything here is in the subject frame in metres (X the subject's left,
Y up, Z front; :mod:`o3dbody.rig.model`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sweep.layout import SweepLayout
from ..wireframe.plan import section_plan

__all__ = ["BLEND", "BLEND_MAX", "JOINT_ORDER", "PARENT", "joint_parents", "chains", "Skin", "section_labels",
           "ring_centres", "skin_weights"]

#: Blend half width at a joint, in radii of the limb there (calibrated against
#: MakeHuman's own skinning, docs/rig.md).
BLEND = 1.0
#: ... and at most this fraction of either bone's length.
BLEND_MAX = 0.45

#: The contract's joints, parents first (the glTF node and BVH order).
JOINT_ORDER = ("pelvis", "waist", "chest", "neck", "head_top",
               "shoulder_left", "elbow_left", "wrist_left", "hand_tip_left",
               "shoulder_right", "elbow_right", "wrist_right", "hand_tip_right",
               "hip_left", "knee_left", "ankle_left", "toe_left",
               "hip_right", "knee_right", "ankle_right", "toe_right")

#: Each joint's parent (the contract's bones, rooted at the pelvis).
PARENT = {"pelvis": None, "waist": "pelvis", "chest": "waist", "neck": "chest",
          "head_top": "neck",
          **{k: v for s in ("left", "right") for k, v in (
              (f"shoulder_{s}", "chest"), (f"elbow_{s}", f"shoulder_{s}"),
              (f"wrist_{s}", f"elbow_{s}"), (f"hand_tip_{s}", f"wrist_{s}"),
              (f"hip_{s}", "pelvis"), (f"knee_{s}", f"hip_{s}"), (f"ankle_{s}", f"knee_{s}"),
              (f"toe_{s}", f"ankle_{s}"))}}


def joint_parents(names=JOINT_ORDER) -> np.ndarray:
    """(J,) parent index of each joint of ``names`` (-1 for the pelvis)."""
    names = list(names)
    return np.array([-1 if PARENT[n] is None else names.index(PARENT[n]) for n in names],
                    np.int64)


def chains() -> list[tuple[tuple[str, ...], str | None, tuple[str, ...], str]]:
    """The parts' chains: (wire-frame parts, joint before the chain or None,
    chain joints, bone after the chain's end)."""
    out = [(("torso", "head"), None, ("pelvis", "waist", "chest", "neck", "head_top"), "neck")]
    for s in ("left", "right"):
        out += [((f"arm_{s}",), "chest", (f"shoulder_{s}", f"elbow_{s}", f"wrist_{s}",
                                           f"hand_tip_{s}"), f"wrist_{s}"),
                ((f"leg_{s}",), "pelvis", (f"hip_{s}", f"knee_{s}", f"ankle_{s}"), f"ankle_{s}"),
                ((f"foot_{s}",), None, (f"ankle_{s}", f"toe_{s}"), f"toe_{s}")]
    return out


@dataclass(frozen=True)
class Skin:
    """Skin weights: vertex ``i`` moves with bone ``a[i]`` weight ``1 - w[i]``
    and bone ``b[i]`` weight ``w[i]``; ``b`` is ``a`` or a child of ``a``.

    Attributes
    ----------
    a, b : (V,) int64
        Joint indices (into the rig's joint names).
    w : (V,) float64
        Weight of ``b``, 0 ... 1.
    """

    a: np.ndarray
    b: np.ndarray
    w: np.ndarray

    def influences(self) -> tuple[np.ndarray, np.ndarray]:
        """glTF's JOINTS_0 and WEIGHTS_0.

        Returns
        -------
        joints : (V, 4) uint8
            Unused slots hold joint 0 with weight 0 (as the glTF validator
            wants).
        weights : (V, 4) float32
            Non-negative, summing to 1 (the first slot takes the rounding).
        """
        V = len(self.a)
        w32 = self.w.astype(np.float32)
        two = (w32 > 0) & (w32 < 1)
        joints = np.zeros((V, 4), np.int64)
        joints[:, 0] = np.where(w32 >= 1, self.b, self.a)
        joints[two, 1] = self.b[two]
        wt = np.zeros((V, 4), np.float32)
        wt[:, 1] = np.where(two, w32, 0.0)
        wt[:, 0] = np.float32(1.0) - wt[:, 1]
        return joints.astype(np.uint8), wt

    def dense(self, n_joints: int) -> np.ndarray:
        """(V, J) weight matrix, rows summing to 1."""
        W = np.zeros((len(self.a), n_joints))
        r = np.arange(len(self.a))
        np.add.at(W, (r, self.a), 1.0 - self.w)
        np.add.at(W, (r, self.b), self.w)
        return W


def section_labels(layout: SweepLayout) -> list[tuple[str, str | None]]:
    """(part, key label or None) of every section of the sweep's layout."""
    out = [(part, label) for part, secs in section_plan(layout.density)
           for label, _, _ in secs if not (part == "head" and label == "neck")]
    if len(out) != layout.n_sections:
        raise ValueError("section plan and sweep layout disagree")
    return out


def ring_centres(vertices: np.ndarray, layout: SweepLayout) -> tuple[np.ndarray, np.ndarray]:
    """Centre (S, 3) and mean radius (S,) of every section's ring of vertices."""
    N = layout.resolution
    ids = layout.ring_start[:, None] + np.arange(N)[None, :]
    ring = vertices[ids]
    c = ring.mean(axis=1)
    r = np.linalg.norm(ring - c[:, None, :], axis=2).mean(axis=1)
    return c, r


def _project(points: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Arc length along the polyline P (K+1, 3) of each point's closest point
    on it (the end segments extended beyond their ends)."""
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    S = np.r_[0.0, np.cumsum(L)]
    K = len(d)
    t = np.einsum("pkj,kj->pk", points[:, None, :] - P[None, :-1, :], d) / (L * L)
    lo = np.where(np.arange(K) == 0, -np.inf, 0.0)
    hi = np.where(np.arange(K) == K - 1, np.inf, 1.0)
    t = np.clip(t, lo, hi)
    q = P[None, :-1, :] + t[..., None] * d[None]
    dist = np.linalg.norm(points[:, None, :] - q, axis=2)
    k = np.argmin(dist, axis=1)
    r = np.arange(len(points))
    return S[k] + t[r, k] * L[k]


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def skin_weights(vertices: np.ndarray, layout: SweepLayout, joints: dict,
                 names=JOINT_ORDER, blend: float = BLEND) -> Skin:
    """Skin weights of a sweep surface (the rule: module docstring).

    Parameters
    ----------
    vertices : (V, 3) float
        Rest sweep vertices, subject frame, metres.
    layout : SweepLayout
        Their layout (``layout.n_vertices == V``).
    joints : dict of str -> (3,) array
        Every joint of :data:`JOINT_ORDER`, same frame.
    names : sequence of str
        Joint order of the returned indices.
    blend : float
        Half width of a joint's neighbourhood in limb radii.

    Returns
    -------
    Skin
    """
    V = np.asarray(vertices, float)
    if len(V) != layout.n_vertices:
        raise ValueError(f"{len(V)} vertices, the layout has {layout.n_vertices}")
    idx = {n: i for i, n in enumerate(names)}
    labels = section_labels(layout)
    centres, radii = ring_centres(V, layout)
    S = layout.n_sections
    sa = np.full(S, -1, np.int64)
    sb = np.full(S, -1, np.int64)
    sw = np.zeros(S)
    for parts, before, chain, after in chains():
        secs = np.array([i for i, (p, _) in enumerate(labels) if p in parts])
        P = np.array([np.asarray(joints[j], float) for j in chain])
        seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
        s_j = np.r_[0.0, np.cumsum(seg)]
        x = _project(centres[secs], P)
        nodes = [idx[chain[m]] for m in range(len(chain) - 1)]
        first = idx[before] if before is not None else nodes[0]
        last = idx[after]
        k = np.searchsorted(s_j, x, side="right") - 1       # segment of each section
        node = np.where(k < 0, first, np.where(k >= len(nodes), last,
                                               np.take(nodes, np.clip(k, 0, len(nodes) - 1))))
        a, b, w = node.copy(), node.copy(), np.zeros(len(secs))
        best = np.full(len(secs), np.inf)
        cuts = []
        if before is not None:
            cuts.append((0, first, nodes[0],
                         [seg[0], np.linalg.norm(P[0] - np.asarray(joints[before], float))]))
        for m in range(1, len(chain) - 1):
            cuts.append((m, nodes[m - 1], nodes[m], [seg[m - 1], seg[m]]))
        if last != nodes[-1]:
            cuts.append((len(chain) - 1, nodes[-1], last, [seg[-1]]))
        for m, n0, n1, lengths in cuts:
            r_j = radii[secs[np.argmin(np.abs(x - s_j[m]))]]
            h = min(blend * r_j, BLEND_MAX * min(lengths))
            off = x - s_j[m]
            near = (np.abs(off) < h) & (np.abs(off) < best)
            a[near], b[near] = n0, n1
            w[near] = _smoothstep(off[near] / (2 * h) + 0.5)
            best = np.where(near, np.abs(off), best)
        sa[secs], sb[secs], sw[secs] = a, b, w
    if (sa < 0).any():
        raise ValueError("sections outside every chain")
    vs = layout.vertex_section
    va = np.full(len(V), idx["pelvis"], np.int64)
    vb = va.copy()
    vw = np.zeros(len(V))
    on = vs >= 0
    va[on], vb[on], vw[on] = sa[vs[on]], sb[vs[on]], sw[vs[on]]
    for cap in layout.caps.values():
        ids = [i for st, m in cap["rings"] for i in range(st, st + m)] + [cap["pole"]]
        base = cap["base"]
        va[ids], vb[ids], vw[ids] = sa[base], sb[base], sw[base]
    # w = 0 or 1 (to a millionth) leaves one influence
    vw = np.where(vw < 1e-6, 0.0, np.where(vw > 1.0 - 1e-6, 1.0, vw))
    one = vw >= 1.0
    va[one], vw[one] = vb[one], 0.0
    vb[vw <= 0] = va[vw <= 0]
    return Skin(a=va, b=vb, w=vw)
