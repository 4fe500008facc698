"""Bottles and globes in one chart of the whole glass (issue #10, "any glass shape"): chemically strengthened
and laminated bottles on the bottle's chart cut open along a seam, tempered cells whole across that seam, and
chemically strengthened glass on the lamp globe with its areas measured and drawn on the glass."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from glass_fracture_node.core import dicing, joints, run
from glass_fracture_node.core.curved import CurvedContact, CurvedPane
from glass_fracture_node.core.curved_shards import pane_volume
from glass_fracture_node.core.surface import sphere_globe

from test_curved_types import BREAKS, LIBRARY, all_closed, bottle_contact, nearest, seam_samples, winding_sums
from test_glass_types import assert_exponential_areas, ks_two


def seam_distance(chart, points: np.ndarray) -> np.ndarray:
    """Distance (m) from each point to the seam ``chart`` was cut open along (dense samples of its edges)."""
    ends = chart.surface.vertices[chart.seam]
    samples = np.concatenate([ends[:, 0] + s * (ends[:, 1] - ends[:, 0]) for s in np.linspace(0.0, 1.0, 21)])
    return cKDTree(samples).query(points)[0]


def ply_volume(chart, thickness: float) -> float:
    """m^3: the ply's solid, from the chart's surface sewn back (the cut-open surface's own solid has the seam's
    walls twice, split along different diagonals: it is off by their twist, 2e-6 on a bottle struck on its base)."""
    from glass_fracture_node.core.surface import Surface
    n = len(chart.surface.vertices) - len(chart.copied)
    original = np.arange(len(chart.surface.vertices))
    original[n:] = chart.copied
    uncut = Surface(chart.surface.vertices[:n], original[chart.surface.triangles])
    return pane_volume(uncut, chart.normals[:n], thickness)


def no_overlap_by_the_seam(result, shards, rng_seed: int = 2) -> None:
    """Points through the glass beside the seam lie in at most one shard, and most of them in exactly one."""
    points = seam_samples(result, np.random.default_rng(rng_seed), 80)
    meshes = [shards.mesh(i) for i in range(len(shards))]
    total = winding_sums(points, meshes, shards.centroid)
    assert np.all((np.abs(total) < 1e-6) | (np.abs(total - 1.0) < 1e-6))
    assert np.mean(np.abs(total - 1.0) < 1e-6) > 0.6


# ---------------------------------------------------------------- chemically strengthened

@pytest.fixture(scope="module")
def chemical_bottle():
    contact = bottle_contact("aluminosilicate_chem")
    contact.pane.thickness = 0.002
    contact.velocity = 0.5 * np.asarray(contact.velocity)
    return run(contact, BREAKS)


def test_chemically_strengthened_bottle_fragments_all_over_its_seamed_chart(chemical_bottle):
    """It used to fragment in the impact's polar chart only, the far side one shard: now the whole bottle, cut
    open along its seam, with the flat pane's exponential areas on the glass."""
    result = chemical_bottle
    chart = result.layout.chart
    assert chart.seam is not None and chart.inside.all()
    assert not any("polar chart" in note for note in result.notes)
    shards = result.shards
    assert math.isclose(float(shards.volume.sum()), result.layout.solid_volume, rel_tol=1e-6)
    assert all_closed(shards)
    assert_exponential_areas(result)
    far = shards.centroid[:, 0] < -0.02                         # the impact is at x = +0.035
    assert far.sum() > 300 and shards.area[far].max() < 10 * result.parameters["fragment_area"]
    no_overlap_by_the_seam(result, shards)


def seam_points(chart, k: int = 400) -> np.ndarray:
    """``k`` points evenly along the seam ``chart`` was cut open along, on the mid-surface (m)."""
    ends = chart.surface.vertices[chart.seam]
    length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    cum = np.r_[0.0, np.cumsum(length)]
    s = (np.arange(k) + 0.5) * cum[-1] / k
    e = np.clip(np.searchsorted(cum, s) - 1, 0, len(length) - 1)
    return ends[e, 0] + ((s - cum[e]) / length[e])[:, None] * (ends[e, 1] - ends[e, 0])


