"""The interlayer's joints on a curved laminate: the flat model (:mod:`.joints`) in one chart of the mid-surface.

The joint model is that of flat laminates (overlaps across the sheet, crack bridges within a ply, a torn
sheet's free shards; :mod:`.joints`). What is curved is where it is evaluated:

* **One chart for all plies.** Each ply's cells are polygons in that ply's own chart (its geodesic polar
  chart, or its flattening when it dices). Every ply surface is the mid-surface moved along its normals,
  with the same triangles and vertex ids (:func:`.curved_laminate.ply_surfaces`), so a point of a ply
  (triangle, barycentric) is the point of the mid-surface with the same triangle and weights; that point
  is written in the mid-surface's common chart: its geodesic polar chart when that covers the whole
  surface, else its conformal flattening (:mod:`.flatten`; a bottle cut open along the plies' one seam), else
  (a pane with no flat chart) the polar chart,
  whose shards past the cut locus then get no joints (free) and a note says so. The shards past a ply's
  own chart are the union of their mesh triangles there.
* **Surface units.** Overlaps and crack lengths are measured in the chart and scaled to the surface by the
  chart's local area scale at the joint (1 on the polar chart to first order; the flattening's
  conformal factor): areas by it, lengths by its square root.
* **Pivots on the curved sheet.** A joint's pivot is its chart point lifted to the mid-surface and moved
  along the unit normal to the middle of its sheet's range (``interlayer_z``).
"""

from __future__ import annotations

import numpy as np
import shapely

from . import joints as flat_joints
from .chart import Chart
from .curved_shards import beyond_pieces
from .errors import FractureError
from .flatten import whole
from .joints import Joints
from .seam_pieces import GLUE, Seam


def common_chart(mid_chart: Chart, label: str = "pane") -> tuple[Chart, bool]:
    """The chart every ply's cells are written in (module doc), and whether it covers the whole surface."""
    if mid_chart.inside.all():
        return mid_chart, True
    try:
        return whole(mid_chart.surface, mid_chart.source, label), True
    except FractureError:
        return mid_chart, False


def transfer(source: Chart, uv: np.ndarray, target: Chart) -> np.ndarray:
    """Points ``uv`` (K, 2) of ``source`` written in ``target``: same triangle, same barycentric weights.

    The two charts' surfaces share triangles and vertex ids; a vertex the source has and the target lacks
    (the source's inserted impact) is the target's impact vertex.
    """
    uv = np.asarray(uv, float).reshape(-1, 2)
    if not len(uv):
        return uv
    tri = source.locate(uv)
    bary = source.barycentric(uv, tri)
    if target.seam is not None and len(target.surface.triangles) == len(source.surface.triangles):
        corners = target.surface.triangles[tri]         # cut open along one seam: the target's own sides of it
    else:
        corners = source.surface.triangles[tri]
        corners = np.where(corners < len(target.surface.vertices), corners, target.source)
    return np.einsum("ik,ikj->ij", bary, target.uv[corners])


def ply_polygons(layout, n_shards: int, common: Chart, covers: bool) -> np.ndarray:
    """(n_shards,) the shards of one ply (a :class:`.curved_laminate.PlyLayout`) as polygons in ``common``."""
    faces = shapely.transform(layout.faces, lambda xy: transfer(layout.chart, xy, common))
    faces = np.where(shapely.is_valid(faces), faces, shapely.make_valid(faces))
    out = np.full(n_shards, shapely.Polygon(), dtype=object)
    out[:len(faces)] = faces
    if n_shards > len(faces) and covers:
        tris = layout.surface.triangles
        n_target = len(common.surface.vertices)
        for k, piece in enumerate(beyond_pieces(layout.chart)):
            corners = np.where(tris[piece] < n_target, tris[piece], common.source)
            out[len(faces) + k] = shapely.make_valid(shapely.coverage_union_all(shapely.polygons(common.uv[corners])))
    return out


