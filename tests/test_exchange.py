"""The break out to glTF and USD: a bag recorded from a real break (the sim's world and the fracture core, in this
process, messages as the nodes send them), baked, checked by each format's own validator and read back."""

from __future__ import annotations

import json
import pathlib
import re
import shutil
import struct
import subprocess

import numpy as np
import pygltflib
import pytest
import rclpy
import trimesh
from pxr import Usd, UsdGeom, UsdShade, UsdValidation
from rosbags.rosbag2 import Reader, Writer

from glass_fracture_api import executable, quaternion_from_rpy, quaternion_matrix
from glass_fracture_node.api import fracture_contact
from glass_sim_node.bagtypes import typestore
from glass_sim_node.convert import contact_to_msg, poses_to_msg, scene_to_msg, shard_set_from_msg
from glass_sim_node.description import describe
from glass_sim_node.exchange import BagError, bake, read_timeline
from glass_sim_node.exchange.gltf import to_glb
from glass_sim_node.exchange.solids import box, capsule, hull, pane_slab, sphere
from glass_sim_node.exchange.timeline import GROUPS, continuous_quaternions, fill_hidden
from glass_sim_node.node import RELIABLE, SCENE_QOS, SHARDS_QOS
from glass_sim_node.recording import TOPICS, BagRecorder

from conftest import ROOT, fresh_domain
from rosutil import ros_context, spin_until
from simutil import LIBRARY, add_pane, make_world, scene_dict

VALIDATOR = ROOT / "tools" / "gltf_validate.js"
TOLERANCE = 1e-5          # m
DURATION = 0.35           # s of sim time: the balls reach their panes at about 0.1 s and 0.15 s
POSE_EVERY = 4            # physics steps per pose message (60 Hz at 240 Hz)
PANES = ("window", "side")


def two_panes() -> dict:
    """The test scene plus a second pane 1.5 m along x, struck by a second ball later (two contacts)."""
    data = scene_dict(**{"world.duration": DURATION})
    add_pane(data, "side", [1.5, 0.0, 1.0], ("ball2", [1.47, -1.5, 0.98]))
    # bodies no shard touches, which only /scene describes: a pane never struck, a capsule flying past it,
    # a static box
    add_pane(data, "spare", [-2.0, 0.0, 1.0])
    data["impactors"].append({"id": "rod", "shape": "capsule", "mass": 0.5, "radius": 0.03, "length": 0.2,
                              "pose": {"position": [-4.0, -1.0, 1.0], "rpy": [0.3, 0.0, 0.0]},
                              "velocity": [0.0, 1.0, 0.0]})
    data["static"] = [{"id": "crate", "shape": "box", "size": [0.4, 0.3, 0.2],
                       "pose": {"position": [3.0, 2.0, 0.1], "rpy": [0.0, 0.0, 0.4]}}]
    return data


def break_messages() -> list[tuple[str, object]]:
    """(topic, message) in publishing order: the world run with each contact fractured by the fracture node's
    in-process api, the flow of glass_sim_node and glass_fracture_node without DDS."""
    world = make_world(two_panes())
    out = [("/scene", scene_to_msg(describe(world.scene), 0.0))]
    try:
        while world.time < DURATION - 1e-12:
            for contact in world.step():
                contact_msg = contact_to_msg(contact, 4242 + contact.index, seed=17)
                shards_msg = fracture_contact(contact_msg, {"radials": 8, "concentrics": 2}, LIBRARY)
                assert shards_msg.success, shards_msg.reason
                world.swap(contact, shard_set_from_msg(shards_msg))
                out += [("/contacts", contact_msg), ("/shards", shards_msg)]
            if world.steps % POSE_EVERY == 0:
                ids, index, poses = world.shard_poses()
                imp_ids, imp_poses = world.impactor_poses()
                out.append(("/shard_poses", poses_to_msg(world.time, ids, index, poses, imp_ids, imp_poses)))
    finally:
        world.close()
    return out


