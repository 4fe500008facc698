"""Pieces of glass on a chart cut open along a seam: parts either side glued into one piece. SI units.

A chart cut open along a seam (:func:`.flatten.seamed`) has the seam twice, once on each side of its outline.
On the glass the seam is no edge: a piece of glass that covers it is, in the chart, two (or more) polygons, one
by each side, glued along the stretches of seam they hold at the same place on the glass. This module keeps
such pieces (:class:`Seam`: where a chart point lies along the seam, and the map from one side's neighbourhood
to the other's) and splits them with a crack that goes on across the seam (:func:`fragments`).

Across a seam edge the chart's two sides are related, to first order, by the similarity that sends the edge on
one side onto the same mesh edge on the other (the map is conformal: locally a similarity). A crack, straight
in the chart, that leaves a part over the seam at a point goes on in the glued part from the same point of the
glass (the same mesh edge at the same fraction: exact, the chart being affine on each triangle), turned by that
similarity's angle. The two sides' crossings are then one point, and a piece splits there into two whose
stretches of seam meet at a point: no length of seam is a boundary between pieces but where a crack crosses.

A crack that does not cut a piece all the way round leaves it whole, its parts either side of the crack still
glued across the seam: a band round the bottle cut by a helix (the early, large pieces), or a crack that meets
the seam where the similarity is only approximate. Such a crack is kept in a large piece (the next crack may cut
it off) but not in one under :data:`SLITS` mean fragments, whose parts beside each other are unioned again: a
flat pane's piece has no such cracks, and kept ones made the fragments along the seam a fifth smaller (the next
crack through one cuts it in three).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from typing import Callable

import numpy as np
import shapely

from . import chemical, dicing
from .chart import Chart
from .faces import shared_edges

#: A piece under this many mean fragment areas keeps no crack that does not cut it through (module doc).
SLITS = 8.0
#: Stretches of seam (in seam edges) overlapping by less than this are not glued (a crack's two crossings,
#: the same point of the glass up to rounding).
GLUE = 1e-6


@dataclasses.dataclass
class Seam:
    """The seam of a cut-open chart as two polylines in it, vertex for vertex the same points of the glass.

    ``sides[0]`` runs through the seam's own mesh vertices, ``sides[1]`` through their copies (the last point is
    shared where the seam ends inside the glass); edge ``k`` of each is the same mesh edge."""

    sides: np.ndarray               # (2, m, 2) m, chart points
    tol: float                      # m: a point this close to a side lies on it

    @classmethod
    def of(cls, chart: Chart) -> "Seam":
        path = np.asarray(chart.cut, np.int64)
        n = len(chart.surface.vertices) - len(chart.copied)
        k = np.arange(len(path))
        copy = np.where(k < len(chart.copied), n + k, path)
        tol = 1e-9 * max(1.0, float(np.abs(chart.uv).max()))
        return cls(np.stack([chart.uv[path], chart.uv[copy]]), tol)

    def __post_init__(self):
        self.lines = [shapely.LineString(side) for side in self.sides]
        for line in self.lines:
            shapely.prepare(line)

    @property
    def edges(self) -> int:
        return self.sides.shape[1] - 1

    def turn(self, k: np.ndarray | int) -> np.ndarray:
        """Complex factor of the similarity sending side 0's edge ``k`` onto side 1's."""
        z = self.sides[:, :, 0] + 1j * self.sides[:, :, 1]
        return (z[1, np.add(k, 1)] - z[1, k]) / (z[0, np.add(k, 1)] - z[0, k])

    def locate(self, points: np.ndarray, side: int) -> tuple[np.ndarray, np.ndarray]:
        """Each point's place along ``side`` (edge index + fraction) and its distance (m) to that side."""
        a, b = self.sides[side, :-1], self.sides[side, 1:]
        ab = b - a
        rel = points[:, None] - a[None]
        t = np.clip(np.einsum("psj,sj->ps", rel, ab) / np.einsum("sj,sj->s", ab, ab), 0.0, 1.0)
        d = np.linalg.norm(rel - t[..., None] * ab[None], axis=2)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(points))
        return k + t[rows, k], d[rows, k]

    def stretches(self, polygons: np.ndarray) -> tuple[np.ndarray, ...]:
        """The stretches of seam the polygons' outlines hold: (polygon, side, start, end), start < end in edges."""
        empty = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0)
        if len(polygons) == 0:
            return empty
        rings, ring_poly = shapely.get_rings(polygons, return_index=True)
        xy, ring_of = shapely.get_coordinates(rings, return_index=True)
        same = ring_of[1:] == ring_of[:-1]
        p, q = xy[:-1][same], xy[1:][same]
        owner = ring_poly[ring_of[:-1][same]]
        out = [[], [], [], []]
        for side in (0, 1):
            line = self.lines[side]
            near = np.nonzero(shapely.dwithin(line, shapely.points(p), self.tol)
                              & shapely.dwithin(line, shapely.points(q), self.tol))[0]
            sp, dp = self.locate(p[near], side)
            sq, dq = self.locate(q[near], side)
            _sm, dm = self.locate(0.5 * (p[near] + q[near]), side)
            on = (dp <= self.tol) & (dq <= self.tol) & (dm <= self.tol) & (sp != sq)
            out[0].append(owner[near][on])
            out[1].append(np.full(int(on.sum()), side))
            out[2].append(np.minimum(sp, sq)[on])
            out[3].append(np.maximum(sp, sq)[on])
        return tuple(np.concatenate(o) for o in out)

    def crossing(self, x: complex, d: complex, side: int, lo: float, hi: float) -> tuple[int, float] | None:
        """Where the line through ``x`` along ``d`` crosses ``side`` between ``lo`` and ``hi`` (edges): the crossing
        nearest ``x`` as (edge, fraction), or None."""
        first, last = int(math.floor(lo)), min(int(math.ceil(hi)), self.edges) - 1
        if last < first:
            return None
        k = np.arange(first, last + 1)
        z = self.sides[side, :, 0] + 1j * self.sides[side, :, 1]
        a, b = z[k], z[k + 1]

        def cross(u, v):
            return u.real * v.imag - u.imag * v.real

        den = cross(d, b - a)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = cross(d, x - a) / den
        s = k + f
        ok = np.isfinite(f) & (f >= 0.0) & (f <= 1.0) & (s >= lo) & (s <= hi)
        if not ok.any():
            return None
        at = a + f * (b - a)
        best = np.nonzero(ok)[0][np.argmin(np.abs(at[ok] - x))]
        return int(k[best]), float(f[best])

    def across(self, x: complex, d: complex, side: int, lo: float, hi: float) -> tuple[complex, complex]:
        """The line (point, unit direction) through ``x`` along ``d`` near ``side``'s stretch [lo, hi], written in
        the other side's neighbourhood: from its crossing of the stretch (the same point of the glass), else by
        the similarity of the stretch's middle edge; turned by that similarity's angle."""
        other = 1 - side
        hit = self.crossing(x, d, side, lo, hi)
        k = hit[0] if hit is not None else min(int(0.5 * (lo + hi)), self.edges - 1)
        turn = complex(self.turn(k))
        if side == 1:
            turn = 1.0 / turn
        rot = turn / abs(turn)
        z = self.sides[:, :, 0] + 1j * self.sides[:, :, 1]
        if hit is not None:
            f = hit[1]
            point = z[other, k] + f * (z[other, k + 1] - z[other, k])
        else:
            point = z[other, k] + turn * (x - z[side, k])
        return complex(point), complex(d * rot)