def on_cracks(shards, points: np.ndarray, within: float) -> np.ndarray:
    """(P,) bool: the points within ``within`` m of a crack face of any shard."""
    import trimesh.triangles
    from glass_fracture_api.enums import FaceKind
    owner = np.repeat(np.arange(len(shards)), np.diff(np.r_[shards.triangle_offsets, len(shards.triangles)]))
    tris = shards.triangles.astype(np.int64) + shards.vertex_offsets.astype(np.int64)[owner][:, None]
    corners = shards.vertices[tris[shards.face_kinds == FaceKind.CRACK]]
    centre = corners.mean(axis=1)
    reach = float(np.linalg.norm(corners - centre[:, None], axis=2).max()) + within
    out = np.zeros(len(points), bool)
    for i, near in enumerate(cKDTree(centre).query_ball_point(points, reach)):
        if near:
            closest = trimesh.triangles.closest_point(corners[near], np.repeat(points[i:i + 1], len(near), axis=0))
            out[i] = np.linalg.norm(closest - points[i], axis=1).min() < within
    return out


def test_chemically_strengthened_bottle_has_no_crack_along_its_seam(chemical_bottle):
    """The seam is no crack: the fragments are pieces of the glass glued across it, and a crack that reaches it goes
    on on its other side (it was the boundary of every fragment along it, a straight crack from the mouth to the
    base's centre: 99 to 100 % of its length within 0.5 mm of a crack face, against 28 to 35 % of a meridian's).
    The seam is as much crack as a meridian elsewhere on the bottle (the seam turned about the bottle's axis)."""
    result = chemical_bottle
    points = seam_points(result.layout.chart)
    seam_share = float(on_cracks(result.shards, points, 5e-4).mean())
    meridians = []
    for angle in (1.0, 2.5, 4.0):
        c, s = math.cos(angle), math.sin(angle)
        turned = points @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
        meridians.append(float(on_cracks(result.shards, turned, 5e-4).mean()))
    meridian_share = float(np.mean(meridians))
    assert 0.1 < meridian_share < 0.6                            # cracks do cross meridians
    assert seam_share < 1.3 * meridian_share, (seam_share, meridians)


def test_chemically_strengthened_lamp_globe_areas_are_exponential():
    """The globe's flattening scales area 300-fold (it failed the KS test): areas and crack points measured on the
    glass, triangle by triangle, give the exponential law there too."""
    surface = sphere_globe(0.15, 0.05, 0.015)
    p, n = nearest(surface, point=(0.15, 0.0, 0.0))
    h = 0.002
    contact = CurvedContact(CurvedPane(surface, h, LIBRARY.get_preset("aluminosilicate_chem")), p + 0.5 * h * n,
                            -6.0 * n, 0.0163, 0.008, seed=1)
    result = run(contact, BREAKS)
    ratio = result.layout.chart.surface.triangle_areas() / _chart_areas(result.layout.chart)
    assert ratio.max() > 100 * ratio.min()                       # the chart's scale does vary that much
    assert any("bend on the glass" in note for note in result.notes)
    assert math.isclose(float(result.shards.volume.sum()), result.layout.solid_volume, rel_tol=1e-6)
    assert all_closed(result.shards)
    assert_exponential_areas(result)


def _chart_areas(chart) -> np.ndarray:
    c = chart.uv[chart.surface.triangles]
    return 0.5 * np.abs((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                        - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))


# ---------------------------------------------------------------- laminated

@pytest.fixture(scope="module")
def laminated_bottle():
    contact = bottle_contact("laminated")
    contact.pane.thickness = 0.007
    return run(contact, BREAKS)


def test_laminated_bottle_plies_break_all_over_one_seamed_chart(laminated_bottle):
    """Both plies are cut open along the one seam (the mid-surface's), their cracks carried past the cut locus
    across it; each ply's shards are closed and fill the ply."""
    result = laminated_bottle
    charts = result.layout.ply_charts
    assert all(chart.seam is not None for chart in charts)
    assert np.array_equal(charts[0].cut, charts[1].cut)
    lam, shards = result.laminate, result.shards
    assert all_closed(shards)
    for k, chart in enumerate(charts):
        mine = lam.ply == k
        expected = ply_volume(chart, float(np.diff(lam.ply_z[k])[0]))
        assert math.isclose(float(shards.volume[mine].sum()), expected, rel_tol=1e-6), k
        far = mine & (shards.centroid[:, 0] < -0.02)
        assert far.sum() > 50                                    # the far side broke too (not one shard)
        assert shards.area[far].max() < 0.1 * shards.area[mine].sum()
    ply0 = np.nonzero(lam.ply == 0)[0]
    sub = _subset(shards, ply0)
    no_overlap_by_the_seam(result, sub)


