"""Chemically strengthened glass on a curved pane: the flat pane's exponential-area fragments, on the surface. SI units.

The law is the flat pane's (:mod:`.chemical`: binary fragmentation at a rate proportional to a piece's area,
each split by a straight crack through a random point, so that areas tend to an exponential distribution
whose mean is ``fragment_area``; Dawara & Viswanathan, arXiv 2602.20443, 2026). It is laid out over the
whole pane in one chart of its mid-surface (:func:`.flatten.whole`: the conformal flattening, or for a bottle
its flattening cut open along a seam on the far side, scaled so that its area is the glass's), and measured on
the glass: a piece's area is the sum over the chart triangles it covers of its chart area there times the
triangle's area scale (the map is affine in a triangle, so this is exact), which sets its split rate and the
target count, and each crack's point is drawn uniformly over the glass in the piece's box (rejection by the
area scale), as the flat pane's is uniformly over the plane. So the areas on the glass are the exponential
ones even where the chart's scale varies 300-fold (a lamp globe). A crack is straight in the chart (angles are
the glass's, a conformal map keeps them); where the scale changes much across a fragment it bends on the glass,
and a note says so. On a seamed chart the seam is no boundary: a fragment over it is its parts either side, glued,
and a crack that reaches it goes on across it (:mod:`.seam_pieces`); its parts become one shard.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely

from . import chemical, clip, seam_pieces
from .chart import Chart, _triangle_adjacency
from .errors import FractureError
from .faces import merge_slivers
from .flatten import whole
from .curved_radial import chart_area


#: The chart's area scale may change by this factor across a fragment of the mean area (95th percentile over the
#: glass) before a note says the fragments follow the law only roughly: a straight crack in the chart is then far
#: from a geodesic across the fragment, and the split's two parts far from what the flat pane's would be.
SCALE_CHANGE = 0.5
#: Draws per crack point before the last stands (:func:`fragment`'s sampling over the glass).
SAMPLE_TRIES = 64


@dataclasses.dataclass
class FragmentLayout:
    """The fragments of a chemically strengthened curved pane: polygons in ``chart``, and notes."""

    chart: Chart
    faces: np.ndarray               # (n,) shapely Polygons in ``chart`` (m), counter-clockwise
    notes: list[str]
    groups: np.ndarray | None = None  # (n,) on a seamed chart: the piece of each face (its faces are one shard)


def fragment(log_chart: Chart, flat: Chart | None, mean_area: float, min_area: float, rng: np.random.Generator,
             label: str = "pane") -> FragmentLayout:
    """Fragments over the pane (module doc); ``flat`` the flattening if already made; areas in m^2."""
    notes: list[str] = []
    if flat is None:
        try:
            flat = whole(log_chart.surface, log_chart.source, label)
        except FractureError:
            notes.append("chemically strengthened curved pane with no single flat chart (neither disc-like nor a "
                         "tube open at both ends): fragments laid out in the impact's geodesic polar chart; the glass "
                         "past its cut locus stays whole")
    layout = flat if flat is not None else log_chart
    inside = np.nonzero(layout.inside)[0]
    tris = layout.surface.triangles[inside]
    glass_per_chart = layout.surface.triangle_areas()[inside] / np.maximum(chart_area(layout)[inside], 1e-300)
    corners = layout.uv[tris]                           # counter-clockwise (an unfolded chart)
    triangles = shapely.polygons(corners)
    tree = shapely.STRtree(triangles)
    note = scale_note(layout, mean_area)
    if note:
        notes.append(note)

    def on_glass(pieces: np.ndarray) -> np.ndarray:
        """Each piece's area on the glass (m^2): its chart area in each chart triangle times that triangle's
        area scale (the map is affine in a triangle: exact)."""
        piece, tri = tree.query(pieces)
        out = np.zeros(len(pieces))
        # convex pieces (most) clipped against their triangles in numpy (:mod:`.clip`), the others by GEOS
        xy, ring_of = shapely.get_coordinates(shapely.get_exterior_ring(pieces), return_index=True)
        last = np.r_[ring_of[1:] != ring_of[:-1], True]
        xy, ring_of = xy[~last], ring_of[~last]
        start, count = clip.packed_rings(xy, ring_of, len(pieces))
        convex, order = clip.convex_ccw(xy, start, count)
        convex &= shapely.get_num_interior_rings(pieces) == 0
        fast = convex[piece]
        if fast.any():
            pxy, pcount, ppair, ok = clip.clip(xy[order], start, count, corners, piece[fast], tri[fast],
                                               shapely.area(pieces))
            ring = np.repeat(np.arange(len(pcount)), pcount)
            first = np.cumsum(pcount) - pcount
            nxt = first[ring] + (np.arange(len(ring)) - first[ring] + 1) % pcount[ring]
            area = 0.5 * np.bincount(ring, weights=pxy[:, 0] * pxy[nxt, 1] - pxy[nxt, 0] * pxy[:, 1],
                                     minlength=len(pcount))
            pair_piece, pair_tri = piece[fast][ppair], tri[fast][ppair]
            np.add.at(out, pair_piece, area * glass_per_chart[pair_tri])
            fast &= ok[piece]
            out[~ok & convex] = 0.0
        slow = ~fast
        if slow.any():
            sp, st = piece[slow], tri[slow]
            share = shapely.area(shapely.intersection(pieces[sp], triangles[st]))
            np.add.at(out, sp, share * glass_per_chart[st])
        return out

    def sample(pieces: np.ndarray, bounds: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A point per piece uniform over the glass in its box, as the flat pane's is uniform in the box: drawn in
        the box and kept with the chance of the area scale there over the largest in the box (rejection; after
        SAMPLE_TRIES draws the last stands)."""
        x0, y0, x1, y1 = bounds
        box, tri = tree.query(shapely.box(x0, y0, x1, y1))
        top = np.zeros(len(pieces))
        np.maximum.at(top, box, glass_per_chart[tri])
        px, py = rng.uniform(x0, x1), rng.uniform(y0, y1)
        todo = np.arange(len(pieces))
        for _try in range(SAMPLE_TRIES):
            scale = np.zeros(len(todo))
            point, hit = tree.query(shapely.points(px[todo], py[todo]), predicate="intersects")
            scale[point] = glass_per_chart[hit]
            todo = todo[rng.uniform(0.0, 1.0, len(todo)) * top[todo] >= scale]
            if len(todo) == 0:
                break
            px[todo], py[todo] = rng.uniform(x0[todo], x1[todo]), rng.uniform(y0[todo], y1[todo])
        return px, py

    total = float(layout.surface.triangle_areas()[inside].sum())
    if layout.seam is None:
        faces = chemical.fragments(layout.polygon, mean_area, rng, on_glass, total, sample)
        faces, groups = merge_slivers(faces, min_area), None
    else:                                               # pieces glued across the seam, cracks on across it
        faces, groups = seam_pieces.fragments(layout, mean_area, rng, on_glass, total, sample)
        faces, groups = seam_pieces.merge_small(faces, groups, min_area)
    return FragmentLayout(layout, shapely.orient_polygons(faces, exterior_cw=False), notes, groups)