def glue_pairs(stretches: tuple[np.ndarray, ...]) -> np.ndarray:
    """(g, 2) pairs of polygons glued across the seam: a stretch of one side overlapping one of the other's."""
    poly, side, lo, hi = stretches
    zero, one = np.nonzero(side == 0)[0], np.nonzero(side == 1)[0]
    if len(zero) == 0 or len(one) == 0:
        return np.zeros((0, 2), np.int64)
    overlap = np.minimum(hi[zero][:, None], hi[one][None]) - np.maximum(lo[zero][:, None], lo[one][None])
    i, j = np.nonzero(overlap > GLUE)
    pairs = np.stack([poly[zero[i]], poly[one[j]]], axis=1)
    return np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)


def components(n: int, pairs: np.ndarray) -> np.ndarray:
    """(n,) label of each of n polygons: connected through ``pairs``."""
    if n <= 64:                                     # (a piece's few parts: no sparse graph)
        label = list(range(n))

        def root(i: int) -> int:
            while label[i] != i:
                i = label[i]
            return i
        for a, b in pairs.tolist():
            ra, rb = root(a), root(b)
            if ra != rb:
                label[max(ra, rb)] = min(ra, rb)
        return np.unique([root(i) for i in range(n)], return_inverse=True)[1]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


@dataclasses.dataclass
class _Piece:
    """A piece that holds seam: its parts (polygons in the chart), their areas on the glass, their stretches."""

    parts: np.ndarray
    areas: np.ndarray
    stretches: tuple


