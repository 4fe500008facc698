"""Small convex shards as box primitives: their own mass and inertia, a cheaper collision shape.

A comminution chip (core/crush.py) is a convex prism a few millimetres across, and a convex hull costs Bullet a
GJK/EPA search against every neighbour, where a box against a box or the floor has closed-form contacts with a
full manifold (and box stacks stay where they are). A shard collides as a box when it is a chip, one convex
piece at most PRIMITIVE_ACROSS plate thicknesses across (crush.py's chips end at 3 h), and the box of its
principal inertia, scaled to lie inside its outline (SHARD_GAP to spare), covers at least PRIMITIVE_FILL of the
footprint of the convex piece it replaces (itself the outline simplified and moved in). The box is smaller
than the chip (a hexagon's inscribed box of its own aspect); on millimetre chips nobody sees the difference,
and the speed is 1.4-1.8x for the demo's 666 shards (benchmarks/bench_sim.py). Mass and principal moments
stay the shard's exactly (the body is given them, not the box's). Pure numpy; pane frame, SI units.
"""

from __future__ import annotations

import numpy as np

from .. import clusters as geometry
from ..convex import SHARD_GAP

#: share of its convex piece's footprint a shard's fitted box must cover for the shard to collide as that box
PRIMITIVE_FILL = 0.4
#: plate thicknesses across (the largest extent of its outline) up to which a shard is a chip
PRIMITIVE_ACROSS = 3.0
#: |cos| of the angle between a chip's thickness axis (principal) and the plate's normal for it to be a box
ALIGNED = 0.999


def primitive_boxes(meshes, pieces, mass: np.ndarray, moments: np.ndarray, axes: np.ndarray,
                    centroid: np.ndarray, margin: float) -> np.ndarray:
    """(n, 3) m: half edges (along each shard's principal axes, less ``margin``) of the box each shard collides
    as, NaN for a shard that keeps its convex pieces. ``meshes``: (vertices, triangles, kinds) per shard, pane
    frame; ``pieces``: convex prisms per shard (None: not sent, every shard is a candidate when its top face
    is convex)."""
    n = len(mass)
    out = np.full((n, 3), np.nan)
    top = [m[0][m[0][:, 2] > 0, :2].astype(np.float64) for m in meshes]
    thick = np.array([float(np.ptp(m[0][:, 2])) for m in meshes])
    across = np.array([2.0 * float(np.linalg.norm(t - c[:2], axis=1).max()) if len(t) else np.inf
                       for t, c in zip(top, centroid)])
    single = np.array([len(t) >= 3 and (pieces is None or len(pieces[i]) == 1) for i, t in enumerate(top)], bool)
    single &= across <= PRIMITIVE_ACROSS * thick
    idx = np.nonzero(single)[0]
    if not len(idx):
        return out
    half = geometry.box_half_extents(mass[idx], moments[idx])
    rings, counts, areas = [], [], []
    for i in idx.tolist():
        xy = top[i] - centroid[i, :2]
        ring = xy[np.argsort(np.arctan2(xy[:, 1], xy[:, 0]))]     # a convex outline in the order of its angle
        rings.append(ring + centroid[i, :2])
        counts.append(len(ring))
        if pieces is not None:                                   # the prism's top ring: its second half
            piece = pieces[i][0]
            ring = piece[len(piece) // 2:, :2]
        x, y = ring.T
        areas.append(0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1))))
    scale = geometry.fit_inside(half, axes[idx], centroid[idx], np.concatenate(rings),
                                np.r_[0, np.cumsum(counts)], SHARD_GAP)
    in_plane = np.abs(axes[idx, 2, :]) < 0.5                      # the thickness keeps its own edge
    half = np.where(in_plane, half * scale[:, None], half)
    half = np.maximum(half - margin, 0.25 * half)
    footprint = 4.0 * np.prod(np.where(in_plane, half, 1.0), axis=1)
    # a chip about as thick as it is wide has two near-equal moments and principal axes that may lie askew to
    # the plate: its box would stand out of the slab, so it keeps its hull
    aligned = np.abs(axes[idx, 2, :]).max(axis=1) >= ALIGNED
    good = aligned & (in_plane.sum(1) == 2) & (footprint >= PRIMITIVE_FILL * np.maximum(np.array(areas), 1e-300))
    out[idx[good]] = half[good]
    return out
