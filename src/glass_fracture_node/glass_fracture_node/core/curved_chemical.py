"""Chemically strengthened glass on a curved pane: the flat pane's exponential-area fragments, on the surface. SI units.

The law is the flat pane's (:mod:`.chemical`: binary fragmentation at a rate proportional to a piece's area,
each split by a straight crack through a random point, so that areas tend to an exponential distribution
whose mean is ``fragment_area``; Dawara & Viswanathan, arXiv 2602.20443, 2026). It is laid out over the
whole pane, in the conformal flattening of its mid-surface (:mod:`.flatten`, scaled so that its area is the
glass's). A piece's area on the glass is its chart area over the map's local area scale (at its centroid),
which is 1 on a developable pane (a cylinder section, where a straight crack is a geodesic too) and near 1
on a gently doubly curved one: each piece's split rate and the target count follow the areas on the glass,
so those are the exponential ones.

A pane with no flat chart (a long tube such as a bottle) fragments in the impact's geodesic polar chart;
the surface past its cut locus stays one shard per connected piece, and a note says so.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from scipy.spatial import cKDTree

from . import chemical
from .chart import Chart
from .errors import FractureError
from .faces import merge_slivers
from .flatten import flatten
from .curved_radial import chart_area


#: The chart's area scale (5th to 95th percentile over its triangles) may vary this much before a note says the
#: fragments follow the law only roughly (measured: 1.0 on a cylinder section, 1.03 on a doubly curved cover
#: glass, where the areas pass the flat tests; 300 on a lamp globe, where they do not).
SCALE_SPREAD = 2.0


@dataclasses.dataclass
class FragmentLayout:
    """The fragments of a chemically strengthened curved pane: polygons in ``chart``, and notes."""

    chart: Chart
    faces: np.ndarray               # (n,) shapely Polygons in ``chart`` (m), counter-clockwise
    notes: list[str]


def fragment(log_chart: Chart, flat: Chart | None, mean_area: float, min_area: float, rng: np.random.Generator,
             label: str = "pane") -> FragmentLayout:
    """Fragments over the pane (module doc); ``flat`` the flattening if already made; areas in m^2."""
    notes: list[str] = []
    if flat is None:
        try:
            flat = flatten(log_chart.surface, log_chart.source, label)
        except FractureError:
            notes.append("chemically strengthened curved pane with no flat chart (a long tube such as a bottle): "
                         "fragments laid out in the impact's geodesic polar chart; the glass past its cut locus "
                         "stays whole")
    layout = flat if flat is not None else log_chart
    inside = np.nonzero(layout.inside)[0]
    tris = layout.surface.triangles[inside]
    glass_per_chart = layout.surface.triangle_areas()[inside] / np.maximum(chart_area(layout)[inside], 1e-300)
    nearest = cKDTree(layout.uv[tris].mean(axis=1))
    low, high = np.percentile(glass_per_chart, [5, 95])
    if high > SCALE_SPREAD * low:
        notes.append(f"chemically strengthened curved pane: the chart's area scale varies {high / low:.3g}-fold over "
                     f"the glass (over {SCALE_SPREAD:g}: a nearly closed shell); straight cracks in it are far from "
                     "geodesics there and the fragment areas follow the exponential law only roughly")

    def on_glass(pieces: np.ndarray) -> np.ndarray:
        """Each piece's area on the glass (m^2): its chart area times the area scale of the chart triangle
        nearest its centroid (the scale is smooth: a triangle's worth of error)."""
        centre = shapely.get_coordinates(shapely.centroid(pieces))
        return shapely.area(pieces) * glass_per_chart[nearest.query(centre)[1]]

    total = float(layout.surface.triangle_areas()[inside].sum())
    faces = chemical.fragments(layout.polygon, mean_area, rng, on_glass, total)
    faces = shapely.orient_polygons(merge_slivers(faces, min_area), exterior_cw=False)
    return FragmentLayout(layout, faces, notes)
