"""The radial / concentric pattern of a monolithic curved pane, with annealed glass's comminution zone. SI units.

* **Cracks.** The flat pipeline's pattern (:func:`.pattern.pattern`) runs in the impact's geodesic polar
  chart (:mod:`.chart`), with the parameters derived for the pane's material, thickness and geodesic reach:
  spacing, lengths and angles at the impact are those of a flat pane of the same glass. Where that chart
  leaves out a share of the glass worth carrying cracks into (:data:`.curved.CARRY_MIN_SHARE`), the
  pattern is walked in its polar plane and carried onto the whole pane's flattening by the exponential map
  (:mod:`.geodesic_pattern`); otherwise cracks stop at the chart's edge (the cut locus) and a note says so.
* **Comminution zone** (annealed glass, :mod:`.crush`: chips round the impact, ``crush_share`` chips per
  piece outside, from ``crush_fragment`` across at the impact to CRUSH_GROWTH times that at the rim). In
  the polar chart it is the flat pane's zone as it stands: radii there are geodesic distances, so the zone
  is a geodesic disc and its chips are the flat pane's sizes on the glass. In the flattening (cracks carried)
  the zone is laid out round the impact's image with its lengths times the flattening's linear scale at the
  impact: a conformal map is a similarity there, so the disc is a geodesic disc to first order in (zone
  radius x the gradient of the log of the scale).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import geodesic_pattern
from .chart import Chart
from .crush import comminute
from .faces import merge_slivers, split
from .pattern import CrackPattern, crush_stream, pattern


@dataclasses.dataclass
class RadialLayout:
    """The cells of a monolithic curved pane: polygons in ``chart``, the cracks that cut them, and notes."""

    chart: Chart                    # the chart of ``faces`` and ``cracks`` (the polar chart, or the flattening)
    faces: np.ndarray               # (n,) shapely Polygons in ``chart`` (m)
    cracks: CrackPattern            # in ``chart``; ``crush_radius`` is the zone's geodesic radius (m, 0 = none)
    polar: CrackPattern | None      # cracks carried: the pattern as walked, in its polar plane
    carried_from: np.ndarray | None  # with ``polar``: each carried polyline's index in it


def lay_out(log_chart: Chart, flat: Chart | None, reach: float, values, seed: int, spacing: float) -> RadialLayout:
    """The pattern, its faces and the comminution zone (module doc). ``flat``: the whole pane's flattening when
    cracks are carried past ``log_chart`` (else None); ``reach`` m, geodesic; ``spacing`` m, the carried
    cracks' densification."""
    impact = log_chart.uv[log_chart.source]
    min_area = values["min_shard_area"]
    if flat is None:
        cracks = pattern(log_chart.polygon, impact, values, seed)
        faces, cracks.crush_radius = _crushed(log_chart, split(log_chart.polygon, cracks), cracks, 1.0, min_area)
        return RadialLayout(log_chart, merge_slivers(faces, min_area), cracks, None, None)
    polar = pattern(geodesic_pattern.domain(log_chart, reach), impact, values, seed)
    cracks, carried_from = geodesic_pattern.carry(polar, log_chart, flat, spacing)
    ratio = chart_area(flat) / flat.surface.triangle_areas()
    scale = float(np.median(ratio))
    around = np.any(flat.surface.triangles == flat.source, axis=1)
    linear = float(np.sqrt(np.mean(ratio[around])))       # the flattening's length per metre at the impact
    faces, polar.crush_radius = _crushed(flat, split(flat.polygon, cracks), polar, linear, min_area * scale)
    cracks.crush_radius = polar.crush_radius
    return RadialLayout(flat, merge_slivers(faces, min_area * scale), cracks, polar, carried_from)


def _crushed(layout: Chart, faces: np.ndarray, walked: CrackPattern, linear: float, min_area: float
             ) -> tuple[np.ndarray, float]:
    """``faces`` with the comminution zone round the impact fallen into chips, and the zone's radius (m on the
    glass). ``walked``: the pattern as drawn (its zone values and seed); ``linear``: the chart's length per metre
    of glass at the impact."""
    if not walked.crush_share > 0.0:
        return faces, 0.0
    faces, radius = comminute(layout.polygon, faces, layout.uv[layout.source], walked.crush_share,
                              walked.crush_fragment * linear, min_area, crush_stream(walked.seed))
    return faces, radius / linear


def chart_area(layout: Chart) -> np.ndarray:
    """(T,) each mesh triangle's area in ``layout`` (m^2 of chart)."""
    c = layout.uv[layout.surface.triangles]
    return 0.5 * np.abs((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                        - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))
