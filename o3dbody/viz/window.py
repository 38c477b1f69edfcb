"""The interactive viewer (``o3dbody view``): the scene's layers in the
Open3D visualiser, keys 1..7 toggling them (:data:`o3dbody.viz.scene.KEYS`);
it refuses, with :class:`o3dbody.errors.RenderError`, where no display
exists."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from ..errors import RenderError
from .camera import camera, pinhole, pixel_point_size
from .offscreen import native_hint, quiet_native
from .scene import BACKGROUND, KEYS, LAYERS, VIEWS, Scene, o3d_module

__all__ = ["display_problem", "check_display", "key_map_text", "show"]


def display_problem() -> str | None:
    """Why no window can be opened here, or None when a display is there."""
    disp = os.environ.get("DISPLAY", "")
    way = os.environ.get("WAYLAND_DISPLAY", "")
    if not disp and not way:
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    if disp:
        ok = _x11_reachable(disp)
        if ok or ok is None:
            return None
        if not way:
            return f"cannot connect to X display '{disp}'"
    sock = Path(way) if way.startswith("/") else Path(os.environ.get("XDG_RUNTIME_DIR", "/nonexistent")) / way
    if sock.exists():
        return None
    return f"no Wayland display socket '{sock}'"


def _x11_reachable(disp: str) -> bool | None:
    """True/False when libX11 can tell, None when it is not there to ask."""
    import ctypes

    try:
        lib = ctypes.CDLL("libX11.so.6")
    except OSError:
        return None
    lib.XOpenDisplay.restype = ctypes.c_void_p
    lib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    lib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    d = lib.XOpenDisplay(disp.encode())
    if not d:
        return False
    lib.XCloseDisplay(d)
    return True


def check_display() -> None:
    """Raise :class:`RenderError` (one line) when no window can be opened."""
    why = display_problem()
    if why:
        raise RenderError(f"{why}: the viewer needs a screen; render to an image instead "
                          "with 'o3dbody render INPUT --png FILE'")


def key_map_text(scene: Scene) -> str:
    """The key map printed when the viewer starts."""
    rows = ["o3dbody view: keys (press in the window)"]
    for lay in scene.layers:
        state = "n/a" if lay.empty else ("on " if lay.visible else "off")
        count = "" if lay.empty else f"  [{lay.count}]"
        rows.append(f"  {lay.key}  {state}  {lay.title}{count}")
    rows.append("  0       next view (front, side, back, top)")
    rows.append("  +/-     point size    H  Open3D's help    Q/Esc  quit")
    rows.append("  (joints lie inside the body: press 2 to hide the points and see them)")
    return "\n".join(rows)


def show(scene: Scene, *, width: int = 960, height: int = 1080, view: str = "front",
         out=None) -> None:
    """Open the interactive viewer (blocks until the window is closed).

    Raises
    ------
    RenderError
        No display, or the window cannot be created.
    """
    check_display()
    o3d = o3d_module()
    out = out or sys.stdout
    title = f"o3dbody - {Path(scene.source).name or scene.source}"
    vis = o3d.visualization.VisualizerWithKeyCallback()
    log: list[str] = []
    with quiet_native(log):
        ok = vis.create_window(window_name=title, width=width, height=height, visible=True)
    if not ok:
        raise RenderError("cannot open a window on this display (" + native_hint("".join(log))
                          + "); render to an image instead with 'o3dbody render INPUT --png FILE'")
    print(key_map_text(scene), file=out, flush=True)
    for note in scene.notes:
        print(f"  note: {note}", file=out, flush=True)
    state = {lay.name: (lay.visible and not lay.empty) for lay in scene.layers}
    for lay in scene.layers:
        if state[lay.name]:
            for g in lay.geometries:
                vis.add_geometry(g, reset_bounding_box=True)
    views = {"i": VIEWS.index(view)}

    def set_camera(v: str):
        ctr = vis.get_view_control()
        cur = ctr.convert_to_pinhole_camera_parameters()
        w, h = cur.intrinsic.width, cur.intrinsic.height
        intr, ext = camera(scene, v, w, h, layers=[n for n, on in state.items() if on] or None)
        ctr.convert_from_pinhole_camera_parameters(pinhole(intr, ext, w, h), allow_arbitrary=True)
        return intr, ext

    intr, ext = set_camera(view)
    opt = vis.get_render_option()
    opt.background_color = np.asarray(BACKGROUND)
    opt.point_size = pixel_point_size(scene, intr, ext, [n for n, on in state.items() if on] or LAYERS)
    opt.mesh_show_back_face = True

    def toggle(name):
        def cb(v):
            lay = scene.layer(name)
            if lay.empty:
                print(f"o3dbody view: {name}: not available", file=out, flush=True)
                return False
            state[name] = not state[name]
            for g in lay.geometries:
                if state[name]:
                    v.add_geometry(g, reset_bounding_box=False)
                else:
                    v.remove_geometry(g, reset_bounding_box=False)
            print(f"o3dbody view: {name} {'on' if state[name] else 'off'}", file=out, flush=True)
            return True
        return cb

    def next_view(v):
        views["i"] = (views["i"] + 1) % len(VIEWS)
        set_camera(VIEWS[views["i"]])
        print(f"o3dbody view: {VIEWS[views['i']]} view", file=out, flush=True)
        return True

    for key, name in KEYS.items():
        vis.register_key_callback(ord(key), toggle(name))
    vis.register_key_callback(ord("0"), next_view)
    try:
        vis.run()
    finally:
        vis.destroy_window()
