"""Offscreen rendering (``o3dbody render``): the scene drawn on the CPU
without a display: Open3D's legacy visualiser in an EGL pbuffer (Mesa's
software rasteriser, surfaceless platform), falling back to the Filament
``OffscreenRenderer``. Joints and bones inside the body are shown through it
("x-ray"): the body and the skeleton are drawn in two passes and composited
by depth."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

import numpy as np

from ..errors import OutputError, RenderError
from .camera import camera, pinhole, pixel_point_size
from .scene import BACKGROUND, LAYERS, VIEWS, Scene, o3d_module

__all__ = ["render_image", "write_png", "quiet_native", "native_hint"]

#: Layers drawn in the second (x-ray) pass of :func:`render_image`.
_OVERLAY = ("landmarks", "joints", "bones")


#: How much of a hidden skeleton pixel shows through the body.
_XRAY = 0.6


@contextlib.contextmanager
def quiet_native(box: list):
    """Silence the C libraries' own stderr/stdout chatter (Mesa, GLFW,
    Open3D's logger) and keep it in ``box`` for error messages."""
    o3d = o3d_module()
    level = o3d.utility.get_verbosity_level()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    for s in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            s.flush()
    saved = {}
    tmp = tempfile.TemporaryFile()
    try:
        for fd in (1, 2):
            try:
                saved[fd] = os.dup(fd)
                os.dup2(tmp.fileno(), fd)
            except OSError:
                pass
        yield box
    finally:
        for fd, dup in saved.items():
            os.dup2(dup, fd)
            os.close(dup)
        tmp.seek(0)
        box.append(tmp.read().decode(errors="replace"))
        tmp.close()
        o3d.utility.set_verbosity_level(level)


