"""Shard caps on a chart cut open along a seam (:func:`.flatten.seamed`): both sides sewn vertex for vertex. SI units.

The chart has the seam twice, once on each side, and each side's cells put their own points on it. A crack
wall over a seam edge is a ruled quad, split into triangles at those points and along diagonals chosen by
vertex ids; where the vertex normals twist along the edge, two sides split differently would leave a gap or
an overlap. So the seam's points are made one set for both sides: points of the two sides at one place on
the glass become one vertex, and a cap edge along the seam that passes a point of the other side is split
there (its triangle fanned from the opposite corner). The two sides' walls are then one wall walked both
ways, a crack between two shards, as between any two cells.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

#: Points closer than this (times the surface's size) on the seam are one point.
SAME = 1e-10


def sew(cap: np.ndarray, owner: np.ndarray, points: np.ndarray, segments: np.ndarray, extra=()):
    """Cap triangles (global ids into ``points`` (G, 3) m) sewn along the seam ``segments`` (S, 2, 3) m.

    Returns (cap, owner, merged, *extra): ``merged`` (G,) marks the points made one with another (their
    neighbours in a cap no longer lie beside them in the chart); each of ``extra`` a per-cap-triangle array,
    carried to the split triangles.
    """
    tol = tolerance(points)
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    used = np.unique(cap)
    # -- which used vertices lie on which seam segment, and where along it
    near, t = _near(points[used], segments, tol)
    on = near.any(axis=1)
    seam_ids = used[on]
    merged = np.zeros(len(points), bool)
    if len(seam_ids) == 0:
        return (cap, owner, merged, *extra)
    # -- one vertex per place: the smallest id of each cluster
    pairs = cKDTree(points[seam_ids]).query_pairs(tol, output_type="ndarray")
    m = len(seam_ids)
    _n, label = connected_components(coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m)),
                                     directed=False)
    first = np.full(_n, np.iinfo(np.int64).max)
    np.minimum.at(first, label, seam_ids)
    rep = np.arange(len(points))
    rep[seam_ids] = first[label]
    merged[seam_ids] = np.bincount(label, minlength=_n)[label] > 1
    cap = rep[cap]
    whole = (cap[:, 0] != cap[:, 1]) & (cap[:, 1] != cap[:, 2]) & (cap[:, 2] != cap[:, 0])
    # zero-area ears lying along the seam (all three corners on one seam edge) are dropped: they enclose
    # nothing, and would keep their piece's outline on points the other side's outline does not have
    on_edge = np.zeros((len(points), near.shape[1]), bool)
    on_edge[used] = near
    whole &= ~np.any(on_edge[cap[:, 0]] & on_edge[cap[:, 1]] & on_edge[cap[:, 2]], axis=1)
    cap, owner, extra = cap[whole], owner[whole], tuple(arr[whole] for arr in extra)
    # -- split cap edges along the seam at the other side's points still used
    near_s, t_s = near[on], t[on]
    still = np.zeros(len(points), bool)
    still[cap.ravel()] = True
    keep = (first[label] == seam_ids) & still[seam_ids]                       # representatives only
    near_s, t_s, seam_ids = near_s[keep], t_s[keep], seam_ids[keep]
    row = np.full(len(points), -1, np.int64)
    row[seam_ids] = np.arange(len(seam_ids))
    for _pass in range(3):                          # (a triangle at a turn of the seam has two edges along it)
        cap, owner, extra, done = _split(cap, owner, extra, points, row, near_s, t_s, seam_ids, a, ab, tol)
        if done:
            break
    return (cap, owner, merged, *extra)


def tolerance(points: np.ndarray) -> float:
    """m: how close two points of the seam are to be one (:data:`SAME` of the surface's size)."""
    return SAME * max(1.0, float(np.abs(points).max()))


def on_segments(points: np.ndarray, segments: np.ndarray, tol: float) -> np.ndarray:
    """(P,) bool: the points (P, 3) within ``tol`` m of any of the segments (S, 2, 3)."""
    if len(points) == 0 or len(segments) == 0:
        return np.zeros(len(points), bool)
    return _near(points, segments, tol)[0].any(axis=1)


def _near(points: np.ndarray, segments: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(P, S) bool: point within ``tol`` of segment; (P, S) its parameter along it (clipped to [0, 1])."""
    a, ab = segments[:, 0], segments[:, 1] - segments[:, 0]
    near = np.zeros((len(points), len(segments)), bool)
    t = np.zeros((len(points), len(segments)))
    # only points within half the longest segment (and tol) of some segment's middle can lie on one
    reach = 0.5 * float(np.linalg.norm(ab, axis=1).max()) + tol
    d, _i = cKDTree(a + 0.5 * ab).query(points, distance_upper_bound=reach)
    rows = np.nonzero(np.isfinite(d))[0]
    rel = points[rows][:, None] - a[None]                                    # (R, S, 3)
    t[rows] = np.clip(np.einsum("psj,sj->ps", rel, ab) / np.einsum("sj,sj->s", ab, ab), 0.0, 1.0)
    near[rows] = np.linalg.norm(rel - t[rows][..., None] * ab[None], axis=2) <= tol
    return near, t


def _split(cap, owner, extra, points, row, near_s, t_s, seam_ids, a, ab, tol):
    """One pass of :func:`sew`'s splitting: each cap triangle's first seam edge that passes points, fanned.

    Only a shard's outline edges are split (an edge inside a shard, such as the long side of a zero-area ear
    along the seam, is shared by two of its triangles, and splitting one would leave a T-junction inside).
    """
    from .solid import boundary_edges

    edges, _e_owner = boundary_edges(cap, owner, len(points))
    g = np.int64(len(points))
    outline = set((edges[:, 0] * g + edges[:, 1]).tolist())
    out_cap, out_extra, out_owner = [], [[] for _ in extra], []
    split = np.zeros(len(cap), bool)
    for f in np.nonzero((row[cap] >= 0).sum(axis=1) >= 2)[0].tolist():
        tri = cap[f]
        for k in range(3):
            x, y, z = int(tri[k]), int(tri[(k + 1) % 3]), int(tri[(k + 2) % 3])
            rx, ry = row[x], row[y]
            if rx < 0 or ry < 0 or x * g + y not in outline:
                continue
            common = np.nonzero(near_s[rx] & near_s[ry])[0]
            if len(common) == 0:
                continue
            s = int(common[0])
            mid = 0.5 * (points[x] + points[y]) - a[s]
            if np.linalg.norm(mid - np.clip(np.dot(mid, ab[s]) / np.dot(ab[s], ab[s]), 0.0, 1.0) * ab[s]) > tol:
                continue                                                     # across the seam, not along it
            lo, hi = sorted((t_s[rx, s], t_s[ry, s]))
            inner = np.nonzero(near_s[:, s] & (t_s[:, s] > lo) & (t_s[:, s] < hi))[0]
            if len(inner) == 0:
                continue
            order = inner[np.argsort(t_s[inner, s])]
            if t_s[rx, s] > t_s[ry, s]:
                order = order[::-1]
            chain = np.r_[x, seam_ids[order], y]
            fan = np.stack([chain[:-1], chain[1:], np.full(len(chain) - 1, z)], axis=1)
            out_cap.append(fan)
            out_owner.append(np.full(len(fan), owner[f]))
            for e, arr in zip(out_extra, extra):
                e.append(np.full(len(fan), arr[f]))
            split[f] = True
            break
    if not split.any():
        return cap, owner, extra, True
    cap = np.concatenate([cap[~split]] + out_cap)
    owner = np.concatenate([owner[~split]] + out_owner)
    extra = tuple(np.concatenate([arr[~split]] + e) for arr, e in zip(extra, out_extra))
    return cap, owner, extra, False


def join(cap: np.ndarray, owner: np.ndarray, points: np.ndarray, segments: np.ndarray, n_owners: int,
         groups: np.ndarray | None = None):
    """Shards across the seam made one where the seam is no crack: (owner, count, keep, shard of each old
    owner), owners renumbered from 0, ``keep`` (C,) the cap triangles to keep (see :func:`_folds`).
    ``groups`` (n_owners,), if given: only owners of one group are joined (the two sides of one cell).

    Two faces that share a stretch of the (sewn) seam are one piece of glass. Only pairs are joined: a face
    meeting two faces of the other side across the seam (the cracks' crossings do not match there) keeps the
    seam as a crack, rather than chaining shards along it.
    """
    from .solid import boundary_edges

    edges, e_owner = boundary_edges(cap, owner, len(points))
    g = np.int64(len(points))
    key, rev = edges[:, 0] * g + edges[:, 1], edges[:, 1] * g + edges[:, 0]
    order = np.argsort(key)
    pos = np.searchsorted(key[order], rev)
    pos = np.minimum(pos, len(key) - 1)
    twin = order[pos]
    walked_back = key[twin] == rev
    other = np.where(walked_back, e_owner[twin], -1)
    across = walked_back & (other != e_owner)
    mid = 0.5 * (points[edges[across, 0]] + points[edges[across, 1]])
    on = np.zeros(len(edges), bool)
    on[np.nonzero(across)[0][on_segments(mid, segments, tolerance(points))]] = True
    pairs = np.unique(np.sort(np.stack([e_owner[on], other[on]], axis=1), axis=1), axis=0)
    if groups is not None:
        pairs = pairs[groups[pairs[:, 0]] == groups[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n_owners, n_owners))
    _n, label = connected_components(graph, directed=False)
    present, new = np.unique(label[owner], return_inverse=True)
    new = new.astype(np.int64)
    return new, len(present), ~_folds(cap, new), np.searchsorted(present, label)


def _folds(cap: np.ndarray, owner: np.ndarray) -> np.ndarray:
    """(C,) bool: cap triangles whose reverse is a triangle of the same shard (zero-area ears of the seam's two
    sides, laid on each other by the sewing): both are dropped, as they enclose nothing."""
    lowest = np.argmin(cap, axis=1)
    rows = np.arange(len(cap))
    a, b, c = cap[rows, lowest], cap[rows, (lowest + 1) % 3], cap[rows, (lowest + 2) % 3]
    def rows(*columns):
        return np.ascontiguousarray(np.stack(columns, axis=1).astype(np.int64)).view(np.dtype((np.void, 32))).ravel()

    # a triangle folds if its reversed form is also a triangle of the shard
    return np.isin(rows(owner, a, c, b), rows(owner, a, b, c)) & (b != c)
