"""The pipeline, the only place the stages are chained:

    read -> clean -> orient -> feature points + joints -> skeleton
         -> wire frame -> sweep surface

``process`` is the library's entry point; the CLI is a thin layer over it.
``intake`` runs the first three stages alone, ``find_points`` the feature
points and joints in the paper's order (class I -> joints -> class II /
III), ``sweep_at`` a sweep at another resolution from a result.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .errors import FeatureError
from .frame import Frame, axis_vector
from .intake.canonical import canonical_pose, point_order
from .intake.clean import CleanCloud, clean_cloud, clean_mesh_samples, largest_mesh_component
from .intake.orient import check_standing_human, detect_frame, feet_in_view
from .io.read import InputGeometry, geometry_from_arrays, read_geometry
from .geometry.sampling import sample_surface
from .geometry.vectors import dome_vertex
from .landmarks import (SIDES, BodySlabs, LandmarkSet, find_class_one, find_tips, gap_apexes,
                        limb_points, segment_parts, torso_points)
from .measure.run import measure_run
from .result import BodyResult
from .skeleton import (Joints, build_skeleton, estimate_joints, initial_skeleton, limb_joints,
                       mirror_short_arms, trunk_joints)
from .sweep import DEFAULT_RESOLUTION, build_sweep, check_resolution
from .tolerances import (ARMPIT_HEIGHT, CROWN_CAP, CROWN_MIN_POINTS, FLOOR_UNSEEN_MARGIN,
                         SOLE_HIDDEN, SOLE_SEEN)
from .wireframe import build_wireframe, default_density

__all__ = ["process", "intake", "Intake", "load_input", "find_points", "sweep_at",
           "MESH_SAMPLES"]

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


@dataclass(frozen=True)
class Intake:
    """What the intake stages (read, clean, orient) hand to the rest.

    Attributes
    ----------
    geom : InputGeometry
        As read, input frame and units.
    triangles : (M, 3) int64 array or None
        The mesh's largest component (meshes only): its exact vertices give
        the stature.
    clean : CleanCloud
        Cleaned body, input frame and units.
    frame : Frame
    points : (K, 3) float64 array
        The cleaned points in the internal paper frame, metres.
    normals : (K, 3) float64 array
        Their outward normals, internal frame.
    stature : float
        Metres (the visible height when the feet are out of view).
    sole : float
        The sole plane's height (internal y, :func:`sole_plane`): what the
        heights stand on.
    timings : dict of str -> float
        Seconds for 'read', 'clean', 'orient'.
    feet_in_view : bool
        False when the lowest part is not feet (legs cut off by a camera).
    soles_unseen : bool
        A mesh that shows no sole (a booth's, cut open there), whose sole
        plane lies under its lowest vertex.
    """

    geom: InputGeometry
    triangles: np.ndarray | None
    clean: CleanCloud
    frame: Frame
    points: np.ndarray
    normals: np.ndarray
    stature: float
    sole: float
    timings: dict
    feet_in_view: bool = True
    soles_unseen: bool = False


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
    # Cleaning and orienting run in the input's canonical pose (its own
    # axes, points in a fixed order): the same body moved, turned, scaled
    # or reordered gives the same body back.
    canon = canonical_pose(geom.vertices)
    if geom.kind == "mesh":
        # The mesh's largest piece, sampled: exact samples with exact face
        # normals take the light clean path.
        tri = largest_mesh_component(geom.vertices, geom.triangles)
        pts, nrm = sample_surface(canon.points(geom.vertices), tri, MESH_SAMPLES, seed=seed)
        work = clean_mesh_samples(pts, nrm, seed=seed)
    else:
        q = canon.points(geom.vertices)
        order = point_order(q)
        work = clean_cloud(q[order], None if geom.normals is None else
                           canon.vectors(geom.normals)[order], seed=seed)
        reason = _unorder(work.reason, order)
        work = replace(work, reason=reason, kept=np.sort(order[work.kept]) if reason is None
                       else np.flatnonzero(reason == 0))
    timings["clean"] = time.perf_counter() - t
    t = time.perf_counter()
    frame = canon.frame_to_input(detect_frame(work, up=up, front=front, units=units,
                                              basis=canon.rotation),
                                 up=axis_vector(up) if up else None,
                                 front=axis_vector(front) if front else None)
    clean = replace(work, points=work.points @ canon.rotation + canon.centre,
                    normals=work.normals @ canon.rotation,
                    floor_plane=canon.plane_to_input(work.floor_plane), tree=None)
    internal = frame.to_internal(clean.points)
    normals = clean.normals @ frame.rotation.T
    # Mesh samples: the clean stage measured the link scale as this check
    # would (a 5 k subsample's 4th-neighbour distances).
    check_standing_human(internal, clean.voxel * frame.scale,
                         clean.link * frame.scale if tri is not None else None)
    feet = clean.floor_plane is not None or feet_in_view(internal)
    mesh = None if tri is None else (frame.to_internal(geom.vertices), tri, np.unique(tri))
    sole, soles_unseen = sole_plane(mesh, internal, clean, frame)
    timings["orient"] = time.perf_counter() - t
    return Intake(geom=geom, triangles=tri, clean=clean, frame=frame, points=internal,
                  normals=normals, stature=_stature(mesh, internal, sole),
                  sole=sole, timings=timings, feet_in_view=feet, soles_unseen=soles_unseen)


def _unorder(values: np.ndarray | None, order: np.ndarray) -> np.ndarray | None:
    """Per-point values of ``points[order]`` back in the points' order."""
    if values is None:
        return None
    out = np.empty_like(values)
    out[order] = values
    return out


#: The points the body's frame of parts hangs on: without any of them
#: nothing can be estimated and a run fails (exit 7).
FRAME_POINTS = ("armpit_left", "armpit_right", "crotch", "neck")


def find_points(points: np.ndarray, normals: np.ndarray, spacing: float,
                strict: bool = False, feet_in_view: bool = True,
                sole: float | None = None) -> tuple[LandmarkSet, Joints]:
    """Feature points and joints of a standing body, in the paper's order.

    1. class I on the whole body, the six parts, the tips;
    2. the trunk's joints (shoulder depths, hips, neck), which place the
       contract's armpits and crotch (the gaps' apexes);
    3. class II / III of the torso; the limbs' joints; the joints their
       rules could not place estimated from the others
       (:func:`o3dbody.skeleton.estimate_joints`, unless ``strict``), and an
       arm part that stopped at the hip mirrored from the other arm
       (:func:`o3dbody.skeleton.mirror_short_arms`, unless ``strict``); the
       limbs' class II / III at their joints' sections.

    Parameters
    ----------
    points : (K, 3) float array
        Cleaned body, internal frame (X left, Y up, Z front), metres.
    normals : (K, 3) float array
        Outward unit normals.
    spacing : float
        Working point spacing (metres).
    strict : bool
        Estimate nothing: what a rule cannot find stays missing.
    feet_in_view : bool
        False for a scan whose legs the camera cut off: the floor, and with
        it every stature fraction, is estimated from the armpits' height
        below the crown (:data:`o3dbody.tolerances.ARMPIT_HEIGHT`).
    sole : float, optional
        A scan's sole plane (internal y, :func:`sole_height`): the floor's,
        or under the lowest point; the ankles and toes stand on it. None:
        the lowest point (a mesh's sole).

    Returns
    -------
    LandmarkSet, Joints
        Estimated joints are in ``Joints.joints`` and ``Joints.estimated``,
        points read at them in ``LandmarkSet.estimated``.

    Raises
    ------
    FeatureError
        When a frame point (:data:`FRAME_POINTS`) cannot be found.
    """
    P, N = np.asarray(points, float), np.asarray(normals, float)
    B = BodySlabs(P, N, float(spacing))
    c1 = find_class_one(B)
    floor = None
    floor_unseen = None
    pits = [c1.landmarks[f"armpit_{n}"].position[1] for n, _ in SIDES
            if f"armpit_{n}" in c1.landmarks]
    if not feet_in_view and pits:
        # the higher armpit: a scan's shadow under an arm only ever lowers it
        floor = B.top - (B.top - float(np.max(pits))) / (1.0 - ARMPIT_HEIGHT)
        if floor < B.y0:
            B = BodySlabs(P, N, float(spacing), floor=floor)
            c1 = find_class_one(B)
        elif floor - B.y0 > FLOOR_UNSEEN_MARGIN * (B.top - B.y0):
            # a floor well above the scan's own lowest point: the top is not
            # the crown (a depth camera cut the head off as well as the legs)
            floor_unseen = ("the feet and the top of the head are out of view: a floor "
                            f"{ARMPIT_HEIGHT} of the stature under the armpits would lie "
                            f"{floor - B.y0:.2f} m above the scan's lowest point")
            floor = None
        else:
            floor = None
    lost = [k for k in FRAME_POINTS if k not in c1.landmarks]
    if lost:
        k = lost[0]
        raise FeatureError(f"the {k.replace('_', ' ')} was not found ({c1.missing.get(k, '')}): "
                           "the body's parts cannot be told apart; scan in an A-pose with "
                           "the arms away from the body and the whole head in view")
    parts = segment_parts(B, c1)
    tips, tips_missing = find_tips(B, c1, parts)
    if floor_unseen is not None:
        # the legs' lowest points are the camera's cut, not feet
        for k in [k for k in tips if k.startswith("toe_tip")]:
            del tips[k]
            tips_missing[k] = f"out of view: {floor_unseen}"
    torso, torso_missing, torso_levels = torso_points(B, c1.levels, parts)
    trunk = trunk_joints(B, c1, parts)
    landmarks = {**c1.landmarks, **tips, **torso}
    landmarks.update(gap_apexes(B, c1, trunk.shoulder_depth, trunk.hips))
    raypairs = {k: c1.landmarks[k].position.copy() for k in ("armpit_left", "armpit_right",
                                                             "crotch") if k in c1.landmarks}
    # the ankles stand on the sole plane (a scan's floor, or under its
    # lowest point), unless the floor was estimated
    on = sole if floor is None else None
    joints = limb_joints(B, landmarks, c1.levels, parts, trunk, raypairs, sole=on)
    mirrored, tip_how = {}, {}
    if not strict:
        extra, how = estimate_joints(B, landmarks, c1.levels, parts, joints.joints,
                                     floor_known=floor_unseen is None, sole=on)
        mirrored, moved, how_m = mirror_short_arms(landmarks, {**joints.joints, **extra})
        landmarks.update(mirrored)
        tip_how = {k: v for k, v in how_m.items() if k in mirrored}
        extra = {**extra, **moved}
        how = {**how, **{k: v for k, v in how_m.items() if k in moved}}
        joints = replace(joints, joints={**joints.joints, **extra}, estimated=how,
                         missing={k: v for k, v in joints.missing.items() if k not in extra})
    limbs, limbs_missing, limbs_estimated, limb_levels = limb_points(
        B, joints.joints, parts, landmarks, joints.missing, joints.estimated)
    landmarks.update(limbs)
    landmarks.update(mirrored)      # the hand's own rule would read the upper arm again
    limbs_estimated = {**limbs_estimated, **tip_how}
    missing = {**c1.missing, **tips_missing, **torso_missing, **limbs_missing}
    missing = {k: v for k, v in missing.items() if k not in landmarks}
    levels = {**c1.levels, **torso_levels, **limb_levels}
    # the legs' ends a camera cut off: how far above the floor, or why there
    # is no floor (the head cut too; the knee is then in view, only not
    # placed without an ankle)
    away, cut = None, ("ankle", "toe", "knee")
    if floor_unseen is not None:
        away, cut = f"out of view: {floor_unseen}", ("ankle", "toe")
    elif floor is not None:
        away = f"out of view: the scan ends {float(P[:, 1].min()) - floor:.2f} m above the floor"
    if away is not None:
        for k in missing:
            if k.startswith(("ankle", "toe", "calf")):
                missing[k] = away
        joints = replace(joints, missing={k: (away if k.startswith(cut) else v)
                                          for k, v in joints.missing.items()})
    return LandmarkSet(landmarks=landmarks, missing=missing, parts=parts, levels=levels,
                       raypairs=raypairs, estimated=limbs_estimated, floor=floor,
                       floor_unseen=floor_unseen, height_order=B.order), joints


def one_blas_thread():
    """BLAS limited to one thread while the pipeline runs: its matrix
    products are (N, 3) x (3, 3), where threads never pay (on a busy machine
    each product can wait milliseconds for a second thread), and a reduction
    split over threads would depend on their number: one thread gives the
    same bits on every machine. (threadpoolctl comes with scikit-learn.)"""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def process(source, *, up: str | None = None, front: str | None = None,
            units: str | None = None, resolution: int = DEFAULT_RESOLUTION,
            density: float | None = None, seed: int = 0, strict: bool = False,
            progress=None) -> BodyResult:
    """Run the pipeline on one body.

    Parameters
    ----------
    source : path, InputGeometry, open3d geometry or (vertices, triangles)
        A polygonal human model or a raw scan, in any frame and units.
    up, front : {'x', '-x', 'y', '-y', 'z', '-z'} or None
        Axis overrides (None or 'auto' detects).
    units : {'m', 'cm', 'mm'} or None
        Units override (None or 'auto' detects).
    resolution : int or sequence of int
        Vertices per sweep section (multiple of 4, 8..256). Several
        (``(8, 16, 32)``): one sweep per resolution in ``sweeps``, sharing
        everything up to the skeleton (and the wire frame where the section
        densities agree); the first is ``sweep``.
    density : float, optional
        Sections per region relative to the base plan; default
        ``resolution / 16`` (sections about as far apart as their vertices).
    seed : int
        Seed for every random choice (sampling, RANSAC).
    strict : bool
        All or nothing: a joint or point the rules cannot find is not
        estimated, and a wire frame or sweep that cannot be built fails the
        run (FeatureError). By default such joints are estimated (listed in
        ``estimated``) and, where even that leaves the sweep unbuildable (a
        partial scan), the result has no wire frame or sweep (``missing``
        says why).
    progress : callable, optional
        ``progress(stage)`` as each stage starts ('intake', 'features',
        'wireframe', 'sweep', 'measure'): the command line's stage display.

    Returns
    -------
    BodyResult
        The same input and arguments give the same result, bit for bit,
        whatever the machine's thread count.

    Raises
    ------
    FeatureError
        A frame point (neck, armpits, crotch) is missing; with ``strict``,
        anything the sweep needs.
    """
    with one_blas_thread():
        several = _resolutions(resolution)
        r = _process(source, up=up, front=front, units=units, resolution=several[0],
                     density=density, seed=seed, strict=strict, progress=progress)
        return _more_sweeps(r, several, density) if len(several) > 1 else r


def _resolutions(resolution) -> tuple:
    """``resolution`` (an int or a sequence of them) as a tuple of distinct
    valid resolutions, in the order given."""
    if isinstance(resolution, (list, tuple)):
        if not resolution:
            raise ValueError("resolution: give at least one")
        return tuple(dict.fromkeys(check_resolution(n) for n in resolution))
    return (check_resolution(resolution),)


def _more_sweeps(r: BodyResult, resolutions: tuple, density) -> BodyResult:
    """A result with one sweep per resolution (``BodyResult.sweeps``): the
    first is the run's own, the others reuse everything up to the skeleton
    (:func:`sweep_at`) and one wire frame per section density."""
    if r.sweep is None:
        return r
    t = time.perf_counter()
    frames = {float(r.wireframe.density): r.wireframe}
    sweeps = {r.sweep.resolution: (r.wireframe, r.sweep)}
    for n in resolutions[1:]:
        d = default_density(n) if density is None else float(density)
        if d not in frames:
            frames[d] = sweep_at(r, n, d)[0]
        sweeps[n] = (frames[d], build_sweep(frames[d], n))
    r.timings["sweeps"] = time.perf_counter() - t
    return replace(r, sweeps=sweeps)


def _process(source, *, up, front, units, resolution, density, seed, strict,
             progress=None) -> BodyResult:
    note = progress or (lambda stage: None)
    up = None if up in (None, "auto") else up
    front = None if front in (None, "auto") else front
    units = None if units in (None, "auto") else units
    resolution = check_resolution(resolution)
    density = default_density(resolution) if density is None else float(density)
    note("intake")
    it = intake(source, up=up, front=front, units=units, seed=seed)
    geom, clean, frame, internal, normals = it.geom, it.clean, it.frame, it.points, it.normals
    timings = dict(it.timings)

    t = time.perf_counter()
    spacing = clean.link * frame.scale
    note("features")
    # a closed mesh stands on its lowest point (the slabs' own floor)
    found, joint_set = find_points(internal, normals, spacing, strict=strict,
                                   feet_in_view=it.feet_in_view,
                                   sole=None if it.triangles is not None and not it.soles_unseen
                                   else it.sole)
    timings["features"] = time.perf_counter() - t
    t = time.perf_counter()
    skel = build_skeleton(found.landmarks, joint_set.joints)
    init = initial_skeleton(found.landmarks)
    timings["skeleton"] = time.perf_counter() - t
    missing = {**found.missing, **{f"joint:{k}": joint_set.missing.get(k, v)
                                   for k, v in skel.missing.items()}}
    wf = sweep = None
    try:
        t = time.perf_counter()
        note("wireframe")
        wf = build_wireframe(internal, normals, found.landmarks, found.parts, skel.joints,
                             spacing, density=density)
        timings["wireframe"] = time.perf_counter() - t
        t = time.perf_counter()
        note("sweep")
        sweep = build_sweep(wf, resolution)
        timings["sweep"] = time.perf_counter() - t
    except FeatureError as exc:
        if strict:
            raise
        wf = None
        missing["sweep"] = str(exc)
    estimated = {**found.estimated, **{f"joint:{k}": v for k, v in joint_set.estimated.items()}}

    measurements = {"stature": it.stature}
    if found.floor is not None:
        measurements["stature"] = crown_height(internal, found.floor) - found.floor
        estimated["measurement:stature"] = (
            "the feet are out of view: from the armpits' height, "
            f"{ARMPIT_HEIGHT} of the stature above the floor")
    elif found.floor_unseen is not None:
        estimated["measurement:stature"] = (
            f"at least the scan's height: {found.floor_unseen}")
    t = time.perf_counter()
    note("measure")
    mset = _measure(it, found, skel, estimated, sweep, measurements["stature"], spacing,
                    missing)
    measurements = {**measurements, **{k: v.value for k, v in mset.values.items()
                                       if k != "stature"}}
    missing.update({f"measurement:{k}": v for k, v in mset.missing.items()})
    timings["measure"] = time.perf_counter() - t
    return BodyResult(input=Path(geom.path).name if geom.path else None, kind=geom.kind,
                      frame=frame, clean=clean, points=internal, normals=normals,
                      parts=found.parts, landmarks=found.landmarks, joints=skel.joints,
                      bones=skel.bones, measurements=measurements, missing=missing,
                      estimated=estimated, timings=timings, landmark_set=found,
                      joint_set=joint_set, skeleton=skel,
                      initial_skeleton=init, wireframe=wf, sweep=sweep,
                      measurement_set=mset, extra={"kind": geom.kind},
                      sole_estimated=it.soles_unseen or (it.triangles is None
                                                         and clean.floor_plane is None))


def _measure(it: Intake, found: LandmarkSet, skel, estimated: dict, sweep, stature: float,
             spacing: float, missing: dict):
    """The measurement stage (:mod:`o3dbody.measure`): a mesh on its exact
    sections, a scan on point slabs; heights above the sole plane."""
    mesh = None
    if it.triangles is not None:
        used = np.unique(it.triangles)
        remap = np.full(len(it.geom.vertices), -1, np.int64)
        remap[used] = np.arange(len(used))
        mesh = (it.frame.to_internal(it.geom.vertices[used]), remap[it.triangles])
    # the floor estimated under a cut-off scan, or the sole plane (as the
    # stature's)
    floor = float(found.floor) if found.floor is not None else it.sole
    return measure_run(mesh=mesh, points=it.points, normals=it.normals, spacing=spacing,
                       parts=found.parts, landmarks=found.landmarks, joints=skel.joints,
                       estimated=estimated, stature=stature, floor=floor, sweep=sweep,
                       missing=missing, floor_estimated=found.floor is not None,
                       floor_unseen=found.floor_unseen, height_order=found.height_order)


def sweep_at(result: BodyResult, resolution: int = DEFAULT_RESOLUTION,
             density: float | None = None):
    """Wire frame and sweep surface of a result at another resolution (or
    section density), reusing everything up to the skeleton.

    Parameters
    ----------
    result : BodyResult
    resolution : int
    density : float, optional
        Default :func:`o3dbody.wireframe.default_density` of the resolution.

    Returns
    -------
    wireframe : WireFrame
    sweep : SweepSurface
        Internal frame; ``result.frame.to_input(sweep.vertices)`` gives the
        input's frame and units (the triangles keep their outward winding:
        the frame map is a rotation and a positive scale).

    Raises
    ------
    FeatureError
        A feature point or joint the wire frame needs is missing.
    """
    n = check_resolution(resolution)
    dens = default_density(n) if density is None else float(density)
    spacing = float(result.clean.link) * float(result.frame.scale)
    wf = build_wireframe(result.points, result.normals, result.landmarks, result.parts,
                         result.joints, spacing, density=dens)
    return wf, build_sweep(wf, n)


def sole_plane(mesh, internal: np.ndarray, clean: CleanCloud, frame: Frame
               ) -> tuple[float, bool]:
    """The sole plane's height (internal y) and whether a mesh's soles are
    unseen.

    A mesh that shows its soles stands on its lowest vertex. One that shows
    none (less than :data:`SOLE_SEEN` of the stature squared of horizontal
    faces within 2 working spacings of its lowest vertex: a booth's, whose
    sensors saw no sole and whose software cut the unseen surface away, the
    holes' rim 2-7 mm above the sole) stands :data:`SOLE_HIDDEN` working
    spacings under it, as a floorless scan under its lowest point
    (:func:`sole_height`).

    Parameters
    ----------
    mesh : tuple or None
        ``(vertices, triangles, used)``: the mesh's (V, 3) vertices in the
        internal frame, its (M, 3) triangles and the sorted indices of the
        vertices they use; None for a scan.
    internal : (K, 3) float array
        The cleaned points, internal frame.
    clean : CleanCloud
    frame : Frame

    Returns
    -------
    sole : float
        Metres, internal frame.
    unseen : bool
    """
    if mesh is None:
        return sole_height(internal, clean, frame), False
    p, tri, used = mesh
    lo, hi = float(p[used, 1].min()), float(p[used, 1].max())
    spacing = clean.link * frame.scale
    low = tri[p[tri, 1].max(axis=1) < lo + 2.0 * spacing]
    n = np.cross(p[low[:, 1]] - p[low[:, 0]], p[low[:, 2]] - p[low[:, 0]])
    area2 = np.linalg.norm(n, axis=1)                  # twice each face's area
    # either winding: a face at the bottom that lies flat is a sole's
    flat = 0.5 * area2[np.abs(n[:, 1]) > 0.5 * area2]
    if flat.sum() < SOLE_SEEN * (hi - lo) ** 2:
        return lo - SOLE_HIDDEN * spacing, True
    return lo, False


def _stature(mesh, internal: np.ndarray, sole: float) -> float:
    """Head top to the sole plane (:func:`sole_plane`, whose ``mesh`` this
    takes), metres.

    A mesh's head top is its highest vertex unless the crown is open (a
    booth mesh's hole there: the rim lies under the vertex), where
    :func:`crown_height` bridges it; a scan's is :func:`crown_height`'s.
    """
    if mesh is not None:
        p, tri, used = mesh
        hi = float(p[used, 1].max())
        if open_crown(p[:, 1], tri, hi - CROWN_CAP * (hi - sole)):
            return crown_height(p[used], sole) - sole
        return hi - sole
    return crown_height(internal, sole) - sole


def open_crown(y: np.ndarray, tri: np.ndarray, level: float) -> bool:
    """Whether a mesh has a boundary edge above ``level``: an edge both of
    whose ends lie above it is shared by two triangles that both have a
    corner there, so one seen once among those triangles' edges is open.

    Parameters
    ----------
    y : (V,) float array
        The vertices' heights.
    tri : (F, 3) int array
    level : float

    Returns
    -------
    bool
    """
    up = y > level
    sel = tri[up[tri].any(axis=1)]
    e = np.concatenate([sel[:, [0, 1]], sel[:, [1, 2]], sel[:, [2, 0]]])
    e = e[up[e].all(axis=1)]
    if not len(e):
        return False
    e.sort(axis=1)
    _, count = np.unique(e, axis=0, return_counts=True)
    return bool((count == 1).any())


def crown_height(internal: np.ndarray, sole: float) -> float:
    """Height (internal y) of a scan's head top: the vertex of the
    paraboloid ``y = f(x, z)`` fitted to the points within
    :data:`CROWN_CAP` of the stature under the highest one (the crown as a
    booth's sensors saw it, edge-on from below and noisy); the mean of the
    three highest points where that cap is too sparse, not a dome or its
    vertex lies outside the cap (a crown cut off by the field of view).

    Parameters
    ----------
    internal : (K, 3) float array
        The cleaned cloud, internal frame (y up).
    sole : float
        The sole plane's height (:func:`sole_height`): the cap is a share
        of the height above it.

    Returns
    -------
    float
    """
    y = internal[:, 1]
    top = float(y.max())
    fallback = float(np.mean(np.sort(y)[-3:]))
    cap = internal[y > top - CROWN_CAP * (top - sole)]
    if len(cap) < CROWN_MIN_POINTS:
        return fallback
    x, z = cap[:, 0] - cap[:, 0].mean(), cap[:, 2] - cap[:, 2].mean()
    dome = dome_vertex(x, z, cap[:, 1])
    if dome is None:
        return fallback
    u, height = dome
    if not (x.min() <= u[0] <= x.max() and z.min() <= u[1] <= z.max()):
        return fallback
    return height


def sole_height(internal: np.ndarray, clean: CleanCloud, frame: Frame) -> float:
    """Height (internal y) of a scan's sole plane: the floor's (the frame's
    origin lies on it), or without a floor :data:`SOLE_HIDDEN` working
    spacings under the lowest point (the soles themselves are not seen).

    Parameters
    ----------
    internal : (K, 3) float array
        The cleaned cloud, internal frame.
    clean : CleanCloud
    frame : Frame

    Returns
    -------
    float
        Metres, internal frame.
    """
    if clean.floor_plane is not None:
        return 0.0
    return float(internal[:, 1].min()) - SOLE_HIDDEN * clean.link * frame.scale
