"""The floor guard reads only the shards the broadphase finds near the ground (world/floor.py): checked against
reading every shard, step by step, through the fall and landing of the demo window broken into some 300 shards."""

from __future__ import annotations

import numpy as np

from glass_fracture_api.frames import quaternion_matrix
from glass_sim_node.scene import load_scene
from glass_sim_node.world import World

from conftest import ROOT
from simutil import MATERIALS, assert_on_floor, core_shards, run_until_contact

#: m: every awake shard with a hull vertex this close to the ground must be among the query's bodies (a quarter of
#: the query's reach above the ground: the rest is the headroom for Bullet's bounds lagging the solver)
NEAR = 0.01


def _lowest(world, s) -> np.ndarray:
    """(n,) m: each body's lowest hull vertex (world z), every body read."""
    vertices, owner, starts, _, _ = world._packed_hulls(s)
    pos, quat = world.body_poses(s.bodies)
    third = quaternion_matrix(quat).reshape(-1, 3, 3)[:, 2, :]
    return np.minimum.reduceat(np.einsum("kj,kj->k", vertices, third[owner]) + pos[owner, 2], starts)


def test_the_ground_query_finds_every_shard_near_the_ground():
    world = World(load_scene(ROOT / "config" / "scenes" / "demo.yaml", MATERIALS), MATERIALS)
    try:
        contact = run_until_contact(world)
        world.swap(contact, core_shards(contact, {"radials": 9, "concentrics": 5}, seed=7))
        guard = world._keep_above_floor
        checked, lifted = [0], [0]

        def checking_guard():
            found = set(world._near_ground().tolist())
            ground = world.scene.world.ground_height
            for s in world.shard_sets:
                low = _lowest(world, s)
                awake = np.array([b not in world.resting for b in s.bodies], bool)
                near = [b for b, z in zip(np.array(s.bodies)[awake].tolist(), low[awake]) if z < ground + NEAR]
                missed = [b for b in near if b not in found]
                assert not missed, f"t = {world.time:.4f} s: {len(missed)} shards near the ground not found"
                checked[0] += len(near)
            lifted[0] += guard()
            return lifted[0]

        world._keep_above_floor = checking_guard
        while world.time < contact.time + 1.5:
            world.step()
            assert_on_floor(world)
        assert checked[0] > 10_000 and lifted[0] > 0, (checked, lifted)    # the pane landed and the guard worked
    finally:
        world.close()
