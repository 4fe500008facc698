"""The curved overlay's cap triangulation and row dedupe (the fast paths of core/caps.py)."""

import numpy as np
import shapely

from glass_fracture_node.core.caps import cap_triangles, unique_rows


def _pack(polygons):
    rings, ring_piece = shapely.get_rings(polygons, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    last = np.r_[ring_of[1:] != ring_of[:-1], True]
    xy, ring_of = xy[~last], ring_of[~last]
    counts = np.bincount(ring_of, minlength=len(rings))
    bounds = np.searchsorted(ring_piece, np.arange(len(polygons) + 1))
    return np.ascontiguousarray(xy), counts, np.cumsum(counts), bounds


def test_caps_tile_convex_concave_and_holed_pieces_exactly():
    square = shapely.Polygon([(0, 0), (1, 0), (1, 1), (0.5, 1), (0, 1)])              # convex, a collinear vertex
    cw = shapely.Polygon([(2, 0), (2, 1), (3, 1), (3, 0)])                             # convex, clockwise
    notch = shapely.Polygon([(4, 0), (5, 0), (5, 1), (4.5, 0.4), (4, 1)])             # concave
    holed = shapely.Polygon([(6, 0), (8, 0), (8, 2), (6, 2)], [[(6.5, 0.5), (6.5, 1.5), (7.5, 1.5), (7.5, 0.5)]])
    pieces = np.array([square, cw, notch, holed])
    xy, counts, ends, bounds = _pack(pieces)
    local, piece = cap_triangles(xy, counts, ends, bounds)
    a, b, c = xy[local[:, 0]], xy[local[:, 1]], xy[local[:, 2]]
    area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    np.testing.assert_allclose(np.bincount(piece, weights=area, minlength=4), shapely.area(pieces), rtol=1e-12)
    # every vertex of every piece is used, and no triangle leaves its piece
    assert set(np.unique(local).tolist()) == set(range(len(xy)))
    centroids = shapely.points((a + b + c) / 3.0)
    assert np.all(shapely.covers(pieces[piece], centroids))


def test_unique_rows_matches_numpy():
    rng = np.random.default_rng(7)
    for rows in (rng.integers(0, 4, (400, 2)).astype(float), rng.integers(0, 3, (300, 4)), np.zeros((0, 2))):
        expected = np.unique(rows, axis=0, return_inverse=True, return_counts=True)
        got = unique_rows(rows)
        np.testing.assert_array_equal(got[0], expected[0])
        np.testing.assert_array_equal(got[1], expected[1].ravel())
        np.testing.assert_array_equal(got[2], expected[2])
