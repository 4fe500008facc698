"""GEOS polygonize's faces built in numpy (core/planar.py ``polygonize``): the very same rings, from the same
first point, in the same order as GEOS gives them, on crack networks of a star, a holed pane, an L-shaped
pane and random chords; and None (GEOS then answers) where the graph is not clean."""

import numpy as np
import pytest
import shapely

from glass_fracture_node.core import faces as faces_mod, run
from glass_fracture_node.core.faces import split
from glass_fracture_node.core.planar import polygonize

from conftest import make_contact


def _packed(lines):
    """LineStrings -> (points, edge of each point), as :func:`.noding.node_packed` packs them."""
    xy, edge = shapely.get_coordinates(lines, return_index=True)
    return xy, edge


def _assert_same_as_geos(xy, edge, point=None):
    geos = shapely.get_parts(shapely.polygonize(shapely.linestrings(xy, indices=edge)))
    rings = polygonize(xy, edge, point)
    assert rings is not None, "the graph should be clean"
    ours = shapely.polygons(shapely.linearrings(rings[0], indices=rings[1]))
    assert len(ours) == len(geos) > 1
    assert shapely.equals_exact(ours, geos, 0.0).all()            # same rings, same first point, same order
    assert np.array_equal(shapely.get_coordinates(ours), shapely.get_coordinates(geos))
    return ours


@pytest.fixture(scope="module")
def networks(materials):
    """Noded crack networks (points, edges) the numpy path of :func:`.faces.split` sees: a 600-radial star on
    the square, 500-radial stars on the holed and the L-shaped pane."""
    out = {}
    for name, outline in (("star", "square"), ("holed", "holed"), ("l_pane", "l_shape")):
        contact = make_contact(materials, outline=outline)
        result = run(contact, {"radials": 600 if name == "star" else 500, "concentrics": 0})
        polygon = contact.pane.polygon()
        coords, lengths, _ = faces_mod._hub(result.pattern, polygon)
        out[name] = (polygon, *faces_mod.noded_network(polygon, coords, lengths, result.pattern.impact))
    return out


@pytest.mark.parametrize("name", ["star", "holed", "l_pane"])
def test_numpy_faces_are_geos_polygonize_faces(networks, name):
    polygon, xy, edge, point = networks[name]
    ours = _assert_same_as_geos(xy, edge, point)
    assert np.array_equal(shapely.get_coordinates(ours), shapely.get_coordinates(_assert_same_as_geos(xy, edge)))
    inside = ours[shapely.contains_properly(polygon, shapely.point_on_surface(ours))]
    assert shapely.area(inside).sum() == pytest.approx(polygon.area, rel=1e-12)
    if name == "holed":                                          # the hole itself is a face, left out of the pane
        assert len(inside) == len(ours) - 1


@pytest.mark.parametrize("outline", ["square", "holed"])
def test_split_gives_the_faces_of_geos_polygonize(materials, monkeypatch, outline):
    """The pane's faces from :func:`.faces.split` with the numpy faces and with GEOS polygonizing the same noded
    network are the same polygons, corner for corner and in the same order."""
    contact = make_contact(materials, outline=outline)
    result = run(contact, {"radials": 600, "concentrics": 0})
    polygon = contact.pane.polygon()
    used = []
    monkeypatch.setattr(faces_mod, "polygonize", lambda *a: used.append(polygonize(*a)) or used[-1])
    ours = split(polygon, result.pattern)
    assert used and used[0] is not None                          # the numpy faces were taken
    monkeypatch.setattr(faces_mod, "polygonize", lambda *a: None)
    geos = split(polygon, result.pattern)
    assert len(ours) == len(geos) > 500
    assert shapely.equals_exact(ours, geos, 0.0).all()


def test_dangling_overshoots_are_dropped(networks):
    """The star's overshooting crack ends (degree-1 ends) make no face: the faces are those of the network
    without them, and there are such ends to drop."""
    _, xy, edge, _ = networks["star"]
    lines = shapely.linestrings(xy, indices=edge)
    ends = np.concatenate([shapely.get_coordinates(shapely.get_point(lines, 0)),
                           shapely.get_coordinates(shapely.get_point(lines, -1))])
    _, count = np.unique(ends, axis=0, return_counts=True)
    assert np.count_nonzero(count == 1) > 100
    _assert_same_as_geos(xy, edge)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_chords_give_geos_faces(seed):
    """Random chords across a square, overshooting it, noded by GEOS: dangles, T-junctions and crossings."""
    rng = np.random.default_rng(seed)
    square = shapely.box(0.0, 0.0, 1.0, 1.0)
    angle = rng.uniform(0.0, np.pi, 40)
    through = rng.uniform(0.1, 0.9, (40, 2))
    d = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    chords = shapely.linestrings(np.stack([through - 2 * d, through + 2 * d], axis=1))
    chords = shapely.intersection(chords, square.buffer(0.05))     # overshooting ends dangle
    net = shapely.get_parts(shapely.node(shapely.union_all(np.r_[chords, [square.exterior]])))
    ours = _assert_same_as_geos(*_packed(net))
    inside = ours[shapely.contains_properly(square, shapely.point_on_surface(ours))]
    assert len(inside) > 100 and shapely.area(inside).sum() == pytest.approx(1.0, rel=1e-12)


def _lines(*paths):
    return _packed(np.array([shapely.LineString(p) for p in paths]))


def test_not_clean_graphs_are_left_to_geos():
    """Two separate rings (GEOS would give a hole), a bridge, a face through one node twice, two edges
    leaving a node in one direction: None."""
    a = [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)]
    inner = [(0.4, 0.4), (0.6, 0.4), (0.6, 0.6), (0.4, 0.6), (0.4, 0.4)]
    assert _assert_same_as_geos(*_lines([(0, 0), (1, 0), (1, 1)], [(1, 1), (0, 1), (0, 0)], [(0, 0), (1, 1)])) \
        is not None
    assert polygonize(*_lines(a, inner)) is None
    far = [(2, 0), (3, 0), (3, 1), (2, 1), (2, 0)]
    assert polygonize(*_lines([(1, 0), (1, 1), (0, 1), (0, 0), (1, 0)], [(1, 0), (2, 0)],
                              [(2, 0), (3, 0), (3, 1), (2, 1), (2, 0)])) is None
    assert polygonize(*_lines(a, far)) is None
    bow = _lines([(0, 0), (1, 0), (1, 1), (0, 0)], [(0, 0), (-1, 0), (-1, -1), (0, 0)])
    assert polygonize(*bow) is None
    twice = _lines([(0, 0), (1, 0)], [(1, 0), (1, 1), (0, 0)], [(0, 0), (1, 0)])
    assert polygonize(*twice) is None
