"""Messages <-> core data. Big arrays travel as packed buffers (the contract's packing), never per element."""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np
from glass_fracture_api import (fill_material_msg, fill_pattern_msg, fill_pieces_msg, fill_shards_msg, frames,
                                material_from_msg, msg_vector, packed, unpack_mesh, unpack_rings)
from glass_fracture_api.materials import MaterialLibrary
from glass_fracture_api.packing import fill_joints_msg
from glass_fracture_msgs_py.msg import (ContactEvent, CrackPattern, FractureParameters, FractureValue,
                                        Material as MaterialMsg, ShardArray)

from .core import Material
from .core.curved import CurvedContact, CurvedPane
from .core.model import Contact, Pane
from .core.parameters import PARAMETERS
from .core.pipeline import FractureResult
from .core.surface import Surface, thin_solid

#: closed thin solids converted lately, by their mesh's digest: a sim sends its pane's mesh with every contact (and
#: with each forecast), and finding the faces, pairing and thickness of a solid takes 40-100 ms for a 3,000-triangle
#: window, about what its fracture does
SOLID_CACHE = 4
_solids: OrderedDict[bytes, tuple] = OrderedDict()


def material_to_msg(material: Material, custom: bool) -> MaterialMsg:
    return fill_material_msg(MaterialMsg(), material, custom)


def contact_from_msg(msg: ContactEvent, library: MaterialLibrary) -> Contact | CurvedContact:
    """Convert and check a contact; every problem is a :class:`FractureError` naming the field.

    Point and velocity are in the pane frame already (ContactEvent.msg); the pane pose is still checked,
    since the shards are sent back with it. A pane with ``mesh_vertices`` is a curved pane (its point is 3-D).
    """
    material = material_from_msg(msg.pane.material, library)
    mesh = unpack_mesh(msg.pane)
    if mesh is not None:
        return curved_contact_from_msg(msg, mesh, material)
    outline, holes = unpack_rings(msg.pane)
    pane = Pane(outline, holes, float(msg.pane.thickness), material, bool(msg.pane.framed), msg.pane.id or "pane")
    frames.quaternion_matrix(frames.msg_quaternion(msg.pane.pose.orientation))
    point = np.array([msg.point.x, msg.point.y], float)
    return Contact(pane=pane, point=point, velocity=msg_vector(msg.velocity),
                   impactor_mass=float(msg.impactor_mass), impactor_radius=float(msg.impactor_radius),
                   seed=int(msg.seed), contact_id=int(msg.contact_id), impactor_id=msg.impactor_id)


def curved_contact_from_msg(msg: ContactEvent, mesh: tuple[np.ndarray, np.ndarray], material: Material
                            ) -> CurvedContact:
    """A contact on a mesh pane: a mid-surface (with pane.thickness) or a closed thin solid (Pane.msg)."""
    frames.quaternion_matrix(frames.msg_quaternion(msg.pane.pose.orientation))
    label = msg.pane.id or "pane"
    if msg.pane.mesh_is_surface:
        surface, thickness, solid = Surface(*mesh), float(msg.pane.thickness), None
    else:                                       # a closed thin solid: its own thickness, shards cut from it
        surface, thickness, solid = cached_thin_solid(*mesh, label)
    pane = CurvedPane(surface, thickness, material, bool(msg.pane.framed), label, solid)
    point = np.array([msg.point.x, msg.point.y, msg.point.z], float)
    return CurvedContact(pane=pane, point=point, velocity=msg_vector(msg.velocity),
                         impactor_mass=float(msg.impactor_mass), impactor_radius=float(msg.impactor_radius),
                         seed=int(msg.seed), contact_id=int(msg.contact_id), impactor_id=msg.impactor_id)


def cached_thin_solid(vertices: np.ndarray, triangles: np.ndarray, label: str) -> tuple:
    """:func:`thin_solid` of a mesh, remembered for the SOLID_CACHE meshes seen last (by their bytes and label; the
    core never changes a Surface or PaneSolid it is given). A mesh it refuses is refused again each time."""
    v, t = np.ascontiguousarray(vertices, float), np.ascontiguousarray(triangles, np.int64)
    digest = hashlib.blake2b(v.tobytes(), digest_size=20)
    digest.update(t.tobytes())
    digest.update(f"{v.shape}{t.shape}{label}".encode())
    key = digest.digest()
    hit = _solids.get(key)
    if hit is None:
        hit = _solids[key] = thin_solid(v, t, label)
        while len(_solids) > SOLID_CACHE:
            _solids.popitem(last=False)
    else:
        _solids.move_to_end(key)
    return hit


