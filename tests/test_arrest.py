"""The arrest search's shortcuts against the plain rule, and the lazy walk against the walk worked out at once.

The pattern's walk and arrest are vectorised with shortcuts (paths searched only up to their branch point,
in chunks, points worked out only as far as searched, coarse boxes for long cracks, a numpy box test for
the pane's edge). Here a generation resolved by :func:`pattern._resolve` is checked against the rule
spelled out crack by crack: crack i stops at its first crossing with the edge, an older crack or a crack
j < i of its generation as j was kept, or at its branch point, whichever comes first.
"""

import copy
import importlib
import math

import numpy as np
import pytest
import shapely

from glass_fracture_node.core import arrest
from glass_fracture_node.core.arrest import (BoxTree, Network, START_TOLERANCE, overlapping_pairs, polar_boxes,
                                             segment_params, self_overlaps)
from glass_fracture_node.core.noding import _shared
from glass_fracture_node.core.walk import Walk

#: the module (the package's ``pattern`` is the function)
pattern_module = importlib.import_module("glass_fracture_node.core.pattern")
OVERSHOOT = pattern_module.OVERSHOOT


def first_crossing(path, stop_at, segments, start):
    """Position (segment + fraction) and point of the first crossing of ``path`` with ``segments`` (s, 2, 2),
    searched up to segment ``stop_at``, leaving out crossings at the path's own start; inf if none."""
    if not len(segments):
        return math.inf, None
    for k in range(min(stop_at, len(path) - 2) + 1):
        p0, p1 = np.repeat(path[k][None], len(segments), 0), np.repeat(path[k + 1][None], len(segments), 0)
        t, u = segment_params(p0, p1, segments[:, 0], segments[:, 1])
        ok = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        hit = p0 + np.nan_to_num(t)[:, None] * (p1 - p0)
        ok &= np.linalg.norm(hit - start, axis=1) > START_TOLERANCE * np.linalg.norm(p1 - p0, axis=1)
        if ok.any():
            q = int(np.argmin(np.where(ok, t, np.inf)))
            return k + float(t[q]), hit[q]
    return math.inf, None


def reference_resolve(polygon, static, paths, branch_at, step):
    """One generation, crack by crack: the kept polylines and which crack branches."""
    kept, branching = [], []
    for i, path in enumerate(paths):
        mine = [np.stack([c[:-1], c[1:]], axis=1) for c in kept if len(c) >= 2]
        segments = np.concatenate([static, *mine]) if mine else static
        pos, point = first_crossing(path, int(branch_at[i]), segments, path[0])
        if not shapely.contains_xy(polygon, *path[1]) and not pos < 1.0:
            pos, point = 0.0, path[0]                      # starts on the edge heading off the pane
        if pos <= 0.0:
            cut, fork = path[:1], False
        elif branch_at[i] < pos:
            cut, fork = path[: branch_at[i] + 1], True
        elif not math.isfinite(pos):
            cut, fork = path, False
        else:
            j = int(min(pos, len(path) - 2))
            seg = path[j + 1] - path[j]
            tail = point + seg / np.hypot(*seg) * OVERSHOOT * step
            cut, fork = np.vstack([path[: j + 1], tail[None]]), False
        kept.append(cut)
        branching.append(fork)
    return kept, np.array(branching)


def edges(polygon):
    c = np.asarray(polygon.exterior.coords)
    return np.stack([c[:-1], c[1:]], axis=1)


@pytest.mark.parametrize("impact, m, step, jag, forks", [
    ((0.0, 0.0), 120, 0.03, 0.01, 0.5),        # a dense jagged star: many crossings between neighbours
    ((0.5, 0.1), 120, 0.03, 0.01, 0.5),        # the same from the pane's edge
    ((0.0, 0.0), 200, 0.01, 0.0005, 0.1),      # long straight radials: edge hits at steps 50-70
], ids=["dense", "on_the_outline", "long"])
def test_two_generations_stop_as_the_plain_rule_says(impact, m, step, jag, forks):
    """A star and its branches, resolved with every shortcut, against the rule crack by crack."""
    polygon = shapely.box(-0.5, -0.5, 0.5, 0.5)
    impact = np.asarray(impact)
    rng = np.random.default_rng(3)
    n_steps, angle = int(1.5 * 0.75 / step), 0.6
    headings = 2 * np.pi * np.arange(m) / m + rng.normal(0.0, 0.02, m)
    walk = Walk(rng, np.repeat(impact[None], m, 0), headings, n_steps, step, 0.05 * step / 0.03, jag)
    branch_at = np.where(rng.random(m) < forks, rng.integers(1, n_steps, m), n_steps + 1)
    network = Network(polygon, impact)
    static = edges(polygon)
    compared = 0
    for generation in range(2):
        full = copy.deepcopy(walk)
        full.extend_all()
        expected, forks = reference_resolve(polygon, static, full.points, branch_at, step)
        got, child_starts, child_headings = pattern_module._resolve(network, walk, branch_at, impact, 0.0, step,
                                                                    angle)
        want = [c for c in expected if len(c) >= 2]
        assert len(got) == len(want) > 0
        compared += len(want)
        for g, w in zip(got, want):
            assert g.shape == w.shape and np.allclose(g, w, rtol=0, atol=1e-12)
        tips = np.array([c[-1] for c, f in zip(expected, forks) if f]).reshape(-1, 2)
        assert np.array_equal(child_starts, np.repeat(tips, 2, axis=0))
        assert len(child_headings) == 2 * forks.sum()
        static = np.concatenate([static, *[np.stack([c[:-1], c[1:]], axis=1) for c in want]])
        # the branches of this generation walk next, from the forks
        walk = Walk(rng, child_starts, child_headings, n_steps, step, 0.05 * step / 0.03, jag)
        branch_at = np.where(rng.random(len(child_starts)) < 0.3, rng.integers(1, n_steps, len(child_starts)),
                             n_steps + 1)
        if not len(child_starts):
            break
    assert compared > m // 3


