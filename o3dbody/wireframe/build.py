"""Parametric wire frame: key and assistant sections along the skeleton
(paper section 3.1) with the displacement/orientation constraints of
equation (1).

Layout (internal frame: X = subject's left, Y = up, Z = front, metres)
---------------------------------------------------------------------
Every body gets the same sections, in the same order (their number depends
only on the ``density`` parameter, see :func:`section_plan`), so the sweep
surface built on them has one triangle list for every body.

``torso`` + ``head`` (one tube, planes of normal ~+Y, bottom to top)
    key ``crotch`` (just above the crotch), ``pelvis``, ``waist``,
    ``chest``, ``armpit`` (plane through both armpits), clipped levels,
    ``shoulder`` (plane through both shoulder points), ``neck``, then the
    head rings up to ``head`` (the head cap's base), capped at the calvaria.
    Between the armpit and the shoulder planes the rings are *clipped* by
    the sagittal planes through the armpits (normal X, as the paper splits
    the arms from the torso): their lateral vertex is split in two, the ends
    of the front and back arcs on the clip plane. Those ends, the armpit
    ring's and the shoulder ring's lateral points form each side's opening
    loop Ln (fig. 11b).
``arm_left`` / ``arm_right`` (normals interpolated from the armhole
    plane's X to the bones through elbow and wrist)
    key ``armhole`` (Sa: parallel to Ln, a little outwards), ``elbow``,
    ``wrist``, ``hand`` (the hand cap's base), capped at the finger tip.
``leg_left`` / ``leg_right`` (normal ~-Y, top to bottom)
    key ``thigh`` (just below the crotch), ``knee``, ``ankle_top``, clipped
    levels with key ``ankle`` among them, ``sole`` (the lowest ring), capped
    under the heel. From ``ankle_top`` down the rings are clipped in front
    by a plane across the instep (normal = the foot's axis): the opening
    loop Lf where the foot joins.
``foot_left`` / ``foot_right`` (vertical planes, normal = foot axis)
    key ``instep`` (parallel to Lf, a little forwards), ``toe`` (the toe
    cap's base), capped at the toe tip.

The contours: :mod:`o3dbody.wireframe.contours`; equation (1) and the
sections' data: :mod:`o3dbody.wireframe.model`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import FeatureError
from ..geometry.vectors import X, Y, Z, cross3, plane_basis, rotvec_to_matrix, \
    slerp_dirs, unit
from ..landmarks.model import SIDES
from ..tolerances import ARM_APART, HINGE_DEPTH, HINGE_REACH, INSTEP_REACH, LEG_APART, \
    SECTION_REACH
from .contours import Clip, PartCloud, cut_band, cut_contour, plain_contours, radial_profiles
from .model import (ANGLES, COS, PART_LABEL, PLAIN_AXES, SIN, Region, WireFrame, WireSection,
                    contour_points, fit_region)
from .plan import BASE_INTERVALS, count_sections, section_plan

__all__ = ["build_wireframe"]

#: The hand cap's base, as a fraction of the wrist -> finger tip length from the tip.
HAND_CAP = 0.3
#: The head cap's base, as a fraction of the neck -> calvaria height.
HEAD_CAP = 0.72
#: The thighs' top rings below the crotch and the trunk's bottom ring above
#: it, as fractions of the stature.
LEG_TOP = 0.01
TRUNK_BOTTOM = 0.01


def _need(lm: dict, joints: dict, names) -> None:
    for nm in names:
        src, key = nm.split(":")
        d = lm if src == "lm" else joints
        if key not in d or d[key] is None:
            what = "feature point" if src == "lm" else "joint"
            raise FeatureError(f"cannot build the wire frame: the {what} '{key}' was not found "
                               "on this body")


def _pos(x) -> np.ndarray:
    return np.asarray(getattr(x, "position", x), float)


def build_wireframe(points, normals, landmarks, parts, joints, spacing: float,
                    density: float = 1.0) -> WireFrame:
    """Key and assistant sections of a body, with the constraints of eq. (1).

    Parameters
    ----------
    points : (K, 3) float array
        Cleaned body cloud, internal frame (X left, Y up, Z front), metres.
    normals : (K, 3) float array or None
        Outward unit normals.
    landmarks : dict of str -> Landmark or (3,) array
        The feature points (:attr:`o3dbody.landmarks.LandmarkSet.landmarks`).
    parts : (K,) int array
        Part label of each point (:data:`o3dbody.landmarks.PARTS`).
    joints : dict of str -> (3,) array
        Skeleton joints.
    spacing : float
        Working point spacing (metres).
    density : float
        Assistant-section multiplier (see :func:`o3dbody.wireframe.plan.section_plan`).

    Returns
    -------
    WireFrame

    Raises
    ------
    FeatureError
        A feature point or joint the wire frame needs is missing, or a part
        has too few points to cut.
    """
    P = np.asarray(points, float)
    N = None if normals is None else np.asarray(normals, float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 100:
        raise ValueError(f"points must have shape (K, 3) with K >= 100, got {P.shape}")
    if not (np.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be finite and > 0, got {spacing!r}")
    lm = dict(landmarks or {})
    parts = np.asarray(parts)
    J = {k: np.asarray(v, float) for k, v in (joints or {}).items() if v is not None}
    _need(lm, J, ["lm:calvaria", "lm:crotch", "lm:armpit_left", "lm:armpit_right",
                  "lm:shoulder_left", "lm:shoulder_right", "lm:finger_tip_left",
                  "lm:finger_tip_right", "lm:toe_tip_left", "lm:toe_tip_right",
                  "joint:neck", "joint:elbow_left", "joint:elbow_right", "joint:wrist_left",
                  "joint:wrist_right", "joint:knee_left", "joint:knee_right",
                  "joint:ankle_left", "joint:ankle_right", "joint:shoulder_left",
                  "joint:shoulder_right", "joint:hip_left", "joint:hip_right"])
    plan = dict(section_plan(density))
    b = _Builder(P, N, parts, lm, J, float(spacing), plan, float(density))
    return b.build()


class _Builder:
    def __init__(self, P, N, parts, lm, J, spacing, plan, density):
        self.P, self.N, self.parts, self.lm, self.J = P, N, parts, lm, J
        self.s = spacing
        self.plan = plan
        self.density = density
        self.sections: list[WireSection] = []
        self.partrange: dict = {}
        self.points: dict = {}
        self.caps: dict = {}
        self.top = float(_pos(lm["calvaria"])[1])
        self.bottom = float(np.percentile(P[:, 1], 0.05))
        self.H = self.top - self.bottom
        if not self.H > 0.3:
            raise FeatureError("cannot build the wire frame: the body is too short")
        self.sole = min(0.0, self.bottom) if self.bottom < 0.02 * self.H else self.bottom
        self._clouds = {}

    # clouds by label set
    def cloud(self, labels: tuple) -> PartCloud:
        if labels not in self._clouds:
            m = np.isin(self.parts, labels)
            if m.sum() < 50:
                raise FeatureError(f"cannot build the wire frame: too few points labelled "
                                   f"{labels} on this body")
            self._clouds[labels] = PartCloud(self.P, self.N, m)
        return self._clouds[labels]

    def lmp(self, k):
        return _pos(self.lm[k])

    # ------------------------------------------------------------------ main
    def build(self) -> WireFrame:
        self._torso_head()
        for side, s in SIDES:
            self._arm(side, s)
        info = {side: self._leg(side, s) for side, s in SIDES}
        for side, s in SIDES:
            self._foot(side, s, info[side])
        self._repair()
        self._smooth_hands()
        regions = self._regions()
        return WireFrame(sections=tuple(self.sections), regions=tuple(regions),
                         parts=dict(self.partrange), density=self.density,
                         points=dict(self.points), caps=dict(self.caps), spacing=self.s)

    def _add_part(self, part, specs, cloud_for, rlim, foot=False, floor=None, main_from=None,
                  side_clip=None):
        """specs: list of (label, origin, normal, clips) in plan order;
        sections from index ``main_from`` on keep only their main loop;
        ``side_clip``: a function of the section's index giving a tuple of
        Clips; a contour that crosses such a half-space's plane is cut again
        with it (a thigh whose unseen contact with the other thigh
        was filled as a circle bulges into that thigh; a torso ring whose
        points include an arm touching it bulges into the arm)."""
        first = len(self.sections)
        frames, bands = [], []
        for i, (label, o, n, clips, key) in enumerate(specs):
            n = unit(n)
            u, v = plane_basis(n, foot)
            frames.append((n, u, v))
            bands.append(cut_band(cloud_for(i), o, n, u, v, self.s, rlim, clips,
                                   main_only=main_from is not None and i >= main_from))
        # the radial profiles of all the part's sections at once, and the
        # contours of those without clips or floor
        got = [i for i, bd in enumerate(bands) if bd is not None]
        profiles = dict(zip(got, radial_profiles([bands[i] for i in got], self.s)))
        plain = [i for i in got if not specs[i][3] and floor is None]
        contours = {}
        if plain:
            contours = dict(zip(plain, plain_contours(
                [profiles[i] for i in plain], np.array([bands[i][1] for i in plain]),
                np.array([specs[i][1] for i in plain], float),
                np.array([frames[i][1] for i in plain]), np.array([frames[i][2] for i in plain]))))
        for i, (label, o, n, clips, key) in enumerate(specs):
            n, u, v = frames[i]
            res = contours.get(i)
            if i in profiles and i not in contours:
                res = cut_contour(*profiles[i], bands[i][1], o, n, u, v, self.s, clips, floor)
            extra = () if side_clip is None else side_clip(i)
            if res is not None and extra:
                c0, rr = res[0], res[1]
                ring = c0 + (rr * COS)[:, None] * u + (rr * SIN)[:, None] * v
                hit = tuple(c for c in extra if ((ring - c.point) @ c.normal > 0).any())
                if hit:
                    res = cut_contour(*profiles[i], bands[i][1], o, n, u, v, self.s,
                                      tuple(clips) + hit, floor) or res
            if res is None:
                centre, radius, axes, sup = o.copy(), np.full(ANGLES, np.nan), PLAIN_AXES.copy(), 0.0
            else:
                centre, radius, axes, sup = res
            split = tuple(sorted(c.axis for c in clips if c.mode == "split"))
            name = f"{part}/{i}" + (f":{label}" if label else "")
            self.sections.append(WireSection(name=name, part=part, key=key, label=label,
                                             origin=np.asarray(o, float), normal=n, u=u, v=v,
                                             centre=centre, radius=radius, axes=axes,
                                             split=split, support=sup))
        self.partrange[part] = (first, len(self.sections) - 1)

    def _interp_specs(self, part, keys: dict):
        """Origins/normals of a part's sections: keys maps label -> (origin,
        normal); assistants interpolate between the region's keys."""
        plan = self.plan[part]
        base = BASE_INTERVALS[part.split("_")[0]]
        idx = 0
        out = []
        for ri, (a, b, n) in enumerate(base):
            k = count_sections(n, self.density)
            oa, na = keys[a]
            ob, nb = keys[b]
            rng = range(0, k + 1) if ri == 0 else range(1, k + 1)
            normals = slerp_dirs(na, nb, [j / k for j in rng])
            for j, nn in zip(rng, normals):
                t = j / k
                o = (1 - t) * oa + t * ob
                label = a if j == 0 else (b if j == k else None)
                kind = plan[idx][2]
                out.append((label, o, nn, kind, label is not None))
                idx += 1
        return out

    # ------------------------------------------------------------------ torso + head
    def _trunk_point(self, y: float) -> np.ndarray:
        """Skeleton point of the trunk at height y (x, z interpolated)."""
        names = [n for n in ("pelvis", "waist", "chest", "neck") if n in self.J]
        pts = np.array([self.J[n] for n in names])
        c = self.lmp("crotch")
        pts = np.vstack([[c[0], c[1], c[2]], pts, [self.lmp("calvaria")]])
        o = np.argsort(pts[:, 1])
        pts = pts[o]
        x = np.interp(y, pts[:, 1], pts[:, 0])
        z = np.interp(y, pts[:, 1], pts[:, 2])
        return np.array([x, y, z])

    def _torso_head(self):
        H, J = self.H, self.J
        yc = float(self.lmp("crotch")[1])
        pitL, pitR = self.lmp("armpit_left"), self.lmp("armpit_right")
        shL, shR = self.lmp("shoulder_left"), self.lmp("shoulder_right")
        ypit = 0.5 * (pitL[1] + pitR[1])
        ysh = 0.5 * (shL[1] + shR[1])
        yneck = float(J["neck"][1])
        g = 0.012 * H
        yb = yc + TRUNK_BOTTOM * H
        if not (yb + 4 * g < ypit < ysh - 2 * g and ysh + g < yneck + 0.5 * g < self.top - 0.08 * H):
            raise FeatureError("cannot build the wire frame: the crotch, armpit, shoulder and "
                               "neck heights are out of order on this body")
        yneck = max(yneck, ysh + g)

        def lvl(name, lo, hi, frac):
            y = float(J[name][1]) if name in J else lo + frac * (hi - lo)
            return float(np.clip(y, lo + g, hi - g))

        # the armpit plane through both armpits is lowest at the lower one: the
        # chest stays 0.75 g under that too, so the rings between keep their
        # spacing on that side (armpits 3 cm apart in height left the chest
        # ring 6 mm under the lower one, its neighbour 3 mm, and a grown chest
        # thinned the triangles there); armpits level within half a g: no
        # change (the chest is at most g under their mean)
        ylow = min(float(pitL[1]), float(pitR[1]))
        ychest = min(lvl("chest", yb + 2 * g, ypit, 0.8), ylow - 0.75 * g)
        ywaist = lvl("waist", yb + g, ychest, 0.6)
        ypelvis = lvl("pelvis", yb, ywaist, 0.35)
        # every region keeps at least half its share of the crotch-armpit
        # height (section spacing, hence triangle shapes, stay sane when a
        # class II point is off)
        ys = [yb, ypelvis, ywaist, ychest, ypit]
        share = np.array([n for _, _, n in BASE_INTERVALS["torso"][:4]], float)
        gmin = 0.5 * share / share.sum() * (ypit - yb)
        for k in range(1, 4):
            ys[k] = max(ys[k], ys[k - 1] + gmin[k - 1])
        for k in range(3, 0, -1):
            ys[k] = min(ys[k], ys[k + 1] - gmin[k])
        ypelvis, ywaist, ychest = ys[1], ys[2], ys[3]
        yhead = yneck + HEAD_CAP * (self.top - yneck)

        def horiz(y):
            return (self._trunk_point(y), Y.copy())

        def through(a, b):
            e = unit(a - b)
            n = unit(Y - (Y @ e) * e)
            mid = 0.5 * (a + b)
            o = self._trunk_point(float(mid[1]))
            # origin on the plane through a and b
            o = o - ((o - mid) @ n) * n
            return (o, n)

        keys = {"crotch": horiz(yb), "pelvis": horiz(ypelvis), "waist": horiz(ywaist),
                "chest": horiz(ychest), "armpit": through(pitL, pitR),
                "shoulder": through(shL, shR), "neck": horiz(yneck)}
        specs = self._interp_specs("torso", keys)
        tor = self.cloud((1,))
        both = self.cloud((1, 2, 3))
        clipL = (pitL, X)
        clipR = (pitR, -X)
        rows = []
        for label, o, n, kind, key in specs:
            clips = ()
            if kind in ("clip", "pin"):
                mode = "split" if kind == "clip" else "pin"
                clips = (Clip(clipL[0], clipL[1], 0, mode), Clip(clipR[0], clipR[1], 2, mode))
            elif o[1] >= ychest - 1e-9:
                # just below the armpits: arm points labelled torso are cut off
                clips = (Clip(clipL[0], clipL[1], 0, "cut"), Clip(clipR[0], clipR[1], 2, "cut"))
            rows.append((label, o, n, clips, key, kind))
        # between the waist and the chest an arm may touch the torso, its
        # inner points labelled torso: a ring reaching past the armpits'
        # sagittal planes (ARM_APART spacings out) is cut at them
        apart = ARM_APART * self.s * X
        sides = (Clip(pitL + apart, X, 0, "cut"), Clip(pitR - apart, -X, 2, "cut"))

        def side(i):
            return sides if ywaist + 1e-9 < rows[i][1][1] < ychest - 1e-9 else ()

        self._add_part("torso", [r[:5] for r in rows],
                       lambda i: both if rows[i][5] in ("clip", "pin") else tor,
                       SECTION_REACH["torso"], side_clip=side)
        # head
        hkeys = {"neck": keys["neck"], "head": horiz(yhead)}
        hspecs = self._interp_specs("head", hkeys)[1:]       # the neck ring is the torso's
        head = self.cloud((0,))
        headneck = self.cloud((0, 1))
        self._add_part("head", [(l, o, n, (), k) for l, o, n, kind, k in hspecs],
                       lambda i: headneck if i == 0 else head, SECTION_REACH["head"])
        self.points["crotch"] = self.lmp("crotch").copy()
        c = self.lmp("crotch")
        m = ((np.abs(self.P[:, 0] - c[0]) < 2.0 * self.s) & (self.P[:, 1] < yb + 0.01)
             & (self.P[:, 1] > c[1] - 0.03) & np.isin(self.parts, (1, 4, 5)))
        self.points["crotch_band"] = self.P[m].copy()
        self._cap("head", self.partrange["head"][1], self.lmp("calvaria"), (0,))

    # ------------------------------------------------------------------ arms
    def _opening_centre(self, side: str) -> np.ndarray:
        """Centre of the trunk's opening loop Ln of a side."""
        a, b = self.partrange["torso"]
        q = 0 if side == "left" else 2
        pts = []
        for s in self.sections[a:b + 1]:
            if s.label in ("armpit", "shoulder") or q in s.split:
                th = np.unique(s.axes[q])
                pts.append(contour_points(s, th))
        pts = np.vstack(pts)
        return pts.mean(0)

    def _hinge(self, side, s, pit):
        """A point in the gap between arm and torso just below the armpit:
        the arm-root sections turn about a line through it (parallel to Z),
        outside the body, so they cannot cross each other inside it."""
        h = 0.04 * self.H
        y = pit[1] - h
        xh = pit[0]
        try:
            tor, _, _ = self.cloud((1,)).slab(np.array([pit[0], y, pit[2]]), Y, self.s,
                                              HINGE_REACH)
            arm, _, _ = self.cloud((PART_LABEL[f"arm_{side}"],)).slab(
                np.array([pit[0], y, pit[2]]), Y, self.s, HINGE_REACH)
        except FeatureError:
            tor = arm = np.zeros((0, 3))
        tor = tor[np.abs(tor[:, 2] - pit[2]) < HINGE_DEPTH]
        arm = arm[np.abs(arm[:, 2] - pit[2]) < HINGE_DEPTH]
        if len(tor) and len(arm):
            xt = s * np.max(s * tor[:, 0])
            xa = s * np.min(s * arm[:, 0])
            if s * (xa - xt) > 0:
                xh = 0.5 * (xt + xa)
        return np.array([xh, y, pit[2]])

    def _arm(self, side, s):
        J, H = self.J, self.H
        part = f"arm_{side}"
        cL = self._opening_centre(side)
        pit = self.lmp(f"armpit_{side}")
        sh, el, wr = J[f"shoulder_{side}"], J[f"elbow_{side}"], J[f"wrist_{side}"]
        tip = self.lmp(f"finger_tip_{side}")
        ua, fa = unit(el - sh), unit(wr - el)
        ha = unit(tip - wr)
        hand_len = float(np.linalg.norm(tip - wr))
        # arm root: sections turning about the hinge from the sagittal plane
        # (Ln's) to the upper arm's direction (its front-view part)
        Hp = self._hinge(side, s, pit)
        n0 = s * X
        n1 = ua.copy()
        n1[2] = 0.0
        n1 = unit(n1)
        if not np.isfinite(n1).all() or n1 @ n0 < 0.05:
            raise FeatureError(f"cannot build the wire frame: the {side} upper arm points "
                               "inwards")
        axis = np.cross(n0, n1)
        tot = float(np.arcsin(np.clip(np.linalg.norm(axis), 0, 1)))
        axis = unit(axis) if tot > 1e-6 else Z.copy()
        q = cL - Hp
        rc = float(np.linalg.norm(q))
        gap = 0.012 * H                                # armhole outside Ln's centre

        def plane(alpha, e):
            n = rotvec_to_matrix(axis * alpha) @ n0
            p0 = Hp + n1 * e
            return sh - ((sh - p0) @ n) * n, n

        # first angle putting the Ln centre `gap` behind the plane
        alphas = np.linspace(0.0, tot, 64)
        w = cross3(axis, n0)
        offs = -(np.cos(alphas) * (q @ n0) + np.sin(alphas) * (q @ w))
        ok = np.flatnonzero(offs >= gap)
        if len(ok):
            a0, e0 = float(alphas[ok[0]]), 0.0
        else:
            a0, e0 = tot, float(gap - offs[-1])
        span = 0.04 * H                                # arc covered by the root region
        e1 = e0 + max(0.0, span - rc * (tot - a0))
        k = count_sections(BASE_INTERVALS["arm"][0][2], self.density)
        root = [plane(a0 + (tot - a0) * j / k, e0 + (e1 - e0) * j / k) for j in range(k + 1)]
        keys = {"armhole": root[0], "arm_root": root[-1], "elbow": (el, unit(ua + fa)),
                "wrist": (wr, unit(fa + ha)), "hand": (tip - ha * HAND_CAP * hand_len, ha)}
        specs = self._interp_specs(part, keys)
        for j in range(1, k):                            # the fan's own assistants
            lab, o, n, kind, key = specs[j]
            specs[j] = (lab, root[j][0], root[j][1], kind, key)
        cl = self.cloud((PART_LABEL[part],))
        wrist_at = [j for j, sp in enumerate(specs) if sp[0] == "wrist"][0]
        self._add_part(part, [(l, o, n, (), k_) for l, o, n, kind, k_ in specs], lambda i: cl,
                       SECTION_REACH["arm"], main_from=wrist_at + 1)
        self._cap(f"hand_{side}", self.partrange[part][1], tip, (PART_LABEL[part],))

    # ------------------------------------------------------------------ legs + feet
    def _leg(self, side, s):
        J, H = self.J, self.H
        part = f"leg_{side}"
        lab = PART_LABEL[part]
        cl = self.cloud((lab,))
        yc = float(self.lmp("crotch")[1])
        hip, knee, ank = J[f"hip_{side}"], J[f"knee_{side}"], J[f"ankle_{side}"]
        toe = self.lmp(f"toe_tip_{side}")
        f = toe - ank
        f[1] = 0.0
        f = unit(f)
        if not np.isfinite(f).all() or f @ f < 0.5:
            raise FeatureError(f"cannot build the wire frame: the {side} foot's direction "
                               "is undefined")
        # the thigh's top ring just below the crotch (the crotch strip stays
        # short, so its triangles stay well shaped)
        ytop = yc - LEG_TOP * H
        # the instep clip plane, in front of the shin above the ankle
        yref = float(ank[1]) + 0.02 * H
        p, _, _ = cl.slab(np.array([ank[0], yref, ank[2]]), Y, 1.5 * self.s, INSTEP_REACH)
        if len(p) < 10:
            raise FeatureError(f"cannot build the wire frame: no {side} shin points above "
                               "the ankle")
        s_cut = float(np.percentile(p @ f, 99)) + 0.004 * H
        # top of the foot in the clip plane: the highest level whose section
        # reaches it (front extent along f, second-largest per 2 mm level)
        q = cl.p[(cl.p[:, 1] < yref) & (cl.p[:, 1] > self.sole)
                 & (np.abs(cl.p[:, 0] - ank[0]) < INSTEP_REACH)]
        yt = yref
        if len(q) > 20:
            step = 0.002
            b = ((yref - q[:, 1]) / step).astype(np.int64)
            nb = int(b.max()) + 1
            qf = q @ f
            o = np.lexsort((-qf, b))
            bs = b[o]
            first = np.r_[True, bs[1:] != bs[:-1]]
            pos = np.flatnonzero(first)
            second = np.minimum(pos + 1, len(o) - 1)
            ext = np.full(nb, -np.inf)
            same = bs[second] == bs[pos]
            ext[bs[pos]] = np.where(same, qf[o][second], qf[o][pos])
            hit = np.flatnonzero(ext >= s_cut)
            if len(hit):
                yt = yref - (hit[0] + 1.5) * step
        ylow = self.sole + 0.008 * H
        yt = float(np.clip(yt, ylow + 0.03 * H, yref))
        yank = float(np.clip(ank[1], ylow + 0.012 * H, yt - 0.01 * H))
        kn_n = unit(unit(knee - hip) + unit(ank - knee))
        keys = {"thigh": (np.array([hip[0], ytop, hip[2]]), -Y), "knee": (knee, kn_n),
                "ankle_top": (np.array([ank[0], yt, ank[2]]), -Y),
                "ankle": (np.array([ank[0], yank, ank[2]]), -Y),
                "sole": (np.array([ank[0], ylow, ank[2]]), -Y)}
        specs = self._interp_specs(part, keys)
        ank0 = np.array([ank[0], 0.0, ank[2]])
        cpt = ank0 + (s_cut - ank0 @ f) * f
        rows = []
        for label, o, n, kind, key in specs:
            clips = ()
            if kind in ("clip", "pin"):
                clips = (Clip(cpt, f, 3, "split" if kind == "clip" else "pin"),)
            rows.append((label, o, n, clips, key))
        # the mid-sagittal plane (the crotch's X), a margin to this leg's side
        mid = np.array([float(self.lmp("crotch")[0]) + s * LEG_APART * self.s, 0.0, 0.0])
        apart = (Clip(mid, np.array([-s, 0.0, 0.0]), 0, "cut"),)
        self._add_part(part, rows, lambda i: cl, SECTION_REACH["leg"], floor=None,
                       side_clip=lambda i: apart)
        last = self.partrange[part][1]
        self._cap(f"heel_{side}", last, None, (lab,), clip=(cpt, f))
        return {"cpt": cpt, "f": f, "yt": yt, "ank": ank, "toe": toe, "cl": cl, "lab": lab}

    def _foot(self, side, s, info):
        H = self.H
        fpart = f"foot_{side}"
        cpt, f, yt, ank, toe, cl, lab = (info[k] for k in ("cpt", "f", "yt", "ank", "toe", "cl",
                                                            "lab"))
        o0 = np.array([ank[0], 0.5 * (yt + self.sole), ank[2]])
        o0 = o0 + ((cpt - o0) @ f + 0.006 * H) * f
        toe_len = float((toe - o0) @ f)
        if toe_len < 0.04 * H * 0.5:
            raise FeatureError(f"cannot build the wire frame: the {side} foot is too short")
        o1 = o0 + f * (toe_len - 0.12 * toe_len - 0.01 * H)
        o1[1] = o0[1] * 0.8
        fkeys = {"instep": (o0, f), "toe": (o1, f)}
        fspecs = self._interp_specs(fpart, fkeys)
        self._add_part(fpart, [(l, o, n, (), k) for l, o, n, kind, k in fspecs],
                       lambda i: cl, SECTION_REACH["foot"], foot=True, floor=self.sole)
        self._cap(f"toe_{side}", self.partrange[fpart][1], toe, (lab,), floor=self.sole)

    # ------------------------------------------------------------------ caps
    def _cap(self, name, base_index, tip, labels, clip=None, floor=None):
        """Cap data: the rays' centre and the points beyond the base plane,
        sampled as a spherical radial function by :mod:`o3dbody.sweep`."""
        base = self.sections[base_index]
        n = base.normal
        rmean = float(np.nanmean(base.radius)) if np.isfinite(base.radius).any() else 0.05
        cl = self.cloud(labels)
        d = (cl.p - base.centre) @ n
        sel = (d > -self.s) & (np.linalg.norm(cl.p - base.centre, axis=1) < 3.0 * rmean + 0.1)
        if clip is not None:
            sel &= (cl.p - clip[0]) @ clip[1] <= self.s
        pts = cl.p[sel]
        if tip is None:                                  # the heel: the bottom
            tipp = base.centre.copy()
            tipp[1] = self.sole
            depth = max(float(base.centre[1] - self.sole), 0.2 * self.s)
            axis = n.copy()
        else:
            tipp = np.asarray(tip, float)
            axis = unit(tipp - base.centre)
            if axis @ n < 0.3:
                axis = n.copy()
            depth = float((tipp - base.centre) @ axis)
        depth = max(depth, 0.3 * self.s)
        back = max(0.0, 0.8 * rmean - depth)
        c0 = base.centre - axis * back
        self.caps[name] = {"base": int(base_index), "tip": tipp, "axis": axis, "centre": c0,
                           "points": pts, "floor": floor if floor is not None else
                           (self.sole if tip is None else None), "depth": depth,
                           "radius": rmean, "clip": clip}
        self.points[f"tip:{name}"] = tipp

    # ------------------------------------------------------------------ hands
    def _smooth_hands(self, passes: int = 2):
        """Hand sections (after the wrist): the thumb and the finger tips make
        their contours jump from one section to the next; a [1 2 1] filter
        along the hand keeps the tiling regular."""
        for side, _ in SIDES:
            a, b = self.partrange[f"arm_{side}"]
            w = [i for i in range(a, b + 1) if self.sections[i].label == "wrist"][0]
            idx = list(range(w, b + 1))
            if len(idx) < 3:
                continue
            R = np.stack([self.sections[i].radius for i in idx])
            C = np.stack([self.sections[i].centre for i in idx])
            for _ in range(passes):
                R[1:-1], R[-1] = (0.25 * R[:-2] + 0.5 * R[1:-1] + 0.25 * R[2:],
                                  0.5 * R[-2] + 0.5 * R[-1])
                C[1:-1], C[-1] = (0.25 * C[:-2] + 0.5 * C[1:-1] + 0.25 * C[2:],
                                  0.5 * C[-2] + 0.5 * C[-1])
            for j, i in enumerate(idx[1:], start=1):
                s = self.sections[i]
                c = C[j] - ((C[j] - s.origin) @ s.normal) * s.normal
                self.sections[i] = replace(s, radius=R[j], centre=c)

    # ------------------------------------------------------------------ repair
    def _repair(self):
        """Sections that saw too little of their contour: interpolate the
        radius (and centre offset) from the part's neighbours."""
        for part, (a, b) in self.partrange.items():
            secs = self.sections[a:b + 1]
            good = np.array([s.support >= 0.5 and np.isfinite(s.radius).all() for s in secs])
            if good.all():
                continue
            if not good.any():
                raise FeatureError(f"cannot build the wire frame: the {part} could not be cut "
                                   "(too few points)")
            gi = np.flatnonzero(good)
            for i in np.flatnonzero(~good):
                lo = gi[gi < i]
                hi = gi[gi > i]
                if len(lo) and len(hi):
                    j0, j1 = lo[-1], hi[0]
                    t = (i - j0) / (j1 - j0)
                elif len(lo):
                    j0 = j1 = lo[-1]
                    t = 0.0
                else:
                    j0 = j1 = hi[0]
                    t = 0.0
                s0, s1, si = secs[j0], secs[j1], secs[i]
                r = (1 - t) * s0.radius + t * s1.radius
                off0 = s0.centre - s0.origin
                off1 = s1.centre - s1.origin
                off = (1 - t) * off0 + t * off1
                off = off - (off @ si.normal) * si.normal
                ax = si.axes if si.support > 0 else (1 - t) * s0.axes + t * s1.axes
                self.sections[a + i] = replace(si, radius=r, centre=si.origin + off, axes=ax)

    # ------------------------------------------------------------------ eq. (1)
    def _regions(self) -> list[Region]:
        out = []
        for part, (a, b) in self.partrange.items():
            keys = [i for i in range(a, b + 1) if self.sections[i].key]
            if part == "head":
                keys = [self.partrange["torso"][1]] + keys
            for s0, s1 in zip(keys[:-1], keys[1:]):
                if part == "head" and s0 == keys[0]:
                    members = np.array([s0] + list(range(a, s1 + 1)))
                else:
                    members = np.arange(s0, s1 + 1)
                out.append(fit_region(part, self.sections, members))
        return out

