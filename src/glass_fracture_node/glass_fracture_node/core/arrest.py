"""Where a walking crack stops: the pane's edge or an earlier crack (T-junction arrest).

All candidate crossings of a generation are found at once with shapely's STRtree (C, vectorised);
only the order-dependent choice (crack i stops at crack j only if j was there first) loops in Python.
"""

from __future__ import annotations

import numpy as np
import shapely

#: A crossing closer than this fraction of a segment to a crack's own start is its root, not an arrest.
START_TOLERANCE = 1e-7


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


class Network:
    """The cracks accepted so far plus the pane's edge, as segments."""

    def __init__(self, polygon: shapely.Polygon):
        rings = [polygon.exterior, *polygon.interiors]
        segs = []
        for ring in rings:
            c = np.asarray(ring.coords)
            segs.append(np.stack([c[:-1], c[1:]], axis=1))
        self._static = np.concatenate(segs)                      # (S, 2, 2)
        self._tree = None
        self._same: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._generation: list[np.ndarray] = []

    # -- one generation -------------------------------------------------------------
    def static_tree(self) -> shapely.STRtree:
        if self._tree is None:
            self._tree = shapely.STRtree(shapely.linestrings(self._static))
        return self._tree

    def begin_generation(self, paths: np.ndarray) -> None:
        """Start resolving ``paths`` (m, K+1, 2); none is accepted yet."""
        self._paths = paths
        self._accepted_len = np.zeros(len(paths), np.int64)      # points kept of each accepted crack
        self._tails = np.zeros((len(paths), 2))

    def accept(self, i: int, polyline: np.ndarray) -> None:
        """Crack ``i`` keeps ``polyline``: its tentative points then one cut tail point."""
        self._accepted_len[i] = len(polyline)
        if len(polyline):
            self._tails[i] = polyline[-1]
        if len(polyline) >= 2:
            self._generation.append(np.stack([polyline[:-1], polyline[1:]], axis=1))

    def close_generation(self) -> None:
        if self._generation:
            self._static = np.concatenate([self._static, *self._generation])
        self._tree = None
        self._same.clear()
        self._generation = []

    def first_hit_sequential(self, i: int, path: np.ndarray, static_pos: float, static_point: np.ndarray
                             ) -> tuple[float, np.ndarray]:
        """Earliest stop of crack ``i`` given the cracks of its generation accepted before it."""
        best_pos, best_point = static_pos, static_point
        if i not in self._same:
            return best_pos, best_point
        k, j, kj = self._same[i]
        alive = kj < self._accepted_len[j] - 1                    # that segment of j exists
        if not alive.any():
            return best_pos, best_point
        k, j, kj = k[alive], j[alive], kj[alive]
        q0 = self._paths[j, kj]
        last = kj + 1 == self._accepted_len[j] - 1                # j's last segment ends at its cut tail
        q1 = np.where(last[:, None], self._tails[j], self._paths[j, kj + 1])
        p0, p1 = path[k], path[k + 1]
        t, u = segment_params(p0, p1, q0, q1)
        ok = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        if ok.any():
            pos = np.where(ok, k + np.nan_to_num(t), np.inf)
            q = int(np.argmin(pos))
            if pos[q] < best_pos:
                best_pos, best_point = float(pos[q]), p0[q] + t[q] * (p1[q] - p0[q])
        return best_pos, best_point


def _crossings(p0, p1, q0, q1, start) -> tuple[np.ndarray, np.ndarray]:
    """Which segments p0p1 truly cross q0q1 away from their crack's ``start``, and where (t along p)."""
    t, u = segment_params(p0, p1, q0, q1)
    crossing = (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    hit = p0 + np.nan_to_num(t)[:, None] * (p1 - p0)
    crossing &= np.linalg.norm(hit - start, axis=1) > START_TOLERANCE * np.linalg.norm(p1 - p0, axis=1)
    return crossing, t


def first_hits(network: Network, paths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each tentative path (m, K+1, 2): the first crossing with the edge or an older crack.

    Returns (position = segment index + fraction, or inf; crossing point). Also records, in the
    network, every crossing between paths of this generation for :meth:`Network.first_hit_sequential`.
    """
    m, k1, _ = paths.shape
    n_seg = k1 - 1
    network.begin_generation(paths)
    p0 = paths[:, :-1].reshape(-1, 2)
    p1 = paths[:, 1:].reshape(-1, 2)
    lines = shapely.linestrings(np.stack([p0, p1], axis=1))
    seg_owner = np.repeat(np.arange(m), n_seg)
    seg_index = np.tile(np.arange(n_seg), m)
    start = paths[:, 0]

    pos = np.full(m, np.inf)
    point = np.full((m, 2), np.nan)
    # bounding-box candidates from the tree (C), the exact crossing test in numpy
    a, b = network.static_tree().query(lines)
    if len(a):
        crossing, t = _crossings(p0[a], p1[a], network._static[b, 0], network._static[b, 1], start[seg_owner[a]])
        a, t = a[crossing], t[crossing]
    if len(a):
        hit = p0[a] + t[:, None] * (p1[a] - p0[a])
        where = seg_index[a] + t
        order = np.lexsort((where, seg_owner[a]))
        owner_sorted = seg_owner[a][order]
        firsts = order[np.concatenate([[True], owner_sorted[1:] != owner_sorted[:-1]])]
        pos[seg_owner[a][firsts]] = where[firsts]
        point[seg_owner[a][firsts]] = hit[firsts]

    tree = shapely.STRtree(lines)
    a, b = tree.query(lines)
    keep = seg_owner[b] < seg_owner[a]                            # only earlier cracks can stop crack a
    a, b = a[keep], b[keep]
    if len(a):
        crossing, _ = _crossings(p0[a], p1[a], p0[b], p1[b], start[seg_owner[a]])
        a, b = a[crossing], b[crossing]
    if len(a):
        owner = seg_owner[a]
        order = np.argsort(owner, kind="stable")
        a, b, owner = a[order], b[order], owner[order]
        bounds = np.searchsorted(owner, np.arange(m + 1))
        for i in np.nonzero(np.diff(bounds))[0]:
            sl = slice(bounds[i], bounds[i + 1])
            network._same[int(i)] = (seg_index[a[sl]], seg_owner[b[sl]], seg_index[b[sl]])
    return pos, point