def scale_change(layout: Chart, mean_area: float) -> float:
    """How much (95th percentile, relative) the chart's area scale changes across a fragment of ``mean_area``
    m^2: the log scale's change between neighbouring triangles over their centroids' distance, times the
    fragment's size."""
    surface = layout.surface
    log_scale = np.log(surface.triangle_areas() / np.maximum(chart_area(layout), 1e-300))
    adjacency = _triangle_adjacency(surface.triangles, len(surface.vertices)).tocoo()
    i, j = adjacency.row, adjacency.col
    keep = layout.inside[i] & layout.inside[j]
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return 0.0
    centre = surface.vertices[surface.triangles].mean(axis=1)
    gradient = np.abs(log_scale[i] - log_scale[j]) / np.linalg.norm(centre[i] - centre[j], axis=1)
    return float(np.expm1(np.percentile(gradient, 95) * np.sqrt(mean_area)))


def scale_note(layout: Chart, mean_area: float) -> str:
    """A note if the fragments follow the law only roughly in ``layout`` (:data:`SCALE_CHANGE`), else ''."""
    change = scale_change(layout, mean_area)
    if change <= SCALE_CHANGE:
        return ""
    return (f"chemically strengthened curved pane: the chart's area scale changes by {100 * change:.3g} % across a "
            f"fragment (over {100 * SCALE_CHANGE:g} %): the cracks, straight in the chart, bend on the glass there "
            "(the fragments' areas are measured and drawn on the glass; their shapes are not the flat pane's)")
