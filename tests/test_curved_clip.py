"""The curved overlay's numpy paths (core/clip.py), the faces' conforming (no T-junctions) and the comminution
zone's rim shared by its chips and the pieces outside (core/crush.py)."""

import numpy as np
import shapely

from glass_fracture_node.core import clip, planar
from glass_fracture_node.core.crush import comminute
from glass_fracture_node.core.curved_shards import conform


def _mesh(n=5, seed=3):
    """A jittered triangulated unit square: (vertices (V, 2), triangles (T, 3, 2) counter-clockwise)."""
    rng = np.random.default_rng(seed)
    g = np.linspace(0.0, 1.0, n + 1)
    xy = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    inner = np.all((xy > 0) & (xy < 1), axis=1)
    xy[inner] += rng.uniform(-0.3, 0.3, (inner.sum(), 2)) / n
    k = lambda i, j: i * (n + 1) + j                                       # noqa: E731
    tris = [[k(i, j), k(i + 1, j), k(i + 1, j + 1)] for i in range(n) for j in range(n)]
    tris += [[k(i, j), k(i + 1, j + 1), k(i, j + 1)] for i in range(n) for j in range(n)]
    return xy[np.array(tris)]


def _cells(seed=5, count=40):
    """Convex Voronoi cells of random seeds, clipped to a disc inside the unit square."""
    rng = np.random.default_rng(seed)
    disc = shapely.Point(0.5, 0.5).buffer(0.4, quad_segs=16)
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(rng.uniform(0.1, 0.9, (count, 2)))))
    cells = shapely.intersection(cells, disc)
    return shapely.orient_polygons(cells[shapely.area(cells) > 0], exterior_cw=False), disc


def _pack(faces):
    xy, ring_of = shapely.get_coordinates(shapely.get_exterior_ring(faces), return_index=True)
    last = np.r_[ring_of[1:] != ring_of[:-1], True]
    xy, ring_of = xy[~last], ring_of[~last]
    start, count = clip.packed_rings(xy, ring_of, len(faces))
    return xy, start, count


def test_clipped_pieces_tile_convex_faces_and_neighbours_share_every_vertex():
    triangles = _mesh()
    faces, disc = _cells()
    xy, start, count = _pack(faces)
    convex, order = clip.convex_ccw(xy, start, count)
    assert convex.all()
    f, t = np.meshgrid(np.arange(len(faces)), np.arange(len(triangles)), indexing="ij")
    pxy, pcount, ppair, ok = clip.clip(xy[order], start, count, triangles, f.ravel(), t.ravel(), shapely.area(faces))
    assert ok.all()
    pieces = shapely.polygons(shapely.linearrings(pxy, indices=np.repeat(np.arange(len(pcount)), pcount)))
    assert np.all(shapely.is_valid(pieces))
    # each piece lies in its triangle and its face, and the pieces add up to each face
    assert np.all(shapely.covers(shapely.buffer(shapely.polygons(triangles[t.ravel()[ppair]]), 1e-12), pieces))
    assert np.all(shapely.covers(shapely.buffer(faces[f.ravel()[ppair]], 1e-12), pieces))
    np.testing.assert_allclose(np.bincount(f.ravel()[ppair], weights=shapely.area(pieces), minlength=len(faces)),
                               shapely.area(faces), rtol=1e-12)
    # every piece edge off the faces' outer rim is walked back, exactly, by another piece (its own face's
    # across a triangle edge, or the neighbouring face's along a crack): no T-junction, no rounding apart
    first = np.cumsum(pcount) - pcount
    ring = np.repeat(np.arange(len(pcount)), pcount)
    nxt = first[ring] + (np.arange(len(pxy)) - first[ring] + 1) % pcount[ring]
    edges = {tuple(np.r_[pxy[i], pxy[j]]) for i, j in zip(range(len(pxy)), nxt)}
    lone = [e for e in edges if (e[2], e[3], e[0], e[1]) not in edges]
    rim = disc.exterior
    mids = shapely.points([(0.5 * (e[0] + e[2]), 0.5 * (e[1] + e[3])) for e in lone])
    assert np.all(shapely.dwithin(rim, mids, 1e-12))


