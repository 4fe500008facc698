"""Convex faces clipped against chart triangles in numpy: the curved overlay's fast path. Chart coordinates, m.

A convex face (a comminution chip, most diced cells) meets a chart triangle in one convex piece, whose corners
are the face's corners inside the triangle, the triangle's corners inside the face and the crossings of their
edges. Every side test and crossing is computed from its segments in a canonical order (lexicographically
smaller end first), so that the two faces along a crack and the two triangles along a mesh edge see the same
signs and the same crossing points, bit for bit: the pieces of a face share their vertices exactly, as they
would after GEOS noding. The corners are ordered by angle about their mean (the piece is convex).

A face whose pieces do not add up to its area (to 1e-9 relative, e.g. a near-degenerate crossing) is left to
the caller's GEOS overlay.
"""

from __future__ import annotations

import numpy as np

#: A face is convex when no corner turns against its winding by more than this sine.
CONVEX_SINE = 1e-9
#: Pieces of a face must add up to its area within this share of it.
AREA_TOL = 1e-9


def packed_rings(xy: np.ndarray, ring_of: np.ndarray, n_rings: int):
    """(start, count) of open rings packed in ``xy`` by ``ring_of`` (sorted)."""
    count = np.bincount(ring_of, minlength=n_rings)
    return np.cumsum(count) - count, count


