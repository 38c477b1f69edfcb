"""The viewer's camera: a pinhole looking at a scene's layers from a preset
direction, the whole subject in the picture."""

from __future__ import annotations

import numpy as np

from .scene import FOV_DEG, LAYERS, VIEWS, Scene, o3d_module

__all__ = ["camera", "pinhole", "pixel_point_size"]


def _view_axes(scene: Scene, view: str):
    """(forward, image-up) of a view preset; forward points from the camera
    into the scene."""
    if view == "front":     # facing the subject: its left on the image's right
        return -scene.front, scene.up
    if view == "back":
        return scene.front, scene.up
    if view == "side":      # from the subject's left
        return -scene.left, scene.up
    if view == "top":       # from above, the subject's front at the image top
        return -scene.up, scene.front
    raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")


def _scene_points(scene: Scene, names) -> np.ndarray:
    pts = []
    for name in names:
        for g in scene.layer(name).geometries:
            a = np.asarray(g.vertices if hasattr(g, "vertices") else g.points)
            if len(a):
                pts.append(a[:: max(1, len(a) // 20000)])
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def _fit_layers(scene: Scene, layers) -> list:
    """Layers the camera frames: the body, not the raw scan's floor and stray
    outliers (the raw layer is framed only when nothing else is there)."""
    avail = [n for n in (layers or scene.available or LAYERS)]
    if not scene.layer("clean").empty:
        return ["clean"] + [n for n in avail if n not in ("raw", "clean")]
    body = [n for n in avail if n != "raw" and not scene.layer(n).empty]
    return body or avail


def camera(scene: Scene, view: str = "front", width: int = 1024, height: int = 1280,
           layers=None, fov_deg: float = FOV_DEG):
    """Pinhole camera looking at the shown layers from a preset direction,
    the whole subject in the picture.

    Returns
    -------
    intrinsic : (3, 3) float64 array
    extrinsic : (4, 4) float64 array
        World (input frame) to camera: x right, y down, z forward (Open3D's
        convention).
    """
    fwd, img_up = _view_axes(scene, view)
    fwd = fwd / np.linalg.norm(fwd)
    img_up = img_up - fwd * (img_up @ fwd)
    img_up /= np.linalg.norm(img_up)
    right = np.cross(fwd, img_up)
    rot = np.stack([right, -img_up, fwd])
    pts = _scene_points(scene, _fit_layers(scene, layers))
    if len(pts) == 0:
        pts = np.array([scene.centre - scene.height / 2 * scene.up,
                        scene.centre + scene.height / 2 * scene.up])
    q = pts @ rot.T
    lo, hi = np.percentile(q, 0.05, axis=0), np.percentile(q, 99.95, axis=0)
    half = np.maximum((hi - lo) / 2, 1e-9)
    look = ((lo + hi) / 2) @ rot  # back to world coordinates
    fy = (height / 2) / np.tan(np.radians(fov_deg) / 2)
    tan_x, tan_y = (width / 2) / fy, (height / 2) / fy
    dist = half[2] + 1.08 * max(half[0] / tan_x, half[1] / tan_y)
    eye = look - fwd * dist
    ext = np.eye(4)
    ext[:3, :3] = rot
    ext[:3, 3] = -rot @ eye
    intr = np.array([[fy, 0, width / 2 - 0.5], [0, fy, height / 2 - 0.5], [0, 0, 1]])
    return intr, ext


def pinhole(intr, ext, width, height):
    o3d = o3d_module()
    p = o3d.camera.PinholeCameraParameters()
    p.intrinsic = o3d.camera.PinholeCameraIntrinsic(int(width), int(height), intr)
    p.extrinsic = ext
    return p


def pixel_point_size(scene: Scene, intr, ext, names) -> float:
    """Point size in pixels so the cleaned/raw points close into a surface."""
    o3d = o3d_module()
    for name in ("clean", "raw"):
        if name not in names:
            continue
        for g in scene.layer(name).geometries:
            if isinstance(g, o3d.geometry.PointCloud) and len(g.points) > 10:
                sub = g if len(g.points) <= 60000 else g.uniform_down_sample(len(g.points) // 60000 + 1)
                spacing = float(np.median(np.asarray(sub.compute_nearest_neighbor_distance())))
                spacing *= np.sqrt(len(sub.points) / len(g.points))  # back to full density
                depth = float((ext[:3, :3] @ scene.centre + ext[:3, 3])[2])
                px = spacing * intr[1, 1] / max(depth, 1e-9)
                return float(np.clip(1.7 * px, 1.0, 12.0))
    return 3.0
