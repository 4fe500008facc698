"""The fracture core called in this process, without DDS: world materials and shards for a world contact.

The node gets shards over DDS; tests and benchmarks that drive a :class:`World` directly use this.
"""

from __future__ import annotations

import numpy as np

from glass_fracture_node.core import Contact as CoreContact, MaterialLibrary, Pane, run

from .world import Contact, ShardSet

#: The material values the world itself uses.
WORLD_FIELDS = ("friction", "restitution", "density")


def world_materials(library: MaterialLibrary) -> dict[str, dict]:
    """Preset name -> {friction, restitution, density} for :class:`World`."""
    return {name: {f: getattr(m, f) for f in WORLD_FIELDS} for name, m in library.items()}


def core_shards(contact: Contact, library: MaterialLibrary, overrides=None, seed: int = 1,
                falloff: float | None = None) -> ShardSet:
    """Shards for a world contact on a preset pane, as the fracture node would send them.

    ``falloff`` (m) replaces the derived force falloff when given.
    """
    spec = contact.pane
    core = CoreContact(Pane(spec.outline, spec.holes, spec.thickness, library[spec.material], spec.framed),
                       contact.point_pane[:2], spec.pose.matrix().T @ contact.velocity, contact.impactor.mass,
                       contact.impactor.radius, seed=seed)
    result = run(core, overrides)
    s = result.shards
    meshes = [(s.mesh(i)[0], s.mesh(i)[1].astype(np.int64), s.kinds(i)) for i in range(len(s))]
    return ShardSet(int(contact.index) + 1, meshes, s.mass, s.centroid, s.inertia,
                    result.parameters["force_falloff"] if falloff is None else falloff)
