"""Tempered panes in the world: clusters of fragments that move as rigid bodies until they strike something."""

import numpy as np
import pybullet
import pytest
from glass_fracture_api import quaternion_matrix

from glass_sim_node import clusters as geometry
from glass_sim_node.world.clusters import _ClusteredShards
from simutil import assert_on_floor, core_shards, make_world, run_until_contact, scene_dict

SIZE = 0.15          # m: a small tempered pane, some 700 fragments


# -- the pure geometry -----------------------------------------------------------------------------------
def _box_inertia(m, edges):
    a, b, c = edges
    return m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def test_cluster_mass_properties_are_the_parallel_axis_sums():
    """Two 1 x 1 x 1 cubes side by side are one 2 x 1 x 1 box; a third cluster of one cube stays itself."""
    mass = np.array([2.0, 2.0, 1.0])
    centroid = np.array([[-0.5, 0, 0], [0.5, 0, 0], [5.0, 1.0, 0]])
    inertia = np.stack([_box_inertia(2.0, (1, 1, 1))] * 2 + [_box_inertia(1.0, (1, 1, 1))])
    m, com, tensor = geometry.mass_properties(mass, centroid, inertia, np.array([0, 0, 1]), 2)
    assert np.allclose(m, [4.0, 1.0])
    assert np.allclose(com, [[0, 0, 0], [5, 1, 0]])
    assert np.allclose(tensor[0], _box_inertia(4.0, (2, 1, 1)), atol=1e-12)
    assert np.allclose(tensor[1], inertia[2])


def test_a_box_has_exactly_the_mass_and_principal_inertia_it_was_fitted_to():
    edges = np.array([0.008, 0.005, 0.006])
    moments = np.diag(_box_inertia(0.7e-3, edges))
    half = geometry.box_half_extents(np.array([0.7e-3]), moments[None])
    assert np.allclose(2 * half[0], edges, rtol=1e-12)


def test_boxes_are_scaled_inside_their_outline():
    """A 1.2 x 0.4 box on the axes inside a unit square: it fits once scaled to 1/1.2, clear of the gap."""
    square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    half = np.array([[0.6, 0.2, 0.05], [0.1, 0.1, 0.05]])
    axes = np.stack([np.eye(3)] * 2)
    rings = np.concatenate([square, square[::-1]])         # either way round
    scale = geometry.fit_inside(half, axes, np.zeros((2, 3)), rings, np.array([0, 4, 8]), gap=0.01)
    assert scale[0] == pytest.approx(0.49 / 0.6) and scale[1] == 1.0


def test_grid_labels_leave_free_and_lonely_fragments_alone():
    xy = np.array([[0.01, 0.01], [0.02, 0.02], [0.03, 0.01], [0.15, 0.01], [0.01, 0.15], [0.02, 0.16]])
    labels = geometry.grid_labels(xy, np.array([False, False, True, False, False, False]), 0.1)
    assert labels[2] == -1 and labels[3] == -1                      # free; alone in its cell
    assert labels[0] == labels[1] != labels[4] == labels[5] >= 0


def test_a_rigid_split_keeps_momentum_angular_momentum_and_energy():
    rng = np.random.default_rng(3)
    m = rng.uniform(0.5, 2.0, 30)
    r = rng.normal(0, 0.1, (30, 3))
    r -= (m[:, None] * r).sum(0) / m.sum()
    v, w = np.array([1.0, -2.0, 0.5]), np.array([3.0, 1.0, -7.0])
    vel = geometry.rigid_velocities(v, w, r)
    assert np.allclose((m[:, None] * vel).sum(0), m.sum() * v)
    merged_v, merged_w = geometry.merged_velocity(m, r, vel, np.zeros(3),
                                                  (m[:, None, None] * ((r * r).sum(1)[:, None, None] * np.eye(3)
                                                                       - r[:, :, None] * r[:, None, :])).sum(0))
    assert np.allclose(merged_v, v) and np.allclose(merged_w, w)


# -- the world ------------------------------------------------------------------------------------------
def _tempered_world(size=SIZE, velocity=20.0, framed=False, **world):
    data = scene_dict(**{"panes.0.material": "fully_tempered", "panes.0.size": [size, size],
                         "panes.0.thickness": 0.006, "panes.0.framed": framed,
                         "impactors.0.velocity": [0, velocity, 0], **world})
    w = make_world(data)
    w.cluster_min_shards = 100
    c = run_until_contact(w)
    return w, c, core_shards(c, {"breaking_speed": 0.0, "force_falloff": 0.01}, seed=3)


@pytest.fixture(scope="module")
def swapped():
    world, c, shards = _tempered_world()
    report = world.swap(c, shards)
    yield world, c, shards, report
    world.close()


def _momenta(world, bodies):
    """Linear (kg m/s) and angular momentum about the origin (kg m^2/s) of bodies, read from Bullet."""
    p, cl = pybullet, world.client
    lin, ang = np.zeros(3), np.zeros(3)
    for b in bodies:
        m, _, moments = p.getDynamicsInfo(b, -1, physicsClientId=cl)[:3]
        pos, q = p.getBasePositionAndOrientation(b, physicsClientId=cl)
        v, w = p.getBaseVelocity(b, physicsClientId=cl)
        rot = quaternion_matrix(np.array(q))
        lin += m * np.array(v)
        ang += rot @ (np.array(moments) * (rot.T @ np.array(w))) + m * np.cross(pos, v)
    return lin, ang