def record_break(path: pathlib.Path) -> None:
    """Publish a real break over loopback DDS and record it with the project's BagRecorder (as ``make demo``)."""
    messages = break_messages()
    topics = ("/scene", "/contacts", "/shards", "/shard_poses")
    qos = {"/shards": SHARDS_QOS, "/scene": SCENE_QOS}
    with ros_context(fresh_domain()) as (context, executor):
        node = rclpy.create_node("exchange_recorder", context=context)
        executor.add_node(node)
        recorder = BagRecorder(node, path, topics=topics, qos={"/shards": SHARDS_QOS})
        publishers = {t: node.create_publisher(type(next(m for topic, m in messages if topic == t)), t,
                                               qos.get(t, RELIABLE)) for t in topics}
        try:
            assert spin_until(executor, recorder.matched, 20.0), "the recorder did not match its publishers"
            for topic, msg in messages:
                publishers[topic].publish(msg)
            expected = {t: sum(topic == t for topic, _m in messages) for t in topics}
            assert spin_until(executor, lambda: recorder.counts == expected, 20.0), (recorder.counts, expected)
        finally:
            recorder.close()
            node.destroy_node()


class Bag:
    """What the bag says, read here with rosbags alone (independent of the exchange reader)."""

    def __init__(self, path: pathlib.Path):
        store = typestore()
        self.contacts, self.shards, self.poses, self.scenes = [], [], [], []
        lists = {"/contacts": self.contacts, "/shards": self.shards, "/shard_poses": self.poses,
                 "/scene": self.scenes}
        with Reader(path) as reader:
            for connection, _t, raw in reader.messages():
                lists[connection.topic].append(store.deserialize_cdr(raw, connection.msgtype))
        self.times = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in self.poses])
        self.arrays = {int(a.contact_id): a for a in self.shards}
        self.count = sum(len(a.vertex_offsets) for a in self.shards)
        #: contact id -> the first pose message with its shards
        self.swap_key = {cid: next(k for k, m in enumerate(self.poses) if cid in np.asarray(m.contact_id).tolist())
                         for cid in self.arrays}

    def mesh(self, cid: int, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arr = self.arrays[cid]
        vertices = np.asarray(arr.vertices, np.float32).reshape(-1, 3).astype(np.float64)
        triangles = np.asarray(arr.triangles, np.int64).reshape(-1, 3)
        v_off = np.r_[np.asarray(arr.vertex_offsets, np.int64), len(vertices)]
        t_off = np.r_[np.asarray(arr.triangle_offsets, np.int64), len(triangles)]
        t = slice(t_off[i], t_off[i + 1])
        return vertices[v_off[i]: v_off[i + 1]], triangles[t], np.asarray(arr.face_kinds, np.uint8)[t]

    def all_kinds(self) -> np.ndarray:
        return np.concatenate([np.asarray(a.face_kinds, np.uint8) for a in self.shards])

    def world(self, key: int) -> dict[tuple[int, int], np.ndarray]:
        """(contact id, shard index) -> world vertices (Z up) at pose message ``key``: v_world = R(q) v_pane + t."""
        msg = self.poses[key]
        poses = np.asarray(msg.poses, np.float64).reshape(-1, 7)
        return {(int(c), int(i)): self.mesh(int(c), int(i))[0] @ rotation(p[3:]).T + p[:3]
                for c, i, p in zip(msg.contact_id, msg.shard_index, poses)}

    def keys(self) -> list[int]:
        """The keys to check: each contact's first key with shards, and the last key."""
        return sorted(set(self.swap_key.values()) | {len(self.poses) - 1})


def rotation(q) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w)."""
    return quaternion_matrix(np.asarray(q, float))


def y_up(points: np.ndarray) -> np.ndarray:
    """Z-up world points in glTF's Y-up frame: (x, y, z) -> (x, z, -y)."""
    return np.column_stack([points[:, 0], points[:, 2], -points[:, 1]])


