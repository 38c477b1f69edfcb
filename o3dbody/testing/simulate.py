"""Simulated raw whole-body scans from a body triangle mesh.

A body-scanner booth is modelled as columns of depth sensors around the
subject, each a pinhole camera whose rays are cast against the body (and the
platform under it) with Open3D's :class:`~open3d.t.geometry.RaycastingScene`.
The depth images then get what real sensors add: range noise growing with
distance, mixed ("flying") pixels at depth edges, stray outliers, optionally a
dead sensor. The merged cloud is finally expressed in an arbitrary scanner
frame and unit, with per-point labels so that intake cleaning can be scored.

Input meshes are in the paper's frame: metres, Y up, the subject faces +Z, the
subject's left at +X, soles at y = 0.

Examples
--------
>>> scan = simulate_scan(vertices, triangles, ScanConfig(seed=3, units="mm",
...                      up="z", yaw_deg=30.0))                # doctest: +SKIP
>>> scan.points.shape, scan.labels.dtype                       # doctest: +SKIP
((259534, 3), dtype('int8'))
>>> truth_mm = scan.transform_truth(truth_m)                   # doctest: +SKIP
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import open3d as o3d

from ..frame import UNITS_PER_METRE
from ..geometry.vectors import rotate, rotvec_to_matrix

__all__ = [
    "LABEL_BODY",
    "LABEL_FLOOR",
    "LABEL_FLYING",
    "LABEL_OUTLIER",
    "LABEL_NAMES",
    "UP_AXES",
    "ScanConfig",
    "SimulatedScan",
    "simulate_scan",
    "random_config",
    "SCAN_VARIANTS",
    "variant_config",
    "scan_transform",
    "write_scan",
    "read_scan_sidecar",
]

LABEL_BODY = 0
LABEL_FLOOR = 1
LABEL_FLYING = 2
LABEL_OUTLIER = 3
LABEL_NAMES = {LABEL_BODY: "body", LABEL_FLOOR: "floor",
               LABEL_FLYING: "flying", LABEL_OUTLIER: "outlier"}

#: Up-axis name -> unit vector in output coordinates.
UP_AXES = {
    "x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
    "y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
    "z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0),
}

# Front direction (before yaw) for each up axis. Chosen so that the common
# conventions come out at yaw 0: Y-up faces +Z (the paper), Z-up faces -Y
# (left = +X, as in docs/body-json.md's example). Any vector perpendicular to up
# would do; yaw covers the rest.
_BASE_FRONT = {
    "x": (0.0, 0.0, 1.0), "-x": (0.0, 0.0, 1.0),
    "y": (0.0, 0.0, 1.0), "-y": (0.0, 0.0, 1.0),
    "z": (0.0, -1.0, 0.0), "-z": (0.0, 1.0, 0.0),
}

_PAPER_FRAME = {"up": (0.0, 1.0, 0.0), "front": (0.0, 0.0, 1.0),
                "left": (1.0, 0.0, 0.0)}

# Minimum and maximum mixing weight of a flying pixel: keeps mixed points
# visibly off both surfaces (a weight of 0 or 1 would be an ordinary return).
_MIX_LO, _MIX_HI = 0.15, 0.85

# Truth keys whose values are lengths (scaled, not transformed).
_LENGTH_KEYS = ("stature",)
# Truth keys whose values are {name: position} or {name: {"position": p}}
# ("bones" as written by tools.makehuman: {name: {"head": p, "tail": p}};
# a body.json-style list of name pairs is copied unchanged).
_POSITION_KEYS = ("joints", "landmarks", "bones")
_POINT_FIELDS = ("position", "head", "tail")


# --------------------------------------------------------------------------
# configuration checks (before the dataclasses: their defaults are built at import)

def _check_frame(config: ScanConfig) -> None:
    if config.units not in UNITS_PER_METRE:
        raise ValueError(f"units must be one of {sorted(UNITS_PER_METRE)}, got {config.units!r}")
    if config.up not in UP_AXES:
        raise ValueError(f"up must be one of {list(UP_AXES)}, got {config.up!r}")
    if len(config.translation) != 3:
        raise ValueError(f"translation must have 3 components, got {config.translation!r}")


def _check_config(config: ScanConfig) -> None:
    _check_frame(config)
    if config.n_columns < 1:
        raise ValueError(f"n_columns must be >= 1, got {config.n_columns}")
    if len(config.heights) < 1:
        raise ValueError("heights must hold at least one sensor height")
    if len(config.resolution) != 2:
        raise ValueError(f"resolution must be (width, height), got {config.resolution!r}")
    if (config.pitch_deg is not None and np.ndim(config.pitch_deg) != 0
            and len(config.pitch_deg) != len(config.heights)):
        raise ValueError(f"pitch_deg must be one angle or one per height "
                         f"({len(config.heights)}), got {config.pitch_deg!r}")
    if config.distance <= 0:
        raise ValueError(f"distance must be > 0, got {config.distance}")
    w, h = config.resolution
    if w < 2 or h < 2:
        raise ValueError(f"resolution must be at least (2, 2), got {config.resolution}")
    if not 0 < config.fov_deg < 180:
        raise ValueError(f"fov_deg must be in (0, 180), got {config.fov_deg}")
    if config.noise_a < 0 or config.noise_b < 0:
        raise ValueError(f"noise_a and noise_b must be >= 0, got "
                         f"{config.noise_a}, {config.noise_b}")
    if config.noise_incidence < 0:
        raise ValueError(f"noise_incidence must be >= 0, got {config.noise_incidence}")
    if not 0 < config.max_incidence_deg <= 90:
        raise ValueError(f"max_incidence_deg must be in (0, 90], got {config.max_incidence_deg}")
    if config.outlier_margin < 0 or config.registration_error < 0:
        raise ValueError(f"outlier_margin and registration_error must be >= 0, got "
                         f"{config.outlier_margin}, {config.registration_error}")
    if not 0 <= config.flying_prob <= 1:
        raise ValueError(f"flying_prob must be in [0, 1], got {config.flying_prob}")
    if config.flying_jump <= 0:
        raise ValueError(f"flying_jump must be > 0, got {config.flying_jump}")
    if not 0 <= config.outlier_fraction < 1:
        raise ValueError(f"outlier_fraction must be in [0, 1), got {config.outlier_fraction}")
    if config.max_range <= 0:
        raise ValueError(f"max_range must be > 0, got {config.max_range}")
    if config.floor and (config.floor_size <= 0 or config.floor_thickness <= 0):
        raise ValueError("floor_size and floor_thickness must be > 0")
    if not 0.0 <= config.tilt_deg < 90.0:
        raise ValueError(f"tilt_deg must be in [0, 90), got {config.tilt_deg}")
    if config.crop_below is not None and not config.crop_below >= 0.0:
        raise ValueError(f"crop_below must be >= 0 (m) or None, got {config.crop_below}")
    bad = [i for i in config.missing_sensors if not 0 <= int(i) < config.n_sensors]
    if bad:
        raise ValueError(f"missing_sensors {bad} out of range: the booth has "
                         f"{config.n_sensors} sensors (0..{config.n_sensors - 1})")


@dataclass(frozen=True)
class ScanConfig:
    """Booth, sensor and output-frame parameters of a simulated scan.

    Lengths are in metres in the paper's frame, except ``translation``
    which is in the output units.

    Parameters
    ----------
    seed : int
        Seed of the :class:`numpy.random.Generator`; same seed and inputs
        give bit-identical output.
    n_columns : int
        Sensor columns evenly spaced around the subject. Column ``k`` stands
        at azimuth ``360 * (k + 0.5) / n_columns`` degrees, measured from the
        subject's front (+Z) towards the subject's left (+X).
    heights : tuple of float
        Sensor heights above the floor on each column (m).
    distance : float
        Horizontal distance of each sensor from the booth axis (m). The axis
        passes through the centre of the mesh's bounding box in X and Z.
    pitch_deg : None, float or tuple of float
        Elevation of each sensor's optical axis in degrees (negative looks
        down), one value for all rows or one per entry of ``heights``. None
        (default): -10 for rows below 0.6 m (to see the feet and the
        platform) and above 1.5 m (to see the top of the head and down to
        the hips), 0 for the rows in between.
    resolution : (int, int)
        Depth image (width, height) in pixels. The default is portrait, as
        booth sensors are usually mounted.
    fov_deg : float
        Vertical field of view (along the image height), degrees. The
        horizontal one follows from the aspect ratio (square pixels).
    noise_a, noise_b : float
        Range noise standard deviation along the ray,
        ``sigma(d) = noise_a + noise_b * d**2`` (m, with d in m).
    noise_incidence : float
        Exponent ``c`` of an optional grazing-angle term: sigma is divided by
        ``cos(theta) ** c``. 0 (default) gives the pure distance model.
    max_incidence_deg : float
        Returns whose incidence angle exceeds this are dropped (sensors
        lose the signal at grazing angles).
    max_range : float
        Range gate (m): returns beyond it are dropped. Rays that hit nothing
        see the booth's background at this range when pixels mix.
    flying_jump : float
        Depth difference (m) to one of the 8 neighbours that makes a pixel a
        depth-edge pixel.
    flying_prob : float
        Probability that a depth-edge pixel returns a mixed depth (a flying
        pixel) instead of its own surface, in [0, 1].
    outlier_fraction : float
        Fraction of the final points that are stray outliers, drawn
        uniformly in the booth box (mesh and platform bounds grown by
        ``outlier_margin``), in [0, 1).
    outlier_margin : float
        Growth of the outlier box on every side (m).
    floor : bool
        Add the platform: a disc of diameter ``floor_size`` and thickness
        ``floor_thickness`` whose top is the plane y = 0.
    floor_size, floor_thickness : float
        Platform diameter and thickness (m).
    missing_sensors : tuple of int
        Sensors that deliver nothing. Sensor index is
        ``column * len(heights) + row``.
    registration_error : float
        Standard deviation (m) of a per-sensor rigid mis-registration
        (translation of that std in each axis, rotation of ``std / 1 m`` rad
        about each axis), as left by imperfect booth calibration. 0 disables.
    units : {"m", "cm", "mm"}
        Output units.
    up : {"x", "-x", "y", "-y", "z", "-z"}
        Output axis the subject's up (paper +Y) maps to.
    yaw_deg : float
        Rotation of the subject about the output up axis, degrees
        (right-handed about ``up``).
    tilt_deg : float
        The subject leaning (or the camera tilted) by this many degrees from
        the output up axis, towards ``tilt_azimuth_deg`` (measured like the
        columns' azimuth, from the subject's front towards its left): no
        axis of the output is vertical any more.
    tilt_azimuth_deg : float
    crop_below : float or None
        Drop every return lower than this height above the soles (m): legs
        cut off below the knee by the camera's field of view, no floor.
    translation : (float, float, float)
        Offset of the output origin, added after rotation and scaling, in
        output units.
    with_normals : bool
        Also return sensor-facing normals (the hit triangle's normal flipped
        towards the sensor). Default: xyz only, like most scanners.
    with_surface_distance : bool
        Also return each point's distance to the true body surface.
    """

    seed: int = 0
    n_columns: int = 6
    heights: tuple[float, ...] = (0.35, 1.0, 1.8)
    distance: float = 1.4
    pitch_deg: float | tuple[float, ...] | None = None
    resolution: tuple[int, int] = (240, 320)
    fov_deg: float = 60.0
    noise_a: float = 0.0005
    noise_b: float = 0.0005
    noise_incidence: float = 0.0
    max_incidence_deg: float = 80.0
    max_range: float = 3.0
    flying_jump: float = 0.04
    flying_prob: float = 0.15
    outlier_fraction: float = 0.002
    outlier_margin: float = 0.3
    floor: bool = True
    floor_size: float = 1.0
    floor_thickness: float = 0.03
    missing_sensors: tuple[int, ...] = ()
    registration_error: float = 0.0
    units: str = "m"
    up: str = "y"
    yaw_deg: float = 0.0
    tilt_deg: float = 0.0
    tilt_azimuth_deg: float = 0.0
    crop_below: float | None = None
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    with_normals: bool = False
    with_surface_distance: bool = True

    def __post_init__(self) -> None:
        # Sequences become tuples (hashable, JSON-round-trippable), then the
        # whole configuration is checked once, here, with field names in
        # the messages.
        def fix(name, kind):
            object.__setattr__(self, name, tuple(kind(x) for x in getattr(self, name)))

        fix("heights", float)
        fix("resolution", int)
        fix("missing_sensors", int)
        fix("translation", float)
        if self.pitch_deg is not None and np.ndim(self.pitch_deg) != 0:
            fix("pitch_deg", float)
        _check_config(self)

    @property
    def n_sensors(self) -> int:
        """Number of sensors in the booth, missing ones included."""
        return self.n_columns * len(self.heights)


@dataclass(frozen=True, eq=False)
class SimulatedScan:
    """A simulated raw scan, in the output frame and units.

    Attributes
    ----------
    points : ndarray, shape (K, 3), float64
        Scan points in the output frame and units.
    normals : ndarray, shape (K, 3), float64, or None
        Unit sensor-facing normals (only with ``config.with_normals``).
        Outliers get random directions, flying pixels that of the surface
        they came from (or the ray, when mixed with the background).
    labels : ndarray, shape (K,), int8
        0 body, 1 floor, 2 flying pixel, 3 outlier (``LABEL_*``).
    sensor : ndarray, shape (K,), int16
        Sensor that produced the point, -1 for outliers.
    sensor_origins : ndarray, shape (S, 3), float64
        Optical centres of all sensors (missing ones included), output
        frame and units.
    surface_distance : ndarray, shape (K,), float64, or None
        Unsigned distance of each point to the true body surface, output
        units (only with ``config.with_surface_distance``).
    to_scan : ndarray, shape (4, 4), float64
        Homogeneous map from paper-frame metres to output frame and units,
        ``p_out = s * R @ p + t``.
    units : str
        Output units, "m", "cm" or "mm".
    up_axis : str
        Output up axis, one of ``UP_AXES``.
    up, front, left : ndarray, shape (3,), float64
        The subject's up, front and (anatomical) left as unit vectors in
        output coordinates; ``left == cross(up, front)``.
    config : ScanConfig
        The configuration that produced the scan.
    """

    points: np.ndarray
    normals: np.ndarray | None
    labels: np.ndarray
    sensor: np.ndarray
    sensor_origins: np.ndarray
    surface_distance: np.ndarray | None
    to_scan: np.ndarray
    units: str
    up_axis: str
    up: np.ndarray
    front: np.ndarray
    left: np.ndarray
    config: ScanConfig = field(repr=False)

    @property
    def scale(self) -> float:
        """Output units per metre."""
        return UNITS_PER_METRE[self.units]

    def transform_points(self, points: np.ndarray) -> np.ndarray:
        """Map paper-frame metres to the scan's frame and units.

        Parameters
        ----------
        points : array_like, shape (..., 3)

        Returns
        -------
        ndarray, shape (..., 3), float64
        """
        return _apply(self.to_scan, points)

    def inverse_transform_points(self, points: np.ndarray) -> np.ndarray:
        """Map scan-frame points back to paper-frame metres.

        Parameters
        ----------
        points : array_like, shape (..., 3)

        Returns
        -------
        ndarray, shape (..., 3), float64
        """
        return _apply(np.linalg.inv(self.to_scan), points)

    def transform_truth(self, truth: Mapping[str, Any]) -> dict:
        """Express a paper-frame truth dict in the scan's frame and units.

        Parameters
        ----------
        truth : mapping
            ``{"units": "m"|"cm"|"mm", "frame": {"up", "front", "left"},
            "stature": float, "joints": {name: [x, y, z]},
            "landmarks": {name: [x, y, z] or {"position": [x, y, z], ...}
            or None}, "bones": {name: {"head": p, "tail": p}},
            "measurements": {name: length}, ...}``, in the paper's frame
            (e.g. a ``data/bodies/*.truth.json``). Every key is optional;
            other keys (angles, macros, ...) are deep-copied.

        Returns
        -------
        dict
            A new dict: positions transformed (joints, landmarks, bone
            heads/tails), lengths (``stature`` and all ``measurements``) scaled, frame vectors rotated, ``units`` set to
            the scan's units.

        Raises
        ------
        ValueError
            If ``truth["units"]`` is unknown or ``truth["frame"]`` is not the
            paper's frame.
        """
        src = str(truth.get("units", "m"))
        if src not in UNITS_PER_METRE:
            raise ValueError(f"truth['units'] must be one of {sorted(UNITS_PER_METRE)}, "
                             f"got {src!r}")
        frame = truth.get("frame")
        if frame is not None:
            for key, want in _PAPER_FRAME.items():
                if key in frame and not np.allclose(frame[key], want, atol=1e-6):
                    raise ValueError(
                        f"truth['frame'][{key!r}] is {list(frame[key])}, expected "
                        f"the paper frame's {list(want)}; convert the truth first")
        to_m = np.diag([1.0 / UNITS_PER_METRE[src]] * 3 + [1.0])
        return _map_truth(truth, self.to_scan @ to_m, self.units, self.scale / UNITS_PER_METRE[src],
                          self.to_scan[:3, :3] / self.scale)

    def inverse_transform_truth(self, truth: Mapping[str, Any]) -> dict:
        """Inverse of :meth:`transform_truth`: back to paper-frame metres.

        Parameters
        ----------
        truth : mapping
            A truth dict in the scan's frame and units (``units`` must be the
            scan's or absent).

        Returns
        -------
        dict
        """
        src = str(truth.get("units", self.units))
        if src != self.units:
            raise ValueError(f"truth['units'] is {src!r}, expected the scan's "
                             f"{self.units!r}")
        inv = np.linalg.inv(self.to_scan)
        return _map_truth(truth, inv, "m", 1.0 / self.scale,
                          self.to_scan[:3, :3].T / self.scale)


# --------------------------------------------------------------------------
# frame

def scan_transform(config: ScanConfig = ScanConfig()) -> np.ndarray:
    """The paper-frame-metres -> output frame/units map of a configuration.

    Parameters
    ----------
    config : ScanConfig

    Returns
    -------
    ndarray, shape (4, 4), float64
        ``[[s R, t], [0, 1]]`` with ``R`` a proper rotation whose columns are
        the subject's left, up and front in output coordinates.
    """
    _check_frame(config)
    up = np.array(UP_AXES[config.up])
    front = rotate(np.array(_BASE_FRONT[config.up]), up, config.yaw_deg)
    # Snap round-off so that yaw 0/90/180 give exact axis vectors.
    front[np.abs(front) < 1e-15] = 0.0
    # Columns (left, up, front) = images of paper X, Y, Z. With
    # left = up x front the matrix is orthonormal with det +1.
    left = np.cross(up, front) + 0.0  # + 0.0 turns -0.0 into 0.0
    rot = np.column_stack([left, up, front])
    if config.tilt_deg:
        # lean the subject towards the azimuth (paper frame) before the map
        az = np.radians(config.tilt_azimuth_deg)
        axis = np.cross([0.0, 1.0, 0.0], [np.sin(az), 0.0, np.cos(az)])
        rot = rot @ rotvec_to_matrix(np.radians(config.tilt_deg) * axis)
    m = np.eye(4)
    m[:3, :3] = UNITS_PER_METRE[config.units] * rot
    m[:3, 3] = np.asarray(config.translation, dtype=np.float64)
    return m


def _apply(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise ValueError(f"points must have shape (..., 3), got {p.shape}")
    return p @ m[:3, :3].T + m[:3, 3]


def _map_truth(truth: Mapping[str, Any], m: np.ndarray, units: str,
               length_scale: float, rot: np.ndarray) -> dict:
    """Apply affine ``m`` to positions, ``length_scale`` to lengths, rotation
    ``rot`` to frame vectors; everything else deep-copied."""
    out: dict = {}
    for key, value in truth.items():
        if key == "units":
            continue
        if key in _POSITION_KEYS and isinstance(value, Mapping):
            out[key] = {name: _map_position(v, m) for name, v in value.items()}
        elif key in _LENGTH_KEYS and value is not None:
            out[key] = float(value) * length_scale
        elif key == "measurements" and isinstance(value, Mapping):
            # By docs/body-json.md every measurement is a length.
            out[key] = {n: float(v) * length_scale for n, v in value.items()}
        elif key == "frame" and isinstance(value, Mapping):
            out[key] = {n: (rot @ np.asarray(v, dtype=np.float64)).tolist()
                        for n, v in value.items()}
        else:
            out[key] = copy.deepcopy(value)
    out["units"] = units
    return out


def _map_position(value: Any, m: np.ndarray) -> Any:
    """A position ``[x, y, z]``, None (an unfound landmark), or a dict whose
    ``position``/``head``/``tail`` entries are positions (body.json-style
    landmarks, truth bones); other entries are copied."""
    if value is None:
        return None
    if isinstance(value, Mapping):
        new = copy.deepcopy(dict(value))
        for key in _POINT_FIELDS:
            if new.get(key) is not None:
                new[key] = _apply(m, new[key]).tolist()
        return new
    return _apply(m, value).tolist()


# --------------------------------------------------------------------------
# random configurations

def random_config(seed: int, **overrides: Any) -> ScanConfig:
    """A random but plausible booth and output frame, for test sweeps.

    Draws the up axis (one of 6), yaw in [0, 360), units, a translation of
    up to 3 m per axis (in output units), 4-8 columns at 1.2-1.6 m, 2 or 3
    heights, noise within +-50 % of the default and, with probability 0.3,
    one missing sensor.

    Parameters
    ----------
    seed : int
        Seeds both the draw and the resulting configuration's ``seed``.
    **overrides
        Fields to force afterwards (e.g. ``resolution=(64, 96)`` for speed).

    Returns
    -------
    ScanConfig
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5CA9]))
    units = str(rng.choice(list(UNITS_PER_METRE)))
    n_columns = int(rng.integers(4, 9))
    heights = (0.35, 1.0, 1.8) if rng.random() < 0.6 else (0.5, 1.5)
    n_sensors = n_columns * len(heights)
    missing = (int(rng.integers(n_sensors)),) if rng.random() < 0.3 else ()
    translation = tuple(float(x) for x in
                        rng.uniform(-3.0, 3.0, 3) * UNITS_PER_METRE[units])
    cfg = ScanConfig(
        seed=int(seed),
        n_columns=n_columns,
        heights=heights,
        distance=float(rng.uniform(1.2, 1.6)),
        noise_a=float(ScanConfig.noise_a * rng.uniform(0.5, 1.5)),
        noise_b=float(ScanConfig.noise_b * rng.uniform(0.5, 1.5)),
        flying_prob=float(rng.uniform(0.05, 0.3)),
        outlier_fraction=float(rng.uniform(0.0005, 0.005)),
        missing_sensors=missing,
        units=units,
        up=str(rng.choice(list(UP_AXES))),
        yaw_deg=float(rng.uniform(0.0, 360.0)),
        translation=translation,
    )
    return dataclasses.replace(cfg, **overrides) if overrides else cfg


#: The raw-scan variants real booths and cameras deliver
#: (:func:`variant_config`); ``mesh`` is the body itself, no scan.
SCAN_VARIANTS = ("booth", "nofloor", "tilted", "noisy", "kinect")


def variant_config(variant: str, seed: int, **overrides: Any) -> ScanConfig:
    """One of the scan variants of the real-scan benchmark, drawn from a seed.

    - ``booth``: :func:`random_config` (any up axis, yaw, units, a floor);
    - ``nofloor``: no platform, metres, Y up, 0.5-3 % stray outliers;
    - ``tilted``: no platform, any up axis tilted 3-20 degrees, 0.5-3 %
      outliers;
    - ``noisy``: three times the range noise, 3 % outliers, one sensor dead;
    - ``kinect``: a turntable depth camera (one height, 30 views, 2 m away,
      no floor, legs cut off below the knee, tilted 8 degrees, twice the
      noise).

    Parameters
    ----------
    variant : str, one of :data:`SCAN_VARIANTS`
    seed : int
    **overrides
        Fields to force afterwards.

    Returns
    -------
    ScanConfig
    """
    rng = np.random.default_rng([seed, 0x7E57])
    if variant == "booth":
        cfg = random_config(seed)
    elif variant == "nofloor":
        cfg = random_config(seed, floor=False, units="m", up="y",
                            outlier_fraction=float(rng.uniform(0.005, 0.03)))
    elif variant == "tilted":
        cfg = random_config(seed, floor=False, tilt_deg=float(rng.uniform(3.0, 20.0)),
                            tilt_azimuth_deg=float(rng.uniform(0.0, 360.0)),
                            outlier_fraction=float(rng.uniform(0.005, 0.03)))
    elif variant == "noisy":
        base = random_config(seed)
        cfg = random_config(seed, noise_a=3 * base.noise_a, noise_b=3 * base.noise_b,
                            outlier_fraction=0.03,
                            missing_sensors=(int(rng.integers(base.n_sensors)),))
    elif variant == "kinect":
        cfg = ScanConfig(seed=seed, n_columns=30, heights=(1.0,), distance=2.0, pitch_deg=-8.0,
                         resolution=(240, 320), fov_deg=55.0, noise_a=0.001, noise_b=0.001,
                         floor=False, crop_below=0.45, tilt_deg=8.0,
                         tilt_azimuth_deg=float(rng.uniform(0, 360)),
                         yaw_deg=float(rng.uniform(0, 360)), outlier_fraction=0.005)
    else:
        raise ValueError(f"unknown scan variant {variant!r}; one of {', '.join(SCAN_VARIANTS)}")
    return dataclasses.replace(cfg, **overrides) if overrides else cfg


# --------------------------------------------------------------------------
# simulation

def _floor_mesh(config: ScanConfig, centre_xz: np.ndarray) -> o3d.geometry.TriangleMesh:
    # Open3D's cylinder is Z-aligned and centred; stand it on Y with its top
    # face at y = 0 where the soles are.
    disc = o3d.geometry.TriangleMesh.create_cylinder(
        radius=config.floor_size / 2, height=config.floor_thickness, resolution=96, split=1)
    v = np.asarray(disc.vertices)
    v = np.column_stack([v[:, 0] + centre_xz[0], v[:, 2] - config.floor_thickness / 2,
                         -v[:, 1] + centre_xz[1]])
    disc.vertices = o3d.utility.Vector3dVector(v)
    return disc


def _sensor_poses(config: ScanConfig, centre_xz: np.ndarray):
    """Optical centres (S, 3) and camera-to-world rotations (S, 3, 3) whose
    columns are the image right, image down and viewing direction."""
    n_rows = len(config.heights)
    if config.pitch_deg is None:
        pitches = np.array([-10.0 if (h < 0.6 or h > 1.5) else 0.0 for h in config.heights])
    elif np.ndim(config.pitch_deg) == 0:
        pitches = np.full(n_rows, float(config.pitch_deg))
    else:
        pitches = np.asarray(config.pitch_deg, dtype=np.float64)
    origins, rots = [], []
    for k in range(config.n_columns):
        az = 2 * math.pi * (k + 0.5) / config.n_columns
        radial = np.array([math.sin(az), 0.0, math.cos(az)])  # from axis to sensor
        for r, h in enumerate(config.heights):
            el = math.radians(pitches[r])
            fwd = -radial * math.cos(el) + np.array([0.0, math.sin(el), 0.0])
            right = np.cross(fwd, [0.0, 1.0, 0.0])
            right /= np.linalg.norm(right)
            down = np.cross(fwd, right)  # image rows grow downwards
            origins.append([centre_xz[0] + config.distance * radial[0], h,
                            centre_xz[1] + config.distance * radial[2]])
            rots.append(np.column_stack([right, down, fwd]))
    return np.asarray(origins, dtype=np.float64), np.asarray(rots)


def _pixel_dirs(config: ScanConfig) -> np.ndarray:
    """Unit ray directions in camera coordinates, shape (h, w, 3)."""
    w, h = config.resolution
    f = (h / 2) / math.tan(math.radians(config.fov_deg) / 2)
    u = (np.arange(w) + 0.5 - w / 2) / f
    v = (np.arange(h) + 0.5 - h / 2) / f
    uu, vv = np.meshgrid(u, v)
    d = np.stack([uu, vv, np.ones_like(uu)], axis=-1)
    # Unit length so that t_hit is the range the sensor measures.
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _edge_partner(rng_depth: np.ndarray, jump: float):
    """For each pixel, the depth of the 8-neighbour with the largest depth
    difference, and whether that difference exceeds ``jump``.

    Parameters
    ----------
    rng_depth : ndarray, shape (h, w)
        Range per pixel, finite everywhere (misses set to the background).

    Returns
    -------
    partner : ndarray, shape (h, w)
    is_edge : ndarray, shape (h, w), bool
    """
    h, w = rng_depth.shape
    pad = np.pad(rng_depth, 1, mode="edge")
    best = np.zeros_like(rng_depth)
    partner = rng_depth.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy == 0 and dx == 0:
                continue
            nb = pad[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
            diff = np.abs(nb - rng_depth)
            take = diff > best
            best = np.where(take, diff, best)
            partner = np.where(take, nb, partner)
    return partner, best > jump


def _registration_error(rng: np.random.Generator, sigma: float):
    """Small random rigid motion (R (3,3), t (3,)) of a mis-registered sensor."""
    if sigma <= 0:
        return np.eye(3), np.zeros(3)
    axis_angle = rng.normal(0.0, sigma, 3)  # rad for sigma metres at 1 m lever
    t = rng.normal(0.0, sigma, 3)
    return rotvec_to_matrix(axis_angle), t


def simulate_scan(vertices: np.ndarray, triangles: np.ndarray,
                  config: ScanConfig = ScanConfig()) -> SimulatedScan:
    """Simulate what a body-scanner booth outputs for a body mesh.

    Parameters
    ----------
    vertices : array_like, shape (N, 3), float
        Body mesh vertices, metres, paper frame (Y up, facing +Z, left +X,
        soles at y = 0).
    triangles : array_like, shape (M, 3), int
        Vertex indices of the triangles.
    config : ScanConfig

    Returns
    -------
    SimulatedScan
        Points in the output frame and units, with labels. Point order:
        sensor by sensor (index order), pixels row-major, then outliers.

    Raises
    ------
    ValueError
        If the mesh arrays are malformed or a config field is out of range.
    """
    _check_config(config)
    verts = np.asarray(vertices, dtype=np.float64)
    tris = np.asarray(triangles)
    if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) < 3:
        raise ValueError(f"vertices must have shape (N, 3) with N >= 3, got {verts.shape}")
    if tris.ndim != 2 or tris.shape[1] != 3 or len(tris) < 1:
        raise ValueError(f"triangles must have shape (M, 3) with M >= 1, got {tris.shape}")
    if tris.min() < 0 or tris.max() >= len(verts):
        raise ValueError("triangles index vertices out of range")

    lo, hi = verts.min(axis=0), verts.max(axis=0)
    centre_xz = np.array([(lo[0] + hi[0]) / 2, (lo[2] + hi[2]) / 2])

    scene = o3d.t.geometry.RaycastingScene()
    body_id = scene.add_triangles(o3d.core.Tensor(verts.astype(np.float32)),
                                  o3d.core.Tensor(tris.astype(np.uint32)))
    box_lo, box_hi = lo.copy(), hi.copy()
    if config.floor:
        disc = _floor_mesh(config, centre_xz)
        dv = np.asarray(disc.vertices)
        scene.add_triangles(o3d.core.Tensor(dv.astype(np.float32)),
                            o3d.core.Tensor(np.asarray(disc.triangles).astype(np.uint32)))
        box_lo, box_hi = np.minimum(box_lo, dv.min(0)), np.maximum(box_hi, dv.max(0))

    origins, rots = _sensor_poses(config, centre_xz)
    cam_dirs = _pixel_dirs(config).reshape(-1, 3)
    missing = {int(i) for i in config.missing_sensors}
    active = [s for s in range(config.n_sensors) if s not in missing]
    n_pix = len(cam_dirs)
    w, h = config.resolution

    # One child stream per sensor (plus one for outliers), so that dropping
    # a sensor leaves every other sensor's points bit-identical.
    streams = np.random.SeedSequence(int(config.seed)).spawn(config.n_sensors + 1)

    # Cast every active sensor's rays in one call (fast, multi-threaded).
    dirs_all = np.einsum("sij,pj->spi", rots[active], cam_dirs)  # (S', P, 3)
    rays = np.concatenate([np.broadcast_to(origins[active][:, None, :], dirs_all.shape),
                           dirs_all], axis=-1).reshape(-1, 6)
    hit = scene.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))
    t_all = hit["t_hit"].numpy().astype(np.float64).reshape(len(active), n_pix)
    gid_all = hit["geometry_ids"].numpy().reshape(len(active), n_pix)
    nrm_all = hit["primitive_normals"].numpy().astype(np.float64).reshape(len(active), n_pix, 3)

    cos_max = math.cos(math.radians(config.max_incidence_deg))
    chunks_p, chunks_n, chunks_l, chunks_s = [], [], [], []
    for j, s in enumerate(active):
        rng = np.random.default_rng(streams[s])
        dirs = dirs_all[j]
        t = t_all[j]
        hit_mask = np.isfinite(t)
        # Sensor-facing normal and incidence cosine.
        nrm = nrm_all[j]
        cos_inc = -np.einsum("pi,pi->p", nrm, dirs)
        nrm = np.where(cos_inc[:, None] < 0, -nrm, nrm)
        cos_inc = np.abs(cos_inc)
        valid = hit_mask & (cos_inc >= cos_max)
        label = np.where(gid_all[j] == body_id, LABEL_BODY, LABEL_FLOOR).astype(np.int8)

        # Range noise along the ray.
        t_true = np.where(valid, t, config.max_range)
        sigma = config.noise_a + config.noise_b * t_true ** 2
        if config.noise_incidence:
            sigma = sigma / np.maximum(cos_inc, 0.05) ** config.noise_incidence
        meas = t_true + rng.standard_normal(n_pix) * sigma

        # Mixed pixels: an edge pixel integrates light from both sides of a
        # depth discontinuity and reports a depth in between. Misses count as
        # background at max_range; a miss next to the body may mix too.
        partner, is_edge = _edge_partner(t_true.reshape(h, w), config.flying_jump)
        partner, is_edge = partner.ravel(), is_edge.ravel()
        near = is_edge & (valid | (partner < config.max_range))
        flying = near & (rng.random(n_pix) < config.flying_prob)
        alpha = rng.uniform(_MIX_LO, _MIX_HI, n_pix)
        mixed = t_true + alpha * (partner - t_true)
        meas = np.where(flying, mixed + rng.standard_normal(n_pix) * sigma, meas)
        label = np.where(flying, LABEL_FLYING, label).astype(np.int8)
        nrm = np.where((flying & ~valid)[:, None], -dirs, nrm)

        keep = (valid | flying) & (meas > 0) & (meas < config.max_range)
        pts = origins[s] + dirs[keep] * meas[keep, None]
        nk = nrm[keep]
        r_err, t_err = _registration_error(rng, config.registration_error)
        if config.registration_error > 0:
            pts = (pts - origins[s]) @ r_err.T + origins[s] + t_err
            nk = nk @ r_err.T
        chunks_p.append(pts)
        chunks_n.append(nk)
        chunks_l.append(label[keep])
        chunks_s.append(np.full(int(keep.sum()), s, dtype=np.int16))

    points = np.concatenate(chunks_p) if chunks_p else np.zeros((0, 3))
    normals = np.concatenate(chunks_n) if chunks_n else np.zeros((0, 3))
    labels = np.concatenate(chunks_l) if chunks_l else np.zeros(0, np.int8)
    sensor = np.concatenate(chunks_s) if chunks_s else np.zeros(0, np.int16)

    if config.crop_below is not None:
        keep = points[:, 1] >= config.crop_below
        points, normals, labels, sensor = points[keep], normals[keep], labels[keep], sensor[keep]
        box_lo = box_lo.copy()
        box_lo[1] = max(box_lo[1], config.crop_below)

    # Stray outliers (dust, reflections, multipath), uniform in the booth box.
    rng = np.random.default_rng(streams[-1])
    f = config.outlier_fraction
    n_out = int(round(len(points) * f / (1.0 - f)))
    if n_out:
        box_lo = box_lo - config.outlier_margin
        box_hi = box_hi + config.outlier_margin
        out_p = rng.uniform(box_lo, box_hi, (n_out, 3))
        out_n = rng.standard_normal((n_out, 3))
        out_n /= np.linalg.norm(out_n, axis=1, keepdims=True)
        points = np.concatenate([points, out_p])
        normals = np.concatenate([normals, out_n])
        labels = np.concatenate([labels, np.full(n_out, LABEL_OUTLIER, np.int8)])
        sensor = np.concatenate([sensor, np.full(n_out, -1, np.int16)])

    surface_distance = None
    if config.with_surface_distance:
        body = o3d.t.geometry.RaycastingScene()
        body.add_triangles(o3d.core.Tensor(verts.astype(np.float32)),
                           o3d.core.Tensor(tris.astype(np.uint32)))
        # float32 scene: distances good to ~0.1 um at body scale.
        surface_distance = body.compute_distance(
            o3d.core.Tensor(points.astype(np.float32))).numpy().astype(np.float64)
        surface_distance *= UNITS_PER_METRE[config.units]

    to_scan = scan_transform(config)
    rot = to_scan[:3, :3] / UNITS_PER_METRE[config.units]
    return SimulatedScan(
        points=_apply(to_scan, points),
        normals=(normals @ rot.T) if config.with_normals else None,
        labels=labels,
        sensor=sensor,
        sensor_origins=_apply(to_scan, origins),
        surface_distance=surface_distance,
        to_scan=to_scan,
        units=config.units,
        up_axis=config.up,
        up=rot[:, 1].copy(),
        front=rot[:, 2].copy(),
        left=rot[:, 0].copy(),
        config=config,
    )


# --------------------------------------------------------------------------
# output

def write_scan(path: str | Path, scan: SimulatedScan, sidecar: bool = True) -> list[Path]:
    """Write a scan as a binary PLY point cloud (float64 xyz), plus labels.

    Parameters
    ----------
    path : str or Path
        Output ``.ply`` file. Coordinates are stored as doubles: float32
        would lose sub-millimetre precision with metre-size offsets in mm.
    scan : SimulatedScan
    sidecar : bool
        Also write ``<stem>.labels.npz`` next to it with ``labels``,
        ``sensor``, ``surface_distance`` (if any), ``sensor_origins``,
        ``to_scan``, ``units``, ``up_axis``, ``up``, ``front``, ``left`` and
        the config as JSON (``config_json``).

    Returns
    -------
    list of Path
        The files written.
    """
    path = Path(path)
    pc = o3d.t.geometry.PointCloud()
    pc.point.positions = o3d.core.Tensor(np.ascontiguousarray(scan.points, dtype=np.float64))
    if scan.normals is not None:
        pc.point.normals = o3d.core.Tensor(np.ascontiguousarray(scan.normals, dtype=np.float64))
    if not o3d.t.io.write_point_cloud(str(path), pc, write_ascii=False):
        raise OSError(f"could not write point cloud to {path}")
    written = [path]
    if sidecar:
        side = path.with_name(path.stem + ".labels.npz")
        extra = {}
        if scan.surface_distance is not None:
            extra["surface_distance"] = scan.surface_distance
        np.savez_compressed(
            side, labels=scan.labels, sensor=scan.sensor,
            sensor_origins=scan.sensor_origins, to_scan=scan.to_scan,
            units=np.array(scan.units), up_axis=np.array(scan.up_axis),
            up=scan.up, front=scan.front, left=scan.left,
            config_json=np.array(json.dumps(dataclasses.asdict(scan.config))),
            **extra)
        written.append(side)
    return written


def read_scan_sidecar(path: str | Path) -> dict:
    """Read the ``.labels.npz`` sidecar written by :func:`write_scan`.

    Parameters
    ----------
    path : str or Path
        Either the ``.ply`` or the sidecar itself.

    Returns
    -------
    dict
        Arrays as written; ``units``/``up_axis`` as str, ``config`` as a
        :class:`ScanConfig`.
    """
    path = Path(path)
    if not path.name.endswith(".labels.npz"):
        path = path.with_name(path.stem + ".labels.npz")
    with np.load(path) as z:
        out = {k: z[k] for k in z.files}
    out["units"] = str(out["units"])
    out["up_axis"] = str(out["up_axis"])
    out["config"] = ScanConfig(**json.loads(str(out.pop("config_json"))))
    return out
