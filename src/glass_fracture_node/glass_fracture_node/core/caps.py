"""Cap triangles of packed polygon rings, and a fast row dedupe: the numpy fast paths of the curved overlay.

A piece of one convex ring is fanned in numpy; earcut takes the others. Windings are settled by the sign of a
piece's summed area (robust where a near-degenerate triangle's own sign is not).
"""

from __future__ import annotations

import mapbox_earcut
import numpy as np


def cap_triangles(xy: np.ndarray, ring_counts: np.ndarray, ring_end: np.ndarray, piece_ring_bounds: np.ndarray):
    """Triangles (local vertex ids into ``xy``) of every piece, and their piece: rings packed in ``xy``.

    A piece of one convex ring (every turn of one sign, to rounding) is fanned from its sharpest corner,
    in numpy; earcut takes the others, one polygon at a time. Windings are not settled here.
    """
    n_pieces = len(piece_ring_bounds) - 1
    ring_start = ring_end - ring_counts
    ring_id = np.repeat(np.arange(len(ring_counts)), ring_counts)
    pos = np.arange(len(xy)) - ring_start[ring_id]
    nxt = np.where(pos + 1 == ring_counts[ring_id], ring_start[ring_id], np.arange(len(xy)) + 1)
    prv = np.where(pos == 0, ring_end[ring_id] - 1, np.arange(len(xy)) - 1)
    e0, e1 = xy - xy[prv], xy[nxt] - xy
    cross = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    sine = cross / np.maximum(np.linalg.norm(e0, axis=1) * np.linalg.norm(e1, axis=1), 1e-300)
    ring_piece = np.repeat(np.arange(n_pieces), np.diff(piece_ring_bounds))
    one_ring = np.diff(piece_ring_bounds) == 1
    # winding of the ring: sign of its summed cross; convex means no turn against it
    turn = np.bincount(ring_id, weights=cross, minlength=len(ring_counts))
    against = np.bincount(ring_id, weights=(sine * np.sign(turn)[ring_id]) < -1e-12, minlength=len(ring_counts))
    convex_ring = (against == 0) & (ring_counts >= 3)
    fan_piece = one_ring & convex_ring[piece_ring_bounds[:-1].clip(max=len(ring_counts) - 1)]
    fan_ring = piece_ring_bounds[:-1][fan_piece]
    # the fan's apex: the sharpest corner (largest |sine|) of each ring
    order = np.lexsort((-np.abs(sine), ring_id))
    first = np.searchsorted(ring_id[order], np.arange(len(ring_counts)))
    apex = pos[order[np.minimum(first, len(order) - 1)]]
    n = ring_counts[fan_ring]
    tri_ring = np.repeat(fan_ring, n - 2)
    k = np.arange(len(tri_ring)) - np.repeat(np.cumsum(n - 2) - (n - 2), n - 2) + 1
    nr, st, ap = ring_counts[tri_ring], ring_start[tri_ring], apex[tri_ring]
    fan = np.stack([st + ap, st + (ap + k) % nr, st + (ap + k + 1) % nr], axis=1)
    caps, owners = [fan], [ring_piece[tri_ring]]
    rest = np.nonzero(~fan_piece)[0]
    bounds, ends, starts = piece_ring_bounds.tolist(), ring_end.tolist(), ring_start.tolist()
    one = {}                                    # the ring-end array of a one-ring polygon of n vertices
    triangulate = mapbox_earcut.triangulate_float64
    cut, bases = [], []
    for p in rest.tolist():
        r0, r1 = bounds[p], bounds[p + 1]
        base, end = starts[r0], ends[r1 - 1]
        if r1 - r0 == 1:
            rel = one.get(end - base)
            if rel is None:
                rel = one[end - base] = np.array([end - base], np.uint32)
        else:
            rel = np.array(ends[r0:r1], np.uint32) - np.uint32(base)
        cut.append(triangulate(xy[base:end], rel))
        bases.append(base)
    if cut:
        counts = np.array([len(c) for c in cut], np.int64) // 3
        caps.append(np.concatenate(cut).astype(np.int64).reshape(-1, 3) + np.repeat(bases, counts)[:, None])
        owners.append(np.repeat(rest, counts))
    return np.concatenate(caps), np.concatenate(owners)


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_inverse=True, return_counts=True)`` (lexicographic order), by one lexsort."""
    if len(rows) == 0:
        return rows[:0], np.zeros(0, np.int64), np.zeros(0, np.int64)
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    new = np.r_[True, np.any(ordered[1:] != ordered[:-1], axis=1)]
    group = np.cumsum(new) - 1
    inverse = np.empty(len(rows), np.int64)
    inverse[order] = group
    return ordered[new], inverse, np.bincount(group)


def ccw(xy: np.ndarray, local: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``ids`` of one earcut call, all flipped if counter-clockwise is not their winding in ``xy``.

    Earcut winds every triangle of a call the same way; the sign of their summed area is robust where a
    near-degenerate triangle's own sign is not.
    """
    a, b, c = xy[local[:, 0]], xy[local[:, 1]], xy[local[:, 2]]
    area = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])).sum()
    return ids if area >= 0 else ids[:, ::-1]