def parameters_to_msg(params) -> FractureParameters:
    msg = FractureParameters(plate_modulus=params.plate_modulus, wave_speed=params.wave_speed,
                             impact_speed=params.impact_speed, speed_hat=params.speed_hat,
                             kinetic_energy=params.kinetic_energy, branch_radius=params.branch_radius,
                             glass_type=int(params.glass_type), dicing_energy=params.dicing_energy,
                             central_tension=params.central_tension)
    for name in PARAMETERS:
        setattr(msg, name, FractureValue(value=float(params.values[name]), origin=int(params.origins[name])))
    msg.extrapolated = list(params.extrapolated)
    return msg


def failure_msg(contact: ContactEvent, reason: str) -> ShardArray:
    return ShardArray(header=contact.header, contact_id=contact.contact_id, pane_id=contact.pane.id,
                      success=False, reason=reason, pane_pose=contact.pane.pose, interlayer_intact=True)


def result_to_msg(contact: ContactEvent, result: FractureResult) -> ShardArray:
    shards = result.shards
    msg = ShardArray(header=contact.header, contact_id=contact.contact_id, pane_id=contact.pane.id, success=True,
                     reason=result.reason, parameters=parameters_to_msg(result.parameters), pane_pose=contact.pane.pose,
                     interlayer_intact=True)
    msg.pattern = fill_pattern_msg(CrackPattern(), *result.pattern.packed())
    report = result.laminate
    if report is not None:
        packs = [p.packed() for p in result.patterns]
        points = np.concatenate([p[0] for p in packs])
        starts = np.cumsum([0] + [len(p[0]) // 2 for p in packs[:-1]])
        offsets = np.concatenate([p[1].astype(np.int64) + s for p, s in zip(packs, starts)])
        fill_pattern_msg(msg.pattern, points, offsets, np.concatenate([p[2] for p in packs]))
        msg.pattern.ply = packed(np.repeat(np.arange(len(packs)), [len(p[2]) for p in packs]), "B")
        msg.ply = packed(report.ply, "B")
        msg.ply_z = packed(report.ply_z.ravel(), "d")
        msg.interlayer_intact = report.interlayer_intact
        msg.interlayer_thickness = float(report.interlayer_thickness)
        msg.interlayer_z = packed(report.interlayer_z.ravel(), "d")
        msg.interlayer_hole_xy = packed(report.interlayer_hole.ravel(), "d")
        msg.interlayer_volume = report.interlayer_volume
        msg.interlayer_mass = report.interlayer_mass
        msg.bond_shard = packed(report.bond_shard, "I")
        msg.bond_sheet = packed(report.bond_sheet, "B")
        msg.bond_area = packed(report.bond_area, "d")
        j = report.joints
        fill_joints_msg(msg, j.a, j.b, j.pivot, j.stiffness, j.strength, j.stretch_limit, j.bending)
    if result.layout is not None:               # a curved pane: the cracks on its surface, every ply's
        lifted = result.layout.surface_points(result.patterns if report is not None else [result.pattern])
        if len(lifted):
            msg.pattern.points_xyz = packed(lifted.ravel(), "f")
    release = result.release_time if result.release_time is not None else np.zeros(len(shards))
    fill_shards_msg(msg, shards.vertices, shards.vertex_offsets, shards.triangles, shards.triangle_offsets,
                    shards.face_kinds, shards.area, shards.volume, shards.mass, shards.centroid, shards.inertia,
                    release)
    msg.derive_seconds = result.seconds["derive"]
    msg.pattern_seconds = result.seconds["pattern"]
    msg.fracture_seconds = result.seconds["fracture"]
    if result.pieces is not None:
        fill_pieces_msg(msg, result.pieces.vertices, result.pieces.vertex_offsets, result.pieces.piece_offsets)
        msg.pieces_seconds = result.seconds["pieces"]
    return msg