def half_plane(x: complex, d: complex, reach: float) -> shapely.Polygon:
    """The half-plane left of the line through ``x`` along the unit ``d``, as a square of side ``2 reach``."""
    t, nrm = d * reach, 1j * d * reach
    ring = [x + t, x - t, x - t + nrm, x + t + nrm]
    return shapely.Polygon([(c.real, c.imag) for c in ring])


def fragments(chart: Chart, mean_area: float, rng: np.random.Generator, measure: Callable, total_area: float,
              sample: Callable) -> tuple[np.ndarray, np.ndarray]:
    """:func:`.chemical.fragments` on a chart cut open along a seam, the seam glued: (faces, piece of each face).

    The law is the flat pane's (binary fragmentation at a rate proportional to a piece's area on the glass, each
    split by a straight crack through a point drawn as ``sample`` draws it, at a uniform angle), over pieces of
    the glass rather than polygons of the chart: a piece holding seam is its parts either side, its area theirs
    summed; its crack's point is drawn in one part (chosen by area on the glass) and the crack goes on across
    the seam into every part glued to it (:meth:`Seam.across`). After a split, the parts either side of the crack
    that are still glued (a crack that does not cut all the way round a piece leaves it whole) are one piece.
    ``measure``, ``total_area`` and ``sample`` as :func:`.chemical.fragments` takes them.
    """
    seam = Seam.of(chart)
    polygon = chart.polygon
    x0, y0, x1, y1 = polygon.bounds
    reach = 4.0 * math.hypot(x1 - x0, y1 - y0)
    target = max(1, int(round(total_area / mean_area)))
    start = np.array([polygon], dtype=object)
    held: list[_Piece] = [_Piece(start, measure(start), seam.stretches(start))]
    free = np.zeros(0, dtype=object)                 # pieces of one polygon that hold no seam
    free_areas = np.zeros(0)
    for _ in range(chemical.MAX_ROUNDS):
        if len(free) + len(held) >= target:
            break
        areas = np.r_[free_areas, [float(p.areas.sum()) for p in held]]
        split = rng.uniform(0.0, 1.0, len(areas)) < chemical.SPLIT_CHANCE * areas / areas.max()
        if not split.any():
            continue
        # -- pieces of one polygon: the flat pane's split
        chosen_free = np.nonzero(split[:len(free)])[0]
        new_free, new_areas = [free[~split[:len(free)]]], [free_areas[~split[:len(free)]]]
        free_parts = chemical.split_pieces(free[chosen_free], rng, sample) if len(chosen_free) else free[:0]
        # -- pieces holding seam: the crack through one part, on across the seam; every part's half-plane, then
        # all parts cut at once
        chosen_held = np.nonzero(split[len(free):])[0]
        keep = [p for i, p in enumerate(held) if not split[len(free) + i]]
        new, new_owner = free[:0], np.zeros(0, np.int64)
        if len(chosen_held):
            # the point drawn as the flat pane's is, in one part chosen by its area on the glass
            anchors = [rng.choice(len(held[i].parts), p=held[i].areas / held[i].areas.sum()) for i in chosen_held]
            parts = np.array([held[i].parts[a] for i, a in zip(chosen_held, anchors)], dtype=object)
            px, py = sample(parts, shapely.bounds(parts).T, rng)
            theta = rng.uniform(0.0, math.pi, len(parts))
            lines = [_lines(held[i], int(a), complex(x, y), complex(math.cos(th), math.sin(th)), seam)
                     for i, a, x, y, th in zip(chosen_held, anchors, px, py, theta)]
            owner = np.concatenate([np.full(len(held[i].parts), k) for k, i in enumerate(chosen_held)])
            every = np.concatenate([held[i].parts for i in chosen_held])
            every_area = np.concatenate([held[i].areas for i in chosen_held])
            halves = np.array([half_plane(x, d, reach) for line in lines for x, d in line], dtype=object)
            one, other = shapely.intersection(every, halves), shapely.difference(every, halves)
            whole = shapely.is_empty(one) | shapely.is_empty(other)      # parts the crack misses: kept as they are
            cut = np.nonzero(~whole)[0]
            # a crack's crossings of the cracks between two parts of a piece, computed in each part, made one
            by = owner[cut]
            pieces_of = [_snap(dicing.polygon_parts(np.concatenate([one[cut][by == k], other[cut][by == k]])),
                               1e-3 * seam.tol) for k in range(len(chosen_held))]
            new_owner = np.repeat(np.arange(len(chosen_held)), [len(p) for p in pieces_of])
            new = np.concatenate(pieces_of)
        # -- the new parts measured at once
        measured = measure(np.concatenate([free_parts, new])) if len(free_parts) + len(new) else np.zeros(0)
        new_free.append(free_parts)
        new_areas.append(measured[:len(free_parts)])
        new_area = measured[len(free_parts):]
        for k in range(len(chosen_held)):
            mine = new_owner == k
            kept = whole & (owner == k)
            for child in _children(np.concatenate([every[kept], new[mine]]), np.r_[every_area[kept], new_area[mine]],
                                   seam, SLITS * mean_area):
                if len(child.parts) == 1 and len(child.stretches[0]) == 0:
                    new_free.append(child.parts)
                    new_areas.append(child.areas)
                else:
                    keep.append(child)
        free, free_areas, held = np.concatenate(new_free), np.concatenate(new_areas), keep
    faces = np.concatenate([free] + [p.parts for p in held])
    piece = np.r_[np.arange(len(free)), np.repeat(len(free) + np.arange(len(held)), [len(p.parts) for p in held])]
    return faces, piece.astype(np.int64)


