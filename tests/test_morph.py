"""Morphing (issue 13, item 2): section by section between two bodies; t=0
and t=1 give A and B exactly; stature, volume and girths vary monotonically;
no self-intersection on child <-> adult, slim <-> heavy and arm-pose pairs;
the ``o3dbody morph`` command.

Bodies run at resolution 16 (module fixture) so that Open3D's all-pairs
self-intersection test stays quick.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import o3dbody
import o3dbody.deform.files  # noqa: F401  (structure.npz writer)
from o3dbody.cli import main
from o3dbody.deform import morph_structures, structure_of
from o3dbody.deform.morph import section_parents
from o3dbody.deform.quality import crossing_triangles, ring_girth, stature, volume
from o3dbody.errors import InputError
from o3dbody.io.bundle import write_bundle

ROOT = Path(__file__).resolve().parent.parent
RES = 16
NAMES = ["c_boy_9y", "m_avg", "f_slim_short", "f_heavy", "m_avg_abd70"]
PAIRS = [("c_boy_9y", "m_avg"), ("f_slim_short", "f_heavy"), ("m_avg", "m_avg_abd70")]


@pytest.fixture(scope="module")
def results():
    return {n: o3dbody.process(str(ROOT / "data" / "bodies" / f"{n}.ply"), resolution=RES)
            for n in NAMES}


@pytest.fixture(scope="module")
def structs(results):
    return {n: structure_of(r) for n, r in results.items()}


def _monotone(x, rel=1e-4):
    """Monotone up to ``rel`` of the value: two poses of one body differ in
    stature by 0.1 mm (m_avg -> m_avg_abd70: 1729.27 ... 1729.86 mm, one step
    0.07 mm back), far below the sweep's accuracy."""
    x = np.asarray(x, float)
    d = np.diff(x)
    tol = rel * float(np.abs(x).max())
    return bool((d >= -tol).all() or (d <= tol).all())


@pytest.mark.parametrize("a, b", PAIRS)
def test_ends_are_exact_and_measures_monotone(structs, a, b):
    A, B = structs[a], structs[b]
    assert np.array_equal(morph_structures(A, B, 0.0).sweeps[RES].vertices, A.sweeps[RES].vertices)
    assert np.array_equal(morph_structures(A, B, 1.0).sweeps[RES].vertices, B.sweeps[RES].vertices)
    # continuity at the ends: no jump between t = 0 and the first step
    near = morph_structures(A, B, 1e-9).sweeps[RES].vertices
    assert np.abs(near - A.sweeps[RES].vertices).max() < 1e-6
    wf = A.wireframe_of(RES)
    secs = [wf.index(k) for k in ("torso:waist", "torso:chest", "leg_left:knee",
                                  "arm_right:elbow")]
    H, Vol, G = [], [], []
    for t in np.linspace(0.0, 1.0, 6):
        M = morph_structures(A, B, t)
        sw = M.sweeps[RES]
        assert np.array_equal(sw.triangles, A.sweeps[RES].triangles)
        H.append(stature(sw))
        Vol.append(volume(sw))
        G.append([ring_girth(sw, i) for i in secs])
    assert _monotone(H) and _monotone(Vol)
    if a == "c_boy_9y" or a == "f_slim_short":                 # bodies that differ: strictly
        assert _monotone(H, 0.0) and _monotone(Vol, 0.0)
    G = np.array(G)
    for k in range(G.shape[1]):
        assert _monotone(G[:, k]), k


@pytest.mark.parametrize("a, b", PAIRS)
def test_no_self_intersection(structs, a, b):
    A, B = structs[a], structs[b]
    for t in (0.3, 0.6):
        sw = morph_structures(A, B, t).sweeps[RES]
        assert not crossing_triangles(sw.vertices, sw.triangles).any(), t


