"""The typed result of a run and its JSON form (schema ``o3dbody.body/1``).

Internally every position is in the paper's frame in metres; ``to_json``
reports them in the input's own frame and units, as the body.json schema
(``docs/body-json.md``) requires.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .frame import Frame
from .intake.clean import CleanCloud

__all__ = ["SCHEMA", "BodyResult"]

SCHEMA = "o3dbody.body/1"


@dataclass(frozen=True)
class BodyResult:
    """Everything a run found about one body, stage by stage.

    Attributes
    ----------
    input : str or None
        Input file name.
    kind : {'mesh', 'points'}
    frame : Frame
        Subject frame and units of the input.
    clean : CleanCloud
        Cleaned body at working density, input frame and units.
    points : (K, 3) float64 array
        The cleaned points in the internal frame (metres).
    normals : (K, 3) float64 array
        Their outward normals, internal frame.
    parts : (K,) int8 array or None
        Part label per point (:data:`o3dbody.landmarks.PARTS`).
    landmarks : dict of str -> Landmark
    joints : dict of str -> (3,) array, internal metres
    bones : list of (parent, child)
    measurements : dict of str -> float, metres
        (areas m^2, volumes m^3).
    missing : dict of str -> str
        Landmarks or joints (``joint:<name>``) that could not be found, with
        the reason; ``sweep`` when the wire frame and sweep could not be
        built (a partial scan).
    estimated : dict of str -> str
        Landmarks and joints (``joint:<name>``) their rules could not find,
        estimated from the others, with how (low confidence).
    timings : dict of str -> float, seconds per stage
    files : dict of str -> str
        Output files written (filled by :func:`o3dbody.io.bundle.write_bundle`).
    landmark_set : o3dbody.landmarks.LandmarkSet or None
        The landmark stage's whole result (levels, ray pairs ...).
    joint_set : o3dbody.skeleton.Joints or None
        The joint stage's (axes, limb sections ...).
    skeleton, initial_skeleton : o3dbody.skeleton.Skeleton or None
    wireframe : o3dbody.wireframe.WireFrame or None
    sweep : o3dbody.sweep.SweepSurface or None
    measurement_set : o3dbody.measure.MeasurementSet or None
        The measurements with their definitions, methods and confidences
        (body.json's ``measurement_details``).
    extra : dict
        More top-level body.json keys.
    sweeps : dict of int -> (WireFrame, SweepSurface)
        A run asked for several resolutions: every one's wire frame and
        sweep by resolution, the first's being ``wireframe`` and ``sweep``
        (files ``sweep_<N>.ply``, body.json's ``sweep.resolutions``); empty
        otherwise.
    sole_estimated : bool
        The heights stand on a sole plane placed under the lowest point (a
        scan without a floor, a mesh that shows no sole), not on a floor or
        a sole seen.
    """

    input: str | None
    kind: str
    frame: Frame
    clean: CleanCloud
    points: np.ndarray
    normals: np.ndarray
    parts: np.ndarray | None = None
    landmarks: dict = field(default_factory=dict)
    joints: dict = field(default_factory=dict)
    bones: list = field(default_factory=list)
    measurements: dict = field(default_factory=dict)
    missing: dict = field(default_factory=dict)
    estimated: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)
    landmark_set: object = None
    joint_set: object = None
    skeleton: object = None
    initial_skeleton: object = None
    wireframe: object = None
    sweep: object = None
    measurement_set: object = None
    extra: dict = field(default_factory=dict)
    sweeps: dict = field(default_factory=dict)
    sole_estimated: bool = False

    def _pos(self, p) -> list[float]:
        q = self.frame.to_input(np.asarray(p, float))
        return [round(float(x), 6) for x in q]

    def to_json(self) -> dict:
        """The body.json document, in the input's frame and units."""
        f = self.frame
        doc = {
            "schema": SCHEMA,
            "input": self.input,
            "units": f.units,
            "frame": f.to_json(),
            "frame_confidence": {k: round(float(v), 3) for k, v in f.confidence.items()},
            "landmarks": {
                name: {"position": self._pos(lm.position), "class": lm.cls,
                       "confidence": round(float(lm.confidence), 3)}
                for name, lm in self.landmarks.items()
            },
            "joints": {name: self._pos(p) for name, p in self.joints.items()},
            "bones": [list(b) for b in self.bones],
            "measurements": (self.measurement_set.in_units(f.length_to_input(1.0))
                             if self.measurement_set is not None else
                             {k: round(f.length_to_input(v), 4)
                              for k, v in self.measurements.items()}),
            "missing": dict(self.missing),
            "estimated": dict(self.estimated),
            "cleaning": {"kept_points": int(len(self.clean.kept)),
                         "working_points": int(len(self.clean.points)),
                         "voxel": round(float(self.clean.voxel), 6),
                         "removed": dict(self.clean.removed),
                         "floor_found": self.clean.floor_plane is not None,
                         "sole_estimated": bool(self.sole_estimated)},
            "timings": {k: round(float(v), 4) for k, v in self.timings.items()},
            "files": dict(self.files),
        }
        if self.measurement_set is not None:
            doc["measurement_details"] = self.measurement_set.details_json(
                f.length_to_input(1.0), f.units)
        if self.sweep is not None:
            doc["sweep"] = self.sweep.to_json(self.files.get("sweep", "sweep.ply"))
            if self.sweeps:
                doc["sweep"]["resolutions"] = [
                    sw.to_json(self.files.get(f"sweep_{n}", f"sweep_{n}.ply"))
                    for n, (_, sw) in self.sweeps.items()]
        doc.update(self.extra)
        return doc
