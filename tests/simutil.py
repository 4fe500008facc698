"""Helpers for simulation tests: scenes as dicts, shards from the real fracture core."""

from __future__ import annotations

import copy


from glass_fracture_api import load_materials
from glass_fracture_node.api import fracture_contact
from glass_sim_node.convert import contact_to_msg, shard_set_from_msg
from glass_sim_node.materials import world_materials
from glass_sim_node.scene import parse_scene
from glass_sim_node.world import ShardSet, World

from conftest import ROOT

LIBRARY = load_materials(ROOT / "config" / "materials.yaml")
MATERIALS = world_materials(LIBRARY)

BASE = {
    "world": {"gravity": [0, 0, -9.81], "physics_rate": 240, "solver_iterations": 30, "ground": True,
              "ground_height": 0.0, "duration": 1.0, "seed": 3},
    "panes": [{"id": "window", "size": [0.6, 0.6], "thickness": 0.004, "material": "annealed_soda_lime",
               "pose": {"position": [0, 0, 1.0], "rpy": [1.5707963267948966, 0, 0]}, "framed": False}],
    "impactors": [{"id": "ball", "shape": "sphere", "radius": 0.03, "mass": 0.15,
                   "pose": {"position": [0.02, -1.0, 1.01]}, "velocity": [0, 10, 0]}],
    "static": [],
}


def scene_dict(**changes) -> dict:
    data = copy.deepcopy(BASE)
    for dotted, value in changes.items():
        target = data
        keys = dotted.split(".")
        for key in keys[:-1]:
            target = target[int(key)] if isinstance(target, list) else target[key]
        last = keys[-1]
        if isinstance(target, list):
            target[int(last)] = value
        else:
            target[last] = value
    return data


def add_pane(data: dict, pane_id: str, position, ball: tuple[str, list] | None = None) -> None:
    """A copy of the scene's first pane at ``position`` (m, upright as the first), and a copy of its ball named
    ``ball[0]`` starting at ``ball[1]`` (m) to strike it."""
    pane = copy.deepcopy(data["panes"][0])
    pane.update(id=pane_id, pose={"position": list(position), "rpy": [1.5707963267948966, 0.0, 0.0]})
    data["panes"].append(pane)
    if ball is not None:
        impactor = copy.deepcopy(data["impactors"][0])
        impactor.update(id=ball[0], pose={"position": list(ball[1])})
        data["impactors"].append(impactor)


def make_world(data=None, **kw) -> World:
    return World(parse_scene(data or scene_dict(), "test", MATERIALS), MATERIALS, **kw)


def shards_for(contact, overrides=None, falloff=0.02) -> ShardSet:
    """Real shards for a world contact, from the fracture core (what the node would send)."""
    return core_shards(contact, {"radials": 8, "concentrics": 2, "force_falloff": falloff, **(overrides or {})},
                       seed=11)


def core_shards(contact, overrides=None, seed: int = 1) -> ShardSet:
    """Shards for a world contact, through the messages the nodes exchange and the fracture node's api."""
    msg = fracture_contact(contact_to_msg(contact, int(contact.index) + 1, seed), overrides, LIBRARY)
    assert msg.success, msg.reason
    return shard_set_from_msg(msg)


def run_until_contact(world: World, limit: float = 5.0):
    while world.time < limit:
        contacts = world.step()
        if contacts:
            return contacts[0]
    raise AssertionError("no contact")


def assert_on_floor(world) -> None:
    """No shard's hull vertex, nor a clustered pane's fragment corner, lies more than the shards' collision margin
    (FLOOR_MARGIN, 0.1 mm) below the ground: checked after every step by the tests that step a scene."""
    from glass_sim_node.world.floor import FLOOR_MARGIN
    if not world.scene.world.ground:
        return
    bound = world.scene.world.ground_height - FLOOR_MARGIN
    low = min(world.lowest_shard_point(), world.lowest_fragment_point())
    assert low >= bound, f"t = {world.time:.4f} s: a vertex {bound - low + FLOOR_MARGIN:.2e} m below the ground"