def seam_neighbours(polygons: np.ndarray, ply: np.ndarray, common: Chart) -> tuple[np.ndarray, ...]:
    """Shards of one ply either side of the seam ``common`` is cut open along, where it is a crack between them
    (the two sides lie apart in the chart, so their polygons do not meet there): (a, b, crack length in the chart
    (m), x, y of its middle on the seam's first side), one row per stretch of seam they share."""
    seam = Seam.of(common)
    parts, owner = shapely.get_parts(polygons, return_index=True)
    poly, side, lo, hi = seam.stretches(parts)
    poly = owner[poly]
    zero, one = np.nonzero(side == 0)[0], np.nonzero(side == 1)[0]
    start = np.maximum(lo[zero][:, None], lo[one][None])
    end = np.minimum(hi[zero][:, None], hi[one][None])
    i, j = np.nonzero(end - start > GLUE)
    a, b = poly[zero[i]], poly[one[j]]
    keep = (a != b) & (ply[a] == ply[b])
    a, b, start, end = a[keep], b[keep], start[i, j][keep], end[i, j][keep]
    middle = 0.5 * (start + end)
    k = np.minimum(middle.astype(np.int64), seam.edges - 1)
    first = seam.sides[0]
    at = first[k] + (middle - k)[:, None] * (first[k + 1] - first[k])
    length = (end - start) * np.linalg.norm(first[k + 1] - first[k], axis=1)
    return a, b, length, at[:, 0], at[:, 1]


def area_scale(common: Chart, xy: np.ndarray) -> np.ndarray:
    """Surface area per chart area (1) at chart points ``xy`` (K, 2), from the triangle holding each."""
    tris = common.surface.triangles
    c = common.uv[tris]
    chart_area = 0.5 * np.abs((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                              - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))
    ratio = common.surface.triangle_areas() / np.maximum(chart_area, 1e-300)
    return ratio[common.locate(xy)] if len(xy) else np.zeros(0)


def curved_joints(layouts: list, shards: list, mid_chart: Chart, ply: np.ndarray, ply_z: np.ndarray,
                  sheet_z: np.ndarray, sheet_thickness: float, bond_shard: np.ndarray, bond_sheet: np.ndarray,
                  bond_area: np.ndarray, intact: bool, hole: np.ndarray, material, label: str = "pane",
                  common: Chart | None = None) -> tuple[Joints, list[str]]:
    """The joints of a broken curved laminate (module doc), pivots in the pane frame (m); and notes.

    ``layouts`` and ``shards`` per ply (ply 0 first); the bonds as :func:`.curved_laminate.report` makes them
    (areas m^2 on the glass); ``hole`` the tear's ring (k, 2) in ``mid_chart``; ``common`` the mid-surface's chart
    cut open along the plies' seam, if they are (else :func:`common_chart`).
    """
    notes: list[str] = []
    common, covers = (common, True) if common is not None else common_chart(mid_chart, label)
    polygons = np.concatenate([ply_polygons(lay, len(s), common, covers) for lay, s in zip(layouts, shards)])
    if not covers and len(polygons) > sum(len(lay.faces) for lay in layouts):
        notes.append("laminate joints: the shards past the impact's geodesic polar chart have no joints (the pane "
                     "has no single flat chart to write them in); they are free")
    # the bonded share of each shard, carried to chart areas (the joint model divides by the polygon's area)
    surface_area = np.concatenate([s.area for s in shards])
    chart_area = shapely.area(polygons)
    idx = np.asarray(bond_shard, np.int64)
    bonded = np.asarray(bond_area, float) * chart_area[idx] / np.maximum(surface_area[idx], 1e-300)
    if len(hole) >= 3 and common is not mid_chart:
        hole = transfer(mid_chart, hole, common)
    found = flat_joints.joints(polygons, ply, ply_z, sheet_z, sheet_thickness, idx, bond_sheet, bonded, intact, hole,
                               float(getattr(material, "interlayer_tensile_strength", 0.0)),
                               float(getattr(material, "interlayer_shear_modulus", 0.0)),
                               float(getattr(material, "interlayer_elongation", 0.0)),
                               seam_neighbours(polygons, ply, common) if common.seam is not None else None)
    if not len(found):
        return found, notes
    # chart units to the glass's: overlaps scale with the area scale, bridges (per crack length) with its root
    xy = found.pivot[:, :2]
    s = area_scale(common, xy)
    root = np.sqrt(s)
    overlap = ply[found.a] != ply[found.b]
    found.area = found.area * np.where(overlap, s, root)
    found.strength = found.strength * root                  # sqrt(A) across an overlap, the crack length L on a bridge
    found.stiffness = found.stiffness * np.where(overlap, s, root)
    found.bending = found.bending * np.where(overlap, s * s, root)
    points, normals = common.lift(xy)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    found.pivot = points + found.pivot[:, 2:3] * normals
    return found, notes