def test_node_cuts_both_kinds_at_crossings_and_ends_and_defers_collinear_runs():
    faces = np.array([[[0.0, 0.0], [2.0, 2.0]],          # crosses the edge at (1, 1)
                      [[3.0, 0.0], [3.0, 1.0]]])          # ends on the edge's interior
    edges = np.array([[[0.0, 2.0], [2.0, 0.0]],
                      [[2.0, 1.0], [4.0, 1.0]]])
    pairs = (np.array([0, 1]), np.array([0, 1]))
    noded, parent = clip.node(faces, edges, pairs)
    got = {(tuple(np.round(s.ravel(), 12)), int(k)) for s, k in zip(noded, parent)}
    assert got == {((0, 0, 1, 1), 0), ((1, 1, 2, 2), 0), ((3, 0, 3, 1), 1),
                   ((0, 2, 1, 1), 2), ((1, 1, 2, 0), 2), ((2, 1, 3, 1), 3), ((3, 1, 4, 1), 3)}
    along = np.array([[[2.5, 1.0], [3.5, 1.0]]])
    assert clip.node(along, edges[1:], (np.array([0]), np.array([0]))) is None


def test_conform_inserts_a_corner_on_a_neighbours_edge():
    big = shapely.Polygon([(0, 0), (1, 0), (1, 2), (0, 2)])
    low, high = shapely.Polygon([(1, 0), (2, 0), (2, 1), (1, 1)]), shapely.Polygon([(1, 1), (2, 1), (2, 2), (1, 2)])
    out = conform(np.array([big, low, high]), shapely.Polygon([(0, 0), (2, 0), (2, 2), (0, 2)]), 1e-9)
    assert shapely.get_num_coordinates(out).tolist() == [6, 5, 5]
    assert (1.0, 1.0) in set(map(tuple, shapely.get_coordinates(out[0])))
    np.testing.assert_allclose(shapely.area(out), [2.0, 1.0, 1.0])


def test_comminution_zone_chips_and_the_pieces_outside_share_their_rim_vertices():
    pane = shapely.box(-0.5, -0.5, 0.5, 0.5)
    spokes = [shapely.LineString([(0, 0), (np.cos(a), np.sin(a))]) for a in np.linspace(0, 2 * np.pi, 9)[:-1] + 0.1]
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(
        shapely.union_all(np.array(spokes + [pane.exterior], dtype=object)))))
    faces = faces[shapely.within(shapely.point_on_surface(faces), pane)]
    out, radius = comminute(pane, faces, np.zeros(2), 2.5, 0.01, 1e-8, np.random.default_rng(1), rim_shared=True)
    assert radius > 0.02 and len(out) > 3 * len(faces)
    assert abs(float(shapely.area(out).sum()) - 1.0) < 1e-12
    # every corner once per ring (a corner inserted twice would be a zero-length wall)
    rings = shapely.get_exterior_ring(out)
    assert all(len(np.unique(shapely.get_coordinates(r)[:-1], axis=0)) == shapely.get_num_coordinates(r) - 1
               for r in rings)
    # no corner of one face lies on another's edge without being a corner of it too
    xy = np.unique(shapely.get_coordinates(out), axis=0)
    p_idx, f_idx = shapely.STRtree(shapely.boundary(out)).query(shapely.points(xy), predicate="dwithin",
                                                                  distance=1e-12)
    corners = [set(map(tuple, shapely.get_coordinates(f))) for f in out]
    missing = [i for i, j in zip(p_idx, f_idx) if tuple(xy[i]) not in corners[j]]
    assert missing == []


def test_planar_faces_are_walked_counter_clockwise_with_their_side_labels():
    # a unit square cut by its diagonal, labels: the square's two halves (0 below, 1 above the diagonal)
    segments = np.array([[[0, 0], [1, 0]], [[1, 0], [1, 1]], [[0, 1], [1, 1]], [[0, 0], [0, 1]], [[0, 0], [1, 1]]],
                        float)
    left = np.array([[0], [0], [-1], [-1], [1]])
    right = np.array([[-1], [-1], [1], [1], [0]])
    xy, sizes, labels, area = planar.faces_of(segments, left, right)
    inner = area > 0
    assert sorted(labels[inner, 0].tolist()) == [0, 1] and np.allclose(area[inner], 0.5)
    assert labels[~inner, 0].tolist() == [-1] and np.isclose(area[~inner], -1.0).all()   # the outside
    first = np.cumsum(sizes) - sizes
    for f in np.nonzero(inner)[0]:
        ring = xy[first[f]:first[f] + sizes[f]]
        assert sizes[f] == 3 and shapely.Polygon(ring).exterior.is_ccw
        below = ring.mean(axis=0)[1] < ring.mean(axis=0)[0]
        assert below == (labels[f, 0] == 0)
    # two labels on one face's walk: the labels say the graph is not what it is
    assert (planar.faces_of(segments, np.array([[0], [1], [-1], [-1], [1]]), right)[2] == -2).any()