def _walk(piece: _Piece, anchor: int, start, step) -> list:
    """Something carried from part ``anchor`` of a piece holding seam to every part: ``start`` in the anchor, the
    same in a part beside one that has it, ``step(value, side, lo, hi)`` across the seam's stretch [lo, hi] (edges)
    from ``side`` into a part glued to one that has it. None for a part reached neither way."""
    n = len(piece.parts)
    pairs = glue_pairs(piece.stretches)
    poly, side, lo, hi = piece.stretches
    touching = np.zeros((0, 2), np.int64)
    if n > 1:                                       # parts of one piece beside each other in the chart (a crack
        u, v = shapely.STRtree(piece.parts).query(piece.parts, predicate="touches")   # between them, not through)
        touching = np.stack([u, v], axis=1)
    out: dict = {anchor: start}
    queue = collections.deque([anchor])
    while queue:
        i = queue.popleft()
        for j in touching[touching[:, 0] == i, 1].tolist():
            if j not in out:
                out[j] = out[i]
                queue.appendleft(j)
        for j in np.unique(np.r_[pairs[pairs[:, 0] == i, 1], pairs[pairs[:, 1] == i, 0]]).tolist():
            if j in out:
                continue
            mine = np.nonzero(poly == i)[0]
            theirs = np.nonzero(poly == j)[0]
            best = None
            for a in mine.tolist():
                for b in theirs[side[theirs] != side[a]].tolist():
                    first, last = max(lo[a], lo[b]), min(hi[a], hi[b])
                    if last - first > GLUE and (best is None or last - first > best[2] - best[1]):
                        best = (int(side[a]), first, last)
            if best is None:
                continue
            out[j] = step(out[i], *best)
            queue.append(j)
    return [out.get(i) for i in range(n)]


def _lines(piece: _Piece, anchor: int, x: complex, d: complex, seam: Seam) -> list[tuple[complex, complex]]:
    """A crack through ``x`` along ``d`` (in part ``anchor``'s frame) as a line (point, direction) in each of the
    piece's parts: the same beside a part, on across the seam (:meth:`Seam.across`)."""
    lines = _walk(piece, anchor, (x, d), lambda line, side, lo, hi: seam.across(*line, side, lo, hi))
    return [line if line is not None else (x, d) for line in lines]


