"""Wire frame: plan, key/assistant sections, equation (1) constraints, edits,
graceful failures."""

from __future__ import annotations


import numpy as np
import pytest

import o3dbody
from o3dbody.errors import FeatureError
from tools.makehuman import load_body
from o3dbody.wireframe import (ANGLES, PART_NAMES, apply_edit, build_wireframe, contour_points,
                               region_frames, section_plan, wireframe_lines)


@pytest.fixture(scope="module")
def body():
    V, T, truth = load_body("m_avg")
    r = o3dbody.process((V, T))
    return r, r.clean.link * r.frame.scale


@pytest.fixture(scope="module")
def wf(body):
    r, spacing = body
    return build_wireframe(r.points, r.normals, r.landmarks, r.parts, r.joints, spacing)


def test_plan_is_body_independent_and_scales_with_density():
    p1 = section_plan(1.0)
    p2 = section_plan(2.0)
    assert [p for p, _ in p1] == list(PART_NAMES)
    n1 = sum(len(s) for _, s in p1)
    n2 = sum(len(s) for _, s in p2)
    assert n2 > 1.7 * n1
    keys = {p: [lab for lab, _, _ in s if lab] for p, s in p1}
    assert keys["torso"] == ["crotch", "pelvis", "waist", "chest", "armpit", "shoulder", "neck"]
    assert keys["arm_left"] == ["armhole", "arm_root", "elbow", "wrist", "hand"]
    assert keys["leg_right"] == ["thigh", "knee", "ankle_top", "ankle", "sole"]
    with pytest.raises(ValueError, match="density"):
        section_plan(0)


def test_sections_follow_the_plan(wf):
    plan = [(p, lab) for p, s in section_plan(1.0) for lab, _, _ in s
            if not (p == "head" and lab == "neck")]
    assert [(s.part, s.label) for s in wf.sections] == plan
    for s in wf.sections:
        F = s.frame
        assert np.allclose(F.T @ F, np.eye(3), atol=1e-9)
        assert np.linalg.det(F) > 0
        assert s.radius.shape == (ANGLES,) and np.isfinite(s.radius).all()
        assert (s.radius > 0).all()
        if not s.part.startswith("foot"):
            # the principal axis Dp = N x Az is perpendicular to Z
            assert abs(s.u[2]) < 1e-9
        assert s.support >= 0.5


def test_key_sections_pass_through_the_skeleton(body, wf):
    r, _ = body
    J = r.joints
    for side in ("left", "right"):
        for lab in ("elbow", "wrist"):
            s = wf.sections[wf.index(f"arm_{side}:{lab}")]
            assert abs((J[f"{lab}_{side}"] - s.origin) @ s.normal) < 1e-9
            # the plane is perpendicular to the bones around the joint
            assert s.key
        knee = wf.sections[wf.index(f"leg_{side}:knee")]
        assert np.linalg.norm(knee.origin - J[f"knee_{side}"]) < 1e-9
    # torso sections are stacked upwards, legs downwards
    ys = [s.centre[1] for s in wf.of_part("torso")]
    assert np.all(np.diff(ys) > 0)
    ys = [s.centre[1] for s in wf.of_part("leg_left")]
    assert np.all(np.diff(ys) < 0)


def test_equation_1_reproduces_every_section(wf):
    seen = set()
    for reg in wf.regions:
        Ss, Se = wf.sections[reg.start], wf.sections[reg.end]
        assert np.allclose(reg.R[0], np.eye(3)) and np.linalg.norm(reg.d[0]) == 0
        assert np.isclose(np.linalg.norm(reg.d[-1]), np.linalg.norm(Se.centre - Ss.centre))
        assert reg.t[0] == 0 and reg.t[-1] == 1
        rebuilt = region_frames(reg, Ss, Se)
        for j, i in enumerate(reg.members):
            s = wf.sections[i]
            o = rebuilt[j]
            assert np.allclose(o["centre"], s.centre, atol=1e-12)
            assert np.allclose(o["frame"], s.frame, atol=1e-9)
            assert np.allclose(o["radius"], s.radius, atol=1e-12)
            assert np.allclose(o["axes"], s.axes, atol=1e-12)
            # R(t), d(t) map Ss's plane onto the section's plane
            assert np.allclose(reg.R[j] @ Ss.frame, s.frame, atol=1e-9)
            assert np.allclose(Ss.centre + reg.d[j], s.centre)
            if j + 1 < len(reg.members):
                R, d = reg.step(j, Ss.centre)
                nxt = wf.sections[reg.members[j + 1]]
                assert np.allclose(R @ s.centre + d, nxt.centre)
                assert np.allclose(R @ s.frame, nxt.frame, atol=1e-9)
            seen.add(int(i))
    assert seen == set(range(len(wf.sections)))


def test_edit_moves_its_regions_only(wf):
    k = wf.index("torso:waist")
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, 0.03]                      # waist 3 cm forwards
    new = apply_edit(wf, k, T, radius_scale=1.1)
    touched = set()
    for reg in wf.regions:
        if k in (reg.start, reg.end):
            for j, i in enumerate(reg.members):
                touched.add(int(i))
                w = (1 - reg.t[j]) if reg.start == k else reg.t[j]
                dz = new.sections[i].centre[2] - wf.sections[i].centre[2]
                assert np.isclose(dz, 0.03 * w, atol=1e-9)
                ratio = new.sections[i].radius / wf.sections[i].radius
                assert np.all(ratio >= 1 - 1e-9)
    assert len(touched) > 5
    for i, (a, b) in enumerate(zip(wf.sections, new.sections)):
        if i not in touched:
            assert np.array_equal(a.centre, b.centre) and np.array_equal(a.radius, b.radius)
    # editing back restores the frame
    Ti = np.eye(4)
    Ti[:3, 3] = [0.0, 0.0, -0.03]
    back = apply_edit(new, k, Ti, radius_scale=1 / 1.1)
    for a, b in zip(wf.sections, back.sections):
        assert np.allclose(a.centre, b.centre, atol=1e-12)
        assert np.allclose(a.radius, b.radius, atol=1e-12)
    with pytest.raises(ValueError, match="key section"):
        apply_edit(wf, k + 1, T)


