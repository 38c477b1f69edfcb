"""The rig's files in an output folder, registered with
:func:`o3dbody.io.bundle.register_writer` (this module is one of
``o3dbody.io.bundle.EXPORTER_MODULES``):

- ``body.glb`` (role ``glb``): the rigged sweep (:mod:`o3dbody.rig.gltf`);
- ``skeleton.bvh`` (role ``bvh``): the skeleton (:mod:`o3dbody.rig.bvh`).

Both are written by every run that has a sweep and all the contract's
joints (together about 0.1 s: docs/rig.md); ``o3dbody export OUTDIR``
writes them into an existing folder.

``o3dbody pose`` writes them for its posed folder with the pose as the
GLB's animation and the BVH's second frame (:func:`write_glb`,
:func:`write_bvh`).
"""

from __future__ import annotations

from pathlib import Path

from ..io.bundle import register_writer
from .skin import JOINT_ORDER

__all__ = ["GLB_FILE", "BVH_FILE", "rig_wanted", "write_glb", "write_bvh"]

GLB_FILE = "body.glb"
BVH_FILE = "skeleton.bvh"

_last: list = [None, None]       # (result, rig): both writers of one run share the rig


def rig_wanted(result) -> bool:
    """A run's result can be rigged: it has a sweep and every joint."""
    return result.sweep is not None and all(n in result.joints for n in JOINT_ORDER)


def _rig(result):
    from .model import rig_from_result

    if _last[0] is not result:
        _last[:] = [result, rig_from_result(result)]
    return _last[1]


def write_glb(path, rig, pose=None) -> None:
    """Write a rig's GLB at ``path``."""
    from .gltf import glb_bytes

    Path(path).write_bytes(glb_bytes(rig, pose))


def write_bvh(path, rig, pose=None) -> None:
    """Write a rig's BVH at ``path``."""
    from .bvh import bvh_of_rig, bvh_text

    Path(path).write_text(bvh_text(bvh_of_rig(rig, pose)))


@register_writer("glb", GLB_FILE, wanted=rig_wanted)
def _write_glb(result, path: Path) -> None:
    write_glb(path, _rig(result))


@register_writer("bvh", BVH_FILE, wanted=rig_wanted)
def _write_bvh(result, path: Path) -> None:
    try:
        write_bvh(path, _rig(result))
    finally:
        _last[:] = [None, None]