def native_hint(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    keep = [ln for ln in lines if ("MESA" in ln or "EGL" in ln or "GLX" in ln
                                   or "vulkan" in ln.lower()) and "XDG_RUNTIME_DIR" not in ln]
    text = (keep or ["no OpenGL/EGL context could be made"])[0]
    return text if len(text) <= 110 else text[:107] + "..."


def _render_setup_env():
    # Mesa's EGL picks its platform when the context is made (not at import):
    # without a display the only one that works is 'surfaceless'.
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("EGL_PLATFORM", "surfaceless")


def _composite(base, base_depth, over, over_depth) -> np.ndarray:
    """Skeleton pass over body pass: in front -> as is, hidden -> blended."""
    out = base.copy()
    mask = over_depth > 0
    front = mask & ((base_depth <= 0) | (over_depth <= base_depth * (1 + 1e-4)))
    behind = mask & ~front
    out[front] = over[front]
    out[behind] = (1 - _XRAY) * base[behind] + _XRAY * over[behind]
    return out


def _render_legacy(scene, passes, intr, ext, width, height, point_size):
    """Open3D's legacy visualiser with an invisible window: EGL pbuffer
    offscreen (0.20) or a hidden GLFW window where a display exists."""
    o3d = o3d_module()
    log: list[str] = []
    with quiet_native(log):
        vis = o3d.visualization.Visualizer()
        ok = vis.create_window(window_name="o3dbody", width=width, height=height, visible=False)
    if not ok:
        raise RenderError("legacy: " + native_hint("".join(log)))
    try:
        with quiet_native(log):
            opt = vis.get_render_option()
            opt.background_color = np.asarray(BACKGROUND)
            opt.point_size = point_size
            opt.mesh_show_back_face = True
            opt.light_on = True
            out = []
            params = pinhole(intr, ext, width, height)
            for geoms in passes:
                vis.clear_geometries()
                for g in geoms:
                    vis.add_geometry(g, reset_bounding_box=True)
                vis.get_view_control().convert_from_pinhole_camera_parameters(
                    params, allow_arbitrary=True)
                vis.poll_events()
                vis.update_renderer()
                col = np.asarray(vis.capture_screen_float_buffer(do_render=True), np.float32)
                dep = np.asarray(vis.capture_depth_float_buffer(do_render=True), np.float32)
                out.append((col[..., :3].copy(), dep.copy()))
            vis.clear_geometries()
    finally:
        with quiet_native(log):
            vis.destroy_window()
    if out and out[0][0].shape[:2] != (height, width):
        raise RenderError(f"legacy: framebuffer is {out[0][0].shape[1]}x{out[0][0].shape[0]}, "
                          f"not {width}x{height}")
    return out


def _render_filament(scene, passes, intr, ext, width, height, point_size):
    """Filament OffscreenRenderer (EGL in 0.19, Vulkan in 0.20)."""
    o3d = o3d_module()
    rendering = o3d.visualization.rendering
    log: list[str] = []
    try:
        with quiet_native(log):
            ren = rendering.OffscreenRenderer(width, height)
    except Exception as exc:  # RuntimeError: no EGL / no Vulkan
        raise RenderError("filament: " + (str(exc).splitlines() or [""])[0]) from None
    out = []
    with quiet_native(log):
        ren.scene.set_background(list(BACKGROUND) + [1.0])
        # the sun shines from behind the camera and a little from above
        sun = np.asarray(ext[2, :3]) + 0.5 * np.asarray(ext[1, :3])
        ren.scene.scene.set_sun_light(list(sun / np.linalg.norm(sun)), [1, 1, 1], 60000)
        ren.scene.scene.enable_sun_light(True)
        for geoms in passes:
            ren.scene.clear_geometry()
            for i, g in enumerate(geoms):
                m = rendering.MaterialRecord()
                if isinstance(g, o3d.geometry.LineSet):
                    m.shader = "unlitLine"
                    m.line_width = 1.5
                elif isinstance(g, o3d.geometry.PointCloud):
                    m.shader = "defaultLit" if g.has_normals() else "defaultUnlit"
                    m.point_size = point_size
                else:
                    m.shader = "defaultLit"
                ren.scene.add_geometry(f"g{i}", g, m)
            ren.setup_camera(intr, ext, width, height)
            col = np.asarray(ren.render_to_image()).astype(np.float32) / 255.0
            dep = np.asarray(ren.render_to_depth_image(z_in_view_space=True), np.float32)
            dep = np.where(np.isfinite(dep), dep, 0.0)
            col = col[..., :3].copy()
            col[dep <= 0] = BACKGROUND  # tone mapping tints the background
            out.append((col, dep))
    del ren
    return out


def render_image(scene: Scene, *, width: int = 1024, height: int = 1280, view: str = "front",
                 layers=None, xray: bool = True, backend: str = "auto") -> np.ndarray:
    """Draw the scene offscreen, without a display.

    Parameters
    ----------
    scene : Scene
    width, height : int
        Image size in pixels.
    view : {'front', 'side', 'back', 'top'}
    layers : sequence of str or None
        Layer names to draw (None: the layers visible at start).
    xray : bool
        Show joints and bones through the body (two passes composited by
        depth) instead of hiding them inside it.
    backend : {'auto', 'legacy', 'filament'}
        'auto' tries the legacy visualiser (EGL) first, then Filament; the
        environment variable ``O3DBODY_RENDER_BACKEND`` overrides 'auto'.
        (Once Filament has run in a process, the legacy visualiser cannot
        make a context there any more.)

    Returns
    -------
    (height, width, 3) uint8 array

    Raises
    ------
    RenderError
        No way to render here (no EGL/OpenGL driver), or the image came out
        blank although there was something to draw.
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    names = [n for n in (layers if layers is not None else
                         [lay.name for lay in scene.layers if lay.visible]) if n in LAYERS]
    shown = [n for n in names if not scene.layer(n).empty]
    if names and not shown:
        raise RenderError(f"nothing to draw: layer(s) {', '.join(names)} are empty for this body; "
                          f"available: {', '.join(scene.available) or 'none'}")
    width, height = int(width), int(height)
    intr, ext = camera(scene, view, width, height, layers=shown or None)
    if xray:
        base = [g for n in shown if n not in _OVERLAY for g in scene.layer(n).geometries]
        over = [g for n in shown if n in _OVERLAY for g in scene.layer(n).geometries]
        passes = [p for p in (base, over) if p] or [[]]
    else:
        passes = [[g for n in shown for g in scene.layer(n).geometries]]
    point_size = pixel_point_size(scene, intr, ext, shown)
    _render_setup_env()
    backends = {"legacy": _render_legacy, "filament": _render_filament}
    if backend == "auto":
        backend = os.environ.get("O3DBODY_RENDER_BACKEND", "auto").strip().lower() or "auto"
    if backend not in ("auto", *backends):
        raise ValueError(f"backend must be auto, legacy or filament, got {backend!r}")
    order = ["legacy", "filament"] if backend == "auto" else [backend]
    errors = []
    for b in order:
        try:
            images = backends[b](scene, passes, intr, ext, width, height, point_size)
            break
        except RenderError as exc:
            errors.append(str(exc))
    else:
        raise RenderError("cannot render offscreen (" + "; ".join(errors) + "); install Mesa's "
                          "EGL/OpenGL drivers (Debian: apt-get install libegl1 libegl-mesa0 "
                          "libgl1-mesa-dri, or run tools/bootstrap.sh)")
    if len(images) == 2:
        img = _composite(images[0][0], images[0][1], images[1][0], images[1][1])
    else:
        img = images[0][0]
    img = np.clip(np.rint(img * 255), 0, 255).astype(np.uint8)
    if shown and not (img != np.round(np.asarray(BACKGROUND) * 255).astype(np.uint8)).any():
        raise RenderError("offscreen rendering produced a blank image (broken OpenGL driver?); "
                          "try LIBGL_ALWAYS_SOFTWARE=1")
    return img


def write_png(image: np.ndarray, path) -> None:
    """Write an (H, W, 3) uint8 array as PNG to ``path`` (the caller makes
    it atomic)."""
    o3d = o3d_module()
    img = o3d.geometry.Image(np.ascontiguousarray(image, np.uint8))
    if not o3d.io.write_image(str(path), img):
        raise OutputError(f"cannot write PNG '{path}'")