def test_rotating_a_key_section_rotates_its_neighbours_smoothly(wf):
    k = wf.index("arm_left:elbow")
    S = wf.sections[k]
    c, s_ = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = S.centre - R @ S.centre                 # about the section centre
    new = apply_edit(wf, k, T)
    reg = [g for g in wf.regions if g.end == k][0]
    ang = []
    for i in reg.members:
        D = new.sections[i].frame @ wf.sections[i].frame.T
        ang.append(np.arccos(np.clip((np.trace(D) - 1) / 2, -1, 1)))
        assert np.allclose(D, R, atol=1e-9) or i != reg.end
    # each frame turns by about its share t of the key section's rotation
    ang = np.array(ang)
    assert np.isclose(ang[-1], 0.3) and ang[0] == 0
    assert np.all(np.diff(ang) > 0)
    assert np.abs(ang - 0.3 * reg.t).max() < 0.05


def test_lines_and_contours(wf):
    pts, edges = wireframe_lines(wf, samples=16)
    assert pts.shape[1] == 3 and edges.shape[1] == 2
    assert edges.max() < len(pts)
    assert len(edges) >= 16 * len(wf.sections)
    s = wf.sections[0]
    p = contour_points(s)
    assert p.shape == (ANGLES, 3)
    assert np.allclose((p - s.centre) @ s.normal, 0, atol=1e-12)


@pytest.mark.parametrize("drop", ["armpit_left", "crotch", "toe_tip_right", "calvaria"])
def test_missing_feature_point_is_a_feature_error(body, drop):
    r, spacing = body
    lm = {k: v for k, v in r.landmarks.items() if k != drop}
    with pytest.raises(FeatureError, match=drop):
        build_wireframe(r.points, r.normals, lm, r.parts, r.joints, spacing)


def test_missing_joint_is_a_feature_error_and_class_ii_falls_back(body):
    r, spacing = body
    J = {k: v for k, v in r.joints.items() if k != "elbow_right"}
    with pytest.raises(FeatureError, match="elbow_right"):
        build_wireframe(r.points, r.normals, r.landmarks, r.parts, J, spacing)
    J = {k: v for k, v in r.joints.items() if k not in ("waist", "chest", "pelvis")}
    wf = build_wireframe(r.points, r.normals, r.landmarks, r.parts, J, spacing)
    ys = [s.centre[1] for s in wf.of_part("torso")]
    assert np.all(np.diff(ys) > 0)


def test_bad_arguments(body):
    r, spacing = body
    with pytest.raises(ValueError, match="spacing"):
        build_wireframe(r.points, r.normals, r.landmarks, r.parts, r.joints, 0.0)
    with pytest.raises(ValueError, match="points"):
        build_wireframe(r.points[:10], r.normals[:10], r.landmarks, r.parts, r.joints, spacing)


def test_chest_keeps_its_spacing_under_the_lower_armpit(body, wf):
    """The armpit plane through both armpits is lowest at the lower one:
    armpits 3 cm apart in height (a landmark off on one side) once left the
    chest ring 6 mm under the lower armpit, the ring between 3 mm, and a
    grown chest thinned the triangles there. The chest stays 0.75 g under
    the lower armpit (g = 1.2 % of the stature); level armpits keep it at
    the armpits' mean height - g (m_avg's wire frame unchanged)."""
    from dataclasses import replace

    from o3dbody.wireframe.model import THETA

    r, spacing = body
    pit = {s: np.asarray(getattr(r.landmarks[f"armpit_{s}"], "position",
                                 r.landmarks[f"armpit_{s}"]), float) for s in ("left", "right")}
    chest0 = wf.sections[wf.index("torso:chest")]
    lm = dict(r.landmarks)
    low = pit["left"] - [0.0, 0.03, 0.0]
    v = lm["armpit_left"]
    lm["armpit_left"] = replace(v, position=low) if hasattr(v, "position") else low
    tilted = build_wireframe(r.points, r.normals, lm, r.parts, r.joints, spacing)
    top = np.asarray(getattr(r.landmarks["calvaria"], "position", r.landmarks["calvaria"]))[1]
    g = 0.012 * (top - np.percentile(r.points[:, 1], 0.05))       # the builder's g
    ylow = min(low[1], pit["right"][1])
    c = tilted.index("torso:chest")
    chest = tilted.sections[c]
    assert chest.origin[1] < chest0.origin[1] - 0.005          # it did move down
    assert chest.origin[1] <= ylow - 0.75 * g + 1e-9
    # every ring between the chest and the armpit stays under the armpit
    # ring on the low side, by more than a quarter of g
    a = tilted.index("torso:armpit")
    for j in range(c, a):
        s = tilted.sections[j]
        x = contour_points(s, THETA)
        lat = x[np.argmax(x[:, 0])]
        assert lat[1] <= low[1] - 0.25 * g, s.name