def convex_ccw(xy: np.ndarray, start: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(convex (R,) bool, order (N,) index into ``xy`` winding every ring counter-clockwise) of packed open rings."""
    ring = np.repeat(np.arange(len(count)), count)
    pos = np.arange(len(xy)) - start[ring]
    nxt = start[ring] + (pos + 1) % count[ring]
    cross_ = xy[:, 0] * xy[nxt, 1] - xy[nxt, 0] * xy[:, 1]
    ccw = np.bincount(ring, weights=cross_, minlength=len(count)) > 0
    order = np.where(ccw[ring], np.arange(len(xy)), start[ring] + count[ring] - 1 - pos)
    p = xy[order]
    e = p[start[ring] + (pos + 1) % count[ring]] - p
    e_next = e[start[ring] + (pos + 1) % count[ring]]
    turn = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    sine = turn / np.maximum(np.linalg.norm(e, axis=1) * np.linalg.norm(e_next, axis=1), 1e-300)
    against = np.bincount(ring, weights=sine < -CONVEX_SINE, minlength=len(count))
    return (against == 0) & (count >= 3), order


def _canonical(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments a -> b as (lexicographically smaller end, the other, +1 or -1 for a -> b as given)."""
    swap = (a[..., 0] > b[..., 0]) | ((a[..., 0] == b[..., 0]) & (a[..., 1] > b[..., 1]))
    return np.where(swap[..., None], b, a), np.where(swap[..., None], a, b), np.where(swap, -1.0, 1.0)


def _side(lo: np.ndarray, hi: np.ndarray, sign: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Twice the signed area of (a, b, v) for the segment a -> b given canonically (see :func:`_canonical`):
    > 0 when v is left of a -> b, and b -> a gives exactly the negated value."""
    return sign * ((hi[..., 0] - lo[..., 0]) * (v[..., 1] - lo[..., 1])
                   - (hi[..., 1] - lo[..., 1]) * (v[..., 0] - lo[..., 0]))


def clip(xy: np.ndarray, start: np.ndarray, count: np.ndarray, triangles: np.ndarray, pair_face: np.ndarray,
         pair_tri: np.ndarray, face_area: np.ndarray):
    """The pieces of convex counter-clockwise faces (open rings packed in ``xy`` at ``start``, ``count``) in the
    counter-clockwise ``triangles`` (T, 3, 2) of the candidate pairs (``pair_face``, ``pair_tri``), which must
    hold every triangle a face meets.

    Returns (piece xy (M, 2) counter-clockwise open rings, piece vertex counts (P,), piece pair (P,),
    ok (F,) bool: the face's pieces add up to ``face_area``).
    """
    ring = np.repeat(np.arange(len(count)), count)
    f_lo, f_hi, f_sign = _canonical(xy, xy[start[ring] + (np.arange(len(xy)) - start[ring] + 1) % count[ring]])
    t_lo, t_hi, t_sign = _canonical(triangles, triangles[:, [1, 2, 0]])              # (T, 3, 2), (T, 3)
    n = count[pair_face]
    k_pairs = len(pair_face)
    vk = np.repeat(np.arange(k_pairs), n)                               # the pair of each (pair, face corner)
    block = np.cumsum(n) - n
    j = np.arange(len(vk)) - block[vk]
    nxt = block[vk] + (j + 1) % n[vk]
    g = start[pair_face][vk] + j                                        # the corner in ``xy``
    p = xy[g]
    tv = pair_tri[vk]
    corners = triangles[pair_tri]                                       # (K, 3, 2)
    cv = triangles[tv]                                                  # (V, 3, 2)
    # face corners against the triangle's edges, triangle corners against the face's edges
    s = _side(t_lo[tv], t_hi[tv], t_sign[tv], p[:, None, :])                                   # (V, 3)
    o = _side(f_lo[g][:, None, :], f_hi[g][:, None, :], f_sign[g][:, None], cv)                # (V, 3)
    in_face = np.stack([np.bincount(vk, weights=o[:, k] < 0, minlength=k_pairs) == 0 for k in range(3)], axis=1)
    in_tri = np.all(s >= 0, axis=1)
    got_xy = [p[in_tri], corners[in_face]]
    got_pair = [vk[in_tri], np.nonzero(in_face)[0]]
    sign_s, sign_o = np.sign(s), np.sign(o)
    for k in range(3):
        hit = np.nonzero((sign_s[:, k] * sign_s[nxt, k] < 0) & (sign_o[:, k] * sign_o[:, (k + 1) % 3] < 0))[0]
        if len(hit) == 0:
            continue
        big_p, big_q = f_lo[g[hit]], f_hi[g[hit]]
        big_a, big_b = t_lo[tv[hit], k], t_hi[tv[hit], k]
        d, e = big_q - big_p, big_b - big_a
        t = ((big_a[:, 0] - big_p[:, 0]) * e[:, 1] - (big_a[:, 1] - big_p[:, 1]) * e[:, 0]) / (
            d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0])
        got_xy.append(big_p + t[:, None] * d)
        got_pair.append(vk[hit])
    pts, pair = np.concatenate(got_xy), np.concatenate(got_pair)
    # one copy of each point per pair, then each pair's points by angle about their mean
    order = np.lexsort((pts[:, 1], pts[:, 0], pair))
    pts, pair = pts[order], pair[order]
    new = np.r_[True, (pair[1:] != pair[:-1]) | np.any(pts[1:] != pts[:-1], axis=1)]
    pts, pair = pts[new], pair[new]
    m = np.bincount(pair, minlength=k_pairs)
    centre = np.stack([np.bincount(pair, weights=pts[:, i], minlength=k_pairs) for i in range(2)], axis=1)
    centre /= np.maximum(m, 1)[:, None]
    rel = pts - centre[pair]
    order = np.lexsort((np.arctan2(rel[:, 1], rel[:, 0]), pair))
    pts, pair, rel = pts[order], pair[order], rel[order]
    first = np.cumsum(m) - m
    nxt = first[pair] + (np.arange(len(pair)) - first[pair] + 1) % m[pair]
    area = 0.5 * np.bincount(pair, weights=rel[:, 0] * rel[nxt, 1] - rel[nxt, 0] * rel[:, 1], minlength=k_pairs)
    keep = (m >= 3) & (area > 0.0)
    total = np.bincount(pair_face[keep], weights=area[keep], minlength=len(count))
    ok = np.abs(total - face_area) <= AREA_TOL * face_area
    keep &= ok[pair_face]
    take = keep[pair]
    return pts[take], m[keep], np.nonzero(keep)[0], ok


def node(faces: np.ndarray, edges: np.ndarray, pairs: tuple[np.ndarray, np.ndarray]):
    """Face segments (S, 2, 2) and triangle edges (E, 2, 2), which cross no segment of their own kind, noded
    with each other: (the sub-segments (N, 2, 2) of both, each running as its segment does in lexicographic
    order, cut at every crossing and at every end of one lying inside the other; the segment of each, the
    edges numbered from S on). ``pairs``: (face segment, edge) candidates, e.g. of overlapping boxes.
    None where a face segment runs along an edge (collinear overlap: the caller nodes those with GEOS).

    The side tests and crossing points are canonical (:func:`_canonical`), as in :func:`clip`.
    """
    si, ei = pairs
    p_lo, p_hi, _ = _canonical(faces[:, 0], faces[:, 1])
    e_lo, e_hi, _ = _canonical(edges[:, 0], edges[:, 1])
    one = np.ones(len(si))
    p, q, a, b = p_lo[si], p_hi[si], e_lo[ei], e_hi[ei]
    sp, sq = np.sign(_side(a, b, one, p)), np.sign(_side(a, b, one, q))
    oa, ob = np.sign(_side(p, q, one, a)), np.sign(_side(p, q, one, b))
    if np.any((sp == 0) & (sq == 0)):
        return None
    cross_pq, cross_ab = sp * sq < 0, oa * ob < 0
    proper = np.nonzero(cross_pq & cross_ab)[0]
    d, e = q[proper] - p[proper], b[proper] - a[proper]
    t = ((a[proper, 0] - p[proper, 0]) * e[:, 1] - (a[proper, 1] - p[proper, 1]) * e[:, 0]) / (
        d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0])
    x = p[proper] + t[:, None] * d
    on_edge_p, on_edge_q = np.nonzero((sp == 0) & cross_ab)[0], np.nonzero((sq == 0) & cross_ab)[0]
    on_face_a, on_face_b = np.nonzero((oa == 0) & cross_pq)[0], np.nonzero((ob == 0) & cross_pq)[0]
    face_cut = (np.concatenate([si[proper], si[on_face_a], si[on_face_b]]),
                np.concatenate([x, a[on_face_a], b[on_face_b]]))
    edge_cut = (np.concatenate([ei[proper], ei[on_edge_p], ei[on_edge_q]]),
                np.concatenate([x, p[on_edge_p], q[on_edge_q]]))
    f_sub, f_of = _cut(p_lo, p_hi, *face_cut)
    e_sub, e_of = _cut(e_lo, e_hi, *edge_cut)
    return np.concatenate([f_sub, e_sub]), np.concatenate([f_of, len(faces) + e_of])


def _cut(lo: np.ndarray, hi: np.ndarray, which: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segments lo -> hi cut at the points ``at`` on segments ``which``: the sub-segments (N, 2, 2), each
    from lo towards hi, and the segment of each."""
    n = len(lo)
    seg = np.concatenate([np.arange(n), which, np.arange(n)])
    xy = np.concatenate([lo, at, hi])
    d = hi[seg] - lo[seg]
    par = np.einsum("ij,ij->i", xy - lo[seg], d)
    par[:n], par[n + len(which):] = -np.inf, np.inf
    order = np.lexsort((par, seg))
    seg, xy = seg[order], xy[order]
    keep = np.r_[True, (seg[1:] != seg[:-1]) | np.any(xy[1:] != xy[:-1], axis=1)]
    seg, xy = seg[keep], xy[keep]
    join = np.nonzero(seg[1:] == seg[:-1])[0]
    return np.stack([xy[join], xy[join + 1]], axis=1), seg[join]
