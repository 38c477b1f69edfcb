"""``body.glb``: the rigged sweep surface as binary glTF 2.0 (pygltflib).

* one mesh, one triangle primitive: POSITION (metres), NORMAL (unit, area
  weighted), JOINTS_0 / WEIGHTS_0 (:meth:`o3dbody.rig.skin.Skin.influences`),
  indices;
* one skin: the contract's joints as nodes in its hierarchy (the pelvis the
  root, each node translated from its parent, no rest rotation), inverse
  bind matrices (the translation to each joint's rest position, inverted);
* the glTF frame: Y up, the subject facing +Z, metres, origin on the floor
  below the pelvis (:mod:`o3dbody.rig.model`);
* optionally one animation, ``pose``: every joint's rotation, rest at time
  0 and the pose at time 1 (linear), so a viewer plays the pose as linear
  blend skinning.

The skinned mesh's node is a root of the scene and has no transform (the
glTF spec's rule for skinned meshes); the joints' node tree is the other
root.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["glb_bytes", "vertex_normals"]

_FLOAT, _UBYTE, _UINT = 5126, 5121, 5125
_ARRAY, _ELEMENTS = 34962, 34963


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) of an outward mesh."""
    v = np.asarray(vertices, float)
    fn = np.cross(v[triangles[:, 1]] - v[triangles[:, 0]], v[triangles[:, 2]] - v[triangles[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, triangles[:, k], fn)
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(ln > 1e-20, n / np.where(ln > 1e-20, ln, 1.0), np.array([0.0, 1.0, 0.0]))


def glb_bytes(rig, pose=None, name: str = "body") -> bytes:
    """The GLB of a rig.

    Parameters
    ----------
    rig : o3dbody.rig.Rig
    pose : o3dbody.rig.Pose, optional
        Adds the animation ``pose`` (rest at t = 0, this pose at t = 1).
    name : str
        The mesh's name.

    Returns
    -------
    bytes
    """
    import pygltflib as g

    V = np.ascontiguousarray(rig.vertices, np.float32)
    T = np.ascontiguousarray(rig.triangles, np.uint32)
    N = vertex_normals(rig.vertices, rig.triangles).astype(np.float32)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    joints, weights = rig.skin.influences()
    J = len(rig.names)
    ibm = np.tile(np.eye(4, dtype=np.float32), (J, 1, 1))
    ibm[:, :3, 3] = -rig.joints
    # glTF matrices are column-major: the transpose's rows
    ibm_bytes = np.ascontiguousarray(ibm.transpose(0, 2, 1), np.float32).tobytes()

    blobs: list[bytes] = []
    views: list = []
    accessors: list = []

    def add(data: bytes, target=None) -> int:
        off = sum(len(b) for b in blobs)
        blobs.append(data + b"\0" * (-len(data) % 4))
        views.append(g.BufferView(buffer=0, byteOffset=off, byteLength=len(data), target=target))
        return len(views) - 1

    def accessor(data: bytes, ctype, count, kind, target=None, lo=None, hi=None, norm=None) -> int:
        accessors.append(g.Accessor(bufferView=add(data, target), componentType=ctype,
                                    count=int(count), type=kind, min=lo, max=hi,
                                    normalized=norm))
        return len(accessors) - 1

    pos = accessor(V.tobytes(), _FLOAT, len(V), "VEC3", _ARRAY,
                   V.min(axis=0).tolist(), V.max(axis=0).tolist())
    nrm = accessor(N.tobytes(), _FLOAT, len(N), "VEC3", _ARRAY)
    jnt = accessor(np.ascontiguousarray(joints, np.uint8).tobytes(), _UBYTE, len(V), "VEC4",
                   _ARRAY)
    wgt = accessor(np.ascontiguousarray(weights, np.float32).tobytes(), _FLOAT, len(V), "VEC4",
                   _ARRAY)
    idx = accessor(T.reshape(-1).tobytes(), _UINT, T.size, "SCALAR", _ELEMENTS,
                   [int(T.min())], [int(T.max())])
    inv = accessor(ibm_bytes, _FLOAT, J, "MAT4")

    node_base = 1
    nodes = [g.Node(name=name, mesh=0, skin=0)]
    offsets = rig.offsets
    for j, n in enumerate(rig.names):
        kids = [node_base + int(c) for c in np.nonzero(rig.parents == j)[0]]
        nodes.append(g.Node(name=n, translation=[float(x) for x in offsets[j]],
                            children=kids or None))
    prim = g.Primitive(attributes=g.Attributes(POSITION=pos, NORMAL=nrm, JOINTS_0=jnt,
                                               WEIGHTS_0=wgt),
                       indices=idx, mode=4)
    animations = []
    if pose is not None:
        times = np.array([0.0, 1.0], np.float32)
        t_acc = accessor(times.tobytes(), _FLOAT, 2, "SCALAR", None, [0.0], [1.0])
        q = Rotation.from_matrix(pose.local).as_quat()              # x y z w, like glTF
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        samplers, channels = [], []
        for j in range(J):
            keys = np.array([[0.0, 0.0, 0.0, 1.0], q[j]], np.float32)
            out = accessor(keys.tobytes(), _FLOAT, 2, "VEC4")
            samplers.append(g.AnimationSampler(input=t_acc, output=out, interpolation="LINEAR"))
            channels.append(g.AnimationChannel(sampler=len(samplers) - 1,
                                               target=g.AnimationChannelTarget(
                                                   node=node_base + j, path="rotation")))
        animations.append(g.Animation(name="pose", samplers=samplers, channels=channels))
    blob = b"".join(blobs)
    gl = g.GLTF2(
        asset=g.Asset(version="2.0", generator="o3dbody"),
        scene=0,
        scenes=[g.Scene(name=name, nodes=[0, node_base])],
        nodes=nodes,
        meshes=[g.Mesh(name=name, primitives=[prim])],
        skins=[g.Skin(name="skeleton", joints=list(range(node_base, node_base + J)),
                      inverseBindMatrices=inv, skeleton=node_base)],
        accessors=accessors,
        bufferViews=views,
        buffers=[g.Buffer(byteLength=len(blob))],
        animations=animations,
    )
    gl.set_binary_blob(blob)
    return b"".join(gl.save_to_bytes())
