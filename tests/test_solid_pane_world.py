"""A pane given as a closed thin solid in a scene file (issue #10): parsed, struck, cut, swapped, simulated."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import trimesh
from glass_fracture_api import shapes

from glass_sim_node import mesh_pane
from glass_sim_node.description import describe
from glass_sim_node.scene import SceneError, load_scene

from glass_sim_node.world import World
from simutil import BASE, MATERIALS, assert_on_floor, core_shards, run_until_contact

THICKNESS = 0.003            # m, the bottle's wall


def bottle_file(tmp_path, closed: bool = True):
    """A 3 mm annealed bottle as a closed STL solid (both faces and the rim of its mouth), or with a hole."""
    vertices, triangles = shapes.bottle(edge=0.01)
    solid_v, solid_t = mesh_pane.solid(vertices, triangles, THICKNESS)
    if not closed:
        solid_t = solid_t[1:]
    path = tmp_path / "bottle.stl"
    trimesh.Trimesh(solid_v, solid_t, process=False).export(path)
    return path, trimesh.Trimesh(solid_v, solid_t, process=False).volume


def scene_file(tmp_path, mesh: dict, **pane) -> object:
    import yaml
    data = copy.deepcopy(BASE)
    data["world"]["duration"] = 1.0
    data["panes"] = [{"id": "bottle", "mesh": mesh, "material": "annealed_soda_lime",
                      "pose": {"position": [0.0, 0.0, 0.4]}, "framed": False, **pane}]
    data["impactors"] = [{"id": "stone", "shape": "sphere", "radius": 0.015, "mass": 0.05,
                          "pose": {"position": [0.0, -0.5, 0.5]}, "velocity": [0.0, 12.0, 0.0]}]
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_closed_solid_from_a_file_breaks_in_the_world_into_shards_that_fill_it(tmp_path):
    stl, volume = bottle_file(tmp_path)
    scene = load_scene(scene_file(tmp_path, {"file": stl.name, "solid": True}), MATERIALS)
    pane = scene.panes[0]
    assert pane.solid and pane.thickness == pytest.approx(THICKNESS, rel=0.05)      # 2 V / A (A counts the rim)
    body = next(b for b in describe(scene) if b.id == "bottle")
    assert len(body.vertices) == len(pane.mesh[0])                 # the solid itself, not grown again
    world = World(scene, MATERIALS)
    try:
        contact = run_until_contact(world)
        # the stone touches the bottle's outer face, not a face grown off it
        centre, _v = world.impactor_state("stone")
        local = pane.pose.matrix().T @ (centre - pane.pose.position)
        _q, _t, distance = mesh_pane.closest_points(*pane.mesh, local[None])
        assert distance[0] == pytest.approx(0.015, abs=2e-4)
        shards = core_shards(contact, {"radials": 8, "concentrics": 2})
        assert len(shards.meshes) > 6
        assert float(np.sum([trimesh.Trimesh(*m[:2], process=False).volume for m in shards.meshes])) == \
            pytest.approx(volume, rel=1e-5)                       # float32 vertices on the wire
        report = world.swap(contact, shards)
        assert report.momentum_error < 1e-6
        highest = report.energy_available
        while world.time < 1.5:                  # the comminution zone's 3 mm chips bounce till about 1.2 s
            world.step()
            assert_on_floor(world)
            highest = max(highest, world.energy())
        assert highest <= 1.01 * report.energy_available
        assert world.lowest_shard_point() > -1e-3                  # on the floor, not through it
    finally:
        world.close()


@pytest.mark.parametrize("mesh,fragment", [
    ({"primitive": "bottle", "solid": True}, "false for a primitive"),
    ({"file": "open.stl", "solid": True}, "closed, consistently oriented"),
    ({"file": "bottle.stl", "solid": "yes"}, "true or false"),
])
def test_a_bad_solid_pane_is_refused_naming_the_key(tmp_path, mesh, fragment):
    open_stl, _ = bottle_file(tmp_path, closed=False)
    open_stl.rename(tmp_path / "open.stl")
    bottle_file(tmp_path)
    with pytest.raises(SceneError, match="mesh.solid") as err:
        load_scene(scene_file(tmp_path, mesh, thickness=THICKNESS), MATERIALS)
    assert fragment in str(err.value)
