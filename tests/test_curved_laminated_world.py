"""A curved laminate (the doubly curved windshield section of issue 10) holds together: the fracture core sends
the interlayer's joints with pivots on the curved sheet, and in the world the broken pane hangs as one sheet,
nothing detaches while the interlayer holds, and the energy never grows (as test_laminated_world does flat)."""

import numpy as np
import pytest

from glass_fracture_node.core.joints import groups
from glass_fracture_node.core.pipeline import run
from glass_fracture_node.core.surface import Surface

from simutil import core_shards, make_world, run_until_contact, scene_dict
from test_curved_types import BREAKS, windshield_contact
from test_laminated_world import GAP, simulate

THICKNESS = 0.00676                      # m: 2 x 3 mm glass + 0.76 mm PVB (the `laminated` preset's make-up)


@pytest.fixture(scope="module")
def windshield():
    contact = windshield_contact("laminated")
    return contact, run(contact, BREAKS)


def mid_offsets(result, points):
    """Signed offset (m) of ``points`` from the mid-surface along its unit normal, at the nearest mid vertex."""
    mid_chart = result.layout.chart                         # ply 0's chart: the mid-surface moved to ply 0's middle
    mid = mid_chart.surface.vertices - float(result.laminate.ply_z[0].mean()) * mid_chart.normals
    normals = Surface(mid, mid_chart.surface.triangles).normals()
    k = np.argmin(np.linalg.norm(points[:, None] - mid[None], axis=2), axis=1)
    return np.einsum("ij,ij->i", points - mid[k], normals[k])


def test_curved_laminate_joints_tie_every_bonded_shard_into_one_sheet(windshield):
    contact, result = windshield
    report = result.laminate
    joints = report.joints
    n = len(result.shards)
    assert len(joints) > n / 2
    bonded = np.unique(report.bond_shard)
    assert len(bonded) > 0.9 * n
    assert len(set(groups(joints.a, joints.b, n)[bonded].tolist())) == 1
    assert np.all(joints.a < n) and np.all(joints.b < n) and np.all(joints.a != joints.b)
    assert np.all(joints.strength > 0) and np.all(joints.stiffness > 0) and np.all(joints.bending > 0)
    cross = report.ply[joints.a] != report.ply[joints.b]
    assert cross.sum() > len(joints) / 2                    # most joints tie the plies across the sheet
    t_i, h = report.interlayer_thickness, float(np.diff(report.ply_z, axis=1).min())
    assert np.all(np.isclose(joints.stretch_limit, 2.75 * t_i) | np.isclose(joints.stretch_limit, 2.75 * h))
    # an overlap's area is at most the smaller of its two shards' (on the glass, m^2)
    assert np.all(joints.area[cross] <= np.minimum(result.shards.area[joints.a], result.shards.area[joints.b])[cross]
                  * 1.05)
    # the overlaps cover both plies' bonded glass once: their summed area is the sheet's bonded area
    bonded_area = [float(report.bond_area[report.ply[report.bond_shard] == i].sum()) for i in (0, 1)]
    assert float(joints.area[cross].sum()) == pytest.approx(min(bonded_area), rel=0.05)


def test_curved_laminate_pivots_lie_on_the_curved_interlayer(windshield):
    contact, result = windshield
    report = result.laminate
    pivots = report.joints.pivot
    sheet = report.interlayer_z[0]
    # on the sheet's mid-surface (to 0.25 mm, the nearest-vertex normal's error on this 3 cm mesh), not on a plane:
    # the windshield's pivots spread over centimetres along its normal at the impact
    z = mid_offsets(result, pivots)
    assert np.all(np.abs(z - sheet.mean()) < 2.5e-4)
    normal = result.layout.chart.normals[result.layout.chart.source]
    depth = (pivots - contact.point) @ (normal / np.linalg.norm(normal))
    assert np.ptp(depth) > 0.01
    # each pivot lies over both its shards: inside their bounding boxes (grown by the sheet's offset, 5 mm)
    shards = result.shards
    low = np.minimum.reduceat(shards.vertices, shards.vertex_offsets.astype(np.int64)) - 5e-3
    high = np.maximum.reduceat(shards.vertices, shards.vertex_offsets.astype(np.int64)) + 5e-3
    for end in (report.joints.a, report.joints.b):
        assert np.all((pivots > low[end]) & (pivots < high[end]))


