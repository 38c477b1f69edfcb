#!/usr/bin/env python
"""Section edits, morphs and several resolutions on the bundled bodies.

    python -m benchmarks.bench_deform [--bodies NAME ...] [--markdown]

1. Edits: every body, key sections of the torso (pelvis, waist, chest),
   arms (elbow, wrist) and legs (thigh, knee), left and right, scaled by
   0.8 and 1.2: girth ratio of the edited ring (asked: the factor), the
   limbs carried clear and by how much, whether every section outside the
   edited regions and the carried limbs and every other cap is
   bit-identical (and how many edits change one outside the regions alone),
   triangles crossing another one (Open3D's exact test) and thin ones
   (< 10 deg) that the original did not have, watertightness, and the
   edit's time (wire frame + carry + sweep, after loading).
2. The hand cap: arm_left:hand moved 10 cm, caps as before this work
   (apply_edit without moving the cap data) and now.
3. Morphs at t = 0, 0.1 ... 1: child <-> adult, slim <-> heavy, different
   arm poses: t = 0/1 exact, stature, volume and girths monotone, crossing
   triangles, time per step; the same pairs by vertex lerp in world space
   for comparison.
4. ``process(resolution=(8, 16, 32))`` against three runs.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
EDITS = ["torso:pelvis", "torso:waist", "torso:chest", "arm_left:elbow", "arm_right:elbow",
         "arm_left:wrist", "arm_right:wrist", "leg_left:thigh", "leg_right:thigh",
         "leg_left:knee", "leg_right:knee"]
PAIRS = [("c_boy_9y", "m_avg", "child-adult"), ("c_girl_8y", "f_avg", "child-adult"),
         ("f_slim_short", "f_heavy", "slim-heavy"), ("m_slim_tall", "m_heavy", "slim-heavy"),
         ("m_avg", "m_avg_abd70", "arm pose"), ("f_avg", "f_avg_abd30_flexp10", "arm pose"),
         ("c_boy_9y", "c_boy_9y_abd60_flexp5", "arm pose"),
         ("f_avg_abd20_elb3_booth", "f_slim_short_abd55_flexm10", "arm pose")]


def _monotone(x) -> bool:
    d = np.diff(np.asarray(x, float))
    tol = 1e-9 * max(1.0, float(np.abs(x).max()))
    return bool((d >= -tol).all() or (d <= tol).all())


def _struct(name, cache):
    import o3dbody
    from o3dbody.deform import structure_of

    if name not in cache:
        cache[name] = structure_of(o3dbody.process(str(ROOT / "data" / "bodies" / f"{name}.ply")))
    return cache[name]


def _same_outside(E, st, n, skip) -> bool:
    """Whether every section not in ``skip`` and its sweep vertices are
    bit-identical in the edited structure ``E``."""
    sw, esw = st.sweeps[n], E.sweeps[n]
    vsec = np.asarray(sw.vertex_section)
    out = ~np.isin(vsec, skip) & (vsec >= 0)
    ok = bool(np.array_equal(esw.vertices[out], sw.vertices[out]))
    return ok and all(np.array_equal(a, b) for j, (a, b) in
                      enumerate(zip(E.wireframe_of(n).sections, st.wireframe_of(n).sections))
                      if j not in skip)


def bench_edits(names, cache, rows):
    from o3dbody.deform import Edit, edit_structure
    from o3dbody.deform.edit import edit_region
    from o3dbody.deform.quality import mesh_report, ring_girth

    from o3dbody.deform.carry import LIMBS

    worst = {"girth": 0.0, "cross": 0, "thin": 0, "leak": 0, "changed": 0, "changed_strict": 0,
             "carried": 0, "angles": [], "t": []}
    for name in names:
        st = _struct(name, cache)
        n = st.primary
        wf, sw = st.wireframe_of(n), st.sweeps[n]
        for sec in EDITS:
            i = wf.index(sec)
            region = edit_region(wf, i)
            for s in (0.8, 1.2):
                t = time.perf_counter()
                E = edit_structure(st, [Edit(sec, scale=s)])
                dt = time.perf_counter() - t
                esw = E.sweeps[n]
                carried = E.doc.get("carried", [])
                # the sections of the limbs the edit carried clear turn rigidly
                limb = np.array([j for c in carried for p in LIMBS[c["limb"]][0]
                                 for j in range(wf.parts[p][0], wf.parts[p][1] + 1)], int)
                g = ring_girth(esw, i) / ring_girth(sw, i)

                same = _same_outside(E, st, n, np.union1d(region, limb))
                strict = _same_outside(E, st, n, region)
                moved = (esw.vertices != sw.vertices).any(axis=1)[sw.triangles].any(axis=1)
                rep = mesh_report(esw.vertices, esw.triangles, near=moved)
                # what crossed or was thin there before the edit does not count
                base = mesh_report(sw.vertices, sw.triangles, near=moved)
                cross = int((rep["crossing"] & ~base["crossing"]).sum())
                thin = int((rep["thin"] & ~base["thin"]).sum())
                worst["girth"] = max(worst["girth"], abs(g / s - 1))
                worst["cross"] += cross > 0
                worst["thin"] += thin > 0
                worst["leak"] += not rep["watertight"]
                worst["changed"] += not same
                worst["changed_strict"] += not strict
                worst["carried"] += bool(carried)
                worst["angles"] += [c["angle"] for c in carried]
                worst["t"].append(dt)
                if cross or thin or not rep["watertight"] or not same or carried:
                    rows.append([name, sec, f"{s:.1f}", f"{g:.5f}", str(same),
                                 " ".join(f"{c['limb']} {c['angle']:.1f}" for c in carried)
                                 or "-", str(cross), str(thin), str(rep["watertight"]),
                                 f"{dt * 1e3:.0f}"])
    return worst


def bench_edit_times(names, cache) -> str:
    """The edits of :func:`bench_edits` timed alone (no mesh checks in
    between), after one warm-up edit per body."""
    from o3dbody.deform import Edit, edit_structure

    ts, tc = [], []
    for name in names:
        st = _struct(name, cache)
        edit_structure(st, [Edit("torso:waist", scale=1.1)])
        for sec in EDITS:
            for s in (0.8, 1.2):
                t = time.perf_counter()
                E = edit_structure(st, [Edit(sec, scale=s)])
                dt = 1e3 * (time.perf_counter() - t)
                ts.append(dt)
                if E.doc.get("carried"):
                    tc.append(dt)
    ts, tc = np.array(ts), np.array(tc or [0.0])
    return (f"edits timed alone: {len(ts)}, median {np.median(ts):.0f} ms, p95 "
            f"{np.percentile(ts, 95):.0f}, max {ts.max():.0f}; carrying a limb: median "
            f"{np.median(tc):.0f}, max {tc.max():.0f}; over 200 ms: {int((ts > 200).sum())}")


def bench_hand(cache):
    from o3dbody.deform.quality import mesh_report
    from o3dbody.sweep import build_sweep, sweep_layout
    from o3dbody.wireframe import apply_edit

    st = _struct("f_avg", cache)
    n = st.primary
    wf = st.wireframe_of(n)
    i = wf.index("arm_left:hand")
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.0, 0.0]
    new = apply_edit(wf, i, T)
    old = replace(new, caps=wf.caps, points=wf.points)           # the caps' data left behind
    lay = sweep_layout(n, float(wf.density))
    info = lay.caps["hand_left"]
    out = []
    for tag, w, kw in (("original", wf, {}), ("before (caps left)", old, {}),
                       ("now, rays", new, {}), ("now, parametric", new,
                                                {"shapes": st.shapes_of(n)})):
        sw = build_sweep(w, n, **kw)
        V = sw.vertices
        a, m = info["rings"][0]
        pole = V[info["pole"]]
        ring_r = float(np.linalg.norm(V[a:a + m] - V[a:a + m].mean(0), axis=1).mean())
        rep = mesh_report(V, sw.triangles, near=(V != st.sweeps[n].vertices).any(axis=1)[
            sw.triangles].any(axis=1) if tag != "original" else None)
        moved = float(np.linalg.norm(pole - st.sweeps[n].vertices[info["pole"]]))
        out.append([tag, f"{100 * ring_r:.2f}", f"{100 * moved:.2f}",
                    str(int(rep["thin"].sum())), str(int(rep["crossing"].sum()))])
    return out


def bench_morphs(cache, names=None):
    from o3dbody.deform import morph_structures
    from o3dbody.deform.quality import mesh_report, ring_girth, stature, volume

    rows = []
    for a, b, kind in PAIRS:
        if names is not None and not (a in names and b in names):
            continue
        A, B = _struct(a, cache), _struct(b, cache)
        n = A.primary
        wf = A.wireframe_of(n)
        secs = [wf.index(k) for k in ("torso:waist", "torso:chest", "leg_left:knee")]
        H, Vol, G, cross, lerp_cross, ts = [], [], [], 0, 0, []
        for t in np.linspace(0, 1, 11):
            t0 = time.perf_counter()
            M = morph_structures(A, B, t)
            if 0 < t < 1:
                ts.append(time.perf_counter() - t0)
            sw = M.sweeps[n]
            H.append(stature(sw))
            Vol.append(volume(sw))
            G.append([ring_girth(sw, i) for i in secs])
            if round(10 * t) == 5:
                cross = max(cross, int(mesh_report(sw.vertices, sw.triangles)["crossing"].sum()))
                L = (1 - t) * A.sweeps[n].vertices + t * B.sweeps[n].vertices
                lerp_cross = max(lerp_cross, int(mesh_report(L, sw.triangles)["crossing"].sum()))
        exact = bool(np.array_equal(morph_structures(A, B, 0.0).sweeps[n].vertices,
                                    A.sweeps[n].vertices)
                     and np.array_equal(morph_structures(A, B, 1.0).sweeps[n].vertices,
                                        B.sweeps[n].vertices))
        G = np.array(G)
        mono = _monotone(H) and _monotone(Vol) and all(_monotone(G[:, k]) for k in range(3))
        rows.append([f"{a} -> {b}", kind, str(exact), str(_monotone(H)), str(_monotone(Vol)),
                     str(all(_monotone(G[:, k]) for k in range(3))), str(cross), str(lerp_cross),
                     f"{1e3 * float(np.median(ts)):.0f}", f"{1e3 * max(ts):.0f}"])
        del mono
    return rows


def bench_resolutions():
    import o3dbody

    p = str(ROOT / "data" / "bodies" / "f_avg.ply")
    t = time.perf_counter()
    o3dbody.process(p, resolution=(8, 16, 32))
    both = time.perf_counter() - t
    t = time.perf_counter()
    for n in (8, 16, 32):
        o3dbody.process(p, resolution=n)
    three = time.perf_counter() - t
    return both, three


def main(argv=None) -> int:
    from benchmarks.bench_sweep import print_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bodies", nargs="*", default=None, help="bundled body names (default all)")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--edits-only", action="store_true", help="skip the morphs and resolutions")
    ap.add_argument("--timing", action="store_true",
                    help="only time the edits (no mesh checks), then stop")
    ap.add_argument("--per-body", action="store_true",
                    help="also a line per body (edits creating crossings / thin triangles ...)")
    a = ap.parse_args(argv)
    names = a.bodies or sorted(p.stem for p in (ROOT / "data" / "bodies").glob("*.ply"))
    cache: dict = {}
    if a.timing:
        print(bench_edit_times(names, cache))
        return 0
    rows: list = []
    per = {}
    for name in names:
        per[name] = bench_edits([name], cache, rows)
    w = {k: (max(v[k] for v in per.values()) if k == "girth" else
             sum((v[k] for v in per.values()), [] if k in ("t", "angles") else 0))
         for k in next(iter(per.values()))}
    nedit = len(w["t"])
    print(f"edits: {nedit} ({len(names)} bodies x {len(EDITS)} sections x 0.8/1.2); "
          f"worst girth error {100 * w['girth']:.4f} %; creating crossing triangles "
          f"{w['cross']}, thin triangles {w['thin']}; not watertight {w['leak']}; time median "
          f"{1e3 * float(np.median(w['t'])):.0f} ms, max {1e3 * max(w['t']):.0f} ms")
    ang = w["angles"] or [0.0]
    print(f"edits carrying a limb clear: {w['carried']} (turn median {np.median(ang):.1f}, max "
          f"{max(ang):.1f} deg); edits changing a section outside their regions and carried "
          f"limbs {w['changed']}; outside their regions alone {w['changed_strict']}")
    if rows:
        print_table(["body", "section", "scale", "girth", "outside same", "carried (deg)",
                     "new crossing", "new thin", "watertight", "ms"], rows, a.markdown)
    if a.per_body:
        print()
        print("per body (of its 22 edits):")
        print_table(["body", "creating crossings", "creating thin", "worst girth error %",
                     "outside regions + carried same", "watertight", "carrying", "ms median",
                     "ms max"],
                    [[k, str(v["cross"]), str(v["thin"]), f"{100 * v['girth']:.4f}",
                      str(len(v["t"]) - v["changed"]), str(len(v["t"]) - v["leak"]),
                      str(v["carried"]), f"{1e3 * float(np.median(v['t'])):.0f}",
                      f"{1e3 * max(v['t']):.0f}"] for k, v in per.items()], a.markdown)
    print()
    print("hand cap, arm_left:hand moved 10 cm (f_avg):")
    print_table(["caps", "ring 1 radius cm", "pole moved cm", "thin < 10 deg", "crossing"],
                bench_hand(cache), a.markdown)
    if a.edits_only:
        return 0
    print()
    print("morphs, t = 0, 0.1 ... 1:")
    print_table(["pair", "kind", "t=0/1 exact", "stature mono", "volume mono", "girths mono",
                 "crossing (max)", "world lerp crossing", "step ms (median)", "max"],
                bench_morphs(cache, None if a.bodies is None else set(names)), a.markdown)
    print()
    both, three = bench_resolutions()
    print(f"f_avg: process(resolution=(8, 16, 32)) {both:.2f} s; three runs {three:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
