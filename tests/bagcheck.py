"""Energy and floor of a recorded run, read with rosbags and numpy only (no project code).

The messages are decoded with a typestore built from the .msg files; each shard pose is applied to the
shard's vertices and centroid as ShardPoses documents (v_world = R(q) v_pane + t); the floor is read from the
shards' convex collision pieces (what the simulator collides; the mesh reaches past them by the gap that keeps
neighbours apart), or from the meshes when the ShardArray carried no pieces. Velocities are central
differences between pose messages (exact for a parabola), angular velocities likewise from the relative
rotation, so the kinetic energy read here is what the recorded motion shows.
"""

from __future__ import annotations

import pathlib

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

MSG_DIR = pathlib.Path(__file__).resolve().parents[1] / "src" / "glass_fracture_msgs_py" / "msg"


def _store():
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"glass_fracture_msgs_py/msg/{path.stem}"))
    store.register(types)
    return store


def _rotations(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=1)[:, None]
    x, y, z, w = q.T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                     2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                     2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1).reshape(-1, 3, 3)


def _angular(r0: np.ndarray, r1: np.ndarray, dt: float) -> np.ndarray:
    """rad/s (world frame) turning r0 into r1 in dt s."""
    d = r1 @ np.transpose(r0, (0, 2, 1))
    angle = np.arccos(np.clip((np.trace(d, axis1=1, axis2=2) - 1) / 2, -1, 1))
    axis = np.stack([d[:, 2, 1] - d[:, 1, 2], d[:, 0, 2] - d[:, 2, 0], d[:, 1, 0] - d[:, 0, 1]], axis=1)
    s = np.linalg.norm(axis, axis=1)
    axis = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-12)[:, None], 0.0)
    return axis * (angle / dt)[:, None]


def read(bag: pathlib.Path, ground_height: float = 0.0, g: float = 9.81) -> dict:
    """The energy budget (J) and, over every pose message after the first swap in ``bag``, the lowest vertex (m,
    world z) of the shards' collision pieces ("lowest") and of their meshes ("lowest_mesh")."""
    store = _store()
    contact = shards = None
    poses = []
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in ("/contacts", "/shards", "/shard_poses"):
                continue
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/contacts" and contact is None:
                contact = msg
            elif conn.topic == "/shards" and shards is None and msg.success:
                shards = msg
            elif conn.topic == "/shard_poses":
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                poses.append((stamp, np.asarray(msg.poses, float).reshape(-1, 7),
                              np.asarray(msg.impactor_poses, float).reshape(-1, 7)))
    poses.sort(key=lambda p: p[0])
    n = len(shards.mass)
    mass = np.asarray(shards.mass, float)
    centroid = np.asarray(shards.centroid, float).reshape(n, 3)
    inertia = np.asarray(shards.inertia, float).reshape(n, 3, 3)
    vertices = np.asarray(shards.vertices, float).reshape(-1, 3)
    owner = np.repeat(np.arange(n), np.diff(np.r_[np.asarray(shards.vertex_offsets, int), len(vertices)]))
    corners = np.asarray(shards.piece_vertices, float).reshape(-1, 3)
    if len(corners):
        piece_start = np.asarray(shards.piece_vertex_offsets, int)
        piece_owner = np.repeat(np.arange(n), np.diff(np.r_[np.asarray(shards.piece_offsets, int), len(piece_start)]))
        corner_owner = piece_owner[np.repeat(np.arange(len(piece_start)), np.diff(np.r_[piece_start, len(corners)]))]
    else:
        corners, corner_owner = vertices, owner
    pp = shards.pane_pose
    pane_rot = _rotations(np.array([[pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w]]))[0]
    pane_t = np.array([pp.position.x, pp.position.y, pp.position.z])
    m_imp = float(contact.impactor_mass)
    v = contact.velocity
    t_contact = contact.header.stamp.sec + 1e-9 * contact.header.stamp.nanosec
    before = [p for p in poses if p[0] <= t_contact + 1e-9]
    z_imp = before[-1][2][0, 2] if before else poses[0][2][0, 2]
    available = (0.5 * m_imp * (v.x ** 2 + v.y ** 2 + v.z ** 2) + m_imp * g * (z_imp - ground_height)
                 + g * float(mass @ ((centroid @ pane_rot.T + pane_t)[:, 2] - ground_height)))
    after = [p for p in poses if len(p[1]) == n]
    energies, lowest, lowest_mesh = [], np.inf, np.inf
    for k, (t, pose, imp) in enumerate(after):
        rot = _rotations(pose[:, 3:])
        lowest_mesh = min(lowest_mesh, float(np.min(np.einsum("nj,nj->n", rot[owner, 2], vertices) + pose[owner, 2])))
        lowest = min(lowest, float(np.min(np.einsum("nj,nj->n", rot[corner_owner, 2], corners)
                                          + pose[corner_owner, 2])))
        if 0 < k < len(after) - 1:
            (t0, p0, i0), (t1, p1, i1) = after[k - 1], after[k + 1]
            r0, r1 = _rotations(p0[:, 3:]), _rotations(p1[:, 3:])
            c0 = np.einsum("nij,nj->ni", r0, centroid) + p0[:, :3]
            c1 = np.einsum("nij,nj->ni", r1, centroid) + p1[:, :3]
            c = np.einsum("nij,nj->ni", rot, centroid) + pose[:, :3]
            vel = (c1 - c0) / (t1 - t0)
            omega = _angular(r0, r1, t1 - t0)
            world_inertia = rot @ inertia @ np.transpose(rot, (0, 2, 1))
            rotational = 0.5 * np.einsum("ni,nij,nj->", omega, world_inertia, omega)
            v_imp = (i1[0, :3] - i0[0, :3]) / (t1 - t0)
            energies.append(0.5 * float(mass @ (vel * vel).sum(1)) + rotational
                            + g * float(mass @ (c[:, 2] - ground_height))
                            + 0.5 * m_imp * float(v_imp @ v_imp) + m_imp * g * (imp[0, 2] - ground_height))
    return {"available": available, "energies": np.array(energies), "lowest": lowest - ground_height,
            "lowest_mesh": lowest_mesh - ground_height, "pieces": len(shards.piece_vertices) > 0,
            "poses": len(after),
            "thickness": float(contact.pane.thickness), "shards": n}