def _children(parts: np.ndarray, areas: np.ndarray, seam: Seam, slits: float) -> list[_Piece]:
    """The pieces of a split piece's parts: the parts still glued across the seam are one piece. In a piece under
    ``slits`` m^2 on the glass, parts beside each other in the chart are one part again (module doc)."""
    stretches = seam.stretches(parts)
    comp = components(len(parts), glue_pairs(stretches))
    children = []
    for c in np.unique(comp).tolist():
        mine = np.nonzero(comp == c)[0]
        if len(mine) > 1 and areas[mine].sum() < slits:
            joined = _dissolve(parts[mine], areas[mine])
            if joined is not None:
                children.append(_Piece(*joined, seam.stretches(joined[0])))
                continue
        keep = np.isin(stretches[0], mine)
        renumber = np.full(len(parts), -1, np.int64)
        renumber[mine] = np.arange(len(mine))
        sub = (renumber[stretches[0][keep]],) + tuple(s[keep] for s in stretches[1:])
        children.append(_Piece(parts[mine], areas[mine], sub))
    return children


def _dissolve(parts: np.ndarray, areas: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The parts of one piece with those beside each other in the chart unioned, and their areas; None if none are."""
    u, v = shapely.STRtree(parts).query(parts, predicate="touches")
    if not np.any(u < v):
        return None
    joined = dicing.polygon_parts(np.array([shapely.union_all(parts)], dtype=object))
    if len(joined) == len(parts):
        return None
    part, into = shapely.STRtree(joined).query(shapely.point_on_surface(parts), predicate="intersects")
    first = np.unique(part, return_index=True)[1]
    return joined, np.bincount(into[first], weights=areas[part[first]], minlength=len(joined))


def _snap(polygons: np.ndarray, tol: float) -> np.ndarray:
    """The polygons with their corners closer than ``tol`` m made one (the same crack's crossing of a boundary
    between two parts of a piece, cut as two polygons, is computed twice and may differ in the last bit)."""
    from scipy.spatial import cKDTree

    if len(polygons) < 2:
        return polygons
    xy = shapely.get_coordinates(polygons)
    pairs = cKDTree(xy).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return polygons
    label = components(len(xy), pairs)
    first = np.full(label.max() + 1, len(xy))
    np.minimum.at(first, label, np.arange(len(xy)))
    out = shapely.set_coordinates(polygons.copy(), xy[first[label]])
    return dicing.polygon_parts(shapely.remove_repeated_points(out, 0.0))


def merge_small(faces: np.ndarray, piece: np.ndarray, min_area: float) -> tuple[np.ndarray, np.ndarray]:
    """Every piece smaller than ``min_area`` (its faces' area summed) merged into the neighbouring piece it shares
    most edge with in the chart (:func:`.faces.merge_slivers` with pieces of several faces): (faces, piece)."""
    if min_area <= 0 or len(faces) < 2:
        return faces, piece
    n = int(piece.max()) + 1
    area = np.bincount(piece, weights=shapely.area(faces), minlength=n)
    if not np.any(area < min_area):
        return faces, piece
    a, b, length = shared_edges(faces)
    a, b = piece[a], piece[b]
    other = a != b
    a, b, length = a[other], b[other], length[other]
    alias = np.arange(n)
    small = np.nonzero(area < min_area)[0]
    for i in small[np.argsort(area[small], kind="stable")].tolist():
        roots = _roots(alias)
        i = int(roots[i])
        if area[i] >= min_area:
            continue
        ra, rb = roots[a], roots[b]
        mine = (ra == i) ^ (rb == i)
        if not mine.any():
            continue
        total = np.bincount(np.where(ra[mine] == i, rb[mine], ra[mine]), weights=length[mine], minlength=n)
        j = int(np.argmax(total))
        if total[j] <= 0:
            continue
        alias[i] = j
        area[j] += area[i]
    roots = _roots(alias)
    piece = roots[piece]
    out_faces, out_piece = [], []
    for p in np.unique(piece).tolist():
        mine = faces[piece == p]
        if len(mine) > 1 and np.sum(roots == p) > 1:            # a piece that took others: its faces unioned
            mine = dicing.polygon_parts(np.array([shapely.union_all(mine)], dtype=object))
        out_faces.append(mine)
        out_piece.append(np.full(len(mine), p))
    _u, renumbered = np.unique(np.concatenate(out_piece), return_inverse=True)
    return np.concatenate(out_faces), renumbered.astype(np.int64)


def _roots(alias: np.ndarray) -> np.ndarray:
    """Every entry's root of the alias forest (pointer jumping)."""
    roots = alias.copy()
    while True:
        nxt = roots[roots]
        if np.array_equal(nxt, roots):
            return roots
        roots = nxt