@pytest.fixture(scope="module")
def gltf(baked):
    return Gltf(baked[1]["glb"])


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    out = tmp_path_factory.mktemp("exchange")
    record_break(out / "bag")
    files = bake(out / "bag", out / "break", formats=("glb", "usdc", "usda"))
    return Bag(out / "bag"), {p.suffix[1:]: p for p in files}


# -- the recording itself ------------------------------------------------------------------------------------
def test_the_recording_is_a_real_break(baked):
    bag, _files = baked
    assert [c.pane.id for c in bag.contacts] == list(PANES) and all(a.success for a in bag.shards)
    assert bag.count >= 20
    first, second = (bag.swap_key[int(c.contact_id)] for c in bag.contacts)
    assert 0 < first < second < len(bag.poses) - 5         # keys before each swap and after both
    assert set(np.unique(bag.all_kinds()).tolist()) == {0, 1, 2}  # SURFACE, CRACK and EDGE faces


# -- glTF ----------------------------------------------------------------------------------------------------
def validator_report(path: pathlib.Path) -> dict:
    node = shutil.which("node")
    assert node, "node is not on PATH (needed for the Khronos glTF validator)"
    assert (ROOT / ".node" / "node_modules" / "gltf-validator").is_dir(), \
        "the glTF validator is not installed: run `make test` (it installs it under .node/)"
    done = subprocess.run([node, str(VALIDATOR), str(path)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_glb_passes_the_khronos_validator(baked):
    bag, files = baked
    report = validator_report(files["glb"])
    issues = report["issues"]
    assert issues["numErrors"] == 0, [m for m in issues["messages"] if m["severity"] == 0][:10]
    assert issues["numWarnings"] == 0, [m for m in issues["messages"] if m["severity"] == 1][:10]
    info = report["info"]                                    # the validator read the whole asset
    assert info["animationCount"] == 1 and info["materialCount"] == len(GROUPS)
    kinds_per_shard = sum(len(np.unique(bag.mesh(c, i)[2])) for c, a in bag.arrays.items()
                          for i in range(len(a.vertex_offsets)))
    # + each struck pane's surface and edge, the three impactors, the spare pane, the crate and the ground
    assert info["drawCallCount"] == kinds_per_shard + 2 * 2 + 3 + 3


def test_validator_catches_a_broken_glb(baked, tmp_path):
    _bag, files = baked
    data = files["glb"].read_bytes()
    (length,) = struct.unpack_from("<I", data, 12)
    document = json.loads(data[20: 20 + length])
    document["accessors"][1]["max"] = [0.0, 0.0, 0.0]        # the pane's POSITION bounds now lie
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    rest = data[20 + length:]
    broken = struct.pack("<4sII", b"glTF", 2, 20 + len(text) + len(rest)) + struct.pack("<I4s", len(text), b"JSON")
    (tmp_path / "broken.glb").write_bytes(broken + text + rest)
    codes = {m["code"] for m in validator_report(tmp_path / "broken.glb")["issues"]["messages"] if m["severity"] == 0}
    assert "ACCESSOR_MAX_MISMATCH" in codes


class Gltf:
    """A .glb read with pygltflib; accessors decoded with numpy; node transforms at a key of the animation."""

    TYPES = {5126: np.float32, 5123: np.uint16, 5125: np.uint32}
    WIDTH = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}

    def __init__(self, path: pathlib.Path):
        self.doc = pygltflib.GLTF2().load(str(path))
        self.blob = self.doc.binary_blob()
        self.root = self.doc.nodes[self.doc.scenes[self.doc.scene].nodes[0]]
        self.channels: dict[tuple[int, str], np.ndarray] = {}
        animation = self.doc.animations[0]
        for ch in animation.channels:
            sampler = animation.samplers[ch.sampler]
            self.channels[(ch.target.node, ch.target.path)] = self.accessor(sampler.output)
        self.times = self.accessor(animation.samplers[0].input)

    def accessor(self, index: int) -> np.ndarray:
        a = self.doc.accessors[index]
        view = self.doc.bufferViews[a.bufferView]
        start = (view.byteOffset or 0) + (a.byteOffset or 0)
        width = self.WIDTH[a.type]
        data = np.frombuffer(self.blob, self.TYPES[a.componentType], a.count * width, start)
        return data.reshape(a.count, width) if width > 1 else data

    def named(self, prefix: str) -> dict[str, int]:
        return {n.name: i for i, n in enumerate(self.doc.nodes) if n.name and n.name.startswith(prefix)}

    def value(self, node: int, path: str, key: int, rest) -> np.ndarray:
        track = self.channels.get((node, path))
        return np.asarray(rest if track is None else track[key], np.float64)

    def world_vertices(self, node: int, key: int) -> np.ndarray:
        """POSITION of the node's mesh through root * T * R * S at animation key ``key`` (glTF, Y up)."""
        n = self.doc.nodes[node]
        t = self.value(node, "translation", key, n.translation or [0, 0, 0])
        r = self.value(node, "rotation", key, n.rotation or [0, 0, 0, 1])
        s = self.value(node, "scale", key, n.scale or [1, 1, 1])
        positions = self.accessor(self.doc.meshes[n.mesh].primitives[0].attributes.POSITION).astype(np.float64)
        local = (positions * s) @ rotation(r).T + t
        return local @ rotation(self.root.rotation).T

    def primitives(self, node: int) -> dict[str, np.ndarray]:
        """Material name -> triangles of the node's mesh."""
        mesh = self.doc.meshes[self.doc.nodes[node].mesh]
        return {self.doc.materials[p.material].name: self.accessor(p.indices).reshape(-1, 3).astype(np.int64)
                for p in mesh.primitives}


def test_glb_keys_are_the_bag_times(baked, gltf):
    bag, g = baked[0], gltf
    assert len(g.times) == len(bag.poses)                   # one key per pose message, nothing resampled
    np.testing.assert_allclose(g.times, bag.times, rtol=0, atol=1e-6)
    interpolation = {(ch.target.path, g.doc.animations[0].samplers[ch.sampler].interpolation)
                     for ch in g.doc.animations[0].channels}
    assert interpolation == {("translation", "LINEAR"), ("rotation", "LINEAR"), ("scale", "STEP")}


def glb_shards(g: Gltf) -> dict[tuple[int, int], int]:
    """(contact id, shard index) -> node of every shard node."""
    return {(n.extras["contact_id"], n.extras["shard_index"]): i for i, n in enumerate(g.doc.nodes)
            if n.extras and n.extras.get("role") == "shard"}


def test_glb_shards_have_one_material_per_face_kind(baked, gltf):
    bag, g = baked[0], gltf
    shards = glb_shards(g)
    assert len(shards) == bag.count
    assert {g.doc.nodes[n].name.split("_shard_")[0] for n in shards.values()} == set(PANES)
    names = {0: "glass_surface", 1: "glass_crack", 2: "glass_edge"}
    for (cid, i), node in shards.items():
        _v, triangles, kinds = bag.mesh(cid, i)
        prims = g.primitives(node)
        assert set(prims) == {names[k] for k in np.unique(kinds).tolist()}
        for kind, material in names.items():
            if material in prims:                            # the same triangles, vertex order kept
                np.testing.assert_array_equal(prims[material], triangles[kinds == kind])


def pane_corners(contact) -> np.ndarray:
    """World corners (Z up) of the front face of a contact's pane, from the message alone."""
    pane = contact.pane
    p, q = pane.pose.position, pane.pose.orientation
    outline = np.asarray(pane.outline_xy, float).reshape(-1, 2)
    corners = np.column_stack([outline, np.full(len(outline), pane.thickness / 2)])
    return corners @ rotation([q.x, q.y, q.z, q.w]).T + [p.x, p.y, p.z]


def test_glb_world_vertices_match_the_bag(baked, gltf):
    bag, g = baked[0], gltf
    shards = glb_shards(g)
    for key in bag.keys():
        expected = bag.world(key)
        assert expected
        for ident, points in expected.items():
            np.testing.assert_allclose(g.world_vertices(shards[ident], key), y_up(points), rtol=0, atol=TOLERANCE)
        for ident, node in shards.items():                    # in the world exactly when the bag says so
            assert np.all(g.value(node, "scale", key, None) == float(ident in expected))
    for contact in bag.contacts:                              # each pane intact until its own swap, where it was
        swap = bag.swap_key[int(contact.contact_id)]
        pane = g.named(f"{contact.pane.id}_intact")[f"{contact.pane.id}_intact"]
        assert np.all(g.value(pane, "scale", swap - 1, None) == 1) and np.all(g.value(pane, "scale", swap, None) == 0)
        got, expected = g.world_vertices(pane, 0), y_up(pane_corners(contact))
        assert np.min(np.linalg.norm(got[:, None] - expected[None], axis=2), axis=0).max() < TOLERANCE


def test_trimesh_reads_the_glb(baked):
    bag, files = baked
    scene = trimesh.load(files["glb"], force="scene")
    shard_nodes = {n for n in scene.graph.nodes if re.fullmatch(r"(window|side)_shard_\d{4}", str(n))}
    assert len(shard_nodes) == bag.count                    # (trimesh adds a geometry node per primitive)
    # at rest (the first key) the scene is Y-up: the upright panes' height is along y
    pane = bag.contacts[0].pane
    bounds = scene.bounds
    assert bounds[0][1] < pane.pose.position.z < bounds[1][1]


# -- USD -----------------------------------------------------------------------------------------------------
def usd_errors(stage: Usd.Stage) -> list:
    context = UsdValidation.ValidationContext(UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
    return [e for e in context.Validate(stage) if e.GetType() == UsdValidation.ValidationErrorType.Error]


@pytest.mark.parametrize("suffix", ["usdc", "usda"])
def test_usd_passes_usd_validation(baked, suffix):
    _bag, files = baked
    stage = Usd.Stage.Open(str(files[suffix]))
    assert [e.GetMessage() for e in usd_errors(stage)] == []
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(stage) == 1.0


def test_usd_validation_catches_a_bare_stage():
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.Mesh.Define(stage, "/Mesh")
    assert usd_errors(stage)                                  # no upAxis, no metersPerUnit, no default prim


def usd_shards(stage: Usd.Stage) -> dict[tuple[int, int], Usd.Prim]:
    return {(p.GetCustomDataByKey("contact_id"), p.GetCustomDataByKey("shard_index")): p
            for p in Usd.PrimRange(stage.GetPseudoRoot()) if p.GetCustomDataByKey("role") == "shard"}


def test_usd_world_vertices_match_the_bag(baked):
    bag, files = baked
    stage = Usd.Stage.Open(str(files["usdc"]))
    rate = stage.GetTimeCodesPerSecond()
    shards = usd_shards(stage)
    assert len(shards) == bag.count and all(p.IsA(UsdGeom.Mesh) for p in shards.values())
    for prim in shards.values():
        codes = np.array(prim.GetAttribute("xformOp:translate").GetTimeSamples())
        assert len(codes) == len(bag.poses)                   # one sample per pose message
        np.testing.assert_allclose(codes / rate, bag.times, rtol=0, atol=1e-9)   # time codes are the bag's seconds
    for key in bag.keys():
        expected = bag.world(key)
        cache = UsdGeom.XformCache(codes[key])
        for ident, prim in shards.items():
            visible = UsdGeom.Imageable(prim).ComputeVisibility(codes[key]) == UsdGeom.Tokens.inherited
            assert visible == (ident in expected)
            if not visible:
                continue
            matrix = np.array(cache.GetLocalToWorldTransform(prim))          # row vectors: p @ M
            points = np.array(UsdGeom.Mesh(prim).GetPointsAttr().Get(), np.float64)
            world = np.c_[points, np.ones(len(points))] @ matrix
            np.testing.assert_allclose(world[:, :3], expected[ident], rtol=0, atol=TOLERANCE)
    for contact in bag.contacts:
        swap = bag.swap_key[int(contact.contact_id)]
        pane = UsdGeom.Imageable(stage.GetPrimAtPath(f"/World/Panes/{contact.pane.id}_intact"))
        assert pane.ComputeVisibility(codes[swap - 1]) == UsdGeom.Tokens.inherited
        assert pane.ComputeVisibility(codes[swap]) == UsdGeom.Tokens.invisible
        matrix = np.array(pane.ComputeLocalToWorldTransform(codes[0]))
        points = np.array(UsdGeom.Mesh(pane.GetPrim()).GetPointsAttr().Get(), np.float64)
        got = (np.c_[points, np.ones(len(points))] @ matrix)[:, :3]
        assert np.min(np.linalg.norm(got[:, None] - pane_corners(contact)[None], axis=2), axis=0).max() < TOLERANCE


def test_usd_subsets_bind_one_material_per_face_kind(baked):
    bag, files = baked
    stage = Usd.Stage.Open(str(files["usda"]))
    names = {0: "surface", 1: "crack", 2: "edge"}
    for (cid, i), prim in usd_shards(stage).items():
        mesh = UsdGeom.Mesh(prim)
        _v, triangles, kinds = bag.mesh(cid, i)
        faces = np.array(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
        subsets = UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets()
        assert UsdGeom.Subset.GetFamilyType(mesh, "materialBind") == UsdGeom.Tokens.partition
        assert {s.GetPrim().GetName() for s in subsets} == {names[k] for k in np.unique(kinds).tolist()}
        for subset in subsets:
            kind = {v: k for k, v in names.items()}[subset.GetPrim().GetName()]
            material, _rel = UsdShade.MaterialBindingAPI(subset.GetPrim()).ComputeBoundMaterial()
            assert material.GetPrim().GetName() == f"glass_{names[kind]}"
            indices = np.array(subset.GetIndicesAttr().Get())
            np.testing.assert_array_equal(faces[indices], triangles[kinds == kind])


# -- the scene's other bodies, from /scene --------------------------------------------------------------------
def test_the_whole_scene_is_baked_with_each_body_in_its_own_shape(baked, gltf):
    """Impactors with their own shape (the capsule never touched a pane), the static box, the ground and the
    pane no contact struck: each at its place, from the bag's /scene and its impactor poses."""
    bag, files = baked
    assert len(bag.scenes) == 1
    scene = {name: i for i, name in enumerate(bag.scenes[0].body_ids)}
    assert set(scene) == {"window", "side", "spare", "ball", "ball2", "rod", "crate", "ground"}
    nodes = {gltf.doc.nodes[i].name: i for i in range(len(gltf.doc.nodes))}
    expected_rod = capsule(0.03, 0.2)[0]
    last = len(bag.poses) - 1
    for key in (0, last):
        msg = bag.poses[key]
        pose = np.asarray(msg.impactor_poses, np.float64).reshape(-1, 7)[list(msg.impactor_ids).index("rod")]
        rod = gltf.world_vertices(nodes["impactor_rod"], key)
        np.testing.assert_allclose(rod, y_up(expected_rod @ rotation(pose[3:]).T + pose[:3]), atol=TOLERANCE)
    crate = gltf.world_vertices(nodes["static_crate"], 0)
    corners = box([0.4, 0.3, 0.2])[0] @ rotation(quaternion_from_rpy(0, 0, 0.4)).T + [3.0, 2.0, 0.1]
    assert np.min(np.linalg.norm(crate[:, None] - y_up(corners)[None], axis=2), axis=0).max() < TOLERANCE
    assert gltf.primitives(nodes["static_crate"]).keys() == {"static"}
    assert "ground" in nodes and "spare_intact" in nodes
    stage = Usd.Stage.Open(str(files["usdc"]))
    for path in ("/World/Static/static_crate", "/World/Static/ground", "/World/Panes/spare_intact",
                 "/World/Impactors/impactor_rod"):
        prim = stage.GetPrimAtPath(path)
        assert prim.IsValid(), path
        codes = prim.GetStage().GetStartTimeCode(), prim.GetStage().GetEndTimeCode()
        assert all(UsdGeom.Imageable(prim).ComputeVisibility(c) == UsdGeom.Tokens.inherited for c in codes), path


def test_a_bag_without_a_scene_draws_impactors_as_spheres_and_says_so(baked, tmp_path):
    src = baked[1]["glb"].parent / "bag"
    store = typestore()
    out = tmp_path / "noscene"
    with Reader(src) as reader, Writer(out, version=8) as writer:
        conns = {c.topic: writer.add_connection(c.topic, c.msgtype, typestore=store)
                 for c in reader.connections if c.topic != "/scene"}
        for connection, t, raw in reader.messages():
            if connection.topic in conns:
                writer.write(conns[connection.topic], t, raw)
    timeline = read_timeline(out)
    assert not timeline.role("static")
    rod = next(t for t in timeline.role("impactor") if t.name == "impactor_rod")
    assert len(rod.vertices) == len(sphere(0.02)[0]) and rod.extras["radius"] == pytest.approx(0.02)
    assert any("'rod'" in note and "sphere" in note for note in timeline.notes)


# -- the executable and bad input ----------------------------------------------------------------------------
def test_bake_is_an_installed_executable(baked, tmp_path):
    bag_dir = baked[1]["glb"].parent / "bag"
    exe = executable("glass_sim_node", "bake")
    done = subprocess.run([str(exe), str(bag_dir), "-o", str(tmp_path / "demo"), "-f", "glb"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "demo.glb").read_bytes() == baked[1]["glb"].read_bytes()    # deterministic
    missing = subprocess.run([str(exe), str(tmp_path / "nothing")], capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2 and "does not exist" in missing.stderr and "Traceback" not in missing.stderr
    wrong = subprocess.run([str(exe), str(bag_dir), "-f", "fbx"], capture_output=True, text=True, timeout=120)
    assert wrong.returncode == 2 and "accepted" in wrong.stderr


def test_a_bag_without_poses_is_refused(tmp_path):
    writer = Writer(tmp_path / "empty", version=8)
    writer.open()
    writer.add_connection("/shard_poses", TOPICS["/shard_poses"][1], typestore=typestore())
    writer.close()
    with pytest.raises(BagError, match="no /shard_poses"):
        read_timeline(tmp_path / "empty")


def test_a_bag_without_its_shards_keeps_the_panes_whole(baked, tmp_path):
    """Recording began after the ShardArrays went out: the poses name shards the bag has no mesh for."""
    source = baked[1]["glb"].parent / "bag"
    writer = Writer(tmp_path / "late", version=8)
    writer.open()
    with Reader(source) as reader:
        kept = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=typestore())
                for c in reader.connections if c.topic != "/shards"}
        for connection, stamp, raw in reader.messages():
            if connection.id in kept:
                writer.write(kept[connection.id], stamp, raw)
    writer.close()
    timeline = read_timeline(tmp_path / "late")
    assert not timeline.role("shard") and len(timeline.role("pane")) == 3     # window, side and the spare pane
    assert all(t.always_visible for t in timeline.role("pane"))
    assert sum("no successful ShardArray" in note for note in timeline.notes) == 2


def test_a_repeated_instant_is_one_key_and_a_reset_ends_the_bake(baked, tmp_path):
    """The sim publishes its last poses twice at the end (same stamp), and a reset starts sim time over."""
    source = baked[1]["glb"].parent / "bag"
    writer = Writer(tmp_path / "reset", version=8)
    writer.open()
    with Reader(source) as reader:
        kept = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=typestore()) for c in reader.connections}
        poses = []
        for connection, stamp, raw in reader.messages():
            writer.write(kept[connection.id], stamp, raw)
            if connection.topic == "/shard_poses":
                poses.append((connection.id, stamp, raw))
        last = poses[-1][1]
        writer.write(kept[poses[-1][0]], last + 1, poses[-1][2])              # the same instant again
        for n, (cid, _stamp, raw) in enumerate(poses[:3]):                    # after a reset: from the start
            writer.write(kept[cid], last + 2 + n, raw)
    writer.close()
    timeline = read_timeline(tmp_path / "reset")
    np.testing.assert_array_equal(timeline.times, read_timeline(source).times)
    assert any("a reset" in note for note in timeline.notes)


def test_keys_closer_than_float32_are_refused_not_merged(baked):
    timeline = read_timeline(baked[1]["glb"].parent / "bag")
    timeline.times = 1000.0 + timeline.times * 1e-6           # microseconds apart, a thousand seconds in
    with pytest.raises(ValueError, match="32-bit floats"):
        to_glb(timeline)


# -- the pure pieces -----------------------------------------------------------------------------------------
def test_pane_slab_is_a_closed_prism():
    outline = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])[::-1]      # clockwise on purpose
    hole = np.array([[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]])
    vertices, groups = pane_slab(outline, [hole], 0.006)
    mesh = trimesh.Trimesh(vertices, np.vstack([groups["surface"], groups["edge"]]), process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx((1.0 - 0.04) * 0.006, rel=1e-9)              # positive: outward faces


def test_sphere_is_closed_and_outward():
    vertices, triangles = sphere(0.05)
    mesh = trimesh.Trimesh(vertices, triangles, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert 0.9 * 4 / 3 * np.pi * 0.05 ** 3 < mesh.volume < 4 / 3 * np.pi * 0.05 ** 3


@pytest.mark.parametrize("solid", ["box", "capsule", "hull"])
def test_body_solids_are_closed_and_outward(solid):
    rng = np.random.default_rng(5)
    vertices, triangles, volume = {
        "box": (*box([0.4, 0.3, 0.2]), 0.4 * 0.3 * 0.2),
        "capsule": (*capsule(0.03, 0.2), None),
        "hull": (*hull(rng.normal(size=(40, 3))), None),
    }[solid]
    mesh = trimesh.Trimesh(vertices, triangles, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    if volume is not None:
        assert mesh.volume == pytest.approx(volume, rel=1e-12)
    if solid == "capsule":                     # a cylinder of length 0.2 between two hemispheres, polygonal
        exact = np.pi * 0.03 ** 2 * 0.2 + 4 / 3 * np.pi * 0.03 ** 3
        assert 0.9 * exact < mesh.volume < exact
        assert np.ptp(vertices[:, 2]) == pytest.approx(0.2 + 2 * 0.03)


def test_hidden_keys_hold_the_nearest_visible_pose():
    poses = np.zeros((4, 2, 7))
    poses[:, :, 6] = 1
    poses[1, 0, 0], poses[2, 0, 0] = 1.0, 2.0
    visible = np.array([[False, False], [True, False], [True, False], [False, False]])
    out = fill_hidden(poses, visible)
    assert out[:, 0, 0].tolist() == [1.0, 1.0, 2.0, 2.0]
    assert np.all(out[:, 1] == [0, 0, 0, 0, 0, 0, 1])                 # never visible: identity


def test_quaternion_signs_are_made_continuous():
    q = np.array([[[0, 0, 0, 1.0]], [[0, 0, 0, -1.0]], [[0, 0, np.sin(0.1), -np.cos(0.1)]]])
    out = continuous_quaternions(q)
    assert out[:, 0, 3].tolist() == pytest.approx([1.0, 1.0, np.cos(0.1)])
