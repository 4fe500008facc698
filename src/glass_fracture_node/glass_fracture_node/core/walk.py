"""Tentative crack paths: a heading random walk, whose points are worked out only as far as they are asked for.

A crack walks forward until it meets the edge, an older crack or its branch point, and most branches stop
within a step or two of their start (2,000 radials: 3,858 branches of 106 steps each, 85 % stopped in the
first). All random numbers of a walk are drawn when it is made, in one fixed order, so the stream of the
generator and every point do not depend on how far the points are asked for.
"""

from __future__ import annotations

import numpy as np


class Walk:
    """Tentative crack paths ``points`` (m, n_steps + 1, 2) m: a heading random walk of ``step`` m per point.

    The heading changes by N(0, curviness) rad per step; each point (not the start) is displaced
    sideways by N(0, jaggedness) m without accumulating. With ``spacing`` (rad, the angle between
    neighbouring cracks from one point) the jitter near the start is capped at a fifth of the gap to
    the neighbour, so a jagged star does not cross itself at its centre.

    Only the first ``filled[i]`` points of crack i are worked out (the others are NaN); :meth:`extend`
    works out more. Each point is the same, to the bit, however the walk was extended to reach it: the
    running sums carry on from where they stopped.
    """

    def __init__(self, rng: np.random.Generator, starts: np.ndarray, headings: np.ndarray, n_steps: int,
                 step: float, curviness: float, jaggedness: float, spacing: float | None = None):
        m = len(starts)
        self.step = float(step)
        self.n_points = n_steps + 1
        turns = rng.normal(0.0, curviness, (m, n_steps)) if curviness > 0 else np.zeros((m, n_steps))
        turns[:, 0] = 0.0
        self._turns = turns
        self._side = None
        if jaggedness > 0:
            self._side = rng.normal(0.0, 1.0, (m, n_steps))
            sigma = np.full(n_steps, jaggedness)
            if spacing is not None:
                sigma = np.minimum(sigma, 0.2 * spacing * step * np.arange(1, n_steps + 1))
            self._sigma = sigma
        self._starts = np.asarray(starts, float)
        self._headings = np.asarray(headings, float)
        self._turned = np.zeros(m)                       # running sum of the turns (rad)
        self._walked = np.zeros((m, 2))                  # running sum of the steps (m)
        self.points = np.full((m, self.n_points, 2), np.nan)
        self.points[:, 0] = self._starts
        self.filled = np.ones(m, np.int64)

    def __len__(self) -> int:
        return len(self.points)

    def extend(self, cracks: np.ndarray, n_points: int) -> None:
        """Work out the first ``n_points`` points (at most all) of each of ``cracks``."""
        n_points = min(int(n_points), self.n_points)
        cracks = np.asarray(cracks, np.int64)
        cracks = cracks[self.filled[cracks] < n_points]
        if not len(cracks):
            return
        have = self.filled[cracks]
        for lo in np.unique(have).tolist():
            self._fill(cracks[have == lo], lo, n_points)

    def extend_all(self) -> None:
        self.extend(np.arange(len(self.points)), self.n_points)

    def _fill(self, c: np.ndarray, lo: int, hi: int) -> None:
        """Points lo..hi-1 of cracks ``c``, which have points 0..lo-1 (point p ends step p - 1)."""
        s0, s1 = lo - 1, hi - 1
        turns = self._turns[c, s0:s1]
        if s0 == 0:
            turned = np.cumsum(turns, axis=1)
        else:                                            # carry the running sum on, in the same order
            turned = np.cumsum(np.concatenate([self._turned[c, None], turns], axis=1), axis=1)[:, 1:]
        self._turned[c] = turned[:, -1]
        theta = self._headings[c, None] + turned
        direction = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        moved = self.step * direction
        if s0 == 0:
            walked = np.cumsum(moved, axis=1)
        else:
            walked = np.cumsum(np.concatenate([self._walked[c, None], moved], axis=1), axis=1)[:, 1:]
        self._walked[c] = walked[:, -1]
        centre = self._starts[c, None, :] + walked
        if self._side is not None:
            side = self._side[c, s0:s1] * self._sigma[s0:s1]
            centre = centre + side[..., None] * np.stack([-direction[..., 1], direction[..., 0]], axis=-1)
        self.points[c, lo:hi] = centre
        self.filled[c] = hi