def test_laminated_bottle_joints_bond_shards_of_both_plies_on_both_sides(laminated_bottle):
    lam, shards = laminated_bottle.laminate, laminated_bottle.shards
    joints = lam.joints
    across = lam.ply[joints.a] != lam.ply[joints.b]
    assert across.sum() > 0.5 * len(shards)
    n = len(shards)
    graph = coo_matrix((np.ones(len(joints.a)), (joints.a, joints.b)), shape=(n, n))
    _count, label = connected_components(graph, directed=False)
    bonded = np.unique(lam.bond_shard)
    assert len(bonded) > 0.9 * n
    assert len(np.unique(label[bonded])) == 1                    # one sheet holds every bonded shard
    far = bonded[shards.centroid[bonded, 0] < -0.02]
    assert len(far) > 100 and set(lam.ply[far].tolist()) == {0, 1}
    assert joints.area.min() > 0.0 and np.all(np.isfinite(joints.pivot))


def test_laminated_tempered_bottle_dices_both_plies_on_one_seam_and_hangs_together(monkeypatch):
    from glass_fracture_node.core import curved_joints
    seen = {}
    found = curved_joints.seam_neighbours

    def record(polygons, ply, common):
        seen.update(polygons=polygons, ply=ply, common=common, pairs=found(polygons, ply, common))
        return seen["pairs"]
    monkeypatch.setattr(curved_joints, "seam_neighbours", record)
    contact = bottle_contact("laminated_tempered")
    contact.pane.thickness = 0.007
    result = run(contact, BREAKS)
    charts, lam, shards = result.layout.ply_charts, result.laminate, result.shards
    assert all(chart.seam is not None for chart in charts) and np.array_equal(charts[0].cut, charts[1].cut)
    assert all_closed(shards) and np.all(np.isfinite(result.release_time))
    for k, chart in enumerate(charts):
        mine = lam.ply == k
        expected = ply_volume(chart, float(np.diff(lam.ply_z[k])[0]))
        assert math.isclose(float(shards.volume[mine].sum()), expected, rel_tol=1e-6), k
    n = len(shards)
    _count, label = connected_components(coo_matrix((np.ones(len(lam.joints.a)), (lam.joints.a, lam.joints.b)),
                                                    shape=(n, n)), directed=False)
    bonded = np.unique(lam.bond_shard)
    assert len(bonded) > 0.9 * n and len(np.unique(label[bonded])) == 1
    far = bonded[shards.centroid[bonded, 0] < -0.02]
    assert set(lam.ply[far].tolist()) == {0, 1}
    # shards of one ply either side of the seam where it is a crack: found, though their polygons lie apart in
    # the chart, and tied by the sheet as shards either side of any crack are (the joints used to miss them)
    across = seam_cracks(result)
    polygons, pairs = seen["polygons"], seen["pairs"]
    apart = [(a, b) for a, b in across if not shapely.dwithin(polygons[a], polygons[b], 2e-4)]
    assert len(apart) >= 3
    listed = {(min(a, b), max(a, b)) for a, b in zip(pairs[0].tolist(), pairs[1].tolist())}
    assert set(apart) <= listed
    assert np.all(pairs[2] > 0.0) and np.all(np.isfinite(pairs[3])) and np.all(np.isfinite(pairs[4]))
    a, b = apart[0]
    two = polygons[[a, b]]
    tied = joints.joints(two, np.zeros(2, np.int64), lam.ply_z, lam.interlayer_z, lam.interlayer_thickness,
                         np.arange(2), np.zeros(2, np.int64), shapely.area(two),
                         neighbours=curved_joints.seam_neighbours(two, np.zeros(2, np.int64), seen["common"]))
    assert len(tied) == 1 and {int(tied.a[0]), int(tied.b[0])} == {0, 1}
    alone = joints.joints(two, np.zeros(2, np.int64), lam.ply_z, lam.interlayer_z, lam.interlayer_thickness,
                          np.arange(2), np.zeros(2, np.int64), shapely.area(two))
    assert len(alone) == 0