def test_a_tempered_pane_swaps_in_as_clusters_with_every_fragment_posed(swapped):
    world, c, shards, report = swapped
    s = world.shard_sets[0]
    n = len(shards.mass)
    assert isinstance(s, _ClusteredShards) and n > 400
    assert len(s.bodies) < n / 2 and (s.level == 0).sum() >= 2
    assert report.shards == n and world.shard_count() == n
    assert report.momentum_error < 1e-9
    assert report.energy_after <= report.energy_available * (1 + 1e-9)
    assert sum(s.masses) == pytest.approx(shards.mass.sum(), rel=1e-12)
    ids, index, poses = world.shard_poses()
    assert len(poses) == n and np.array_equal(index, np.arange(n))
    # at the swap every fragment's pose is the pane's: pane-frame vertices land where the pane was
    pane_rot, pane_pos = quaternion_matrix(c.pane.pose.quaternion), c.pane.pose.position
    rot = quaternion_matrix(poses[:, 3:]).reshape(-1, 3, 3)
    x = np.einsum("nij,nj->ni", rot, shards.centroid) + poses[:, :3]
    assert np.allclose(x, shards.centroid @ pane_rot.T + pane_pos, atol=1e-6)


@pytest.mark.parametrize("level", [0, 1])
def test_splitting_keeps_linear_and_angular_momentum(level):
    """A spinning, moving cluster (level 0) bursts into clumps, a clump (level 1) into dice: the momentum and
    angular momentum read back from Bullet are the body's to round-off, and so is the kinetic energy."""
    world, c, shards = _tempered_world()
    world.swap(c, shards)
    s = world.shard_sets[0]
    if level == 1:
        world._split(s, np.array([int(np.argmax([len(m) for m in s.members]))]))
    j = int(np.argmax([len(m) if lv == level else 0 for m, lv in zip(s.members, s.level)]))
    assert s.level[j] == level and len(s.members[j]) > 3
    body = s.bodies[j]
    pybullet.resetBaseVelocity(body, [0.3, -1.2, 0.4], [4.0, -2.0, 7.0], physicsClientId=world.client)
    before = len(s.bodies)
    lin0, ang0 = _momenta(world, [body])
    e0 = world.energy()
    world._split(s, np.array([j]))
    new = s.bodies[before - 1:]                      # the split body's parts come last
    assert len(new) > 1 and len(s.bodies) == before - 1 + len(new)
    lin1, ang1 = _momenta(world, new)
    assert np.linalg.norm(lin1 - lin0) <= 1e-9 * np.linalg.norm(lin0)
    assert np.linalg.norm(ang1 - ang0) <= 1e-9 * np.linalg.norm(ang0)
    assert world.energy() == pytest.approx(e0, rel=1e-9)
    world.close()


def test_the_pane_falls_bursts_and_freezes_within_the_energy_budget():
    """From the break to 1.5 s later, sampled at every pose message (60 Hz): the energy never above what there
    was at the swap plus the ball's; every fragment posed; at the end most fragments frozen into piles, the
    frozen ones where they froze; at every step no fragment deeper in the floor than the collision margin."""
    world, c, shards = _tempered_world()
    report = world.swap(c, shards)
    s = world.shard_sets[0]
    n = len(shards.mass)
    worst = 0.0
    frozen_at = {}
    while world.time < c.time + 1.5:
        world.step()
        assert_on_floor(world)
        if world.steps % 4 == 0:
            worst = max(worst, world.energy())
            ids, index, poses = world.shard_poses()
            assert len(poses) == n and np.all(np.isfinite(poses))
            for i in np.nonzero(s.owner < 0)[0][:50]:
                frozen_at.setdefault(int(i), poses[i].copy())
    assert worst <= 1.01 * report.energy_available, (worst, report.energy_available)
    assert s.splits > 0 and (s.owner < 0).mean() > 0.5
    _, _, poses = world.shard_poses()
    for i, pose in frozen_at.items():
        assert np.allclose(poses[i], pose)
    assert world.lowest_fragment_point(frozen_only=True) >= -1e-3     # nothing rests sunk into the floor
    world.close()


def test_a_small_or_annealed_pane_keeps_one_body_per_shard():
    world, c, shards = _tempered_world()
    world.cluster_min_shards = len(shards.mass) + 1
    world.swap(c, shards)
    assert not isinstance(world.shard_sets[0], _ClusteredShards)
    assert len(world.shard_sets[0].bodies) == len(shards.mass)
    world.close()


def test_the_sim_node_declares_the_cluster_parameters(tmp_path):
    """Read at start (and refused out of range with the name, value and range); they act at the next swap."""
    import yaml
    from rclpy.parameter import Parameter
    from glass_fracture_api import FractureError
    from glass_sim_node.node import SimNode
    from conftest import fresh_domain
    from rosutil import ros_context
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene_dict()))
    with ros_context(fresh_domain()) as (context, _):
        node = SimNode(context=context, parameter_overrides=[Parameter("scene", value=str(path)),
                                                             Parameter("cluster_min_shards", value=5000),
                                                             Parameter("cluster_size", value=0.05)])
        try:
            assert node.world.cluster_min_shards == 5000 and node.world.cluster_size == 0.05
            node._apply_parameters([Parameter("cluster_size", value=0.2)])
            assert node.world.cluster_size == 0.2
        finally:
            node.world.close()
            node.destroy_node()
        with pytest.raises(FractureError, match=r"cluster_size.*0\.001.*0\.005"):
            SimNode(context=context, parameter_overrides=[Parameter("scene", value=str(path)),
                                                          Parameter("cluster_size", value=0.001)])
