"""The ground holds at every step: a shard that ends a step deeper in the ground than its collision margin is
lifted out at once.

Bullet finds a contact only within a look-ahead that it scales by each shape's size (the contact breaking
threshold times the shape's bounding radius): a 3 mm chip looks 0.06 mm ahead at 0.02, a 6 cm shard 1.3 mm, while
either moves 10-20 mm in a 240 Hz step as it lands. It tunnels that deep into the ground before the contact is
found, and split impulse then pushes it out over a dozen steps. Bullet's continuous collision (a sphere swept
from the centre of mass, ``ccdSweptSphereRadius``) changed nothing measurable for flat shards, and a larger
threshold widens every body's bounds by the same absolute amount. So the world closes the gap itself, as a
position-level ground contact: after each step, a shard whose lowest hull vertex lies more than FLOOR_MARGIN
below the ground goes up onto it and is given the inelastic ground contact with friction at the centre of its
corners in the ground (one corner for a tumbling chip, a face's for a shard landing flat: a single corner there
would set it rocking). The contact takes energy, the lift gives m g d, less than the m v^2 / 2 taken whenever the
shard moved more than 2 g dt^2 into the ground in the step.
"""

from __future__ import annotations

import numpy as np
import pybullet

from glass_fracture_api.frames import quaternion_matrix

from .swap import SHARD_MARGIN

#: m: how deep a hull vertex may lie below the ground at the end of a step (the shards' collision margin: Bullet's
#: surface lies this far outside the hull, so a vertex at -FLOOR_MARGIN is a penetration of twice the margin)
FLOOR_MARGIN = SHARD_MARGIN
#: friction coefficient of the ground plane; Bullet's friction of a contact is the product of the two bodies'
GROUND_FRICTION = 0.8


class Floor:
    """World mixin: no shard ends a step more than FLOOR_MARGIN inside the ground (module doc)."""

    def _packed_hulls(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(vertices (k, 3) body frame m, their body index (k,), start of each body's vertices (n,)) of a shard
        set, cached per hull list (a clustered pane's change as clusters split)."""
        cache = self.__dict__.setdefault("_floor_cache", {})
        key = id(s)
        hit = cache.get(key)
        if hit is not None and hit[0] is s.hulls and hit[1] == len(s.hulls):
            return hit[2:]
        counts = np.array([len(h) for h in s.hulls], int)
        vertices = np.vstack(s.hulls) if len(s.hulls) else np.zeros((0, 3))
        starts = np.r_[0, np.cumsum(counts)[:-1]].astype(int)
        owner = np.repeat(np.arange(len(counts)), counts)
        cache[key] = (s.hulls, len(s.hulls), vertices, owner, starts)
        return vertices, owner, starts

    def lowest_shard_point(self) -> float:
        """m: the lowest vertex of any shard's collision hull (world z), resting shards included."""
        low = np.inf
        for s in self.shard_sets:
            if not s.bodies or len(s.hulls) != len(s.bodies):
                continue
            vertices, owner, starts = self._packed_hulls(s)
            pos, quat = self.body_poses(s.bodies)
            third = quaternion_matrix(quat).reshape(-1, 3, 3)[:, 2, :]      # world z of body-frame vectors
            low = min(low, float((np.einsum("kj,kj->k", vertices, third[owner]) + pos[owner, 2]).min()))
        return low

    def _keep_above_floor(self) -> int:
        """Lift every awake shard deeper than FLOOR_MARGIN in the ground onto it; returns how many were lifted."""
        w = self.scene.world
        if not w.ground:
            return 0
        p, c, ground = pybullet, self.client, float(w.ground_height)
        resting = self.resting
        releasing = {r[1] for r in self.releasing} if self.releasing else ()
        lifted = 0
        get = p.getBasePositionAndOrientation
        for s in self.shard_sets:
            if not s.bodies or len(s.hulls) != len(s.bodies):
                continue
            vertices, owner, starts = self._packed_hulls(s)
            awake = np.array([b not in resting and b not in releasing for b in s.bodies], bool)
            if not awake.any():
                continue
            index = np.nonzero(awake)[0]
            states = [get(s.bodies[i], physicsClientId=c) for i in index.tolist()]
            third = np.zeros((len(s.bodies), 3))
            height = np.full(len(s.bodies), np.inf)         # resting shards are not read: never lifted
            third[index] = quaternion_matrix(np.array([st[1] for st in states])).reshape(-1, 3, 3)[:, 2, :]
            height[index] = [st[0][2] for st in states]
            z = np.einsum("kj,kj->k", vertices, third[owner])
            low = (np.minimum.reduceat(z, starts) + height - ground)[index]
            for j in np.nonzero(low < -FLOOR_MARGIN)[0].tolist():
                i = int(index[j])
                body = s.bodies[i]
                (x, y, h), quat = states[j]
                mine = slice(starts[i], starts[i] + len(s.hulls[i]))
                under = vertices[mine][z[mine] + h - ground < 0]        # the corners in the ground: the patch
                rot = quaternion_matrix(np.asarray(quat, float))
                lin, ang = ground_impulse(float(s.masses[i]), rot @ np.diag(1.0 / np.asarray(s.moments[i])) @ rot.T,
                                          rot @ under.mean(axis=0), *p.getBaseVelocity(body, physicsClientId=c),
                                          GROUND_FRICTION * p.getDynamicsInfo(body, -1, physicsClientId=c)[1])
                p.resetBasePositionAndOrientation(body, [x, y, h - low[j]], quat, physicsClientId=c)
                p.resetBaseVelocity(body, lin.tolist(), ang.tolist(), physicsClientId=c)
                lifted += 1
        return lifted


def ground_impulse(mass: float, inverse_inertia: np.ndarray, r: np.ndarray, lin, ang,
                   friction: float) -> tuple[np.ndarray, np.ndarray]:
    """(linear m/s, angular rad/s) velocities of a body after an inelastic ground contact at ``r`` (m, world, from
    its centre of mass; normal +z), with Coulomb friction ``friction``: the normal impulse stops the point's
    approach, the tangential one its slip as far as the friction cone allows (Mirtich, "Impulse-based dynamic
    simulation of rigid body systems", 1996). Both lie between no impulse and the one minimising the kinetic
    energy along their line, so the energy never grows."""
    v, w = np.asarray(lin, float), np.asarray(ang, float)
    cross = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    k = np.eye(3) / mass - cross @ inverse_inertia @ cross      # point velocity change per unit impulse
    point = v + np.cross(w, r)
    normal = max(-point[2], 0.0) / k[2, 2]                       # N s along +z
    impulse = np.array([0.0, 0.0, normal])
    slip = (point + k @ impulse)[:2]
    if normal > 0 and np.any(slip):
        stop = -np.linalg.solve(k[:2, :2], slip)                 # the impulse that stops the slip
        size = float(np.linalg.norm(stop))
        impulse[:2] = stop * min(1.0, friction * normal / size) if size > 0 else 0.0
    return v + impulse / mass, w + inverse_inertia @ np.cross(r, impulse)
