"""The deform package's files in an output folder, registered with
:func:`o3dbody.io.bundle.register_writer` (this module is one of
``o3dbody.io.bundle.EXPORTER_MODULES``):

- ``structure.npz`` (role ``structure``): the parametric structure
  (:mod:`o3dbody.deform.structure`) that ``o3dbody edit`` and ``o3dbody
  morph`` read;
- ``sweep_<N>.ply`` (role ``sweep_<N>``): one sweep surface per resolution
  of a run asked for several (``--resolution 8,16,32``); ``sweep.ply`` is
  the first one's, as the contract has it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..io.bundle import register_writer
from .structure import STRUCTURE_FILE, structure_of, structure_to_bytes

__all__ = ["write_sweep_ply", "sweep_file"]


def sweep_file(resolution: int) -> str:
    """File name of the sweep of one resolution among several."""
    return f"sweep_{int(resolution)}.ply"


def write_sweep_ply(path, vertices, triangles) -> None:
    """A sweep surface (input frame and units) with vertex normals, binary
    PLY, as ``sweep.ply``."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, float)),
                                  o3d.utility.Vector3iVector(np.asarray(triangles, np.int32)))
    m.compute_vertex_normals()
    if not o3d.io.write_triangle_mesh(str(path), m, write_ascii=False):
        raise OutputError(f"cannot write {path}")


@register_writer("structure", STRUCTURE_FILE,
                 wanted=lambda r: r.sweep is not None and r.wireframe is not None)
def _write_structure(result, path: Path) -> None:
    Path(path).write_bytes(structure_to_bytes(structure_of(result)))


def _sweep_writer(n: int):
    def write(result, path: Path) -> None:
        sw = result.sweeps[n][1]
        write_sweep_ply(path, result.frame.to_input(sw.vertices), sw.triangles)

    def wanted(result) -> bool:
        return n in (getattr(result, "sweeps", None) or {})

    register_writer(f"sweep_{n}", sweep_file(n), wanted=wanted)(write)


for _n in range(8, 257, 4):
    _sweep_writer(_n)
