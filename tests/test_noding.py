"""The numpy noder of crack networks (core/noding.py) against GEOS (union_all), and its fallback."""

import numpy as np
import pytest
import shapely

from glass_fracture_node.core import faces as faces_mod, run
from glass_fracture_node.core.faces import split
from glass_fracture_node.core.noding import node
from glass_fracture_node.core.pattern import CrackPattern

from conftest import make_contact


def _canonical(faces):
    """Faces sorted by centroid, as (centroid, area) rows: comparable across face orders."""
    c = shapely.get_coordinates(shapely.centroid(faces))
    order = np.lexsort(c.T)
    return c[order], shapely.area(faces)[order]


def test_node_cuts_crossings_and_t_junctions():
    """An X makes four edges; a line ending exactly on another's interior cuts that one in two."""
    x = node([np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])], np.array([0.5, 0.2]))
    assert len(x) == 4
    assert np.allclose(shapely.get_coordinates(x)[shapely.get_coordinates(x)[:, 0] == 0.5], 0.5)
    t = node([np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([[1.0, 1.0], [1.0, 0.0]])], np.array([1.0, 3.0]))
    assert sorted(shapely.length(t).tolist()) == [1.0, 1.0, 1.0]


def test_numpy_noding_gives_the_faces_of_geos(materials, monkeypatch):
    """600 radials with their branches, no rings: the same faces (to rounding) from either noder."""
    contact = make_contact(materials)
    result = run(contact, {"radials": 600, "concentrics": 0})
    polygon = contact.pane.polygon()
    assert len(result.pattern.polylines) >= faces_mod.NUMPY_NODING_MIN_CRACKS
    used = []
    real = faces_mod.node_packed
    monkeypatch.setattr(faces_mod, "node_packed", lambda *a: used.append(1) or real(*a))
    ours = split(polygon, result.pattern)
    assert used and faces_mod._tiles(polygon, ours)        # the numpy path ran and was accepted
    monkeypatch.setattr(faces_mod, "NUMPY_NODING_MIN_CRACKS", 10**9)
    geos = split(polygon, result.pattern)
    assert len(ours) == len(geos)
    (c1, a1), (c2, a2) = _canonical(ours), _canonical(geos)
    assert np.abs(c1 - c2).max() < 1e-12 and np.abs(a1 - a2).max() < 1e-15
    assert shapely.area(ours).sum() == pytest.approx(polygon.area, rel=1e-12)


def test_collinear_overlap_falls_back_to_geos(materials, monkeypatch):
    """Two cracks along one line overlap (the numpy noder does not split that): GEOS takes over and the
    faces still tile the pane."""
    monkeypatch.setattr(faces_mod, "NUMPY_NODING_MIN_CRACKS", 1)
    contact = make_contact(materials)
    polygon = contact.pane.polygon()
    x0, y0, x1, y1 = polygon.bounds
    impact = np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)])
    lines = [np.array([[x0 - 0.1, impact[1]], [impact[0] + 0.1, impact[1]]]),
             np.array([[impact[0] - 0.1, impact[1]], [x1 + 0.1, impact[1]]]),
             np.array([[impact[0], y0 - 0.1], [impact[0], y1 + 0.1]])]
    verdicts = []
    real = faces_mod._tiles
    monkeypatch.setattr(faces_mod, "_tiles", lambda *a: verdicts.append(real(*a)) or verdicts[-1])
    faces = split(polygon, CrackPattern(lines, np.zeros(3, np.uint8), impact))
    assert verdicts == [False]                              # the numpy faces were refused
    assert len(faces) == 4
    assert shapely.area(faces).sum() == pytest.approx(polygon.area, rel=1e-12)
