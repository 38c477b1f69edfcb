#!/usr/bin/env python3
"""Measure the proportions behind o3dbody.tolerances.RULES on the bundled
MakeHuman bodies (data/bodies/*.ply with their .truth.json).

Each body goes through o3dbody.process (mesh -> cleaned cloud -> features);
for every rule the script prints the value the truth joints imply on that
body's own sections (mean and spread over the bodies) next to the value in
RULES. The rules are proportions of the body's sections, not per-body fits:
use this to check them after changing the feature code, not to tune them to
one body.

    .venv/bin/python -m tools.calibrate [NAME ...]
"""

from __future__ import annotations

import sys

import numpy as np

import o3dbody
from tools import makehuman as mh
from o3dbody.io.read import geometry_from_arrays
from o3dbody.landmarks import PARTS, SIDES
from o3dbody.tolerances import RULES


def _cut(p, mask, axis, value, half):
    return p[mask & (np.abs(p[:, axis] - value) < half)]


def measure(name: str) -> dict:
    v, t, truth = mh.load_body(name)
    r = o3dbody.process(geometry_from_arrays(v, t))
    fr = r.frame
    tj = {k: fr.to_internal(np.asarray(x, float)[None])[0] for k, x in truth["joints"].items()}
    p, parts, lm = r.points, r.parts, r.landmarks
    c, axes = r.joint_set.joints, r.joint_set.axes
    levels, raypairs = r.landmark_set.levels, r.landmark_set.raypairs
    y0 = float(p[:, 1].min())
    H = float(p[:, 1].max()) - y0
    s = r.clean.link * fr.scale
    out: dict[str, list] = {}
    add = lambda k, x: out.setdefault(k, []).append(float(x))  # noqa: E731
    every = np.ones(len(p), bool)
    # neck depth in the neck section
    if "neck" in levels:
        q = _cut(p, parts != PARTS["arm_left"], 1, levels["neck"], s)
        q = q[np.abs(q[:, 0] - c["neck"][0]) < 0.1 * H]
        add("neck_depth", (tj["neck"][2] - q[:, 2].min()) / np.ptp(q[:, 2]))
    for n, sg in SIDES:
        hip, knee, ank = tj[f"hip_{n}"], tj[f"knee_{n}"], tj[f"ankle_{n}"]
        add("knee_fraction", (hip[1] - knee[1]) / (hip[1] - ank[1]))
        q = _cut(p, parts == PARTS[f"leg_{n}"], 1, knee[1], s)
        if len(q) >= 4:
            add("knee_depth", (knee[2] - q[:, 2].min()) / np.ptp(q[:, 2]))
        if "crotch" in lm:
            yc = raypairs.get("crotch", lm["crotch"].position)[1]
            add("hip_up", (hip[1] - yc) / H)
            q = _cut(p, parts == PARTS[f"leg_{n}"], 1, yc - RULES["hip_thigh_drop"] * H, s)
            if len(q):
                add("hip_depth", (hip[2] - q[:, 2].min()) / np.ptp(q[:, 2]))
        if f"elbow_{n}" in c and f"upper_arm_{n}" in axes:
            bis = axes[f"upper_arm_{n}"] + axes[f"forearm_{n}"]
            bis /= np.linalg.norm(bis)
            # elbow_c = bend - ELBOW_BACK * H * bis: the truth's offset from the bend
            add("elbow_back", RULES["elbow_back"] - (tj[f"elbow_{n}"] - c[f"elbow_{n}"]) @ bis / H)
        if f"wrist_{n}" in c and f"elbow_{n}" in c:
            ax = c[f"wrist_{n}"] - c[f"elbow_{n}"]
            ax /= np.linalg.norm(ax)
            # wrist_c = plateau end - WRIST_BACK * H * ax (the forearm's axis)
            add("wrist_back", RULES["wrist_back"] + (c[f"wrist_{n}"] - tj[f"wrist_{n}"]) @ ax / H)
        pit = raypairs.get(f"armpit_{n}")
        top = lm.get(f"shoulder_{n}")
        if pit is not None and top is not None:
            sh = tj[f"shoulder_{n}"]
            add("shoulder_height", (sh[1] - pit[1]) / (top.position[1] - pit[1]))
            q = _cut(p, every & (np.abs(p[:, 0] - pit[0]) < s), 1, sh[1], 2 * s)
            q = q[np.abs(q[:, 2] - pit[2]) < 0.1 * H]
            if len(q) >= 2:
                add("shoulder_depth", (sh[2] - q[:, 2].min()) / np.ptp(q[:, 2]))
        if f"toe_tip_{n}" in lm and f"ankle_{n}" in c:
            a, tip = c[f"ankle_{n}"], lm[f"toe_tip_{n}"].position
            add("toe_fraction", (tj[f"toe_{n}"][2] - a[2]) / (tip[2] - a[2]))
            add("toe_height", (tj[f"toe_{n}"][1] - y0) / H)
    pits = [raypairs[f"armpit_{n}"][1] for n, _ in SIDES if f"armpit_{n}" in raypairs]
    if pits and "crotch" in levels:
        y_pit, y_cr = float(np.mean(pits)), levels["crotch"]
        add("waist_level", (tj["waist"][1] - y_cr) / (y_pit - y_cr))
        body = (parts != PARTS["arm_left"]) & (parts != PARTS["arm_right"])
        for key, y in (("chest_depth", y_pit), ("waist_depth", tj["waist"][1])):
            q = _cut(p, body & (np.abs(p[:, 0] - lm["calvaria"].position[0])
                                < 0.012 * H), 1, y, s)
            if len(q) >= 2:
                add(key, (tj[key.split("_")[0]][2] - q[:, 2].min()) / np.ptp(q[:, 2]))
        m = 0.5 * (tj["hip_left"] + tj["hip_right"])
        add("pelvis_up", (tj["pelvis"][1] - m[1]) / H)
    return out


def main(argv: list[str]) -> int:
    names = argv or mh.list_bodies()
    allv: dict[str, list] = {}
    for name in names:
        for k, vals in measure(name).items():
            allv.setdefault(k, []).extend(vals)
        print(f"measured {name}", file=sys.stderr)
    print(f"{'rule':18s} {'RULES':>8s} {'mean':>8s} {'sd':>8s} {'n':>4s}")
    for k in sorted(allv):
        a = np.asarray(allv[k])
        rule = RULES.get(k, float("nan"))
        print(f"{k:18s} {rule:8.3f} {a.mean():8.3f} {a.std():8.3f} {len(a):4d}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
