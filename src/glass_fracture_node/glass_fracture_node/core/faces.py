"""Split a pane into faces along a crack network (shapely/GEOS noding + polygonize), merge slivers."""

from __future__ import annotations

import numpy as np
import shapely

from .pattern import CrackPattern


def split(polygon: shapely.Polygon, cracks: CrackPattern) -> np.ndarray:
    """The faces (shapely Polygons, pane frame) that the cracks cut ``polygon`` into.

    The faces tile the pane exactly: their areas sum to the pane's area to rounding error.
    """
    boundary = [shapely.LineString(polygon.exterior.coords)] + [shapely.LineString(r.coords) for r in polygon.interiors]
    if not cracks.polylines:
        return np.array([polygon], dtype=object)
    lengths = np.array([len(p) for p in cracks.polylines])
    coords = np.concatenate(cracks.polylines)
    lines = shapely.linestrings(coords, indices=np.repeat(np.arange(len(lengths)), lengths))
    network = shapely.union_all(np.concatenate([np.array(boundary, dtype=object), lines]))
    parts = shapely.get_parts(network)
    faces = shapely.get_parts(shapely.polygonize(parts))
    if len(faces) == 0:
        return np.array([polygon], dtype=object)
    shapely.prepare(polygon)
    inside = shapely.contains_properly(polygon, shapely.point_on_surface(faces))
    return faces[inside]


def merge_slivers(faces: np.ndarray, min_area: float) -> np.ndarray:
    """Merge every face smaller than ``min_area`` (m^2) into the neighbour it shares most edge with."""
    if min_area <= 0 or len(faces) < 2:
        return faces
    faces = faces.copy()
    areas = shapely.area(faces)
    small = np.nonzero(areas < min_area)[0]
    if len(small) == 0:
        return faces
    tree = shapely.STRtree(faces)
    alive = np.ones(len(faces), bool)
    alias = np.arange(len(faces))

    def find(i: int) -> int:
        while alias[i] != i:
            alias[i] = alias[alias[i]]
            i = alias[i]
        return i

    for i in small[np.argsort(areas[small])]:
        i = find(i)
        if not alive[i] or shapely.area(faces[i]) >= min_area:
            continue
        candidates = {find(int(j)) for j in tree.query(faces[i], predicate="intersects")} - {i}
        candidates = [j for j in candidates if alive[j]]
        if not candidates:
            continue
        shared = shapely.length(shapely.intersection(shapely.boundary(faces[candidates]), faces[i].boundary))
        best = int(np.argmax(shared))
        if shared[best] <= 0:
            continue
        j = candidates[best]
        merged = shapely.union(faces[j], faces[i])
        if merged.geom_type != "Polygon":
            continue
        faces[j] = merged
        alive[i] = False
        alias[i] = j
    return faces[alive]
