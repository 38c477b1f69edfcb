"""The pipeline as one call: read -> clean -> orient -> feature points ->
skeleton -> wire frame -> sweep surface.

``process`` is the library's entry point; the CLI is a thin layer over it.
``intake`` runs the first three stages alone.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .clean import CleanCloud, clean_cloud, clean_mesh_samples
from .features import find_features
from .frame import Frame
from .orient import check_standing_human, detect_frame
from .read import (InputGeometry, geometry_from_arrays, largest_mesh_component, read_geometry,
                   sample_surface)
from .result import BodyResult
from .skeleton import build_skeleton, initial_skeleton
from .sweep import DEFAULT_RESOLUTION, build_sweep, check_resolution
from .wireframe import build_wireframe, default_density

__all__ = ["process", "intake", "Intake", "load_input", "MESH_SAMPLES"]

#: Points sampled on a mesh for the point path (about 2 per working voxel).
MESH_SAMPLES = 160_000


def load_input(source) -> InputGeometry:
    """Accept a path, an :class:`InputGeometry`, an Open3D mesh/cloud or a
    ``(vertices, triangles)`` tuple."""
    if isinstance(source, InputGeometry):
        return source
    if isinstance(source, (str, os.PathLike)):
        return read_geometry(source)
    if isinstance(source, tuple):
        return geometry_from_arrays(*source)
    import open3d as o3d

    if isinstance(source, o3d.geometry.TriangleMesh):
        return geometry_from_arrays(np.asarray(source.vertices), np.asarray(source.triangles))
    if isinstance(source, o3d.geometry.PointCloud):
        n = np.asarray(source.normals) if source.has_normals() else None
        return geometry_from_arrays(np.asarray(source.points), normals=n)
    arr = np.asarray(source)
    return geometry_from_arrays(arr)


def _mesh_to_cloud(geom: InputGeometry, seed: int):
    """Sample the mesh's largest piece; its triangles are kept on the Intake
    (exact cuts: :func:`o3dbody.slicing.mesh_section`)."""
    tri = largest_mesh_component(geom.vertices, geom.triangles)
    pts, nrm = sample_surface(geom.vertices, tri, MESH_SAMPLES, seed=seed)
    return pts, nrm, tri


@dataclass(frozen=True)
class Intake:
    """What the intake stages (read, clean, orient) hand to the rest.

    Attributes
    ----------
    geom : InputGeometry
        As read, input frame and units.
    triangles : (M, 3) int64 array or None
        The mesh's largest component (meshes only), for exact slicing.
    clean : CleanCloud
        Cleaned body, input frame and units.
    frame : Frame
    points : (K, 3) float64 array
        The cleaned points in the internal paper frame, metres.
    normals : (K, 3) float64 array
        Their outward normals, internal frame.
    stature : float
        Metres.
    timings : dict of str -> float
        Seconds for 'read', 'clean', 'orient'.
    """

    geom: InputGeometry
    triangles: np.ndarray | None
    clean: CleanCloud
    frame: Frame
    points: np.ndarray
    normals: np.ndarray
    stature: float
    timings: dict


def intake(source, *, up: str | None = None, front: str | None = None,
           units: str | None = None, seed: int = 0) -> Intake:
    """Read, clean and orient one body (the stages before feature points).

    Parameters are those of :func:`process` (``up``/``front``/``units`` None
    detects). Raises the same typed errors.
    """
    # Imported before the clock starts (about 1 s the first time): 'read'
    # times reading, not loading Open3D.
    import open3d  # noqa: F401

    timings = {}
    t0 = time.perf_counter()
    geom = load_input(source)
    timings["read"] = time.perf_counter() - t0
    t = time.perf_counter()
    tri = None
    if geom.kind == "mesh":
        # Exact samples with exact face normals: the light clean path.
        pts, nrm, tri = _mesh_to_cloud(geom, seed)
        clean = clean_mesh_samples(pts, nrm, seed=seed)
    else:
        clean = clean_cloud(geom.vertices, geom.normals, seed=seed)
    timings["clean"] = time.perf_counter() - t
    t = time.perf_counter()
    frame = detect_frame(clean, up=up, front=front, units=units)
    internal = frame.to_internal(clean.points)
    normals = clean.normals @ frame.rotation.T
    # Mesh samples: the clean stage measured the link scale as this check
    # would (a 5 k subsample's 4th-neighbour distances).
    check_standing_human(internal, clean.voxel * frame.scale,
                         clean.link * frame.scale if tri is not None else None)
    timings["orient"] = time.perf_counter() - t
    return Intake(geom=geom, triangles=tri, clean=clean, frame=frame, points=internal,
                  normals=normals, stature=_stature(geom, tri, frame, internal, clean),
                  timings=timings)


def process(source, *, up: str | None = None, front: str | None = None,
            units: str | None = None, resolution: int = DEFAULT_RESOLUTION,
            density: float | None = None, seed: int = 0) -> BodyResult:
    """Run the pipeline on one body.

    Parameters
    ----------
    source : path, InputGeometry, open3d geometry or (vertices, triangles)
        A polygonal human model or a raw scan, in any frame and units.
    up, front : {'x', '-x', 'y', '-y', 'z', '-z'} or None
        Axis overrides (None or 'auto' detects).
    units : {'m', 'cm', 'mm'} or None
        Units override (None or 'auto' detects).
    resolution : int
        Vertices per sweep section (multiple of 4, 8..256).
    density : float, optional
        Sections per region relative to the base plan; default
        ``resolution / 16`` (sections about as far apart as their vertices).
    seed : int
        Seed for every random choice (sampling, RANSAC).

    Returns
    -------
    BodyResult
    """
    up = None if up in (None, "auto") else up
    front = None if front in (None, "auto") else front
    units = None if units in (None, "auto") else units
    resolution = check_resolution(resolution)
    density = default_density(resolution) if density is None else float(density)
    it = intake(source, up=up, front=front, units=units, seed=seed)
    geom, clean, frame, internal, normals = it.geom, it.clean, it.frame, it.points, it.normals
    timings = dict(it.timings)

    t = time.perf_counter()
    spacing = clean.link * frame.scale
    feats = find_features(internal, normals, spacing)
    timings["features"] = time.perf_counter() - t
    t = time.perf_counter()
    skel = build_skeleton(feats)
    init = initial_skeleton(feats)
    timings["skeleton"] = time.perf_counter() - t
    t = time.perf_counter()
    wf = build_wireframe(internal, normals, feats, skel.joints, spacing, density=density)
    timings["wireframe"] = time.perf_counter() - t
    t = time.perf_counter()
    sweep = build_sweep(wf, resolution)
    timings["sweep"] = time.perf_counter() - t

    measurements = {"stature": it.stature}
    missing = {**feats.missing, **{f"joint:{k}": v for k, v in skel.missing.items()}}
    return BodyResult(input=Path(geom.path).name if geom.path else None, kind=geom.kind,
                      frame=frame, clean=clean, points=internal, normals=normals,
                      landmarks=feats.landmarks, joints=skel.joints, bones=skel.bones,
                      measurements=measurements, missing=missing, timings=timings,
                      features=feats, skeleton=skel, initial_skeleton=init,
                      wireframe=wf, sweep=sweep, extra={"kind": geom.kind})


def _stature(geom, tri, frame: Frame, internal: np.ndarray, clean: CleanCloud) -> float:
    """Head top to sole, metres.

    A mesh has its soles: use its exact vertices. A scan's soles are hidden
    on the floor, so measure from the floor plane when there is one (the
    frame's origin lies on it) and from the lowest point otherwise.
    """
    if tri is not None:
        used = np.flatnonzero(np.bincount(tri.ravel(), minlength=len(geom.vertices)))
        y = frame.to_internal(geom.vertices[used])[:, 1]
        return float(y.max() - y.min())
    y = internal[:, 1]
    top = float(np.mean(np.sort(y)[-3:]))
    bottom = 0.0 if clean.floor_plane is not None else float(y.min())
    return top - bottom
