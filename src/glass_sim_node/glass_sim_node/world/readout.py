"""Reading the world: shard poses in the wire's convention, energies, speeds and positions."""

from __future__ import annotations

import numpy as np
import pybullet

from glass_fracture_api.frames import quaternion_matrix, quaternion_multiply


class Readout:
    """World mixin: what the node publishes and the tests check."""

    def state(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        pos, _ = pybullet.getBasePositionAndOrientation(body, physicsClientId=self.client)
        vel, _ = pybullet.getBaseVelocity(body, physicsClientId=self.client)
        return np.array(pos), np.array(vel)


    def body_poses(self, bodies: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """(positions (n, 3) m, quaternions (n, 4) xyzw) of bodies; a resting shard's from the pose it rests in."""
        get, c, rest, resting = pybullet.getBasePositionAndOrientation, self.client, self.rest_pose, self.resting
        states = [rest[b] if b in resting and b in rest else get(b, physicsClientId=c) for b in bodies]
        if not states:
            return np.zeros((0, 3)), np.zeros((0, 4))
        pos, quat = zip(*states)
        return np.array(pos), np.array(quat)

    def body_velocities(self, bodies: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """(linear (n, 3) m/s, angular (n, 3) rad/s, world frame) of bodies; a resting shard's are zero."""
        get, c, rest, resting = pybullet.getBaseVelocity, self.client, self.rest_pose, self.resting
        still = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        states = [still if b in resting and b in rest else get(b, physicsClientId=c) for b in bodies]
        if not states:
            return np.zeros((0, 3)), np.zeros((0, 3))
        lin, ang = zip(*states)
        return np.array(lin), np.array(ang)

    def set_poses(self, s) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`body_poses` of one shard set (bodies may be split, merged or moved between steps: no cache)."""
        return self.body_poses(s.bodies)

    def shard_poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(contact ids (n,), shard index (n,), poses (n, 7)): each pose maps pane-frame mesh vertices to the world."""
        ids, index, poses = [], [], []
        for s in self.shard_sets:
            if self._append_cluster_poses(s, ids, index, poses):     # diced panes in clusters (world/clusters.py)
                continue
            if not s.bodies:
                continue
            pos, quat = self.set_poses(s)
            # v_world = R_B A^T (v_pane - c) + p_B  ->  rotation q_B * conj(q_A), translation p_B - R c
            q = quaternion_multiply(quat, s.axes_conjugate)
            rotation = quaternion_matrix(q).reshape(-1, 3, 3)
            translation = pos - np.einsum("nij,nj->ni", rotation, s.centroid)
            poses.append(np.hstack([translation, q]))
            ids.append(np.full(len(s.bodies), s.contact_id, np.uint64))
            index.append(np.arange(len(s.bodies), dtype=np.uint32))
        if not poses:
            return np.zeros(0, np.uint64), np.zeros(0, np.uint32), np.zeros((0, 7))
        return np.concatenate(ids), np.concatenate(index), np.vstack(poses)

    def energy(self, known: dict | None = None) -> float:
        """J: kinetic (translation + rotation) plus potential energy (above the ground height, uniform
        gravity) of every shard and impactor in the world. ``known``: {id(shard set): (linear (n, 3) m/s,
        angular (n, 3) rad/s)}, velocities of a set read already this step (the swap's check), not read again."""
        c = self.client
        g = -float(self.scene.world.gravity[2])
        z0 = self.scene.world.ground_height
        masses, moments, positions, orientations, linear, angular = [], [], [], [], [], []
        for s in self.shard_sets:
            masses += s.masses
            moments.append(s.moments)
            pos, quat = self.set_poses(s)
            positions.append(pos)
            orientations.append(quat)
            v, w = known[id(s)] if known and id(s) in known else self.body_velocities(s.bodies)
            linear.append(v.reshape(-1, 3))
            angular.append(w.reshape(-1, 3))
        for imp in self.impactors:
            masses.append(imp.spec.mass)
            moments.append(np.array([pybullet.getDynamicsInfo(imp.body, -1, physicsClientId=c)[2]]))
            pos, quat = pybullet.getBasePositionAndOrientation(imp.body, physicsClientId=c)
            positions.append(np.array([pos]))
            orientations.append(np.array([quat]))
            v, w = pybullet.getBaseVelocity(imp.body, physicsClientId=c)
            linear.append(np.array([v]))
            angular.append(np.array([w]))
        if not masses:
            return self.frozen_energy()
        m = np.array(masses)
        pos, quat = np.vstack(positions), np.vstack(orientations)
        v, w = np.vstack(linear), np.vstack(angular)
        rot = quaternion_matrix(quat).reshape(-1, 3, 3)
        omega = np.einsum("nji,nj->ni", rot, w)     # body frame
        inertia = np.concatenate(moments)
        return float(0.5 * m @ (v * v).sum(1) + 0.5 * (inertia * omega * omega).sum() + g * m @ (pos[:, 2] - z0)) \
            + self.frozen_energy()                    # fragments frozen into piles (world/clusters.py)

    def _all_shard_bodies(self) -> list[int]:
        return [b for s in self.shard_sets for b in s.bodies]

    def shard_velocities(self) -> np.ndarray:
        return self.body_velocities(self._all_shard_bodies())[0]

    def shard_count(self) -> int:
        return self.fragment_count()

    def shard_centres(self) -> np.ndarray:
        return self.body_poses(self._all_shard_bodies())[0]

    def impactor_poses(self) -> tuple[list[str], np.ndarray]:
        ids, poses = [], []
        for imp in self.impactors:
            pos, quat = pybullet.getBasePositionAndOrientation(imp.body, physicsClientId=self.client)
            ids.append(imp.spec.id)
            poses.append(list(pos) + list(quat))
        return ids, np.array(poses) if poses else np.zeros((0, 7))

    def impactor_state(self, impactor_id: str) -> tuple[np.ndarray, np.ndarray]:
        imp = next(i for i in self.impactors if i.spec.id == impactor_id)
        return self.state(imp.body)