def test_curved_laminate_joints_are_deterministic_and_a_tear_frees_the_shards_round_the_hole(windshield):
    contact, result = windshield
    again = run(windshield_contact("laminated"), BREAKS).laminate.joints
    joints = result.laminate.joints
    assert np.array_equal(again.a, joints.a) and np.array_equal(again.b, joints.b)
    assert np.array_equal(again.pivot, joints.pivot) and np.array_equal(again.stiffness, joints.stiffness)
    torn = run(windshield_contact("laminated"), {**BREAKS, "interlayer_tear_energy": 1.0})
    assert not torn.laminate.interlayer_intact
    tied = np.zeros(len(torn.shards), bool)
    tied[torn.laminate.joints.a] = tied[torn.laminate.joints.b] = True
    # the free shards are those that reach the hole (the impactor's radius round the impact, plus a ply's band)
    shards = torn.shards
    d = np.minimum.reduceat(np.linalg.norm(shards.vertices - contact.point, axis=1), shards.vertex_offsets.astype(int))
    hole = contact.impactor_radius + 2 * 0.003 + 0.005
    assert np.all(d[~tied] < hole) and (~tied).any()
    assert tied.sum() > len(tied) / 2                       # the rest of the sheet holds


def curved_world(framed: bool):
    data = scene_dict(**{"panes.0.framed": framed})
    pane = data["panes"][0]
    del pane["size"]
    pane.update(mesh={"primitive": "windshield", "edge": 0.05}, thickness=THICKNESS, material="laminated")
    world = make_world(data)
    contact = run_until_contact(world, 1.0)
    shards = core_shards(contact, BREAKS, seed=11)
    return world, shards, world.swap(contact, shards)


@pytest.mark.parametrize("framed", [True, False])
def test_a_struck_curved_laminate_hangs_together_in_the_world(framed):
    """Framed, the broken windshield hangs in its frame; unframed, it falls as one sheet. Either way no joint
    tears, every tied shard stays with its neighbours, and the energy never grows."""
    world, shards, report = curved_world(framed)
    try:
        assert shards.interlayer_intact and report.bonds == len(shards.joints) > 0
        joints = len(world.bond_joints)
        before = world.shard_centres().copy()
        top = simulate(world, 0.5 if framed else 0.3)          # unframed: before it reaches the floor
        after = world.shard_centres()
        assert len(world.bond_joints) == joints             # no joint tore, so no shard detached
        assert world.bond_gaps().max() < GAP                # every tied shard stays with its neighbours
        moved = after - before
        tied = np.unique(np.r_[shards.joints.a, shards.joints.b])
        # one sheet: the tied shards moved alike, to within the gap a joint allows and the sheet's sag
        spread = np.linalg.norm(moved[tied] - np.median(moved[tied], axis=0), axis=1)
        assert np.percentile(spread, 90) < 0.05
        # the only shards not tied are those wholly in the debonded disc under the impactor (free by the model)
        untied = np.setdiff1d(np.arange(len(shards.meshes)), tied)
        assert len(untied) <= 0.02 * len(shards.meshes) and not np.isin(untied, shards.bond_shard).any()
        if framed:                                          # nothing tied moved off, nothing fell out
            assert np.linalg.norm(moved[tied], axis=1).max() < 0.05 and after[tied, 2].min() > 0.6
        else:
            assert np.median(moved[tied, 2]) < -0.3        # the whole sheet fell (0.3 s: 0.44 m in free fall)
        assert top <= report.energy_available * 1.01
    finally:
        world.close()
