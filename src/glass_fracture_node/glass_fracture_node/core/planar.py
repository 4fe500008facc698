"""The faces of a noded planar graph of segments, in numpy: the curved overlay's polygonize. Chart coordinates, m.

Every segment gives two half-edges; round each node they are sorted by angle, and a half-edge's successor is
the one leaving its end just clockwise of its twin, so that every bounded face is walked once,
counter-clockwise. The segments carry labels on their two sides (the face and the chart triangle to their
left and right), so each face of the graph is known without a point-in-polygon test. The walk of each
face is put in order by pointer doubling.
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
    d = uniq[dest] - uniq[origin]
    order = np.lexsort((np.arctan2(d[:, 1], d[:, 0]), origin))
    pos = np.empty(2 * n, np.int64)
    pos[order] = np.arange(2 * n)
    count = np.bincount(origin, minlength=len(uniq))
    first = np.cumsum(count) - count
    twin = np.arange(2 * n) ^ 1
    at = origin[twin]                                                    # the node the half-edge ends at
    nxt = order[first[at] + (pos[twin] - first[at] - 1) % count[at]]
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
    # walk order: break each cycle before its smallest half-edge, rank by pointer doubling
    head = np.full(n_faces, 2 * n, np.int64)
    np.minimum.at(head, face, np.arange(2 * n))
    succ = np.where(nxt == head[face], np.arange(2 * n), nxt)
    dist = (succ != np.arange(2 * n)).astype(np.int64)
    while True:
        later = succ[succ]
        if np.array_equal(later, succ):
            break
        dist += dist[succ]
        succ = later
    walk = np.lexsort((-dist, face))
    sizes = np.bincount(face, minlength=n_faces)
    return uniq[origin[walk]], sizes, lab, area