def seam_cracks(result, k: int = 160, rng_seed: int = 3) -> set:
    """Pairs (a < b) of shards of one ply either side of its seam, found from the shard solids by winding numbers:
    points 0.1 mm either side of it through the ply's middle, each in one shard, at two places or more (one is
    also a crack's crossing of the seam: the shards there may meet at a point only)."""
    lam, shards = result.laminate, result.shards
    rng = np.random.default_rng(rng_seed)
    seen: dict = {}
    for ply, chart in enumerate(result.layout.ply_charts):
        ends = chart.surface.vertices[chart.seam]
        pick = rng.integers(len(ends), size=k)
        mid = ends[pick, 0] + rng.uniform(0.05, 0.95, (k, 1)) * (ends[pick, 1] - ends[pick, 0])
        normal = chart.normals[chart.seam[pick, 0]]
        side = np.cross(ends[pick, 1] - ends[pick, 0], normal)
        side /= np.linalg.norm(side, axis=1)[:, None]
        mine = np.nonzero(lam.ply == ply)[0]
        inside = []
        for offset in (1e-4, -1e-4):
            points = mid + offset * side
            which = np.full(k, -1)
            for i in mine:
                if np.linalg.norm(shards.centroid[i] - points, axis=1).min() > 0.015:
                    continue
                w = winding_sums(points, [shards.mesh(int(i))], shards.centroid[[i]])
                which[np.abs(w - 1.0) < 1e-6] = i
            inside.append(which)
        left, right = inside
        ok = (left >= 0) & (right >= 0) & (left != right)
        for a, b in zip(left[ok].tolist(), right[ok].tolist()):
            seen[min(a, b), max(a, b)] = seen.get((min(a, b), max(a, b)), 0) + 1
    return {pair for pair, count in seen.items() if count >= 2}


def test_laminated_bottle_struck_on_its_base_fills_both_plies():
    """Struck on its base, near the end of the seam (the draw of the sweep that found the cut-open surface's own
    solid 2e-6 short of the ply's): every ply's shards are closed and fill the ply to 1e-6."""
    from glass_fracture_node.core.surface import bottle
    surface = bottle(edge=0.01)
    p = np.array([-0.0096684, -0.00623735, 0.0])
    n = np.array([0.0, 0.0, -1.0])
    result = run(CurvedContact(CurvedPane(surface, 0.007, LIBRARY.get_preset("laminated")), p + 0.0035 * n,
                               -12.96 * n, 0.2, 0.02, seed=664), BREAKS)
    lam, shards = result.laminate, result.shards
    assert all_closed(shards)
    for k, chart in enumerate(result.layout.ply_charts):
        assert chart.seam is not None
        expected = ply_volume(chart, float(np.diff(lam.ply_z[k])[0]))
        assert math.isclose(float(shards.volume[lam.ply == k].sum()), expected, rel_tol=1e-6), k


def _subset(shards, ids):
    """A view with the meshes and centroids of shards ``ids`` (what the overlap check reads)."""
    class View:
        centroid = shards.centroid[ids]

        def __len__(self):
            return len(ids)

        def mesh(self, i):
            return shards.mesh(int(ids[i]))
    return View()


# ---------------------------------------------------------------- tempered: no half-cells along the seam

