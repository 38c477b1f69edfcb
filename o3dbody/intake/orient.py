"""Orient stage: find the subject's up, front and left, and the input's units.

Cues, strongest first:

- the floor normal when the scan shows a floor (up line and sign);
- mirror symmetry: a standing body is left/right symmetric, so the normal
  of its best symmetry plane is the left-right line (for a symmetric
  distribution it is an eigenvector of the covariance: try the three
  principal axes, then refine);
- height: in the sagittal plane the body is much longer than it is deep, so
  up is that plane's long axis;
- head/feet asymmetry: the lowest slab (two feet) covers far more area than
  the highest (the crown), so up points to the small end;
- feet point forward: toes reach further ahead of the ankles than heels
  reach behind them.

``left = up x front`` (the paper's X = Y x Z). Units come from the stature:
0.45-2.6 in m, 45-260 in cm, 450-2600 in mm (disjoint, never ambiguous).

Confidence (``Frame.confidence``, each in [0, 1]): up 0.99 from a floor,
else the head/feet area contrast (log ratio / 0.4); front the toe/heel
reach difference (/ 3 % of the height); units how central the stature is in
its range; 1.0 for overrides.

Overrides: ``up``/``front`` are used exactly (the other is detected in the
plane perpendicular to it); parallel ones are refused (FrameError);
``units`` is used unless it makes the body shorter than 0.2 m or taller
than 3 m (FrameError naming the units the size suggests).

Refusals (NotHumanError): a body longer across the floor than upwards when
up comes from a floor or an override ("lies down"); without a floor a lying
body is indistinguishable from a standing one in a rotated frame and is
oriented along its length. A shape much wider or deeper than tall, or no two
separate legs in the lower third (a partial scan, an object).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..errors import FrameError, NotHumanError
from ..frame import METRES_PER_UNIT, Frame, axis_vector
from ..geometry.graphs import cluster_labels
from ..geometry.vectors import rotate, unit
from .clean import CleanCloud

__all__ = ["UNIT_RANGES", "OVERRIDE_STATURE", "symmetry_error", "detect_units", "detect_frame",
           "check_standing_human", "feet_in_view", "FEET_MIN"]

#: The ends' log area ratio below which the up sign asks the head
#: (:func:`_head_decides`).
UP_SIGN_SURE = 0.4
#: The neck's lean (:func:`_neck_sign`): its centre band (half-width, of
#: the height) and the offset (of the height) that counts as a sure cue.
NECK_LEAN_BAND, NECK_LEAN_SCALE = 0.04, 0.01
#: The face (:func:`_face_sign`): a section's protrusion of fewer points
#: than this is stray points off the surface (a depth camera's outliers
#: behind the head: 3-5 points, 2-8 mm wide), not a nose (6-25 points).
FACE_MIN_POINTS = 6
#: Two mirror planes whose errors are within this factor are a tie that the
#: body's width breaks (:func:`_lateral_not_depth`).
LATERAL_TIE = 1.15
#: ... and a clear mirror whose plane's normal spans less than 1/this of
#: the other horizontal axis over the upper body is overruled by the width
#: (a person's shoulders and arms span more than their depth; a sensor that
#: saw nothing of one side spoils the left-right mirror; arms held forward
#: still span less than 2x the shoulders' width).
WIDTH_OVERRULES = 2.0
#: Feet in view: their forward reach beyond the shins (the front cue's
#: strength, a fraction of the height) is at least this (whole bodies
#: 0.12-0.16, legs cut off below the knee under 0.06).
FEET_MIN = 0.08

#: Plausible statures per unit: a small child (0.5 m) to a very tall adult
#: (2.6 m). Disjoint by a factor > 10, so never ambiguous.
UNIT_RANGES = {"m": (0.45, 2.6), "cm": (45.0, 260.0), "mm": (450.0, 2600.0)}
#: Statures (m) an explicit ``--units`` may give; beyond them the override
#: contradicts the data and is refused.
OVERRIDE_STATURE = (0.2, 3.0)


def _subsample(points: np.ndarray, n: int) -> np.ndarray:
    step = max(1, len(points) // n)
    return points[::step]


def symmetry_error(points: np.ndarray, tree: cKDTree, normal: np.ndarray,
                   bound: float = np.inf) -> float:
    """Mean distance between the points mirrored across the plane through
    their centroid with this normal and the original points.

    Parameters
    ----------
    points : (K, 3) float array
        Points to mirror (a subsample is enough).
    tree : cKDTree
        Tree over the full cloud.
    normal : (3,) float array
    bound : float
        Distances are clipped at this (the tree search stops there: a
        mirrored point far off the surface costs a long search and says no
        more than "far").
    """
    c = points.mean(axis=0)
    d = (points - c) @ normal
    mirrored = points - 2.0 * d[:, None] * normal
    dist, _ = tree.query(mirrored, distance_upper_bound=bound)
    np.minimum(dist, bound, out=dist)
    # Trimmed: noise and a raised hand should not decide it.
    return float(np.mean(np.sort(dist)[: int(0.9 * len(dist))]))


def _best_lateral(points, tree, candidates, fixed_up=None, bound=np.inf):
    """Pick the symmetry normal among candidates, then refine it locally
    (`bound`: see :func:`symmetry_error`).

    The free search (two rotation axes, no floor: meshes) mirrors 1500
    points, the search about a known up (where the front comes from) 3000.
    """
    sub = _subsample(points, 1500 if fixed_up is None else 3000)
    errs = [symmetry_error(sub, tree, c, bound) for c in candidates]
    best = unit(candidates[int(np.argmin(errs))])
    err = min(errs)
    for step in (8.0, 4.0, 2.0, 1.0, 0.5):
        improved = True
        while improved:
            improved = False
            if fixed_up is not None:
                axes = [fixed_up]
            else:
                a1 = unit(np.cross(best, [1.0, 0, 0] if abs(best[0]) < 0.9 else [0, 1.0, 0]))
                axes = [a1, np.cross(best, a1)]
            for ax in axes:
                for s in (step, -step):
                    cand = unit(rotate(best, ax, s))
                    e = symmetry_error(sub, tree, cand, bound)
                    if e < err - 1e-12:
                        best, err, improved = cand, e, True
    return best, err, sorted(errs)


def detect_units(height: float, units: str | None = None) -> tuple[str, float]:
    """Units from a stature measured in input units.

    Returns
    -------
    units : {'m', 'cm', 'mm'}
    confidence : float
    """
    if units is not None:
        if units not in METRES_PER_UNIT:
            raise FrameError(f"units must be one of m cm mm, got {units!r}")
        metres = height * METRES_PER_UNIT[units]
        if not OVERRIDE_STATURE[0] <= metres <= OVERRIDE_STATURE[1]:
            guess = next((u for u, (lo, hi) in UNIT_RANGES.items() if lo <= height <= hi), None)
            hint = f"; it looks like {guess} (drop --units or pass --units {guess})" if guess else ""
            raise FrameError(f"--units {units} makes the body {metres:.3g} m tall, not a person"
                             f"{hint}")
        return units, 1.0
    for u, (lo, hi) in UNIT_RANGES.items():
        if lo <= height <= hi:
            # Lower confidence near the ends of the human range.
            mid = np.sqrt(lo * hi) * 1.5
            conf = float(np.clip(1.0 - abs(np.log(height / mid)) / np.log(hi / lo), 0.5, 1.0))
            return u, conf
    raise FrameError(f"a body {height:g} units tall fits neither m, cm nor mm "
                     "(0.45-2.6 m); pass --units m|cm|mm")


def _end_area(h, planar, frac, cell):
    """Occupied area of the slab of the lowest `frac` of heights."""
    sel = h < h.min() + frac * np.ptp(h)
    cells = np.unique(np.floor(planar[sel] / cell).astype(np.int64), axis=0)
    return len(cells)


def _up_sign(points, up, cell):
    """+1 if `up` points head-wards: the crown's slab is smaller than the feet's."""
    h = points @ up
    e1 = unit(np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0]))
    planar = np.stack([points @ e1, points @ np.cross(up, e1)], axis=1)
    a_low = _end_area(h, planar, 0.04, cell)
    a_high = _end_area(-h, planar, 0.04, cell)
    score = np.log((a_low + 1) / (a_high + 1))
    return (1.0 if score >= 0 else -1.0), float(abs(score))


def _head_decides(points, up, lateral, sign, strength, link):
    """The up sign where the ends' areas hardly differ (a scan cut at the
    thighs ends in two open rings, much like a head): the end that shows a
    head on a neck between shoulders is the top, when only one does.

    Parameters
    ----------
    points : (K, 3) float array
    up, lateral : (3,) float arrays, unit
    sign : float, +-1, from :func:`_up_sign`
    strength : float, its log area ratio
    link : float, the cloud's link scale

    Returns
    -------
    float, +-1
    """
    if strength >= UP_SIGN_SURE:
        return sign
    depth = np.cross(lateral, up)
    shows = [_head_and_shoulders(np.c_[points @ lateral, points @ (k * up), points @ depth], link)
             for k in (sign, -sign)]
    return -sign if shows[1] and not shows[0] else sign


def _front_sign(points, up, depth, lateral):
    """+1 if `depth` is the way the subject faces: toes point forward."""
    h = points @ up
    h0, H = h.min(), np.ptp(h)
    lat = points @ lateral
    mid = np.median(lat)
    score = 0.0
    for side in (lat < mid, lat >= mid):
        foot = side & (h < h0 + 0.05 * H)
        shin = side & (h > h0 + 0.09 * H) & (h < h0 + 0.14 * H)
        if foot.sum() < 10 or shin.sum() < 10:
            continue
        axis = np.median(points[shin] @ depth)
        z = points[foot] @ depth
        ahead = np.percentile(z, 99) - axis
        behind = axis - np.percentile(z, 1)
        score += (ahead - behind) / H
    return (1.0 if score >= 0 else -1.0), float(abs(score))


def _top_widths(h, x, voxel, reach):
    """Widths (extent in ``x``) of the horizontal sections one voxel apart
    from 6 voxels under the top down to ``reach`` under it (NaN where a
    section holds 20 points or fewer).

    Returns
    -------
    levels, widths : (L,) float arrays
    """
    top = h.max()
    levels = np.arange(top - 6 * voxel, top - reach, -voxel)
    widths = np.full(len(levels), np.nan)
    for i, y in enumerate(levels):
        sel = np.abs(h - y) < voxel
        if sel.sum() > 20:
            widths[i] = np.ptp(x[sel])
    return levels, widths


def _face_sign(points, up, depth, lateral, voxel):
    """+1 if `depth` is the way the subject faces, from the head: the nose is
    the narrowest protrusion of the head's horizontal sections (within two
    voxels of their front, it is a few centimetres wide), the back of the
    head is wide at every level. Read between the crown and the neck (the
    narrowest section in the top 30 %). For bodies whose feet are out of
    view; a hair bun or a ponytail can fool it."""
    h = points @ up
    x_all, z_all = points @ lateral, points @ depth
    levels, widths = _top_widths(h, x_all, voxel, min(0.3 * np.ptp(h), 100 * voxel))
    if not np.isfinite(widths).any():
        return 1.0, 0.0
    i_neck = int(np.nanargmin(widths))
    narrow = {1: np.inf, -1: np.inf}
    for y in levels[:max(i_neck - 6, 1)]:
        sel = np.abs(h - y) < voxel
        if sel.sum() < 30:
            continue
        z, x = z_all[sel], x_all[sel]
        zc = np.median(z)
        for sgn in (1, -1):
            e = np.percentile(sgn * (z - zc), 99.5)
            near = sgn * (z - zc) > e - 2 * voxel
            if near.sum() >= FACE_MIN_POINTS:
                narrow[sgn] = min(narrow[sgn],
                                  np.percentile(x[near], 95) - np.percentile(x[near], 5))
    if not (np.isfinite(narrow[1]) and np.isfinite(narrow[-1])):
        return 1.0, 0.0
    score = float(np.log(max(narrow[-1], voxel) / max(narrow[1], voxel)))
    return (1.0 if score >= 0 else -1.0), abs(score)


def _neck_sign(points, up, depth, lateral, voxel):
    """+1 if `depth` is the way the subject faces, from the neck: it leans
    forward out of the shoulders, so the middle (in depth) of the centre
    band of the sections a little below its narrowest lies behind the
    neck's own (MakeHuman: 1.4-5.4 cm over 29 bodies, 4 cm below). A hair
    bun sits above it. For bodies whose feet are out of view.

    Returns
    -------
    sign : float, +-1
    strength : float, the offset over NECK_LEAN_SCALE of the height
    """
    h = points @ up
    H = np.ptp(h)
    x_all, z_all = points @ lateral, points @ depth
    levels, widths = _top_widths(h, x_all, voxel, 0.3 * H)
    if not np.isfinite(widths).any():
        return 1.0, 0.0
    y_neck = levels[int(np.nanargmin(widths))]
    near = np.abs(h - y_neck) < 2 * voxel
    if near.sum() < 10:
        return 1.0, 0.0
    xc = float(np.median(x_all[near]))
    band = np.abs(x_all - xc) < NECK_LEAN_BAND * H

    def middle(lo, hi):
        sel = band & (h > y_neck - hi * H) & (h < y_neck - lo * H)
        if sel.sum() < 10:
            return None
        z = z_all[sel]
        return 0.5 * (np.percentile(z, 1) + np.percentile(z, 99))

    at, below = middle(-0.005, 0.005), middle(0.015, 0.025)
    if at is None or below is None:
        return 1.0, 0.0
    score = (at - below) / H
    return (1.0 if score >= 0 else -1.0), abs(score) / NECK_LEAN_SCALE


def feet_in_view(internal: np.ndarray) -> bool:
    """Whether the lowest part of a body (internal frame) is its feet, which
    reach forward well beyond their shins (not legs cut off by a camera's
    field of view)."""
    s, strength = _front_sign(internal, np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]),
                              np.array([1.0, 0.0, 0.0]))
    return bool(s > 0 and strength >= FEET_MIN)


def _two_legs(internal: np.ndarray, link: float) -> bool:
    """Two legs: somewhere between 8 % and 35 % of the height the section
    is two separate loops of similar size (internal frame, Y up)."""
    y = internal[:, 1]
    y0, height = y.min(), np.ptp(y)
    for f in np.linspace(0.08, 0.35, 10):
        sel = np.abs(y - (y0 + f * height)) < 1.5 * link
        if sel.sum() < 20:
            continue
        if _two_loops(internal[sel][:, [0, 2]], link):
            return True
    return False


def _two_loops(section: np.ndarray, link: float) -> bool:
    """A horizontal section ((M, 2) points) in two separate loops of similar
    size (the second at least 0.4 of the first's points): two legs."""
    lab = cluster_labels(np.c_[section, np.zeros(len(section))], 4.0 * link)
    sizes = np.sort(np.bincount(lab))[::-1]
    return bool(len(sizes) >= 2 and sizes[1] > 0.4 * sizes[0])


def _head_and_shoulders(internal: np.ndarray, link: float) -> bool:
    """A head on a neck between shoulders: in the top 35 % of the height a
    section (the neck) narrower than 0.6 of the widest one below it (the
    shoulders, or the arms) under a wider one above it (the head), the neck
    in one loop: upside down, a depth camera's cut shins over the knees
    look the same by width (the shins apart, wider than the knees), but in
    two loops."""
    y, x = internal[:, 1], internal[:, 0]
    top, H = y.max(), np.ptp(y)
    fr = np.arange(0.02, 0.35, 0.01)
    w = np.full(len(fr), np.nan)
    for i, f in enumerate(fr):
        sel = np.abs(y - (top - f * H)) < 1.5 * link
        if sel.sum() >= 10:
            w[i] = np.ptp(x[sel])
    neck_zone = (fr >= 0.08) & (fr <= 0.25) & np.isfinite(w)
    if not neck_zone.any():
        return False
    i = int(np.flatnonzero(neck_zone)[np.argmin(w[neck_zone])])
    head, below = np.nanmax(w[:i + 1]), np.nanmax(w[i:])
    if not (w[i] < 0.6 * below and head > 1.15 * w[i]):
        return False
    sel = np.abs(y - (top - fr[i] * H)) < 1.5 * link
    return not _two_loops(internal[sel][:, [0, 2]], link)


def check_standing_human(internal: np.ndarray, voxel_m: float,
                         link_m: float | None = None) -> None:
    """Refuse what is not one standing human, in the internal frame: it is
    taller than deep and shows two legs in the lower third or, where the
    legs are out of view or touch, a head on a neck between shoulders.

    Parameters
    ----------
    internal : (K, 3) float array
        Cleaned points, paper frame, metres.
    voxel_m : float
        Working voxel size in metres.
    link_m : float, optional
        The cloud's link scale in metres when already measured (max(voxel,
        median distance to the 4th neighbour / 1.2)); measured if absent.

    Raises
    ------
    NotHumanError
    """
    x, y, z = internal.T
    height = np.ptp(y)
    width, depth = np.ptp(x), np.ptp(z)
    if height < 2.0 * depth or height < 0.9 * width * 0.75:
        raise NotHumanError(f"the object is {height:.2f} x {width:.2f} x {depth:.2f} m "
                            "(height x width x depth), not shaped like a standing person "
                            "(a partial scan, or an object?); give a whole-body scan of one "
                            "standing person")
    # Legs: somewhere between 8% and 35% of the height the section is two
    # separate loops of similar size.

    # Sparse scans: slabs and links scale with the point spacing.
    if link_m is None:
        dist, _ = cKDTree(internal).query(internal[:: max(1, len(internal) // 5000)], k=5)
        link_m = max(voxel_m, float(np.median(dist[:, 4])) / 1.2)
    if _two_legs(internal, link_m) or _head_and_shoulders(internal, link_m):
        return
    raise NotHumanError("neither two legs in the lower third nor a head on shoulders at the top: "
                        "not shaped like a standing person (an object, or a scan of part of a "
                        "body?); give a scan of one standing person")


def detect_frame(clean: CleanCloud, up: str | None = None, front: str | None = None,
                 units: str | None = None, basis: np.ndarray | None = None) -> Frame:
    """Find the subject's frame and the input's units.

    Parameters
    ----------
    clean : CleanCloud
        Output of :func:`o3dbody.intake.clean.clean_cloud`.
    up, front : {'x', '-x', 'y', '-y', 'z', '-z'} or None
        Overrides; None detects.
    units : {'m', 'cm', 'mm'} or None
        Override; None detects from the stature.
    basis : (3, 3) float array, optional
        The rotation from the input's coordinates to those of ``clean``
        (:mod:`o3dbody.intake.canonical`): the overrides name input axes.

    Returns
    -------
    Frame

    Raises
    ------
    FrameError
        Inconsistent overrides, or units that fit no human size.
    NotHumanError
        A body lying on the floor.
    """
    pts = clean.points
    tree = clean.tree if clean.tree is not None else cKDTree(pts)
    # Symmetry errors that matter are a fraction of the spacing; beyond a
    # few centimetres a candidate plane is simply wrong.
    bound = 4.0 * clean.link
    conf: dict[str, float] = {}
    c = pts.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((pts - c).T))
    evecs = evecs.T[::-1]  # largest variance first

    turn = np.eye(3) if basis is None else np.asarray(basis, np.float64)
    up_v = turn @ axis_vector(up) if up else None
    front_v = turn @ axis_vector(front) if front else None
    if up_v is not None and front_v is not None and abs(up_v @ front_v) > 1e-9:
        raise FrameError(f"--up {up} and --front {front} are not perpendicular; "
                         "give two different axes")
    floor_n = clean.floor_plane[:3] if clean.floor_plane is not None else None
    up_from_floor = False
    lateral = None  # symmetry normal, once found perpendicular to up

    if up_v is None and front_v is not None:
        # Lateral and up both lie in the plane perpendicular to front.
        lateral, _, _ = _best_lateral(pts, tree, _perp_candidates(pts, front_v), front_v, bound)
        up_v = unit(np.cross(front_v, lateral))
        s, strength = _up_sign(pts, up_v, 4 * clean.voxel)
        s = _head_decides(pts, up_v, lateral, s, strength, clean.link)
        up_v = up_v * s
        conf["up"] = float(np.clip(strength / 0.4, 0, 1))
    elif up_v is None and floor_n is not None:
        up_v = unit(floor_n)
        up_from_floor = True
        conf["up"] = 0.99
    elif up_v is None:
        lateral, _, _ = _best_lateral(pts, tree, list(evecs), bound=bound)
        # Up: the long axis of the sagittal plane.
        proj = (pts - c) - np.outer((pts - c) @ lateral, lateral)
        w, v = np.linalg.eigh(np.cov(proj.T))
        up_v = unit(v[:, -1])
        s, strength = _up_sign(pts, up_v, 4 * clean.voxel)
        s = _head_decides(pts, up_v, lateral, s, strength, clean.link)
        up_v = up_v * s
        conf["up"] = float(np.clip(strength / 0.4, 0, 1))
    else:
        conf["up"] = 1.0

    h = (pts - c) @ up_v
    horiz = (pts - c) - np.outer(h, up_v)
    if np.ptp(h) < 0.6 * np.linalg.norm(np.ptp(horiz, axis=0)):
        if up is not None or up_from_floor:
            raise NotHumanError("the body lies down (it is longer across the floor than "
                                "upwards); o3dbody needs a standing subject, or pass --up "
                                "along the body")
        raise NotHumanError("the object is not elongated like a standing body (a partial scan, "
                            "or not a person?); give a whole-body scan of one standing person")

    if front_v is None:
        if lateral is None:
            lateral, _, _ = _best_lateral(pts, tree, _perp_candidates(pts, up_v), up_v, bound)
        lateral = _lateral_not_depth(pts, tree, lateral, up_v, bound)
        # (Found with up: up lies in its plane, and the free search has
        # already refined it about every axis in that plane, up included.)
        depth = unit(np.cross(lateral, up_v))
        s, strength = _front_sign(pts, up_v, depth, lateral)
        conf["front"] = float(np.clip(strength / 0.03, 0, 1))
        if strength < FEET_MIN:
            # No feet in view (legs cut off by the camera): the neck's lean
            # and the face (the nose) vote, each by its strength.
            s1, w1 = _neck_sign(pts, up_v, depth, lateral, clean.voxel)
            s2, w2 = _face_sign(pts, up_v, depth, lateral, clean.voxel)
            vote = s1 * w1 + s2 * w2 / 0.6
            s, strength = (1.0 if vote >= 0 else -1.0), abs(vote)
            conf["front"] = float(np.clip(strength, 0, 1))
        front_v = depth * s
    else:
        conf["front"] = 1.0
    if abs(front_v @ up_v) > 1e-6:
        front_v = unit(front_v - (front_v @ up_v) * up_v)
    left_v = np.cross(up_v, front_v)

    if floor_n is not None and abs(up_v @ unit(floor_n)) > 0.9:
        # Soles stand on the floor (and are never seen): measure from it.
        on_floor = -clean.floor_plane[3] * clean.floor_plane[:3]
        origin = c - ((c - on_floor) @ up_v) * up_v
    else:
        origin = c - (c @ up_v - (pts @ up_v).min()) * up_v
    height = float(((pts - origin) @ up_v).max())
    u, uconf = detect_units(abs(height), units)
    conf["units"] = uconf
    return Frame(up=up_v, front=front_v, left=left_v, units=u, origin=origin, confidence=conf)


def _lateral_not_depth(pts, tree, lateral, up, bound):
    """The symmetry normal, or the depth axis where the two mirror the body
    almost equally well (a slim body with its arms out in the coronal plane
    mirrors front to back nearly as well as left to right once the trim
    drops the face and feet): then the body's width decides, as a person's
    shoulders and arms span more than their depth.

    Parameters
    ----------
    pts : (K, 3) float array
    tree : cKDTree over them
    lateral, up : (3,) float arrays, unit
    bound : float, see :func:`symmetry_error`

    Returns
    -------
    (3,) float array, unit, perpendicular to ``up``
    """
    lateral = unit(lateral - (lateral @ up) * up)
    depth = unit(np.cross(lateral, up))
    sub = _subsample(pts, 3000)
    e_lat = symmetry_error(sub, tree, lateral, bound)
    e_dep = symmetry_error(sub, tree, depth, bound)
    h = (pts - pts.mean(axis=0)) @ up
    upper = pts[h > np.median(h)]
    span = lambda a: float(np.ptp(np.percentile(upper @ a, [2.0, 98.0])))  # noqa: E731
    if e_dep > LATERAL_TIE * e_lat:
        # a clear mirror, unless the body is far deeper than wide across it
        # (a dead sensor's missing side spoils the left-right mirror)
        return depth if span(depth) > WIDTH_OVERRULES * span(lateral) else lateral
    return depth if span(depth) > span(lateral) else lateral


def _perp_candidates(pts, axis):
    """Principal directions of the cloud within the plane perpendicular to axis."""
    c = pts.mean(axis=0)
    q = (pts - c) - np.outer((pts - c) @ axis, axis)
    w, v = np.linalg.eigh(np.cov(q.T))
    cands = [v[:, i] for i in range(3) if abs(v[:, i] @ axis) < 0.5]
    return [unit(x - (x @ axis) * axis) for x in cands]
