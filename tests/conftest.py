"""Shared fixtures: real bodies from data/bodies (MakeHuman via anny, CC0)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"


def body_paths() -> list[Path]:
    return sorted(p for p in (DATA / "bodies").glob("*.ply"))


@pytest.fixture(scope="session")
def body_mesh_path() -> Path:
    import os

    paths = body_paths() or ([Path(os.environ["O3DBODY_TEST_BODY"])]
                             if "O3DBODY_TEST_BODY" in os.environ else [])
    assert paths, "data/bodies/*.ply missing: run python -m tools.make_bodies"
    return paths[0]


def write_mesh(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> Path:
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(vertices),
                                  o3d.utility.Vector3iVector(triangles))
    assert o3d.io.write_triangle_mesh(str(path), m)
    return path


def write_cloud(path: Path, points: np.ndarray) -> Path:
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    assert o3d.io.write_point_cloud(str(path), pcd)
    return path
