"""Framed panes: edge shards pinned to the frame until they are pushed hard enough."""

from __future__ import annotations

import numpy as np
import pybullet

from glass_fracture_api.frames import matrix_quaternion

#: steps between checks of the contact forces on shards held by a frame
HOLD_CHECK = 2
#: awake held shards up to which their contacts are asked shard by shard (each query scans the world's contact
#: manifolds in C; the whole list costs a Python tuple per contact point, a thousand or more while a pane lands)
FEW_HELD = 8


class Frame:
    """World mixin: holding, checking and releasing the shards a frame holds."""

    def _hold(self, body: int, position: np.ndarray, rotation: np.ndarray, mass: float,
              anchor: int | None = None) -> None:
        """Pin a shard to the frame: a fixed joint to a static anchor, released when pushed hard enough.

        Bullet's maximal-coordinate joints have no force limit of their own, so the world reads the
        contact forces on every held shard each step (:meth:`_release_pushed`). ``anchor``: one built ahead at
        the shard's place (:meth:`anchor_at`; pre-fracture parks them), else built here.
        """
        p, c = pybullet, self.client
        if anchor is None:
            anchor = self.anchor_at(position, matrix_quaternion(rotation).tolist())
        joint = p.createConstraint(anchor, -1, body, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, 0],
                                   physicsClientId=c)
        self.held[body] = (joint, anchor, self.hold_force * 9.81 * mass)

    def anchor_at(self, position: np.ndarray, orientation) -> int:
        """A frame anchor: a static body without a shape at ``position`` (m), ``orientation`` (xyzw)."""
        return pybullet.createMultiBody(0, -1, basePosition=np.asarray(position, float).tolist(),
                                        baseOrientation=list(orientation), useMaximalCoordinates=True,
                                        physicsClientId=self.client)


    def _release_pushed(self) -> None:
        """Held shards whose contacts push harder than the frame holds (N) leave it.

        A resting held shard is static: a body that strikes it wakes it first (world/rest.py), then it is weighed.
        """
        awake = [body for body in self.held if body not in self.resting]
        if not awake:
            return
        held = np.array(awake, int)
        limits = np.array([self.held[body][2] for body in awake])
        if len(awake) <= FEW_HELD and self._contact_step != self.steps:
            get, c = pybullet.getContactPoints, self.client
            total = np.array([sum(cp[9] for cp in get(bodyA=body, physicsClientId=c)) for body in awake])
            for body in held[total > limits].tolist():
                self.unhold(body)
            return
        a, b, _, force = self._contacts_of(awake)
        if not len(a):
            return
        where = np.full(int(max(a.max(), b.max(), held.max())) + 1, -1)
        where[held] = np.arange(len(held))
        total = np.zeros(len(held))
        for side in (a, b):
            k = where[side]
            mine = k >= 0
            np.add.at(total, k[mine], force[mine])
        for body in held[total > limits].tolist():
            self.unhold(body)

    def unhold(self, body: int) -> None:
        """A held shard leaves the frame."""
        if body in self.resting:
            self.wake(body)
        joint, anchor, _ = self.held.pop(body)
        pybullet.removeConstraint(joint, physicsClientId=self.client)
        pybullet.removeBody(anchor, physicsClientId=self.client)
        pybullet.changeDynamics(body, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP,
                                physicsClientId=self.client)