def test_tempered_bottle_cells_are_whole_across_the_seam():
    """Cells the seam crosses are whole cells on the glass (seeds seen from the seam's other side, the two sides
    of a cell sewn into one shard): the cells along the seam are sized as elsewhere, not a line of half-cells
    (measured without the ghosts: a tenth of them under half a cell, the lowest decile at 0.55 of a cell)."""
    result = run(bottle_contact("fully_tempered"), BREAKS)
    shards, chart = result.shards, result.layout.chart
    assert chart.seam is not None
    assert math.isclose(float(shards.volume.sum()), result.layout.solid_volume, rel_tol=1e-10)
    assert all_closed(shards) and np.all(np.isfinite(result.release_time))
    lam, a = dicing.intensity(result.parameters["n50"]), dicing.spacing(result.parameters["n50"])
    x, z = shards.centroid[:, 0], shards.centroid[:, 2]
    body = (x < 0.0) & (z > 0.01) & (z < 0.19)
    d = seam_distance(chart, shards.centroid)
    near, far = body & (d < 0.7 * a), body & (d > 2.0 * a)
    assert near.sum() > 30 and far.sum() > 300
    cell = shards.area * lam
    assert np.mean(cell[near] < 0.5) <= np.mean(cell[far] < 0.5) + 0.02
    assert np.percentile(cell[near], 10) > 0.9 * np.percentile(cell[far], 10)
    assert cell[near].std() / cell[near].mean() < 1.3 * cell[far].std() / cell[far].mean()
    na, nb = near.sum(), far.sum()
    assert ks_two(cell[near], cell[far]) < 1.63 * math.sqrt((na + nb) / (na * nb))
    # some shards are sewn across the seam: their vertices lie on both sides of it, well off it
    ends = chart.surface.vertices[chart.seam]
    tangent = ends[:, 1] - ends[:, 0]
    across_dir = np.cross(tangent, chart.normals[chart.seam[:, 0]])
    across_dir /= np.linalg.norm(across_dir, axis=1)[:, None]
    mid = cKDTree(0.5 * (ends[:, 0] + ends[:, 1]))
    spanning = 0
    for i in np.nonzero(near)[0]:
        v, _t = shards.mesh(i)
        k = mid.query(v)[1]
        side = np.einsum("ij,ij->i", v - ends[k, 0], across_dir[k])
        spanning += int(side.min() < -0.25 * a and side.max() > 0.25 * a)
    assert spanning > 10


# ---------------------------------------------------------------- a tube open at both ends

def tube(radius: float = 0.05, height: float = 0.2, edge: float = 0.01):
    """A cylinder shell with no bottom and no top (m), its axis z."""
    from glass_fracture_api import shapes
    from glass_fracture_node.core.surface import Surface
    rings = int(round(height / edge)) + 1
    around = int(round(2 * math.pi * radius / edge)) + 1
    v, t = shapes.revolve(np.full(rings, radius), np.linspace(height, 0.0, rings),
                          np.linspace(0.0, 2 * math.pi, around), closed=True)
    return Surface(v, t)


@pytest.mark.parametrize("material", ["annealed_soda_lime", "fully_tempered", "aluminosilicate_chem"])
def test_a_tube_open_at_both_ends_breaks_all_over(material):
    """A tube used to be refused (tempered) or to break in the impact's polar chart only: now it is cut open from
    rim to rim on its far side, and its shards are closed, fill it, and cover its far side."""
    from test_curved_types import contact_on
    surface = tube()
    p, n = nearest(surface, point=(0.05, 0.0, 0.1))
    contact = contact_on(surface, 0.003, material, p, n)
    if material == "aluminosilicate_chem":
        contact.pane.thickness = 0.002
        contact.velocity = 0.5 * np.asarray(contact.velocity)
    result = run(contact, BREAKS)
    chart = result.layout.chart
    assert chart.seam is not None and chart.inside.all()
    assert not any("cut locus" in note or "polar chart" in note for note in result.notes)
    shards = result.shards
    assert math.isclose(float(shards.volume.sum()), result.layout.solid_volume, rel_tol=1e-6)
    assert all_closed(shards)
    far = shards.centroid[:, 0] < -0.03                          # the impact is at x = +0.05
    assert far.sum() >= 5
    if material == "annealed_soda_lime":                         # radials carried past the cut locus to the far side
        assert result.layout.polar is not None
        assert min(float(chart.lift(line)[0][:, 0].min()) for line in result.pattern.polylines) < -0.03
    else:                                                        # fragments all over
        assert shards.area[far].max() < 0.01 * shards.area.sum()
    if material == "fully_tempered":
        lam = dicing.intensity(result.parameters["n50"])
        z = shards.centroid[:, 2]
        body = far & (z > 0.04) & (z < 0.16)                     # (the rims' edge bands have larger cells)
        assert body.sum() / shards.area[body].sum() == pytest.approx(lam, rel=0.1)
    if material == "aluminosilicate_chem":
        assert_exponential_areas(result)
    no_overlap_by_the_seam(result, shards)
