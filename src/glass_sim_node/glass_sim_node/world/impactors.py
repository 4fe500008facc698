"""Impactors in the world: their own collision shapes, keyed paths, and swept first contacts with intact panes."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import shapely

from glass_fracture_api.frames import quaternion_matrix

from .. import mesh_pane
from ..scene import ImpactorSpec
from .records import Contact, _Impactor

#: m: impactor features within this of the deepest one touch together (a box face, a capsule's side)
CONTACT_FEATURE = 1e-6


class Impactors:
    """World mixin: adding impactors, their keyframes, the swept contact test and what a contact does to them."""

    def _add_impactor(self, spec: ImpactorSpec, client: int | None = None) -> _Impactor:
        """The impactor's body in this world (or in ``client``: the forecast's shadow world, world/parked.py)."""
        p, c = pybullet, self.client if client is None else client
        if spec.shape == "sphere":
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=spec.radius, physicsClientId=c)
        elif spec.shape == "box":
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=(spec.size / 2).tolist(), physicsClientId=c)
        elif spec.shape == "capsule":
            shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=spec.rounding, height=spec.length,
                                           physicsClientId=c)
        else:
            shape = p.createCollisionShape(p.GEOM_MESH, vertices=spec.vertices.tolist(), physicsClientId=c)
        body = p.createMultiBody(spec.mass, shape, basePosition=spec.pose.position.tolist(),
                                 baseOrientation=spec.pose.quaternion.tolist(), useMaximalCoordinates=True,
                                 physicsClientId=c)
        # maximal-coordinate rigid bodies: no speed clamp (a multibody's is 100 m/s), no damping
        p.changeDynamics(body, -1, mass=spec.mass, linearDamping=0.0, angularDamping=0.0, restitution=0.5,
                         physicsClientId=c)
        velocity = spec.velocity if not spec.keyframes else self._key_velocity(spec, 0.0)
        p.resetBaseVelocity(body, velocity.tolist(), [0, 0, 0], physicsClientId=c)
        if spec.keyframes:
            p.resetBasePositionAndOrientation(body, self._key_position(spec, 0.0).tolist(),
                                              spec.pose.quaternion.tolist(),
                                              physicsClientId=c)
        return _Impactor(spec, body)

    # -- keyframes (the thesis's kinematic objects) -----------------------------------------------------
    @staticmethod
    def _key_position(spec: ImpactorSpec, t: float) -> np.ndarray:
        times = np.array([k[0] for k in spec.keyframes])
        points = np.array([k[1] for k in spec.keyframes])
        return np.array([np.interp(t, times, points[:, i]) for i in range(3)])

    @staticmethod
    def _key_velocity(spec: ImpactorSpec, t: float) -> np.ndarray:
        times = [k[0] for k in spec.keyframes]
        j = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
        (t0, p0), (t1, p1) = spec.keyframes[j], spec.keyframes[j + 1]
        return (p1 - p0) / (t1 - t0)

    def _keyed(self, imp: _Impactor, t: float) -> bool:
        return bool(imp.spec.keyframes) and t < imp.spec.keyframes[-1][0]


    def _first_contact(self, imp: _Impactor, p0, v0, p1, v1, t0) -> Contact | None:
        """The first contact of the impactor with an intact pane during the step (:meth:`_sweep`); the impactor
        goes back to where it touched, with the speed it had there."""
        _, quat = pybullet.getBasePositionAndOrientation(imp.body, physicsClientId=self.client)
        contact = self._sweep(imp.spec, quat, p0, v0, p1, v1, t0, self.contacts_made)
        if contact is None:
            return None
        pybullet.resetBasePositionAndOrientation(imp.body, contact.centre.tolist(), quat,
                                                 physicsClientId=self.client)
        pybullet.resetBaseVelocity(imp.body, contact.velocity.tolist(), [0, 0, 0], physicsClientId=self.client)
        self.contacts_made += 1
        return contact

    def _sweep(self, spec: ImpactorSpec, quat, p0, v0, p1, v1, t0: float, index: int) -> Contact | None:
        """Swept test of the impactor's own shape against each intact pane's slab during the step; no side effects
        (the forecast, world/parked.py, runs it on a shadow path).

        The shape is its support points (box corners, mesh vertices, capsule or sphere centres; body frame)
        grown by its rounding radius, at its orientation ``quat`` (xyzw) at the end of the step. The contact is
        where its deepest feature towards the pane reaches the pane's face, if that point lies on the pane.
        """
        best = None
        if not any(pane.intact and not pane.pending for pane in self.panes):
            return None
        offsets = spec.support @ quaternion_matrix(quat).T                   # world frame, from the centre (m)
        for pane in self.panes:
            if not pane.intact or pane.pending:
                continue
            rot, origin = pane.rotation, pane.spec.pose.position
            a = rot.T @ (p0 - origin)
            b = rot.T @ (p1 - origin)
            if pane.spec.mesh is not None:
                hit = mesh_pane.first_touch(*pane.spec.mesh, self._mesh_normals[pane.spec.id],
                                            mesh_pane.touch_thickness(pane.spec), spec.radius, a, b)
                if hit is not None and (best is None or hit[0] < best[0]):
                    tau = hit[0]
                    best = (tau, pane, hit[1], v0 + tau * (v1 - v0), p0 + tau * (p1 - p0), hit[2], spec.radius)
                continue
            local = offsets @ rot                                            # pane frame offsets
            side = math.copysign(1.0, a[2])
            reach = -side * local[:, 2]                                      # towards the pane (m)
            half = pane.spec.thickness / 2 + float(reach.max()) + spec.rounding
            if side * a[2] <= half:       # already inside the slab: beside the pane, not in front of it
                continue
            if side * b[2] > half:
                continue                  # still in front at the end of the step
            tau = (side * half - a[2]) / (b[2] - a[2])
            deepest = local[reach >= reach.max() - CONTACT_FEATURE]
            point = a + tau * (b - a) + deepest.mean(axis=0)
            if not pane.polygon.covers(shapely.Point(point[0], point[1])):
                continue
            if best is not None and tau >= best[0]:
                continue
            velocity = v0 + tau * (v1 - v0)
            surface = np.array([point[0], point[1], side * pane.spec.thickness / 2])
            spread = float(np.linalg.norm(deepest[:, :2] - deepest[:, :2].mean(axis=0), axis=1).max())
            best = (tau, pane, surface, velocity, p0 + tau * (p1 - p0), np.array([0.0, 0.0, side]),
                    spread + spec.rounding)
        if best is None:
            return None
        tau, pane, surface, velocity, centre, normal_pane, radius = best
        normal = pane.rotation @ normal_pane
        return Contact(t0 + tau * self.dt, pane.spec, spec, pane.rotation @ surface + pane.spec.pose.position,
                       surface, normal, velocity, index, radius, centre=centre)

    def _imp(self, spec: ImpactorSpec) -> _Impactor:
        return next(i for i in self.impactors if i.spec is spec)

    def hold(self, contact: Contact) -> None:
        """Real-time mode: freeze the impactor at the contact until the shards arrive."""
        imp = self._imp(contact.impactor)
        pos, orientation = pybullet.getBasePositionAndOrientation(imp.body, physicsClientId=self.client)
        imp.frozen = (np.array(pos), contact.velocity.copy(), orientation)
        self._pane(contact.pane).pending = True

    def release(self, contact: Contact) -> None:
        imp = self._imp(contact.impactor)
        if imp.frozen is not None:
            pos, vel, orientation = imp.frozen
            imp.frozen = None
            pybullet.resetBasePositionAndOrientation(imp.body, pos.tolist(), orientation, physicsClientId=self.client)
            pybullet.resetBaseVelocity(imp.body, vel.tolist(), [0, 0, 0], physicsClientId=self.client)
        self._pane(contact.pane).pending = False

    def bounce(self, contact: Contact) -> None:
        """The pane holds: reflect the impactor's normal velocity with the material's restitution."""
        self.release(contact)
        imp = self._imp(contact.impactor)
        restitution = self._material(contact.pane).get("restitution", 0.3)
        v = contact.velocity
        vn = float(np.dot(v, contact.normal))
        new = v - (1.0 + restitution) * vn * contact.normal
        pybullet.resetBaseVelocity(imp.body, new.tolist(), [0, 0, 0], physicsClientId=self.client)
