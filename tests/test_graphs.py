"""The graph labellings against their reference: slab_components gives
the components of the KD-tree's link pairs, exactly."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from o3dbody.geometry.graphs import components, slab_components


def _reference(xy, slab, gap):
    """The KD-tree's pairs within ``gap`` (slabs set far apart) and the
    union-find over them."""
    far = 4.0 * (float(np.abs(xy).max()) + gap)
    pr = cKDTree(np.column_stack([xy, slab * far]), balanced_tree=False,
                 compact_nodes=False).query_pairs(gap, output_type="ndarray")
    return components(len(xy), pr[:, 0], pr[:, 1])


def _slabs(rng, kind):
    ns = int(rng.integers(1, 6))
    sp = float(rng.uniform(0.003, 0.01))
    gap = 2.5 * sp
    ps = []
    for _ in range(ns):
        m = int(rng.integers(6, 900))
        if kind == 0:      # noisy open and closed curves, stray points
            t = np.sort(rng.uniform(0, 2 * np.pi * rng.uniform(0.3, 1), m))
            r = rng.uniform(0.05, 0.3)
            p = np.c_[r * np.cos(t) * rng.uniform(0.5, 1.5), r * np.sin(t)]
            p = np.concatenate([p + rng.normal(0, sp, (m, 2)),
                                rng.uniform(-0.3, 0.3, (int(rng.integers(0, 30)), 2))])
        elif kind == 1:    # clouds near the density where components merge
            p = rng.uniform(-1, 1, (m, 2)) * np.sqrt(m) * gap * rng.uniform(0.3, 0.8)
        else:              # a lattice spaced exactly gap (dyadic), duplicates
            gap = 2.0 ** -int(rng.integers(5, 9))
            g = rng.integers(-20, 20, (m, 2)) * gap
            p = np.concatenate([g, g[: m // 10]])
        ps.append(p[rng.permutation(len(p))])
    xy = np.concatenate(ps)
    slab = np.repeat(np.arange(ns), [len(p) for p in ps])
    return xy, slab, gap


@pytest.mark.parametrize("kind", [0, 1, 2])
def test_slab_components_are_the_kd_trees(kind):
    rng = np.random.default_rng(40 + kind)
    merged = 0
    for _ in range(60):
        xy, slab, gap = _slabs(rng, kind)
        want = _reference(xy, slab, gap)
        got = slab_components(xy, slab, gap)
        assert np.array_equal(got, want)
        merged += len(np.unique(want)) < len(want)
    assert merged > 30                       # the cases do link points


def test_slab_components_decide_the_link_distance_as_the_kd_tree():
    """Pairs at gap * (1 + k eps), k = -4 .. 4: linked or not as the KD-tree
    decides them."""
    rng = np.random.default_rng(7)
    gap = 0.0173
    p = rng.uniform(-0.3, 0.3, (300, 2)) + 2.0
    th = rng.uniform(0, 2 * np.pi, 300)
    parts = [p]
    for k in range(-4, 5):
        r = gap * (1 + k * np.finfo(float).eps)
        parts.append(p + np.c_[r * np.cos(th), r * np.sin(th)])
    xy = np.concatenate(parts)
    xy = xy[rng.permutation(len(xy))]
    slab = np.zeros(len(xy), np.int64)
    assert np.array_equal(slab_components(xy, slab, gap), _reference(xy, slab, gap))


def test_a_pair_at_the_link_distance_to_the_last_bit():
    """3-4-5 pairs on a dyadic grid are exactly 5 units apart: with the link
    distance a few ulps either side of that, each pair is linked or not as
    the KD-tree decides."""
    u = 2.0 ** -9
    base = np.arange(40)[:, None] * np.array([[16 * u, 0.0]])      # 16 units apart
    xy = np.concatenate([base, base + [3 * u, 4 * u]])
    slab = np.zeros(len(xy), np.int64)
    linked = []
    for k in range(-3, 4):
        gap = 5 * u * (1 + k * np.finfo(float).eps)
        want = _reference(xy, slab, gap)
        assert np.array_equal(slab_components(xy, slab, gap), want)
        linked.append(bool(want[40] == 0))
    assert linked[0] is False and linked[-1] is True        # both sides exercised


def test_slabs_never_link_and_a_huge_spread_falls_back():
    xy = np.array([[0.0, 0.0], [0.001, 0.0], [0.0, 0.0], [1e12, 0.0]])
    slab = np.array([0, 0, 1, 1])
    got = slab_components(xy, slab, 0.01)
    assert got.tolist() == [0, 0, 2, 3]      # the same place in two slabs stays apart
    assert np.array_equal(got, _reference(xy, slab, 0.01))
