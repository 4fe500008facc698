"""Where a walking crack stops: the pane's edge or an earlier crack (T-junction arrest).

The candidate crossings of a generation are found at once with shapely's STRtree (C, vectorised), the
paths walked forward in a few chunks of steps so that a crack is searched only until it stops; the
order-dependent choice (crack i stops at crack j only if j was there first) is made in waves of cracks
that do not depend on each other, each wave at once in numpy.

Candidates come from bounding boxes in polar coordinates about the impact: cracks radiate from it, so
in (angle, radius) they are nearly parallel thin boxes, while their Cartesian boxes all overlap near the
impact (2,000 radials: 6.5 million Cartesian candidate pairs for 1,600 true crossings).
"""

from __future__ import annotations

import numpy as np
import shapely

from .walk import Walk

#: A crossing closer than this fraction of a segment to a crack's own start is its root, not an arrest.
START_TOLERANCE = 1e-7
#: Steps of every path searched at a time against the older cracks and the edge after the first step; each
#: later chunk is twice the one before (see :func:`first_hits`).
STATIC_CHUNK = 4
#: A box query testing at most this many pairs of boxes runs in numpy, without an STRtree.
BRUTE_FORCE_PAIRS = 1 << 17
#: A self-query of n boxes sweeps them in angle (:func:`self_overlaps`) while that tests at most this many
#: candidate pairs per box; past it (boxes wide in angle) the STRtree takes over.
SWEEP_PAIRS_PER_BOX = 64
#: Consecutive segments of a crack that share one coarse box in :func:`overlapping_pairs`.
GROUP = 4
#: Segments per line, on average, from which :func:`overlapping_pairs` searches through coarse boxes.
GROUP_MIN_MEAN = 3.0


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def segment_params(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameters (t along p, u along q) where segments p0p1 and q0q1 cross; NaN where parallel."""
    r, s, qp = p1 - p0, q1 - q0, q0 - p0
    den = _cross(r, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(den != 0, _cross(qp, s) / den, np.nan)
        u = np.where(den != 0, _cross(qp, r) / den, np.nan)
    return t, u


def polar_boxes(p0: np.ndarray, p1: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Boxes (n, 4) = (angle_lo, r_lo, angle_hi, r_hi) that hold segments p0p1 in polar coordinates about
    ``origin`` (rad, m). angle_lo is in [-pi, pi); angle_hi - angle_lo <= pi, except a segment through the
    origin, which gets every angle. A segment's angle about a point off it changes monotonically along
    it by less than pi, and its radius lies between its distance from the point and its farther end.
    """
    a, b = p0 - origin, p1 - origin
    r0, r1 = np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
    scale = np.maximum(np.maximum(r0, r1), 1e-300)
    t0 = np.arctan2(a[:, 1], a[:, 0])
    t1 = np.arctan2(b[:, 1], b[:, 0])
    tiny = 1e-12 * scale
    t0 = np.where(r0 <= tiny, t1, t0)                      # a segment from the origin is a ray: one angle
    t1 = np.where(r1 <= tiny, t0, t1)
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.clip(-np.einsum("ij,ij->i", a, d) / dd, 0.0, 1.0)
    f = np.nan_to_num(f)
    foot = a + f[:, None] * d
    r_lo = np.minimum(np.hypot(foot[:, 0], foot[:, 1]), np.minimum(r0, r1))
    r_hi = np.maximum(r0, r1)
    sweep = np.mod(t1 - t0 + np.pi, 2 * np.pi) - np.pi          # signed, in [-pi, pi)
    lo = t0 + np.minimum(sweep, 0.0)
    hi = t0 + np.maximum(sweep, 0.0)
    through = (r_lo <= tiny) & (r0 > tiny) & (r1 > tiny)        # passes through the origin
    lo = np.where(through, -np.pi, lo)
    hi = np.where(through, np.pi, hi)
    shift = np.floor((lo + np.pi) / (2 * np.pi)) * 2 * np.pi    # angle_lo into [-pi, pi)
    pad_t, pad_r = 1e-9, 1e-9 * scale
    return np.stack([lo - shift - pad_t, r_lo - pad_r, hi - shift + pad_t, r_hi + pad_r], axis=1)


class BoxPieces:
    """Polar boxes (n, 4) cut at the angle's wrap: a box past +pi becomes two, [lo, pi] and [-pi, hi - 2 pi].

    ``pieces`` (k, 4) are the boxes then the second parts of the cut ones, ``owner`` the box each piece
    belongs to, ``wrap`` which boxes were cut; :attr:`geoms` are the pieces' diagonals as shapely lines
    (an STRtree indexes envelopes), made once and only when asked for.
    """

    def __init__(self, boxes: np.ndarray):
        self.size = len(boxes)
        self.wrap = boxes[:, 2] > np.pi
        cut = np.nonzero(self.wrap)[0]
        self.pieces = np.concatenate([boxes, boxes[cut]])
        self.pieces[cut, 2] = np.pi
        self.pieces[len(boxes):, 0] = -np.pi
        self.pieces[len(boxes):, 2] -= 2 * np.pi
        self.owner = np.concatenate([np.arange(len(boxes)), cut])
        self._geoms = None

    @property
    def geoms(self) -> np.ndarray:
        if self._geoms is None:
            self._geoms = shapely.linestrings(self.pieces.reshape(-1, 2, 2))
        return self._geoms


class BoxTree:
    """An STRtree of polar boxes that also finds overlaps across the angle's wrap at +-pi.

    A query that would test at most :data:`BRUTE_FORCE_PAIRS` pairs of pieces (the pane's edge against a
    chunk of cracks) tests them all in numpy instead: no tree, no shapely lines.
    """

    def __init__(self, boxes: np.ndarray | BoxPieces):
        self._p = boxes if isinstance(boxes, BoxPieces) else BoxPieces(boxes)
        self.size = self._p.size
        self._tree = None

    @property
    def tree(self) -> shapely.STRtree:
        if self._tree is None:
            self._tree = shapely.STRtree(self._p.geoms)
        return self._tree

    def query(self, boxes: np.ndarray | BoxPieces | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(index of the query box, index of the tree box) of every overlapping pair, each pair once;
        ``None`` queries the tree's own boxes."""
        q = self._p if boxes is None else boxes if isinstance(boxes, BoxPieces) else BoxPieces(boxes)
        if q.size == 0 or self.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if len(q.pieces) * len(self._p.pieces) <= BRUTE_FORCE_PAIRS:
            u, v = q.pieces, self._p.pieces                     # envelopes meet, edges included (as GEOS)
            a, b = np.nonzero((u[:, None, 0] <= v[None, :, 2]) & (u[:, None, 2] >= v[None, :, 0])
                              & (u[:, None, 1] <= v[None, :, 3]) & (u[:, None, 3] >= v[None, :, 1]))
        else:
            a, b = self.tree.query(q.geoms)
        a, b = q.owner[a], self._p.owner[b]
        twice = q.wrap[a] | self._p.wrap[b]                     # only a cut box can meet another twice
        if twice.any():
            key = np.unique(a[twice].astype(np.int64) * self.size + b[twice])
            a = np.concatenate([a[~twice], key // self.size])
            b = np.concatenate([b[~twice], key % self.size])
        return a, b


def self_overlaps(boxes: np.ndarray | BoxPieces) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (a, b), a < b, of polar ``boxes`` (n, 4) whose boxes overlap (edges included), each once: the
    pairs of ``BoxTree(boxes).query()`` with a < b, in another order.

    Radial segments are thin in angle, so a sweep over the pieces sorted by angle_lo meets few candidates:
    each piece against the pieces whose angle_lo falls within its own angle range (2,000 radials: 24,000
    segments, 280,000 candidates, 8 ms where the STRtree self-query takes 31 ms). When the candidates
    exceed :data:`SWEEP_PAIRS_PER_BOX` per box, the tree answers instead.
    """
    p = boxes if isinstance(boxes, BoxPieces) else BoxPieces(boxes)
    if p.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    order = np.argsort(p.pieces[:, 0], kind="stable")
    s = p.pieces[order]
    count = np.maximum(np.searchsorted(s[:, 0], s[:, 2], side="right") - np.arange(len(s)) - 1, 0)
    total = int(count.sum())
    if total > SWEEP_PAIRS_PER_BOX * len(s):
        a, b = BoxTree(p).query()
        keep = a < b
        return a[keep], b[keep]
    i = np.repeat(np.arange(len(s)), count)
    j = np.arange(total) - np.repeat(np.cumsum(count) - count, count) + i + 1
    meet = (s[i, 1] <= s[j, 3]) & (s[i, 3] >= s[j, 1])            # angle_lo of j lies in i's angle range
    a, b = p.owner[order[i[meet]]], p.owner[order[j[meet]]]
    a, b = np.minimum(a, b), np.maximum(a, b)
    keep = a < b
    a, b = a[keep], b[keep]
    twice = p.wrap[a] | p.wrap[b]                               # only a cut box can meet another twice
    if twice.any():
        key = np.unique(a[twice].astype(np.int64) * p.size + b[twice])
        a = np.concatenate([a[~twice], key // p.size])
        b = np.concatenate([b[~twice], key % p.size])
    return a, b


def overlapping_pairs(boxes: np.ndarray, line: np.ndarray, distinct: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (a, b), a < b, of polar ``boxes`` (n, 4) that overlap, each once; ``line`` (n,) names the
    polyline each box's segment belongs to, its segments consecutive and in order. ``distinct``: only the
    pairs of segments of different lines.

    Lines of many segments (at least :data:`GROUP_MIN_MEAN` on average: the radials) are searched through
    coarse boxes round :data:`GROUP` consecutive segments of a line: a self-query of the segments themselves
    mostly returns each segment with itself and its neighbours on the same line (2,000 radials: 53,000
    pairs for 130 between different cracks). The coarse pairs are expanded to their segments and those
    kept whose own boxes overlap, so the pairs are those a tree of the segments gives.
    """
    n = len(boxes)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if n < GROUP_MIN_MEAN * (np.count_nonzero(line[1:] != line[:-1]) + 1):
        a, b = self_overlaps(boxes)
        if distinct:
            keep = line[a] != line[b]
            a, b = a[keep], b[keep]
        return a, b
    new_line = np.r_[True, line[1:] != line[:-1]]
    line_start = np.maximum.accumulate(np.where(new_line, np.arange(n), 0))
    first = np.nonzero(new_line | ((np.arange(n) - line_start) % GROUP == 0))[0]   # first segment of each group
    size = np.diff(np.r_[first, n])
    coarse = np.stack([np.minimum.reduceat(boxes[:, 0], first), np.minimum.reduceat(boxes[:, 1], first),
                       np.maximum.reduceat(boxes[:, 2], first), np.maximum.reduceat(boxes[:, 3], first)], axis=1)
    ga, gb = self_overlaps(coarse)
    if distinct:
        keep = line[first[ga]] != line[first[gb]]
        ga, gb = ga[keep], gb[keep]
    else:                                                        # a group with itself too
        ga, gb = np.r_[ga, np.arange(len(first))], np.r_[gb, np.arange(len(first))]
    count = size[ga] * size[gb]
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    ga, gb = np.repeat(ga, count), np.repeat(gb, count)
    a, b = first[ga] + k // size[gb], first[gb] + k % size[gb]
    keep = a < b
    a, b = a[keep], b[keep]
    u, v = boxes[a], boxes[b]
    turn = 2 * np.pi * np.array([-1.0, 0.0, 1.0])[:, None]           # the angle's wrap: shift b by a turn
    meet = np.any((u[:, 0] <= v[:, 2] + turn) & (v[:, 0] + turn <= u[:, 2]), axis=0)
    meet &= (u[:, 1] <= v[:, 3]) & (v[:, 1] <= u[:, 3])
    return a[meet], b[meet]


class Network:
    """The cracks accepted so far plus the pane's edge, as segments.

    The older cracks are indexed by one :class:`BoxTree` per generation (the edge is the first), built
    once when the generation closes; a generation's own crossings are kept, packed, while it resolves.
    """

    def __init__(self, polygon: shapely.Polygon, origin=(0.0, 0.0)):
        self.origin = np.asarray(origin, float)
        self.polygon = shapely.Polygon(polygon)
        shapely.prepare(self.polygon)
        rings = [polygon.exterior, *polygon.interiors]
        segs = []
        for ring in rings:
            c = np.asarray(ring.coords)
            segs.append(np.stack([c[:-1], c[1:]], axis=1))
        self._static = np.concatenate(segs)                      # (S, 2, 2)
        self._trees: list[tuple[BoxTree, int]] = []              # (tree, index of its first segment)
        self._indexed = 0                                        # segments of _static in the trees
        self._generation: list[np.ndarray] = []
        self.begin_generation(np.zeros((0, 2, 2)))

    # -- the older cracks and the edge ----------------------------------------------
    def query_static(self, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(index of the query box, index into the older segments) of every overlapping pair of polar boxes."""
        if self._indexed < len(self._static):
            new = self._static[self._indexed:]
            self._trees.append((BoxTree(polar_boxes(new[:, 0], new[:, 1], self.origin)), self._indexed))
            self._indexed = len(self._static)
        query = BoxPieces(boxes)
        found = [(a, b + first) for tree, first in self._trees for a, b in [tree.query(query)] if len(a)]
        if not found:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate([a for a, _ in found]), np.concatenate([b for _, b in found])

    # -- one generation -------------------------------------------------------------
    def begin_generation(self, paths: np.ndarray) -> None:
        """Start resolving ``paths`` (m, K+1, 2); none is accepted yet."""
        self._paths = paths
        self._accepted_len = np.zeros(len(paths), np.int64)      # points kept of each accepted crack
        self._tails = np.zeros((len(paths), 2))
        empty = np.zeros(0, np.int64)
        self._pairs = (empty, empty, empty, empty)                 # crack i, its segment, earlier crack j, j's segment

    def record_crossings(self, i: np.ndarray, k: np.ndarray, j: np.ndarray, kj: np.ndarray) -> None:
        """Segment ``k`` of crack ``i`` crosses segment ``kj`` of the earlier crack ``j`` of this generation
        (arrays, one entry per crossing)."""
        order = np.argsort(i, kind="stable")
        self._pairs = (i[order], k[order], j[order], kj[order])

    def accept_many(self, cracks: np.ndarray, points: np.ndarray, lengths: np.ndarray) -> None:
        """Cracks ``cracks`` keep their polylines, given packed: ``lengths[n]`` points each, in turn, in
        ``points`` (the tentative points then at most one cut tail point)."""
        if not len(cracks):
            return
        self._accepted_len[cracks] = lengths
        has = lengths > 0
        self._tails[cracks[has]] = points[np.cumsum(lengths)[has] - 1]
        owner = np.repeat(np.arange(len(lengths)), lengths)
        inner = np.nonzero(owner[1:] == owner[:-1])[0]
        if len(inner):
            self._generation.append(np.stack([points[inner], points[inner + 1]], axis=1))

    def close_generation(self) -> None:
        if self._generation:
            self._static = np.concatenate([self._static, *self._generation])
        self._generation = []
        self.begin_generation(np.zeros((0, 2, 2)))

    def waves(self) -> np.ndarray:
        """Each crack's wave (m,): 0 for a crack that crosses no earlier crack of its generation, else one
        more than the highest wave of the earlier cracks it crosses, so each wave can be resolved at once
        after the ones before it. A longest path in the crossing graph (j < i: acyclic), found by relaxing
        all crossings together once per wave."""
        i, _, j, _ = self._pairs
        level = np.zeros(len(self._paths), np.int64)
        if not len(i):
            return level
        crossing = np.zeros(len(self._paths), bool)
        crossing[i] = True
        level[crossing] = 1
        while True:
            below = np.zeros_like(level)
            np.maximum.at(below, i, level[j])
            new = np.where(crossing, below + 1, 0)
            if np.array_equal(new, level):
                return level
            level = new

    def first_hits_of_wave(self, cracks: np.ndarray, pos: np.ndarray, point: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray]:
        """The earliest stop of each of ``cracks`` (sorted; one wave, so the earlier cracks each crosses are
        all accepted) given its stop ``pos`` (segment + fraction), ``point`` at the edge or an older crack:
        the crossings with the parts of the earlier cracks of its generation that were kept."""
        pos, point = pos.copy(), point.copy()
        i, k, j, kj = self._pairs
        lo, hi = np.searchsorted(i, cracks), np.searchsorted(i, cracks, side="right")
        count = hi - lo
        owner = np.repeat(np.arange(len(cracks)), count)
        pick = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + np.repeat(lo, count)
        k, j, kj = k[pick], j[pick], kj[pick]
        alive = kj < self._accepted_len[j] - 1                    # that segment of j exists
        owner, k, j, kj = owner[alive], k[alive], j[alive], kj[alive]
        if not len(owner):
            return pos, point
        q0 = self._paths[j, kj]
        last = kj + 1 == self._accepted_len[j] - 1                # j's last segment ends at its cut tail
        q1 = np.where(last[:, None], self._tails[j], self._paths[j, kj + 1])
        crack = cracks[owner]
        p0, p1 = self._paths[crack, k], self._paths[crack, k + 1]
        t, u = segment_params(p0, p1, q0, q1)
        ok = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        if not ok.any():
            return pos, point
        owner, where = owner[ok], k[ok] + t[ok]
        hit = p0[ok] + t[ok, None] * (p1[ok] - p0[ok])
        order = np.lexsort((where, owner))
        first = order[np.r_[True, owner[order][1:] != owner[order][:-1]]]
        better = where[first] < pos[owner[first]]
        pos[owner[first][better]] = where[first][better]
        point[owner[first][better]] = hit[first][better]
        return pos, point


def _crossings(p0, p1, q0, q1, start) -> tuple[np.ndarray, np.ndarray]:
    """Which segments p0p1 truly cross q0q1 away from their crack's ``start``, and where (t along p)."""
    t, u = segment_params(p0, p1, q0, q1)
    crossing = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    hit = p0 + np.nan_to_num(t)[:, None] * (p1 - p0)
    crossing &= np.linalg.norm(hit - start, axis=1) > START_TOLERANCE * np.linalg.norm(p1 - p0, axis=1)
    return crossing, t


def _hits(p0, p1, a, q0, q1, start) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_crossings` of segments ``p0[a] p1[a]`` with ``q0 q1``, the crossing ones only: (their ``a``, t
    along p, crossing point), the point worked out only where the segments cross."""
    r = p1[a] - p0[a]
    t, u = segment_params(p0[a], p1[a], q0, q1)
    ok = np.nonzero((t >= 0) & (t <= 1) & (u >= 0) & (u <= 1))[0]
    t, r = t[ok], r[ok]
    hit = p0[a[ok]] + t[:, None] * r
    far = np.linalg.norm(hit - start[ok], axis=1) > START_TOLERANCE * np.linalg.norm(r, axis=1)
    return a[ok[far]], t[far], hit[far]


def first_hits(network: Network, walk: Walk, last_segment: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """For each tentative path of ``walk`` (m, K+1, 2): the first crossing with the edge or an older crack.

    ``last_segment`` (m,) is, per path, the last segment that can matter (a crack that branches at point b
    keeps segments < b, and a crossing on segment b at its start still stops it there): later ones are never
    searched, nor worked out by the walk. Returns (position = segment index + fraction, or inf; crossing
    point); a crossing past a path's ``last_segment`` is reported as inf. Also records, in the network,
    every crossing between paths of this generation for :meth:`Network.first_hits_of_wave`. Every point of
    a segment searched is worked out on return.
    """
    paths = walk.points
    m, k1, _ = paths.shape
    n_seg = k1 - 1
    network.begin_generation(paths)
    start = paths[:, 0]
    useful = np.full(m, n_seg - 1) if last_segment is None else np.clip(last_segment, 0, n_seg - 1)
    pos = np.full(m, np.inf)
    point = np.full((m, 2), np.nan)
    off0 = np.zeros(m, bool)                                     # the first segment ends off the pane
    # The paths are walked forward in chunks of steps (1, then STATIC_CHUNK, doubling): per chunk, the
    # segments that end off the pane (outside, in a hole or on the edge) are found, and a crack's later
    # segments, which can neither stop nor be stopped, are never looked at; then bounding-box candidates
    # against the older cracks and the edge come from the tree (C) and the exact crossing test runs in
    # numpy. A crack that met an older one, left the pane or passed its last useful segment is searched no
    # further (most branches stop within a step of their start; the first hit is in the first chunk with any).
    searched, searched_boxes = [], []
    active = np.arange(m)
    lo, size = 0, 1
    while len(active) and lo < n_seg:
        steps = np.arange(lo, min(lo + size, n_seg))
        lo, size = lo + len(steps), max(STATIC_CHUNK, 2 * size)
        crack = np.broadcast_to(active, (len(steps), len(active)))          # step-major, as walked
        step = np.broadcast_to(steps[:, None], crack.shape)
        want = step <= useful[crack]
        crack, step = crack[want], step[want]
        walk.extend(active, int(steps[-1]) + 2)
        seg = crack * n_seg + step                                         # segment = crack * n_seg + step
        p0, p1 = paths[crack, step], paths[crack, step + 1]
        off = ~shapely.contains_xy(network.polygon, p1[:, 0], p1[:, 1])
        if steps[0] == 0:
            off0[crack[off & (step == 0)]] = True
        ends = np.full(m, n_seg)                                           # first step ending off the pane
        np.minimum.at(ends, crack[off], step[off])
        inside = step <= ends[crack]
        crack, step, seg, p0, p1 = crack[inside], step[inside], seg[inside], p0[inside], p1[inside]
        if len(seg):
            boxes = polar_boxes(p0, p1, network.origin)
            searched.append(seg)
            searched_boxes.append(boxes)
            a, b = network.query_static(boxes)
            if len(a):
                a, t, hit = _hits(p0, p1, a, network._static[b, 0], network._static[b, 1], start[crack[a]])
            if len(a):
                # each crack's first crossing: the smallest position, the first such candidate (as a stable sort)
                owner, where = crack[a], step[a] + t
                best = np.full(m, np.inf)
                np.minimum.at(best, owner, where)
                first = np.full(m, len(a))
                at_best = np.nonzero(where == best[owner])[0]
                np.minimum.at(first, owner[at_best], at_best)
                firsts = first[first < len(a)]
                pos[owner[firsts]] = where[firsts]
                point[owner[firsts]] = hit[firsts]
        done = (ends[active] < n_seg) | (useful[active] < lo) | np.isfinite(pos[active])
        active = active[~done]
    if searched:
        live = np.concatenate(searched)
        order = np.argsort(live, kind="stable")                  # back in segment order
        live, boxes = live[order], np.concatenate(searched_boxes)[order]
    else:
        live, boxes = np.zeros(0, np.int64), np.zeros((0, 4))
    seg_owner, seg_index = np.divmod(live, n_seg)
    # A crack that starts on the edge (an impact on the outline or a corner) and heads off the pane
    # has no crossing past its start: it stops where it starts.
    outward = off0 & ~(pos < 1.0)
    pos[outward], point[outward] = 0.0, start[outward]
    # Segments past a crack's stop at the edge or an older crack do not exist.
    kept = seg_index <= pos[seg_owner]
    live, boxes, seg_owner, seg_index = live[kept], boxes[kept], seg_owner[kept], seg_index[kept]

    b, a = overlapping_pairs(boxes, seg_owner, distinct=True)    # b < a: only earlier cracks can stop crack a
    if len(a):
        ia, ka, ib, kb = seg_owner[a], seg_index[a], seg_owner[b], seg_index[b]
        crossing, _ = _crossings(paths[ia, ka], paths[ia, ka + 1], paths[ib, kb], paths[ib, kb + 1], start[ia])
        a, b = a[crossing], b[crossing]
    network.record_crossings(seg_owner[a], seg_index[a], seg_owner[b], seg_index[b])
    return pos, point
