"""Section edits (issue 13, item 1): girths change by the asked factor, every
section outside the edited regions stays bit-identical, the caps follow
their base section, the mesh stays clean; the ``o3dbody edit`` command.

Real bodies run through the whole pipeline once (module fixture); the mesh
checks use Open3D's exact triangle-triangle test.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import o3dbody
import o3dbody.deform.files  # noqa: F401  (structure.npz, sweep_<N>.ply writers)
from o3dbody.cli import main
from o3dbody.deform import Edit, edit_structure, read_structure, structure_of
from o3dbody.deform.carry import LIMBS, tube_clearance
from o3dbody.deform.edit import edit_region, edit_wireframe, resolve_section
from o3dbody.deform.quality import mesh_report, ring_girth
from o3dbody.deform.structure import structure_from_bytes, structure_to_bytes
from o3dbody.errors import InputError
from o3dbody.io.bundle import write_bundle
from o3dbody.sweep import build_sweep, sweep_layout
from o3dbody.wireframe import apply_edit

ROOT = Path(__file__).resolve().parent.parent
BODY = ROOT / "data" / "bodies" / "f_avg.ply"
#: A body whose arms hang close to the chest and whose thighs make thin
#: crotch-strip triangles when shrunk about their crotch-side point.
CLOSE = ROOT / "data" / "bodies" / "m_avg.ply"


@pytest.fixture(scope="module")
def result():
    return o3dbody.process(str(BODY))


@pytest.fixture(scope="module")
def st(result):
    return structure_of(result)


@pytest.fixture(scope="module")
def bundle(result, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "f_avg"
    write_bundle(result, out, input_path=str(BODY))
    return out


def _moved(sw, V):
    """Triangles with a vertex that moved."""
    return (np.asarray(V) != sw.vertices).any(axis=1)[sw.triangles].any(axis=1)


def _outside(st, index):
    n = st.primary
    region = edit_region(st.wireframe_of(n), index)
    vs = np.asarray(st.sweeps[n].vertex_section)
    return region, (vs >= 0) & ~np.isin(vs, region)


def _carried(wf, E):
    """Section indices of the limbs an edit carried clear."""
    return np.array([j for c in E.doc["carried"] for p in LIMBS[c["limb"]][0]
                     for j in range(wf.parts[p][0], wf.parts[p][1] + 1)], int)


SECTIONS = ["torso:waist", "torso:chest", "arm_left:elbow", "arm_right:wrist", "leg_left:knee",
            "leg_right:thigh", "torso:crotch", "arm_left:hand"]


@pytest.mark.parametrize("section", SECTIONS)
@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_girth_follows_and_the_rest_is_untouched(st, section, scale):
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    i = wf.index(section)
    E = edit_structure(st, [Edit(section, scale=scale)])
    ew, es = E.wireframe_of(n), E.sweeps[n]
    # the edited girth: on the wire frame's contour and on the sweep's ring
    assert ring_girth(es, i) / ring_girth(sw, i) == pytest.approx(scale, rel=5e-3)
    per = lambda s: np.linalg.norm(np.diff(s, axis=0, append=s[:1]), axis=1).sum()  # noqa: E731
    from o3dbody.wireframe import contour_points
    assert per(contour_points(ew.sections[i])) / per(contour_points(wf.sections[i])) == \
        pytest.approx(scale, rel=5e-3)
    # outside the regions of equation (1) and the limbs carried clear:
    # bit-identical sections and vertices
    region, outside = _outside(st, i)
    assert len(region) >= 3
    carried = _carried(wf, E)
    outside &= ~np.isin(np.asarray(sw.vertex_section), carried)
    for j, (a, b) in enumerate(zip(ew.sections, wf.sections)):
        if j not in region and j not in carried:
            assert a is b
    assert np.array_equal(es.vertices[outside], sw.vertices[outside])
    # caps on other sections keep their vertices exactly
    lay = sweep_layout(n, float(wf.density))
    for name, info in lay.caps.items():
        ids = np.r_[[k for a, m in info["rings"] for k in range(a, a + m)], info["pole"]]
        if info["base"] != i and info["base"] not in carried:
            assert np.array_equal(es.vertices[ids], sw.vertices[ids]), name
    # inside: the assistants changed, smoothly (eq. (1) carries the change)
    inner = [j for j in region if j != i and not wf.sections[j].key]
    assert inner and all(not np.array_equal(ew.sections[j].radius, wf.sections[j].radius)
                         for j in inner)


@pytest.mark.parametrize("section", ["torso:waist", "torso:chest", "arm_left:elbow",
                                     "arm_right:elbow", "leg_left:knee", "leg_right:thigh"])
def test_twenty_percent_edits_keep_the_mesh_clean(st, section):
    n = st.primary
    sw = st.sweeps[n]
    for s in (0.8, 1.2):
        es = edit_structure(st, [Edit(section, scale=s)]).sweeps[n]
        moved = _moved(sw, es.vertices)
        base = mesh_report(sw.vertices, sw.triangles, near=moved)
        rep = mesh_report(es.vertices, es.triangles, near=moved)
        assert rep["watertight"]
        assert not (rep["crossing"] & ~base["crossing"]).any(), (section, s)
        assert not (rep["thin"] & ~base["thin"]).any(), (section, s)


@pytest.fixture(scope="module")
def close():
    return structure_of(o3dbody.process(str(CLOSE)))


def _new_defects(st, E):
    n = st.primary
    sw, es = st.sweeps[n], E.sweeps[n]
    moved = _moved(sw, es.vertices)
    base = mesh_report(sw.vertices, sw.triangles, near=moved)
    rep = mesh_report(es.vertices, es.triangles, near=moved)
    return (rep["watertight"], int((rep["crossing"] & ~base["crossing"]).sum()),
            int((rep["thin"] & ~base["thin"]).sum()))


def test_chest_grown_into_the_arms_carries_them_clear(close):
    """m_avg's chest x1.2 ran 17 triangles through the upper arms; now the
    arms turn out about the shoulders by the least angle that clears them,
    rigidly, and nothing else moves."""
    st = close
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    i = wf.index("torso:chest")
    # without the carry the edit does cross (the test can fail)
    bare = edit_structure(st, [Edit("chest", scale=1.2)], carry=False)
    assert bare.doc["carried"] == []
    assert _new_defects(st, bare)[1] > 0
    E = edit_structure(st, [Edit("chest", scale=1.2)])
    tight, cross, thin = _new_defects(st, E)
    assert tight and cross == 0 and thin == 0
    assert ring_girth(E.sweeps[n], i) / ring_girth(sw, i) == pytest.approx(1.2, rel=5e-3)
    limbs = {c["limb"]: c["angle"] for c in E.doc["carried"]}
    assert set(limbs) == {"arm_left", "arm_right"}
    assert all(0 < a < 10 for a in limbs.values())
    ew = E.wireframe_of(n)
    region = edit_region(wf, i)
    for side in ("left", "right"):
        a, b = wf.parts[f"arm_{side}"]
        # rigid: contours unchanged in their frames, distances between centres kept
        for j in range(a, b + 1):
            assert np.array_equal(ew.sections[j].radius, wf.sections[j].radius)
        C0 = np.array([s.centre for s in wf.sections[a:b + 1]])
        C1 = np.array([s.centre for s in ew.sections[a:b + 1]])
        np.testing.assert_allclose(np.linalg.norm(C1 - C1[0], axis=1),
                                   np.linalg.norm(C0 - C0[0], axis=1), atol=1e-12)
        # turned out (away from the mid-plane), about the shoulder joint
        sgn = 1.0 if side == "left" else -1.0
        assert sgn * (C1[-1, 0] - C0[-1, 0]) > 0.005
        p = st.joints[f"shoulder_{side}"]
        np.testing.assert_allclose(np.linalg.norm(C1 - p, axis=1),
                                   np.linalg.norm(C0 - p, axis=1), atol=1e-12)
        # the hand tip and elbow joint go with the arm
        for k in (f"elbow_{side}", f"hand_tip_{side}"):
            assert np.linalg.norm(E.joints[k] - p) == pytest.approx(
                np.linalg.norm(st.joints[k] - p), abs=1e-12)
            assert not np.array_equal(E.joints[k], st.joints[k])
        # the arm's samples clear the grown torso by the margin
        th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        from o3dbody.wireframe import contour_points
        P = np.vstack([contour_points(s, th) for s in ew.sections[a:b + 1]])
        g = tube_clearance([ew.sections[j] for j in region], P)
        assert g.min() >= 0.004 - 1e-9
    # everything but the edited regions and the arms is the same object
    carried = _carried(wf, E)
    assert all(x is y for j, (x, y) in enumerate(zip(ew.sections, wf.sections))
               if j not in region and j not in carried)
    keep = (np.asarray(sw.vertex_section) >= 0) & \
        ~np.isin(np.asarray(sw.vertex_section), np.r_[region, carried])
    assert np.array_equal(E.sweeps[n].vertices[keep], sw.vertices[keep])


def test_tube_clearance_of_a_cylinder():
    """The in-plane clearance test on an exact cylinder (radius 5 cm, two
    planes 10 cm apart): radial distance minus radius, inf off the slab."""
    from o3dbody.wireframe import WireSection
    from o3dbody.wireframe.model import ANGLES, PLAIN_AXES

    def sec(y, r):
        return WireSection(name="t", part="torso", key=True, label="x",
                           origin=np.array([0.0, y, 0.0]), normal=np.array([0.0, 1.0, 0.0]),
                           u=np.array([0.0, 0.0, 1.0]), v=np.array([1.0, 0.0, 0.0]),
                           centre=np.array([0.0, y, 0.0]), radius=np.full(ANGLES, r),
                           axes=PLAIN_AXES.copy())

    tube = [sec(0.0, 0.05), sec(0.1, 0.07)]
    P = np.array([[0.08, 0.05, 0.0], [0.0, 0.025, 0.03], [0.0, 0.2, 0.0], [0.06, 0.1, 0.0]])
    g = tube_clearance(tube, P)
    np.testing.assert_allclose(g[:2], [0.08 - 0.06, 0.03 - 0.055], atol=1e-12)
    assert np.isinf(g[2])
    assert g[3] == pytest.approx(0.06 - 0.07, abs=1e-12)


def test_shrunk_thigh_keeps_the_crotch_strip_angles(close):
    """m_avg's thigh x0.8 about its crotch-side point made two crotch-strip
    triangles under 10 deg (9.4); the pivot search keeps them above it."""
    st = close
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    i = wf.index("leg_left:thigh")
    old = build_sweep(edit_wireframe(wf, [Edit("thigh_left", scale=0.8)]), n,
                      shapes=st.shapes_of(n))
    from o3dbody.sweep import min_angles
    thin_old = (min_angles(old.vertices[old.triangles]) < 10) & \
        ~(min_angles(sw.vertices[sw.triangles]) < 10)
    assert thin_old.any()
    E = edit_structure(st, [Edit("thigh_left", scale=0.8)])
    tight, cross, thin = _new_defects(st, E)
    assert tight and cross == 0 and thin == 0
    assert ring_girth(E.sweeps[n], i) / ring_girth(sw, i) == pytest.approx(0.8, rel=5e-3)
    region, outside = _outside(st, i)
    assert np.array_equal(E.sweeps[n].vertices[outside], sw.vertices[outside])


def test_moved_hand_takes_its_cap_along(st):
    """The issue's case: arm_left:hand moved 10 cm used to move the ring but
    not the fingertip pole (cap rings squashed, thin triangles 24 -> 100)."""
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    lay = sweep_layout(n, float(wf.density))
    info = lay.caps["hand_left"]
    ids = np.r_[[k for a, m in info["rings"] for k in range(a, a + m)], info["pole"]]
    off = np.array([0.1, 0.0, 0.0])
    E = edit_structure(st, [Edit("arm_left:hand", offset=off)])
    np.testing.assert_allclose(E.sweeps[n].vertices[ids], sw.vertices[ids] + off, atol=1e-12)
    # the wire frame's cap data follow too: a sweep cast by rays agrees
    T = np.eye(4)
    T[:3, 3] = off
    moved = apply_edit(wf, wf.index("arm_left:hand"), T)
    np.testing.assert_allclose(moved.caps["hand_left"]["tip"], wf.caps["hand_left"]["tip"] + off,
                               atol=1e-12)
    rays = build_sweep(moved, n)
    np.testing.assert_allclose(rays.vertices[info["pole"]], sw.vertices[info["pole"]] + off,
                               atol=1e-12)
    base = mesh_report(sw.vertices, sw.triangles, near=np.zeros(len(sw.triangles), bool))
    for V in (E.sweeps[n].vertices, rays.vertices):
        rep = mesh_report(V, sw.triangles, near=_moved(sw, V))
        assert rep["thin"].sum() <= base["thin"].sum()
        assert not rep["crossing"].any()
    # the hand tip joint goes with its cap
    np.testing.assert_allclose(E.joints["hand_tip_left"], st.joints["hand_tip_left"] + off,
                               atol=1e-12)


def test_rotate_and_several_edits(st):
    n = st.primary
    wf = st.wireframe_of(n)
    i = wf.index("torso:chest")
    E = edit_structure(st, [Edit("chest", rotate=10.0, axis="u"),
                            Edit("knee_left", scale=1.1, offset=np.array([0.0, 0.0, 0.02]))])
    S0, S1 = wf.sections[i], E.wireframe_of(n).sections[i]
    turn = np.degrees(np.arccos(np.clip(S0.normal @ S1.normal, -1, 1)))
    assert turn == pytest.approx(10, abs=1e-6)
    np.testing.assert_allclose(S1.centre, S0.centre, atol=1e-12)
    k = wf.index("leg_left:knee")
    np.testing.assert_allclose(E.wireframe_of(n).sections[k].centre - wf.sections[k].centre,
                               [0, 0, 0.02], atol=1e-12)
    # the knee joint keeps its place in the section's parametric frame
    c = wf.sections[k].centre
    np.testing.assert_allclose(E.joints["knee_left"],
                               c + [0, 0, 0.02] + 1.1 * (st.joints["knee_left"] - c), atol=1e-9)
    rep = mesh_report(E.sweeps[n].vertices, E.sweeps[n].triangles,
                      near=_moved(st.sweeps[n], E.sweeps[n].vertices))
    assert rep["watertight"] and not rep["crossing"].any()


def test_edit_back_restores(st):
    n = st.primary
    E = edit_structure(edit_structure(st, [Edit("waist", scale=1.2)]),
                       [Edit("waist", scale=1 / 1.2)])
    np.testing.assert_allclose(E.sweeps[n].vertices, st.sweeps[n].vertices, atol=1e-12)


def test_section_names(st):
    wf = st.wireframe_of(st.primary)
    assert resolve_section(wf, "waist") == wf.index("torso:waist")
    assert resolve_section(wf, "elbow_right") == wf.index("arm_right:elbow")
    assert resolve_section(wf, "leg_left:knee") == wf.index("leg_left:knee")
    with pytest.raises(InputError, match="ambiguous"):
        resolve_section(wf, "elbow")
    with pytest.raises(InputError, match="no key section"):
        resolve_section(wf, "belly")
    for bad in (Edit("waist", scale=0.0), Edit("waist", rotate=120.0),
                Edit("waist", rotate=5.0, axis="w")):
        with pytest.raises(InputError):
            edit_structure(st, [bad])


def test_structure_file_round_trip(st, result):
    back = structure_from_bytes(structure_to_bytes(st))
    n = st.primary
    assert np.array_equal(back.sweeps[n].vertices, st.sweeps[n].vertices)
    wf = back.wireframe_of(n)
    # the loaded wire frame casts the same sweep as the run did, bit for bit
    assert np.array_equal(build_sweep(wf, n).vertices, result.sweep.vertices)
    a = edit_structure(back, [Edit("waist", scale=1.1)]).sweeps[n].vertices
    b = edit_structure(st, [Edit("waist", scale=1.1)]).sweeps[n].vertices
    assert np.array_equal(a, b)


def _ply_vertices(path):
    import open3d as o3d
    return np.asarray(o3d.io.read_triangle_mesh(str(path)).vertices)


def test_cli_edit_writes_a_viewable_bundle(bundle, st, tmp_path, capsys):
    out = tmp_path / "edited"
    rc = main(["edit", str(bundle), "--section", "waist", "--scale", "1.1",
               "--section", "elbow_left", "--offset", "0", "0", "0.03", "--out", str(out),
               "--quiet"])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "body.json").read_text())
    from o3dbody.io.schema import validate
    validate(doc)
    assert doc["derived"]["edits"][0] == {"section": "waist", "scale": 1.1,
                                          "offset": [0.0, 0.0, 0.0], "rotate": 0.0, "axis": "u"}
    for c in doc["derived"]["carried"]:     # limbs turned clear, input frame
        assert c["limb"].startswith(("arm_", "leg_")) and 0 < c["angle_deg"] <= 30
        assert len(c["pivot"]) == 3
    assert doc["sweep"]["vertices"] == len(st.sweeps[st.primary].vertices)
    # the files on disk: input frame and units; the waist ring's girth x1.1
    V0, V1 = _ply_vertices(bundle / "sweep.ply"), _ply_vertices(out / "sweep.ply")
    sw = st.sweeps[st.primary]
    i = st.wireframe_of(st.primary).index("torso:waist")
    ids = np.flatnonzero(np.asarray(sw.vertex_section) == i)[:st.primary]
    per = lambda R: np.linalg.norm(R - np.roll(R, -1, 0), axis=1).sum()  # noqa: E731
    assert per(V1[ids]) / per(V0[ids]) == pytest.approx(1.1, rel=5e-3)
    from o3dbody.viz.scene import scene_from_outputs
    scene = scene_from_outputs(out, with_raw=False)
    assert dict((l.name, l.count) for l in scene.layers)["sweep"] == len(sw.triangles)
    # and it can be edited again
    rc = main(["edit", str(out), "--section", "waist", "--scale", str(1 / 1.1),
               "--out", str(tmp_path / "back"), "--quiet"])
    assert rc == 0
    V2 = _ply_vertices(tmp_path / "back" / "sweep.ply")
    assert per(V2[ids]) / per(V0[ids]) == pytest.approx(1.0, abs=1e-9)


def test_cli_rebuilds_a_folder_without_structure(bundle, tmp_path, capsys):
    """A folder an older run wrote (no structure.npz): rebuilt from its input."""
    import shutil
    old = tmp_path / "old"
    shutil.copytree(bundle, old)
    (old / "structure.npz").unlink()
    assert main(["edit", str(old), "--section", "waist", "--scale", "1.1", "--out",
                 str(tmp_path / "a"), "--quiet"]) == 0
    assert main(["edit", str(bundle), "--section", "waist", "--scale", "1.1", "--out",
                 str(tmp_path / "b"), "--quiet"]) == 0
    a, b = (tmp_path / d / "sweep.ply" for d in "ab")
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("argv, code, words", [
    (["--section", "belly", "--scale", "1.1"], 3, "no key section"),
    (["--section", "elbow", "--scale", "1.1"], 3, "ambiguous"),
    (["--section", "waist", "--scale", "0"], 3, "--scale"),
    (["--scale", "1.1"], 2, "must follow a --section"),
    (["--section", "waist", "--scale", "x"], 2, "number"),
    ([], 3, "no edit"),
])
def test_cli_errors(bundle, tmp_path, capsys, argv, code, words):
    out = tmp_path / "new"
    try:
        rc = main(["edit", str(bundle), *argv, "--out", str(out)])
    except SystemExit as e:                       # usage errors: argparse's exit 2
        rc = e.code
    err = capsys.readouterr().err
    assert rc == code
    assert words in err and len(err.strip().splitlines()) == 1
    assert not (out / "body.json").exists()


def test_cli_not_a_bundle(tmp_path, capsys):
    rc = main(["edit", str(tmp_path), "--section", "waist", "--scale", "1.1",
               "--out", str(tmp_path / "x")])
    assert rc == 3 and "body.json" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_read_structure_of_bundle(bundle, st):
    back = read_structure(bundle)
    assert back.resolutions == st.resolutions
    assert np.array_equal(back.sweeps[st.primary].vertices, st.sweeps[st.primary].vertices)


#: Thighs that touch (their contact unseen) and arms that touch the torso.
TOUCHING_THIGHS = ROOT / "data" / "bodies" / "m_heavy_thighs_abd35_elb2_booth.ply"
TOUCHING_ARMS = ROOT / "data" / "bodies" / "m_muscular_abd20.ply"


@pytest.fixture(scope="module")
def thighs():
    return structure_of(o3dbody.process(str(TOUCHING_THIGHS)))


@pytest.mark.parametrize("section,scale", [("thigh_right", 1.2), ("thigh_left", 0.8),
                                           ("knee_left", 1.2), ("thigh_right", 0.8)])
def test_touching_thighs_keep_the_crotch_strips(thighs, section, scale):
    """m_heavy_thighs' crotch strips have triangles of 10.01 and 10.07 deg:
    before the thigh pivot counted per triangle, the growing thigh searched
    its inner side and the seam was re-spaced, these edits (and the turn of
    the other leg they carry) took them under 10."""
    st = thighs
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    E = edit_structure(st, [Edit(section, scale=scale)])
    tight, cross, thin = _new_defects(st, E)
    assert tight and cross == 0 and thin == 0, (section, scale, E.doc["carried"])
    i = resolve_section(wf, section)
    assert ring_girth(E.sweeps[n], i) / ring_girth(sw, i) == pytest.approx(scale, rel=5e-3)
    skip = np.r_[edit_region(wf, i), _carried(wf, E)]
    vs = np.asarray(sw.vertex_section)
    keep = (vs >= 0) & ~np.isin(vs, skip)
    assert np.array_equal(E.sweeps[n].vertices[keep], sw.vertices[keep])


def test_seam_re_spaced_where_a_strip_triangle_thins(st):
    """f_avg's back half-seam with its last vertex slid to 97 % of its chord
    (next to the trunk ring's back point): strip triangles go under 10 deg;
    ease_seam slides the half-seam's vertices along the chord (nothing else
    moves) until none of those that had 10 deg is under it."""
    from dataclasses import replace

    from o3dbody.deform.seam import ease_seam
    from o3dbody.sweep import min_angles

    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    lay = sweep_layout(n, float(wf.density))
    V = sw.vertices.copy()
    ks = n // 8
    c, end = lay.crotch, V[lay.ring_start[wf.parts["torso"][0]] + n // 4]
    last = c + ks
    ch = end - V[c]
    f = (V[last] - V[c]) @ ch / (ch @ ch)
    V[last] += (0.97 - f) * ch
    squeezed = replace(sw, vertices=V)
    a0 = min_angles(sw.vertices[sw.triangles])
    assert ((min_angles(V[sw.triangles]) < 10) & (a0 >= 10)).any()
    eased = ease_seam(wf, squeezed, sw)
    assert not ((min_angles(eased.vertices[sw.triangles]) < 10) & (a0 >= 10)).any()
    moved = np.flatnonzero((eased.vertices != V).any(axis=1))
    assert len(moved) and np.all((moved > c) & (moved <= c + ks))      # the back half-seam
    # each stays on its place off the chord: only its position along it changed
    for v in moved:
        d0 = V[v] - V[c] - ((V[v] - V[c]) @ ch / (ch @ ch)) * ch
        d1 = eased.vertices[v] - V[c] - ((eased.vertices[v] - V[c]) @ ch / (ch @ ch)) * ch
        np.testing.assert_allclose(d1, d0, atol=1e-12)
    # nothing thinned: the sweep itself comes back
    assert ease_seam(wf, sw, sw) is sw


def test_arm_touching_the_torso_is_kept_out_of_it():
    """m_muscular_abd20's left arm touches the torso under the chest, its
    inner points labelled torso: the torso ring there bulged 12 cm into the
    arm and the unedited sweep crossed itself on 94 triangles. The rings
    between the waist and the chest now stop at the armpits' sagittal
    planes (ARM_APART spacings out); the elbow x0.8 edit that crossed stays
    clean."""
    from o3dbody.deform.quality import crossing_triangles
    from o3dbody.tolerances import ARM_APART
    from o3dbody.wireframe import contour_points
    from o3dbody.wireframe.model import THETA

    st = structure_of(o3dbody.process(str(TOUCHING_ARMS)))
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    assert not crossing_triangles(sw.vertices, sw.triangles).any()
    pit = {s: np.asarray(getattr(st.landmarks[f"armpit_{s}"], "position",
                                 st.landmarks[f"armpit_{s}"]), float) for s in ("left", "right")}
    a, b = wf.parts["torso"]
    yw, yc = (wf.sections[wf.index(f"torso:{k}")].origin[1] for k in ("waist", "chest"))
    between = [s for s in wf.sections[a:b + 1] if yw < s.origin[1] < yc]
    assert between
    lim = ARM_APART * wf.spacing + 1e-6
    for s in between:
        x = contour_points(s, THETA)[:, 0]                 # its own samples
        assert x.max() <= pit["left"][0] + lim and x.min() >= pit["right"][0] - lim, s.name
    E = edit_structure(st, [Edit("elbow_left", scale=0.8)])
    tight, cross, thin = _new_defects(st, E)
    assert tight and cross == 0 and thin == 0


#: A body whose armpits were found 3 cm apart in height (the left one low).
TILTED_PITS = ROOT / "data" / "bodies" / "m_muscular_abd15_elb8_remesh.ply"


def test_chest_grown_under_tilted_armpits_stays_clean():
    """m_muscular_abd15's armpits differ by about 3 cm in height: the chest
    ring sat 6 mm under the lower one, the ring between 3 mm, and chest
    x1.2 made 3 triangles under 10 deg there. The chest now keeps 0.75 g
    under the lower armpit (o3dbody.wireframe.build)."""
    st = structure_of(o3dbody.process(str(TILTED_PITS)))
    n = st.primary
    wf, sw = st.wireframe_of(n), st.sweeps[n]
    i = wf.index("torso:chest")
    for scale in (1.2, 0.8):
        E = edit_structure(st, [Edit("torso:chest", scale=scale)])
        tight, cross, thin = _new_defects(st, E)
        assert tight and cross == 0 and thin == 0, (scale, E.doc["carried"])
        assert ring_girth(E.sweeps[n], i) / ring_girth(sw, i) == pytest.approx(scale, rel=5e-3)
        skip = np.r_[edit_region(wf, i), _carried(wf, E)]
        vs = np.asarray(sw.vertex_section)
        keep = (vs >= 0) & ~np.isin(vs, skip)
        assert np.array_equal(E.sweeps[n].vertices[keep], sw.vertices[keep])
