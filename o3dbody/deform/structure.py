"""A body's parametric structure, what edits and morphs work on: its wire
frame(s) (sections, equation (1) regions, cap data), its sweep surface(s)
and their parametric caps, its joints, in the internal frame (X left, Y up,
Z front, metres) with the input's :class:`~o3dbody.frame.Frame`.

It is stored in an output folder as ``structure.npz`` (role ``structure``,
written by :mod:`o3dbody.deform.files`): plain arrays, no pickles. A folder
written before that file existed is rebuilt by running the pipeline again
on its ``input_path`` with its frame (the run is deterministic).
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import ReadError
from ..frame import Frame
from ..sweep import SweepShapes, SweepSurface, sweep_layout, sweep_shapes
from ..wireframe import Region, WireFrame, WireSection

__all__ = ["STRUCTURE_FILE", "BodyStructure", "structure_of", "structure_to_bytes",
           "structure_from_bytes", "read_structure"]

#: File name of the structure in an output folder.
STRUCTURE_FILE = "structure.npz"
#: Version of the file's layout.
FORMAT = 1


@dataclass(frozen=True)
class BodyStructure:
    """One body's parametric structure.

    Attributes
    ----------
    frame : Frame
        The input's frame and units (outputs go back to it).
    resolutions : tuple of int
        The sweeps' resolutions, the primary (``sweep.ply``) first.
    wireframes : dict of float -> WireFrame
        By section density.
    sweeps : dict of int -> SweepSurface
        By resolution; internal frame, metres.
    joints : dict of str -> (3,) float64
        Internal frame, metres.
    bones : tuple of (str, str)
    landmarks : dict of str -> (3,) float64
        Internal frame, metres.
    doc : dict
        The body.json the structure came with.
    shapes : dict of int -> SweepShapes
        The sweeps' parametric caps and crotch (from :func:`o3dbody.sweep.sweep_shapes`).
    """

    frame: Frame
    resolutions: tuple
    wireframes: dict
    sweeps: dict
    joints: dict
    bones: tuple
    landmarks: dict
    doc: dict = field(default_factory=dict)
    shapes: dict = field(default_factory=dict)

    def wireframe_of(self, resolution: int) -> WireFrame:
        """The wire frame the sweep of ``resolution`` is built on."""
        n = len(self.sweeps[resolution].vertices)
        for wf in self.wireframes.values():
            if sweep_layout(resolution, float(wf.density)).n_vertices == n:
                return wf
        raise KeyError(resolution)

    def shapes_of(self, resolution: int) -> SweepShapes:
        """The parametric caps and crotch of the sweep of ``resolution``
        (taken from it when not stored)."""
        if resolution not in self.shapes:
            self.shapes[resolution] = sweep_shapes(self.wireframe_of(resolution),
                                                   self.sweeps[resolution])
        return self.shapes[resolution]

    @property
    def primary(self) -> int:
        return self.resolutions[0]


def structure_of(result) -> BodyStructure:
    """The structure of a :class:`o3dbody.result.BodyResult` (one with a
    sweep)."""
    if result.sweep is None or result.wireframe is None:
        raise ReadError("this body has no sweep surface, so nothing to edit or morph "
                        f"({result.missing.get('sweep', 'no sweep')})")
    pairs = [(result.wireframe, result.sweep)]
    for n, (wf, sw) in (getattr(result, "sweeps", None) or {}).items():
        if n != result.sweep.resolution:
            pairs.append((wf, sw))
    wfs, sweeps, shapes = {}, {}, {}
    for wf, sw in pairs:
        wfs.setdefault(float(wf.density), wf)
        sweeps[int(sw.resolution)] = sw
    lms = {k: np.asarray(getattr(v, "position", v), float) for k, v in result.landmarks.items()}
    return BodyStructure(frame=result.frame, resolutions=tuple(sweeps), wireframes=wfs,
                         sweeps=sweeps, joints={k: np.asarray(v, float)
                                                for k, v in result.joints.items()},
                         bones=tuple(tuple(b) for b in result.bones), landmarks=lms,
                         doc={}, shapes=shapes)


# --------------------------------------------------------------------------- file


def _pack_wireframe(p: str, wf: WireFrame, out: dict) -> None:
    S = wf.sections
    out[p + "name"] = np.array([s.name for s in S])
    out[p + "part"] = np.array([s.part for s in S])
    out[p + "key"] = np.array([s.key for s in S])
    out[p + "label"] = np.array([s.label or "" for s in S])
    for k in ("origin", "normal", "u", "v", "centre", "radius", "axes"):
        out[p + k] = np.stack([getattr(s, k) for s in S])
    out[p + "split"] = np.array([[q in s.split for q in range(4)] for s in S])
    out[p + "support"] = np.array([s.support for s in S], float)
    out[p + "parts"] = np.array(list(wf.parts))
    out[p + "part_range"] = np.array([wf.parts[k] for k in wf.parts], np.int64)
    out[p + "scalars"] = np.array([wf.density, wf.spacing], float)
    out[p + "points"] = np.array(list(wf.points))
    for k, v in wf.points.items():
        out[p + "point/" + k] = np.asarray(v, float)
    R = wf.regions
    out[p + "region_part"] = np.array([r.part for r in R])
    out[p + "region_size"] = np.array([len(r.members) for r in R], np.int64)
    for k in ("members", "t", "R", "d", "frame_residual", "centre_residual", "radius_residual",
              "axes_residual"):
        out[p + "region/" + k] = np.concatenate([getattr(r, k) for r in R])
    out[p + "caps"] = np.array(list(wf.caps))
    for name, cap in wf.caps.items():
        q = p + "cap/" + name + "/"
        for k, v in cap.items():
            if v is None:
                continue
            if k == "clip":
                out[q + "clip"] = np.stack([np.asarray(v[0], float), np.asarray(v[1], float)])
            else:
                out[q + k] = np.asarray(v)


def _unpack_wireframe(p: str, z) -> WireFrame:
    names = z[p + "name"]
    split = z[p + "split"]
    secs = []
    for i in range(len(names)):
        lab = str(z[p + "label"][i])
        secs.append(WireSection(
            name=str(names[i]), part=str(z[p + "part"][i]), key=bool(z[p + "key"][i]),
            label=lab or None, origin=z[p + "origin"][i], normal=z[p + "normal"][i],
            u=z[p + "u"][i], v=z[p + "v"][i], centre=z[p + "centre"][i],
            radius=z[p + "radius"][i], axes=z[p + "axes"][i],
            split=tuple(int(q) for q in np.flatnonzero(split[i])),
            support=float(z[p + "support"][i])))
    parts = {str(k): (int(a), int(b)) for k, (a, b) in zip(z[p + "parts"], z[p + "part_range"])}
    density, spacing = (float(x) for x in z[p + "scalars"])
    points = {str(k): z[p + "point/" + str(k)] for k in z[p + "points"]}
    regions = []
    off = 0
    for part, n in zip(z[p + "region_part"], z[p + "region_size"]):
        sl = slice(off, off + int(n))
        off += int(n)
        g = {k: z[p + "region/" + k][sl] for k in
             ("members", "t", "R", "d", "frame_residual", "centre_residual", "radius_residual",
              "axes_residual")}
        regions.append(Region(part=str(part), start=int(g["members"][0]),
                              end=int(g["members"][-1]), **g))
    caps = {}
    for name in (str(c) for c in z[p + "caps"]):
        q = p + "cap/" + name + "/"
        cap = {"floor": None, "clip": None}
        for key in [k for k in z if k.startswith(q)]:
            k = key[len(q):]
            v = z[key]
            if k == "clip":
                cap["clip"] = (v[0], v[1])
            elif k == "base":
                cap[k] = int(v)
            elif v.ndim == 0:
                cap[k] = float(v)
            else:
                cap[k] = v
        caps[name] = cap
    return WireFrame(sections=tuple(secs), regions=tuple(regions), parts=parts, density=density,
                     points=points, caps=caps, spacing=spacing)


def structure_to_bytes(st: BodyStructure) -> bytes:
    """The ``structure.npz`` file of a structure (compressed, no pickles)."""
    out: dict = {"format": np.array(FORMAT)}
    f = st.frame
    out["frame/axes"] = np.stack([f.up, f.front, f.left, f.origin])
    out["frame/units"] = np.array(f.units)
    out["frame/confidence"] = np.array(json.dumps({k: float(v) for k, v in f.confidence.items()}))
    dens = list(st.wireframes)
    out["densities"] = np.array(dens, float)
    for j, d in enumerate(dens):
        _pack_wireframe(f"wf{j}/", st.wireframes[d], out)
    out["resolutions"] = np.array(st.resolutions, np.int64)
    for n in st.resolutions:
        out[f"sweep{n}/vertices"] = np.asarray(st.sweeps[n].vertices, float)
        out[f"sweep{n}/density"] = np.array(float(st.wireframe_of(n).density))
    out["joint_names"] = np.array(list(st.joints))
    out["joints"] = np.array([st.joints[k] for k in st.joints], float).reshape(-1, 3)
    out["bones"] = np.array(st.bones, dtype=str).reshape(-1, 2)
    out["landmark_names"] = np.array(list(st.landmarks))
    out["landmarks"] = np.array([st.landmarks[k] for k in st.landmarks], float).reshape(-1, 3)
    buf = io.BytesIO()
    np.savez_compressed(buf, **out)
    return buf.getvalue()


def structure_from_bytes(data: bytes, doc: dict | None = None) -> BodyStructure:
    """Inverse of :func:`structure_to_bytes`.

    Raises
    ------
    ReadError
        Not a structure file of this format.
    """
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as f:
            z = {k: f[k] for k in f.files}          # each NpzFile access decompresses again
        if int(z["format"]) != FORMAT:
            raise ReadError(f"structure file format {int(z['format'])} is not {FORMAT}; "
                            "rerun 'o3dbody run'")
        up, front, left, origin = z["frame/axes"]
        frame = Frame(up=up, front=front, left=left, units=str(z["frame/units"]), origin=origin,
                      confidence=json.loads(str(z["frame/confidence"])))
        wfs = {float(d): _unpack_wireframe(f"wf{j}/", z) for j, d in enumerate(z["densities"])}
        sweeps, shapes = {}, {}
        for n in (int(x) for x in z["resolutions"]):
            wf = wfs[float(z[f"sweep{n}/density"])]
            lay = sweep_layout(n, float(wf.density))
            sw = SweepSurface(vertices=z[f"sweep{n}/vertices"], triangles=lay.triangles,
                              resolution=n, n_sections=lay.n_sections,
                              vertex_section=lay.vertex_section,
                              vertex_column=lay.vertex_column, vertex_part=lay.vertex_part)
            sweeps[n] = sw
        joints = {str(k): v for k, v in zip(z["joint_names"], z["joints"])}
        lms = {str(k): v for k, v in zip(z["landmark_names"], z["landmarks"])}
        bones = tuple((str(a), str(b)) for a, b in z["bones"])
    except ReadError:
        raise
    except (KeyError, ValueError, OSError, IndexError) as exc:
        raise ReadError(f"the structure file is damaged ({exc}); rerun 'o3dbody run'") from None
    return BodyStructure(frame=frame, resolutions=tuple(sweeps), wireframes=wfs, sweeps=sweeps,
                         joints=joints, bones=bones, landmarks=lms, doc=dict(doc or {}),
                         shapes=shapes)


def _rerun(folder: Path, doc: dict) -> BodyStructure:
    """The structure of a folder without structure.npz: the pipeline again
    on its input, in its frame and at its resolutions."""
    from ..pipeline import process

    ip = doc.get("input_path")
    if not ip or not Path(ip).is_file():
        raise ReadError(f"'{folder}' has no {STRUCTURE_FILE} and its input "
                        f"'{ip or '?'}' is not there to rebuild it; rerun 'o3dbody run'")
    fr = doc.get("frame") or {}

    def axis(v):
        v = np.asarray(v, float)
        k = int(np.argmax(np.abs(v)))
        return ("-" if v[k] < 0 else "") + "xyz"[k]

    sw = doc.get("sweep") or {}
    res = [int(e["resolution"]) for e in sw.get("resolutions", [])] or \
        [int(sw.get("resolution", 32))]
    if res[0] != int(sw.get("resolution", res[0])):
        res = [int(sw["resolution"])] + [n for n in res if n != int(sw["resolution"])]
    resolution = tuple(res) if len(res) > 1 else res[0]
    # as the run most likely was (detected frame), else with the frame it recorded
    r = process(ip, resolution=resolution)
    same = r.frame.units == doc.get("units") and all(
        np.allclose(getattr(r.frame, k), fr[k], atol=2e-6) for k in ("up", "front", "left")
        if k in fr)
    if not same:
        r = process(ip, up=axis(fr["up"]) if "up" in fr else None,
                    front=axis(fr["front"]) if "front" in fr else None,
                    units=doc.get("units"), resolution=resolution)
    return replace(structure_of(r), doc=doc)


def read_structure(folder) -> BodyStructure:
    """The structure of an ``o3dbody run`` output folder.

    Parameters
    ----------
    folder : path
        A folder with a body.json (and, from o3dbody 0.x on, structure.npz).

    Returns
    -------
    BodyStructure

    Raises
    ------
    ReadError
        Not an output folder, no sweep surface, or a damaged structure file.
    """
    from ..io.bundle import read_doc

    folder = Path(folder)
    doc = read_doc(folder)
    if "sweep" not in doc:
        raise ReadError(f"'{folder}' has no sweep surface "
                        f"({(doc.get('missing') or {}).get('sweep', 'none was built')}); "
                        "nothing to edit or morph")
    name = (doc.get("files") or {}).get("structure", STRUCTURE_FILE)
    p = folder / name
    if not p.is_file():
        return _rerun(folder, doc)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ReadError(f"cannot read '{p}': {exc.strerror or exc}") from None
    return structure_from_bytes(data, doc)
