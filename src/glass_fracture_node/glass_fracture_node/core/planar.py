"""The faces of a noded planar graph, in numpy: the curved overlay's polygonize, and GEOS polygonize's for the
flat pane's crack network. Chart or pane coordinates, m.

Every edge gives two half-edges (2k and its twin 2k + 1); round each node they are sorted by angle, and a
half-edge's successor is the one leaving its end next to its twin, clockwise of it (faces walked
counter-clockwise: :func:`faces_of`) or counter-clockwise of it (faces walked clockwise, as GEOS's
polygonizer walks them: :func:`polygonize`). The walk of each face is put in order by pointer doubling.
:func:`faces_of` takes segments carrying labels on their two sides (the face and the chart triangle to their
left and right), so each face of the graph is known without a point-in-polygon test.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .caps import unique_rows


def faces_of(segments: np.ndarray, left: np.ndarray, right: np.ndarray):
    """The bounded faces of the graph of ``segments`` (N, 2, 2), noded (they meet only at their ends), each
    with the labels ``left`` / ``right`` (N, L) int (-1: none) of its two sides (left of its first -> second
    end). A label column of a face is the one label its half-edges carry (-1: none carry one).

    Returns (xy (M, 2) open counter-clockwise rings, vertex counts (F,), labels (F, L), signed areas (F,)); the
    labels of a face whose half-edges carry two different labels in one column are all -2 (the graph is not
    what its labels say there).
    """
    uniq, node, _ = unique_rows(segments.reshape(-1, 2))
    u, v = node[0::2], node[1::2]
    ok = u != v
    u, v, left, right = u[ok], v[ok], left[ok], right[ok]
    n = len(u)
    origin = np.empty(2 * n, np.int64)
    origin[0::2], origin[1::2] = u, v
    dest = np.empty(2 * n, np.int64)
    dest[0::2], dest[1::2] = v, u
    label = np.empty((2 * n, left.shape[1]), np.int64)
    label[0::2], label[1::2] = left, right
    nxt = successors(origin, uniq[dest] - uniq[origin], len(uniq), -1)[0]
    n_faces, face = connected_components(coo_matrix((np.ones(2 * n), (np.arange(2 * n), nxt)),
                                                    shape=(2 * n, 2 * n)), directed=True, connection="weak")
    # each face's labels: every half-edge's, or none
    big = np.iinfo(np.int64).max
    lab = np.full((n_faces, label.shape[1]), -1, np.int64)
    low = np.full((n_faces, label.shape[1]), big, np.int64)
    for k in range(label.shape[1]):
        has = label[:, k] >= 0
        np.maximum.at(lab[:, k], face[has], label[has, k])
        np.minimum.at(low[:, k], face[has], label[has, k])
    mixed = np.any((lab >= 0) & (low != lab), axis=1)
    lab[mixed] = -2
    ref = uniq.mean(axis=0)
    a, b = uniq[origin] - ref, uniq[dest] - ref
    area = 0.5 * np.bincount(face, weights=a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], minlength=n_faces)
    walk = walk_order(nxt, face, n_faces)[0]
    sizes = np.bincount(face, minlength=n_faces)
    return uniq[origin[walk]], sizes, lab, area


def successors(origin: np.ndarray, direction: np.ndarray, n_nodes: int, turn: int):
    """The successor of every half-edge (2k and 2k + 1 are twins) leaving node ``origin`` along ``direction``
    (H, 2): the half-edge leaving its end just clockwise (``turn`` -1) or counter-clockwise (+1) of its twin.

    Returns (successor (H,), the half-edges by node then angle (H,), their angles (H,) rad).
    """
    h = len(origin)
    angle = np.arctan2(direction[:, 1], direction[:, 0])
    order = np.lexsort((angle, origin))
    pos = np.empty(h, np.int64)
    pos[order] = np.arange(h)
    count = np.bincount(origin, minlength=n_nodes)
    first = np.cumsum(count) - count
    twin = np.arange(h) ^ 1
    at = origin[twin]                                                    # the node the half-edge ends at
    return order[first[at] + (pos[twin] - first[at] + turn) % count[at]], order, angle


def walk_order(nxt: np.ndarray, face: np.ndarray, n_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """The half-edges face by face, each face's walk starting at its smallest half-edge (pointer doubling),
    and that smallest half-edge of each face: (walk (H,), head (F,))."""
    h = len(nxt)
    head = np.full(n_faces, h, np.int64)
    np.minimum.at(head, face, np.arange(h))
    succ = np.where(nxt == head[face], np.arange(h), nxt)               # break each cycle before its head
    dist = (succ != np.arange(h)).astype(np.int64)
    while True:
        later = succ[succ]
        if np.array_equal(later, succ):
            break
        dist += dist[succ]
        succ = later
    return np.argsort(face * np.int64(1 << 32) - dist, kind="stable"), head       # by face, then along the walk


def polygonize(xy: np.ndarray, edge: np.ndarray, point: np.ndarray | None = None):
    """GEOS polygonize's polygons of the noded edges packed in ``xy`` (P, 2) m, ``edge`` (P,) the edge of each
    point (edges contiguous, no point repeated next to itself, meeting only at their ends; ``point`` (P,), if
    given, numbers equal coordinates alike, 0, 1, ...), in numpy: the same rings, from the same first point,
    in the same order, or None where the graph is not clean enough to be sure of that (then GEOS is the answer).

    As GEOS does, dangling edges are dropped (an end no other edge meets, repeatedly) and each bounded face
    is walked clockwise from its smallest half-edge (edge k forward 2k, backward 2k + 1), faces in the order
    of those. Not clean: two edges leaving a node in one direction, an edge with one face on both sides (a
    bridge), a face through a node twice, or more than one connected piece (GEOS would give holes).

    Returns (ring points (M, 2), the ring of each point (M,)): open rings, one per face, clockwise.
    """
    n_pts = len(xy)
    if n_pts == 0:
        return None
    new = np.r_[True, edge[1:] != edge[:-1]]
    start = np.nonzero(new)[0]
    end = np.r_[start[1:], n_pts] - 1
    if np.any(end - start < 1):
        return None
    if point is None:
        point = unique_rows(np.concatenate([xy[start], xy[end]]))[1]
        a, b = point[:len(start)], point[len(start):]
    else:
        a, b = point[start], point[end]
    n_nodes = int(max(a.max(), b.max())) + 1
    n_edges = len(start)
    alive = np.ones(n_edges, bool)
    while True:                                                          # dangles, then what they leave dangling
        degree = np.bincount(a[alive], minlength=n_nodes) + np.bincount(b[alive], minlength=n_nodes)
        dangling = alive & ((degree[a] == 1) | (degree[b] == 1))
        if not dangling.any():
            break
        alive &= ~dangling
    keep = np.nonzero(alive)[0]
    if len(keep) == 0:
        return None
    start, end, a, b = start[keep], end[keep], a[keep], b[keep]
    n = len(keep)
    origin = np.empty(2 * n, np.int64)
    origin[0::2], origin[1::2] = a, b
    direction = np.empty((2 * n, 2))
    direction[0::2] = xy[start + 1] - xy[start]
    direction[1::2] = xy[end - 1] - xy[end]
    if not np.all(np.any(direction != 0, axis=1)):                       # a point repeated next to itself
        return None
    nxt, order, angle = successors(origin, direction, n_nodes, +1)
    # neighbours round a node in one direction, or too close in angle to trust the order: not clean
    o, d = origin[order], direction[order]
    near = (o[1:] == o[:-1]) & (np.diff(angle[order]) < 1e-9)
    if near.any() and np.any(d[:-1][near, 0] * d[1:][near, 1] - d[:-1][near, 1] * d[1:][near, 0] <= 0):
        return None
    n_faces, face = connected_components(coo_matrix((np.ones(2 * n), (np.arange(2 * n), nxt)),
                                                    shape=(2 * n, 2 * n)), directed=True, connection="weak")
    if np.any(face[0::2] == face[1::2]):                                # a bridge
        return None
    visit = np.sort(face * np.int64(n_nodes) + origin)
    if np.any(visit[1:] == visit[:-1]):                                # a face through a node twice
        return None
    # signed area of each face: each edge's shoelace sum, + forward, - backward
    ref = xy[start].mean(axis=0)
    p = xy - ref
    seg = np.nonzero(~np.r_[new[1:], True])[0]                          # point k -> k + 1 within an edge
    shoe = np.bincount(edge[seg], weights=p[seg, 0] * p[seg + 1, 1] - p[seg, 1] * p[seg + 1, 0],
                       minlength=int(edge[-1]) + 1)[edge[start]]
    signed = np.empty(2 * n)
    signed[0::2], signed[1::2] = shoe, -shoe
    area = 0.5 * np.bincount(face, weights=signed, minlength=n_faces)
    if np.count_nonzero(area > 0) != 1 or np.any(area == 0):            # one outside ring per piece: one piece
        return None
    walk, head = walk_order(nxt, face, n_faces)
    shell = area[face[walk]] < 0
    walk = walk[shell]
    rank = np.empty(n_faces, np.int64)
    rank[np.argsort(head, kind="stable")] = np.arange(n_faces)          # faces in the order of their heads
    ring = rank[face[walk]]
    by_ring = np.argsort(ring, kind="stable")
    walk, ring = walk[by_ring], ring[by_ring]
    ring = np.unique(ring, return_inverse=True)[1].ravel()              # shells numbered 0, 1, ...
    # every half-edge's points but its last: forward from the edge's start, backward from its end
    k = walk >> 1
    forward = (walk & 1) == 0
    first = np.where(forward, start[k], end[k])
    step = np.where(forward, 1, -1)
    size = end[k] - start[k]
    offset = np.arange(int(size.sum())) - np.repeat(np.cumsum(size) - size, size)
    points = np.repeat(first, size) + np.repeat(step, size) * offset
    return xy[points], np.repeat(ring, size)
