"""Sim data <-> messages: contacts out, shards in, poses and markers out."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from glass_fracture_api import (MATERIAL_FIELDS, FaceKind, SceneBody, fill_poses_msg, fill_scene_msg, pack_mesh,
                                pack_rings, pieces_from_msg, shards_from_msg)
from glass_fracture_msgs_py.msg import ContactEvent, Material, Pane, SceneDescription, ShardArray, ShardPoses
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from glass_fracture_api.materials import LAMINATE_FIELDS
from glass_fracture_api.packing import joints_from_msg

from .world import Contact, ShardSet

CRACK_COLOUR = ColorRGBA(r=1.0, g=0.55, b=0.1, a=0.9)
SURFACE_COLOUR = ColorRGBA(r=0.6, g=0.8, b=1.0, a=0.45)


def stamp(seconds: float) -> Time:
    ns = int(round(seconds * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def scene_to_msg(bodies: list[SceneBody], seconds: float, frame_id: str = "world") -> SceneDescription:
    """The scene's bodies (:func:`..description.describe`) as a SceneDescription at sim time ``seconds`` (s)."""
    msg = SceneDescription()
    msg.header.stamp = stamp(seconds)
    msg.header.frame_id = frame_id
    fill_scene_msg(msg, bodies)
    return msg


def contact_to_msg(contact: Contact, contact_id: int, seed: int) -> ContactEvent:
    """A world contact as a ContactEvent: point, normal and velocity in the pane frame (ContactEvent.msg)."""
    spec = contact.pane
    pane = Pane(id=spec.id, thickness=float(spec.thickness), framed=bool(spec.framed))
    pane.pose.position.x, pane.pose.position.y, pane.pose.position.z = map(float, spec.pose.position)
    q = spec.pose.quaternion
    pane.pose.orientation.x, pane.pose.orientation.y, pane.pose.orientation.z, pane.pose.orientation.w = map(float, q)
    pane.outline_xy, pane.holes_xy, pane.hole_offsets = pack_rings(spec.outline, spec.holes)
    if spec.mesh is not None:                  # a curved pane: its mid-surface or its closed solid (Pane.msg)
        pane.mesh_vertices, pane.mesh_triangles = pack_mesh(*spec.mesh)
        pane.mesh_is_surface = not spec.solid
    if isinstance(spec.material, dict):
        pane.material = Material(name=str(spec.material.get("name", "custom")), custom=True,
                                 **{f: float(spec.material[f]) for f in MATERIAL_FIELDS})
        for field in LAMINATE_FIELDS:          # optional laminate make-up of a custom material
            if field in spec.material:
                value = spec.material[field]
                setattr(pane.material, field, int(value) if field == "plies" else float(value))
    else:
        pane.material = Material(name=spec.material)
    msg = ContactEvent(contact_id=contact_id, pane=pane, impactor_id=contact.impactor.id,
                       impactor_mass=float(contact.impactor.mass), impactor_radius=float(contact.radius),
                       seed=seed)
    msg.header.stamp = stamp(contact.time)
    msg.header.frame_id = "world"
    to_pane = spec.pose.matrix().T
    msg.point.x, msg.point.y, msg.point.z = map(float, contact.point_pane)
    msg.normal.x, msg.normal.y, msg.normal.z = map(float, to_pane @ contact.normal)
    msg.velocity.x, msg.velocity.y, msg.velocity.z = map(float, to_pane @ contact.velocity)
    return msg


def shard_set_from_msg(msg: ShardArray) -> ShardSet:
    data = shards_from_msg(msg)
    # one conversion of the packed arrays, then a view per shard (a copy per shard cost ~50 ms at 3,000 shards)
    vertices, triangles = data.vertices.astype(np.float64), data.triangles.astype(np.int64)
    vb, tb = data.vertex_bounds.tolist(), data.triangle_bounds.tolist()
    meshes = [(vertices[v0:v1], triangles[t0:t1], data.face_kinds[t0:t1])
              for v0, v1, t0, t1 in zip(vb[:-1], vb[1:], tb[:-1], tb[1:])]
    release = getattr(msg, "release_time", [])      # tempered panes (the glass types); older senders have none
    shards = ShardSet(int(msg.contact_id), meshes, data.mass.copy(), data.centroid.copy(), data.inertia.copy(),
                      float(msg.parameters.force_falloff.value), pieces_from_msg(msg),
                      np.asarray(release, float) if len(release) else None)
    return laminate_from_msg(msg, shards)


def laminate_from_msg(msg: ShardArray, shards: ShardSet) -> ShardSet:
    """The laminate fields of a ShardArray onto ``shards``; a sender without them (or a monolithic pane, one
    ply) leaves the monolithic defaults."""
    n = len(shards.meshes)
    ply = np.asarray(getattr(msg, "ply", []), np.int64)
    if len(ply) != n or not n or int(ply.max()) == 0:
        return shards
    shards.ply = ply
    shards.ply_z = np.asarray(msg.ply_z, np.float64).reshape(-1, 2)
    shards.interlayer_intact = bool(msg.interlayer_intact)
    shards.interlayer_thickness = float(msg.interlayer_thickness)
    shards.interlayer_z = np.asarray(msg.interlayer_z, np.float64).reshape(-1, 2)
    shards.interlayer_hole = np.asarray(msg.interlayer_hole_xy, np.float64).reshape(-1, 2)
    bond_shard = np.asarray(msg.bond_shard, np.int64)
    bond_sheet = np.asarray(msg.bond_sheet, np.int64)
    bond_area = np.asarray(msg.bond_area, np.float64)
    ok = (len(bond_sheet) == len(bond_shard) == len(bond_area)) and bool(np.all(bond_shard < n)) \
        and bool(np.all(bond_sheet < len(shards.interlayer_z)))
    if ok:
        shards.bond_shard, shards.bond_sheet, shards.bond_area = bond_shard, bond_sheet, bond_area
    shards.joints = joints_from_msg(msg)
    return shards


def poses_to_msg(time: float, ids, index, poses, impactor_ids, impactor_poses) -> ShardPoses:
    msg = fill_poses_msg(ShardPoses(), ids, index, poses, impactor_ids, impactor_poses)
    msg.header.stamp = stamp(time)
    msg.header.frame_id = "world"
    return msg


def shard_markers(shards: ShardSet) -> list[Marker]:
    """One TRIANGLE_LIST marker per shard (pane frame points; the pose is set at publish time)."""
    markers = []
    for i, (vertices, triangles, kinds) in enumerate(shards.meshes):
        m = Marker(ns=f"contact_{shards.contact_id}", id=i, type=Marker.TRIANGLE_LIST, action=Marker.ADD)
        m.header.frame_id = "world"
        m.scale.x = m.scale.y = m.scale.z = 1.0
        m.color = SURFACE_COLOUR
        corners = vertices[triangles.ravel()]
        m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in corners]
        colours = np.repeat(kinds, 3)
        m.colors = [CRACK_COLOUR if k == FaceKind.CRACK else SURFACE_COLOUR for k in colours]
        markers.append(m)
    return markers