def test_walk_worked_out_in_pieces_equals_the_walk_at_once():
    starts = np.zeros((50, 2))
    headings = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    a = Walk(np.random.default_rng(7), starts, headings, 30, 0.02, 0.1, 0.003, spacing=2 * np.pi / 50)
    b = Walk(np.random.default_rng(7), starts, headings, 30, 0.02, 0.1, 0.003, spacing=2 * np.pi / 50)
    a.extend_all()
    order = np.random.default_rng(1).permutation(50)
    for n in (2, 3, 7, 8, 20, 31):                      # uneven pieces, some cracks only
        b.extend(order[: 10 + n], n)
    b.extend_all()
    assert np.array_equal(a.points, b.points) and not np.isnan(a.points).any()
    c = Walk(np.random.default_rng(7), starts, headings, 30, 0.02, 0.1, 0.003, spacing=2 * np.pi / 50)
    c.extend(np.arange(5), 4)
    assert np.isnan(c.points[5:, 1:]).all() and np.array_equal(c.points[:5, :4], a.points[:5, :4])


@pytest.mark.parametrize("distinct", [False, True])
def test_coarse_box_pairs_are_the_tree_pairs(distinct):
    """Long lines (radials, some hugging the angle's wrap at +-pi) found through coarse boxes: the same pairs."""
    rng = np.random.default_rng(5)
    lines = 300
    theta = rng.uniform(-np.pi, np.pi, lines)
    theta[:20] = np.pi - rng.uniform(0, 0.01, 20)
    r = np.arange(13) * 0.04
    pts = r[None, :, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)[:, None, :]
    pts = pts + rng.normal(0, 0.004, pts.shape)
    p0, p1 = pts[:, :-1].reshape(-1, 2), pts[:, 1:].reshape(-1, 2)
    line = np.repeat(np.arange(lines), 12)
    boxes = polar_boxes(p0, p1, np.zeros(2))
    a, b = overlapping_pairs(boxes, line, distinct)
    ta, tb = BoxTree(boxes).query()
    keep = (ta < tb) & (line[ta] != line[tb]) if distinct else ta < tb
    pairs = set(zip(a.tolist(), b.tolist()))
    assert pairs == set(zip(ta[keep].tolist(), tb[keep].tolist()))
    assert len(a) == len(pairs) > lines // 4


@pytest.mark.parametrize("per_box", [64, 0])
def test_angle_sweep_self_query_equals_the_tree(monkeypatch, per_box):
    """The sweep in angle finds the tree's pairs, each once: across the wrap at +-pi, for segments through the
    origin (every angle) and boxes that touch only at an edge; with no candidate budget the tree answers."""
    monkeypatch.setattr(arrest, "SWEEP_PAIRS_PER_BOX", per_box)
    rng = np.random.default_rng(11)
    p0 = rng.uniform(-1, 1, (3000, 2))
    p1 = p0 + rng.normal(0, 0.05, p0.shape)
    p0[:10], p1[:10] = -p1[:10], p1[:10]                           # through the origin
    p0[10:40] = [-0.5, 0.0]                                        # hugging the wrap at +-pi
    p1[10:40] = [-0.6, 0.0] + rng.normal(0, 0.01, (30, 2))
    boxes = polar_boxes(p0, p1, np.zeros(2))
    boxes[40] = [0.1, 0.2, 0.3, 0.4]
    boxes[41] = [0.3, 0.4, 0.5, 0.6]                               # touches box 40 at a corner
    a, b = self_overlaps(boxes)
    ta, tb = BoxTree(boxes).query()
    keep = ta < tb
    pairs = set(zip(a.tolist(), b.tolist()))
    assert len(a) == len(pairs) and np.all(a < b)
    assert pairs == set(zip(ta[keep].tolist(), tb[keep].tolist()))
    assert (40, 41) in pairs and any(x < 10 for x, _ in pairs)
    assert (boxes[10:40, 2] > np.pi).any() and sum(10 <= x and y < 40 for x, y in pairs) > 100     # across the wrap


def test_small_box_query_in_numpy_equals_the_tree(monkeypatch):
    rng = np.random.default_rng(2)
    p0 = rng.uniform(-1, 1, (4006, 2))
    boxes = polar_boxes(p0, p0 + rng.normal(0, 0.2, p0.shape), np.zeros(2))
    small, queries = boxes[:6], boxes[6:]
    small[0] = [3.0, 0.1, np.pi + 0.2, 0.9]                    # a box across the wrap
    assert len(queries) * len(small) <= arrest.BRUTE_FORCE_PAIRS      # answered in numpy
    a, b = BoxTree(small).query(queries)
    monkeypatch.setattr(arrest, "BRUTE_FORCE_PAIRS", 0)                # answered by the STRtree
    ta, tb = BoxTree(small).query(queries)
    assert len(a) > 10 and set(zip(a.tolist(), b.tolist())) == set(zip(ta.tolist(), tb.tolist()))
    assert len(a) == len(ta)


def test_shared_points_are_the_repeated_ones():
    rng = np.random.default_rng(0)
    xy = rng.integers(0, 40, (5000, 2)).astype(float)
    xy[::5, 0] *= -1.0
    _, inverse, count = np.unique(xy, axis=0, return_inverse=True, return_counts=True)
    twice, group = _shared(xy)
    assert np.array_equal(twice, count[inverse.ravel()] > 1)
    assert np.array_equal(group, inverse.ravel())                # the distinct points numbered in sorted order