def test_arms_swing_about_the_shoulder(structs):
    """m_avg (arms about 45 deg out) -> m_avg_abd70: the arms keep their
    length and swing; a vertex lerp in world space shortens them."""
    A, B = structs["m_avg"], structs["m_avg_abd70"]
    wf = A.wireframe_of(RES)
    a, b = wf.parts["arm_left"]

    def arm_length(secs):
        C = np.array([s.centre for s in secs[a:b + 1]])
        return float(np.linalg.norm(np.diff(C, axis=0), axis=1).sum())

    la, lb = arm_length(A.wireframe_of(RES).sections), arm_length(B.wireframe_of(RES).sections)
    M = morph_structures(A, B, 0.5)
    lm = arm_length(M.wireframe_of(RES).sections)
    assert min(la, lb) - 1e-3 <= lm <= max(la, lb) + 1e-3
    # the elbow's section centre on the arc, not the chord: as far from the
    # shoulder section as in A and B
    sh = wf.index("torso:shoulder")
    el = wf.index("arm_left:elbow")
    d = lambda st: np.linalg.norm(st.wireframe_of(RES).sections[el].centre  # noqa: E731
                                  - st.wireframe_of(RES).sections[sh].centre)
    assert min(d(A), d(B)) - 2e-3 <= d(M) <= max(d(A), d(B)) + 2e-3
    chord = np.linalg.norm(0.5 * (A.wireframe_of(RES).sections[el].centre
                                  + B.wireframe_of(RES).sections[el].centre)
                           - 0.5 * (A.wireframe_of(RES).sections[sh].centre
                                    + B.wireframe_of(RES).sections[sh].centre))
    assert chord < d(M) - 2e-3
    # joints along: the elbow joint sits in its morphed section
    S = M.wireframe_of(RES).sections[el]
    assert abs((M.joints["elbow_left"] - S.centre) @ S.normal) < 0.02


def test_parents_come_first(structs):
    par = section_parents(structs["m_avg"].wireframe_of(RES))
    assert (par < np.arange(len(par))).all() and (par == -1).sum() == 1


def test_incompatible_bodies(results, structs):
    from dataclasses import replace
    from o3dbody.pipeline import sweep_at
    wf8, sw8 = sweep_at(results["c_boy_9y"], 8)
    r8 = replace(results["c_boy_9y"], wireframe=wf8, sweep=sw8)
    with pytest.raises(InputError, match="resolution"):
        morph_structures(structs["m_avg"], structure_of(r8), 0.5)
    with pytest.raises(InputError, match="0 .. 1"):
        morph_structures(structs["m_avg"], structs["f_heavy"], 1.5)


@pytest.fixture(scope="module")
def bundles(results, tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    out = {}
    for n in ("c_boy_9y", "m_avg"):
        out[n] = root / n
        write_bundle(results[n], out[n])
    return out


def test_cli_steps(bundles, structs, tmp_path, capsys):
    out = tmp_path / "morph"
    rc = main(["morph", str(bundles["c_boy_9y"]), str(bundles["m_avg"]), "--steps", "3",
               "--out", str(out), "--quiet"])
    assert rc == 0, capsys.readouterr().err
    steps = sorted(p.name for p in out.iterdir())
    assert steps == ["step_000", "step_001", "step_002"]
    # the ends are the runs' own sweep files, byte for byte
    assert (out / "step_000" / "sweep.ply").read_bytes() == \
        (bundles["c_boy_9y"] / "sweep.ply").read_bytes()
    assert (out / "step_002" / "sweep.ply").read_bytes() == \
        (bundles["m_avg"] / "sweep.ply").read_bytes()
    doc = json.loads((out / "step_001" / "body.json").read_text())
    from o3dbody.io.schema import validate
    validate(doc)
    assert doc["derived"]["morph"] == {"t": 0.5}
    from o3dbody.viz.scene import scene_from_outputs
    layers = dict((l.name, l.count) for l in scene_from_outputs(out / "step_001").layers)
    assert layers["sweep"] == len(structs["m_avg"].sweeps[RES].triangles)
    assert layers["joints"] > 10


def test_cli_t_and_errors(bundles, tmp_path, capsys):
    out = tmp_path / "half"
    assert main(["morph", str(bundles["c_boy_9y"]), str(bundles["m_avg"]), "--t", "0.25",
                 "--out", str(out), "--quiet"]) == 0
    assert (out / "body.json").is_file()
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(["morph", str(bundles["c_boy_9y"]), str(bundles["m_avg"]), "--t", "1.5",
              "--out", str(tmp_path / "x")])
    assert e.value.code == 2 and "--t" in capsys.readouterr().err
    rc = main(["morph", str(bundles["c_boy_9y"]), str(tmp_path / "nothing"), "--t", "0.5",
               "--out", str(tmp_path / "y")])
    err = capsys.readouterr().err
    assert rc == 3 and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "y").exists()
