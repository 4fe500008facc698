"""Node a crack network in numpy: split every line where it meets another, for polygonize.

GEOS noding (``union_all``) indexes monotone chains by their Cartesian envelopes; radial cracks all
overlap there near the impact (2,000 radials: about 0.35 s). The crossings are found here instead with
the polar boxes of :mod:`arrest` (radial cracks are thin boxes in (angle, radius) about the impact), each
crossing point is computed once and inserted into both segments, and the lines are cut at every point
where two of them meet. The caller checks the faces (their areas must sum to the pane's) and falls back
to GEOS when they do not, e.g. for collinear overlaps, which this noder does not split.

Used for patterns of radials and branches only: those meet at T-junctions that overshoot (see
:mod:`pattern`), proper crossings. Concentric chord rings pass through their spoke points, which lie on
a spoke only to rounding error; GEOS's robust noder handles those, this one does not (yet).
"""

from __future__ import annotations

import numpy as np
import shapely

from .arrest import polar_boxes, segment_params, self_overlaps


def node(polylines: list[np.ndarray], origin: np.ndarray) -> np.ndarray:
    """The edges (shapely LineStrings) of the planar graph that ``polylines`` ((n_i, 2) arrays, m) make:
    every line cut at its crossings with the others, at vertices it shares with another line and at
    its ends. ``origin`` (m) is the point the lines radiate from (the impact)."""
    xy, edge, _ = node_packed(np.concatenate(polylines), np.array([len(p) for p in polylines]), origin)
    return shapely.linestrings(xy, indices=edge)


def node_packed(coords: np.ndarray, lengths: np.ndarray, origin: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`node` of the polylines packed in ``coords`` (n, 2) m, ``lengths`` points each, its edges packed too:
    (points (P, 2) m, the edge of each point (P,), edge by edge in order, and the point each is (P,): equal
    coordinates, equal number; 0, 1, ...)."""
    owner = np.repeat(np.arange(len(lengths)), lengths)
    seg = np.nonzero(owner[1:] == owner[:-1])[0]                  # segment s runs coords[s] -> coords[s + 1]
    p0, p1 = coords[seg], coords[seg + 1]
    a, b = self_overlaps(polar_boxes(p0, p1, np.asarray(origin, float)))
    # consecutive segments of a line meet only at their shared vertex (t = 1, u = 0 exactly): nothing to insert
    apart = seg[b] != seg[a] + 1
    a, b = a[apart], b[apart]
    t, u = segment_params(p0[a], p1[a], p0[b], p1[b])
    hit = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    a, b, t, u = a[hit], b[hit], t[hit], u[hit]
    t_in, u_in = (t > 0) & (t < 1), (u > 0) & (u < 1)
    # one point per crossing, shared by both segments; an end of one segment on the other is that end
    point = p0[a] + t[:, None] * (p1[a] - p0[a])
    point = np.where((u == 0)[:, None], p0[b], np.where((u == 1)[:, None], p1[b], point))
    point = np.where((t == 0)[:, None], p0[a], np.where((t == 1)[:, None], p1[a], point))
    ins_seg = np.concatenate([a[t_in], b[u_in]])
    ins_par = np.concatenate([t[t_in], u[u_in]])
    ins_xy = np.concatenate([point[t_in], point[u_in]])
    # every vertex (at the start of its segment, or the end of a line) and every inserted point, in order
    vert_seg = np.arange(len(coords))                             # vertex k starts segment at coords index k
    vert_par = np.zeros(len(coords))
    last = np.r_[owner[1:] != owner[:-1], True]
    vert_par[last] = 2.0                                          # a line's last vertex after everything
    ins_key = seg[ins_seg]
    key = np.concatenate([vert_seg, ins_key])
    par = np.concatenate([vert_par, ins_par])
    xy = np.concatenate([coords, ins_xy])
    line = np.concatenate([owner, owner[ins_key]])
    order = np.lexsort((par, key))
    xy, line = xy[order], line[order]
    same = np.r_[False, (line[1:] == line[:-1]) & np.all(xy[1:] == xy[:-1], axis=1)]
    xy, line = xy[~same], line[~same]
    first = np.r_[True, line[1:] != line[:-1]]
    end = np.r_[line[1:] != line[:-1], True]
    twice, group = _shared(xy)
    is_node = first | end | twice
    # cut each line at its nodes: an inner node ends one edge and starts the next
    inner = is_node & ~first & ~end
    rep = np.where(inner, 2, 1)
    xy2, group = np.repeat(xy, rep, axis=0), np.repeat(group, rep)
    start = np.repeat(first | inner, rep)
    start[np.cumsum(rep)[inner] - 2] = False                      # the first copy of an inner node ends
    edge = np.cumsum(start) - 1
    n_pts = np.bincount(edge)
    ok = n_pts[edge] >= 2
    if not ok.all():
        xy2, group, edge = xy2[ok], group[ok], np.unique(edge[ok], return_inverse=True)[1].ravel()
    return xy2, edge, group


def _shared(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which points (k, 2) occur more than once (exactly equal coordinates), and the point each is (0, 1, ...
    over the distinct ones): one lexsort, where ``np.unique(axis=0)`` sorts a structured view (2,000 radials:
    5 ms instead of 60 ms)."""
    order = np.lexsort((xy[:, 1], xy[:, 0]))
    s = xy[order]
    same = np.all(s[1:] == s[:-1], axis=1)                       # equal to the next in sorted order
    twice = np.r_[same, False] | np.r_[False, same]
    out = np.empty(len(xy), bool)
    out[order] = twice
    group = np.empty(len(xy), np.int64)
    group[order] = np.cumsum(np.r_[True, ~same]) - 1
    return out, group
